//! sin and cos of one angle, the call the emitted right-hand sides make most.

use wide::f64x2;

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

/// The largest high word of an |x| that the kernels take without reduction
/// (|x| ≲ π/4), and the smallest for which they are used at all (below it,
/// sin x = x and cos x = 1 to the last place): musl's bounds.
const KERNEL_HI: u32 = 0x3fe9_21fb;
const KERNEL_LO: u32 = 0x3e46_a09e;

/// The high word of |x|, which musl's `sincos` branches on.
#[inline]
fn high_word(x: f64) -> u32 {
    // The truncation to 32 bits is the point.
    #[allow(clippy::cast_possible_truncation)]
    let hi = (x.to_bits() >> 32) as u32;
    hi & 0x7fff_ffff
}

/// Whether the minimax kernels take `x` as it is.
#[cfg(test)]
fn in_kernel(x: f64) -> bool {
    (KERNEL_LO..=KERNEL_HI).contains(&high_word(x))
}

/// ((sin a, cos a), (sin b, cos b)): two [`sin_cos`] at once, bit for bit.
///
/// The emitted code pairs the sin_cos calls of two angles it already has (θ and φ
/// in (1.8)) into this call. Where both angles lie in the kernels' range
/// (10⁻⁸ ≲ |x| ≲ π/4, the libration angles nearly always) it evaluates musl's two
/// kernels on both angles side by side, as packed two-lane arithmetic (`wide::f64x2`,
/// SSE2 on x86-64): the same operations in the same order as `libm::sincos`, so the
/// same results to the bit (`sin_cos2_is_two_sin_cos`), in about 60 % of the
/// instructions of two calls (about 75 against 120). An angle below the kernels' range (|x| ≲ 10⁻⁸,
/// and φ ≡ 0 of a tether that starts in the orbital plane) is musl's (x, 1) at once,
/// and the other angle one [`sin_cos`]. Elsewhere it is two [`sin_cos`] calls.
///
/// It is never inlined. Inlined, it made the e = 0 right-hand side of (1.8) too
/// large for the integrator's loop to inline in turn: alternating with two
/// `sin_cos` calls in one process, the 20-orbit run's fastest times were 20 %
/// slower and its median only 4 % faster, where the call kept out of line
/// made the median 12 % faster (2026-12-17, at load 3).
#[inline(never)]
#[must_use]
pub fn sin_cos2(a: f64, b: f64) -> ((f64, f64), (f64, f64)) {
    let hi = [high_word(a), high_word(b)];
    // musl's sincos returns (x, 1) below the kernels' range without calling them; the
    // other angle alone is then one call, which takes fewer instructions than both lanes.
    if hi[1] < KERNEL_LO {
        return (sin_cos(a), (b, 1.0));
    }
    if hi[0] < KERNEL_LO {
        return ((a, 1.0), sin_cos(b));
    }
    if hi[0] > KERNEL_HI || hi[1] > KERNEL_HI {
        return (sin_cos(a), sin_cos(b));
    }
    // `wide`'s two lanes are packed SSE2 on x86-64 (`mulpd`, `addpd`, `subpd` round each
    // lane as the scalar operation does) and plain pairs elsewhere. Written as `[f64; 2]`
    // expressions, the optimiser packed only some of the operations, about 130
    // instructions a call.
    let x = f64x2::new([a, b]);
    let k = f64x2::splat;
    let z = x * x;
    let w = z * z;
    // musl's __sin(x, 0, 0).
    let rs = k(S2) + z * (k(S3) + z * k(S4)) + z * w * (k(S5) + z * k(S6));
    let v = z * x;
    let s = x + v * (k(S1) + z * rs);
    // musl's __cos(x, 0); its `- x·y` term subtracts a zero from a nonzero z·r, which changes nothing.
    let rc = z * (k(C1) + z * (k(C2) + z * k(C3))) + w * w * (k(C4) + z * (k(C5) + z * k(C6)));
    let hz = k(0.5) * z;
    let one_hz = k(1.0) - hz;
    let c = one_hz + (((k(1.0) - one_hz) - hz) + z * rc);
    let (s, c) = (s.to_array(), c.to_array());
    ((s[0], c[0]), (s[1], c[1]))
}

// musl's kernel coefficients (k_sin.c, k_cos.c), by their bits as its comments give them.
const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6);
const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5);
const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D);
const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB);
const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C);
const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C);
const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177);
const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590);
const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD);
const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4);
const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4);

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
    /// The paired call gives exactly what two single calls give, inside the
    /// kernels' range, across its bounds and outside it.
    #[test]
    fn sin_cos2_is_two_sin_cos() {
        let (mut inside, mut tiny) = (0, 0);
        // The last |x| the kernels take and the first they do not.
        let edge = f64::from_bits(u64::from(KERNEL_HI) << 32 | 0xffff_ffff);
        let past = f64::from_bits(u64::from(KERNEL_HI + 1) << 32);
        // The first |x| the kernels take and the last below it, where (x, 1) is returned.
        let low = f64::from_bits(u64::from(KERNEL_LO) << 32);
        let below = f64::from_bits((u64::from(KERNEL_LO) << 32) - 1);
        for i in 0..100_000 {
            let t = f64::from(i) / 100_000.0;
            let a = (t - 0.5) * 1.7;
            let b = 10f64.powf(-12.0 + 13.0 * t) * if i % 2 == 0 { 1.0 } else { -1.0 };
            for (x, y) in [
                (a, b),
                (b, a),
                (a, -a),
                (edge, past),
                (edge, -edge),
                (1e-8, 2e-8),
                (a, 0.0),
                (-0.0, a),
                (b, -b),
                (low, -below),
                (below, f64::from_bits(1)),
            ] {
                let ((s1, c1), (s2, c2)) = sin_cos2(x, y);
                let (e1, e2) = (sin_cos(x), sin_cos(y));
                assert_eq!(
                    (s1.to_bits(), c1.to_bits()),
                    (e1.0.to_bits(), e1.1.to_bits()),
                    "{x}"
                );
                assert_eq!(
                    (s2.to_bits(), c2.to_bits()),
                    (e2.0.to_bits(), e2.1.to_bits()),
                    "{y}"
                );
                inside += usize::from(in_kernel(x) && in_kernel(y));
                tiny += usize::from(high_word(x) < KERNEL_LO || high_word(y) < KERNEL_LO);
            }
        }
        // The test must reach the paired arithmetic, not only the fallback.
        assert!(inside > 100_000 && tiny > 100_000, "{inside} {tiny}");
        let ((s, c), _) = sin_cos2(f64::NAN, 0.1);
        assert!(s.is_nan() && c.is_nan());
    }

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
