//! `tethys-generated`: the integrators that `cargo xtask derive` emits from
//! the models (in [`emitted`], never edited by hand) and the small
//! hand-written [`runtime`] that integrates them.

pub mod emitted;
pub mod runtime;
