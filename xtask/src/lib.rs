//! The library half of `xtask`: code generation and the rendering of every
//! checked-in output, shared by the `cargo xtask` binary and the drift test.

pub mod cases;
pub mod codegen;
pub mod emit;
pub mod factor;
pub mod ops;
mod pool;
pub mod registry;
pub mod tree;
pub mod write;

use anyhow::{Context, Result, bail};
use std::cmp::Reverse;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Duration;
use tethys_model::Derivation;

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// One job of [`render_models`]: a model's derivation makes up to two jobs
/// that emit its modules, the first on the derivation itself and any other
/// on a copy, and the first makes the job that presents the derivation;
/// the registry's two jobs follow the last emitting.
enum Job {
    /// Derive the model of this index.
    Derive(usize),
    /// Emit the model's modules of these indices, in turn, on the
    /// derivation itself (then present it) or on a copy (then drop it).
    Emit(usize, Vec<usize>, Box<Derivation>, Then),
    /// Present the model: its snapshots and report section.
    Present(usize, Box<Derivation>),
    /// Render the registry, or the compiled case files: two jobs, so that
    /// both cores render them.
    Registry(RegistryPart),
}

/// What an emitting job does with its derivation when it is done.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Then {
    /// Present it: it is the model's own, which the module emitted on it
    /// leaves presenting as before (the checked-in snapshots and report
    /// are the test).
    Present,
    /// Drop it: it is a copy.
    Drop,
}

/// The two files made from every model's emitted modules.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum RegistryPart {
    /// `generated/src/registry.rs`.
    Systems,
    /// `generated/src/cases.rs`.
    Cases,
}

/// Both registry jobs, the longer first.
fn registry_jobs() -> Vec<Job> {
    vec![
        Job::Registry(RegistryPart::Systems),
        Job::Registry(RegistryPart::Cases),
    ]
}

/// The order the pool takes ready jobs in: every derivation first, in
/// reverse name order (with two cores, the first two derivations start at
/// once, and the longest, tss_drag's, is the second); then the emitting,
/// longest derivation first, since one module of the longest model ends the
/// longest chain of jobs; the registry as soon as it can run; the
/// presenting last, longest derivation first, so that the short jobs fill
/// in at the end.
fn job_key(job: &Job) -> (u8, Reverse<Duration>, usize, usize) {
    match job {
        Job::Derive(i) => (0, Reverse(Duration::ZERO), usize::MAX - i, 0),
        Job::Emit(i, js, d, _) => (1, Reverse(d.time), *i, js[0]),
        Job::Registry(part) => (2, Reverse(Duration::ZERO), *part as usize, 0),
        Job::Present(i, d) => (3, Reverse(d.time), *i, 0),
    }
}

/// A model's modules in at most two groups, the first emitted on the
/// derivation itself and the second on a copy: the module of the most expression nodes alone (tss_drag's
/// `drag`, about 42 million instructions), the others together (its
/// `orbit_libration`, `controls` and `energy`, about 75), which two cores
/// finish about as soon as one job per module (a simulation of the pool's
/// order over each job's instructions). One copy for each module cost 21
/// copies of a derivation and their drops, about 10 million instructions.
fn emit_groups(d: &Derivation) -> Vec<Vec<usize>> {
    let n = d.emits.len();
    let size = |j: usize| d.ctx.topological(&d.emits[j].exprs).len();
    // The first of the largest, so that the groups do not depend on ties.
    let Some(big) = (0..n).rev().max_by_key(|&j| size(j)) else {
        return Vec::new();
    };
    let rest: Vec<usize> = (0..n).filter(|&j| j != big).collect();
    let mut groups = vec![vec![big]];
    if !rest.is_empty() {
        groups.push(rest);
    }
    groups
}

/// What the jobs of one model leave behind.
#[derive(Default)]
struct Slot {
    /// The derivation's error.
    failed: Option<anyhow::Error>,
    /// What the registry needs of the model, its modules still empty.
    meta: Option<registry::ModelMeta>,
    /// Each emitted module, in model order, once emitted.
    modules: Vec<Option<Result<emit::ModuleText>>>,
    /// The presented derivation, its snapshots and its report section,
    /// its file still to come.
    presented: Option<Model>,
}

/// The state the jobs of [`render_models`] share.
struct Work<'a> {
    root: &'a Path,
    models: &'a [String],
    slots: Vec<Mutex<Slot>>,
    /// The derivations and emittings not yet done: the registry starts
    /// when both reach zero.
    left: Mutex<(usize, usize)>,
    /// The registry's text and the compiled case files' text, once rendered.
    registry: Mutex<RegistryTexts>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A job that panicked fails the whole command when the pool ends; what
    // it held is not read after that.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Work<'_> {
    /// Does one job and returns the jobs it makes.
    fn run(&self, job: Job) -> Vec<Job> {
        match job {
            Job::Derive(i) => self.derive(i),
            Job::Emit(i, js, mut d, then) => {
                for &j in &js {
                    let m = emit::module_text(&mut d, j);
                    lock(&self.slots[i]).modules[j] = Some(m);
                }
                let mut jobs = self.done(0, js.len());
                if then == Then::Present {
                    jobs.push(Job::Present(i, d));
                }
                jobs
            }
            Job::Present(i, mut d) => {
                let (snapshots, section) = tethys_model::render::snapshots_and_section(&mut d);
                lock(&self.slots[i]).presented = Some(Model {
                    d: *d,
                    snapshots,
                    section,
                    file: None,
                });
                Vec::new()
            }
            Job::Registry(part) => {
                let r = self.registry(part);
                let mut texts = lock(&self.registry);
                match part {
                    RegistryPart::Systems => texts.systems = r,
                    RegistryPart::Cases => texts.cases = r,
                }
                Vec::new()
            }
        }
    }

    fn derive(&self, i: usize) -> Vec<Job> {
        let rel = &self.models[i];
        let d = match tethys_model::run_file(&self.root.join(rel), rel) {
            Ok(d) => d,
            Err(e) => {
                lock(&self.slots[i]).failed = Some(anyhow::anyhow!("{e}"));
                return self.done(1, 0);
            }
        };
        let n = d.emits.len();
        {
            let mut slot = lock(&self.slots[i]);
            slot.modules = (0..n).map(|_| None).collect();
            slot.meta = (n > 0).then(|| registry::ModelMeta {
                name: d.name.clone(),
                path: d.path.clone(),
                modules: Vec::new(),
                values: d.values.clone(),
            });
        }
        lock(&self.left).1 += n;
        let mut groups = emit_groups(&d).into_iter();
        let d = Box::new(d);
        let mut jobs: Vec<Job> = Vec::new();
        match groups.next() {
            // One copy for each group but the first, which emits on the
            // derivation itself and then presents it: a copy for every
            // group and the original kept for presenting cost a copy and
            // its drop more per model.
            Some(first) => {
                for js in groups {
                    jobs.push(Job::Emit(i, js, d.clone(), Then::Drop));
                }
                jobs.push(Job::Emit(i, first, d, Then::Present));
            }
            None => jobs.push(Job::Present(i, d)),
        }
        jobs.extend(self.done(1, 0));
        jobs
    }

    /// Counts a derivation or an emitting done; the registry's job once
    /// every one is.
    fn done(&self, derived: usize, emitted: usize) -> Vec<Job> {
        let mut left = lock(&self.left);
        left.0 -= derived;
        left.1 -= emitted;
        if *left == (0, 0) {
            registry_jobs()
        } else {
            Vec::new()
        }
    }

    /// One file of the registry of the emitted models, in model order;
    /// `None` when a model did not derive or a module cannot be emitted
    /// (its error is reported instead).
    fn registry(&self, part: RegistryPart) -> Option<Result<String>> {
        let mut metas = Vec::new();
        for slot in &self.slots {
            let slot = lock(slot);
            if slot.failed.is_some() {
                return None;
            }
            let Some(meta) = &slot.meta else { continue };
            let mut meta = meta.clone();
            for m in &slot.modules {
                meta.modules.push(m.as_ref()?.as_ref().ok()?.meta.clone());
            }
            metas.push(meta);
        }
        let file = || -> Result<String> {
            match part {
                RegistryPart::Systems => registry::registry_file(&metas),
                RegistryPart::Cases => {
                    let paths =
                        tethys_model::case_paths(self.root).map_err(|e| anyhow::anyhow!("{e}"))?;
                    cases::cases_file(self.root, &paths, &metas)
                }
            }
        };
        Some(file())
    }
}

/// Every model derived, then presented and emitted, on all cores
/// ([`pool::run`]). Each model has its own engine context, each group of
/// its modules is emitted on it or on a copy of it (in an order that does
/// not depend on the threads), and the results are collected in model
/// order, so the output does not depend on which thread took which job.
/// The errors come in the order of a run one model at a time: the first
/// model that does not derive or repeats a name, then the first module
/// that cannot be emitted.
///
/// A model's modules start as soon as it is derived, and its presentation
/// as soon as its first group of modules is emitted, while the longest
/// derivation still runs; the registry and compiled case files start as
/// soon as the last module is emitted: the longest chain of jobs is then
/// the longest derivation and its longest module.
fn render_models(root: &Path, models: &[String]) -> Result<(Vec<Model>, Registry)> {
    let work = Work {
        root,
        models,
        slots: models.iter().map(|_| Mutex::default()).collect(),
        left: Mutex::new((models.len(), 0)),
        registry: Mutex::default(),
    };
    let jobs = if models.is_empty() {
        registry_jobs()
    } else {
        (0..models.len()).map(Job::Derive).collect()
    };
    pool::run(jobs, job_key, |job| work.run(job));
    let mut presented = Vec::with_capacity(models.len());
    let mut emitted = Vec::with_capacity(models.len());
    for slot in work.slots {
        let slot = slot.into_inner().unwrap_or_else(|e| e.into_inner());
        if let Some(e) = slot.failed {
            return Err(e);
        }
        let Some(m) = slot.presented else {
            bail!("internal error: a model was not presented");
        };
        let d = &m.d;
        // The name is the emitted module and the stem of every output file,
        // so a second model of the same name would overwrite the first.
        if let Some(first) = presented
            .iter()
            .map(|p: &Model| &p.d)
            .find(|f| f.name == d.name)
        {
            bail!(
                "{}:{}: found the model name `{}`, which {}:{} uses already, expected a name of its own, since it names the emitted module and the output files",
                d.path,
                d.name_pos,
                d.name,
                first.path,
                first.name_pos
            );
        }
        presented.push(m);
        emitted.push(slot.modules);
    }
    for (m, modules) in presented.iter_mut().zip(emitted) {
        if !modules.is_empty() {
            let modules = modules
                .into_iter()
                .map(|m| m.context("internal error: a module was not emitted")?)
                .collect::<Result<Vec<_>>>()?;
            m.file = Some(emit::assemble(&m.d.name, &m.d.path, modules)?);
        }
    }
    // Every model emitted (the loop above returns the first that did not),
    // so the registry was rendered; its error comes before the case files'.
    let texts = work
        .registry
        .into_inner()
        .unwrap_or_else(|e| e.into_inner());
    let text = texts
        .systems
        .context("internal error: the registry was not rendered")??;
    let cases = texts
        .cases
        .context("internal error: the case files were not rendered")??;
    Ok((presented, Registry { text, cases }))
}

/// The registry's two files as their jobs leave them.
#[derive(Default)]
struct RegistryTexts {
    systems: Option<Result<String>>,
    cases: Option<Result<String>>,
}

/// The two files made from every model's emitted modules: the registry and
/// the compiled case files.
struct Registry {
    text: String,
    cases: String,
}

/// A model derived, presented and emitted without an error.
struct Model {
    d: Derivation,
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
