//! Integration tests of deorbit-control.

mod alloc;
mod closed_loop;
#[allow(unsafe_code)]
#[path = "../../../deorbit-dynamics/tests/support/counting_alloc.rs"]
mod counting_alloc;
mod design;
mod envelope;
mod moving_target;
mod sampled;
