//! Sparse multivariate Laurent polynomials with exact coefficients, and
//! rational functions with factored denominators. These are the normal
//! forms behind simplification and the zero-equivalence proof.
//!
//! Atoms are numbered by the [`Normalizer`](crate::simplify::Normalizer) that
//! owns them; a polynomial only makes sense together with its atom table.

use crate::number::Rational;
use crate::work;
use smallvec::{SmallVec, smallvec};
use std::cmp::Ordering;
use std::collections::BTreeMap;

/// The atoms a monomial holds without a heap allocation: most terms of a
/// mechanical system's equations have fewer (a mass, two lengths, the sines
/// or cosines of two angles and two velocities: seven in the symbolic
/// pendulum, where six spilled to the heap on every other product).
const INLINE_ATOMS: usize = 8;

/// Up to how many terms a product or a sum of polynomials sorts them all
/// rather than merging its sorted runs ([`Poly::from_sorted_runs`]): the
/// better of the two on the pendulum and the paper's model, by instruction
/// counts.
const SORT_BELOW: usize = 32;

/// A monomial: `(atom, exponent)` pairs sorted by atom, exponents non-zero.
#[derive(PartialEq, Eq, Hash, Debug, Default)]
pub struct Mono(pub SmallVec<[(u32, i32); INLINE_ATOMS]>);

impl Clone for Mono {
    /// A copy of the pairs in one move: the derived clone pushes them one
    /// by one, and monomials are cloned with every term a sum copies.
    fn clone(&self) -> Self {
        Mono(SmallVec::from_slice(&self.0))
    }
}

impl Mono {
    /// The monomial `1`.
    pub fn one() -> Self {
        Mono(SmallVec::new())
    }

    /// A single atom to a power.
    pub fn atom(a: u32, e: i32) -> Self {
        if e == 0 {
            Mono::one()
        } else {
            Mono(smallvec![(a, e)])
        }
    }

    /// Whether this is `1`.
    pub fn is_one(&self) -> bool {
        self.0.is_empty()
    }

    /// The product of two monomials. A product by `1` is a copy, and a
    /// product that fits inline is merged into an array on the stack and
    /// moved into place whole: pushing each pair onto the result checks its
    /// capacity and whether it spilled to the heap at every pair.
    pub fn mul(&self, other: &Mono) -> Mono {
        let (a, b) = (&self.0, &other.0);
        if a.is_empty() {
            return other.clone();
        }
        if b.is_empty() {
            return self.clone();
        }
        if a.len() + b.len() > INLINE_ATOMS {
            let mut out = SmallVec::with_capacity(a.len() + b.len());
            merge_monos(a, b, |p| out.push(p));
            return Mono(out);
        }
        let mut buf = [(0u32, 0i32); INLINE_ATOMS];
        let mut n = 0;
        merge_monos(a, b, |p| {
            buf[n] = p;
            n += 1;
        });
        Mono(SmallVec::from_buf_and_len(buf, n))
    }

    /// The inverse monomial.
    pub fn inv(&self) -> Mono {
        Mono(self.0.iter().map(|&(a, e)| (a, -e)).collect())
    }

    /// The exponent of atom `a`.
    pub fn exp(&self, a: u32) -> i32 {
        self.0
            .binary_search_by_key(&a, |p| p.0)
            .map(|i| self.0[i].1)
            .unwrap_or(0)
    }

    /// Whether every exponent is non-negative.
    pub fn is_poly(&self) -> bool {
        self.0.iter().all(|p| p.1 > 0)
    }

    /// Whether `other` divides `self` with a polynomial quotient.
    pub fn divisible_by(&self, other: &Mono) -> bool {
        other.0.iter().all(|&(a, e)| self.exp(a) >= e)
    }

    /// The power `self^k`.
    pub fn pow(&self, k: i32) -> Mono {
        if k == 0 {
            return Mono::one();
        }
        Mono(self.0.iter().map(|&(a, e)| (a, e * k)).collect())
    }
}

/// Merges the sorted pairs of `a` and `b` into `put`, adding the
/// exponents of an atom in both and dropping a zero sum.
#[inline(always)]
fn merge_monos(a: &[(u32, i32)], b: &[(u32, i32)], mut put: impl FnMut((u32, i32))) {
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        let (x, y) = (a[i], b[j]);
        if x.0 < y.0 {
            put(x);
            i += 1;
        } else if x.0 > y.0 {
            put(y);
            j += 1;
        } else {
            if x.1 + y.1 != 0 {
                put((x.0, x.1 + y.1));
            }
            i += 1;
            j += 1;
        }
    }
    for &p in &a[i..] {
        put(p);
    }
    for &p in &b[j..] {
        put(p);
    }
}

impl Ord for Mono {
    /// Lexicographic order with atom 0 the most significant: a monomial
    /// order, so that polynomial division is well defined.
    fn cmp(&self, other: &Self) -> Ordering {
        let (a, b) = (&self.0, &other.0);
        let (mut i, mut j) = (0, 0);
        loop {
            match (a.get(i), b.get(j)) {
                (None, None) => return Ordering::Equal,
                (Some(&(_, e)), None) => {
                    return if e > 0 {
                        Ordering::Greater
                    } else {
                        Ordering::Less
                    };
                }
                (None, Some(&(_, e))) => {
                    return if e > 0 {
                        Ordering::Less
                    } else {
                        Ordering::Greater
                    };
                }
                (Some(&(x, e)), Some(&(y, f))) => match x.cmp(&y) {
                    Ordering::Less => {
                        return if e > 0 {
                            Ordering::Greater
                        } else {
                            Ordering::Less
                        };
                    }
                    Ordering::Greater => {
                        return if f > 0 {
                            Ordering::Less
                        } else {
                            Ordering::Greater
                        };
                    }
                    Ordering::Equal => {
                        if e != f {
                            return e.cmp(&f);
                        }
                        i += 1;
                        j += 1;
                    }
                },
            }
        }
    }
}

impl PartialOrd for Mono {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A Laurent polynomial: monomials with non-zero rational coefficients.
///
/// Invariant: the terms are sorted by increasing monomial (the order of
/// [`Mono`]'s `Ord`), each monomial occurs once and no coefficient is zero;
/// so equal polynomials are equal vectors. A sorted vector rather than an
/// ordered map: products and sums are built whole (all products, sorted,
/// then merged) at a fraction of the cost of inserting term by term.
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct Poly(pub Vec<(Mono, Rational)>);

impl Poly {
    /// Zero.
    pub fn zero() -> Self {
        Poly(Vec::new())
    }

    /// A constant.
    pub fn constant(q: Rational) -> Self {
        Self::term(Mono::one(), q)
    }

    /// One.
    pub fn one() -> Self {
        Self::constant(Rational::ONE)
    }

    /// A single term.
    pub fn term(m: Mono, q: Rational) -> Self {
        if q.is_zero() {
            Poly::zero()
        } else {
            Poly(vec![(m, q)])
        }
    }

    /// The polynomial of `terms` in any order, like monomials summed.
    pub fn from_terms(mut terms: Vec<(Mono, Rational)>) -> Self {
        // Equal monomials are merged below and exact sums do not depend on
        // the order of their terms, so the sort need not be stable.
        terms.sort_unstable_by(|a, b| a.0.cmp(&b.0));
        let mut out: Vec<(Mono, Rational)> = Vec::with_capacity(terms.len());
        for (m, q) in terms {
            match out.last_mut() {
                Some((lm, lq)) if *lm == m => *lq = lq.add(&q),
                _ => {
                    if out.last().is_some_and(|(_, q)| q.is_zero()) {
                        out.pop();
                    }
                    out.push((m, q));
                }
            }
        }
        if out.last().is_some_and(|(_, q)| q.is_zero()) {
            out.pop();
        }
        Poly(out)
    }

    /// The polynomial of `runs`, each sorted by increasing monomial with
    /// distinct monomials, like monomials summed: merged pairwise, which
    /// costs the terms times the logarithm of the number of runs, where a
    /// sort of all the terms costs their number's logarithm. The result is
    /// [`Poly::from_terms`] of all the terms: the same exact sums.
    fn from_sorted_runs(mut runs: Vec<Vec<(Mono, Rational)>>) -> Self {
        runs.retain(|r| !r.is_empty());
        while runs.len() > 1 {
            let mut next = Vec::with_capacity(runs.len().div_ceil(2));
            let mut it = runs.into_iter();
            while let Some(a) = it.next() {
                next.push(match it.next() {
                    Some(b) => merge_runs(a, b),
                    None => a,
                });
            }
            runs = next;
        }
        Poly(runs.pop().unwrap_or_default())
    }

    /// The terms in increasing monomial order.
    pub fn terms(&self) -> impl Iterator<Item = (&Mono, &Rational)> {
        self.0.iter().map(|(m, q)| (m, q))
    }

    /// The monomials in increasing order.
    pub fn monomials(&self) -> impl Iterator<Item = &Mono> {
        self.0.iter().map(|(m, _)| m)
    }

    /// Whether this is zero.
    pub fn is_zero(&self) -> bool {
        self.0.is_empty()
    }

    /// The constant value, if this is a constant.
    pub fn as_constant(&self) -> Option<Rational> {
        match self.0.as_slice() {
            [] => Some(Rational::ZERO),
            [(m, q)] if m.is_one() => Some(q.clone()),
            _ => None,
        }
    }

    /// The number of terms.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are no terms.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The sorted merge of `a` and `b`, the latter's coefficients mapped by
    /// `f`: a sum in one pass over both.
    fn merge(
        a: &[(Mono, Rational)],
        b: &[(Mono, Rational)],
        f: impl Fn(&Rational) -> Rational,
    ) -> Poly {
        let mut out = Vec::with_capacity(a.len() + b.len());
        let (mut i, mut j) = (0, 0);
        while i < a.len() && j < b.len() {
            match a[i].0.cmp(&b[j].0) {
                Ordering::Less => {
                    out.push(a[i].clone());
                    i += 1;
                }
                Ordering::Greater => {
                    out.push((b[j].0.clone(), f(&b[j].1)));
                    j += 1;
                }
                Ordering::Equal => {
                    let q = a[i].1.add(&f(&b[j].1));
                    if !q.is_zero() {
                        out.push((a[i].0.clone(), q));
                    }
                    i += 1;
                    j += 1;
                }
            }
        }
        out.extend_from_slice(&a[i..]);
        out.extend(b[j..].iter().map(|(m, q)| (m.clone(), f(q))));
        Poly(out)
    }

    /// The sums over the terms of `w` and `w²`, where `w` is a
    /// coefficient's size ([`Rational::words`]): a product of two terms costs about
    /// `(wᵢ + wⱼ)²` (big-integer products and the gcd that reduces them), so
    /// a product of polynomials costs the sum of that over all pairs.
    fn weights(&self) -> (u64, u64) {
        self.0.iter().fold((0, 0), |(w1, w2), (_, q)| {
            let w = q.words();
            (w1 + w, w2.saturating_add(w.saturating_mul(w)))
        })
    }

    /// The work of `self * other`: Σᵢⱼ (wᵢ + wⱼ)².
    fn mul_work(&self, other: &Poly) -> u64 {
        let (a1, a2) = self.weights();
        let (b1, b2) = other.weights();
        let (la, lb) = (self.len() as u64, other.len() as u64);
        la.saturating_mul(b2)
            .saturating_add(lb.saturating_mul(a2))
            .saturating_add(a1.saturating_mul(b1).saturating_mul(2))
    }

    /// The work of adding `other` into a polynomial: its terms, each at
    /// the cost of its coefficient's size squared.
    fn add_work(other: &Poly) -> u64 {
        let (w1, w2) = other.weights();
        w1.saturating_add(w2)
    }

    /// The sum of `parts`, collected in one sort: summing many polynomials
    /// this way costs their total size, where adding them one by one would
    /// copy the growing sum each time.
    pub fn sum<'a>(parts: impl IntoIterator<Item = &'a Poly>) -> Poly {
        let mut runs: Vec<&Poly> = Vec::new();
        for p in parts {
            if !work::charge(Self::add_work(p)) {
                return Poly::zero();
            }
            runs.push(p);
        }
        if runs.iter().map(|p| p.len()).sum::<usize>() <= SORT_BELOW {
            let terms = runs.iter().flat_map(|p| p.0.iter().cloned()).collect();
            return Self::from_terms(terms);
        }
        Self::from_sorted_runs(runs.into_iter().map(|p| p.0.clone()).collect())
    }

    /// `self + other`.
    pub fn add(&self, other: &Poly) -> Poly {
        let small = if self.len() >= other.len() {
            other
        } else {
            self
        };
        if !work::charge((self.len() + other.len()) as u64 + Self::add_work(small)) {
            return Poly::zero();
        }
        Self::merge(&self.0, &other.0, Rational::clone)
    }

    /// `self - other`.
    pub fn sub(&self, other: &Poly) -> Poly {
        if !work::charge((self.len() + other.len()) as u64 + Self::add_work(other)) {
            return Poly::zero();
        }
        Self::merge(&self.0, &other.0, Rational::neg)
    }

    /// `k * self`.
    pub fn scale(&self, k: &Rational) -> Poly {
        if k.is_zero() {
            return Poly::zero();
        }
        if k.is_one() {
            return self.clone();
        }
        Poly(self.0.iter().map(|(m, q)| (m.clone(), q.mul(k))).collect())
    }

    /// `self * x^m`. The monomial order is lexicographic on exponent
    /// vectors, so a shift keeps the terms in order.
    pub fn shift(&self, m: &Mono) -> Poly {
        if m.is_one() {
            return self.clone();
        }
        Poly(self.0.iter().map(|(n, q)| (n.mul(m), q.clone())).collect())
    }

    /// `q x^m · self` in one pass.
    fn shift_scale(&self, m: &Mono, q: &Rational) -> Poly {
        if q.is_zero() {
            return Poly::zero();
        }
        let one = m.is_one();
        Poly(
            self.0
                .iter()
                .map(|(n, c)| {
                    let n = if one { n.clone() } else { n.mul(m) };
                    let c = if q.is_one() { c.clone() } else { c.mul(q) };
                    (n, c)
                })
                .collect(),
        )
    }

    /// `self * other`.
    pub fn mul(&self, other: &Poly) -> Poly {
        if !work::charge(self.mul_work(other)) {
            return Poly::zero();
        }
        // A single term shifts and scales the other factor; the shift by
        // 1 and the scale by 1 (the product that starts every product of
        // factors) are copies.
        if let [(m, q)] = other.0.as_slice() {
            return self.shift_scale(m, q);
        }
        if let [(m, q)] = self.0.as_slice() {
            return other.shift_scale(m, q);
        }
        if self.len() * other.len() <= SORT_BELOW {
            let mut terms = Vec::with_capacity(self.len() * other.len());
            for (m1, q1) in &self.0 {
                for (m2, q2) in &other.0 {
                    terms.push((m1.mul(m2), q1.mul(q2)));
                }
            }
            return Self::from_terms(terms);
        }
        // A term times the other polynomial is a sorted run: multiplying by
        // a monomial keeps the order (see `shift`) and the monomials distinct.
        let (short, long) = if self.len() <= other.len() {
            (self, other)
        } else {
            (other, self)
        };
        let runs = short
            .0
            .iter()
            .map(|(m1, q1)| {
                long.0
                    .iter()
                    .map(|(m2, q2)| (m1.mul(m2), q1.mul(q2)))
                    .collect()
            })
            .collect();
        Self::from_sorted_runs(runs)
    }

    /// `self^k` for `k ≥ 0`.
    pub fn pow(&self, k: u32) -> Poly {
        if let [(m, q)] = self.0.as_slice() {
            return Self::term_pow(m, q, k);
        }
        let mut out = Poly::one();
        let mut base = self.clone();
        let mut k = k;
        while k > 0 {
            if k & 1 == 1 {
                out = out.mul(&base);
            }
            k >>= 1;
            if k > 0 {
                base = base.mul(&base);
            }
        }
        out
    }

    /// `(q m)^k` by the squarings and products of [`Poly::pow`], each
    /// charged as [`Poly::mul`] charges it, on the one term alone: the
    /// powers of an atom, such as `cos²φ`, that most powers in a normal
    /// form are.
    fn term_pow(m: &Mono, q: &Rational, k: u32) -> Poly {
        // `mul_work` of two one-term polynomials, summed in its order.
        let work = |a: &Rational, b: &Rational| {
            let (wa, wb) = (a.words(), b.words());
            wb.saturating_mul(wb)
                .saturating_add(wa.saturating_mul(wa))
                .saturating_add(wa.saturating_mul(wb).saturating_mul(2))
        };
        let (mut om, mut oq) = (Mono::one(), Rational::ONE);
        let (mut bm, mut bq) = (m.clone(), q.clone());
        let mut k = k;
        while k > 0 {
            if k & 1 == 1 {
                if !work::charge(work(&oq, &bq)) {
                    return Poly::zero();
                }
                om = om.mul(&bm);
                oq = oq.mul(&bq);
            }
            k >>= 1;
            if k > 0 {
                if !work::charge(work(&bq, &bq)) {
                    return Poly::zero();
                }
                bm = bm.mul(&bm);
                bq = bq.mul(&bq);
            }
        }
        Poly::term(om, oq)
    }

    /// The leading term in the lexicographic monomial order.
    pub fn leading(&self) -> Option<(&Mono, &Rational)> {
        self.0.last().map(|(m, q)| (m, q))
    }

    /// The greatest monomial dividing every term (exponent-wise minimum).
    pub fn mono_content(&self) -> Mono {
        let mut it = self.monomials();
        let Some(first) = it.next() else {
            return Mono::one();
        };
        let mut mins: BTreeMap<u32, i32> = first.0.iter().copied().collect();
        let mut present: BTreeMap<u32, usize> = first.0.iter().map(|&(a, _)| (a, 1)).collect();
        let mut count = 1usize;
        for m in it {
            count += 1;
            for &(a, e) in &m.0 {
                let slot = mins.entry(a).or_insert(e);
                *slot = (*slot).min(e);
                *present.entry(a).or_insert(0) += 1;
            }
        }
        // An atom missing from a term has exponent 0 there.
        let mut out = SmallVec::new();
        for (a, e) in mins {
            let e = if present[&a] < count { e.min(0) } else { e };
            if e != 0 {
                out.push((a, e));
            }
        }
        Mono(out)
    }

    /// Whether every exponent is non-negative.
    pub fn is_poly(&self) -> bool {
        self.monomials().all(Mono::is_poly)
    }

    /// The exact quotient `self / d` when `d` divides `self` in the
    /// polynomial ring; both must have non-negative exponents.
    pub fn div_exact(&self, d: &Poly) -> Option<Poly> {
        let (lm, lc) = d.leading()?;
        let (lm, lc) = (lm.clone(), lc.clone());
        let mut r = self.clone();
        let mut q = Poly::zero();
        let mut steps = 0usize;
        while let Some((m, c)) = r.leading() {
            steps += 1;
            if !m.divisible_by(&lm) || steps > 1_000_000 || work::exhausted() {
                return None;
            }
            let tm = m.mul(&lm.inv());
            let tc = c.div(&lc)?;
            let t = Poly::term(tm, tc);
            r = r.sub(&t.mul(d));
            q = q.add(&t);
        }
        Some(q)
    }

    /// Substitutes each atom `a` with exponent `e ≥ 2` in `pairs` by the
    /// polynomial rule `a² → rhs`, repeatedly, until no term has such an
    /// atom squared. Used for `sin² → 1 − cos²` and `(√b)² → b`.
    pub fn reduce_squares(&self, rules: &BTreeMap<u32, (u32, Poly)>) -> Poly {
        let hits = |m: &Mono| {
            m.0.iter()
                .any(|&(a, e)| rules.get(&a).is_some_and(|(deg, _)| e >= *deg as i32))
        };
        // With no term to rewrite, the rewriting below would only sort and
        // collect the terms again into the same polynomial, charging one
        // unit a term.
        if rules.is_empty() {
            return self.clone();
        }
        if !self.monomials().any(hits) {
            work::charge(self.len() as u64);
            return self.clone();
        }
        let mut out = Vec::new();
        // The pending terms are collected as they are rewritten, and taken
        // in decreasing total exponent of the rules' atoms, so that the
        // rewrites of `sin⁶³x` meet and merge level by level: a polynomial
        // number of steps, not 2³¹. The result is the same as rewriting
        // term by term: each monomial is rewritten the same way whatever its
        // coefficient, and the rewriting is linear.
        let key = |m: &Mono| -> i64 {
            m.0.iter()
                .filter(|(a, e)| *e > 0 && rules.contains_key(a))
                .map(|&(_, e)| i64::from(e))
                .sum()
        };
        let mut pending: BTreeMap<(i64, Mono), Rational> = BTreeMap::new();
        let push = |pending: &mut BTreeMap<(i64, Mono), Rational>, m: Mono, q: Rational| {
            add_coefficient(pending, (key(&m), m), q);
        };
        for (m, q) in &self.0 {
            push(&mut pending, m.clone(), q.clone());
        }
        while let Some(((_, m), q)) = pending.pop_last() {
            if !work::charge(1) {
                break;
            }
            let hit = m.0.iter().find_map(|&(a, e)| {
                rules
                    .get(&a)
                    .and_then(|(deg, rhs)| (e >= *deg as i32).then_some((a, e, *deg, rhs)))
            });
            match hit {
                None => out.push((m, q)),
                Some((a, _e, deg, rhs)) => {
                    // Each rewritten term multiplies the coefficient into every
                    // term of the rule: the cost of a product with `rhs`.
                    let w = q.words();
                    if !work::charge(w.saturating_mul(w).saturating_mul(rhs.len() as u64)) {
                        break;
                    }
                    let base = m.mul(&Mono::atom(a, -(deg as i32)));
                    for (rm, rq) in &rhs.0 {
                        push(&mut pending, base.mul(rm), q.mul(rq));
                    }
                }
            }
        }
        Poly::from_terms(out)
    }
}

/// The sorted merge of two sorted runs of distinct monomials, equal
/// monomials summed and zero sums dropped.
fn merge_runs(a: Vec<(Mono, Rational)>, b: Vec<(Mono, Rational)>) -> Vec<(Mono, Rational)> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let mut a = a.into_iter().peekable();
    let mut b = b.into_iter().peekable();
    while let (Some(x), Some(y)) = (a.peek(), b.peek()) {
        match x.0.cmp(&y.0) {
            Ordering::Less => out.extend(a.next()),
            Ordering::Greater => out.extend(b.next()),
            Ordering::Equal => {
                if let (Some((m, p)), Some((_, q))) = (a.next(), b.next()) {
                    let s = p.add(&q);
                    if !s.is_zero() {
                        out.push((m, s));
                    }
                }
            }
        }
    }
    out.extend(a);
    out.extend(b);
    out
}

/// A rational function: a Laurent polynomial over a product of polynomial
/// factors. Invariant: every factor has non-negative exponents, no monomial
/// content, at least two terms and a leading coefficient of 1.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct RatFn {
    /// The numerator.
    pub num: Poly,
    /// The denominator, as `(factor, multiplicity)`.
    pub den: Vec<(Poly, u32)>,
}

impl RatFn {
    /// A polynomial.
    pub fn poly(p: Poly) -> Self {
        RatFn {
            num: p,
            den: Vec::new(),
        }
    }

    /// A constant.
    pub fn constant(q: Rational) -> Self {
        Self::poly(Poly::constant(q))
    }

    /// Whether this is zero.
    pub fn is_zero(&self) -> bool {
        self.num.is_zero()
    }

    fn den_mul(a: &[(Poly, u32)], b: &[(Poly, u32)]) -> Vec<(Poly, u32)> {
        let mut out: Vec<(Poly, u32)> = a.to_vec();
        for (f, k) in b {
            if let Some(slot) = out.iter_mut().find(|(g, _)| g == f) {
                slot.1 += k;
            } else {
                out.push((f.clone(), *k));
            }
        }
        out
    }

    /// `self * other`.
    pub fn mul(&self, other: &RatFn) -> RatFn {
        let mut r = RatFn {
            num: self.num.mul(&other.num),
            den: Self::den_mul(&self.den, &other.den),
        };
        r.cancel();
        r
    }

    /// `self + other`, over the least common multiple of the factor lists.
    pub fn add(&self, other: &RatFn) -> RatFn {
        if self.den.is_empty() && other.den.is_empty() {
            return RatFn::poly(self.num.add(&other.num));
        }
        if self.is_zero() {
            return other.clone();
        }
        if other.is_zero() {
            return self.clone();
        }
        let mut lcm: Vec<(Poly, u32)> = self.den.clone();
        for (f, k) in &other.den {
            if let Some(slot) = lcm.iter_mut().find(|(g, _)| g == f) {
                slot.1 = slot.1.max(*k);
            } else {
                lcm.push((f.clone(), *k));
            }
        }
        let cofactor = |den: &[(Poly, u32)]| {
            let mut c = Poly::one();
            for (f, k) in &lcm {
                let have = den.iter().find(|(g, _)| g == f).map_or(0, |p| p.1);
                if *k > have {
                    c = c.mul(&f.pow(k - have));
                }
            }
            c
        };
        let num = self
            .num
            .mul(&cofactor(&self.den))
            .add(&other.num.mul(&cofactor(&other.den)));
        let mut r = RatFn { num, den: lcm };
        r.cancel();
        r
    }

    /// `-self`.
    pub fn neg(&self) -> RatFn {
        RatFn {
            num: self.num.scale(&Rational::int(-1)),
            den: self.den.clone(),
        }
    }

    /// `1 / self`, or `None` for zero.
    pub fn inv(&self) -> Option<RatFn> {
        if self.num.is_zero() {
            return None;
        }
        // A single term over no denominator inverts term-wise: what the
        // general path computes from its monomial content and coefficient.
        if let ([(m, q)], true) = (self.num.0.as_slice(), self.den.is_empty()) {
            return Some(RatFn::poly(Poly::term(m.inv(), q.recip()?)));
        }
        let mut num = Poly::one();
        for (f, k) in &self.den {
            num = num.mul(&f.pow(*k));
        }
        let (scale, factor) = Self::normalise_factor(&self.num);
        let num = num.shift(&scale.0.inv()).scale(&scale.1.recip()?);
        let den = match factor {
            Some(f) => vec![(f, 1)],
            None => Vec::new(),
        };
        let mut r = RatFn { num, den };
        r.cancel();
        Some(r)
    }

    /// `self^k` for an integer `k`.
    pub fn powi(&self, k: i64) -> Option<RatFn> {
        if k < 0 {
            return self.inv()?.powi(-k);
        }
        let k = u32::try_from(k).ok()?;
        Some(RatFn {
            num: self.num.pow(k),
            den: self.den.iter().map(|(f, e)| (f.clone(), e * k)).collect(),
        })
    }

    /// Splits `p` into `(monomial, coefficient)` and a normalised factor
    /// (`None` when `p` is a single term).
    pub fn normalise_factor(p: &Poly) -> ((Mono, Rational), Option<Poly>) {
        let m = p.mono_content();
        let shifted = p.shift(&m.inv());
        if shifted.len() == 1 {
            let (mm, q) = shifted
                .0
                .first()
                .cloned()
                .unwrap_or((Mono::one(), Rational::ONE));
            return ((m.mul(&mm), q), None);
        }
        let lc = shifted
            .leading()
            .map(|(_, q)| q.clone())
            .unwrap_or(Rational::ONE);
        let f = shifted.scale(&lc.recip().unwrap_or(Rational::ONE));
        ((m, lc), Some(f))
    }

    /// Cancels denominator factors that divide the numerator exactly.
    pub fn cancel(&mut self) {
        if self.den.is_empty() || self.num.is_zero() {
            self.den.clear();
            return;
        }
        let shift = self.num.mono_content();
        let mut num = self.num.shift(&shift.inv());
        let mut i = 0;
        while i < self.den.len() {
            let mut removed = false;
            while self.den[i].1 > 0 {
                match num.div_exact(&self.den[i].0) {
                    Some(q) => {
                        num = q;
                        self.den[i].1 -= 1;
                    }
                    None => break,
                }
            }
            if self.den[i].1 == 0 {
                self.den.remove(i);
                removed = true;
            }
            if !removed {
                i += 1;
            }
        }
        // A numerator that divides a factor: replace the pair by the quotient.
        if num.len() >= 2
            && let Some(i) = self
                .den
                .iter()
                .position(|(f, _)| f.div_exact(&num).is_some())
        {
            {
                let (f, _) = &self.den[i];
                let q = f.div_exact(&num).unwrap_or_else(Poly::one);
                let (scale, factor) = Self::normalise_factor(&q);
                self.den[i].1 -= 1;
                if self.den[i].1 == 0 {
                    self.den.remove(i);
                }
                num = Poly::one()
                    .shift(&scale.0.inv())
                    .scale(&scale.1.recip().unwrap_or(Rational::ONE));
                if let Some(g) = factor {
                    self.den = Self::den_mul(&self.den, &[(g, 1)]);
                }
            }
        }
        self.num = num.shift(&shift);
    }
}

/// Adds `q` to the coefficient of `k`, removing the entry when the sum is
/// zero, so that a map of terms never holds a zero coefficient.
fn add_coefficient<K: Ord>(terms: &mut BTreeMap<K, Rational>, k: K, q: Rational) {
    match terms.entry(k) {
        std::collections::btree_map::Entry::Vacant(v) => {
            v.insert(q);
        }
        std::collections::btree_map::Entry::Occupied(mut o) => {
            let s = o.get().add(&q);
            if s.is_zero() {
                o.remove();
            } else {
                *o.get_mut() = s;
            }
        }
    }
}
