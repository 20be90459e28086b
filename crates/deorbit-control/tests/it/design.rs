//! The design formulas against the paper's example, and bad parameters.

use deorbit_control::{ControlError, DesignParams, ImpedanceDesign};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn paper_example_figures() {
    let d = ImpedanceDesign::new(DesignParams::default()).unwrap();
    assert!(rel(d.m_d, 277.8) < 2e-4, "m_d {}", d.m_d);
    assert!(rel(d.b_d, 333.3) < 2e-4, "b_d {}", d.b_d);
    assert!(rel(d.v_d, 5.94e-6) < 1e-3, "v_d {}", d.v_d);
    assert!(rel(d.e_ss, 9.90e-6) < 1e-3, "e_ss {}", d.e_ss);
    assert!(rel(d.zeta_c, 0.0995) < 1e-3, "zeta_c {}", d.zeta_c);
    assert!(rel(d.omega_nc, 6.03) < 1e-3, "omega_nc {}", d.omega_nc);
    let (e_u, t_u) = d.undershoot().unwrap();
    assert!(rel(e_u, 4.59e-6) < 1e-3, "e_u {e_u}");
    assert!(rel(t_u, 1.031) < 1e-3, "t_u {t_u}");
    assert!(rel(d.amplitude(d.v_d).unwrap(), d.amplitude_min()) < 1e-12);
    // The first minimum of (51) at v_d is the undershoot of (57).
    let (e_min, t_min) = d.first_minimum(d.v_d).unwrap();
    assert!(rel(e_min, e_u) < 1e-12 && rel(t_min, t_u) < 1e-12);
    let ratio = d.envelope_ratio().unwrap();
    println!(
        "paper example: v_max = {:.4e} m/s = {ratio:.3} v_d",
        d.envelope_max().unwrap()
    );
    assert!((ratio - 14.7).abs() < 0.05, "v_max / v_d = {ratio}");
}

#[test]
fn overdamped_contact_has_no_undershoot_and_no_bound() {
    let d = ImpedanceDesign::new(DesignParams {
        zeta_f: 30.0,
        ..DesignParams::default()
    })
    .unwrap();
    assert!(d.zeta_c > 1.0);
    assert_eq!(d.undershoot(), None);
    assert_eq!(d.envelope_max(), None);
    assert_eq!(d.amplitude(d.v_d), None);
}

#[test]
fn each_bad_parameter_is_an_error_naming_it() {
    let base = DesignParams::default();
    let cases: [(DesignParams, &str); 7] = [
        (
            DesignParams {
                zeta_f: 0.0,
                ..base
            },
            "zeta_f",
        ),
        (
            DesignParams {
                omega_nf: -1.0,
                ..base
            },
            "omega_nf",
        ),
        (
            DesignParams {
                k_d: f64::NAN,
                ..base
            },
            "k_d",
        ),
        (DesignParams { k_e: 0.0, ..base }, "k_e"),
        (DesignParams { k_e: -5.0, ..base }, "k_e"),
        (
            DesignParams {
                f_d: f64::INFINITY,
                ..base
            },
            "F_d",
        ),
        (DesignParams { f_d: 0.0, ..base }, "F_d"),
    ];
    for (p, name) in cases {
        match ImpedanceDesign::new(p) {
            Err(ControlError::InvalidDesign { figure, .. }) => assert_eq!(figure.symbol(), name),
            other => panic!("{name}: {other:?}"),
        }
    }
}

/// The paper's planar chaser, its end-effector and a valid controller configuration for it.
fn planar_controller_setup() -> (
    deorbit_kinematics::ChaserModel,
    deorbit_kinematics::EndEffector,
    deorbit_control::ControllerConfig,
) {
    use deorbit_control::{BlendParams, ControllerConfig, LawSettings};
    use deorbit_kinematics::{RootJoint, TABLE1_EE_LINK, TaskSpace, catalog::planar_table1_model};
    use deorbit_planner::{ApproachPlan, PolynomialOrder};
    let model = planar_table1_model(RootJoint::Planar).unwrap();
    let ee = model
        .end_effector(TABLE1_EE_LINK, nalgebra::Isometry3::identity())
        .unwrap();
    let design = ImpedanceDesign::new(DesignParams::default()).unwrap();
    let good = ControllerConfig {
        design,
        blend: BlendParams::for_design(&design),
        law: LawSettings::default(),
        target: deorbit_contact::TargetBody::new(100.0, nalgebra::Matrix3::identity() * 50.0)
            .unwrap(),
        target_reference: nalgebra::UnitQuaternion::identity(),
        natural_length: 0.1,
        contact_frame: nalgebra::Matrix3::identity(),
        contact_frame_body: nalgebra::Matrix3::identity(),
        normal_body: nalgebra::Vector3::x(),
        plan: ApproachPlan::new(
            PolynomialOrder::Quintic,
            10.0,
            &[1.0, 0.0, 0.0],
            &[0.0; 3],
            design.v_d,
        )
        .unwrap(),
        space: TaskSpace::Planar,
        orbit: None,
    };
    (model, ee, good)
}

#[test]
fn controller_configuration_errors() {
    use deorbit_control::{ControllerConfig, ImpedanceController};
    use deorbit_planner::{ApproachPlan, PolynomialOrder};
    let (model, ee, good) = planar_controller_setup();
    assert!(ImpedanceController::new(good.clone(), model.clone(), ee.clone()).is_ok());
    assert!(good.validate(model.num_joints()).is_ok());
    let wrong_dim = ControllerConfig {
        plan: ApproachPlan::new(PolynomialOrder::Quintic, 10.0, &[1.0; 6], &[0.0; 6], 1e-6)
            .unwrap(),
        ..good.clone()
    };
    assert!(matches!(
        ImpedanceController::new(wrong_dim, model.clone(), ee.clone()),
        Err(ControlError::Dimension {
            expected: 3,
            got: 6,
            ..
        })
    ));
    let mut bad_mass = good.clone();
    bad_mass.target.mass = 0.0;
    assert!(matches!(
        ImpedanceController::new(bad_mass, model.clone(), ee.clone()),
        Err(ControlError::Target(_))
    ));
    let mut bad_inertia = good.clone();
    bad_inertia.target.inertia =
        nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, -1.0));
    assert!(matches!(
        bad_inertia.validate(model.num_joints()),
        Err(ControlError::Target(_))
    ));
    let bad_body_frame = ControllerConfig {
        contact_frame_body: nalgebra::Matrix3::identity() * -1.0,
        ..good.clone()
    };
    assert!(matches!(
        ImpedanceController::new(bad_body_frame, model.clone(), ee.clone()),
        Err(ControlError::InvalidParameter {
            name: "body contact frame determinant",
            ..
        })
    ));
    // A push 46 degrees off the normal is refused; 45 is the documented limit.
    let tilted = |deg: f64| ControllerConfig {
        normal_body: nalgebra::Rotation3::from_axis_angle(
            &nalgebra::Vector3::z_axis(),
            deg.to_radians(),
        ) * nalgebra::Vector3::x(),
        ..good.clone()
    };
    assert!(tilted(45.0).validate(model.num_joints()).is_ok());
    assert!(matches!(
        tilted(46.0).validate(model.num_joints()),
        Err(ControlError::InvalidParameter { value, .. }) if (value - 46.0).abs() < 1e-9
    ));
    let bad_frame = ControllerConfig {
        contact_frame: nalgebra::Matrix3::identity() * 2.0,
        ..good.clone()
    };
    assert!(matches!(
        ImpedanceController::new(bad_frame, model, ee),
        Err(ControlError::InvalidParameter { .. })
    ));
}

#[test]
fn a_bad_measurement_is_a_dynamics_error() {
    let (model, ee, good) = planar_controller_setup();
    let mut ctl = deorbit_control::ImpedanceController::new(good, model, ee).unwrap();
    let q = [0.0; 2];
    let m = deorbit_control::Measurement {
        t: 0.0,
        q: &q,
        u: &q,
        ee_pose: None,
        ee_twist: None,
        f_ext: nalgebra::Vector3::zeros(),
        f_ext_rate: nalgebra::Vector3::zeros(),
        target: deorbit_contact::TargetState::at_rest(nalgebra::Vector3::zeros()),
    };
    assert!(matches!(ctl.compute(&m), Err(ControlError::Dynamics(_))));
}

#[test]
fn saturation_clips_each_actuator_class() {
    use deorbit_control::{ActuatorLimits, saturate};
    let model =
        deorbit_kinematics::catalog::planar_table1_model(deorbit_kinematics::RootJoint::Planar)
            .unwrap();
    let limits = ActuatorLimits {
        joint_torque: Some(1.0),
        base_force: Some(2.0),
        base_torque: Some(3.0),
    };
    let mut q = [5.0, -5.0, -5.0, 0.5, -7.0, 1.5];
    assert!(saturate(&model, &limits, &mut q));
    assert_eq!(q, [2.0, -2.0, -3.0, 0.5, -1.0, 1.0]);
    let mut q = [0.1; 6];
    assert!(!saturate(&model, &limits, &mut q));
}

#[test]
fn designs_whose_figures_overflow_or_underflow_are_refused() {
    // omega_nf = 1e-200: m_d = k_d / omega_nf^2 overflows and v_d underflows to zero (the
    // envelope search could not grow its bracket from v_d = 0 and never returned).
    for (omega_nf, k_d, f_d) in [
        (1e-200, 100.0, 0.1),
        (1e200, 100.0, 0.1),
        (0.6, 100.0, 1e-320),
    ] {
        let p = DesignParams {
            omega_nf,
            k_d,
            f_d,
            ..DesignParams::default()
        };
        match ImpedanceDesign::new(p) {
            Err(ControlError::InvalidDesign { figure, value, .. }) => {
                println!("omega_nf {omega_nf:e}, F_d {f_d:e}: {figure} = {value:e} refused")
            }
            other => panic!("omega_nf {omega_nf:e}: expected a refusal, got {other:?}"),
        }
    }
    // The paper's design is untouched.
    assert!(ImpedanceDesign::new(DesignParams::default()).is_ok());
}

/// The first maximum of (51) and the settling time against the response sampled densely: the
/// maximum is the largest sampled value, and the settling time the last sample outside the
/// band, for under-, critically and overdamped designs and impact velocities around v_d.
#[test]
fn first_maximum_and_settling_time_match_the_sampled_response() {
    for (zeta_f, omega_nf, k_d) in [(1.0, 0.6, 100.0), (0.5, 2.0, 50.0), (40.0, 0.6, 100.0)] {
        let d = ImpedanceDesign::new(DesignParams {
            zeta_f,
            omega_nf,
            k_d,
            ..DesignParams::default()
        })
        .unwrap();
        for v0 in [0.2 * d.v_d, d.v_d, 3.0 * d.v_d] {
            let end = 40.0 / (d.zeta_c * d.omega_nc).min(d.omega_nc);
            let n = 400_000;
            let h = end / n as f64;
            let e: Vec<f64> = (0..=n).map(|i| d.contact_error(i as f64 * h, v0)).collect();
            if let Some((e_max, t_max)) = d.first_maximum(v0) {
                // The first sampled turn from rising to falling.
                let i = (1..n)
                    .find(|&i| e[i] >= e[i - 1] && e[i] > e[i + 1])
                    .unwrap();
                assert!(
                    (t_max - i as f64 * h).abs() <= 2.0 * h,
                    "t_max {t_max} vs {}",
                    i as f64 * h
                );
                // The samples fall short of the peak by at most h^2 |e''| / 2.
                let short = e_max - e[i];
                assert!(
                    (-1e-12..=1e-6).contains(&(short / d.e_ss)),
                    "{e_max} vs {}",
                    e[i]
                );
            } else {
                assert!(d.zeta_c >= 1.0);
            }
            for band in [0.02, 0.05, 0.3] {
                let t_s = d.settling_time(v0, band);
                let last = (0..=n)
                    .rev()
                    .find(|&i| (e[i] - d.e_ss).abs() > band * d.e_ss)
                    .unwrap();
                assert!(
                    (t_s - (last as f64 + 0.5) * h).abs() <= h,
                    "zeta_c {}, v0 {v0:e}, band {band}: {t_s} vs {}",
                    d.zeta_c,
                    last as f64 * h
                );
            }
        }
    }
}
