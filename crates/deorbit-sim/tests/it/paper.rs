//! The paper's planar example in full multibody simulation against the closed-form theory.

use deorbit_sim::{IntegratorKind, Scenario, Setting, SimError, TraceOptions, simulate};

fn paper() -> Scenario {
    Scenario::paper_planar().unwrap()
}

#[test]
fn contact_error_follows_the_analytic_response_and_impact_is_at_v_d() {
    let mut s = paper();
    s.duration = 104.0;
    s.trace = TraceOptions {
        interval: Some(0.002),
        ..TraceOptions::default()
    };
    let r = simulate(&s, |_| {}).unwrap();
    let sum = &r.summary;
    let d = sum.design;
    let onset = sum.contact_onset_time.unwrap();
    let v0 = sum.impact_velocity.unwrap();
    println!(
        "onset {onset} s, impact velocity {v0:e} (v_d {:e}, rel {:.2e})",
        d.v_d,
        (v0 - d.v_d).abs() / d.v_d
    );
    assert!(
        (v0 - d.v_d).abs() < 1e-3 * d.v_d,
        "impact velocity {v0:e} vs v_d {:e}",
        d.v_d
    );
    let periods = 3.0 * 2.0 * std::f64::consts::PI / d.damped_frequency().unwrap();
    let t = r.trace.column("t").unwrap();
    let e = r.trace.column("contact_error").unwrap();
    let mut worst = 0.0f64;
    let mut n = 0;
    for (ti, ei) in t.iter().zip(&e) {
        if *ti > onset && *ti < onset + periods {
            let analytic = d.contact_error(ti - onset, d.v_d);
            worst = worst.max((ei - analytic).abs() / d.e_ss);
            n += 1;
        }
    }
    println!("worst |e - e_analytic| / e_ss over three periods ({n} samples): {worst:.3e}");
    assert!(n > 1000);
    assert!(worst < 0.01, "{worst}");
    println!(
        "momentum bookkeeping error {:.2e}",
        sum.momentum_bookkeeping_error
    );
    assert!(sum.momentum_bookkeeping_error < 1e-8);
    let (e_u, _) = sum.first_undershoot.unwrap();
    let (e_u57, _) = d.undershoot().unwrap();
    assert!(
        (e_u - e_u57).abs() < 0.01 * d.e_ss,
        "first undershoot {e_u:e} vs (57) {e_u57:e}"
    );
}

#[test]
fn free_space_tracking_error_stays_below_1e_8_m_at_tolerance_1e_10() {
    let mut s = paper();
    s.duration = 100.0;
    s.trace = TraceOptions::default();
    s.integrator = IntegratorKind::Dopri5 {
        rtol: 1e-10,
        atol: 1e-10,
        max_step: 0.5,
    };
    let r = simulate(&s, |_| {}).unwrap();
    println!(
        "max free-space tracking error {:.3e} m in {} steps",
        r.summary.max_free_space_tracking_error, r.summary.steps
    );
    assert!(r.summary.max_free_space_tracking_error < 1e-8);
}

/// First zero crossing of the analytic e(t) after its first maximum.
fn analytic_loss_time(d: &deorbit_control::ImpedanceDesign, v0: f64) -> f64 {
    let (_, t_min) = d.first_minimum(v0).unwrap();
    let (mut lo, mut hi) = (
        t_min - std::f64::consts::PI / d.damped_frequency().unwrap(),
        t_min,
    );
    assert!(d.contact_error(lo, v0) > 0.0 && d.contact_error(hi, v0) < 0.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if d.contact_error(mid, v0) > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    lo
}

#[test]
fn envelope_edges_keep_and_lose_contact_as_predicted() {
    let base = paper();
    let d = deorbit_control::ImpedanceDesign::new(base.design).unwrap();
    let v_max = d.envelope_max().unwrap();
    for (factor, keeps) in [(0.9, true), (1.2, false)] {
        let mut s = base.clone();
        s.duration = 106.0;
        s.trace = TraceOptions::default();
        s.trajectory.impact_velocity = Some(factor * v_max);
        let r = simulate(&s, |_| {}).unwrap();
        let sum = &r.summary;
        assert_eq!(sum.contact_lost, !keeps, "{factor} v_max: {sum:?}");
        if !keeps {
            let onset = sum.contact_onset_time.unwrap();
            let measured = sum.loss_times[0] - onset;
            let analytic = analytic_loss_time(&d, sum.impact_velocity.unwrap());
            println!(
                "1.2 v_max: contact lost {measured:.5} s after onset, analytic {analytic:.5} s"
            );
            assert!((measured - analytic).abs() < 0.01 * analytic);
        } else {
            println!(
                "0.9 v_max: min contact error {:.3e} m",
                sum.min_contact_error.unwrap()
            );
            assert!(sum.min_contact_error.unwrap() > 0.0);
        }
    }
}

#[test]
fn same_inputs_give_bit_identical_traces() {
    let mut s = paper();
    s.duration = 102.0;
    s.trace = TraceOptions {
        interval: Some(0.05),
        ..TraceOptions::default()
    };
    let a = simulate(&s, |_| {}).unwrap();
    let b = simulate(&s, |_| {}).unwrap();
    assert_eq!(a.trace.data.len(), b.trace.data.len());
    assert!(
        a.trace
            .data
            .iter()
            .zip(&b.trace.data)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    assert_eq!(a.final_state, b.final_state);
}

#[test]
fn sharing_the_plants_dynamics_with_the_controller_changes_no_bit() {
    // With no model error the controller computes H, its factor and c in the plant's workspace
    // and the plant reuses them; a controller given its own copy of the same model computes them
    // separately. The runs must agree bit for bit.
    let mut s = paper();
    s.duration = 102.0;
    s.trace = TraceOptions {
        interval: Some(0.05),
        ..TraceOptions::default()
    };
    let shared = simulate(&s, |_| {}).unwrap();
    s.controller.model = Some(s.chaser.clone());
    let own = simulate(&s, |_| {}).unwrap();
    assert!(shared.trace.data.len() > 100);
    assert!(
        shared
            .trace
            .data
            .iter()
            .zip(&own.trace.data)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    assert_eq!(shared.final_state, own.final_state);
}

#[test]
fn rk4_agrees_with_dormand_prince() {
    let mut s = paper();
    s.duration = 103.0;
    s.trace = TraceOptions::default();
    let dp = simulate(&s, |_| {}).unwrap().summary;
    s.integrator = IntegratorKind::Rk4 { dt: 2e-3 };
    let rk = simulate(&s, |_| {}).unwrap().summary;
    let e_ss = dp.design.e_ss;
    let (a, b) = (
        dp.first_undershoot.unwrap().0,
        rk.first_undershoot.unwrap().0,
    );
    println!("first undershoot: DP5 {a:e}, RK4 {b:e}");
    assert!((a - b).abs() < 1e-3 * e_ss);
    // The gap closes at v_d ~ 6e-6 m/s, so an onset-time difference dt is a position difference
    // of v_d dt: 1e-4 s is 6e-10 m.
    let dt = (dp.contact_onset_time.unwrap() - rk.contact_onset_time.unwrap()).abs();
    println!("onset time: DP5 and RK4 differ by {dt:.2e} s");
    assert!(dt < 1e-4);
}

#[test]
fn bad_scenarios_are_typed_errors_naming_the_setting() {
    let key_of = |s: &Scenario| match simulate(s, |_| {}) {
        Err(SimError::Invalid { setting, message }) => {
            println!("{setting}: {message}");
            setting
        }
        other => panic!(
            "expected an invalid key, got {:?}",
            other.map(|r| r.summary.end_time)
        ),
    };
    let mut s = paper();
    s.duration = -1.0;
    assert_eq!(key_of(&s), Setting::Duration);
    let mut s = paper();
    s.controller.delay_periods = 2;
    assert_eq!(key_of(&s), Setting::DelayPeriods);
    let mut s = paper();
    s.controller.period = Some(-1.0);
    assert_eq!(key_of(&s), Setting::ControllerPeriod);
    let mut s = paper();
    s.controller.period = Some(1e-3);
    s.controller.delay_periods = usize::MAX;
    assert_eq!(key_of(&s), Setting::DelayPeriods);
    let mut s = paper();
    s.integrator = IntegratorKind::Rk4 { dt: f64::NAN };
    assert_eq!(key_of(&s), Setting::Dt);
    let mut s = paper();
    s.design.k_e = 0.0;
    assert!(matches!(simulate(&s, |_| {}), Err(SimError::Control(_))));
    let mut s = paper();
    s.q0.pop();
    assert!(matches!(simulate(&s, |_| {}), Err(SimError::Kinematics(_))));
    let mut s = paper();
    s.contact_attitude = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(-1.0, -1.0, 1.0));
    assert_eq!(key_of(&s), Setting::ContactAttitude);
    // A planar scenario keeps the target in the plane.
    let mut s = paper();
    s.target_state.angular_velocity.x = 1e-3;
    assert_eq!(key_of(&s), Setting::TargetAngularVelocity);
    let mut s = paper();
    s.target_state.velocity.z = 1e-3;
    assert_eq!(key_of(&s), Setting::TargetVelocity);
    // NaN would read as "off" for noise and limits (it fails every `x > 0`): each is refused by
    // its key.
    let mut s = paper();
    s.controller.period = Some(1e-3);
    s.controller.noise.force = f64::NAN;
    assert_eq!(key_of(&s), Setting::NoiseForce);
    let mut s = paper();
    s.controller.law.limits.joint_torque = Some(-1.0);
    assert_eq!(key_of(&s), Setting::JointTorqueLimit);
    let mut s = paper();
    s.controller.law.limits.base_force = Some(f64::NAN);
    assert_eq!(key_of(&s), Setting::BaseForceLimit);
    let mut s = paper();
    s.controller.period = Some(200.0);
    assert_eq!(key_of(&s), Setting::ControllerPeriod);
    let mut s = paper();
    s.trajectory.impact_velocity = Some(-1e-6);
    assert_eq!(key_of(&s), Setting::ImpactVelocity);
    let mut s = paper();
    s.controller.law.posture = Some(deorbit_control::PostureControl {
        joint_reference: vec![0.0; 2],
        ..deorbit_control::PostureControl::uniform(3, 1.0, 1.0, 0.0, 0.0)
    });
    assert_eq!(key_of(&s), Setting::PostureJointReference);
}

#[test]
fn a_diverging_run_stops_with_the_time() {
    // A gain so stiff for a coarse fixed step that RK4 blows up.
    let mut s = paper();
    s.design.omega_nf = 200.0;
    // Inside RK4's stability limit for the contact (dt sqrt(k_e / m_t) = 2 < 2.83), so the run
    // starts; the 200 rad/s free-space response then blows up.
    s.integrator = IntegratorKind::Rk4 { dt: 0.2 };
    s.trace = TraceOptions::default();
    match simulate(&s, |_| {}) {
        Err(
            e @ (SimError::NonFinite { .. } | SimError::AtTime { .. } | SimError::Diverged { .. }),
        ) => {
            let time = e.time().unwrap();
            println!(
                "diverged at {time} s: {e} ({:?})",
                std::error::Error::source(&e)
            );
            assert!(time > 0.0 && time < 130.0);
        }
        Err(other) => panic!("expected divergence, got {other}"),
        Ok(r) => panic!("expected divergence, got {:?}", r.summary.end_time),
    }
}

#[test]
fn blend_derivative_choices_both_keep_contact_and_converge() {
    // Frozen weights (default) against the weight-rate terms from the measured force rate. With
    // the sharp default blend (a2 = 1e-6 F_ss) the weights change within a2 / (k_e v_d) ~ 2 us of
    // onset, where w_c_dot ~ 6e5 1/s and the term 2 w_c_dot (x_d,c_dot - x_d,f_dot) kicks the
    // reference. Resolved (kinematics about the base CoM), the kick keeps contact and raises the
    // first minimum by a few 1e-3 e_ss, the same at every tolerance; with the kinematics about the
    // world origin round-off decided the outcome (contact was lost).
    let mut s = paper();
    s.duration = 110.0;
    s.trace = TraceOptions::default();
    let frozen = simulate(&s, |_| {}).unwrap().summary;
    s.controller.law.derivatives = deorbit_control::BlendDerivatives::WithForceRate;
    let rate = simulate(&s, |_| {}).unwrap().summary;
    s.integrator = deorbit_sim::IntegratorKind::Dopri5 {
        rtol: 1e-10,
        atol: 1e-11,
        max_step: 0.5,
    };
    let tight = simulate(&s, |_| {}).unwrap().summary;
    s.integrator = deorbit_sim::IntegratorKind::default();
    let e_ss = frozen.design.e_ss;
    let (uf, ur, ut) = (
        frozen.first_undershoot.unwrap().0,
        rate.first_undershoot.unwrap().0,
        tight.first_undershoot.unwrap().0,
    );
    println!(
        "sharp blend: first undershoot frozen {uf:.5e}, with weight rates {ur:.5e} (rtol 1e-10: {ut:.5e}), differ by {:.2e} e_ss",
        (ur - uf).abs() / e_ss
    );
    assert!(!frozen.contact_lost && !rate.contact_lost && !tight.contact_lost);
    assert!((ur - ut).abs() < 1e-4 * e_ss);
    assert!((ur - uf).abs() < 1e-2 * e_ss);
    let wide = deorbit_control::BlendParams {
        a: 1e-2 * 0.099,
        a2: 1e-2 * 0.099,
    };
    s.controller.blend = wide.into();
    s.controller.law.derivatives = deorbit_control::BlendDerivatives::Frozen;
    let wf = simulate(&s, |_| {}).unwrap().summary;
    s.controller.law.derivatives = deorbit_control::BlendDerivatives::WithForceRate;
    let wr = simulate(&s, |_| {}).unwrap().summary;
    let du = (wf.first_undershoot.unwrap().0 - wr.first_undershoot.unwrap().0).abs() / e_ss;
    println!(
        "wide blend: first undershoot frozen {:.4e}, with weight rates {:.4e} (differ by {du:.2e} e_ss)",
        wf.first_undershoot.unwrap().0,
        wr.first_undershoot.unwrap().0
    );
    assert!(!wf.contact_lost && !wr.contact_lost);
}

#[test]
fn run_until_keeps_the_step_sequence_of_an_uninterrupted_run() {
    let mut s = paper();
    s.trace = TraceOptions::default();
    let whole = simulate(&s, |_| {}).unwrap().summary;
    let mut sim = deorbit_sim::Simulation::new(&s).unwrap();
    for t in [1.0, 50.0, 100.0, 100.5, 129.0] {
        match sim.run_until(t).unwrap() {
            deorbit_sim::RunUntil::Reached { time } => assert!(time >= t && sim.time() == time),
            other => panic!("{other:?}"),
        }
    }
    assert!(matches!(
        sim.run_until(1e9).unwrap(),
        deorbit_sim::RunUntil::Finished { time } if time == 130.0
    ));
    let mut parts = sim.summary();
    parts.wall_time_s = whole.wall_time_s;
    assert_eq!(parts, whole);
    assert!(matches!(sim.step().unwrap(), deorbit_sim::Step::Finished));
}

/// The contact force's rate (from the law, with the contact error's acceleration of the plant)
/// against a central difference of the force along the plant's own motion, for Hunt-Crossley
/// contact on a target pushed off its centre line and turning.
#[test]
fn hunt_crossley_force_rate_matches_a_finite_difference() {
    let mut s = paper();
    s.contact.hunt_crossley = 2e6;
    s.trace = TraceOptions::default();
    let model = deorbit_sim::RunModel::compile(s.clone()).unwrap();
    let mut sim = deorbit_sim::Simulation::new(&model).unwrap();
    sim.run_until(100.3).unwrap();
    assert!(sim.in_contact());
    let state = sim.state().clone();
    let mut plant = deorbit_sim::Plant::new(&model, state.clone());
    let nt = deorbit_sim::Plant::tangent_dim(&s.chaser);
    // Some actuation, held: the identity holds for any command.
    let command: Vec<f64> = (0..s.chaser.nv()).map(|k| 0.3 * (k as f64 + 1.0)).collect();
    let mut rate = vec![0.0; nt];
    plant
        .rate(&vec![0.0; nt], &mut rate, |_, _, _, q| {
            q.copy_from_slice(&command);
            Ok(false)
        })
        .unwrap();
    let cs = *plant.last_contact();
    let law = s.contact;
    let analytic = law.force_rate(cs.error, cs.error_rate, plant.last_error_accel());
    let force_at = |plant: &mut deorbit_sim::Plant, h: f64| {
        let xi: Vec<f64> = rate.iter().map(|r| r * h).collect();
        let mut st = state.clone();
        deorbit_sim::Plant::retract(&s.chaser, &state, &xi, &mut st);
        plant.contact_state(&st).force
    };
    // The contact error is a difference of positions metres from the origin: steps much below
    // 1e-4 s lose digits to that cancellation, larger ones to truncation (O(h^2)).
    let fd_at = |plant: &mut deorbit_sim::Plant, h: f64| {
        (force_at(plant, h) - force_at(plant, -h)) / (2.0 * h)
    };
    let (fd, fd_half) = (fd_at(&mut plant, 2e-4), fd_at(&mut plant, 1e-4));
    // Richardson: the O(h^2) error removed.
    let fd = fd_half + (fd_half - fd) / 3.0;
    let spring_only = law.stiffness * cs.error_rate;
    println!("force rate {analytic:e}, central difference {fd:e}, spring term {spring_only:e}");
    assert!(cs.force > 0.0 && plant.last_error_accel() != 0.0);
    assert!(
        (analytic - fd).abs() < 1e-6 * fd.abs(),
        "{analytic} vs {fd}"
    );
    // The damping term matters here, and its acceleration part too: without e_ddot the rate is
    // off by far more than the tolerance.
    let without_accel = law.force_rate(cs.error, cs.error_rate, 0.0);
    println!("without the error's acceleration: {without_accel:e}");
    assert!((spring_only - fd).abs() > 1e-3 * fd.abs());
    assert!((without_accel - fd).abs() > 1e-3 * fd.abs());
}

#[test]
fn a_step_far_too_large_is_refused_before_the_run() {
    // RK4 with dt = 200 s on the paper example would blow up (a steady-state error of 1e52 m):
    // it is beyond RK4's stability limit for the wrist spring (dt sqrt(k_e / m_t) = 2000 >
    // 2 sqrt 2), so the run is refused naming the step.
    let mut s = paper();
    s.integrator = IntegratorKind::Rk4 { dt: 200.0 };
    s.trace = TraceOptions::default();
    match simulate(&s, |_| {}) {
        Err(SimError::Invalid { setting, message }) => {
            println!("{setting}: {message}");
            assert_eq!(setting, Setting::Dt);
            let message = message.to_string();
            assert!(message.contains("2.8284e-1 s"), "{message}");
        }
        other => panic!(
            "expected a refusal, got {:?}",
            other.map(|r| r.summary.steady_state_error)
        ),
    }
}

#[test]
fn warnings_name_an_impact_far_from_the_plan_or_outside_the_envelope() {
    let mut s = paper();
    s.duration = 102.0;
    s.trace = TraceOptions::default();
    let mut r = simulate(&s, |_| {}).unwrap().summary;
    assert!(r.warnings().is_empty());
    let planned = r.planned_impact_velocity;
    let v_max = r.v_max.unwrap();
    // 9% off the plan: no warning; 11%: one.
    r.impact_velocity = Some(1.09 * planned);
    assert!(r.warnings().is_empty());
    r.impact_velocity = Some(1.11 * planned);
    let w: Vec<String> = r.warnings().iter().map(|m| m.to_string()).collect();
    assert_eq!(w.len(), 1);
    assert!(w[0].contains("11.0% from the planned"), "{w:?}");
    // Beyond v_max: off the plan and outside the envelope.
    r.impact_velocity = Some(1.01 * v_max);
    assert_eq!(r.warnings().len(), 2, "{:?}", r.warnings());
    // A negative (separating) impact velocity is outside too.
    r.impact_velocity = Some(-planned);
    assert!(r.warnings().iter().any(|w| {
        w.to_string()
            .contains("outside the contact-retention envelope")
    }));
}
