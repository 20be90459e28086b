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
}

/// Runs the verb.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let (scenario, copy) = match &args.scenario {
        None => (
            deorbit::scenario::paper_planar()?,
            deorbit::scenario::PAPER_PLANAR_TOML.to_string(),
        ),
        Some(path) => deorbit::scenario::load_with_copy(path)?,
    };
    let name = scenario.name.clone();
    // The output folder is checked and locked before the run, not after it; the run writes
    // into a private staging folder inside it, moved into place only when everything is written.
    let out = RunDir::open(&args.out)?;
    // The scenario as run, its paths made absolute: `deorbit simulate DIR/scenario.toml` reruns it.
    deorbit::files::write_atomic(&out.staging().join("scenario.toml"), copy.as_bytes())?;
    let mut trace = match scenario.trace.interval {
        Some(_) => Some(TraceFile::create(&out.staging().join("traces.csv"))?),
        None => None,
    };
    let mut sim = Simulation::new(&scenario).with_context(|| format!("setting up {name}"))?;
    if let (Some(dt), Some(file)) = (scenario.trace.interval, trace.as_mut()) {
        sim.set_trace_sink(dt, Box::new(file))?;
    }
    let bar = ProgressBar::new((scenario.duration * 10.0).ceil() as u64);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:40}] {msg} ({elapsed})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(format!("simulating {name}"));
    let duration = scenario.duration;
    // In orbit the bar also counts orbits (of the target's initial orbit).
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
    outcome.with_context(|| format!("simulating {name}"))?;
    let summary = sim.summary();
    drop(sim);
    // The files first: a closed standard output must not lose the run.
    write_streamed_run(out.staging(), &summary, trace)?;
    let files = out.commit(&name)?;
    say!(
        "{name}: {}",
        if summary.contact_lost {
            "CONTACT LOST"
        } else if summary.contact_made {
            "contact kept"
        } else {
            "no contact"
        }
    );
    say_raw!("{}", summary_table(&summary));
    say!("wrote {} files to {}", files.len(), args.out.display());
    Ok(())
}
