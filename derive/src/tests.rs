//! One-line identities for every rule of the engine.

use crate::{Ctx, Env, parse, text};

fn ctx() -> (Ctx, Env) {
    let env = Env::new("t", &["θ", "φ", "x", "y"], &["a", "b", "c", "m", "g", "l"]);
    (Ctx::new(), env)
}

/// Simplifies `src` and returns its text.
fn simp(src: &str) -> String {
    let (mut c, env) = ctx();
    let e = parse(&mut c, &env, src).unwrap();
    let s = c.simplify(e).unwrap();
    text(&c, s)
}

/// Whether `a − b` is identically zero.
fn same(a: &str, b: &str) -> bool {
    let (mut c, env) = ctx();
    let a = parse(&mut c, &env, a).unwrap();
    let b = parse(&mut c, &env, b).unwrap();
    let d = c.sub(a, b);
    c.is_identically_zero(d).unwrap()
}

/// `∂e/∂x` as text.
fn d(src: &str, x: &str) -> String {
    let (mut c, env) = ctx();
    let e = parse(&mut c, &env, src).unwrap();
    let x = parse(&mut c, &env, x).unwrap();
    let r = c.diff(e, x).unwrap();
    let r = c.simplify(r).unwrap();
    text(&c, r)
}

#[test]
fn like_terms() {
    assert_eq!(simp("a + a"), "2 a");
}
#[test]
fn fold_numbers() {
    assert_eq!(simp("2 + 3/4"), "11/4");
}
#[test]
fn collect_powers() {
    assert_eq!(simp("a a² / a"), "a²");
}
#[test]
fn pythagoras() {
    assert!(same("sin²θ + cos²θ", "1"));
}
#[test]
fn double_angle_sin() {
    assert!(same("sin(2θ)", "2 sin θ cos θ"));
}
#[test]
fn double_angle_cos() {
    assert!(same("cos(2θ)", "cos²θ − sin²θ"));
}
#[test]
fn triple_angle() {
    assert!(same("sin(3θ)", "3 sin θ − 4 sin³θ"));
}
#[test]
fn angle_difference() {
    assert!(same("cos(θ − φ)", "cos θ cos φ + sin θ sin φ"));
}
#[test]
fn half_angle_stays_atomic() {
    assert!(same("sin(θ/2)^2", "sin(θ/2)²"));
}
#[test]
fn distinct_is_not_zero() {
    assert!(!same("sin θ", "cos θ"));
}
#[test]
fn common_denominator() {
    assert!(same("1/a + 1/b", "(a + b)/(a b)"));
}
#[test]
fn cancellation() {
    assert_eq!(simp("(a² − b²)/(a − b)"), "a + b");
}
#[test]
fn tan_squared() {
    assert!(same("sin²θ/cos²θ + 1", "1/cos²θ"));
}
#[test]
fn sqrt_squared() {
    assert!(same("√a √a", "a"));
}
#[test]
fn sqrt_of_square_sum() {
    assert!(same("(√(a + b))^3", "(a + b) √(a + b)"));
}
#[test]
fn d_ln() {
    assert_eq!(d("ln x", "x"), "1/x");
}
#[test]
fn d_sin() {
    assert_eq!(d("sin θ", "θ"), "cos θ");
}
#[test]
fn d_power() {
    assert_eq!(d("x³", "x"), "3 x²");
}
#[test]
fn d_sqrt() {
    assert_eq!(d("√x", "x"), "1/(2 √x)");
}
#[test]
fn d_velocity_independent() {
    assert_eq!(d("θ̇² θ", "θ̇"), "2 θ θ̇");
}
#[test]
fn d_exp() {
    assert_eq!(d("exp(2 x)", "x"), "2 exp(2 x)");
}
#[test]
fn d_cosh() {
    assert_eq!(d("cosh x", "x"), "sinh x");
}
#[test]
fn d_arccos() {
    assert!(same("−1/√(1 − x²)", &d("arccos x", "x")));
}

#[test]
fn total_derivative_chain_rule() {
    let (mut c, env) = ctx();
    let e = parse(&mut c, &env, "sin θ").unwrap();
    let t = c.name("t");
    let r = c.total_derivative(e, t).unwrap();
    assert_eq!(text(&c, r), "θ̇ cos θ");
}

#[test]
fn change_of_variable_second_derivative() {
    // With ν̇ = g(ν): θ̈ = θ″ g² + θ′ g g′.
    let mut c = Ctx::new();
    let env_t = Env::new("t", &["θ", "ν"], &[]);
    let g = c.declare("g", &["ν"], None);
    let e = parse(&mut c, &env_t, "θ̈").unwrap();
    let nu = c.var("ν");
    let rate = c.apply(g, &[nu]);
    let (t, n) = (c.name("t"), c.name("ν"));
    let r = c.change_variable(e, t, n, rate).unwrap();
    let env_n = Env::new("ν", &["θ"], &[]);
    let expect = parse(&mut c, &env_n, "θ″ g² + θ′ g g′").unwrap();
    let diff = c.sub(r, expect);
    assert!(c.is_identically_zero(diff).unwrap());
}

#[test]
fn opaque_function_partials() {
    let mut c = Ctx::new();
    c.declare("A", &["S", "L"], None);
    let env = Env::new("t", &["S", "L"], &[]);
    let e = parse(&mut c, &env, "A").unwrap();
    let t = c.name("t");
    let r = c.total_derivative(e, t).unwrap();
    assert_eq!(text(&c, r), "L\u{307} ∂A/∂L + S\u{307} ∂A/∂S");
}

#[test]
fn definitions_expand() {
    let mut c = Ctx::new();
    let body = {
        let env = Env::new("t", &[], &["x", "k"]);
        parse(&mut c, &env, "k x²").unwrap()
    };
    c.declare("F", &["x"], Some(body));
    let env = Env::new("t", &["y"], &["k"]);
    let e = parse(&mut c, &env, "F′(y)").unwrap();
    let r = c.expand_definitions(e).unwrap();
    assert_eq!(text(&c, r), "2 k y");
}

#[test]
fn integral_of_polynomial() {
    let (mut c, env) = ctx();
    let e = parse(&mut c, &env, "(a + b s)²").unwrap_or_else(|_| {
        let env = Env::permissive();
        parse(&mut c, &env, "(a + b s)²").unwrap()
    });
    let s = c.param("s");
    let z = c.int(0);
    let l = c.param("l");
    let r = c.integrate_poly(e, s, z, l).unwrap();
    let env = Env::permissive();
    let want = parse(&mut c, &env, "a² l + a b l² + b² l³/3").unwrap();
    let diff = c.sub(r, want);
    assert!(c.is_identically_zero(diff).unwrap());
}

#[test]
fn linearise_pendulum() {
    let (mut c, env) = ctx();
    let e = parse(&mut c, &env, "sin θ cos φ + θ̇ φ").unwrap();
    let th = parse(&mut c, &env, "θ").unwrap();
    let ph = parse(&mut c, &env, "φ").unwrap();
    let td = parse(&mut c, &env, "θ̇").unwrap();
    let r = c.linearise(e, &[th, ph, td]).unwrap();
    assert_eq!(text(&c, r), "θ");
}

#[test]
fn division_by_zero_is_an_error() {
    let (mut c, env) = ctx();
    let err = parse(&mut c, &env, "a/(b − b)").unwrap_err();
    assert!(err.to_string().contains("division by zero"), "{err}");
}

#[test]
fn log_of_negative_is_an_error() {
    let (mut c, env) = ctx();
    let err = parse(&mut c, &env, "ln(−2)").unwrap_err();
    assert!(err.to_string().contains("ln"), "{err}");
}

#[test]
fn zero_to_the_zero_is_an_error() {
    let (mut c, env) = ctx();
    let err = parse(&mut c, &env, "(a − a)^0").unwrap_err();
    assert!(err.to_string().contains("0^0"), "{err}");
}

#[test]
fn sqrt_of_negative_is_an_error() {
    let (mut c, env) = ctx();
    let err = parse(&mut c, &env, "√(−4)").unwrap_err();
    assert!(err.to_string().contains("root"), "{err}");
}

#[test]
fn unknown_name_has_a_position() {
    let (mut c, env) = ctx();
    let err = parse(&mut c, &env, "a +\n  zz").unwrap_err();
    assert_eq!(
        err.to_string(),
        "2:3: found the unknown name `zz`, expected a coordinate, parameter, function or the independent variable"
    );
}

#[test]
fn unbalanced_parenthesis() {
    let (mut c, env) = ctx();
    let err = parse(&mut c, &env, "(a + b").unwrap_err();
    assert_eq!(
        err.to_string(),
        "1:7: found the end of the input, expected `)`"
    );
}

#[test]
fn diff_wrt_non_variable() {
    let (mut c, env) = ctx();
    let e = parse(&mut c, &env, "a b").unwrap();
    let err = c.diff(e, e).unwrap_err();
    assert!(err.to_string().contains("cannot differentiate"), "{err}");
}

#[test]
fn deep_nesting_is_an_error() {
    let (mut c, env) = ctx();
    let src = format!("{}a{}", "(".repeat(100_000), ")".repeat(100_000));
    let err = parse(&mut c, &env, &src).unwrap_err();
    assert!(err.to_string().contains("nested"), "{err}");
}

#[test]
fn sine_of_negative_constant_angle() {
    assert!(same("sin(x − 1)", "sin x cos 1 − cos x sin 1"));
}

#[test]
fn huge_power_stays_symbolic() {
    assert_eq!(simp("3^999999 / 3^999999"), "1");
}
