//! The presentation form: an expression arranged for a reader and proved
//! equal to its canonical form before it is printed.
//!
//! The canonical form is an expanded sum in structural order, right for
//! proofs and hard to read. [`Ctx::present`] regroups it the way a textbook
//! writes equations of motion: terms with accelerations first, then
//! velocities, then the rest, then the inputs and constants; like terms
//! collected over what they share ((m₁ + m₂) l₁² θ̈₁, 2 G̃ (θ′ + 1) cos²φ);
//! sin x cos x contracted to sin(2x)/2 and cos a cos b ± sin a sin b to
//! cos(a ∓ b); factors in a natural order (numbers, parameters, functions,
//! coordinates, derivatives, sums, trigonometric functions). Definitions
//! such as σ stay folded, since the canonical form keeps them so.
//!
//! The arranged form is rebuilt as an expression and proved equal to the
//! canonical one (an exact zero of the difference). When the proof cannot be
//! made, the presentation falls back to the canonical terms, reordered only,
//! so a presentation is never a lossy print.

use crate::error::Result;
use crate::expr::{Ctx, Func, Id, Node};
use crate::number::Rational;
use num_bigint::BigInt;
use num_integer::Integer;
use smallvec::SmallVec;
use std::cmp::Ordering;

/// A monomial: bases with non-zero rational exponents, in structural order
/// of the bases.
type Mono = Vec<(Id, Rational)>;

/// A signed term of a sum as a coefficient and a monomial.
type Monomial = (Rational, Mono);

/// The class of a term for its place in a sum (`Ctx::class`): the kind of
/// its highest derivative, that derivative's order and the coordinate it is of.
type Class = (u8, u8, Option<Id>);

/// How deep sums nested in factors are arranged in turn.
const MAX_DEPTH: usize = 8;

/// An expression in its presentation form.
#[derive(Clone, Debug)]
pub struct Presentation {
    terms: Vec<Term>,
    /// The arranged form as one expression: factored, with sums nested
    /// inside products, equal to the canonical form.
    pub value: Id,
    /// Whether the arranged form was proved equal to the canonical one. When
    /// it was not, the terms are the canonical ones, reordered.
    pub proved: bool,
}

/// One term: a rational coefficient, the numerator's and the denominator's
/// factors, each list in reading order.
#[derive(Clone, Debug)]
struct Term {
    coeff: Rational,
    num: Vec<Factor>,
    den: Vec<Factor>,
}

impl Term {
    /// Multiplies this term by `other`, or divides it by `other` when
    /// `divide` is set.
    fn splice(&mut self, other: Term, divide: bool) {
        let (num, den) = if divide {
            self.coeff = self.coeff.div(&other.coeff).unwrap_or(self.coeff.clone());
            (other.den, other.num)
        } else {
            self.coeff = self.coeff.mul(&other.coeff);
            (other.num, other.den)
        };
        self.num.extend(num);
        self.den.extend(den);
    }
}

/// A factor: an atom raised to a positive power (`cos²φ`, `θ̈₁`, `G̃`) or a
/// nested arranged sum raised to a positive power.
#[derive(Clone, Debug)]
struct Factor {
    /// Its value as an expression (the power included).
    id: Id,
    /// The base, for the order of factors.
    base: Id,
    /// The place in the natural order of factors.
    rank: u8,
    /// The arranged terms when the base is a sum, with the exponent.
    sum: Option<(Vec<Term>, Rational)>,
}

impl Ctx {
    /// The presentation form of `e`, proved equal to `e`.
    pub fn present(&mut self, e: Id) -> Presentation {
        self.presented(e, true)
    }

    /// The collected, factored form of `e` without the trigonometric
    /// contractions, proved equal to `e`: the form to compute from, where
    /// sin x cos x costs one `sin_cos` and sin(2x) one more.
    pub fn collected(&mut self, e: Id) -> Presentation {
        self.presented(e, false)
    }

    /// The value of [`Ctx::collected`]'s form of `e` without its proof, for
    /// a caller that rewrites the form further and proves the end result
    /// against `e` itself, one proof instead of two; `e` where the form was
    /// made before and did not prove, `None` where it cannot be arranged.
    pub fn collected_unproved(&mut self, e: Id) -> Option<Id> {
        if let Some(p) = self.presented.get(&(e, false)) {
            return Some(p.value);
        }
        let terms = self.arranged(e, false).ok()?;
        self.terms_value(&terms).ok()
    }

    fn presented(&mut self, e: Id, contract: bool) -> Presentation {
        if let Some(p) = self.presented.get(&(e, contract)) {
            return p.clone();
        }
        let p = self.presented_anew(e, contract);
        self.presented.insert((e, contract), p.clone());
        p
    }

    fn presented_anew(&mut self, e: Id, contract: bool) -> Presentation {
        if let Ok(terms) = self.arranged(e, contract)
            && let Ok(value) = self.terms_value(&terms)
        {
            let d = self.sub(value, e);
            if value == e || self.is_identically_zero(d).unwrap_or(false) {
                return Presentation {
                    terms,
                    value,
                    proved: true,
                };
            }
        }
        Presentation {
            terms: self.plain_terms(e, contract),
            value: e,
            proved: false,
        }
    }

    /// The canonical terms of `e`, with factors and terms in reading order
    /// but nothing collected: the fallback, equal to `e` term by term.
    fn plain_terms(&mut self, e: Id, contract: bool) -> Vec<Term> {
        let mut terms: Vec<Term> = sum_terms(self, e)
            .into_iter()
            .filter_map(|t| {
                let (k, m) = split_term(self, t);
                self.term(k, &m, MAX_DEPTH, contract).ok()
            })
            .collect();
        self.sort_terms(&mut terms);
        terms
    }

    fn arranged(&mut self, e: Id, contract: bool) -> Result<Vec<Term>> {
        let terms: Vec<Monomial> = sum_terms(self, e)
            .into_iter()
            .map(|t| split_term(self, t))
            .collect();
        self.arrange(terms, 0, contract)
    }

    /// Arranges a sum given as monomials: dynamic terms (with velocities or
    /// accelerations) collected over their static factors, static terms over
    /// their coordinate-dependent factors, then ordered by class.
    fn arrange(&mut self, terms: Vec<Monomial>, depth: usize, contract: bool) -> Result<Vec<Term>> {
        let terms = if contract {
            self.contract_pythagoras(terms)
        } else {
            terms
        };
        let mut split: Vec<(Rational, Mono, Mono)> = Vec::new();
        for (k, m) in terms {
            let (k, m) = if contract {
                self.contract_product(k, m)?
            } else {
                (k, m)
            };
            let (d, s): (Mono, Mono) = m.into_iter().partition(|(b, _)| is_dynamic(self, *b));
            split.push((k, s, d));
        }
        // A static term joins the dynamic ones that share its static part,
        // as 2 G̃ cos²φ joins 2 G̃ θ′ cos²φ in 2 G̃ (θ′ + 1) cos²φ.
        let dynamic_parts: Vec<Mono> = split
            .iter()
            .filter(|t| !t.2.is_empty())
            .map(|t| t.1.clone())
            .collect();
        let mut dynamic: Vec<(Rational, Mono, Mono)> = Vec::new();
        let mut fixed: Vec<(Rational, Mono, Mono)> = Vec::new();
        for (k, s, d) in split {
            if d.is_empty() && !dynamic_parts.contains(&s) {
                let (x, c): (Mono, Mono) = s.into_iter().partition(|(b, _)| has_coord(self, *b));
                fixed.push((k, x, c));
            } else {
                dynamic.push((k, s, d));
            }
        }
        let n_in = dynamic.len() + fixed.len();
        let mut groups = self.collect(dynamic, contract)?;
        groups.extend(self.collect(fixed, contract)?);
        let mut out = Vec::with_capacity(groups.len());
        // A single group that pulled nothing out would nest the same sum
        // forever; its terms are printed flat instead.
        let trivial = groups.len() == 1 && groups[0].is_trivial() && n_in > 1;
        for g in groups {
            if trivial || depth >= MAX_DEPTH {
                for (k, m) in g.expand() {
                    out.push(self.term(k, &m, depth + 1, contract)?);
                }
            } else {
                out.extend(self.group_term(g, depth, contract)?);
            }
        }
        let classes = self.sort_terms(&mut out);
        // Inside parentheses a positive term leads, as in (1 − μ₃); at the
        // top level only one of the first term's class may move up.
        let first_class = classes.first().map(|c| c.0);
        if let Some(i) = out
            .iter()
            .zip(&classes)
            .position(|(t, c)| !t.coeff.is_negative() && (depth > 0 || Some(c.0) == first_class))
            && i > 0
        {
            let t = out.remove(i);
            out.insert(0, t);
        }
        Ok(out)
    }

    /// Collects `(k, a, b)` products: first over equal `a`, summing the
    /// `b` parts; then groups whose `b` sums agree are merged, summing their
    /// `a` parts.
    fn collect(
        &mut self,
        terms: Vec<(Rational, Mono, Mono)>,
        contract: bool,
    ) -> Result<Vec<Group>> {
        // Pass A: group over the outer part `a`, in order of first appearance.
        let mut by_a: Vec<(Mono, Vec<Monomial>)> = Vec::new();
        for (k, a, b) in terms {
            match by_a.iter_mut().find(|(x, _)| *x == a) {
                Some((_, bs)) => add_monomial(bs, k, b),
                None => by_a.push((a, vec![(k, b)])),
            }
        }
        // Pass B: merge over the normalised inner sum.
        let mut merged: Vec<(Factored, Vec<Monomial>)> = Vec::new();
        for (a, bs) in by_a {
            let mut bs = bs;
            bs.retain(|(k, _)| !k.is_zero());
            if bs.is_empty() {
                continue;
            }
            bs.sort_by(|x, y| cmp_mono(self, &x.1, &y.1));
            let inner = factor_out(&bs);
            let c = inner.coeff.clone();
            let key = Factored {
                coeff: Rational::ONE,
                ..inner
            };
            // Terms that share only a numeric coefficient stay apart: summing
            // them would nest the whole rest of the sum in parentheses.
            let plain = key.common.is_empty() && key.rest.len() == 1 && key.rest[0].1.is_empty();
            match merged.iter_mut().find(|(f, _)| !plain && *f == key) {
                Some((_, outer)) => add_monomial(outer, c, a),
                None => merged.push((key, vec![(c, a)])),
            }
        }
        let mut out = Vec::new();
        for (inner, outer) in merged {
            let mut outer = outer;
            outer.retain(|(k, _)| !k.is_zero());
            if outer.is_empty() {
                continue;
            }
            outer.sort_by(|x, y| cmp_mono(self, &x.1, &y.1));
            let outer = if contract {
                self.contract_sum(outer)?
            } else {
                outer
            };
            out.push(Group {
                outer: factor_out(&outer),
                inner,
            });
        }
        Ok(out)
    }

    /// The term of a group: its common factors, then its outer and inner
    /// sums as nested factors (or multiplied in when they are one term).
    fn group_term(&mut self, g: Group, depth: usize, contract: bool) -> Result<Vec<Term>> {
        let mut coeff = g.outer.coeff.mul(&g.inner.coeff);
        let mut mono: Mono = g.outer.common.clone();
        mono.extend(g.inner.common.iter().cloned());
        let mut sums = Vec::new();
        for rest in [g.outer.rest, g.inner.rest] {
            if rest.len() == 1 {
                let (k, m) = &rest[0];
                coeff = coeff.mul(k);
                mono.extend(m.iter().cloned());
            } else {
                sums.push(rest);
            }
        }
        let mono = merge_mono(self, mono);
        // A lone sum with no factor around it is just its terms.
        if mono.is_empty() && coeff.is_one() && sums.len() == 1 {
            let rest = sums.remove(0);
            return self.arrange(rest, depth + 1, contract);
        }
        let mut t = self.term(coeff, &mono, depth + 1, contract)?;
        for rest in sums {
            let negated: Vec<Monomial> = rest.iter().map(|(k, m)| (k.neg(), m.clone())).collect();
            let (rest, power) = match (perfect_square(self, &rest), perfect_square(self, &negated))
            {
                (Some(root), _) => (root, Rational::int(2)),
                (None, Some(root)) => {
                    t.coeff = t.coeff.neg();
                    (root, Rational::int(2))
                }
                (None, None) => (rest, Rational::ONE),
            };
            let terms = self.arrange(rest, depth + 1, contract)?;
            // A sum that arranges into one term, 1 − cos²θ into sin²θ say,
            // is that term's factors, not a parenthesised (sin²θ).
            if power.is_one() && terms.len() == 1 {
                let [one] = <[Term; 1]>::try_from(terms).unwrap_or_else(|_| unreachable!());
                t.splice(one, false);
                continue;
            }
            let f = self.sum_factor(terms, power)?;
            t.num.push(f);
        }
        self.sort_factors(&mut t.num);
        Ok(vec![t])
    }

    /// A term from a coefficient and a monomial; sums among the bases are
    /// arranged in turn.
    fn term(&mut self, coeff: Rational, m: &Mono, depth: usize, contract: bool) -> Result<Term> {
        let mut t = Term {
            coeff,
            num: Vec::new(),
            den: Vec::new(),
        };
        for (b, k) in m {
            let k_abs = k.abs();
            let f = if let Node::Add(_) = self.node(*b) {
                let terms = if depth >= MAX_DEPTH {
                    self.plain_terms(*b, contract)
                } else {
                    let ms: Vec<Monomial> = sum_terms(self, *b)
                        .into_iter()
                        .map(|x| split_term(self, x))
                        .collect();
                    self.arrange(ms, depth + 1, contract)?
                };
                // A sum that arranges into one term, −(a + g) say, is that
                // term's factors, not a parenthesised (−(a + g)).
                if k_abs.is_one() && terms.len() == 1 {
                    let [one] = <[Term; 1]>::try_from(terms).unwrap_or_else(|_| unreachable!());
                    t.splice(one, k.is_negative());
                    continue;
                }
                self.sum_factor(terms, k_abs)?
            } else {
                let id = self.pow(*b, k_abs)?;
                Factor {
                    id,
                    base: *b,
                    rank: atom_rank(self, *b),
                    sum: None,
                }
            };
            if k.is_negative() {
                t.den.push(f);
            } else {
                t.num.push(f);
            }
        }
        self.sort_factors(&mut t.num);
        self.sort_factors(&mut t.den);
        Ok(t)
    }

    fn sum_factor(&mut self, terms: Vec<Term>, k: Rational) -> Result<Factor> {
        let base = self.terms_value(&terms)?;
        let id = self.pow(base, k.clone())?;
        // One walk finds whether the sum has a derivative and, when it has
        // none, whether it has a coordinate or the independent variable.
        let mut varies = false;
        let dynamic = self.may_move(base)
            && visit_atoms(self, base, |a| {
                varies |= matches!(self.node(a), Node::Coord { .. } | Node::Var(_));
                is_dynamic(self, a)
            });
        let rank = if dynamic {
            RANK_DYNAMIC_SUM
        } else if varies {
            // A sum that varies, with the coordinates or in time as
            // (g − a Ω² cos Ωt) does, follows the constant factors.
            RANK_COORD_SUM
        } else {
            RANK_CONST_SUM
        };
        Ok(Factor {
            id,
            base,
            rank,
            sum: Some((terms, k)),
        })
    }

    /// The value of arranged terms as one expression.
    fn terms_value(&mut self, terms: &[Term]) -> Result<Id> {
        let mut parts = Vec::with_capacity(terms.len());
        for t in terms {
            let mut fs = vec![self.num(t.coeff.clone())];
            fs.extend(t.num.iter().map(|f| f.id));
            for f in &t.den {
                fs.push(self.pow(f.id, Rational::int(-1))?);
            }
            parts.push(self.mul(&fs));
        }
        Ok(self.add(&parts))
    }

    fn sort_factors(&self, fs: &mut [Factor]) {
        fs.sort_by(|a, b| {
            a.rank
                .cmp(&b.rank)
                .then_with(|| is_mass(self, b.base).cmp(&is_mass(self, a.base)))
                .then_with(|| self.cmp(a.base, b.base))
        });
    }

    /// Terms by class (accelerations, velocities, the rest, inputs,
    /// numbers); within a class, a stable sort keeps the collected order.
    /// Within a class, terms follow their highest derivatives in the
    /// structural order of the coordinates (θ̈₁ before θ̈₂); the stable sort
    /// keeps the collected order otherwise.
    ///
    /// The terms move with their keys: a term holds its nested sums, and
    /// copying them at every level of nesting cost more than the sort. The
    /// classes come back in the sorted order, for the caller that reads
    /// them again.
    fn sort_terms(&self, ts: &mut Vec<Term>) -> Vec<Class> {
        let mut keyed: Vec<(Class, Term)> = ts.drain(..).map(|t| (self.class(&t), t)).collect();
        keyed.sort_by(|(a, _), (b, _)| {
            a.0.cmp(&b.0)
                .then(b.1.cmp(&a.1))
                .then_with(|| match (a.2, b.2) {
                    (Some(x), Some(y)) => self.cmp(x, y),
                    _ => Ordering::Equal,
                })
        });
        let mut classes = Vec::with_capacity(keyed.len());
        for (c, t) in keyed {
            classes.push(c);
            ts.push(t);
        }
        classes
    }

    /// The class of a term (0 accelerations, 1 velocities, 2 the rest with
    /// coordinates, 3 without, 4 a number), its highest derivative order and
    /// the first coordinate derivative of that order.
    fn class(&self, t: &Term) -> Class {
        let mut order = 0u8;
        let mut coords = false;
        let mut lead: Option<Id> = None;
        // The lead is the least coordinate derivative of the highest order
        // by the structural order, whatever order the atoms are met in.
        for f in t.num.iter().chain(&t.den) {
            if !self.may_move(f.id) {
                continue;
            }
            visit_atoms(self, f.id, |a| {
                if let Node::Coord { order: o, .. } = self.node(a) {
                    coords = true;
                    let better = match lead {
                        _ if *o > order => true,
                        Some(l) => *o == order && self.cmp(a, l) == Ordering::Less,
                        None => *o >= 1,
                    };
                    if better && *o >= 1 {
                        lead = Some(a);
                    }
                    order = order.max(*o);
                }
                false
            });
        }
        let class = match (order, coords) {
            (2.., _) => 0,
            (1, _) => 1,
            (0, true) => 2,
            _ if t.num.is_empty() && t.den.is_empty() => 4,
            _ => 3,
        };
        (class, order, lead)
    }

    /// `sinᵖx cosᵠx` → `sinⁿ(2x) sinᵖ⁻ⁿx cosᵠ⁻ⁿx / 2ⁿ` with n = min(p, q).
    fn contract_product(&mut self, k: Rational, m: Mono) -> Result<Monomial> {
        let mut k = k;
        let mut m = m;
        loop {
            let pair = m.iter().enumerate().find_map(|(i, (b, p))| {
                let Node::Fn(Func::Sin, x) = self.node(*b) else {
                    return None;
                };
                let x = *x;
                m.iter()
                    .enumerate()
                    .find_map(|(j, (c, q))| match self.node(*c) {
                        Node::Fn(Func::Cos, y) if *y == x && p.is_integer() && q.is_integer() => {
                            Some((i, j, x, p.clone(), q.clone()))
                        }
                        _ => None,
                    })
            });
            let Some((i, j, x, p, q)) = pair else { break };
            if p.is_negative() || q.is_negative() {
                break;
            }
            let n = if p < q { p.clone() } else { q.clone() };
            let two = self.int(2);
            let x2 = self.mul(&[two, x]);
            let s2 = self.sin(x2);
            let mut rest: Mono = Vec::new();
            for (idx, (b, e)) in m.iter().enumerate() {
                let e = if idx == i {
                    e.sub(&n)
                } else if idx == j {
                    e.sub(&q.clone().min(n.clone()))
                } else {
                    e.clone()
                };
                if !e.is_zero() {
                    rest.push((*b, e));
                }
            }
            rest.push((s2, n.clone()));
            let half_n = Rational::new(1, 2)
                .and_then(|h| h.powi(n.to_i64().unwrap_or(1)))
                .unwrap_or(Rational::ONE);
            k = k.mul(&half_n);
            m = merge_mono(self, rest);
        }
        Ok((k, m))
    }

    /// Joins `k M − k M cos²a` into `k M sin²a`, and `k M − k M sin²a`
    /// into `k M cos²a`, where `M` holds a velocity or an acceleration. The canonical form writes every sin²a as
    /// 1 − cos²a, so without this a reader meets m ℓ² φ̈ (1 − cos²θ) where
    /// the textbook has m ℓ² φ̈ sin²θ; joining the two monomials before
    /// they are collected also keeps m ℓ² φ̇ φ̈ sin²θ one term instead of
    /// splitting it over two groups.
    fn contract_pythagoras(&mut self, terms: Vec<Monomial>) -> Vec<Monomial> {
        let mut ts = terms;
        while let Some((i, j, joined)) = self.pythagorean_pair(&ts) {
            ts[i] = joined;
            ts.remove(j);
        }
        ts
    }

    /// The first pair of [`Ctx::contract_pythagoras`]: the index of the
    /// term `k M`, that of `−k M f²` and their join. No term is copied or
    /// sorted unless it has a partner, since most sums have none.
    fn pythagorean_pair(&mut self, ts: &[Monomial]) -> Option<(usize, usize, Monomial)> {
        let two = Rational::int(2);
        for (j, (kj, mj)) in ts.iter().enumerate() {
            // Only terms with velocities or accelerations are joined: a
            // static cos²φ may belong to a square such as (θ′ + 1)² cos²φ,
            // which the join would break.
            if !mj.iter().any(|(b, _)| is_dynamic(self, *b)) {
                continue;
            }
            for (f, e) in mj {
                let Node::Fn(func @ (Func::Sin | Func::Cos), a) = self.node(*f) else {
                    continue;
                };
                if *e < two {
                    continue;
                }
                // The partner is the same term without f², of the opposite
                // sign. A monomial holds each base once, in no set order.
                let rest = e.sub(&two);
                let len = mj.len() - usize::from(rest.is_zero());
                let holds = |m: &Mono| {
                    m.len() == len
                        && m.iter().all(|(b, x)| {
                            if b == f {
                                *x == rest
                            } else {
                                mj.iter().any(|(c, y)| c == b && y == x)
                            }
                        })
                };
                let k = kj.neg();
                let Some(i) = ts.iter().position(|(ki, mi)| *ki == k && holds(mi)) else {
                    continue;
                };
                let (func, a) = (*func, *a);
                let other = match func {
                    Func::Sin => self.cos(a),
                    _ => self.sin(a),
                };
                let (c, o) = split_term(self, other);
                let mut m = ts[i].1.clone();
                m.extend(o.into_iter().map(|(b, x)| (b, x.mul(&two))));
                return Some((i, j, (k.mul(&c).mul(&c), merge_mono(self, m))));
            }
        }
        None
    }

    /// Contracts pairs `cos a cos b ± sin a sin b` and
    /// `sin a cos b ± cos a sin b` that share everything else.
    fn contract_sum(&mut self, terms: Vec<Monomial>) -> Result<Vec<Monomial>> {
        let mut ts = terms;
        'again: loop {
            for i in 0..ts.len() {
                for j in (i + 1)..ts.len() {
                    if let Some(t) = self.contract_pair(&ts[i], &ts[j])? {
                        ts[i] = t;
                        ts.remove(j);
                        continue 'again;
                    }
                }
            }
            return Ok(ts);
        }
    }

    fn contract_pair(&mut self, x: &Monomial, y: &Monomial) -> Result<Option<Monomial>> {
        let s = match y.0.div(&x.0) {
            Some(s)
                if s.abs().is_one()
                    || s.abs() == Rational::int(2)
                    || s.abs() == Rational::new(1, 2).unwrap_or(Rational::ONE) =>
            {
                if s.is_negative() {
                    Rational::int(-1)
                } else {
                    Rational::ONE
                }
            }
            _ => return Ok(None),
        };
        let equal = x.0.abs() == y.0.abs();
        let common = mono_gcd(&[&x.1, &y.1]);
        let (Some(rx), Some(ry)) = (
            trig_pair(self, &mono_div(&x.1, &common)),
            trig_pair(self, &mono_div(&y.1, &common)),
        ) else {
            return Ok(None);
        };
        let plus = s.is_one();
        let f = match (rx, ry) {
            // 2k cos²a − k = k cos(2a), in either order.
            (Trig::Cc(a, b), Trig::One) | (Trig::One, Trig::Cc(a, b))
                if a == b
                    && !plus
                    && (x.0.abs() == y.0.abs().mul(&Rational::int(2))
                        || y.0.abs() == x.0.abs().mul(&Rational::int(2))) =>
            {
                let (big, small) = if x.0.abs() > y.0.abs() {
                    (x, y)
                } else {
                    (y, x)
                };
                if big.0.abs() != small.0.abs().mul(&Rational::int(2)) {
                    return Ok(None);
                }
                let two = self.int(2);
                let arg = self.mul(&[two, a]);
                let c = self.cos(arg);
                let (_, f) = split_term(self, c);
                let mut m = common;
                m.extend(f);
                return Ok(Some((small.0.neg(), merge_mono(self, m))));
            }
            _ if !equal => return Ok(None),
            (Trig::Cc(a, b), Trig::Ss(c, d)) if same_pair(a, b, c, d) => {
                let arg = if plus {
                    self.sub(a, b)
                } else {
                    self.add(&[a, b])
                };
                self.cos(arg)
            }
            (Trig::Ss(c, d), Trig::Cc(a, b)) if same_pair(a, b, c, d) => {
                // sin a sin b ± cos a cos b = ±(cos a cos b ± sin a sin b).
                let arg = if plus {
                    self.sub(a, b)
                } else {
                    self.add(&[a, b])
                };
                let c = self.cos(arg);
                if plus { c } else { self.neg(c) }
            }
            (Trig::Sc(a, b), Trig::Sc(c, d)) if a == d && b == c && a != b => {
                // sin a cos b ± sin b cos a = sin(a ± b); a difference is
                // written with its arguments in structural order, as
                // sin(θ₁ − θ₂) rather than −sin(θ₂ − θ₁).
                if plus {
                    let arg = self.add(&[a, b]);
                    self.sin(arg)
                } else if self.cmp(a, b) == Ordering::Greater {
                    let arg = self.sub(b, a);
                    let s = self.sin(arg);
                    self.neg(s)
                } else {
                    let arg = self.sub(a, b);
                    self.sin(arg)
                }
            }
            _ => return Ok(None),
        };
        let (k, f) = split_term(self, f);
        let mut m = common;
        m.extend(f);
        Ok(Some((x.0.mul(&k), merge_mono(self, m))))
    }
}

/// A collected group: `outer × inner`, each factored as a coefficient, a
/// common monomial and the remaining sum.
struct Group {
    outer: Factored,
    inner: Factored,
}

impl Group {
    fn is_trivial(&self) -> bool {
        self.outer.common.is_empty()
            && self.inner.common.is_empty()
            && self.outer.coeff.is_one()
            && self.inner.coeff.is_one()
            && (self.outer.rest.len() == 1 || self.inner.rest.len() == 1)
    }

    /// The group multiplied out again, as monomials.
    fn expand(self) -> Vec<Monomial> {
        let k = self.outer.coeff.mul(&self.inner.coeff);
        let mut out = Vec::new();
        for (ko, mo) in &self.outer.rest {
            for (ki, mi) in &self.inner.rest {
                let mut m = self.outer.common.clone();
                m.extend(self.inner.common.iter().cloned());
                m.extend(mo.iter().cloned());
                m.extend(mi.iter().cloned());
                out.push((k.mul(ko).mul(ki), m));
            }
        }
        out
    }
}

/// `coeff × common × Σ rest`.
#[derive(Clone, Debug, PartialEq)]
struct Factored {
    coeff: Rational,
    common: Mono,
    rest: Vec<Monomial>,
}

/// Pulls the numeric content and the common monomial out of a sum. The
/// content is negative when more terms are negative than positive, and on a
/// tie when the simplest term (the fewest bases, the first in order) is:
/// a reader writes (g − a cos Ωt), (1 − 2 μ₃) and −(a + b − c), not
/// −(a cos Ωt − g). The rule reads the monomials, not their signs, so a sum
/// and its negative factor to the same inner sum and the emitter still
/// shares it.
fn factor_out(terms: &[Monomial]) -> Factored {
    let negative = terms.iter().filter(|t| t.0.is_negative()).count();
    let simplest = terms.iter().min_by_key(|t| t.1.len());
    let flip = match (2 * negative).cmp(&terms.len()) {
        Ordering::Greater => true,
        Ordering::Less => false,
        Ordering::Equal => simplest.is_some_and(|t| t.0.is_negative()),
    };
    let coeff = content(terms.iter().map(|t| &t.0));
    let coeff = if flip { coeff.neg() } else { coeff };
    let monos: Vec<&Mono> = terms.iter().map(|t| &t.1).collect();
    let common = mono_gcd(&monos);
    // Most sums have no content but their sign: a division by ±1 is the
    // coefficient itself or its negation.
    let divided = |k: &Rational| {
        if coeff.is_one() {
            k.clone()
        } else if coeff.neg().is_one() {
            k.neg()
        } else {
            k.div(&coeff).unwrap_or_else(|| k.clone())
        }
    };
    let rest = terms
        .iter()
        .map(|(k, m)| (divided(k), mono_div(m, &common)))
        .collect();
    Factored {
        coeff,
        common,
        rest,
    }
}

/// The gcd of the numerators over the lcm of the denominators, positive.
fn content<'a>(ks: impl Iterator<Item = &'a Rational> + Clone) -> Rational {
    if let Some(c) = Rational::small_content(ks.clone()) {
        return c;
    }
    let mut num = BigInt::from(0);
    let mut den = BigInt::from(1);
    for k in ks {
        num = num.gcd(&k.numer());
        den = den.lcm(&k.denom());
    }
    if num == BigInt::from(0) {
        return Rational::ONE;
    }
    Rational::from_big(num, den)
}

fn add_monomial(ms: &mut Vec<Monomial>, k: Rational, m: Mono) {
    match ms.iter_mut().find(|(_, x)| *x == m) {
        Some((c, _)) => *c = c.add(&k),
        None => ms.push((k, m)),
    }
}

/// The bases common to every monomial, each with the exponent nearest to
/// zero when all exponents have the same sign.
fn mono_gcd(ms: &[&Mono]) -> Mono {
    let Some(first) = ms.first() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (b, e) in first.iter() {
        let mut g = e.clone();
        let mut ok = true;
        for m in &ms[1..] {
            match m.iter().find(|(c, _)| c == b) {
                Some((_, f)) if f.is_negative() == e.is_negative() => {
                    if f.abs() < g.abs() {
                        g = f.clone();
                    }
                }
                _ => {
                    ok = false;
                    break;
                }
            }
        }
        if ok {
            out.push((*b, g));
        }
    }
    out
}

fn mono_div(m: &Mono, d: &Mono) -> Mono {
    m.iter()
        .filter_map(|(b, e)| {
            let e = match d.iter().find(|(c, _)| c == b) {
                Some((_, f)) => e.sub(f),
                None => e.clone(),
            };
            (!e.is_zero()).then_some((*b, e))
        })
        .collect()
}

/// Multiplies equal bases together and sorts by base.
fn merge_mono(ctx: &Ctx, m: Mono) -> Mono {
    let mut out: Mono = Vec::with_capacity(m.len());
    for (b, e) in m {
        match out.iter_mut().find(|(c, _)| *c == b) {
            Some((_, f)) => *f = f.add(&e),
            None => out.push((b, e)),
        }
    }
    out.retain(|(_, e)| !e.is_zero());
    out.sort_by(|a, b| ctx.cmp(a.0, b.0));
    out
}

fn cmp_mono(ctx: &Ctx, a: &Mono, b: &Mono) -> Ordering {
    for (x, y) in a.iter().zip(b) {
        let o = ctx.cmp(x.0, y.0).then_with(|| x.1.cmp(&y.1));
        if o != Ordering::Equal {
            return o;
        }
    }
    a.len().cmp(&b.len())
}

/// A product of two sines or cosines of the first degree, or nothing.
enum Trig {
    /// The empty product.
    One,
    /// `cos a cos b`.
    Cc(Id, Id),
    /// `sin a sin b`.
    Ss(Id, Id),
    /// `sin a cos b`.
    Sc(Id, Id),
}

fn trig_pair(ctx: &Ctx, m: &Mono) -> Option<Trig> {
    let mut fs = Vec::new();
    for (b, e) in m {
        let n = e.to_i64().filter(|n| (1..=2).contains(n))?;
        let Node::Fn(f @ (Func::Sin | Func::Cos), x) = ctx.node(*b) else {
            return None;
        };
        for _ in 0..n {
            fs.push((*f, *x));
        }
    }
    match fs.as_slice() {
        [] => Some(Trig::One),
        [(Func::Cos, a), (Func::Cos, b)] => Some(Trig::Cc(*a, *b)),
        [(Func::Sin, a), (Func::Sin, b)] => Some(Trig::Ss(*a, *b)),
        [(Func::Sin, a), (Func::Cos, b)] => Some(Trig::Sc(*a, *b)),
        [(Func::Cos, b), (Func::Sin, a)] => Some(Trig::Sc(*a, *b)),
        _ => None,
    }
}

/// `a ± b` when the three terms are `a² ± 2ab + b²`, for monomials `a`
/// and `b` with positive square coefficients.
fn perfect_square(ctx: &Ctx, ts: &[Monomial]) -> Option<Vec<Monomial>> {
    if ts.len() != 3 {
        return None;
    }
    let root = |(k, m): &Monomial| -> Option<Monomial> {
        if k.is_negative() {
            return None;
        }
        let r = k.root(2)?;
        let half = Rational::new(1, 2)?;
        let m: Option<Mono> = m
            .iter()
            .map(|(b, e)| {
                let h = e.mul(&half);
                h.is_integer().then_some((*b, h))
            })
            .collect();
        Some((r, m?))
    };
    for (i, j, c) in [(0, 1, 2), (0, 2, 1), (1, 2, 0)] {
        let (Some(a), Some(b)) = (root(&ts[i]), root(&ts[j])) else {
            continue;
        };
        let mut ab = a.1.clone();
        ab.extend(b.1.iter().cloned());
        let ab = merge_mono(ctx, ab);
        if ab != ts[c].1 {
            continue;
        }
        let two_ab = a.0.mul(&b.0).mul(&Rational::int(2));
        if ts[c].0 == two_ab {
            return Some(vec![a, b]);
        }
        if ts[c].0 == two_ab.neg() {
            return Some(vec![a, (b.0.neg(), b.1)]);
        }
    }
    None
}

fn same_pair(a: Id, b: Id, c: Id, d: Id) -> bool {
    (a == c && b == d) || (a == d && b == c)
}

fn sum_terms(ctx: &Ctx, e: Id) -> Vec<Id> {
    match ctx.node(e) {
        Node::Add(xs) => xs.to_vec(),
        _ => vec![e],
    }
}

/// The value of each expression at one point shared by all (every free atom
/// at a fixed value in (0.3, 1.7)), where it has one.
fn fingerprints(ctx: &mut Ctx, es: &[Id]) -> std::collections::BTreeMap<Id, f64> {
    let expanded: Vec<Option<Id>> = es.iter().map(|&e| ctx.expand_definitions(e).ok()).collect();
    // The atoms of every expression in one walk: the terms share most of
    // their nodes.
    let walked: Vec<Id> = expanded.iter().flatten().copied().collect();
    let atoms = ctx.atoms_in_turn(&walked);
    let point = crate::eval::fixed_point(&atoms);
    let mut out = std::collections::BTreeMap::new();
    for (&e, x) in es.iter().zip(expanded) {
        if let Some(v) = x.and_then(|x| ctx.eval(x, &point).ok()) {
            out.insert(e, v);
        }
    }
    out
}

/// A canonical term as its coefficient and monomial.
fn split_term(ctx: &Ctx, t: Id) -> Monomial {
    let factors = match ctx.node(t) {
        Node::Mul(xs) => xs.to_vec(),
        _ => vec![t],
    };
    let mut k = Rational::ONE;
    let mut m = Vec::new();
    for f in factors {
        match ctx.node(f) {
            Node::Num(q) => k = k.mul(q),
            Node::Pow(b, e) => m.push((*b, e.clone())),
            _ => m.push((f, Rational::ONE)),
        }
    }
    (k, m)
}

/// Whether a parameter names a mass (`m`, `M₂`, `μ₃`): textbooks write the
/// mass first, as in m₁ l₁² θ̈₁.
fn is_mass(ctx: &Ctx, b: Id) -> bool {
    match ctx.node(b) {
        Node::Param(n) => ctx
            .name_str(*n)
            .chars()
            .next()
            .is_some_and(|c| matches!(c, 'm' | 'M' | 'μ')),
        _ => false,
    }
}

/// A velocity, an acceleration or a higher derivative of a coordinate.
fn is_dynamic(ctx: &Ctx, b: Id) -> bool {
    matches!(ctx.node(b), Node::Coord { order: 1.., .. })
}

fn has_coord(ctx: &Ctx, b: Id) -> bool {
    ctx.may_move(b) && visit_atoms(ctx, b, |a| matches!(ctx.node(a), Node::Coord { .. }))
}

/// [`Ctx::visit_atoms`], with a power or function of an atom (`cos²φ`,
/// `θ̈₁`, the most of the factors a presentation classifies) walked down to
/// its atom directly, and the nodes of a small sum remembered in a short
/// list: the set of visited nodes that a larger expression needs cost more
/// than the walk. Callers do not depend on the order the atoms are met in.
fn visit_atoms(ctx: &Ctx, id: Id, mut f: impl FnMut(Id) -> bool) -> bool {
    let mut x = id;
    loop {
        match ctx.node(x) {
            Node::Pow(b, _) => x = *b,
            Node::Fn(_, a) => x = *a,
            Node::Param(_) | Node::Var(_) | Node::Coord { .. } => return f(x),
            Node::Num(_) => return false,
            _ => return walk_atoms(ctx, x, f),
        }
    }
}

/// How many nodes a walk remembers in a list before it takes a hash set.
const SHORT_WALK: usize = 32;

/// The walk of [`Ctx::visit_atoms`] over the DAG of `root`, each node once.
fn walk_atoms(ctx: &Ctx, root: Id, mut f: impl FnMut(Id) -> bool) -> bool {
    let mut seen: SmallVec<[Id; SHORT_WALK]> = SmallVec::new();
    let mut set: Option<rustc_hash::FxHashSet<Id>> = None;
    let mut stack: SmallVec<[Id; SHORT_WALK]> = SmallVec::new();
    stack.push(root);
    while let Some(x) = stack.pop() {
        let new = match &mut set {
            Some(set) => set.insert(x),
            None if seen.contains(&x) => false,
            None if seen.len() < SHORT_WALK => {
                seen.push(x);
                true
            }
            None => {
                let mut all: rustc_hash::FxHashSet<Id> = seen.iter().copied().collect();
                all.insert(x);
                set = Some(all);
                true
            }
        };
        if !new {
            continue;
        }
        match ctx.node(x) {
            Node::Param(_) | Node::Var(_) | Node::Coord { .. } => {
                if f(x) {
                    return true;
                }
            }
            Node::Apply { f: g, args, .. } => {
                if ctx.def(*g).body.is_none() && f(x) {
                    return true;
                }
                stack.extend_from_slice(args);
            }
            _ => stack.extend_from_slice(ctx.child_ids(x)),
        }
    }
    false
}

const RANK_CONST_SUM: u8 = 1;
const RANK_DYNAMIC_SUM: u8 = 7;
const RANK_COORD_SUM: u8 = 8;

/// The natural order of factors: parameters, functions, coordinates,
/// derivatives, sums of derivatives, other sums, elementary functions.
fn atom_rank(ctx: &Ctx, b: Id) -> u8 {
    match ctx.node(b) {
        Node::Num(_) => 0,
        Node::Param(_) => 2,
        Node::Var(_) => 3,
        Node::Apply { .. } => 4,
        Node::Coord { order: 0, .. } => 5,
        Node::Coord { .. } => 6,
        Node::Fn(..) => 9,
        _ => 10,
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Style {
    Text,
    Latex,
}

impl Presentation {
    /// The terms, signed: `("", first)`, then `("+", t)` or `("−", t)`.
    fn pieces(&self, s: &mut Strings) -> Vec<(bool, String)> {
        self.terms
            .iter()
            .map(|t| (t.coeff.is_negative(), s.term(t)))
            .collect()
    }

    /// The terms in the order of `order`, the top-level terms of a sum as
    /// written elsewhere (a paper's equation, term by term): a term equal to
    /// one of them (an exact zero of the difference) takes its place and is
    /// printed as that term is, without the trigonometric contractions the
    /// writer did not make, and the terms that match none follow in their
    /// own order. A sum's terms may be reordered, and a term replaced by one
    /// proved equal to it, without changing its value, so the presentation
    /// stays proved.
    pub fn in_order_of(mut self, ctx: &mut Ctx, order: &[Id]) -> Presentation {
        let terms = std::mem::take(&mut self.terms);
        let values: Vec<Option<Id>> = terms
            .iter()
            .map(|t| ctx.terms_value(std::slice::from_ref(t)).ok())
            .collect();
        // Each side's value at one point: only pairs whose values agree there
        // are put to the exact zero test, which is the costly part.
        let known: Vec<Id> = values.iter().flatten().chain(order).copied().collect();
        let at = fingerprints(ctx, &known);
        let of = |e: Id| at.get(&e).copied();
        let mut keyed: Vec<(usize, Term)> = Vec::with_capacity(terms.len());
        for (t, v) in terms.into_iter().zip(values) {
            let k = v
                .and_then(|v| {
                    let fv = of(v);
                    order.iter().position(|&o| {
                        let fo = of(o);
                        // Without a finite value on either side, the proof decides.
                        let close = match (fv, fo) {
                            (Some(a), Some(b)) if a.is_finite() && b.is_finite() => {
                                (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
                            }
                            _ => true,
                        };
                        close && {
                            let d = ctx.sub(v, o);
                            ctx.is_identically_zero(d).unwrap_or(false)
                        }
                    })
                })
                .unwrap_or(order.len());
            let t = match order.get(k) {
                Some(&o) => as_written(ctx, o).unwrap_or(t),
                None => t,
            };
            keyed.push((k, t));
        }
        keyed.sort_by_key(|(k, _)| *k);
        self.terms = keyed.into_iter().map(|(_, t)| t).collect();
        self
    }

    /// The top-level terms of [`Presentation::value`], in reading order.
    pub fn term_values(&self, ctx: &mut Ctx) -> Vec<Id> {
        self.terms
            .iter()
            .filter_map(|t| ctx.terms_value(std::slice::from_ref(t)).ok())
            .collect()
    }

    /// One line of text in the paper's notation.
    pub fn text(&self, ctx: &Ctx) -> String {
        let mut s = Strings::new(ctx, Style::Text);
        join(&self.pieces(&mut s), Style::Text)
    }

    /// One line of LaTeX.
    pub fn latex(&self, ctx: &Ctx) -> String {
        let mut s = Strings::new(ctx, Style::Latex);
        join(&self.pieces(&mut s), Style::Latex)
    }

    /// Text lines: the whole sum when it fits in `width` characters, else
    /// one top-level term per line, each after its sign; a term still too
    /// wide breaks inside its longest parenthesised sum, indented.
    pub fn text_lines(&self, ctx: &Ctx, width: usize) -> Vec<String> {
        let mut s = Strings::new(ctx, Style::Text);
        let one = join(&self.pieces(&mut s), Style::Text);
        if one.chars().count() <= width {
            return vec![one];
        }
        self.broken(&mut s, width).into_iter().flatten().collect()
    }

    /// LaTeX lines of at most `width` characters where the terms allow:
    /// whole terms packed greedily, each line after the first opening with
    /// its sign; a term too wide breaks inside its longest sum between
    /// `\bigl(` and `\bigr)`, which need not balance on one line.
    pub fn latex_lines(&self, ctx: &Ctx, width: usize) -> Vec<String> {
        let mut lines: Vec<String> = Vec::new();
        let mut packable = false;
        let mut s = Strings::new(ctx, Style::Latex);
        for piece in self.broken(&mut s, width) {
            if let [one] = piece.as_slice() {
                match lines.last_mut() {
                    Some(l) if packable && l.chars().count() + 1 + one.chars().count() <= width => {
                        l.push(' ');
                        l.push_str(one);
                    }
                    _ => lines.push(one.clone()),
                }
                packable = true;
            } else {
                lines.extend(piece);
                packable = false;
            }
        }
        if lines.is_empty() {
            lines.push("0".to_owned());
        }
        lines
    }

    /// Each top-level term as its signed lines.
    fn broken(&self, s: &mut Strings, width: usize) -> Vec<Vec<String>> {
        self.terms
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let mut lines = s.lines(t, width);
                let sign = sign_prefix(i == 0, t.coeff.is_negative(), s.style);
                lines[0] = format!("{sign}{}", lines[0]);
                lines
            })
            .collect()
    }
}

/// A term of the order as its writer wrote it: its collected form without
/// the trigonometric contractions, so that a target's sin θ cos θ is not
/// printed as sin(2 θ)/2. `None` unless it is one proved term.
fn as_written(ctx: &mut Ctx, o: Id) -> Option<Term> {
    let p = ctx.collected(o);
    match <[Term; 1]>::try_from(p.terms) {
        Ok([t]) if p.proved => Some(t),
        _ => None,
    }
}

fn sign_prefix(first: bool, negative: bool, style: Style) -> String {
    match (first, negative) {
        (true, true) => minus(style).to_owned(),
        (true, false) => String::new(),
        (false, true) => format!("{} ", minus(style)),
        (false, false) => "+ ".to_owned(),
    }
}

/// Where a broken sum goes in a term's one-line form.
const MARK: &str = "\u{1}";

fn minus(style: Style) -> &'static str {
    match style {
        Style::Text => "−",
        Style::Latex => "-",
    }
}

fn join(pieces: &[(bool, String)], style: Style) -> String {
    if pieces.is_empty() {
        return "0".to_owned();
    }
    let mut out = String::new();
    for (i, (neg, s)) in pieces.iter().enumerate() {
        match (i, neg) {
            (0, true) => out.push_str(minus(style)),
            (0, false) => {}
            (_, true) => {
                out.push(' ');
                out.push_str(minus(style));
                out.push(' ');
            }
            (_, false) => out.push_str(" + "),
        }
        out.push_str(s);
    }
    out
}

/// The strings of one presentation in one style, each made once. Breaking
/// a long term measures its factors, and the terms of its nested sums, at
/// every level of nesting; without the memory a sum nested d deep would be
/// printed d times. The keys are the addresses of the terms and factors of
/// the presentation borrowed for the whole rendering, and the maps are only
/// looked up, never iterated, so the output does not depend on them.
struct Strings<'a> {
    ctx: &'a Ctx,
    style: Style,
    /// Atoms by their expression, which prints the same wherever it stands.
    atoms: rustc_hash::FxHashMap<Id, String>,
    /// Factors with a nested sum, by address.
    sums: rustc_hash::FxHashMap<*const Factor, String>,
    /// Terms without marks, by address.
    terms: rustc_hash::FxHashMap<*const Term, String>,
}

impl<'a> Strings<'a> {
    fn new(ctx: &'a Ctx, style: Style) -> Self {
        Strings {
            ctx,
            style,
            atoms: Default::default(),
            sums: Default::default(),
            terms: Default::default(),
        }
    }

    /// A term without its sign.
    fn term(&mut self, t: &Term) -> String {
        let key: *const Term = t;
        if let Some(s) = self.terms.get(&key) {
            return s.clone();
        }
        let s = self.term_with(t, &[]);
        self.terms.insert(key, s.clone());
        s
    }

    /// A term as lines of at most about `width` characters: itself when it
    /// fits or has no sum to break, else broken inside each of its long sums.
    fn lines(&mut self, t: &Term, width: usize) -> Vec<String> {
        let style = self.style;
        let whole = self.term(t);
        if whole.chars().count() <= width {
            return vec![whole];
        }
        let mut long: Vec<usize> = Vec::new();
        for (i, f) in t.num.iter().enumerate() {
            let breakable = f
                .sum
                .as_ref()
                .is_some_and(|(ts, k)| ts.len() > 1 && k.is_integer());
            if breakable && self.factor(f).chars().count() > width / 3 {
                long.push(i);
            }
        }
        if long.is_empty() {
            return vec![whole];
        }
        let marked = self.term_with(t, &long);
        let segments: Vec<&str> = marked.split(MARK).collect();
        let indent = match style {
            Style::Text => "    ",
            Style::Latex => "\\quad ",
        };
        let mut out: Vec<String> = Vec::new();
        let mut cur = segments[0].to_owned();
        for (n, &i) in long.iter().enumerate() {
            let Some((terms, k)) = &t.num[i].sum else {
                continue;
            };
            let (open, close) = match (style, k.to_i64()) {
                (Style::Text, Some(1)) => ("(", ")".to_owned()),
                (Style::Text, p) => (
                    "(",
                    format!("){}", crate::print::superscript(p.unwrap_or(1) as u64)),
                ),
                (Style::Latex, Some(1)) => ("\\bigl(", "\\bigr)".to_owned()),
                (Style::Latex, _) => ("\\bigl(", format!("\\bigr)^{{{k}}}")),
            };
            let mut inner: Vec<String> = Vec::new();
            for (j, u) in terms.iter().enumerate() {
                let mut sub = self.lines(u, width.saturating_sub(8).max(40));
                sub[0] = format!(
                    "{}{}",
                    sign_prefix(j == 0, u.coeff.is_negative(), style),
                    sub[0]
                );
                inner.extend(sub);
            }
            let last = inner.len() - 1;
            for (j, l) in inner.into_iter().enumerate() {
                if j == 0 {
                    cur.push_str(open);
                    cur.push_str(&l);
                } else {
                    out.push(std::mem::take(&mut cur));
                    cur = format!("{indent}{l}");
                }
                if j == last {
                    cur.push_str(&close);
                    cur.push_str(segments.get(n + 1).copied().unwrap_or(""));
                }
            }
        }
        out.push(cur);
        out
    }

    /// A term without its sign, its numerator factors `marks` replaced by
    /// [`MARK`], where broken sums go.
    fn term_with(&mut self, t: &Term, marks: &[usize]) -> String {
        let style = self.style;
        let k = t.coeff.abs();
        // A small coefficient's parts as text without big integers.
        let (kn, kd) = match &k {
            Rational::Small(n, d) => (n.to_string(), d.to_string()),
            Rational::Big(_) => (k.numer().to_string(), k.denom().to_string()),
        };
        let num: Vec<String> = t
            .num
            .iter()
            .enumerate()
            .map(|(i, f)| {
                if marks.contains(&i) {
                    MARK.to_owned()
                } else {
                    self.factor(f)
                }
            })
            .collect();
        let mut den: Vec<String> = Vec::new();
        if kd != "1" {
            den.push(kd);
        }
        den.extend(t.den.iter().map(|f| self.factor(f)));
        let mut top: Vec<String> = Vec::new();
        if kn != "1" || num.is_empty() {
            top.push(kn);
        }
        if den.is_empty() {
            top.extend(num);
            return top.join(" ");
        }
        match style {
            Style::Text => {
                top.extend(num);
                let b = if den.len() > 1 {
                    format!("({})", den.join(" "))
                } else {
                    den.join(" ")
                };
                format!("{}/{b}", top.join(" "))
            }
            Style::Latex => {
                let c = if top.is_empty() {
                    "1".to_owned()
                } else {
                    top.join(" ")
                };
                let mut s = format!("\\frac{{{c}}}{{{}}}", den.join(" "));
                for f in num {
                    s.push(' ');
                    s.push_str(&f);
                }
                s
            }
        }
    }

    /// A factor's string as first made, from the atom or from the nested sum.
    fn factor(&mut self, f: &Factor) -> String {
        if f.sum.is_none() {
            if let Some(s) = self.atoms.get(&f.id) {
                return s.clone();
            }
            let s = match self.style {
                Style::Text => crate::print::text(self.ctx, f.id),
                Style::Latex => crate::print::latex(self.ctx, f.id),
            };
            self.atoms.insert(f.id, s.clone());
            return s;
        }
        let key: *const Factor = f;
        if let Some(s) = self.sums.get(&key) {
            return s.clone();
        }
        let s = self.sum_string(f);
        self.sums.insert(key, s.clone());
        s
    }

    /// The string of a factor with a nested sum, its terms joined.
    fn sum_string(&mut self, f: &Factor) -> String {
        let style = self.style;
        let Some((terms, k)) = &f.sum else {
            return String::new();
        };
        let pieces: Vec<(bool, String)> = terms
            .iter()
            .map(|t| (t.coeff.is_negative(), self.term(t)))
            .collect();
        let inner = join(&pieces, style);
        let half = Rational::new(1, 2).unwrap_or(Rational::ONE);
        match (style, k.to_i64()) {
            (Style::Text, Some(1)) => format!("({inner})"),
            (Style::Text, Some(n)) => format!("({inner}){}", crate::print::superscript(n as u64)),
            (Style::Text, None) if *k == half => format!("√({inner})"),
            (Style::Text, None) => format!("({inner})^({k})"),
            (Style::Latex, Some(1)) => format!("\\left({inner}\\right)"),
            (Style::Latex, Some(n)) => format!("\\left({inner}\\right)^{{{n}}}"),
            (Style::Latex, None) if *k == half => format!("\\sqrt{{{inner}}}"),
            (Style::Latex, None) => {
                format!("\\left({inner}\\right)^{{{}/{}}}", k.numer(), k.denom())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    //! The presentation of textbook equations: grouping, factoring, the
    //! contractions and the order of factors, each proved equal.

    use crate::{Ctx, Env, Id, parse, text};

    /// Lagrange's equations of `t − v` in the coordinates `coords` of time.
    fn equations(ctx: &mut Ctx, t: &str, v: &str, coords: &[&str], params: &[&str]) -> Vec<Id> {
        let env = Env::new("t", coords, params);
        let t = parse(ctx, &env, t).unwrap();
        let v = parse(ctx, &env, v).unwrap();
        let names: Vec<_> = coords.iter().map(|c| ctx.name(c)).collect();
        let time = ctx.name("t");
        let eqs = ctx.lagrange_equations(t, v, &names, time, &[]).unwrap();
        eqs.into_iter().map(|e| ctx.simplify(e).unwrap()).collect()
    }

    /// The printed form of a coordinate's derivative, as the printer writes it.
    fn d(ctx: &mut Ctx, q: &str, order: u8) -> String {
        let id = ctx.coord(q, order, "t");
        text(ctx, id)
    }

    #[test]
    fn a_double_pendulum_reads_as_in_a_textbook() {
        let mut ctx = Ctx::new();
        let eqs = equations(
            &mut ctx,
            "(m₁ + m₂)/2 l₁² d/dt(θ₁)² + m₂/2 l₂² d/dt(θ₂)² + m₂ l₁ l₂ d/dt(θ₁) d/dt(θ₂) cos(θ₁ − θ₂)",
            "−(m₁ + m₂) g l₁ cos θ₁ − m₂ g l₂ cos θ₂",
            &["θ₁", "θ₂"],
            &["m₁", "m₂", "l₁", "l₂", "g"],
        );
        let p = ctx.present(eqs[0]);
        assert!(p.proved);
        let (a1, a2, v2) = (
            d(&mut ctx, "θ₁", 2),
            d(&mut ctx, "θ₂", 2),
            d(&mut ctx, "θ₂", 1),
        );
        assert_eq!(
            p.text(&ctx),
            format!(
                "(m₁ + m₂) l₁² {a1} + m₂ l₁ l₂ {a2} cos(θ₁ − θ₂) + m₂ l₁ l₂ {v2}² sin(θ₁ − θ₂) + (m₁ + m₂) g l₁ sin θ₁"
            )
        );
        let p = ctx.present(eqs[1]);
        assert!(p.proved);
        let v1 = d(&mut ctx, "θ₁", 1);
        assert_eq!(
            p.text(&ctx),
            format!(
                "m₂ l₁ l₂ {a1} cos(θ₁ − θ₂) + m₂ l₂² {a2} − m₂ l₁ l₂ {v1}² sin(θ₁ − θ₂) + m₂ g l₂ sin θ₂"
            )
        );
    }

    #[test]
    fn a_product_of_sine_and_cosine_contracts_to_the_double_angle() {
        let mut ctx = Ctx::new();
        let env = Env::new("t", &["φ", "x"], &["a", "b"]);
        let e = parse(
            &mut ctx,
            &env,
            "2 a d/dt(d/dt(x)) sin φ cos φ + b (cos²φ − sin²φ)",
        )
        .unwrap();
        let e = ctx.simplify(e).unwrap();
        let p = ctx.present(e);
        assert!(p.proved);
        let a = d(&mut ctx, "x", 2);
        assert_eq!(p.text(&ctx), format!("a {a} sin(2 φ) + b cos(2 φ)"));
    }

    /// The canonical form writes sin²θ as 1 − cos²θ; a dynamic term and its
    /// partner times −cos²θ read as the textbook's one term in sin²θ, as
    /// the spherical pendulum's m ℓ² φ̈ sin²θ, and collect as such.
    #[test]
    fn one_minus_a_squared_cosine_reads_as_a_squared_sine() {
        let mut ctx = Ctx::new();
        let env = Env::new("t", &["θ", "φ"], &["m", "ℓ"]);
        let e = parse(
            &mut ctx,
            &env,
            "m ℓ² d/dt(d/dt(φ)) (1 − cos²θ) + m ℓ² d/dt(θ) d/dt(d/dt(θ)) + m ℓ² d/dt(φ) d/dt(d/dt(φ)) sin²θ",
        )
        .unwrap();
        let e = ctx.simplify(e).unwrap();
        let p = ctx.present(e);
        assert!(p.proved);
        let (v1, a1, v2, a2) = (
            d(&mut ctx, "θ", 1),
            d(&mut ctx, "θ", 2),
            d(&mut ctx, "φ", 1),
            d(&mut ctx, "φ", 2),
        );
        assert_eq!(
            p.text(&ctx),
            format!("m ℓ² {v1} {a1} + m ℓ² {a2} ({v2} + 1) sin²θ")
        );
    }

    /// A static cos²φ is left to its square: (θ′ + 1)² cos²φ − 1 is not
    /// rewritten as θ′ (θ′ + 2) cos²φ − sin²φ.
    #[test]
    fn a_static_squared_cosine_stays_in_its_square() {
        let mut ctx = Ctx::new();
        let env = Env::new("t", &["θ", "φ"], &[]);
        let e = parse(&mut ctx, &env, "(d/dt(θ) + 1)² cos²φ − 1").unwrap();
        let e = ctx.simplify(e).unwrap();
        let p = ctx.present(e);
        assert!(p.proved);
        let v = d(&mut ctx, "θ", 1);
        assert!(!p.text(&ctx).contains("sin"), "{}", p.text(&ctx));
        assert!(
            p.text(&ctx).contains(&format!("({v} + 1)²")),
            "{}",
            p.text(&ctx)
        );
    }

    /// The bead on a spinning hoop: its equation presents sin θ cos θ as
    /// sin(2 θ)/2, and in the order of a target that writes sin θ cos θ it
    /// keeps the product as the target writes it, still proved equal.
    #[test]
    fn a_term_matched_to_a_target_reads_as_the_target_writes_it() {
        let mut ctx = Ctx::new();
        let env = Env::new("t", &["θ"], &["m", "R", "g", "ω"]);
        let e = parse(
            &mut ctx,
            &env,
            "m R² (d/dt(d/dt(θ)) − ω² sin θ cos θ) + m g R sin θ",
        )
        .unwrap();
        let e = ctx.simplify(e).unwrap();
        let a = d(&mut ctx, "θ", 2);
        let own = ctx.present(e);
        assert_eq!(
            own.text(&ctx),
            format!("m R² {a} − m R² ω² sin(2 θ)/2 + m R g sin θ")
        );
        // The target's terms one by one, as a model's `prove` line gives them.
        let order: Vec<Id> = [
            format!("m R² {a}"),
            "−m R² ω² sin θ cos θ".into(),
            "m g R sin θ".into(),
        ]
        .iter()
        .map(|t| parse(&mut ctx, &env, t).unwrap())
        .collect();
        let p = own.in_order_of(&mut ctx, &order);
        assert_eq!(
            p.text(&ctx),
            format!("m R² {a} − m R² ω² sin θ cos θ + m R g sin θ")
        );
        let d = ctx.sub(p.value, e);
        assert!(ctx.is_identically_zero(d).unwrap());
    }

    #[test]
    fn long_sums_break_one_term_per_line() {
        let mut ctx = Ctx::new();
        let env = Env::new("t", &["x"], &["a", "b", "c"]);
        let e = parse(&mut ctx, &env, "a x + b x² + c x³ + a b x⁴").unwrap();
        let p = ctx.present(e);
        assert_eq!(p.text_lines(&ctx, 100).len(), 1);
        let lines = p.text_lines(&ctx, 10);
        assert_eq!(lines.len(), 4, "{lines:?}");
        assert!(lines[1..].iter().all(|l| l.starts_with("+ ")), "{lines:?}");
        let tex = p.latex_lines(&ctx, 20);
        assert!(
            tex.len() > 1 && tex.iter().all(|l| l.chars().count() <= 20),
            "{tex:?}"
        );
    }

    /// Signs as a reader writes them: a sum keeps its positive terms in
    /// front unless most of its terms are negative, a sum of one term is
    /// that term's factors, and a sum that varies in time follows the
    /// constant factors, as Kapitza's pendulum is written.
    #[test]
    fn sums_keep_their_positive_terms_and_vary_after_the_constants() {
        let mut ctx = Ctx::new();
        let env = Env::new("t", &["φ", "x"], &["m", "l", "g", "a", "b", "c", "Ω"]);
        let cases = [
            (
                "m l (g − a Ω² cos(Ω t)) sin φ",
                "m l (g − a Ω² cos(Ω t)) sin φ",
            ),
            ("m (1 − 2 a) x", "(1 − 2 a) m x"),
            ("m (c − a − b) x", "−(a + b − c) m x"),
            (
                "m l (−g − a Ω² cos(Ω t)) sin φ",
                "−m l (a Ω² cos(Ω t) + g) sin φ",
            ),
        ];
        for (src, want) in cases {
            let e = parse(&mut ctx, &env, src).unwrap();
            let c = ctx.collected(e);
            assert!(c.proved, "{src}");
            assert_eq!(c.text(&ctx), want, "{src}");
            let d = ctx.sub(c.value, e);
            assert!(ctx.is_identically_zero(d).unwrap(), "{src}");
        }
    }
}
