//! Integration tests of deorbit-dynamics (one binary, modules per topic).

mod alloc;
mod closed_form;
#[path = "../../../deorbit-kinematics/tests/it/common.rs"]
#[allow(dead_code)]
mod common;
#[allow(unsafe_code)]
#[path = "../support/counting_alloc.rs"]
mod counting_alloc;
mod invariants;
mod matrices;
mod orbit_gravity;
mod rk4;
