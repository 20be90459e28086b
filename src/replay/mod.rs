//! The 3-D replay: a Rerun recording (`.rrd`) of a run, written frame by frame as the run goes
//! ([`ReplayObserver`]) or rebuilt from a run folder's scenario and trace ([`rebuild`]).
//!
//! **What is in it.** `world/chaser/<link>`: every chaser body's pose, with its shapes
//! ([`crate::visuals`]) as static children; `world/chaser/ee`: the end-effector frame;
//! `world/target`: the target's pose with its box, the contact frame (`contact_frame`) and the
//! planned approach (`plan`: the free-space plan of eq. 28 is relative to the target, so it is a
//! fixed curve in the target's frame); `world/spring`: the compliant wrist from the end-effector
//! along n (into the target) (its natural length in free space, to the face in contact); `world/contact_force`
//! (the force on the target), `world/base_force` and `world/base_torque` (thrusters and wheels,
//! at the base's centre of mass) as arrows; `world/target/ee_path`: the end-effector's path in
//! the target's frame (where the plan is: the two coincide while the approach is tracked),
//! written at the end; `world/events/onset_K` and `loss_K`: markers where contact began and was lost. On the
//! same `time` timeline: `plots/contact_error` (micrometres), `plots/force/f_ext` and `f_des`,
//! `plots/joint_torque/tau_i`, `plots/base_wrench/*`, `plots/tracking_error`,
//! `plots/w_condition`.
//!
//! **Coordinates.** Rerun stores f32, so nothing is logged in absolute coordinates: the view
//! follows the target. Positions are relative to the target's centre of mass, in world axes, or
//! in orbit in the target's LVLH axes at that instant (x radial, y along-track, z orbit normal).
//! Arrows are drawn at [`ARROW_LENGTH`] metres per design force `F_d` (forces) or per `F_d` times
//! one metre (torques).
//!
//! **Frames.** One every `1 / frame_rate` seconds of simulated time from t = 0, at most
//! `max_frames` in all (the interval grows for long runs), and the last at the run's end.
//!
//! **Files.** The recording is written under a temporary name beside its path and renamed when
//! it is complete, so a failed run leaves no half-written recording.

mod observer;
mod rebuild;
mod recorder;
mod scene;

pub mod read;

pub use observer::ReplayObserver;
pub use rebuild::rebuild;
pub use recorder::{FrameData, Recorder};
pub use scene::Scene;

use std::path::PathBuf;

use crate::scenario::ScenarioFile;

/// Arrow length per design force (m / F_d).
pub const ARROW_LENGTH: f64 = 0.3;

/// Default frames per second of simulated time.
pub const DEFAULT_FRAME_RATE: f64 = 30.0;

/// Default cap on the number of frames.
pub const DEFAULT_MAX_FRAMES: usize = 3000;

/// The Rerun version the recordings are written with (viewers of this version open them).
pub const RERUN_VERSION: &str = "0.36.3";

/// Errors writing or rebuilding a replay.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReplayError {
    /// The recording could not be written.
    #[error("replay {path}: {message}")]
    Write {
        /// The recording.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A replay option is out of range.
    #[error("replay option {key} = {value}: {message}")]
    Option {
        /// The option.
        key: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        message: String,
    },
    /// A run folder cannot be replayed.
    #[error("{path}: {message}")]
    Run {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A recording could not be read back.
    #[error("reading {path}: {message}")]
    Read {
        /// The recording.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// Where and how often a replay is written.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayOptions {
    /// The recording's path.
    pub path: PathBuf,
    /// Frames per second of simulated time.
    pub frame_rate: f64,
    /// The most frames a recording holds.
    pub max_frames: usize,
    /// Folders to look for meshes in before the scenario's `chaser.mesh_path` (relative to the
    /// working directory).
    pub mesh_path: Vec<PathBuf>,
}

impl ReplayOptions {
    /// `file` with this mesh search path before its own (made absolute, so that the file
    /// resolves from anywhere).
    pub fn with_mesh_path(&self, file: &ScenarioFile) -> ScenarioFile {
        let mut file = file.clone();
        if !self.mesh_path.is_empty() {
            let cwd = std::env::current_dir().unwrap_or_default();
            let mut dirs: Vec<PathBuf> = self.mesh_path.iter().map(|d| cwd.join(d)).collect();
            dirs.extend(file.chaser.mesh_path.take().unwrap_or_default());
            file.chaser.mesh_path = Some(dirs);
        }
        file
    }

    /// The defaults at `path`.
    pub fn new(path: PathBuf) -> Self {
        Self {
            mesh_path: Vec::new(),
            path,
            frame_rate: DEFAULT_FRAME_RATE,
            max_frames: DEFAULT_MAX_FRAMES,
        }
    }

    /// The time between frames for a run of `duration` seconds: `1 / frame_rate`, or longer so
    /// that at most `max_frames` frames fit.
    pub fn interval(&self, duration: f64) -> Result<f64, ReplayError> {
        if !(self.frame_rate.is_finite() && self.frame_rate > 0.0) {
            return Err(ReplayError::Option {
                key: "frame rate",
                value: self.frame_rate.to_string(),
                message: "must be positive and finite".into(),
            });
        }
        if self.max_frames < 2 {
            return Err(ReplayError::Option {
                key: "max frames",
                value: self.max_frames.to_string(),
                message: "must be at least 2".into(),
            });
        }
        let capped = duration / (self.max_frames - 1) as f64;
        Ok((1.0 / self.frame_rate).max(capped))
    }
}
