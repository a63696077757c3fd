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
use crate::tape::Tape;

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
        let (tape, atoms) = self.tape_over_atoms(&[e])?;
        let Some(inputs) = atoms
            .iter()
            .map(|a| point.get(a).copied())
            .collect::<Option<Vec<f64>>>()
        else {
            return Ok((f64::NAN, f64::INFINITY));
        };
        let mut out = Vec::new();
        tape.bounds(&inputs, &mut Vec::new(), &mut Vec::new(), &mut out);
        Ok(out[0])
    }

    /// Whether `form`, equal to `input`, evaluates in `f64` about as well as
    /// `input` does: at a few (five) fixed points of the probe's domain where
    /// both are finite, its error bound is within [`SOUND`] relative, or
    /// within [`WORSE`] times the input's. Points where either is not finite
    /// are skipped; with none left, nothing is known against the form. The
    /// decision depends only on the two expressions.
    ///
    /// The input is compiled and evaluated only at points where the form's
    /// bound is not already within [`SOUND`]: most canonical forms are sound
    /// everywhere, and the input (before simplification, with its
    /// definitions expanded) is often the larger of the two.
    ///
    /// Both are evaluated with their definitions expanded, each application
    /// of a definition through its expansion (expanded once per context)
    /// rather than with the definitions written into the whole expression:
    /// each form is new, and expanding it rebuilt every term it has.
    pub fn evaluates_as_well(&mut self, form: Id, input: Id) -> Result<bool> {
        let form = Compiled::through(self, form)?;
        let mut input_form: Option<Compiled> = None;
        let mut scratch = Scratch::default();
        let mut compared = 0;
        for k in 0..(POINTS * 8) as u64 {
            if compared == POINTS {
                break;
            }
            let (vf, ef) = form.bound_at(k, &mut scratch);
            if !(vf.is_finite() && ef.is_finite()) {
                continue;
            }
            if ef <= SOUND * vf.abs() {
                compared += 1;
                continue;
            }
            if input_form.is_none() {
                input_form = Some(Compiled::through(self, input)?);
            }
            let Some(inp) = &input_form else { continue };
            let (vi, ei) = inp.bound_at(k, &mut scratch);
            if !(vi.is_finite() && ei.is_finite()) {
                continue;
            }
            compared += 1;
            if ef > WORSE * ei {
                return Ok(false);
            }
        }
        Ok(true)
    }
}

/// The seed of the points at which [`Ctx::evaluates_as_well`] compares.
const SEED: u64 = 0x50_0e_d5;

/// One form compiled for [`Ctx::evaluates_as_well`]: its tape over its free
/// atoms and a key per atom from which the atom's value at each point is
/// drawn.
struct Compiled {
    tape: Tape,
    keys: Vec<u64>,
}

/// Buffers reused from point to point.
#[derive(Default)]
struct Scratch {
    inputs: Vec<f64>,
    buf: Vec<(f64, f64)>,
    parts: Vec<(f64, f64)>,
    out: Vec<(f64, f64)>,
}

impl Compiled {
    /// `e` compiled with each application of a defined function computed
    /// through its expansion.
    fn through(ctx: &mut Ctx, e: Id) -> Result<Self> {
        let (tape, atoms) = ctx.tape_through_definitions(&[e])?;
        let keys = atoms.iter().map(|&a| ctx.atom_key(a)).collect();
        Ok(Compiled { tape, keys })
    }

    /// The value and error bound at point `k`. An atom's value depends only
    /// on the atom and `k`, so the form and the input, compiled apart, see
    /// the same point.
    fn bound_at(&self, k: u64, s: &mut Scratch) -> (f64, f64) {
        s.inputs.clear();
        s.inputs.extend(self.keys.iter().map(|&key| {
            let mut rng = SplitMix(key ^ SEED ^ k.wrapping_mul(0xd1b5_4a32_d192_ed03));
            0.3 + 1.4 * rng.next_f64()
        }));
        self.tape
            .bounds(&s.inputs, &mut s.buf, &mut s.parts, &mut s.out);
        s.out[0]
    }
}

impl Ctx {
    /// A key for atom `a` that is the same on every machine and in every
    /// context: the FNV-1a hash of its printed form (never an [`Id`], which
    /// depends on what was interned before), printed once per context.
    fn atom_key(&mut self, a: Id) -> u64 {
        if let Some(&k) = self.atom_keys.get(&a) {
            return k;
        }
        let k = crate::print::text(self, a)
            .bytes()
            .fold(0xcbf2_9ce4_8422_2325, |h, b| {
                (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
            });
        self.atom_keys.insert(a, k);
        k
    }
}

/// The value and error bound of a product of `(value, error)` factors:
/// each factor's error times the others' magnitudes, plus one rounding per
/// multiplication. Prefix and suffix products avoid dividing by a zero factor.
pub(crate) fn product_bound(parts: &[(f64, f64)]) -> (f64, f64) {
    // The suffix products, kept on the stack for the usual short products.
    let n = parts.len();
    let mut small = [1.0; 16];
    let mut large = Vec::new();
    let suffix: &mut [f64] = if n < small.len() {
        &mut small[..=n]
    } else {
        large.resize(n + 1, 1.0);
        &mut large
    };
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
            crate::tape::powi(vb, n),
            squaring_roundings(n.unsigned_abs().max(1)),
        ),
        None => (vb.powf(kf), 4.0),
    };
    // A square's slope `2 |b|` without `powf`, which gives `|b|¹` exactly
    // (so the same bits): most powers in a form are squares.
    let slope = if n == Some(2) {
        2.0 * vb.abs()
    } else {
        kf.abs() * vb.abs().powf(kf - 1.0)
    };
    (v, slope * eb + ops * U * v.abs())
}

/// `2 log₂ n + 1`, the roundings [`power_bound`] counts for an integer
/// power `n ≥ 1`; those of the small powers that most are, computed once.
fn squaring_roundings(n: u32) -> f64 {
    // Opaque to the compiler, so that the table holds the values the
    // run-time `log2` gives, never a constant folded at compile time.
    fn of(n: u32) -> f64 {
        2.0 * f64::from(std::hint::black_box(n)).log2() + 1.0
    }
    static SMALL: std::sync::LazyLock<[f64; 17]> =
        std::sync::LazyLock::new(|| std::array::from_fn(|n| of(n.max(1) as u32)));
    match SMALL.get(n as usize) {
        Some(&r) => r,
        None => of(n),
    }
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
