//! Prescribed motion S(ν), L(ν) of a scheme driven by a law p̃(ν): the root p+ of (2.10)
//! via (3.2), its admissibility conditions (2.11), (2.12), (3.1), and the approximation (3.4).

use super::error::{DeployError, Result};
use super::laws::{Direction, Law, LawSpec, LawState};
use super::params::Params;
use super::schemes::{Coefficients, Scheme};

/// Number of sample points (plus one) on [0, ν_f] at which [`Profile::new`] checks
/// the conditions that the paper states for every ν.
pub const CHECK_SAMPLES: usize = 2000;

/// Relative slack for inequalities that hold with equality at an end point
/// (for instance S_f = L_f in the table of section 5).
const SLACK: f64 = 1e-9;

/// S, L, their ν-derivatives and the law quantities at one ν.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileState {
    /// True anomaly ν.
    pub nu: f64,
    /// Distance S(ν), m.
    pub s: f64,
    /// dS/dν.
    pub ds: f64,
    /// d²S/dν².
    pub d2s: f64,
    /// Tether length L(ν), m.
    pub l: f64,
    /// dL/dν.
    pub dl: f64,
    /// d²L/dν².
    pub d2l: f64,
    /// p̃(ν), p̃′, p̃″, G̃ and G̃′ from the law (2.5).
    pub law: LawState,
}

/// The two roots p∓ of (2.10) at one ν, eq. (3.2), and their ν-derivatives, eq. (3.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Roots {
    /// p− = (β − √Δ)/(2α).
    pub p_minus: f64,
    /// p+ = (β + √Δ)/(2α), the motion S/S0.
    pub p_plus: f64,
    /// p′− of (3.3).
    pub dp_minus: f64,
    /// p′+ = β′/(2α) + Δ′/(4α√Δ).
    pub dp_plus: f64,
}

/// How p = S/S0 is obtained from p̃.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Solver {
    /// Root p+ of the quadratic (2.10), with q = exp(K_I ν) (K_I = 0 for the crawler).
    Quadratic { coeffs: Coefficients, k_i: f64 },
    /// Conventional scheme: (2.8) with L = S is a quartic in p, solved by Newton's method.
    Conventional { alpha: f64, mu2: f64, mu3_0: f64 },
}

/// p, p′, p″ and q, q′, q″ at one ν, with the law state.
#[derive(Debug, Clone, Copy)]
struct Raw {
    p: f64,
    dp: f64,
    d2p: f64,
    q: f64,
    dq: f64,
    d2q: f64,
    law: LawState,
}

/// A validated deployment/retrieval: scheme, law and ν_f.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profile {
    params: Params,
    scheme: Scheme,
    law: Law,
    a0: f64,
    solver: Solver,
}

impl Profile {
    /// Builds the motion of `scheme` under the law `spec` over [0, ν_f].
    ///
    /// p̃_f = X p_f is computed from the scheme (2.5); the law is checked against (2.7);
    /// for the crawler and intermediate schemes the end states must be the root p+
    /// of (3.2) (2α − β > 0, which makes Δ0, Δ_f of (2.11) positive). Then, on
    /// [`CHECK_SAMPLES`] + 1 points of [0, ν_f], Δ ≥ 0 (2.10)–(2.11), 0 < p ≤ Kq (2.12)
    /// and the monotonicity of p̃, p and q (3.1) are checked. The first failure is
    /// returned with its equation number and ν.
    pub fn new(params: Params, scheme: Scheme, spec: LawSpec, nu_f: f64) -> Result<Self> {
        let direction = scheme.validate(&params)?;
        let p_tilde_f = scheme.p_tilde_f(&params)?;
        let law = Law::new(spec, p_tilde_f, nu_f)?;
        if law.direction() != direction {
            return Err(DeployError::ConditionViolated {
                condition: "p̃ and p change in the same direction",
                equation: "3.1",
                nu: nu_f,
                detail: format!("p_f = {} but p̃_f = X p_f = {p_tilde_f}", scheme.p_f()),
            });
        }
        let solver = match scheme {
            Scheme::Conventional { s0, .. } => Solver::Conventional {
                alpha: params.mu2() * (1.0 - params.mu2()),
                mu2: params.mu2(),
                mu3_0: params.mu3(s0)?,
            },
            Scheme::Crawler { .. } | Scheme::Intermediate { .. } => Solver::Quadratic {
                coeffs: Coefficients::new(&params, scheme.s0(), scheme.l0())?,
                k_i: scheme.q_f().ln() / nu_f,
            },
        };
        let profile = Self {
            params,
            scheme,
            a0: scheme.a0(&params)?,
            law,
            solver,
        };
        profile.check(direction)?;
        Ok(profile)
    }

    /// The system parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The scheme.
    pub fn scheme(&self) -> &Scheme {
        &self.scheme
    }

    /// The law p̃(ν), with p̃_f = X p_f.
    pub fn law(&self) -> &Law {
        &self.law
    }

    /// Final true anomaly ν_f.
    pub fn nu_f(&self) -> f64 {
        self.law.nu_f()
    }

    /// G̃(ν) = p̃′/p̃ straight from the closed-form law (2.5): the coefficient of
    /// (1.8) (with σ = 1) and (2.1). It needs no S or L, and it is exact, whereas
    /// differentiating S√A numerically would add truncation error.
    pub fn g_tilde(&self, nu: f64) -> Result<f64> {
        self.law.g_tilde(nu)
    }

    /// S(ν), L(ν) and their first and second ν-derivatives, for prescribed-motion simulation.
    pub fn state(&self, nu: f64) -> Result<ProfileState> {
        let nu = self.law.check_nu(nu)?;
        let r = self.raw(nu)?;
        let (s0, l0) = (self.scheme.s0(), self.scheme.l0());
        let (l, dl, d2l) = match self.solver {
            Solver::Conventional { .. } => (s0 * r.p, s0 * r.dp, s0 * r.d2p),
            Solver::Quadratic { .. } => (l0 * r.q, l0 * r.dq, l0 * r.d2q),
        };
        Ok(ProfileState {
            nu,
            s: s0 * r.p,
            ds: s0 * r.dp,
            d2s: s0 * r.d2p,
            l,
            dl,
            d2l,
            law: r.law,
        })
    }

    /// The approximate root p ≈ [p̃²(1 + b) − bq³]^{1/2} of (3.4) at ν (crawler and
    /// intermediate schemes only); compare with `state(nu)?.s / S0`.
    pub fn p_approx(&self, nu: f64) -> Result<f64> {
        let nu = self.law.check_nu(nu)?;
        match self.solver {
            Solver::Quadratic { coeffs, k_i } => {
                let p_tilde = self.law.eval(nu)?.p;
                coeffs
                    .p_plus_approx((k_i * nu).exp(), p_tilde)
                    .ok_or_else(|| DeployError::ConditionViolated {
                        condition: "radicand of the approximation is ≥ 0",
                        equation: "3.4",
                        nu,
                        detail: "p̃²(1 + b) − bq³ < 0".to_string(),
                    })
            }
            Solver::Conventional { .. } => Err(DeployError::InvalidParameter {
                name: "scheme",
                value: f64::NAN,
                reason: "(3.4) applies to the crawler and intermediate schemes only",
            }),
        }
    }

    /// Both roots of (2.10) at ν and their ν-derivatives by (3.3) (crawler and
    /// intermediate schemes only), to show why section 3 keeps p+.
    pub fn roots(&self, nu: f64) -> Result<Roots> {
        let nu = self.law.check_nu(nu)?;
        let Solver::Quadratic { coeffs, k_i } = self.solver else {
            return Err(DeployError::InvalidParameter {
                name: "scheme",
                value: f64::NAN,
                reason: "(3.2)–(3.3) apply to the crawler and intermediate schemes only",
            });
        };
        let law = self.law.eval(nu)?;
        let q = (k_i * nu).exp();
        let violated = |detail: String| DeployError::ConditionViolated {
            condition: "discriminant Δ of (2.10) is > 0",
            equation: "3.2–3.3",
            nu,
            detail,
        };
        let (p_minus, p_plus) = coeffs
            .roots(q, law.p)
            .ok_or_else(|| violated("Δ < 0".to_string()))?;
        let (dp_minus, dp_plus) = coeffs
            .root_derivatives(q, k_i * q, law.p, law.dp)
            .ok_or_else(|| violated("Δ = 0, where p′± is infinite".to_string()))?;
        Ok(Roots {
            p_minus,
            p_plus,
            dp_minus,
            dp_plus,
        })
    }

    /// p, q and their derivatives at ν ∈ [0, ν_f], with no admissibility checks.
    fn raw(&self, nu: f64) -> Result<Raw> {
        let law = self.law.eval(nu)?;
        let (pt, dpt, d2pt) = (law.p, law.dp, law.d2p);
        let a0 = self.a0;
        match self.solver {
            Solver::Quadratic { coeffs, k_i } => {
                let q = (k_i * nu).exp();
                let (dq, d2q) = (k_i * q, k_i * k_i * q);
                let alpha = coeffs.alpha();
                let disc = coeffs.discriminant(q, pt);
                if disc.is_nan() || disc < 0.0 {
                    return Err(DeployError::ConditionViolated {
                        condition: "discriminant Δ of (2.10) is ≥ 0",
                        equation: "2.10–2.11",
                        nu,
                        detail: format!("Δ = {disc}"),
                    });
                }
                let beta = coeffs.beta(q);
                let p = (beta + disc.sqrt()) / (2.0 * alpha);
                // F(p, ν) = αp² − β(q)p + γ(q) − A0p̃² = 0; implicit differentiation
                // gives p′ = −F_ν/F_p and p″ from the second total derivative.
                let (b1, b2) = coeffs.beta_derivs(q);
                let (g1, g2) = coeffs.gamma_derivs(q);
                let f_p = 2.0 * alpha * p - beta;
                let f_nu = dq * (g1 - b1 * p) - 2.0 * a0 * pt * dpt;
                let dp = -f_nu / f_p;
                let f_pnu = -b1 * dq;
                let f_nunu = -(b2 * dq * dq + b1 * d2q) * p + g2 * dq * dq + g1 * d2q
                    - 2.0 * a0 * (dpt * dpt + pt * d2pt);
                let d2p = -(2.0 * alpha * dp * dp + 2.0 * f_pnu * dp + f_nunu) / f_p;
                Ok(Raw {
                    p,
                    dp,
                    d2p,
                    q,
                    dq,
                    d2q,
                    law,
                })
            }
            Solver::Conventional { alpha, mu2, mu3_0 } => {
                // J(p) = A_L(S0p)p² = αp² + μ3⁰(1/3 − μ2)p³ − (μ3⁰)²p⁴/4 is strictly
                // increasing while μ3 < 1 − μ2, so J(p) = A0p̃² has one root, bracketed
                // by the end values 1 and p_f because p̃ is monotone between 1 and p̃_f.
                let c3 = mu3_0 * (1.0 / 3.0 - mu2);
                let c4 = -0.25 * mu3_0 * mu3_0;
                let j = |p: f64| alpha * p * p + c3 * p.powi(3) + c4 * p.powi(4);
                let j1 = |p: f64| 2.0 * alpha * p + 3.0 * c3 * p * p + 4.0 * c4 * p.powi(3);
                let j2 = |p: f64| 2.0 * alpha + 6.0 * c3 * p + 12.0 * c4 * p * p;
                let target = a0 * pt * pt;
                let p_f = self.scheme.p_f();
                let (mut lo, mut hi) = (p_f.min(1.0) * (1.0 - SLACK), p_f.max(1.0) * (1.0 + SLACK));
                let mut p = pt.clamp(lo, hi);
                let mut converged = false;
                for _ in 0..200 {
                    let f = j(p) - target;
                    if f > 0.0 {
                        hi = p;
                    } else {
                        lo = p;
                    }
                    let newton = p - f / j1(p);
                    // A Newton step of a few ulps has converged, even where it rounds
                    // onto the bracket's end (f = 0, or a step below half an ulp makes
                    // newton = p, which the last iteration made lo or hi): bisecting there
                    // threw a converged root back to the middle of the bracket, and half
                    // the calls then took 20 to 50 iterations instead of 3 to 5.
                    if (newton - p).abs() <= 4.0 * f64::EPSILON * p {
                        p = newton;
                        converged = true;
                        break;
                    }
                    // Newton steps that leave the bracket fall back to bisection.
                    p = if newton > lo && newton < hi {
                        newton
                    } else {
                        0.5 * (lo + hi)
                    };
                }
                if !converged {
                    return Err(DeployError::NoConvergence { nu });
                }
                let d1 = j1(p);
                let dp = 2.0 * a0 * pt * dpt / d1;
                let d2p = (2.0 * a0 * (dpt * dpt + pt * d2pt) - j2(p) * dp * dp) / d1;
                Ok(Raw {
                    p,
                    dp,
                    d2p,
                    q: p,
                    dq: dp,
                    d2q: d2p,
                    law,
                })
            }
        }
    }

    /// Checks the end-point root selection and then samples the conditions of sections 2–3.
    fn check(&self, direction: Direction) -> Result<()> {
        let nu_f = self.nu_f();
        let sign = direction.sign();
        if let Solver::Quadratic { coeffs, .. } = self.solver {
            // p = 1 (resp. p_f) is p+ rather than p− exactly when the bracket of
            // (2.11) is positive, since p+ − p− = √Δ/α and the other root is β/α − p.
            let two_a = 2.0 * coeffs.alpha();
            let e0 = two_a - coeffs.beta(1.0);
            let ef = two_a * self.scheme.p_f() - coeffs.beta(self.scheme.q_f());
            for (nu, e, which) in [(0.0, e0, "0"), (nu_f, ef, "f")] {
                if e.is_nan() || e <= 0.0 {
                    return Err(DeployError::ConditionViolated {
                        condition: "end state is the root p+ with Δ > 0",
                        equation: "2.11, 3.2",
                        nu,
                        detail: format!("2αp − Kμ2μ3⁰q² = {e} ≤ 0 at ν_{which}"),
                    });
                }
            }
        }
        let scale_p = (self.scheme.p_f() - 1.0).abs() / nu_f;
        let scale_pt = (self.law.p_tilde_f() - 1.0).abs() / nu_f;
        for i in 0..=CHECK_SAMPLES {
            let nu = nu_f * i as f64 / CHECK_SAMPLES as f64;
            let r = self.raw(nu)?;
            if sign * r.law.dp < -SLACK * scale_pt {
                return Err(DeployError::ConditionViolated {
                    condition: "p̃ is monotone",
                    equation: "3.1",
                    nu,
                    detail: format!("p̃′ = {}", r.law.dp),
                });
            }
            if r.p.is_nan() || r.p <= 0.0 {
                return Err(DeployError::ConditionViolated {
                    condition: "0 < p",
                    equation: "2.12",
                    nu,
                    detail: format!("p = {}", r.p),
                });
            }
            if let Solver::Quadratic { coeffs, .. } = self.solver {
                let kq = coeffs.k() * r.q;
                if r.p > kq * (1.0 + SLACK) {
                    return Err(DeployError::ConditionViolated {
                        condition: "p < Kq, i.e. S ≤ L",
                        equation: "2.12",
                        nu,
                        detail: format!("p = {}, Kq = {kq}", r.p),
                    });
                }
                if sign * r.dq > 0.0 {
                    return Err(DeployError::ConditionViolated {
                        condition: "q′ has the sign opposite to p′",
                        equation: "3.1",
                        nu,
                        detail: format!("q′ = {}", r.dq),
                    });
                }
            }
            if sign * r.dp < -SLACK * scale_p {
                return Err(DeployError::ConditionViolated {
                    condition: "p is monotone, in the direction of p̃",
                    equation: "3.1",
                    nu,
                    detail: format!("p′ = {}", r.dp),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deploy::laws::delta_range;

    const KM: f64 = 1.0e3;

    fn schemes() -> [(&'static str, Scheme); 6] {
        [
            (
                "deploy conventional",
                Scheme::Conventional {
                    s0: 10.0 * KM,
                    sf: 100.0 * KM,
                },
            ),
            (
                "deploy crawler",
                Scheme::Crawler {
                    s0: 10.0 * KM,
                    sf: 100.0 * KM,
                    l: 100.0 * KM,
                },
            ),
            (
                "deploy S+/L-",
                Scheme::Intermediate {
                    s0: 10.0 * KM,
                    sf: 100.0 * KM,
                    l0: 150.0 * KM,
                    lf: 100.0 * KM,
                },
            ),
            (
                "retrieve conventional",
                Scheme::Conventional {
                    s0: 100.0 * KM,
                    sf: 10.0 * KM,
                },
            ),
            (
                "retrieve crawler",
                Scheme::Crawler {
                    s0: 100.0 * KM,
                    sf: 10.0 * KM,
                    l: 100.0 * KM,
                },
            ),
            (
                "retrieve S-/L+",
                Scheme::Intermediate {
                    s0: 100.0 * KM,
                    sf: 10.0 * KM,
                    l0: 100.0 * KM,
                    lf: 150.0 * KM,
                },
            ),
        ]
    }

    /// The four laws at the ends and middle of the δ range (2.7), for one p̃_f and ν_f.
    fn specs(p_tilde_f: f64, nu_f: f64) -> Vec<LawSpec> {
        let r = delta_range(p_tilde_f, nu_f).unwrap();
        let mut v = vec![LawSpec::Linear, LawSpec::Exponential];
        for frac in [0.5, 1.0] {
            v.push(LawSpec::Hyperbolic { delta: frac * r.hi });
            v.push(LawSpec::Sinusoidal { delta: frac * r.lo });
        }
        v
    }

    const NU_FS: [f64; 3] = [3.0, 4.0 * std::f64::consts::PI, 40.0 * std::f64::consts::PI];

    /// Every table scheme under every law shape, for short and long manoeuvres.
    fn profiles() -> Vec<(&'static str, Profile)> {
        let params = Params::paper();
        let mut v = Vec::new();
        for (name, scheme) in schemes() {
            let pt = scheme.p_tilde_f(&params).unwrap();
            for nu_f in NU_FS {
                for spec in specs(pt, nu_f) {
                    v.push((name, Profile::new(params, scheme, spec, nu_f).unwrap()));
                }
            }
        }
        v
    }

    /// S and L start at (S0, L0) and end at (S_f, L_f) for every scheme and law.
    #[test]
    fn end_states() {
        for (name, pr) in profiles() {
            let sc = *pr.scheme();
            let a = pr.state(0.0).unwrap();
            let b = pr.state(pr.nu_f()).unwrap();
            let close = |x: f64, y: f64| (x - y).abs() < 1e-9 * y;
            assert!(close(a.s, sc.s0()) && close(a.l, sc.l0()), "{name}: {a:?}");
            assert!(close(b.s, sc.sf()) && close(b.l, sc.lf()), "{name}: {b:?}");
        }
    }

    /// (2.8): S√A(S, L) = S0√A0 p̃ along the whole motion, with A from (1.3).
    #[test]
    fn motion_satisfies_eq_2_8() {
        for (name, pr) in profiles() {
            let a0 = pr.scheme().a0(pr.params()).unwrap();
            for i in 0..=50 {
                let st = pr.state(pr.nu_f() * i as f64 / 50.0).unwrap();
                let l = st.l.max(st.s);
                let lhs = st.s * pr.params().a(st.s, l).unwrap().sqrt();
                let rhs = pr.scheme().s0() * a0.sqrt() * st.law.p;
                assert!(
                    (lhs - rhs).abs() < 1e-10 * rhs,
                    "{name} ν={}: {lhs} vs {rhs}",
                    st.nu
                );
            }
        }
    }

    /// The analytic first and second derivatives of S and L match finite differences.
    #[test]
    fn derivatives_match_finite_differences() {
        for (name, pr) in profiles() {
            let nf = pr.nu_f();
            let h = 1e-4 * nf;
            let sc = *pr.scheme();
            let ds_scale = (sc.sf() - sc.s0()).abs() / nf;
            let dl_scale = ds_scale.max((sc.lf() - sc.l0()).abs() / nf);
            for i in 1..20 {
                let nu = nf * i as f64 / 20.0;
                let (m, c, p) = (
                    pr.state(nu - h).unwrap(),
                    pr.state(nu).unwrap(),
                    pr.state(nu + h).unwrap(),
                );
                let d1 = |a: f64, b: f64| (b - a) / (2.0 * h);
                let d2 = |a: f64, o: f64, b: f64| (a - 2.0 * o + b) / (h * h);
                assert!(
                    (d1(m.s, p.s) - c.ds).abs() < 1e-6 * ds_scale,
                    "{name} S′ ν={nu}"
                );
                assert!(
                    (d1(m.l, p.l) - c.dl).abs() < 1e-6 * dl_scale,
                    "{name} L′ ν={nu}"
                );
                assert!(
                    (d2(m.s, c.s, p.s) - c.d2s).abs()
                        < 1e-4 * ds_scale / nf.min(1.0) + 1e-3 * c.d2s.abs(),
                    "{name} S″ ν={nu}: {} vs {}",
                    d2(m.s, c.s, p.s),
                    c.d2s
                );
                assert!(
                    (d2(m.l, c.l, p.l) - c.d2l).abs()
                        < 1e-4 * dl_scale / nf.min(1.0) + 1e-3 * c.d2l.abs(),
                    "{name} L″ ν={nu}"
                );
            }
        }
    }

    /// G̃ from the law equals d/dν ln(S√A(S, L)) computed from the motion (1.7),
    /// so the (1.8) integration may take G̃ straight from the law.
    #[test]
    fn g_tilde_matches_motion() {
        for (name, pr) in profiles() {
            let nf = pr.nu_f();
            let h = 1e-5 * nf;
            let s_tilde = |nu: f64| {
                let st = pr.state(nu).unwrap();
                (st.s * pr.params().a(st.s, st.l.max(st.s)).unwrap().sqrt()).ln()
            };
            for i in 1..10 {
                let nu = nf * i as f64 / 10.0;
                let fd = (s_tilde(nu + h) - s_tilde(nu - h)) / (2.0 * h);
                let g = pr.g_tilde(nu).unwrap();
                let scale = pr.law().p_tilde_f().ln().abs() / nf;
                assert!((fd - g).abs() < 1e-6 * scale, "{name} ν={nu}: {fd} vs {g}");
            }
        }
    }

    /// An independent, denser scan than the one inside `Profile::new`: S ≤ L and S, L
    /// move in the directions required by (3.1), and S stays between S0 and S_f (section 3).
    #[test]
    fn monotone_and_inside_tether() {
        for (name, pr) in profiles() {
            let sc = *pr.scheme();
            let sign = (sc.p_f() - 1.0).signum();
            let (lo, hi) = (sc.s0().min(sc.sf()), sc.s0().max(sc.sf()));
            for i in 0..=7919 {
                let st = pr.state(pr.nu_f() * i as f64 / 7919.0).unwrap();
                assert!(
                    st.s <= st.l * (1.0 + 1e-9),
                    "{name}: S = {} > L = {}",
                    st.s,
                    st.l
                );
                assert!(
                    sign * st.ds >= -1e-9 * hi / pr.nu_f(),
                    "{name}: S′ = {}",
                    st.ds
                );
                assert!(
                    st.s >= lo * (1.0 - 1e-9) && st.s <= hi * (1.0 + 1e-9),
                    "{name}"
                );
                if let Scheme::Intermediate { .. } = sc {
                    assert!(sign * st.dl < 0.0, "{name}: L′ = {}", st.dl);
                }
            }
        }
    }

    /// (3.4) against the exact root p+ of (3.2). It is exact at ν = 0. The measured
    /// worst relative errors for the paper's masses (μ2 = 0.17) are 5.9 % (crawler
    /// deployment), 9.5 % (S+/L−), 19.8 % (crawler retrieval) and 60.5 % (S−/L+),
    /// nearly independent of the law shape: the approximation is poor at these masses.
    /// In retrieval the worst error is at ν_f, because (3.4) with the exact p̃_f
    /// returns p_f only when p̃_f comes from the same small-mass approximation (4.5),
    /// which is checked last.
    #[test]
    fn approximation_eq_3_4() {
        for (name, pr) in profiles() {
            let sc = *pr.scheme();
            if let Scheme::Conventional { .. } = sc {
                assert!(pr.p_approx(0.0).is_err());
                continue;
            }
            let n = 1000;
            let (mut worst, mut at) = (0.0_f64, 0.0);
            for i in 0..=n {
                let nu = pr.nu_f() * i as f64 / n as f64;
                let p = pr.state(nu).unwrap().s / sc.s0();
                let rel = (pr.p_approx(nu).unwrap() / p - 1.0).abs();
                if rel > worst {
                    (worst, at) = (rel, nu);
                }
            }
            println!(
                "{name}, {:?} δ = {:.3e}, ν_f = {:.2}: max |(3.4)/p+ − 1| = {worst:.4} at ν = {at:.3}",
                pr.law().kind(),
                pr.law().delta(),
                pr.nu_f()
            );
            assert!((pr.p_approx(0.0).unwrap() - 1.0).abs() < 1e-12, "{name}");
            assert!(worst > 0.05 && worst < 0.65, "{name}: {worst}");
            // With p̃_f from (4.5) instead, (3.4) reproduces p_f at ν_f exactly.
            let c = Coefficients::new(pr.params(), sc.s0(), sc.l0()).unwrap();
            let pt_approx = sc.x_approx(pr.params()).unwrap() * sc.p_f();
            let pf = c.p_plus_approx(sc.q_f(), pt_approx).unwrap();
            assert!((pf - sc.p_f()).abs() < 1e-12 * sc.p_f(), "{name}: {pf}");
        }
    }

    /// For μ2, μ3 ≪ 1 (a 1000 times heavier station) (3.4) converges to the exact root.
    #[test]
    fn approximation_eq_3_4_small_masses() {
        let params = Params::new(5.0e6, 850.0, 7.5e-4).unwrap();
        for (name, scheme) in schemes() {
            if let Scheme::Conventional { .. } = scheme {
                continue;
            }
            let pr = Profile::new(params, scheme, LawSpec::Linear, 10.0).unwrap();
            for i in 0..=100 {
                let nu = 0.1 * i as f64;
                let p = pr.state(nu).unwrap().s / scheme.s0();
                let rel = (pr.p_approx(nu).unwrap() / p - 1.0).abs();
                assert!(rel < 1e-3, "{name} ν={nu}: {rel}");
            }
        }
    }

    /// (3.3): p′± of both roots against finite differences of the roots (3.2); p′+ is the
    /// derivative of the motion, and p′− has, at every ν, the sign that (3.1) forbids
    /// (p− moves against p̃), which is why section 3 keeps p+. The general Δ′ equals the
    /// paper's form with μ1 = 1 − μ2 − μ3⁰q.
    #[test]
    fn root_derivatives_eq_3_3() {
        let mut checked = 0;
        for (name, pr) in profiles() {
            let sc = *pr.scheme();
            if let Scheme::Conventional { .. } = sc {
                assert!(pr.roots(0.0).is_err(), "{name}");
                continue;
            }
            let (params, nf) = (*pr.params(), pr.nu_f());
            let c = Coefficients::new(&params, sc.s0(), sc.l0()).unwrap();
            let sign = (sc.p_f() - 1.0).signum();
            let h = 1e-5 * nf;
            let scale = (sc.p_f() - 1.0).abs() / nf;
            for i in 1..40 {
                let nu = nf * i as f64 / 40.0;
                let r = pr.roots(nu).unwrap();
                let st = pr.state(nu).unwrap();
                assert!(
                    (r.p_plus - st.s / sc.s0()).abs() < 1e-12 * r.p_plus,
                    "{name}"
                );
                assert!((r.dp_plus - st.ds / sc.s0()).abs() < 1e-9 * scale, "{name}");
                let (lo, hi) = (pr.roots(nu - h).unwrap(), pr.roots(nu + h).unwrap());
                let fd = (hi.p_minus - lo.p_minus) / (2.0 * h);
                assert!(
                    (fd - r.dp_minus).abs() < 1e-6 * scale.max(r.dp_minus.abs()),
                    "{name} ν={nu}: p′− {} vs {fd}",
                    r.dp_minus
                );
                assert!(
                    sign * r.dp_minus < 0.0,
                    "{name} ν={nu}: p′− = {}",
                    r.dp_minus
                );
                assert!(sign * r.dp_plus > 0.0, "{name} ν={nu}: p′+ = {}", r.dp_plus);
                let (q, dq) = (st.l / sc.l0(), st.dl / sc.l0());
                let mu1 = 1.0 - c.mu2() - c.mu3_0() * q;
                let paper = -4.0 * c.k().powi(2) * c.mu2() * c.mu3_0() * q * q * dq * mu1
                    + 8.0 * c.alpha() * c.a0() * st.law.p * st.law.dp;
                let general = c.discriminant_derivative(q, dq, st.law.p, st.law.dp);
                assert!((general - paper).abs() <= 1e-9 * paper.abs(), "{name}: Δ′");
                checked += 1;
            }
        }
        assert!(checked > 1000, "{checked}");
    }

    /// Section 3: Δ′ = −4K²μ2μ3⁰q²q′μ1 + 8μ2(1 − μ2)A0p̃p̃′ (checked by finite
    /// differences), so Δ is monotone between Δ0 and Δ_f of (2.11).
    #[test]
    fn discriminant_derivative_section_3() {
        for (name, pr) in profiles() {
            let sc = *pr.scheme();
            let Scheme::Intermediate { s0, l0, .. } = sc else {
                continue;
            };
            let params = *pr.params();
            let c = Coefficients::new(&params, s0, l0).unwrap();
            let a0 = c.a0();
            let disc = |nu: f64| {
                let st = pr.state(nu).unwrap();
                c.discriminant(st.l / l0, st.law.p)
            };
            let (d0, df) = (c.delta_0(), c.delta_f(sc.p_f(), sc.q_f()));
            let nf = pr.nu_f();
            let h = 1e-5 * nf;
            for i in 1..40 {
                let nu = nf * i as f64 / 40.0;
                let st = pr.state(nu).unwrap();
                let (q, dq) = (st.l / l0, st.dl / l0);
                let mu1 = params.mu1(st.l).unwrap();
                let formula = -4.0 * c.k().powi(2) * c.mu2() * c.mu3_0() * q * q * dq * mu1
                    + 8.0 * c.alpha() * a0 * st.law.p * st.law.dp;
                let fd = (disc(nu + h) - disc(nu - h)) / (2.0 * h);
                assert!(
                    (fd - formula).abs() < 1e-6 * (df - d0).abs() / nf,
                    "{name} ν={nu}"
                );
                assert!(
                    formula.signum() == (df - d0).signum(),
                    "{name}: Δ′ sign at ν={nu}"
                );
                let d = disc(nu);
                assert!(
                    d >= d0.min(df) && d <= d0.max(df),
                    "{name}: Δ = {d} at ν={nu}"
                );
            }
        }
    }

    /// Section 5: deployment S+/L− is retrieval S−/L+ with ν replaced by ν_f − ν,
    /// for the same law shape and δ (p̃″ = δp̃ is invariant under the reversal).
    #[test]
    fn deployment_is_time_reversed_retrieval() {
        let params = Params::paper();
        let (_, dep) = schemes()[2];
        let (_, ret) = schemes()[5];
        let nu_f = 4.0 * std::f64::consts::PI;
        let (pd, pr) = (
            dep.p_tilde_f(&params).unwrap(),
            ret.p_tilde_f(&params).unwrap(),
        );
        assert!((pd * pr - 1.0).abs() < 1e-12);
        let range = delta_range(pd, nu_f).unwrap();
        for spec in [
            LawSpec::Linear,
            LawSpec::Hyperbolic {
                delta: 0.7 * range.hi,
            },
            LawSpec::Sinusoidal {
                delta: 0.7 * range.lo,
            },
        ] {
            let a = Profile::new(params, dep, spec, nu_f).unwrap();
            let b = Profile::new(params, ret, spec, nu_f).unwrap();
            for i in 0..=20 {
                let nu = nu_f * i as f64 / 20.0;
                let (x, y) = (a.state(nu).unwrap(), b.state(nu_f - nu).unwrap());
                assert!(
                    (x.s - y.s).abs() < 1e-8 * x.s && (x.l - y.l).abs() < 1e-8 * x.l,
                    "{spec:?} ν={nu}: S {} vs {}, L {} vs {}",
                    x.s,
                    y.s,
                    x.l,
                    y.l
                );
            }
        }
    }

    fn violated(err: DeployError) -> (&'static str, f64) {
        match err {
            DeployError::ConditionViolated { equation, nu, .. } => (equation, nu),
            e => panic!("expected ConditionViolated, got {e}"),
        }
    }

    /// A tether so long that p = 1 is the root p− of (3.2) at ν = 0 (2α < Kμ2μ3⁰).
    #[test]
    fn rejects_initial_state_on_p_minus() {
        let params = Params::new(5000.0, 1530.0, 0.0034).unwrap();
        let scheme = Scheme::Crawler {
            s0: 1.7 * KM,
            sf: 42.5 * KM,
            l: 68.0 * KM,
        };
        let err = Profile::new(params, scheme, LawSpec::Linear, 10.0).unwrap_err();
        assert!(err.to_string().contains("3.2"), "{err}");
        assert_eq!(violated(err), ("2.11, 3.2", 0.0));
    }

    /// A heavy sub-satellite (μ2 = 0.95) makes p non-monotone at ν = 0, as section 3
    /// warns ("p+ varies monotonically provided that the space station has large mass").
    #[test]
    fn rejects_non_monotone_p_for_light_station() {
        let params = Params::new(5000.0, 4750.0, 0.0064).unwrap();
        let scheme = Scheme::Intermediate {
            s0: 20.0 * KM,
            sf: 25.0 * KM,
            l0: 30.0 * KM,
            lf: 25.0 * KM,
        };
        let pt = scheme.p_tilde_f(&params).unwrap();
        let r = delta_range(pt, 20.0).unwrap();
        let err =
            Profile::new(params, scheme, LawSpec::Hyperbolic { delta: r.hi }, 20.0).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("monotone") && msg.contains("3.1"), "{msg}");
        assert_eq!(violated(err), ("3.1", 0.0));
    }

    /// A heavy tether can make X p_f < 1 although p_f > 1, which (3.1) excludes.
    #[test]
    fn rejects_opposite_p_tilde_and_p() {
        let params = Params::new(5000.0, 3000.0, 0.0117).unwrap();
        let scheme = Scheme::Crawler {
            s0: 18.0 * KM,
            sf: 98.0 * KM,
            l: 150.0 * KM,
        };
        assert!(scheme.p_f() > 1.0 && scheme.p_tilde_f(&params).unwrap() < 1.0);
        let err = Profile::new(params, scheme, LawSpec::Linear, 10.0).unwrap_err();
        assert_eq!(violated(err), ("3.1", 10.0));
    }

    #[test]
    fn rejects_bad_nu_and_delta() {
        let (_, scheme) = schemes()[2];
        let params = Params::paper();
        let pr = Profile::new(params, scheme, LawSpec::Linear, 10.0).unwrap();
        assert!(matches!(
            pr.state(10.5),
            Err(DeployError::NuOutOfRange { .. })
        ));
        assert!(pr.state(f64::NAN).is_err() && pr.g_tilde(-1.0).is_err());
        let err =
            Profile::new(params, scheme, LawSpec::Hyperbolic { delta: 1.0 }, 10.0).unwrap_err();
        assert!(
            matches!(err, DeployError::DeltaOutOfRange { .. }) && err.to_string().contains("(2.7)")
        );
        assert!(Profile::new(params, scheme, LawSpec::Linear, 0.0).is_err());
    }

    /// Random S+/L− and S−/L+ configurations with the paper's masses: whenever the
    /// end states are admissible, Δ ≥ 0 (2.10)–(2.11) and 0 < p < Kq (2.12) hold on
    /// the whole interval, as section 3 claims for S0 < L0, S_f < L_f.
    #[test]
    fn random_intermediate_configurations_keep_delta_and_s_le_l() {
        let mut seed: u64 = 0x5eed;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let params = Params::paper();
        let mut accepted = 0;
        for _ in 0..3000 {
            let (a, b) = (
                1.0 * KM * 10f64.powf(2.0 * rnd()),
                1.0 * KM * 10f64.powf(2.0 * rnd()),
            );
            let (big_l, small_l) = (
                a.max(b) * (1.0 + 2.0 * rnd()),
                a.max(b) * (1.0 + 0.999 * rnd()),
            );
            let (s0, sf, l0, lf) = if rnd() < 0.5 {
                (a.min(b), a.max(b), big_l.max(small_l), big_l.min(small_l))
            } else {
                (a.max(b), a.min(b), big_l.min(small_l), big_l.max(small_l))
            };
            let scheme = Scheme::Intermediate { s0, sf, l0, lf };
            let nu_f = 1.0 + 60.0 * rnd();
            let Ok(pt) = scheme.p_tilde_f(&params) else {
                continue;
            };
            let Ok(r) = delta_range(pt, nu_f) else {
                continue;
            };
            let f = rnd();
            let delta = if f < 0.5 {
                r.hi * 2.0 * f
            } else {
                r.lo * (2.0 * f - 1.0)
            };
            match Profile::new(params, scheme, LawSpec::from_delta(delta), nu_f) {
                Ok(_) => accepted += 1,
                Err(DeployError::ConditionViolated {
                    equation,
                    condition,
                    nu,
                    ..
                }) => {
                    assert!(
                        equation != "2.12" && equation != "2.10–2.11",
                        "{scheme:?} δ={delta}: {condition} at {nu}"
                    );
                }
                Err(_) => {}
            }
        }
        assert!(
            accepted > 1000,
            "only {accepted} configurations were admissible"
        );
    }
}
