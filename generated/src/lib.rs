//! `tethys-generated`: the integrators that `cargo xtask derive` emits from
//! the models (in [`emitted`], never edited by hand) and the small
//! hand-written [`runtime`] that integrates them; [`registry`] lists every
//! emitted system for the generic runner of [`dynamic`].

pub mod dynamic;
pub mod emitted;
// Written by `cargo xtask derive`, already formatted by prettyplease.
#[rustfmt::skip]
pub mod registry;
pub mod runtime;
