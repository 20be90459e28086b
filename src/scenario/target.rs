//! `[target]` and `[contact]`: the target body, its initial state, the contact geometry
//! (normal and contact attitude, given once) and the wrist's contact law.

use deorbit_contact::{AttitudeMode, ContactLaw, Face, Friction, TargetBody, TargetState};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::common::{Keys, ScenarioError, rpy_deg};
use super::design::TrajectoryFile;
use super::keys::contact_key;

/// `target.attitude`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttitudeFile {
    /// Ideal attitude control: the attitude does not change.
    #[default]
    Held,
    /// No attitude control.
    Free,
    /// A PD attitude controller (`attitude_kp`, `attitude_kd`).
    Pd,
    /// Held fixed in the local orbital frame (needs `[orbit]`; the angular velocity is the
    /// frame's).
    Lvlh,
}

/// The target.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetFile {
    /// Mass (kg).
    pub mass: f64,
    /// Principal inertia (kg m^2).
    #[serde(deserialize_with = "super::common::exact::array")]
    pub inertia_diag: [f64; 3],
    /// CoM position (m).
    #[serde(deserialize_with = "super::common::exact::array")]
    pub position: [f64; 3],
    /// Attitude (deg).
    #[serde(default)]
    #[serde(deserialize_with = "super::common::exact::array")]
    pub rpy_deg: [f64; 3],
    /// CoM velocity (m/s).
    #[serde(default)]
    #[serde(deserialize_with = "super::common::exact::array")]
    pub velocity: [f64; 3],
    /// Angular velocity, world (rad/s).
    #[serde(default)]
    #[serde(deserialize_with = "super::common::exact::array")]
    pub angular_velocity: [f64; 3],
    /// `held` (ideal attitude control), `free`, `pd` with `attitude_kp`, `attitude_kd`, or
    /// `lvlh` (held in the local orbital frame; needs `[orbit]`).
    #[serde(default)]
    pub attitude: AttitudeFile,
    /// PD gain (N m/rad).
    #[serde(default)]
    pub attitude_kp: Option<f64>,
    /// PD gain (N m s/rad).
    #[serde(default)]
    pub attitude_kd: Option<f64>,
    /// Contact point relative to the CoM, body frame (m).
    #[serde(default)]
    #[serde(deserialize_with = "super::common::exact::array")]
    pub contact_point: [f64; 3],
    /// The target's outer size for 3-D views, body axes (m; absent: the uniform box of its mass
    /// and inertia). The dynamics do not use it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[serde(deserialize_with = "super::common::exact::option")]
    pub size: Option<[f64; 3]>,
    /// Contact normal, body frame (the chaser pushes along it); or give the contact attitude
    /// (`trajectory.contact_rpy_deg`) alone, or both if they agree within 1e-4 rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[serde(deserialize_with = "super::common::exact::option")]
    pub normal: Option<[f64; 3]>,
}

/// The wrist's contact law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactFile {
    /// Natural length l0 (m).
    pub l0: f64,
    /// Stiffness k_e (N/m).
    pub k_e: f64,
    /// Hunt-Crossley damping (N s/m^2).
    #[serde(default)]
    pub hunt_crossley: f64,
    /// The contact face's edges: `"box"` (the face of `target.size` the push enters),
    /// or `[a, b]`, a rectangle of those sides (m) centred on the contact point; absent: an
    /// infinite plane (the paper's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub face: Option<FaceFile>,
    /// The tangential law at the pad: `"none"` (default) or `"coulomb"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<FrictionKind>,
    /// Static friction coefficient (with `coulomb`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_s: Option<f64>,
    /// Kinetic friction coefficient (with `coulomb`; default `mu_s`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_k: Option<f64>,
    /// Tangential stiffness (N/m; default `k_e`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_t: Option<f64>,
    /// Tangential damping (N s/m; default `k_t / omega_nc`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_t: Option<f64>,
}

/// `contact.friction`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrictionKind {
    /// Frictionless, the paper's.
    None,
    /// Coulomb friction with static and kinetic coefficients over a tangential spring.
    Coulomb,
}

impl ContactFile {
    /// The friction law of `contact.friction` and its coefficients: `coulomb` when it says so or
    /// when a coefficient is given (`none` with a coefficient is refused, by the coefficient's
    /// key).
    fn friction(&self, k: &Keys, omega_nc: f64) -> Result<Option<Friction>, ScenarioError> {
        let given = [
            ("contact.mu_s", self.mu_s),
            ("contact.mu_k", self.mu_k),
            ("contact.k_t", self.k_t),
            ("contact.c_t", self.c_t),
        ];
        let coefficient = given.iter().find(|(_, v)| v.is_some()).map(|(key, _)| *key);
        match (self.friction, coefficient) {
            (Some(FrictionKind::None), Some(key)) => {
                return Err(k.invalid(
                    key,
                    "is a friction coefficient, and contact.friction = \"none\": remove one".into(),
                ));
            }
            (None | Some(FrictionKind::None), None) => return Ok(None),
            _ => {}
        }
        let Some(mu_s) = self.mu_s else {
            return Err(k.invalid(
                "contact.mu_s",
                "is required with Coulomb friction (the static coefficient)".into(),
            ));
        };
        let stiffness = self.k_t.unwrap_or(self.k_e);
        Ok(Some(Friction {
            mu_s,
            mu_k: self.mu_k.unwrap_or(mu_s),
            stiffness,
            damping: self.c_t.unwrap_or(stiffness / omega_nc),
        }))
    }
}

/// `contact.face`: a named face or a rectangle's sides.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum FaceFile {
    /// `"box"`.
    Named(String),
    /// `[a, b]` (m), along the face's two body axes in order (y then z for a normal along x).
    Size([f64; 2]),
}

impl<'de> Deserialize<'de> for FaceFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        const EXPECTED: &str = "\"box\" or the face's sides [a, b] (m)";
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = FaceFile;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<FaceFile, E> {
                Ok(FaceFile::Named(v.to_string()))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<FaceFile, A::Error> {
                let mut sides = [0.0; 2];
                for (i, side) in sides.iter_mut().enumerate() {
                    *side = a
                        .next_element()?
                        .ok_or_else(|| serde::de::Error::invalid_length(i, &EXPECTED))?;
                }
                if a.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    return Err(serde::de::Error::invalid_length(3, &EXPECTED));
                }
                Ok(FaceFile::Size(sides))
            }
        }
        d.deserialize_any(V)
    }
}

/// The finite face `contact.face` asks for, on the body-frame contact normal `normal`: its
/// edges run along the two body axes the normal is not (it must lie along a body axis), its
/// centre the box face's (`"box"`, from `target.size`) or the contact point's. Errors name the
/// key.
pub(crate) fn contact_face(
    face: &FaceFile,
    normal: &Vector3<f64>,
    t: &TargetFile,
) -> Result<Face, KeyError> {
    let n = normal.normalize();
    let k = (0..3)
        .max_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs()))
        .unwrap_or(0);
    if n[k].abs() < 1.0 - 1e-12 || n[k].is_nan() {
        return Err((
            "contact.face",
            format!(
                "a finite face needs the contact normal along a body axis of the target;                  it is ({:.6}, {:.6}, {:.6}) in the body frame",
                n.x, n.y, n.z
            ),
        ));
    }
    let axes = [(k + 1) % 3, (k + 2) % 3];
    let axes = [axes[0].min(axes[1]), axes[0].max(axes[1])];
    let cp = t.contact_point;
    let (center, half) = match face {
        FaceFile::Named(name) if name == "box" => {
            let size = t.size.ok_or((
                "contact.face",
                "\"box\" takes the face's edges from target.size: give target.size".to_string(),
            ))?;
            ([0.0, 0.0], [0.5 * size[axes[0]], 0.5 * size[axes[1]]])
        }
        FaceFile::Named(name) => {
            return Err((
                "contact.face",
                format!("unknown face \"{name}\": give \"box\" or the face's sides [a, b] (m)"),
            ));
        }
        FaceFile::Size(ab) => {
            if ab.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err((
                    "contact.face",
                    format!("{ab:?} is invalid: both sides must be positive and finite (m)"),
                ));
            }
            ([cp[axes[0]], cp[axes[1]]], [0.5 * ab[0], 0.5 * ab[1]])
        }
    };
    let f = Face { axes, center, half };
    let inside = f.margin(&Vector3::from(cp)).0;
    if inside <= 0.0 || inside.is_nan() {
        return Err((
            "contact.face",
            format!("the contact point target.contact_point = {cp:?} is not inside the face"),
        ));
    }
    Ok(f)
}

impl TargetFile {
    /// The target body and its initial state.
    pub(crate) fn build(&self, k: &Keys) -> Result<(TargetBody, TargetState), ScenarioError> {
        let t = self;
        let mut target = TargetBody::new(
            t.mass,
            Matrix3::from_diagonal(&Vector3::from(t.inertia_diag)),
        )
        .map_err(|e| k.invalid(contact_key(&e), e.to_string()))?;
        target.contact_point = Vector3::from(t.contact_point);
        target.attitude_mode = match t.attitude {
            AttitudeFile::Held => AttitudeMode::Held,
            AttitudeFile::Free => AttitudeMode::Free,
            AttitudeFile::Lvlh => AttitudeMode::Lvlh,
            AttitudeFile::Pd => AttitudeMode::Pd {
                kp: t.attitude_kp.ok_or_else(|| {
                    k.invalid(
                        "target.attitude_kp",
                        "required with attitude = \"pd\"".into(),
                    )
                })?,
                kd: t.attitude_kd.ok_or_else(|| {
                    k.invalid(
                        "target.attitude_kd",
                        "required with attitude = \"pd\"".into(),
                    )
                })?,
            },
        };
        target
            .validate()
            .map_err(|e| k.invalid(contact_key(&e), e.to_string()))?;
        if let Some(size) = t.size
            && size.iter().any(|v| v.is_nan() || *v <= 0.0)
        {
            return Err(k.invalid(
                "target.size",
                format!("{size:?} is invalid: every edge must be positive (m)"),
            ));
        }
        let target_state = TargetState {
            position: Vector3::from(t.position),
            attitude: rpy_deg(&t.rpy_deg),
            velocity: Vector3::from(t.velocity),
            angular_velocity: Vector3::from(t.angular_velocity),
        };
        Ok((target, target_state))
    }
}

impl ContactFile {
    /// The contact law.
    /// The contact law; `omega_nc` (rad/s), the design's contact frequency, sets the default
    /// tangential damping.
    pub(crate) fn build(&self, k: &Keys, omega_nc: f64) -> Result<ContactLaw, ScenarioError> {
        let contact = ContactLaw {
            stiffness: self.k_e,
            natural_length: self.l0,
            hunt_crossley: self.hunt_crossley,
            friction: self.friction(k, omega_nc)?,
        };
        contact
            .validate()
            .map_err(|e| k.invalid(contact_key(&e), e.to_string()))?;
        Ok(contact)
    }
}

/// A value error: the key and what is wrong.
type KeyError = (&'static str, String);

/// Largest angle between a given contact normal and the x-axis of a given contact attitude.
pub const CONTACT_AXIS_TOLERANCE_RAD: f64 = 1e-4;

/// The contact normal (target body frame) and the contact attitude (world, t = 0), from the
/// normal alone (the frame whose z-axis is the world z made perpendicular to n, turned by
/// `contact_roll_deg` about n), the attitude alone, or both when they agree within
/// [`CONTACT_AXIS_TOLERANCE_RAD`]; then the attitude is turned so that its x-axis is the
/// normal (its y-axis made perpendicular to n, Gram-Schmidt; only when they differ by more than
/// round-off, 1e-12 rad); then turned by `trajectory.push_angle_deg` about its own z-axis (an
/// oblique push, its x-axis the push direction). Errors name the key.
pub(crate) fn contact_geometry(
    normal: Option<[f64; 3]>,
    tr: &TrajectoryFile,
    target_attitude: &UnitQuaternion<f64>,
) -> Result<(Vector3<f64>, Matrix3<f64>), KeyError> {
    let normal = match normal {
        Some(n) => {
            let v = Vector3::from(n);
            if v.iter().any(|x| !x.is_finite()) || v.norm() <= 1e-9 {
                return Err(("target.normal", "must be a non-zero finite vector".into()));
            }
            Some(v)
        }
        None => None,
    };
    if let Some(r) = tr.contact_rpy_deg
        && r.iter().any(|x| !x.is_finite())
    {
        return Err(("trajectory.contact_rpy_deg", format!("{r:?} is not finite")));
    }
    let (n, att) = aligned_geometry(normal, tr, target_attitude)?;
    match tr.push_angle_deg {
        None => Ok((n, att)),
        Some(a) if !(a.is_finite() && a.abs() <= deorbit_sim::MAX_PUSH_ANGLE_DEG) => Err((
            "trajectory.push_angle_deg",
            format!(
                "{a} is outside [-{max}, {max}] deg: a push farther off the normal asks more \
                 of the face sideways than along it",
                max = deorbit_sim::MAX_PUSH_ANGLE_DEG
            ),
        )),
        Some(a) => {
            let turn = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), a.to_radians());
            Ok((n, att * turn.matrix()))
        }
    }
}

/// [`contact_geometry`] before the push angle: the attitude's x-axis on the normal.
fn aligned_geometry(
    normal: Option<Vector3<f64>>,
    tr: &TrajectoryFile,
    target_attitude: &UnitQuaternion<f64>,
) -> Result<(Vector3<f64>, Matrix3<f64>), KeyError> {
    match (normal, tr.contact_rpy_deg, tr.contact_roll_deg) {
        (None, None, _) => Err((
            "target.normal",
            "give the contact normal, or the contact attitude (trajectory.contact_rpy_deg)".into(),
        )),
        (_, Some(_), Some(_)) => Err((
            "trajectory.contact_roll_deg",
            "give either the contact attitude or the roll about the normal, not both".into(),
        )),
        (Some(n), None, roll) => {
            let roll = roll.unwrap_or(0.0);
            if !roll.is_finite() {
                return Err((
                    "trajectory.contact_roll_deg",
                    format!("{roll} is not finite"),
                ));
            }
            Ok((n, frame_of_normal(&(target_attitude * n.normalize()), roll)))
        }
        (None, Some(r), None) => {
            let att = *rpy_deg(&r).to_rotation_matrix().matrix();
            let n = target_attitude.inverse() * Vector3::from(att.column(0));
            Ok((n, att))
        }
        (Some(n), Some(r), None) => Ok((n, attitude_on_normal(n, &r, target_attitude)?)),
    }
}

/// The contact frame of the world normal `nw` alone: its z-axis the world z made perpendicular
/// to n (the world x when n is along z), turned by `roll` degrees about n.
fn frame_of_normal(nw: &Vector3<f64>, roll: f64) -> Matrix3<f64> {
    let mut y = Vector3::z().cross(nw);
    if y.norm() < 1e-9 {
        // n along world z: the world x-axis made perpendicular to n gives y.
        y = nw.cross(&Vector3::x());
    }
    let y = y.normalize();
    let frame = Matrix3::from_columns(&[*nw, y, nw.cross(&y)]);
    let turn = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), roll.to_radians());
    frame * turn.matrix()
}

/// The contact attitude given as roll-pitch-yaw `r` (deg) on the body normal `n`: refused when
/// its x-axis is farther than [`CONTACT_AXIS_TOLERANCE_RAD`] from the normal, turned onto it
/// otherwise (its y-axis made perpendicular to n, Gram-Schmidt; only beyond round-off).
fn attitude_on_normal(
    n: Vector3<f64>,
    r: &[f64; 3],
    target_attitude: &UnitQuaternion<f64>,
) -> Result<Matrix3<f64>, KeyError> {
    let att = *rpy_deg(r).to_rotation_matrix().matrix();
    let nw = target_attitude * n.normalize();
    let x = Vector3::from(att.column(0));
    let angle = x.dot(&nw).clamp(-1.0, 1.0).acos();
    if angle > CONTACT_AXIS_TOLERANCE_RAD {
        return Err((
            "trajectory.contact_rpy_deg",
            format!(
                "the attitude's x-axis {:?} is {angle:.3e} rad from the contact normal \
                         {:?} (target.normal, in the world); they must agree within \
                         {CONTACT_AXIS_TOLERANCE_RAD:e} rad, or give only one",
                x.as_slice(),
                nw.as_slice()
            ),
        ));
    }
    Ok(if angle > 1e-12 {
        // Gram-Schmidt from the normal: x = n, y the attitude's y made perpendicular.
        let y0 = Vector3::from(att.column(1));
        let y = (y0 - nw * nw.dot(&y0)).normalize();
        Matrix3::from_columns(&[nw, y, nw.cross(&y)])
    } else {
        att
    })
}
