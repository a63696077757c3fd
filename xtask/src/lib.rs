//! The library half of `xtask`: code generation and the rendering of every
//! checked-in output, shared by the `cargo xtask` binary and the drift test.

pub mod cases;
pub mod codegen;
pub mod emit;
pub mod factor;
pub mod ops;
pub mod registry;
pub mod tree;
pub mod write;

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender};

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// Runs `f` on every item on the pool's threads, each thread taking the next
/// item of `order` not yet taken, and returns the results in item order, so
/// that the output does not depend on which thread ran what.
fn in_order<T: Send, R: Send>(items: Vec<T>, order: &[usize], f: impl Fn(T) -> R + Sync) -> Vec<R> {
    in_order_beside(items, order, |t, _: &Sender<()>| f(t), |_| ()).0
}

/// [`in_order`], with `beside` run on the calling thread meanwhile: each
/// call of `f` may send it messages, and its receiver disconnects once every
/// worker is done (a worker that panics drops its sender too), so `beside`
/// can wait for what it needs and never hangs.
fn in_order_beside<T: Send, R: Send, M: Send, B>(
    items: Vec<T>,
    order: &[usize],
    f: impl Fn(T, &Sender<M>) -> R + Sync,
    beside: impl FnOnce(Receiver<M>) -> B,
) -> (Vec<R>, B) {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let inputs: Vec<Mutex<Option<T>>> = items.into_iter().map(|t| Mutex::new(Some(t))).collect();
    let outputs: Vec<Mutex<Option<R>>> = inputs.iter().map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    let take = |m: &Mutex<Option<T>>| m.lock().unwrap_or_else(|e| e.into_inner()).take();
    let (tx, rx) = std::sync::mpsc::channel();
    // The calling thread is not one of the pool's: the jobs go to the pool,
    // and this thread runs `beside` until it returns, then waits for them.
    let b = rayon::in_place_scope(|s| {
        for _ in 0..rayon::current_num_threads() {
            let tx = tx.clone();
            let (inputs, outputs, next, f, take) = (&inputs, &outputs, &next, &f, &take);
            s.spawn(move |_| {
                while let Some(&i) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
                    if let Some(t) = take(&inputs[i]) {
                        let r = f(t, &tx);
                        *outputs[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                    }
                }
            });
        }
        drop(tx);
        beside(rx)
    });
    let results = outputs
        .into_iter()
        .map(|m| m.into_inner().unwrap_or_else(|e| e.into_inner()))
        .collect::<Option<Vec<R>>>()
        .unwrap_or_else(|| unreachable!("every index is in the order"));
    (results, b)
}

/// What is made of one derived model: its snapshots and report section,
/// presented on the derivation itself, and its emitted file, made on a copy
/// of it, so that the two run on two cores.
enum Task {
    Present(tethys_model::Derivation),
    /// The model's index, and its derivation.
    Emit(usize, tethys_model::Derivation),
}

/// A [`Task`] done.
enum Done {
    Present(Box<tethys_model::Derivation>, Vec<(String, String)>, String),
    Emit(Result<emit::ModelFile>),
}

/// What an emitting task tells the registry, which is rendered beside the
/// tasks ([`registry_beside`]): the model's index and its [`registry::ModelMeta`],
/// or `None` when the model cannot be emitted.
type ForRegistry = (usize, Option<registry::ModelMeta>);

/// Does one [`Task`]; an emitting task sends what the registry needs of it.
fn run_task(t: Task, registry: &Sender<ForRegistry>) -> Done {
    match t {
        Task::Present(mut d) => {
            let (snapshots, section) = tethys_model::render::snapshots_and_section(&mut d);
            Done::Present(Box::new(d), snapshots, section)
        }
        Task::Emit(i, mut d) => {
            let file = emit::model_file(&mut d);
            let meta = file.as_ref().ok().map(|f| registry::ModelMeta {
                name: d.name.clone(),
                path: d.path.clone(),
                modules: f.modules.clone(),
                values: d.values.clone(),
            });
            // The receiver is gone only when the registry cannot be made.
            let _ = registry.send((i, meta));
            Done::Emit(file)
        }
    }
}

/// Every model derived, then presented and emitted, on all cores. Each
/// model has its own engine context and the results are collected in model
/// order, so the output does not depend on which thread took which model.
/// The errors come in the order of a run one model at a time: the first
/// model that does not derive or repeats a name, then the first that cannot
/// be emitted.
///
/// `generated/src/registry.rs` and `generated/src/cases.rs`, which need
/// every emitted model, are rendered on the calling thread while the last
/// tasks run on the pool, instead of after them: the registry's parsing and
/// formatting were most of the command's serial part.
fn render_models(root: &Path, models: &[String]) -> Result<(Vec<Model>, Registry)> {
    // The models are derived in reverse name order, which starts tss_drag,
    // whose derivation is by far the longest, first.
    let order: Vec<usize> = (0..models.len()).rev().collect();
    let derived = in_order(models.iter().collect(), &order, |rel: &String| {
        tethys_model::run_file(&root.join(rel), rel).map_err(|e| anyhow::anyhow!("{e}"))
    });
    let mut ds: Vec<tethys_model::Derivation> = Vec::with_capacity(derived.len());
    for d in derived {
        let d = d?;
        // The name is the emitted module and the stem of every output file,
        // so a second model of the same name would overwrite the first.
        if let Some(first) = ds.iter().find(|f| f.name == d.name) {
            bail!(
                "{}:{}: found the model name `{}`, which {}:{} uses already, expected a name of its own, since it names the emitted module and the output files",
                d.path,
                d.name_pos,
                d.name,
                first.path,
                first.name_pos
            );
        }
        ds.push(d);
    }
    // Every emitting goes first, so that the registry can start while the
    // presenting runs; within each kind the longest derivations, which have
    // the most to present and emit, go first, so that the short tasks fill
    // in at the end.
    let mut tasks = Vec::new();
    let mut keys = Vec::new();
    let n_models = ds.len();
    for (i, d) in ds.into_iter().enumerate() {
        if !d.emits.is_empty() {
            keys.push((0u8, std::cmp::Reverse(d.time)));
            tasks.push(Task::Emit(i, d.clone()));
        }
        keys.push((1u8, std::cmp::Reverse(d.time)));
        tasks.push(Task::Present(d));
    }
    let n_emits = keys.iter().filter(|k| k.0 == 0).count();
    let mut order: Vec<usize> = (0..tasks.len()).collect();
    order.sort_by_key(|&i| keys[i]);
    let (done, registry) = in_order_beside(tasks, &order, run_task, |rx| {
        registry_beside(root, &rx, n_models, n_emits)
    });
    // Each model's tasks are its emitting, if it emits, then its presenting.
    let mut rendered = Vec::new();
    let mut file = None;
    for done in done {
        match done {
            Done::Emit(f) => file = Some(f),
            Done::Present(d, snapshots, section) => rendered.push(Model {
                file: file.take().transpose()?,
                d: *d,
                snapshots,
                section,
            }),
        }
    }
    // Every model emitted (the loop above returns the first that did not),
    // so every emitting task sent its part.
    let registry = registry.context("internal error: the registry was not rendered")??;
    Ok((rendered, registry))
}

/// The registry of the emitted models, once every one of the `emits`
/// emitting tasks has sent its model, in model order; `None` when a model
/// cannot be emitted (its error is reported instead) or a task did not send.
fn registry_beside(
    root: &Path,
    rx: &Receiver<ForRegistry>,
    models: usize,
    emits: usize,
) -> Option<Result<Registry>> {
    let mut metas: Vec<Option<registry::ModelMeta>> = vec![None; models];
    for _ in 0..emits {
        let (i, meta) = rx.recv().ok()?;
        metas[i] = Some(meta?);
    }
    let metas: Vec<registry::ModelMeta> = metas.into_iter().flatten().collect();
    // The compiled case files need the same metadata, and are made here
    // too, beside the pool, instead of after it on the calling thread.
    let files = || -> Result<Registry> {
        let text = registry::registry_file(&metas)?;
        let paths = tethys_model::case_paths(root).map_err(|e| anyhow::anyhow!("{e}"))?;
        let cases = cases::cases_file(root, &paths, &metas)?;
        Ok(Registry { text, cases })
    };
    Some(files())
}

/// The two files made from every model's emitted modules: the registry and
/// the compiled case files.
struct Registry {
    text: String,
    cases: String,
}

/// A model derived, presented and emitted without an error.
struct Model {
    d: tethys_model::Derivation,
    snapshots: Vec<(String, String)>,
    section: String,
    file: Option<emit::ModelFile>,
}
/// Everything `derive` writes, rendered in memory first.
pub fn render_all(root: &Path) -> Result<(Vec<tethys_model::Derivation>, write::Outputs)> {
    let paths = tethys_model::model_paths(root).map_err(|e| anyhow::anyhow!("{e}"))?;
    let (models, registry) = render_models(root, &paths)?;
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
    let mut emitted = Vec::new();
    let mut ds = Vec::with_capacity(models.len());
    for m in models {
        let d = m.d;
        if let Some(file) = m.file {
            emitted.push((d.name.clone(), file.ops));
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
    out.add("generated/src/registry.rs", registry.text)?;
    out.add("generated/src/cases.rs", registry.cases)?;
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
