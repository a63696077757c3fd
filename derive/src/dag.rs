//! The deduplicated, topologically ordered node list that code generators
//! turn into straight-line code with common subexpressions shared.

use crate::expr::{Ctx, Id};
use rustc_hash::FxHashSet as HashSet;

impl Ctx {
    /// Every node reachable from `roots`, each once, children before parents,
    /// in an order fixed by the roots' structure (a depth-first walk).
    pub fn topological(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = HashSet::default();
        let mut out = Vec::new();
        // An explicit stack keeps deep expressions off the call stack; one
        // stack serves every root.
        let mut stack = Vec::new();
        for &r in roots {
            stack.push((r, false));
            while let Some((id, done)) = stack.pop() {
                if done {
                    out.push(id);
                    continue;
                }
                if !seen.insert(id) {
                    continue;
                }
                stack.push((id, true));
                for &c in self.child_ids(id).iter().rev() {
                    if !seen.contains(&c) {
                        stack.push((c, false));
                    }
                }
            }
        }
        out
    }
}
