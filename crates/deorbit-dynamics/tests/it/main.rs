//! Integration tests of deorbit-dynamics (one binary, modules per topic).

#[allow(unsafe_code)]
mod alloc;
mod closed_form;
#[path = "../../../deorbit-kinematics/tests/it/common.rs"]
#[allow(dead_code)]
mod common;
mod invariants;
mod matrices;
