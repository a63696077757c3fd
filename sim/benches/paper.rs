//! The whole `paper` report, computed and rendered in memory (no files written).
//!
//! `cargo bench -p tethys-sim --bench paper`. This is the work of `cargo xtask paper`
//! apart from the atomic writes and the progress lines.
//!
//! It runs twice. `paper/build` is wall time, criterion's default. `paper-cpu/build` is the CPU
//! time of this process, which is what #12's floor (100 ms) is stated in: on this shared
//! two-core machine the wall clock follows the other engineers' load, and the CPU time of a
//! single-threaded build does much less so (it still follows the host's speed and the caches
//! the neighbours share).

use cpu_time::ProcessTime;
use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;

/// The CPU time of this process (all its threads), from `CLOCK_PROCESS_CPUTIME_ID`.
struct CpuTime;

impl Measurement for CpuTime {
    type Intermediate = ProcessTime;
    type Value = Duration;

    fn start(&self) -> ProcessTime {
        ProcessTime::now()
    }
    fn end(&self, start: ProcessTime) -> Duration {
        start.elapsed()
    }
    fn add(&self, a: &Duration, b: &Duration) -> Duration {
        *a + *b
    }
    fn zero(&self) -> Duration {
        Duration::ZERO
    }
    fn to_f64(&self, value: &Duration) -> f64 {
        value.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &CpuFormatter
    }
}

/// Prints nanoseconds of CPU time in the unit that suits their size, like criterion's own
/// formatter (which is private), with "cpu" after the unit so that no one reads it as wall time.
struct CpuFormatter;

impl CpuFormatter {
    /// The factor from nanoseconds and the unit for a typical value of `ns`.
    fn unit(ns: f64) -> (f64, &'static str) {
        if ns < 1e3 {
            (1.0, "ns cpu")
        } else if ns < 1e6 {
            (1e-3, "µs cpu")
        } else if ns < 1e9 {
            (1e-6, "ms cpu")
        } else {
            (1e-9, "s cpu")
        }
    }
}

impl ValueFormatter for CpuFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = Self::unit(typical);
        values.iter_mut().for_each(|v| *v *= factor);
        unit
    }
    fn scale_throughputs(
        &self,
        _: f64,
        throughput: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        // Throughput per CPU second; the paper bench declares none, so this only keeps the
        // trait whole.
        let n = match *throughput {
            Throughput::Bytes(n) | Throughput::BytesDecimal(n) | Throughput::Elements(n) => {
                n as f64
            }
        };
        values.iter_mut().for_each(|v| *v = n * 1e9 / *v);
        "per cpu s"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

fn paper<M: Measurement>(c: &mut Criterion<M>, group: &str) {
    let mut g = c.benchmark_group(group);
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(10));
    g.bench_function("build", |b| {
        b.iter(|| black_box(tethys_sim::paper::build(false).expect("the report builds")))
    });
    g.finish();
}

fn wall(c: &mut Criterion) {
    paper(c, "paper");
}

fn cpu(c: &mut Criterion<CpuTime>) {
    paper(c, "paper-cpu");
}

criterion_group!(benches, wall);
criterion_group! {
    name = cpu_benches;
    config = Criterion::default().with_measurement(CpuTime);
    targets = cpu
}
criterion_main!(benches, cpu_benches);
