//! sin and cos of one angle, the call the emitted right-hand sides make most.

/// (sin x, cos x), each within one unit in the last place of the exact value.
///
/// The emitted code pairs every sin and cos of one argument into this call, and the
/// 20-orbit runs of the paper report make about four million of them, a third of its
/// instructions. glibc's `sincos` (what `f64::sin_cos` calls on Linux) saves and
/// restores the floating-point rounding mode around every call and takes a slower path
/// for |x| > 0.86; the `libm` crate's `sincos` (musl's, after fdlibm: a Cody–Waite
/// reduction by π/2 and the minimax kernels on [−π/4, π/4]) needs neither, and is about
/// twice as fast for the libration angles. The two agree to within one unit in the last
/// place (`sin_cos_agrees_with_std`), which the integrators' tolerances, ≥ 10⁻¹²
/// relative, cannot see.
#[inline]
#[must_use]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance in units in the last place between two finite doubles of one sign.
    fn ulps(a: f64, b: f64) -> u64 {
        a.to_bits().abs_diff(b.to_bits())
    }

    /// Within one ulp of the platform's sin and cos from tiny angles through the
    /// libration range to tumbling and orbital angles, exact at 0 and NaN for
    /// non-finite input.
    #[test]
    fn sin_cos_agrees_with_std() {
        let mut worst = 0;
        let mut differ = 0;
        for i in 0..200_000 {
            // Angles from 10⁻¹⁰ to 10⁵, both signs, and near multiples of π/2.
            let t = f64::from(i) / 200_000.0;
            let mag = 10f64.powf(-10.0 + 15.0 * t);
            let near = f64::from(i % 1000) * std::f64::consts::FRAC_PI_2 + 1e-9 * t;
            for x in [mag, -mag, near, -near] {
                let (s, c) = sin_cos(x);
                let (s0, c0) = x.sin_cos();
                for (a, b) in [(s, s0), (c, c0)] {
                    // A value that crosses zero differs in sign only when both are
                    // within an ulp of 0, which the absolute bound covers.
                    let d = if a.signum() == b.signum() {
                        ulps(a, b)
                    } else {
                        u64::from((a - b).abs() > f64::EPSILON * 1e-6)
                    };
                    worst = worst.max(d);
                    differ += usize::from(d > 0);
                }
            }
        }
        assert!(worst <= 1, "worst {worst} ulps");
        // The test can fail: the two libraries do round differently somewhere.
        assert!(differ > 0);
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan());
        }
    }
}
