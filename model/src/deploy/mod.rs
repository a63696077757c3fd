//! Deployment and retrieval laws of sections 2–5 (numeric).
//!
//! Pure-f64 implementation of Pascal, Djebli & El Bakkali (2001), sections 2–5:
//! system parameters and A(S, L) (1.3) in [`params`]; the laws p̃(ν) (2.5), G̃0 (2.6)
//! and the δ range (2.7) in [`laws`]; the conventional, crawler and intermediate
//! schemes, X (2.5), (4.5)–(4.7) and the constant-angle solution (4.3)–(4.4) in
//! [`schemes`]; the motion S(ν), L(ν) from (2.10), (3.2) in [`profile`].
//! Several printed equations are misprints; the corrected forms are used and
//! each is documented where it is implemented.

pub mod error;
pub mod laws;
pub mod params;
pub mod profile;
pub mod schemes;

pub use error::{DeployError, Result};
pub use laws::{DeltaRange, Direction, Law, LawKind, LawSpec, LawState, delta_range};
pub use params::Params;
pub use profile::{Profile, ProfileState, Roots};
pub use schemes::{
    Coefficients, Scheme, a_conventional, a_crawler, constant_angle_p_tilde_f,
    constant_angle_sin_2theta0, constant_angle_theta0,
};
