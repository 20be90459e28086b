//! Sampled control, delay, noise, model errors, actuator limits and a drifting target.

use deorbit_sim::{NoiseOptions, Scenario, TraceOptions, simulate};
use nalgebra::Vector3;

/// A value an observer (or a sensor model) and its test both hold: the engine's extensions are
/// `Send`, so it is shared through a mutex.
#[derive(Clone, Debug)]
struct Shared<T>(std::sync::Arc<std::sync::Mutex<T>>);

impl<T: Copy> Shared<T> {
    fn new(v: T) -> Self {
        Self(std::sync::Arc::new(std::sync::Mutex::new(v)))
    }
    fn get(&self) -> T {
        *self.0.lock().unwrap()
    }
    fn set(&self, v: T) {
        *self.0.lock().unwrap() = v;
    }
}

fn short() -> Scenario {
    let mut s = Scenario::paper_planar().unwrap();
    s.duration = 106.0;
    s.trace = TraceOptions::default();
    s
}

#[test]
fn sampled_control_with_zero_order_hold_keeps_contact() {
    let mut s = short();
    s.controller.period = Some(1e-3);
    let r = simulate(&s, |_| {}).unwrap().summary;
    let d = r.design;
    let (e_u, _) = r.first_undershoot.unwrap();
    println!(
        "1 kHz ZOH: impact {:.4e} (v_d {:.4e}), first undershoot {:.4e} (eq. 57 {:.4e})",
        r.impact_velocity.unwrap(),
        d.v_d,
        e_u,
        d.undershoot().unwrap().0
    );
    assert!(!r.contact_lost && r.contact_made);
    assert!((e_u - d.undershoot().unwrap().0).abs() < 0.05 * d.e_ss);
}

#[test]
fn measurement_delay_is_applied_and_a_long_one_deepens_the_undershoot() {
    let mut s = short();
    s.controller.period = Some(1e-3);
    let none = simulate(&s, |_| {}).unwrap().summary;
    s.controller.delay_periods = 5;
    let small = simulate(&s, |_| {}).unwrap().summary;
    s.controller.delay_periods = 100;
    let large = simulate(&s, |_| {}).unwrap().summary;
    let m = |r: &deorbit_sim::Summary| r.min_contact_error.unwrap();
    println!(
        "min contact error: no delay {:.3e}, 5 ms {:.3e}, 100 ms {:.3e}",
        m(&none),
        m(&small),
        m(&large)
    );
    assert!(!small.contact_lost, "5 ms of delay is tolerated");
    // The delay is really applied: a long one deepens the undershoot (a short one shifts the
    // impact velocity and can even raise the minimum).
    assert!(m(&large) < 0.5 * m(&none));
    assert_ne!(m(&small), m(&none));
}

#[test]
fn noise_is_seeded_and_deterministic() {
    let mut s = short();
    s.controller.period = Some(1e-3);
    // Pose and twist noise only: force noise enters the blend (44) in free space, where even 1% of
    // a2 moves x_d by 1% of the remaining approach distance (the robustness campaign measures it).
    s.controller.noise = NoiseOptions {
        position: 1e-9,
        velocity: 1e-10,
        seed: 7,
        ..NoiseOptions::default()
    };
    let a = simulate(&s, |_| {}).unwrap();
    let b = simulate(&s, |_| {}).unwrap();
    assert_eq!(a.final_state, b.final_state);
    s.controller.noise.seed = 8;
    let c = simulate(&s, |_| {}).unwrap();
    assert_ne!(
        a.final_state, c.final_state,
        "another seed gives another run"
    );
    assert!(!a.summary.contact_lost);
}

#[test]
fn controller_model_errors_and_mass_estimate_are_used() {
    let mut s = short();
    let wrong = s
        .chaser
        .with_inertias(|_, b| {
            deorbit_kinematics::RigidInertia::new(b.mass * 1.1, b.com, b.inertia * 0.9)
        })
        .unwrap();
    s.controller.model = Some(wrong);
    s.controller.target_mass_estimate = Some(150.0);
    let r = simulate(&s, |_| {}).unwrap().summary;
    let exact = simulate(short(), |_| {}).unwrap().summary;
    println!(
        "model errors: first undershoot {:.4e} vs exact model {:.4e}",
        r.first_undershoot.unwrap().0,
        exact.first_undershoot.unwrap().0
    );
    assert_ne!(r.first_undershoot, exact.first_undershoot);
    assert!(r.contact_made);
}

#[test]
fn actuator_limits_clip_and_are_reported() {
    let mut s = short();
    // The unlimited run peaks at 0.62 N m on joint 1 just after onset.
    s.controller.law.limits.joint_torque = Some(0.5);
    let r = simulate(&s, |_| {}).unwrap().summary;
    assert!(r.saturated);
    assert!(
        r.peak_joint_torques.iter().all(|t| *t <= 0.5 + 1e-15),
        "{:?}",
        r.peak_joint_torques
    );
    let free = simulate(short(), |_| {}).unwrap().summary;
    assert!(!free.saturated);
}

#[test]
fn a_drifting_target_is_met_at_v_d_relative_to_it() {
    let mut s = short();
    s.target_state.velocity = Vector3::new(2e-3, -1e-3, 0.0);
    let r = simulate(&s, |_| {}).unwrap().summary;
    let d = r.design;
    let v = r.impact_velocity.unwrap();
    println!(
        "drifting target: relative impact velocity {v:.4e} (v_d {:.4e})",
        d.v_d
    );
    assert!(!r.contact_lost);
    assert!((v - d.v_d).abs() < 1e-2 * d.v_d);
}

#[test]
fn a_drifting_rotating_free_target_is_met_on_its_turned_face() {
    // The paper's example with a free target drifting at ~1 mm/s and turning at 0.1 deg/s: the
    // face turns by 10 deg during the 100 s approach, the contact point is 0.1 m off the line
    // through the CoM.
    let mut s = Scenario::paper_planar().unwrap();
    s.duration = 112.0;
    s.trace = TraceOptions::default();
    s.target.attitude_mode = deorbit_contact::AttitudeMode::Free;
    s.target.contact_point = Vector3::new(-0.5, 0.1, 0.0);
    s.target_state.velocity = Vector3::new(1e-3, -5e-4, 0.0);
    s.target_state.angular_velocity = Vector3::new(0.0, 0.0, 0.1f64.to_radians());
    let r = simulate(&s, |_| {}).unwrap().summary;
    let d = r.design;
    let v = r.impact_velocity.unwrap();
    let (e_u, _) = r.first_undershoot.unwrap();
    println!(
        "rotating target: onset {:.4} s, relative impact velocity {v:.4e} (v_d {:.4e}), first undershoot {e_u:.4e} (eq. 57 {:.4e}), attitude disturbance {:.2e} rad",
        r.contact_onset_time.unwrap(),
        d.v_d,
        d.undershoot().unwrap().0,
        r.target_attitude_disturbance
    );
    assert!(r.contact_made && !r.contact_lost);
    assert!((r.contact_onset_time.unwrap() - 100.0).abs() < 1e-3);
    assert!((v - d.v_d).abs() < 1e-3 * d.v_d);
    assert!((e_u - d.undershoot().unwrap().0).abs() < 1e-3 * d.e_ss);
    assert!(r.max_free_space_tracking_error < 1e-8);
}

#[test]
fn a_force_deadband_is_the_remedy_for_sensor_noise() {
    // Noise at 1e-5 of (F_d, e_ss, v_d): sigma_F = 1e-6 N is ten times the blend parameter a2, so
    // in free space the blend moves x_d by a sizeable fraction of the remaining approach.
    let noisy = |deadband: f64| {
        let mut s = Scenario::paper_planar().unwrap();
        s.trace = TraceOptions::default();
        s.duration = 106.0;
        s.limits.stop_at_first_loss = true;
        s.controller.period = Some(1e-3);
        s.controller.noise = NoiseOptions {
            force: 1e-6,
            position: 1e-10,
            velocity: 6e-11,
            seed: 3,
            ..NoiseOptions::default()
        };
        s.controller.law.force_deadband = deadband;
        simulate(&s, |_| {}).unwrap().summary
    };
    let without = noisy(0.0);
    let with = noisy(6e-6);
    println!(
        "noise 1e-5: without deadband lost = {}, with a 6 sigma deadband lost = {} (min error {:?}, impact {:?})",
        without.contact_lost, with.contact_lost, with.min_contact_error, with.impact_velocity
    );
    assert!(without.contact_lost);
    assert!(!with.contact_lost && with.contact_made);
}

/// A sensor model of one's own: a constant force bias, counted per sample.
struct Biased {
    samples: Shared<usize>,
}

impl deorbit_sim::sensing::NoiseModel for Biased {
    fn perturb(
        &mut self,
        s: &mut deorbit_sim::sensing::Sample,
        _space: deorbit_kinematics::TaskSpace,
    ) {
        self.samples.set(self.samples.get() + 1);
        s.contact.force += 1e-3;
    }
}

#[test]
fn a_users_sensor_model_sees_every_sample() {
    let mut s = deorbit_sim::Scenario::paper_planar().unwrap();
    s.trace.interval = None;
    s.controller.period = Some(0.01);
    s.duration = 2.0;
    let samples = Shared::new(0);
    let mut sim = deorbit_sim::Simulation::new(&s).unwrap();
    assert!(sim.set_noise_model(Box::new(Biased {
        samples: samples.clone()
    })));
    sim.run_until(1e9).unwrap();
    // One sample every period from t = 0 to the last one before 2 s.
    assert_eq!(samples.get(), 200);
    // Under continuous control there are no samples to perturb.
    let mut c = deorbit_sim::Scenario::paper_planar().unwrap();
    c.trace.interval = None;
    let mut sim = deorbit_sim::Simulation::new(&c).unwrap();
    assert!(!sim.set_noise_model(Box::new(deorbit_sim::sensing::Noiseless)));
}

/// An observer of one's own: the largest contact force at step ends and the step count.
struct PeakForce {
    steps: Shared<usize>,
    peak: Shared<f64>,
}

impl deorbit_sim::Observer for PeakForce {
    fn on_step(&mut self, s: &mut deorbit_sim::StepView<'_>) -> Result<(), deorbit_sim::SimError> {
        self.steps.set(self.steps.get() + 1);
        // The dense output is there too: the force half-way through the step.
        let mid = s.dense.contact_at(0.5 * (s.t0 + s.t1)).force;
        self.peak
            .set(self.peak.get().max(s.end_contact.force).max(mid));
        Ok(())
    }
}

#[test]
fn a_users_observer_sees_every_accepted_step() {
    let mut s = deorbit_sim::Scenario::paper_planar().unwrap();
    s.trace.interval = None;
    let (steps, peak) = (Shared::new(0), Shared::new(0.0));
    let mut sim = deorbit_sim::Simulation::new(&s).unwrap();
    sim.add_observer(Box::new(PeakForce {
        steps: steps.clone(),
        peak: peak.clone(),
    }));
    sim.run_until(1e9).unwrap();
    let summary = sim.summary();
    assert_eq!(steps.get(), summary.steps);
    // The first force peak of the contact oscillation, closed form from (51) at v0 = v_d:
    // k_e e_ss (1 + exp(-zeta_c pi / sqrt(1 - zeta_c^2))).
    let d = summary.design;
    let z = d.zeta_c;
    let expected =
        d.params.k_e * d.e_ss * (1.0 + (-z * std::f64::consts::PI / (1.0 - z * z).sqrt()).exp());
    println!("peak force {:e}, closed form {expected:e}", peak.get());
    assert!(
        // Measured 1.5e-3 above the closed form (the multibody response, sampled at step ends
        // and mid-steps).
        (peak.get() - expected).abs() < 3e-3 * expected,
        "{} vs {expected}",
        peak.get()
    );
}

#[test]
fn a_trace_sink_with_a_bad_interval_is_refused() {
    let mut s = deorbit_sim::Scenario::paper_planar().unwrap();
    s.trace.interval = None;
    let mut sim = deorbit_sim::Simulation::new(&s).unwrap();
    for bad in [0.0, -1.0, f64::NAN] {
        match sim.set_trace_sink(bad, Box::new(deorbit_sim::Trace::default())) {
            Err(deorbit_sim::SimError::Invalid { setting, .. }) => {
                assert_eq!(setting, deorbit_sim::Setting::TraceInterval)
            }
            other => panic!("{bad}: {other:?}"),
        }
    }
    // 130 s at 1 ns is 1.3e11 rows, over the default budget of 1e7.
    assert!(matches!(
        sim.set_trace_sink(1e-9, Box::new(deorbit_sim::Trace::default())),
        Err(deorbit_sim::SimError::TooLarge { .. })
    ));
}

#[test]
fn an_error_names_its_settings_by_the_callers_names() {
    let mut s = deorbit_sim::Scenario::paper_planar().unwrap();
    s.trace.interval = None;
    s.limits.max_steps = Some(300);
    let e = deorbit_sim::simulate(&s, |_| {}).unwrap_err();
    // By their places in `Scenario`, and by a caller's own names (a file's keys, say).
    let text = e.to_string();
    assert!(
        text.contains("its budget (scenario.limits.max_steps)"),
        "{text}"
    );
    assert!(text.contains("shorten scenario.duration"), "{text}");
    let named = e.explain(&|s| format!("<{s:?}>").into());
    assert!(named.contains("its budget (<MaxSteps>)"), "{named}");
    assert!(named.contains("shorten <Duration>"), "{named}");
    let invalid = deorbit_sim::SimError::invalid(
        deorbit_sim::Setting::DelayPeriods,
        deorbit_sim::message!["needs ", deorbit_sim::Setting::ControllerPeriod],
    );
    assert_eq!(
        invalid.explain(&|s| format!("<{s:?}>").into()),
        "<DelayPeriods>: needs <ControllerPeriod>"
    );
    assert_eq!(
        invalid.to_string(),
        "scenario.controller.delay_periods: needs scenario.controller.period"
    );
}

#[test]
fn each_trace_column_holds_what_its_declaration_says() {
    use deorbit_kinematics::RootJoint;
    use deorbit_sim::{Column, Simulation, column};
    let mut s = deorbit_sim::Scenario::paper_planar().unwrap();
    s.trace.interval = Some(1.0);
    s.duration = 3.0;
    let r = simulate(&s, |_| {}).unwrap();
    // The same run stepped to its end: the last row (t = 3 s) is its end state.
    let mut sim = Simulation::new(&s).unwrap();
    while !sim.is_finished() {
        sim.step().unwrap();
    }
    assert_eq!(sim.time(), 3.0);
    let last = |name: &str| *r.trace.column(name).unwrap().last().unwrap();
    let check = |c: Column, want: f64| {
        let got = last(c.name);
        assert!(
            (got - want).abs() <= 1e-9 * (1.0 + want.abs()),
            "{}: {got} vs {want}",
            c.name
        )
    };
    let axes = |cols: [Column; 3], v: nalgebra::Vector3<f64>| {
        cols.into_iter()
            .zip(v.iter())
            .for_each(|(c, x)| check(c, *x))
    };
    let (c, st) = (*sim.contact(), sim.state().clone());
    check(column::T, 3.0);
    check(column::CONTACT_ERROR, c.error);
    check(column::CONTACT_ERROR_RATE, c.error_rate);
    check(column::F_EXT, c.force);
    check(column::IN_CONTACT, f64::from(u8::from(c.error > 0.0)));
    check(
        column::EE_VELOCITY_N,
        c.normal.dot(&c.ee_twist.fixed_rows::<3>(0)),
    );
    check(
        column::TARGET_VELOCITY_N,
        c.normal.dot(&c.target_point_velocity),
    );
    axes([column::EE_X, column::EE_Y, column::EE_Z], c.ee_position);
    axes(
        [column::TARGET_X, column::TARGET_Y, column::TARGET_Z],
        st.target.position,
    );
    let (cmd, report) = sim.command();
    check(column::F_DES, report.f_des);
    check(column::TRACKING_ERROR, report.tracking_error);
    check(column::W_C, report.w_c);
    check(column::W_CONDITION, report.condition);
    let root = RootJoint::Planar;
    for (i, v) in cmd[root.base_dofs()..].iter().enumerate() {
        let got = last(&column::tau(i + 1));
        assert!(
            (got - v).abs() <= 1e-9 * (1.0 + v.abs()),
            "tau_{}: {got} vs {v}",
            i + 1
        );
    }
    let (bf, bt) = root.base_wrench(cmd);
    axes(
        [
            column::BASE_FORCE_X,
            column::BASE_FORCE_Y,
            column::BASE_FORCE_Z,
        ],
        bf,
    );
    axes(
        [
            column::BASE_TORQUE_X,
            column::BASE_TORQUE_Y,
            column::BASE_TORQUE_Z,
        ],
        bt,
    );
}

#[test]
fn an_observer_writes_its_figures_into_the_summary_after_the_built_ins() {
    use deorbit_sim::{Observer, RunEnd, SimError, Simulation, StepView, Summary};
    struct Count {
        steps: usize,
        saw: Shared<Option<f64>>,
    }
    impl Observer for Count {
        fn on_step(&mut self, _: &mut StepView<'_>) -> Result<(), SimError> {
            self.steps += 1;
            Ok(())
        }
        fn summarize(&self, end: &RunEnd<'_>, summary: &mut Summary) {
            assert_eq!(self.steps, summary.steps);
            assert_eq!(end.t, summary.end_time);
            // The built-in undershoot observer has written its figure already.
            self.saw.set(summary.first_undershoot.map(|u| u.0));
            summary.orbit_error = Some(format!("{} steps counted", self.steps));
        }
    }
    let mut s = deorbit_sim::Scenario::paper_planar().unwrap();
    s.trace.interval = None;
    s.duration = 110.0;
    let saw = Shared::new(None);
    let mut sim = Simulation::new(&s).unwrap();
    sim.add_observer(Box::new(Count {
        steps: 0,
        saw: saw.clone(),
    }));
    while !sim.is_finished() {
        sim.step().unwrap();
    }
    let summary = sim.summary();
    assert!(summary.first_undershoot.is_some());
    assert_eq!(saw.get(), summary.first_undershoot.map(|u| u.0));
    assert_eq!(
        summary.orbit_error,
        Some(format!("{} steps counted", summary.steps))
    );
    // The same run without the observer has the same figures.
    let plain = simulate(&s, |_| {}).unwrap().summary;
    assert_eq!(plain.first_undershoot, summary.first_undershoot);
    assert_eq!(plain.steady_state_error, summary.steady_state_error);
}

/// A controller whose command is `value` from `from` seconds on (zeros before).
struct Returns {
    value: f64,
    from: f64,
}

impl deorbit_sim::Controller for Returns {
    fn compute(
        &mut self,
        m: &deorbit_control::Measurement<'_>,
        q_act: &mut [f64],
    ) -> Result<deorbit_sim::ControlReport, deorbit_sim::SimError> {
        q_act.fill(if m.t >= self.from { self.value } else { 0.0 });
        Ok(deorbit_sim::ControlReport::default())
    }
}

#[test]
fn a_non_finite_command_names_the_controller_and_the_run_keeps_its_error() {
    let mut s = short();
    s.controller.period = Some(0.1);
    for value in [f64::NAN, f64::INFINITY] {
        let ctl = Returns { value, from: 0.25 };
        let mut sim = deorbit_sim::Simulation::with_controller(&s, Box::new(ctl)).unwrap();
        let first = sim.run_until(10.0).unwrap_err();
        let text = first.explain(&|s| s.to_string().into());
        println!("{text}");
        assert!(
            text.contains("the controller's command is not finite"),
            "{text}"
        );
        assert!(text.contains("t = 0.3"), "{text}");
        // The run stays where it failed: the same error again, and no step taken.
        let steps = sim.steps();
        for _ in 0..3 {
            assert_eq!(sim.step().unwrap_err(), first);
        }
        assert_eq!(sim.steps(), steps);
        assert!(sim.summary().end_time.is_finite());
    }
}

/// The sampled loop's bound (`docs/sampled-control.md`) against the simulation on both sides
/// of it. With a desired inertia below the contact's reduced mass (k_d = 4 N/m: m_d = 11.1 kg;
/// zeta_f = 10 for zeta_c = 0.2) the held command over-compensates the contact force it
/// measured, and the contact phase is stable only below a period the run computes at contact
/// onset, from the end-effector's mass there (66.5 kg; 18.2 kg at q0, the set-up estimate).
/// - Below it the run keeps contact at the designed force, and the contact error's decay per
///   period (fitted to the trace at the samples) is the predicted spectral radius.
/// - Above it, warned in the summary, contact is lost and the steady force is off.
#[test]
fn the_sampled_loop_bound_holds_on_both_sides() {
    let soft = |period: f64| {
        let mut s = short();
        s.design.k_d = 4.0;
        s.design.zeta_f = 10.0;
        s.duration = 125.0;
        s.controller.period = Some(period);
        s.trace = TraceOptions {
            interval: Some(period),
            configuration: false,
        };
        s
    };
    let set_up = *deorbit_sim::RunModel::compile(soft(0.001))
        .unwrap()
        .sampled_loop()
        .unwrap();
    let first = simulate(soft(0.001), |_| {}).unwrap().summary;
    let l = first.sampled_loop.unwrap();
    let bound = l.contact.stable_below.unwrap();
    println!(
        "m_e = {:.3} kg at q0, {:.3} kg at onset {:?}: contact stable below {bound:.5} s \
         (estimated at q0: {:?}), free space below {:?} s",
        set_up.effective_mass,
        l.effective_mass,
        l.at_onset,
        set_up.contact.stable_below,
        l.free.stable_below
    );
    assert!(l.at_onset.is_some() && set_up.at_onset.is_none());
    assert!((set_up.effective_mass - 18.23).abs() < 0.01);
    assert!(
        (l.effective_mass - 66.5).abs() < 0.5,
        "{}",
        l.effective_mass
    );
    for (factor, stable) in [(0.5, true), (0.8, true), (1.25, false)] {
        let s = soft(factor * bound);
        let r = simulate(&s, |_| {}).unwrap();
        let sum = &r.summary;
        let l = sum.sampled_loop.unwrap();
        let predicted = l.contact.radius.unwrap();
        let warnings: Vec<String> = sum.warnings().iter().map(|m| m.to_string()).collect();
        let designed = sum.design.steady_force();
        let force = sum.steady_state_force.unwrap();
        println!(
            "T = {factor} x bound: radius {predicted:.4}, {} losses, force {force:.4e} of \
             {designed:.4e}, warnings {warnings:?}",
            sum.contact_losses
        );
        assert!(sum.contact_made);
        assert!(!l.free.unstable());
        if stable {
            assert!(!sum.contact_lost && warnings.is_empty(), "{warnings:?}");
            assert!(
                (force - designed).abs() < 1e-3 * designed,
                "{force} of {designed}"
            );
            let measured = measured_radius(&r.trace, sum);
            println!("  measured radius {measured:.6} (predicted {predicted:.6})");
            assert!(
                (measured - predicted).abs() < 1e-4,
                "{measured} against {predicted}"
            );
        } else {
            assert!(predicted > 1.0 && sum.contact_lost);
            assert!(warnings[0].contains("sampled impedance loop unstable in contact"));
            assert!(warnings[0].contains("at contact onset"));
            assert!((force - designed).abs() > 0.1 * designed, "{force}");
        }
    }
}

/// The contact error's decay per control period, from the trace rows at the samples (the trace
/// interval is the period): the largest root of the second-order recursion
/// `d_{k+2} = alpha d_{k+1} + beta d_k` fitted by least squares to `d = e - e_ss` from 0.2 s to
/// 3 s after onset.
fn measured_radius(trace: &deorbit_sim::Trace, sum: &deorbit_sim::Summary) -> f64 {
    let t = trace.column("t").unwrap();
    let e = trace.column("contact_error").unwrap();
    let onset = sum.contact_onset_time.unwrap();
    let d: Vec<f64> = e.iter().map(|e| e - sum.design.e_ss).collect();
    let (mut s11, mut s12, mut s22, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for k in (0..d.len() - 2).filter(|&k| t[k] > onset + 0.2 && t[k] < onset + 3.0) {
        let (a, b, c) = (d[k + 1], d[k], d[k + 2]);
        s11 += a * a;
        s12 += a * b;
        s22 += b * b;
        r1 += c * a;
        r2 += c * b;
    }
    let det = s11 * s22 - s12 * s12;
    let alpha = (r1 * s22 - r2 * s12) / det;
    let beta = (s11 * r2 - s12 * r1) / det;
    // Roots of z^2 - alpha z - beta.
    let disc = alpha * alpha / 4.0 + beta;
    if disc < 0.0 {
        (-beta).sqrt()
    } else {
        (alpha / 2.0).abs() + disc.sqrt()
    }
}

/// The free-space bound, `omega_nf T < min(4 zeta_f, 1 / zeta_f)` (1.667 s on the paper's design,
/// whatever the masses), against the approach simulated on both sides of it: 20% below it the
/// tracking error stays at the size the hold gives a stable loop, 25% above it it grows each
/// period until the run diverges or the error is metres; the warning is given at set-up.
#[test]
fn the_free_space_bound_holds_on_both_sides() {
    let bound = 1.0 / 0.6;
    for (factor, stable) in [(0.8, true), (1.25, false)] {
        let mut s = short();
        s.duration = 80.0;
        s.controller.period = Some(factor * bound);
        let model = deorbit_sim::RunModel::compile(s.clone()).unwrap();
        let l = model.sampled_loop().unwrap();
        assert!((l.free.stable_below.unwrap() - bound).abs() < 1e-6 * bound);
        assert_eq!(l.free.unstable(), !stable);
        let warning = l.warning().map(|m| m.to_string());
        assert_eq!(warning.is_some(), !stable);
        let outcome = simulate(&s, |_| {});
        let error = match &outcome {
            Ok(r) => r.summary.max_free_space_tracking_error,
            Err(_) => f64::INFINITY,
        };
        println!(
            "T = {factor} x bound: radius {:?}, tracking error {error:.3e} m ({}), {warning:?}",
            l.free.radius,
            outcome
                .as_ref()
                .err()
                .map_or("ran".to_string(), |e| e.to_string())
        );
        if stable {
            assert!(outcome.is_ok() && error < 0.05, "{error}");
        } else {
            assert!(warning.unwrap().contains("unstable in free space"));
            assert!(error > 1.0, "{error}");
        }
    }
}
