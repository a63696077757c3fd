//! Feeds arbitrary UTF-8 to the parser, and exercises the printers, the
//! parser on the printed text, simplification, differentiation and numeric
//! evaluation on whatever parses. Nothing may panic or overflow the stack.

#![no_main]

use libfuzzer_sys::fuzz_target;
use tethys_derive::{Ctx, Env, Id, Node, Point, latex, parse, text};

/// The names of the TSS model, with `t` as the independent variable.
fn tss_env() -> Env {
    Env::new(
        "t",
        &["R", "ν", "S", "L", "θ", "φ", "x", "y"],
        &["m", "ρ", "f", "h", "e", "μ₂", "a", "b", "c", "s"],
    )
}

/// Everything unknown is a parameter; primes are derivatives along ν.
fn permissive_nu() -> Env {
    let mut env = Env::permissive();
    env.indep = "ν".into();
    env.coords = ["θ", "φ", "S", "x"]
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
    env
}

/// Whether `e` is small enough, with small enough exponents, for the
/// normal form to be cheap. Simplification is exact, so `(a + b + c)^99`
/// has thousands of terms: that is slow by design, not a bug to report.
fn cheap(ctx: &Ctx, e: Id) -> bool {
    let mut seen = std::collections::HashSet::new();
    let mut stack = vec![e];
    while let Some(x) = stack.pop() {
        if !seen.insert(x) {
            continue;
        }
        if seen.len() > 60 {
            return false;
        }
        match ctx.node(x) {
            Node::Pow(_, k) => {
                if k.numer().magnitude() > &6u32.into() || k.denom() > 6u32.into() {
                    return false;
                }
            }
            Node::Mul(xs) | Node::Add(xs) if xs.len() > 8 => return false,
            Node::Fn(..) | Node::Apply { .. } | Node::Num(_) => {
                if let Some(q) = ctx.as_num(x)
                    && (q.numer().bits() > 64 || q.denom().bits() > 64)
                {
                    return false;
                }
            }
            _ => {}
        }
        stack.extend(ctx.children(x));
    }
    true
}

fn exercise(ctx: &mut Ctx, env: &Env, e: Id) {
    let s = text(ctx, e);
    let _ = latex(ctx, e);
    // The printed text parses again, or fails with an error: no panic.
    let _ = parse(ctx, env, &s);
    if !cheap(ctx, e) {
        return;
    }
    if let Ok(n) = ctx.simplify(e) {
        let _ = text(ctx, n);
        let d = ctx.sub(e, n);
        let _ = ctx.is_identically_zero(d);
    }
    let atoms = ctx.free_atoms(e);
    if let Some(&x) = atoms.iter().find(|&&a| ctx.is_symbol(a))
        && let Ok(d) = ctx.diff(e, x)
    {
        let _ = text(ctx, d);
    }
    let t = ctx.name("t");
    let _ = ctx.total_derivative(e, t);
    let point: Point = atoms
        .iter()
        .enumerate()
        .map(|(i, &a)| (a, 0.3 + 0.1 * i as f64))
        .collect();
    let _ = ctx.eval(e, &point);
}

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    for env in [tss_env(), permissive_nu()] {
        let mut ctx = Ctx::new();
        ctx.declare("A", &["S", "L"], None);
        ctx.declare("σ", &["ν"], None);
        ctx.declare("G̃", &["ν"], None);
        if let Ok(e) = parse(&mut ctx, &env, src) {
            exercise(&mut ctx, &env, e);
        }
    }
});
