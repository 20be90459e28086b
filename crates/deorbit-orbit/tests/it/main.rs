//! Integration tests of deorbit-orbit: closed forms and independent computations.

mod orbit;
