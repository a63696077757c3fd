//! System parameters (m, m2, ρ) and the inertia coefficient A(S, L) of eq. (1.3).

use super::error::{DeployError, Result};

/// Total mass m of the system, kg (section 5).
pub const PAPER_TOTAL_MASS: f64 = 5.0e3;
/// Sub-satellite mass m2, kg (section 5).
pub const PAPER_SUBSATELLITE_MASS: f64 = 850.0;
/// Linear density ρ of the tether, kg/m (section 5).
pub const PAPER_TETHER_DENSITY: f64 = 7.5e-4;

/// Masses of the tethered system: total mass m, sub-satellite mass m2 and
/// tether linear density ρ (section 1, eq. 1.1).
///
/// Lengths passed to the methods are in metres because ρ is in kg/m.
/// A zero density describes a massless tether, for which A is constant
/// and X = 1 in every scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    m: f64,
    m2: f64,
    rho: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self::paper()
    }
}

/// Checks that a length is finite and strictly positive.
pub(crate) fn check_length(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(DeployError::InvalidParameter {
            name,
            value,
            reason: "a length must be finite and > 0",
        })
    }
}

impl Params {
    /// Builds validated parameters: m > 0, 0 < m2 < m (so μ2 = m2/m ∈ (0, 1)) and ρ ≥ 0, all finite.
    pub fn new(m: f64, m2: f64, rho: f64) -> Result<Self> {
        if !(m.is_finite() && m > 0.0) {
            return Err(DeployError::InvalidParameter {
                name: "m",
                value: m,
                reason: "total mass must be finite and > 0",
            });
        }
        if !(m2.is_finite() && m2 > 0.0 && m2 < m) {
            return Err(DeployError::InvalidParameter {
                name: "m2",
                value: m2,
                reason: "sub-satellite mass must satisfy 0 < m2 < m so that μ2 ∈ (0, 1) (eq. 1.1)",
            });
        }
        if !(rho.is_finite() && rho >= 0.0) {
            return Err(DeployError::InvalidParameter {
                name: "ρ",
                value: rho,
                reason: "tether linear density must be finite and ≥ 0",
            });
        }
        Ok(Self { m, m2, rho })
    }

    /// The parameter values of section 5: m = 5000 kg, m2 = 850 kg, ρ = 7.5·10⁻⁴ kg/m.
    pub fn paper() -> Self {
        Self {
            m: PAPER_TOTAL_MASS,
            m2: PAPER_SUBSATELLITE_MASS,
            rho: PAPER_TETHER_DENSITY,
        }
    }

    /// Total mass m, kg.
    pub fn m(&self) -> f64 {
        self.m
    }

    /// Sub-satellite mass m2, kg.
    pub fn m2(&self) -> f64 {
        self.m2
    }

    /// Tether linear density ρ, kg/m.
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// Sub-satellite mass fraction μ2 = m2/m of (1.1); always in (0, 1).
    pub fn mu2(&self) -> f64 {
        self.m2 / self.m
    }

    /// Tether mass fraction μ3 = ρL/m of (1.1), checked to satisfy μ3 < 1 − μ2 (μ1 > 0).
    pub fn mu3(&self, l: f64) -> Result<f64> {
        check_length("L", l)?;
        let mu3 = self.rho * l / self.m;
        let limit = 1.0 - self.mu2();
        if mu3 < limit {
            Ok(mu3)
        } else {
            Err(DeployError::TetherTooMassive { mu3, limit })
        }
    }

    /// Station mass fraction μ1 = 1 − μ2 − μ3 of (1.1).
    pub fn mu1(&self, l: f64) -> Result<f64> {
        Ok(1.0 - self.mu2() - self.mu3(l)?)
    }

    /// Inertia coefficient A(S, L) of (1.3), written exactly as printed:
    /// A = μ1μ2 + (μ3/4)(μ1 + μ2 + 1/3)(L/S)² − μ2μ3(L/S − 1).
    ///
    /// It equals I/(mS²), I being the moment of inertia about the mass centre of
    /// point masses m1 at 0, m2 at S and a uniform tether on [0, L]; it therefore
    /// needs 0 < S ≤ L.
    pub fn a(&self, s: f64, l: f64) -> Result<f64> {
        check_length("S", s)?;
        check_length("L", l)?;
        if s > l {
            return Err(DeployError::DistanceExceedsLength { s, l });
        }
        let mu2 = self.mu2();
        let mu3 = self.mu3(l)?;
        let mu1 = 1.0 - mu2 - mu3;
        let r = l / s;
        Ok(mu1 * mu2 + 0.25 * mu3 * (mu1 + mu2 + 1.0 / 3.0) * r * r - mu2 * mu3 * (r - 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_values_and_fractions() {
        let p = Params::paper();
        assert_eq!(p, Params::default());
        assert!((p.mu2() - 0.17).abs() < 1e-15);
        assert!((p.mu3(100.0e3).unwrap() - 0.015).abs() < 1e-15);
        assert!((p.mu1(100.0e3).unwrap() - 0.815).abs() < 1e-15);
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(Params::new(0.0, 1.0, 0.0).is_err());
        assert!(Params::new(10.0, 10.0, 0.0).is_err());
        assert!(Params::new(10.0, -1.0, 0.0).is_err());
        assert!(Params::new(10.0, 1.0, -1e-3).is_err());
        assert!(Params::new(10.0, 1.0, f64::NAN).is_err());
        assert!(Params::new(10.0, 1.0, 0.0).is_ok());
    }

    #[test]
    fn a_rejects_bad_geometry() {
        let p = Params::paper();
        assert!(matches!(
            p.a(2.0, 1.0),
            Err(DeployError::DistanceExceedsLength { .. })
        ));
        assert!(p.a(0.0, 1.0).is_err());
        assert!(p.a(1.0, f64::INFINITY).is_err());
        // A tether of 6000 km would outweigh the whole system (μ3 = 0.9 > 1 − μ2).
        assert!(matches!(
            p.a(1.0e6, 6.0e6),
            Err(DeployError::TetherTooMassive { .. })
        ));
    }

    /// (1.3) must be the moment of inertia about the mass centre divided by mS²,
    /// computed here independently from first and second mass moments.
    #[test]
    fn a_is_normalised_inertia() {
        let p = Params::paper();
        for &(s, l) in &[
            (10.0e3, 100.0e3),
            (100.0e3, 100.0e3),
            (10.0e3, 150.0e3),
            (3.0e3, 7.0e3),
        ] {
            let (mu2, mu3) = (p.mu2(), p.mu3(l).unwrap());
            let first = mu2 * s + mu3 * l / 2.0;
            let second = mu2 * s * s + mu3 * l * l / 3.0;
            let inertia = (second - first * first) / (s * s);
            let a = p.a(s, l).unwrap();
            assert!(
                (a - inertia).abs() < 1e-12 * a,
                "S={s} L={l}: {a} vs {inertia}"
            );
        }
    }

    #[test]
    fn massless_tether_gives_constant_a() {
        let p = Params::new(5000.0, 850.0, 0.0).unwrap();
        let a1 = p.a(10.0e3, 100.0e3).unwrap();
        let a2 = p.a(100.0e3, 100.0e3).unwrap();
        assert!((a1 - 0.17 * 0.83).abs() < 1e-15 && (a2 - a1).abs() < 1e-15);
    }
}
