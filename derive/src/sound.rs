//! Numerical soundness: how much of its value an expression keeps when it is
//! evaluated in `f64`.
//!
//! The canonical form that decides identities is not always one to evaluate:
//! `cos(64 θ)` expanded is a polynomial of degree 64 in `cos θ` with
//! coefficients near 10¹⁸, and `(sin x + cos x)¹⁰⁰` expanded is a sum of
//! terms near 10¹⁵ whose value is 1.1. [`Ctx::error_bound`] carries a
//! first-order bound on the rounding error through an evaluation, node by
//! node, and [`Ctx::simplify`] keeps a form of the input where the canonical
//! form's bound is much worse than the input's.

use crate::error::Result;
use crate::eval::{Point, SplitMix};
use crate::expr::{Ctx, Func, Id, Node};
use std::collections::HashMap;

/// The unit roundoff of `f64`.
const U: f64 = f64::EPSILON / 2.0;

/// The relative error bound below which a form counts as sound whatever the
/// input's: a few hundred roundings, far below the numeric probe's
/// tolerance of 10⁻⁹.
pub const SOUND: f64 = 1e-13;

/// How many times the input's error bound a form may have before it counts
/// as unsound: a margin for the rounding of more operations, not for a
/// cancellation of digits.
pub const WORSE: f64 = 30.0;

/// How many fixed points with finite values the comparison of two forms
/// uses; it tries eight times as many before it gives up.
const POINTS: usize = 5;

impl Ctx {
    /// The value of `e` at `point` and a first-order bound on the absolute
    /// rounding error of evaluating it in `f64` there, the symbols' values
    /// being exact. Definitions are expanded first, as [`Ctx::eval`] does.
    pub fn error_bound(&mut self, e: Id, point: &Point) -> Result<(f64, f64)> {
        let e = self.expand_definitions(e)?;
        let mut memo = HashMap::new();
        self.bound_rec(e, point, &mut memo)
    }

    fn bound_rec(
        &self,
        e: Id,
        point: &Point,
        memo: &mut HashMap<Id, (f64, f64)>,
    ) -> Result<(f64, f64)> {
        if let Some(&v) = point.get(&e) {
            return Ok((v, 0.0));
        }
        if let Some(&r) = memo.get(&e) {
            return Ok(r);
        }
        let r = match self.node(e) {
            Node::Num(q) => {
                let v = q.to_f64();
                (v, U * v.abs())
            }
            Node::Add(xs) => {
                let (mut v, mut err, mut abs) = (0.0, 0.0, 0.0);
                for &x in xs.iter() {
                    let (vx, ex) = self.bound_rec(x, point, memo)?;
                    v += vx;
                    err += ex;
                    abs += vx.abs();
                }
                (v, err + U * abs * xs.len() as f64)
            }
            Node::Mul(xs) => {
                let mut parts = Vec::with_capacity(xs.len());
                for &x in xs.iter() {
                    parts.push(self.bound_rec(x, point, memo)?);
                }
                product_bound(&parts)
            }
            Node::Pow(b, k) => {
                let (vb, eb) = self.bound_rec(*b, point, memo)?;
                let kf = k.to_f64();
                let (v, ops) = match k.to_i64().and_then(|k| i32::try_from(k).ok()) {
                    Some(n) => (
                        vb.powi(n),
                        2.0 * f64::from(n.unsigned_abs().max(1)).log2() + 1.0,
                    ),
                    None => (vb.powf(kf), 4.0),
                };
                let slope = kf.abs() * vb.abs().powf(kf - 1.0);
                (v, slope * eb + ops * U * v.abs())
            }
            Node::Fn(f, x) => {
                let (vx, ex) = self.bound_rec(*x, point, memo)?;
                fn_bound(*f, vx, ex)
            }
            // Unbound symbols: the caller's point lacks them, and eval would
            // fail; an infinite bound makes the form count as unknown.
            Node::Param(_) | Node::Var(_) | Node::Coord { .. } | Node::Apply { .. } => {
                (f64::NAN, f64::INFINITY)
            }
        };
        memo.insert(e, r);
        Ok(r)
    }

    /// Whether `form`, equal to `input`, evaluates in `f64` about as well as
    /// `input` does: at a few fixed points of the probe's domain its error
    /// bound is within [`SOUND`] relative, or within [`WORSE`] times the
    /// input's. Points where either is not finite are skipped; with none
    /// left, nothing is known against the form. The decision depends only
    /// on the two expressions.
    pub fn evaluates_as_well(&mut self, form: Id, input: Id) -> Result<bool> {
        let f = self.expand_definitions(form)?;
        let i = self.expand_definitions(input)?;
        let mut atoms = self.free_atoms(f);
        for a in self.free_atoms(i) {
            if !atoms.contains(&a) {
                atoms.push(a);
            }
        }
        let mut rng = SplitMix(0x50_0e_d5);
        let mut compared = 0;
        for _ in 0..POINTS * 8 {
            if compared == POINTS {
                break;
            }
            let point: Point = atoms
                .iter()
                .map(|&x| (x, 0.3 + 1.4 * rng.next_f64()))
                .collect();
            let mut memo = HashMap::new();
            let (vf, ef) = self.bound_rec(f, &point, &mut memo)?;
            let (vi, ei) = self.bound_rec(i, &point, &mut memo)?;
            if !(vf.is_finite() && ef.is_finite() && vi.is_finite() && ei.is_finite()) {
                continue;
            }
            compared += 1;
            if ef > SOUND * vf.abs() && ef > WORSE * ei {
                return Ok(false);
            }
        }
        Ok(true)
    }
}

/// The value and error bound of a product of `(value, error)` factors:
/// each factor's error times the others' magnitudes, plus one rounding per
/// multiplication. Prefix and suffix products avoid dividing by a zero factor.
fn product_bound(parts: &[(f64, f64)]) -> (f64, f64) {
    let n = parts.len();
    let mut suffix = vec![1.0; n + 1];
    for i in (0..n).rev() {
        suffix[i] = suffix[i + 1] * parts[i].0.abs();
    }
    let (mut v, mut prefix, mut err) = (1.0, 1.0, 0.0);
    for (i, &(vi, ei)) in parts.iter().enumerate() {
        err += ei * prefix * suffix[i + 1];
        prefix *= vi.abs();
        v *= vi;
    }
    (v, err + U * n as f64 * v.abs())
}

/// The value and error bound of `f(x)` for `x` known to within `ex`: the
/// derivative's magnitude times `ex`, plus the function's own rounding.
fn fn_bound(f: Func, x: f64, ex: f64) -> (f64, f64) {
    let (v, slope) = match f {
        Func::Sin => (x.sin(), 1.0),
        Func::Cos => (x.cos(), 1.0),
        Func::Exp => (x.exp(), x.exp()),
        Func::Ln => (x.ln(), 1.0 / x.abs()),
        Func::Sinh => (x.sinh(), x.cosh()),
        Func::Cosh => (x.cosh(), x.sinh().abs()),
        Func::Acos => (x.acos(), 1.0 / (1.0 - x * x).sqrt()),
        Func::Acosh => (x.acosh(), 1.0 / (x * x - 1.0).sqrt()),
    };
    // sin and cos are rounded absolutely near their zeros.
    let own = match f {
        Func::Sin | Func::Cos => U,
        _ => 2.0 * U * v.abs(),
    };
    (v, slope * ex + own)
}
