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
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs the verb.
pub fn run(args: &DesignArgs) -> anyhow::Result<()> {
    let d = ImpedanceDesign::new(DesignParams {
        zeta_f: args.zeta_f,
        omega_nf: args.omega_nf,
        k_d: args.k_d,
        k_e: args.k_e,
        f_d: args.f_d,
    })?;
    let undershoot = d.undershoot();
    let v_max = d.envelope_max();
    if args.json {
        let out = deorbit::output::design_json(&d);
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
    Ok(())
}
