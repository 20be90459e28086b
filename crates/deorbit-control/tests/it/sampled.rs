//! The sampled loop's stability bound (`HeldLoop`) against three independent computations: the
//! eigenvalues of the 2 x 2 one-period map written out, the closed-form free-space bound of its
//! Jury conditions, and the growth of the held loop stepped in time by RK4 within each hold.

use deorbit_control::HeldLoop;

/// The one-period map for no delay, written out from the solution of `e'' + w^2 e = const`
/// (a different route from the polynomial), and its spectral radius by the quadratic formula.
fn map_2x2(l: &HeldLoop, t: f64) -> [[f64; 2]; 2] {
    let (w, a, b) = (
        l.hold_frequency,
        l.omega_n * l.omega_n,
        2.0 * l.zeta * l.omega_n,
    );
    let (c, s_w, one_minus_c_w2) = if w > 0.0 {
        let (s, c) = (w * t).sin_cos();
        (c, s / w, (1.0 - c) / (w * w))
    } else {
        (1.0, t, 0.5 * t * t)
    };
    // e' = e - (1 - c)(a e + b v) / w^2 + (s / w) v,  v' = -(s / w)(a e + b v) + c v
    [
        [1.0 - one_minus_c_w2 * a, s_w - one_minus_c_w2 * b],
        [-s_w * a, c - s_w * b],
    ]
}

fn radius_2x2(l: &HeldLoop, t: f64) -> f64 {
    let m = map_2x2(l, t);
    let (tr, _, disc) = trace_det_disc(&m);
    if disc >= 0.0 {
        (tr / 2.0).abs() + disc.sqrt()
    } else {
        (tr * tr / 4.0 - disc).sqrt()
    }
}

fn trace_det_disc(m: &[[f64; 2]; 2]) -> (f64, f64, f64) {
    let tr = m[0][0] + m[1][1];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    (tr, det, tr * tr / 4.0 - det)
}

/// Whether the two eigenvalues are within 1e-3 of each other (relative).
fn near_double_root(l: &HeldLoop, t: f64) -> bool {
    let m = map_2x2(l, t);
    let (tr, _, disc) = trace_det_disc(&m);
    disc.abs().sqrt() < 5e-4 * tr.abs().max(1e-300)
}

#[test]
fn radius_without_delay_is_the_2x2_maps() {
    // A double root (a critically damped design, at small periods) moves by the square root of
    // the coefficients' rounding (about 1e-8) in either computation: it gets that tolerance.
    let (mut worst, mut worst_double) = (0.0_f64, 0.0_f64);
    for &(omega_n, zeta, w) in &[
        (6.03, 0.0995, 14.1),
        (0.6, 1.0, 0.0),
        (2.0, 0.3, 50.0),
        (40.0, 0.05, 3.0),
    ] {
        let l = HeldLoop {
            omega_n,
            zeta,
            hold_frequency: w,
            hold_damping: 0.0,
            delay: 0,
        };
        for k in 1..400 {
            let t = 1e-3 * 1.03_f64.powi(k);
            let r = l.radius(t).unwrap();
            let r2 = radius_2x2(&l, t);
            let d = (r - r2).abs() / r2.max(1.0);
            if near_double_root(&l, t) {
                worst_double = worst_double.max(d);
            } else {
                worst = worst.max(d);
            }
        }
    }
    assert!(worst < 1e-9, "largest relative difference {worst:e}");
    assert!(worst_double < 1e-6, "near a double root: {worst_double:e}");
}

/// With no contact and no delay, the Jury conditions of `z^2 - (2 - x^2 a' - x b') z + ...`
/// (x = omega_n T) give stability exactly for `omega_n T < min(4 zeta, 1 / zeta)`.
#[test]
fn free_space_bound_is_the_closed_form() {
    for &zeta in &[0.1, 0.25, 0.5, 0.7, 1.0, 2.0] {
        for &omega_n in &[0.6, 5.0] {
            let l = HeldLoop {
                omega_n,
                zeta,
                hold_frequency: 0.0,
                hold_damping: 0.0,
                delay: 0,
            };
            let closed = (4.0 * zeta).min(1.0 / zeta) / omega_n;
            let found = l.stable_below().unwrap();
            assert!(
                (found - closed).abs() < 1e-6 * closed,
                "zeta {zeta}, omega_n {omega_n}: {found} s, closed form {closed} s"
            );
            assert!(l.radius(0.99 * closed).unwrap() < 1.0);
            assert!(l.radius(1.01 * closed).unwrap() > 1.0);
        }
    }
}

/// The held loop stepped in time: within each hold `e'' = u_k - w^2 e` by RK4 at 2,000 substeps,
/// the command from the sample `delay` periods old. Over many periods the state grows (or
/// decays) by the spectral radius per period.
fn growth_per_period(l: &HeldLoop, t: f64, periods: usize) -> f64 {
    let (w2, a, b, g) = (
        l.hold_frequency * l.hold_frequency,
        l.omega_n * l.omega_n,
        2.0 * l.zeta * l.omega_n,
        l.hold_damping,
    );
    let mut history = vec![[1.0, 0.3]; l.delay + 1];
    let mut x = [1.0, 0.3];
    let sub = 2000;
    let h = t / sub as f64;
    let mut log_growth = 0.0;
    for _ in 0..periods {
        history.rotate_right(1);
        history[0] = x;
        let old = history[l.delay];
        let u = (w2 - a) * old[0] + (g - b) * old[1];
        let f = |s: [f64; 2]| [s[1], u - w2 * s[0] - g * s[1]];
        for _ in 0..sub {
            let k1 = f(x);
            let k2 = f([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]]);
            let k3 = f([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]]);
            let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]]);
            for i in 0..2 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        // Renormalise the whole history (the map is linear) to keep numbers finite.
        let n = (x[0] * x[0] + x[1] * x[1]).sqrt();
        log_growth += n.ln();
        x = [x[0] / n, x[1] / n];
        for s in &mut history {
            *s = [s[0] / n, s[1] / n];
        }
    }
    (log_growth / periods as f64).exp()
}

#[test]
fn radius_is_the_growth_of_the_loop_stepped_in_time() {
    for delay in [0, 1, 3] {
        for &(omega_n, zeta, w, g, t) in &[
            (6.03, 0.0995, 14.1, 0.0, 0.05),
            (6.03, 0.0995, 14.1, 0.0, 0.3),
            (0.6, 1.0, 0.0, 0.0, 2.0),
            (2.0, 0.3, 50.0, 0.0, 0.02),
            // A stuck pad's damper within the hold (the sampled example's, 5 ms delay unstable).
            (6.03, 0.59, 26.8, 119.0, 0.001),
            (6.03, 0.59, 26.8, 119.0, 0.01),
            (6.03, 0.3, 26.8, 20.0, 0.01),
        ] {
            let l = HeldLoop {
                omega_n,
                zeta,
                hold_frequency: w,
                hold_damping: g,
                delay,
            };
            let r = l.radius(t).unwrap();
            let g = growth_per_period(&l, t, 3000);
            assert!(
                (g - r).abs() < 1e-3 * r,
                "delay {delay}, omega_n {omega_n}, w {w}, T {t}: radius {r}, stepped growth {g}"
            );
        }
    }
}

#[test]
fn a_delay_lowers_the_bound_and_a_long_one_is_not_assessed() {
    let at = |delay| HeldLoop {
        omega_n: 6.03,
        zeta: 0.0995,
        hold_frequency: 14.1,
        hold_damping: 0.0,
        delay,
    };
    let b0 = at(0).stable_below().unwrap();
    let b1 = at(1).stable_below().unwrap();
    let b5 = at(5).stable_below().unwrap();
    assert!(b5 < b1 && b1 < b0, "{b0} {b1} {b5}");
    assert!(at(0).radius(0.5 * b0).unwrap() < 1.0);
    assert!(
        at(deorbit_control::MAX_ASSESSED_DELAY + 1)
            .radius(0.01)
            .is_none()
    );
    assert!(
        at(deorbit_control::MAX_ASSESSED_DELAY + 1)
            .stable_below()
            .is_none()
    );
}
