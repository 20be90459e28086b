//! `deorbit inspect`: the JSON contract for outside tools (`docs/outputs.md`).

use std::path::PathBuf;

use anyhow::{Context, bail};
use deorbit::kinematics::{ChaserModel, EndEffector, RootJoint};
use deorbit::state::StateFile;
use nalgebra::Isometry3;
use serde_json::json;

/// Arguments of `deorbit inspect`.
#[derive(clap::Args)]
pub struct InspectArgs {
    /// URDF file of the chaser (with --root).
    #[arg(long, conflicts_with_all = ["model", "scenario"], required_unless_present_any = ["model", "scenario"])]
    urdf: Option<PathBuf>,
    /// A built-in chaser: planar_table1, ur5_on_base or kinova_on_base (with --root).
    #[arg(long, conflicts_with = "scenario")]
    model: Option<String>,
    /// A scenario file: its chaser, with its end-effector frame (link and offset).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Root joint: fixed, planar or free (with --urdf or --model).
    #[arg(long, value_parser = parse_root)]
    root: Option<RootJoint>,
    /// End-effector link (its own frame, no tool offset; for a scenario, instead of its frame).
    #[arg(long)]
    ee: Option<String>,
    /// JSON state {"q", "u", "tau"?, "base_wrench"?}: print kinematics and dynamics there.
    #[arg(long)]
    state: Option<PathBuf>,
}

fn parse_root(s: &str) -> Result<RootJoint, String> {
    s.parse()
}

/// The chaser to inspect, and the end-effector frame of a scenario.
fn chaser(args: &InspectArgs) -> anyhow::Result<(ChaserModel, Option<EndEffector>)> {
    if let Some(path) = &args.scenario {
        if args.root.is_some() {
            bail!("--root comes from the scenario (chaser.root); leave it out with --scenario");
        }
        let s = deorbit::scenario::load(path)?.into_scenario();
        return Ok((s.chaser, Some(s.ee)));
    }
    let Some(root) = args.root else {
        bail!("--root fixed|planar|free is needed with --urdf or --model");
    };
    if let Some(name) = &args.model {
        let m = deorbit::scenario::builtin_model(name, root)
            .map_err(|m| anyhow::anyhow!("--model: {m}"))?;
        return Ok((m, None));
    }
    let urdf = args.urdf.as_ref().expect("clap requires one source");
    let m =
        ChaserModel::from_urdf_file(urdf, root).with_context(|| format!("{}", urdf.display()))?;
    Ok((m, None))
}

/// Runs the verb.
pub fn run(args: &InspectArgs) -> anyhow::Result<()> {
    let (model, scenario_ee) = chaser(args)?;
    let ee = match &args.ee {
        Some(link) => Some(model.end_effector(link, Isometry3::identity())?),
        None => scenario_ee,
    };
    let Some(state_path) = &args.state else {
        let out = json!({
            "schema_version": 1,
            "root": model.root().name(),
            "links": model.link_names(),
            "joints": model.joint_names(),
            "total_mass": model.total_mass(),
            "nq": model.nq(),
            "nv": model.nv(),
        });
        say!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    };
    let Some(ee) = ee else {
        bail!("--state needs --ee LINK (or --scenario, whose end-effector frame is used)");
    };
    let text = deorbit::scenario::read_text_bounded(
        state_path,
        deorbit::scenario::SCENARIO_LIMIT,
        "a state file",
    )
    .with_context(|| format!("cannot read {}", state_path.display()))?;
    let name = state_path.display().to_string();
    let out = StateFile::parse(&text, &name)?.evaluate(&model, &ee, &name)?;
    say!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}
