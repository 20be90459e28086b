//! `deorbit check`: validate a scenario file without running it: every check `simulate` runs
//! before it steps, and its first step (`deorbit::scenario::first_step`), so a file `check`
//! accepts does not fail at t = 0.

use std::path::PathBuf;

/// Arguments of `deorbit check`.
#[derive(clap::Args)]
pub struct CheckArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
}

/// Runs `check`.
pub fn run(args: &CheckArgs) -> anyhow::Result<()> {
    let (model, file) = deorbit::scenario::load_with_copy(&args.scenario)?;
    file.first_step(
        &model,
        std::path::Path::new("."),
        &args.scenario.display().to_string(),
    )?;
    let (s, d) = (model.scenario(), model.design());
    say!(
        "ok: {} ({}): {} root, {} joints, nv = {}, target {} kg; v_d = {:.4e} m/s, T = {} s, run to {} s",
        args.scenario.display(),
        s.name,
        s.chaser.root().name(),
        s.chaser.num_joints(),
        s.chaser.nv(),
        deorbit::scenario::number(s.target.mass),
        d.v_d,
        s.trajectory.duration,
        s.duration
    );
    // The plan itself, before any run: an impact velocity outside (0, v_max] loses contact.
    if let (Some(v), Some(v_max)) = (s.trajectory.impact_velocity, d.envelope_max())
        && v > v_max
    {
        say!(
            "warning: trajectory.impact_velocity = {v:.4e} m/s is outside the contact-retention envelope (0, {v_max:.4e}] m/s: contact may be lost"
        );
    }
    if let Some(l) = model.sampled_loop() {
        report_sampled_loop(l)?;
    }
    if let Some(demand) = model.friction_demand() {
        report_friction(&model, &demand)?;
    }
    Ok(())
}

/// What the push asks of the friction (`docs/friction.md`) against `contact.mu_s`, and the
/// warnings: a margin under [`deorbit::control::FRICTION_MARGIN`], a touchdown that slides.
fn report_friction(
    model: &deorbit::sim::RunModel,
    demand: &deorbit::control::FrictionDemand,
) -> anyhow::Result<()> {
    let s = model.scenario();
    let cos = model.controller_config().push_cosine();
    say!(
        "friction (docs/friction.md): the push, {:.4} deg off the normal, asks |f_t| / F_n = {:.4} in steady state and {:.4} at the first undershoot, where the normal force dips to {:.3} of F_ss",
        cos.acos().to_degrees(),
        demand.steady,
        demand.peak(),
        demand.normal_dip
    );
    let tangential = model.planned_impact_velocity() * cos.acos().tan();
    if tangential > 0.0 {
        say!(
            "  it touches down sliding at {tangential:.4e} m/s along the face (v_d tan theta): with no normal force yet, the pad slips until that force has grown, whatever mu_s"
        );
    }
    match s.contact.friction {
        Some(f) => {
            let margin = deorbit::control::FRICTION_MARGIN;
            let ratio = f.mu_s / demand.peak();
            say!("  contact.mu_s = {}: {ratio:.3} times the peak", f.mu_s);
            if ratio < margin {
                say!(
                    "warning: contact.mu_s = {} is under {margin} times the peak the push asks: the pad may slip",
                    f.mu_s
                );
            }
        }
        None => say!(
            "  the contact is frictionless: on it the law's stiffness holds the tangential part, and the pad settles F_d tan(theta) / k_d along the face"
        ),
    }
    Ok(())
}

/// The sampled loop's set-up assessment (`docs/sampled-control.md`): both phases' spectral
/// radius and bound, then the warning when one is unstable.
fn report_sampled_loop(l: &deorbit::sim::SampledLoop) -> anyhow::Result<()> {
    say!(
        "sampled loop at controller.period = {} s (docs/sampled-control.md):\n  free space: {}\n  contact: {} (estimated with the end-effector's mass along the normal at q0, {:.4} kg; the run assesses it again at contact onset)",
        deorbit::scenario::number(l.period),
        l.free.describe(),
        l.contact.describe(),
        l.effective_mass
    );
    if let Some(w) = l.warning() {
        say!("warning: {}", deorbit::scenario::render(&w));
    }
    Ok(())
}
