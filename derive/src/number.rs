//! Exact rational numbers: an `i64` fast path that falls back to big integers.
//!
//! Invariant: a [`Rational`] is always in lowest terms with a positive
//! denominator, and the `Small` form is used whenever both parts fit in an
//! `i64`. Equal numbers therefore have equal representations, which the
//! interner relies on.

use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, Signed, ToPrimitive, Zero};
use std::cmp::Ordering;
use std::fmt;

/// An exact rational number of arbitrary precision.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub enum Rational {
    /// `num / den` with `den > 0` and `gcd(num, den) = 1`.
    Small(i64, i64),
    /// The same, when either part does not fit in an `i64`; boxed, so that
    /// the common small numbers (and the terms of every polynomial that
    /// holds them) stay three words long.
    Big(Box<(BigInt, BigInt)>),
}

fn gcd_i128(mut a: i128, mut b: i128) -> i128 {
    // Most operands fit in 64 bits, where a binary gcd needs no division
    // (an `i128` remainder is a library call, the most of parsing `0.1`).
    if let (Ok(x), Ok(y)) = (
        u64::try_from(a.unsigned_abs()),
        u64::try_from(b.unsigned_abs()),
    ) {
        return i128::from(gcd_u64(x, y));
    }
    a = a.abs();
    b = b.abs();
    while b != 0 {
        let t = a % b;
        a = b;
        b = t;
    }
    a
}

/// Stein's binary gcd.
fn gcd_u64(mut a: u64, mut b: u64) -> u64 {
    if a == 0 || b == 0 {
        return a | b;
    }
    let shift = (a | b).trailing_zeros();
    a >>= a.trailing_zeros();
    loop {
        b >>= b.trailing_zeros();
        if a > b {
            std::mem::swap(&mut a, &mut b);
        }
        b -= a;
        if b == 0 {
            return a << shift;
        }
    }
}

impl Rational {
    /// Zero.
    pub const ZERO: Rational = Rational::Small(0, 1);
    /// One.
    pub const ONE: Rational = Rational::Small(1, 1);

    /// The integer `n`.
    pub fn int(n: i64) -> Self {
        Rational::Small(n, 1)
    }

    /// `n / d`, or `None` when `d = 0`.
    pub fn new(n: i64, d: i64) -> Option<Self> {
        if d == 0 {
            return None;
        }
        Some(Self::from_i128(n as i128, d as i128))
    }

    /// `n / 10^shift` for `0 ≤ n` and `shift ≤ 18`, as a parser reads a
    /// decimal: the only common factors are twos and fives, removed without
    /// a gcd. `None` outside that range.
    pub fn decimal(n: i64, shift: u32) -> Option<Self> {
        if n < 0 || shift > 18 {
            return None;
        }
        if n == 0 {
            return Some(Rational::ZERO);
        }
        let twos = n.trailing_zeros().min(shift);
        let (mut n, mut d) = (n >> twos, 10i64.pow(shift) >> twos);
        let mut fives = 0;
        while fives < shift && n % 5 == 0 {
            n /= 5;
            d /= 5;
            fives += 1;
        }
        Some(Rational::Small(n, d))
    }

    fn from_i128(mut n: i128, mut d: i128) -> Self {
        debug_assert!(d != 0);
        // Integers are most of the coefficients: no gcd to take.
        if d == 1
            && let Ok(n) = i64::try_from(n)
        {
            return Rational::Small(n, 1);
        }
        // Both parts in 64 bits (`i64::MIN` excepted, whose negation does
        // not fit): reduce there, without 128-bit divisions.
        if let (Ok(n), Ok(d)) = (i64::try_from(n), i64::try_from(d))
            && n != i64::MIN
            && d != i64::MIN
        {
            let (n, d) = if d < 0 { (-n, -d) } else { (n, d) };
            let g = gcd_u64(n.unsigned_abs(), d.unsigned_abs()) as i64;
            return Rational::Small(n / g, d / g);
        }
        if d < 0 {
            n = -n;
            d = -d;
        }
        let g = gcd_i128(n, d);
        let (n, d) = if g > 1 { (n / g, d / g) } else { (n, d) };
        match (i64::try_from(n), i64::try_from(d)) {
            (Ok(n), Ok(d)) => Rational::Small(n, d),
            _ => Rational::Big(Box::new((BigInt::from(n), BigInt::from(d)))),
        }
    }

    /// `n / d` from big integers; `d` must not be zero.
    pub fn from_big(mut n: BigInt, mut d: BigInt) -> Self {
        if d.is_negative() {
            n = -n;
            d = -d;
        }
        let g = n.gcd(&d);
        if !g.is_one() {
            n /= &g;
            d /= &g;
        }
        match (n.to_i64(), d.to_i64()) {
            (Some(n), Some(d)) => Rational::Small(n, d),
            _ => Rational::Big(Box::new((n, d))),
        }
    }

    /// The gcd of the numerators over the lcm of the denominators, positive
    /// (one when every number is zero), when every number and the result
    /// fit in an `i64`; `None` otherwise, for the big-integer path. The
    /// content of a sum's coefficients is taken for every sum a
    /// presentation collects, and its coefficients are small.
    pub(crate) fn small_content<'a>(ks: impl Iterator<Item = &'a Rational>) -> Option<Rational> {
        let mut num = 0u64;
        let mut den = 1i64;
        for k in ks {
            let Rational::Small(n, d) = k else {
                return None;
            };
            num = gcd_u64(num, n.unsigned_abs());
            let g = gcd_u64(den.unsigned_abs(), d.unsigned_abs()) as i64;
            den = (den / g).checked_mul(*d)?;
        }
        if num == 0 {
            return Some(Rational::ONE);
        }
        Rational::new(i64::try_from(num).ok()?, den)
    }

    fn big_parts(&self) -> (BigInt, BigInt) {
        match self {
            Rational::Small(n, d) => (BigInt::from(*n), BigInt::from(*d)),
            Rational::Big(b) => b.as_ref().clone(),
        }
    }

    /// The size of this number for the work budget, at least 1: its bits
    /// over 4. The budget charges the square of it, which is the order of
    /// the binary gcd that keeps every big result in lowest terms (bits
    /// times words); at `/ 4` one unit of a big product costs about what a
    /// unit of small ones does.
    pub fn words(&self) -> u64 {
        match self {
            Rational::Small(..) => 1,
            Rational::Big(b) => 1 + (b.0.bits() + b.1.bits()) / 4,
        }
    }

    /// The numerator.
    pub fn numer(&self) -> BigInt {
        self.big_parts().0
    }

    /// The denominator (always positive).
    pub fn denom(&self) -> BigInt {
        self.big_parts().1
    }

    /// Whether this is zero.
    pub fn is_zero(&self) -> bool {
        matches!(self, Rational::Small(0, _))
    }

    /// Whether this is one.
    pub fn is_one(&self) -> bool {
        matches!(self, Rational::Small(1, 1))
    }

    /// Whether this is negative.
    pub fn is_negative(&self) -> bool {
        match self {
            Rational::Small(n, _) => *n < 0,
            Rational::Big(b) => b.0.is_negative(),
        }
    }

    /// Whether this is an integer.
    pub fn is_integer(&self) -> bool {
        match self {
            Rational::Small(_, d) => *d == 1,
            Rational::Big(b) => b.1.is_one(),
        }
    }

    /// The value as an `i64`, when it is an integer that fits.
    pub fn to_i64(&self) -> Option<i64> {
        match self {
            Rational::Small(n, 1) => Some(*n),
            _ => None,
        }
    }

    /// The nearest `f64`.
    pub fn to_f64(&self) -> f64 {
        match self {
            Rational::Small(n, d) => *n as f64 / *d as f64,
            Rational::Big(b) => {
                let (n, d) = b.as_ref();
                // Scale both parts down together so that huge numerators and
                // denominators do not overflow to infinity on their own.
                let shift = n.bits().max(d.bits()).saturating_sub(1000);
                let n = (n >> shift).to_f64().unwrap_or(f64::NAN);
                let d = (d >> shift).to_f64().unwrap_or(f64::NAN);
                n / d
            }
        }
    }

    /// `self + other`.
    pub fn add(&self, other: &Rational) -> Rational {
        if let (Rational::Small(a, 1), Rational::Small(c, 1)) = (self, other)
            && let Some(s) = a.checked_add(*c)
        {
            return Rational::Small(s, 1);
        }
        if let (Rational::Small(a, b), Rational::Small(c, d)) = (self, other) {
            let (a, b, c, d) = (*a as i128, *b as i128, *c as i128, *d as i128);
            if let (Some(x), Some(y), Some(z)) =
                (a.checked_mul(d), c.checked_mul(b), b.checked_mul(d))
                && let Some(n) = x.checked_add(y)
            {
                return Self::from_i128(n, z);
            }
        }
        let (a, b) = self.big_parts();
        let (c, d) = other.big_parts();
        Self::from_big(a * &d + c * &b, b * d)
    }

    /// `-self`.
    pub fn neg(&self) -> Rational {
        match self {
            Rational::Small(n, d) if *n != i64::MIN => Rational::Small(-n, *d),
            _ => {
                let (n, d) = self.big_parts();
                Self::from_big(-n, d)
            }
        }
    }

    /// `self - other`.
    pub fn sub(&self, other: &Rational) -> Rational {
        self.add(&other.neg())
    }

    /// `self * other`.
    pub fn mul(&self, other: &Rational) -> Rational {
        if let (Rational::Small(a, 1), Rational::Small(c, 1)) = (self, other)
            && let Some(p) = a.checked_mul(*c)
        {
            return Rational::Small(p, 1);
        }
        if let (Rational::Small(a, b), Rational::Small(c, d)) = (self, other) {
            let (n, z) = (*a as i128 * *c as i128, *b as i128 * *d as i128);
            return Self::from_i128(n, z);
        }
        let (a, b) = self.big_parts();
        let (c, d) = other.big_parts();
        Self::from_big(a * c, b * d)
    }

    /// `1 / self`, or `None` for zero.
    pub fn recip(&self) -> Option<Rational> {
        if self.is_zero() {
            return None;
        }
        // A small number in lowest terms stays in lowest terms upside down,
        // with the sign moved to the new numerator: no gcd and no big
        // integers (every division by a coefficient took both).
        if let Rational::Small(n, d) = *self
            && n != i64::MIN
        {
            return Some(if n < 0 {
                Rational::Small(-d, -n)
            } else {
                Rational::Small(d, n)
            });
        }
        let (n, d) = self.big_parts();
        Some(Self::from_big(d, n))
    }

    /// `self / other`, or `None` when `other` is zero.
    pub fn div(&self, other: &Rational) -> Option<Rational> {
        Some(self.mul(&other.recip()?))
    }

    /// The largest exact power folded to a number, in bits. Beyond it a
    /// power of a number stays symbolic, so that input such as `3^999999`
    /// cannot make the engine compute a million-bit integer.
    pub const MAX_POWER_BITS: u64 = 1 << 16;

    /// Whether `self^k` is small enough to compute exactly.
    pub fn power_is_small(&self, k: i64) -> bool {
        let (n, d) = self.big_parts();
        let bits = n.bits().max(d.bits());
        bits <= 1 || bits.saturating_mul(k.unsigned_abs()) <= Self::MAX_POWER_BITS
    }

    /// `self^k` for an integer `k`; `None` for `0^k` with `k < 0`, and for
    /// `|k| ≥ 2^32`, whose value is not computed.
    pub fn powi(&self, k: i64) -> Option<Rational> {
        // `unsigned_abs`, not `-k`: `k = i64::MIN` has no negation.
        let base = if k < 0 { self.recip()? } else { self.clone() };
        // ±1 to any power, however large, without computing it.
        if base.is_one() || k == 0 {
            return Some(Rational::ONE);
        }
        if base == Rational::int(-1) {
            return Some(if k % 2 == 0 { Rational::ONE } else { base });
        }
        let k = u32::try_from(k.unsigned_abs()).ok()?;
        let (n, d) = base.big_parts();
        Some(Self::from_big(n.pow(k), d.pow(k)))
    }

    /// The exact `q`-th root when it is rational (`q ≥ 1`).
    pub fn root(&self, q: u32) -> Option<Rational> {
        if self.is_negative() && q.is_multiple_of(2) {
            return None;
        }
        let (n, d) = self.big_parts();
        let rn = n.nth_root(q);
        let rd = d.nth_root(q);
        if rn.pow(q) == n && rd.pow(q) == d {
            Some(Self::from_big(rn, rd))
        } else {
            None
        }
    }

    /// The absolute value.
    pub fn abs(&self) -> Rational {
        if self.is_negative() {
            self.neg()
        } else {
            self.clone()
        }
    }
}

impl Ord for Rational {
    fn cmp(&self, other: &Self) -> Ordering {
        if let (Rational::Small(a, b), Rational::Small(c, d)) = (self, other) {
            return (*a as i128 * *d as i128).cmp(&(*c as i128 * *b as i128));
        }
        let (a, b) = self.big_parts();
        let (c, d) = other.big_parts();
        (a * d).cmp(&(c * b))
    }
}

impl PartialOrd for Rational {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl From<i64> for Rational {
    fn from(n: i64) -> Self {
        Rational::int(n)
    }
}

impl fmt::Display for Rational {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (n, d) = self.big_parts();
        if d.is_one() {
            write!(f, "{n}")
        } else {
            write!(f, "{n}/{d}")
        }
    }
}

impl Zero for Rational {
    fn zero() -> Self {
        Rational::ZERO
    }
    fn is_zero(&self) -> bool {
        Rational::is_zero(self)
    }
}

impl std::ops::Add for Rational {
    type Output = Rational;
    fn add(self, rhs: Rational) -> Rational {
        Rational::add(&self, &rhs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A decimal reduced by its twos and fives is the rational reduced by
    /// its gcd, on random digits and on the edges of the range.
    #[test]
    fn decimals_reduce_as_rationals_do() {
        let mut rng = crate::eval::SplitMix(17);
        let mut cases = vec![
            (0, 0),
            (0, 18),
            (1, 18),
            (10i64.pow(18), 18),
            (i64::MAX, 18),
        ];
        for _ in 0..5000 {
            let digits = rng.next_u64() % 19;
            let n = (rng.next_u64() % 10u64.pow(digits as u32).max(1)) as i64;
            // Trailing zeros, the case where the reduction does most.
            let n = n - n % 10i64.pow((rng.next_u64() % 4) as u32).min(n.max(1));
            cases.push((n, (rng.next_u64() % 19) as u32));
        }
        for (n, shift) in cases {
            assert_eq!(
                Rational::decimal(n, shift),
                Rational::new(n, 10i64.pow(shift)),
                "{n} / 10^{shift}"
            );
        }
        assert_eq!(Rational::decimal(-1, 0), None);
        assert_eq!(Rational::decimal(1, 19), None);
    }

    /// The binary gcd against Euclid's, on random and on edge operands.
    #[test]
    fn binary_gcd_is_euclids() {
        fn euclid(mut a: u64, mut b: u64) -> u64 {
            while b != 0 {
                (a, b) = (b, a % b);
            }
            a
        }
        let mut rng = crate::eval::SplitMix(11);
        let edges = [0, 1, 2, 3, 10u64.pow(17), u64::MAX, u64::MAX - 1, 1 << 63];
        for &a in &edges {
            for &b in &edges {
                assert_eq!(gcd_u64(a, b), euclid(a, b), "{a} {b}");
            }
        }
        for _ in 0..10_000 {
            // Multiples of a small k, so that common factors are frequent.
            let k = rng.next_u64() % 1000 + 1;
            let a = (rng.next_u64() >> (rng.next_u64() % 60)) / k * k;
            let b = (rng.next_u64() >> 20) / k * k;
            assert_eq!(gcd_u64(a, b), euclid(a, b), "{a} {b}");
        }
    }

    #[test]
    fn overflow_promotes_to_big() {
        let big = Rational::int(i64::MAX).mul(&Rational::int(i64::MAX));
        assert!(matches!(big, Rational::Big(..)));
        let back = big.div(&Rational::int(i64::MAX)).unwrap();
        assert_eq!(back, Rational::int(i64::MAX));
    }

    #[test]
    fn lowest_terms() {
        assert_eq!(Rational::new(6, -4).unwrap(), Rational::Small(-3, 2));
        assert_eq!(Rational::new(1, 0), None);
    }

    #[test]
    fn roots() {
        assert_eq!(Rational::new(9, 4).unwrap().root(2), Rational::new(3, 2));
        assert_eq!(Rational::int(2).root(2), None);
        assert_eq!(Rational::int(-8).root(3), Some(Rational::int(-2)));
    }

    #[test]
    fn reciprocals_stay_in_lowest_terms() {
        for (n, d) in [
            (3, 4),
            (-3, 4),
            (1, 1),
            (-1, 1),
            (7, 1),
            (-7, 1),
            (i64::MAX, 2),
        ] {
            let q = Rational::new(n, d).unwrap();
            let r = q.recip().unwrap();
            assert_eq!(r, Rational::from_big(BigInt::from(d), BigInt::from(n)));
            assert!(r.mul(&q).is_one());
        }
        let min = Rational::int(i64::MIN);
        assert_eq!(min.recip().unwrap().mul(&min), Rational::ONE);
        assert_eq!(Rational::ZERO.recip(), None);
    }

    #[test]
    fn min_negation() {
        assert_eq!(Rational::int(i64::MIN).neg().neg(), Rational::int(i64::MIN));
    }
}
