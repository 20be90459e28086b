//! Integration tests of deorbit-sim.

mod cases;
mod custom_integrator;
mod options;
mod paper;
mod push;
