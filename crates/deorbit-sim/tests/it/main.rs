//! Integration tests of deorbit-sim.

mod paper;
