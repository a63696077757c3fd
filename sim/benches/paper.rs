//! The whole `paper` report, computed and rendered in memory (no files written).
//!
//! `cargo bench -p tethys-sim --bench paper`. This is the work of `cargo xtask paper`
//! apart from the atomic writes and the progress lines.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;

fn paper(c: &mut Criterion) {
    let mut g = c.benchmark_group("paper");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(10));
    g.bench_function("build", |b| {
        b.iter(|| black_box(tethys_sim::paper::build(false).expect("the report builds")))
    });
    g.finish();
}

criterion_group!(benches, paper);
criterion_main!(benches);
