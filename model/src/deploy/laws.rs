//! The deployment/retrieval laws p̃(ν) of eq. (2.5), their initial slope (2.6) and the
//! admissible δ range (2.7), all in closed form.
//!
//! Every law solves p̃″ = δ p̃ with p̃(0) = 1, p̃(ν_f) = p̃_f (2.4), so that
//! G̃ = p̃′/p̃ solves the Riccati equation G̃′ + G̃² = δ (2.2).

use std::fmt;

use super::error::{DeployError, Result};

/// Whether the law deploys (p̃_f > 1) or retrieves (p̃_f < 1) the sub-satellite.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// p̃_f > 1: the bounds δ^+ of (2.7) apply.
    Deployment,
    /// p̃_f < 1: the bounds δ^− of (2.7) apply.
    Retrieval,
}

impl fmt::Display for Direction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Direction::Deployment => f.write_str("deployment (p̃_f > 1)"),
            Direction::Retrieval => f.write_str("retrieval (p̃_f < 1)"),
        }
    }
}

impl Direction {
    /// Classifies a final ratio: > 1 is deployment, < 1 retrieval; 1, ≤ 0 and non-finite values are errors.
    pub fn of(name: &'static str, ratio: f64) -> Result<Self> {
        if !(ratio.is_finite() && ratio > 0.0) {
            Err(DeployError::InvalidParameter {
                name,
                value: ratio,
                reason: "a final ratio must be finite and > 0 (p̃ of eq. 2.5 is a positive length ratio)",
            })
        } else if ratio > 1.0 {
            Ok(Direction::Deployment)
        } else if ratio < 1.0 {
            Ok(Direction::Retrieval)
        } else {
            Err(DeployError::InvalidParameter {
                name,
                value: ratio,
                reason: "a final ratio of exactly 1 is neither deployment nor retrieval, expected p̃_f ≠ 1 (with p̃_f = 1, p̃ of eq. 2.5 stays 1 and the δ range of eq. 2.7 collapses to 0)",
            })
        }
    }

    /// +1 for deployment, −1 for retrieval: the sign p̃′ must keep on [0, ν_f].
    pub fn sign(self) -> f64 {
        match self {
            Direction::Deployment => 1.0,
            Direction::Retrieval => -1.0,
        }
    }
}

/// The closed interval [δ1, δ2] of δ values for which p̃ of (2.5) is monotone (2.7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeltaRange {
    /// Deployment or retrieval, fixing the ± of (2.7).
    pub direction: Direction,
    /// δ1 = −[arccos(p̃_f^∓1)/ν_f]² (sinusoidal limit).
    pub lo: f64,
    /// δ2 = [arch(p̃_f^±1)/ν_f]² (hyperbolic limit; the printed p̃_f^∓1 is a misprint).
    pub hi: f64,
}

impl DeltaRange {
    /// Whether δ lies in [δ1, δ2].
    pub fn contains(&self, delta: f64) -> bool {
        delta >= self.lo && delta <= self.hi
    }
}

/// Checks that ν_f is finite and > 0.
pub(crate) fn check_nu_f(nu_f: f64) -> Result<()> {
    if nu_f.is_finite() && nu_f > 0.0 {
        Ok(())
    } else {
        Err(DeployError::InvalidParameter {
            name: "ν_f",
            value: nu_f,
            reason: "the final true anomaly must be finite and > 0",
        })
    }
}

/// Admissible δ range of (2.7), corrected.
///
/// p̃′ of (2.5) is proportional to p̃_f c(kν) − c(k(ν_f − ν)) with c = ch (δ = k² > 0)
/// or c = cos (δ = −k² < 0); in both cases it is monotone in ν, so its sign is fixed
/// on [0, ν_f] exactly when it has that sign at both ends. This gives, for deployment
/// (p̃_f > 1), δ1^+ = −[arccos(1/p̃_f)/ν_f]² and δ2^+ = [arch(p̃_f)/ν_f]², and for
/// retrieval (p̃_f < 1), δ1^− = −[arccos(p̃_f)/ν_f]² and δ2^− = [arch(1/p̃_f)/ν_f]².
/// The printed δ2^± = [arch(p̃_f^∓1)/ν_f]² would take arch of a number < 1.
pub fn delta_range(p_tilde_f: f64, nu_f: f64) -> Result<DeltaRange> {
    check_nu_f(nu_f)?;
    let direction = Direction::of("p̃_f", p_tilde_f)?;
    let (cos_arg, ch_arg) = match direction {
        Direction::Deployment => (1.0 / p_tilde_f, p_tilde_f),
        Direction::Retrieval => (p_tilde_f, 1.0 / p_tilde_f),
    };
    let lo = -(cos_arg.acos() / nu_f).powi(2);
    let hi = (ch_arg.acosh() / nu_f).powi(2);
    Ok(DeltaRange { direction, lo, hi })
}

/// Which of the four laws of (2.5) to use, with δ where the law leaves it free.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LawSpec {
    /// p̃_hy, δ > 0.
    Hyperbolic {
        /// The constant δ of (2.2).
        delta: f64,
    },
    /// p̃_exp = p̃_f^τ, for which δ = G̃(0)² = (ln p̃_f/ν_f)² is fixed.
    Exponential,
    /// p̃_lin = 1 + (p̃_f − 1)τ, δ = 0.
    Linear,
    /// p̃_sin, δ < 0.
    Sinusoidal {
        /// The constant δ of (2.2).
        delta: f64,
    },
}

impl LawSpec {
    /// Picks the law of (2.5) from the sign of δ: hyperbolic, linear or sinusoidal.
    pub fn from_delta(delta: f64) -> Self {
        if delta > 0.0 {
            LawSpec::Hyperbolic { delta }
        } else if delta < 0.0 {
            LawSpec::Sinusoidal { delta }
        } else {
            LawSpec::Linear
        }
    }
}

/// The family a [`Law`] belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LawKind {
    /// δ > 0, sh-based.
    Hyperbolic,
    /// p̃_f^τ.
    Exponential,
    /// δ = 0.
    Linear,
    /// δ < 0, sin-based.
    Sinusoidal,
}

/// Value and derivatives of a law at one ν.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawState {
    /// p̃(ν).
    pub p: f64,
    /// p̃′(ν).
    pub dp: f64,
    /// p̃″(ν), equal to δ p̃ by (2.4).
    pub d2p: f64,
    /// G̃ = p̃′/p̃ of (1.7), the coefficient needed to integrate (1.8) and (2.1).
    pub g: f64,
    /// G̃′ = p̃″/p̃ − G̃², equal to δ − G̃² by (2.2).
    pub dg: f64,
}

/// A validated law p̃(ν) of (2.5) on [0, ν_f].
///
/// The constants of the closed form (√|δ|, ch or cos and sh or sin of ν_f√|δ|, the
/// exponential rate) are computed once here, because integrators call [`Law::eval`]
/// at every stage of every step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Law {
    kind: LawKind,
    p_tilde_f: f64,
    nu_f: f64,
    delta: f64,
    /// √|δ| (hyperbolic, sinusoidal), ln p̃_f/ν_f (exponential), (p̃_f − 1)/ν_f (linear).
    k: f64,
    /// ch(kν_f) or cos(kν_f); 0 for the other laws.
    c_f: f64,
    /// sh(kν_f) or sin(kν_f); 0 for the other laws.
    s_f: f64,
    /// The constants of [`Law::g_tilde`]'s one-division form: p̃_f − e^{−kν_f} and
    /// p̃_f − e^{kν_f} (hyperbolic), p̃_f − cos(kν_f) and sin(kν_f) (sinusoidal); 0 for
    /// the other laws.
    g_num: f64,
    /// See [`Law::g_num`](Self::g_num).
    g_den: f64,
}

/// Closed forms of (2.5) and their first two derivatives, without any validation.
///
/// They are kept separate so that tests can probe δ just outside the range (2.7), and
/// check the cached evaluation of [`Law::eval`] against them.
#[cfg(test)]
pub(crate) fn closed_form(
    kind: LawKind,
    delta: f64,
    p_tilde_f: f64,
    nu_f: f64,
    nu: f64,
) -> (f64, f64, f64) {
    match kind {
        LawKind::Hyperbolic => {
            let k = delta.sqrt();
            let d = (k * nu_f).sinh();
            let (a, b) = (k * (nu_f - nu), k * nu);
            let p = (a.sinh() + p_tilde_f * b.sinh()) / d;
            let dp = k * (p_tilde_f * b.cosh() - a.cosh()) / d;
            (p, dp, delta * p)
        }
        LawKind::Sinusoidal => {
            let k = (-delta).sqrt();
            let d = (k * nu_f).sin();
            let (a, b) = (k * (nu_f - nu), k * nu);
            let p = (a.sin() + p_tilde_f * b.sin()) / d;
            let dp = k * (p_tilde_f * b.cos() - a.cos()) / d;
            (p, dp, delta * p)
        }
        LawKind::Linear => {
            let slope = (p_tilde_f - 1.0) / nu_f;
            (1.0 + slope * nu, slope, 0.0)
        }
        LawKind::Exponential => {
            let rate = p_tilde_f.ln() / nu_f;
            let p = (rate * nu).exp();
            (p, rate * p, rate * rate * p)
        }
    }
}

/// Relative slack allowed when ν sits marginally outside [0, ν_f] through rounding.
const NU_SLACK: f64 = 1e-9;

impl Law {
    /// Builds a law of (2.5) reaching p̃_f at ν_f, after checking that δ has the sign
    /// the law needs, lies in the monotonicity range (2.7) and satisfies δ < 3 (2.2).
    pub fn new(spec: LawSpec, p_tilde_f: f64, nu_f: f64) -> Result<Self> {
        let range = delta_range(p_tilde_f, nu_f)?;
        let (kind, delta) = match spec {
            LawSpec::Hyperbolic { delta } => {
                if !(delta.is_finite() && delta > 0.0) {
                    return Err(DeployError::DeltaSignMismatch {
                        law: "hyperbolic",
                        delta,
                        needs: "δ > 0",
                    });
                }
                (LawKind::Hyperbolic, delta)
            }
            LawSpec::Sinusoidal { delta } => {
                if !(delta.is_finite() && delta < 0.0) {
                    return Err(DeployError::DeltaSignMismatch {
                        law: "sinusoidal",
                        delta,
                        needs: "δ < 0",
                    });
                }
                (LawKind::Sinusoidal, delta)
            }
            LawSpec::Linear => (LawKind::Linear, 0.0),
            LawSpec::Exponential => (LawKind::Exponential, (p_tilde_f.ln() / nu_f).powi(2)),
        };
        if delta >= 3.0 {
            return Err(DeployError::DeltaTooLarge { delta });
        }
        if !range.contains(delta) {
            return Err(DeployError::DeltaOutOfRange {
                delta,
                lo: range.lo,
                hi: range.hi,
                direction: range.direction,
            });
        }
        let (k, c_f, s_f) = match kind {
            LawKind::Hyperbolic => {
                let k = delta.sqrt();
                (k, (k * nu_f).cosh(), (k * nu_f).sinh())
            }
            LawKind::Sinusoidal => {
                let k = (-delta).sqrt();
                let (s, c) = (k * nu_f).sin_cos();
                (k, c, s)
            }
            LawKind::Linear => ((p_tilde_f - 1.0) / nu_f, 0.0, 0.0),
            LawKind::Exponential => (p_tilde_f.ln() / nu_f, 0.0, 0.0),
        };
        let (g_num, g_den) = match kind {
            // P = A + sh(kν_f) and M = A − sh(kν_f) with A = p̃_f − ch(kν_f), taken from
            // the exponentials so that neither cancels (see `g_tilde`).
            LawKind::Hyperbolic => (p_tilde_f - (-k * nu_f).exp(), p_tilde_f - (k * nu_f).exp()),
            LawKind::Sinusoidal => (p_tilde_f - c_f, s_f),
            LawKind::Linear | LawKind::Exponential => (0.0, 0.0),
        };
        Ok(Self {
            kind,
            p_tilde_f,
            nu_f,
            delta,
            k,
            c_f,
            s_f,
            g_num,
            g_den,
        })
    }

    /// p̃, p̃′, p̃″ at ν from the cached constants: the closed forms of [`closed_form`]
    /// with sh k(ν_f − ν) = sh(kν_f) ch(kν) − ch(kν_f) sh(kν) (and the same for sin, cos),
    /// so that one exp or one sincos (libm's, as in [`Law::g_tilde`]) is evaluated per call.
    fn fast_form(&self, nu: f64) -> (f64, f64, f64) {
        let (k, pf) = (self.k, self.p_tilde_f);
        match self.kind {
            LawKind::Hyperbolic => {
                let e = (k * nu).exp();
                let (sh, ch) = (0.5 * (e - 1.0 / e), 0.5 * (e + 1.0 / e));
                let sh_a = self.s_f * ch - self.c_f * sh;
                let ch_a = self.c_f * ch - self.s_f * sh;
                let p = (sh_a + pf * sh) / self.s_f;
                let dp = k * (pf * ch - ch_a) / self.s_f;
                (p, dp, self.delta * p)
            }
            LawKind::Sinusoidal => {
                let (sn, cs) = libm::sincos(k * nu);
                let sin_a = self.s_f * cs - self.c_f * sn;
                let cos_a = self.c_f * cs + self.s_f * sn;
                let p = (sin_a + pf * sn) / self.s_f;
                let dp = k * (pf * cs - cos_a) / self.s_f;
                (p, dp, self.delta * p)
            }
            LawKind::Linear => (1.0 + k * nu, k, 0.0),
            LawKind::Exponential => {
                let p = (k * nu).exp();
                (p, k * p, k * k * p)
            }
        }
    }

    /// The law family.
    pub fn kind(&self) -> LawKind {
        self.kind
    }

    /// The constant δ of (2.2).
    pub fn delta(&self) -> f64 {
        self.delta
    }

    /// Final value p̃_f = p̃(ν_f) of (2.5).
    pub fn p_tilde_f(&self) -> f64 {
        self.p_tilde_f
    }

    /// Final true anomaly ν_f = ω t_f of (2.5).
    pub fn nu_f(&self) -> f64 {
        self.nu_f
    }

    /// Deployment or retrieval.
    pub fn direction(&self) -> Direction {
        if self.p_tilde_f > 1.0 {
            Direction::Deployment
        } else {
            Direction::Retrieval
        }
    }

    /// Initial value G̃0 = G̃(0) = p̃′(0) of (2.6), corrected.
    ///
    /// Differentiating (2.5) gives √δ (p̃_f − ch(ν_f√δ))/sh(ν_f√δ) for δ > 0 and
    /// √−δ (p̃_f − cos(ν_f√−δ))/sin(ν_f√−δ) for δ < 0; the printed
    /// (√δ p̃_f − ch)/sh misplaces a parenthesis. The linear value (p̃_f − 1)/ν_f is
    /// as printed, and the exponential law has G̃ ≡ ln p̃_f/ν_f.
    pub fn g0(&self) -> f64 {
        match self.kind {
            LawKind::Hyperbolic | LawKind::Sinusoidal => {
                self.k * (self.p_tilde_f - self.c_f) / self.s_f
            }
            LawKind::Linear | LawKind::Exponential => self.k,
        }
    }

    /// Maps ν into [0, ν_f], tolerating rounding-size overshoot and rejecting the rest.
    pub(crate) fn check_nu(&self, nu: f64) -> Result<f64> {
        let slack = NU_SLACK * self.nu_f;
        if nu.is_finite() && nu >= -slack && nu <= self.nu_f + slack {
            Ok(nu.clamp(0.0, self.nu_f))
        } else {
            Err(DeployError::NuOutOfRange {
                nu,
                nu_f: self.nu_f,
            })
        }
    }

    /// p̃, p̃′, p̃″, G̃ and G̃′ at ν ∈ [0, ν_f], from the closed forms of (2.5).
    pub fn eval(&self, nu: f64) -> Result<LawState> {
        let nu = self.check_nu(nu)?;
        let (p, dp, d2p) = self.fast_form(nu);
        let g = dp / p;
        Ok(LawState {
            p,
            dp,
            d2p,
            g,
            dg: d2p / p - g * g,
        })
    }

    /// G̃(ν) = p̃′/p̃ (1.7), taken from the law directly; this is the only
    /// deployment-dependent coefficient of (1.8) and (2.1) in a circular orbit.
    ///
    /// The integrators call it at every stage, so the quotient is formed with one
    /// division rather than [`Law::eval`]'s four: with A = p̃_f − ch(kν_f), p̃ sh(kν_f) =
    /// sh(kν_f) ch(kν) + A sh(kν) and p̃′ sh(kν_f)/k = A ch(kν) + sh(kν_f) sh(kν), so that,
    /// with w = e^{−2kν}, G̃ = k (P + M w)/(P − M w), P = A + sh(kν_f) = p̃_f − e^{−kν_f},
    /// M = A − sh(kν_f) = p̃_f − e^{kν_f}; w ≤ 1 cannot overflow. In the same way the
    /// sinusoidal law gives G̃ = k (A cos kν − sin(kν_f) sin kν)/(sin(kν_f) cos kν + A sin kν)
    /// with A = p̃_f − cos(kν_f), and the exponential law G̃ = k exactly. It agrees with
    /// p̃′/p̃ of [`Law::eval`] to rounding (`g_tilde_matches_eval`).
    pub fn g_tilde(&self, nu: f64) -> Result<f64> {
        let nu = self.check_nu(nu)?;
        let k = self.k;
        Ok(match self.kind {
            LawKind::Hyperbolic => {
                let mw = self.g_den * (-2.0 * k * nu).exp();
                k * (self.g_num + mw) / (self.g_num - mw)
            }
            LawKind::Sinusoidal => {
                // libm's sincos (musl's) rather than glibc's, which saves and restores
                // the rounding mode on every call: the two agree to an ulp.
                let (sn, cs) = libm::sincos(k * nu);
                let (a, s_f) = (self.g_num, self.g_den);
                k * (a * cs - s_f * sn) / (s_f * cs + a * sn)
            }
            LawKind::Linear => k / (1.0 + k * nu),
            LawKind::Exponential => k,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CASES: [(f64, f64); 6] = [
        (4.850, 1.5),
        (4.850, 12.0),
        (2.869, 6.0),
        (0.2062, 1.5),
        (0.3485, 12.0),
        (10.0, 40.0),
    ];

    /// The four laws at δ spread over the admissible range, for the cases above.
    fn sample_laws() -> Vec<Law> {
        let mut laws = Vec::new();
        for &(pf, nuf) in &CASES {
            let r = delta_range(pf, nuf).unwrap();
            let mut specs = vec![LawSpec::Linear, LawSpec::Exponential];
            for frac in [0.1, 0.5, 1.0] {
                specs.push(LawSpec::Hyperbolic { delta: frac * r.hi });
                specs.push(LawSpec::Sinusoidal { delta: frac * r.lo });
            }
            for spec in specs {
                laws.push(Law::new(spec, pf, nuf).unwrap());
            }
        }
        laws
    }

    fn grid(nu_f: f64, n: usize) -> impl Iterator<Item = f64> {
        (0..=n).map(move |i| nu_f * i as f64 / n as f64)
    }

    /// The cached evaluation agrees with the closed forms of (2.5) as printed (corrected).
    #[test]
    fn cached_constants_match_closed_form() {
        for law in sample_laws() {
            for nu in grid(law.nu_f(), 50) {
                let s = law.eval(nu).unwrap();
                let (p, dp, d2p) =
                    closed_form(law.kind(), law.delta(), law.p_tilde_f(), law.nu_f(), nu);
                let scale = p.abs().max(law.p_tilde_f());
                assert!((s.p - p).abs() < 1e-13 * scale, "{law:?} ν={nu}: p");
                assert!((s.dp - dp).abs() < 1e-12 * scale, "{law:?} ν={nu}: p′");
                assert!((s.d2p - d2p).abs() < 1e-12 * scale, "{law:?} ν={nu}: p″");
            }
        }
    }

    /// The one-division G̃ of [`Law::g_tilde`] is p̃′/p̃ of [`Law::eval`] to rounding, over
    /// the whole range of ν and δ, up to the limits of (2.7) where p̃′ vanishes at an end.
    #[test]
    fn g_tilde_matches_eval() {
        for law in sample_laws() {
            for nu in grid(law.nu_f(), 200) {
                let (g, s) = (law.g_tilde(nu).unwrap(), law.eval(nu).unwrap());
                let scale = s.g.abs().max(law.k.abs());
                assert!(
                    (g - s.g).abs() <= 1e-13 * scale,
                    "{law:?} ν={nu}: {g} vs {}",
                    s.g
                );
            }
        }
    }

    #[test]
    fn boundary_values() {
        for law in sample_laws() {
            let s0 = law.eval(0.0).unwrap();
            let sf = law.eval(law.nu_f()).unwrap();
            assert!((s0.p - 1.0).abs() < 1e-12, "{law:?}");
            assert!(
                (sf.p - law.p_tilde_f()).abs() < 1e-12 * law.p_tilde_f(),
                "{law:?}"
            );
        }
    }

    /// (2.4): p̃″ = δ p̃, checked with a central finite difference of p̃.
    #[test]
    fn second_derivative_is_delta_p() {
        for law in sample_laws() {
            let h = 1e-3 * law.nu_f();
            for nu in grid(law.nu_f(), 20).filter(|&nu| nu > h && nu < law.nu_f() - h) {
                let f = |x: f64| law.eval(x).unwrap().p;
                let fd = (f(nu + h) - 2.0 * f(nu) + f(nu - h)) / (h * h);
                let s = law.eval(nu).unwrap();
                let scale = s.p.abs() * law.delta().abs().max(1.0 / law.nu_f().powi(2));
                assert!(
                    (fd - law.delta() * s.p).abs() < 1e-4 * scale,
                    "{law:?} ν={nu}: {fd}"
                );
                assert!((s.d2p - law.delta() * s.p).abs() < 1e-12 * scale);
            }
        }
    }

    /// The analytic p̃′ agrees with a finite difference of p̃ (checks the derivative formulas).
    #[test]
    fn first_derivative_matches_finite_difference() {
        for law in sample_laws() {
            let h = 1e-5 * law.nu_f();
            for nu in grid(law.nu_f(), 20).filter(|&nu| nu > h && nu < law.nu_f() - h) {
                let f = |x: f64| law.eval(x).unwrap().p;
                let fd = (f(nu + h) - f(nu - h)) / (2.0 * h);
                let dp = law.eval(nu).unwrap().dp;
                let scale = (law.p_tilde_f() - 1.0).abs() / law.nu_f();
                assert!(
                    (fd - dp).abs() < 1e-6 * scale,
                    "{law:?} ν={nu}: {fd} vs {dp}"
                );
            }
        }
    }

    /// (2.2): G̃′ + G̃² = δ, with G̃′ taken by finite differences of G̃ = p̃′/p̃.
    #[test]
    fn riccati_equation_holds() {
        for law in sample_laws() {
            let h = 1e-4 * law.nu_f();
            for nu in grid(law.nu_f(), 20).filter(|&nu| nu > h && nu < law.nu_f() - h) {
                let g = |x: f64| law.g_tilde(x).unwrap();
                let dg = (g(nu + h) - g(nu - h)) / (2.0 * h);
                let residual = dg + g(nu) * g(nu) - law.delta();
                let scale = law.delta().abs() + g(nu).powi(2) + 1e-3 / law.nu_f().powi(2);
                assert!(residual.abs() < 1e-5 * scale, "{law:?} ν={nu}: {residual}");
            }
        }
    }

    /// (2.6) corrected agrees with p̃′(0) from finite differences; the printed
    /// form (√δ p̃_f − ch)/sh (resp. cos/sin) does not.
    #[test]
    fn initial_slope_eq_2_6() {
        let mut distinguished = 0;
        for law in sample_laws() {
            let h = 1e-6 * law.nu_f();
            let f = |x: f64| law.eval(x).unwrap().p;
            let fd = (-3.0 * f(0.0) + 4.0 * f(h) - f(2.0 * h)) / (2.0 * h);
            let scale = (law.p_tilde_f() - 1.0).abs() / law.nu_f();
            assert!(
                (law.g0() - fd).abs() < 1e-5 * scale,
                "{law:?}: {} vs {fd}",
                law.g0()
            );
            let (pf, nuf, d) = (law.p_tilde_f(), law.nu_f(), law.delta());
            let printed = match law.kind() {
                LawKind::Hyperbolic => {
                    let k = d.sqrt();
                    (k * pf - (k * nuf).cosh()) / (k * nuf).sinh()
                }
                LawKind::Sinusoidal => {
                    let k = (-d).sqrt();
                    (k * pf - (k * nuf).cos()) / (k * nuf).sin()
                }
                _ => continue,
            };
            // The two forms differ by (√|δ| − 1)·ch/sh (resp. cos/sin), so they
            // coincide at |δ| = 1; only laws away from that point can tell them apart.
            if (d.abs().sqrt() - 1.0).abs() > 0.05 {
                assert!(
                    (printed - fd).abs() > 1e-3 * scale,
                    "printed (2.6) unexpectedly agrees for {law:?}"
                );
                distinguished += 1;
            }
        }
        assert!(
            distinguished >= 20,
            "only {distinguished} laws tested the printed form"
        );
    }

    /// Smallest value of sign·p̃′ over a dense grid, for an unchecked δ.
    fn min_signed_slope(kind: LawKind, delta: f64, pf: f64, nuf: f64) -> f64 {
        let sign = if pf > 1.0 { 1.0 } else { -1.0 };
        grid(nuf, 10_000)
            .map(|nu| sign * closed_form(kind, delta, pf, nuf, nu).1)
            .fold(f64::INFINITY, f64::min)
    }

    /// (2.7) corrected: p̃′ keeps its sign at δ1 and δ2 and changes sign just beyond;
    /// the printed δ2 = [arch(p̃_f^∓1)/ν_f]² is undefined (NaN).
    #[test]
    fn monotonicity_range_eq_2_7() {
        for &(pf, nuf) in &CASES {
            let r = delta_range(pf, nuf).unwrap();
            let tol = 1e-9 * (pf - 1.0).abs() / nuf;
            let hy = LawKind::Hyperbolic;
            let si = LawKind::Sinusoidal;
            assert!(min_signed_slope(hy, r.hi, pf, nuf) >= -tol, "δ2 pf={pf}");
            assert!(
                min_signed_slope(hy, r.hi * 1.01, pf, nuf) < 0.0,
                "beyond δ2 pf={pf}"
            );
            assert!(min_signed_slope(si, r.lo, pf, nuf) >= -tol, "δ1 pf={pf}");
            assert!(
                min_signed_slope(si, r.lo * 1.01, pf, nuf) < 0.0,
                "beyond δ1 pf={pf}"
            );
            // The printed upper bound: arch of p̃_f^{-1} (deployment) or p̃_f (retrieval).
            let printed_hi_arg = if pf > 1.0 { 1.0 / pf } else { pf };
            assert!(printed_hi_arg.acosh().is_nan());
            // The printed lower bound agrees with the derived one.
            let printed_lo_arg = if pf > 1.0 { 1.0 / pf } else { pf };
            assert_eq!(-(printed_lo_arg.acos() / nuf).powi(2), r.lo);
        }
    }

    #[test]
    fn exponential_law_is_inside_range_and_is_hyperbolic() {
        for &(pf, nuf) in &CASES {
            let e = Law::new(LawSpec::Exponential, pf, nuf).unwrap();
            assert!(delta_range(pf, nuf).unwrap().contains(e.delta()));
            // δ = G̃(0)² as stated in (2.5).
            assert!((e.delta() - e.g0().powi(2)).abs() < 1e-14);
            let h = Law::new(LawSpec::Hyperbolic { delta: e.delta() }, pf, nuf).unwrap();
            for nu in grid(nuf, 10) {
                let (a, b) = (e.eval(nu).unwrap().p, h.eval(nu).unwrap().p);
                assert!((a - b).abs() < 1e-10 * a, "pf={pf} ν={nu}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn rejects_bad_input() {
        let r = delta_range(4.85, 3.0).unwrap();
        let err = Law::new(LawSpec::Hyperbolic { delta: 1.2 * r.hi }, 4.85, 3.0).unwrap_err();
        assert!(matches!(err, DeployError::DeltaOutOfRange { .. }));
        assert!(err.to_string().contains("(2.7)"), "{err}");
        assert!(matches!(
            Law::new(LawSpec::Sinusoidal { delta: 0.1 }, 4.85, 1.5),
            Err(DeployError::DeltaSignMismatch { .. })
        ));
        assert!(matches!(
            Law::new(LawSpec::Hyperbolic { delta: f64::NAN }, 4.85, 1.5),
            Err(DeployError::DeltaSignMismatch { .. })
        ));
        // A very short manoeuvre makes the exponential δ exceed 3, which (2.3) forbids.
        assert!(matches!(
            Law::new(LawSpec::Exponential, 10.0, 0.5),
            Err(DeployError::DeltaTooLarge { .. })
        ));
        assert!(Law::new(LawSpec::Linear, 1.0, 1.5).is_err());
        assert!(Law::new(LawSpec::Linear, -2.0, 1.5).is_err());
        assert!(Law::new(LawSpec::Linear, 2.0, 0.0).is_err());
        let law = Law::new(LawSpec::Linear, 2.0, 1.5).unwrap();
        assert!(matches!(
            law.eval(1.6),
            Err(DeployError::NuOutOfRange { .. })
        ));
        assert!(law.eval(f64::NAN).is_err());
        assert!(law.eval(1.5 * (1.0 + 1e-12)).is_ok());
    }

    #[test]
    fn from_delta_picks_law_by_sign() {
        assert_eq!(LawSpec::from_delta(0.0), LawSpec::Linear);
        assert_eq!(LawSpec::from_delta(0.2), LawSpec::Hyperbolic { delta: 0.2 });
        assert_eq!(
            LawSpec::from_delta(-0.2),
            LawSpec::Sinusoidal { delta: -0.2 }
        );
    }
}
