//! Benchmark for the "own DOP853 or `ode_solvers`" decision, on the project's linearised libration problem.
//!
//! θ'' + 2G(θ' + 1) + 3θ = 0 and φ'' + 2Gφ' + 4φ = 0 with
//! G(ν) = (p_f − 1) / (ν_f + (p_f − 1)ν), i.e. the linear deployment law
//! p(ν) = 1 + (p_f − 1)ν/ν_f with p_f = 10 and ν_f = 40π; the state is
//! (θ, θ', φ, φ') from (0.1, 0, 0.1, 0), integrated over ν ∈ [0, 40π] at
//! rtol 1e-10 and atol 1e-12. Before timing, the right-hand-side calls and
//! the error against an rtol-1e-13 reference run are printed for each
//! configuration; the results are recorded in `generated/INTEGRATOR.md`.
//!
//! `ode_solvers` 0.6.2 evaluates DOP853's stage 12 at ν instead of ν + h
//! (its `c12` is 0), which only matters for non-autonomous systems such as
//! this one. So it is run twice: on the problem as stated, and autonomised
//! with ν as a fifth state (ν' = 1), which sidesteps the bug and is the fair
//! speed comparison; ours is run on the autonomised form too.

use std::cell::Cell;
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group};
use nalgebra::SVector;
use tethys_generated::runtime::{Dop853, Dopri5, Options, System};

const PF: f64 = 10.0;
const NU_F: f64 = 40.0 * PI;
const RTOL: f64 = 1e-10;
const ATOL: f64 = 1e-12;
const X0: [f64; 4] = [0.1, 0.0, 0.1, 0.0];

/// The right-hand side shared by both libraries, so that they integrate the very same function.
#[inline(always)]
fn libration(nu: f64, x: [f64; 4]) -> [f64; 4] {
    let g = (PF - 1.0) / (NU_F + (PF - 1.0) * nu);
    [
        x[1],
        -2.0 * g * (x[1] + 1.0) - 3.0 * x[0],
        x[3],
        -2.0 * g * x[3] - 4.0 * x[2],
    ]
}

/// The problem as our [`System`], as stated.
#[derive(Debug)]
struct Ours;

impl System<4> for Ours {
    #[inline(always)]
    fn rhs(&mut self, nu: f64, x: &SVector<f64, 4>) -> SVector<f64, 4> {
        SVector::from(libration(nu, [x[0], x[1], x[2], x[3]]))
    }
}

/// The problem as our [`System`], autonomised: the fifth component is ν.
#[derive(Debug)]
struct OursAuto;

impl System<5> for OursAuto {
    #[inline(always)]
    fn rhs(&mut self, _nu: f64, x: &SVector<f64, 5>) -> SVector<f64, 5> {
        let d = libration(x[4], [x[0], x[1], x[2], x[3]]);
        SVector::from([d[0], d[1], d[2], d[3], 1.0])
    }
}

thread_local! {
    /// Calls of the `ode_solvers` systems: the solver owns the system and
    /// calls it through `&self`, so the count cannot live in the system.
    static CALLS: Cell<u64> = const { Cell::new(0) };
}

fn count_call() {
    CALLS.with(|c| c.set(c.get() + 1));
}

type TheirState = ode_solvers::Vector4<f64>;
type TheirAutoState = ode_solvers::Vector5<f64>;

/// The problem as an `ode_solvers::System`, as stated.
#[derive(Debug)]
struct Theirs;

impl ode_solvers::System<f64, TheirState> for Theirs {
    #[inline(always)]
    fn system(&self, nu: f64, y: &TheirState, dy: &mut TheirState) {
        count_call();
        let d = libration(nu, [y[0], y[1], y[2], y[3]]);
        *dy = TheirState::from(d);
    }
}

/// The problem as an `ode_solvers::System`, autonomised.
#[derive(Debug)]
struct TheirsAuto;

impl ode_solvers::System<f64, TheirAutoState> for TheirsAuto {
    #[inline(always)]
    fn system(&self, _nu: f64, y: &TheirAutoState, dy: &mut TheirAutoState) {
        count_call();
        let d = libration(y[4], [y[0], y[1], y[2], y[3]]);
        *dy = TheirAutoState::from([d[0], d[1], d[2], d[3], 1.0]);
    }
}

/// What one run produced: the final (θ, θ', φ, φ') and the counters, or why it failed.
struct Run {
    last: Result<[f64; 4], String>,
    calls: u64,
    accepted: u64,
    rejected: u64,
}

fn opts(rtol: f64, atol: f64, dense: bool) -> Options {
    Options {
        dense,
        max_steps: 10_000_000,
        ..Options::with_tolerances(rtol, atol)
    }
}

fn ours_dop853(rtol: f64, atol: f64, dense: bool) -> Run {
    let x0 = SVector::from(X0);
    match Dop853::new(opts(rtol, atol, dense)).integrate(&mut Ours, 0.0, NU_F, x0) {
        Ok(sol) => {
            let (x, s) = (sol.last().1, sol.stats());
            Run {
                last: Ok([x[0], x[1], x[2], x[3]]),
                calls: s.rhs_evals,
                accepted: s.accepted,
                rejected: s.rejected,
            }
        }
        Err(e) => failed_ours(&e.to_string(), e.partial.stats()),
    }
}

fn ours_dop853_auto(rtol: f64, atol: f64) -> Run {
    let x0 = SVector::from([X0[0], X0[1], X0[2], X0[3], 0.0]);
    match Dop853::new(opts(rtol, atol, false)).integrate(&mut OursAuto, 0.0, NU_F, x0) {
        Ok(sol) => {
            let (x, s) = (sol.last().1, sol.stats());
            Run {
                last: Ok([x[0], x[1], x[2], x[3]]),
                calls: s.rhs_evals,
                accepted: s.accepted,
                rejected: s.rejected,
            }
        }
        Err(e) => failed_ours(&e.to_string(), e.partial.stats()),
    }
}

fn ours_dopri5(rtol: f64, atol: f64) -> Run {
    let x0 = SVector::from(X0);
    match Dopri5::new(opts(rtol, atol, false)).integrate(&mut Ours, 0.0, NU_F, x0) {
        Ok(sol) => {
            let (x, s) = (sol.last().1, sol.stats());
            Run {
                last: Ok([x[0], x[1], x[2], x[3]]),
                calls: s.rhs_evals,
                accepted: s.accepted,
                rejected: s.rejected,
            }
        }
        Err(e) => failed_ours(&e.to_string(), e.partial.stats()),
    }
}

fn failed_ours(msg: &str, s: tethys_generated::runtime::Stats) -> Run {
    Run {
        last: Err(msg.to_owned()),
        calls: s.rhs_evals,
        accepted: s.accepted,
        rejected: s.rejected,
    }
}

/// `ode_solvers`' DOP853 on the problem as stated; `stiffness_check` false
/// sets its check interval so high that it never runs.
fn theirs_dop853(rtol: f64, atol: f64, stiffness_check: bool) -> Run {
    CALLS.with(|c| c.set(0));
    let y0 = TheirState::from(X0);
    let n_stiff = if stiffness_check { 1000 } else { u32::MAX };
    // These are its defaults (Hairer's), except n_max and n_stiff; sparse
    // output records each step, the closest match to our endpoint-only mode.
    let mut solver = ode_solvers::Dop853::from_param(
        Theirs,
        0.0,
        NU_F,
        NU_F,
        y0,
        rtol,
        atol,
        0.9,
        0.0,
        0.333,
        6.0,
        NU_F,
        0.0,
        10_000_000,
        n_stiff,
        ode_solvers::OutputType::Sparse,
    );
    let result = solver.integrate();
    let stats = match &result {
        Ok(s) => *s,
        Err(_) => ode_solvers::dop_shared::Stats {
            num_eval: 0,
            accepted_steps: solver.x_out().len().saturating_sub(1) as u32,
            rejected_steps: 0,
        },
    };
    let last = result.map_err(|e| e.to_string()).map(|_| {
        let y = solver.y_out().last().copied().unwrap_or(y0);
        [y[0], y[1], y[2], y[3]]
    });
    Run {
        last,
        calls: CALLS.with(|c| c.get()),
        accepted: u64::from(stats.accepted_steps),
        rejected: u64::from(stats.rejected_steps),
    }
}

/// `ode_solvers`' DOP853 with its defaults on the autonomised problem.
fn theirs_dop853_auto(rtol: f64, atol: f64) -> Run {
    CALLS.with(|c| c.set(0));
    let y0 = TheirAutoState::from([X0[0], X0[1], X0[2], X0[3], 0.0]);
    let mut solver = ode_solvers::Dop853::new(TheirsAuto, 0.0, NU_F, NU_F, y0, rtol, atol);
    solver.set_output(ode_solvers::OutputType::Sparse);
    let result = solver.integrate();
    let (accepted, rejected) = result
        .as_ref()
        .map(|s| (u64::from(s.accepted_steps), u64::from(s.rejected_steps)))
        .unwrap_or((0, 0));
    let last = result.map_err(|e| e.to_string()).map(|_| {
        let y = solver.y_out().last().copied().unwrap_or(y0);
        [y[0], y[1], y[2], y[3]]
    });
    Run {
        last,
        calls: CALLS.with(|c| c.get()),
        accepted,
        rejected,
    }
}

fn max_diff(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Prints call counts, errors against the rtol-1e-13 reference and one wall-clock time per configuration.
fn report() {
    let reference = ours_dop853(1e-13, 1e-15, false);
    let Ok(xref) = reference.last else {
        println!("reference run failed: {:?}", reference.last.err());
        return;
    };
    println!("reference: our DOP853 at rtol 1e-13, atol 1e-15: x(40π) = {xref:?}");
    for (name, run) in [
        ("ours, autonomised", ours_dop853_auto(1e-13, 1e-15)),
        ("ode_solvers, autonomised", theirs_dop853_auto(1e-13, 1e-15)),
    ] {
        match run.last {
            Ok(x) => println!(
                "  cross-check at rtol 1e-13, {name}: max |Δ| = {:.2e}",
                max_diff(&x, &xref)
            ),
            Err(e) => println!("  cross-check at rtol 1e-13, {name}: failed: {e}"),
        }
    }
    println!(
        "{:<44} {:>9} {:>9} {:>9} {:>10} {:>10}",
        "configuration (rtol 1e-10, atol 1e-12)",
        "rhs calls",
        "accepted",
        "rejected",
        "max |err|",
        "one run"
    );
    type Case = (&'static str, fn() -> Run);
    let cases: [Case; 7] = [
        ("ours Dop853, endpoints only", || {
            ours_dop853(RTOL, ATOL, false)
        }),
        ("ours Dop853, dense output", || {
            ours_dop853(RTOL, ATOL, true)
        }),
        ("ours Dop853, autonomised (5 states)", || {
            ours_dop853_auto(RTOL, ATOL)
        }),
        ("ours Dopri5, endpoints only", || ours_dopri5(RTOL, ATOL)),
        ("ode_solvers Dop853, as stated", || {
            theirs_dop853(RTOL, ATOL, true)
        }),
        ("ode_solvers Dop853, as stated, no stiff chk", || {
            theirs_dop853(RTOL, ATOL, false)
        }),
        ("ode_solvers Dop853, autonomised (5 states)", || {
            theirs_dop853_auto(RTOL, ATOL)
        }),
    ];
    for (name, case) in cases {
        let t = Instant::now();
        let run = case();
        let secs = t.elapsed().as_secs_f64();
        let err = match &run.last {
            Ok(x) => format!("{:.2e}", max_diff(x, &xref)),
            Err(e) => format!("FAILED: {e}"),
        };
        println!(
            "{name:<44} {:>9} {:>9} {:>9} {err:>10} {:>8.2}ms",
            run.calls,
            run.accepted,
            run.rejected,
            secs * 1e3
        );
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("libration_40pi_rtol1e-10");
    g.bench_function("ours_dop853_endpoints", |b| {
        b.iter(|| black_box(ours_dop853(black_box(RTOL), ATOL, false).calls))
    });
    g.bench_function("ours_dop853_dense", |b| {
        b.iter(|| black_box(ours_dop853(black_box(RTOL), ATOL, true).calls))
    });
    g.bench_function("ours_dop853_autonomised", |b| {
        b.iter(|| black_box(ours_dop853_auto(black_box(RTOL), ATOL).calls))
    });
    g.bench_function("ode_solvers_dop853_autonomised", |b| {
        b.iter(|| black_box(theirs_dop853_auto(black_box(RTOL), ATOL).calls))
    });
    g.bench_function("ours_dopri5_endpoints", |b| {
        b.iter(|| black_box(ours_dopri5(black_box(RTOL), ATOL).calls))
    });
    g.finish();
}

criterion_group!(benches, bench);

fn main() {
    report();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
