//! The emitted integrators against the engine's interpreted evaluation of
//! the same derived equations, their Jacobians against finite differences,
//! and the Jacobi integral along an integration.

use nalgebra::SVector;
use tethys_derive::eval::SplitMix;
use tethys_derive::{Env, Id, Point, parse};
use tethys_generated::emitted::tss::{jacobi, libration};
use tethys_generated::runtime::{Dop853, Options};

/// θ″ and φ″ solved from the derived (1.8) by the engine, with the symbols
/// that a point must give values to.
struct Interpreted {
    rhs: [Id; 2],
    syms: [Id; 9],
}

fn interpreted(d: &mut tethys_model::Derivation) -> Interpreted {
    let coords: Vec<&str> = d
        .coords
        .iter()
        .map(String::as_str)
        .filter(|c| *c != "ν")
        .collect();
    let env = Env::new("ν", &coords, &["e"]);
    let mut p = |s: &str| parse(&mut d.ctx, &env, s).unwrap();
    let syms = [
        p("θ"),
        p("θ′"),
        p("φ"),
        p("φ′"),
        p("ν"),
        p("e"),
        p("G̃"),
        p("Q̃_θ"),
        p("Q̃_φ"),
    ];
    let unknowns = [p("θ″"), p("φ″")];
    let mut rhs = [syms[0]; 2];
    for (k, name) in ["θ_reduced", "φ_reduced"].iter().enumerate() {
        let e = d.item(name).unwrap().expr;
        let e = d.ctx.expand_definitions(e).unwrap();
        let (a, b) = d.ctx.linear_coefficient(e, unknowns[k]).unwrap();
        let nb = d.ctx.neg(b);
        rhs[k] = d.ctx.div(nb, a).unwrap();
    }
    Interpreted { rhs, syms }
}

#[test]
fn generated_rhs_matches_the_engine_at_1000_points() {
    let mut d = crate::tss();
    let it = interpreted(&mut d);
    let mut rng = SplitMix(42);
    for _ in 0..1000 {
        let v: Vec<f64> = (0..9)
            .map(|i| {
                if i == 5 {
                    0.9 * rng.next_f64()
                } else {
                    4.0 * rng.next_f64() - 2.0
                }
            })
            .collect();
        let point: Point = it.syms.iter().copied().zip(v.iter().copied()).collect();
        let x = SVector::<f64, 4>::new(v[0], v[1], v[2], v[3]);
        let p = libration::Params { e: v[5] };
        let u = libration::InputValues {
            g_tilde: v[6],
            q_tilde_theta: v[7],
            q_tilde_phi: v[8],
        };
        let f = libration::rhs(v[4], &x, &p, &u);
        for (k, idx) in [(0usize, 1usize), (1, 3)] {
            let want = d.ctx.eval(it.rhs[k], &point).unwrap();
            let got = f[idx];
            let rel = (got - want).abs() / want.abs().max(1.0);
            assert!(
                rel < 1e-12,
                "component {idx}: generated {got}, engine {want} at {v:?}"
            );
        }
        assert_eq!(f[0], v[1]);
        assert_eq!(f[2], v[3]);
    }
}

#[test]
fn generated_jacobian_matches_central_differences() {
    let mut rng = SplitMix(7);
    for _ in 0..200 {
        let v: Vec<f64> = (0..9).map(|_| 2.0 * rng.next_f64() - 1.0).collect();
        let x = SVector::<f64, 4>::new(v[0], v[1], v[2], v[3]);
        let p = libration::Params {
            e: 0.5 * v[5].abs(),
        };
        let u = libration::InputValues {
            g_tilde: v[6],
            q_tilde_theta: v[7],
            q_tilde_phi: v[8],
        };
        let j = libration::jacobian(v[4], &x, &p, &u);
        for c in 0..4 {
            let h = 1e-6;
            let mut xp = x;
            let mut xm = x;
            xp[c] += h;
            xm[c] -= h;
            let fd =
                (libration::rhs(v[4], &xp, &p, &u) - libration::rhs(v[4], &xm, &p, &u)) / (2.0 * h);
            for r in 0..4 {
                let err = (j[(r, c)] - fd[r]).abs();
                assert!(
                    err < 1e-6 * (1.0 + fd[r].abs()),
                    "J[{r},{c}] = {}, finite difference {}",
                    j[(r, c)],
                    fd[r]
                );
            }
        }
    }
}

#[test]
fn jacobi_integral_is_conserved_over_20_orbits() {
    // With G̃ = 0, e = 0 and no forces, (1.8) conserves its Jacobi integral.
    let params = libration::Params { e: 0.0 };
    let inputs = |_nu: f64| libration::InputValues::default();
    let mut sys = libration::System { params, inputs };
    let x0 = SVector::<f64, 4>::new(0.3, 0.05, 0.2, 0.0);
    let nu1 = 40.0 * std::f64::consts::PI;
    let sol = Dop853::new(Options::with_tolerances(1e-12, 1e-14))
        .integrate(&mut sys, 0.0, nu1, x0)
        .unwrap();
    let j = |nu: f64, x: &SVector<f64, 4>| {
        jacobi::eval(nu, x, &jacobi::Params {}, &jacobi::InputValues {})
    };
    let j0 = j(0.0, &x0);
    let mut drift: f64 = 0.0;
    for (nu, x) in sol.sample_uniform(2001).unwrap() {
        drift = drift.max((j(nu, &x) - j0).abs());
    }
    assert!(drift < 1e-9, "Jacobi integral drifted by {drift:e}");
    // The motion is not trivial: the angles really move.
    let (_, xf) = sol.last();
    assert!((xf - x0).norm() > 1e-3);
}
