//! The command line of `tethys-sim`: `simulate`, `run` and `paper`.

use crate::cases::{Case, LawName, Mode, SchemeName};
use crate::simulate::InitialState;
use crate::{io, paper, simulate};
use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// Deployment and retrieval of a tethered satellite system (Pascal, Djebli & El Bakkali 2001).
#[derive(Debug, Parser)]
#[command(name = "tethys-sim", version)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Integrates (1.8) for one scheme, mode and law, with the paper's masses and the table's lengths.
    ///
    /// Lengths: deployment S0 = 10 km → S_f = 100 km, retrieval 100 km → 10 km; crawler
    /// L = 100 km; intermediate S+/L− L0 = 150 km → L_f = 100 km, S−/L+ 100 km → 150 km.
    /// The deployment lasts the whole run, ν_f = 2π·orbits, with Q̃ = 0 and DOP853.
    /// "Amplitude" is max |angle| (the deviation from the local vertical); the final-orbit
    /// half-range (max − min)/2 is also printed.
    Simulate(SimulateArgs),
    /// Integrates any emitted ode or mass system from a case file or MODEL/SYSTEM.
    Run(crate::run_cmd::RunArgs),
    /// Regenerates the reproduction report (report.md, SVG figures, CSV data) into
    /// docs/paper, replacing the directory whole; fails if a value does not match the paper.
    Paper {
        /// Output directory: created if missing, replaced whole if it holds a previous report.
        #[arg(long, default_value = paper::DOCS_DIR)]
        out: PathBuf,
        /// Write nothing; fail, naming the first difference of each file, if the report
        /// in --out is not the one this code builds.
        #[arg(long)]
        check: bool,
    },
}

#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// The deployment/retrieval scheme.
    #[arg(long, value_enum)]
    scheme: SchemeName,
    /// Deployment (S grows 10 → 100 km) or retrieval (100 → 10 km).
    #[arg(long, value_enum)]
    mode: Mode,
    /// The law p̃(ν) of (2.5).
    #[arg(long, value_enum)]
    law: LawName,
    /// δ of (2.2) for hyp or sin; default: the midpoint of [0, δ2] (hyp) or [δ1, 0] (sin) of (2.7).
    #[arg(long, allow_hyphen_values = true)]
    delta: Option<f64>,
    /// Number of orbits the deployment (and the run) lasts.
    #[arg(long, default_value_t = 20.0, allow_hyphen_values = true)]
    orbits: f64,
    /// Orbital eccentricity, 0 ≤ e < 1; S(ν), L(ν) keep their circular-orbit form and G̃ gains σ′/σ.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    e: f64,
    /// θ(0) in rad (default 0: on the local vertical).
    #[arg(long, default_value_t = simulate::DEFAULT_INITIAL.theta, allow_hyphen_values = true)]
    theta0: f64,
    /// φ(0) in rad (default 0.1, since φ ≡ 0 is invariant and would hide the out-of-plane motion).
    #[arg(long, default_value_t = simulate::DEFAULT_INITIAL.phi, allow_hyphen_values = true)]
    phi0: f64,
    /// θ′(0) = dθ/dν (default 0: at rest in the orbital frame).
    #[arg(long, default_value_t = simulate::DEFAULT_INITIAL.dtheta, allow_hyphen_values = true)]
    dtheta0: f64,
    /// φ′(0) = dφ/dν (default 0).
    #[arg(long, default_value_t = simulate::DEFAULT_INITIAL.dphi, allow_hyphen_values = true)]
    dphi0: f64,
    /// Relative tolerance of DOP853 (the absolute tolerance is rtol/100).
    #[arg(long, default_value_t = 1e-10, allow_hyphen_values = true)]
    rtol: f64,
    /// Number of evenly spaced CSV rows from ν = 0 to ν_f inclusive (2 to 1,000,000).
    #[arg(long, default_value_t = 1001, allow_hyphen_values = true)]
    samples: usize,
    /// The most DOP853 steps (accepted plus rejected) before the run fails (≥ 1).
    #[arg(long, default_value_t = simulate::DEFAULT_MAX_STEPS, allow_hyphen_values = true)]
    max_steps: usize,
    /// CSV output file (`nu,theta,dtheta,phi,dphi`), written atomically; none if omitted.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Parses the command line, runs the command and exits with status 2 on a
/// usage error (as clap does for its own) and 1 on any other error.
pub fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => run_simulate(&args),
        Command::Run(args) => crate::run_cmd::run(&args),
        Command::Paper { out, check: false } => paper::run(&out),
        Command::Paper { out, check: true } => paper::check(&out),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        let usage = e.downcast_ref::<crate::run_cmd::Usage>().is_some();
        std::process::exit(if usage { 2 } else { 1 });
    }
}

/// The `simulate` command: validates every argument before integrating, so that a bad
/// argument is reported as an error rather than surfacing as an integrator failure.
pub fn run_simulate(a: &SimulateArgs) -> Result<()> {
    let e = simulate::check_e(a.e)?;
    let rtol = simulate::check_rtol(a.rtol)?;
    simulate::check_samples(a.samples)?;
    let max_steps = simulate::check_max_steps(a.max_steps)?;
    let target = match &a.out {
        Some(out) => Some(io::check_output_file("--out", out)?),
        None => None,
    };
    let x0 = InitialState {
        theta: a.theta0,
        dtheta: a.dtheta0,
        phi: a.phi0,
        dphi: a.dphi0,
    }
    .check()?;
    let case = Case::new(a.scheme, a.mode, a.law, a.delta, a.orbits)?;
    let law = case.profile.law();
    outln!(
        "case {}: p̃_f = {:.6}, ν_f = {:.6} ({} orbits), δ = {:e}{}, G̃(0) = {:.6e}, e = {e}",
        case.name(),
        law.p_tilde_f(),
        case.nu_f(),
        a.orbits,
        case.delta(),
        match (a.law, a.delta) {
            (LawName::Hyp, None) => " (default: midpoint of [0, δ2] of (2.7))",
            (LawName::Sin, None) => " (default: midpoint of [δ1, 0] of (2.7))",
            _ => "",
        },
        law.g0()
    )?;
    outln!(
        "initial state: θ = {}, θ′ = {}, φ = {}, φ′ = {}",
        x0.theta,
        x0.dtheta,
        x0.phi,
        x0.dphi
    )?;
    let mut progress = Progress::new("integrating (1.8)", case.nu_f());
    let sol = simulate::integrate_observed(&case, e, x0, rtol, rtol * 1e-2, max_steps, &mut |nu| {
        progress.at(nu)
    });
    progress.done();
    let sol = match (&a.out, sol) {
        (Some(out), Err(e)) => return Err(e.context(format!("{} was not written", out.display()))),
        (_, sol) => sol?,
    };
    let mut progress = Progress::new("sampling the amplitudes", case.nu_f());
    let amp = simulate::amplitudes_observed(&sol, case.nu_f(), &mut |nu| progress.at(nu))?;
    progress.done();
    let csv = simulate::csv(&sol, a.samples)?;
    let st = sol.stats();
    outln!(
        "whole run:   max|θ| = {:.6e} rad, max|φ| = {:.6e} rad",
        amp.theta_run,
        amp.phi_run
    )?;
    outln!(
        "final orbit: max|θ| = {:.6e} rad, max|φ| = {:.6e} rad; half-range θ = {:.6e}, φ = {:.6e}",
        amp.theta_final,
        amp.phi_final,
        amp.theta_final_half_range,
        amp.phi_final_half_range
    )?;
    outln!(
        "DOP853 rtol = {rtol:e}, atol = {:e}: {} RHS calls, {} accepted, {} rejected steps",
        rtol * 1e-2,
        st.rhs_evals,
        st.accepted,
        st.rejected
    )?;
    if let (Some(out), Some(target)) = (&a.out, target) {
        match target {
            io::Target::Replace(p) => io::write_atomic(&p, csv.as_bytes())?,
            io::Target::Through(p) => io::write_through(&p, csv.as_bytes())?,
        }
        outln!("wrote {} ({} rows)", out.display(), a.samples)?;
    }
    Ok(())
}

/// Progress of a long integration on stderr, only when stderr is a terminal, so that
/// logs and pipes stay clean: the first line after a second, then a few a second.
struct Progress {
    what: &'static str,
    shown: bool,
    terminal: bool,
    start: std::time::Instant,
    next: std::time::Duration,
    nu_f: f64,
    nu_max: f64,
}

impl Progress {
    fn new(what: &'static str, nu_f: f64) -> Self {
        use std::io::IsTerminal;
        Self {
            what,
            shown: false,
            terminal: std::io::stderr().is_terminal(),
            start: std::time::Instant::now(),
            next: std::time::Duration::from_secs(1),
            nu_f,
            nu_max: 0.0,
        }
    }

    fn at(&mut self, nu: f64) {
        self.nu_max = self.nu_max.max(nu);
        if !self.terminal {
            return;
        }
        let t = self.start.elapsed();
        if t < self.next {
            return;
        }
        self.next = t + std::time::Duration::from_millis(250);
        self.shown = true;
        eprint!(
            "\r{}: ν = {:.1} of {:.1} ({:.1} %), {:.0} s ",
            self.what,
            self.nu_max,
            self.nu_f,
            100.0 * self.nu_max / self.nu_f,
            t.as_secs_f64()
        );
    }

    /// Clears the progress line, if one was shown.
    fn done(&self) {
        if self.shown {
            eprint!("\r\x1b[K");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::bail;

    /// Parses and runs `tethys-sim simulate …`.
    fn simulate(args: &[&str]) -> Result<()> {
        let mut full = vec!["tethys-sim", "simulate"];
        full.extend_from_slice(args);
        let cli = Cli::try_parse_from(full)?;
        match cli.command {
            Command::Simulate(a) => run_simulate(&a),
            _ => bail!("not simulate"),
        }
    }

    #[test]
    fn simulate_writes_csv_with_header_and_rows() {
        let dir = std::env::temp_dir().join(format!("tethys-sim-main-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("run.csv");
        let o = out.to_str().unwrap();
        simulate(&[
            "--scheme",
            "intermediate",
            "--mode",
            "retrieval",
            "--law",
            "sin",
            "--orbits",
            "2",
            "--samples",
            "11",
            "--out",
            o,
        ])
        .unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "nu,theta,dtheta,phi,dphi");
        assert_eq!(lines.len(), 12);
        let last: Vec<f64> = lines[11].split(',').map(|v| v.parse().unwrap()).collect();
        assert!((last[0] - 4.0 * std::f64::consts::PI).abs() < 1e-12);
        let first: Vec<f64> = lines[1].split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(first, vec![0.0, 0.0, 0.0, 0.1, 0.0]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_arguments_are_errors() {
        let base = ["--scheme", "crawler", "--mode", "deployment", "--law"];
        let cases: [&[&str]; 10] = [
            &["hyp", "--delta", "1.0"],
            &["sin", "--delta", "0.5"],
            &["exp", "--delta", "-1e-5"],
            &["lin", "--orbits", "0"],
            &["lin", "--orbits", "-3"],
            &["lin", "--samples", "1"],
            &["lin", "--e", "1.0"],
            &["lin", "--rtol", "0"],
            &["lin", "--phi0", "2.0"],
            &["cubic"],
        ];
        for extra in cases {
            let mut args: Vec<&str> = base.to_vec();
            args.extend_from_slice(extra);
            let r = simulate(&args);
            assert!(r.is_err(), "{extra:?} was accepted");
        }
        // The same base with a valid δ inside (2.7) is accepted, so the errors above are
        // caused by the bad values and not by the base arguments.
        let mut ok: Vec<&str> = base.to_vec();
        ok.extend_from_slice(&["hyp", "--delta", "1e-4", "--orbits", "1"]);
        simulate(&ok).unwrap();
    }
}
