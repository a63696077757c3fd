//! `tethys-model`: models written in the model language, the interpreter
//! that derives them with the engine, and the numeric deployment laws of the
//! paper's sections 2–5.
//!
//! The paper's model is `models/tss.model`; it reads side by side with
//! Pascal, Djebli & El Bakkali (2001).

pub mod deploy;
pub mod lang;
pub mod render;
pub mod run;

pub use lang::{ModelError, ModelFile};
pub use run::{
    Derivation, EmitKind, EmitSpec, Item, ProofRecord, SnapshotSpec, run_file, run_source,
};

/// The models that `cargo xtask derive` derives, relative to the workspace
/// root, in the order they are derived.
pub const MODELS: &[&str] = &[
    "model/models/tss.model",
    "model/models/tss_j2.model",
    "model/models/tss_drag.model",
];
