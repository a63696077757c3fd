//! `tethys-model`: models written in the model language, the interpreter
//! that derives them with the engine, and the numeric deployment laws of the
//! paper's sections 2–5.
//!
//! The paper's model is `models/tss.model`; it reads side by side with
//! Pascal, Djebli & El Bakkali (2001).

pub mod decl;
pub mod deploy;
pub mod lang;
pub mod render;
pub mod run;
pub mod units;

pub use decl::Declared;
pub use lang::{ModelError, ModelFile};
pub use run::{
    Derivation, EmitKind, EmitSpec, Item, ProofRecord, SnapshotSpec, run_file, run_source,
};

/// The directory that holds the models, relative to the workspace root.
pub const MODEL_DIR: &str = "model/models";

/// Every `*.model` file of [`MODEL_DIR`] under `root`, as paths relative to
/// `root` with `/` separators, sorted by file name: a model is a file, and
/// the sorted order makes the derivation order (and so every output) the
/// same on every machine, whatever order the file system lists them in.
pub fn model_paths(root: &std::path::Path) -> Result<Vec<String>, ModelError> {
    sorted_files(root, MODEL_DIR, "model", "model")
}

/// Every `*.toml` of [`CASE_DIR`] under `root`, as [`model_paths`] lists the
/// models; none when the directory does not exist, since a tree need not
/// have case files.
pub fn case_paths(root: &std::path::Path) -> Result<Vec<String>, ModelError> {
    if !root.join(CASE_DIR).exists() {
        return Ok(Vec::new());
    }
    sorted_files(root, CASE_DIR, "toml", "case")
}

/// The files `dir/NAME.ext` under `root`, relative to `root` with `/`
/// separators, sorted by name; `kind` names them in errors.
fn sorted_files(
    root: &std::path::Path,
    dir: &str,
    ext: &str,
    kind: &str,
) -> Result<Vec<String>, ModelError> {
    let fail = |message: String| ModelError {
        path: dir.into(),
        pos: tethys_derive::Pos { line: 1, col: 1 },
        message,
    };
    let entries = std::fs::read_dir(root.join(dir))
        .map_err(|e| fail(format!("cannot list the {kind} directory: {e}")))?;
    let mut names = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| fail(format!("cannot list the {kind} directory: {e}")))?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else {
            return Err(fail(format!(
                "found the file name {name:?}, which is not UTF-8, expected {kind} files named NAME.{ext}"
            )));
        };
        if name.ends_with(&format!(".{ext}")) && !name.starts_with('.') {
            names.push(name.to_owned());
        }
    }
    names.sort();
    Ok(names.into_iter().map(|n| format!("{dir}/{n}")).collect())
}

/// The directory that holds the case files, relative to the workspace root.
pub const CASE_DIR: &str = "model/cases";

/// The canonical form of a name for matching, as the runner and the compiled
/// case files match a case's names against a system's: trimmed, decomposed
/// (so that `Ṡ` typed precomposed equals S + combining dot), with ASCII
/// primes as `′` and `″`.
pub fn canon_name(name: &str) -> String {
    use unicode_normalization::UnicodeNormalization;
    name.trim()
        .replace("''", "″")
        .replace('\'', "′")
        .nfd()
        .collect()
}

/// A number in the model notation, which has no `e` exponent: `1.5e-3`
/// becomes `(1.5 10^(-3))`, exact as a rational, so that it rounds back to
/// the same f64. The runner reads a case's numbers through it, and
/// `cargo xtask derive` compiles them through it, so both see one expression.
pub fn number_text(v: f64) -> String {
    let s = format!("{v:?}");
    match s.split_once('e') {
        Some((m, k)) => format!("({m} 10^({k}))"),
        None => s,
    }
}

/// Line and column (from 1, in characters) of byte offset `at` of `src`.
pub fn line_col(src: &str, at: usize) -> (u32, u32) {
    let before = &src[..at.min(src.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (
        u32::try_from(line).unwrap_or(u32::MAX),
        u32::try_from(col).unwrap_or(u32::MAX),
    )
}
