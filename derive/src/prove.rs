//! Proofs of equality: an exact symbolic zero, backed by a numeric probe
//! that explains a failure.

use crate::error::Result;
use crate::eval::Counterexample;
use crate::expr::{Ctx, Id};

/// The outcome of comparing a derived expression with a target.
#[derive(Clone, Debug)]
pub struct Proof {
    /// Whether `derived − target` simplifies to exactly zero.
    pub exact: bool,
    /// The simplified difference (zero when `exact`), in text.
    pub residual: String,
    /// The first terms of the residual, for a short failure report.
    pub first_terms: Vec<String>,
    /// A point where the two differ numerically, if one was found.
    pub counterexample: Option<Counterexample>,
    /// How many random points agreed numerically.
    pub probes: usize,
}

impl Proof {
    /// Whether the proof holds both symbolically and numerically.
    pub fn holds(&self) -> bool {
        self.exact && self.counterexample.is_none()
    }
}

impl Ctx {
    /// Proves `derived = target`: first exactly, then numerically at
    /// `probes` random points.
    pub fn prove_equal(&mut self, derived: Id, target: Id, probes: usize) -> Result<Proof> {
        let d = self.sub(derived, target);
        let exact = self.is_identically_zero(d)?;
        let (residual, first_terms) = if exact {
            ("0".to_owned(), Vec::new())
        } else {
            let r = self.simplify(d)?;
            let terms: Vec<String> = match self.node(r) {
                crate::expr::Node::Add(xs) => xs
                    .iter()
                    .take(3)
                    .map(|&t| crate::print::text(self, t))
                    .collect(),
                _ => vec![crate::print::text(self, r)],
            };
            (crate::print::text(self, r), terms)
        };
        let counterexample = self.probe_difference(derived, target, probes, 0x7e7_5a7)?;
        Ok(Proof {
            exact,
            residual,
            first_terms,
            counterexample,
            probes,
        })
    }
}
