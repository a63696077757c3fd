//! Bad models get clear errors that name the file, line and column, what
//! was found and what was expected.

fn err(src: &str) -> String {
    match tethys_model::run_source("bad.model", src) {
        Ok(_) => panic!("the model was accepted:\n{src}"),
        Err(e) => e.to_string(),
    }
}

const HEAD: &str = "model bad\nindependent t\ncoordinates θ\nparameters m g\n";

#[test]
fn unknown_name() {
    let e = err(&format!("{HEAD}let T = m θ̇² + k\n"));
    assert_eq!(
        e,
        "bad.model:5:17: found the unknown name `k`, expected a coordinate, parameter, function or the independent variable"
    );
}

#[test]
fn a_misspelt_name_suggests_the_closest_declared() {
    let e = err(&format!("{HEAD}let ω₀ = g\nlet T = m θ̇² ω₁\n"));
    assert_eq!(
        e,
        "bad.model:6:15: found the unknown name `ω₁`, expected a coordinate, parameter, function or the independent variable; did you mean `ω₀`?"
    );
}

#[test]
fn a_derivative_declared_as_a_coordinate_says_how_to_write_a_rate() {
    // `θ′` would have become a second symbol, and `lagrange` failed later
    // for want of a name `E_θ′`.
    let e = err("model bad\nindependent t\ncoordinates θ = 0.1 rad, θ′ = 0 rad\n");
    assert!(
        e.starts_with("bad.model:3:26: found `θ′`, a derivative of order 1 of `θ`, expected a coordinate's name: `θ`'s initial rate is written with a dot and a value after it (`θ̇ = 0 rad/s`)"),
        "{e}"
    );
    let e = err("model bad\ncoordinates ẋ [m/s]\n");
    assert!(
        e.contains("declare `x` and write its rate with a dot"),
        "{e}"
    );
}

#[test]
fn unbalanced_parenthesis() {
    let e = err(&format!("{HEAD}let T = m (θ̇² + 1\n"));
    assert_eq!(
        e,
        "bad.model:5:19: found the end of the input, expected `)`"
    );
}

#[test]
fn coordinate_used_as_parameter() {
    let e = err(&format!("{HEAD}parameters θ\n"));
    assert_eq!(
        e,
        "bad.model:5:12: `θ` is a coordinate, expected a parameter name"
    );
}

#[test]
fn unknown_statement() {
    let e = err(&format!("{HEAD}lett T = m\n"));
    assert!(
        e.starts_with("bad.model:5:1: found `lett`, expected one of:"),
        "{e}"
    );
}

#[test]
fn unknown_operation() {
    let e = err(&format!("{HEAD}let T = m θ̇²\nstep X = differentiate(T)\n"));
    assert!(
        e.starts_with("bad.model:6:10: found the operation `differentiate`"),
        "{e}"
    );
}

/// A Jacobi integral over a name that is no coordinate would silently drop
/// that coordinate's term.
#[test]
fn jacobi_over_a_name_that_is_no_coordinate() {
    let e = err(&format!("{HEAD}let L = m θ̇²\nstep J = jacobi(L, g)\n"));
    assert_eq!(
        e,
        "bad.model:6:20: found `g`, expected a coordinate of the model (θ)"
    );
    let e = err(&format!("{HEAD}let L = m θ̇²\nstep J = jacobi(L, θ, θ)\n"));
    assert_eq!(
        e,
        "bad.model:6:23: found the coordinate `θ` twice, expected each once"
    );
}

#[test]
fn derivative_of_a_parameter() {
    let e = err(&format!("{HEAD}let T = ṁ\n"));
    assert_eq!(
        e,
        "bad.model:5:9: found a derivative of `m`, expected a derivative of a coordinate"
    );
}

#[test]
fn error_on_a_continuation_line() {
    let e = err(&format!("{HEAD}let T = m θ̇²\n  + q\n"));
    assert_eq!(
        e,
        "bad.model:6:5: found the unknown name `q`, expected a coordinate, parameter, function or the independent variable"
    );
}

#[test]
fn nonlinear_solve() {
    let e = err(&format!("{HEAD}let T = m θ̇²\nstep X = solve(T, m²)\n"));
    assert!(e.contains("bad.model:6:10"), "{e}");
}

#[test]
fn division_by_zero() {
    let e = err(&format!("{HEAD}let T = m/(g − g)\n"));
    assert!(
        e.starts_with("bad.model:5:11: found a division by zero"),
        "{e}"
    );
}

#[test]
fn duplicate_name() {
    let e = err(&format!("{HEAD}let T = m\nlet T = g\n"));
    assert_eq!(
        e,
        "bad.model:6:5: `T` is defined twice; expected a new name"
    );
}

/// Two coordinates, for the mass-matrix checks.
const HEAD2: &str = "model bad\nindependent t\ncoordinates x y\nparameters m k\n";

#[test]
fn mass_system_nonlinear_in_the_accelerations() {
    let e = err(&format!(
        "{HEAD}let E = θ̈² + g θ\nemit mass s: E for θ̈ state θ, θ̇\n"
    ));
    assert_eq!(
        e,
        "bad.model:6:14: `E` is not linear in θ̈, expected equations linear in the accelerations for a mass-matrix system"
    );
}

#[test]
fn mass_system_from_a_kinetic_energy_not_quadratic() {
    let e = err(&format!(
        "{HEAD}let T = m θ̇⁴\nstep E = lagrange(T, g θ)\nemit mass s: E_θ for θ̈ state θ, θ̇\n"
    ));
    assert_eq!(
        e,
        "bad.model:7:14: the mass-matrix entry ∂E_θ/∂θ̈ depends on θ̇, expected a kinetic energy quadratic in the velocities, so that M depends on the coordinates alone"
    );
}

#[test]
fn mass_system_missing_a_velocity() {
    let e = err(&format!(
        "{HEAD2}let T = m/2 ẋ²\nstep E = lagrange(T, k (x² + y²)/2)\nemit mass s: E_x, E_y for ẍ, ÿ state x, ẋ, y, ẏ\n"
    ));
    assert_eq!(
        e,
        // The printer writes dots as combining marks, so ÿ is y followed by U+0308.
        "bad.model:7:14: the mass matrix is singular: no equation contains y\u{308}, expected a kinetic energy that involves every velocity"
    );
}

#[test]
fn mass_system_singular() {
    // Only the sum ẋ + ẏ has inertia, so M = m [[1, 1], [1, 1]] has rank one
    // although every entry is nonzero.
    let e = err(&format!(
        "{HEAD2}let T = m/2 (ẋ + ẏ)²\nstep E = lagrange(T, k (x² + y²)/2)\nemit mass s: E_x, E_y for ẍ, ÿ state x, ẋ, y, ẏ\n"
    ));
    assert_eq!(
        e,
        "bad.model:7:14: the mass matrix of E_x, E_y is singular at 5 random points, expected a kinetic energy positive definite in the velocities"
    );
}

#[test]
fn mass_system_regular_is_accepted() {
    // The same check passes a well-posed system, so the errors above come
    // from the models and not from the check itself.
    let src = format!(
        "{HEAD2}let T = m/2 (ẋ² + ẏ² + ẋ ẏ)\nstep E = lagrange(T, k (x² + y²)/2)\nemit mass s: E_x, E_y for ẍ, ÿ state x, ẋ, y, ẏ\n"
    );
    assert!(tethys_model::run_source("good.model", &src).is_ok());
}

/// Checks every case and reports every mismatch at once.
fn expect_all(cases: &[(String, &str)]) {
    let wrong: Vec<String> = cases
        .iter()
        .filter_map(|(src, message)| {
            let got = err(src);
            (got != *message).then(|| format!("expected {message}\n     got {got}"))
        })
        .collect();
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// A pendulum: the smallest model with an equation of motion to emit.
const PENDULUM: &str = "model pendulum\nindependent t\ncoordinates θ\nparameters m g l\nlet T = m l² θ̇²/2\nlet V = −m g l cos θ\nstep E = lagrange(T, V)\n";

/// The pendulum with `from` replaced by `to` (which must occur once).
fn pendulum_with(from: &str, to: &str) -> String {
    assert_eq!(PENDULUM.matches(from).count(), 1, "{from}");
    PENDULUM.replacen(from, to, 1)
}

/// The pendulum followed by `more`.
fn pendulum_and(more: &str) -> String {
    format!("{PENDULUM}{more}")
}

#[test]
fn the_pendulum_itself_is_accepted() {
    let src = pendulum_and(
        "snapshot equation: E_θ\nemit ode swing: E_θ for θ̈ state θ, θ̇\nemit mass swing_mass: E_θ for θ̈ state θ, θ̇\n",
    );
    let d = tethys_model::run_source("pendulum.model", &src).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(d.emits.len(), 2);
}

/// Model, snapshot and emit names become file and module names, so each is
/// one lowercase identifier that is no Rust keyword and no path.
#[test]
fn names_that_become_files_or_modules() {
    let cases: &[(String, &str)] = &[
        (
            pendulum_with("model pendulum", "model ../../../../escape"),
            "bad.model:1:7: found `../../../../escape`, expected a model name: a lowercase ASCII identifier (a–z, 0–9 and _, starting with a letter), since it names the emitted Rust module and the output files",
        ),
        (
            pendulum_with("model pendulum", "model fn"),
            "bad.model:1:7: found the Rust keyword `fn`, expected a model name that is not a keyword, since it names the emitted Rust module and the output files",
        ),
        (
            pendulum_with("model pendulum", "model tss extra"),
            "bad.model:1:11: found `extra` after a model name `tss`, expected one name",
        ),
        (
            pendulum_with("model pendulum", "model Pendulum"),
            "bad.model:1:7: found `Pendulum`, expected a model name: a lowercase ASCII identifier (a–z, 0–9 and _, starting with a letter), since it names the emitted Rust module and the output files",
        ),
        (
            pendulum_with("model pendulum", "model a__b"),
            "bad.model:1:7: found `a__b`, expected a model name without `__` or a final `_`, since `__` joins it to the snapshot name in a file name",
        ),
        (
            pendulum_with("model pendulum", "model pendulum\nmodel other"),
            "bad.model:2:7: found a second `model` statement (the first, `pendulum`, is at 1:7), expected one per file",
        ),
        (
            pendulum_and("snapshot a/b: T\n"),
            "bad.model:8:10: found `a/b`, expected a snapshot name: a lowercase ASCII identifier (a–z, 0–9 and _, starting with a letter), since it names a file in tests/snapshots",
        ),
        (
            pendulum_and("emit ode lin-ear: E_θ for θ̈ state θ, θ̇\n"),
            "bad.model:8:10: found `lin-ear`, expected a module name: a lowercase ASCII identifier (a–z, 0–9 and _, starting with a letter), since it names a Rust module",
        ),
        (
            pendulum_and("emit ode fn: E_θ for θ̈ state θ, θ̇\n"),
            "bad.model:8:10: found the Rust keyword `fn`, expected a module name that is not a keyword, since it names a Rust module",
        ),
    ];
    expect_all(cases);
}

/// A second definition of anything is an error, never a silent overwrite.
#[test]
fn duplicates() {
    let cases: &[(String, &str)] = &[
        (
            pendulum_and(
                "emit ode jacobi: E_θ for θ̈ state θ, θ̇\nemit function jacobi: T state θ, θ̇\n",
            ),
            "bad.model:9:15: the module `jacobi` is already emitted at line 8, expected a new module name",
        ),
        (
            pendulum_and("snapshot energies: T\nsnapshot energies: V\n"),
            "bad.model:9:10: the snapshot `energies` is already defined at line 8, expected a new name",
        ),
        (
            pendulum_and("snapshot energies: T, V, T\n"),
            "bad.model:8:26: found `T` twice in one snapshot, expected each item once",
        ),
        (
            pendulum_with("parameters m g l", "parameters m g l m"),
            "bad.model:4:18: `m` is already declared as a parameter at line 4, expected a new name",
        ),
        (
            pendulum_with("parameters m g l", "parameters m g l\nparameters g"),
            "bad.model:5:12: `g` is already declared as a parameter at line 4, expected a new name",
        ),
        (
            pendulum_with("coordinates θ", "coordinates θ θ"),
            "bad.model:3:15: `θ` is already declared as a coordinate at line 3, expected a new name",
        ),
        (
            pendulum_with(
                "parameters m g l",
                "parameters m g l\nfunction σ(t) = 1\nfunction σ(t) = 2",
            ),
            "bad.model:6:10: `σ` is already declared as a function at line 5, expected a new name",
        ),
        (
            pendulum_with("parameters m g l", "parameters m g l\nfunction m(t) = 1"),
            "bad.model:5:10: `m` is already declared as a parameter at line 4, expected a new name",
        ),
        (
            pendulum_with("parameters m g l", "parameters m g l\nfunction h(x, x) = x"),
            "bad.model:5:10: `h` names its argument `x` twice, expected distinct arguments",
        ),
    ];
    expect_all(cases);
}

/// An emitted system uses every equation it is given, and its state is
/// what the emitted code reads.
#[test]
fn emitted_systems_drop_nothing() {
    let two = "model pair\nindependent t\ncoordinates θ φ\nparameters m\nlet T = m (θ̇² + φ̇²)/2\nlet V = m (θ² + φ²)/2\nstep E = lagrange(T, V)\n";
    let cases: &[(String, &str)] = &[
        (
            format!("{two}emit ode libration: E_θ, E_φ for θ̈, φ̈ state θ, θ̇\n"),
            "bad.model:8:38: the unknown `φ̈` is the derivative of no state variable, so `E_φ` would be dropped; expected the state to include φ, φ̇",
        ),
        (
            pendulum_and("emit ode swing: E_θ for θ̈ state θ\n"),
            "bad.model:8:34: the derivative θ̇ of the state variable `θ` is neither in the state nor an unknown, expected a closed system x′ = f(x)",
        ),
        (
            pendulum_and("emit function swing: T for θ̈ state θ, θ̇\n"),
            "bad.model:8:28: found the unknowns `θ̈` in `emit function`, expected unknowns after `for` in an ode or mass system only",
        ),
        (
            pendulum_and("emit function swing: T state θ, θ\n"),
            "bad.model:8:33: found the state variable `θ` twice, expected each once",
        ),
        (
            pendulum_and("emit function swing: T state θ + 1\n"),
            "bad.model:8:30: found `θ + 1`, expected a coordinate or one of its derivatives as a state variable",
        ),
        (
            pendulum_and("emit mass swing: E_θ for θ̈ state θ̇, θ\n"),
            "bad.model:8:35: found the state `θ̇, θ`, expected each coordinate of the unknowns θ̈ followed by its velocity, in the unknowns' order",
        ),
        (
            pendulum_and("emit mass swing: E_θ for θ̇ state θ, θ̇\n"),
            "bad.model:8:26: found the unknown `θ̇`, which is no acceleration, expected a second derivative, here `θ̈`, the acceleration of θ, since `emit mass` solves M q̈ = f for the accelerations",
        ),
    ];
    expect_all(cases);
}

/// Characters that print as nothing are shown by their code points; a
/// byte-order mark at the start of the file is an encoding mark and is
/// skipped; invalid UTF-8 is reported where it is.
#[test]
fn invisible_characters_and_encodings() {
    let cases: &[(String, &str)] = &[
        (
            pendulum_and("let X = \u{feff}T\n"),
            "bad.model:8:9: found `<U+FEFF>`, expected a number, a name or `(`",
        ),
        (
            pendulum_and("let X = T\0\n"),
            "bad.model:8:10: found `<U+0000>`, expected an operator or the end of the expression",
        ),
        (
            pendulum_and("let X = d/dm(T)\n"),
            "bad.model:8:9: found `d/dm`, expected `d/dt`",
        ),
        (
            format!("\u{feff}{}", pendulum_and("lett X = T\n")),
            "bad.model:8:1: found `lett`, expected one of: model, source, independent, coordinates, parameters, function, let, step, prove, snapshot, emit",
        ),
    ];
    expect_all(cases);
    tethys_model::run_source("bom.model", &format!("\u{feff}{PENDULUM}"))
        .unwrap_or_else(|e| panic!("a leading BOM is rejected: {e}"));
    let mut bytes = pendulum_and("let X = T é\n").into_bytes();
    // Cut the two-byte `é` after its first byte, then add a stray 0xFF.
    let at = bytes.len() - 2;
    bytes.truncate(at);
    bytes.extend_from_slice(b"\n\xffT\n");
    let e = tethys_model::lang::decode(std::path::Path::new("bad.model"), bytes).unwrap_err();
    assert_eq!(
        e.to_string(),
        "bad.model:8:11: found the byte 0xC3, which is not UTF-8, expected UTF-8 text"
    );
}

/// What the emitter finds wrong is located at the `emit` statement too.
#[test]
fn an_emit_stage_error_is_located() {
    let src = "model coupled\nindependent t\ncoordinates θ φ\nparameters m\nlet T = m (θ̇ + φ̇)²/2 + m θ̇²/2\nlet V = m (θ² + φ²)/2\nstep E = lagrange(T, V)\nemit ode swing: E_θ, E_φ for θ̈, φ̈ state θ, θ̇, φ, φ̇\n";
    let mut d = tethys_model::run_source("coupled.model", src).unwrap_or_else(|e| panic!("{e}"));
    let e = format!("{:#}", xtask::emit::model_file(&mut d).unwrap_err());
    assert!(
        e.starts_with(
            "coupled.model:8:10: cannot emit `swing`: `emit ode swing`: equation E_θ contains φ̈"
        ),
        "{e}"
    );
}

/// A step whose normal form would take minutes stops at the engine's work
/// budget with a located error that names the budget, and nothing else of
/// the model is run.
#[test]
fn step_too_large_for_the_work_budget() {
    let e = err(&format!(
        "{HEAD}let T = m θ̇²\nstep X = simplify((m + g + θ + θ̇)^60)\nstep Y = simplify(T)\n"
    ));
    assert!(e.starts_with("bad.model:6:10: "), "{e}");
    assert!(
        e.contains(
            "is too large to simplify: its normal form needs more than 1000000 units of work"
        ),
        "{e}"
    );
}
