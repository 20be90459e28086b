//! What a design achieves at one point of the set, from the closed forms or from a run, and its
//! margin to each requirement.

use deorbit_control::{DesignParams, ImpedanceDesign};
use serde::{Deserialize, Serialize};

use super::set::Requirements;

/// The design variables: the gains' free-space response, the commanded force and the planned
/// impact velocity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DesignPoint {
    /// `zeta_f`.
    pub zeta_f: f64,
    /// `omega_n,f` (rad/s).
    pub omega_nf: f64,
    /// `k_d` (N/m).
    pub k_d: f64,
    /// `F_d` (N).
    pub f_d: f64,
    /// The planned impact velocity (m/s).
    pub impact_velocity: f64,
}

impl DesignPoint {
    /// The gain design against a contact of stiffness `k_e`.
    pub fn design(&self, k_e: f64) -> Result<ImpedanceDesign, deorbit_control::ControlError> {
        ImpedanceDesign::new(DesignParams {
            zeta_f: self.zeta_f,
            omega_nf: self.omega_nf,
            k_d: self.k_d,
            k_e,
            f_d: self.f_d,
        })
    }
}

/// A requirement of the set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Requirement {
    /// Contact is never lost: the first minimum of the contact error stays above
    /// `min_undershoot` of `e_ss` (margin `(e_min / e_ss - min_undershoot) / (1 -
    /// min_undershoot)`).
    ContactKept,
    /// Contact is made by `contact_by` (margin `(contact_by - t_c) / (contact_by - T)`, `T` the
    /// approach's planned end: 1 on time, 0 at the deadline).
    ContactBy,
    /// The steady force within `force_band` of the mission's (margin `1 - |F_ss - F_m| / (band
    /// F_m)`).
    ForceBand,
    /// Settled by `settling_time` (margin `1 - t_s / limit`).
    SettlingTime,
    /// The contact force's peak (margin `1 - peak / limit`).
    PeakForce,
    /// The thrusters' peak force component.
    PeakBaseForce,
    /// The joints' peak torque.
    PeakJointTorque,
}

impl Requirement {
    /// Its name in files and messages (the set file's key).
    pub fn name(self) -> &'static str {
        match self {
            Self::ContactKept => "min_undershoot",
            Self::ContactBy => "contact_by",
            Self::ForceBand => "force_band",
            Self::SettlingTime => "settling_time",
            Self::PeakForce => "peak_force",
            Self::PeakBaseForce => "peak_base_force",
            Self::PeakJointTorque => "peak_joint_torque",
        }
    }
}

/// What a design does at one point: from the closed forms (the thrusters' and joints' peaks
/// unknown) or from a run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Outcome {
    /// Contact onset (s), `None` if never made.
    pub contact_at: Option<f64>,
    /// Whether contact was lost after it was made.
    pub lost: bool,
    /// The smallest contact error after the first maximum (m).
    pub e_min: f64,
    /// The steady contact error `F_d / (k_d + k_e)` at this point's `k_e` (m): what `e_min` is
    /// measured against.
    pub e_ss: f64,
    /// The steady contact force (N), `None` if none was reached.
    pub steady_force: Option<f64>,
    /// The settling time after onset (s), `None` if not settled.
    pub settling: Option<f64>,
    /// The contact force's peak (N).
    pub peak_force: f64,
    /// The thrusters' largest force component (N), from a run.
    pub peak_base_force: Option<f64>,
    /// The joints' largest torque (N m), from a run.
    pub peak_joint_torque: Option<f64>,
    /// `A_c,min / A_c` (eqs. 56, 52) at this point: 1 at `v0 = v_d(k_e)`; from the closed forms.
    pub amplitude: Option<f64>,
}

/// The closed forms at a contact of stiffness `k_e` and an achieved impact velocity `v0`: the
/// response (41) of the design's impedance against the true wrist, contact made at the end of
/// the approach `t_c` if `v0 > 0`.
pub fn closed_form(
    d: &DesignPoint,
    k_e: f64,
    v0: f64,
    t_c: f64,
    band: f64,
) -> Result<Outcome, deorbit_control::ControlError> {
    let design = d.design(k_e)?;
    let e_ss = design.e_ss;
    if v0.is_nan() || v0 <= 0.0 {
        return Ok(Outcome {
            e_ss,
            ..Outcome::default()
        });
    }
    let e_min = design.first_minimum(v0).map_or(e_ss, |(e, _)| e);
    let e_max = design.first_maximum(v0).map_or(e_ss, |(e, _)| e).max(e_ss);
    Ok(Outcome {
        contact_at: Some(t_c),
        lost: e_min <= 0.0,
        e_min,
        e_ss,
        steady_force: Some(design.steady_force()),
        settling: Some(design.settling_time(v0, band)),
        peak_force: k_e * e_max,
        peak_base_force: None,
        peak_joint_torque: None,
        amplitude: Some(design.amplitude(v0).map_or(1.0, |a| e_ss / a)),
    })
}

/// The margin of `o` to each requirement `r` asks for, with the value it is measured on. The
/// thrusters' and joints' peaks only where `o` has them.
pub fn margins(o: &Outcome, r: &Requirements) -> Vec<(Requirement, f64, f64)> {
    let mut out = Vec::with_capacity(7);
    let never = o.contact_at.is_none();
    let u = r.min_undershoot;
    let fraction = o.e_min / o.e_ss;
    let kept = if never || (o.lost && fraction > 0.0) {
        -1.0
    } else {
        (fraction - u) / (1.0 - u)
    };
    out.push((Requirement::ContactKept, kept, fraction));
    let t = o.contact_at.unwrap_or(f64::INFINITY);
    let by = if never {
        -1.0
    } else {
        (r.contact_by - t) / (r.contact_by - r.planned_contact)
    };
    out.push((Requirement::ContactBy, by, t));
    let f_m = r.mission_force;
    let band = match o.steady_force {
        Some(f) if !never => (1.0 - (f - f_m).abs() / (r.force_band * f_m), f),
        _ => (-1.0, f64::NAN),
    };
    out.push((Requirement::ForceBand, band.0, band.1));
    if let Some(limit) = r.settling_time {
        let m = match o.settling {
            Some(t) if !never => (1.0 - t / limit, t),
            _ => (-1.0, f64::INFINITY),
        };
        out.push((Requirement::SettlingTime, m.0, m.1));
    }
    if let Some(limit) = r.peak_force {
        out.push((
            Requirement::PeakForce,
            1.0 - o.peak_force / limit,
            o.peak_force,
        ));
    }
    for (req, limit, value) in [
        (
            Requirement::PeakBaseForce,
            r.peak_base_force,
            o.peak_base_force,
        ),
        (
            Requirement::PeakJointTorque,
            r.peak_joint_torque,
            o.peak_joint_torque,
        ),
    ] {
        if let (Some(limit), Some(v)) = (limit, value) {
            out.push((req, 1.0 - v / limit, v));
        }
    }
    out
}

/// A figure written as JSON's `null` (a NaN or an infinity: `serde_json` has no other way) is
/// read back as NaN: a shard's file (`docs/robust.md`) round-trips its margins' values.
pub(crate) fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The same for a run's margins.
pub(crate) fn margins_nan_if_null<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Vec<(Requirement, f64, f64)>, D::Error> {
    let v = Vec::<(Requirement, Option<f64>, Option<f64>)>::deserialize(d)?;
    Ok(v.into_iter()
        .map(|(r, m, x)| (r, m.unwrap_or(f64::NAN), x.unwrap_or(f64::NAN)))
        .collect())
}
