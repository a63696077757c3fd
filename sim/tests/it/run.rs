//! `tethys-sim run` (what `cargo xtask run` runs) as a process: the J₂ and drag
//! variants conserve or lose what they should, the paper's (1.8) through the
//! generic runner agrees with `simulate`, the double pendulum runs from its
//! defaults with its energy drift in the JSON summary, the spinning hoop runs
//! with its rate given on the command line, a charge in crossed fields
//! follows its cycloid, names typed in ASCII run as the model's own, and
//! every bad input of
//! issue #10 is a clear, located error with a non-zero exit and no output file.

use crate::Scratch;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `tethys-sim <cmd> <args>` in `dir`: (exit code, stdout, stderr).
fn sim(dir: &Path, cmd: &str, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tethys-sim"))
        .current_dir(dir)
        .arg(cmd)
        .args(args)
        .output()
        .expect("tethys-sim runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs `tethys-sim run` and requires success.
fn run_ok(dir: &Path, args: &[&str]) -> String {
    let (code, stdout, stderr) = sim(dir, "run", args);
    assert_eq!(code, 0, "run {args:?} failed: {stderr}");
    stdout
}

/// A CSV file: its header and its rows of numbers.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// One column of a CSV by the start of its header (`H`, `R [m]`).
fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = header
        .iter()
        .position(|h| h == name || h.starts_with(&format!("{name} [")))
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    rows.iter().map(|r| r[i]).collect()
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The standard gravitational parameter the TSS models declare, m³/s².
const F: f64 = 3.986004418e14;
/// The Earth's equatorial radius the J₂ and drag models declare, m.
const R_E: f64 = 6.378137e6;

/// A case file of the six-coordinate TSS in time, three orbits at R = 7000 km
/// with the tether at 20 km, fixed (S and L are constant inputs).
fn orbit_case(model: &str, nu_dot: f64, parameters: &str) -> String {
    format!(
        r#"model = "{model}"
system = "orbit_libration"
span = [0, 17500]

[parameters]
{parameters}

[initial]
R = 7e6
"Ṙ" = 0
"ν" = 0
"ν̇" = {nu_dot:?}
"θ" = 0
"θ̇" = 0
"φ" = 0.1
"φ̇" = 0

[inputs]
S = "20000"
L = "20000"
"#
    )
}

/// With J₂ and S, L fixed the Lagrangian does not depend on t, so its Jacobi
/// integral, here H = T + V, is conserved: on a circular orbit (ν̇ with the J₂
/// correction) over three orbits it stays within 1e-12 of its value, relative,
/// at rtol = 1e-10. The orbit stays circular to 100 m in 7000 km.
#[test]
fn j2_conserves_the_jacobi_integral_on_a_circular_orbit() {
    let s = Scratch::new("j2");
    let j2 = 1.08263e-3;
    let r: f64 = 7e6;
    let nu_dot = (F / r.powi(3) * (1.0 + 1.5 * j2 * (R_E / r).powi(2))).sqrt();
    s.write("j2.toml", &orbit_case("tss_j2", nu_dot, ""));
    let stdout = run_ok(&s.0, &["j2.toml", "--out", "j2.csv"]);
    assert!(stdout.contains("H: "), "{stdout}");
    let summary = read_json(&s.path("j2.json"));
    let h = &summary["monitors"]["H"];
    let rel = h["max_rel_drift"].as_f64().unwrap();
    assert!(rel < 1e-12, "H drifts by {rel:e}, relative: {h}");
    let (header, rows) = read_csv(&s.path("j2.csv"));
    let big_r = column(&header, &rows, "R");
    let spread = big_r.iter().map(|x| (x - r).abs()).fold(0.0, f64::max);
    assert!(spread < 100.0, "R moves by {spread} m off the circle");
    // The energy column agrees with the summary's drift.
    let hs = column(&header, &rows, "H");
    assert_eq!(hs[hs.len() - 1] - hs[0], h["drift"].as_f64().unwrap());
}

/// Drag on the sub-satellite takes energy away at every moment (the air
/// co-rotates, slower than the orbit): H decreases from each output row to the
/// next, by far more than the integration error of the J₂ run above.
#[test]
fn drag_takes_energy_away_monotonically() {
    let s = Scratch::new("drag");
    let nu_dot = (F / 7e6f64.powi(3)).sqrt();
    let params =
        "\"ρ₀\" = \"3e-7 kg/m³\"\nH_a = \"6e4 m\"\n\"ω_a\" = 7.292e-5\nC_D = 2.2\nA_D = \"10 m²\"";
    s.write("drag.toml", &orbit_case("tss_drag", nu_dot, params));
    run_ok(&s.0, &["drag.toml", "--out", "drag.csv"]);
    let (header, rows) = read_csv(&s.path("drag.csv"));
    let h = column(&header, &rows, "H");
    let steps: Vec<f64> = h.windows(2).map(|w| w[1] - w[0]).collect();
    let worst = steps.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // |H| ≈ 1.4e11 J: a rise of 1e-12 |H| would be integration noise.
    assert!(worst < -100.0, "H rises or stalls between rows: {worst} J");
    let summary = read_json(&s.path("drag.json"));
    assert!(summary["monitors"]["H"]["drift"].as_f64().unwrap() < -1e5);
}

/// The paper's (1.8) for the crawler deployment with the linear law, through
/// the generic runner with G̃ = k/(1 + k ν) written as an input expression,
/// agrees with `simulate` (the law's own closed form) to 1e-12 at every row.
#[test]
fn the_paper_1_8_through_run_agrees_with_simulate() {
    use tethys_sim::cases::{Case, LawName, Mode, SchemeName};
    let s = Scratch::new("paper");
    let case = Case::new(
        SchemeName::Crawler,
        Mode::Deployment,
        LawName::Lin,
        None,
        20.0,
    )
    .unwrap();
    // The linear law p̃ = 1 + k ν has G̃ = p̃′/p̃ = k/(1 + k ν), and G̃(0) = k.
    let k = case.profile.law().g0();
    let span = format!("0:{:?}", case.nu_f());
    let g = "G̃=k/(1 + k ν)".replace('k', &format!("({k:?})"));
    let (code, _, stderr) = sim(
        &s.0,
        "simulate",
        &[
            "--scheme",
            "crawler",
            "--mode",
            "deployment",
            "--law",
            "lin",
            "--out",
            "simulate.csv",
        ],
    );
    assert_eq!(code, 0, "{stderr}");
    let set = [
        "tss/libration",
        "--span",
        &span,
        "--set",
        &g,
        "--set",
        "Q̃_θ=0",
        "--set",
        "Q̃_φ=0",
        "--set",
        "e=0",
        "--set",
        "θ=0",
        "--set",
        "θ′=0",
        "--set",
        "φ=0.1",
        "--set",
        "φ′=0",
        "--out",
        "run.csv",
    ];
    // G̃ as `model/cases/tss_crawler_20_orbits.toml` writes it runs the
    // inputs `cargo xtask derive` compiled; written otherwise, interpreted.
    let stdout = run_ok(&s.0, &set);
    assert!(
        stdout.contains("inputs compiled from model/cases/tss_crawler_20_orbits.toml"),
        "{stdout}"
    );
    let g_other = format!("G̃={k:?}/(1 + {k:?} ν)");
    let mut interpreted = set.to_vec();
    interpreted[4] = &g_other;
    let last = interpreted.len() - 1;
    interpreted[last] = "interpreted.csv";
    let stdout = run_ok(&s.0, &interpreted);
    assert!(!stdout.contains("inputs compiled"), "{stdout}");
    let (_, a) = read_csv(&s.path("simulate.csv"));
    for out in ["run.csv", "interpreted.csv"] {
        let (_, b) = read_csv(&s.path(out));
        assert_eq!(a.len(), b.len());
        let mut worst: f64 = 0.0;
        for (x, y) in a.iter().zip(&b) {
            for j in 0..5 {
                worst = worst.max((x[j] - y[j]).abs());
            }
        }
        assert!(worst <= 1e-12, "{out} and simulate differ by {worst:e}");
    }
}

/// The double pendulum runs from the defaults its model declares; the JSON
/// summary reports the drift of its energy H, which is small.
#[test]
fn the_double_pendulum_runs_from_its_defaults() {
    let s = Scratch::new("pendulum");
    let stdout = run_ok(
        &s.0,
        &[
            "double_pendulum/motion",
            "--span",
            "0:20",
            "--out",
            "p.csv",
            "--plot",
            "p.svg",
        ],
    );
    assert!(stdout.contains("H: "), "{stdout}");
    assert_eq!(s.entries(), ["p.csv", "p.json", "p.svg"]);
    let summary = read_json(&s.path("p.json"));
    assert_eq!(summary["state"]["θ₁"]["initial"], 0.5);
    assert_eq!(summary["state"]["θ̇₁"]["unit"], "rad/s");
    let h = &summary["monitors"]["H"];
    assert_eq!(h["unit"], "J");
    // H(0) = −(m₁ + m₂) g l₁ cos 0.5 − m₂ g l₂ with the defaults.
    let h0 = -2.0 * 9.81 * 0.5f64.cos() - 9.81;
    assert!((h["initial"].as_f64().unwrap() - h0).abs() < 1e-12, "{h}");
    let rel = h["max_rel_drift"].as_f64().unwrap();
    assert!(rel > 0.0 && rel < 1e-9, "energy drift {rel:e}: {h}");
    let svg = std::fs::read_to_string(s.path("p.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("θ₁"), "{svg:.200}");
    // The energy's unit comes from the model's units, as the state's do.
    let (header, _) = read_csv(&s.path("p.csv"));
    assert!(header.iter().any(|h| h == "H [J]"), "{header:?}");
    assert!(header.iter().any(|h| h == "θ̇₁ [rad/s]"), "{header:?}");
}

/// A user without a Greek keyboard types a model's names in ASCII
/// (`theta_dot1`, `m2`, `theta1`): the run is the one the model's own
/// spelling gives, byte for byte, and a typo lists each name with its
/// spelling and the name it most likely meant.
#[test]
fn names_typed_in_ascii_run_as_the_models_own() {
    let s = Scratch::new("ascii");
    let greek = ["--set", "θ₁=1.2", "--set", "θ̇₂=0.3", "--set", "m₂=2 kg"];
    let ascii = [
        "--set",
        "theta1=1.2",
        "--set",
        "theta_dot2=0.3",
        "--set",
        "m2=2 kg",
    ];
    for (out, sets) in [("g.csv", greek), ("a.csv", ascii)] {
        let mut args = vec!["double_pendulum/motion", "--span", "0:2", "--out", out];
        args.extend(sets);
        args.extend(["--columns", "theta1,H"]);
        run_ok(&s.0, &args);
    }
    let g = std::fs::read(s.path("g.csv")).unwrap();
    assert_eq!(g, std::fs::read(s.path("a.csv")).unwrap());
    let (header, rows) = read_csv(&s.path("g.csv"));
    assert_eq!(column(&header, &rows, "θ₁")[0], 1.2);
    assert_eq!(column(&header, &rows, "θ̇₂")[0], 0.3);
    let (code, _, stderr) = sim(
        &s.0,
        "run",
        &["double_pendulum/motion", "--set", "theta_3=1"],
    );
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("θ̇₁ (theta_dot1)") && stderr.contains("m₂ (m2)"),
        "{stderr}"
    );
    // A `--sweep` in ASCII replaces the case file's axis of θ₁, as a
    // `--set` replaces its value, rather than making a grid of θ₁ by itself.
    let case = "model = \"double_pendulum\"\nsystem = \"motion\"\nspan = [0, 1]\n[sweep]\n\"θ₁\" = \"0.1:0.5:3\"\n";
    std::fs::write(s.path("sweep.toml"), case).unwrap();
    run_ok(
        &s.0,
        &[
            "sweep.toml",
            "--sweep",
            "theta1=0.1:0.9:5",
            "--out",
            "sw.csv",
        ],
    );
    let summary = std::fs::read_to_string(s.path("sw.csv")).unwrap();
    assert_eq!(summary.lines().count(), 1 + 5, "{summary}");
    // Two edits from `theta1`, the closest name: a likely slip.
    assert!(
        stderr.trim_end().ends_with("; did you mean θ₁ (theta1)?"),
        "{stderr}"
    );
}

/// The bead on a spinning hoop (`hoop.model`, written from scratch), its
/// rate ω(t) an input set on the command line. Spun at a constant ω above
/// √(g/R), a bead started at rest where cos θ₀ = g/(R ω²) stays there, and
/// one started elsewhere keeps its Jacobi integral h; spun up, ω = 7 + t/2,
/// it does not, since dh/dt = −m R² ω ω̇ sin²θ.
#[test]
fn the_spinning_hoop_runs_with_its_rate_as_an_input() {
    let s = Scratch::new("hoop");
    let hoop = |set: &[&str], out: &str| {
        let mut args = vec!["hoop/motion", "--span", "0:10", "--out", out];
        for v in set {
            args.extend(["--set", v]);
        }
        run_ok(&s.0, &args);
    };
    // The model's defaults: g = 9.81 m/s², R = 0.5 m.
    let theta0 = (9.81f64 / (0.5 * 7.0 * 7.0)).acos();
    hoop(&["ω=7", &format!("θ={theta0:?}")], "eq.csv");
    let (header, rows) = read_csv(&s.path("eq.csv"));
    let moved = column(&header, &rows, "θ")
        .iter()
        .map(|th| (th - theta0).abs())
        .fold(0.0, f64::max);
    assert!(moved < 1e-9, "the bead left its equilibrium by {moved:e}");

    let drift = |name: &str| {
        let summary = read_json(&s.path(name));
        let h = &summary["monitors"]["h"];
        assert_eq!(h["unit"], "J", "{h}");
        h["max_rel_drift"].as_f64().unwrap()
    };
    hoop(&["ω=7"], "constant.csv");
    let kept = drift("constant.json");
    assert!(kept < 1e-9, "h drifted by {kept:e} at constant ω");
    hoop(&["ω=7 + t/2"], "spun.csv");
    let lost = drift("spun.json");
    assert!(
        lost > 1e-2,
        "h drifted by only {lost:e} while the hoop spun up"
    );
}

/// A charge in crossed fields (`drift.model`), whose potential depends on
/// the velocities: from rest it follows the cycloid x = E/(B ω)(1 − cos ωt),
/// y = −E/B (t − sin(ωt)/ω) with ω = qB/m, drifting at E/B. A Lagrange step
/// that took the momentum from T alone would halve the magnetic force.
#[test]
fn a_charge_in_crossed_fields_drifts_on_its_cycloid() {
    let s = Scratch::new("drift");
    run_ok(
        &s.0,
        &[
            "drift/motion",
            "--set",
            "B=3 T",
            "--span",
            "0:20",
            "--out",
            "c.csv",
        ],
    );
    // The model's defaults but B: m = 1 kg, q = 1 C, E = 0.5 V/m.
    let (m, q, b, e) = (1.0, 1.0, 3.0, 0.5);
    let w = q * b / m;
    let (header, rows) = read_csv(&s.path("c.csv"));
    let t = column(&header, &rows, "t");
    let (x, y) = (column(&header, &rows, "x"), column(&header, &rows, "y"));
    let mut worst = 0.0f64;
    for i in 0..t.len() {
        let want_x = e / (b * w) * (1.0 - (w * t[i]).cos());
        let want_y = -(e / b) * (t[i] - (w * t[i]).sin() / w);
        worst = worst.max((x[i] - want_x).abs()).max((y[i] - want_y).abs());
    }
    assert!(worst < 1e-8, "off the cycloid by {worst:e} m");
}

/// A run whose standard output is closed before it prints
/// (`tethys-sim run … | head -1`) still writes every file it was asked for
/// and exits 0, instead of panicking between one file and the next.
#[test]
fn a_closed_pipe_does_not_stop_a_run() {
    let s = Scratch::new("pipe");
    let mut child = Command::new(env!("CARGO_BIN_EXE_tethys-sim"))
        .current_dir(&s.0)
        .args(["run", "hoop/motion", "--set", "ω=7", "--span", "0:10"])
        .args(["--out", "h.csv", "--plot", "h.svg"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success(), "{}: {stderr}", out.status);
    assert_eq!(s.entries(), ["h.csv", "h.json", "h.svg"]);
}

/// A case file whose input expressions are bad, to show where the error points.
const BAD_INPUT: &str = r#"model = "tss"
system = "libration"
span = [0, "2 π"]

[initial]
"θ" = 0
"θ′" = 0
"φ" = 0.1
"φ′" = 0

[inputs]
"Q̃_θ" = "0"
"Q̃_φ" = "0"
"#;

/// Every bad input of the issue: (case file text or "", arguments, exit code,
/// fragments the message must contain).
fn rejected() -> Vec<(String, Vec<&'static str>, i32, Vec<&'static str>)> {
    let pendulum = |extra: &[&'static str]| {
        let mut v = vec!["double_pendulum/motion", "--span", "0:1"];
        v.extend_from_slice(extra);
        v
    };
    let case = |g: &str| format!("{BAD_INPUT}\"G̃\" = \"{g}\"\n");
    vec![
        (
            String::new(),
            vec!["nosuch/motion", "--span", "0:1"],
            1,
            vec!["unknown model `nosuch`", "double_pendulum/motion"],
        ),
        (
            String::new(),
            vec!["double_pendulum/swing", "--span", "0:1"],
            1,
            vec!["unknown system `swing`", "motion"],
        ),
        (
            String::new(),
            vec!["not-a-target"],
            2,
            vec!["neither a case file nor MODEL/SYSTEM"],
        ),
        (
            String::new(),
            vec!["tss_drag/orbit_libration", "--span", "0:1"],
            1,
            vec!["has no value", "--set"],
        ),
        (
            String::new(),
            vec!["hoop/motion", "--span", "0:1"],
            1,
            vec![
                "the input `ω` of hoop/motion has no expression",
                "--set 'ω=…'",
            ],
        ),
        // An input given with a unit, as a parameter may be: the hint says
        // that inputs take none.
        (
            String::new(),
            vec!["hoop/motion", "--span", "0:1", "--set", "ω=7 rad/s"],
            1,
            vec![
                "unknown name `rad`",
                "leave out `rad/s`",
                "ω has the unit 1/s",
            ],
        ),
        // The same with the unit the model declares, written as it does.
        (
            String::new(),
            vec!["hoop/motion", "--span", "0:1", "--set", "ω=7 1/s"],
            1,
            vec!["leave out `1/s`", "ω has the unit 1/s"],
        ),
        // A rate that blows up at t = 1/2: the integrator's message names t,
        // as the system does, and not its own ν.
        (
            String::new(),
            vec!["hoop/motion", "--span", "0:1", "--set", "ω=1/(t − 0.5)"],
            1,
            vec!["step-size underflow at t = 0.4999", "stiff near this t"],
        ),
        (
            String::new(),
            pendulum(&["--set", "m₁=3 s"]),
            1,
            vec!["--set m₁=3 s", "is in s", "expected a value in kg"],
        ),
        (
            String::new(),
            pendulum(&["--set", "l₁=2 kg m"]),
            1,
            vec!["is in kg m", "expected a value in m"],
        ),
        (
            String::new(),
            pendulum(&["--set", "g=nan"]),
            1,
            vec!["g = NaN, expected a finite number"],
        ),
        (
            String::new(),
            pendulum(&["--set", "θ₁=inf"]),
            1,
            vec!["expected a finite number"],
        ),
        (
            String::new(),
            vec!["double_pendulum/motion", "--span", "0:inf"],
            1,
            vec!["span end", "expected a finite number"],
        ),
        (
            String::new(),
            vec!["double_pendulum/motion", "--span", "0:1e300"],
            1,
            vec!["step limit exceeded at t = ", "max_steps"],
        ),
        (
            String::new(),
            pendulum(&["--set", "nosuch=1"]),
            1,
            vec!["no parameter, state variable or input `nosuch`", "θ₁"],
        ),
        (
            String::new(),
            pendulum(&["--set", "l₂=0"]),
            1,
            vec!["mass matrix M is singular at t = 0"],
        ),
        (
            case("0.1 sin(ν"),
            vec!["case.toml"],
            1,
            vec!["case.toml:14:18: found the end of the input, expected `)`"],
        ),
        (
            case("0.1 sin(x)"),
            vec!["case.toml"],
            1,
            vec!["case.toml:14:17: found the unknown name `x`"],
        ),
        (
            case("0.1 sin(nu) + pi"),
            vec!["case.toml"],
            1,
            vec![
                "case.toml:14:17: found the unknown name `nu`",
                "; write `ν` for `nu`: an expression is written in the model's own letters",
            ],
        ),
        (
            case("0.1 sin(νν)"),
            vec!["case.toml"],
            1,
            vec!["found the unknown name `νν`", "; did you mean `ν`?"],
        ),
        (
            case("0.1 sin(θ)"),
            vec!["case.toml"],
            1,
            vec![
                "case.toml:14:17: found the unknown name `θ`",
                "expected a parameter of tss/libration, π or ν: an input is a function of ν alone; `θ` is a state variable of tss/libration",
            ],
        ),
        (
            String::new(),
            pendulum(&["--set", "θ₁=0.2", "--set", "l₂=2 θ₂"]),
            1,
            vec![
                "found the unknown name `θ₂`",
                "expected a number or an expression of numbers and π, with its unit after it: the value of l₂ is a constant",
            ],
        ),
        (
            format!("{BAD_INPUT}\"G̃\" = \"0\"\n").replace("[0, \"2 π\"]", "[0, inf]"),
            vec!["case.toml"],
            1,
            vec!["case.toml:3:", "expected a finite number"],
        ),
    ]
}

/// Each bad input fails with its message, the documented exit code and no
/// output: neither the CSV nor the JSON summary nor the plot is written.
#[test]
fn every_bad_input_is_a_located_error_without_output() {
    for (k, (case, args, code, fragments)) in rejected().into_iter().enumerate() {
        let s = Scratch::new(&format!("bad{k}"));
        if !case.is_empty() {
            s.write("case.toml", &case);
        }
        let mut all = args.clone();
        all.extend(["--out", "out.csv", "--plot", "out.svg"]);
        let (got, _, stderr) = sim(&s.0, "run", &all);
        assert_eq!(got, code, "{args:?}: exit {got}, stderr: {stderr}");
        for f in &fragments {
            assert!(stderr.contains(f), "{args:?}: expected {f:?} in: {stderr}");
        }
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        let left: Vec<String> = s
            .entries()
            .into_iter()
            .filter(|e| e != "case.toml")
            .collect();
        assert!(left.is_empty(), "{args:?} left {left:?}");
    }
}

/// Every case file shipped in `model/cases/` runs as it is, the README's among them.
#[test]
fn every_shipped_case_file_runs() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../model/cases");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no case files in {}", dir.display());
    let s = Scratch::new("shipped");
    for f in &files {
        let stdout = run_ok(&s.0, &[f.to_str().unwrap(), "--out", "case.csv"]);
        assert!(
            stdout.contains("wrote case.csv"),
            "{}: {stdout}",
            f.display()
        );
    }
}
