//! `tethys-sim run` (and so `cargo xtask run`): one case or a sweep of any
//! emitted system, from a case file or from `MODEL/SYSTEM` and `--set`.

use crate::case_file::{self, Setting, Settings, Value};
use crate::{io, runner, sweep};
use anyhow::{Result, anyhow, bail};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// A usage error: the command line itself is malformed. `main` exits with
/// status 2 for it, as clap does for its own, and 1 for every other failure.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Usage(pub String);

fn usage<T>(msg: impl Into<String>) -> Result<T> {
    Err(Usage(msg.into()).into())
}

/// Integrates any emitted `ode` or `mass` system of any model.
///
/// TARGET is a case file (`case.toml`) or `MODEL/SYSTEM` (`tss/libration`);
/// `--set` gives or overrides a parameter, an initial value or an input
/// expression by the name the model writes (`--set 'G̃=0.1 sin(ν)'`).
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// A case file, or MODEL/SYSTEM; `--list` shows the systems.
    #[arg(required_unless_present = "list")]
    target: Option<String>,
    /// NAME=VALUE for a parameter, an initial value or an input (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// START:END, the span of the independent variable (numbers or constant expressions such as 40 π).
    #[arg(long, value_name = "START:END", allow_hyphen_values = true)]
    span: Option<String>,
    /// The number of evenly spaced output rows, both ends included (default 1001).
    #[arg(long)]
    samples: Option<usize>,
    /// DOP853's relative tolerance (default 1e-10).
    #[arg(long)]
    rtol: Option<f64>,
    /// DOP853's absolute tolerance (default 1e-12).
    #[arg(long)]
    atol: Option<f64>,
    /// The most steps (accepted plus rejected) before the run fails (default 1,000,000).
    #[arg(long)]
    max_steps: Option<usize>,
    /// CSV of the run (ν, the state with units, the monitored quantities); for a sweep, the summary.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// JSON summary (statistics, wall time, extremes, drift); default: --out with the extension .json.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// SVG plot of the chosen columns against the independent variable.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// The columns to plot, comma-separated (default: the coordinates).
    #[arg(long, value_name = "NAMES")]
    columns: Option<String>,
    /// NAME=START:END:COUNT or NAME=V1,V2,…: a grid over a parameter or initial value (repeatable).
    #[arg(long, value_name = "NAME=RANGE", allow_hyphen_values = true)]
    sweep: Vec<String>,
    /// K/N: run only the K-th of N contiguous slices of the sweep's grid (1 ≤ K ≤ N).
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// List the emitted systems that can be run, and exit.
    #[arg(long)]
    list: bool,
}

/// The settings of the target: a case file's, or just a model and system.
fn target_settings(target: &str) -> Result<Settings> {
    let path = Path::new(target);
    if target.ends_with(".toml") || path.is_file() {
        if !path.is_file() {
            bail!("{target}: no such case file");
        }
        return case_file::read(path, target);
    }
    let Some((model, system)) = target.split_once('/') else {
        return usage(format!(
            "{target:?} is neither a case file nor MODEL/SYSTEM (such as tss/libration); the systems: {}",
            runner::catalogue()
        ));
    };
    let at = case_file::Loc(format!("the command line's {target}"));
    Ok(Settings {
        model: Some((model.to_owned(), at.clone())),
        system: Some((system.to_owned(), at)),
        ..Settings::default()
    })
}

/// Puts each `--set` where its name belongs: a parameter, a state variable or an input.
fn apply_sets(s: &mut Settings, sets: &[String]) -> Result<()> {
    let e = runner::entry(s)?;
    for arg in sets {
        let (name, set) =
            case_file::split_assignment("--set", arg).or_else(|e| usage(e.to_string()))?;
        let var = [e.params, e.state, e.inputs]
            .into_iter()
            .enumerate()
            .find_map(|(k, vars)| runner::position(vars, &name).map(|i| (k, vars[i].name)));
        let Some((k, declared)) = var else {
            let all = || e.params.iter().chain(e.state).chain(e.inputs);
            bail!(
                "--set {arg}: {} has no parameter, state variable or input `{name}`; expected one of: {}{}",
                e.id(),
                runner::names(all()),
                runner::did_you_mean(&name, all())
            );
        };
        let table = match k {
            0 => &mut s.params,
            1 => &mut s.initial,
            _ => &mut s.inputs,
        };
        // A `--set` replaces the file's value, whatever spelling the file used.
        table.retain(|k, _| !runner::same_name(k, declared));
        table.insert(name, set);
    }
    Ok(())
}

fn flag(name: &str, v: String) -> Setting {
    Setting {
        value: Value::Text(v.clone()),
        loc: case_file::Loc(format!("--{name} {v}")),
        start: None,
    }
}

fn apply_flags(s: &mut Settings, a: &RunArgs) -> Result<()> {
    if let Some(span) = &a.span {
        let Some((x, y)) = span.split_once(':') else {
            return usage(format!("--span {span:?}: expected START:END"));
        };
        s.span = Some((flag("span", x.to_owned()), flag("span", y.to_owned())));
    }
    if let Some(k) = a.samples {
        s.samples = Some(flag("samples", k.to_string()));
    }
    for (k, v) in [
        ("rtol", a.rtol.map(|v| format!("{v:e}"))),
        ("atol", a.atol.map(|v| format!("{v:e}"))),
        ("max_steps", a.max_steps.map(|v| v.to_string())),
    ] {
        if let Some(v) = v {
            s.integrator.insert(k.into(), flag(k, v));
        }
    }
    if let Some(c) = &a.columns {
        let cols = c.split(',').map(|x| x.trim().to_owned()).collect();
        s.plot = Some((cols, case_file::Loc(format!("--columns {c}"))));
    }
    Ok(())
}

/// The `run` command.
pub fn run(a: &RunArgs) -> Result<()> {
    if a.list {
        for e in tethys_generated::registry::SYSTEMS {
            let names = |v: &[tethys_generated::dynamic::Var]| {
                v.iter().map(|x| x.name).collect::<Vec<_>>().join(", ")
            };
            outln!(
                "{} ({}, {}): state {}; parameters {}; inputs {}",
                e.id(),
                e.kind.word(),
                e.source,
                names(e.state),
                names(e.params),
                names(e.inputs)
            )?;
        }
        return Ok(());
    }
    let target = a.target.as_deref().unwrap_or_default();
    let mut s = target_settings(target)?;
    apply_sets(&mut s, &a.set)?;
    apply_flags(&mut s, a)?;
    let mut flags = Vec::new();
    for arg in &a.sweep {
        flags.push(case_file::split_assignment("--sweep", arg).or_else(|e| usage(e.to_string()))?);
    }
    let shard = match &a.shard {
        Some(k) => Some(sweep::shard(k).or_else(|e| usage(e.to_string()))?),
        None => None,
    };
    let e = runner::entry(&s)?;
    for (name, set) in &flags {
        // A `--sweep` replaces the file's axis, whatever spelling the file
        // used, as a `--set` replaces its value.
        let declared = [e.params, e.state]
            .into_iter()
            .find_map(|vars| runner::position(vars, name).map(|i| vars[i].name));
        if let Some(declared) = declared {
            s.sweep.retain(|k, _| !runner::same_name(k, declared));
        }
        s.sweep.insert(name.clone(), set.clone());
    }
    let case = runner::resolve(&s)?;
    let axes = sweep::axes(&s.sweep, &[])?;
    let json = a
        .json
        .clone()
        .or_else(|| a.out.as_ref().map(|o| o.with_extension("json")));
    for (f, p) in [("--out", &a.out), ("--json", &json), ("--plot", &a.plot)] {
        if let Some(p) = p {
            io::check_output_file(f, p)?;
        }
    }
    if !axes.is_empty() || shard.is_some() {
        return run_sweep(&case, &axes, shard, a);
    }
    let o = runner::run(&case).map_err(|e| match &a.out {
        Some(out) => e.context(format!("{} was not written", out.display())),
        None => e,
    })?;
    // Every output is rendered before the first is written.
    let csv = runner::csv(&case, &o);
    let summary = serde_json::to_string_pretty(&runner::summary(&case, &o))? + "\n";
    let svg = match &a.plot {
        Some(_) => Some(runner::svg(&case, &o)?),
        None => None,
    };
    out!("{}", runner::report(&case, &o))?;
    stale_case_note(target, &case, &o, a);
    if let Some(out) = &a.out {
        io::write_atomic(out, csv.as_bytes())?;
        outln!("wrote {} ({} rows)", out.display(), case.samples)?;
    }
    if let Some(j) = &json {
        io::write_atomic(j, summary.as_bytes())?;
        outln!("wrote {}", j.display())?;
    }
    if let (Some(p), Some(svg)) = (&a.plot, svg) {
        io::write_atomic(p, svg.as_bytes())?;
        outln!("wrote {}", p.display())?;
    }
    Ok(())
}

fn run_sweep(
    case: &runner::Case,
    axes: &[sweep::Axis],
    shard: Option<(usize, usize)>,
    a: &RunArgs,
) -> Result<()> {
    if a.plot.is_some() || a.json.is_some() {
        return usage(
            "a sweep writes one summary row per case to --out; --plot and --json are for a single run",
        );
    }
    let sw = sweep::run(case, axes, shard)?;
    let per_core = sw.cases as f64 / sw.wall.as_secs_f64().max(1e-9) / sw.threads as f64;
    outln!(
        "sweep of {}: {} cases{} in {:.3} s on {} threads ({per_core:.1} cases/s/core), {} failed",
        case.entry.id(),
        sw.cases,
        shard
            .map(|(k, n)| format!(" (shard {k}/{n})"))
            .unwrap_or_default(),
        sw.wall.as_secs_f64(),
        sw.threads,
        sw.failed
    )?;
    match &a.out {
        Some(out) => {
            io::write_atomic(out, sw.csv.as_bytes())?;
            outln!("wrote {}", out.display())?;
        }
        None => out!("{}", sw.csv)?,
    }
    if sw.failed > 0 {
        return Err(anyhow!(
            "{} of {} cases failed; their rows say why",
            sw.failed,
            sw.cases
        ));
    }
    Ok(())
}

/// Says so on the terminal when a case file of `model/cases/`, run with its
/// own inputs, ran them interpreted: `cargo xtask derive` has not compiled
/// them as the file now reads, so the run is correct but slower than it
/// need be.
fn stale_case_note(target: &str, case: &runner::Case, o: &runner::Outcome, a: &RunArgs) {
    let in_cases = Path::new(target)
        .canonicalize()
        .ok()
        .and_then(|p| p.parent().map(|d| d.ends_with(tethys_model::CASE_DIR)))
        .unwrap_or(false);
    let own_inputs = !a.set.iter().any(|s| {
        s.split_once('=')
            .is_some_and(|(n, _)| runner::position(case.entry.inputs, n).is_some())
    });
    if in_cases && own_inputs && o.compiled.is_none() && !case.entry.inputs.is_empty() {
        // A closed standard error is no reason to fail a run that succeeded.
        let _ = writeln!(
            std::io::stderr(),
            "note: the inputs of {target} ran interpreted: `cargo xtask derive` compiles them as the file now reads, for a faster run"
        );
    }
}
