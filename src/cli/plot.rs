//! `deorbit plot`: re-draw a run's plots from its traces.csv, streaming the file (memory does not
//! grow with its length).

use std::path::PathBuf;

use deorbit::output::{ensure_dir, stream_trace_csv};
use deorbit::plot::plot_run_file;

/// Arguments of `deorbit plot`.
#[derive(clap::Args)]
pub struct PlotArgs {
    /// A traces.csv written by `deorbit simulate`.
    traces: PathBuf,
    /// Output folder (default: the trace's folder).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `plot`.
pub fn run(args: &PlotArgs) -> anyhow::Result<()> {
    let rows = stream_trace_csv(&args.traces, |_, _| {})?;
    if rows == 0 {
        anyhow::bail!("{}: the trace has no rows", args.traces.display());
    }
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| args.traces.parent().map(PathBuf::from).unwrap_or_default());
    let dir = if dir.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        dir
    };
    ensure_dir(&dir)?;
    let files = plot_run_file(&dir, &args.traces, None)?;
    say!(
        "drew {} plot files from {rows} rows into {}",
        files.len(),
        dir.display()
    );
    Ok(())
}
