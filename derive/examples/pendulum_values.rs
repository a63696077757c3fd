//! Prints the values of tethys's canonical n-link pendulum equations at
//! pseudo-random points, as one JSON object on stdout, so that
//! `bench/cas_pendulum.py` can check other engines' equations against them.
//!
//! Usage: `cargo run --release -p tethys-derive --example pendulum_values -- [N ...]`
//! (default n = 4 6 8 10 12). Each n is derived with unit and with symbolic
//! masses and lengths; the points (angles in [−π, π], rates and
//! accelerations in [−2, 2], g, m_k, l_k in [0.5, 1.5]) come from a fixed
//! seed and are printed with the values, so the check needs no shared RNG.

#[path = "../benches/common/mod.rs"]
mod common;

use common::{Masses, build, terms};
use std::fmt::Write as _;
use std::process::ExitCode;
use tethys_derive::{Ctx, Id, Point};

/// Points per (n, variant).
const POINTS: usize = 4;

/// A small deterministic generator (SplitMix64), so that runs repeat.
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// The symbols of one point, as (JSON name, node, value).
fn point_symbols(ctx: &mut Ctx, n: usize, masses: Masses, rng: &mut Rng) -> Vec<(String, Id, f64)> {
    let pi = std::f64::consts::PI;
    let mut out = vec![("g".to_string(), ctx.param("g"), rng.uniform(0.5, 1.5))];
    for k in 1..=n {
        let q = format!("θ{k}");
        out.push((format!("q{k}"), ctx.coord(&q, 0, "t"), rng.uniform(-pi, pi)));
        out.push((
            format!("qd{k}"),
            ctx.coord(&q, 1, "t"),
            rng.uniform(-2.0, 2.0),
        ));
        out.push((
            format!("qdd{k}"),
            ctx.coord(&q, 2, "t"),
            rng.uniform(-2.0, 2.0),
        ));
        if masses == Masses::Symbolic {
            out.push((
                format!("m{k}"),
                ctx.param(&format!("m{k}")),
                rng.uniform(0.5, 1.5),
            ));
            out.push((
                format!("l{k}"),
                ctx.param(&format!("l{k}")),
                rng.uniform(0.5, 1.5),
            ));
        }
    }
    out
}

/// One case as a JSON object: its term counts and values at `POINTS` points.
fn case_json(n: usize, masses: Masses, rng: &mut Rng) -> Result<String, tethys_derive::Error> {
    let mut ctx = Ctx::new();
    let built = build(&mut ctx, n, masses);
    let eqs = ctx.lagrange_equations(built.kin, built.pot, &built.names, built.t, &[])?;
    let eqs = eqs
        .into_iter()
        .map(|e| ctx.simplify(e))
        .collect::<Result<Vec<Id>, _>>()?;
    let counts: Vec<String> = eqs.iter().map(|&e| terms(&ctx, e).to_string()).collect();
    let mut points = Vec::with_capacity(POINTS);
    for _ in 0..POINTS {
        let symbols = point_symbols(&mut ctx, n, masses, rng);
        let point: Point = symbols.iter().map(|(_, id, v)| (*id, *v)).collect();
        let mut values = Vec::with_capacity(eqs.len());
        for &e in &eqs {
            values.push(format!("{:?}", ctx.eval(e, &point)?));
        }
        let mut vars = String::new();
        for (i, (name, _, v)) in symbols.iter().enumerate() {
            let sep = if i == 0 { "" } else { ", " };
            write!(vars, "{sep}\"{name}\": {v:?}").expect("write to a String");
        }
        points.push(format!(
            "{{\"vars\": {{{vars}}}, \"values\": [{}]}}",
            values.join(", ")
        ));
    }
    Ok(format!(
        "{{\"n\": {n}, \"masses\": \"{}\", \"terms\": [{}], \"points\": [\n   {}]}}",
        masses.label(),
        counts.join(", "),
        points.join(",\n   ")
    ))
}

/// The n to derive, from the command line.
fn parse_args() -> Result<Vec<usize>, String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() {
        return Ok(vec![4, 6, 8, 10, 12]);
    }
    args.iter()
        .map(|a| match a.parse::<usize>() {
            Ok(n) if (1..=40).contains(&n) => Ok(n),
            _ => Err(format!(
                "pendulum_values: `{a}` is not a number of links (expected 1..=40)"
            )),
        })
        .collect()
}

fn main() -> ExitCode {
    let ns = match parse_args() {
        Ok(ns) => ns,
        Err(msg) => {
            eprintln!("{msg}");
            return ExitCode::from(2);
        }
    };
    let mut rng = Rng(0x7e7b_5e5a);
    let mut cases = Vec::new();
    for &n in &ns {
        for masses in [Masses::Unit, Masses::Symbolic] {
            match case_json(n, masses, &mut rng) {
                Ok(c) => cases.push(c),
                Err(e) => {
                    eprintln!("pendulum_values: n = {n}, {} masses: {e}", masses.label());
                    return ExitCode::FAILURE;
                }
            }
        }
    }
    println!("{{\"cases\": [\n {}]}}", cases.join(",\n "));
    ExitCode::SUCCESS
}
