//! `tethys-generated`: the integrators that `cargo xtask derive` emits from
//! the models (in [`emitted`], never edited by hand) and the small
//! hand-written [`runtime`] that integrates them; [`registry`] lists every
//! emitted system for the generic runner of [`dynamic`], and
//! [`cases`] the inputs of the case files compiled to Rust.

// Written by `cargo xtask derive` from `model/cases/*.toml`.
#[rustfmt::skip]
pub mod cases;
pub mod dynamic;
pub mod emitted;
// Written by `cargo xtask derive`, already formatted by prettyplease.
#[rustfmt::skip]
pub mod registry;
pub mod runtime;
