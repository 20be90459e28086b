//! Full planar multibody simulations over random designs, target masses and geometry: contact is
//! never lost at v_d, the first undershoot matches (57) and the steady state matches (46).

use deorbit_control::DesignParams;
use deorbit_sim::{PlanarCase, simulate};
use proptest::prelude::*;

/// The parameter space of issue 6 (bounds explained in the sweep docs).
pub fn case_strategy() -> impl Strategy<Value = PlanarCase> {
    (
        (
            0.05f64..=1.0,
            -1.301f64..0.699,
            0.0f64..4.0,
            0.0f64..6.0,
            -3.0f64..2.0,
        ),
        (1.0f64..3.0, -0.35f64..0.35, -0.2f64..0.2, -0.2f64..0.2),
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
            let d = c.design;
            let e_ss = d.f_d / (d.k_d + d.k_e);
            d.zeta_f * d.omega_nf >= 0.05 && (1e-7..=1e-2).contains(&e_ss)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn random_planar_cases_keep_contact_and_match_the_theory(case in case_strategy()) {
        let scenario = case.scenario().unwrap();
        let r = simulate(&scenario, |_| {}).unwrap().summary;
        let d = r.design;
        prop_assert!(r.contact_made && !r.contact_lost, "{:?}", case);
        prop_assert!(r.min_contact_error.unwrap() > 0.0);
        if let Some((e57, _)) = d.undershoot() {
            let (eu, _) = r.first_undershoot.unwrap();
            prop_assert!((eu - e57).abs() < 0.01 * d.e_ss, "undershoot {} vs (57) {} (e_ss {})", eu, e57, d.e_ss);
        }
        let ss = r.steady_state_error.unwrap();
        prop_assert!((ss - d.e_ss).abs() < 0.01 * d.e_ss, "steady state {} vs (46) {}", ss, d.e_ss);
    }
}

#[test]
fn the_paper_case_with_a_short_approach() {
    let r = simulate(&PlanarCase::paper().scenario().unwrap(), |_| {})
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
