//! The analytic solution (2.3) of the linearised equations (2.1), fitted to an initial state.
//!
//! With p̃″ = δp̃ (2.4), the substitution θ = −(2/3)G̃ + u/p̃ turns (2.1) into
//! u″ + (3 − δ)u = p̃Q̃_θ = Q̂_θ, and φ = v/p̃ turns it into v″ + (4 − δ)v = Q̂_φ. Hence
//! u = u0 cos δ_θν + (u0′/δ_θ) sin δ_θν + (1/δ_θ)∫₀^ν sin δ_θ(ν − τ) Q̂_θ(τ) dτ, which is
//! (2.3) with C sin φ1 = u0 and C δ_θ cos φ1 = u0′.
//!
//! For a constant Q̃ the convolution has a closed form: w = ∫₀^ν sin k(ν − τ) p̃(τ) dτ / k
//! solves w″ + k²w = p̃ with w(0) = w′(0) = 0, and since p̃″ = δp̃ a particular solution
//! is p̃/(k² + δ). With k² + δ = 3 (θ) or 4 (φ) this gives
//! w = [p̃ − cos kν − (G̃0/k) sin kν]/(k² + δ).

use crate::cases::Case;
use crate::simulate::InitialState;
use anyhow::{Result, anyhow, bail};
use tethys_generated::emitted::tss::linear;
use tethys_generated::runtime::{Dop853, Options};

/// The constants of (2.3) for one case and initial state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Analytic {
    /// δ of (2.2).
    pub delta: f64,
    /// G̃(0).
    pub g0: f64,
    /// δ_θ = √(3 − δ).
    pub k_theta: f64,
    /// δ_φ = √(4 − δ).
    pub k_phi: f64,
    /// C of (2.3).
    pub c: f64,
    /// φ1 of (2.3).
    pub phi1: f64,
    /// D of (2.3).
    pub d: f64,
    /// φ2 of (2.3).
    pub phi2: f64,
    /// The constant Q̃_θ.
    pub q_theta: f64,
    /// The constant Q̃_φ.
    pub q_phi: f64,
}

impl Analytic {
    /// Fits C, φ1, D, φ2 of (2.3) to the state at ν = 0 (where p̃ = 1 and the integrals vanish).
    pub fn fit(case: &Case, x0: InitialState, q_theta: f64, q_phi: f64) -> Result<Self> {
        let law = case.profile.law();
        let delta = law.delta();
        if delta >= 3.0 {
            bail!("(2.3) needs δ < 3, got {delta}");
        }
        let g0 = law.g0();
        let (k_theta, k_phi) = ((3.0 - delta).sqrt(), (4.0 - delta).sqrt());
        // θ(0) = −(2/3)G̃0 + u0 and θ′(0) = −(2/3)G̃′(0) + u0′ − G̃0 u0, with G̃′ = δ − G̃² (2.2);
        // the convolution term contributes neither to u(0) nor to u′(0).
        let u0 = x0.theta + 2.0 / 3.0 * g0;
        let du0 = x0.dtheta + 2.0 / 3.0 * (delta - g0 * g0) + g0 * u0;
        let v0 = x0.phi;
        let dv0 = x0.dphi + g0 * v0;
        let (c, phi1) = amp_phase(u0, du0 / k_theta);
        let (d, phi2) = amp_phase(v0, dv0 / k_phi);
        Ok(Self {
            delta,
            g0,
            k_theta,
            k_phi,
            c,
            phi1,
            d,
            phi2,
            q_theta,
            q_phi,
        })
    }

    /// (θ, φ) of (2.3) at ν.
    pub fn eval(&self, case: &Case, nu: f64) -> Result<(f64, f64)> {
        let s = case.profile.law().eval(nu)?;
        let conv =
            |k: f64| (s.p - (k * nu).cos() - self.g0 / k * (k * nu).sin()) / (k * k + self.delta);
        let u = self.c * (self.k_theta * nu + self.phi1).sin() + self.q_theta * conv(self.k_theta);
        let v = self.d * (self.k_phi * nu + self.phi2).sin() + self.q_phi * conv(self.k_phi);
        Ok((-2.0 / 3.0 * s.g + u / s.p, v / s.p))
    }
}

/// C and φ with C sin φ = a and C cos φ = b.
fn amp_phase(a: f64, b: f64) -> (f64, f64) {
    (a.hypot(b), a.atan2(b))
}

/// The largest differences between (2.3) and the integrated (2.1) over the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agreement {
    /// max |θ_analytic − θ_integrated|.
    pub theta: f64,
    /// max |φ_analytic − φ_integrated|.
    pub phi: f64,
    /// max |θ| of the solution, for scale.
    pub theta_scale: f64,
    /// max |φ| of the solution, for scale.
    pub phi_scale: f64,
    /// Right-hand-side calls of the integrator.
    pub rhs_evals: u64,
}

impl Agreement {
    /// The larger of the two differences.
    pub fn max(&self) -> f64 {
        self.theta.max(self.phi)
    }
}

/// Integrates (2.1) (`tss::linear`) with constant Q̃ and compares it with (2.3) at `k` points.
pub fn compare(
    case: &Case,
    x0: InitialState,
    q_theta: f64,
    q_phi: f64,
    k: usize,
) -> Result<Agreement> {
    let a = Analytic::fit(case, x0, q_theta, q_phi)?;
    let inputs = |nu: f64| linear::InputValues {
        g_tilde: case.profile.g_tilde(nu).unwrap_or(f64::NAN),
        q_tilde_phi: q_phi,
        q_tilde_theta: q_theta,
    };
    let mut sys = linear::System {
        params: linear::Params {},
        inputs,
    };
    // The tolerances are tighter than the default so that the integrator's own error is
    // well below the 1e-8 agreement the comparison is meant to demonstrate.
    let opts = Options::with_tolerances(1e-12, 1e-14);
    let sol = Dop853::new(opts)
        .integrate(&mut sys, 0.0, case.nu_f(), x0.to_array().into())
        .map_err(|f| {
            anyhow!(
                "integration of (2.1) for {} failed: {}",
                case.name(),
                f.error
            )
        })?;
    let samples = sol
        .sample_uniform(k)
        .ok_or_else(|| anyhow!("the solution has no dense output"))?;
    let mut g = Agreement {
        theta: 0.0,
        phi: 0.0,
        theta_scale: 0.0,
        phi_scale: 0.0,
        rhs_evals: sol.stats().rhs_evals,
    };
    for (nu, x) in samples {
        let (t, p) = a.eval(case, nu)?;
        g.theta = g.theta.max((t - x[0]).abs());
        g.phi = g.phi.max((p - x[2]).abs());
        g.theta_scale = g.theta_scale.max(x[0].abs());
        g.phi_scale = g.phi_scale.max(x[2].abs());
    }
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cases::{LAWS, LawName, MODES, Mode, SCHEMES, SchemeName};
    use crate::simulate::DEFAULT_INITIAL;

    /// The closed-form convolution equals the integral of (2.3), evaluated by Simpson's rule.
    #[test]
    fn convolution_closed_form_matches_quadrature() {
        for law in LAWS {
            let case =
                Case::new(SchemeName::Intermediate, Mode::Retrieval, law, None, 2.0).unwrap();
            let a = Analytic::fit(&case, DEFAULT_INITIAL, 1.0, 0.0).unwrap();
            let zero = Analytic { q_theta: 0.0, ..a };
            let nu = 0.7 * case.nu_f();
            let (t1, _) = a.eval(&case, nu).unwrap();
            let (t0, _) = zero.eval(&case, nu).unwrap();
            let p = case.profile.law().eval(nu).unwrap().p;
            let closed = (t1 - t0) * p;
            let n = 4000;
            let h = nu / n as f64;
            let f = |tau: f64| {
                (a.k_theta * (nu - tau)).sin() * case.profile.law().eval(tau).unwrap().p / a.k_theta
            };
            let mut sum = f(0.0) + f(nu);
            for i in 1..n {
                sum += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
            }
            let quad = sum * h / 3.0;
            assert!((closed - quad).abs() < 1e-9, "{law:?}: {closed} vs {quad}");
        }
    }

    /// (2.3) fitted to the initial state agrees with the integrated (2.1) to 1e-8 over 20 orbits,
    /// for every law, scheme and mode, with and without a constant Q̃.
    #[test]
    fn analytic_matches_integrator_twenty_orbits() {
        for scheme in SCHEMES {
            for mode in MODES {
                for law in LAWS {
                    let case = Case::new(scheme, mode, law, None, 20.0).unwrap();
                    for (qt, qp) in [(0.0, 0.0), (1e-3, -5e-4)] {
                        let g = compare(&case, DEFAULT_INITIAL, qt, qp, 2001).unwrap();
                        assert!(g.max() <= 1e-8, "{}: Q = ({qt}, {qp}): {g:?}", case.name());
                        assert!(g.phi_scale > 1e-3, "{}: trivial solution", case.name());
                    }
                }
            }
        }
    }

    /// A wrong constant (the misprinted δ_θ = √(3 + δ), say) would be caught: perturbing C fails.
    #[test]
    fn perturbed_constants_disagree() {
        let case = Case::new(
            SchemeName::Crawler,
            Mode::Deployment,
            LawName::Sin,
            None,
            5.0,
        )
        .unwrap();
        let a = Analytic::fit(&case, DEFAULT_INITIAL, 0.0, 0.0).unwrap();
        let b = Analytic {
            d: a.d * (1.0 + 1e-4),
            ..a
        };
        let nu = 1.3;
        let (_, p1) = a.eval(&case, nu).unwrap();
        let (_, p2) = b.eval(&case, nu).unwrap();
        assert!((p1 - p2).abs() > 1e-7);
    }
}
