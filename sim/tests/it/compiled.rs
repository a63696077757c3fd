//! The inputs of the case files that `cargo xtask derive` compiled: found by
//! the runner for the case files themselves, equal to the same inputs
//! interpreted, and let go as soon as an input's text changes.

use std::path::{Path, PathBuf};
use tethys_generated::cases::CASES;
use tethys_sim::{case_file, runner};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The case a compiled case was made from, resolved as `cargo xtask run` does.
fn resolved(source: &str) -> runner::Case {
    let s = case_file::read(&root().join(source), source).expect("the case file parses");
    runner::resolve(&s).expect("the case file resolves")
}

/// The largest difference of two runs' rows, relative to each value's size
/// (at least 1).
fn worst(a: &runner::Outcome, b: &runner::Outcome) -> f64 {
    assert_eq!(a.run.rows.len(), b.run.rows.len());
    a.run
        .rows
        .iter()
        .zip(&b.run.rows)
        .map(|(x, y)| (x - y).abs() / x.abs().max(1.0))
        .fold(0.0, f64::max)
}

#[test]
fn every_compiled_case_agrees_with_its_inputs_interpreted() {
    assert!(!CASES.is_empty(), "model/cases has a case with inputs");
    for c in CASES {
        let case = resolved(c.source);
        // The keys `cargo xtask derive` wrote are the runner's for this file.
        let found = runner::compiled(&case).expect("the case file finds its compiled inputs");
        assert_eq!(found.source, c.source);
        let tape = runner::compile_inputs(&case).expect("the inputs compile");
        let n = case.entry.inputs.len();
        let (mut a, mut b) = (vec![f64::NAN; n], vec![f64::NAN; n]);
        let (t0, t1) = case.span;
        for i in 0..=1000 {
            let t = t0 + (t1 - t0) * f64::from(i) / 1000.0;
            (c.eval)(t, &case.params, &mut a);
            tape.eval_into(t, &mut b);
            for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                assert!(
                    (x - y).abs() <= 4.0 * f64::EPSILON * x.abs().max(y.abs()),
                    "{}: input {} at {t}: compiled {x:e}, interpreted {y:e}",
                    c.source,
                    case.entry.inputs[k].name
                );
            }
        }
        let compiled = runner::integrate(&case, &runner::Inputs::Compiled(found)).unwrap();
        let interpreted = runner::integrate(&case, &runner::Inputs::Tape(tape)).unwrap();
        assert_eq!(compiled.compiled, Some(c.source));
        assert_eq!(interpreted.compiled, None);
        let d = worst(&compiled, &interpreted);
        assert!(d <= 1e-9, "{}: the runs differ by {d:e}", c.source);
        // `run` takes the compiled inputs by itself.
        assert_eq!(runner::run(&case).unwrap().compiled, Some(c.source));
    }
}

#[test]
fn other_parameters_keep_the_compiled_inputs_and_other_inputs_do_not() {
    let source = "model/cases/tss_crawler_20_orbits.toml";
    let text = std::fs::read_to_string(root().join(source)).unwrap();
    let base = resolved(source);
    let c = runner::compiled(&base).expect("compiled");
    // Another eccentricity and start: the same inputs, read at run time.
    let edited = text
        .replace("e = 0\n", "e = 0.05\n")
        .replace("\"φ\" = 0.1", "\"φ\" = 0.2");
    assert_ne!(edited, text);
    let s = case_file::parse(&edited, "edited.toml").unwrap();
    let case = runner::resolve(&s).unwrap();
    assert_eq!(case.params, [0.05]);
    assert_eq!(runner::compiled(&case).map(|c| c.source), Some(c.source));
    let compiled = runner::run(&case).unwrap();
    let tape = runner::compile_inputs(&case).unwrap();
    let interpreted = runner::integrate(&case, &runner::Inputs::Tape(tape)).unwrap();
    let d = worst(&compiled, &interpreted);
    assert!(d <= 1e-9, "the runs at e = 0.05 differ by {d:e}");
    // Another G̃: interpreted, and it is the new G̃ that runs.
    let other = text.replace("(1 + (0.030638991642300224) ν)", "(1 + (0.03) ν)");
    assert_ne!(other, text);
    let s = case_file::parse(&other, "other.toml").unwrap();
    let case = runner::resolve(&s).unwrap();
    assert!(runner::compiled(&case).is_none());
    let o = runner::run(&case).unwrap();
    assert_eq!(o.compiled, None);
    assert!(worst(&o, &runner::run(&base).unwrap()) > 1e-6);
}

/// `tethys-sim run` on a case file of `model/cases/`: silent about its inputs
/// when they ran compiled, a note on standard error when the file's inputs
/// changed since `cargo xtask derive` compiled them.
#[test]
fn a_case_file_edited_since_derive_runs_interpreted_with_a_note() {
    let source = "model/cases/tss_crawler_20_orbits.toml";
    let run = |dir: &Path, file: &Path| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_tethys-sim"))
            .current_dir(dir)
            .arg("run")
            .arg(file)
            .output()
            .expect("tethys-sim runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (stdout, stderr) = run(&root(), Path::new(source));
    assert!(
        stdout.contains(&format!("inputs compiled from {source}")),
        "{stdout}"
    );
    assert!(!stderr.contains("note:"), "{stderr}");
    let s = crate::Scratch::new("stale-case");
    let dir = s.0.join("model/cases");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(root().join(source)).unwrap();
    let edited = text.replace("(1 + (0.030638991642300224) ν)", "(1 + (0.03) ν)");
    assert_ne!(edited, text);
    std::fs::write(dir.join("mine.toml"), edited).unwrap();
    let (stdout, stderr) = run(&s.0, Path::new("model/cases/mine.toml"));
    assert!(!stdout.contains("inputs compiled"), "{stdout}");
    assert!(
        stderr.contains("note: the inputs of model/cases/mine.toml ran interpreted: `cargo xtask derive` compiles them"),
        "{stderr}"
    );
}

/// A sweep over a parameter that the compiled inputs read shares them among
/// its cases, and each row is the run of its case alone.
#[test]
fn a_parameter_sweep_runs_the_compiled_inputs_with_each_cases_value() {
    let source = "model/cases/hoop_spin_up.toml";
    let text = std::fs::read_to_string(root().join(source)).unwrap();
    let swept = format!("{text}\n[sweep]\n\"R\" = \"0.25:1:4\"\n");
    let s = case_file::parse(&swept, "swept.toml").unwrap();
    let base = runner::resolve(&s).unwrap();
    assert!(runner::compiled(&base).is_some());
    let axes = tethys_sim::sweep::axes(&s.sweep, &[]).unwrap();
    let sweep = tethys_sim::sweep::run(&base, &axes, None).unwrap();
    assert_eq!((sweep.cases, sweep.failed), (4, 0));
    let r = base
        .entry
        .params
        .iter()
        .position(|v| v.name == "R")
        .unwrap();
    for (k, line) in sweep.csv.lines().skip(1).enumerate() {
        let mut case = base.clone();
        case.params[r] = 0.25 + 0.25 * k as f64;
        let o = runner::run(&case).unwrap();
        assert_eq!(o.compiled, Some(source));
        let last = o.run.rows().last().unwrap();
        // The row's rhs_evals, then the final state as the sweep prints it.
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[3], o.run.stats.rhs_evals.to_string(), "{line}");
        assert_eq!(cells[7], format!("{:?}", last[1]), "{line}");
    }
}
