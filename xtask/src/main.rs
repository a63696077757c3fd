//! `cargo xtask`: the project's own commands.
//!
//! - `derive [--check]` runs every model through the engine, proves its
//!   results against the paper and writes the snapshots, the derivation
//!   report and the emitted code (or, with `--check`, fails if any is stale).
//! - `paper`, `simulate` and `run` run the emitted integrators through the
//!   `tethys-sim` binary, which parses their options (and `--help`) itself. The derive path never depends on `generated/`, so
//!   that it can always repair a stale or broken one.

use std::fmt::Write as _;
use xtask::{render_all, write};

/// mimalloc instead of the system allocator: the engine, syn and
/// proc-macro2 allocate small values by the million, and glibc's malloc and
/// free were a quarter of `cargo xtask derive`'s instructions.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

use anyhow::{Result, bail};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::{Command, ExitCode};
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "cargo xtask",
    about = "tethys: derive, check, reproduce the paper, simulate, run any model"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Derive every model, prove it against the paper, write snapshots, report and code.
    Derive {
        /// Write nothing; fail with a diff if anything checked in is stale.
        #[arg(long)]
        check: bool,
        /// The tree to read the models from and write into (default: this checkout),
        /// such as a temporary copy.
        #[arg(long, value_name = "DIR")]
        root: Option<PathBuf>,
    },
    /// The same as `derive --check`.
    Check,
    /// Reproduce the paper's sections 2-5 into a report folder (`cargo xtask paper --help`).
    #[command(disable_help_flag = true)]
    Paper {
        /// Arguments for `tethys-sim paper`, such as `--out DIR`.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Integrate one deployment or retrieval case of (1.8) (`cargo xtask simulate --help`).
    #[command(disable_help_flag = true)]
    Simulate {
        /// Arguments for `tethys-sim simulate`.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Integrate any emitted system from a case file or MODEL/SYSTEM (`cargo xtask run --help`).
    #[command(disable_help_flag = true)]
    Run {
        /// Arguments for `tethys-sim run`.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.cmd {
        Cmd::Derive { check, root: dir } => derive(check, dir.unwrap_or_else(root)),
        Cmd::Check => derive(true, root()),
        Cmd::Paper { args } => return sim("paper", &args),
        Cmd::Simulate { args } => return sim("simulate", &args),
        Cmd::Run { args } => return sim("run", &args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn root() -> PathBuf {
    xtask::workspace_root()
}

/// Whether the release binary of `tethys-sim` needs building.
enum Build {
    Current,
    Missing,
    Stale,
}

/// Compares the binary with the newest source it is built from (the crates
/// it links, the workspace manifests and lock file). Cargo decides what it
/// rebuilds; this only decides what to say first, so an unreadable time
/// counts as stale.
fn build_state(root: &std::path::Path, binary: &std::path::Path) -> Build {
    let Ok(built) = std::fs::metadata(binary).and_then(|m| m.modified()) else {
        return Build::Missing;
    };
    let mut newest = std::time::SystemTime::UNIX_EPOCH;
    let mut stack: Vec<PathBuf> = ["derive", "model", "generated", "sim"]
        .iter()
        .map(|d| root.join(d))
        .collect();
    for f in ["Cargo.toml", "Cargo.lock"] {
        stack.push(root.join(f));
    }
    while let Some(p) = stack.pop() {
        let Ok(meta) = std::fs::symlink_metadata(&p) else {
            continue;
        };
        if meta.is_dir() {
            if let Ok(entries) = std::fs::read_dir(&p) {
                stack.extend(entries.flatten().map(|e| e.path()));
            }
        } else if p.extension().is_some_and(|x| x == "rs")
            || p.file_name()
                .is_some_and(|n| n == "Cargo.toml" || n == "Cargo.lock")
        {
            newest = newest.max(meta.modified().unwrap_or(std::time::SystemTime::now()));
        }
    }
    if newest > built {
        Build::Stale
    } else {
        Build::Current
    }
}

/// Runs the emitted code through its own binary, so that `xtask` itself
/// never links against `generated/`. The binary parses the arguments, prints
/// its own `--help` and errors, and its exit status (2 for a usage error, 1
/// for a failure) is passed on. Relative paths stay relative to where the
/// command was typed.
fn sim(cmd: &str, args: &[String]) -> ExitCode {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let root = root();
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let binary = target.join("release").join("tethys-sim");
    let mut c = Command::new(cargo);
    c.arg("run");
    match build_state(&root, &binary) {
        // `--quiet` only when cargo has nothing to build, so that a build
        // always shows its progress.
        Build::Current => {
            c.arg("--quiet");
        }
        Build::Missing => eprintln!(
            "building tethys-sim in release mode (the first run only; a few minutes on a fresh checkout)…"
        ),
        Build::Stale => eprintln!(
            "rebuilding tethys-sim in release mode: its sources (a model's emitted code among them) changed since the last build…"
        ),
    }
    c.arg("--manifest-path")
        .arg(root.join("Cargo.toml"))
        .args(["--release", "--package", "tethys-sim", "--", cmd])
        .args(args);
    match c.status() {
        Ok(status) => match status.code() {
            Some(0) => ExitCode::SUCCESS,
            Some(code) => ExitCode::from(u8::try_from(code).unwrap_or(1)),
            None => {
                eprintln!("error: tethys-sim {cmd} was stopped by a signal ({status})");
                ExitCode::FAILURE
            }
        },
        Err(e) => {
            eprintln!("error: cannot start cargo to run tethys-sim: {e}");
            ExitCode::FAILURE
        }
    }
}

fn derive(check: bool, root: PathBuf) -> Result<()> {
    let start = Instant::now();
    let (ds, out) = render_all(&root)?;
    let mut failed = false;
    // Collected and printed whole, after the derivations and before any file
    // is written, through `say`.
    let mut log = String::new();
    for d in &ds {
        writeln!(
            log,
            "model {} ({}): derived in {:.1} ms",
            d.name,
            d.path,
            d.time.as_secs_f64() * 1e3
        )?;
        for w in &d.warnings {
            writeln!(log, "  warning  {w}")?;
        }
        for p in &d.proofs {
            let eq = p.eq.as_deref().unwrap_or("");
            if p.proof.holds() {
                writeln!(
                    log,
                    "  proved   {:<14} {eq:<8} exact zero, {} points agree ({:.2} ms)",
                    p.name,
                    p.proof.probes,
                    p.time.as_secs_f64() * 1e3
                )?;
            } else {
                failed = true;
                writeln!(
                    log,
                    "  FAILED   {:<14} {eq:<8} at {}:{}",
                    p.name, d.path, p.line
                )?;
                writeln!(
                    log,
                    "    derived: {}",
                    d.item(&p.name)
                        .map(|i| tethys_derive::text(&d.ctx, i.expr))
                        .unwrap_or_default()
                )?;
                writeln!(
                    log,
                    "    target:  {}",
                    tethys_derive::text(&d.ctx, p.target)
                )?;
                writeln!(log, "    derived − target = {}", p.proof.residual)?;
                if let Some(cx) = &p.proof.counterexample {
                    writeln!(log, "    counterexample: {cx}")?;
                }
                if p.holds_expanded {
                    writeln!(
                        log,
                        "    hint: the two are equal once the bodies of functions and abbreviations are expanded; this proof keeps them as symbols. To compare them expanded, end the line with `expanding`: `prove {} is {} expanding`",
                        p.name,
                        p.target_text.trim()
                    )?;
                }
            }
        }
    }
    say(&log)?;
    if failed {
        bail!("a derived result differs from its `prove` target; nothing was written");
    }
    let mode = if check {
        write::Mode::Check
    } else {
        write::Mode::Write
    };
    let report = out.apply(&root, mode)?;
    let ms = start.elapsed().as_secs_f64() * 1e3;
    say(&format!("{report}\nderive: {ms:.1} ms\n"))?;
    // The derivations are freed by the process's exit, which follows, not
    // node by node: dropping them cost about 2 million instructions.
    std::mem::forget(ds);
    Ok(())
}

/// Prints `text` to standard output. A reader that has gone away
/// (`cargo xtask derive | head -1`) is not an error: `println!` would panic
/// there, between the derivations and the files they write.
fn say(text: &str) -> std::io::Result<()> {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r,
    }
}

#[cfg(test)]
mod tests {
    //! What `cargo xtask run` says before it runs the binary.

    use super::*;
    use std::time::{Duration, SystemTime};

    fn set_time(p: &std::path::Path, t: SystemTime) {
        std::fs::File::options()
            .write(true)
            .open(p)
            .and_then(|f| f.set_modified(t))
            .unwrap();
    }

    #[test]
    fn a_missing_old_or_current_binary_is_told_apart() {
        let root = std::env::temp_dir().join(format!("tethys-build-state-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(root.join("sim/src")).unwrap();
        let (src, case, bin) = (
            root.join("sim/src/lib.rs"),
            root.join("sim/case.toml"),
            root.join("tethys-sim"),
        );
        for f in [&src, &case] {
            std::fs::write(f, "").unwrap();
        }
        assert!(matches!(build_state(&root, &bin), Build::Missing));
        std::fs::write(&bin, "").unwrap();
        let t0 = SystemTime::now() - Duration::from_secs(100);
        set_time(&src, t0);
        set_time(&case, t0 + Duration::from_secs(90));
        set_time(&bin, t0 + Duration::from_secs(10));
        // A case file is no source of the binary.
        assert!(matches!(build_state(&root, &bin), Build::Current));
        set_time(&src, t0 + Duration::from_secs(20));
        assert!(matches!(build_state(&root, &bin), Build::Stale));
        let _ = std::fs::remove_dir_all(&root);
    }
}
