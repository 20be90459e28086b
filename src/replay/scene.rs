//! What a replay draws that does not change: the bodies' shapes, the target's box, the contact
//! frame and the planned approach in the target's frame, the arrow scales.

use std::path::Path;

use deorbit_kinematics::TaskSpace;
use deorbit_kinematics::{ChaserModel, EndEffector};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::{ARROW_LENGTH, ReplayError};
use crate::scenario::ScenarioFile;
use crate::sim::RunModel;
use crate::visuals::{Visual, chaser_visuals, target_box};

/// Points on the planned path.
const PLAN_POINTS: usize = 200;

/// The target's box: `target.size` as given; else the inertia box ([`target_box`]) shrunk, if
/// it must be, so that it stays behind the contact plane (the plane through the contact point
/// normal to n; a box from inertia alone can be larger than the contact geometry, and would hide
/// the end-effector at contact).
pub fn fitted_target_box(
    file: &ScenarioFile,
    point: &Vector3<f64>,
    normal: &Vector3<f64>,
) -> [f64; 3] {
    let b = target_box(file);
    if file.target.size.is_some() {
        return b;
    }
    // n points into the target (the push's direction): the contact plane is |n . p| away.
    let depth = normal.dot(point).abs();
    let support: f64 = (0..3).map(|i| normal[i].abs() * b[i] / 2.0).sum();
    if depth > 0.0 && support > depth {
        b.map(|x| x * depth / support)
    } else {
        b
    }
}

/// The fixed part of a replay.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The scenario's name.
    pub name: String,
    /// The plant's chaser model (its bodies are the links drawn).
    pub model: ChaserModel,
    /// The end-effector.
    pub ee: EndEffector,
    /// Every body's shapes.
    pub visuals: Vec<Visual>,
    /// The target box's edge lengths (m).
    pub target_size: [f64; 3],
    /// The contact point on the target, body frame (m).
    pub contact_point: Vector3<f64>,
    /// The contact normal, target body frame.
    pub normal_body: Vector3<f64>,
    /// The contact frame's axes in the target's body frame (x along n).
    pub contact_frame_body: Matrix3<f64>,
    /// The planned end-effector path in the target's body frame (m).
    pub plan: Vec<Vector3<f64>>,
    /// The spring's natural length (m).
    pub natural_length: f64,
    /// Metres of arrow per newton.
    pub force_scale: f64,
    /// The chaser's joint count.
    pub num_joints: usize,
    /// Whether the run is in orbit (the view in LVLH axes).
    pub orbit: bool,
    /// With friction: the face's tangent axes in the target's body frame, along which the
    /// trace's friction columns are given (`RunModel::friction_axes`); `None` without it.
    pub friction_axes: Option<[Vector3<f64>; 2]>,
}

impl Scene {
    /// The scene of the compiled run `model`, drawn from its scenario file `file` (paths in it
    /// relative to `base_dir`).
    pub fn new(
        file: &ScenarioFile,
        base_dir: &Path,
        model: &RunModel,
    ) -> Result<Self, ReplayError> {
        let (scenario, plan) = (model.scenario(), model.plan());
        let ts = &scenario.target_state;
        let rt0 = ts.attitude.to_rotation_matrix().into_inner();
        let frame_body = rt0.transpose() * scenario.contact_attitude;
        let normal_body = scenario.normal_body.normalize();
        let l = scenario.contact.natural_length;
        let origin = scenario.target.contact_point - normal_body * l;
        let n = plan.components.len();
        let (mut x, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let t_end = plan.duration;
        let points = (0..=PLAN_POINTS)
            .map(|k| {
                plan.sample_into(
                    t_end * k as f64 / PLAN_POINTS as f64,
                    &mut x,
                    &mut v,
                    &mut a,
                );
                let p = match scenario.space {
                    TaskSpace::Planar => Vector3::new(x[0], x[1], 0.0),
                    TaskSpace::Spatial => Vector3::new(x[0], x[1], x[2]),
                };
                origin + frame_body * p
            })
            .collect();
        let f_d = scenario.design.f_d.abs();
        Ok(Self {
            name: scenario.name.clone(),
            model: scenario.chaser.clone(),
            ee: scenario.ee.clone(),
            visuals: chaser_visuals(file, base_dir, &scenario.chaser),
            target_size: fitted_target_box(file, &scenario.target.contact_point, &normal_body),
            contact_point: scenario.target.contact_point,
            normal_body,
            contact_frame_body: frame_body,
            plan: points,
            natural_length: l,
            force_scale: if f_d > 0.0 { ARROW_LENGTH / f_d } else { 1.0 },
            num_joints: scenario.chaser.num_joints(),
            orbit: scenario.orbit.is_some(),
            friction_axes: scenario.contact.friction.map(|_| model.friction_axes()),
        })
    }

    /// The edge of the square plate drawn for the contact face (m).
    pub fn face_size(&self) -> f64 {
        let largest = self.target_size.iter().fold(0.0f64, |a, b| a.max(*b));
        (0.5 * largest).clamp(0.1, 0.5)
    }

    /// The contact frame's attitude in the target's body frame.
    pub fn contact_frame_rotation(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_matrix(&self.contact_frame_body)
    }
}
