//! The structure-aware fuzz driver on the stable toolchain: generates
//! expressions from consecutive seeds (`tethys_derive::generate`) and runs
//! each through print, parse, simplify, the zero proof, both derivatives and
//! evaluation.
//!
//! `cargo run --release -p tethys-derive --example fuzz_exprs -- COUNT [FIRST_SEED] [DEPTH] [LIMIT_MS]`
//!
//! It stops at the first failure and prints its seed; an input that takes
//! more than `LIMIT_MS` (1000 by default) is a failure too. Where the
//! process's CPU time can be read (`/proc/self/stat`, Linux, in ticks of
//! 10 ms), that is what counts, so that a machine shared with other work
//! does not fail an input for the time it spent waiting; elsewhere it is
//! wall time. The report gives the slowest input by both. An expression that is not proved equal to
//! its own simplification is an incompleteness of the zero proof, not a
//! wrong result: those are counted and their seeds printed, and do not
//! stop the run. A panic or a stack overflow aborts the
//! process, which is a failure of its own. Time is measured for the report
//! only: whether an input passes never depends on it.

use std::time::{Duration, Instant};
use tethys_derive::generate;

/// The CPU time (user and system) this process has spent, from
/// `/proc/self/stat`; `None` where there is no such file.
fn cpu_time() -> Option<Duration> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command name, which is in parentheses and may
    // hold spaces: the state is the first, utime and stime the 12th and 13th.
    let rest = stat.get(stat.rfind(')')? + 2..)?;
    let fields: Vec<&str> = rest.split(' ').collect();
    let tick = |i: usize| fields.get(i)?.parse::<u64>().ok();
    // Linux reports these in units of USER_HZ, which is 100.
    Some(Duration::from_millis(10 * (tick(11)? + tick(12)?)))
}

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
    let mut slowest_cpu = (Duration::ZERO, first);
    let mut incomplete = Vec::new();
    for seed in first..first + count {
        let (t, cpu) = (Instant::now(), cpu_time());
        let r = generate::one(seed, depth);
        let dt = t.elapsed();
        let dcpu = cpu.zip(cpu_time()).map(|(a, b)| b.saturating_sub(a));
        if dt > slowest.0 {
            slowest = (dt, seed);
        }
        if let Some(c) = dcpu
            && c > slowest_cpu.0
        {
            slowest_cpu = (c, seed);
        }
        match r {
            Err(f) if f.incomplete => incomplete.push(seed),
            Err(f) => {
                eprintln!("seed {seed} (depth {depth}): {f}");
                return std::process::ExitCode::FAILURE;
            }
            Ok(()) => {}
        }
        let counted = dcpu.unwrap_or(dt);
        if counted > limit {
            let e = generate::show(seed, depth);
            let kind = if dcpu.is_some() { "CPU" } else { "wall" };
            eprintln!(
                "seed {seed} (depth {depth}) took {counted:?} of {kind} time ({dt:?} wall), over {limit:?}: {e}"
            );
            return std::process::ExitCode::FAILURE;
        }
        let done = seed - first + 1;
        if done.is_multiple_of(100_000) {
            eprintln!("{done} expressions in {:.1?}", start.elapsed());
        }
    }
    println!(
        "{count} expressions (seeds {first}..{}, depth {depth}) in {:.1?}: no failure; slowest {:.1?} of wall time (seed {}), {}; {} not proved equal to their simplification{}",
        first + count,
        start.elapsed(),
        slowest.0,
        slowest.1,
        if cpu_time().is_some() {
            format!("{:.2?} of CPU time (seed {})", slowest_cpu.0, slowest_cpu.1)
        } else {
            "CPU time not measured".to_owned()
        },
        incomplete.len(),
        if incomplete.is_empty() {
            String::new()
        } else {
            format!(" (seeds {:?})", &incomplete[..incomplete.len().min(20)])
        }
    );
    std::process::ExitCode::SUCCESS
}
