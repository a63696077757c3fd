//! One-line identities for every rule of the engine.

use crate::{Ctx, Env, Error, Func, parse, text};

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

/// An abbreviation of coordinates and their rates, `k(L, L̇)`, prints as `k`
/// and `∂k/∂L̇` as the model names it, and the bare `k` parses back to it.
#[test]
fn abbreviation_of_rates_prints_bare_and_parses_back() {
    let mut c = Ctx::new();
    c.declare("k", &["L", "L\u{307}"], None);
    let l = c.coord("L", 0, "t");
    let ld = c.coord("L", 1, "t");
    let f = c.find_func("k").unwrap();
    let k = c.apply(f, &[l, ld]);
    let two = c.int(2);
    let e = c.mul(&[two, k, ld]);
    assert_eq!(text(&c, e), "2 L\u{307} k");
    let env = Env::new("t", &["L"], &[]);
    assert_eq!(parse(&mut c, &env, "2 k L\u{307}").unwrap(), e);
    // Its partial derivative by the rate reads as printed.
    let dk = c.apply_partial(f, &[1], &[l, ld]);
    assert_eq!(text(&c, dk), "∂k/∂L\u{307}");
    assert_eq!(parse(&mut c, &env, "∂k/∂L\u{307}").unwrap(), dk);
    assert_eq!(
        crate::latex(&c, dk),
        "\\frac{\\partial k}{\\partial \\dot{L}}"
    );
    // The rates in another order are no longer the formal parameters.
    let swapped = c.apply(f, &[ld, l]);
    assert_eq!(text(&c, swapped), "k(L\u{307}, L)");
}

/// A function of time differentiated at time prints with dots, as a
/// coordinate does (`ω̇`, `\dot{\omega}`), and parses back; a function of
/// anything else keeps its primes (`σ′`), and so does one of time taken
/// elsewhere than at time.
#[test]
fn a_function_of_time_takes_dots_and_others_primes() {
    let mut c = Ctx::new();
    let w = c.declare("ω", &["t"], None);
    let s = c.declare("σ", &["ν"], None);
    let (t, nu) = (c.var("t"), c.var("ν"));
    let wt = c.apply(w, &[t]);
    let tn = c.name("t");
    let wd = c.total_derivative(wt, tn).unwrap();
    assert_eq!(text(&c, wd), "ω\u{307}");
    assert_eq!(crate::latex(&c, wd), "\\dot{\\omega}");
    let env = Env::new("t", &[], &[]);
    assert_eq!(parse(&mut c, &env, "ω\u{307}").unwrap(), wd);
    let sn = c.apply(s, &[nu]);
    let n = c.name("ν");
    let sd = c.total_derivative(sn, n).unwrap();
    assert_eq!(text(&c, sd), "σ′");
    let two = c.int(2);
    let t2 = c.mul(&[two, t]);
    let w2 = c.apply_partial(w, &[0], &[t2]);
    assert_eq!(text(&c, w2), "ω′(2 t)");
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

/// The error of parsing `src`, as text.
fn parse_err(src: &str) -> String {
    let (mut c, env) = ctx();
    parse(&mut c, &env, src).unwrap_err().to_string()
}

/// The engine's own error behind the parse error of `src`.
fn cause(src: &str) -> Error {
    let (mut c, env) = ctx();
    parse(&mut c, &env, src).unwrap_err().cause().clone()
}

/// The error of simplifying `src`, as text.
fn simp_err(src: &str) -> String {
    let (mut c, env) = ctx();
    let e = parse(&mut c, &env, src).unwrap();
    c.simplify(e).unwrap_err().to_string()
}

#[test]
fn division_by_zero_is_an_error() {
    assert_eq!(
        parse_err("1/(2 − 2)"),
        "1:3: found a division by zero in `1/(2 − 2)`, expected a non-zero divisor"
    );
}
#[test]
fn division_by_zero_is_typed() {
    let e = cause("a/(b − b)");
    assert!(
        matches!(&e, Error::DivisionByZero { expr } if expr == "a/0"),
        "{e}"
    );
}
#[test]
fn division_by_zero_names_the_product() {
    assert_eq!(
        cause("a b/(c − c)").to_string(),
        "division by zero in (a b)/0"
    );
}
#[test]
fn division_by_zero_on_a_later_line() {
    assert_eq!(
        parse_err("a +\n  b/(a − a)"),
        "2:5: found a division by zero in `b/(a − a)`, expected a non-zero divisor"
    );
}
#[test]
fn zero_to_a_negative_power_is_a_division_by_zero() {
    assert_eq!(
        cause("(a − a)^(−2)").to_string(),
        "division by zero in 1/0²"
    );
}
#[test]
fn zero_to_a_negative_fractional_power() {
    assert_eq!(cause("0^(−1/2)").to_string(), "division by zero in 1/√0");
}
#[test]
fn log_of_negative_is_an_error() {
    assert_eq!(
        parse_err("ln(−3)"),
        "1:3: found `ln(−3)`, outside the domain of ln, expected a positive argument"
    );
}
#[test]
fn log_of_negative_is_typed() {
    assert_eq!(
        cause("ln(−3)"),
        Error::Domain {
            func: "ln",
            arg: "−3".into(),
            expr: "ln(−3)".into(),
            expected: "a positive argument",
        }
    );
}
#[test]
fn log_of_zero_is_an_error() {
    assert_eq!(
        cause("ln(a − a)").to_string(),
        "ln 0 is undefined: ln needs a positive argument"
    );
}
#[test]
fn arccos_outside_its_domain() {
    assert_eq!(
        parse_err("arccos 2"),
        "1:8: found `arccos 2`, outside the domain of arccos, expected an argument in [-1, 1]"
    );
}
#[test]
fn zero_to_the_zero_is_an_error() {
    assert_eq!(
        parse_err("(a − a)^0"),
        "1:1: found the undefined power 0⁰ in `(a − a)^0`, expected a non-zero base or exponent"
    );
}
#[test]
fn zero_to_the_zero_is_typed() {
    let e = cause("0⁰");
    assert!(
        matches!(&e, Error::ZeroPowZero { expr } if expr == "0⁰"),
        "{e}"
    );
}
#[test]
fn sqrt_of_negative_is_an_error() {
    assert_eq!(
        parse_err("√(−4)"),
        "1:2: found an even root of a negative number in `√(−4)`, expected a non-negative base"
    );
}
#[test]
fn sqrt_of_negative_is_typed() {
    let e = cause("b + √(−4)");
    assert!(
        matches!(&e, Error::NegativeRoot { expr } if expr == "√(−4)"),
        "{e}"
    );
}
#[test]
fn fourth_root_of_negative() {
    assert_eq!(
        cause("(−16)^(1/4)").to_string(),
        "even root of a negative number in (−16)^(1/4)"
    );
}
#[test]
fn engine_division_by_zero() {
    let mut c = Ctx::new();
    let (a, z) = (c.param("a"), c.int(0));
    assert_eq!(
        c.div(a, z).unwrap_err().to_string(),
        "division by zero in a/0"
    );
}
#[test]
fn engine_fraction_by_zero() {
    assert_eq!(
        Ctx::new().frac(3, 0).unwrap_err().to_string(),
        "division by zero in 3/0"
    );
}
#[test]
fn engine_zero_to_the_zero() {
    let mut c = Ctx::new();
    let z = c.int(0);
    assert_eq!(
        c.powi(z, 0).unwrap_err().to_string(),
        "the power 0⁰ is undefined"
    );
}
#[test]
fn engine_sqrt_of_negative() {
    let mut c = Ctx::new();
    let m = c.int(-4);
    assert_eq!(
        c.sqrt(m).unwrap_err().to_string(),
        "even root of a negative number in √(−4)"
    );
}
#[test]
fn engine_log_of_negative() {
    let mut c = Ctx::new();
    let m = c.frac(-1, 2).unwrap();
    assert_eq!(
        c.func(Func::Ln, m).unwrap_err().to_string(),
        "ln(−1/2) is undefined: ln needs a positive argument"
    );
}
#[test]
fn denominator_zero_by_trigonometry() {
    // The constructors cannot see that sin²x + cos²x − 1 is zero; the
    // normal form can, and refuses instead of dropping the factor.
    assert_eq!(
        simp_err("1/(sin²x + cos²x − 1)"),
        "division by zero in 1/(−1 + sin²x + cos²x)"
    );
}
#[test]
fn huge_symbolic_power_is_too_large_to_expand() {
    assert_eq!(
        simp_err("x^2147483648"),
        "x²¹⁴⁷⁴⁸³⁶⁴⁸ is too large to expand: its normal form needs exponents above 65536"
    );
}
#[test]
fn huge_root_is_too_large_to_expand() {
    assert!(simp_err("x^(1/3000000000)").contains("too large to expand"));
}
#[test]
fn huge_power_of_a_sum_is_too_large_to_expand() {
    assert!(simp_err("(x^1000 + 1)^1000").contains("too large to expand"));
}
#[test]
fn huge_power_of_one() {
    assert_eq!(
        simp("1^(−9223372036854775808) + (−1)^9223372036854775807"),
        "0"
    );
}
#[test]
fn huge_root_of_a_number_stays_symbolic() {
    assert_eq!(simp("2^(1/65537) − 2^(1/65537)"), "0");
}
#[test]
fn derivative_order_limit() {
    assert_eq!(
        parse_err("x⁽²⁵⁶⁾"),
        "1:3: found the derivative order 256, expected an order of at most 255"
    );
}
#[test]
fn derivative_marks_add_up_to_the_limit() {
    assert_eq!(
        parse_err("x⁽²⁵⁵⁾′"),
        "1:2: found a derivative of order 256 or more, expected an order of at most 255"
    );
}
#[test]
fn derivative_beyond_the_highest_order() {
    let e = cause("d/dt(x⁽²⁵⁵⁾)");
    assert_eq!(
        e.to_string(),
        "the derivative of x⁽²⁵⁵⁾ has an order above 255"
    );
}
#[test]
fn positions_count_characters_as_written() {
    // `ẋ` typed precomposed is one character, though the parser splits it.
    assert_eq!(
        parse_err("\u{1e8b} + zz"),
        "1:5: found the unknown name `zz`, expected a coordinate, parameter, function or the independent variable"
    );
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

#[test]
fn high_multiple_angle_is_quick() {
    // Found by the fuzzer: the rewrites of sin⁶³ were not merged, 2³¹ steps.
    assert!(same("sin²(63θ) + cos²(63θ)", "1"));
}

#[test]
fn nested_total_derivatives_are_limited() {
    assert_eq!(
        parse_err("d/dt(d/dt(d/dt(d/dt(d/dt(d/dt(d/dt(x)))))))"),
        "1:31: found d/dt(…) nested more than 6 deep, expected at most 6 nested derivatives"
    );
}

#[test]
fn six_nested_total_derivatives_are_fine() {
    assert_eq!(simp("d/dt(d/dt(d/dt(d/dt(d/dt(d/dt(x))))))"), "x⁽⁶⁾");
}

/// `θ̇₁`, the dot on the letter and the subscript after it, is the time
/// derivative of `θ₁` exactly as `θ₁̇` is, and so are `θ̈₁` and `ẋ_tip`; both
/// printers put the dot on the letter.
#[test]
fn dots_before_a_subscript() {
    let env = Env::new("t", &["θ₁", "θ₂", "x_tip", "Q̃_θ"], &["m₁"]);
    let mut c = Ctx::new();
    for (a, b, printed, latex) in [
        ("θ̇₁", "θ₁̇", "θ̇₁", "\\dot{\\theta}_{1}"),
        ("θ̈₂", "θ₂̈", "θ̈₂", "\\ddot{\\theta}_{2}"),
        // The printer writes the dot as a combining character.
        ("ẋ_tip", "x_tiṗ", "x\u{307}_tip", "\\dot{x}_{tip}"),
        ("Q̃̇_θ", "Q̃_θ̇", "Q̃̇_θ", "\\dot{\\tilde{Q}}_{\\theta}"),
    ] {
        let x = parse(&mut c, &env, a).unwrap_or_else(|e| panic!("{a}: {e}"));
        let y = parse(&mut c, &env, b).unwrap_or_else(|e| panic!("{b}: {e}"));
        assert_eq!(x, y, "{a} and {b}");
        assert_eq!(text(&c, x), printed);
        assert_eq!(crate::latex(&c, x), latex);
        assert_eq!(
            parse(&mut c, &env, printed).unwrap(),
            x,
            "{printed} re-parses"
        );
    }
    // A product after a dotted name still reads as one.
    let e = parse(&mut c, &env, "θ̇₁ m₁ θ̇₂").unwrap();
    assert_eq!(text(&c, e), "m₁ θ̇₁ θ̇₂");
    // Primes keep the whole name before them.
    let env = Env::new("ν", &["θ₁"], &[]);
    let p = parse(&mut c, &env, "θ₁′").unwrap();
    assert_eq!(text(&c, p), "θ₁′");
}

/// `derivative_base` reads a state variable's name as the parser reads it, so
/// that the registry and the runner find `θ₁` behind `θ̇₁` as behind `θ₁̇`.
#[test]
fn derivative_bases_read_names_as_the_parser_does() {
    use unicode_normalization::UnicodeNormalization;
    let nfd = |s: &str| s.nfd().collect::<String>();
    for (name, base, order) in [
        ("θ̇₁", "θ₁", 1),
        ("θ₁̇", "θ₁", 1),
        ("θ̈₂", "θ₂", 2),
        ("Ṙ", "R", 1),
        ("θ′", "θ", 1),
        ("S″", "S", 2),
        ("ẋ_tip", "x_tip", 1),
        ("Q̃̇_θ", "Q̃_θ", 1),
    ] {
        assert_eq!(
            crate::derivative_base(name),
            Some((nfd(base), order)),
            "{name}"
        );
    }
    for name in ["θ₁", "G̃", "x_tip", "", "1θ", "θ̇ x"] {
        assert_eq!(crate::derivative_base(name), None, "{name}");
    }
}

/// The engine's tables hash `Id`s, whose values depend on what was interned
/// before: the same derivation after a thousand unrelated nodes, interned in a
/// scrambled order, must print the same, or some output follows hash order.
#[test]
fn output_does_not_depend_on_ids_or_hash_order() {
    fn derive(junk: usize) -> Vec<String> {
        let mut ctx = Ctx::new();
        let env = Env::new("t", &["θ₁", "θ₂"], &["m₁", "m₂", "l₁", "l₂", "g", "k"]);
        let mut rng = crate::eval::SplitMix(99);
        for _ in 0..junk {
            let k = (rng.next_u64() % 1000) as i64;
            let src = format!("k^{} + sin({k} θ₂) m₁", k % 7 + 2);
            parse(&mut ctx, &env, &src).unwrap();
        }
        let t = parse(
            &mut ctx,
            &env,
            "(m₁ + m₂) l₁² θ̇₁²/2 + m₂ l₂² θ̇₂²/2 + m₂ l₁ l₂ θ̇₁ θ̇₂ cos(θ₁ − θ₂)",
        )
        .unwrap();
        let v = parse(
            &mut ctx,
            &env,
            "−(m₁ + m₂) g l₁ cos θ₁ − m₂ g l₂ cos θ₂ + k θ₂²",
        )
        .unwrap();
        let qs = [ctx.name("θ₁"), ctx.name("θ₂")];
        let time = ctx.name("t");
        let eqs = ctx.lagrange_equations(t, v, &qs, time, &[]).unwrap();
        let mut out = Vec::new();
        for e in eqs {
            let s = ctx.simplify(e).unwrap();
            out.push(text(&ctx, s));
            out.push(ctx.present(s).text(&ctx));
            out.push(crate::latex(&ctx, s));
        }
        out
    }
    assert_eq!(derive(0), derive(1000));
}

/// A product that was a power's base falls apart into factors that meet the
/// others: `(a x)^(3/2) (a x)^(−1/2) a²` is `a³ x`, one factor of `a` (seed
/// 10,031,247 of the expression generator printed `a x … a²`, which parses
/// back as `a³ x …`).
#[test]
fn a_product_base_meets_the_other_factors() {
    let (mut c, env) = ctx();
    let ax = parse(&mut c, &env, "a x").unwrap();
    let a2 = parse(&mut c, &env, "a²").unwrap();
    let p = c.pow(ax, crate::Rational::Small(3, 2)).unwrap();
    let q = c.pow(ax, crate::Rational::Small(-1, 2)).unwrap();
    let m = c.mul(&[p, q, a2]);
    let want = parse(&mut c, &env, "a³ x").unwrap();
    assert_eq!(text(&c, m), text(&c, want));
    assert_eq!(m, want);
}

/// The letters physicists name things by print as LaTeX commands.
#[test]
fn latex_names_for_greek_and_ell() {
    let mut c = Ctx::new();
    let env = Env::new("t", &["ψ"], &["ℓ₀", "Ω", "κ"]);
    let e = parse(&mut c, &env, "κ ℓ₀ Ω ψ").unwrap();
    let tex = crate::latex(&c, e);
    for want in ["\\kappa", "\\ell_{0}", "\\Omega", "\\psi"] {
        assert!(tex.contains(want), "{tex} lacks {want}");
    }
}

/// A potential that depends on the velocities enters the momentum: for a
/// charge in the field of `A = B/2 (−y, x)`, `V = −q B/2 (x ẏ − y ẋ)` gives
/// the Lorentz force `m ÿ + q B ẋ`, where the momentum `∂T/∂ẏ` of (1.5)
/// alone would give `m ÿ + q B ẋ/2`, half of it.
#[test]
fn a_velocity_dependent_potential_enters_the_momentum() {
    let mut c = Ctx::new();
    let env = Env::new("t", &["x", "y"], &["m", "q", "B"]);
    let t = parse(&mut c, &env, "m/2 (ẋ² + ẏ²)").unwrap();
    let v = parse(&mut c, &env, "−q B/2 (x ẏ − y ẋ)").unwrap();
    let qs = [c.name("x"), c.name("y")];
    let time = c.name("t");
    let eqs = c.lagrange_equations(t, v, &qs, time, &[]).unwrap();
    for (e, want) in eqs.into_iter().zip(["m ẍ − q B ẏ", "m ÿ + q B ẋ"]) {
        let want = parse(&mut c, &env, want).unwrap();
        let d = c.sub(e, want);
        assert!(c.is_identically_zero(d).unwrap(), "{}", text(&c, e));
    }
}

/// A result of `simplify` counts as simplified, its input does not, and a
/// declaration, which makes the engine forget its simplifications, makes
/// the result count as unsimplified again.
#[test]
fn a_simplify_result_is_known_as_simplified() {
    let (mut c, env) = ctx();
    let e = parse(&mut c, &env, "a + a + sin(θ)^2 + cos(θ)^2").unwrap();
    let s = c.simplify(e).unwrap();
    assert_ne!(s, e);
    assert!(c.is_simplified(s));
    assert!(!c.is_simplified(e));
    c.declare("h", &["x"], None);
    assert!(!c.is_simplified(s));
}
