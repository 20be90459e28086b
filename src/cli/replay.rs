//! `deorbit replay RUN_DIR`: rebuild a run's 3-D replay from its folder, and the replay options
//! `simulate` shares. Without the `replay` feature both say how to get it.

use std::path::{Path, PathBuf};

/// How to get a build with replays.
const NO_FEATURE: &str = "this deorbit was built without replays: build it with \
`cargo build --release --features replay` (or `cargo install --path . --features replay`); \
README, \"See the run\"";

/// The options of a replay: its frame rate and where the meshes are.
#[derive(clap::Args, Clone, Debug)]
pub struct RateArgs {
    /// Replay frames per second of simulated time (positive, at most 10000).
    #[arg(long, value_name = "HZ", default_value_t = 30.0, value_parser = frame_rate)]
    pub replay_rate: f64,
    /// The most frames a replay holds (the interval grows for long runs; 2 to 10,000,000).
    #[arg(long, value_name = "N", default_value_t = 3000, value_parser = max_frames)]
    pub replay_max_frames: usize,
    /// A folder to look for the URDFs' meshes in, before the scenario's `chaser.mesh_path`
    /// (repeatable; `docs/replay.md`).
    #[arg(long, value_name = "DIR")]
    pub mesh_path: Vec<PathBuf>,
}

/// `--replay-rate`, checked like a scenario key whether or not this build writes replays.
fn frame_rate(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v > 0.0 && v <= 1e4 {
        Ok(v)
    } else {
        Err("must be positive, finite and at most 10000 frames a second".into())
    }
}

/// `--replay-max-frames`, likewise.
fn max_frames(s: &str) -> Result<usize, String> {
    let v: usize = s.parse().map_err(|e| format!("{e}"))?;
    if (2..=10_000_000).contains(&v) {
        Ok(v)
    } else {
        Err("must be 2 to 10,000,000".into())
    }
}

/// Arguments of `deorbit replay`.
#[derive(clap::Args)]
pub struct ReplayArgs {
    /// A run folder of `deorbit simulate` (its scenario.toml and a traces.csv written with
    /// `simulation.trace_configuration = true`).
    run_dir: PathBuf,
    /// The recording to write (default: RUN_DIR/replay.rrd).
    #[arg(long, value_name = "PATH")]
    out: Option<PathBuf>,
    #[command(flatten)]
    rate: RateArgs,
    /// Read a recording back instead and print what it holds (entities, frames).
    #[arg(long, value_name = "RRD", conflicts_with = "out")]
    check: Option<PathBuf>,
}

/// Where `simulate` writes its replay, from `--replay [PATH]` and `--no-replay`: `None` when
/// none is written (turned off, or a build without the feature and no `--replay`).
pub fn simulate_replay_path(
    replay: &Option<Option<PathBuf>>,
    no_replay: bool,
    staging: &Path,
) -> anyhow::Result<Option<PathBuf>> {
    if no_replay {
        return Ok(None);
    }
    if cfg!(not(feature = "replay")) {
        if replay.is_some() {
            anyhow::bail!("--replay: {NO_FEATURE}");
        }
        return Ok(None);
    }
    Ok(Some(match replay {
        Some(Some(p)) => p.clone(),
        _ => staging.join("replay.rrd"),
    }))
}

/// Runs the verb.
#[cfg(not(feature = "replay"))]
pub fn run(_args: &ReplayArgs) -> anyhow::Result<()> {
    anyhow::bail!("{NO_FEATURE}")
}

/// Runs the verb.
#[cfg(feature = "replay")]
pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    use deorbit::replay::{self, ReplayOptions};
    if let Some(path) = &args.check {
        let r = replay::read::read(path)?;
        let bodies = r
            .poses
            .keys()
            .filter(|e| e.starts_with("world/chaser/"))
            .count();
        say!(
            "{}: {} messages, {} entities, {} frames ({} posed entities, {} of them chaser frames), {} time series",
            path.display(),
            r.messages,
            r.entities.len(),
            r.frames("world/target"),
            r.poses.len(),
            bodies,
            r.scalars.len()
        );
        return Ok(());
    }
    let path = args
        .out
        .clone()
        .unwrap_or_else(|| args.run_dir.join("replay.rrd"));
    let options = ReplayOptions {
        path: path.clone(),
        frame_rate: args.rate.replay_rate,
        max_frames: args.rate.replay_max_frames,
        mesh_path: args.rate.mesh_path.clone(),
    };
    let (path, frames) = replay::rebuild(&args.run_dir, &options)?;
    if args.out.is_none() {
        // A later run into this folder replaces or removes it with the run's other files.
        deorbit::files::add_to_manifest(&args.run_dir, "replay.rrd")?;
    }
    say!(
        "wrote {} ({frames} frames); open it with `rerun {}`",
        path.display(),
        path.display()
    );
    Ok(())
}
