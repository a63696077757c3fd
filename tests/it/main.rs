//! The one integration-test binary: derivations against the paper, the
//! snapshots that guard them, the emitted code against the engine, and the
//! checked-in outputs against what `cargo xtask derive` would write now, and
//! the variants of the paper's model.

mod derivation;
mod drift;
mod generated;
mod model_edit;
mod model_errors;
mod names;
mod parameter_errors;
mod swing;
mod variants;

use std::path::PathBuf;
use std::sync::OnceLock;
use tethys_model::Derivation;

/// The workspace root.
pub fn root() -> PathBuf {
    xtask::workspace_root()
}

/// The paper's model, derived once for the whole test binary.
pub fn tss() -> std::sync::MutexGuard<'static, Derivation> {
    static D: OnceLock<std::sync::Mutex<Derivation>> = OnceLock::new();
    D.get_or_init(|| {
        let path = "model/models/tss.model";
        let d = tethys_model::run_file(&root().join(path), path).unwrap_or_else(|e| panic!("{e}"));
        std::sync::Mutex::new(d)
    })
    .lock()
    .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The environment in which a derived model's names parse: its coordinates
/// as functions of `indep` (which is then no coordinate) and all its
/// parameters.
pub fn model_env(d: &Derivation, indep: &str) -> tethys_derive::Env {
    let coords: Vec<&str> = d
        .coords
        .iter()
        .map(String::as_str)
        .filter(|c| *c != indep)
        .collect();
    let params: Vec<&str> = d.params.iter().map(String::as_str).collect();
    tethys_derive::Env::new(indep, &coords, &params)
}
