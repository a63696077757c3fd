//! Numeric evaluation to `f64`, and the numeric probe that looks for a
//! counterexample to a claimed identity.

use crate::error::{Error, Result};
use crate::expr::{Ctx, Id, Node};
use crate::tape::LANES;
use rustc_hash::FxHashMap as HashMap;
use std::collections::BTreeMap;

/// Values of symbols and opaque functions, keyed by node.
pub type Point = BTreeMap<Id, f64>;

/// A reproducible point: the `i`-th atom at a value in (0.3, 1.7) spread by
/// the golden ratio, for checks that need one value per atom, not a sample.
pub fn fixed_point(atoms: &[Id]) -> Point {
    atoms
        .iter()
        .enumerate()
        .map(|(i, &a)| (a, 0.3 + 1.4 * ((i as f64 * 0.618_034).fract())))
        .collect()
}

impl Ctx {
    /// Evaluates `e` at `point`. Functions with a body are evaluated through
    /// it; opaque ones (and their partial derivatives) need a value in
    /// `point`.
    pub fn eval(&mut self, e: Id, point: &Point) -> Result<f64> {
        let e = self.expand_definitions(e)?;
        let mut memo = HashMap::default();
        self.eval_rec(e, point, &mut memo)
    }

    fn eval_rec(&self, e: Id, point: &Point, memo: &mut HashMap<Id, f64>) -> Result<f64> {
        if let Some(&v) = point.get(&e) {
            return Ok(v);
        }
        if let Some(&v) = memo.get(&e) {
            return Ok(v);
        }
        let v = match self.node(e) {
            Node::Num(q) => q.to_f64(),
            Node::Param(_) | Node::Var(_) | Node::Coord { .. } | Node::Apply { .. } => {
                return Err(Error::Unbound {
                    name: crate::print::text(self, e),
                });
            }
            Node::Add(xs) => {
                let mut s = 0.0;
                for &x in xs.iter() {
                    s += self.eval_rec(x, point, memo)?;
                }
                s
            }
            Node::Mul(xs) => {
                let mut s = 1.0;
                for &x in xs.iter() {
                    s *= self.eval_rec(x, point, memo)?;
                }
                s
            }
            Node::Pow(b, k) => {
                let b = self.eval_rec(*b, point, memo)?;
                match k.to_i64().and_then(|k| i32::try_from(k).ok()) {
                    Some(k) => crate::tape::powi(b, k),
                    None => b.powf(k.to_f64()),
                }
            }
            Node::Fn(f, x) => {
                let x = self.eval_rec(*x, point, memo)?;
                f.apply(x)
            }
        };
        memo.insert(e, v);
        Ok(v)
    }

    /// Looks for a point where `a` and `b` differ numerically. Symbols and
    /// opaque functions get pseudo-random values in `[0.3, 1.7]` from a fixed
    /// seed, so a counterexample is reproducible. Returns `None` when all
    /// `trials` agree to a relative `1e-9`.
    pub fn probe_difference(
        &mut self,
        a: Id,
        b: Id,
        trials: usize,
        seed: u64,
    ) -> Result<Option<Counterexample>> {
        let ea = self.expand_definitions(a)?;
        let eb = self.expand_definitions(b)?;
        // The atoms of both sides: their difference may cancel structurally.
        let mut atoms = self.free_atoms(ea);
        for a in self.free_atoms(eb) {
            if !atoms.contains(&a) {
                atoms.push(a);
            }
        }
        // Both sides compiled once over the atoms, evaluated at
        // `LANES` points a pass with one buffer. The points are drawn in the
        // order they are examined, and examined one by one as before; the
        // draws of a pass beyond the last point examined are never used.
        let tape = self.tape(&[ea, eb], &atoms)?;
        let (mut buf, mut out) = (Vec::new(), Vec::with_capacity(2));
        let mut lanes = vec![[0.0; LANES]; atoms.len()];
        let mut rng = SplitMix(seed);
        let mut tried = 0;
        let mut attempts = 0;
        let mut last_bad = None;
        while tried < trials && attempts < trials * 10 {
            for l in 0..LANES {
                for lane in lanes.iter_mut() {
                    lane[l] = 0.3 + 1.4 * rng.next_f64();
                }
            }
            tape.eval_lanes(&lanes, &mut buf, &mut out);
            for l in 0..LANES {
                if !(tried < trials && attempts < trials * 10) {
                    break;
                }
                attempts += 1;
                let (va, vb) = (out[0][l], out[1][l]);
                if !va.is_finite() || !vb.is_finite() {
                    last_bad = Some(if va.is_finite() { eb } else { ea });
                    continue;
                }
                tried += 1;
                let scale = va.abs().max(vb.abs()).max(1.0);
                if (va - vb).abs() > 1e-9 * scale {
                    let point: Point = atoms
                        .iter()
                        .copied()
                        .zip(lanes.iter().map(|lane| lane[l]))
                        .collect();
                    let values = point
                        .iter()
                        .map(|(&k, &v)| (crate::print::text(self, k), v))
                        .collect();
                    return Ok(Some(Counterexample {
                        values,
                        left: va,
                        right: vb,
                    }));
                }
            }
        }
        // Not one finite value: a denominator that vanishes wherever it is
        // evaluated (one the exact normal form does not prove zero), or an
        // expression defined nowhere on the probe's domain. Agreement could
        // not be checked, so it is not claimed.
        if let (0, Some(bad)) = (tried, last_bad) {
            return Err(Error::NoFiniteValue {
                expr: crate::print::text_short(self, bad),
                points: attempts,
            });
        }
        Ok(None)
    }
}

/// A point at which two expressions differ.
#[derive(Clone, Debug, PartialEq)]
pub struct Counterexample {
    /// The value of each symbol, by its printed name.
    pub values: Vec<(String, f64)>,
    /// The left-hand side there.
    pub left: f64,
    /// The right-hand side there.
    pub right: f64,
}

impl std::fmt::Display for Counterexample {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let vals: Vec<String> = self
            .values
            .iter()
            .map(|(k, v)| format!("{k} = {v:.6}"))
            .collect();
        write!(
            f,
            "at {}: left = {:.12e}, right = {:.12e}",
            vals.join(", "),
            self.left,
            self.right
        )
    }
}

/// A tiny deterministic generator, so that probes are reproducible on every
/// machine without a dependency.
#[derive(Clone, Debug)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform value in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}
