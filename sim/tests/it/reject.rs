//! `tethys-sim simulate` as a process: every bad argument or inadmissible combination
//! exits non-zero with a clear message on stderr, never panics, and never leaves an
//! output file (neither a new one nor a half-written replacement of an old one).
//! `sim/REJECTED.md` lists the same inputs with their messages.

use crate::Scratch;
use std::path::Path;
use std::process::Command;

/// Runs `tethys-sim simulate <args>`, returning (exit code, stderr).
fn simulate(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tethys-sim"))
        .arg("simulate")
        .args(args)
        .output()
        .expect("tethys-sim runs");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    (out.status.code().unwrap_or(-1), stderr)
}

/// The base of every case: a valid scheme and mode, so that only the extra arguments are bad.
const BASE: [&str; 4] = ["--scheme", "crawler", "--mode", "deployment"];

/// (extra arguments, a fragment the message must contain).
const REJECTED: &[(&[&str], &str)] = &[
    // δ for a law: wrong sign, outside (2.7), not finite, or given for a law that fixes it.
    (
        &["--law", "hyp", "--delta", "-1e-4"],
        "outside the admissible range of (2.7) for the hyperbolic law",
    ),
    (
        &["--law", "hyp", "--delta", "1.0"],
        "outside the admissible range of (2.7) for the hyperbolic law: need 0 < δ < 3.2383",
    ),
    (
        &["--law", "hyp", "--delta", "3.238343188262968e-4"],
        "outside the admissible range of (2.7)",
    ),
    (
        &["--law", "sin", "--delta", "0.5"],
        "outside the admissible range of (2.7) for the sinusoidal law: need -1.1766",
    ),
    (
        &["--law", "sin", "--delta", "-1e-2"],
        "outside the admissible range of (2.7) for the sinusoidal law",
    ),
    (
        &["--law", "hyp", "--delta", "nan"],
        "--delta NaN is outside",
    ),
    (
        &["--law", "hyp", "--delta", "inf"],
        "--delta inf is outside",
    ),
    (
        &["--law", "exp", "--delta", "-1e-5"],
        "--delta only applies to the hyp and sin laws; the exp law fixes δ",
    ),
    (
        &["--law", "lin", "--delta", "0"],
        "--delta only applies to the hyp and sin laws; the lin law fixes δ",
    ),
    // Orbits.
    (
        &["--law", "lin", "--orbits", "0"],
        "--orbits must be a finite number > 0, got 0",
    ),
    (
        &["--law", "lin", "--orbits", "-3"],
        "--orbits must be a finite number > 0, got -3",
    ),
    (
        &["--law", "lin", "--orbits", "nan"],
        "--orbits must be a finite number > 0, got NaN",
    ),
    (
        &["--law", "lin", "--orbits", "inf"],
        "--orbits must be a finite number > 0, got inf",
    ),
    // Samples and steps.
    (
        &["--law", "lin", "--samples", "0"],
        "--samples must be at least 2 (both end points), got 0",
    ),
    (
        &["--law", "lin", "--samples", "1"],
        "--samples must be at least 2 (both end points), got 1",
    ),
    (
        &["--law", "lin", "--samples", "100000000"],
        "--samples must be at most 1000000, got 100000000",
    ),
    (
        &["--law", "lin", "--samples", "-5"],
        "invalid value '-5' for '--samples <SAMPLES>'",
    ),
    (
        &["--law", "lin", "--max-steps", "0"],
        "--max-steps must be at least 1, got 0",
    ),
    // Eccentricity.
    (
        &["--law", "lin", "--e", "1.0"],
        "--e must satisfy 0 ≤ e < 1, got 1",
    ),
    (
        &["--law", "lin", "--e", "-0.1"],
        "--e must satisfy 0 ≤ e < 1, got -0.1",
    ),
    (
        &["--law", "lin", "--e", "nan"],
        "--e must satisfy 0 ≤ e < 1, got NaN",
    ),
    // Tolerance.
    (
        &["--law", "lin", "--rtol", "0"],
        "--rtol must be a number with 0 < rtol < 1, got 0",
    ),
    (
        &["--law", "lin", "--rtol", "-1e-8"],
        "--rtol must be a number with 0 < rtol < 1",
    ),
    (
        &["--law", "lin", "--rtol", "1"],
        "--rtol must be a number with 0 < rtol < 1, got 1",
    ),
    (
        &["--law", "lin", "--rtol", "nan"],
        "--rtol must be a number with 0 < rtol < 1, got NaN",
    ),
    (
        &["--law", "lin", "--rtol", "1e-17"],
        "--rtol must be at least 10·ε",
    ),
    // The initial state.
    (
        &["--law", "lin", "--theta0", "nan"],
        "--theta0 must be finite, got NaN",
    ),
    (
        &["--law", "lin", "--theta0", "inf"],
        "--theta0 must be finite, got inf",
    ),
    (
        &["--law", "lin", "--dtheta0", "-inf"],
        "--dtheta0 must be finite, got -inf",
    ),
    (
        &["--law", "lin", "--phi0", "nan"],
        "--phi0 must be finite, got NaN",
    ),
    (
        &["--law", "lin", "--dphi0", "nan"],
        "--dphi0 must be finite, got NaN",
    ),
    (
        &["--law", "lin", "--phi0", "2.0"],
        "--phi0 must satisfy |φ0| < π/2",
    ),
    (
        &["--law", "lin", "--phi0", "-1.5707963267948966"],
        "--phi0 must satisfy |φ0| < π/2",
    ),
    // Names and syntax (clap, exit code 2).
    (
        &["--law", "cubic"],
        "invalid value 'cubic' for '--law <LAW>'",
    ),
    (
        &["--law", "lin", "--orbits", "abc"],
        "invalid value 'abc' for '--orbits <ORBITS>'",
    ),
    (
        &["--law", "lin", "--bogus", "1"],
        "unexpected argument '--bogus' found",
    ),
];

#[test]
fn every_bad_argument_is_a_clear_error_without_output() {
    let dir = Scratch::new("args");
    let out = dir.0.join("run.csv");
    let out = out.to_str().unwrap();
    for (extra, fragment) in REJECTED {
        let mut args: Vec<&str> = BASE.to_vec();
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out]);
        let (code, err) = simulate(&args);
        assert!(
            code == 1 || code == 2,
            "{extra:?}: exit code {code}, stderr {err}"
        );
        assert!(!err.contains("panicked"), "{extra:?} panicked: {err}");
        assert!(
            err.contains(fragment),
            "{extra:?}: expected {fragment:?} in {err:?}"
        );
        assert!(err.starts_with("error: "), "{extra:?}: {err}");
        assert!(
            dir.entries().is_empty(),
            "{extra:?} left {:?}",
            dir.entries()
        );
    }
    // The base with good values is accepted, so the errors above come from the values.
    let mut ok: Vec<&str> = BASE.to_vec();
    ok.extend_from_slice(&[
        "--law", "sin", "--delta", "-5e-5", "--orbits", "1", "--out", out,
    ]);
    let (code, err) = simulate(&ok);
    assert_eq!(code, 0, "{err}");
    assert_eq!(dir.entries(), ["run.csv"]);
}

#[test]
fn bad_output_paths_are_rejected_before_integrating() {
    let dir = Scratch::new("paths");
    let missing = dir.0.join("missing").join("run.csv");
    let file = dir.0.join("file");
    std::fs::write(&file, "x").unwrap();
    let under_file = file.join("run.csv");
    let cases: [(&Path, &str); 3] = [
        (&missing, "the directory"),
        (&dir.0, "is a directory, expected a file name"),
        (&under_file, "is not a directory"),
    ];
    for (path, fragment) in cases {
        let p = path.to_str().unwrap();
        let mut args: Vec<&str> = BASE.to_vec();
        args.extend_from_slice(&["--law", "lin", "--out", p]);
        let (code, err) = simulate(&args);
        assert_eq!(code, 1, "{p}: {err}");
        assert!(err.contains(fragment) && err.contains(p), "{p}: {err}");
    }
    // Nothing is created on the way: the missing directory stays missing.
    assert!(!missing.parent().unwrap().exists());
    assert_eq!(dir.entries(), ["file"]);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}

/// Output paths that only the file system would refuse are refused before integrating
/// too: a trailing `/`, a name over 255 bytes, a link to nothing, too many steps for memory.
#[test]
fn output_paths_and_limits_are_checked_before_integrating() {
    let dir = Scratch::new("early");
    let slash = format!("{}/run.csv/", dir.0.display());
    let long = dir.0.join("x".repeat(256));
    let dangling = dir.0.join("link.csv");
    std::os::unix::fs::symlink(dir.0.join("nowhere/run.csv"), &dangling).unwrap();
    let cases: [(Vec<&str>, String); 4] = [
        (vec!["--out", &slash], format!("--out {slash}: ends with `/`, expected a file name")),
        (
            vec!["--out", long.to_str().unwrap()],
            "the file name is 256 bytes long, expected at most 255".into(),
        ),
        (
            vec!["--out", dangling.to_str().unwrap()],
            "nowhere/run.csv, which does not exist; expected a link to a file".into(),
        ),
        (
            vec!["--orbits", "1e9", "--max-steps", "20000000"],
            "--max-steps 20000000 could keep up to 9.7 GB of dense output in memory (288 bytes a step), expected at most 4000000 steps (1.2 GB)".into(),
        ),
    ];
    for (extra, fragment) in &cases {
        let mut args: Vec<&str> = BASE.to_vec();
        args.extend_from_slice(&["--law", "lin"]);
        args.extend_from_slice(extra);
        let started = std::time::Instant::now();
        let (code, err) = simulate(&args);
        assert_eq!(code, 1, "{extra:?}: {err}");
        assert!(err.contains(fragment.as_str()), "{extra:?}: {err}");
        // Checked first: no integration of 20 orbits (or 10⁹) ran before the error.
        assert!(
            started.elapsed() < std::time::Duration::from_secs(5),
            "{extra:?}"
        );
    }
    assert_eq!(dir.entries(), ["link.csv"]);
    // A name of 250 bytes is fine, with its temporary file.
    let ok = dir.0.join("y".repeat(250));
    let mut args: Vec<&str> = BASE.to_vec();
    args.extend_from_slice(&[
        "--law",
        "lin",
        "--orbits",
        "1",
        "--out",
        ok.to_str().unwrap(),
    ]);
    let (code, err) = simulate(&args);
    assert_eq!(code, 0, "{err}");
    assert_eq!(dir.entries(), ["link.csv".to_string(), "y".repeat(250)]);
}

/// A link to a file is followed: the file is replaced and the link stays a link.
#[test]
fn a_link_to_a_file_replaces_the_file_and_keeps_the_link() {
    let dir = Scratch::new("link");
    let file = dir.0.join("real.csv");
    std::fs::write(&file, "old\n").unwrap();
    let link = dir.0.join("link.csv");
    std::os::unix::fs::symlink("real.csv", &link).unwrap();
    let mut args: Vec<&str> = BASE.to_vec();
    args.extend_from_slice(&["--law", "lin", "--orbits", "1", "--samples", "3", "--out"]);
    args.push(link.to_str().unwrap());
    let (code, err) = simulate(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.starts_with("nu,theta"), "{text}");
    assert_eq!(text.lines().count(), 4);
    assert_eq!(dir.entries(), ["link.csv", "real.csv"]);
}

/// A FIFO (and, as root, a device node) is written through, never replaced by a file.
#[test]
fn non_regular_outputs_are_written_through() {
    use std::os::unix::fs::FileTypeExt;
    let dir = Scratch::new("fifo");
    let fifo = dir.0.join("pipe");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let mut args: Vec<&str> = BASE.to_vec();
    args.extend_from_slice(&["--law", "lin", "--orbits", "1", "--samples", "3", "--out"]);
    args.push(fifo.to_str().unwrap());
    let (code, err) = simulate(&args);
    assert_eq!(code, 0, "{err}");
    let read = reader.join().unwrap();
    assert!(
        read.starts_with("nu,theta") && read.lines().count() == 4,
        "{read}"
    );
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    assert_eq!(dir.entries(), ["pipe"]);
    // Copies of /dev/null and /dev/full in the scratch directory, where a regression
    // cannot harm the real ones; mknod needs root, so elsewhere only the FIFO is tried.
    let null = dir.0.join("null");
    let full = dir.0.join("full");
    let nodes = [(&null, "3"), (&full, "7")].iter().all(|(p, minor)| {
        Command::new("mknod")
            .arg(p)
            .args(["c", "1", minor])
            .status()
            .is_ok_and(|s| s.success())
    });
    if !nodes {
        eprintln!("mknod failed (not root): the device cases were not run");
        return;
    }
    let mut args: Vec<&str> = BASE.to_vec();
    args.extend_from_slice(&["--law", "lin", "--orbits", "1", "--out"]);
    let run = |out: &Path| {
        let mut a = args.clone();
        a.push(out.to_str().unwrap());
        simulate(&a)
    };
    let (code, err) = run(&null);
    assert_eq!(code, 0, "{err}");
    let (code, err) = run(&full);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    for p in [&null, &full] {
        assert!(
            std::fs::metadata(p).unwrap().file_type().is_char_device(),
            "{}",
            p.display()
        );
    }
    assert_eq!(dir.entries(), ["full", "null", "pipe"]);
}

/// An integration failure names ν and the last good state, exits 1, and writes nothing:
/// an existing output file keeps its old contents rather than a partial trajectory.
#[test]
fn integration_failures_name_nu_and_state_and_write_nothing() {
    let dir = Scratch::new("fail");
    let out = dir.0.join("run.csv");
    std::fs::write(&out, "previous run\n").unwrap();
    let o = out.to_str().unwrap();
    let cases: [(&[&str], &str); 3] = [
        (&["--max-steps", "10"], "step limit exceeded at ν = "),
        (&["--dtheta0", "1e200"], "non-finite state at ν = 0"),
        (
            &["--e", "0.999", "--max-steps", "20000"],
            "step limit exceeded at ν = ",
        ),
    ];
    for (extra, fragment) in cases {
        let mut args: Vec<&str> = BASE.to_vec();
        args.extend_from_slice(&["--law", "lin", "--out", o]);
        args.extend_from_slice(extra);
        let (code, err) = simulate(&args);
        assert_eq!(code, 1, "{extra:?}: {err}");
        assert!(!err.contains("panicked"), "{extra:?}: {err}");
        assert!(err.contains(fragment), "{extra:?}: {err}");
        assert!(
            err.contains(&format!("{o} was not written")),
            "{extra:?}: {err}"
        );
        assert!(
            err.contains("the last good state, at ν = ")
                && err.contains("θ = ")
                && err.contains("φ′ = "),
            "{extra:?}: {err}"
        );
        assert_eq!(
            std::fs::read_to_string(&out).unwrap(),
            "previous run\n",
            "{extra:?}"
        );
        assert_eq!(dir.entries(), ["run.csv"], "{extra:?}");
    }
}
