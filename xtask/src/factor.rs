//! The factored form that code is emitted from: the presentation form of
//! the engine (terms collected over their common factors, sums nested in
//! products), with a division by a coefficient distributed over the terms
//! so that factors it shares with them cancel. Each form is proved equal to
//! the canonical one before code is emitted from it.

use anyhow::{Result, bail};
use tethys_derive::{Ctx, Id, Node, Rational, text};

/// `k (a + b + …)` as `k a + k b + …`, so that the terms of a negated sum
/// are collected one by one.
pub fn distribute(ctx: &mut Ctx, e: Id) -> Id {
    let Node::Mul(fs) = ctx.node(e) else {
        return e;
    };
    let fs = fs.to_vec();
    match fs.as_slice() {
        [k, s] if matches!(ctx.node(*k), Node::Num(_)) => {
            let Node::Add(ts) = ctx.node(*s) else {
                return e;
            };
            let ts = ts.to_vec();
            let parts: Vec<Id> = ts.into_iter().map(|t| ctx.mul(&[*k, t])).collect();
            ctx.add(&parts)
        }
        _ => e,
    }
}

/// `e` in factored form, proved equal to `e`.
pub fn factored(ctx: &mut Ctx, e: Id) -> Result<Id> {
    // The collected form rewritten by Horner, proved against `e` at once:
    // one exact zero test instead of one for each step. Where it does not
    // close, each step is proved on its own, and a step that fails falls
    // back as before.
    if let Some(v) = ctx.collected_unproved(e) {
        let h = horner_node(ctx, v)?;
        let d = ctx.sub(h, e);
        if h == e || ctx.is_identically_zero(d).unwrap_or(false) {
            return Ok(h);
        }
    }
    let p = ctx.collected(e);
    if !p.proved {
        // The canonical form itself is the fallback: exact, only slower.
        return horner(ctx, e);
    }
    horner(ctx, p.value)
}

/// `num / den` in factored form: the division distributed over the
/// factored terms of `num`, so that a factor of `den` that a term shares
/// (cos²φ in the θ equation of (1.8)) cancels instead of costing a
/// multiplication and a division. Proved equal to the canonical quotient.
pub fn quotient(ctx: &mut Ctx, num: Id, den: Id) -> Result<Id> {
    let num = distribute(ctx, num);
    let p = ctx.collected(num);
    let inv = ctx.pow(den, Rational::int(-1))?;
    let terms: Vec<Id> = if p.proved {
        p.term_values(ctx)
    } else {
        vec![num]
    };
    let parts: Vec<Id> = terms.into_iter().map(|t| ctx.mul(&[t, inv])).collect();
    let q = ctx.add(&parts);
    let canonical = ctx.div(num, den)?;
    let d = ctx.sub(q, canonical);
    if !ctx.is_identically_zero(d)? {
        bail!(
            "the factored quotient of {} by {} is not equal to it",
            text(ctx, num),
            text(ctx, den)
        );
    }
    horner(ctx, q)
}

/// `e` with every sum rewritten by greedy multivariate Horner: the factor
/// (a base raised to a power of one sign) shared by the most terms of a sum
/// is pulled out of them, and both parts are treated the same way, so that
/// `3 s c cos²θ + s c w²` costs `s c (3 cos²θ + w²)`. Proved equal to `e`;
/// when the proof does not close, `e` is returned as it was.
pub fn horner(ctx: &mut Ctx, e: Id) -> Result<Id> {
    let h = horner_node(ctx, e)?;
    if h == e {
        return Ok(e);
    }
    let d = ctx.sub(h, e);
    Ok(if ctx.is_identically_zero(d)? { h } else { e })
}

fn horner_node(ctx: &mut Ctx, e: Id) -> Result<Id> {
    Ok(match ctx.node(e).clone() {
        Node::Add(ts) => {
            let mut terms = Vec::with_capacity(ts.len());
            for &t in ts.iter() {
                terms.push(horner_node(ctx, t)?);
            }
            horner_sum(ctx, terms)?
        }
        Node::Mul(fs) => {
            let mut factors = Vec::with_capacity(fs.len());
            for &f in fs.iter() {
                factors.push(horner_node(ctx, f)?);
            }
            ctx.mul(&factors)
        }
        Node::Pow(b, k) => {
            let b = horner_node(ctx, b)?;
            ctx.pow(b, k)?
        }
        _ => e,
    })
}

/// The factors of a term as (base, exponent) pairs, the coefficient left out.
fn powers(ctx: &Ctx, t: Id) -> Vec<(Id, Rational)> {
    let one = |f: Id| match ctx.node(f) {
        Node::Num(_) => None,
        Node::Pow(b, k) => Some((*b, k.clone())),
        _ => Some((f, Rational::ONE)),
    };
    match ctx.node(t) {
        Node::Mul(fs) => fs.iter().filter_map(|&f| one(f)).collect(),
        _ => one(t).into_iter().collect(),
    }
}

/// One sum by greedy Horner. The choice of factor is deterministic: the most
/// frequent, ties broken by the engine's structural order of the bases.
fn horner_sum(ctx: &mut Ctx, terms: Vec<Id>) -> Result<Id> {
    if terms.len() < 2 {
        return Ok(ctx.add(&terms));
    }
    let factored: Vec<Vec<(Id, Rational)>> = terms.iter().map(|&t| powers(ctx, t)).collect();
    // For each (base, sign), the terms it occurs in and its smallest power.
    let mut best: Option<((Id, bool), usize, Rational)> = None;
    let mut keys: Vec<(Id, bool)> = factored
        .iter()
        .flatten()
        .map(|(b, k)| (*b, k.is_negative()))
        .collect();
    keys.sort_by(|a, b| ctx.cmp(a.0, b.0).then(a.1.cmp(&b.1)));
    keys.dedup();
    for key in keys {
        let mut count = 0;
        let mut least: Option<Rational> = None;
        for fs in &factored {
            if let Some((_, k)) = fs.iter().find(|(b, k)| (*b, k.is_negative()) == key) {
                count += 1;
                let smaller = least.as_ref().is_none_or(|l| k.abs() < l.abs());
                if smaller {
                    least = Some(k.clone());
                }
            }
        }
        if count >= 2 && best.as_ref().is_none_or(|(_, c, _)| count > *c) {
            best = least.map(|l| (key, count, l));
        }
    }
    let Some(((base, _), _, k)) = best else {
        return Ok(ctx.add(&terms));
    };
    let pulled = ctx.pow(base, k.clone())?;
    let inverse = ctx.pow(base, k.neg())?;
    let (mut inner, mut rest) = (Vec::new(), Vec::new());
    for (t, fs) in terms.into_iter().zip(&factored) {
        let has = fs
            .iter()
            .any(|(b, j)| *b == base && j.is_negative() == k.is_negative());
        if has {
            inner.push(ctx.mul(&[t, inverse]));
        } else {
            rest.push(t);
        }
    }
    let inner = horner_sum(ctx, inner)?;
    let mut out = vec![ctx.mul(&[pulled, inner])];
    out.push(horner_sum(ctx, rest)?);
    Ok(ctx.add(&out))
}
