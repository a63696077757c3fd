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
