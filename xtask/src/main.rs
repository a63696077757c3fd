//! `cargo xtask`: the project's own commands.
//!
//! - `derive [--check]` runs every model through the engine, proves its
//!   results against the paper and writes the snapshots, the derivation
//!   report and the emitted code (or, with `--check`, fails if any is stale).
//! - `paper` and `simulate` run the emitted integrators through the
//!   `tethys-sim` binary. The derive path never depends on `generated/`, so
//!   that it can always repair a stale or broken one.

use xtask::{render_all, write};

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::{Command, ExitCode};
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "cargo xtask",
    about = "tethys: derive, check, reproduce the paper, simulate"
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
    /// Reproduce the paper's sections 2-5 into a report folder.
    Paper {
        /// Arguments for `tethys-sim paper`, such as `--out DIR`.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Integrate one deployment or retrieval case.
    Simulate {
        /// Arguments for `tethys-sim simulate`; see `cargo xtask simulate --help`.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.cmd {
        Cmd::Derive { check, root: dir } => derive(check, dir.unwrap_or_else(root)),
        Cmd::Check => derive(true, root()),
        Cmd::Paper { args } => sim("paper", &args),
        Cmd::Simulate { args } => sim("simulate", &args),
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

/// Runs the emitted code through its own binary, so that `xtask` itself
/// never links against `generated/`.
fn sim(cmd: &str, args: &[String]) -> Result<()> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(root())
        .args([
            "run",
            "--quiet",
            "--release",
            "--package",
            "tethys-sim",
            "--",
            cmd,
        ])
        .args(args)
        .status()
        .context("cannot start cargo to run tethys-sim")?;
    if !status.success() {
        bail!("tethys-sim {cmd} failed ({status})");
    }
    Ok(())
}

fn derive(check: bool, root: PathBuf) -> Result<()> {
    let start = Instant::now();
    let (ds, out) = render_all(&root)?;
    let mut failed = false;
    for d in &ds {
        println!(
            "model {} ({}): derived in {:.1} ms",
            d.name,
            d.path,
            d.time.as_secs_f64() * 1e3
        );
        for p in &d.proofs {
            let eq = p.eq.as_deref().unwrap_or("");
            if p.proof.holds() {
                println!(
                    "  proved   {:<14} {eq:<8} exact zero, {} points agree ({:.2} ms)",
                    p.name,
                    p.proof.probes,
                    p.time.as_secs_f64() * 1e3
                );
            } else {
                failed = true;
                println!("  FAILED   {:<14} {eq:<8} at {}:{}", p.name, d.path, p.line);
                println!(
                    "    derived: {}",
                    d.item(&p.name)
                        .map(|i| tethys_derive::text(&d.ctx, i.expr))
                        .unwrap_or_default()
                );
                println!("    target:  {}", tethys_derive::text(&d.ctx, p.target));
                println!("    derived − target = {}", p.proof.residual);
                if let Some(cx) = &p.proof.counterexample {
                    println!("    counterexample: {cx}");
                }
            }
        }
    }
    if failed {
        bail!("a derived result differs from its `prove` target; nothing was written");
    }
    let mode = if check {
        write::Mode::Check
    } else {
        write::Mode::Write
    };
    let report = out.apply(&root, mode)?;
    println!("{report}");
    println!("derive: {:.1} ms", start.elapsed().as_secs_f64() * 1e3);
    Ok(())
}
