//! Integration tests of deorbit-kinematics (one binary, modules per topic).

mod common;
mod errors;
mod ik;
mod jacobians;
mod merge;
mod random_trees;
