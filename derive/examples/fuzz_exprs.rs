//! The structure-aware fuzz driver on the stable toolchain: generates
//! expressions from consecutive seeds (`tethys_derive::generate`) and runs
//! each through print, parse, simplify, the zero proof, both derivatives and
//! evaluation.
//!
//! `cargo run --release -p tethys-derive --example fuzz_exprs -- COUNT [FIRST_SEED] [DEPTH] [LIMIT_MS]`
//!
//! It stops at the first failure and prints its seed; an input slower than
//! `LIMIT_MS` (1000 by default) is a failure too: it is wall time, so on a
//! loaded machine give it room. An expression that is not proved equal to
//! its own simplification is an incompleteness of the zero proof, not a
//! wrong result: those are counted and their seeds printed, and do not
//! stop the run. A panic or a stack overflow aborts the
//! process, which is a failure of its own. Time is measured for the report
//! only: whether an input passes never depends on it.

use std::time::{Duration, Instant};
use tethys_derive::generate;

fn arg(i: usize, default: u64) -> u64 {
    std::env::args()
        .nth(i)
        .map_or(default, |s| s.replace('_', "").parse().unwrap_or(default))
}

fn main() -> std::process::ExitCode {
    let count = arg(1, 100_000);
    let first = arg(2, 0);
    let depth = u32::try_from(arg(3, 5)).unwrap_or(5);
    let limit = Duration::from_millis(arg(4, 1000));
    let start = Instant::now();
    let mut slowest = (Duration::ZERO, first);
    let mut incomplete = Vec::new();
    for seed in first..first + count {
        let t = Instant::now();
        let r = generate::one(seed, depth);
        let dt = t.elapsed();
        if dt > slowest.0 {
            slowest = (dt, seed);
        }
        match r {
            Err(f) if f.incomplete => incomplete.push(seed),
            Err(f) => {
                eprintln!("seed {seed} (depth {depth}): {f}");
                return std::process::ExitCode::FAILURE;
            }
            Ok(()) => {}
        }
        if dt > limit {
            let e = generate::show(seed, depth);
            eprintln!("seed {seed} (depth {depth}) took {dt:?}, over {limit:?}: {e}");
            return std::process::ExitCode::FAILURE;
        }
        let done = seed - first + 1;
        if done.is_multiple_of(100_000) {
            eprintln!("{done} expressions in {:.1?}", start.elapsed());
        }
    }
    println!(
        "{count} expressions (seeds {first}..{}, depth {depth}) in {:.1?}: no failure; slowest {:.1?} (seed {}); {} not proved equal to their simplification{}",
        first + count,
        start.elapsed(),
        slowest.0,
        slowest.1,
        incomplete.len(),
        if incomplete.is_empty() {
            String::new()
        } else {
            format!(" (seeds {:?})", &incomplete[..incomplete.len().min(20)])
        }
    );
    std::process::ExitCode::SUCCESS
}
