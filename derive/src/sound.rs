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
use crate::expr::{Ctx, Func, Id};

/// The unit roundoff of `f64`.
pub(crate) const U: f64 = f64::EPSILON / 2.0;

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
    /// being exact. Definitions are expanded first, as [`Ctx::eval`] does. A
    /// symbol that `point` does not bind makes both unknown: `(NaN, ∞)`.
    pub fn error_bound(&mut self, e: Id, point: &Point) -> Result<(f64, f64)> {
        let e = self.expand_definitions(e)?;
        let atoms = self.free_atoms(e);
        let Some(inputs) = atoms
            .iter()
            .map(|a| point.get(a).copied())
            .collect::<Option<Vec<f64>>>()
        else {
            return Ok((f64::NAN, f64::INFINITY));
        };
        let tape = self.tape(&[e], &atoms)?;
        let mut out = Vec::new();
        tape.bounds(&inputs, &mut Vec::new(), &mut Vec::new(), &mut out);
        Ok(out[0])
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
        // One tape for both forms: they share most of their nodes, and the
        // points reuse one buffer instead of a memo table each.
        let tape = self.tape(&[f, i], &atoms)?;
        let (mut buf, mut parts, mut out) = (Vec::new(), Vec::new(), Vec::new());
        let mut inputs = vec![0.0; atoms.len()];
        let mut rng = SplitMix(0x50_0e_d5);
        let mut compared = 0;
        for _ in 0..POINTS * 8 {
            if compared == POINTS {
                break;
            }
            for x in inputs.iter_mut() {
                *x = 0.3 + 1.4 * rng.next_f64();
            }
            tape.bounds(&inputs, &mut buf, &mut parts, &mut out);
            let ((vf, ef), (vi, ei)) = (out[0], out[1]);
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
pub(crate) fn product_bound(parts: &[(f64, f64)]) -> (f64, f64) {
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

/// The value and error bound of `b^k` for `b = (value, error)`: the
/// derivative's magnitude times the base's error, plus about two roundings
/// per squaring of an integer power (`n` is `k` when it is one) or a few for
/// `powf`.
pub(crate) fn power_bound((vb, eb): (f64, f64), kf: f64, n: Option<i32>) -> (f64, f64) {
    let (v, ops) = match n {
        Some(n) => (
            vb.powi(n),
            2.0 * f64::from(n.unsigned_abs().max(1)).log2() + 1.0,
        ),
        None => (vb.powf(kf), 4.0),
    };
    let slope = kf.abs() * vb.abs().powf(kf - 1.0);
    (v, slope * eb + ops * U * v.abs())
}

/// The value and error bound of `f(x)` for `x` known to within `ex`: the
/// derivative's magnitude times `ex`, plus the function's own rounding.
pub(crate) fn fn_bound(f: Func, x: f64, ex: f64) -> (f64, f64) {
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
