//! Full planar multibody simulations over random designs, target masses and geometry: contact is
//! never lost at v_d, the first undershoot matches (57) and the steady state matches (46).

use deorbit_control::DesignParams;
use deorbit_sim::{DesignSpace, PlanarCase, simulate};
use proptest::prelude::*;

/// The sweeps' parameter space (`DesignSpace`; bounds explained in `xtask/src/sweep.rs`), with
/// the log-uniform bounds drawn uniformly in log10.
pub fn case_strategy() -> impl Strategy<Value = PlanarCase> {
    let lg = |(lo, hi): (f64, f64)| lo.log10()..hi.log10();
    let (a0, a1) = DesignSpace::NORMAL_ANGLE_DEG;
    let (o0, o1) = DesignSpace::TARGET_OFFSET;
    // zeta_f from the smallest value the decay-rate bound admits at the largest omega_nf.
    let zeta_min = DesignSpace::MIN_DECAY_RATE / DesignSpace::OMEGA_NF.1;
    (
        (
            zeta_min..=DesignSpace::ZETA_F.1,
            lg(DesignSpace::OMEGA_NF),
            lg(DesignSpace::K_D),
            lg(DesignSpace::K_E),
            lg(DesignSpace::F_D),
        ),
        (
            lg(DesignSpace::TARGET_MASS),
            a0.to_radians()..a1.to_radians(),
            o0..o1,
            o0..o1,
        ),
    )
        .prop_map(
            |((zeta_f, lw, lkd, lke, lfd), (lm, angle, dx, dy))| PlanarCase {
                design: DesignParams {
                    zeta_f,
                    omega_nf: 10f64.powf(lw),
                    k_d: 10f64.powf(lkd),
                    k_e: 10f64.powf(lke),
                    f_d: 10f64.powf(lfd),
                },
                target_mass: 10f64.powf(lm),
                normal_angle: angle,
                target_offset: [dx, dy],
                ..PlanarCase::paper()
            },
        )
        .prop_filter("settles within 100 s and e_ss in [1e-7, 1e-2] m", |c| {
            DesignSpace::admits(&c.design)
        })
}

/// A run's first undershoot matches (57) within 1% of e_ss. A run whose contact error never
/// turns (it settles onto e_ss without a minimum: `first_undershoot` is `None`) agrees when (57)'s
/// undershoot is itself within 1% of e_ss: near zeta_c = 1 its depth below e_ss,
/// `e_ss e^(-zeta_c omega_nc t_u)`, is below what the integration resolves (a drawn case with
/// zeta_c = 0.991: 2e-16 e_ss, and no turn in the run).
fn undershoot_agrees(r: &deorbit_sim::Summary) -> Result<(), TestCaseError> {
    let d = r.design;
    if let Some((e57, _)) = d.undershoot() {
        let eu = r.first_undershoot.map_or(d.e_ss, |(e, _)| e);
        prop_assert!(
            (eu - e57).abs() < 0.01 * d.e_ss,
            "undershoot {:?} vs (57) {} (e_ss {})",
            r.first_undershoot,
            e57,
            d.e_ss
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn random_planar_cases_keep_contact_and_match_the_theory(case in case_strategy()) {
        let scenario = case.scenario().unwrap();
        let r = simulate(&scenario, |_| {}).unwrap().summary;
        let d = r.design;
        prop_assert!(r.contact_made && !r.contact_lost, "{:?}", case);
        // The error never falls to zero after its first maximum; with no maximum it never
        // turns at all and rises onto e_ss.
        match r.min_contact_error {
            Some(m) => prop_assert!(m > 0.0),
            None => prop_assert!(r.first_undershoot.is_none()),
        }
        undershoot_agrees(&r)?;
        let ss = r.steady_state_error.unwrap();
        prop_assert!((ss - d.e_ss).abs() < 0.01 * d.e_ss, "steady state {} vs (46) {}", ss, d.e_ss);
    }
}

#[test]
fn the_paper_case_with_a_short_approach() {
    let r = simulate(PlanarCase::paper().scenario().unwrap(), |_| {})
        .unwrap()
        .summary;
    let d = r.design;
    println!(
        "short paper case: {} steps, {} RHS, undershoot {:.4e} (57: {:.4e}), ss {:.4e}",
        r.steps,
        r.rhs_evaluations,
        r.first_undershoot.unwrap().0,
        d.undershoot().unwrap().0,
        r.steady_state_error.unwrap()
    );
    assert!(!r.contact_lost);
    assert!((r.steady_state_error.unwrap() - d.e_ss).abs() < 0.01 * d.e_ss);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]

    /// The same random designs meeting a target that drifts (up to 2 mm/s along its face and
    /// up to 0.3 v_d along n: the cases start only v_d T / 2 from contact, so a faster closing
    /// drift would cross the contact pose before T) and spins at a rate its attitude control
    /// holds (up to 0.2 deg/s about z), touched on a face 0.5 m in front of its CoM, so the
    /// touched point moves on a circle and the normal turns: the plan relative to the turning
    /// frame and the feed-forward of `omega x (omega x r)` keep (57) and (46).
    ///
    /// Why not a free target here: pushed for minutes at a point in front of its CoM, a free
    /// target is unstable in rotation (with 120 cases, a 10 kg target pushed at 12 N by a design
    /// with omega_nf = 0.07 rad/s spins up from rest and contact is lost, most likely because the
    /// soft tangential impedance lets the end-effector lag the turning contact point and the lag
    /// is a lever arm for the push).
    /// Free targets are tested over shorter contacts in `options.rs` and
    /// `examples/moving_target.toml`.
    #[test]
    fn random_cases_with_a_drifting_spinning_target(
        case in case_strategy(),
        spin_deg in -0.2f64..0.2,
        (along_face, along_n) in (-2e-3f64..2e-3, -0.3f64..0.3),
    ) {
        let mut scenario = case.scenario().unwrap();
        scenario.target.attitude_mode = deorbit_contact::AttitudeMode::Held;
        // The CoM moves back so the touched point stays where the case put it.
        scenario.target.contact_point = -scenario.normal_body * 0.5;
        scenario.target_state.position -= scenario.target.contact_point;
        let n = scenario.normal_body;
        let v_d = deorbit_control::ImpedanceDesign::new(case.design).unwrap().v_d;
        scenario.target_state.velocity =
            nalgebra::Vector3::new(-n.y, n.x, 0.0) * along_face + n * (along_n * v_d);
        scenario.target_state.angular_velocity = nalgebra::Vector3::new(0.0, 0.0, spin_deg.to_radians());
        let r = simulate(&scenario, |_| {}).unwrap().summary;
        let d = r.design;
        prop_assert!(r.contact_made && !r.contact_lost, "{:?}", case);
        prop_assert!((r.impact_velocity.unwrap() - d.v_d).abs() < 1e-3 * d.v_d, "impact {} vs v_d {}", r.impact_velocity.unwrap(), d.v_d);
        undershoot_agrees(&r)?;
        let ss = r.steady_state_error.unwrap();
        prop_assert!((ss - d.e_ss).abs() < 0.01 * d.e_ss, "steady state {} vs (46) {}", ss, d.e_ss);
    }
}
