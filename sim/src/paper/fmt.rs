//! Numbers as the report prints them: a fixed number of significant digits, so that
//! the last digit printed is far above the integrators' error and libm's last bit.

use crate::plot::{push_uint, uint_digits};
use std::cell::Cell;

thread_local! {
    /// Digits added to every number printed on this thread, 0 but inside
    /// [`with_extra_digits`].
    static EXTRA_DIGITS: Cell<usize> = const { Cell::new(0) };
}

/// Runs `f` with `k` more digits in every number [`push_sig`] and [`push_decimals`]
/// print on this thread, so that a test can compare two builds of the report to a
/// fraction of a unit in the last digit the report prints, where the printed text
/// alone would show only whether a rounding boundary lay between them.
#[cfg(test)]
pub fn with_extra_digits<R>(k: usize, f: impl FnOnce() -> R) -> R {
    let before = EXTRA_DIGITS.with(|c| c.replace(k));
    let r = f();
    EXTRA_DIGITS.with(|c| c.set(before));
    r
}

/// The digits [`with_extra_digits`] adds now.
fn extra_digits() -> usize {
    EXTRA_DIGITS.with(Cell::get)
}

/// `x` with `n` significant digits: fixed-point between 10⁻³ and 10⁵, scientific
/// (`1.234e-5`) outside, and `0` for zero.
///
/// The digits come from one rounding of |x|·10^k to an integer, printed as an integer:
/// the report prints some 100,000 numbers, and integer printing is several times faster
/// than formatting a float with a precision. Ties may round differently from the exact
/// decimal value by one unit in the last digit, which the drift check allows for.
pub fn sig(x: f64, n: usize) -> String {
    let mut out = String::with_capacity(12);
    push_sig(&mut out, x, n);
    out
}

/// Appends [`sig`]`(x, n)` to `out`, without allocating.
pub fn push_sig(out: &mut String, x: f64, n: usize) {
    let n = (n + extra_digits()).clamp(1, 15) as i32;
    if x == 0.0 || !x.is_finite() {
        if x == 0.0 {
            out.push('0');
        } else {
            out.push_str(&format!("{x}"));
        }
        return;
    }
    let a = x.abs();
    if x < 0.0 {
        out.push('-');
    }
    let mag = magnitude(a);
    if (1e-3..1e5).contains(&a) {
        let (digits, decimals) = rounded(a, n - 1 - mag, n);
        push_fixed(out, digits, decimals.max(0) as usize);
        // Above 10ⁿ the last digits are zeros: 271,828 to 3 digits is 272000.
        out.extend(std::iter::repeat_n('0', (-decimals).max(0) as usize));
    } else {
        let (digits, decimals) = rounded(a, n - 1 - mag, n);
        // Rounding may have carried into a new leading digit (9.99e-5 → 1.00e-4).
        let exp = n - 1 - decimals;
        push_fixed(out, digits, (n - 1) as usize);
        out.push('e');
        if exp < 0 {
            out.push('-');
        }
        push_uint(out, u64::from(exp.unsigned_abs()));
    }
}

/// Appends `x` rounded to `d` decimals, all of them printed (`-0.0012300`, `0.0000000`),
/// so that the last digit stands for the same absolute amount in every row: for data
/// that pass through zero, whose significant digits there would be integration error.
/// A value that rounds to zero is printed without a sign.
pub fn push_decimals(out: &mut String, x: f64, d: usize) {
    let d = (d + extra_digits()).min(15);
    if !x.is_finite() {
        out.push_str(&format!("{x}"));
        return;
    }
    let m = (x.abs() * pow10(d as i32)).round();
    if m >= 1e18 {
        // Beyond u64's digits: never for the report's data, printed plainly all the same.
        out.push_str(&format!("{x:.d$}"));
        return;
    }
    if x < 0.0 && m > 0.0 {
        out.push('-');
    }
    let digits = m as u64;
    if d == 0 {
        push_uint(out, digits);
        return;
    }
    let mut buf = [0; 20];
    let s = uint_digits(digits, &mut buf);
    if s.len() > d {
        out.push_str(&s[..s.len() - d]);
    } else {
        out.push('0');
    }
    out.push('.');
    out.extend(std::iter::repeat_n('0', d.saturating_sub(s.len())));
    out.push_str(&s[s.len().saturating_sub(d)..]);
}

/// 10^k for |k| ≤ 22: exact for k ≥ 0 (5²² < 2⁵³) and correctly rounded for k < 0,
/// so each is the value `10f64.powi(k)` computes (a product of exact powers, or one over
/// it), without its loop.
const POW10: [f64; 45] = [
    1e-22, 1e-21, 1e-20, 1e-19, 1e-18, 1e-17, 1e-16, 1e-15, 1e-14, 1e-13, 1e-12, 1e-11, 1e-10,
    1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7,
    1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// 10^k, from the table where it holds the value.
fn pow10(k: i32) -> f64 {
    match usize::try_from(k + 22) {
        Ok(i) if i < POW10.len() => POW10[i],
        _ => 10f64.powi(k),
    }
}

/// ⌊log₁₀ a⌋ for a > 0, by comparison with the powers of ten of [`POW10`] where a lies
/// among them, which is exact; log₁₀ elsewhere. Where log₁₀ rounds up to the next integer
/// (a within an ulp or so below a power of ten) the two differ by one, and [`rounded`]'s
/// carry gives the same digits either way.
fn magnitude(a: f64) -> i32 {
    if !(POW10[0]..POW10[POW10.len() - 1]).contains(&a) {
        return a.log10().floor() as i32;
    }
    // The first power above a, found by bisection: six comparisons.
    let i = POW10.partition_point(|&p| p <= a);
    i as i32 - 23
}

/// |x|·10^k rounded to an integer with `n` significant digits, and k; a carry into an
/// (n + 1)-th digit is undone by one power of ten fewer.
fn rounded(a: f64, k: i32, n: i32) -> (u64, i32) {
    let m = (a * pow10(k)).round();
    if m >= pow10(n) {
        ((a * pow10(k - 1)).round() as u64, k - 1)
    } else {
        (m as u64, k)
    }
}

/// Appends `digits`·10^−`decimals` in fixed point.
fn push_fixed(out: &mut String, digits: u64, decimals: usize) {
    let mut buf = [0; 20];
    let s = uint_digits(digits, &mut buf);
    if decimals == 0 {
        out.push_str(s);
    } else if s.len() > decimals {
        out.push_str(&s[..s.len() - decimals]);
        out.push('.');
        out.push_str(&s[s.len() - decimals..]);
    } else {
        out.push_str("0.");
        out.extend(std::iter::repeat_n('0', decimals - s.len()));
        out.push_str(s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(sig(4.850_209, 4), "4.850");
        assert_eq!(sig(0.348_498, 4), "0.3485");
        assert_eq!(sig(10.076, 4), "10.08");
        assert_eq!(sig(9.99996, 4), "10.00");
        assert_eq!(sig(-270.4, 3), "-270");
        assert_eq!(sig(3.2e-5, 3), "3.20e-5");
        assert_eq!(sig(0.0, 4), "0");
        assert_eq!(sig(123_456.0, 4), "1.235e5");
        assert_eq!(sig(9.9996e-5, 3), "1.00e-4");
        assert_eq!(sig(0.0012345, 3), "0.00123");
        assert_eq!(sig(-0.5, 2), "-0.50");
        assert_eq!(sig(99_999.0, 3), "100000");
        assert_eq!(sig(27_182.8, 3), "27200");
        // The same digits as formatting the float, away from ties.
        for &(x, n) in &[
            (7.25381f64, 5usize),
            (271.828, 4),
            (0.0271828, 3),
            (6.02214e23, 4),
        ] {
            let exact = if (1e-3..1e5).contains(&x) {
                let mag = x.log10().floor() as i32;
                format!("{x:.*}", (n as i32 - 1 - mag).max(0) as usize)
            } else {
                format!("{x:.*e}", n - 1)
            };
            assert_eq!(sig(x, n), exact);
        }
    }

    #[test]
    fn fixed_decimals() {
        let p = |x: f64, d: usize| {
            let mut s = String::new();
            push_decimals(&mut s, x, d);
            s
        };
        assert_eq!(p(-0.001_23, 7), "-0.0012300");
        assert_eq!(p(1.234_567_89e-8, 7), "0.0000000");
        assert_eq!(p(-4e-9, 7), "0.0000000");
        assert_eq!(p(270.123_456, 4), "270.1235");
        assert_eq!(p(-26.7, 0), "-27");
        assert_eq!(p(0.5, 1), "0.5");
        assert_eq!(p(3.0, 2), "3.00");
        assert_eq!(with_extra_digits(2, || p(0.123_456, 2)), "0.1235");
        assert_eq!(p(0.123_456, 2), "0.12");
        assert_eq!(with_extra_digits(3, || sig(4.850_209, 4)), "4.850209");
    }

    /// The table's magnitude is ⌊log₁₀ a⌋ at, just below and just above every power of
    /// ten it holds, and the table's powers are those `powi` computes.
    #[test]
    fn magnitude_and_powers_of_ten() {
        for k in -22..=22 {
            assert_eq!(pow10(k), 10f64.powi(k), "10^{k}");
        }
        for (i, &p) in POW10.iter().enumerate().skip(1) {
            let k = i as i32 - 22;
            assert_eq!(magnitude(p), k, "{p}");
            assert_eq!(magnitude(p.next_up()), k, "above {p}");
            assert_eq!(magnitude(p.next_down()), k - 1, "below {p}");
            assert_eq!(magnitude(2.5 * p), (2.5 * p).log10().floor() as i32);
        }
        assert_eq!(magnitude(3e-30), -30);
        assert_eq!(magnitude(6.02e23), 23);
        // Just below a power of ten the digits agree with those from log₁₀.
        assert_eq!(sig(1000f64.next_down(), 4), "1000");
        assert_eq!(sig(1e-5f64.next_down(), 3), "1.00e-5");
    }
}
