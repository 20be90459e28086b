//! A 10-minute push: the dynamically consistent null-space posture term keeps the arm
//! well-conditioned and the base following the target, without disturbing the contact.

use deorbit_control::PostureControl;
use deorbit_sim::{Scenario, TraceOptions, simulate};

pub fn sustained(posture: bool) -> deorbit_sim::Summary {
    let mut s = Scenario::paper_planar().unwrap();
    s.duration = 700.0;
    s.trace = TraceOptions::default();
    if posture {
        s.controller.law.posture = Some(PostureControl::uniform(3, 200.0, 400.0, 400.0, 400.0));
    }
    simulate(&s, |_| {}).unwrap().summary
}

#[test]
fn ten_minute_push_keeps_contact_with_the_null_space_posture() {
    let with = sustained(true);
    let d = with.design;
    println!(
        "10-minute push with posture: lost {}, steady state {:.4e} (e_ss {:.4e}), worst W condition {:.2}, target speed {:.3} m/s, {} steps",
        with.contact_lost,
        with.steady_state_error.unwrap(),
        d.e_ss,
        with.max_w_condition,
        with.target_final_velocity[0],
        with.steps
    );
    assert!(with.contact_made && !with.contact_lost);
    assert!((with.steady_state_error.unwrap() - d.e_ss).abs() < 0.01 * d.e_ss);
    assert!(with.max_w_condition < 100.0);
}

#[test]
fn without_the_posture_term_w_conditions_worse() {
    let without = sustained(false);
    let with = sustained(true);
    println!(
        "10-minute push: worst W condition {:.2} without the posture term, {:.2} with it",
        without.max_w_condition, with.max_w_condition
    );
    assert!(with.max_w_condition < 0.5 * without.max_w_condition);
}
