//! `deorbit mission`: size a scenario's push in orbit from Gauss's equations, without
//! simulating it (`deorbit::mission`).

use std::path::PathBuf;

use deorbit::mission::{MissionRequest, mission_json, size};
use deorbit::orbit::{Goal, Mission, MissionResult, PushDirection, Schedule, Stop};

/// Push direction on the command line.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum Direction {
    /// Along LVLH -y (a target held in LVLH).
    RetrogradeLvlh,
    /// Against the velocity.
    AntiVelocity,
}

/// Arguments of `deorbit mission`.
#[derive(clap::Args)]
pub struct MissionArgs {
    /// Scenario file (TOML) with an [orbit] table.
    scenario: PathBuf,
    /// Stop when the perigee altitude is down to this (km).
    #[arg(long, group = "goal")]
    perigee_km: Option<f64>,
    /// Stop when the lifetime estimate is down to this (years).
    #[arg(long, group = "goal")]
    lifetime_years: Option<f64>,
    /// Stop after this push time (s). Default goal: the scenario's own push, from the end of
    /// the approach to the end of the run.
    #[arg(long, group = "goal")]
    duration: Option<f64>,
    /// Push only on an arc of this width (deg) per orbit, centred on the apogee; default:
    /// continuously.
    #[arg(long)]
    arc_deg: Option<f64>,
    /// Push direction.
    #[arg(long, value_enum, default_value = "retrograde-lvlh")]
    direction: Direction,
    /// Longest time in orbit to try (days).
    #[arg(long, default_value_t = 30.0)]
    max_days: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs the verb.
pub fn run(args: &MissionArgs) -> anyhow::Result<()> {
    let scenario = deorbit::scenario::load(&args.scenario)?;
    let (m, r) = size(scenario.scenario(), &request_of(args))?;
    if args.json {
        say!("{}", serde_json::to_string_pretty(&mission_json(&m, &r))?);
        return Ok(());
    }
    say!(
        "{}: push {:.4} N (F_ss = F_d k_e / (k_d + k_e)) on a {} kg target by a {:.1} kg chaser, {}",
        scenario.scenario().name,
        m.force,
        m.target_mass,
        m.chaser_mass,
        match m.schedule {
            Schedule::Continuous => "continuous".to_string(),
            Schedule::Arc { width } => format!("on a {:.1} deg arc per orbit", width.to_degrees()),
        }
    );
    match r.stop {
        Stop::Goal => {}
        Stop::Entry => say!(
            "  ENTERS BEFORE THE GOAL: the perigee fell to the entry altitude ({:.1} km, orbit.entry_altitude) after {:.3} h of push, so the target enters within this orbit; the figures are at that point",
            m.entry_altitude / 1e3,
            r.push_time / 3600.0
        ),
        Stop::Horizon => say!(
            "  GOAL NOT REACHED within {} days (--max-days): the figures are where the push stopped",
            args.max_days
        ),
    }
    print_figures(&m, &r)
}

/// The mission the arguments ask for.
fn request_of(args: &MissionArgs) -> MissionRequest {
    let goal = match (args.perigee_km, args.lifetime_years, args.duration) {
        (Some(km), _, _) => Some(Goal::PerigeeAltitude(km * 1e3)),
        (_, Some(y), _) => Some(Goal::Lifetime(y)),
        (_, _, Some(s)) => Some(Goal::Duration(s)),
        _ => None,
    };
    MissionRequest {
        direction: match args.direction {
            Direction::RetrogradeLvlh => PushDirection::RetrogradeLvlh,
            Direction::AntiVelocity => PushDirection::AntiVelocity,
        },
        schedule: match args.arc_deg {
            Some(w) => Schedule::Arc {
                width: w.to_radians(),
            },
            None => Schedule::Continuous,
        },
        goal,
        max_time: args.max_days * 86_400.0,
    }
}

/// The sized mission's figures, one per line.
fn print_figures(m: &Mission, r: &MissionResult) -> anyhow::Result<()> {
    let km = |v: f64| v / 1e3;
    let line = |k: &str, v: String| format!("  {k:<24} {v}");
    say!(
        "{}",
        line(
            "push time",
            format!("{:.1} s ({:.3} h)", r.push_time, r.push_time / 3600.0)
        )
    );
    say!(
        "{}",
        line(
            "time in orbit",
            format!(
                "{:.1} s ({:.3} orbits)",
                r.elapsed,
                r.elapsed / m.elements.period(m.earth.mu)
            )
        )
    );
    say!("{}", line("delta-v", format!("{:.4} m/s", r.delta_v)));
    let fig = |f: &[f64; 4]| {
        format!(
            "{:.3} x {:.3} km (a = {:.3} km, e = {:.5})",
            km(f[2]),
            km(f[3]),
            km(f[0]),
            f[1]
        )
    };
    say!("{}", line("orbit before", fig(&r.initial)));
    say!("{}", line("orbit after", fig(&r.last)));
    say!(
        "{}",
        line("chaser thrust", format!("{:.4} N", r.chaser_thrust))
    );
    say!(
        "{}",
        line(
            "propellant",
            format!("{:.4} kg (Isp {} s)", r.propellant, m.isp)
        )
    );
    say!(
        "{}",
        line(
            "lifetime",
            format!(
                "{:.2} years before, {:.2} years after (static atmosphere, C_D A / m = {:.4} m^2/kg)",
                r.lifetime_before, r.lifetime_after, m.ballistic
            )
        )
    );
    Ok(())
}
