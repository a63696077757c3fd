//! Property tests of the engine on random expression trees.
//!
//! The trees have depth ≤ 4 over the coordinates x, y, z (functions of t),
//! the parameter a, small rationals, sums, products, integer powers
//! −2..3, sin, cos and exp.

use crate::eval::SplitMix;
use crate::{Ctx, Env, Func, Id, Point, Rational, latex, parse, text};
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

    /// (g) `simplify` remembers a canonical result as its own
    /// simplification only where it is one: simplifying the result again
    /// in a context that has forgotten every simplification returns it
    /// unchanged.
    #[test]
    fn a_canonical_result_simplifies_to_itself(e in ast()) {
        let mut ctx = Ctx::new();
        let syms = symbols(&mut ctx, [0, 1, 2, 3]);
        let Some(id) = build(&mut ctx, &syms, &e) else { return Ok(()) };
        let s = ctx.simplify(id).expect("simplify");
        let fixed = ctx.simplified.get(&s) == Some(&s);
        ctx.simplified.clear();
        let again = ctx.simplify(s).expect("simplify again");
        prop_assert!(
            !fixed || again == s,
            "simplify(e) = {} simplifies to {}",
            text(&ctx, s),
            text(&ctx, again)
        );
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

/// Whether `p` is a position inside `src` (parsed from 1:1): a line of
/// `src` and a column on it, or just past its last character.
fn inside(src: &str, p: crate::Pos) -> bool {
    let Some(line) = src.split('\n').nth(p.line.saturating_sub(1) as usize) else {
        return false;
    };
    p.line >= 1 && p.col >= 1 && p.col as usize <= line.chars().count() + 1
}

/// Parses `src` in a fresh context with declared functions `A(S, L)` and
/// `g(ν)`: any error must be a parse error at a position inside `src`.
fn check_parse(src: &str, permissive: bool, nu: bool) -> Result<(), TestCaseError> {
    let mut ctx = Ctx::new();
    ctx.declare("A", &["S", "L"], None);
    ctx.declare("g", &["ν"], None);
    let mut env = if permissive {
        Env::permissive()
    } else {
        Env::new("t", &["x", "y", "z", "θ", "S", "L"], &["a", "b"])
    };
    if nu {
        env.indep = "ν".into();
    }
    if let Err(e) = parse(&mut ctx, &env, src) {
        let pos = e.pos();
        prop_assert!(pos.is_some(), "{src:?}: an error without a position: {e}");
        let pos = pos.expect("checked");
        prop_assert!(inside(src, pos), "{src:?}: {e} is not inside the input");
    }
    Ok(())
}

proptest! {
    #![proptest_config(cases(5_000))]

    /// (e) the parser returns `Ok` or `Err` on anything and never panics,
    /// and its errors point into the input. These inputs shrink; the
    /// 100,000 below are cheaper to make.
    #[test]
    fn parser_never_panics(src in soup(), permissive in any::<bool>(), nu in any::<bool>()) {
        check_parse(&src, permissive, nu)?;
    }
}

/// Valid fragments of the grammar, whole or broken, for [`seeded_soup`].
const FRAGMENTS: &[&str] = &[
    "θ",
    "x",
    "y",
    "z",
    "a",
    "b",
    "S",
    "L",
    "t",
    "ν",
    "θ̇",
    "θ̈",
    "θ⃛",
    "ẋ",
    "x′",
    "x″",
    "x‴",
    "x'",
    "x⁽⁴⁾",
    "x⁽²⁵⁵⁾",
    "x⁽",
    "⁾",
    "A",
    "A(x, y)",
    "A(",
    "∂A/∂S",
    "∂²A/∂S∂L",
    "∂A/∂L(x, 1)",
    "∂",
    "g′",
    "g(ν)",
    "sin",
    "cos",
    "cos²",
    "sin³",
    "exp",
    "ln",
    "sinh",
    "cosh",
    "arccos",
    "arcosh",
    "√",
    "√(",
    "d/dt(",
    "d/dν(",
    "d/dx(",
    "d/",
    "(",
    "(",
    ")",
    ")",
    "+",
    "−",
    "-",
    "·",
    "*",
    "/",
    "^",
    "^(",
    "^(−",
    "^(1/2)",
    "^(−3/2)",
    "^(0)",
    "²",
    "³",
    "⁰",
    "¹²",
    "⁻",
    "0",
    "1",
    "2",
    "7",
    "0.5",
    "3.25",
    "99",
    ".",
    ",",
    " ",
    " ",
    "\n",
    "\t",
    "μ₂",
    "G̃",
    "Q_θ",
    "_",
    "ħ",
    "Å",
    "ﬁ",
    "e\u{301}",
    "\u{307}",
    "\u{308}",
    "\u{303}",
    "\u{20db}",
    "😀",
    "\u{0}",
    "\u{200b}",
    "∞",
    "|",
];

/// A random character: mostly ASCII and the notation's own symbols, some
/// from anywhere in Unicode.
fn random_char(r: &mut SplitMix) -> char {
    const SPECIAL: &str = "()+−-·*/^²³⁰¹⁴⁵⁶⁷⁸⁹⁽⁾′″‴'√∂θφνμσ₂₀_,.\n\t \u{307}\u{308}\u{20db}\u{303}";
    match r.next_u64() % 4 {
        0 | 1 => char::from(b' ' + (r.next_u64() % 95) as u8),
        2 => {
            let k = (r.next_u64() as usize) % SPECIAL.chars().count();
            SPECIAL.chars().nth(k).unwrap_or('x')
        }
        _ => char::from_u32((r.next_u64() % 0x3_0000) as u32).unwrap_or('\u{fffd}'),
    }
}

/// A random input from `seed`: a soup of grammar fragments, random
/// characters, a valid expression with mutations, or deep nesting.
fn seeded_soup(seed: u64) -> String {
    let mut r = SplitMix(seed);
    let mut s = String::new();
    match r.next_u64() % 8 {
        0..=3 => {
            for _ in 0..r.next_u64() % 40 {
                s.push_str(FRAGMENTS[(r.next_u64() as usize) % FRAGMENTS.len()]);
            }
        }
        4 => {
            for _ in 0..r.next_u64() % 40 {
                s.push(random_char(&mut r));
            }
        }
        5 | 6 => {
            // A printed random expression, then a few characters replaced,
            // inserted or deleted.
            let mut ctx = Ctx::new();
            let e = random_expr(&mut ctx, &mut r, 4);
            let mut cs: Vec<char> = text(&ctx, e).chars().collect();
            for _ in 0..r.next_u64() % 4 {
                let i = (r.next_u64() as usize) % (cs.len() + 1);
                match r.next_u64() % 3 {
                    0 if i < cs.len() => {
                        cs.remove(i);
                    }
                    1 if i < cs.len() => cs[i] = random_char(&mut r),
                    _ => cs.insert(i, random_char(&mut r)),
                }
            }
            s = cs.into_iter().collect();
        }
        _ => {
            const OPEN: &[&str] = &[
                "(", "−", "-", "sin(", "sin ", "√", "d/dt(", "d/dν(", "A(", "cos²(", "x^(",
            ];
            let open = OPEN[(r.next_u64() as usize) % OPEN.len()];
            let k = (r.next_u64() % 400) as usize;
            s = open.repeat(k);
            s.push_str(FRAGMENTS[(r.next_u64() as usize) % FRAGMENTS.len()]);
            if r.next_u64().is_multiple_of(2) {
                s.push_str(&")".repeat(k));
            }
        }
    }
    s
}

/// A random expression of depth at most `depth` over x, y, a.
fn random_expr(ctx: &mut Ctx, r: &mut SplitMix, depth: u32) -> Id {
    let leaf = |ctx: &mut Ctx, r: &mut SplitMix| match r.next_u64() % 5 {
        0 => ctx.coord("x", (r.next_u64() % 3) as u8, "t"),
        1 => ctx.coord("y", 0, "t"),
        2 => ctx.param("a"),
        _ => {
            let n = (r.next_u64() % 11) as i64 - 5;
            let d = (r.next_u64() % 4) as i64 + 1;
            ctx.frac(n, d).unwrap_or_else(|_| ctx.int(1))
        }
    };
    if depth == 0 {
        return leaf(ctx, r);
    }
    match r.next_u64() % 7 {
        0 => leaf(ctx, r),
        1 | 2 => {
            let (u, v) = (
                random_expr(ctx, r, depth - 1),
                random_expr(ctx, r, depth - 1),
            );
            ctx.add(&[u, v])
        }
        3 | 4 => {
            let (u, v) = (
                random_expr(ctx, r, depth - 1),
                random_expr(ctx, r, depth - 1),
            );
            ctx.mul(&[u, v])
        }
        5 => {
            let u = random_expr(ctx, r, depth - 1);
            let k = Rational::new((r.next_u64() % 7) as i64 - 3, (r.next_u64() % 2) as i64 + 1)
                .unwrap_or(Rational::ONE);
            ctx.pow(u, k).unwrap_or(u)
        }
        _ => {
            let u = random_expr(ctx, r, depth - 1);
            let f = Func::ALL[(r.next_u64() as usize) % Func::ALL.len()];
            ctx.func(f, u).unwrap_or(u)
        }
    }
}

/// Parser robustness at volume: 100,000 inputs from [`seeded_soup`].
/// Generating them from a seed in this (optimised) crate rather than with
/// proptest's own string strategies keeps the test to about a second in a
/// debug build; a failure prints the input itself.
const SEEDED_CASES: u32 = 100_000;

proptest! {
    #![proptest_config(cases(SEEDED_CASES))]

    #[test]
    fn parser_never_panics_100k(seed in any::<u64>(), permissive in any::<bool>(), nu in any::<bool>()) {
        let src = seeded_soup(seed);
        check_parse(&src, permissive, nu)?;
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

/// The openers of deep nesting: each makes one level of the parser's
/// recursion, and some (`sin²(`, `1 + a sin²(`) several levels of tree.
const NESTERS: &[(&str, &str)] = &[
    ("(", ")"),
    ("−", ""),
    ("-(", ")"),
    ("sin(", ")"),
    ("sin ", ""),
    ("√", ""),
    ("√(", ")"),
    ("cos²(", ")"),
    ("(1 + a sin²(", "))"),
    ("((", ")^2)"),
    ("A(x, ", ")"),
    ("d/dν(", ")"),
];

fn nested(open: &str, close: &str, depth: usize) -> String {
    let mut s = open.repeat(depth);
    s.push('x');
    s.push_str(&close.repeat(depth));
    s
}

fn nest_env() -> (Ctx, Env) {
    let mut ctx = Ctx::new();
    ctx.declare("A", &["S", "L"], None);
    (ctx, Env::new("ν", &["x"], &["a"]))
}

/// Depth 100,000 of every kind of nesting is an error that names the
/// limit, not a stack overflow, on the test thread's 2 MiB stack.
#[test]
fn deep_nesting_is_an_error_for_every_kind() {
    for &(open, close) in NESTERS {
        let (mut ctx, env) = nest_env();
        let src = nested(open, close, 100_000);
        let err = parse(&mut ctx, &env, &src).expect_err(open);
        let msg = err.to_string();
        assert!(
            msg.contains("nested at most") || msg.contains("nested more than"),
            "{open:?}: {msg}"
        );
    }
}

/// The deepest expression of each kind that the parser accepts can be
/// printed, re-parsed, simplified, differentiated and evaluated without
/// overflowing the test thread's stack.
#[test]
fn deepest_accepted_expressions_are_safe() {
    for &(open, close) in NESTERS {
        let (mut ctx, env) = nest_env();
        let Some(e) = (0..=crate::parse::MAX_DEPTH)
            .rev()
            .find_map(|d| parse(&mut ctx, &env, &nested(open, close, d)).ok())
        else {
            panic!("{open:?}: nothing parses");
        };
        let s = text(&ctx, e);
        let _ = latex(&ctx, e);
        assert_eq!(parse(&mut ctx, &env, &s).ok(), Some(e), "{open:?}: {s}");
        let x = ctx.coord("x", 0, "ν");
        let nu = ctx.name("ν");
        let _ = ctx.simplify(e);
        let _ = ctx.is_identically_zero(e);
        let _ = ctx.expand(e);
        if let Ok(d) = ctx.diff(e, x) {
            let _ = text(&ctx, d);
        }
        let _ = ctx.total_derivative(e, nu);
        let a = ctx.param("a");
        let point: Point = [(x, 0.5), (a, 0.25)].into_iter().collect();
        let _ = ctx.eval(e, &point);
        let _ = ctx.probe_difference(e, x, 3, 1);
    }
}

/// Rationals near the `i64` boundaries, where the fast path must hand over
/// to big integers.
fn edge_i64() -> impl Strategy<Value = i64> {
    prop_oneof![
        3 => prop::sample::select(&[
            i64::MIN, i64::MIN + 1, i64::MIN / 2, -(1 << 32), -3, -2, -1, 0, 1, 2, 3,
            1 << 31, 1 << 32, (1 << 62) + 1, i64::MAX / 2, i64::MAX - 1, i64::MAX,
        ][..]),
        2 => any::<i64>(),
        1 => -1000i64..1000,
    ]
}

fn rational() -> impl Strategy<Value = (Rational, num_bigint::BigInt, num_bigint::BigInt)> {
    (edge_i64(), edge_i64().prop_filter("non-zero", |d| *d != 0)).prop_map(|(n, d)| {
        let q = Rational::new(n, d).expect("d ≠ 0");
        (q, n.into(), d.into())
    })
}

/// Whether `q` is the fraction `n/d` (`d ≠ 0`), in lowest terms with a
/// positive denominator, and in the `Small` form exactly when it fits.
fn is_exactly(q: &Rational, n: &num_bigint::BigInt, d: &num_bigint::BigInt) -> bool {
    use num_integer::Integer;
    use num_traits::{Signed, ToPrimitive};
    let (qn, qd) = (q.numer(), q.denom());
    let canonical =
        qd.is_positive() && qn.gcd(&qd) == 1.into() || (qn == 0.into() && qd == 1.into());
    let small = matches!(q, Rational::Small(..));
    let fits = qn.to_i64().is_some() && qd.to_i64().is_some();
    canonical && small == fits && &qn * d == n * &qd
}

proptest! {
    #![proptest_config(cases(4_000))]

    /// The `i64` fast path never overflows: sums, differences, products,
    /// quotients, negations, comparisons and powers agree with big-integer
    /// arithmetic, and every result is canonical.
    #[test]
    fn rationals_agree_with_big_integers(
        (a, an, ad) in rational(),
        (b, bn, bd) in rational(),
        k in -5i64..=5,
    ) {
        prop_assert!(is_exactly(&a, &an, &ad));
        prop_assert!(is_exactly(&a.add(&b), &(&an * &bd + &bn * &ad), &(&ad * &bd)));
        prop_assert!(is_exactly(&a.sub(&b), &(&an * &bd - &bn * &ad), &(&ad * &bd)));
        prop_assert!(is_exactly(&a.mul(&b), &(&an * &bn), &(&ad * &bd)));
        prop_assert!(is_exactly(&a.neg(), &-&an, &ad));
        match a.div(&b) {
            Some(q) => prop_assert!(is_exactly(&q, &(&an * &bd), &(&ad * &bn))),
            None => prop_assert!(b.is_zero()),
        }
        prop_assert_eq!(a.cmp(&b), (&an * &bd * &ad * &bd).cmp(&(&bn * &ad * &ad * &bd)));
        match a.powi(k) {
            Some(p) => {
                let e = u32::try_from(k.unsigned_abs()).expect("small");
                let (n, d) = if k < 0 { (ad.pow(e), an.pow(e)) } else { (an.pow(e), ad.pow(e)) };
                prop_assert!(is_exactly(&p, &n, &d));
            }
            None => prop_assert!(a.is_zero() && k < 0),
        }
    }
}

#[test]
fn rational_extremes() {
    let min = Rational::int(i64::MIN);
    // Too large to compute, not an overflow.
    assert_eq!(min.powi(i64::MIN), None);
    assert_eq!(Rational::int(1).powi(i64::MIN), Some(Rational::ONE));
    assert_eq!(Rational::int(-1).powi(i64::MIN), Some(Rational::ONE));
    assert_eq!(Rational::int(-1).powi(i64::MAX), Some(Rational::int(-1)));
    assert_eq!(Rational::ZERO.powi(i64::MIN), None);
    let q = Rational::new(i64::MIN, -1).expect("d ≠ 0");
    assert_eq!(q.numer(), num_bigint::BigInt::from(i64::MAX) + 1);
    assert_eq!(Rational::new(i64::MIN, i64::MIN), Some(Rational::ONE));
    assert_eq!(min.mul(&min).div(&min), Some(min.clone()));
    assert_eq!(min.sub(&Rational::ONE).add(&Rational::ONE), min);
}
