//! The trace: one schema of columns with units ([`TraceSchema`]), the [`TraceSink`] trait that
//! receives rows as a run goes, and the in-memory recorder [`Trace`]. The root package's streaming
//! CSV writer implements the same trait.

use nalgebra::{UnitQuaternion, Vector3};

use crate::controller::ControlReport;
use crate::plant::{ContactState, PlantState};

/// The version of the trace columns (`TraceSchema`), recorded in `summary.json` as
/// `trace_schema_version`; it changes when a column is added, removed or changes meaning.
pub const TRACE_SCHEMA_VERSION: u32 = 1;

/// One trace column: name and unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Column {
    /// Column name in the CSV header.
    pub name: &'static str,
    /// SI unit ("1" for dimensionless).
    pub unit: &'static str,
    /// What it is.
    pub meaning: &'static str,
}

/// Every fixed trace column by name, for the writers and the readers of a trace (the plots, the
/// replay's rebuild) to name them by: `column::CONTACT_ERROR.name` is `"contact_error"`.
pub mod column {
    use super::Column;

    /// The name of joint `i`'s effort column (1-based): `tau_1`, `tau_2`, ...
    pub fn tau(i: usize) -> String {
        format!("tau_{i}")
    }

    /// The joint (1-based) whose effort column `name` is, if it is one.
    pub fn tau_joint(name: &str) -> Option<usize> {
        name.strip_prefix("tau_")?.parse().ok()
    }

    /// The name of configuration coordinate `i`'s column (1-based): `q_1`, `q_2`, ...
    pub fn q(i: usize) -> String {
        format!("q_{i}")
    }

    /// `t`.
    pub const T: Column = Column {
        name: "t",
        unit: "s",
        meaning: "time",
    };
    /// `contact_error`.
    pub const CONTACT_ERROR: Column = Column {
        name: "contact_error",
        unit: "m",
        meaning: "contact error e, eq. (42)",
    };
    /// `contact_error_rate`.
    pub const CONTACT_ERROR_RATE: Column = Column {
        name: "contact_error_rate",
        unit: "m/s",
        meaning: "its rate",
    };
    /// `f_ext`.
    pub const F_EXT: Column = Column {
        name: "f_ext",
        unit: "N",
        meaning: "normal contact force magnitude",
    };
    /// `f_des`.
    pub const F_DES: Column = Column {
        name: "f_des",
        unit: "N",
        meaning: "desired force magnitude, eq. (45)",
    };
    /// `ee_velocity_n`.
    pub const EE_VELOCITY_N: Column = Column {
        name: "ee_velocity_n",
        unit: "m/s",
        meaning: "end-effector velocity along n",
    };
    /// `target_velocity_n`.
    pub const TARGET_VELOCITY_N: Column = Column {
        name: "target_velocity_n",
        unit: "m/s",
        meaning: "target contact-point velocity along n",
    };
    /// `in_contact`.
    pub const IN_CONTACT: Column = Column {
        name: "in_contact",
        unit: "1",
        meaning: "1 while e > 0, else 0",
    };
    /// `base_force_x`.
    pub const BASE_FORCE_X: Column = Column {
        name: "base_force_x",
        unit: "N",
        meaning: "base thruster force, world x",
    };
    /// `base_force_y`.
    pub const BASE_FORCE_Y: Column = Column {
        name: "base_force_y",
        unit: "N",
        meaning: "base thruster force, world y",
    };
    /// `base_force_z`.
    pub const BASE_FORCE_Z: Column = Column {
        name: "base_force_z",
        unit: "N",
        meaning: "base thruster force, world z",
    };
    /// `base_torque_x`.
    pub const BASE_TORQUE_X: Column = Column {
        name: "base_torque_x",
        unit: "N m",
        meaning: "base torque, world x",
    };
    /// `base_torque_y`.
    pub const BASE_TORQUE_Y: Column = Column {
        name: "base_torque_y",
        unit: "N m",
        meaning: "base torque, world y",
    };
    /// `base_torque_z`.
    pub const BASE_TORQUE_Z: Column = Column {
        name: "base_torque_z",
        unit: "N m",
        meaning: "base torque, world z",
    };
    /// `ee_x`.
    pub const EE_X: Column = Column {
        name: "ee_x",
        unit: "m",
        meaning: "end-effector position, world x",
    };
    /// `ee_y`.
    pub const EE_Y: Column = Column {
        name: "ee_y",
        unit: "m",
        meaning: "end-effector position, world y",
    };
    /// `ee_z`.
    pub const EE_Z: Column = Column {
        name: "ee_z",
        unit: "m",
        meaning: "end-effector position, world z",
    };
    /// `target_x`.
    pub const TARGET_X: Column = Column {
        name: "target_x",
        unit: "m",
        meaning: "target CoM, world x",
    };
    /// `target_y`.
    pub const TARGET_Y: Column = Column {
        name: "target_y",
        unit: "m",
        meaning: "target CoM, world y",
    };
    /// `target_z`.
    pub const TARGET_Z: Column = Column {
        name: "target_z",
        unit: "m",
        meaning: "target CoM, world z",
    };
    /// `tracking_error`.
    pub const TRACKING_ERROR: Column = Column {
        name: "tracking_error",
        unit: "m",
        meaning: "norm of the position part of the task error",
    };
    /// `w_c`.
    pub const W_C: Column = Column {
        name: "w_c",
        unit: "1",
        meaning: "contact-trajectory weight of eq. (44)",
    };
    /// `w_condition`.
    pub const W_CONDITION: Column = Column {
        name: "w_condition",
        unit: "1",
        meaning: "condition estimate of Lambda^-1",
    };
    /// `target_torque_x`.
    pub const TARGET_TORQUE_X: Column = Column {
        name: "target_torque_x",
        unit: "N m",
        meaning: "target attitude-control torque, world x",
    };
    /// `target_torque_y`.
    pub const TARGET_TORQUE_Y: Column = Column {
        name: "target_torque_y",
        unit: "N m",
        meaning: "target attitude-control torque, world y",
    };
    /// `target_torque_z`.
    pub const TARGET_TORQUE_Z: Column = Column {
        name: "target_torque_z",
        unit: "N m",
        meaning: "target attitude-control torque, world z",
    };
    /// `orbit_semi_major_axis`.
    pub const ORBIT_SEMI_MAJOR_AXIS: Column = Column {
        name: "orbit_semi_major_axis",
        unit: "m",
        meaning: "target's osculating semi-major axis (runs in orbit only)",
    };
    /// `orbit_perigee_altitude`.
    pub const ORBIT_PERIGEE_ALTITUDE: Column = Column {
        name: "orbit_perigee_altitude",
        unit: "m",
        meaning: "target's osculating perigee altitude (runs in orbit only)",
    };
    /// `orbit_apogee_altitude`.
    pub const ORBIT_APOGEE_ALTITUDE: Column = Column {
        name: "orbit_apogee_altitude",
        unit: "m",
        meaning: "target's osculating apogee altitude (runs in orbit only)",
    };
    /// `friction_t1`.
    pub const FRICTION_T1: Column = Column {
        name: "friction_t1",
        unit: "N",
        meaning: "friction force on the target along the face's first tangent axis (runs with friction only; `docs/friction.md`)",
    };
    /// `friction_t2`.
    pub const FRICTION_T2: Column = Column {
        name: "friction_t2",
        unit: "N",
        meaning: "the same along the second tangent axis (0 for a planar chaser)",
    };
    /// `friction_limit`.
    pub const FRICTION_LIMIT: Column = Column {
        name: "friction_limit",
        unit: "N",
        meaning: "what the friction can give: `mu_s F_n` while stuck, `mu_k F_n` while slipping",
    };
    /// `slip_velocity_t1`.
    pub const SLIP_VELOCITY_T1: Column = Column {
        name: "slip_velocity_t1",
        unit: "m/s",
        meaning: "the pad's velocity over the face along the first tangent axis",
    };
    /// `slip_velocity_t2`.
    pub const SLIP_VELOCITY_T2: Column = Column {
        name: "slip_velocity_t2",
        unit: "m/s",
        meaning: "the same along the second",
    };
    /// `stuck`.
    pub const STUCK: Column = Column {
        name: "stuck",
        unit: "1",
        meaning: "1 while the pad is in contact and stuck, else 0",
    };
    /// `target_qw`.
    pub const TARGET_QW: Column = Column {
        name: "target_qw",
        unit: "1",
        meaning: "target attitude quaternion, w (configuration traces only)",
    };
    /// `target_qx`.
    pub const TARGET_QX: Column = Column {
        name: "target_qx",
        unit: "1",
        meaning: "target attitude quaternion, x",
    };
    /// `target_qy`.
    pub const TARGET_QY: Column = Column {
        name: "target_qy",
        unit: "1",
        meaning: "target attitude quaternion, y",
    };
    /// `target_qz`.
    pub const TARGET_QZ: Column = Column {
        name: "target_qz",
        unit: "1",
        meaning: "target attitude quaternion, z",
    };
    /// `lvlh_qw`.
    pub const LVLH_QW: Column = Column {
        name: "lvlh_qw",
        unit: "1",
        meaning: "rotation from world axes to the target's LVLH axes, w (in orbit, with the configuration)",
    };
    /// `lvlh_qx`.
    pub const LVLH_QX: Column = Column {
        name: "lvlh_qx",
        unit: "1",
        meaning: "the same, x",
    };
    /// `lvlh_qy`.
    pub const LVLH_QY: Column = Column {
        name: "lvlh_qy",
        unit: "1",
        meaning: "the same, y",
    };
    /// `lvlh_qz`.
    pub const LVLH_QZ: Column = Column {
        name: "lvlh_qz",
        unit: "1",
        meaning: "the same, z",
    };
}

/// What a trace row is computed from: the dense state at the row's time, the contact there and
/// what the law commanded and reported.
pub(crate) struct RowSample<'a> {
    pub t: f64,
    pub contact: &'a ContactState,
    pub report: &'a ControlReport,
    /// The base's thruster force and torque (world) of the command.
    pub base_wrench: (Vector3<f64>, Vector3<f64>),
    pub state: &'a PlantState,
    /// The target's attitude-control torque (world).
    pub target_torque: Vector3<f64>,
    /// In orbit: the target's osculating semi-major axis, perigee and apogee altitudes (NaN
    /// where the state has no elliptic orbit).
    pub elements: [f64; 3],
    /// In orbit: the rotation from world axes to the target's LVLH axes.
    pub world_to_lvlh: UnitQuaternion<f64>,
    /// Where the world origin is in the run's own frame (positions are written from that frame).
    pub origin: Vector3<f64>,
}

/// A fixed trace column with how its value is computed: the one declaration the schema's names,
/// the row writer and the docs check read.
pub(crate) struct Declared {
    pub column: Column,
    pub value: fn(&RowSample<'_>) -> f64,
}

const fn declared(column: Column, value: fn(&RowSample<'_>) -> f64) -> Declared {
    Declared { column, value }
}

/// The columns before the joints' efforts.
pub(crate) const HEAD: [Declared; 8] = [
    declared(column::T, |s| s.t),
    declared(column::CONTACT_ERROR, |s| s.contact.error),
    declared(column::CONTACT_ERROR_RATE, |s| s.contact.error_rate),
    declared(column::F_EXT, |s| s.contact.force),
    declared(column::F_DES, |s| s.report.f_des),
    declared(column::EE_VELOCITY_N, |s| {
        s.contact.normal.dot(&s.contact.ee_twist.fixed_rows::<3>(0))
    }),
    declared(column::TARGET_VELOCITY_N, |s| {
        s.contact.normal.dot(&s.contact.target_point_velocity)
    }),
    declared(column::IN_CONTACT, |s| {
        if s.contact.indicator().0 > 0.0 {
            1.0
        } else {
            0.0
        }
    }),
];

/// The columns after the joints' efforts.
pub(crate) const TAIL: [Declared; 18] = [
    declared(column::BASE_FORCE_X, |s| s.base_wrench.0.x),
    declared(column::BASE_FORCE_Y, |s| s.base_wrench.0.y),
    declared(column::BASE_FORCE_Z, |s| s.base_wrench.0.z),
    declared(column::BASE_TORQUE_X, |s| s.base_wrench.1.x),
    declared(column::BASE_TORQUE_Y, |s| s.base_wrench.1.y),
    declared(column::BASE_TORQUE_Z, |s| s.base_wrench.1.z),
    declared(column::EE_X, |s| s.contact.ee_position.x + s.origin.x),
    declared(column::EE_Y, |s| s.contact.ee_position.y + s.origin.y),
    declared(column::EE_Z, |s| s.contact.ee_position.z + s.origin.z),
    declared(column::TARGET_X, |s| s.state.target.position.x + s.origin.x),
    declared(column::TARGET_Y, |s| s.state.target.position.y + s.origin.y),
    declared(column::TARGET_Z, |s| s.state.target.position.z + s.origin.z),
    declared(column::TRACKING_ERROR, |s| s.report.tracking_error),
    declared(column::W_C, |s| s.report.w_c),
    declared(column::W_CONDITION, |s| s.report.condition),
    declared(column::TARGET_TORQUE_X, |s| s.target_torque.x),
    declared(column::TARGET_TORQUE_Y, |s| s.target_torque.y),
    declared(column::TARGET_TORQUE_Z, |s| s.target_torque.z),
];

/// Appended in runs in orbit: the target's osculating two-body orbit.
pub(crate) const ORBIT: [Declared; 3] = [
    declared(column::ORBIT_SEMI_MAJOR_AXIS, |s| s.elements[0]),
    declared(column::ORBIT_PERIGEE_ALTITUDE, |s| s.elements[1]),
    declared(column::ORBIT_APOGEE_ALTITUDE, |s| s.elements[2]),
];

/// Appended with the configuration (`simulation.trace_configuration`), after `q_1 ... q_nq`.
pub(crate) const FRICTION: [Declared; 6] = [
    declared(column::FRICTION_T1, |s| friction_of(s).law.force.x),
    declared(column::FRICTION_T2, |s| friction_of(s).law.force.y),
    declared(column::FRICTION_LIMIT, |s| friction_of(s).limit),
    declared(column::SLIP_VELOCITY_T1, |s| friction_of(s).slip_velocity.x),
    declared(column::SLIP_VELOCITY_T2, |s| friction_of(s).slip_velocity.y),
    declared(column::STUCK, |s| {
        let stuck = friction_of(s).mode == deorbit_contact::FrictionMode::Stuck;
        if stuck && s.contact.indicator().0 > 0.0 {
            1.0
        } else {
            0.0
        }
    }),
];

/// The friction at a row (a frictionless contact's rows carry no friction columns).
fn friction_of(s: &RowSample<'_>) -> crate::plant::FrictionAt {
    s.contact.friction.unwrap_or_default()
}

pub(crate) const CONFIGURATION: [Declared; 4] = [
    declared(column::TARGET_QW, |s| s.state.target.attitude.w),
    declared(column::TARGET_QX, |s| s.state.target.attitude.i),
    declared(column::TARGET_QY, |s| s.state.target.attitude.j),
    declared(column::TARGET_QZ, |s| s.state.target.attitude.k),
];

/// Appended with the configuration in orbit: the rotation from world axes to the target's LVLH.
pub(crate) const LVLH: [Declared; 4] = [
    declared(column::LVLH_QW, |s| s.world_to_lvlh.w),
    declared(column::LVLH_QX, |s| s.world_to_lvlh.i),
    declared(column::LVLH_QY, |s| s.world_to_lvlh.j),
    declared(column::LVLH_QZ, |s| s.world_to_lvlh.k),
];

/// The values of `columns` at `sample`, appended to `row`.
pub(crate) fn put(row: &mut Vec<f64>, columns: &[Declared], sample: &RowSample<'_>) {
    row.extend(columns.iter().map(|d| (d.value)(sample)));
}

fn names(columns: &[Declared]) -> impl Iterator<Item = String> + '_ {
    columns.iter().map(|d| d.column.name.to_string())
}

fn columns(declared: &[Declared]) -> impl Iterator<Item = Column> + '_ {
    declared.iter().map(|d| d.column)
}

/// The trace columns of a chaser with `num_joints` joints: the head, `tau_1 ... tau_n` (N m or N),
/// then the tail. Defined once; the recorder, the CSV writer and the plotter use it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TraceSchema {
    names: Vec<String>,
    configuration: bool,
    friction: bool,
}

impl TraceSchema {
    /// The schema of a chaser with `num_joints` joints.
    pub fn new(num_joints: usize) -> Self {
        let mut names: Vec<String> = names(&HEAD).collect();
        names.extend((1..=num_joints).map(column::tau));
        names.extend(self::names(&TAIL));
        Self {
            names,
            configuration: false,
            friction: false,
        }
    }

    /// The schema of a run with `num_joints` joints, in orbit or not (then the orbit columns
    /// follow the rest).
    pub fn of(num_joints: usize, orbit: bool) -> Self {
        let mut s = Self::new(num_joints);
        if orbit {
            s.names.extend(names(&ORBIT));
        }
        s
    }

    /// The same with the configuration columns appended (`simulation.trace_configuration`):
    /// `q_1 ... q_nq` (the chaser's `nq` configuration coordinates, a free base's position and
    /// quaternion `x, y, z, w` first), the target's attitude `target_qw ... target_qz` and, in
    /// orbit, the rotation from world to the target's LVLH axes `lvlh_qw ... lvlh_qz`.
    pub fn with_configuration(mut self, nq: usize, orbit: bool) -> Self {
        self.names.extend((1..=nq).map(column::q));
        self.names.extend(names(&CONFIGURATION));
        if orbit {
            self.names.extend(names(&LVLH));
        }
        self.configuration = true;
        self
    }

    /// Whether rows carry the configuration columns ([`TraceSchema::with_configuration`]).
    pub fn has_configuration(&self) -> bool {
        self.configuration
    }

    /// The friction columns added (after the orbit's; before the configuration's, so call it
    /// before [`TraceSchema::with_configuration`]).
    pub fn with_friction(mut self) -> Self {
        self.names.extend(names(&FRICTION));
        self.friction = true;
        self
    }

    /// Whether the rows carry the friction columns.
    pub fn has_friction(&self) -> bool {
        self.friction
    }

    /// Column names in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of columns.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether there are no columns (never: kept for the convention).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The documented columns, once each (`tau_i` standing for every joint).
    pub fn documented() -> Vec<Column> {
        let mut c: Vec<Column> = columns(&HEAD).collect();
        c.push(Column {
            name: "tau_i",
            unit: "N m (revolute) or N (prismatic)",
            meaning: "joint actuator effort of joint i (i = 1 ... number of joints)",
        });
        c.extend(columns(&TAIL));
        c.extend(columns(&ORBIT));
        c.extend(columns(&FRICTION));
        c.push(Column {
            name: "q_i",
            unit: "m or 1 or rad",
            meaning: "configuration coordinate i (configuration traces only)",
        });
        c.extend(columns(&CONFIGURATION));
        c.extend(columns(&LVLH));
        c
    }
}

/// Names of the trace columns (the schema's).
pub fn trace_columns(num_joints: usize) -> Vec<String> {
    TraceSchema::new(num_joints).names
}

/// Receives trace rows as a run goes.
pub trait TraceSink: Send {
    /// Called once before the first row.
    fn begin(&mut self, schema: &TraceSchema) -> Result<(), TraceSinkError>;
    /// One row, in the schema's column order.
    fn write_row(&mut self, values: &[f64]) -> Result<(), TraceSinkError>;
}

/// A trace sink failed (e.g. the disk is full).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct TraceSinkError(pub String);

impl<S: TraceSink + ?Sized> TraceSink for &mut S {
    fn begin(&mut self, schema: &TraceSchema) -> Result<(), TraceSinkError> {
        (**self).begin(schema)
    }
    fn write_row(&mut self, values: &[f64]) -> Result<(), TraceSinkError> {
        (**self).write_row(values)
    }
}

/// A trace held in memory: `columns` names, `data` row-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Column names.
    pub columns: Vec<String>,
    /// Row-major values.
    pub data: Vec<f64>,
}

impl Trace {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        if self.columns.is_empty() {
            0
        } else {
            self.data.len() / self.columns.len()
        }
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.columns.len();
        &self.data[i * n..(i + 1) * n]
    }

    /// Column `name`, or `None`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.columns.iter().position(|c| c == name)?;
        Some((0..self.rows()).map(|i| self.row(i)[j]).collect())
    }
}

impl TraceSink for Trace {
    fn begin(&mut self, schema: &TraceSchema) -> Result<(), TraceSinkError> {
        self.columns = schema.names().to_vec();
        self.data.clear();
        Ok(())
    }
    fn write_row(&mut self, values: &[f64]) -> Result<(), TraceSinkError> {
        self.data.extend_from_slice(values);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schema_lists_head_joints_tail() {
        let s = TraceSchema::new(3);
        assert_eq!(s.len(), 8 + 3 + 18);
        assert_eq!(s.names()[0], "t");
        assert_eq!(s.names()[8], "tau_1");
        assert_eq!(s.names()[10], "tau_3");
        assert_eq!(s.names()[11], "base_force_x");
        assert_eq!(
            TraceSchema::documented().len(),
            8 + 1 + 18 + 3 + 6 + 1 + 4 + 4
        );
        let f = TraceSchema::of(3, true).with_friction();
        assert_eq!(f.len(), 8 + 3 + 18 + 3 + 6);
        assert_eq!(f.names()[8 + 3 + 18 + 3], "friction_t1");
        assert!(f.has_friction() && !s.has_friction());
    }

    #[test]
    fn recorder_keeps_rows() {
        let mut t = Trace::default();
        let s = TraceSchema::new(0);
        t.begin(&s).unwrap();
        let row: Vec<f64> = (0..s.len()).map(|i| i as f64).collect();
        t.write_row(&row).unwrap();
        t.write_row(&row).unwrap();
        assert_eq!(t.rows(), 2);
        assert_eq!(t.column("contact_error").unwrap(), vec![1.0, 1.0]);
        assert!(t.column("nope").is_none());
    }
}
