//! A replay rebuilt from a run folder: its `scenario.toml` (the resolved copy `simulate` writes)
//! and its `traces.csv` with the configuration columns (`simulation.trace_configuration`).
//! Frames are the trace rows nearest the frame grid (at or after each grid time); contact onset
//! and loss are marked at the first row with `in_contact` changed, so to the trace's interval.

use std::path::{Path, PathBuf};

use deorbit_sim::column;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::{FrameData, Recorder, ReplayError, ReplayOptions, Scene};
use crate::scenario::ScenarioFile;

/// Column positions in a trace with the configuration.
struct Columns {
    t: usize,
    error: usize,
    f_ext: usize,
    f_des: usize,
    in_contact: usize,
    tau: Vec<usize>,
    base: Option<[usize; 6]>,
    tracking: usize,
    condition: usize,
    target: [usize; 3],
    q: Vec<usize>,
    attitude: [usize; 4],
    lvlh: Option<[usize; 4]>,
    /// With friction: the force along the two tangent axes, the limit and the stick state, and
    /// the axes (target body frame).
    friction: Option<([usize; 4], [Vector3<f64>; 2])>,
}

fn find(columns: &[String], name: &str) -> Option<usize> {
    columns.iter().position(|c| c == name)
}

impl Columns {
    fn new(columns: &[String], scene: &Scene) -> Result<Self, String> {
        let get =
            |name: &str| find(columns, name).ok_or_else(|| format!("missing column '{name}'"));
        let many = |names: Vec<String>| names.iter().map(|n| get(n)).collect::<Result<Vec<_>, _>>();
        let four = |p: &str| -> Result<[usize; 4], String> {
            Ok([
                get(&format!("{p}w"))?,
                get(&format!("{p}x"))?,
                get(&format!("{p}y"))?,
                get(&format!("{p}z"))?,
            ])
        };
        let nq = scene.model.nq();
        if find(columns, &column::q(1)).is_none() && nq > 0 {
            return Err(
                "has no configuration columns (q_1 ...): run the scenario with \
                        simulation.trace_configuration = true to replay it from its trace"
                    .into(),
            );
        }
        let base = if scene.model.root().base_dofs() > 0 {
            let n = [
                "base_force_x",
                "base_force_y",
                "base_force_z",
                "base_torque_x",
                "base_torque_y",
                "base_torque_z",
            ];
            Some([
                get(n[0])?,
                get(n[1])?,
                get(n[2])?,
                get(n[3])?,
                get(n[4])?,
                get(n[5])?,
            ])
        } else {
            None
        };
        Ok(Self {
            t: get(column::T.name)?,
            error: get(column::CONTACT_ERROR.name)?,
            f_ext: get(column::F_EXT.name)?,
            f_des: get(column::F_DES.name)?,
            in_contact: get(column::IN_CONTACT.name)?,
            tau: many((1..=scene.num_joints).map(column::tau).collect())?,
            base,
            tracking: get(column::TRACKING_ERROR.name)?,
            condition: get(column::W_CONDITION.name)?,
            target: [
                get(column::TARGET_X.name)?,
                get(column::TARGET_Y.name)?,
                get(column::TARGET_Z.name)?,
            ],
            q: many((1..=nq).map(column::q).collect())?,
            attitude: four("target_q")?,
            lvlh: if scene.orbit {
                Some(four("lvlh_q")?)
            } else {
                None
            },
            friction: match scene.friction_axes {
                Some(axes) => Some((
                    [
                        get(column::FRICTION_T1.name)?,
                        get(column::FRICTION_T2.name)?,
                        get(column::FRICTION_LIMIT.name)?,
                        get(column::STUCK.name)?,
                    ],
                    axes,
                )),
                None => None,
            },
        })
    }

    fn quaternion(row: &[f64], i: &[usize; 4]) -> UnitQuaternion<f64> {
        UnitQuaternion::from_quaternion(Quaternion::new(row[i[0]], row[i[1]], row[i[2]], row[i[3]]))
    }

    fn frame(&self, row: &[f64]) -> FrameData {
        let v = |i: [usize; 3]| Vector3::new(row[i[0]], row[i[1]], row[i[2]]);
        let (base_force, base_torque) = match self.base {
            Some(b) => (v([b[0], b[1], b[2]]), v([b[3], b[4], b[5]])),
            None => (Vector3::zeros(), Vector3::zeros()),
        };
        FrameData {
            t: row[self.t],
            q: self.q.iter().map(|&i| row[i]).collect(),
            target_position: v(self.target),
            target_attitude: Self::quaternion(row, &self.attitude),
            error: row[self.error],
            force: row[self.f_ext],
            f_des: row[self.f_des],
            base_force,
            base_torque,
            tau: self.tau.iter().map(|&i| row[i]).collect(),
            tracking_error: row[self.tracking],
            condition: row[self.condition],
            world_to_view: self
                .lvlh
                .map_or_else(UnitQuaternion::identity, |l| Self::quaternion(row, &l)),
            friction: self.friction.map(|(i, [t1, t2])| {
                let attitude = Self::quaternion(row, &self.attitude);
                super::recorder::FrameFriction {
                    force: attitude * (t1 * row[i[0]] + t2 * row[i[1]]),
                    limit: row[i[2]],
                    stuck: row[i[3]] > 0.5,
                }
            }),
        }
    }
}

fn run_err(path: &Path, message: impl std::fmt::Display) -> ReplayError {
    ReplayError::Run {
        path: path.display().to_string(),
        message: message.to_string(),
    }
}

/// Rebuilds the replay of the run in `run_dir` at `options.path` (module docs); returns the path
/// and the frame count.
pub fn rebuild(run_dir: &Path, options: &ReplayOptions) -> Result<(PathBuf, usize), ReplayError> {
    let scenario_path = run_dir.join("scenario.toml");
    let text = crate::scenario::read_text_bounded(
        &scenario_path,
        crate::scenario::SCENARIO_LIMIT,
        "a scenario file",
    )
    .map_err(|e| {
        run_err(
            &scenario_path,
            format!("{e} (a run folder of `deorbit simulate` holds it)"),
        )
    })?;
    let name = scenario_path.display().to_string();
    let file = ScenarioFile::parse(&text, &name).map_err(|e| run_err(&scenario_path, e))?;
    let model = file
        .build(run_dir, &name)
        .map_err(|e| run_err(&scenario_path, e))?;
    let file = options.with_mesh_path(&file);
    let scene = Scene::new(&file, run_dir, &model)?;
    let interval = options.interval(model.scenario().duration)?;
    let trace_path = run_dir.join("traces.csv");
    if !trace_path.is_file() {
        return Err(run_err(
            &trace_path,
            "not found: the run wrote no trace (simulation.trace_interval = 0)",
        ));
    }
    let mut recorder = Recorder::create(&options.path, scene)?;
    let mut state = Rebuild {
        interval,
        next: 0.0,
        grid: 0,
        contact: None,
        last_row: Vec::new(),
        last_pending: false,
        columns: None,
        error: None,
    };
    crate::tracefile::stream_trace_csv(&trace_path, |columns, row| {
        state.row(&mut recorder, &trace_path, columns, row)
    })
    .map_err(|e| run_err(&trace_path, e))?;
    if let Some(e) = state.error {
        return Err(e);
    }
    // The last row, when the grid missed it.
    if let (true, Some(c)) = (state.last_pending, state.columns.as_ref()) {
        recorder.frame(&c.frame(&state.last_row))?;
    }
    let frames = recorder.frames();
    if frames == 0 {
        return Err(run_err(&trace_path, "has no rows"));
    }
    Ok((recorder.finish()?, frames))
}

struct Rebuild {
    interval: f64,
    next: f64,
    grid: usize,
    contact: Option<bool>,
    /// The last row read, and whether it is not yet a frame.
    last_row: Vec<f64>,
    last_pending: bool,
    columns: Option<Columns>,
    error: Option<ReplayError>,
}

impl Rebuild {
    fn row(&mut self, rec: &mut Recorder, path: &Path, columns: &[String], row: &[f64]) {
        if self.error.is_some() {
            return;
        }
        if let Err(e) = self.try_row(rec, path, columns, row) {
            self.error = Some(e);
        }
    }

    fn try_row(
        &mut self,
        rec: &mut Recorder,
        path: &Path,
        columns: &[String],
        row: &[f64],
    ) -> Result<(), ReplayError> {
        if self.columns.is_none() {
            self.columns = Some(Columns::new(columns, rec.scene()).map_err(|m| run_err(path, m))?);
        }
        let c = self.columns.as_ref().expect("set above");
        let f = c.frame(row);
        let t = f.t;
        let eps = 1e-9 * (1.0 + t.abs());
        let in_contact = row[c.in_contact] > 0.5;
        if self.contact.is_some_and(|was| was != in_contact) {
            rec.event(t, in_contact, &f)?;
        }
        self.contact = Some(in_contact);
        let mut pending = true;
        if t + eps >= self.next {
            rec.frame(&f)?;
            pending = false;
            while self.next <= t + eps {
                self.grid += 1;
                self.next = self.grid as f64 * self.interval;
            }
        }
        self.last_row.clear();
        self.last_row.extend_from_slice(row);
        self.last_pending = pending;
        Ok(())
    }
}
