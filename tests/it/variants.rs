//! The two variants of the paper's model, `tss_j2` (Earth's J₂ in V) and
//! `tss_drag` (aerodynamic drag on the sub-satellite), checked numerically
//! through their emitted code, and the model-language operations `partial`
//! and `abbreviate` that they use.

use nalgebra::SVector;
use tethys_derive::eval::SplitMix;
use tethys_derive::{Env, Id, Point, parse, text};
use tethys_generated::emitted::{tss, tss_drag, tss_j2};
use tethys_model::Derivation;

/// Derives a model of `model/models/` afresh; each is a few tens of milliseconds.
fn derive(path: &str) -> Derivation {
    tethys_model::run_file(&crate::root().join(path), path).unwrap_or_else(|e| panic!("{e}"))
}

/// The ids of `names` in the model's time environment.
fn ids(d: &mut Derivation, names: &[&str]) -> Vec<Id> {
    let env = crate::model_env(d, "t");
    names
        .iter()
        .map(|n| parse(&mut d.ctx, &env, n).unwrap_or_else(|e| panic!("{n}: {e}")))
        .collect()
}

/// A uniform value in `[lo, hi)`.
fn uniform(rng: &mut SplitMix, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.next_f64()
}

// ----- tss_j2 ---------------------------------------------------------------

/// Earth-like values in SI units: circular orbits and a 1 m tether,
/// short enough that the gravity gradient on the tether changes R̈ by a
/// relative 1e-13, far below the J₂ effect of 1e-3 that is measured.
const MU_EARTH: f64 = 3.986_004_418e14;
const R_EARTH: f64 = 6.378_137e6;
const J2: f64 = 1.082_63e-3;

// The parameter structs below end in `..Default::default()` so that a new
// parameter of tss_j2.model declared with its value, as in the README's
// walkthrough, leaves these tests compiling, with that parameter at its
// default.
#[allow(clippy::needless_update)]
fn j2_params(j2: f64) -> tss_j2::orbit_libration::Params {
    tss_j2::orbit_libration::Params {
        f: MU_EARTH,
        j2,
        m: 1000.0,
        mu2: 0.1,
        q_nu: 0.0,
        q_phi: 0.0,
        q_r: 0.0,
        q_theta: 0.0,
        r_e: R_EARTH,
        rho: 0.0,
        ..Default::default()
    }
}

/// A circular equatorial orbit of radius `r` at the rate `nu_dot`, the
/// tether radial and at rest in the orbiting frame.
fn circular(r: f64, nu_dot: f64) -> SVector<f64, 8> {
    SVector::<f64, 8>::from_column_slice(&[r, 0.0, 0.3, nu_dot, 0.0, 0.0, 0.0, 0.0])
}

#[test]
fn j2_circular_orbit_has_no_radial_acceleration_at_the_j2_mean_motion() {
    for r in [R_EARTH + 3.0e5, R_EARTH + 8.0e5, 4.2e7] {
        circular_orbit_at(r);
    }
}

/// The checks of the test above at one orbit radius `r`.
fn circular_orbit_at(r: f64) {
    use tss_j2::orbit_libration as ol;
    let kepler = (MU_EARTH / r.powi(3)).sqrt();
    let n_j2 = (MU_EARTH / r.powi(3) * (1.0 + 1.5 * J2 * (R_EARTH / r).powi(2))).sqrt();
    let u = ol::InputValues {
        l: 0.0,
        l_dot: 0.0,
        s: 1.0,
        s_dot: 0.0,
    };
    let p = j2_params(J2);
    let g = MU_EARTH / (r * r);
    let a = ol::accelerations(0.0, &circular(r, n_j2), &p, &u).expect("a regular mass matrix");
    // Every acceleration vanishes on the J₂ circular orbit: R̈ to the gravity
    // gradient of a 1 m tether, ν̈, θ̈ and φ̈ by symmetry.
    assert!(a[0].abs() < 1e-10 * g, "R̈ = {} at the J₂ mean motion", a[0]);
    for k in 1..4 {
        assert!(a[k].abs() < 1e-12, "acceleration {k} = {}", a[k]);
    }
    // At the Kepler rate the J₂ term is unbalanced: R̈ = −(3/2) J₂ r_E²/R² g,
    // which a wrong sign or factor of the J₂ term would miss.
    let a = ol::accelerations(0.0, &circular(r, kepler), &p, &u).unwrap();
    let want = -1.5 * J2 * (R_EARTH / r).powi(2) * g;
    assert!(
        (a[0] - want).abs() < 1e-6 * want.abs(),
        "R̈ = {} at the Kepler rate, want {want}",
        a[0]
    );
    // Without J₂ the Kepler rate is the circular one again.
    let a = ol::accelerations(0.0, &circular(r, kepler), &j2_params(0.0), &u).unwrap();
    assert!(a[0].abs() < 1e-10 * g, "R̈ = {} with J₂ = 0", a[0]);
}

#[test]
#[allow(clippy::needless_update)]
fn j2_system_at_zero_j2_is_the_papers() {
    // The variant must reduce to tss.model's six-coordinate system when J₂
    // vanishes, at random states, forces and tether lengths.
    let mut rng = SplitMix(11);
    for _ in 0..200 {
        let v: Vec<f64> = (0..8).map(|_| uniform(&mut rng, 0.5, 1.5)).collect();
        let x = SVector::<f64, 8>::from_column_slice(&v);
        let (s, l) = (uniform(&mut rng, 0.5, 1.5), uniform(&mut rng, 0.5, 1.5));
        let (ds, dl) = (uniform(&mut rng, -1.0, 1.0), uniform(&mut rng, -1.0, 1.0));
        let q: Vec<f64> = (0..4).map(|_| uniform(&mut rng, -1.0, 1.0)).collect();
        let pj = tss_j2::orbit_libration::Params {
            f: 2.0,
            j2: 0.0,
            m: 3.0,
            mu2: 0.2,
            q_nu: q[1],
            q_phi: q[3],
            q_r: q[0],
            q_theta: q[2],
            r_e: 0.9,
            rho: 0.05,
            ..Default::default()
        };
        let pt = tss::orbit_libration::Params {
            f: pj.f,
            m: pj.m,
            mu2: pj.mu2,
            q_r: pj.q_r,
            q_nu: pj.q_nu,
            q_theta: pj.q_theta,
            q_phi: pj.q_phi,
            rho: pj.rho,
        };
        let uj = tss_j2::orbit_libration::InputValues {
            l,
            l_dot: dl,
            s,
            s_dot: ds,
        };
        let ut = tss::orbit_libration::InputValues {
            l,
            l_dot: dl,
            s,
            s_dot: ds,
        };
        let a = tss_j2::orbit_libration::accelerations(0.0, &x, &pj, &uj).unwrap();
        let b = tss::orbit_libration::accelerations(0.0, &x, &pt, &ut).unwrap();
        assert!(
            (a - b).norm() <= 1e-12 * b.norm().max(1.0),
            "tss_j2 at J₂ = 0 gives {a:?}, tss gives {b:?}"
        );
    }
}

// ----- tss_drag -------------------------------------------------------------

/// Random drag parameters; `omega_a` is the atmosphere's rotation rate.
fn drag_params(rng: &mut SplitMix, omega_a: f64) -> tss_drag::drag::Params {
    tss_drag::drag::Params {
        a_d: uniform(rng, 0.5, 1.5),
        c_d: uniform(rng, 2.0, 2.4),
        h_a: uniform(rng, 0.5, 1.5),
        m: uniform(rng, 1.0, 2.0),
        mu2: uniform(rng, 0.1, 0.3),
        omega_a,
        r_e: uniform(rng, 3.0, 4.0),
        rho: uniform(rng, 0.01, 0.05),
        rho0: uniform(rng, 0.5, 1.5),
    }
}

/// A random state `(R, ν, S, L, θ, φ)` and its rates, in the ranges of a
/// tether a few tenths of the orbit radius long.
fn drag_state(rng: &mut SplitMix) -> ([f64; 6], [f64; 6]) {
    let pi = std::f64::consts::PI;
    let q = [
        uniform(rng, 5.0, 8.0),
        uniform(rng, -pi, pi),
        uniform(rng, 0.5, 1.5),
        uniform(rng, 0.5, 1.5),
        uniform(rng, -pi, pi),
        uniform(rng, -1.2, 1.2),
    ];
    let qd = std::array::from_fn(|_| uniform(rng, -1.0, 1.0));
    (q, qd)
}

/// M₂'s inertial position, written here by hand from the geometry (G at
/// R e_r, M₂ at S − c along the tether) and independently of the model.
fn m2_position(q: &[f64; 6], p: &tss_drag::drag::Params) -> [f64; 3] {
    let [r, nu, s, l, theta, phi] = *q;
    let mu3 = p.rho * l / p.m;
    let ell = s - (p.mu2 * s + mu3 * l / 2.0);
    // The tether direction, rotated from the orbiting frame by ν.
    let (er, enu, ez) = (phi.cos() * theta.cos(), phi.cos() * theta.sin(), phi.sin());
    let (sn, cn) = nu.sin_cos();
    [
        r * cn + ell * (er * cn - enu * sn),
        r * sn + ell * (er * sn + enu * cn),
        ell * ez,
    ]
}

/// The position moved by `h` along `dir` in the coordinates.
fn moved(q: &[f64; 6], dir: &[f64; 6], h: f64) -> [f64; 6] {
    std::array::from_fn(|i| q[i] + h * dir[i])
}

/// The central difference of M₂'s position along `dir`.
fn position_derivative(q: &[f64; 6], dir: &[f64; 6], p: &tss_drag::drag::Params) -> [f64; 3] {
    let h = 1e-6;
    let a = m2_position(&moved(q, dir, h), p);
    let b = m2_position(&moved(q, dir, -h), p);
    std::array::from_fn(|i| (a[i] - b[i]) / (2.0 * h))
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The drag force on M₂ and the air velocity w it depends on, from the
/// hand-written position.
fn drag_force(q: &[f64; 6], qd: &[f64; 6], p: &tss_drag::drag::Params) -> ([f64; 3], [f64; 3]) {
    let r2 = m2_position(q, p);
    let v2 = position_derivative(q, qd, p);
    let w = [v2[0] + p.omega_a * r2[1], v2[1] - p.omega_a * r2[0], v2[2]];
    let rho_a = p.rho0 * (-(dot(&r2, &r2).sqrt() - p.r_e) / p.h_a).exp();
    let k = 0.5 * p.c_d * p.a_d * rho_a * dot(&w, &w).sqrt();
    ([-k * w[0], -k * w[1], -k * w[2]], w)
}

fn emitted_drag(q: &[f64; 6], qd: &[f64; 6], p: &tss_drag::drag::Params) -> [f64; 6] {
    let x =
        SVector::<f64, 8>::from_column_slice(&[q[0], qd[0], q[1], qd[1], q[4], qd[4], q[5], qd[5]]);
    let u = tss_drag::drag::InputValues {
        l: q[3],
        l_dot: qd[3],
        s: q[2],
        s_dot: qd[2],
    };
    tss_drag::drag::eval(0.0, &x, p, &u)
}

#[test]
fn drag_forces_are_the_virtual_work_of_the_force_on_m2() {
    // D_q = F · ∂r₂/∂q, with r₂ written by hand and differentiated by finite
    // differences: a check of the whole derivation, not of its algebra only.
    let mut rng = SplitMix(21);
    for i in 0..500 {
        let p = drag_params(&mut rng, if i % 2 == 0 { 0.0 } else { 0.2 });
        let (q, qd) = drag_state(&mut rng);
        let (f, _) = drag_force(&q, &qd, &p);
        let got = emitted_drag(&q, &qd, &p);
        let scale = dot(&f, &f).sqrt() * (1.0 + q[0]);
        for (k, &g) in got.iter().enumerate() {
            let unit: [f64; 6] = std::array::from_fn(|j| if j == k { 1.0 } else { 0.0 });
            let want = dot(&f, &position_derivative(&q, &unit, &p));
            assert!(
                (g - want).abs() < 1e-7 * scale,
                "D_{k} = {g}, F · ∂r₂/∂q = {want} at {q:?}, {qd:?}"
            );
        }
    }
}

#[test]
fn drag_power_in_still_air_is_minus_half_cd_a_rho_v_cubed() {
    // In still air (ω_a = 0) the generalised forces dissipate exactly the
    // power of the drag, Σ D_q q̇ = −½ C_D A_D ρ_a |v₂|³ < 0.
    let mut rng = SplitMix(22);
    for _ in 0..500 {
        let p = drag_params(&mut rng, 0.0);
        let (q, qd) = drag_state(&mut rng);
        let d = emitted_drag(&q, &qd, &p);
        let power: f64 = d.iter().zip(&qd).map(|(a, b)| a * b).sum();
        let r2 = m2_position(&q, &p);
        let v2 = position_derivative(&q, &qd, &p);
        let rho_a = p.rho0 * (-(dot(&r2, &r2).sqrt() - p.r_e) / p.h_a).exp();
        let want = -0.5 * p.c_d * p.a_d * rho_a * dot(&v2, &v2).powf(1.5);
        assert!(power < 0.0, "drag power {power} is not dissipative");
        assert!(
            (power - want).abs() < 1e-7 * want.abs(),
            "Σ D_q q̇ = {power}, −½ C_D A ρ_a |v|³ = {want}"
        );
    }
}

#[test]
fn drag_power_in_rotating_air_is_the_force_times_the_inertial_velocity() {
    // In rotating air the power is F · v₂, with F along −w, not −v₂; it is
    // then dissipative in the air's frame, F · w < 0.
    let mut rng = SplitMix(23);
    for _ in 0..500 {
        let omega_a = uniform(&mut rng, -0.5, 0.5);
        let p = drag_params(&mut rng, omega_a);
        let (q, qd) = drag_state(&mut rng);
        let d = emitted_drag(&q, &qd, &p);
        let power: f64 = d.iter().zip(&qd).map(|(a, b)| a * b).sum();
        let (f, w) = drag_force(&q, &qd, &p);
        let want = dot(&f, &position_derivative(&q, &qd, &p));
        assert!(
            (power - want).abs() < 1e-7 * dot(&f, &f).sqrt() * (1.0 + dot(&w, &w).sqrt()),
            "Σ D_q q̇ = {power}, F · v₂ = {want}"
        );
        assert!(dot(&f, &w) < 0.0);
    }
}

/// The state, parameters and inputs of the emitted drag mass-matrix system at
/// the configuration `(q, q̇)` of [`drag_state`], with gravity `f`.
fn drag_system_point(
    dp: &tss_drag::drag::Params,
    q: &[f64; 6],
    qd: &[f64; 6],
    f: f64,
) -> (
    SVector<f64, 8>,
    tss_drag::orbit_libration::Params,
    tss_drag::orbit_libration::InputValues,
) {
    let x =
        SVector::<f64, 8>::from_column_slice(&[q[0], qd[0], q[1], qd[1], q[4], qd[4], q[5], qd[5]]);
    let p = tss_drag::orbit_libration::Params {
        a_d: dp.a_d,
        c_d: dp.c_d,
        f,
        h_a: dp.h_a,
        m: dp.m,
        mu2: dp.mu2,
        omega_a: dp.omega_a,
        r_e: dp.r_e,
        rho: dp.rho,
        rho0: dp.rho0,
    };
    let u = tss_drag::orbit_libration::InputValues {
        l: q[3],
        l_dot: qd[3],
        s: q[2],
        s_dot: qd[2],
    };
    (x, p, u)
}

#[test]
fn drag_mass_system_and_controls_match_the_engine() {
    // The emitted accelerations satisfy the engine's Lagrange equations with
    // drag, and the emitted control forces are the engine's, at random points.
    use tss_drag::{controls, orbit_libration as ol};
    let mut d = derive("model/models/tss_drag.model");
    let names = [
        "R", "Ṙ", "ν", "ν̇", "θ", "θ̇", "φ", "φ̇", "S", "Ṡ", "S̈", "L", "L̇", "L̈", "f", "m", "μ₂", "ρ",
        "ρ₀", "r_E", "H_a", "ω_a", "C_D", "A_D", "R̈", "ν̈", "θ̈", "φ̈",
    ];
    let sym = ids(&mut d, &names);
    let eqs: Vec<Id> = ["E_R", "E_ν", "E_θ", "E_φ", "Q_S_control", "Q_L_control"]
        .iter()
        .map(|n| d.item(n).unwrap().expr)
        .collect();
    let mut rng = SplitMix(24);
    for i in 0..200 {
        let dp = drag_params(&mut rng, if i % 2 == 0 { 0.0 } else { 0.3 });
        let (q, qd) = drag_state(&mut rng);
        let (sdd, ldd) = (uniform(&mut rng, -1.0, 1.0), uniform(&mut rng, -1.0, 1.0));
        let f = uniform(&mut rng, 50.0, 150.0);
        let (x, p, u) = drag_system_point(&dp, &q, &qd, f);
        let a = ol::accelerations(0.0, &x, &p, &u).expect("a regular mass matrix");
        let pc = controls::Params {
            a_d: p.a_d,
            c_d: p.c_d,
            f: p.f,
            h_a: p.h_a,
            m: p.m,
            mu2: p.mu2,
            omega_a: p.omega_a,
            r_e: p.r_e,
            rho: p.rho,
            rho0: p.rho0,
        };
        let uc = controls::InputValues {
            l: q[3],
            l_ddot: ldd,
            l_dot: qd[3],
            s: q[2],
            s_ddot: sdd,
            s_dot: qd[2],
        };
        let qc = controls::eval(0.0, &x, &pc, &uc);
        let vals = [
            q[0], qd[0], q[1], qd[1], q[4], qd[4], q[5], qd[5], q[2], qd[2], sdd, q[3], qd[3], ldd,
            f, p.m, p.mu2, p.rho, p.rho0, p.r_e, p.h_a, p.omega_a, p.c_d, p.a_d, a[0], a[1], a[2],
            a[3],
        ];
        let point: Point = sym.iter().copied().zip(vals).collect();
        let scale = f * p.m;
        for (k, &e) in eqs[..4].iter().enumerate() {
            let r = d.ctx.eval(e, &point).unwrap();
            assert!(
                r.abs() < 1e-9 * scale,
                "E_{k} = {r:e} at the emitted accelerations"
            );
        }
        for k in 0..2 {
            let want = d.ctx.eval(eqs[4 + k], &point).unwrap();
            assert!(
                (qc[k] - want).abs() <= 1e-11 * want.abs().max(scale),
                "control {k}: emitted {}, engine {want}",
                qc[k]
            );
        }
    }
}

// ----- the model-language operations ----------------------------------------

const LANGUAGE: &str = "model ops
coordinates x y
parameters a
let E = a x² ẏ + sin y
step dE = partial(E, x, ẏ, a)
step E_y = partial(E, y)
step k = abbreviate(√(a + x² + ẏ²))
step k_rate = simplify(d/dt(k))
let k_sq = k²
";

#[test]
fn drag_mass_system_jacobian_matches_finite_differences() {
    // Drag makes the forces depend on every velocity through |w| and on R
    // through the atmosphere, so the Jacobian has no structural shortcut.
    use tethys_generated::runtime::System;
    use tss_drag::orbit_libration as ol;
    let mut rng = SplitMix(31);
    for i in 0..100 {
        let dp = drag_params(&mut rng, if i % 2 == 0 { 0.0 } else { 0.3 });
        let (q, qd) = drag_state(&mut rng);
        let f = uniform(&mut rng, 50.0, 150.0);
        let (x, p, u) = drag_system_point(&dp, &q, &qd, f);
        let sys = ol::System {
            params: p,
            inputs: move |_t: f64| u,
        };
        let jac = ol::jacobian(0.0, &x, &p, &u).expect("a regular mass matrix");
        crate::generated::assert_jacobian_matches_differences(
            |y| sys.clone().rhs(0.0, y),
            &jac,
            &x,
        );
    }
}

#[test]
fn partial_differentiates_by_coordinates_velocities_and_parameters() {
    let d = tethys_model::run_source("ops.model", LANGUAGE).unwrap_or_else(|e| panic!("{e}"));
    let got = |n: &str| text(&d.ctx, d.item(n).unwrap().expr);
    // Several symbols bind one result each, named after the symbol.
    // The printer writes ẏ as y and a combining dot.
    assert_eq!(got("dE_x"), "2 a x y\u{307}");
    assert_eq!(got("dE_ẏ"), "a x²");
    assert_eq!(got("dE_a"), "y\u{307} x²");
    // One symbol binds the name itself; ẏ is held fixed when y varies.
    assert_eq!(got("E_y"), "cos y");
    let names: Vec<&str> = d.items.iter().map(|i| i.name.as_str()).collect();
    assert!(!names.contains(&"dE"));
    // A derivative by something that is not a symbol is an error at it.
    let bad = LANGUAGE.replace("partial(E, y)", "partial(E, y + 1)");
    let e = tethys_model::run_source("ops.model", &bad).unwrap_err();
    assert_eq!(e.pos.line, 6, "{e}");
    assert!(e.message.contains("`y + 1`"), "{e}");
}

#[test]
fn abbreviate_keeps_one_atom_with_chain_rule_derivatives() {
    let mut d = tethys_model::run_source("ops.model", LANGUAGE).unwrap_or_else(|e| panic!("{e}"));
    let k = d.item("k").unwrap().expr;
    // The abbreviation is one application of the symbols it reads, x and ẏ,
    // which are its formal parameters, so it prints as its bare name (as the
    // paper writes a function of the state) and parses back to itself.
    assert_eq!(text(&d.ctx, k), "k");
    let env = Env::new("t", &["x", "y"], &["a"]);
    assert_eq!(tethys_derive::parse(&mut d.ctx, &env, "k").unwrap(), k);
    // Its time derivative follows by the chain rule through x and ẏ.
    let rate = d.item("k_rate").unwrap().expr;
    let rate_text = text(&d.ctx, rate);
    assert!(
        rate_text.contains("∂k/∂x") && rate_text.contains("y\u{308}"),
        "{rate_text}"
    );
    // Expanded, it is the expression it stands for, derivatives included.
    let coords = ["x", "y"];
    let env = Env::new("t", &coords, &["a"]);
    for (name, want) in [
        ("k", "√(a + x² + ẏ²)"),
        ("k_sq", "a + x² + ẏ²"),
        ("k_rate", "(x ẋ + ẏ ÿ)/√(a + x² + ẏ²)"),
    ] {
        let e = d.item(name).unwrap().expr;
        let got = d.ctx.expand_definitions(e).unwrap();
        let want = parse(&mut d.ctx, &env, want).unwrap();
        let proof = d.ctx.prove_equal(got, want, 50).unwrap();
        assert!(proof.holds(), "{name}: residual {}", proof.residual);
    }
}
