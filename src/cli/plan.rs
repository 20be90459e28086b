//! `deorbit plan`: the approach trajectory's coefficients and profile (eq. 28), `plan.csv` and a
//! plot.

use std::path::PathBuf;

use deorbit::kinematics::TaskSpace;
use deorbit::output::write_atomic;
use deorbit::plot::plot_plan;

fn load(path: &Option<PathBuf>) -> anyhow::Result<deorbit::sim::RunModel> {
    Ok(match path {
        None => deorbit::scenario::paper_planar()?,
        Some(p) => deorbit::scenario::load(p)?,
    })
}

/// Arguments of `deorbit plan`.
#[derive(clap::Args)]
pub struct PlanArgs {
    /// Scenario file (TOML); default: the paper's planar example.
    scenario: Option<PathBuf>,
    /// Output folder for plan.csv and the plot.
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

/// Runs `plan`.
pub fn plan(args: &PlanArgs) -> anyhow::Result<()> {
    let model = load(&args.scenario)?;
    let (scenario, plan) = (model.scenario(), model.plan());
    let labels: &[&str] = match scenario.space {
        TaskSpace::Planar => &["x_n (m)", "y_n (m)", "theta (rad)"],
        TaskSpace::Spatial => &[
            "x_n (m)",
            "y_n (m)",
            "z_n (m)",
            "roll (rad)",
            "pitch (rad)",
            "yaw (rad)",
        ],
    };
    say!(
        "approach plan of {}: {:?} polynomial, T = {} s, impact velocity {:.4e} m/s along n",
        scenario.name,
        plan.order,
        plan.duration,
        plan.impact_velocity
    );
    say!(
        "components are the end-effector pose relative to the contact pose, in the contact frame {{n}} (fixed to the target: it moves and turns with it); p(t) = sum c_k t^k"
    );
    say!(
        "  {:<12} {:>13} {:>13} {:>13} {:>13} {:>13} {:>13}",
        "component",
        "c0",
        "c1",
        "c2",
        "c3",
        "c4",
        "c5"
    );
    for (l, c) in labels.iter().zip(&plan.components) {
        let k = c.coefficients;
        say!(
            "  {:<12} {:>13.5e} {:>13.5e} {:>13.5e} {:>13.5e} {:>13.5e} {:>13.5e}",
            l,
            k[0],
            k[1],
            k[2],
            k[3],
            k[4],
            k[5]
        );
    }
    let sampled = sample(plan, labels);
    // Under the folder's lock, staged and moved in beside what is there, as `simulate` writes.
    let out = deorbit::files::RunDir::open(&args.out)?;
    write_atomic(&out.staging().join("plan.csv"), sampled.csv.as_bytes())?;
    plot_plan(
        out.staging(),
        &sampled.t,
        labels,
        &sampled.values,
        &sampled.rates,
    )?;
    let files = out.commit_add("plan")?;
    say!(
        "wrote plan.csv and {} plot files to {}",
        files.len() - 1,
        args.out.display()
    );
    Ok(())
}

/// The plan sampled over its duration: the times, each component's values and rates, and the
/// CSV of them (a column pair per component, named from `labels`).
struct Sampled {
    t: Vec<f64>,
    values: Vec<Vec<f64>>,
    rates: Vec<Vec<f64>>,
    csv: String,
}

/// The plan at 501 times over its duration.
fn sample(plan: &deorbit::planner::ApproachPlan, labels: &[&str]) -> Sampled {
    let n = 501;
    let t: Vec<f64> = (0..n)
        .map(|i| plan.duration * i as f64 / (n - 1) as f64)
        .collect();
    let dim = plan.components.len();
    let mut values = vec![Vec::with_capacity(n); dim];
    let mut rates = vec![Vec::with_capacity(n); dim];
    let mut csv = String::from("t");
    for l in labels {
        csv.push_str(&format!(
            ",{},{}_rate",
            l.split(' ').next().unwrap_or(l),
            l.split(' ').next().unwrap_or(l)
        ));
    }
    csv.push('\n');
    for &ti in &t {
        csv.push_str(&format!("{ti:e}"));
        for (k, c) in plan.components.iter().enumerate() {
            let (p, v, _) = c.sample(ti);
            values[k].push(p);
            rates[k].push(v);
            csv.push_str(&format!(",{p:e},{v:e}"));
        }
        csv.push('\n');
    }
    Sampled {
        t,
        values,
        rates,
        csv,
    }
}
