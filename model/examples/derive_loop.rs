//! Derives a model N times in one process, for profilers (callgrind, perf):
//! `derive_loop [MODEL] [N]`, by default the paper's model 20 times.

/// The allocator `cargo xtask derive` runs the derivations with, so that a
/// profile counts the engine as the project's own tool runs it (glibc's
/// malloc and free were a sixth of a derivation's instructions).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .unwrap_or_else(|| "model/models/tss.model".into());
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(20);
    let src = match std::fs::read_to_string(&path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {path}: {e}");
            std::process::exit(1);
        }
    };
    let t0 = std::time::Instant::now();
    for _ in 0..n {
        if let Err(e) = tethys_model::run_source(&path, &src) {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
    let dt = t0.elapsed().as_secs_f64() * 1e3 / n as f64;
    println!("{path}: {dt:.3} ms a derivation ({n} runs)");
}
