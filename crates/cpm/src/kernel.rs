//! Weight functions of the MLS approximation and of the non-local average.

/// Cubic B-spline of the normalised distance `s = |X - X_I| / h_I` (MODEL.md eq. 8).
///
/// Returns `(w, dw/ds)`. The support is `s < 1`; the value at `s = 0` is 2/3.
/// No normalisation constant is applied: MLS and the non-local average
/// (MODEL.md eq. 14) both divide it out.
#[inline]
pub fn cubic_bspline(s: f64) -> (f64, f64) {
    if s <= 0.5 {
        (2.0 / 3.0 - 4.0 * s * s + 4.0 * s * s * s, -8.0 * s + 12.0 * s * s)
    } else if s < 1.0 {
        let w = 4.0 / 3.0 - 4.0 * s + 4.0 * s * s - (4.0 / 3.0) * s * s * s;
        (w, -4.0 + 8.0 * s - 4.0 * s * s)
    } else {
        (0.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::cubic_bspline;

    #[test]
    fn spline_is_continuous_with_its_derivative_at_the_joins() {
        let e = 1e-9;
        for s in [0.5, 1.0] {
            let (wl, dl) = cubic_bspline(s - e);
            let (wr, dr) = cubic_bspline(s + e);
            assert!((wl - wr).abs() < 1e-8, "w jumps at s = {s}");
            assert!((dl - dr).abs() < 1e-7, "dw/ds jumps at s = {s}");
        }
        assert_eq!(cubic_bspline(1.0).0, 0.0);
    }

    #[test]
    fn derivative_matches_finite_difference() {
        for i in 1..100 {
            let s = i as f64 / 100.0;
            let h = 1e-6;
            let fd = (cubic_bspline(s + h).0 - cubic_bspline(s - h).0) / (2.0 * h);
            assert!((fd - cubic_bspline(s).1).abs() < 1e-6, "s = {s}");
        }
    }
}
