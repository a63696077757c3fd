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
use crate::last::Last;
use crate::simulate::InitialState;
use anyhow::{Result, anyhow, bail};
use nalgebra::SVector;
use tethys_generated::emitted::tss::linear;
use tethys_generated::runtime::{Dop853, Options, sin_cos};
use tethys_model::deploy::LawState;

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
        Ok(self.at(&s, nu, self.free(nu)))
    }

    /// The free oscillations C sin(δ_θν + φ1), D sin(δ_φν + φ2) of u and v at ν, which do
    /// not depend on Q̃: fits that differ only in Q̃ share them.
    pub fn free(&self, nu: f64) -> (f64, f64) {
        (
            self.c * (self.k_theta * nu + self.phi1).sin(),
            self.d * (self.k_phi * nu + self.phi2).sin(),
        )
    }

    /// (θ, φ) of (2.3) at ν from the law's state `s` there and the free oscillations
    /// `free` of [`Analytic::free`].
    pub fn at(&self, s: &LawState, nu: f64, (u_free, v_free): (f64, f64)) -> (f64, f64) {
        let conv = |k: f64| {
            let (sn, cs) = sin_cos(k * nu);
            (s.p - cs - self.g0 / k * sn) / (k * k + self.delta)
        };
        // The convolution vanishes without a force; skipping it saves two sincos calls.
        let forced = |q: f64, k: f64| if q == 0.0 { 0.0 } else { q * conv(k) };
        let u = u_free + forced(self.q_theta, self.k_theta);
        let v = v_free + forced(self.q_phi, self.k_phi);
        (-2.0 / 3.0 * s.g + u / s.p, v / s.p)
    }
}

/// C and φ with C sin φ = a and C cos φ = b.
fn amp_phase(a: f64, b: f64) -> (f64, f64) {
    (a.hypot(b), a.atan2(b))
}

/// A generalised force Q̃(ν) on (2.1): none, constant, or once per orbit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Forcing {
    /// Q̃_θ = Q̃_φ = 0.
    Free,
    /// Constant Q̃_θ, Q̃_φ, for which the convolution of (2.3) has a closed form.
    Constant {
        /// Q̃_θ.
        theta: f64,
        /// Q̃_φ.
        phi: f64,
    },
    /// Q̃_θ = a cos(Ων), Q̃_φ = b sin(Ων): a disturbance that varies along the orbit,
    /// for which (2.3) needs the convolution integral itself.
    Periodic {
        /// a.
        theta: f64,
        /// b.
        phi: f64,
        /// Ω, per radian of ν.
        omega: f64,
    },
}

impl Forcing {
    /// (Q̃_θ, Q̃_φ) at ν.
    pub fn at(&self, nu: f64) -> (f64, f64) {
        match *self {
            Forcing::Free => (0.0, 0.0),
            Forcing::Constant { theta, phi } => (theta, phi),
            Forcing::Periodic { theta, phi, omega } => {
                let (s, c) = sin_cos(omega * nu);
                (theta * c, phi * s)
            }
        }
    }
}

/// The convolution terms w(ν) = (1/k)∫₀^ν sin k(ν − τ) Q̂(τ) dτ of (2.3) for θ and φ on a
/// uniform grid, by three-point Gauss–Legendre quadrature on each grid interval.
///
/// sin k(ν − τ) = sin kν cos kτ − cos kν sin kτ, so w(ν) = [sin kν I_c(ν) − cos kν I_s(ν)]/k
/// with the running integrals I_c = ∫₀^ν cos kτ Q̂ dτ and I_s = ∫₀^ν sin kτ Q̂ dτ, which are
/// accumulated interval by interval: one pass over the grid gives w at every grid point.
/// Gauss–Legendre with three nodes is exact for polynomials of degree 5, so its error
/// on an interval of length h is O(h⁷) times the sixth derivative of the integrand.
pub fn convolution_on_grid(
    case: &Case,
    a: &Analytic,
    forcing: &Forcing,
    k: usize,
) -> Result<Vec<(f64, f64)>> {
    if k < 2 {
        bail!("the convolution grid needs at least 2 points, got {k}");
    }
    const NODES: [(f64, f64); 3] = [
        (-0.774_596_669_241_483_4, 5.0 / 9.0),
        (0.0, 8.0 / 9.0),
        (0.774_596_669_241_483_4, 5.0 / 9.0),
    ];
    let law = case.profile.law();
    let h = case.nu_f() / (k - 1) as f64;
    let half = 0.5 * h;
    let (kt, kp) = (a.k_theta, a.k_phi);
    // The periodic forcing's Ω; the other forcings are evaluated as they are.
    let omega = match *forcing {
        Forcing::Periodic { omega, .. } => Some(omega),
        _ => None,
    };
    // Every node lies at the same offset d from the start ν of its interval, so its sines
    // and cosines follow from those at the grid point by the addition theorem,
    // sin k(ν + d) = sin kν cos kd + cos kν sin kd, to an ulp or two: one sincos per
    // frequency and grid point (which w needs there anyway) instead of one per node.
    let offsets = NODES.map(|(x, _)| half * (1.0 + x));
    let rot = |f: f64| offsets.map(|d| sin_cos(f * d));
    let (rot_t, rot_p) = (rot(kt), rot(kp));
    let rot_q = omega.map(rot);
    let add = |(s, c): (f64, f64), (sd, cd): (f64, f64)| (s * cd + c * sd, c * cd - s * sd);
    // I_c and I_s for θ, then for φ.
    let mut acc = [0.0f64; 4];
    let mut out = Vec::with_capacity(k);
    let w = |(st, ct): (f64, f64), (sp, cp): (f64, f64), acc: &[f64; 4]| {
        (
            (st * acc[0] - ct * acc[1]) / kt,
            (sp * acc[2] - cp * acc[3]) / kp,
        )
    };
    let mut at_lo = (sin_cos(0.0), sin_cos(0.0));
    out.push(w(at_lo.0, at_lo.1, &acc));
    for i in 1..k {
        let (lo, hi) = ((i - 1) as f64 * h, i as f64 * h);
        let q_lo = omega.map(|om| sin_cos(om * lo));
        for (j, (_, wt)) in NODES.into_iter().enumerate() {
            let tau = lo + offsets[j];
            let p = law.eval(tau)?.p;
            let (qt, qp) = match (forcing, q_lo, rot_q) {
                (Forcing::Periodic { theta, phi, .. }, Some(q), Some(r)) => {
                    let (s, c) = add(q, r[j]);
                    (theta * c, phi * s)
                }
                _ => forcing.at(tau),
            };
            let (st, ct) = add(at_lo.0, rot_t[j]);
            let (sp, cp) = add(at_lo.1, rot_p[j]);
            let f = wt * half * p;
            acc[0] += f * qt * ct;
            acc[1] += f * qt * st;
            acc[2] += f * qp * cp;
            acc[3] += f * qp * sp;
        }
        at_lo = (sin_cos(kt * hi), sin_cos(kp * hi));
        out.push(w(at_lo.0, at_lo.1, &acc));
    }
    Ok(out)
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
}

impl Agreement {
    /// The larger of the two differences.
    pub fn max(&self) -> f64 {
        self.theta.max(self.phi)
    }
}

/// The agreement of (2.3) with the integrated (2.1) for each of several forcings.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// One agreement per forcing, in the order given.
    pub agreements: Vec<Agreement>,
    /// Right-hand-side calls of the integrator (one run for all forcings).
    pub rhs_evals: u64,
}

/// The DOP853 tolerances of the report's (2.1) runs: the agreement with (2.3), which is
/// the integrator's error, is then a few 10⁻⁹ at worst (conventional retrieval, where φ
/// grows to 1 rad), below the 10⁻⁸ asked; at rtol 10⁻⁹ it is 2.6·10⁻⁸ there.
pub const RTOL: f64 = 1e-10;
/// See [`RTOL`].
pub const ATOL: f64 = 1e-12;

/// Integrates (2.1) (`tss::linear`) under three forcings side by side, as one 12-state
/// system (the forcings share G̃(ν), which is evaluated once per step stage), at the
/// DOP853 tolerances `(rtol, atol)`, and compares each with (2.3) at `k` points.
pub fn compare(
    case: &Case,
    x0: InitialState,
    forcings: &[Forcing; 3],
    k: usize,
    (rtol, atol): (f64, f64),
) -> Result<Comparison> {
    let fits: Vec<Analytic> = forcings
        .iter()
        .map(|f| {
            let (qt, qp) = match *f {
                Forcing::Constant { theta, phi } => (theta, phi),
                _ => (0.0, 0.0),
            };
            Analytic::fit(case, x0, qt, qp)
        })
        .collect::<Result<_>>()?;
    let law = *case.profile.law();
    let mut inputs = Last::new(|nu| {
        (
            law.g_tilde(nu).unwrap_or(f64::NAN),
            forcings.map(|f| f.at(nu)),
        )
    });
    let rhs = |nu: f64, y: &SVector<f64, 12>| {
        let (g, q) = inputs.at(nu);
        let mut out = SVector::<f64, 12>::zeros();
        for (j, &(qt, qp)) in q.iter().enumerate() {
            let u = linear::InputValues {
                g_tilde: g,
                q_tilde_phi: qp,
                q_tilde_theta: qt,
            };
            let x = y.fixed_rows::<4>(4 * j).into_owned();
            let d = linear::rhs(nu, &x, &linear::Params {}, &u);
            out.fixed_rows_mut::<4>(4 * j).copy_from(&d);
        }
        out
    };
    let mut y0 = SVector::<f64, 12>::zeros();
    for j in 0..3 {
        y0.fixed_rows_mut::<4>(4 * j)
            .copy_from(&SVector::from(x0.to_array()));
    }
    let sol = Dop853::new(Options::with_tolerances(rtol, atol))
        .integrate(&mut { rhs }, 0.0, case.nu_f(), y0)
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
    let convs = forcings
        .iter()
        .zip(&fits)
        .map(|(f, a)| match f {
            Forcing::Periodic { .. } => convolution_on_grid(case, a, f, k).map(Some),
            _ => Ok(None),
        })
        .collect::<Result<Vec<_>>>()?;
    let mut agreements = [Agreement {
        theta: 0.0,
        phi: 0.0,
        theta_scale: 0.0,
        phi_scale: 0.0,
    }; 3];
    // One pass over the samples: the law's state and the free oscillations, which all
    // three fits share (they differ only in Q̃), are evaluated once per sample.
    for (i, (nu, y)) in samples.iter().enumerate() {
        let s = law.eval(*nu)?;
        let free = fits[0].free(*nu);
        for (j, (g, a)) in agreements.iter_mut().zip(&fits).enumerate() {
            let same =
                (a.c, a.phi1, a.d, a.phi2) == (fits[0].c, fits[0].phi1, fits[0].d, fits[0].phi2);
            let (mut t, mut p) = a.at(&s, *nu, if same { free } else { a.free(*nu) });
            if let Some(c) = &convs[j] {
                t += c[i].0 / s.p;
                p += c[i].1 / s.p;
            }
            let (xt, xp) = (y[4 * j], y[4 * j + 2]);
            g.theta = g.theta.max((t - xt).abs());
            g.phi = g.phi.max((p - xp).abs());
            g.theta_scale = g.theta_scale.max(xt.abs());
            g.phi_scale = g.phi_scale.max(xp.abs());
        }
    }
    let agreements = agreements.to_vec();
    Ok(Comparison {
        agreements,
        rhs_evals: sol.stats().rhs_evals,
    })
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

    /// The forcings of the report: free, constant and once per orbit.
    const FORCINGS: [Forcing; 3] = [
        Forcing::Free,
        Forcing::Constant {
            theta: 1e-3,
            phi: -5e-4,
        },
        Forcing::Periodic {
            theta: 1e-3,
            phi: -5e-4,
            omega: 1.0,
        },
    ];

    /// (2.3) fitted to the initial state agrees with the integrated (2.1) to 1e-8 over 20 orbits,
    /// for every law, scheme and mode, free, with a constant Q̃ and with Q̃ = (a cos ν, b sin ν).
    #[test]
    fn analytic_matches_integrator_twenty_orbits() {
        for scheme in SCHEMES {
            for mode in MODES {
                for law in LAWS {
                    let case = Case::new(scheme, mode, law, None, 20.0).unwrap();
                    let c = compare(&case, DEFAULT_INITIAL, &FORCINGS, 2001, (RTOL, ATOL)).unwrap();
                    for (f, g) in FORCINGS.iter().zip(&c.agreements) {
                        assert!(g.max() <= 1e-8, "{}: {f:?}: {g:?}", case.name());
                        assert!(g.phi_scale > 1e-3, "{}: trivial solution", case.name());
                    }
                }
            }
        }
    }

    /// The quadrature of the convolution reproduces the closed form for a constant force,
    /// and the periodic force changes the solution by far more than the agreement asked,
    /// so the comparison above could fail if the convolution were dropped.
    #[test]
    fn convolution_quadrature_matches_closed_form() {
        let case = Case::new(
            SchemeName::Crawler,
            Mode::Deployment,
            LawName::Hyp,
            None,
            20.0,
        )
        .unwrap();
        let (qt, qp) = (1e-3, -5e-4);
        let a = Analytic::fit(&case, DEFAULT_INITIAL, qt, qp).unwrap();
        let free = Analytic {
            q_theta: 0.0,
            q_phi: 0.0,
            ..a
        };
        let grid = convolution_on_grid(&case, &a, &Forcing::Constant { theta: qt, phi: qp }, 2001)
            .unwrap();
        let h = case.nu_f() / 2000.0;
        for (i, (wt, wp)) in grid.iter().enumerate().step_by(100) {
            let nu = i as f64 * h;
            let (t1, p1) = a.eval(&case, nu).unwrap();
            let (t0, p0) = free.eval(&case, nu).unwrap();
            let pt = case.profile.law().eval(nu).unwrap().p;
            assert!(
                ((t1 - t0) * pt - wt).abs() < 1e-12,
                "θ at ν = {nu}: {}",
                (t1 - t0) * pt - wt
            );
            assert!(
                ((p1 - p0) * pt - wp).abs() < 1e-12,
                "φ at ν = {nu}: {}",
                (p1 - p0) * pt - wp
            );
        }
        let periodic = convolution_on_grid(&case, &free, &FORCINGS[2], 2001).unwrap();
        let largest = periodic.iter().map(|w| w.0.abs()).fold(0.0, f64::max);
        assert!(largest > 1e-4, "{largest}");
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
