//! `deorbit design`: size the impedance from the desired free-space response (`docs/outputs.md`).

use deorbit::control::{DesignParams, ImpedanceDesign};

/// Arguments of `deorbit design`.
#[derive(clap::Args)]
pub struct DesignArgs {
    /// Free-space damping ratio zeta_f.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    zeta_f: f64,
    /// Free-space natural frequency omega_n,f (rad/s).
    #[arg(long, default_value_t = 0.6, allow_negative_numbers = true)]
    omega_nf: f64,
    /// Impedance stiffness k_d (N/m).
    #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
    k_d: f64,
    /// Contact (wrist) stiffness k_e (N/m).
    #[arg(long, default_value_t = 1e4, allow_negative_numbers = true)]
    k_e: f64,
    /// Desired contact force F_d (N).
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    f_d: f64,
    /// A push this far off the face's normal (deg): prints what it asks of the friction
    /// (`docs/friction.md`).
    #[arg(long, allow_negative_numbers = true)]
    push_angle_deg: Option<f64>,
    /// The pad's tangential stiffness k_t (N/m) for the friction's demand (default k_e).
    #[arg(long, allow_negative_numbers = true)]
    k_t: Option<f64>,
    /// A static friction coefficient to set against the demand.
    #[arg(long, allow_negative_numbers = true)]
    mu_s: Option<f64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Robust design over an uncertainty set (`docs/robust.md`): search the set's design
    /// variables, then certify the result and the scenario's own design; needs --out.
    #[arg(long, value_name = "SET.toml")]
    robust: Option<std::path::PathBuf>,
    /// The robust design's output folder (robust.json, margins.svg/png, robust_scenario.toml).
    #[arg(long, value_name = "DIR", requires = "robust")]
    out: Option<std::path::PathBuf>,
    /// Space-filling points of the certificate (the set's `certificate.samples`, 1000 unless
    /// it says).
    #[arg(long, requires = "robust")]
    samples: Option<usize>,
    /// Run only shard K of N of the certificates (the same search on every shard) and write its
    /// `shard.json` into --out; `--merge` puts the shards together.
    #[arg(
        long,
        value_name = "K/N",
        requires = "robust",
        conflicts_with = "merge"
    )]
    shard: Option<String>,
    /// Merge the shards' folders into the whole result in --out.
    #[arg(long, value_name = "DIR", num_args = 1.., requires = "robust")]
    merge: Vec<std::path::PathBuf>,
    /// Submit the certificates to Slurm as a job array of --shards shards and a merge job
    /// (`docs/robust.md`); the running binary is copied into --out.
    #[arg(long, requires = "robust", conflicts_with_all = ["shard", "merge"])]
    slurm: bool,
    /// Shards of --slurm.
    #[arg(long, requires = "slurm")]
    shards: Option<usize>,
    /// --slurm's partition.
    #[arg(long, requires = "slurm")]
    partition: Option<String>,
    /// --slurm's time limit per shard (Slurm's formats, e.g. 01:00:00).
    #[arg(long, requires = "slurm")]
    time: Option<String>,
    /// CPUs per shard of --slurm (1).
    #[arg(long, requires = "slurm", default_value_t = 1)]
    cpus_per_task: usize,
    /// With --slurm: write and print the scripts, submit nothing.
    #[arg(long, requires = "slurm")]
    dry_run: bool,
}

/// Runs the verb.
pub fn run(args: &DesignArgs) -> anyhow::Result<()> {
    if let Some(set) = &args.robust {
        return robust(args, set);
    }
    let d = ImpedanceDesign::new(DesignParams {
        zeta_f: args.zeta_f,
        omega_nf: args.omega_nf,
        k_d: args.k_d,
        k_e: args.k_e,
        f_d: args.f_d,
    })?;
    let undershoot = d.undershoot();
    let v_max = d.envelope_max();
    // The friction's flags are checked before anything is printed.
    let demand = friction_demand(args, &d)?;
    if args.json {
        let mut out = deorbit::output::design_json(&d);
        if let (Some(f), Some(map)) = (demand, out.as_object_mut()) {
            map.insert(
                "friction".into(),
                serde_json::json!({
                    "push_angle_deg": args.push_angle_deg,
                    "k_t": f.1,
                    "demand_steady": f.0.steady,
                    "demand_peak": f.0.peak(),
                    "normal_dip": f.0.normal_dip,
                }),
            );
        }
        say!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    let opt = |v: Option<f64>, unit: &str| {
        v.map(|x| format!("{x:.4e} {unit}"))
            .unwrap_or_else(|| "none (zeta_c >= 1)".into())
    };
    say!(
        "impedance design (zeta_f = {}, omega_nf = {} rad/s, k_d = {} N/m, k_e = {} N/m, F_d = {} N)",
        d.params.zeta_f,
        d.params.omega_nf,
        d.params.k_d,
        d.params.k_e,
        d.params.f_d
    );
    say!("  m_d       {:>14.4} kg        eq. (29)", d.m_d);
    say!("  b_d       {:>14.4} N s/m     eq. (30)", d.b_d);
    say!("  k_d       {:>14.4} N/m", d.params.k_d);
    say!("  zeta_c    {:>14.4}           eq. (49)", d.zeta_c);
    say!("  omega_nc  {:>14.4} rad/s     eq. (50)", d.omega_nc);
    say!("  e_ss      {:>14.4e} m         eq. (46)", d.e_ss);
    say!("  v_d       {:>14.4e} m/s       eq. (55)", d.v_d);
    say!(
        "  A_c,min   {:>14.4e} m         eq. (56)",
        d.amplitude_min()
    );
    say!(
        "  e_u,c     {:>24}   eq. (57){}",
        opt(undershoot.map(|u| u.0), "m"),
        undershoot
            .map(|u| format!(" at t_u = {:.4} s", u.1))
            .unwrap_or_default()
    );
    say!(
        "  v_max     {:>24}   contact kept for impact velocities in (0, v_max]{}",
        opt(v_max, "m/s"),
        v_max
            .map(|v| format!(" = {:.2} v_d", v / d.v_d))
            .unwrap_or_default()
    );
    if let Some((demand, k_t)) = demand {
        report_friction(args, &demand, k_t)?;
    }
    Ok(())
}

/// `--robust`: the options handed to `cli/robust.rs`.
fn robust(args: &DesignArgs, set: &std::path::Path) -> anyhow::Result<()> {
    super::robust::run(
        set,
        &super::robust::Options {
            out: args.out.as_deref(),
            samples: args.samples,
            json: args.json,
            shard: args.shard.as_deref(),
            merge: &args.merge,
            slurm: args.slurm.then_some(super::robust::Slurm {
                shards: args.shards,
                partition: args.partition.as_deref(),
                time: args.time.as_deref(),
                cpus_per_task: args.cpus_per_task,
                dry_run: args.dry_run,
            }),
        },
    )
}

/// With `--push-angle-deg`: what the push asks of a stuck pad (`docs/friction.md`) and the
/// `k_t` it was taken with; the flags checked.
fn friction_demand(
    args: &DesignArgs,
    d: &ImpedanceDesign,
) -> anyhow::Result<Option<(deorbit::control::FrictionDemand, f64)>> {
    let Some(angle) = args.push_angle_deg else {
        if args.k_t.is_some() || args.mu_s.is_some() {
            anyhow::bail!(
                "--k-t and --mu-s need --push-angle-deg (the push's angle from the normal)"
            );
        }
        return Ok(None);
    };
    let max = deorbit::control::MAX_PUSH_ANGLE_DEG;
    if !(angle.is_finite() && angle.abs() <= max) {
        anyhow::bail!("--push-angle-deg {angle} is outside [-{max}, {max}] deg");
    }
    let k_t = args.k_t.unwrap_or(d.params.k_e);
    if !(k_t.is_finite() && k_t > 0.0) {
        anyhow::bail!("--k-t {k_t} must be positive and finite (N/m)");
    }
    if let Some(mu) = args.mu_s
        && !(mu.is_finite() && mu >= 0.0)
    {
        anyhow::bail!("--mu-s {mu} must be finite and non-negative");
    }
    Ok(Some((d.friction_demand(angle.to_radians(), k_t), k_t)))
}

/// The friction's lines of the table, against `--mu-s` when given.
fn report_friction(
    args: &DesignArgs,
    demand: &deorbit::control::FrictionDemand,
    k_t: f64,
) -> anyhow::Result<()> {
    say!(
        "  friction  a push {} deg off the normal asks |f_t| / F_n = {:.4} in steady state, {:.4} at the first undershoot (the normal force dips to {:.3} of F_ss; k_t = {k_t} N/m)",
        args.push_angle_deg.unwrap_or(0.0),
        demand.steady,
        demand.peak(),
        demand.normal_dip
    );
    if let Some(mu) = args.mu_s {
        let margin = deorbit::control::FRICTION_MARGIN;
        say!("  mu_s = {mu}: {:.3} times the peak", mu / demand.peak());
        if mu < margin * demand.peak() {
            say!(
                "warning: mu_s = {mu} is under {margin} times the peak the push asks: the pad may slip"
            );
        }
    }
    Ok(())
}
