//! The conventional, crawler and intermediate schemes of sections 2–4: their inertia
//! coefficients (4.1), (4.2), (2.9), the ratio X = p̃_f/p_f exactly and by (4.5)–(4.7),
//! and the constant-angle solution (4.3)–(4.4).

use super::error::{DeployError, Result};
use super::laws::Direction;
use super::params::{Params, check_length};

/// A_L of (4.1) for the conventional scheme (L = S, μ3 = ρS/m):
/// A_L = μ2(1 − μ2) + μ3(1/3 − μ3/4) − μ3μ2.
pub fn a_conventional(params: &Params, s: f64) -> Result<f64> {
    let mu2 = params.mu2();
    let mu3 = params.mu3(s)?;
    Ok(mu2 * (1.0 - mu2) + mu3 * (1.0 / 3.0 - 0.25 * mu3) - mu3 * mu2)
}

/// A_S of (4.2) for the crawler scheme (L constant, μ3 = ρL/m), corrected:
/// A_S = μ2(1 − μ2) + μ3 (L/S)² (1/3 − μ3/4) − μ3μ2 L/S.
///
/// The paper prints 4/3 in place of 1/3; only 1/3 reproduces (1.3) with L constant.
pub fn a_crawler(params: &Params, s: f64, l: f64) -> Result<f64> {
    check_length("S", s)?;
    check_length("L", l)?;
    if s > l {
        return Err(DeployError::DistanceExceedsLength { s, l });
    }
    let mu2 = params.mu2();
    let mu3 = params.mu3(l)?;
    let r = l / s;
    Ok(mu2 * (1.0 - mu2) + mu3 * r * r * (1.0 / 3.0 - 0.25 * mu3) - mu3 * mu2 * r)
}

/// Coefficients α, β(q), γ(q) of (2.9)–(2.10) for a scheme starting at (S0, L0).
///
/// With p = S/S0 and q = L/L0, (1.3) becomes A = α − β(q)/p + γ(q)/p² where
/// α = μ2(1 − μ2), β = Kμ2μ3⁰q², γ = K²μ3⁰q³(1/3 − μ3⁰q/4), μ3⁰ = ρL0/m and
/// K = L0/S0, because L/S = Kq/p. The paper prints K = S0/L0, which contradicts
/// both (2.9) and the constraint 0 < p < Kq of (2.12) (that is, S < L).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    mu2: f64,
    mu3_0: f64,
    k: f64,
    l0: f64,
    m: f64,
    rho: f64,
}

impl Coefficients {
    /// Coefficients for initial distance S0 ≤ L0 and initial length L0.
    pub fn new(params: &Params, s0: f64, l0: f64) -> Result<Self> {
        check_length("S0", s0)?;
        check_length("L0", l0)?;
        if s0 > l0 {
            return Err(DeployError::DistanceExceedsLength { s: s0, l: l0 });
        }
        Ok(Self {
            mu2: params.mu2(),
            mu3_0: params.mu3(l0)?,
            k: l0 / s0,
            l0,
            m: params.m(),
            rho: params.rho(),
        })
    }

    /// α = μ2(1 − μ2).
    pub fn alpha(&self) -> f64 {
        self.mu2 * (1.0 - self.mu2)
    }

    /// K = L0/S0 (the corrected definition; see the type documentation).
    pub fn k(&self) -> f64 {
        self.k
    }

    /// μ3⁰ = ρL0/m.
    pub fn mu3_0(&self) -> f64 {
        self.mu3_0
    }

    /// μ2 = m2/m.
    pub fn mu2(&self) -> f64 {
        self.mu2
    }

    /// β(q) = Kμ2μ3⁰q² of (2.9).
    pub fn beta(&self, q: f64) -> f64 {
        self.k * self.mu2 * self.mu3_0 * q * q
    }

    /// dβ/dq and d²β/dq².
    pub(crate) fn beta_derivs(&self, q: f64) -> (f64, f64) {
        let c = 2.0 * self.k * self.mu2 * self.mu3_0;
        (c * q, c)
    }

    /// γ(q) = K²μ3⁰q³(1/3 − μ3⁰q/4) of (2.9).
    pub fn gamma(&self, q: f64) -> f64 {
        self.k * self.k * self.mu3_0 * q.powi(3) * (1.0 / 3.0 - 0.25 * self.mu3_0 * q)
    }

    /// dγ/dq and d²γ/dq².
    pub(crate) fn gamma_derivs(&self, q: f64) -> (f64, f64) {
        let c = self.k * self.k * self.mu3_0;
        (
            c * (q * q - self.mu3_0 * q.powi(3)),
            c * (2.0 * q - 3.0 * self.mu3_0 * q * q),
        )
    }

    /// A = α − β(q)/p + γ(q)/p² of (2.9); q must keep μ3 = μ3⁰q < 1 − μ2.
    pub fn a(&self, p: f64, q: f64) -> Result<f64> {
        check_length("p", p)?;
        check_length("q", q)?;
        let mu3 = self.rho * self.l0 * q / self.m;
        let limit = 1.0 - self.mu2;
        if mu3 >= limit {
            return Err(DeployError::TetherTooMassive { mu3, limit });
        }
        Ok(self.alpha() - self.beta(q) / p + self.gamma(q) / (p * p))
    }

    /// A0 = A at p = q = 1 (2.9).
    pub fn a0(&self) -> f64 {
        self.alpha() - self.beta(1.0) + self.gamma(1.0)
    }

    /// Discriminant Δ = β² − 4α(γ − A0 p̃²) of (2.10) at given q and p̃.
    pub fn discriminant(&self, q: f64, p_tilde: f64) -> f64 {
        let b = self.beta(q);
        b * b - 4.0 * self.alpha() * (self.gamma(q) - self.a0() * p_tilde * p_tilde)
    }

    /// Δ0 = [2μ2(1 − μ2) − Kμ2μ3⁰]² of (2.11), the discriminant at ν = 0.
    pub fn delta_0(&self) -> f64 {
        (2.0 * self.alpha() - self.k * self.mu2 * self.mu3_0).powi(2)
    }

    /// Δ_f = [2μ2(1 − μ2)p_f − Kμ2μ3⁰q_f²]² of (2.11), the discriminant at ν_f.
    pub fn delta_f(&self, p_f: f64, q_f: f64) -> f64 {
        (2.0 * self.alpha() * p_f - self.k * self.mu2 * self.mu3_0 * q_f * q_f).powi(2)
    }

    /// Both roots (p−, p+) = (β ∓ √Δ)/(2α) of (2.10), eq. (3.2); `None` when Δ < 0.
    pub fn roots(&self, q: f64, p_tilde: f64) -> Option<(f64, f64)> {
        let d = self.discriminant(q, p_tilde);
        if d < 0.0 || !d.is_finite() {
            return None;
        }
        let (b, two_a) = (self.beta(q), 2.0 * self.alpha());
        Some(((b - d.sqrt()) / two_a, (b + d.sqrt()) / two_a))
    }

    /// Δ′ of section 3 in its general form, Δ′ = 2ββ′ − 4α(γ′ − 2A0p̃p̃′), from q, q′, p̃, p̃′.
    ///
    /// The paper's −4K²μ2μ3⁰q²q′μ1 + 8μ2(1 − μ2)A0p̃p̃′ is the same expression once
    /// μ3⁰q − 1 + μ2 = −μ1 is used; the test `root_derivatives_eq_3_3` checks both.
    pub fn discriminant_derivative(&self, q: f64, dq: f64, p_tilde: f64, dp_tilde: f64) -> f64 {
        let (b1, _) = self.beta_derivs(q);
        let (g1, _) = self.gamma_derivs(q);
        2.0 * self.beta(q) * b1 * dq
            - 4.0 * self.alpha() * (g1 * dq - 2.0 * self.a0() * p_tilde * dp_tilde)
    }

    /// The ν-derivatives (p′−, p′+) = β′/(2α) ∓ Δ′/(4α√Δ) of both roots (3.2), eq. (3.3),
    /// with β′ = 2Kμ2μ3⁰qq′; `None` where Δ ≤ 0 (the roots meet and p′± is infinite).
    ///
    /// Section 3 keeps p+ because p′− always has the sign that (3.1) forbids: in S+/L−,
    /// q′ < 0 gives β′ < 0 and Δ′ > 0, so p′− < 0 while p must grow; in S−/L+ every sign
    /// is reversed. The crawler scheme (q′ = 0) is the special case β′ = 0.
    pub fn root_derivatives(
        &self,
        q: f64,
        dq: f64,
        p_tilde: f64,
        dp_tilde: f64,
    ) -> Option<(f64, f64)> {
        let d = self.discriminant(q, p_tilde);
        if !(d.is_finite() && d > 0.0) {
            return None;
        }
        let alpha = self.alpha();
        let db = self.beta_derivs(q).0 * dq;
        let dd = self.discriminant_derivative(q, dq, p_tilde, dp_tilde);
        let (mean, half) = (db / (2.0 * alpha), dd / (4.0 * alpha * d.sqrt()));
        Some((mean - half, mean + half))
    }

    /// The constant b = K²μ3⁰/(3μ2) of (3.4).
    pub fn b_approx(&self) -> f64 {
        self.k * self.k * self.mu3_0 / (3.0 * self.mu2)
    }

    /// Approximate root p+ ≈ [p̃²(1 + b) − bq³]^{1/2} of (3.4), valid for μ2, μ3 ≪ 1;
    /// `None` when the radicand is negative.
    pub fn p_plus_approx(&self, q: f64, p_tilde: f64) -> Option<f64> {
        let b = self.b_approx();
        let r = p_tilde * p_tilde * (1.0 + b) - b * q.powi(3);
        (r >= 0.0).then(|| r.sqrt())
    }
}

/// A deployment/retrieval scheme with its end states (lengths in metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scheme {
    /// Conventional scheme: L = S throughout, A = A_L of (4.1).
    Conventional {
        /// Initial distance S0.
        s0: f64,
        /// Final distance S_f.
        sf: f64,
    },
    /// Crawler scheme: the tether is fully deployed (L constant), A = A_S of (4.2).
    Crawler {
        /// Initial distance S0.
        s0: f64,
        /// Final distance S_f.
        sf: f64,
        /// Constant tether length L.
        l: f64,
    },
    /// Intermediate scheme of section 3: S+/L− (p_f > 1, q_f < 1) for deployment,
    /// S−/L+ (p_f < 1, q_f > 1) for retrieval, A = A_LS of (2.9).
    Intermediate {
        /// Initial distance S0.
        s0: f64,
        /// Final distance S_f.
        sf: f64,
        /// Initial tether length L0.
        l0: f64,
        /// Final tether length L_f.
        lf: f64,
    },
}

impl Scheme {
    /// Initial distance S0.
    pub fn s0(&self) -> f64 {
        match *self {
            Scheme::Conventional { s0, .. }
            | Scheme::Crawler { s0, .. }
            | Scheme::Intermediate { s0, .. } => s0,
        }
    }

    /// Final distance S_f.
    pub fn sf(&self) -> f64 {
        match *self {
            Scheme::Conventional { sf, .. }
            | Scheme::Crawler { sf, .. }
            | Scheme::Intermediate { sf, .. } => sf,
        }
    }

    /// Initial tether length L0.
    pub fn l0(&self) -> f64 {
        match *self {
            Scheme::Conventional { s0, .. } => s0,
            Scheme::Crawler { l, .. } => l,
            Scheme::Intermediate { l0, .. } => l0,
        }
    }

    /// Final tether length L_f.
    pub fn lf(&self) -> f64 {
        match *self {
            Scheme::Conventional { sf, .. } => sf,
            Scheme::Crawler { l, .. } => l,
            Scheme::Intermediate { lf, .. } => lf,
        }
    }

    /// p_f = S_f/S0 of (2.5).
    pub fn p_f(&self) -> f64 {
        self.sf() / self.s0()
    }

    /// q_f = L_f/L0 (section 2).
    pub fn q_f(&self) -> f64 {
        self.lf() / self.l0()
    }

    /// Checks positive finite lengths, S ≤ L at both ends, μ1 > 0 at both ends,
    /// p_f ≠ 1 and, for the intermediate scheme, the sign pattern S+/L− or S−/L+ of (3.1).
    pub fn validate(&self, params: &Params) -> Result<Direction> {
        for (name, v) in [
            ("S0", self.s0()),
            ("S_f", self.sf()),
            ("L0", self.l0()),
            ("L_f", self.lf()),
        ] {
            check_length(name, v)?;
        }
        params.a(self.s0(), self.l0())?;
        params.a(self.sf(), self.lf())?;
        let direction = Direction::of("p_f", self.p_f())?;
        if let Scheme::Intermediate { .. } = self {
            let q_f = self.q_f();
            let ok = match direction {
                Direction::Deployment => q_f < 1.0,
                Direction::Retrieval => q_f > 1.0,
            };
            if !ok {
                return Err(DeployError::ConditionViolated {
                    condition: "intermediate scheme is S+/L− (p_f > 1, q_f < 1) or S−/L+ (p_f < 1, q_f > 1)",
                    equation: "3.1",
                    nu: 0.0,
                    detail: format!("p_f = {}, q_f = {q_f}", self.p_f()),
                });
            }
        }
        Ok(direction)
    }

    /// A0 = A(S0, L0) by (1.3).
    pub fn a0(&self, params: &Params) -> Result<f64> {
        self.validate(params)?;
        params.a(self.s0(), self.l0())
    }

    /// A_f = A(S_f, L_f) by (1.3).
    pub fn af(&self, params: &Params) -> Result<f64> {
        self.validate(params)?;
        params.a(self.sf(), self.lf())
    }

    /// Exact X = p̃_f/p_f = √(A_f/A0) of (2.5).
    pub fn x_exact(&self, params: &Params) -> Result<f64> {
        Ok((self.af(params)? / self.a0(params)?).sqrt())
    }

    /// p̃_f = X p_f of (2.5), the final value the law p̃ must reach.
    pub fn p_tilde_f(&self, params: &Params) -> Result<f64> {
        Ok(self.x_exact(params)? * self.p_f())
    }

    /// The paper's approximation (4.5), which approximates A_f/A0 = X², not X.
    ///
    /// It follows from A ≈ μ2 + μ3(L/S)²/3 (μ2, μ3 ≪ 1):
    /// crawler (3μ2S0²p_f² + μ3L²)/(p_f²(3μ2S0² + μ3L²)),
    /// intermediate (3μ2p_f² + μ3⁰K²q_f³)/(p_f²(3μ2 + μ3⁰K²)) with K = L0/S0.
    /// The paper gives no formula for the conventional scheme; the same
    /// approximation yields (3μ2 + μ3_f)/(3μ2 + μ3_0) there.
    pub fn x_squared_approx(&self, params: &Params) -> Result<f64> {
        let (a, b) = self.approx_ab(params)?;
        Ok((1.0 + a) / (1.0 + b))
    }

    /// X ≈ √(4.5): the small-mass approximation of X itself.
    pub fn x_approx(&self, params: &Params) -> Result<f64> {
        Ok(self.x_squared_approx(params)?.sqrt())
    }

    /// The right-hand side of (4.6), which approximates X² − 1 (printed as "X − 1").
    pub fn x_squared_minus_one_approx(&self, params: &Params) -> Result<f64> {
        let (a, b) = self.approx_ab(params)?;
        Ok((a - b) / (1.0 + b))
    }

    /// The pair (a, b) of (4.7), with (4.5) = (1 + a)/(1 + b).
    ///
    /// Intermediate: a = μ3⁰K²q_f³/(3μ2p_f²), b = μ3⁰K²/(3μ2); crawler: a1 =
    /// μ3L²/(3μ2S0²p_f²), b1 = μ3L²/(3μ2S0²); conventional (not in the paper):
    /// a = μ3_f/(3μ2), b = μ3_0/(3μ2).
    pub fn approx_ab(&self, params: &Params) -> Result<(f64, f64)> {
        self.validate(params)?;
        let mu2 = params.mu2();
        let p_f = self.p_f();
        Ok(match *self {
            Scheme::Conventional { s0, sf } => {
                (params.mu3(sf)? / (3.0 * mu2), params.mu3(s0)? / (3.0 * mu2))
            }
            Scheme::Crawler { s0, l, .. } => {
                let b1 = params.mu3(l)? * l * l / (3.0 * mu2 * s0 * s0);
                (b1 / (p_f * p_f), b1)
            }
            Scheme::Intermediate { s0, l0, .. } => {
                let k = l0 / s0;
                let b = params.mu3(l0)? * k * k / (3.0 * mu2);
                (b * self.q_f().powi(3) / (p_f * p_f), b)
            }
        })
    }
}

/// sin 2θ0 = −(4/3)G̃ of (4.3): the constant tether angle sustained by a constant G̃.
pub fn constant_angle_sin_2theta0(g_tilde: f64) -> f64 {
    -4.0 / 3.0 * g_tilde
}

/// ln p̃_f = −(3/4)ν_f sin 2θ0 of (4.4), returned as p̃_f.
pub fn constant_angle_p_tilde_f(sin_2theta0: f64, nu_f: f64) -> f64 {
    (-0.75 * nu_f * sin_2theta0).exp()
}

/// The constant angle θ0 ∈ [−π/4, π/4] of (4.3)–(4.4) for a manoeuvre reaching p̃_f at ν_f;
/// it exists only if |(4/3) ln p̃_f/ν_f| ≤ 1.
pub fn constant_angle_theta0(p_tilde_f: f64, nu_f: f64) -> Result<f64> {
    super::laws::check_nu_f(nu_f)?;
    if !(p_tilde_f.is_finite() && p_tilde_f > 0.0) {
        return Err(DeployError::InvalidParameter {
            name: "p̃_f",
            value: p_tilde_f,
            reason: "must be finite and > 0",
        });
    }
    let s = constant_angle_sin_2theta0(p_tilde_f.ln() / nu_f);
    if s.abs() > 1.0 {
        return Err(DeployError::NoConstantAngle { sin_2theta0: s });
    }
    Ok(0.5 * s.asin())
}

#[cfg(test)]
mod tests {
    use super::*;

    const KM: f64 = 1.0e3;

    /// The six rows of the table of section 5, with the printed p̃_f.
    fn table() -> [(&'static str, Scheme, f64); 6] {
        [
            (
                "deploy conventional",
                Scheme::Conventional {
                    s0: 10.0 * KM,
                    sf: 100.0 * KM,
                },
                10.0,
            ),
            (
                "deploy crawler",
                Scheme::Crawler {
                    s0: 10.0 * KM,
                    sf: 100.0 * KM,
                    l: 100.0 * KM,
                },
                4.850,
            ),
            (
                "deploy S+/L-",
                Scheme::Intermediate {
                    s0: 10.0 * KM,
                    sf: 100.0 * KM,
                    l0: 150.0 * KM,
                    lf: 100.0 * KM,
                },
                2.869,
            ),
            (
                "retrieve conventional",
                Scheme::Conventional {
                    s0: 100.0 * KM,
                    sf: 10.0 * KM,
                },
                0.1,
            ),
            (
                "retrieve crawler",
                Scheme::Crawler {
                    s0: 100.0 * KM,
                    sf: 10.0 * KM,
                    l: 100.0 * KM,
                },
                0.2062,
            ),
            (
                "retrieve S-/L+",
                Scheme::Intermediate {
                    s0: 100.0 * KM,
                    sf: 10.0 * KM,
                    l0: 100.0 * KM,
                    lf: 150.0 * KM,
                },
                0.3485,
            ),
        ]
    }

    /// Rounds to four significant digits.
    fn sig4(x: f64) -> f64 {
        let e = x.abs().log10().floor() as i32 - 3;
        (x / 10f64.powi(e)).round() * 10f64.powi(e)
    }

    /// The table of section 5 to four significant digits. The conventional rows
    /// assume a massless tether (X = 1) as the paper does; the massive-tether
    /// conventional values are printed and checked to differ from it by < 1 %.
    #[test]
    fn table_section_5() {
        let massive = Params::paper();
        let massless = Params::new(5000.0, 850.0, 0.0).unwrap();
        for (name, scheme, expected) in table() {
            let params = match scheme {
                Scheme::Conventional { .. } => massless,
                _ => massive,
            };
            let pt = scheme.p_tilde_f(&params).unwrap();
            let x = scheme.x_exact(&params).unwrap();
            println!("{name}: p_f = {}, X = {x:.6}, p̃_f = {pt:.6}", scheme.p_f());
            assert!(
                (sig4(pt) - expected).abs() < 1e-9 * expected,
                "{name}: p̃_f = {pt}, table {expected}"
            );
            if let Scheme::Conventional { .. } = scheme {
                let xm = scheme.x_exact(&massive).unwrap();
                let ptm = scheme.p_tilde_f(&massive).unwrap();
                println!("{name} (massive tether): X = {xm:.6}, p̃_f = {ptm:.6}");
                assert!((xm - 1.0).abs() < 1e-2 && xm != 1.0);
            }
        }
    }

    /// (4.1) is (1.3) with L = S.
    #[test]
    fn conventional_a_eq_4_1() {
        let p = Params::paper();
        for s in [1.0 * KM, 10.0 * KM, 100.0 * KM, 500.0 * KM] {
            let (a, b) = (a_conventional(&p, s).unwrap(), p.a(s, s).unwrap());
            assert!((a - b).abs() < 1e-14, "S={s}: {a} vs {b}");
        }
    }

    /// (4.2) with 1/3 is (1.3) with L fixed; the printed 4/3 is not.
    #[test]
    fn crawler_a_eq_4_2_misprint() {
        let p = Params::paper();
        let l = 100.0 * KM;
        for s in [10.0 * KM, 30.0 * KM, 100.0 * KM] {
            let exact = p.a(s, l).unwrap();
            let corrected = a_crawler(&p, s, l).unwrap();
            let (mu2, mu3, r) = (p.mu2(), p.mu3(l).unwrap(), l / s);
            let printed =
                mu2 * (1.0 - mu2) + mu3 * r * r * (4.0 / 3.0 - 0.25 * mu3) - mu3 * mu2 * r;
            assert!((corrected - exact).abs() < 1e-14 * exact, "S={s}");
            assert!(
                (printed - exact).abs() > 0.03 * exact,
                "S={s}: printed {printed} vs {exact}"
            );
        }
    }

    /// (2.9) reproduces (1.3) only with K = L0/S0, not with the printed K = S0/L0.
    #[test]
    fn intermediate_a_eq_2_9_needs_k_l0_over_s0() {
        let p = Params::paper();
        let (s0, l0) = (10.0 * KM, 150.0 * KM);
        let c = Coefficients::new(&p, s0, l0).unwrap();
        assert_eq!(c.k(), 15.0);
        let mu3_0 = c.mu3_0();
        let k_printed = s0 / l0;
        let mut worst_printed: f64 = 0.0;
        for &(pp, q) in &[(1.0, 1.0), (3.0, 0.8), (10.0, 2.0 / 3.0), (5.0, 0.9)] {
            let exact = p.a(s0 * pp, l0 * q).unwrap();
            let via = c.a(pp, q).unwrap();
            assert!(
                (via - exact).abs() < 1e-13 * exact,
                "p={pp} q={q}: {via} vs {exact}"
            );
            // (2.10) is A p² − A0 p̃² written out: compare αp² − βp + γ with A p².
            let poly = c.alpha() * pp * pp - c.beta(q) * pp + c.gamma(q);
            assert!((poly - exact * pp * pp).abs() < 1e-12 * exact * pp * pp);
            let printed = c.alpha() - k_printed * p.mu2() * mu3_0 * q * q / pp
                + k_printed.powi(2) * mu3_0 * q.powi(3) * (1.0 / 3.0 - 0.25 * mu3_0 * q)
                    / (pp * pp);
            worst_printed = worst_printed.max(((printed - exact) / exact).abs());
        }
        assert!(
            worst_printed > 0.5,
            "printed K = S0/L0 unexpectedly fits: {worst_printed}"
        );
        assert!((c.a0() - p.a(s0, l0).unwrap()).abs() < 1e-14);
    }

    /// (2.11): Δ0 and Δ_f as printed equal the discriminant of (2.10) evaluated
    /// directly at (q, p̃) = (1, 1) and (q_f, p̃_f).
    #[test]
    fn discriminant_eq_2_11() {
        let p = Params::paper();
        for (_, scheme, _) in table() {
            if let Scheme::Conventional { .. } = scheme {
                continue;
            }
            let c = Coefficients::new(&p, scheme.s0(), scheme.l0()).unwrap();
            let pt = scheme.p_tilde_f(&p).unwrap();
            let d0 = c.discriminant(1.0, 1.0);
            let df = c.discriminant(scheme.q_f(), pt);
            assert!(
                (d0 - c.delta_0()).abs() < 1e-12 * d0,
                "{d0} vs {}",
                c.delta_0()
            );
            let dff = c.delta_f(scheme.p_f(), scheme.q_f());
            assert!((df - dff).abs() < 1e-10 * df, "{df} vs {dff}");
            // The end states are the root p+ of (3.2).
            let (_, p0) = c.roots(1.0, 1.0).unwrap();
            let (_, pf) = c.roots(scheme.q_f(), pt).unwrap();
            assert!((p0 - 1.0).abs() < 1e-12 && (pf - scheme.p_f()).abs() < 1e-10 * scheme.p_f());
        }
    }

    /// (4.5) approximates X² = A_f/A0, not X: for the table it is within 15 % of X²
    /// but 45 %–250 % away from X.
    #[test]
    fn x_approx_eq_4_5_is_x_squared() {
        let p = Params::paper();
        for (name, scheme, _) in table() {
            if let Scheme::Conventional { .. } = scheme {
                continue;
            }
            let x = scheme.x_exact(&p).unwrap();
            let printed = scheme.x_squared_approx(&p).unwrap();
            let rel_x2 = (printed / (x * x) - 1.0).abs();
            let rel_x = (printed / x - 1.0).abs();
            println!(
                "{name}: X = {x:.4}, X² = {:.4}, (4.5) = {printed:.4}",
                x * x
            );
            assert!(rel_x2 < 0.15 && rel_x > 0.4, "{name}: {rel_x2} {rel_x}");
            let x6 = scheme.x_squared_minus_one_approx(&p).unwrap();
            assert!((x6 - (printed - 1.0)).abs() < 1e-14, "(4.6) is (4.5) − 1");
        }
    }

    /// As μ2, μ3 → 0 the approximation (4.5) converges to X², confirming what it approximates.
    #[test]
    fn x_approx_eq_4_5_converges_for_small_masses() {
        let scale = 1000.0;
        let p = Params::new(5000.0 * scale, 850.0, 7.5e-4).unwrap();
        for (name, scheme, _) in table() {
            let x = scheme.x_exact(&p).unwrap();
            let printed = scheme.x_squared_approx(&p).unwrap();
            assert!(
                (printed / (x * x) - 1.0).abs() < 1e-3,
                "{name}: {printed} vs {}",
                x * x
            );
            assert!((scheme.x_approx(&p).unwrap() / x - 1.0).abs() < 1e-3);
        }
    }

    /// Section 4 and (4.7): X_LS < X_S < 1 in deployment (a = a1, b > b1) and
    /// X_LS > X_S > 1 in retrieval (a > a1, b = b1), exactly and approximately.
    #[test]
    fn ordering_eq_4_7() {
        let p = Params::paper();
        let t = table();
        for (crawler, inter, deploy) in [(t[1].1, t[2].1, true), (t[4].1, t[5].1, false)] {
            let (xs, xls) = (crawler.x_exact(&p).unwrap(), inter.x_exact(&p).unwrap());
            let (a1, b1) = crawler.approx_ab(&p).unwrap();
            let (a, b) = inter.approx_ab(&p).unwrap();
            if deploy {
                assert!(xls < xs && xs < 1.0);
                assert!((a - a1).abs() < 1e-12 * a && b > b1);
            } else {
                assert!(xls > xs && xs > 1.0);
                assert!((b - b1).abs() < 1e-12 * b && a > a1);
            }
            let diff = (1.0 + a) / (1.0 + b) - (1.0 + a1) / (1.0 + b1);
            let approx =
                inter.x_squared_approx(&p).unwrap() - crawler.x_squared_approx(&p).unwrap();
            assert!((diff - approx).abs() < 1e-12 && diff.signum() == (xls - xs).signum());
        }
    }

    /// (4.3)–(4.4): the constant angle from the exponential law satisfies (1.8) with
    /// θ′ = φ = 0, σ = 1, and (4.4) returns p̃_f.
    #[test]
    fn constant_angle_eq_4_3_4_4() {
        let (pf, nuf) = (4.850, 20.0);
        let theta0 = constant_angle_theta0(pf, nuf).unwrap();
        let g = pf.ln() / nuf;
        // (1.8) with θ″ = θ′ = φ = φ′ = 0 and σ = 1 reduces to 2G̃ + (3/2) sin 2θ0 = 0.
        assert!((2.0 * g + 1.5 * (2.0 * theta0).sin()).abs() < 1e-15);
        assert!(theta0 < 0.0, "deployment tilts the tether backwards");
        let s = constant_angle_sin_2theta0(g);
        assert!((constant_angle_p_tilde_f(s, nuf) - pf).abs() < 1e-12 * pf);
        // The paper's |sin 2θ0| = (4/3) ln(X p_f)/ν_f for S+/L−.
        assert!((s.abs() - 4.0 / 3.0 * pf.ln() / nuf).abs() < 1e-15);
        assert!(matches!(
            constant_angle_theta0(10.0, 1.0),
            Err(DeployError::NoConstantAngle { .. })
        ));
        assert!(constant_angle_theta0(-1.0, 1.0).is_err());
    }

    #[test]
    fn validation_errors() {
        let p = Params::paper();
        let bad = [
            Scheme::Conventional { s0: 10.0, sf: 10.0 },
            Scheme::Crawler {
                s0: 10.0,
                sf: 200.0,
                l: 100.0,
            },
            Scheme::Intermediate {
                s0: 10.0,
                sf: 100.0,
                l0: 150.0,
                lf: 200.0,
            },
            Scheme::Intermediate {
                s0: 10.0,
                sf: f64::NAN,
                l0: 150.0,
                lf: 100.0,
            },
            Scheme::Conventional {
                s0: 10.0,
                sf: 1.0e7,
            },
        ];
        for s in bad {
            assert!(s.x_exact(&p).is_err(), "{s:?}");
        }
        let err = bad[2].validate(&p).unwrap_err();
        assert!(err.to_string().contains("3.1"), "{err}");
    }
}
