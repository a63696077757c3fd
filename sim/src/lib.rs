//! The library behind `tethys-sim`: the paper's studies and single cases of
//! Pascal, Djebli & El Bakkali (2001), sections 2–5, on the emitted integrators.
//!
//! The binary is a thin wrapper around [`cli::main`]; the library exists so that the
//! benchmark (`cargo bench -p tethys-sim --bench paper`) can run the report
//! generation in memory, without writing files.

#[macro_use]
mod out;
pub mod analytic;
pub mod case_file;
pub mod cases;
pub mod cli;
pub mod io;
mod last;
pub mod paper;
pub mod plot;
pub mod run_cmd;
pub mod runner;
pub mod simulate;
pub mod sweep;
pub mod tape;
pub mod timedomain;
