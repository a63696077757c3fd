//! Emitted integrators and their runtime.
pub mod runtime;
