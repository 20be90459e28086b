//! Integration tests of deorbit-sim.

mod cases;
mod options;
mod paper;
mod push;
