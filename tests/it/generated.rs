//! The emitted integrators against the engine's interpreted evaluation of
//! the same derived equations, their Jacobians against finite differences,
//! and the Jacobi integral along an integration.

use nalgebra::SVector;
use tethys_derive::eval::SplitMix;
use tethys_derive::{Env, Id, Point, parse};
use tethys_generated::emitted::tss::{jacobi, libration, libration_circular};
use tethys_generated::runtime::{Dop853, Options};

/// θ″ and φ″ solved from the derived (1.8) by the engine, with the symbols
/// that a point must give values to.
struct Interpreted {
    rhs: [Id; 2],
    syms: [Id; 9],
}

fn interpreted(d: &mut tethys_model::Derivation, items: [&str; 2]) -> Interpreted {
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
    for (k, name) in items.iter().enumerate() {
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
    let it = interpreted(&mut d, ["θ_reduced", "φ_reduced"]);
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

/// The e = 0 system is emitted from θ_e0 and φ_e0 with e folded in; it must
/// agree with the engine's (1.8) at e = 0, and with the general-e system there.
#[test]
fn circular_system_matches_the_engine_and_the_general_system_at_e_0() {
    let mut d = crate::tss();
    let it = interpreted(&mut d, ["θ_e0", "φ_e0"]);
    let mut rng = SplitMix(7);
    for _ in 0..1000 {
        let mut v: Vec<f64> = (0..9).map(|_| 4.0 * rng.next_f64() - 2.0).collect();
        v[5] = 0.0;
        let point: Point = it.syms.iter().copied().zip(v.iter().copied()).collect();
        let x = SVector::<f64, 4>::new(v[0], v[1], v[2], v[3]);
        let u = libration_circular::InputValues {
            g_tilde: v[6],
            q_tilde_theta: v[7],
            q_tilde_phi: v[8],
        };
        let f = libration_circular::rhs(v[4], &x, &libration_circular::Params {}, &u);
        let general = libration::rhs(
            v[4],
            &x,
            &libration::Params { e: 0.0 },
            &libration::InputValues {
                g_tilde: v[6],
                q_tilde_theta: v[7],
                q_tilde_phi: v[8],
            },
        );
        for idx in [1usize, 3] {
            let want = d.ctx.eval(it.rhs[idx / 2], &point).unwrap();
            for (what, got) in [("circular", f[idx]), ("general", general[idx])] {
                let rel = (got - want).abs() / want.abs().max(1.0);
                assert!(
                    rel < 1e-12,
                    "component {idx}: {what} {got}, engine {want} at {v:?}"
                );
            }
        }
        assert_eq!((f[0], f[2]), (v[1], v[3]));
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

/// The symbols of the time-domain system, parsed in the model's time
/// environment, with a random value for each.
fn time_point(
    d: &mut tethys_model::Derivation,
    rng: &mut SplitMix,
    names: &[&str],
) -> (Vec<Id>, Vec<f64>) {
    let env = crate::model_env(d, "t");
    let ids = names
        .iter()
        .map(|n| parse(&mut d.ctx, &env, n).unwrap())
        .collect();
    let vals = names.iter().map(|_| 0.5 + rng.next_f64()).collect();
    (ids, vals)
}

#[test]
fn mass_matrix_accelerations_satisfy_the_lagrange_equations() {
    use tethys_generated::emitted::tss::orbit_libration as ol;
    let mut d = crate::tss();
    let names = [
        "R", "Ṙ", "ν", "ν̇", "θ", "θ̇", "φ", "φ̇", "S", "Ṡ", "L", "L̇", "f", "m", "μ₂", "Q_R", "Q_ν",
        "Q_θ", "Q_φ", "ρ",
    ];
    let accs = ["R̈", "ν̈", "θ̈", "φ̈"];
    let eqs: Vec<Id> = ["E_R", "E_ν", "E_θ", "E_φ"]
        .iter()
        .map(|n| d.item(n).unwrap().expr)
        .collect();
    let mut rng = SplitMix(3);
    for _ in 0..200 {
        let (ids, v) = time_point(&mut d, &mut rng, &names);
        let (acc_ids, _) = time_point(&mut d, &mut rng, &accs);
        let x = SVector::<f64, 8>::from_column_slice(&v[..8]);
        let p = ol::Params {
            f: v[12],
            m: v[13],
            mu2: 0.2 * v[14],
            q_r: v[15],
            q_nu: v[16],
            q_theta: v[17],
            q_phi: v[18],
            rho: 0.01 * v[19],
        };
        let u = ol::InputValues {
            s: v[8],
            s_dot: v[9],
            l: v[10] + 1.0,
            l_dot: v[11],
        };
        let a = ol::accelerations(0.0, &x, &p, &u).expect("a regular mass matrix");
        let mut point: Point = ids.iter().copied().zip(v.iter().copied()).collect();
        // The model's values must be those the generated code was given.
        point.insert(ids[14], p.mu2);
        point.insert(ids[19], p.rho);
        point.insert(ids[10], u.l);
        for (k, &id) in acc_ids.iter().enumerate() {
            point.insert(id, a[k]);
        }
        for (k, &e) in eqs.iter().enumerate() {
            let r = d.ctx.eval(e, &point).unwrap();
            assert!(
                r.abs() < 1e-9,
                "E_{k} = {r:e} at the generated accelerations"
            );
        }
    }
}

#[test]
fn generated_control_forces_match_the_engine() {
    use tethys_generated::emitted::tss::controls;
    let mut d = crate::tss();
    let names = [
        "R", "Ṙ", "ν", "ν̇", "θ", "θ̇", "φ", "φ̇", "S", "Ṡ", "S̈", "L", "L̇", "L̈", "f", "m", "μ₂", "ρ",
    ];
    let qs = [
        d.item("Q_S_control").unwrap().expr,
        d.item("Q_L_control").unwrap().expr,
    ];
    let mut rng = SplitMix(5);
    for _ in 0..200 {
        let (ids, v) = time_point(&mut d, &mut rng, &names);
        let x = SVector::<f64, 8>::from_column_slice(&v[..8]);
        let p = controls::Params {
            f: v[14],
            m: v[15],
            mu2: v[16],
            rho: v[17],
        };
        let u = controls::InputValues {
            s: v[8],
            s_ddot: v[10],
            l: v[11],
            l_dot: v[12],
            l_ddot: v[13],
        };
        let got = controls::eval(0.0, &x, &p, &u);
        let point: Point = ids.iter().copied().zip(v.iter().copied()).collect();
        for k in 0..2 {
            let want = d.ctx.eval(qs[k], &point).unwrap();
            assert!(
                (got[k] - want).abs() <= 1e-12 * want.abs().max(1.0),
                "control {k}: generated {}, engine {want}",
                got[k]
            );
        }
    }
}

/// Checks an emitted Jacobian of a first-order system against central
/// differences of its right-hand side at `x`, column by column.
pub fn assert_jacobian_matches_differences<const N: usize>(
    rhs: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
    jac: &nalgebra::SMatrix<f64, N, N>,
    x: &SVector<f64, N>,
) {
    for k in 0..N {
        let h = 1e-6 * x[k].abs().max(1.0);
        let mut xp = *x;
        let mut xm = *x;
        xp[k] += h;
        xm[k] -= h;
        let fd = (rhs(&xp) - rhs(&xm)) / (2.0 * h);
        for i in 0..N {
            let scale = fd[i].abs().max(jac[(i, k)].abs()).max(1.0);
            assert!(
                (fd[i] - jac[(i, k)]).abs() <= 1e-6 * scale,
                "∂f{i}/∂x{k}: emitted {}, differences {} at x = {x:?}",
                jac[(i, k)],
                fd[i]
            );
        }
    }
}

#[test]
fn generated_mass_system_jacobian_matches_finite_differences() {
    use tethys_generated::emitted::tss::orbit_libration as ol;
    use tethys_generated::runtime::System;
    let mut rng = SplitMix(8);
    let mut uniform = |lo: f64, hi: f64| lo + (hi - lo) * rng.next_f64();
    for _ in 0..100 {
        let mut x = SVector::<f64, 8>::from_fn(|_, _| uniform(0.3, 1.7));
        // M loses rank as cos φ → 0 (the θ row scales with cos²φ), where
        // differences stop being accurate, so φ stays away from π/2.
        x[6] = uniform(-1.2, 1.2);
        let p = ol::Params {
            f: uniform(0.5, 1.5),
            m: uniform(0.5, 1.5),
            mu2: uniform(0.1, 0.3),
            q_r: uniform(-1.0, 1.0),
            q_nu: uniform(-1.0, 1.0),
            q_theta: uniform(-1.0, 1.0),
            q_phi: uniform(-1.0, 1.0),
            rho: uniform(0.001, 0.01),
        };
        let s = uniform(0.3, 1.0);
        let u = ol::InputValues {
            s,
            s_dot: uniform(-1.0, 1.0),
            l: s + uniform(0.0, 1.0),
            l_dot: uniform(-1.0, 1.0),
        };
        let sys = ol::System {
            params: p,
            inputs: move |_t: f64| u,
        };
        let jac = ol::jacobian(0.0, &x, &p, &u).expect("a regular mass matrix");
        let rhs = |y: &SVector<f64, 8>| sys.clone().rhs(0.0, y);
        assert_jacobian_matches_differences(rhs, &jac, &x);
        // The first-order rows are the identity on the velocities.
        assert_eq!(jac[(0, 1)], 1.0);
        assert_eq!(jac[(0, 0)], 0.0);
    }
}
