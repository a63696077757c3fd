//! The whole derivation of the paper's model: forming the six Lagrange
//! equations, the reduction to (1.8), the linearisation to (2.1), the control
//! forces, the Jacobi integral and every proof (exact and at random points);
//! then every other model of `model/models/` the same way.

use criterion::{Criterion, criterion_group, criterion_main};

/// The allocator `cargo xtask derive` runs the derivations with, so that the
/// bench times them as the project's own tool runs them (glibc's malloc and
/// free were a sixth of a derivation's instructions, about 12 % of its time).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
use std::hint::black_box;

fn derivation(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/tss.model");
    let src = std::fs::read_to_string(path).expect("the model file is readable");
    let d = tethys_model::run_source("tss.model", &src).expect("the model derives");
    // The time of each step, once, for the README's breakdown.
    for it in &d.items {
        if it.kind == "step" {
            eprintln!(
                "step {:<14} {:>8.3} ms",
                it.name,
                it.time.as_secs_f64() * 1e3
            );
        }
    }
    for p in &d.proofs {
        eprintln!(
            "prove {:<13} {:>8.3} ms",
            p.name,
            p.time.as_secs_f64() * 1e3
        );
    }
    c.bench_function("tss_derivation", |b| {
        b.iter(|| {
            tethys_model::run_source("tss.model", black_box(&src)).expect("the model derives")
        })
    });
    // The variants, each derived whole in the same run, for the README.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let models = tethys_model::model_paths(&root).expect("the model directory lists");
    for m in models.iter().filter(|m| !m.ends_with("/tss.model")) {
        let path = root.join(m);
        let src = std::fs::read_to_string(&path).expect("the model file is readable");
        let name = m.rsplit('/').next().unwrap_or(m);
        c.bench_function(&format!("derivation_{name}"), |b| {
            b.iter(|| tethys_model::run_source(name, black_box(&src)).expect("the model derives"))
        });
    }
}

criterion_group!(benches, derivation);
criterion_main!(benches);
