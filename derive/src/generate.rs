//! Random expressions built with the engine's own constructors, and the
//! checks every one of them must pass: the structure-aware generator behind
//! the property tests and the stable fuzz driver (`examples/fuzz_exprs.rs`).
//!
//! Byte fuzzing of the parser rarely reaches deep structure: a nested
//! radical of a multiple angle, a power of a partial derivative, a
//! parameter named `d` over a long fraction. This generator builds such
//! trees directly, from a seed, so that a failure is reproduced by its seed
//! alone.

use crate::error::Error;
use crate::eval::{Point, SplitMix};
use crate::expr::{Ctx, FnRef, Func, Id, Name};
use crate::number::Rational;
use crate::parse::{Env, parse};
use crate::print::{Naming, latex_shared, text, text_named, text_short, written_size};

/// The parameters of the generated expressions: short names a physicist
/// would use, including `d` and `N`, which once printed ambiguously.
pub const PARAMS: [&str; 7] = ["a", "b", "d", "N", "g", "S", "L"];

/// The coordinates, functions of `t`.
pub const COORDS: [&str; 2] = ["x", "θ"];

/// The context, names and declared functions of a generated expression.
#[derive(Debug)]
pub struct Scope {
    /// The parse environment in which every generated expression's text
    /// must parse back to it.
    pub env: Env,
    /// `A(S, L)`, a function of two arguments, opaque.
    pub two: FnRef,
    /// `σ(ν)`, a function of one argument, opaque.
    pub one: FnRef,
    /// The independent variable `t`.
    pub t: Name,
}

impl Scope {
    /// Declares the functions in `ctx` and returns the scope.
    pub fn new(ctx: &mut Ctx) -> Self {
        let two = ctx.declare("A", &["S", "L"], None);
        let one = ctx.declare("σ", &["ν"], None);
        let mut params: Vec<&str> = PARAMS.to_vec();
        params.push("ν");
        Scope {
            env: Env::new("t", &COORDS, &params),
            two,
            one,
            t: ctx.name("t"),
        }
    }
}

/// A generator of random expressions from a seed.
#[derive(Clone, Debug)]
pub struct Gen {
    rng: SplitMix,
    /// The greatest depth of a generated tree.
    pub depth: u32,
}

impl Gen {
    /// A generator for trees of at most `depth` levels.
    pub fn new(seed: u64, depth: u32) -> Self {
        Gen {
            rng: SplitMix(seed),
            depth,
        }
    }

    fn below(&mut self, n: u64) -> u64 {
        self.rng.next_u64() % n
    }

    fn int(&mut self, lo: i64, hi: i64) -> i64 {
        lo + self.below((hi - lo + 1) as u64) as i64
    }

    /// A random expression in `ctx`.
    pub fn expr(&mut self, ctx: &mut Ctx, scope: &Scope) -> Id {
        let d = self.depth;
        self.node(ctx, scope, d)
    }

    fn leaf(&mut self, ctx: &mut Ctx) -> Id {
        match self.below(10) {
            0 => {
                let n = self.int(-9, 9);
                ctx.int(n)
            }
            1 => {
                let (n, den) = (self.int(-7, 7), self.int(1, 9));
                ctx.frac(n, den).unwrap_or_else(|_| ctx.int(1))
            }
            // A long fraction, as the reduction of (1.8) makes: `d/8381…`.
            2 => {
                let n = self.rng.next_u64() >> 2;
                let den = (self.rng.next_u64() >> 2) | 1;
                let q = Rational::from_big(n.into(), den.into());
                let q = q.mul(&Rational::from_big(
                    (self.rng.next_u64() >> 1).into(),
                    1.into(),
                ));
                ctx.num(q)
            }
            3..=6 => {
                let p = PARAMS[self.below(PARAMS.len() as u64) as usize];
                ctx.param(p)
            }
            7 => ctx.var("t"),
            _ => {
                let c = COORDS[self.below(COORDS.len() as u64) as usize];
                let order = [0, 0, 1, 2][self.below(4) as usize];
                ctx.coord(c, order, "t")
            }
        }
    }

    fn children(&mut self, ctx: &mut Ctx, scope: &Scope, depth: u32, n: usize) -> Vec<Id> {
        (0..n).map(|_| self.node(ctx, scope, depth - 1)).collect()
    }

    fn node(&mut self, ctx: &mut Ctx, scope: &Scope, depth: u32) -> Id {
        if depth == 0 || self.below(5) == 0 {
            return self.leaf(ctx);
        }
        let built = match self.below(13) {
            0 | 1 => {
                let n = 2 + self.below(3) as usize;
                let xs = self.children(ctx, scope, depth, n);
                Ok(ctx.add(&xs))
            }
            2 | 3 => {
                let n = 2 + self.below(3) as usize;
                let xs = self.children(ctx, scope, depth, n);
                Ok(ctx.mul(&xs))
            }
            4 => {
                let b = self.node(ctx, scope, depth - 1);
                let k = self.int(-3, 5);
                ctx.powi(b, k)
            }
            // Radicals and rational powers, nested: the class of
            // `√(√(cos 2y))` and `((x + 1)^(3/2))^(1/2)`.
            5 => {
                let b = self.node(ctx, scope, depth - 1);
                let (p, q) = (self.int(-3, 7), self.int(2, 5));
                let k = Rational::new(p, q).unwrap_or(Rational::ONE);
                ctx.pow(b, k)
            }
            6 | 7 => {
                let f = Func::ALL[self.below(Func::ALL.len() as u64) as usize];
                let x = self.node(ctx, scope, depth - 1);
                ctx.func(f, x)
            }
            // Multiple angles, up to the highest the normal form expands.
            8 => {
                let k = self.int(2, 70);
                let k = ctx.int(k);
                let x = self.node(ctx, scope, depth - 1);
                let kx = ctx.mul(&[k, x]);
                let f = if self.below(2) == 0 {
                    Func::Sin
                } else {
                    Func::Cos
                };
                ctx.func(f, kx)
            }
            9 => Ok(self.apply(ctx, scope, depth)),
            10 => {
                let x = self.node(ctx, scope, depth - 1);
                let c = COORDS[self.below(COORDS.len() as u64) as usize];
                let order = self.below(2) as u8;
                let v = ctx.coord(c, order, "t");
                ctx.diff(x, v)
            }
            11 => {
                let x = self.node(ctx, scope, depth.min(3) - 1);
                ctx.total_derivative(x, scope.t)
            }
            _ => {
                let x = self.node(ctx, scope, depth - 1);
                ctx.sqrt(x)
            }
        };
        built.unwrap_or_else(|_| self.leaf(ctx))
    }

    /// `A(…)` or `σ(…)`, sometimes with its formal arguments (printed
    /// without them), sometimes differentiated.
    fn apply(&mut self, ctx: &mut Ctx, scope: &Scope, depth: u32) -> Id {
        let formal = self.below(2) == 0;
        if self.below(2) == 0 {
            let args = if formal {
                vec![ctx.param("S"), ctx.param("L")]
            } else {
                self.children(ctx, scope, depth, 2)
            };
            let n = self.below(4) as usize;
            let partials: Vec<u8> = (0..n).map(|_| self.below(2) as u8).collect();
            ctx.apply_partial(scope.two, &partials, &args)
        } else {
            let arg = if formal {
                ctx.param("ν")
            } else {
                self.node(ctx, scope, depth - 1)
            };
            let n = self.below(3) as usize;
            ctx.apply_partial(scope.one, &vec![0; n], &[arg])
        }
    }
}

/// Whether an error is one the engine may rightly give for a well-formed
/// expression: a value it has not (a division by zero, a domain error), or
/// one too large to compute within its limits.
pub fn is_expected(e: &Error) -> bool {
    matches!(
        e.cause(),
        Error::DivisionByZero { .. }
            | Error::ZeroPowZero { .. }
            | Error::NegativeRoot { .. }
            | Error::Domain { .. }
            | Error::OrderTooHigh { .. }
            | Error::ExponentTooLarge { .. }
            | Error::TooLarge { .. }
            | Error::Unbound { .. }
    )
}

/// A failed check: which property, and the expression's text.
#[derive(Debug)]
pub struct Failure {
    /// What went wrong.
    pub what: String,
    /// The expression, as printed (shortened when long).
    pub expr: String,
    /// Whether this is only an incompleteness of the zero proof (an
    /// expression not proved equal to its own simplification), rather than
    /// a wrong result, a bad round trip or an unexpected error.
    pub incomplete: bool,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} for {}", self.what, self.expr)
    }
}

/// The written-out size ([`written_size`]) above which [`round_trips`]
/// reads back the form with repeated subexpressions named rather than the
/// whole tree: a tree can be exponentially larger than its graph, and
/// printing and parsing it takes time in proportion to the tree (about
/// 0.3 µs a character), so a bounded check needs the bounded form.
pub const WRITTEN_OUT_LIMIT: u64 = 50_000;

/// Checks that `e` prints to text that parses back to `e` itself: the whole
/// tree when it writes out to at most [`WRITTEN_OUT_LIMIT`], else the form
/// of [`text_shared`](crate::print::text_shared), each named subexpression read back to its own node
/// and bound to its name for the rest.
pub fn round_trips(ctx: &mut Ctx, scope: &Scope, e: Id) -> std::result::Result<(), Failure> {
    if written_size(ctx, e) > WRITTEN_OUT_LIMIT {
        let _ = latex_shared(ctx, e);
        return round_trips_named(ctx, scope, e, Naming::REPEATED);
    }
    let src = text(ctx, e);
    let _ = crate::print::latex(ctx, e);
    reads_back(ctx, &scope.env, &src, e).map(|_| ())
}

/// [`round_trips`] through the form with the subexpressions of `naming`
/// named.
pub(crate) fn round_trips_named(
    ctx: &mut Ctx,
    scope: &Scope,
    e: Id,
    naming: Naming,
) -> std::result::Result<(), Failure> {
    let shared = text_named(ctx, e, naming);
    let mut env = scope.env.clone();
    for (name, id, src) in shared.defs {
        if !reads_back(ctx, &env, &src, id)? {
            return Ok(());
        }
        env.bindings.insert(name, id);
    }
    reads_back(ctx, &env, &shared.text, e).map(|_| ())
}

/// Whether `src` parses to `e` (true) or to an expected error (false); a
/// failure when it parses to anything else or fails otherwise.
fn reads_back(ctx: &mut Ctx, env: &Env, src: &str, e: Id) -> std::result::Result<bool, Failure> {
    match parse(ctx, env, src) {
        Ok(back) if back == e => Ok(true),
        Ok(back) => Err(Failure {
            what: format!("text parses back as {}", text_short(ctx, back)),
            expr: src.to_owned(),
            incomplete: false,
        }),
        Err(err) if is_expected(&err) => Ok(false),
        Err(err) => Err(Failure {
            what: format!("text does not parse back ({err})"),
            expr: src.to_owned(),
            incomplete: false,
        }),
    }
}

/// Runs `e` through print, parse, simplify, the zero proof, both
/// derivatives and evaluation. An expected error is fine; a result that
/// does not round-trip, a simplification not proved equal, or any other
/// error is a failure. Panics and stack overflows are the caller's to
/// catch (the driver runs every input in one process, so an abort stops it).
pub fn check(ctx: &mut Ctx, scope: &Scope, e: Id) -> std::result::Result<(), Failure> {
    round_trips(ctx, scope, e)?;
    let fail = |ctx: &Ctx, what: String| Failure {
        what,
        expr: text_short(ctx, e),
        incomplete: false,
    };
    let unexpected = |ctx: &Ctx, op: &str, err: Error| {
        if is_expected(&err) {
            Ok(None)
        } else {
            Err(fail(ctx, format!("{op} failed: {err}")))
        }
    };
    let simplified = match ctx.simplify(e) {
        Ok(s) => Some(s),
        Err(err) => unexpected(ctx, "simplify", err)?,
    };
    if let Some(s) = simplified {
        round_trips(ctx, scope, s)?;
        let d = ctx.sub(e, s);
        match ctx.is_identically_zero(d) {
            Ok(true) => {}
            Ok(false) => {
                let mut f = fail(
                    ctx,
                    format!(
                        "not proved equal to its simplification {}",
                        text_short(ctx, s)
                    ),
                );
                f.incomplete = true;
                return Err(f);
            }
            Err(err) => {
                unexpected(ctx, "the zero proof", err)?;
            }
        }
    }
    let x = ctx.coord("x", 0, "t");
    for d in [ctx.diff(e, x), ctx.total_derivative(e, scope.t)] {
        match d {
            Ok(d) => round_trips(ctx, scope, d)?,
            Err(err) => {
                unexpected(ctx, "a derivative", err)?;
            }
        }
    }
    let point = unit_point(ctx, e);
    if let Err(err) = ctx.eval(e, &point) {
        unexpected(ctx, "eval", err)?;
    }
    Ok(())
}

/// Every free atom of `e` at a value in (0.3, 1.7), by its position.
pub fn unit_point(ctx: &Ctx, e: Id) -> Point {
    crate::eval::fixed_point(&ctx.free_atoms(e))
}

/// Generates and checks `count` expressions from consecutive seeds; the
/// first failure, with its seed.
pub fn run(first_seed: u64, count: u64, depth: u32) -> std::result::Result<(), (u64, Failure)> {
    for seed in first_seed..first_seed + count {
        one(seed, depth).map_err(|f| (seed, f))?;
    }
    Ok(())
}

/// Generates the expression of `seed` in a fresh context and checks it.
pub fn one(seed: u64, depth: u32) -> std::result::Result<(), Failure> {
    let mut ctx = Ctx::new();
    let scope = Scope::new(&mut ctx);
    let e = Gen::new(seed, depth).expr(&mut ctx, &scope);
    check(&mut ctx, &scope, e)
}

/// The text of the expression of `seed`, to reproduce a failure.
pub fn show(seed: u64, depth: u32) -> String {
    let mut ctx = Ctx::new();
    let scope = Scope::new(&mut ctx);
    let e = Gen::new(seed, depth).expr(&mut ctx, &scope);
    text(&ctx, e)
}
