//! Coulomb friction at the pad (`contact.friction = "coulomb"`): the stick threshold, a stuck
//! pad under the impedance law, and the momentum bookkeeping with friction on.

use deorbit::contact::{Friction, FrictionMode};
use deorbit::dynamics::DynamicsWorkspace;
use deorbit::kinematics::{ChaserModel, EndEffector};
use deorbit::sim::{ControlReport, Controller, PlanarCase, Scenario, SimError, Simulation};
use nalgebra::Vector3;

/// An end-effector force at the pad, as `Q = J_v^T [F; (l0 n) x F]`: the preload `p` along the normal (+x), which holds
/// the pad's initial compression in equilibrium, plus `f0` at `theta` from the normal towards
/// +y, ramped in over `ramp` seconds, so the pad is loaded without a transient.
struct Lean {
    model: ChaserModel,
    ee: EndEffector,
    dynamics: DynamicsWorkspace,
    p: f64,
    l0: f64,
    f0: f64,
    theta: f64,
    ramp: f64,
}

impl Controller for Lean {
    fn compute(
        &mut self,
        m: &deorbit::control::Measurement<'_>,
        q_act: &mut [f64],
    ) -> Result<ControlReport, SimError> {
        self.dynamics.update_unchecked(&self.model, m.q, m.u);
        let x = (m.t / self.ramp).clamp(0.0, 1.0);
        // A smoother step: its second derivative starts at zero too, so the pad's own inertia
        // never loads it more than the preload does.
        let r = x * x * x * (10.0 + x * (6.0 * x - 15.0));
        let f = Vector3::new(self.theta.cos(), self.theta.sin(), 0.0) * (self.f0 * r)
            + Vector3::x() * self.p;
        q_act.fill(0.0);
        // Applied at the pad, l0 ahead of the end-effector's point along n: a limp arm cannot
        // hold the moment the force would have about the pad from the wrist.
        let moment = (Vector3::x() * self.l0).cross(&f);
        self.dynamics
            .add_ee_wrench(&self.model, &self.ee, &f, &moment, q_act);
        Ok(ControlReport::default())
    }
}

const MU_S: f64 = 0.3;

/// The paper's planar chaser with its pad resting on a target of 1e6 kg (held attitude), a
/// Coulomb face with `mu_s = 0.3`, `mu_k = 0.2`.
fn resting() -> Scenario {
    let case = PlanarCase {
        gap: Some(-1e-7),
        target_mass: 1e6,
        ..PlanarCase::paper()
    };
    let mut s = case.scenario().unwrap();
    s.contact.friction = Some(Friction {
        mu_s: MU_S,
        mu_k: 0.2,
        stiffness: 1e4,
        damping: 200.0,
    });
    s.duration = 45.0;
    s
}

/// Whether the pad slips when leant on at `theta`.
fn slips(theta: f64) -> bool {
    let s = resting();
    let lean = Lean {
        model: s.chaser.clone(),
        ee: s.ee.clone(),
        dynamics: DynamicsWorkspace::new(&s.chaser),
        p: s.contact.stiffness * 1e-7,
        l0: s.contact.natural_length,
        f0: 1.0,
        theta,
        ramp: 40.0,
    };
    let mut sim = Simulation::with_controller(s, Box::new(lean)).unwrap();
    while !sim.is_finished() {
        sim.step().unwrap();
    }
    let f = sim.summary().friction.expect("friction figures");
    println!("theta {:.4} deg: {f:?}", theta.to_degrees());
    assert!(!sim.summary().contact_lost, "the pad stays on the face");
    f.slips > 0
}

/// Much heavier than the chaser, the target takes the leaning force as it is: the pad sticks
/// while `tan(theta) <= mu_s` (the preload, 1e-3 of the force, moves the threshold by about
/// 1e-3). Bisection on theta across `atan(mu_s)`.
#[test]
fn a_leaning_pad_sticks_iff_tan_theta_is_at_most_mu_s() {
    let expected = MU_S.atan();
    let (mut lo, mut hi) = (0.9 * expected, 1.1 * expected);
    assert!(!slips(lo), "sticks at 0.9 atan(mu_s)");
    assert!(slips(hi), "slips at 1.1 atan(mu_s)");
    for _ in 0..7 {
        let mid = 0.5 * (lo + hi);
        if slips(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let threshold = 0.5 * (lo + hi);
    println!(
        "threshold {:.5} deg against atan(mu_s) = {:.5} deg: {:.3e} relative",
        threshold.to_degrees(),
        expected.to_degrees(),
        threshold / expected - 1.0
    );
    assert!((threshold / expected - 1.0).abs() < 0.01);
}

fn planar_file(extra_contact: &str, extra_trajectory: &str, duration: f64) -> Scenario {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let text = std::fs::read_to_string(root.join("paper_planar.toml"))
        .unwrap()
        .replace("k_e = 10000.0", &format!("k_e = 10000.0\n{extra_contact}"))
        .replace(
            "contact_rpy_deg = [0.0, 0.0, 0.0]",
            &format!("contact_rpy_deg = [0.0, 0.0, 0.0]\n{extra_trajectory}"),
        )
        .replace("duration = 130.0", &format!("duration = {duration}"));
    deorbit::scenario::ScenarioFile::parse(&text, "s.toml")
        .unwrap()
        .build(&root, "s.toml")
        .unwrap()
        .into_scenario()
}

/// The paper's push 10 degrees off the normal on a face with `mu_s = 0.5`: stuck for ten
/// minutes. Along the face the law's stiffness `k_d` and the pad's `k_t` share the tangential
/// demand `F_d tan(theta)` (the law cancels the friction's moment about the wrist, so the wrist
/// does not turn), so the stretch settles at `F_d tan(theta) / (k_d + k_t)`; the anchor stays
/// where the pad stuck.
#[test]
fn a_stuck_pad_holds_its_anchor_for_ten_minutes_at_f_t_over_k_t() {
    let s = planar_file(
        "friction = \"coulomb\"\nmu_s = 0.5\nmu_k = 0.4",
        "push_angle_deg = 10.0",
        700.0,
    );
    let law = s.contact.friction.unwrap();
    let d = deorbit::sim::RunModel::compile(s.clone())
        .unwrap()
        .design()
        .params;
    let mut sim = Simulation::new(s).unwrap();
    // The last stuck stretch of the run: where it began, and how far the anchor moved in it.
    let (mut anchor0, mut since, mut drift) = (None, 0.0, 0.0f64);
    while !sim.is_finished() {
        sim.step().unwrap();
        let fa = sim.contact().friction.unwrap();
        if !(sim.in_contact() && fa.mode == FrictionMode::Stuck) {
            anchor0 = None;
            continue;
        }
        let a0 = *anchor0.get_or_insert_with(|| {
            since = sim.time();
            drift = 0.0;
            fa.anchor
        });
        drift = drift.max((fa.anchor - a0).norm());
    }
    let summary = sim.summary();
    let f = summary.friction.unwrap();
    println!("{f:?}; stuck since t = {since:.6} s");
    // The approach's tangential velocity slips the pad as the normal force rises from zero at
    // impact; it sticks once that force has grown, and stays stuck.
    assert!(f.slips <= 1 && f.sticks == f.slips, "{f:?}");
    assert!(700.0 - since > 599.0, "stuck since {since}");
    let fa = sim.contact().friction.unwrap();
    let stretch = fa.place - fa.anchor;
    let expected = d.f_d * 10f64.to_radians().tan() / (d.k_d + law.stiffness);
    let f_t = fa.law.force.norm();
    println!(
        "after {:.0} s stuck: stretch {:e} m (F_d tan / (k_d + k_t) = {expected:e}), f_t / k_t \
         = {:e} m, anchor moved {drift:e} m, peak ratio {:.5} (tan 10 deg = {:.5})",
        f.time_stuck,
        stretch.norm(),
        f_t / law.stiffness,
        f.peak_force_ratio,
        10f64.to_radians().tan()
    );
    // The pad slipped at impact (the normal force rises from zero under the approach's
    // tangential velocity), so its anchor lies up to that slip from the plan's touch point, which
    // moves the law's share by k_d times it.
    let tan = 10f64.to_radians().tan();
    let bound = d.k_d * f.slip_distance / (d.f_d * tan) + 1e-4;
    println!(
        "stretch off the closed form by {:.3e} (bound {bound:.3e})",
        stretch.norm() / expected - 1.0
    );
    assert!((stretch.norm() / expected - 1.0).abs() < bound);
    // Stuck, the offset is the force over the stiffness: the damper's share is the creep.
    assert!((f_t / law.stiffness / stretch.norm() - 1.0).abs() < 1e-6);
    assert!(drift < 1e-3 * expected, "the anchor moved {drift:e} m");
}

/// A tumbling, free target pushed obliquely on a face with friction: the friction force acts at
/// the pad on both bodies, so the momentum bookkeeping closes with no term of its own.
#[test]
fn momentum_closes_with_friction_on_a_tumbling_target() {
    let mut s = planar_file(
        "friction = \"coulomb\"\nmu_s = 0.3\nmu_k = 0.25",
        "push_angle_deg = 15.0",
        160.0,
    );
    s.target.attitude_mode = deorbit::contact::AttitudeMode::Free;
    s.target_state.angular_velocity = Vector3::new(0.0, 0.0, 2e-4);
    s.trace.interval = None;
    let r = deorbit::sim::simulate(&s, |_| {}).unwrap();
    let f = r.summary.friction.unwrap();
    println!(
        "bookkeeping {:e}, contact lost {}, slips {}, peak ratio {:.4}, work {:e} J",
        r.summary.momentum_bookkeeping_error,
        r.summary.contact_lost,
        f.slips,
        f.peak_force_ratio,
        f.work
    );
    assert!(r.summary.contact_made);
    assert!(f.peak_force_ratio > 0.01, "friction carried load");
    assert!(r.summary.momentum_bookkeeping_error < 1e-9);
}

use crate::Limp;

/// Kinetic energy of chaser and target plus the wrist spring's energy.
fn mechanical_energy(
    s: &Scenario,
    dy: &mut DynamicsWorkspace,
    st: &deorbit::sim::PlantState,
    e: f64,
) -> f64 {
    dy.update_unchecked(&s.chaser, &st.q, &st.u);
    dy.compute_mass_matrix(&s.chaser);
    let n = s.chaser.nv();
    let mut chaser = 0.0;
    for i in 0..n {
        for j in 0..n {
            chaser += 0.5 * st.u[i] * dy.h[(i, j)] * st.u[j];
        }
    }
    let t = &st.target;
    let r = t.attitude.to_rotation_matrix();
    let inertia = r.matrix() * s.target.inertia * r.matrix().transpose();
    let target = 0.5 * s.target.mass * t.velocity.norm_squared()
        + 0.5 * t.angular_velocity.dot(&(inertia * t.angular_velocity));
    chaser + target + 0.5 * s.contact.stiffness * e.max(0.0).powi(2)
}

/// A limp pad pressed 1e-4 m into a face that slides under it at 1 cm/s: it slips after 2 ms and
/// keeps slipping while the wrist spring throws it off. Slipping, the tangential force is
/// `mu_k F_n` against the slip; over the contact the mechanical energy changes by exactly the
/// friction's work (the work-energy theorem for both bodies: a friction force applied
/// inconsistently to one of them would show here).
#[test]
fn a_passive_slide_feels_mu_k_f_n_and_loses_exactly_the_friction_work() {
    let case = PlanarCase {
        gap: Some(-1e-4),
        ..PlanarCase::paper()
    };
    let mut s = case.scenario().unwrap();
    s.duration = 0.1;
    s.trace.interval = None;
    s.target_state.velocity = Vector3::new(0.0, 1e-2, 0.0);
    s.contact.friction = Some(Friction {
        mu_s: 0.3,
        mu_k: 0.2,
        stiffness: 1e4,
        damping: 10.0,
    });
    let mut dy = DynamicsWorkspace::new(&s.chaser);
    let mut sim = Simulation::with_controller(s.clone(), Box::new(Limp)).unwrap();
    let e0 = mechanical_energy(&s, &mut dy, sim.state(), sim.contact().error);
    let kinetic0 = 0.5 * s.target.mass * 1e-4;
    let (mut worst_force, mut slipping_steps) = (0.0f64, 0);
    let mut worst_energy = 0.0f64;
    while !sim.is_finished() {
        sim.step().unwrap();
        let c = *sim.contact();
        let fa = c.friction.unwrap();
        if sim.in_contact() && fa.mode == FrictionMode::Slipping && c.force > 0.0 {
            slipping_steps += 1;
            let f = fa.law.force.x;
            worst_force = worst_force.max((f.abs() / (0.2 * c.force) - 1.0).abs());
            assert!(
                f * fa.slip_velocity.x > 0.0,
                "the target is dragged along the slip"
            );
        }
        let st = sim.state();
        let e = mechanical_energy(&s, &mut dy, st, c.error);
        worst_energy = worst_energy.max((e - e0 - st.friction.work).abs() / kinetic0);
    }
    let f = sim.summary().friction.unwrap();
    println!(
        "{slipping_steps} slipping steps: |f_t| / (mu_k F_n) off by {worst_force:.2e}; energy \
         change less the friction work, worst {worst_energy:.2e} of the initial kinetic energy; \
         {f:?}"
    );
    assert!(slipping_steps > 10);
    // Stuck at first, the stretch grows at the sliding speed V until k_t delta + c_t V reaches
    // mu_s F_n: at (mu_s F_n - c_t V) / (k_t V) = 2e-3 s for F_n = k_e 1e-4 = 1 N (it eases a
    // little as the pad is thrown off).
    let t_slip = f.first_slip_time.unwrap();
    assert!((t_slip / 2e-3 - 1.0).abs() < 1e-2, "first slip at {t_slip}");
    assert!(f.work < 0.0);
    assert!(worst_force < 1e-12);
    assert!(worst_energy < 1e-8);
}

/// Friction on, with nothing to grip (`mu_s = mu_k = 0`): the pad, stuck at first, slips at
/// once and slides at the face's speed under it, so it leaves the face's edge when the target
/// has moved half the face's width, as the frictionless pad does (`tests/scenario/face.rs`).
#[test]
fn a_slipping_pad_leaves_a_finite_face_at_the_predicted_time() {
    let case = PlanarCase {
        gap: Some(-1e-7),
        ..PlanarCase::paper()
    };
    let mut s = case.scenario().unwrap();
    s.duration = 0.05;
    s.target_state.velocity = Vector3::new(0.0, 1e-2, 0.0);
    s.target.face = Some(deorbit::contact::Face {
        axes: [1, 2],
        center: [0.0, 0.0],
        half: [2e-4, 0.05],
    });
    s.contact.friction = Some(Friction {
        mu_s: 0.0,
        mu_k: 0.0,
        stiffness: 1e4,
        damping: 10.0,
    });
    let mut sim = Simulation::with_controller(s, Box::new(Limp)).unwrap();
    while !sim.is_finished() {
        sim.step().unwrap();
    }
    let summary = sim.summary();
    let f = summary.friction.unwrap();
    let t = summary.loss_times[0];
    println!("{} ({t:e}); {f:?}", summary.loss_reasons[0]);
    assert_eq!(f.slips, 1);
    assert!(f.first_slip_time.unwrap() < 1e-9, "slips at once");
    assert!((t - 0.02).abs() < 1e-4 * 0.02, "slid off at {t}");
    assert!(summary.loss_reasons[0].starts_with("slid off the face at edge -y"));
}

/// An example file with friction and a push angle added, its run shortened to `duration`.
fn example_with_friction(file: &str, trajectory_key: &str, duration: f64) -> Scenario {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let text = std::fs::read_to_string(root.join(file))
        .unwrap()
        .replace(
            "k_e = 10000.0",
            "k_e = 10000.0\nfriction = \"coulomb\"\nmu_s = 0.5\nmu_k = 0.4",
        )
        .replace(
            trajectory_key,
            &format!("{trajectory_key}\npush_angle_deg = 10.0"),
        );
    let mut s = deorbit::scenario::ScenarioFile::parse(&text, file)
        .unwrap()
        .build(&root, file)
        .unwrap()
        .into_scenario();
    s.duration = duration;
    s.trace.interval = None;
    s
}

/// Friction where the other models meet it: in orbit (the LVLH-held target of the LEO push),
/// under sampled control with a delay, and on the UR5 against a free, turning target (friction
/// in both tangent directions): each keeps contact and closes its momentum bookkeeping.
#[test]
fn friction_runs_in_orbit_under_sampled_control_and_on_a_tumbling_spatial_target() {
    let mut ur5 = example_with_friction(
        "ur5_spatial.toml",
        "contact_rpy_deg = [0.0, 10.0, 15.0]",
        45.0,
    );
    ur5.target.attitude_mode = deorbit::contact::AttitudeMode::Free;
    ur5.target_state.angular_velocity = Vector3::new(1e-4, -2e-4, 1.5e-4);
    let cases = [
        (
            "leo_deorbit",
            example_with_friction(
                "leo_deorbit.toml",
                "contact_rpy_deg = [0.0, 0.0, -90.0]",
                60.0,
            ),
        ),
        (
            "sampled_control",
            example_with_friction("sampled_control.toml", "duration = 100.0", 115.0),
        ),
        ("ur5 tumbling", ur5),
    ];
    for (name, s) in cases {
        let r = deorbit::sim::simulate(&s, |_| {}).unwrap();
        let f = r.summary.friction.unwrap();
        println!(
            "{name}: bookkeeping {:.2e}, contact lost {}, {f:?}",
            r.summary.momentum_bookkeeping_error, r.summary.contact_lost
        );
        assert!(r.summary.contact_made && !r.summary.contact_lost, "{name}");
        assert!(f.time_stuck > 1.0, "{name}: stuck after the impact");
        assert!(r.summary.momentum_bookkeeping_error < 1e-9, "{name}");
    }
}

/// Under sampled control the stuck pad is a loop of its own: its spring acts within each hold
/// while the law answers the force measured periods before. The assessment at onset
/// (`SampledLoop::tangential`, with the pad's spring and damper over the reduced mass along the
/// face) says when it is unstable, and then the pad chatters, stick-slip, where it otherwise
/// stays stuck: the sampled example at a 10 ms period with its 5-period delay, `c_t = 100`.
#[test]
fn an_unstable_stuck_loop_is_predicted_and_the_pad_chatters() {
    let run = |k_t: f64| {
        let mut s = example_with_friction("sampled_control.toml", "duration = 100.0", 115.0);
        s.controller.period = Some(0.01);
        let f = s.contact.friction.as_mut().unwrap();
        f.stiffness = k_t;
        f.damping = 100.0;
        let r = deorbit::sim::simulate(&s, |_| {}).unwrap();
        let tangential = r.summary.sampled_loop.unwrap().tangential.unwrap();
        let warned =
            r.summary.warnings().iter().any(|w| {
                deorbit::scenario::render(w).contains("stuck pad's tangential loop unstable")
            });
        (
            tangential.radius.unwrap(),
            warned,
            r.summary.friction.unwrap(),
        )
    };
    let (stable, quiet, stuck) = run(1e4);
    let (unstable, warned, chatter) = run(1e5);
    println!("k_t 1e4: radius {stable:.4}, {stuck:?}\nk_t 1e5: radius {unstable:.4}, {chatter:?}");
    assert!(stable < 1.0 && !quiet);
    assert!(stuck.slips <= 1 && stuck.time_slipping < 0.1);
    assert!(unstable > 1.0 && warned);
    assert!(chatter.slips > 100 && chatter.time_slipping > 1.0);
}

/// The friction keys' errors name the key that is wrong.
#[test]
fn friction_keys_are_checked_by_name() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let text = std::fs::read_to_string(root.join("paper_planar.toml")).unwrap();
    let key_of = |extra: &str| {
        let t = text.replace("k_e = 10000.0", &format!("k_e = 10000.0\n{extra}"));
        let r = deorbit::scenario::ScenarioFile::parse(&t, "s.toml")
            .and_then(|f| f.build(&root, "s.toml"));
        match r {
            Err(deorbit::scenario::ScenarioError::Invalid { key, message, .. }) => {
                println!("{extra:?} -> {key}: {message}");
                key
            }
            Err(e) => format!("other: {e}"),
            Ok(_) => "accepted".into(),
        }
    };
    assert_eq!(
        key_of("mu_s = 0.3"),
        "accepted",
        "a coefficient implies Coulomb"
    );
    assert_eq!(key_of("friction = \"coulomb\""), "contact.mu_s");
    assert_eq!(key_of("friction = \"none\"\nmu_k = 0.2"), "contact.mu_k");
    assert_eq!(key_of("mu_s = 0.2\nmu_k = 0.3"), "contact.mu_s");
    assert_eq!(key_of("mu_s = 0.2\nmu_k = -0.1"), "contact.mu_k");
    assert_eq!(key_of("mu_s = 0.2\nk_t = 0.0"), "contact.k_t");
    assert_eq!(key_of("mu_s = 0.2\nc_t = -1.0"), "contact.c_t");
    assert!(key_of("friction = \"sticky\"").contains("friction"));
    // Absurd but finite: the stuck pad's spring or damper would need more steps than the
    // budget, refused before the run (the message names contact.k_t and contact.c_t).
    for extreme in ["mu_s = 0.2\nk_t = 1e300", "mu_s = 0.2\nc_t = 1e300"] {
        assert_eq!(key_of(extreme), "simulation.max_steps");
    }
}

/// The design's prediction of what the push asks (`ImpedanceDesign::friction_demand`) against
/// the run: the paper's push 10 degrees off the normal on a pad that grips (mu = 10, so it
/// stays stuck after touching down): the steady ratio at the end, and the peak where the
/// normal force dips at the first undershoot (eq. 57), read from the trace around it.
#[test]
fn the_predicted_friction_demand_is_what_the_stuck_pad_carries() {
    let mut s = planar_file("mu_s = 10.0\nmu_k = 10.0", "push_angle_deg = 10.0", 160.0);
    s.trace.interval = Some(0.002);
    let model = deorbit::sim::RunModel::compile(s.clone()).unwrap();
    let demand = model.friction_demand().unwrap();
    let (_, t_u) = model.design().undershoot().unwrap();
    let r = deorbit::sim::simulate(&s, |_| {}).unwrap();
    let onset = r.summary.contact_onset_time.unwrap();
    let col = |n: &str| r.trace.column(n).unwrap();
    let (t, f_n, f_t) = (col("t"), col("f_ext"), col("friction_t1"));
    let ratio = |k: usize| f_t[k].abs() / f_n[k];
    let peak = (0..t.len())
        .filter(|&k| t[k] > onset + 0.5 * t_u && t[k] < onset + 1.5 * t_u)
        .map(ratio)
        .fold(0.0, f64::max);
    let end = ratio(t.len() - 1);
    let f = r.summary.friction.unwrap();
    println!(
        "steady: predicted {:.5}, at the end {end:.5}; at the first undershoot: predicted {:.5} \
         (normal force {:.4} of F_ss), simulated {peak:.5}; {f:?}",
        demand.steady,
        demand.peak(),
        demand.normal_dip
    );
    assert_eq!(f.demand_peak, demand.peak());
    assert!((end / demand.steady - 1.0).abs() < 1e-3);
    // The tangential force is settled to a few per cent by the undershoot (its mode decays in
    // 1 / (zeta_t omega_t) = 0.28 s against t_u = 1.03 s), not exactly: 10% covers it.
    assert!((peak / demand.peak() - 1.0).abs() < 0.1);
}
