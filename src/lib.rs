//! # deorbit
//!
//! Facade over the deorbit layers: contact-based de-orbiting of satellites by a free-floating
//! space robot with one impedance controller for free space and contact.

pub use deorbit_contact as contact;
pub use deorbit_control as control;
pub use deorbit_dynamics as dynamics;
pub use deorbit_kinematics as kinematics;
pub use deorbit_planner as planner;
pub use deorbit_sim as sim;

pub mod output;
pub mod plot;
pub mod scenario;
