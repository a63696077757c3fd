//! Regression tests for the inputs of issue 13 that overflowed the stack or
//! ran without end, and for the work budget that bounds them.

use crate::eval::Point;
use crate::{Ctx, Env, Error, Id, parse, text, work};

fn env() -> Env {
    Env::new("t", &["θ", "φ", "x", "y"], &["a", "b", "c", "d", "N"])
}

fn parsed(c: &mut Ctx, src: &str) -> Id {
    parse(c, &env(), src).unwrap_or_else(|e| panic!("{src}: {e}"))
}

/// A point with every free symbol of `e` at a value in (0.3, 1.3).
fn point(c: &Ctx, e: Id) -> Point {
    c.free_atoms(e)
        .into_iter()
        .enumerate()
        .map(|(i, a)| (a, 0.3 + 0.37 * ((i as f64 * 0.61).fract() + 0.5)))
        .collect()
}

/// Nested radicals of trigonometric, polynomial and exponential bases
/// recursed without end between the normal form of a radical's base and the
/// reduction rules of its atoms; each now simplifies to an equal value.
#[test]
fn nested_radicals_simplify_to_equal_values() {
    for src in [
        "√(√(cos(2 y)))",
        "√(√(sin(2 x)))",
        "((x + 1)^(3/2))^(1/2)",
        "√(exp(sin(y)^3))",
        "((x y)^(7/5))^(1/3)",
        "√(√(√(cos(2 y) + 2)))",
        "(√(x + 1) + √(√(x + 1)))^3",
    ] {
        let mut c = Ctx::new();
        let e = parsed(&mut c, src);
        let s = c.simplify(e).unwrap_or_else(|err| panic!("{src}: {err}"));
        let p = point(&c, e);
        let (ve, vs) = (c.eval(e, &p).unwrap(), c.eval(s, &p).unwrap());
        assert!(
            (ve - vs).abs() <= 1e-12 * ve.abs().max(1.0),
            "{src} = {ve} but its simplification {} = {vs}",
            text(&c, s)
        );
        let d = c.sub(e, s);
        assert!(c.is_identically_zero(d).unwrap(), "{src} − simplify({src})");
    }
}

/// `(√(√u))⁴ = u` follows from the rules of both radicals.
#[test]
fn nested_radical_powers_reduce() {
    let mut c = Ctx::new();
    let e = parsed(&mut c, "(√(√(cos(2 y) + 2)))^4 − cos(2 y) − 2");
    assert!(c.is_identically_zero(e).unwrap());
}

/// The inputs that ran for minutes stop with [`Error::TooLarge`], which
/// names the expression and the budget.
#[test]
fn huge_expansions_stop_at_the_work_budget() {
    for (src, expand) in [
        ("(x + y + 1)^300", true),
        ("(x + 1)^65536", false),
        ("(a + b + x + θ)^60", false),
        ("(cos(64 θ) + b)^12", false),
    ] {
        let mut c = Ctx::new();
        let e = parsed(&mut c, src);
        let r = if expand { c.expand(e) } else { c.simplify(e) };
        match r {
            Err(Error::TooLarge { expr, max }) => {
                assert_eq!(max, work::MAX_WORK);
                assert_eq!(expr, text(&c, e), "{src}");
            }
            other => panic!("{src}: expected TooLarge, got {other:?}"),
        }
    }
}

/// The budget belongs to one computation: a failed one leaves the next its
/// whole budget, and the same input fails the same way every time.
#[test]
fn the_budget_is_per_computation_and_deterministic() {
    let mut c = Ctx::new();
    let big = parsed(&mut c, "(x + y + 1)^300");
    let small = parsed(&mut c, "(x + y + 1)^3");
    for _ in 0..2 {
        assert!(matches!(c.expand(big), Err(Error::TooLarge { .. })));
        assert!(c.expand(small).is_ok());
    }
    // A tiny budget stops even a small expansion, and a large one lets a
    // moderate one through: the limit is what decides.
    let tiny = work::with_limit(10, || c.expand(small));
    assert!(matches!(tiny, Err(Error::TooLarge { max: 10, .. })));
    let medium = parsed(&mut c, "(x + y + 1)^12");
    assert!(c.expand(medium).is_ok());
}

/// A message about a huge expression quotes its ends, not all of it.
#[test]
fn too_large_messages_are_short() {
    let mut c = Ctx::new();
    let terms: Vec<String> = (0..200).map(|i| format!("{i} x^{i}")).collect();
    let src = format!("({})^60", terms.join(" + "));
    let e = parsed(&mut c, &src);
    let msg = c.expand(e).unwrap_err().to_string();
    assert!(msg.len() < 400, "{msg}");
    assert!(msg.contains("characters)"), "{msg}");
}

/// A number of a million digits is a located error, not minutes of
/// conversion; twenty thousand digits, as many as the engine's own numbers
/// may have, still parse.
#[test]
fn numbers_have_at_most_twenty_thousand_digits() {
    let mut c = Ctx::new();
    let long = format!("x + {}", "7".repeat(1_000_000));
    let err = parse(&mut c, &env(), &long).unwrap_err().to_string();
    assert_eq!(
        err,
        "1:5: found a number of 1000000 digits, expected a number of at most 20000 digits"
    );
    let frac = format!("1.{}", "5".repeat(20_000));
    let err = parse(&mut c, &env(), &frac).unwrap_err().to_string();
    assert!(
        err.starts_with("1:1: found a number of 20001 digits"),
        "{err}"
    );
    assert!(parse(&mut c, &env(), &"9".repeat(20_000)).is_ok());
    // The largest power the engine folds prints and parses back.
    let big = parsed(&mut c, "3^41000");
    let printed = text(&c, big);
    let back = parse(&mut c, &env(), &printed).unwrap();
    assert_eq!(back, big);
}

/// Identities of exp, sinh and cosh are proved, as those of sin and cos.
#[test]
fn exponential_identities_are_proved() {
    for src in [
        "exp(x) exp(−x) − 1",
        "cosh(x)² − sinh(x)² − 1",
        "sinh(2 x) − 2 sinh(x) cosh(x)",
        "cosh(2 x) − cosh(x)² − sinh(x)²",
        "exp(x + a) − exp(x) exp(a)",
        "exp(3 x/2) − exp(x/2)³",
        "exp(sin(x)² + cos(x)²) − exp(1)",
        "cosh(x) + sinh(x) − exp(x)",
    ] {
        let mut c = Ctx::new();
        let e = parsed(&mut c, src);
        assert!(
            c.is_identically_zero(e).unwrap(),
            "{src} is not proved zero"
        );
    }
    let mut c = Ctx::new();
    let e = parsed(&mut c, "cosh(x)² − sinh(x)² − 2");
    assert!(!c.is_identically_zero(e).unwrap());
}

/// A quotient by `exp(x) exp(−x) − 1` is a division by zero, not a
/// silent infinity.
#[test]
fn exponential_zero_denominator_is_an_error() {
    let mut c = Ctx::new();
    let e = parsed(&mut c, "1/(exp(x) exp(−x) − 1)");
    let err = c.simplify(e).unwrap_err();
    assert!(matches!(err, Error::DivisionByZero { .. }), "{err}");
}

/// A denominator that the normal form does not prove zero but that
/// vanishes at every probe point makes the probe an error.
#[test]
fn a_probe_without_one_finite_value_is_an_error() {
    let mut c = Ctx::new();
    let e = parsed(&mut c, "√(−1 − x²)");
    let one = c.int(1);
    let err = c.probe_difference(e, one, 20, 1).unwrap_err();
    assert_eq!(
        err.to_string(),
        "√(−1 − x²) has no finite value at any of 200 random points, expected an expression defined almost everywhere (is a denominator identically zero?)"
    );
    // Half the points of √(x − 1) are undefined: the probe still compares.
    let f = parsed(&mut c, "√(x − 1)");
    assert!(c.probe_difference(f, f, 20, 1).unwrap().is_none());
}

/// The structure-aware generator's checks on a fixed range of seeds: every
/// expression round-trips through text, simplifies, differentiates and
/// evaluates, or fails with an expected error, and is proved equal to its
/// own simplification. (The stable driver, `examples/fuzz_exprs.rs`, runs
/// the same checks on other seeds, where an expression not proved equal is
/// counted as an incompleteness of the zero proof rather than a failure.)
#[test]
fn generated_expressions_pass_every_check() {
    let mut incomplete = Vec::new();
    for seed in 0..3000 {
        match crate::generate::one(seed, 5) {
            Ok(()) => {}
            Err(f) if f.incomplete => incomplete.push(seed),
            Err(f) => panic!("seed {seed}: {f}"),
        }
    }
    assert!(
        incomplete.is_empty(),
        "not proved equal: seeds {incomplete:?}"
    );
}

/// The ambiguities the generator found in the printer, one by one.
#[test]
fn printed_text_parses_back_to_the_same_expression() {
    let mut c = Ctx::new();
    let scope = crate::generate::Scope::new(&mut c);
    for src in [
        "(∂A/∂S)²",
        "2 A ∂²A/∂S² + 2 (∂A/∂S)²",
        "√(∂A/∂L)",
        "d/8381",
        "d/N",
        "sinh(d)/d^(1/5)",
        "ln(d)/d",
        "(∂A/∂S)^(1/3)",
    ] {
        let e = parse(&mut c, &scope.env, src).unwrap_or_else(|err| panic!("{src}: {err}"));
        if let Err(f) = crate::generate::round_trips(&mut c, &scope, e) {
            panic!("{src}: {f}");
        }
    }
}

/// The generator's seeds 2410, 1002312, 1098, 2729 and 2966, reduced: a
/// power of a product or of a power that, collected, falls apart into
/// factors of other bases, which must meet the rest of the product.
#[test]
fn collected_powers_meet_the_rest_of_the_product() {
    let mut c = Ctx::new();
    let u = parsed(&mut c, "(N θ̇)/3");
    let (a, b) = (
        c.pow(u, crate::Rational::Small(1, 5)).unwrap(),
        c.pow(u, crate::Rational::Small(-6, 5)).unwrap(),
    );
    let nt = parsed(&mut c, "N θ̈");
    let e = c.mul(&[nt, a, b]);
    assert_eq!(text(&c, e), "(3 θ̈)/θ̇");
    let s = parsed(&mut c, "sin x");
    let p = c.pow(s, crate::Rational::Small(-2, 5)).unwrap();
    let h = c.pow(p, crate::Rational::Small(-1, 2)).unwrap();
    let k = c.pow(s, crate::Rational::Small(-7, 5)).unwrap();
    let e = c.mul(&[h, h, k]);
    assert_eq!(text(&c, e), "1/sin x");
}

/// Zero proofs the generator found incomplete: negative powers that a
/// reduction rule brings back after the others were cleared, and roots of
/// one base of different orders.
#[test]
fn simplifications_of_roots_are_proved_equal() {
    for src in [
        "(cosh(a) (1/7^(3/2) + √x))^(7/5)",
        "(1/sin(θ^5)^6)^(7/2)",
        "(x + 1/a^(3/4))^2",
        "(sinh x + a^(1/4))^2",
        "√a − a^(1/4) a^(1/4)",
    ] {
        let mut c = Ctx::new();
        let e = parsed(&mut c, src);
        let s = c.simplify(e).unwrap_or_else(|err| panic!("{src}: {err}"));
        let d = c.sub(e, s);
        assert!(c.is_identically_zero(d).unwrap(), "{src} − {}", text(&c, s));
    }
}

/// An expression, its variable, its value written directly in `f64`, and
/// where to compare them.
type Case = (&'static str, Id, fn(f64) -> f64, &'static [f64]);

/// `cos(64 θ)` expands to a polynomial of degree 64 with coefficients near
/// 10¹⁸ and `(sin x + cos x)⁴⁰` to terms near 10⁵ whose sum is 1.04:
/// simplification keeps what can be evaluated, while the zero proof still
/// uses the expansion. The reference values are the same expressions
/// written directly in `f64`, where each operation is well conditioned.
#[test]
fn simplified_forms_evaluate_as_well_as_the_input() {
    let mut c = Ctx::new();
    let theta = c.coord("θ", 0, "t");
    let x = c.coord("x", 0, "t");
    let cases: [Case; 3] = [
        (
            "cos(64 θ)",
            theta,
            |t| (64.0 * t).cos(),
            &[0.3, 0.7, 1.1, 1.6],
        ),
        (
            "(sin x + cos x)^40",
            x,
            |x| (x.sin() + x.cos()).powi(40),
            &[0.001, 0.01, 0.5],
        ),
        (
            "sin(47 θ) cos(13 θ) + 1/3",
            theta,
            |t| (47.0 * t).sin() * (13.0 * t).cos() + 1.0 / 3.0,
            &[0.3, 0.9, 1.7],
        ),
    ];
    for (src, var, reference, at) in cases {
        let e = parsed(&mut c, src);
        let s = c.simplify(e).unwrap_or_else(|err| panic!("{src}: {err}"));
        for &v in at {
            let p: Point = [(var, v)].into_iter().collect();
            let (got, want) = (c.eval(s, &p).unwrap(), reference(v));
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1e-3),
                "{src} at {v}: {got}, expected {want}, from {}",
                crate::print::text_short(&c, s)
            );
        }
        let d = c.sub(e, s);
        assert!(c.is_identically_zero(d).unwrap(), "{src}");
    }
    // The expansion still decides identities of such forms.
    let e = parsed(&mut c, "cos(64 θ)² + sin(64 θ)² − 1");
    let s = c.simplify(e).unwrap();
    assert_eq!(text(&c, s), "0");
    let e = parsed(&mut c, "cos(64 θ)");
    let s = c.simplify(e).unwrap();
    assert_eq!(text(&c, s), "cos(64 θ)");
}

/// The simplification of a generated expression evaluates to the value of
/// the expression itself wherever the latter's rounding error bound is
/// small: the input is then a high-precision reference.
#[test]
fn simplified_generated_expressions_keep_their_values() {
    let mut checked = 0;
    for seed in 0..1500 {
        let mut c = Ctx::new();
        let scope = crate::generate::Scope::new(&mut c);
        let e = crate::generate::Gen::new(seed, 5).expr(&mut c, &scope);
        let Ok(s) = c.simplify(e) else { continue };
        let p = crate::generate::unit_point(&c, e);
        let (Ok((ve, be)), Ok(vs)) = (c.error_bound(e, &p), c.eval(s, &p)) else {
            continue;
        };
        if !(ve.is_finite() && be <= 1e-13 * ve.abs().max(1.0)) {
            continue;
        }
        checked += 1;
        assert!(
            (vs - ve).abs() <= 1e-9 * ve.abs().max(1.0),
            "seed {seed}: {} = {ve} but its simplification gives {vs}",
            crate::print::text_short(&c, e)
        );
    }
    assert!(checked > 500, "only {checked} expressions were compared");
}

/// A message quotes an expression in bounded time and length, however large
/// its tree: sixty nested squares of a sum share their nodes, but printed in
/// full they would be 2⁶⁰ terms long (seed 10,017,602 spent 3.5 of its 3.7 s
/// printing error messages that were then discarded).
#[test]
fn messages_print_huge_trees_in_bounded_time() {
    let mut c = Ctx::new();
    let x = c.param("x");
    let one = c.int(1);
    let mut e = x;
    for _ in 0..60 {
        let s = c.add(&[e, one]);
        e = c.mul(&[s, e]);
    }
    let s = crate::print::text_short(&c, e);
    assert!(s.chars().count() < 400 && s.contains('…'), "{s}");
}

/// A product parsed factor by factor was re-collected and re-sorted whole
/// at each factor, quadratic in their number (8,000 names took 5 s). The
/// factors are now multiplied once: parsing interns the names and one
/// product, no partial products.
#[test]
fn a_long_product_parses_without_partial_products() {
    let names: Vec<String> = (0..4000).map(|i| format!("p{i}")).collect();
    for sep in [" ", " · ", "/"] {
        let mut c = Ctx::new();
        let src = names.join(sep);
        let e = parse(&mut c, &Env::permissive(), &src).unwrap();
        let factors: Vec<Id> = names
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let p = c.param(n);
                if i > 0 && sep == "/" {
                    c.powi(p, -1).unwrap()
                } else {
                    p
                }
            })
            .collect();
        let before = c.len();
        assert_eq!(e, c.mul(&factors), "{sep:?}");
        assert_eq!(c.len(), before, "{sep:?}: nothing new to intern");
        // The names, their reciprocals for `/`, the product and a few numbers.
        let expected = if sep == "/" {
            2 * names.len()
        } else {
            names.len()
        };
        assert!(c.len() <= expected + 4, "{sep:?}: {} nodes", c.len());
    }
    let mut c = Ctx::new();
    let err = parse(&mut c, &Env::permissive(), "a b/(c − c) d").unwrap_err();
    assert!(err.to_string().contains("1:5"), "{err}");
    assert!(err.to_string().contains("division by zero"), "{err}");
}

/// An expression whose tree is exponentially larger than its graph: 40
/// levels of `(x + a)(x + b)` over the level below, 2⁴⁰ leaves written out.
/// Its form with repeated subexpressions named is linear in the graph and
/// reads back to the same node, definition by definition.
#[test]
fn a_tree_far_larger_than_its_graph_round_trips_in_its_shared_form() {
    let mut c = Ctx::new();
    let scope = crate::generate::Scope::new(&mut c);
    let (a, b) = (c.param("a"), c.param("b"));
    let mut x = c.coord("x", 1, "t");
    for _ in 0..40 {
        let (l, r) = (c.add(&[x, a]), c.add(&[x, b]));
        x = c.mul(&[l, r]);
    }
    assert!(crate::print::written_size(&c, x) > 1 << 40);
    let shared = crate::print::text_shared(&c, x);
    let chars: usize = shared.defs.iter().map(|d| d.2.len()).sum::<usize>() + shared.text.len();
    assert!(chars < 5_000, "{chars} characters");
    assert!(!shared.defs.is_empty());
    crate::generate::round_trips(&mut c, &scope, x).unwrap_or_else(|f| panic!("{f}"));
    // A derivative shares its factors as well.
    let v = c.coord("x", 1, "t");
    let d = c.diff(x, v).unwrap();
    assert!(crate::print::written_size(&c, d) > crate::generate::WRITTEN_OUT_LIMIT);
    crate::generate::round_trips(&mut c, &scope, d).unwrap_or_else(|f| panic!("{f}"));
}

/// The generator's seed 10,040,344: a simplification of 2,422 nodes that
/// writes out to 13 MB took 3.5 s to print and parse back. Its shared form
/// is some kilobytes and reads back to the same node.
#[test]
fn the_13_megabyte_simplification_round_trips_in_its_shared_form() {
    let mut c = Ctx::new();
    let scope = crate::generate::Scope::new(&mut c);
    let e = crate::generate::Gen::new(10_040_344, 5).expr(&mut c, &scope);
    let s = c.simplify(e).unwrap();
    assert!(crate::print::written_size(&c, s) > 1_000_000);
    let shared = crate::print::text_shared(&c, s);
    let chars: usize = shared.defs.iter().map(|d| d.2.len()).sum::<usize>() + shared.text.len();
    assert!(chars < 200_000, "{chars} characters");
    crate::generate::one(10_040_344, 5).unwrap_or_else(|f| panic!("{f}"));
}

/// Every subexpression printed as a name in the context of its parent (not
/// only the repeated, large ones) reads back: the printer decides
/// parentheses, signs and powers on a name as on an atom.
#[test]
fn generated_expressions_round_trip_with_every_subexpression_named() {
    for seed in 0..600 {
        let mut c = Ctx::new();
        let scope = crate::generate::Scope::new(&mut c);
        let e = crate::generate::Gen::new(seed, 5).expr(&mut c, &scope);
        let x = c.coord("x", 0, "t");
        let mut all = vec![e];
        all.extend(c.simplify(e).ok());
        all.extend(c.diff(e, x).ok());
        for f in all {
            crate::generate::round_trips_named(&mut c, &scope, f, crate::print::Naming::ALL)
                .unwrap_or_else(|fail| panic!("seed {seed}: {fail}"));
        }
    }
}

/// The normal form's fast path builds the node that the collecting
/// constructors build: products of distinct powers of plain atoms, and sums
/// of unlike such products, against `Ctx::mul` and `Ctx::add` over random
/// exponents, coefficients and subsets of atoms.
#[test]
fn monomials_and_unlike_sums_are_the_constructors_nodes() {
    let mut c = Ctx::new();
    let atoms =
        ["x", "y", "N", "sin θ", "cos θ", "θ̇", "φ̈", "exp(y)", "ln(x)"].map(|s| parsed(&mut c, s));
    let mut rng = crate::eval::SplitMix(7);
    for _ in 0..400 {
        let mut terms = Vec::new();
        let mut fast = Vec::new();
        let mut seen = std::collections::BTreeSet::new();
        for _ in 0..1 + rng.next_u64() % 6 {
            let mask = rng.next_u64() % (1 << atoms.len());
            if mask == 0 || !seen.insert(mask) {
                continue;
            }
            let factors: Vec<(Id, i64)> = (0..atoms.len())
                .filter(|i| mask >> i & 1 == 1)
                .map(|i| (atoms[i], [1, 2, 3, -1, -2][(rng.next_u64() % 5) as usize]))
                .collect();
            let q = crate::Rational::new(
                (rng.next_u64() % 7) as i64 - 3,
                1 + (rng.next_u64() % 3) as i64,
            )
            .unwrap();
            if q.is_zero() {
                continue;
            }
            let mut slow = vec![c.num(q.clone())];
            for &(b, e) in &factors {
                slow.push(c.powi(b, e).unwrap());
            }
            let slow = c.mul(&slow);
            let quick = c.monomial(&q, &factors);
            assert_same_node(&c, quick, slow);
            terms.push(slow);
            fast.push(quick);
        }
        let k = crate::Rational::int((rng.next_u64() % 3) as i64 - 1);
        let mut with_constant = terms.clone();
        with_constant.push(c.num(k.clone()));
        let slow = c.add(&with_constant);
        let quick = c.sum_of_unlike(&k, fast);
        assert_same_node(&c, quick, slow);
    }
}

/// Asserts that the fast path built the constructors' very node.
fn assert_same_node(c: &Ctx, quick: Id, slow: Id) {
    assert_eq!(quick, slow, "{} against {}", text(c, quick), text(c, slow));
}

/// The generator's seed 10,553,704, reduced: `√(√ẋ)²` collects to `√ẋ`, a
/// power of `ẋ` that must meet the `1/ẋ` beside it (it was kept apart, and
/// the printed product parsed back as the collected one).
#[test]
fn a_collected_power_of_a_power_meets_its_base() {
    let mut c = Ctx::new();
    let v = c.coord("x", 1, "t");
    let r2 = c.sqrt(v).unwrap();
    let r4 = c.sqrt(r2).unwrap();
    let inv = c.powi(v, -1).unwrap();
    let m = c.mul(&[r4, r4, inv]);
    let expected = c.pow(v, crate::Rational::new(-1, 2).unwrap()).unwrap();
    assert_eq!(text(&c, m), text(&c, expected));
    assert_eq!(m, expected);
    crate::generate::one(10_553_704, 5).unwrap_or_else(|f| panic!("{f}"));
}

/// The node signatures that differentiation and substitution skip by: on
/// random expressions, every node's signature holds each descendant's, and
/// `contains` (which skips by them) agrees with a plain walk for every leaf.
#[test]
fn signatures_hold_every_descendant() {
    fn walk(c: &Ctx, e: Id, x: Id) -> bool {
        e == x || c.child_ids(e).iter().any(|&k| walk(c, k, x))
    }
    for seed in 0..200 {
        let mut c = Ctx::new();
        let scope = crate::generate::Scope::new(&mut c);
        let e = crate::generate::Gen::new(seed, 5).expr(&mut c, &scope);
        let mut nodes = vec![e];
        let mut i = 0;
        while i < nodes.len() {
            let n = nodes[i];
            for &k in c.child_ids(n) {
                assert_eq!(c.sig(n) & c.sig(k), c.sig(k), "seed {seed}");
                if !nodes.contains(&k) {
                    nodes.push(k);
                }
            }
            i += 1;
        }
        let mut leaves: Vec<Id> = nodes.iter().copied().filter(|&x| c.is_symbol(x)).collect();
        for k in 0..70 {
            leaves.push(c.param(&format!("absent{k}")));
        }
        for &x in &leaves {
            assert_eq!(c.contains(e, x), walk(&c, e, x), "seed {seed}");
        }
    }
}
