//! `deorbit plot`: re-draw a run's plots from its traces.csv, streaming the file (memory does not
//! grow with its length), into the folder under its lock, staged and moved in as `simulate`
//! writes (`deorbit::files::RunDir::commit_add`).

use std::path::PathBuf;

use deorbit::output::stream_trace_csv;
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
    // Under the folder's lock, staged and then moved in beside the run's files (the manifest
    // lists them), as `simulate` writes.
    let out = deorbit::files::RunDir::open(&dir)?;
    plot_run_file(out.staging(), &args.traces)?;
    let files = out.commit_add("plot")?;
    say!(
        "drew {} plot files from {rows} rows into {}",
        files.len(),
        dir.display()
    );
    Ok(())
}
