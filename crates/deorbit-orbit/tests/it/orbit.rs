//! Closed forms and independent computations for the orbit layer.

use deorbit_orbit::{
    Earth, Elements, Goal, KeplerOrbit, Mission, OrbitError, OrbitParam, PushDirection, Schedule,
    Stop, differential_gravity, gravity_gradient_torque, lifetime, lvlh_rotation, point_gravity,
    size_mission,
};
use nalgebra::{Matrix3, Vector3};

const MU: f64 = Earth::WGS84.mu;

fn leo(e: f64) -> Elements {
    Elements {
        a: Earth::WGS84.radius + 800e3,
        e,
        i: 98.6f64.to_radians(),
        raan: 0.7,
        argp: 1.1,
        nu: 0.4,
    }
}

/// Classical RK4 on point gravity, `n` steps of `h`.
fn rk4(mut r: Vector3<f64>, mut v: Vector3<f64>, h: f64, n: usize) -> (Vector3<f64>, Vector3<f64>) {
    let acc = |r: &Vector3<f64>| point_gravity(MU, r);
    for _ in 0..n {
        let (k1r, k1v) = (v, acc(&r));
        let (k2r, k2v) = (v + k1v * (h / 2.0), acc(&(r + k1r * (h / 2.0))));
        let (k3r, k3v) = (v + k2v * (h / 2.0), acc(&(r + k2r * (h / 2.0))));
        let (k4r, k4v) = (v + k3v * h, acc(&(r + k3r * h)));
        r += (k1r + k2r * 2.0 + k3r * 2.0 + k4r) * (h / 6.0);
        v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
    }
    (r, v)
}

#[test]
fn elements_round_trip() {
    for e in [0.0, 1e-3, 0.3, 0.9] {
        let el = leo(e);
        let (r, v) = el.to_state(MU);
        let back = Elements::from_state(&r, &v, MU).unwrap();
        assert!((back.a - el.a).abs() < 1e-6 * el.a, "{e}: a {}", back.a);
        assert!((back.e - el.e).abs() < 1e-12, "{e}: e {}", back.e);
        assert!((back.i - el.i).abs() < 1e-12);
        assert!((back.raan - el.raan).abs() < 1e-12);
        if e > 0.0 {
            assert!((back.argp - el.argp).abs() < 1e-9, "{e}: w {}", back.argp);
            assert!((back.nu - el.nu).abs() < 1e-9, "{e}: nu {}", back.nu);
        } else {
            // Circular: the argument of latitude is what is defined.
            assert!((back.argp + back.nu - el.argp - el.nu).abs() < 1e-9);
        }
    }
}

#[test]
fn kepler_matches_a_numerical_integration_and_repeats_each_period() {
    for e in [0.0, 0.05, 0.7] {
        let el = leo(e);
        let orbit = KeplerOrbit::from_elements(&el, MU).unwrap();
        let (r0, v0) = orbit.epoch_state();
        let t = 0.37 * orbit.period();
        let n = 20_000;
        let (r, v) = rk4(r0, v0, t / n as f64, n);
        let (rk, vk) = orbit.state_at(t);
        assert!((r - rk).norm() < 1e-4, "e {e}: {:.3e} m", (r - rk).norm());
        assert!((v - vk).norm() < 1e-7, "e {e}: {:.3e} m/s", (v - vk).norm());
        let (rp, vp) = orbit.state_at(3.0 * orbit.period());
        assert!((rp - r0).norm() < 1e-6 * r0.norm());
        assert!((vp - v0).norm() < 1e-6 * v0.norm());
        // Backwards in time.
        let (rb, _) = orbit.state_at(-t);
        let (rf, _) = orbit.state_at(orbit.period() - t);
        assert!((rb - rf).norm() < 1e-6 * r0.norm());
    }
}

#[test]
fn differential_gravity_is_the_difference_and_the_gradient() {
    let (r_ref, _) = leo(0.0).to_state(MU);
    // Far: equals the plain difference (which is accurate there).
    let far = Vector3::new(3e5, -1e6, 2e5);
    let plain = point_gravity(MU, &(r_ref + far)) - point_gravity(MU, &r_ref);
    let dg = differential_gravity(MU, &r_ref, &far);
    assert!(
        (dg - plain).norm() < 1e-12 * plain.norm().max(1.0),
        "{:?}",
        dg - plain
    );
    // Near: equals the gravity gradient mu / r^3 (3 r r^T / r^2 - I) rho to second order.
    let rn = r_ref.norm();
    let rhat = r_ref / rn;
    let grad = (rhat * rhat.transpose() * 3.0 - Matrix3::identity()) * (MU / rn.powi(3));
    for rho in [Vector3::new(1.0, 2.0, -0.5), Vector3::new(1e-3, 0.0, 0.0)] {
        let lin = grad * rho;
        let dg = differential_gravity(MU, &r_ref, &rho);
        // The quadratic term is about 3 mu |rho|^2 / r^4 in size.
        let bound = 10.0 * MU * rho.norm_squared() / rn.powi(4) + 1e-15 * lin.norm();
        assert!(
            (dg - lin).norm() <= bound,
            "{:.3e} vs {bound:.3e}",
            (dg - lin).norm()
        );
    }
}

#[test]
fn gravity_gradient_torque_aligns_the_long_axis_with_the_radius() {
    // A rod along x at 45 deg to the radius: the torque turns it towards the radius.
    let r = Vector3::new(7e6, 7e6, 0.0);
    let inertia = Matrix3::from_diagonal(&Vector3::new(1.0, 100.0, 100.0));
    let tau = gravity_gradient_torque(MU, &r, &inertia);
    // 3 mu / r^3 (Iz - Iy ...) sin cos: about z, magnitude 3 mu / |r|^3 * 99 * 0.5.
    let expect = 3.0 * MU / r.norm().powi(3) * 99.0 * 0.5;
    assert!(
        (tau.z - expect).abs() < 1e-12 * expect,
        "{tau:?} vs {expect}"
    );
    assert!(tau.x.abs() + tau.y.abs() < 1e-20);
}

#[test]
fn lvlh_axes() {
    let (r, v) = leo(0.0).to_state(MU);
    let m = lvlh_rotation(&r, &v);
    assert!((m.column(0) - r.normalize()).norm() < 1e-15);
    assert!((m.column(1) - v.normalize()).norm() < 1e-12); // circular: y along v
    assert!((m.transpose() * m - Matrix3::identity()).norm() < 1e-14);
}

#[test]
fn bad_orbits_are_named() {
    let earth = Earth::WGS84;
    let mut el = leo(0.0);
    el.e = 1.0;
    assert!(matches!(
        el.validate(&earth),
        Err(OrbitError::InvalidParameter {
            param: OrbitParam::Eccentricity,
            ..
        })
    ));
    el.e = -0.1;
    assert!(el.validate(&earth).is_err());
    el.e = 0.2; // perigee 7178 * 0.8 = 5742 km: inside
    let err = el.validate(&earth).unwrap_err().to_string();
    assert!(err.contains("inside the Earth"), "{err}");
    el.e = 0.0;
    el.raan = f64::NAN;
    assert!(matches!(
        el.validate(&earth),
        Err(OrbitError::InvalidParameter {
            param: OrbitParam::Raan,
            ..
        })
    ));
}

#[test]
fn lifetime_is_monotonic_in_altitude_and_drag() {
    let earth = Earth::WGS84;
    let b = 2.2 * 1.0 / 100.0;
    let at = |km: f64| lifetime(&earth, earth.radius + km * 1e3, 0.0, b).unwrap();
    let (l300, l500, l800) = (at(300.0), at(500.0), at(800.0));
    assert!(l300.decays && l500.decays);
    assert!(l300.years < l500.years && l500.years < l800.years);
    // A 300 km circular orbit lasts weeks, not years, at B = 0.022 m^2/kg.
    assert!(l300.years < 0.5, "{}", l300.years);
    // Twice the drag, about half the life (exactly half without the step rule's rounding).
    let l500b = lifetime(&earth, earth.radius + 500e3, 0.0, 2.0 * b).unwrap();
    assert!(
        (l500b.years / l500.years - 0.5).abs() < 0.02,
        "{} {}",
        l500b.years,
        l500.years
    );
}

#[test]
fn a_tangential_push_changes_a_as_the_energy_equation_says() {
    // Constant retrograde LVLH force on a circular orbit: da/dt = 2 a^2 f_t / H * (p/r) with
    // e ~ 0: over a short push, the energy change equals the work, -mu/(2a) changes by f v t.
    let earth = Earth::WGS84;
    let el = leo(0.0);
    let m = Mission {
        earth,
        elements: el,
        target_mass: 100.0,
        chaser_mass: 600.0,
        force: 1.0,
        direction: PushDirection::RetrogradeLvlh,
        schedule: Schedule::Continuous,
        goal: Goal::Duration(600.0),
        isp: 220.0,
        ballistic: 0.022,
        max_time: 1e7,
        entry_altitude: 100e3,
    };
    let r = size_mission(&m).unwrap();
    assert!(r.reached);
    assert!((r.push_time - 600.0).abs() < 1e-9);
    assert!((r.delta_v - 6.0).abs() < 1e-12);
    let v = (MU / el.a).sqrt();
    let work = -0.01 * v * 600.0; // f v t, per unit mass (the orbit stays near circular)
    let de = -MU / (2.0 * r.last[0]) + MU / (2.0 * el.a);
    assert!((de / work - 1.0).abs() < 2e-3, "energy {de} vs work {work}");
    assert!((r.propellant - 7.0 * 600.0 / (220.0 * 9.80665)).abs() < 1e-12);
    // An arc per orbit gives a lower perigee for the same push time than a continuous push.
    // (3000 s: half an orbit, against 1000 s arcs.)
    let long = Mission {
        goal: Goal::Duration(3000.0),
        ..m
    };
    let cont = size_mission(&long).unwrap();
    let arc = size_mission(&Mission {
        schedule: Schedule::Arc {
            width: 60f64.to_radians(),
        },
        ..long
    })
    .unwrap();
    assert!(
        arc.last[2] < cont.last[2] - 1e3,
        "{} vs {}",
        arc.last[2],
        cont.last[2]
    );
    // Three 1000 s arcs: two whole orbits and one arc.
    assert!(
        (arc.elapsed - (2.0 * el.period(MU) + 1000.0)).abs() < 0.02 * arc.elapsed,
        "{}",
        arc.elapsed
    );
}

#[test]
fn a_perigee_goal_is_met() {
    let m = Mission {
        earth: Earth::WGS84,
        elements: leo(0.0),
        target_mass: 100.0,
        chaser_mass: 600.0,
        force: 5.0,
        direction: PushDirection::RetrogradeLvlh,
        schedule: Schedule::Arc {
            width: 90f64.to_radians(),
        },
        goal: Goal::PerigeeAltitude(400e3),
        isp: 220.0,
        ballistic: 0.022,
        max_time: 1e6,
        entry_altitude: 100e3,
    };
    let r = size_mission(&m).unwrap();
    assert!(r.reached);
    assert!((r.last[2] - 400e3).abs() < 200.0, "{}", r.last[2]);
    assert!(r.lifetime_after < r.lifetime_before);
    // The impulsive estimate (a burn at apogee): dv = v_c - v_apogee of the 400 x 800 km orbit.
    let ra = Earth::WGS84.radius + 800e3;
    let a2 = Earth::WGS84.radius + 600e3;
    let dv = (MU / ra).sqrt() - (MU * (2.0 / ra - 1.0 / a2)).sqrt();
    // A 90 deg arc loses a few percent against the impulse.
    assert!(
        r.delta_v > dv && r.delta_v < 1.05 * dv,
        "{} vs {dv}",
        r.delta_v
    );
}

/// A push that would take the perigee below the entry altitude stops there, says so, and its
/// figures are those of the orbit at that point: a duration goal longer than the way down, and a
/// perigee goal below the entry altitude, both stop at it; a perigee goal above it is met; a
/// horizon shorter than the push says that instead. Refused: an entry altitude at or above the
/// initial perigee, or negative.
#[test]
fn a_push_stops_when_the_perigee_reaches_the_entry_altitude() {
    let base = Mission {
        earth: Earth::WGS84,
        elements: leo(0.0),
        target_mass: 100.0,
        chaser_mass: 521.0,
        force: 2.0,
        direction: PushDirection::RetrogradeLvlh,
        schedule: Schedule::Continuous,
        goal: Goal::Duration(86_400.0),
        isp: 220.0,
        ballistic: 0.022,
        max_time: 30.0 * 86_400.0,
        entry_altitude: 100e3,
    };
    let r = size_mission(&base).unwrap();
    assert_eq!(r.stop, Stop::Entry);
    assert!(!r.reached);
    assert!((r.last[2] - 100e3).abs() < 100.0, "perigee {}", r.last[2]);
    assert!(
        r.push_time < 86_400.0 && r.push_time > 3600.0,
        "{}",
        r.push_time
    );
    // The same push time as a duration goal reaches that perigee: the stop is where it says.
    let same = size_mission(&Mission {
        goal: Goal::Duration(r.push_time),
        entry_altitude: 0.0,
        ..base
    })
    .unwrap();
    assert_eq!(same.stop, Stop::Goal);
    assert!((same.last[2] - r.last[2]).abs() < 100.0);
    let below = size_mission(&Mission {
        goal: Goal::PerigeeAltitude(50e3),
        ..base
    })
    .unwrap();
    assert_eq!(below.stop, Stop::Entry);
    assert!((below.push_time - r.push_time).abs() < 1e-6 * r.push_time);
    let above = size_mission(&Mission {
        goal: Goal::PerigeeAltitude(300e3),
        ..base
    })
    .unwrap();
    assert_eq!(above.stop, Stop::Goal);
    assert!((above.last[2] - 300e3).abs() < 100.0);
    let short = size_mission(&Mission {
        max_time: 3600.0,
        ..base
    })
    .unwrap();
    assert_eq!(short.stop, Stop::Horizon);
    for entry in [800e3, 900e3, -1.0, f64::NAN] {
        let e = size_mission(&Mission {
            entry_altitude: entry,
            ..base
        })
        .unwrap_err();
        assert!(e.to_string().contains("entry altitude"), "{e}");
    }
}
