//! The library half of `xtask`: code generation and the rendering of every
//! checked-in output, shared by the `cargo xtask` binary and the drift test.

pub mod codegen;
pub mod emit;
pub mod factor;
pub mod ops;
pub mod registry;
pub mod write;

use anyhow::{Result, bail};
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
    let models = tethys_model::model_paths(root).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut ds: Vec<tethys_model::Derivation> = Vec::new();
    for m in &models {
        let d = tethys_model::run_file(&root.join(m), m).map_err(|e| anyhow::anyhow!("{e}"))?;
        // The name is the emitted module and the stem of every output file,
        // so a second model of the same name would overwrite the first.
        if let Some(first) = ds.iter().find(|f| f.name == d.name) {
            bail!(
                "{m}:{}: found the model name `{}`, which {}:{} uses already, expected a name of its own, since it names the emitted module and the output files",
                d.name_pos,
                d.name,
                first.path,
                first.name_pos
            );
        }
        ds.push(d);
    }
    let mut out = write::Outputs::default();
    for d in &mut ds {
        for (name, contents) in tethys_model::render::snapshots(d) {
            out.add_in(
                "tests/snapshots",
                &format!("{name}.snap"),
                tethys_model::render::snapshot_file(&contents),
            )?;
        }
    }
    out.add("docs/derivation.md", tethys_model::render::report(&mut ds))?;
    // A model without `emit` lines is derived and proved but has no module.
    let emitting: Vec<&str> = ds
        .iter()
        .filter(|d| !d.emits.is_empty())
        .map(|d| d.path.as_str())
        .collect();
    let header = codegen::generated_header(&emitting.join(", "));
    let mut index = String::new();
    index.push_str(&format!(
        "// {header}\n\n//! The modules emitted from each model.\n\n"
    ));
    let mut metas = Vec::new();
    let mut emitted = Vec::new();
    for d in ds.iter_mut().filter(|d| !d.emits.is_empty()) {
        let file = emit::model_file(d)?;
        emitted.push((d.name.clone(), file.ops));
        metas.push(registry::ModelMeta {
            name: d.name.clone(),
            path: d.path.clone(),
            modules: file.modules,
            values: d.values.clone(),
        });
        out.add_in(
            "generated/src/emitted",
            &format!("{}.rs", d.name),
            file.text,
        )?;
        // The model checked its name; parsing it here makes sure that the
        // index below is Rust whatever a model's name is.
        let module: syn::Ident = syn::parse_str(&d.name).map_err(|e| {
            anyhow::anyhow!(
                "{}:{}: the model name `{}` is not a Rust identifier: {e}",
                d.path,
                d.name_pos,
                d.name
            )
        })?;
        // rustfmt would reformat prettyplease's output; the file is already
        // formatted deterministically, so it is skipped.
        index.push_str(&format!("#[rustfmt::skip]\npub mod {module};\n"));
    }
    out.add("generated/src/emitted.rs", index)?;
    out.add(
        "generated/src/registry.rs",
        registry::registry_file(&metas)?,
    )?;
    out.add("generated/OPS.md", ops::table(&header, &emitted))?;
    out.own_dir("generated/src/emitted");
    out.own_dir_with_ext("tests/snapshots", "snap");
    Ok((ds, out))
}
