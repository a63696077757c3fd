//! Errors of the integrators, and the failure value that keeps the partial solution.

use super::solution::Solution;

/// What went wrong during an integration.
///
/// Every variant records the independent variable `nu` (ν) at which the
/// problem was detected and `state`, the last state that was accepted as
/// good there (the initial state if no step was accepted). The state is a
/// `Vec<f64>` so that this type does not depend on the system's dimension and
/// can travel through `anyhow` or `Box<dyn Error>` unchanged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegrationError {
    /// An option or an input (bounds, initial state) is outside its valid range.
    #[error(
        "invalid options: {name} = {value} (expected {expected}); the integration did not start at ν = {nu}"
    )]
    InvalidOptions {
        /// The name of the offending option or input, e.g. `rtol` or `x0[2]`.
        name: String,
        /// The value that was given.
        value: f64,
        /// What a valid value looks like.
        expected: &'static str,
        /// The initial ν, where the integration would have started.
        nu: f64,
        /// The initial state as given.
        state: Vec<f64>,
    },

    /// The step size became too small to make progress in floating point.
    #[error(
        "step-size underflow at ν = {nu}: the controller asked for h = {h:e}, expected |h| >= {h_floor:e} \
         (the largest of h_min, 10·ε·|ν| and the smallest normal f64); the solution is probably singular or the problem stiff near this ν"
    )]
    StepSizeUnderflow {
        /// ν of the last accepted state.
        nu: f64,
        /// The step size the controller asked for.
        h: f64,
        /// The smallest step size that is still accepted.
        h_floor: f64,
        /// The last accepted state.
        state: Vec<f64>,
    },

    /// The right-hand side produced NaN or an infinity and smaller steps did not help.
    #[error(
        "non-finite state at ν = {nu}: the right-hand side produced NaN or ±∞ within h = {h:e} of the last good \
         state, expected finite values (smaller steps did not help; the solution probably blows up here)"
    )]
    NonFiniteState {
        /// ν of the last accepted state.
        nu: f64,
        /// The last step size tried (0 if the right-hand side at the initial state is already non-finite).
        h: f64,
        /// The last accepted state.
        state: Vec<f64>,
    },

    /// The step limit `max_steps` was reached before the end of the interval.
    #[error(
        "step limit exceeded at ν = {nu}: all {max_steps} allowed steps were used before reaching ν = {target}; \
         expected to finish within max_steps (raise it or loosen rtol/atol)"
    )]
    StepLimitExceeded {
        /// ν of the last accepted state.
        nu: f64,
        /// The end of the requested interval.
        target: f64,
        /// The configured limit on attempted (accepted plus rejected) steps.
        max_steps: usize,
        /// The last accepted state.
        state: Vec<f64>,
    },
}

impl IntegrationError {
    /// ν at which the error was detected (the last good ν).
    pub fn nu(&self) -> f64 {
        match self {
            Self::InvalidOptions { nu, .. }
            | Self::StepSizeUnderflow { nu, .. }
            | Self::NonFiniteState { nu, .. }
            | Self::StepLimitExceeded { nu, .. } => *nu,
        }
    }

    /// The last good state, as recorded when the error was detected.
    pub fn state(&self) -> &[f64] {
        match self {
            Self::InvalidOptions { state, .. }
            | Self::StepSizeUnderflow { state, .. }
            | Self::NonFiniteState { state, .. }
            | Self::StepLimitExceeded { state, .. } => state,
        }
    }
}

/// A failed integration: the error together with the partial solution up to the last good step.
///
/// The partial solution reports `is_complete() == false`, and its `last()`
/// is the last accepted state, so it cannot be mistaken for a full run. It is
/// boxed to keep `Result<Solution<N>, IntegrationFailure<N>>` small.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{error}; the last good state there is x = {}", format_state(.error.state()))]
pub struct IntegrationFailure<const N: usize> {
    /// What went wrong, where.
    pub error: IntegrationError,
    /// Everything that was integrated successfully before the error.
    pub partial: Box<Solution<N>>,
}

/// The state as `[x₀, x₁, …]` with every digit an `f64` needs to round-trip,
/// so that a failure can be reproduced from its message.
fn format_state(x: &[f64]) -> String {
    let parts: Vec<String> = x.iter().map(|v| format!("{v:?}")).collect();
    format!("[{}]", parts.join(", "))
}
