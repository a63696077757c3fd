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
