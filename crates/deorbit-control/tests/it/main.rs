//! Integration tests of deorbit-control.

#[allow(unsafe_code)]
mod alloc;
mod closed_loop;
mod design;
mod envelope;
