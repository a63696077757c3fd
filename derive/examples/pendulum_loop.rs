//! Derives the n-link pendulum many times in one process, for profilers:
//! `pendulum_loop N unit|symbolic RUNS`.
#[path = "../benches/common/mod.rs"]
mod common;

use common::{Masses, derive};
use tethys_derive::Ctx;

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(4);
    let masses = match args.next().as_deref() {
        Some("symbolic") => Masses::Symbolic,
        _ => Masses::Unit,
    };
    let runs: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(20);
    let t0 = std::time::Instant::now();
    for _ in 0..runs {
        let mut ctx = Ctx::new();
        std::hint::black_box(derive(&mut ctx, n, masses));
    }
    let ms = t0.elapsed().as_secs_f64() * 1e3 / runs as f64;
    println!(
        "n = {n}, {} masses: {ms:.3} ms a derivation",
        masses.label()
    );
}
