//! Argument parsing and dispatch.

use clap::{Parser, Subcommand};

mod inspect;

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
        after_help = "Examples:\n  deorbit inspect --urdf models/planar_table1.urdf --root planar --ee end_effector\n  deorbit inspect --urdf models/planar_table1.urdf --root planar --ee end_effector --state state.json\n\nSTATE.json holds {\"q\": [...], \"u\": [...], \"tau\": [...] (optional), \"base_wrench\": [...] (optional)}."
    )]
    Inspect(inspect::InspectArgs),
}

/// Parses the command line and runs the verb.
pub fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Inspect(args) => inspect::run(&args),
    }
}
