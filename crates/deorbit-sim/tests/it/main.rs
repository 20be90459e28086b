//! Integration tests of deorbit-sim.

mod options;
mod paper;
