//! The recording writer: the scene once (static), then one frame at a time.

use std::path::{Path, PathBuf};

use deorbit_kinematics::KinematicsWorkspace;
use deorbit_sim::column;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rerun::{RecordingStream, RecordingStreamBuilder};

use super::{ReplayError, Scene};
use crate::visuals::Shape;

/// Frames between waits for the SDK's writer (constant memory; see [`Recorder::frame`]).
const FLUSH_FRAMES: usize = 256;

/// The most points kept for the end-effector's path (older ones thinned two to one).
const PATH_POINTS: usize = 4096;

const CHASER: [u8; 3] = [80, 140, 225];
const BASE: [u8; 3] = [214, 170, 70];
const TARGET: [u8; 3] = [200, 200, 205];
const FACE: [u8; 3] = [120, 130, 150];
const FORCE: [u8; 3] = [230, 50, 50];
const FRICTION: [u8; 3] = [150, 60, 200];
const PAD_STUCK: [u8; 3] = [44, 160, 44];
const PAD_SLIPPING: [u8; 3] = [255, 160, 40];
const THRUST: [u8; 3] = [250, 150, 30];
const TORQUE: [u8; 3] = [170, 80, 220];
const SPRING_FREE: [u8; 3] = [90, 200, 90];
const SPRING_LOADED: [u8; 3] = [250, 120, 30];
const PLAN: [u8; 3] = [60, 200, 230];
const PATH: [u8; 3] = [230, 60, 200];

/// One frame's state, in world coordinates (f64): what the live observer measures and what a
/// trace row holds.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameData {
    /// Time (s).
    pub t: f64,
    /// The chaser's configuration.
    pub q: Vec<f64>,
    /// The target's centre of mass.
    pub target_position: Vector3<f64>,
    /// The target's attitude.
    pub target_attitude: UnitQuaternion<f64>,
    /// Contact error e (m).
    pub error: f64,
    /// Contact force magnitude (N).
    pub force: f64,
    /// Desired force magnitude (N).
    pub f_des: f64,
    /// Base thruster force (world, N).
    pub base_force: Vector3<f64>,
    /// Base torque (world, N m).
    pub base_torque: Vector3<f64>,
    /// Joint efforts.
    pub tau: Vec<f64>,
    /// Tracking error (m).
    pub tracking_error: f64,
    /// W's condition estimate.
    pub condition: f64,
    /// The rotation from world axes to the view's (identity, or LVLH in orbit).
    pub world_to_view: UnitQuaternion<f64>,
    /// With friction: the friction force on the target (world, N), what the friction can give
    /// (`mu F_n`, N) and whether the pad is stuck.
    pub friction: Option<FrameFriction>,
}

/// A frame's friction at the pad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameFriction {
    /// The friction force on the target (world, N).
    pub force: Vector3<f64>,
    /// `mu_s F_n` stuck, `mu_k F_n` slipping (N).
    pub limit: f64,
    /// In contact and stuck.
    pub stuck: bool,
}

fn rgb(c: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(c[0], c[1], c[2])
}

fn v3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn quat(q: &UnitQuaternion<f64>) -> rerun::Quaternion {
    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

fn pose(p: &Isometry3<f64>) -> rerun::Transform3D {
    rerun::Transform3D::from_translation(v3(&p.translation.vector))
        .with_quaternion(quat(&p.rotation))
}

/// Writes a recording.
pub struct Recorder {
    rec: RecordingStream,
    scene: Scene,
    kin: KinematicsWorkspace,
    path: PathBuf,
    tmp: PathBuf,
    frames: usize,
    ee_path: Vec<[f32; 3]>,
    path_stride: usize,
    path_seen: usize,
    onsets: usize,
    losses: usize,
    finished: bool,
}

fn write_err(path: &Path, e: impl std::fmt::Display) -> ReplayError {
    ReplayError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

impl Recorder {
    /// Starts a recording at `path` (written under a temporary name until [`Recorder::finish`])
    /// and logs the scene.
    pub fn create(path: &Path, scene: Scene) -> Result<Self, ReplayError> {
        if path.is_dir() {
            return Err(write_err(path, "is a folder, not a file"));
        }
        let tmp = crate::files::temp_path(path);
        // The file sink creates the file here: an unwritable folder fails now.
        let rec = RecordingStreamBuilder::new("deorbit")
            .recording_name(scene.name.clone())
            .with_default_blueprint(blueprint(&scene))
            .save(&tmp)
            .map_err(|e| write_err(path, e))?;
        let kin = KinematicsWorkspace::new(&scene.model);
        let mut r = Self {
            rec,
            scene,
            kin,
            path: path.to_path_buf(),
            tmp,
            frames: 0,
            ee_path: Vec::new(),
            path_stride: 1,
            path_seen: 0,
            onsets: 0,
            losses: 0,
            finished: false,
        };
        r.log_scene()?;
        Ok(r)
    }

    /// Frames written.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    fn err(&self, e: impl std::fmt::Display) -> ReplayError {
        write_err(&self.path, e)
    }

    fn log_static(&self, entity: &str, a: &impl rerun::AsComponents) -> Result<(), ReplayError> {
        self.rec.log_static(entity, a).map_err(|e| self.err(e))
    }

    fn log(&self, entity: &str, a: &impl rerun::AsComponents) -> Result<(), ReplayError> {
        self.rec.log(entity, a).map_err(|e| self.err(e))
    }

    fn log_scene(&mut self) -> Result<(), ReplayError> {
        self.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        let s = &self.scene;
        let doc = format!(
            "# {}\n\nThe view follows the target: positions relative to its centre of mass, in {}.\n\
             Arrows: {:.3} m per newton (force), per newton metre (torque).\n\nWritten by deorbit {} \
             with Rerun {}.",
            s.name,
            if s.orbit {
                "the target's LVLH axes (x radial, y along-track, z orbit normal)"
            } else {
                "world axes"
            },
            s.force_scale,
            env!("CARGO_PKG_VERSION"),
            super::RERUN_VERSION
        );
        self.log_static("about", &rerun::TextDocument::from_markdown(doc))?;
        self.log_chaser_shapes()?;
        self.log_target_shapes()?;
        self.log_series_names()
    }

    /// The plots' legends (one line per series).
    fn log_series_names(&self) -> Result<(), ReplayError> {
        let names = |entity: &str, n: Vec<String>| {
            self.log_static(entity, &rerun::SeriesLines::new().with_names(n))
        };
        let xyz = |p: &str| ["x", "y", "z"].map(|a| format!("{p}_{a}")).to_vec();
        names("plots/contact_error", vec!["contact error e (um)".into()])?;
        names("plots/force", vec!["f_ext (N)".into(), "f_des (N)".into()])?;
        let tau = (1..=self.scene.num_joints).map(column::tau).collect();
        names("plots/joint_torques", tau)?;
        if self.scene.model.root().base_dofs() > 0 {
            names("plots/base_force", xyz("F"))?;
            names("plots/base_torque", xyz("n"))?;
        }
        names("plots/tracking_error", vec!["tracking error (m)".into()])?;
        if self.scene.friction_axes.is_some() {
            names(
                "plots/friction",
                vec!["|f_t| (N)".into(), "mu F_n (N)".into()],
            )?;
        }
        names("plots/w_condition", vec!["cond(W)".into()])
    }

    fn log_chaser_shapes(&self) -> Result<(), ReplayError> {
        let s = &self.scene;
        for (k, v) in s.visuals.iter().enumerate() {
            let entity = format!("world/chaser/{}/visual_{k}", body_entity(s, v.body));
            let base = v.body == 0 && s.model.root().base_dofs() > 0;
            let color = rgb(if base { BASE } else { CHASER });
            self.log_shape(&entity, &v.shape, &v.placement, color)?;
        }
        self.log_static("world/chaser/ee", &rerun::TransformAxes3D::new(0.08))
    }

    /// One shape at `placement` in its body's frame, as a static entity.
    fn log_shape(
        &self,
        entity: &str,
        shape: &Shape,
        placement: &Isometry3<f64>,
        color: rerun::Color,
    ) -> Result<(), ReplayError> {
        let (t, q) = (v3(&placement.translation.vector), quat(&placement.rotation));
        let solid = rerun::FillMode::Solid;
        match shape {
            Shape::Box { size } => self.log_static(
                entity,
                &rerun::Boxes3D::from_half_sizes([size.map(|x| x as f32 / 2.0)])
                    .with_centers([t])
                    .with_quaternions([q])
                    .with_colors([color])
                    .with_fill_mode(solid),
            ),
            Shape::Cylinder { radius, length } => self.log_static(
                entity,
                &rerun::Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32])
                    .with_centers([t])
                    .with_quaternions([q])
                    .with_colors([color])
                    .with_fill_mode(solid),
            ),
            Shape::Sphere { radius } => self.log_static(
                entity,
                &rerun::Ellipsoids3D::from_centers_and_radii([t], [*radius as f32])
                    .with_colors([color])
                    .with_fill_mode(solid),
            ),
            Shape::Capsule { radius, length } => {
                // Rerun's capsules start at their origin; the shape is centred.
                let start = placement * nalgebra::Point3::new(0.0, 0.0, -length / 2.0);
                self.log_static(
                    entity,
                    &rerun::Capsules3D::from_lengths_and_radii([*length as f32], [*radius as f32])
                        .with_translations([v3(&start.coords)])
                        .with_quaternions([q])
                        .with_colors([color])
                        .with_fill_mode(solid),
                )
            }
            Shape::Mesh { path, scale } => {
                let scale = scale.map(|x| x as f32);
                let at = rerun::Transform3D::from_translation(t)
                    .with_quaternion(q)
                    .with_scale(scale);
                self.log_static(entity, &at)?;
                if path
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("dae"))
                {
                    return self.log_collada(entity, path, color);
                }
                let asset = rerun::Asset3D::from_file_path(path)
                    .map_err(|e| self.err(format!("mesh {}: {e}", path.display())))?;
                self.log_static(entity, &asset)
            }
        }
    }

    /// A COLLADA file's triangle meshes (read by `mesh-loader`, `visuals::collada_meshes`), one
    /// `Mesh3D` each below `entity`, in its material's colour or else `color`.
    fn log_collada(
        &self,
        entity: &str,
        path: &std::path::Path,
        color: rerun::Color,
    ) -> Result<(), ReplayError> {
        let fail = |e: String| self.err(format!("mesh {}: {e}", path.display()));
        let bytes = deorbit_kinematics::read_bounded(path, crate::visuals::MESH_LIMIT, "a mesh")
            .map_err(|e| fail(e.to_string()))?;
        let meshes = crate::visuals::collada_meshes(&bytes).map_err(fail)?;
        for (i, m) in meshes
            .iter()
            .enumerate()
            .filter(|(_, m)| !m.triangles.is_empty())
        {
            let colour = m.colour.map_or(color, |[r, g, b, a]| {
                let byte = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
                rerun::Color::from_unmultiplied_rgba(byte(r), byte(g), byte(b), byte(a))
            });
            let mut mesh = rerun::Mesh3D::new(m.positions.iter().copied())
                .with_triangle_indices(m.triangles.iter().copied())
                .with_albedo_factor(colour.0);
            if !m.normals.is_empty() {
                mesh = mesh.with_vertex_normals(m.normals.iter().copied());
            }
            self.log_static(&format!("{entity}/mesh_{i}"), &mesh)?;
        }
        Ok(())
    }

    fn log_target_shapes(&self) -> Result<(), ReplayError> {
        let s = &self.scene;
        let h = s.target_size.map(|x| x as f32 / 2.0);
        self.log_static(
            "world/target/body",
            &rerun::Boxes3D::from_half_sizes([h])
                .with_colors([rgb(TARGET)])
                .with_fill_mode(rerun::FillMode::Solid),
        )?;
        self.log_static(
            "world/target/contact_frame",
            &pose(&Isometry3::from_parts(
                s.contact_point.into(),
                s.contact_frame_rotation(),
            )),
        )?;
        self.log_static(
            "world/target/contact_frame",
            &rerun::TransformAxes3D::new(0.15),
        )?;
        // The contact face: a thin plate in the contact frame (x along n), behind the point.
        let half = s.face_size() as f32 / 2.0;
        self.log_static(
            "world/target/contact_frame/face",
            &rerun::Boxes3D::from_centers_and_half_sizes(
                [[-0.004, 0.0, 0.0]],
                [[0.004, half, half]],
            )
            .with_colors([rgb(FACE)])
            .with_fill_mode(rerun::FillMode::Solid),
        )?;
        self.log_static(
            "world/target/plan",
            &rerun::LineStrips3D::new([s.plan.iter().map(v3).collect::<Vec<_>>()])
                .with_colors([rgb(PLAN)])
                .with_radii([0.006]),
        )?;
        Ok(())
    }

    /// Logs one frame.
    pub fn frame(&mut self, f: &FrameData) -> Result<(), ReplayError> {
        self.rec.set_duration_secs("time", f.t);
        self.kin.update_configuration(&self.scene.model, &f.q);
        let view = f.world_to_view;
        let rel = |p: &Vector3<f64>| view * (p - f.target_position);
        let to_view = |iso: Isometry3<f64>| {
            Isometry3::from_parts(rel(&iso.translation.vector).into(), view * iso.rotation)
        };
        for b in 0..self.scene.model.bodies().len() {
            let p = to_view(self.kin.frame_pose(b, &Isometry3::identity()));
            let entity = format!("world/chaser/{}", body_entity(&self.scene, b));
            self.log(&entity, &pose(&p))?;
        }
        let ee = to_view(self.kin.ee_pose(&self.scene.ee));
        self.log("world/chaser/ee", &pose(&ee))?;
        self.log(
            "world/target",
            &rerun::Transform3D::from_translation([0.0f32; 3])
                .with_quaternion(quat(&(view * f.target_attitude))),
        )?;
        // The path in the target's frame, where the plan is: the two coincide when tracking holds.
        let ee_world = self.kin.ee_position_rotation(&self.scene.ee).0;
        let in_target = f.target_attitude.inverse() * (ee_world - f.target_position);
        self.push_path(v3(&in_target));
        self.log_contact(f, &ee.translation.vector)?;
        self.log_base(f, &rel)?;
        self.log_plots(f)?;
        self.frames += 1;
        // The SDK encodes and writes on its own threads, and its queues grow without bound when
        // a run logs faster than they write: waiting for them every few hundred frames keeps
        // the memory of a long recording constant.
        if self.frames.is_multiple_of(FLUSH_FRAMES) {
            self.rec.flush_blocking().map_err(|e| self.err(e))?;
        }
        Ok(())
    }

    fn push_path(&mut self, p: [f32; 3]) {
        if self.path_seen.is_multiple_of(self.path_stride) {
            self.ee_path.push(p);
            if self.ee_path.len() >= PATH_POINTS {
                let kept: Vec<_> = self.ee_path.iter().copied().step_by(2).collect();
                self.ee_path = kept;
                self.path_stride *= 2;
            }
        }
        self.path_seen += 1;
    }

    /// The spring (a zig-zag from the end-effector along n, which points into the target: its
    /// natural length in free space, to the face in contact) and the contact force on the
    /// target (`n F`, from the face).
    fn log_contact(&self, f: &FrameData, ee: &Vector3<f64>) -> Result<(), ReplayError> {
        let s = &self.scene;
        let n = f.world_to_view * f.target_attitude * s.normal_body;
        let length = (s.natural_length - f.error.max(0.0)).max(0.0);
        let side = n.cross(&Vector3::z());
        let side = if side.norm() < 1e-6 {
            n.cross(&Vector3::x())
        } else {
            side
        }
        .normalize()
            * 0.012;
        let coils = 12;
        let points: Vec<[f32; 3]> = (0..=coils)
            .map(|k| {
                let along = ee + n * (length * k as f64 / coils as f64);
                let wiggle = if k == 0 || k == coils {
                    0.0
                } else if k % 2 == 0 {
                    1.0
                } else {
                    -1.0
                };
                v3(&(along + side * wiggle))
            })
            .collect();
        let loaded = f.error > 0.0;
        self.log(
            "world/spring",
            &rerun::LineStrips3D::new([points])
                .with_colors([rgb(if loaded { SPRING_LOADED } else { SPRING_FREE })])
                .with_radii([0.003]),
        )?;
        let tip = ee + n * length;
        self.log(
            "world/contact_force",
            &rerun::Arrows3D::from_vectors([v3(&(n * f.force * s.force_scale))])
                .with_origins([v3(&tip)])
                .with_colors([rgb(FORCE)]),
        )?;
        let Some(fr) = &f.friction else {
            return Ok(());
        };
        // The friction force on the target at the pad, and the pad green while it sticks,
        // orange while it slips.
        self.log(
            "world/friction_force",
            &rerun::Arrows3D::from_vectors([v3(&(f.world_to_view * fr.force * s.force_scale))])
                .with_origins([v3(&tip)])
                .with_colors([rgb(FRICTION)]),
        )?;
        self.log(
            "world/pad",
            &rerun::Points3D::new([v3(&tip)])
                .with_radii([0.01])
                .with_colors([rgb(if fr.stuck { PAD_STUCK } else { PAD_SLIPPING })]),
        )
    }

    fn log_base(
        &self,
        f: &FrameData,
        rel: &dyn Fn(&Vector3<f64>) -> Vector3<f64>,
    ) -> Result<(), ReplayError> {
        if self.scene.model.root().base_dofs() == 0 {
            return Ok(());
        }
        let c = rel(&self.kin.base_com);
        let k = self.scene.force_scale;
        let view = f.world_to_view;
        self.log(
            "world/base_force",
            &rerun::Arrows3D::from_vectors([v3(&(view * f.base_force * k))])
                .with_origins([v3(&c)])
                .with_colors([rgb(THRUST)]),
        )?;
        self.log(
            "world/base_torque",
            &rerun::Arrows3D::from_vectors([v3(&(view * f.base_torque * k))])
                .with_origins([v3(&c)])
                .with_colors([rgb(TORQUE)]),
        )
    }

    fn log_plots(&self, f: &FrameData) -> Result<(), ReplayError> {
        let series =
            |entity: &str, v: &[f64]| self.log(entity, &rerun::Scalars::new(v.iter().copied()));
        series("plots/contact_error", &[f.error * 1e6])?;
        series("plots/force", &[f.force, f.f_des])?;
        series("plots/joint_torques", &f.tau)?;
        if self.scene.model.root().base_dofs() > 0 {
            let (bf, bt) = (f.base_force, f.base_torque);
            series("plots/base_force", &[bf.x, bf.y, bf.z])?;
            series("plots/base_torque", &[bt.x, bt.y, bt.z])?;
        }
        series("plots/tracking_error", &[f.tracking_error])?;
        if let Some(fr) = &f.friction {
            series("plots/friction", &[fr.force.norm(), fr.limit])?;
        }
        series("plots/w_condition", &[f.condition])
    }

    /// A marker where contact began (`onset`) or was lost, at the end-effector's frame at `t`.
    pub fn event(&mut self, t: f64, onset: bool, f: &FrameData) -> Result<(), ReplayError> {
        self.rec.set_duration_secs("time", t);
        self.kin.update_configuration(&self.scene.model, &f.q);
        let p =
            f.world_to_view * (self.kin.ee_position_rotation(&self.scene.ee).0 - f.target_position);
        let (entity, label, color) = if onset {
            self.onsets += 1;
            (
                format!("world/events/onset_{}", self.onsets),
                format!("contact at {t:.3} s"),
                [40, 220, 40],
            )
        } else {
            self.losses += 1;
            (
                format!("world/events/loss_{}", self.losses),
                format!("contact lost at {t:.3} s"),
                [240, 40, 40],
            )
        };
        self.log(
            &entity,
            &rerun::Points3D::new([v3(&p)])
                .with_labels([label])
                .with_colors([rgb(color)])
                .with_radii([0.02]),
        )
    }

    /// Writes the end-effector's path, closes the recording and moves it into place.
    pub fn finish(mut self) -> Result<PathBuf, ReplayError> {
        let strip = rerun::LineStrips3D::new([std::mem::take(&mut self.ee_path)])
            .with_colors([rgb(PATH)])
            .with_radii([0.005]);
        self.log_static("world/target/ee_path", &strip)?;
        // Dropping the stream closes the file (its sink writes the footer and joins).
        let rec = std::mem::replace(&mut self.rec, RecordingStream::disabled());
        rec.flush_blocking().map_err(|e| self.err(e))?;
        drop(rec);
        self.finished = true;
        std::fs::rename(&self.tmp, &self.path).map_err(|e| self.err(e))?;
        Ok(self.path.clone())
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if !self.finished {
            self.rec.disconnect();
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// The layout: the 3-D view on the left, the plots stacked on the right, on one timeline.
fn blueprint(scene: &Scene) -> rerun::blueprint::Blueprint {
    use rerun::blueprint::components::PanelState;
    use rerun::blueprint::{Blueprint, BlueprintPanel, Spatial3DView, TimeSeriesView, Vertical};
    let plot = |name: &str, entity: &str| TimeSeriesView::new(name).with_origin(entity).into();
    let mut plots = vec![
        plot("contact error (um)", "plots/contact_error"),
        plot("contact and desired force (N)", "plots/force"),
        plot("joint torques", "plots/joint_torques"),
    ];
    if scene.model.root().base_dofs() > 0 {
        plots.push(plot("base force (N)", "plots/base_force"));
        plots.push(plot("base torque (N m)", "plots/base_torque"));
    }
    plots.push(plot("tracking error (m)", "plots/tracking_error"));
    if scene.friction_axes.is_some() {
        plots.push(plot("friction |f_t| and mu F_n (N)", "plots/friction"));
    }
    plots.push(plot("W condition", "plots/w_condition"));
    let view = Spatial3DView::new(scene.name.clone()).with_origin("world");
    let root = rerun::blueprint::Horizontal::new([view.into(), Vertical::new(plots).into()])
        .with_column_shares([0.62, 0.38]);
    Blueprint::new(root)
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
}

/// A body's entity name: its model name, made safe for an entity path.
fn body_entity(s: &Scene, body: usize) -> String {
    s.model.bodies()[body]
        .name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}
