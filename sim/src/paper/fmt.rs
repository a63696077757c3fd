//! Numbers as the report prints them: a fixed number of significant digits, so that
//! the last digit printed is far above the integrators' error and libm's last bit.

/// `x` with `n` significant digits: fixed-point between 10⁻³ and 10⁵, scientific
/// (`1.234e-5`) outside, and `0` for zero.
pub fn sig(x: f64, n: usize) -> String {
    let n = n.max(1);
    if x == 0.0 || !x.is_finite() {
        return if x == 0.0 { "0".into() } else { format!("{x}") };
    }
    let a = x.abs();
    if (1e-3..1e5).contains(&a) {
        let mag = a.log10().floor() as i64;
        let decimals = (n as i64 - 1 - mag).max(0) as usize;
        let s = format!("{x:.decimals$}");
        // Rounding can carry into a new leading digit (9.9996 → 10.000); one digit
        // fewer then keeps n significant digits.
        let digits = s.chars().filter(char::is_ascii_digit).count();
        let lead_zeros = s
            .trim_start_matches('-')
            .chars()
            .take_while(|c| *c == '0' || *c == '.')
            .filter(|c| *c == '0')
            .count();
        if digits - lead_zeros > n && decimals > 0 {
            format!("{x:.*}", decimals - 1)
        } else {
            s
        }
    } else {
        format!("{x:.*e}", n - 1)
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
    }
}
