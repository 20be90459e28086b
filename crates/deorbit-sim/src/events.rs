//! Contact-event location: the sign test at step ends, the cubic-Hermite bound that flags a
//! crossing hidden inside a step, the extremum search on the dense output, and the bisection
//! that ends a step just past a crossing.
//!
//! The contact error `e` is positive in contact and negative in free flight. Each function works
//! on the *signed distance from the boundary* `sign * e` with `sign = +1` in contact and `-1` in
//! free flight ([`side_sign`]), which is positive on the current side.

/// +1 in contact (the error must stay positive), -1 in free flight.
pub fn side_sign(contact: bool) -> f64 {
    if contact { 1.0 } else { -1.0 }
}

/// Whether the sign of `e` at the step's end says the side changed.
pub fn crossed(contact: bool, error: f64) -> bool {
    (error > 0.0) != contact
}

/// The minimum over `[0, 1]` of the cubic Hermite with end values `y0`, `y1` and end slopes
/// `d0`, `d1` (per unit of the interval), sampled finely enough for a bound.
pub fn hermite_minimum(y0: f64, y1: f64, d0: f64, d1: f64) -> f64 {
    let mut lo = y0.min(y1);
    for k in 1..16 {
        let s = k as f64 / 16.0;
        let (s2, s3) = (s * s, s * s * s);
        let y = (2.0 * s3 - 3.0 * s2 + 1.0) * y0
            + (s3 - 2.0 * s2 + s) * d0
            + (-2.0 * s3 + 3.0 * s2) * y1
            + (s3 - s2) * d1;
        lo = lo.min(y);
    }
    lo
}

/// Whether a step that ends on the side it started may still have dipped through zero and back:
/// `e_dot` turns towards the boundary inside the step and the cubic Hermite of `(e, e_dot)` at
/// its ends comes within half the smaller end distance of zero. Then the extremum must be found
/// on the dense output ([`golden_minimum`]).
pub fn may_hide_crossing(
    contact: bool,
    (e0, rate0): (f64, f64),
    (e1, rate1): (f64, f64),
    h: f64,
) -> bool {
    let turning = if contact {
        rate0 < 0.0 && rate1 >= 0.0
    } else {
        rate0 > 0.0 && rate1 <= 0.0
    };
    let sign = side_sign(contact);
    let (y0, y1) = (sign * e0, sign * e1);
    turning && hermite_minimum(y0, y1, sign * rate0 * h, sign * rate1 * h) < 0.5 * y0.min(y1)
}

/// The minimum of a unimodal `f` on `[a, b]` by golden-section search: `(t, f(t))`.
/// One new evaluation per iteration; 45 iterations shrink the bracket by 0.618^45 = 4e-10.
pub fn golden_minimum<E>(
    mut a: f64,
    mut b: f64,
    mut f: impl FnMut(f64) -> Result<f64, E>,
) -> Result<(f64, f64), E> {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c)?, f(d)?);
    for _ in 0..45 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d)?;
        }
    }
    let t = 0.5 * (a + b);
    Ok((t, f(t)?))
}

/// Bisection on a step size in `(0, upper]` for the first size at which `crossed_at(h)` holds
/// (it holds at `upper`), to `tol`. Returns `(hi, last)`: the smallest size known to cross, and
/// the last size tried (the caller re-takes the step at `hi` when they differ).
pub fn bisect_step<E>(
    upper: f64,
    tol: f64,
    mut crossed_at: impl FnMut(f64) -> Result<bool, E>,
) -> Result<(f64, Option<f64>), E> {
    let (mut lo, mut hi) = (0.0f64, upper);
    let mut last = None;
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        last = Some(mid);
        if crossed_at(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok((hi, last))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_minimum_of_a_parabola() {
        // y = (s - 0.5)^2 - 0.01 on [0, 1]: y0 = y1 = 0.24, slopes -1 and +1, minimum -0.01.
        let m = hermite_minimum(0.24, 0.24, -1.0, 1.0);
        assert!((m + 0.01).abs() < 1e-12, "{m}");
        // A monotone cubic's minimum is its smaller end.
        assert_eq!(hermite_minimum(1.0, 2.0, 1.0, 1.0), 1.0);
    }

    #[test]
    fn golden_minimum_finds_a_known_minimum() {
        let (t, v) = golden_minimum(0.0, 3.0, |t| Ok::<_, ()>((t - 1.234).powi(2) + 0.5)).unwrap();
        assert!((t - 1.234).abs() < 1e-8, "{t}");
        assert!((v - 0.5).abs() < 1e-15);
        let (t, v) = golden_minimum(0.0, 1.0, |t| Ok::<_, ()>((7.0 * t).cos())).unwrap();
        assert!((t - std::f64::consts::PI / 7.0).abs() < 1e-8 && (v + 1.0).abs() < 1e-15);
    }

    #[test]
    fn bisection_locates_a_root_to_tolerance() {
        // e(h) = h - 0.3 crosses zero upwards at 0.3.
        let (hi, last) = bisect_step(1.0, 1e-12, |h| Ok::<_, ()>(h - 0.3 > 0.0)).unwrap();
        assert!(hi >= 0.3 && hi - 0.3 <= 1e-12, "{hi}");
        assert!(last.is_some());
        let (hi, _) = bisect_step(1.0, 1e-12, |h| Ok::<_, ()>((h * 10.0).sin() < 0.0)).unwrap();
        assert!((hi - std::f64::consts::PI / 10.0).abs() < 1e-11, "{hi}");
    }

    #[test]
    fn a_dip_through_zero_inside_a_step_is_flagged() {
        // In contact, e = (s - 0.5)^2 - 0.01 over a unit step: positive at both ends, negative
        // in the middle; rates -1 and +1 turn towards the boundary.
        assert!(may_hide_crossing(true, (0.24, -1.0), (0.24, 1.0), 1.0));
        // The same shape well clear of zero is not.
        assert!(!may_hide_crossing(true, (1.24, -1.0), (1.24, 1.0), 1.0));
        // Moving away from the boundary is not a turn.
        assert!(!may_hide_crossing(true, (0.24, 1.0), (0.24, 1.0), 1.0));
        // In free flight the mirror image: e = 0.01 - (s - 0.5)^2.
        assert!(may_hide_crossing(false, (-0.24, 1.0), (-0.24, -1.0), 1.0));
        assert!(crossed(true, -1e-9) && crossed(false, 1e-9) && !crossed(true, 1e-9));
    }
}
