//! Argument parsing and dispatch.

use clap::{Parser, Subcommand};

/// `println!` that returns an error instead of panicking when standard output is closed or full
/// (`deorbit design > /dev/full`, `deorbit simulate | head -1`).
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let text = format!($($arg)*);
        writeln!(std::io::stdout(), "{}", crate::cli::terminal_safe(&text))
            .map_err(crate::cli::stdout_error)?
    }};
}

/// `print!`, likewise.
macro_rules! say_raw {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let text = format!($($arg)*);
        write!(std::io::stdout(), "{}", crate::cli::terminal_safe(&text))
            .map_err(crate::cli::stdout_error)?
    }};
}

/// `text` as the terminal should see it: control characters other than newline and tab (an
/// escape sequence in a scenario's name or a URDF's link name) written escaped (`\u{1b}`).
pub(crate) fn terminal_safe(text: &str) -> std::borrow::Cow<'_, str> {
    let clean = |c: char| !c.is_control() || c == '\n' || c == '\t';
    if text.chars().all(clean) {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::new();
    for c in text.chars() {
        if clean(c) {
            out.push(c);
        } else {
            out.extend(c.escape_default());
        }
    }
    std::borrow::Cow::Owned(out)
}

/// `text` cut to at most about `max` bytes, in the middle, with the count of what was left out
/// (an error that echoes a 10 MB key).
pub(crate) fn excerpt(text: &str, max: usize) -> std::borrow::Cow<'_, str> {
    if text.len() <= max {
        return std::borrow::Cow::Borrowed(text);
    }
    let cut = |i: usize| {
        (0..=i)
            .rev()
            .find(|&j| text.is_char_boundary(j))
            .unwrap_or(0)
    };
    let (head, tail) = (cut(max / 2), cut(text.len() - max / 2));
    std::borrow::Cow::Owned(format!(
        "{} [... {} bytes ...] {}",
        &text[..head],
        tail - head,
        &text[tail..]
    ))
}

/// The most bytes of an error message the terminal is shown ([`excerpt`]).
pub(crate) const MAX_ERROR: usize = 2048;

/// The error of a failed write to standard output.
pub(crate) fn stdout_error(e: std::io::Error) -> anyhow::Error {
    anyhow::anyhow!("writing to standard output: {e}")
}

mod check;
mod design;
mod inspect;
mod mission;
mod plan;
mod plot;
mod replay;
mod robust;
mod simulate;

/// Contact-based de-orbiting of satellites by a free-floating space robot.
#[derive(Parser)]
#[command(name = "deorbit", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a chaser model's summary, or its kinematics and dynamics at a state, as JSON.
    #[command(
        after_help = "Examples:\n  deorbit inspect --urdf models/planar_table1.urdf --root planar --ee end_effector\n  deorbit inspect --model ur5_on_base --root free\n  deorbit inspect --scenario examples/ur5_spatial.toml --state state.json\n  deorbit inspect --urdf models/planar_table1.urdf --root planar --ee end_effector --state state.json\n\nSTATE.json holds {\"q\": [...], \"u\": [...], \"tau\": [...] (optional), \"base_wrench\": [...] (optional)}."
    )]
    Inspect(inspect::InspectArgs),
    /// Design the impedance gains from a desired free-space response; print the contact-phase figures.
    #[command(
        after_help = "Examples:\n  deorbit design                      # the paper's example\n  deorbit design --zeta-f 0.8 --omega-nf 1.2 --k-d 50 --k-e 2e4 --f-d 1 --json"
    )]
    Design(design::DesignArgs),
    /// Simulate a scenario (default: the paper's planar example); write summary.json, traces.csv and plots.
    #[command(
        after_help = "Examples:\n  deorbit simulate                          # the paper's example, outputs in out/\n  deorbit simulate examples/paper_planar.toml --out runs/paper\n  deorbit simulate examples/ur5_spatial.toml --replay=ur5.rrd --replay-rate 60\n\nBuilt with --features replay, every run writes replay.rrd (a Rerun recording) unless --no-replay."
    )]
    Simulate(simulate::SimulateArgs),
    /// Print the approach trajectory's coefficients and profile (eq. 28); write plan.csv and a plot.
    #[command(
        after_help = "Examples:\n  deorbit plan                               # the paper's example\n  deorbit plan examples/paper_planar.toml --out out/plan"
    )]
    Plan(plan::PlanArgs),
    /// Re-draw the plots of a run from its traces.csv.
    #[command(after_help = "Example:\n  deorbit plot out/traces.csv --out out/replot")]
    Plot(plot::PlotArgs),
    /// Size a push in orbit from Gauss's equations, without simulating it.
    #[command(
        after_help = "Examples:\n  deorbit mission examples/leo_deorbit.toml                    # the scenario's own push\n  deorbit mission examples/leo_deorbit.toml --lifetime-years 5 --arc-deg 90 --json"
    )]
    Mission(mission::MissionArgs),
    /// Rebuild a run's 3-D replay (Rerun .rrd) from its folder, or check a recording.
    #[command(
        after_help = "Examples:\n  deorbit replay out                        # out/replay.rrd from out/scenario.toml and out/traces.csv\n  deorbit replay out --out ur5.rrd --replay-rate 60\n  deorbit replay out --check out/replay.rrd\n\nThe trace needs the configuration columns: run with simulation.trace_configuration = true.\nOpen a recording with the viewer of the rerun-sdk wheel: pip install rerun-sdk==0.36.3; rerun out/replay.rrd"
    )]
    Replay(replay::ReplayArgs),
    /// Validate a scenario file without running it.
    #[command(after_help = "Example:\n  deorbit check examples/paper_planar.toml")]
    Check(check::CheckArgs),
}

/// Parses the command line and runs the verb.
pub fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(args) => inspect::run(&args),
        Command::Design(args) => design::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Plan(args) => plan::plan(&args),
        Command::Plot(args) => plot::run(&args),
        Command::Mission(args) => mission::run(&args),
        Command::Replay(args) => replay::run(&args),
        Command::Check(args) => check::run(&args),
    };
    result?;
    use std::io::Write as _;
    std::io::stdout().flush().map_err(stdout_error)
}
