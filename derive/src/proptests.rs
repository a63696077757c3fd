//! Property tests of the engine on random expression trees.
//!
//! The trees have depth ≤ 4 over the coordinates x, y, z (functions of t),
//! the parameter a, small rationals, sums, products, integer powers
//! −2..3, sin, cos and exp.

use crate::{Ctx, Env, Func, Id, Point, latex, parse, text};
use proptest::prelude::*;
use proptest::test_runner::Config;

/// A random expression, built into a [`Ctx`] by [`build`].
#[derive(Clone, Debug)]
enum Ast {
    /// x, y, z, a.
    Sym(usize),
    /// n / d.
    Num(i64, i64),
    Add(Vec<Ast>),
    Mul(Vec<Ast>),
    Pow(Box<Ast>, i64),
    Sin(Box<Ast>),
    Cos(Box<Ast>),
    Exp(Box<Ast>),
}

const NAMES: [&str; 4] = ["x", "y", "z", "a"];

fn env() -> Env {
    Env::new("t", &["x", "y", "z"], &["a"])
}

fn leaf() -> impl Strategy<Value = Ast> {
    prop_oneof![
        3 => (0usize..4).prop_map(Ast::Sym),
        1 => (-5i64..=5, 1i64..=4).prop_map(|(n, d)| Ast::Num(n, d)),
    ]
}

/// Trees of depth at most 4 (the leaves are at depth 0).
fn ast() -> impl Strategy<Value = Ast> {
    leaf().prop_recursive(4, 24, 3, |inner| {
        prop_oneof![
            3 => prop::collection::vec(inner.clone(), 2..=3).prop_map(Ast::Add),
            3 => prop::collection::vec(inner.clone(), 2..=3).prop_map(Ast::Mul),
            2 => (inner.clone(), -2i64..=3).prop_map(|(b, k)| Ast::Pow(Box::new(b), k)),
            1 => inner.clone().prop_map(|x| Ast::Sin(Box::new(x))),
            1 => inner.clone().prop_map(|x| Ast::Cos(Box::new(x))),
            1 => inner.prop_map(|x| Ast::Exp(Box::new(x))),
        ]
    })
}

/// The symbols x, y, z, a of `ctx`, created in the given order.
fn symbols(ctx: &mut Ctx, order: [usize; 4]) -> [Id; 4] {
    let mut ids = [None; 4];
    for i in order {
        ids[i] = Some(if i == 3 {
            ctx.param("a")
        } else {
            ctx.coord(NAMES[i], 0, "t")
        });
    }
    ids.map(|i| i.expect("every symbol"))
}

/// Builds `ast`; `None` when a constructor refuses it (e.g. `0^(−1)`).
fn build(ctx: &mut Ctx, syms: &[Id; 4], ast: &Ast) -> Option<Id> {
    Some(match ast {
        Ast::Sym(i) => syms[*i],
        Ast::Num(n, d) => ctx.frac(*n, *d).ok()?,
        Ast::Add(xs) => {
            let ids = xs
                .iter()
                .map(|x| build(ctx, syms, x))
                .collect::<Option<Vec<_>>>()?;
            ctx.add(&ids)
        }
        Ast::Mul(xs) => {
            let ids = xs
                .iter()
                .map(|x| build(ctx, syms, x))
                .collect::<Option<Vec<_>>>()?;
            ctx.mul(&ids)
        }
        Ast::Pow(b, k) => {
            let b = build(ctx, syms, b)?;
            ctx.powi(b, *k).ok()?
        }
        Ast::Sin(x) => {
            let x = build(ctx, syms, x)?;
            ctx.sin(x)
        }
        Ast::Cos(x) => {
            let x = build(ctx, syms, x)?;
            ctx.cos(x)
        }
        Ast::Exp(x) => {
            let x = build(ctx, syms, x)?;
            ctx.func(Func::Exp, x).ok()?
        }
    })
}

/// The value of `ast` at `v` (x, y, z, a) in plain f64, and the largest
/// magnitude of any subexpression, a bound on the rounding any evaluation
/// order suffers.
fn eval_ast(ast: &Ast, v: &[f64; 4], scale: &mut f64) -> f64 {
    let r = match ast {
        Ast::Sym(i) => v[*i],
        Ast::Num(n, d) => *n as f64 / *d as f64,
        Ast::Add(xs) => xs.iter().map(|x| eval_ast(x, v, scale)).sum(),
        Ast::Mul(xs) => xs.iter().map(|x| eval_ast(x, v, scale)).product(),
        Ast::Pow(b, k) => eval_ast(b, v, scale).powi(*k as i32),
        Ast::Sin(x) => eval_ast(x, v, scale).sin(),
        Ast::Cos(x) => eval_ast(x, v, scale).cos(),
        Ast::Exp(x) => eval_ast(x, v, scale).exp(),
    };
    *scale = scale.max(r.abs());
    r
}

fn point(syms: &[Id; 4], v: &[f64; 4]) -> Point {
    syms.iter().copied().zip(v.iter().copied()).collect()
}

fn values() -> impl Strategy<Value = [f64; 4]> {
    [-2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0]
}

/// Values too large to compare in f64 with a relative tolerance.
const HUGE: f64 = 1e8;

fn close(a: f64, b: f64, rel: f64, scale: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(scale).max(1.0)
}

fn cases(n: u32) -> Config {
    Config {
        cases: n,
        failure_persistence: None,
        ..Config::default()
    }
}

proptest! {
    #![proptest_config(cases(512))]

    /// (a) `simplify` preserves the value. The tolerance is relative to the
    /// largest subexpression magnitude, since the original tree may cancel.
    #[test]
    fn simplify_preserves_value(e in ast(), v in values()) {
        let mut ctx = Ctx::new();
        let syms = symbols(&mut ctx, [0, 1, 2, 3]);
        let Some(id) = build(&mut ctx, &syms, &e) else { return Ok(()) };
        let mut scale = 0.0;
        let direct = eval_ast(&e, &v, &mut scale);
        prop_assume!(direct.is_finite() && scale.is_finite() && scale < HUGE);
        let s = ctx.simplify(id).expect("simplify");
        let p = point(&syms, &v);
        let built = ctx.eval(id, &p).expect("eval built");
        let simp = ctx.eval(s, &p).expect("eval simplified");
        prop_assume!(simp.is_finite() && simp.abs() < HUGE);
        prop_assert!(close(direct, built, 1e-8, scale), "built: {direct} vs {built}: {}", text(&ctx, id));
        prop_assert!(
            close(direct, simp, 1e-8, scale),
            "{direct} vs {simp} (scale {scale}) at {v:?}\n  e = {}\n  simplify(e) = {}",
            text(&ctx, id),
            text(&ctx, s)
        );
    }

    /// (b) text → parse gives back the same node, for the built tree and for
    /// its canonical form; latex does not panic.
    #[test]
    fn text_round_trips(e in ast()) {
        let mut ctx = Ctx::new();
        let syms = symbols(&mut ctx, [0, 1, 2, 3]);
        let Some(id) = build(&mut ctx, &syms, &e) else { return Ok(()) };
        let s = ctx.simplify(id).expect("simplify");
        let env = env();
        for x in [id, s] {
            let src = text(&ctx, x);
            let _ = latex(&ctx, x);
            let back = parse(&mut ctx, &env, &src);
            prop_assert!(back.is_ok(), "{src:?} does not parse: {back:?}");
            let back = back.expect("checked");
            prop_assert!(back == x, "{src:?} parses to {:?}", text(&ctx, back));
        }
    }

    /// (c) `∂e/∂x` agrees with a central difference (Richardson-extrapolated);
    /// points where two step sizes disagree are ill-conditioned and skipped.
    #[test]
    fn derivative_matches_difference(e in ast(), v in values()) {
        let mut ctx = Ctx::new();
        let syms = symbols(&mut ctx, [0, 1, 2, 3]);
        let Some(id) = build(&mut ctx, &syms, &e) else { return Ok(()) };
        let mut scale = 0.0;
        let f = |x: f64, scale: &mut f64| {
            let mut w = v;
            w[0] = x;
            eval_ast(&e, &w, scale)
        };
        let h = 1e-3;
        let x0 = v[0];
        let d_h = (f(x0 + h, &mut scale) - f(x0 - h, &mut scale)) / (2.0 * h);
        let d_h2 = (f(x0 + h / 2.0, &mut scale) - f(x0 - h / 2.0, &mut scale)) / h;
        prop_assume!(d_h.is_finite() && d_h2.is_finite() && scale < HUGE);
        let rich = (4.0 * d_h2 - d_h) / 3.0;
        // Smooth and well resolved at this step, or skip.
        prop_assume!((d_h - d_h2).abs() <= 1e-3 * rich.abs().max(1.0));
        let d = ctx.diff(id, syms[0]).expect("diff");
        let exact = ctx.eval(d, &point(&syms, &v)).expect("eval derivative");
        prop_assume!(exact.is_finite());
        let tol = 1e-6 * exact.abs().max(rich.abs()).max(1.0) + 1e-9 * scale;
        prop_assert!(
            (exact - rich).abs() <= tol,
            "∂/∂x = {exact} vs difference {rich} at {v:?}\n  e = {}\n  ∂e/∂x = {}",
            text(&ctx, id),
            text(&ctx, d)
        );
    }

    /// (d) the canonical form of a sum does not depend on the order in which
    /// its terms (and the symbols) were created.
    #[test]
    fn simplify_is_deterministic(
        (terms, perm) in prop::collection::vec(ast(), 2..=5)
            .prop_flat_map(|ts| {
                let idx: Vec<usize> = (0..ts.len()).collect();
                (Just(ts), Just(idx).prop_shuffle())
            })
    ) {
        let mut c1 = Ctx::new();
        let s1 = symbols(&mut c1, [0, 1, 2, 3]);
        let Some(ids) = terms.iter().map(|t| build(&mut c1, &s1, t)).collect::<Option<Vec<_>>>() else {
            return Ok(());
        };
        let sum1 = c1.add(&ids);
        let out1 = c1.simplify(sum1).expect("simplify");

        let mut c2 = Ctx::new();
        // Shift every id and name of the second context.
        let _ = c2.param("unused");
        let _ = c2.frac(7, 3);
        let s2 = symbols(&mut c2, [3, 2, 1, 0]);
        let mut sum2 = c2.int(0);
        for &i in &perm {
            let Some(t) = build(&mut c2, &s2, &terms[i]) else { return Ok(()) };
            sum2 = c2.add(&[sum2, t]);
        }
        let out2 = c2.simplify(sum2).expect("simplify");
        prop_assert_eq!(text(&c1, out1), text(&c2, out2));
    }

    /// (f) `e − simplify(e)` is proved zero.
    ///
    /// This once failed for `sin(x − 1)`: `sin(−1)` folds to `−sin 1`, which
    /// was taken for an atom of its own (see `sin_cos_atoms`).
    #[test]
    fn simplify_is_proved_equal(e in ast()) {
        let mut ctx = Ctx::new();
        let syms = symbols(&mut ctx, [0, 1, 2, 3]);
        let Some(id) = build(&mut ctx, &syms, &e) else { return Ok(()) };
        let s = ctx.simplify(id).expect("simplify");
        let d = ctx.sub(id, s);
        prop_assert!(
            ctx.is_identically_zero(d).expect("is_identically_zero"),
            "not proved: e = {}, simplify(e) = {}",
            text(&ctx, id),
            text(&ctx, s)
        );
    }
}

/// Pieces of the text notation and things around it, for the parser soup.
const TOKENS: &[&str] = &[
    "(", "(", "(", ")", ")", ")", "+", "-", "−", "*", "·", "/", "^", "^(", "^-", "²", "³", "⁻",
    "¹", "⁰", "x", "y", "z", "a", "t", "θ", "A", "sin", "cos", "exp", "ln", "sinh", "arccos",
    "arcosh", "sqrt", "√", " ", " ", "\t", "\n", "1", "0", "2", "3/4", "0.5", ".", "..", "e", "E",
    "\u{307}", "\u{308}", "′", "″", "'", "d/dt", "d", "∂", "∂x", ",", "ẋ", "ẍ", "ħ", "|", "[", "]",
    "{", "}", "=", "<", "\u{0}", "\u{200b}", "\u{fe0f}", "😀", "ﬁ", "Å", "e\u{301}", "_", "__",
    "∞", "NaN",
];

/// Runs of ASCII or superscript digits are capped at two: an exact power
/// like `3^999999` is a known non-terminating case (see
/// `huge_integer_power_terminates` below), not a panic.
fn cap_digit_runs(s: &str) -> String {
    const SUPERS: &str = "⁰¹²³⁴⁵⁶⁷⁸⁹";
    let mut out = String::with_capacity(s.len());
    let mut run = 0;
    for c in s.chars() {
        if c.is_ascii_digit() || SUPERS.contains(c) {
            run += 1;
            if run > 2 {
                out.push(' ');
                run = 1;
            }
        } else {
            run = 0;
        }
        out.push(c);
    }
    out
}

fn soup() -> impl Strategy<Value = String> {
    let tokens =
        prop::collection::vec(prop::sample::select(TOKENS), 0..40).prop_map(|ts| ts.concat());
    prop_oneof![
        3 => tokens.clone(),
        2 => any::<String>(),
        1 => "[ -~]{0,40}",
        // Deep nesting: parentheses, unary minus and function calls well past
        // the parser's depth limit, around some soup.
        2 => (0usize..600, tokens.clone(), prop::sample::select(&["(", "-", "−", "sin(", "sin ", "((", "x^("][..]), any::<bool>())
            .prop_map(|(k, mid, open, close)| {
                let mut s = open.repeat(k);
                s.push_str(&mid);
                if close {
                    s.push_str(&")".repeat(k));
                }
                s
            }),
    ]
    .prop_map(|s| cap_digit_runs(&s))
}

proptest! {
    #![proptest_config(cases(20_000))]

    /// (e) the parser returns `Ok` or `Err` on anything and never panics.
    #[test]
    fn parser_never_panics(src in soup(), permissive in any::<bool>()) {
        let mut ctx = Ctx::new();
        let env = if permissive { Env::permissive() } else { env() };
        let _ = parse(&mut ctx, &env, &src);
    }
}

/// Exact powers of numbers were once folded without a size limit, so
/// `3^999999` took over a minute; now they stay symbolic past
/// `Rational::MAX_POWER_BITS`.
#[test]
fn huge_integer_power_terminates() {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut ctx = Ctx::new();
        let _ = parse(&mut ctx, &env(), "3^999999");
        let _ = tx.send(());
    });
    assert!(
        rx.recv_timeout(std::time::Duration::from_secs(2)).is_ok(),
        "parse(\"3^999999\") took more than 2 s"
    );
}
