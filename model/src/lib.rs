//! The TSS model.
pub mod deploy;
