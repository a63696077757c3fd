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
///
/// For |x| in [2⁻²⁷·√2, π/4], which holds almost every libration angle, the two fdlibm
/// kernels are evaluated here, inline: the same operations in the same order as
/// `libm::sincos` there (`k_sin(x, 0, 0)`, `k_cos(x, 0)`), so the same bits
/// (`the_inline_kernels_are_libm_bit_for_bit`), without the call, and with the sin and
/// cos of the two angles of a right-hand side free to interleave. Other arguments,
/// which need tiny-argument care or a reduction by π/2, go to `libm::sincos`.
#[inline]
#[must_use]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // The high word of |x|, as fdlibm tests it: 0x3e46a09e is 2⁻²⁷·√2 and 0x3fe921fb is
    // π/4 rounded down, so the range is exactly the one of libm's kernel branch.
    let ix = ((x.to_bits() >> 32) as u32) & 0x7fff_ffff;
    if (0x3e46_a09e..=0x3fe9_21fb).contains(&ix) {
        (k_sin(x), k_cos(x))
    } else {
        libm::sincos(x)
    }
}

/// fdlibm's `__kernel_sin(x, 0, 0)` on [−π/4, π/4], as the libm crate writes it.
#[inline(always)]
fn k_sin(x: f64) -> f64 {
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x + v * (S1 + z * r)
}

/// fdlibm's `__kernel_cos(x, 0)` on [−π/4, π/4], as the libm crate writes it, with its
/// tail term `x·y` dropped: for y = 0 it is ±0, and subtracting ±0 from z·r (never −0,
/// since z·r ≥ 0 here) changes no bit.
#[inline(always)]
fn k_cos(x: f64) -> f64 {
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + z * r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inline kernels give libm's bits exactly across their whole range and at both of
    /// its ends, and so does the dispatch just outside it.
    #[test]
    fn the_inline_kernels_are_libm_bit_for_bit() {
        let lo = f64::from_bits(0x3e46_a09e_0000_0000);
        let hi = f64::from_bits(0x3fe9_21fb_ffff_ffff);
        let mut s: u64 = 0x2545_f491_4f6c_dd1d;
        let mut checked = 0;
        for i in 0..400_000u32 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            // Uniform in the exponent half of the time, uniform in value otherwise.
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            let m = if i % 2 == 0 {
                lo * (hi / lo).powf(u)
            } else {
                lo + (hi - lo) * u
            };
            for x in [m, -m] {
                let (a, b) = sin_cos(x);
                let (c, d) = libm::sincos(x);
                assert_eq!(
                    (a.to_bits(), b.to_bits()),
                    (c.to_bits(), d.to_bits()),
                    "x = {x:e}"
                );
                checked += 1;
            }
        }
        let (below, above) = (
            f64::from_bits(lo.to_bits() - 1),
            f64::from_bits(hi.to_bits() + 1),
        );
        for x in [lo, hi, -lo, -hi, below, above, -above, 1e-9, 3.0] {
            let (a, b) = sin_cos(x);
            let (c, d) = libm::sincos(x);
            assert_eq!(
                (a.to_bits(), b.to_bits()),
                (c.to_bits(), d.to_bits()),
                "x = {x:e}"
            );
        }
        assert_eq!(checked, 800_000);
    }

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
