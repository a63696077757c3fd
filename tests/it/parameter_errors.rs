//! The physical parameters the paper's conditions exclude are errors that
//! name the condition and its equation, for the README's Reliability list.

use tethys_model::deploy::{Direction, Law, LawSpec, Params, Profile, Scheme};

const KM: f64 = 1000.0;

#[test]
fn mass_fraction_of_the_sub_satellite_outside_0_1() {
    for m2 in [6000.0, 0.0, -1.0] {
        let e = Params::new(5000.0, m2, 7.5e-4).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "invalid parameter m2 = {m2}: sub-satellite mass must satisfy 0 < m2 < m so that μ2 ∈ (0, 1) (eq. 1.1)"
            )
        );
    }
}

#[test]
fn tether_heavier_than_the_rest() {
    // μ₃ = ρL/m = 0.9 leaves μ₁ = 1 − μ₂ − μ₃ < 0 with the paper's μ₂ = 0.17.
    let e = Params::paper().mu3(6000.0 * KM).unwrap_err().to_string();
    assert_eq!(
        e,
        "tether too massive: μ3 = ρL/m = 0.9 must be < 1 − μ2 = 0.83 so that μ1 > 0 (eq. 1.1)"
    );
}

#[test]
fn distance_beyond_the_tether_length() {
    let e = Params::paper()
        .a(30.0 * KM, 20.0 * KM)
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "distance S = 30000 exceeds tether length L = 20000; section 1 and eq. (1.3) require S ≤ L"
    );
}

#[test]
fn final_ratio_of_one() {
    let e = Direction::of("p̃_f", 1.0).unwrap_err().to_string();
    assert_eq!(
        e,
        "invalid parameter p̃_f = 1: a final ratio of exactly 1 is neither deployment nor retrieval, expected p̃_f ≠ 1 (with p̃_f = 1, p̃ of eq. 2.5 stays 1 and the δ range of eq. 2.7 collapses to 0)"
    );
}

#[test]
fn delta_outside_the_range_2_7() {
    let e = Law::new(
        LawSpec::Hyperbolic { delta: 1.0 },
        4.85,
        40.0 * std::f64::consts::PI,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("δ = 1 is outside the admissible range [δ1, δ2] = [-0.000117665"),
        "{e}"
    );
    assert!(
        e.ends_with("of eq. (2.7) (corrected: δ1 = −[arccos(p̃_f^∓1)/ν_f]², δ2 = [arch(p̃_f^±1)/ν_f]²) for deployment (p̃_f > 1); outside it p̃ is not monotone on [0, ν_f]"),
        "{e}"
    );
}

#[test]
fn discriminant_condition_2_11() {
    // A tether so long that the initial state is the root p− of (2.10): the
    // discriminant condition (2.11) on the root p+ fails at ν = 0.
    let params = Params::new(5000.0, 1530.0, 0.0034).unwrap();
    let scheme = Scheme::Crawler {
        s0: 1.7 * KM,
        sf: 42.5 * KM,
        l: 68.0 * KM,
    };
    let e = Profile::new(params, scheme, LawSpec::Linear, 10.0)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(
            "condition end state is the root p+ with Δ > 0 (eq. 2.11, 3.2) violated at ν = 0: 2αp − Kμ2μ3⁰q² = -0.14124"
        ),
        "{e}"
    );
}
