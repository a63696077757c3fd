//! Behavioural tests of the integrators: accuracy, dense output, statistics and every error path.

use std::f64::consts::PI;

use nalgebra::{SVector, Vector1, Vector2, Vector4};

use super::*;

type V2 = SVector<f64, 2>;

/// x'' = -x, so that x = (cos ν, -sin ν) from (1, 0) at ν = 0.
fn oscillator(_nu: f64, x: &V2) -> V2 {
    Vector2::new(x[1], -x[0])
}

fn exact(nu: f64) -> V2 {
    Vector2::new(nu.cos(), -nu.sin())
}

fn tight() -> Options {
    Options::with_tolerances(1e-12, 1e-12)
}

#[test]
fn dop853_oscillator_over_100_periods_is_accurate() {
    let nu1 = 200.0 * PI;
    let sol = Dop853::new(tight())
        .integrate(&mut oscillator, 0.0, nu1, Vector2::new(1.0, 0.0))
        .unwrap();
    let (nu, x) = sol.last();
    assert!(sol.is_complete());
    assert_eq!(nu, nu1);
    let err = (x - exact(nu1)).amax();
    assert!(err < 1e-9, "error after 100 periods: {err:e}");
}

#[test]
fn dop853_dense_output_matches_exact_solution_between_steps() {
    let nu1 = 20.0 * PI;
    let sol = Dop853::new(tight())
        .integrate(&mut oscillator, 0.0, nu1, Vector2::new(1.0, 0.0))
        .unwrap();
    // 997 points are deliberately incommensurate with the steps, so most
    // fall strictly inside a step.
    let samples = sol.sample_uniform(997).unwrap();
    assert_eq!(samples.len(), 997);
    assert_eq!(samples[0].0, 0.0);
    assert_eq!(samples[996].0, nu1);
    let worst = samples
        .iter()
        .map(|(nu, x)| (x - exact(*nu)).amax())
        .fold(0.0, f64::max);
    assert!(worst < 1e-10, "worst dense-output error: {worst:e}");
    // The interpolant passes through the step endpoints, so sampling at a
    // step boundary agrees with both neighbouring polynomials.
    let nus = sol.step_nus();
    assert_eq!(nus.len(), sol.num_segments() + 1);
    let mid = nus[nus.len() / 2];
    let x = sol.sample(mid).unwrap();
    assert!((x - exact(mid)).amax() < 1e-10);
    assert!(sol.sample(-1e-9).is_none());
    assert!(sol.sample(nu1 + 1e-9).is_none());
    assert!(sol.sample(f64::NAN).is_none());
}

#[test]
fn dopri5_oscillator_is_accurate_and_dense() {
    let nu1 = 20.0 * PI;
    let sol = Dopri5::new(Options::with_tolerances(1e-10, 1e-12))
        .integrate(&mut oscillator, 0.0, nu1, Vector2::new(1.0, 0.0))
        .unwrap();
    let err = (sol.last().1 - exact(nu1)).amax();
    assert!(err < 1e-7, "DOPRI5 error after 10 periods: {err:e}");
    let worst = sol
        .sample_uniform(501)
        .unwrap()
        .iter()
        .map(|(nu, x)| (x - exact(*nu)).amax())
        .fold(0.0, f64::max);
    assert!(worst < 1e-7, "worst DOPRI5 dense-output error: {worst:e}");
    // DOPRI5 is FSAL with free dense output: 6 calls per attempted step plus
    // the initial call and the one of the initial-step estimate.
    let s = sol.stats();
    assert_eq!(s.rhs_evals, 2 + 6 * s.steps());
}

#[test]
fn dop853_counts_calls_as_hairer_does() {
    let dense = Dop853::new(tight())
        .integrate(&mut oscillator, 0.0, 10.0, Vector2::new(1.0, 0.0))
        .unwrap();
    let s = dense.stats();
    assert!(s.accepted > 10);
    // 11 calls per attempted step, 1 more per accepted one (stage 13), 3
    // more for the dense output, plus the initial call and HINIT's.
    assert_eq!(
        s.rhs_evals,
        2 + 11 * s.steps() + s.accepted + 3 * s.accepted
    );
    assert_eq!(dense.num_segments() as u64, s.accepted);

    let sparse = Dop853::new(Options {
        dense: false,
        ..tight()
    })
    .integrate(&mut oscillator, 0.0, 10.0, Vector2::new(1.0, 0.0))
    .unwrap();
    let t = sparse.stats();
    // Dense output only adds calls; it must not change the step sequence.
    assert_eq!((t.accepted, t.rejected), (s.accepted, s.rejected));
    assert_eq!(t.rhs_evals + 3 * t.accepted, s.rhs_evals);
    assert_eq!(sparse.last(), dense.last());
    assert!(!sparse.is_dense());
    assert!(sparse.sample(5.0).is_none());
    assert_eq!(sparse.sample(10.0), Some(sparse.last().1));
    assert!(sparse.sample_uniform(3).is_none());
    assert_eq!(sparse.sample_uniform(2).unwrap().len(), 2);
}

#[test]
fn backward_integration_retraces_the_solution() {
    let (nu0, nu1) = (10.0, -5.0);
    for sol in [
        Dop853::new(tight()).integrate(&mut oscillator, nu0, nu1, exact(nu0)),
        Dopri5::new(tight()).integrate(&mut oscillator, nu0, nu1, exact(nu0)),
    ] {
        let sol = sol.unwrap();
        let (nu, x) = sol.last();
        assert_eq!(nu, nu1);
        assert!((x - exact(nu1)).amax() < 1e-9, "{x}");
        for (nu, x) in sol.sample_uniform(101).unwrap() {
            assert!((x - exact(nu)).amax() < 1e-9, "at ν = {nu}");
        }
        assert!(sol.sample(10.5).is_none());
        assert!(sol.sample(-5.5).is_none());
    }
}

#[test]
fn zero_length_interval_returns_the_initial_state() {
    let sol = Dop853::default()
        .integrate(&mut oscillator, 3.0, 3.0, Vector2::new(1.0, 2.0))
        .unwrap();
    assert!(sol.is_complete());
    assert_eq!(sol.last(), (3.0, Vector2::new(1.0, 2.0)));
    assert_eq!(sol.stats().rhs_evals, 0);
}

/// A system with state, to check that `System` works for user types and sees every call.
#[derive(Debug, Default)]
struct Counting {
    calls: u64,
}

impl System<1> for Counting {
    fn rhs(&mut self, _nu: f64, x: &Vector1<f64>) -> Vector1<f64> {
        self.calls += 1;
        -x
    }
}

#[test]
fn struct_systems_work_through_the_integrator_trait() {
    fn run<I: Integrator>(i: &I) -> (Solution<1>, u64) {
        let mut sys = Counting::default();
        let sol = i.integrate(&mut sys, 0.0, 2.0, Vector1::new(1.0)).unwrap();
        (sol, sys.calls)
    }
    for (sol, calls) in [run(&Dop853::new(tight())), run(&Dopri5::new(tight()))] {
        assert_eq!(sol.stats().rhs_evals, calls);
        assert!((sol.last().1[0] - (-2f64).exp()).abs() < 1e-11);
    }
}

#[test]
fn step_limit_error_keeps_the_partial_solution() {
    let opts = Options {
        max_steps: 10,
        ..tight()
    };
    let fail = Dop853::new(opts)
        .integrate(&mut oscillator, 0.0, 200.0 * PI, Vector2::new(1.0, 0.0))
        .unwrap_err();
    let IntegrationError::StepLimitExceeded {
        nu,
        target,
        max_steps,
        ref state,
    } = fail.error
    else {
        panic!("expected a step-limit error, got {:?}", fail.error);
    };
    assert_eq!(max_steps, 10);
    assert_eq!(target, 200.0 * PI);
    assert!(nu > 0.0 && nu < target);
    let partial = &fail.partial;
    assert!(!partial.is_complete());
    assert_eq!(partial.stats().steps(), 10);
    assert_eq!(partial.last().0, nu);
    assert_eq!(partial.last().1.as_slice(), state.as_slice());
    // The partial trajectory is still accurate where it exists.
    assert!((partial.last().1 - exact(nu)).amax() < 1e-10);
    assert!(partial.sample(nu * 0.5).is_some());
    assert!(partial.sample(nu * 1.01).is_none());
    let msg = fail.to_string();
    assert!(msg.contains("step limit exceeded at ν = "), "{msg}");
    assert!(msg.contains("10 allowed steps"), "{msg}");
}

#[test]
fn blow_up_is_reported_near_the_singularity() {
    // x' = x² with x(0) = 1 has the solution 1 / (1 - ν), infinite at ν = 1.
    for fail in [
        Dop853::default().integrate(
            &mut |_nu: f64, x: &Vector1<f64>| x.component_mul(x),
            0.0,
            2.0,
            Vector1::new(1.0),
        ),
        Dopri5::default().integrate(
            &mut |_nu: f64, x: &Vector1<f64>| x.component_mul(x),
            0.0,
            2.0,
            Vector1::new(1.0),
        ),
    ] {
        let fail = fail.unwrap_err();
        assert!(
            matches!(
                fail.error,
                IntegrationError::StepSizeUnderflow { .. }
                    | IntegrationError::NonFiniteState { .. }
            ),
            "unexpected error {:?}",
            fail.error
        );
        let nu = fail.error.nu();
        assert!((nu - 1.0).abs() < 1e-3, "reported at ν = {nu}");
        assert!(fail.error.state()[0] > 1e3);
        assert!(!fail.partial.is_complete());
        // The numerical solution may cross ν = 1 by a few ulps of the
        // tolerance before the steps collapse, so only the prefix is fixed.
        assert!(fail.to_string().contains(&format!("at ν = {nu}")), "{fail}");
    }
}

#[test]
fn nan_from_the_rhs_is_a_non_finite_state_error() {
    // The right-hand side is NaN past ν = 0.5, which no step size can avoid.
    let mut sys = |nu: f64, x: &Vector1<f64>| if nu > 0.5 { x * f64::NAN } else { -x };
    let fail = Dop853::default()
        .integrate(&mut sys, 0.0, 1.0, Vector1::new(1.0))
        .unwrap_err();
    let IntegrationError::NonFiniteState { nu, ref state, .. } = fail.error else {
        panic!("expected a non-finite-state error, got {:?}", fail.error);
    };
    assert!(nu <= 0.5 && nu > 0.5 - 1e-9, "reported at ν = {nu}");
    assert!((state[0] - (-nu).exp()).abs() < 1e-9);
    assert_eq!(fail.partial.last().0, nu);
    let msg = fail.to_string();
    assert!(msg.contains("non-finite state at ν = 0.4999999"), "{msg}");
    assert!(msg.contains("expected finite values"), "{msg}");
    // The message carries the last good state with every digit, so the
    // failure can be reproduced from it alone.
    assert!(
        msg.ends_with(&format!(
            "the last good state there is x = [{:?}]",
            state[0]
        )),
        "{msg}"
    );

    // A right-hand side that is non-finite at the initial state fails at once.
    let mut bad = |_nu: f64, x: &Vector1<f64>| x * f64::INFINITY;
    let fail = Dopri5::default()
        .integrate(&mut bad, 0.0, 1.0, Vector1::new(1.0))
        .unwrap_err();
    assert!(matches!(
        fail.error,
        IntegrationError::NonFiniteState {
            nu: 0.0,
            h: 0.0,
            ..
        }
    ));
    assert_eq!(fail.partial.stats().rhs_evals, 1);
}

#[test]
fn h_min_turns_a_needed_small_step_into_an_underflow_error() {
    let opts = Options {
        h_min: 1e-2,
        ..Options::default()
    };
    let fail = Dop853::new(opts)
        .integrate(
            &mut |_nu: f64, x: &Vector1<f64>| x.component_mul(x),
            0.0,
            2.0,
            Vector1::new(1.0),
        )
        .unwrap_err();
    let IntegrationError::StepSizeUnderflow { nu, h, h_floor, .. } = fail.error else {
        panic!("expected an underflow, got {:?}", fail.error);
    };
    assert!(h.abs() < 1e-2 && h_floor == 1e-2);
    assert!(nu > 0.5 && nu < 1.0, "reported at ν = {nu}");
    assert!(fail.to_string().contains("step-size underflow at ν = "));
}

#[test]
fn invalid_options_are_rejected_before_any_call() {
    let x0 = Vector2::new(1.0, 0.0);
    let cases: Vec<(Options, f64, f64, V2, &str)> = vec![
        (Options::with_tolerances(0.0, 1e-12), 0.0, 1.0, x0, "rtol"),
        (Options::with_tolerances(-1e-6, 1e-12), 0.0, 1.0, x0, "rtol"),
        (Options::with_tolerances(1e-17, 1e-12), 0.0, 1.0, x0, "rtol"),
        (
            Options::with_tolerances(f64::NAN, 1e-12),
            0.0,
            1.0,
            x0,
            "rtol",
        ),
        (Options::with_tolerances(1e-8, 0.0), 0.0, 1.0, x0, "atol"),
        (
            Options::with_tolerances(1e-8, f64::INFINITY),
            0.0,
            1.0,
            x0,
            "atol",
        ),
        (Options::default(), 0.0, f64::INFINITY, x0, "nu1"),
        (Options::default(), f64::NAN, 1.0, x0, "nu0"),
        (
            Options::default(),
            0.0,
            1.0,
            Vector2::new(1.0, f64::NAN),
            "x0[1]",
        ),
        (
            Options {
                max_steps: 0,
                ..Options::default()
            },
            0.0,
            1.0,
            x0,
            "max_steps",
        ),
        (
            Options {
                h_init: Some(0.0),
                ..Options::default()
            },
            0.0,
            1.0,
            x0,
            "h_init",
        ),
        (
            Options {
                h_max: Some(-1.0),
                ..Options::default()
            },
            0.0,
            1.0,
            x0,
            "h_max",
        ),
        (
            Options {
                h_min: f64::NAN,
                ..Options::default()
            },
            0.0,
            1.0,
            x0,
            "h_min",
        ),
        (
            Options {
                safety: Some(1.5),
                ..Options::default()
            },
            0.0,
            1.0,
            x0,
            "safety",
        ),
        (
            Options {
                fac_min: Some(0.0),
                ..Options::default()
            },
            0.0,
            1.0,
            x0,
            "fac_min",
        ),
        (
            Options {
                fac_max: Some(0.5),
                ..Options::default()
            },
            0.0,
            1.0,
            x0,
            "fac_max",
        ),
        (
            Options {
                beta: Some(0.3),
                ..Options::default()
            },
            0.0,
            1.0,
            x0,
            "beta",
        ),
    ];
    for (opts, nu0, nu1, x0, field) in cases {
        let mut calls = 0;
        let mut sys = |nu: f64, x: &V2| {
            calls += 1;
            oscillator(nu, x)
        };
        let fail = Dop853::new(opts)
            .integrate(&mut sys, nu0, nu1, x0)
            .unwrap_err();
        let IntegrationError::InvalidOptions { ref name, .. } = fail.error else {
            panic!("{field}: expected invalid options, got {:?}", fail.error);
        };
        assert_eq!(name, field);
        assert_eq!(calls, 0, "{field}: the system was called");
        assert!(!fail.partial.is_complete());
        let msg = fail.to_string();
        assert!(
            msg.starts_with(&format!("invalid options: {field} = ")),
            "{msg}"
        );
        assert!(msg.contains("(expected "), "{msg}");
    }
    // The same validation guards DOPRI5.
    let fail = Dopri5::new(Options::with_tolerances(0.0, 1e-12))
        .integrate(&mut oscillator, 0.0, 1.0, x0)
        .unwrap_err();
    assert!(matches!(
        fail.error,
        IntegrationError::InvalidOptions { .. }
    ));
}

#[test]
fn explicit_initial_step_is_used_and_sign_is_ignored() {
    let opts = Options {
        h_init: Some(-1e-3),
        ..tight()
    };
    let sol = Dop853::new(opts)
        .integrate(&mut oscillator, 0.0, 5.0, Vector2::new(1.0, 0.0))
        .unwrap();
    // Without HINIT there is one call fewer than Hairer's count.
    let s = sol.stats();
    assert_eq!(s.rhs_evals, 1 + 11 * s.steps() + 4 * s.accepted);
    assert!((sol.step_nus()[1] - 1e-3).abs() < 1e-18);
    assert!((sol.last().1 - exact(5.0)).amax() < 1e-11);
}

/// The linearised libration equations with a linear deployment law, as in the benchmark.
///
/// θ'' + 2G(θ' + 1) + 3θ = 0 and φ'' + 2Gφ' + 4φ = 0 with
/// G(ν) = (p_f − 1) / (ν_f + (p_f − 1)ν), for p(ν) = 1 + (p_f − 1)ν/ν_f.
fn libration(nu: f64, x: &Vector4<f64>) -> Vector4<f64> {
    let (pf, nuf) = (10.0, 40.0 * PI);
    let g = (pf - 1.0) / (nuf + (pf - 1.0) * nu);
    Vector4::new(
        x[1],
        -2.0 * g * (x[1] + 1.0) - 3.0 * x[0],
        x[3],
        -2.0 * g * x[3] - 4.0 * x[2],
    )
}

#[test]
fn dop853_libration_case_is_cheap_and_converged() {
    let x0 = Vector4::new(0.1, 0.0, 0.1, 0.0);
    let nu1 = 40.0 * PI;
    let run = |rtol: f64, atol: f64| {
        Dop853::new(Options {
            dense: false,
            ..Options::with_tolerances(rtol, atol)
        })
        .integrate(&mut libration, 0.0, nu1, x0)
        .unwrap()
    };
    let sol = run(1e-10, 1e-12);
    let reference = run(1e-13, 1e-15);
    let calls = sol.stats().rhs_evals;
    assert!(calls < 20_000, "{calls} right-hand-side calls");
    let err = (sol.last().1 - reference.last().1).amax();
    assert!(err < 1e-8, "difference to the rtol-1e-13 run: {err:e}");
}
