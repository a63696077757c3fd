//! Errors raised by the numeric deployment/retrieval library of sections 2–5.

use thiserror::Error;

use super::laws::Direction;

/// Everything that can go wrong when building or evaluating a deployment or
/// retrieval law; every variant names the equation of the paper it enforces.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DeployError {
    /// A scalar input is not finite or lies outside its physical domain.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Name of the parameter as written in the paper.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// What the parameter must satisfy.
        reason: &'static str,
    },

    /// The tether mass fraction leaves no mass for the station, i.e. μ1 ≤ 0 in (1.1).
    #[error(
        "tether too massive: μ3 = ρL/m = {mu3} must be < 1 − μ2 = {limit} so that μ1 > 0 (eq. 1.1)"
    )]
    TetherTooMassive {
        /// The tether mass fraction μ3 = ρL/m.
        mu3: f64,
        /// The bound 1 − μ2.
        limit: f64,
    },

    /// The sub-satellite would sit beyond the end of the tether (section 1 requires S ≤ L).
    #[error(
        "distance S = {s} exceeds tether length L = {l}; section 1 and eq. (1.3) require S ≤ L"
    )]
    DistanceExceedsLength {
        /// Station–sub-satellite distance.
        s: f64,
        /// Tether length.
        l: f64,
    },

    /// δ lies outside the monotonicity range of (2.7), in its corrected form.
    #[error(
        "δ = {delta} is outside the admissible range [δ1, δ2] = [{lo}, {hi}] of eq. (2.7) \
         (corrected: δ1 = −[arccos(p̃_f^∓1)/ν_f]², δ2 = [arch(p̃_f^±1)/ν_f]²) for {direction}; \
         outside it p̃ is not monotone on [0, ν_f]"
    )]
    DeltaOutOfRange {
        /// The rejected δ.
        delta: f64,
        /// Lower bound δ1 of (2.7).
        lo: f64,
        /// Upper bound δ2 of (2.7).
        hi: f64,
        /// Deployment (p̃_f > 1, bounds δ^+) or retrieval (p̃_f < 1, bounds δ^−).
        direction: Direction,
    },

    /// δ has the wrong sign for the chosen law of (2.5).
    #[error("δ = {delta} does not suit the {law} law of eq. (2.5), which needs {needs}")]
    DeltaSignMismatch {
        /// Name of the law.
        law: &'static str,
        /// The rejected δ.
        delta: f64,
        /// The sign condition of (2.5).
        needs: &'static str,
    },

    /// δ ≥ 3, for which the analytical solution (2.3) (δ_θ = √(3 − δ)) does not exist.
    #[error("δ = {delta} must be < 3 (eqs. 2.2–2.3 need δ_θ = √(3 − δ) real)")]
    DeltaTooLarge {
        /// The rejected δ.
        delta: f64,
    },

    /// The true anomaly lies outside the manoeuvre interval [0, ν_f] of (2.5).
    #[error("ν = {nu} is outside the manoeuvre interval [0, ν_f] = [0, {nu_f}] of eq. (2.5)")]
    NuOutOfRange {
        /// The rejected ν.
        nu: f64,
        /// Final true anomaly ν_f.
        nu_f: f64,
    },

    /// An admissibility condition of sections 2–3 fails at some ν.
    #[error("condition {condition} (eq. {equation}) violated at ν = {nu}: {detail}")]
    ConditionViolated {
        /// The condition, in words.
        condition: &'static str,
        /// The equation of the paper stating it.
        equation: &'static str,
        /// The true anomaly where the condition failed.
        nu: f64,
        /// The offending values.
        detail: String,
    },

    /// The constant-angle solution (4.3)–(4.4) would need |sin 2θ0| > 1.
    #[error("no constant-angle solution (eqs. 4.3–4.4): it would need sin 2θ0 = {sin_2theta0}")]
    NoConstantAngle {
        /// The value sin 2θ0 would have to take.
        sin_2theta0: f64,
    },

    /// The root finder for the conventional-scheme length did not converge.
    #[error("root of eq. (2.8) for the conventional scheme did not converge at ν = {nu}")]
    NoConvergence {
        /// The true anomaly where the solve failed.
        nu: f64,
    },
}

/// Result alias of this module.
pub type Result<T> = std::result::Result<T, DeployError>;
