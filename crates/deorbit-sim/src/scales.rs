//! The adaptive integrator's error scales: following the state, or from a scenario's physical
//! scales.

use crate::plant::PlantState;

/// Error scales of the tangent components: `atol + rtol * magnitude`. Positions and velocities of
/// the free bodies (chaser base, target) use a fixed 1 m, 1 m/s magnitude rather than their own:
/// their absolute values depend on the frame (a target pushed for minutes is kilometres away and
/// metres per second fast), and a tolerance relative to them would let the contact error, a small
/// difference of two large positions, drift. Joint angles and rates, and attitudes, are relative.
pub(crate) fn fill_scale(
    model: &deorbit_kinematics::ChaserModel,
    s: &PlantState,
    rtol: f64,
    atol: f64,
    scale: &mut [f64],
) {
    let nv = model.nv();
    let nb = model.root().base_coords();
    let nbv = model.root().base_dofs();
    let translational = model.root().base_translations();
    for k in 0..nv {
        let (qv, uv) = if k < translational {
            (1.0, 1.0)
        } else if k < nbv {
            (1.0, s.u[k].abs())
        } else {
            (s.q[nb + k - nbv].abs(), s.u[k].abs())
        };
        scale[k] = atol + rtol * qv;
        scale[nv + k] = atol + rtol * uv;
    }
    let o = 2 * nv;
    for i in 0..3 {
        scale[o + i] = atol + rtol;
        scale[o + 3 + i] = atol + rtol;
        scale[o + 6 + i] = atol + rtol;
        scale[o + 9 + i] = atol + rtol * s.target.angular_velocity[i].abs();
    }
    // The actuator impulse is bookkeeping: it follows the steps the physics needs.
    for k in 0..6 {
        scale[o + 12 + k] = f64::INFINITY;
    }
    friction_scale(scale, o, atol + rtol);
}

/// With friction (the layout's four more components): the pad's stretch measured like a
/// position (`stretch`), the slip distance and the work as bookkeeping.
fn friction_scale(scale: &mut [f64], o: usize, stretch: f64) {
    if scale.len() >= o + 22 {
        scale[o + 18] = stretch;
        scale[o + 19] = stretch;
        scale[o + 20] = f64::INFINITY;
        scale[o + 21] = f64::INFINITY;
    }
}

/// Tolerances from [`crate::ErrorScales`] (constant over the run).
pub(crate) fn fill_physical_scale(
    model: &deorbit_kinematics::ChaserModel,
    es: &crate::ErrorScales,
    rtol: f64,
    atol: f64,
    scale: &mut [f64],
) {
    let nv = model.nv();
    let translational = model.root().base_translations();
    let (x, v) = (es.length, es.velocity);
    let (a, w) = (x / es.reach, v / es.reach);
    for k in 0..nv {
        let (qs, us) = if k < translational { (x, v) } else { (a, w) };
        scale[k] = atol + rtol * qs;
        scale[nv + k] = atol + rtol * us;
    }
    let o = 2 * nv;
    for i in 0..3 {
        scale[o + i] = atol + rtol * x;
        scale[o + 3 + i] = atol + rtol * a;
        scale[o + 6 + i] = atol + rtol * v;
        scale[o + 9 + i] = atol + rtol * w;
    }
    for k in 0..6 {
        scale[o + 12 + k] = f64::INFINITY;
    }
    friction_scale(scale, o, atol + rtol * x);
}
