//! Runs in orbit: free relative motion against Clohessy-Wiltshire and against two independent
//! Kepler propagations, a push's energy against its work, the example against the mission
//! sizer, and bad orbits refused by key.

use deorbit::orbit::{Earth, KeplerOrbit, lvlh_rotation};
use deorbit::scenario::ScenarioFile;
use deorbit::sim::{Scenario, TraceOptions, simulate};
use nalgebra::Vector3;

const PERIOD_800: f64 = 6052.3;

/// `examples/ur5_spatial.toml` in an 800 km orbit, its target at `position` moving at
/// `velocity` (world), the chaser placed as in the example relative to it and moving with it,
/// no contact within `duration` (the approach takes 1000 s longer).
fn free_flight(
    position: [f64; 3],
    velocity: [f64; 3],
    duration: f64,
    orbit_extra: &str,
) -> Scenario {
    let p = position;
    let base = [p[0] - 1.8, p[1] - 0.35, p[2] - 0.15];
    let text = std::fs::read_to_string("examples/ur5_spatial.toml")
        .unwrap()
        .replace(
            "position = [1.8, 0.35, 0.15]",
            &format!(
                "position = [{}, {}, {}]\nvelocity = [{}, {}, {}]",
                p[0], p[1], p[2], velocity[0], velocity[1], velocity[2]
            ),
        )
        .replace(
            "ee_position = [1.05, 0.05, 0.45]",
            &format!(
                "u = [{}, {}, {}, 0, 0, 0, 0, 0, 0, 0, 0, 0]\nbase_position = [{}, {}, {}]\nee_position = [{}, {}, {}]",
                velocity[0],
                velocity[1],
                velocity[2],
                base[0],
                base[1],
                base[2],
                base[0] + 1.05,
                base[1] + 0.05,
                base[2] + 0.45
            ),
        )
        .replace("duration = 30.0", &format!("duration = {}", duration + 1000.0))
        .replace("duration = 45.0", &format!("duration = {duration}"))
        .replace("trace_interval = 0.01", "trace_interval = 50.0")
        + &format!(
            "\n[orbit]\naltitude = 800e3\ninclination_deg = 51.6\nraan_deg = 30.0\ntarget_drag_area = 1.0\n{orbit_extra}\n"
        );
    ScenarioFile::parse(&text, "free.toml")
        .unwrap()
        .build(std::path::Path::new("examples"), "free.toml")
        .unwrap()
        .into_scenario()
}

fn column(trace: &deorbit::sim::Trace, name: &str) -> Vec<f64> {
    trace
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// The target's world positions over the run.
fn target_path(s: &Scenario) -> (Vec<f64>, Vec<Vector3<f64>>) {
    let r = simulate(s, |_| {}).unwrap();
    assert!(!r.summary.contact_made, "the test wants free flight");
    let t = column(&r.trace, "t");
    let (x, y, z) = (
        column(&r.trace, "target_x"),
        column(&r.trace, "target_y"),
        column(&r.trace, "target_z"),
    );
    let p = (0..t.len())
        .map(|i| Vector3::new(x[i], y[i], z[i]))
        .collect();
    (t, p)
}

/// Clohessy-Wiltshire, x radial, y along-track, z normal, mean motion n.
fn cw(n: f64, t: f64, r0: &Vector3<f64>, v0: &Vector3<f64>) -> Vector3<f64> {
    let (s, c) = (n * t).sin_cos();
    Vector3::new(
        (4.0 - 3.0 * c) * r0.x + s / n * v0.x + 2.0 / n * (1.0 - c) * v0.y,
        6.0 * (s - n * t) * r0.x + r0.y - 2.0 / n * (1.0 - c) * v0.x
            + (4.0 * s - 3.0 * n * t) / n * v0.y,
        c * r0.z + s / n * v0.z,
    )
}

/// Over one orbit, small offsets follow CW within its linearisation error. The neglected
/// second-order gravity is at most about `4.5 n^2 |rho|^2 / R` per unit mass; a forcing of that
/// size moves a CW solution by at most about `1.5 a T^2` over one period `T = 2 pi / n` (the
/// along-track drift of a constant radial forcing), i.e. `1.5 * 4.5 * 4 pi^2 |rho|^2 / R`
/// = 266 |rho|^2 / R; the reference orbit is circular only to `e ~ |rho| / R`, which adds about
/// `6 pi e |rho|`. So the bound is `300 |rho|_max^2 / R`: 4 mm at 10 m in low orbit.
#[test]
fn small_offsets_follow_clohessy_wiltshire_over_one_orbit() {
    let n_guess = std::f64::consts::TAU / PERIOD_800;
    // 3 m radial, 2 m out of plane, on a bounded CW ellipse (rotating v_y = -2 n x, so the
    // non-rotating world velocity is -n x), plus a slow drift.
    let (x0, z0) = (3.0, 2.0);
    let v = [0.0, -n_guess * x0 - 1e-5, 1e-3];
    let s = free_flight([x0, 0.0, z0], v, PERIOD_800, "j2 = false");
    let orbit = s.orbit.clone().unwrap();
    let frame = orbit.frame;
    let (t, p) = target_path(&s);
    let reference = frame.reference;
    let n = reference.mean_motion();
    let lvlh = |tt: f64| {
        let (r, v) = reference.state_at(tt);
        lvlh_rotation(&r, &v)
    };
    let w = frame.world_to_eci;
    let r0 = lvlh(0.0).transpose() * (w * p[0]);
    let v_rel = lvlh(0.0).transpose() * (w * Vector3::from(v));
    let v0 = v_rel - Vector3::new(0.0, 0.0, n).cross(&r0);
    let mut worst: f64 = 0.0;
    let mut largest: f64 = 0.0;
    for (tt, pw) in t.iter().zip(&p) {
        let rho = lvlh(*tt).transpose() * (w * pw);
        worst = worst.max((rho - cw(n, *tt, &r0, &v0)).norm());
        largest = largest.max(rho.norm());
    }
    let bound = 300.0 * largest * largest / Earth::WGS84.radius;
    println!(
        "CW over one orbit: largest offset {largest:.3} m, worst deviation {worst:.3e} m (bound {bound:.3e} m)"
    );
    assert!(largest > 5.0, "the motion is {largest} m");
    assert!(worst < bound, "{worst:e} m against the bound {bound:e} m");
}

/// Far from the reference, the relative motion is the difference of two two-body orbits to
/// 1e-6 m per km of separation (floor 1e-8 m) over one orbit.
#[test]
fn large_offsets_equal_the_difference_of_two_kepler_orbits() {
    let p0 = [12e3, -8e3, 5e3];
    let v0 = [3.0, -1.0, 2.5];
    // The origin stays on its reference (re-centring is tested below).
    let s = free_flight(p0, v0, PERIOD_800, "j2 = false\nrecentre_distance = 1e12");
    let frame = s.orbit.clone().unwrap().frame;
    let (t, p) = target_path(&s);
    let w = frame.world_to_eci;
    let (rr, vr) = frame.reference_at(0.0);
    let target = KeplerOrbit::new(
        rr + w * Vector3::from(p0),
        vr + w * Vector3::from(v0),
        frame.earth.mu,
    )
    .unwrap();
    let mut worst: f64 = 0.0;
    for (tt, pw) in t.iter().zip(&p) {
        let expect = w.transpose() * (target.state_at(*tt).0 - frame.reference_at(*tt).0);
        let err = (pw - expect).norm();
        let allowed = (1e-6 * expect.norm() / 1e3).max(1e-8);
        worst = worst.max(err / allowed);
        assert!(
            err <= allowed,
            "t = {tt}: {err:.3e} m at {:.3e} m",
            expect.norm()
        );
    }
    println!("two-body difference: worst error {worst:.3} of the allowance");
}

fn leo() -> Scenario {
    let mut s = deorbit::scenario::load(std::path::Path::new("examples/leo_deorbit.toml"))
        .unwrap()
        .into_scenario();
    s.trace = TraceOptions::default();
    s
}

/// The example keeps contact, settles at e_ss, and agrees with the mission sizer within 1% on
/// the velocity change and the change of the (mean) semi-major axis.
#[test]
fn the_leo_example_keeps_contact_and_agrees_with_the_mission_sizer() {
    let s = leo();
    let r = simulate(&s, |_| {}).unwrap().summary;
    let d = r.design;
    assert!(r.contact_made && !r.contact_lost);
    let steady = (r.steady_state_error.unwrap() - d.e_ss).abs() / d.e_ss;
    assert!(steady < 0.01, "steady state off e_ss by {steady:e}");
    let o = r.orbit.as_ref().unwrap();
    let (m, mission) = deorbit::mission::size(&s, &Default::default()).unwrap();
    // The sizer pushes from the end of the approach to the end of the run: the contact time.
    let contact_time = r.end_time - r.contact_onset_time.unwrap();
    assert!(
        (m.force * contact_time / m.target_mass - mission.delta_v).abs() < 1e-3 * mission.delta_v
    );
    let dv = (o.delta_v - mission.delta_v).abs() / mission.delta_v;
    let (a0, a1) = (
        o.initial_mean.unwrap().semi_major_axis,
        o.mean.unwrap().semi_major_axis,
    );
    let da_sim = a1 - a0;
    let da_mission = mission.last[0] - mission.initial[0];
    let da = (da_sim - da_mission).abs() / da_mission.abs();
    println!(
        "leo: delta-v {:.4} vs {:.4} m/s ({dv:.2e}), mean delta-a {:.1} vs {:.1} m ({da:.2e}); propellant {:.3} vs {:.3} kg; lifetime {:.2} vs {:.2} years",
        o.delta_v,
        mission.delta_v,
        da_sim,
        da_mission,
        o.propellant,
        mission.propellant,
        o.lifetime_after,
        mission.lifetime_after
    );
    assert!(dv < 0.01 && da < 0.01, "{dv:e} {da:e}");
    assert!((o.propellant - mission.propellant).abs() < 0.01 * mission.propellant);
    assert!(o.decays && o.lifetime_after <= 5.0, "{}", o.lifetime_after);
    assert!(
        r.momentum_bookkeeping_error < 1e-9,
        "{}",
        r.momentum_bookkeeping_error
    );
}

/// Without J2 the target's two-body orbital energy changes by the contact force's work, and a
/// short push changes the semi-major axis as Gauss's equations say.
#[test]
fn a_push_changes_the_energy_by_its_work() {
    let mut s = leo();
    s.duration = 630.0;
    let orbit = s.orbit.as_mut().unwrap();
    orbit.frame.j2 = false;
    if let Some(c) = orbit.controller_frame.as_mut() {
        c.j2 = false;
    }
    let r = simulate(&s, |_| {}).unwrap().summary;
    let o = r.orbit.unwrap();
    let rel = (o.energy_change - o.contact_work).abs() / o.contact_work.abs();
    println!(
        "energy change {:.6e} J/kg, contact work {:.6e} J/kg: {rel:.2e}",
        o.energy_change, o.contact_work
    );
    assert!(rel < 1e-6, "{rel:e}");
    let (_, mission) = deorbit::mission::size(&s, &Default::default()).unwrap();
    let da_sim = o.last.semi_major_axis - o.initial.semi_major_axis;
    let da_mission = mission.last[0] - mission.initial[0];
    assert!(
        (da_sim - da_mission).abs() < 2e-3 * da_mission.abs(),
        "{da_sim} vs {da_mission}"
    );
}

/// The error of the example with its `[orbit]` table replaced by `table` (none when empty).
fn error_with_orbit(table: &str) -> String {
    let text = std::fs::read_to_string("examples/leo_deorbit.toml").unwrap();
    let start = text.find("[orbit]").unwrap();
    let end = text[start..].find("[simulation]").unwrap() + start;
    let text = format!("{}{table}{}", &text[..start], &text[end..]);
    ScenarioFile::parse(&text, "bad.toml")
        .and_then(|f| f.build(std::path::Path::new("examples"), "bad.toml"))
        .unwrap_err()
        .to_string()
}

fn refused(extra: &str, key: &str) {
    let err = error_with_orbit(&format!("[orbit]\n{extra}\n\n"));
    assert!(err.contains(key), "{extra}: {err}");
}

#[test]
fn bad_orbits_are_refused_by_key() {
    let area = "target_drag_area = 1.0";
    refused(
        &format!("altitude = 800e3\neccentricity = -0.1\n{area}"),
        "orbit.eccentricity",
    );
    refused(
        &format!("altitude = 800e3\neccentricity = 1.0\n{area}"),
        "orbit.eccentricity",
    );
    refused(
        &format!("altitude = 800e3\neccentricity = 0.2\n{area}"),
        "inside the Earth",
    );
    refused(&format!("altitude = -10e3\n{area}"), "orbit.altitude");
    refused(
        &format!("semi_major_axis = 6000e3\n{area}"),
        "orbit.semi_major_axis",
    );
    refused(&format!("altitude = nan\n{area}"), "orbit.altitude");
    refused(
        &format!("altitude = 800e3\ninclination_deg = inf\n{area}"),
        "orbit.inclination_deg",
    );
    refused(
        &format!("altitude = 800e3\ninclination_deg = 200\n{area}"),
        "orbit.inclination_deg",
    );
    refused("altitude = 800e3", "target_drag_area");
    refused(area, "orbit.altitude");
    refused(
        &format!("altitude = 800e3\nsemi_major_axis = 7e6\n{area}"),
        "orbit.altitude",
    );
    refused(
        &format!("altitude = 800e3\nthruster_isp = 0\n{area}"),
        "orbit.thruster_isp",
    );
    // A fixed base cannot fall with the orbit.
    let text = std::fs::read_to_string("examples/leo_deorbit.toml")
        .unwrap()
        .replace("root = \"free\"", "root = \"fixed\"");
    let err = ScenarioFile::parse(&text, "bad.toml")
        .and_then(|f| f.build(std::path::Path::new("examples"), "bad.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("chaser.root"), "{err}");
    refused(
        &format!("altitude = 800e3\nrecentre_distance = 0\n{area}"),
        "orbit.recentre_distance",
    );
    // A target held in LVLH needs an orbit.
    let err = error_with_orbit("");
    assert!(
        err.contains("target.attitude") && err.contains("[orbit]"),
        "{err}"
    );
}

fn contact_errors(s: &Scenario) -> (deorbit::sim::Summary, Vec<f64>) {
    let r = simulate(s, |_| {}).unwrap();
    let e = column(&r.trace, "contact_error");
    (r.summary, e)
}

/// After the example's 1.9 hours of flight, the contact error equals a run with a ten times
/// tighter step tolerance, and a run that never moves its origin, to 1e-3 of e_ss; moving the
/// origin keeps the momentum bookkeeping closed.
#[test]
fn hours_of_flight_stay_accurate_and_recentring_changes_nothing() {
    let mut s = leo();
    s.trace = TraceOptions {
        interval: Some(10.0),
        ..TraceOptions::default()
    };
    let e_ss = deorbit::control::ImpedanceDesign::new(s.design)
        .unwrap()
        .e_ss;
    let (base, e0) = contact_errors(&s);
    let mut tight = s.clone();
    let deorbit::sim::Accuracy::Scales(es) = &mut tight.accuracy else {
        panic!("a compiled scenario's accuracy is its error scales");
    };
    es.length /= 10.0;
    es.velocity /= 10.0;
    let (_, e1) = contact_errors(&tight);
    let mut fixed_origin = s.clone();
    fixed_origin.orbit.as_mut().unwrap().recentre_distance = 1e12;
    let (kept, e2) = contact_errors(&fixed_origin);
    let worst = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs() / e_ss)
            .fold(0.0f64, f64::max)
    };
    let (w_tight, w_origin) = (worst(&e0, &e1), worst(&e0, &e2));
    let recentrings = base.orbit.as_ref().unwrap().recentrings;
    println!(
        "1.9 h push: against a 10x tighter tolerance {w_tight:.2e} e_ss, against a fixed origin {w_origin:.2e} e_ss; {recentrings} re-centrings; bookkeeping {:.1e} / {:.1e}",
        base.momentum_bookkeeping_error, kept.momentum_bookkeeping_error
    );
    assert!(
        w_tight < 1e-3 && w_origin < 1e-3,
        "{w_tight:e} {w_origin:e}"
    );
    assert!(recentrings > 10, "{recentrings}");
    assert_eq!(kept.orbit.as_ref().unwrap().recentrings, 0);
    assert!(base.momentum_bookkeeping_error < 1e-9 && kept.momentum_bookkeeping_error < 1e-9);
}

/// At the paper's 0.1 N, the gravity gradient across the stack matters: with it in the
/// controller's models the impact velocity and first undershoot are the planned ones; without
/// it the approach drifts (measured: the impact velocity 4.2 times v_d, the first undershoot
/// 4.3% of e_ss below eq. 57).
#[test]
fn the_controller_needs_the_gravity_gradient_at_small_forces() {
    let text = std::fs::read_to_string("examples/leo_deorbit.toml")
        .unwrap()
        .replace("f_d = 2.02", "f_d = 0.101")
        .replace("duration = 6750.0", "duration = 630.0");
    let build = |text: &str| {
        let mut s = ScenarioFile::parse(text, "small.toml")
            .unwrap()
            .build(std::path::Path::new("examples"), "small.toml")
            .unwrap()
            .into_scenario();
        s.trace = TraceOptions::default();
        s
    };
    let s = build(&text);
    let d = deorbit::control::ImpedanceDesign::new(s.design).unwrap();
    let with = simulate(&s, |_| {}).unwrap().summary;
    let s = build(&text.replace(
        "target_drag_coefficient = 2.2",
        "target_drag_coefficient = 2.2\ncontroller_gravity = false",
    ));
    assert!(s.orbit.as_ref().unwrap().controller_frame.is_none());
    let without = simulate(&s, |_| {}).unwrap().summary;
    let eq57 = d.undershoot().unwrap().0;
    let figures = |r: &deorbit::sim::Summary| {
        (
            r.impact_velocity.unwrap() / d.v_d - 1.0,
            (r.first_undershoot.unwrap().0 - eq57) / d.e_ss,
            (r.steady_state_error.unwrap() - d.e_ss) / d.e_ss,
        )
    };
    let (a, b) = (figures(&with), figures(&without));
    println!(
        "0.1 N in orbit, (impact velocity / v_d - 1, undershoot - eq57 in e_ss, steady - e_ss in e_ss): with gravity {a:.3?}, without {b:.3?}"
    );
    assert!(
        a.0.abs() < 1e-3 && a.1.abs() < 1e-3 && a.2.abs() < 1e-3,
        "{a:?}"
    );
    assert!(b.0 > 0.5 && b.1.abs() > 0.01, "{b:?}");
    assert!(!without.contact_lost);
}
