//! Lagrange's equations of a planar n-link pendulum, n = 1..12, with unit
//! masses and lengths and with symbolic masses `m_k` and lengths `l_k`
//! (the construction is in `common/mod.rs`).
//!
//! One iteration, from a fresh [`Ctx`]: build the positions, T and V, form
//! Lagrange's equations and bring each to canonical form with
//! [`Ctx::simplify`]. Pairs with `bench/sympy_pendulum.py` (unit masses) and
//! `bench/cas_pendulum.py` (SymEngine, Symbolica and SymPy, both variants).
//!
//! Before the criterion groups run, a single pass per n and variant prints
//! the phase times (build / lagrange / simplify) and the sizes of the result
//! to stderr, so that a slow case can be traced to its stage.

mod common;

use common::{Masses, build, derive, equations, terms};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::{Duration, Instant};
use tethys_derive::{Ctx, Id, text};

const NMAX: usize = 12;

/// One timed pass of `n` links, split into phases, printed as a table row.
fn report_row(n: usize, masses: Masses) {
    let mut ctx = Ctx::new();
    let t0 = Instant::now();
    let built = build(&mut ctx, n, masses);
    let t1 = Instant::now();
    let eqs = equations(&mut ctx, &built);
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
        "{} | {n} | {:.0} | {:.0} | {:.0} | {:.0} | {nterms} | {chars} | {}",
        masses.label(),
        us(t1 - t0),
        us(t2 - t1),
        us(t3 - t2),
        us(t3 - t0),
        ctx.len()
    );
}

/// One timed pass per n and variant, then the n = 2 equations.
fn report() {
    eprintln!(
        "masses | n | build µs | lagrange µs | simplify µs | total µs | terms (sum over eqs) | text chars | ctx nodes"
    );
    for masses in [Masses::Unit, Masses::Symbolic] {
        for n in 1..=NMAX {
            report_row(n, masses);
        }
    }
    for masses in [Masses::Unit, Masses::Symbolic] {
        let mut ctx = Ctx::new();
        for e in derive(&mut ctx, 2, masses) {
            eprintln!("n = 2, {} masses: {}", masses.label(), text(&ctx, e));
        }
    }
}

fn bench(c: &mut Criterion) {
    report();
    for (group_name, masses) in [
        ("pendulum", Masses::Unit),
        ("pendulum_symbolic", Masses::Symbolic),
    ] {
        let mut group = c.benchmark_group(group_name);
        group.sample_size(20);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(3));
        for n in 1..=NMAX {
            group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
                b.iter(|| {
                    let mut ctx = Ctx::new();
                    black_box(derive(&mut ctx, black_box(n), masses))
                });
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
