//! `deorbit simulate`: run a scenario (default: the paper's planar example) with a progress bar,
//! print the summary and write summary.json, traces.csv (streamed as the run goes), the plots
//! (drawn from the streamed file, decimated) and the resolved scenario (`scenario.toml`).

use std::path::PathBuf;

use anyhow::Context;
use deorbit::files::RunDir;
use deorbit::output::{TraceFile, summary_table, write_streamed_run};
use deorbit::sim::{Simulation, Step};
use indicatif::{ProgressBar, ProgressStyle};

/// Arguments of `deorbit simulate`.
#[derive(clap::Args)]
pub struct SimulateArgs {
    /// Scenario file (TOML); default: the paper's planar example.
    scenario: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Write the 3-D replay (a Rerun recording) to PATH (default: replay.rrd in the output
    /// folder). Built with `--features replay`, every run writes one unless --no-replay; give a
    /// path as `--replay=PATH` or after the scenario.
    #[arg(long, value_name = "PATH", num_args = 0..=1, conflicts_with = "no_replay")]
    replay: Option<Option<PathBuf>>,
    /// Write no replay.
    #[arg(long)]
    no_replay: bool,
    #[command(flatten)]
    rate: super::replay::RateArgs,
}

/// Runs the verb.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    // The file as run, its paths made absolute (`deorbit simulate DIR/scenario.toml` reruns
    // it); the embedded example's own text, comments and all.
    let (model, file, copy) = match &args.scenario {
        None => {
            let (model, file) = deorbit::scenario::paper_planar_with_file()?;
            let copy = deorbit::scenario::PAPER_PLANAR_TOML.to_string();
            (model, file, copy)
        }
        Some(path) => {
            let (model, file) = deorbit::scenario::load_with_copy(path)?;
            let copy = file.to_toml();
            (model, file, copy)
        }
    };
    // What `check` runs: a scenario that cannot take its first step is refused by its keys
    // before anything is written.
    let label = match &args.scenario {
        Some(p) => p.display().to_string(),
        None => "examples/paper_planar.toml".to_string(),
    };
    file.first_step(&model, std::path::Path::new("."), &label)?;
    let scenario = model.scenario();
    let name = scenario.name.clone();
    // The output folder is checked and locked before the run, not after it; the run writes
    // into a private staging folder inside it, moved into place only when everything is written.
    let out = RunDir::open(&args.out)?;
    out.refuse_foreign(&["scenario.toml", "summary.json", "traces.csv"])?;
    deorbit::files::write_atomic(&out.staging().join("scenario.toml"), copy.as_bytes())?;
    let mut trace = match scenario.trace.interval {
        Some(_) => Some(TraceFile::create(&out.staging().join("traces.csv"))?),
        None => None,
    };
    let replay_path =
        super::replay::simulate_replay_path(&args.replay, args.no_replay, out.staging())?;
    #[cfg(feature = "replay")]
    let mut recorder = match &replay_path {
        Some(p) => Some(replay_recorder(p, &args.rate, &model, &file)?),
        None => None,
    };
    let keyed = |e: deorbit::sim::SimError| anyhow::anyhow!(deorbit::scenario::explain(&e));
    let mut sim = Simulation::new(&model)
        .map_err(keyed)
        .with_context(|| format!("setting up {name}"))?;
    if let (Some(dt), Some(file)) = (scenario.trace.interval, trace.as_mut()) {
        sim.set_trace_sink(dt, Box::new(file)).map_err(keyed)?;
    }
    #[cfg(feature = "replay")]
    if let Some((rec, interval)) = recorder.as_mut() {
        let observer = deorbit::replay::ReplayObserver::new(rec, *interval, scenario.duration);
        sim.add_observer(Box::new(observer));
    }
    run_with_progress(&mut sim, scenario)
        .map_err(keyed)
        .with_context(|| format!("simulating {name}"))?;
    let summary = sim.summary();
    drop(sim);
    #[cfg(feature = "replay")]
    let replay_path = match recorder {
        Some((rec, _)) => Some(rec.finish()?),
        None => None,
    };
    // The files first: a closed standard output must not lose the run.
    write_streamed_run(out.staging(), &summary, trace)?;
    let out_staging = out.staging().to_path_buf();
    let files = out.commit(&name)?;
    report(
        &name,
        &summary,
        (files.len(), &args.out, &out_staging),
        replay_path,
    )
}

/// Steps `sim` to its end with a progress bar (in orbit it also counts the target's orbits).
fn run_with_progress(
    sim: &mut Simulation<'_>,
    scenario: &deorbit::sim::Scenario,
) -> Result<(), deorbit::sim::SimError> {
    let bar = ProgressBar::new((scenario.duration * 10.0).ceil() as u64);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:40}] {msg} ({elapsed})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(format!(
        "simulating {}",
        super::terminal_safe(&scenario.name)
    ));
    let duration = scenario.duration;
    let period = scenario
        .orbit
        .as_ref()
        .map(|o| o.elements.period(o.frame.earth.mu));
    let outcome = loop {
        match sim.step() {
            Ok(Step::Accepted(_)) => {
                let t = sim.time();
                bar.set_position((t * 10.0) as u64);
                bar.set_message(match period {
                    Some(p) => format!("t = {t:.1} / {duration} s, orbit {:.3}", t / p),
                    None => format!("t = {t:.1} / {duration} s"),
                });
            }
            Ok(Step::Finished) => break Ok(()),
            Err(e) => break Err(e),
        }
    };
    bar.finish_and_clear();
    outcome
}

/// Prints the run's outcome, its summary table, the files written (`count` into `out`, staged
/// in `staging`) and where its replay is.
fn report(
    name: &str,
    summary: &deorbit::sim::Summary,
    (count, out, staging): (usize, &std::path::Path, &std::path::Path),
    replay_path: Option<std::path::PathBuf>,
) -> anyhow::Result<()> {
    let entered = match summary.orbit.as_ref().and_then(|o| o.entered_at) {
        Some(t) => {
            format!("; the target entered the atmosphere at t = {t:.1} s, where the run ended")
        }
        None => String::new(),
    };
    say!(
        "{name}: {}{entered}",
        if summary.contact_lost {
            "CONTACT LOST"
        } else if summary.contact_made {
            "contact kept"
        } else {
            "no contact"
        }
    );
    say_raw!("{}", summary_table(summary));
    say!("wrote {count} files to {}", out.display());
    if let Some(p) = replay_path {
        // A replay in the folder was staged: name it where it now is.
        let p = match p.strip_prefix(staging) {
            Ok(rel) => out.join(rel),
            Err(_) => p,
        };
        say!(
            "replay: {} (open it with `rerun {}`)",
            p.display(),
            p.display()
        );
    }
    Ok(())
}

/// The recorder of a run's replay at `path`, and its frame interval.
#[cfg(feature = "replay")]
fn replay_recorder(
    path: &std::path::Path,
    rate: &super::replay::RateArgs,
    model: &deorbit::sim::RunModel,
    file: &deorbit::scenario::ScenarioFile,
) -> anyhow::Result<(deorbit::replay::Recorder, f64)> {
    use deorbit::replay::{Recorder, ReplayOptions, Scene};
    let options = ReplayOptions {
        path: path.to_path_buf(),
        frame_rate: rate.replay_rate,
        max_frames: rate.replay_max_frames,
        mesh_path: rate.mesh_path.clone(),
    };
    let interval = options.interval(model.scenario().duration)?;
    // The resolved file: its paths are absolute (built-in models are named).
    let file = options.with_mesh_path(file);
    let scene = Scene::new(&file, std::path::Path::new("."), model)?;
    Ok((Recorder::create(path, scene)?, interval))
}
