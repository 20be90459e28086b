//! The closed-form response (51)-(52) against a numerical solution of (41), and the envelope
//! against a brute-force scan of e(t).

use deorbit_control::{DesignParams, ImpedanceDesign};
use proptest::prelude::*;

/// RK4 of `m e'' + b e' + k e = F_d` from `e = 0`, `e' = v0`; returns e at the sample times.
fn numeric(d: &ImpedanceDesign, v0: f64, t_end: f64, steps: usize) -> Vec<(f64, f64)> {
    let (m, b, k, f) = (d.m_d, d.b_d, d.contact_stiffness(), d.params.f_d);
    let acc = |e: f64, v: f64| (f - b * v - k * e) / m;
    let h = t_end / steps as f64;
    let (mut e, mut v) = (0.0, v0);
    let mut out = vec![(0.0, 0.0)];
    for i in 0..steps {
        let (k1e, k1v) = (v, acc(e, v));
        let (k2e, k2v) = (v + 0.5 * h * k1v, acc(e + 0.5 * h * k1e, v + 0.5 * h * k1v));
        let (k3e, k3v) = (v + 0.5 * h * k2v, acc(e + 0.5 * h * k2e, v + 0.5 * h * k2v));
        let (k4e, k4v) = (v + h * k3v, acc(e + h * k3e, v + h * k3v));
        e += h / 6.0 * (k1e + 2.0 * k2e + 2.0 * k3e + k4e);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        out.push(((i + 1) as f64 * h, e));
    }
    out
}

/// Minimum of the closed-form e(t) over (0, horizon] by a dense scan refined by golden section.
fn scanned_minimum(d: &ImpedanceDesign, v0: f64) -> f64 {
    let period = 2.0 * std::f64::consts::PI / d.damped_frequency().unwrap();
    let horizon = 3.0 * period;
    let n = 3000;
    let h = horizon / n as f64;
    let mut best = (f64::INFINITY, 0.0);
    // Skip the onset (e = 0 at t = 0 exactly); start past the first maximum's neighbourhood.
    for i in 1..=n {
        let t = i as f64 * h;
        let e = d.contact_error(t, v0);
        if e < best.0 && t > 0.25 * period {
            best = (e, t);
        }
    }
    let (mut a, mut b) = (best.1 - h, best.1 + h);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..100 {
        let (c, e) = (b - g * (b - a), a + g * (b - a));
        if d.contact_error(c, v0) < d.contact_error(e, v0) {
            b = e;
        } else {
            a = c;
        }
    }
    d.contact_error(0.5 * (a + b), v0)
}

fn design_strategy() -> impl Strategy<Value = ImpedanceDesign> {
    (
        0.05f64..=1.0,
        0.05f64..5.0,
        0.0f64..4.0,
        0.0f64..6.0,
        -3.0f64..2.0,
    )
        .prop_map(|(zeta_f, omega_nf, lkd, lke, lfd)| {
            ImpedanceDesign::new(DesignParams {
                zeta_f,
                omega_nf,
                k_d: 10f64.powf(lkd),
                k_e: 10f64.powf(lke),
                f_d: 10f64.powf(lfd),
            })
            .unwrap()
        })
        .prop_filter("underdamped contact", |d| d.zeta_c < 0.999)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn closed_form_matches_numerical_solution(zeta_f in 0.05f64..3.0, omega_nf in 0.05f64..5.0, lkd in 0.0f64..4.0, lke in 0.0f64..6.0, lfd in -3.0f64..2.0, vr in 0.0f64..20.0) {
        let d = ImpedanceDesign::new(DesignParams { zeta_f, omega_nf, k_d: 10f64.powf(lkd), k_e: 10f64.powf(lke), f_d: 10f64.powf(lfd) }).unwrap();
        let v0 = vr * d.v_d;
        // Four decay times or twenty periods, whichever is shorter, at 400 RK4 steps a period so
        // the numerical reference itself is accurate to ~1e-10 of the amplitude.
        let period = 2.0 * std::f64::consts::PI / d.omega_nc;
        let t_end = (4.0 / (d.zeta_c * d.omega_nc)).min(20.0 * period);
        let steps = ((t_end / period) * 400.0).max(2000.0) as usize;
        for (t, e) in numeric(&d, v0, t_end, steps).into_iter().step_by(97) {
            let c = d.contact_error(t, v0);
            prop_assert!((c - e).abs() < 1e-7 * (d.e_ss + v0 / d.omega_nc), "t {} closed {} numeric {}", t, c, e);
        }
    }

    #[test]
    fn undershoot_at_v_d_is_positive_equals_57_and_v_d_minimises_the_amplitude(d in design_strategy(), eps in 1e-3f64..0.5) {
        let (e_u, t_u) = d.undershoot().unwrap();
        prop_assert!(e_u > 0.0);
        prop_assert!((d.contact_error(t_u, d.v_d) - e_u).abs() < 1e-12 * d.e_ss);
        let a = d.amplitude(d.v_d).unwrap();
        prop_assert!((a - d.amplitude_min()).abs() < 1e-9 * a);
        prop_assert!(d.amplitude(d.v_d * (1.0 + eps)).unwrap() > a);
        prop_assert!(d.amplitude(d.v_d * (1.0 - eps)).unwrap() > a);
    }

    #[test]
    fn envelope_bound_matches_brute_force_scan(d in design_strategy(), frac in 0.01f64..1.0) {
        let v_max = d.envelope_max().unwrap();
        prop_assert!(v_max > d.v_d);
        // Inside: every v0 in (0, v_max] keeps e > 0 over the response (a sample of the interval).
        prop_assert!(scanned_minimum(&d, frac * v_max) > 0.0);
        // Brute force: bisection on v0 of the scanned minimum agrees with v_max.
        let (mut lo, mut hi) = (0.5 * v_max, 2.0 * v_max);
        prop_assert!(scanned_minimum(&d, lo) > 0.0 && scanned_minimum(&d, hi) < 0.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if scanned_minimum(&d, mid) > 0.0 { lo = mid } else { hi = mid }
        }
        prop_assert!((lo - v_max).abs() < 1e-6 * v_max, "brute force {} vs {}", lo, v_max);
        prop_assert!(scanned_minimum(&d, v_max * (1.0 + 1e-4)) < 0.0);
    }

    #[test]
    fn zeta_f_above_one_is_covered(zeta_f in 1.0f64..10.0, lke in 0.0f64..6.0) {
        // zeta_f > 1 gives zeta_c = zeta_f sqrt(k_d/(k_d+k_e)); while zeta_c < 1 the same
        // envelope theory applies; once zeta_c >= 1 there is no undershoot and no bound.
        let d = ImpedanceDesign::new(DesignParams { zeta_f, k_e: 10f64.powf(lke), ..DesignParams::default() }).unwrap();
        if d.zeta_c < 1.0 {
            let (e_u, _) = d.undershoot().unwrap();
            prop_assert!(e_u > 0.0);
            prop_assert!(d.envelope_max().unwrap() > d.v_d);
        } else {
            prop_assert!(d.undershoot().is_none() && d.envelope_max().is_none());
            // Overdamped: the response from e = 0 with any positive impact velocity never returns to 0.
            for k in 1..200 {
                let t = k as f64 * 0.05 / (d.zeta_c * d.omega_nc);
                prop_assert!(d.contact_error(t, 1e3 * d.v_d) > 0.0);
            }
        }
    }
}
