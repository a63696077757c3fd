//! Numbers as the report prints them: a fixed number of significant digits, so that
//! the last digit printed is far above the integrators' error and libm's last bit.

use crate::plot::{push_uint, uint_digits};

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
    let n = n.clamp(1, 15) as i32;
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
    let mag = a.log10().floor() as i32;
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

/// |x|·10^k rounded to an integer with `n` significant digits, and k; a carry into an
/// (n + 1)-th digit is undone by one power of ten fewer.
fn rounded(a: f64, k: i32, n: i32) -> (u64, i32) {
    let m = (a * 10f64.powi(k)).round();
    if m >= 10f64.powi(n) {
        ((a * 10f64.powi(k - 1)).round() as u64, k - 1)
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
}
