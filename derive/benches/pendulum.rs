//! Lagrange's equations of a planar n-link pendulum, n = 1..8: n unit point
//! masses on unit massless links, gravity `g`, absolute angles θ1..θn.
//!
//! One iteration, from a fresh [`Ctx`]: build the positions, T and V, form
//! Lagrange's equations and bring each to canonical form with
//! [`Ctx::simplify`]. Pairs with `bench/sympy_pendulum.py`.
//!
//! Before the criterion groups run, a single pass per n prints the phase
//! times (build / lagrange / simplify) and the sizes of the result to stderr.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::{Duration, Instant};
use tethys_derive::{Ctx, Id, Name, Node, text};

const NMAX: usize = 8;

/// T − V's ingredients: (T, V, coordinate names, time name).
fn build(ctx: &mut Ctx, n: usize) -> (Id, Id, Vec<Name>, Name) {
    let t = ctx.name("t");
    let g = ctx.param("g");
    let names: Vec<Name> = (1..=n).map(|k| ctx.name(&format!("θ{k}"))).collect();
    let mut x = ctx.int(0);
    let mut y = ctx.int(0);
    let mut kinetic = Vec::with_capacity(n);
    let mut heights = Vec::with_capacity(n);
    for &q in &names {
        let th = ctx.coord_n(q, 0, t);
        let s = ctx.sin(th);
        let c = ctx.cos(th);
        x = ctx.add(&[x, s]);
        y = ctx.sub(y, c);
        let xd = ctx.total_derivative(x, t).expect("ẋ");
        let yd = ctx.total_derivative(y, t).expect("ẏ");
        let xd2 = ctx.powi(xd, 2).expect("ẋ²");
        let yd2 = ctx.powi(yd, 2).expect("ẏ²");
        kinetic.push(xd2);
        kinetic.push(yd2);
        heights.push(y);
    }
    let half = ctx.frac(1, 2).expect("1/2");
    let sum = ctx.add(&kinetic);
    let kin = ctx.mul(&[half, sum]);
    let hsum = ctx.add(&heights);
    let pot = ctx.mul(&[g, hsum]);
    (kin, pot, names, t)
}

/// The whole derivation; returns the canonical equations.
fn derive(ctx: &mut Ctx, n: usize) -> Vec<Id> {
    let (kin, pot, names, t) = build(ctx, n);
    let eqs = ctx
        .lagrange_equations(kin, pot, &names, t, &[])
        .expect("lagrange");
    eqs.into_iter()
        .map(|e| ctx.simplify(e).expect("simplify"))
        .collect()
}

/// Top-level terms of a canonical equation (its numerator's terms when it
/// is a fraction).
fn terms(ctx: &Ctx, e: Id) -> usize {
    match ctx.node(e) {
        Node::Add(xs) => xs.len(),
        Node::Mul(fs) => fs
            .iter()
            .map(|&f| match ctx.node(f) {
                Node::Add(xs) => xs.len(),
                _ => 1,
            })
            .max()
            .unwrap_or(1),
        _ => 1,
    }
}

/// One timed pass per n, split into phases, with sizes.
fn report() {
    eprintln!(
        "n | build µs | lagrange µs | simplify µs | total µs | terms (sum over eqs) | text chars | ctx nodes"
    );
    for n in 1..=NMAX {
        let mut ctx = Ctx::new();
        let t0 = Instant::now();
        let (kin, pot, names, t) = build(&mut ctx, n);
        let t1 = Instant::now();
        let eqs = ctx
            .lagrange_equations(kin, pot, &names, t, &[])
            .expect("lagrange");
        let t2 = Instant::now();
        let simp: Vec<Id> = eqs
            .iter()
            .map(|&e| ctx.simplify(e).expect("simplify"))
            .collect();
        let t3 = Instant::now();
        let nterms: usize = simp.iter().map(|&e| terms(&ctx, e)).sum();
        let chars: usize = simp.iter().map(|&e| text(&ctx, e).chars().count()).sum();
        let us = |d: Duration| d.as_secs_f64() * 1e6;
        eprintln!(
            "{n} | {:.0} | {:.0} | {:.0} | {:.0} | {nterms} | {chars} | {}",
            us(t1 - t0),
            us(t2 - t1),
            us(t3 - t2),
            us(t3 - t0),
            ctx.len()
        );
    }
    let mut ctx = Ctx::new();
    let eqs = derive(&mut ctx, 2);
    for e in eqs {
        eprintln!("n = 2: {}", text(&ctx, e));
    }
}

fn bench(c: &mut Criterion) {
    report();
    let mut group = c.benchmark_group("pendulum");
    group.sample_size(20);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(3));
    for n in 1..=NMAX {
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            b.iter(|| {
                let mut ctx = Ctx::new();
                black_box(derive(&mut ctx, black_box(n)))
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
