//! The library half of `xtask`: code generation and the rendering of every
//! checked-in output, shared by the `cargo xtask` binary and the drift test.

pub mod codegen;
pub mod emit;
pub mod factor;
pub mod ops;
pub mod registry;
pub mod tree;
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

/// One model taken through every stage on its own thread: derived, then its
/// snapshots, its section of the report and its emitted file, in that order,
/// the order in which they are made one model at a time.
struct Rendered {
    d: tethys_model::Derivation,
    snapshots: Vec<(String, String)>,
    section: String,
    /// The emitted file, for a model with `emit` lines.
    file: Result<Option<emit::ModelFile>>,
}

/// Derives the model at `rel` and renders everything made of it alone. A
/// model that does not derive is the outer error; an error while emitting is
/// kept for after the check of the model names, which comes first.
fn render_model(root: &Path, rel: &str) -> Result<Rendered> {
    let mut d = tethys_model::run_file(&root.join(rel), rel).map_err(|e| anyhow::anyhow!("{e}"))?;
    // The snapshots and the report section present the items on one copy of
    // the derivation while the modules are emitted from another: tss_drag,
    // the largest model, is the critical path of the command on two cores.
    let mut base = d.clone();
    let ((snapshots, section), file) = rayon::join(
        || {
            let snapshots = tethys_model::render::snapshots(&mut d);
            (snapshots, tethys_model::render::report_section(&mut d))
        },
        || {
            if base.emits.is_empty() {
                Ok(None)
            } else {
                emit::model_file(&mut base).map(Some)
            }
        },
    );
    Ok(Rendered {
        d,
        snapshots,
        section,
        file,
    })
}

/// Every model through [`render_model`], on all cores. Each model has its
/// own engine context and the results are collected in model order, so the
/// output does not depend on which thread took which model. The errors come
/// in the order of a run one model at a time: the first model that does not
/// derive or repeats a name, then the first that cannot be emitted.
fn render_models(root: &Path, models: &[String]) -> Result<Vec<Model>> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let slots: Vec<Mutex<Option<Result<Rendered>>>> =
        models.iter().map(|_| Mutex::new(None)).collect();
    // Each thread of the pool takes the next model not yet taken, in reverse
    // name order: tss_drag, the longest model by far, is then started at
    // once instead of after the short ones, which fill the other core (the
    // command's wall time is the longest model's). The results go back to
    // their model's slot, so the output does not depend on the order.
    let next = AtomicUsize::new(0);
    rayon::scope(|s| {
        for _ in 0..rayon::current_num_threads() {
            s.spawn(|_| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(i) = models.len().checked_sub(k + 1) else {
                        break;
                    };
                    let r = render_model(root, &models[i]);
                    *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                }
            });
        }
    });
    let results = slots.into_iter().map(|slot| {
        slot.into_inner()
            .unwrap_or_else(|e| e.into_inner())
            .unwrap_or_else(|| Err(anyhow::anyhow!("a model was not rendered")))
    });
    let mut rendered: Vec<Rendered> = Vec::with_capacity(results.len());
    for (m, r) in models.iter().zip(results) {
        let r = r?;
        // The name is the emitted module and the stem of every output file,
        // so a second model of the same name would overwrite the first.
        if let Some(first) = rendered.iter().find(|f| f.d.name == r.d.name) {
            bail!(
                "{m}:{}: found the model name `{}`, which {}:{} uses already, expected a name of its own, since it names the emitted module and the output files",
                r.d.name_pos,
                r.d.name,
                first.d.path,
                first.d.name_pos
            );
        }
        rendered.push(r);
    }
    rendered
        .into_iter()
        .map(|r| {
            Ok(Model {
                file: r.file?,
                d: r.d,
                snapshots: r.snapshots,
                section: r.section,
            })
        })
        .collect()
}

/// A model rendered without an error: [`Rendered`] with its file.
struct Model {
    d: tethys_model::Derivation,
    snapshots: Vec<(String, String)>,
    section: String,
    file: Option<emit::ModelFile>,
}
/// Everything `derive` writes, rendered in memory first.
pub fn render_all(root: &Path) -> Result<(Vec<tethys_model::Derivation>, write::Outputs)> {
    let paths = tethys_model::model_paths(root).map_err(|e| anyhow::anyhow!("{e}"))?;
    let models = render_models(root, &paths)?;
    let mut out = write::Outputs::default();
    for m in &models {
        for (name, contents) in &m.snapshots {
            out.add_in(
                "tests/snapshots",
                &format!("{name}.snap"),
                tethys_model::render::snapshot_file(contents),
            )?;
        }
    }
    let sources: Vec<&str> = models.iter().map(|m| m.d.path.as_str()).collect();
    let mut report = tethys_model::render::report_header(&sources);
    for m in &models {
        report.push_str(&m.section);
    }
    out.add("docs/derivation.md", report)?;
    // A model without `emit` lines is derived and proved but has no module.
    let emitting: Vec<&str> = models
        .iter()
        .filter(|m| m.file.is_some())
        .map(|m| m.d.path.as_str())
        .collect();
    let header = codegen::generated_header(&emitting.join(", "));
    let mut index = String::new();
    index.push_str(&format!(
        "// {header}\n\n//! The modules emitted from each model.\n\n"
    ));
    let mut metas = Vec::new();
    let mut emitted = Vec::new();
    let mut ds = Vec::with_capacity(models.len());
    for m in models {
        let d = m.d;
        if let Some(file) = m.file {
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
            index.push_str(&module_line(&d)?);
        }
        ds.push(d);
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

/// The line of `generated/src/emitted.rs` that declares a model's module.
fn module_line(d: &tethys_model::Derivation) -> Result<String> {
    // The model checked its name; parsing it here makes sure that the
    // index is Rust whatever a model's name is.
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
    Ok(format!("#[rustfmt::skip]\npub mod {module};\n"))
}
