//! Integration tests of deorbit-control.

mod closed_loop;
mod design;
mod envelope;
