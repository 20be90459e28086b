#![doc = include_str!("../README.md")]
//!
//! ## This crate
//!
//! The facade over the deorbit layers (re-exported below) and the file formats: scenario TOML
//! ([`scenario`]), summary JSON and trace CSV ([`output`]), plots ([`plot`]), the state file of
//! `inspect` ([`state`]). The `deorbit` binary
//! is built on it.

pub use deorbit_contact as contact;
pub use deorbit_control as control;
pub use deorbit_dynamics as dynamics;
pub use deorbit_kinematics as kinematics;
pub use deorbit_orbit as orbit;
pub use deorbit_planner as planner;
pub use deorbit_sim as sim;

pub mod decimate;
pub mod files;
pub mod mission;
pub mod output;
pub mod plot;
#[cfg(feature = "replay")]
pub mod replay;
pub mod robust;
pub mod scenario;
pub mod slurm;
pub mod state;
pub mod tracefile;
pub mod visuals;

/// The Rust blocks of the guide's library page (`docs/rust.md`), run as doctests so the page
/// cannot drift from the API.
#[cfg(doctest)]
#[doc = include_str!("../docs/rust.md")]
pub struct RustGuidePage;
