//! Any identifier works as a coordinate, parameter or function name: the
//! names that once broke the emitter (`x`, `M` beside `m`, `p`, `u`, `a`,
//! `lu`, `dx`, `N`, Rust keywords, `θ` beside `θ₁`, `θ̃`, `θ̂`), and models
//! with names drawn at random from those classes, are derived, emitted and
//! compiled, all in one `cargo check` of a scratch crate under `target/`.

use std::collections::BTreeSet;
use std::process::Command;
use tethys_derive::eval::SplitMix;

/// Names that collide with what the emitted code calls its own arguments,
/// locals, temporaries and functions, with Rust keywords, or with each other
/// once written in ASCII.
const POOL: &[&str] = &[
    "x",
    "p",
    "u",
    "a",
    "lu",
    "dx",
    "N",
    "M",
    "m",
    "type",
    "fn",
    "self",
    "Self",
    "mod",
    "θ",
    "θ₁",
    "θ̃",
    "θ̂",
    "θ_dot",
    "theta",
    "t0",
    "t1",
    "s",
    "r",
    "k",
    "jac",
    "rhs",
    "forces",
    "nalgebra",
    "f64",
    "ψ",
    "Ψ",
    "é",
    "x_",
    "q₁",
    "q_1",
    "None",
    "dm",
    "df",
    "i",
    "mass_matrix",
    "let",
    "ℓ",
    "ℓ₀",
    "ell",
];

/// A model with coordinates `c`, parameters `p` and an input function `f`
/// of the time, emitting a mass-matrix system, a first-order system and
/// plain functions, so that every kind of module meets every name.
fn model(tag: &str, c: [&str; 2], p: [&str; 3], f: &str) -> String {
    let [c1, c2] = c;
    let [p1, p2, p3] = p;
    let (d1, d2, a1, a2) = (
        format!("{c1}\u{307}"),
        format!("{c2}\u{307}"),
        format!("{c1}\u{308}"),
        format!("{c2}\u{308}"),
    );
    format!(
        "model {tag}
independent t
coordinates {c1}, {c2}
parameters {p1}, {p2}, {p3}
function {f}(t)
let T = {p1}/2 ({d1}² + {d2}²) + {p2} {d1} {d2} cos({c1} − {c2})
let V = {p3} (1 − cos {c1}) + {p1} {c2}² − {f}(t) {c1}
step E = lagrange(T, V)
let T₀ = {p1}/2 {d1}² + {p2}/2 {d2}²
step G = lagrange(T₀, V)
emit mass coupled: E_{c1}, E_{c2} for {a1}, {a2} state {c1}, {d1}, {c2}, {d2}
emit ode uncoupled: G_{c1}, G_{c2} for {a1}, {a2} state {c1}, {d1}, {c2}, {d2}
emit function energy: T, V state {c1}, {d1}, {c2}, {d2}
"
    )
}

/// Derives `src` and returns its emitted file.
fn emitted(tag: &str, src: &str) -> String {
    let path = format!("{tag}.model");
    let mut d = tethys_model::run_source(&path, src).unwrap_or_else(|e| panic!("{e}\n{src}"));
    xtask::emit::model_file(&mut d)
        .unwrap_or_else(|e| panic!("{e:#}\n{src}"))
        .text
}

/// Six distinct names of the pool, in a random order.
fn draw(rng: &mut SplitMix) -> Vec<&'static str> {
    let mut pool: Vec<&str> = POOL.to_vec();
    let mut out = Vec::new();
    while out.len() < 6 {
        let i = (rng.next_f64() * pool.len() as f64) as usize;
        out.push(pool.swap_remove(i.min(pool.len() - 1)));
    }
    out
}

/// Writes the emitted files into one crate beside the runtime and checks it,
/// with warnings as errors, in a target directory of its own (the test's
/// own `cargo` holds the workspace's).
fn compile(files: &[(String, String)]) {
    let root = crate::root();
    let dir = root.join("target/emitted-names");
    let src = dir.join("src");
    let _ = std::fs::remove_dir_all(&src);
    std::fs::create_dir_all(&src).unwrap();
    let generated = root.join("generated");
    std::fs::write(
        dir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"emitted-names\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n\
             [dependencies]\ntethys-generated = {{ path = {:?} }}\nnalgebra = \"0.33\"\n\n[workspace]\n",
            generated.display().to_string()
        ),
    )
    .unwrap();
    // The workspace's lock file pins the same versions, so nothing is resolved
    // or fetched.
    std::fs::copy(root.join("Cargo.lock"), dir.join("Cargo.lock")).unwrap();
    let mut lib = String::from(
        "//! Emitted modules of generated models, compiled to prove their names.\n\npub use tethys_generated::runtime;\n",
    );
    for (tag, code) in files {
        std::fs::write(src.join(format!("{tag}.rs")), code).unwrap();
        lib.push_str(&format!("pub mod {tag};\n"));
    }
    std::fs::write(src.join("lib.rs"), lib).unwrap();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["check", "--offline", "--quiet", "--manifest-path"])
        .arg(dir.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", dir.join("target"))
        .env("RUSTFLAGS", "-D warnings")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "the emitted code of {} models does not compile:\n{}",
        files.len(),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn emitted_code_compiles_whatever_the_names() {
    let mut files = Vec::new();
    // The names that failed before, each where it did.
    let regressions: [(&str, [&str; 2], [&str; 3], &str); 8] = [
        ("coordinate_x", ["x", "y"], ["m", "k", "g"], "F"),
        ("mass_m_and_big_m", ["q", "y"], ["M", "m", "g"], "F"),
        ("arguments", ["p", "u"], ["a", "lu", "dx"], "N"),
        ("keywords", ["type", "fn"], ["self", "Self", "mod"], "let"),
        ("marks", ["θ", "θ₁"], ["θ̃", "θ̂", "θ_dot"], "theta"),
        ("temporaries", ["t0", "t1"], ["x_", "x", "s"], "r"),
        ("glue", ["a", "lu"], ["dm", "df", "jac"], "forces"),
        ("accents", ["é", "e"], ["ψ", "Ψ", "N"], "n"),
    ];
    for (tag, c, p, f) in regressions {
        files.push((tag.to_owned(), emitted(tag, &model(tag, c, p, f))));
    }
    // Random names of every class; the seed is fixed so that a failure
    // reproduces, and each run of the suite covers the same 24 models.
    let mut rng = SplitMix(0x6e_616d_6573);
    for k in 0..24 {
        let n = draw(&mut rng);
        let tag = format!("random_{k}");
        let src = model(&tag, [n[0], n[1]], [n[2], n[3], n[4]], n[5]);
        files.push((tag.clone(), emitted(&tag, &src)));
    }
    compile(&files);
}

/// The Rust names of one module's symbols are distinct, however alike the
/// model names are, and none is a keyword or an argument.
#[test]
fn names_that_differ_by_a_mark_stay_distinct() {
    let src = model("marks", ["θ", "θ₁"], ["θ̃", "θ̂", "Θ"], "θ̄");
    let code = emitted("marks", &src);
    let fields: BTreeSet<&str> = code
        .lines()
        .filter_map(|l| l.trim().strip_prefix("pub ")?.strip_suffix(": f64,"))
        .collect();
    for want in ["theta_tilde", "theta_hat", "theta_", "theta_bar"] {
        assert!(fields.contains(want), "{want} in {fields:?}");
    }
    let src = model("clash", ["x", "y"], ["M", "m", "p"], "u");
    let code = emitted("clash", &src);
    for want in [
        "let x_ = x[0usize];",
        "let m = p.m;",
        "let m_ = p.m_;",
        "let p_ = p.p_;",
        "let u_ = u.u_;",
    ] {
        assert!(code.contains(want), "{want} in\n{code}");
    }
}

/// Letters of physics outside the Greek alphabet read by name in Rust:
/// ℓ₀ is `ell0`, not its code point.
#[test]
fn a_script_l_is_named_ell() {
    let src = model("ell", ["x", "y"], ["ℓ", "ℓ₀", "k"], "u");
    let code = emitted("ell", &src);
    for want in ["let ell = p.ell;", "let ell0 = p.ell0;"] {
        assert!(code.contains(want), "{want} in\n{code}");
    }
    assert!(!code.contains("_u2113"), "{code}");
}

/// `t` is the time wherever it appears, so it is refused as a name with a
/// located message rather than silently read as the time.
#[test]
fn t_is_refused_as_a_symbol_name() {
    for (decl, col) in [("parameters m, t", 15), ("coordinates x, t", 16)] {
        let src = format!("model tt\nindependent t\n{decl}\n");
        let e = tethys_model::run_source("tt.model", &src)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            format!(
                "tt.model:3:{col}: found `t`, the independent variable, expected a new name (`t` is the time wherever it appears)"
            )
        );
    }
}

/// The double pendulum of `model/models/double_pendulum.model`, written with
/// `θ̇₁` notation, units and defaults, runs from its declared defaults
/// through its emitted mass-matrix system and keeps its energy.
#[test]
fn the_double_pendulum_keeps_its_energy() {
    use nalgebra::SVector;
    use tethys_generated::emitted::double_pendulum::{energy, motion};
    use tethys_generated::runtime::{Dop853, Options};
    let d = tethys_model::run_file(
        &crate::root().join("model/models/double_pendulum.model"),
        "model/models/double_pendulum.model",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(d.all_proved());
    let v = |n: &str| d.declared(n).unwrap().clone();
    assert_eq!((v("θ₁").value, v("θ₁").rate), (Some(0.5), Some(0.0)));
    assert_eq!(v("g").unit.map(|u| u.text), Some("m/s²".to_owned()));
    let p = motion::Params::default();
    assert_eq!((p.g, p.l1, p.m2), (9.81, 1.0, 1.0));
    let mut sys = motion::System {
        params: p,
        inputs: |_t: f64| motion::InputValues {},
    };
    let x0 = SVector::<f64, 4>::new(0.5, 0.0, 0.0, 0.0);
    let sol = Dop853::new(Options::with_tolerances(1e-12, 1e-12))
        .integrate(&mut sys, 0.0, 10.0, x0)
        .unwrap();
    let ep = energy::Params {
        g: p.g,
        l1: p.l1,
        l2: p.l2,
        m1: p.m1,
        m2: p.m2,
    };
    let h = |t: f64, x: &SVector<f64, 4>| energy::eval(t, x, &ep, &energy::InputValues {});
    let h0 = h(0.0, &x0);
    let mut drift: f64 = 0.0;
    let mut moved: f64 = 0.0;
    for (t, x) in sol.sample_uniform(1001).unwrap() {
        drift = drift.max((h(t, &x) - h0).abs());
        moved = moved.max(x[2].abs());
    }
    assert!(drift < 1e-9 * h0.abs(), "energy drift {drift:e} of {h0}");
    assert!(moved > 0.1, "the second bob swings: max |θ₂| = {moved}");
}
