//! `deorbit inspect`: the JSON contract for outside tools (`docs/outputs.md`).

use std::path::PathBuf;

use anyhow::{Context, bail};
use deorbit::dynamics::DynamicsWorkspace;
use deorbit::kinematics::{ChaserModel, EndEffector, RootJoint};
use faer::Mat;
use nalgebra::Isometry3;
use serde::Deserialize;
use serde_json::{Value, json};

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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateFile {
    q: Vec<f64>,
    u: Vec<f64>,
    #[serde(default)]
    tau: Option<Vec<f64>>,
    #[serde(default)]
    base_wrench: Option<Vec<f64>>,
}

fn matrix(m: &Mat<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|r| Value::Array((0..m.ncols()).map(|c| json!(m[(r, c)])).collect()))
            .collect(),
    )
}

/// The chaser to inspect, and the end-effector frame of a scenario.
fn chaser(args: &InspectArgs) -> anyhow::Result<(ChaserModel, Option<EndEffector>)> {
    if let Some(path) = &args.scenario {
        if args.root.is_some() {
            bail!("--root comes from the scenario (chaser.root); leave it out with --scenario");
        }
        let s = deorbit::scenario::load(path)?;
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
    let text = std::fs::read_to_string(state_path)
        .with_context(|| format!("cannot read {}", state_path.display()))?;
    let state: StateFile = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a valid state file", state_path.display()))?;
    let nv = model.nv();
    let nb = model.root().base_dofs();
    let mut force = vec![0.0; nv];
    if let Some(tau) = &state.tau {
        if tau.len() != nv - nb {
            bail!(
                "{}: tau has {} entries, the model has {} joints",
                state_path.display(),
                tau.len(),
                nv - nb
            );
        }
        force[nb..].copy_from_slice(tau);
    }
    if let Some(w) = &state.base_wrench {
        if w.len() != nb {
            bail!(
                "{}: base_wrench has {} entries, a {} root takes {nb}",
                state_path.display(),
                w.len(),
                model.root().name()
            );
        }
        force[..nb].copy_from_slice(w);
    }
    if let Some(i) = force.iter().position(|v| !v.is_finite()) {
        bail!(
            "{}: generalized force entry {i} is not finite",
            state_path.display()
        );
    }
    let mut dy = DynamicsWorkspace::new(&model);
    dy.update(&model, &state.q, &state.u)
        .with_context(|| format!("{}", state_path.display()))?;
    let mut jv = Mat::<f64>::zeros(6, nv);
    dy.kin.ee_jacobian(&model, &ee, jv.as_mut());
    let jdot_u = dy.kin.ee_bias_acceleration(&ee);
    let pose = dy.kin.ee_pose(&ee);
    let momentum = dy.momentum(&model);
    let mut u_dot = vec![0.0; nv];
    dy.forward_dynamics(&model, &force, &mut u_dot)?;
    let q = pose.rotation;
    let out = json!({
        "schema_version": 1,
        "nq": model.nq(),
        "nv": nv,
        "H": matrix(&dy.h),
        "c": dy.c,
        "J_v": matrix(&jv),
        "J_dot_u": jdot_u.as_slice(),
        "ee_position": pose.translation.vector.as_slice(),
        "ee_quaternion_wxyz": [q.w, q.i, q.j, q.k],
        "com": momentum.com.as_slice(),
        "linear_momentum": momentum.linear.as_slice(),
        "angular_momentum": momentum.angular.as_slice(),
        "kinetic_energy": momentum.kinetic_energy,
        "u_dot": u_dot,
    });
    say!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}
