//! `deorbit simulate`: run a scenario (default: the paper's planar example) with a progress bar,
//! print the summary and write summary.json, traces.csv and the plots.

use std::path::PathBuf;

use anyhow::Context;
use deorbit::output::{summary_table, write_run};
use deorbit::sim::simulate;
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
    let scenario = match &args.scenario {
        None => deorbit::scenario::paper_planar()?,
        Some(path) => deorbit::scenario::load(path)?,
    };
    let bar = ProgressBar::new((scenario.duration * 10.0).ceil() as u64);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:40}] {msg} ({elapsed})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(format!("simulating {}", scenario.name));
    let duration = scenario.duration;
    let result = simulate(&scenario, |t| {
        bar.set_position((t * 10.0) as u64);
        bar.set_message(format!("t = {t:.1} / {duration} s"));
    });
    bar.finish_and_clear();
    let result = result.with_context(|| format!("simulating {}", scenario.name))?;
    println!(
        "{}: {}",
        scenario.name,
        if result.summary.contact_lost {
            "CONTACT LOST"
        } else if result.summary.contact_made {
            "contact kept"
        } else {
            "no contact"
        }
    );
    print!("{}", summary_table(&result.summary));
    let files = write_run(&args.out, &result.summary, &result.trace)?;
    println!("wrote {} files to {}", files.len(), args.out.display());
    Ok(())
}
