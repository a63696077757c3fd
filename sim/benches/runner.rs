//! The generic runner against the direct path, side by side.
//!
//! `cargo bench -p tethys-sim --bench runner`:
//! - `tape/*`: one evaluation of the inputs of (1.8) from the compiled tape and
//!   from the same expressions written in Rust (the floor: within 2×);
//! - `paper_20_orbits/*`: the paper's 20-orbit case (crawler deployment, linear
//!   law, `model/cases/tss_crawler_20_orbits.toml`) integrated by `runner::run`
//!   (`cargo xtask run`'s path: the case file's inputs compiled by `cargo xtask
//!   derive`), by the runner with the same G̃ interpreted (a case outside
//!   `model/cases/`), by the registry's entry with G̃ in Rust behind its `dyn`
//!   boundary, and by the emitted system called directly; each samples 1001
//!   rows and evaluates the Jacobi integral at each (the floor: the runner at
//!   most 5 % over the direct path);
//!   `TETHYS_INTERLEAVED=200 cargo bench … --bench runner` runs the tape
//!   pairs (20× as many rounds), the compilation of the inputs alone and the
//!   paths in turn instead, for a comparison under one load, and
//!   `TETHYS_ONLY=direct:20` runs one path alone (for callgrind);
//! - `sweep/*`: a 32-case sweep of the double pendulum on all cores, from
//!   which the README gives cases per second per core.

use criterion::{Criterion, criterion_group};
use std::hint::black_box;
use std::time::Duration;
use tethys_generated::emitted::tss::{jacobi, libration};
use tethys_generated::runtime::{Dop853, Options};
use tethys_sim::{case_file, runner, sweep};

/// k of the linear law p̃ = 1 + k ν of the crawler deployment over 20 orbits.
fn k_linear() -> f64 {
    use tethys_sim::cases::{Case, LawName, Mode, SchemeName};
    Case::new(
        SchemeName::Crawler,
        Mode::Deployment,
        LawName::Lin,
        None,
        20.0,
    )
    .expect("the paper's case")
    .profile
    .law()
    .g0()
}

/// The paper's case as a case file, with G̃ as written.
fn paper_case(g: &str) -> runner::Case {
    let src = format!(
        r#"model = "tss"
system = "libration"
span = [0, "40 π"]
[parameters]
e = 0
[initial]
"θ" = 0
"θ′" = 0
"φ" = 0.1
"φ′" = 0
[inputs]
"G̃" = "{g}"
"Q̃_θ" = "0"
"Q̃_φ" = "0"
[output]
samples = 1001
"#
    );
    let s = case_file::parse(&src, "bench.toml").expect("the case parses");
    runner::resolve(&s).expect("the case resolves")
}

fn linear_g(k: f64) -> String {
    format!("({k:?})/(1 + ({k:?}) ν)")
}

/// G̃ written in Rust.
type RustLaw = Box<dyn Fn(f64) -> f64>;

/// The inputs of the `tape/*` benchmarks: a name, G̃ as a case file writes
/// it, and the same written in Rust.
fn laws() -> Vec<(&'static str, String, RustLaw)> {
    let k = k_linear();
    vec![
        (
            "linear_law",
            linear_g(k),
            Box::new(move |nu: f64| k / (1.0 + k * nu)),
        ),
        (
            "trigonometric",
            "0.01 sin(ν) + 0.002 cos(3 ν) exp(−ν/40)".to_owned(),
            Box::new(|nu: f64| 0.01 * nu.sin() + 0.002 * (3.0 * nu).cos() * (-nu / 40.0).exp()),
        ),
    ]
}

/// The points at which each `tape/*` benchmark evaluates its inputs.
fn points() -> Vec<f64> {
    (0..1000).map(|i| f64::from(i) * 0.125).collect()
}

/// All inputs from the tape at each point.
fn tape_x1000(tape: &tethys_sim::tape::Tape, nus: &[f64]) {
    let mut out = [0.0; 3];
    for &nu in nus {
        tape.eval_into(black_box(nu), &mut out);
        black_box(&out);
    }
}

/// The same inputs written in Rust at each point.
fn rust_x1000(rust: &dyn Fn(f64) -> f64, nus: &[f64]) {
    let mut out = [0.0; 3];
    for &nu in nus {
        out[0] = rust(black_box(nu));
        out[1] = 0.0;
        out[2] = 0.0;
        black_box(&out);
    }
}

fn tape(c: &mut Criterion) {
    let nus = points();
    let mut g = c.benchmark_group("tape");
    for (name, expr, rust) in laws() {
        let tape = runner::compile_inputs(&paper_case(&expr)).expect("the inputs compile");
        g.bench_function(format!("{name}/tape_x1000"), |b| {
            b.iter(|| tape_x1000(&tape, &nus))
        });
        g.bench_function(format!("{name}/rust_x1000"), |b| {
            b.iter(|| rust_x1000(&*rust, &nus))
        });
    }
    g.finish();
}

/// `runner::run` on a case: the number of values in its rows.
fn rows(case: &runner::Case) -> usize {
    runner::run(case).expect("the run succeeds").run.rows.len()
}

/// The ways to run the paper's 20-orbit case, each returning its rows.
struct Paths {
    k: f64,
    /// The case file, whose inputs `cargo xtask derive` compiled.
    case: runner::Case,
    /// The same case with G̃ written `k/(1 + k ν)`, which no case file
    /// gives, so that the runner interprets it.
    interpreted: runner::Case,
}

/// The case file of the paper's 20-orbit case.
const CASE_FILE: &str = "model/cases/tss_crawler_20_orbits.toml";

impl Paths {
    fn new() -> Self {
        let k = k_linear();
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join(CASE_FILE);
        let s = case_file::read(&path, CASE_FILE).expect("the case file parses");
        let case = runner::resolve(&s).expect("the case resolves");
        let g = &s.inputs["G̃"].value;
        assert_eq!(
            *g,
            case_file::Value::Text(linear_g(k)),
            "{CASE_FILE} gives the paper's k"
        );
        assert!(
            runner::compiled(&case).is_some(),
            "{CASE_FILE}'s inputs are compiled: run `cargo xtask derive`"
        );
        let interpreted = paper_case(&format!("{k:?}/(1 + {k:?} ν)"));
        assert!(runner::compiled(&interpreted).is_none());
        Self {
            k,
            case,
            interpreted,
        }
    }

    /// `cargo xtask run`'s path on the case file: its inputs compiled.
    fn runner(&self) -> usize {
        rows(&self.case)
    }

    /// `cargo xtask run`'s path on a case whose inputs no case file gives:
    /// compiled into closures, then integrated.
    fn runner_tape(&self) -> usize {
        rows(&self.interpreted)
    }

    /// The same with the inputs compiled beforehand, as a sweep over initial
    /// states runs each of its cases.
    fn runner_integration(&self, inputs: &runner::Inputs) -> usize {
        runner::integrate(&self.interpreted, inputs)
            .expect("the run succeeds")
            .run
            .rows
            .len()
    }

    /// `simulate`'s path: the registry, inputs written in Rust.
    fn registry(&self) -> usize {
        let case = &self.case;
        let request = tethys_generated::dynamic::Request {
            params: &case.params,
            x0: &case.x0,
            span: case.span,
            options: case.options,
            samples: case.samples,
            monitors: true,
        };
        let k = self.k;
        let rust = move |nu: f64, out: &mut [f64]| {
            // The registry's order: G̃, Q̃_φ, Q̃_θ.
            out[0] = k / (1.0 + k * nu);
            out[1] = 0.0;
            out[2] = 0.0;
        };
        (case.entry.run)(&request, &rust)
            .expect("the run succeeds")
            .rows
            .len()
    }

    /// The emitted system called directly, sampled and monitored the same way.
    fn direct(&self) -> usize {
        let (case, k) = (&self.case, self.k);
        let mut sys = libration::System {
            params: libration::Params { e: 0.0 },
            inputs: |nu: f64| libration::InputValues {
                g_tilde: k / (1.0 + k * nu),
                ..Default::default()
            },
        };
        let options = Options {
            dense: true,
            ..case.options
        };
        let x0 = [case.x0[0], case.x0[1], case.x0[2], case.x0[3]];
        let sol = Dop853::new(options)
            .integrate(&mut sys, case.span.0, case.span.1, x0.into())
            .expect("the run succeeds");
        let mut rows = Vec::with_capacity(6 * case.samples);
        for (nu, x) in sol.sample_uniform(case.samples).expect("dense output") {
            rows.push(nu);
            rows.extend_from_slice(x.as_slice());
            rows.push(jacobi::eval(
                nu,
                &x,
                &jacobi::Params {},
                &jacobi::InputValues {},
            ));
        }
        black_box(rows).len()
    }
}

fn paper_20_orbits(c: &mut Criterion) {
    let paths = Paths::new();
    let mut g = c.benchmark_group("paper_20_orbits");
    g.sample_size(30);
    g.measurement_time(Duration::from_secs(8));
    g.bench_function("runner", |b| b.iter(|| black_box(paths.runner())));
    g.bench_function("runner_tape", |b| b.iter(|| black_box(paths.runner_tape())));
    let tape = runner::prepare(&paths.interpreted).expect("the inputs compile");
    g.bench_function("runner_tape_integration_only", |b| {
        b.iter(|| black_box(paths.runner_integration(&tape)))
    });
    g.bench_function("registry_rust_inputs", |b| {
        b.iter(|| black_box(paths.registry()))
    });
    g.bench_function("direct", |b| b.iter(|| black_box(paths.direct())));
    g.finish();
}

/// On a shared machine the load changes between criterion's groups, so with
/// `TETHYS_INTERLEAVED=N` each tape and its Rust run in turn 20·N times, and
/// the paths N times, and the median and minimum of each are printed against
/// the last of its group: side by side under the same load.
fn interleaved(rounds: usize) {
    let nus = points();
    for (name, expr, rust) in laws() {
        let tape = runner::compile_inputs(&paper_case(&expr)).expect("the inputs compile");
        let runs: [(&str, &dyn Fn() -> usize); 2] = [
            ("tape_x1000", &|| {
                tape_x1000(&tape, &nus);
                0
            }),
            ("rust_x1000", &|| {
                rust_x1000(&*rust, &nus);
                0
            }),
        ];
        report(&format!("tape/{name}"), &in_turn(&runs, rounds * 20));
    }
    let paths = Paths::new();
    let tape = runner::prepare(&paths.interpreted).expect("the inputs compile");
    let runs: [(&str, &dyn Fn() -> usize); 6] = [
        ("compile_inputs_only", &|| {
            runner::compile_inputs(&paths.interpreted).map_or(0, |t| t.len())
        }),
        ("runner", &|| paths.runner()),
        ("runner_tape", &|| paths.runner_tape()),
        ("runner_tape_integration_only", &|| {
            paths.runner_integration(&tape)
        }),
        ("registry_rust_inputs", &|| paths.registry()),
        ("direct", &|| paths.direct()),
    ];
    report("paper_20_orbits", &in_turn(&runs, rounds));
}

/// Runs each of `runs` in turn `rounds` times; the times of each, sorted.
fn in_turn<'a>(runs: &[(&'a str, &dyn Fn() -> usize)], rounds: usize) -> Vec<(&'a str, Vec<f64>)> {
    let mut times = vec![Vec::with_capacity(rounds); runs.len()];
    for _ in 0..rounds {
        for (t, (_, f)) in times.iter_mut().zip(runs) {
            let start = std::time::Instant::now();
            black_box(f());
            t.push(start.elapsed().as_secs_f64());
        }
    }
    for t in &mut times {
        t.sort_by(f64::total_cmp);
    }
    runs.iter().map(|(n, _)| *n).zip(times).collect()
}

/// Prints the median and minimum of each, and each against the last.
fn report(group: &str, times: &[(&str, Vec<f64>)]) {
    let Some((_, base)) = times.last() else {
        return;
    };
    let (base_median, base_min) = (base[base.len() / 2], base[0]);
    for (name, t) in times {
        let (m, min) = (t[t.len() / 2], t[0]);
        println!(
            "{group}/{name}: median {:.2} µs, min {:.2} µs; against the last: {:.3}× (median), {:.3}× (min)",
            m * 1e6,
            min * 1e6,
            m / base_median,
            min / base_min
        );
    }
}

fn sweep_throughput(c: &mut Criterion) {
    let src = r#"model = "double_pendulum"
system = "motion"
span = [0, 10]
[sweep]
"θ₁" = "0.1:1.6:32"
"#;
    let s = case_file::parse(src, "sweep.toml").expect("the case parses");
    let case = runner::resolve(&s).expect("the case resolves");
    let axes = sweep::axes(&s.sweep, &[]).expect("the axes parse");
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    g.bench_function("double_pendulum_32_cases", |b| {
        b.iter(|| black_box(sweep::run(&case, &axes, None).expect("the sweep runs")))
    });
    g.finish();
}

criterion_group!(benches, tape, paper_20_orbits, sweep_throughput);

/// With `TETHYS_ONLY=PATH:N` one path of the 20-orbit case runs N times and
/// nothing else, for an instruction count under callgrind, which sees past the
/// load of a shared machine.
fn only(spec: &str) -> Option<()> {
    let (name, n) = spec.split_once(':')?;
    let n: usize = n.parse().ok()?;
    let paths = Paths::new();
    let tape = runner::prepare(&paths.interpreted).expect("the inputs compile");
    let run: &dyn Fn() -> usize = match name {
        "compile_inputs_only" => {
            &|| runner::compile_inputs(&paths.interpreted).map_or(0, |t| t.len())
        }
        "runner" => &|| paths.runner(),
        "runner_tape" => &|| paths.runner_tape(),
        "runner_tape_integration_only" => &|| paths.runner_integration(&tape),
        "registry_rust_inputs" => &|| paths.registry(),
        "direct" => &|| paths.direct(),
        _ => return None,
    };
    for _ in 0..n {
        black_box(run());
    }
    Some(())
}

fn main() {
    if let Ok(spec) = std::env::var("TETHYS_ONLY") {
        if only(&spec).is_none() {
            eprintln!("TETHYS_ONLY: expected PATH:N with PATH one of the paper_20_orbits paths");
            std::process::exit(2);
        }
        return;
    }
    if let Some(n) = std::env::var("TETHYS_INTERLEAVED")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        interleaved(n);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
