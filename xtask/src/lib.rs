//! The library half of `xtask`: code generation and the rendering of every
//! checked-in output, shared by the `cargo xtask` binary and the drift test.

pub mod codegen;
pub mod emit;
pub mod write;

use anyhow::Result;
use std::path::{Path, PathBuf};

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// Everything `derive` writes, rendered in memory first.
pub fn render_all(root: &Path) -> Result<(Vec<tethys_model::Derivation>, write::Outputs)> {
    let mut ds = Vec::new();
    for m in tethys_model::MODELS {
        let d = tethys_model::run_file(&root.join(m), m).map_err(|e| anyhow::anyhow!("{e}"))?;
        ds.push(d);
    }
    let mut out = write::Outputs::default();
    for d in &ds {
        for (name, contents) in tethys_model::render::snapshots(d) {
            out.add(
                PathBuf::from("tests/snapshots").join(format!("{name}.snap")),
                tethys_model::render::snapshot_file(&contents),
            );
        }
    }
    out.add("docs/derivation.md", tethys_model::render::report(&ds));
    let mut index = String::new();
    index.push_str(&format!(
        "// {}\n\n//! The modules emitted from each model.\n\n",
        codegen::generated_header(&tethys_model::MODELS.join(", "))
    ));
    for d in &mut ds {
        let file = emit::model_file(d)?;
        out.add(
            PathBuf::from("generated/src/emitted").join(format!("{}.rs", d.name)),
            file,
        );
        // rustfmt would reformat prettyplease's output; the file is already
        // formatted deterministically, so it is skipped.
        index.push_str(&format!("#[rustfmt::skip]\npub mod {};\n", d.name));
    }
    out.add("generated/src/emitted.rs", index);
    out.own_dir("generated/src/emitted");
    out.own_dir_with_ext("tests/snapshots", "snap");
    Ok((ds, out))
}
