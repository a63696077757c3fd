//! Substitution, expansion of definitions and Taylor linearisation.

use crate::error::Result;
use crate::expr::{Ctx, Id, Name, Node, SIG_APPLY};
use rustc_hash::FxHashMap as HashMap;
use smallvec::SmallVec;

/// A node's children, copied onto the stack for the usual short sums and
/// products, since a walk interns while it works on them.
type Kids = SmallVec<[Id; 16]>;

impl Ctx {
    /// Replaces every occurrence of each `from` subexpression by its `to`,
    /// rebuilding with the canonical constructors.
    pub fn subs(&mut self, e: Id, pairs: &[(Id, Id)]) -> Result<Id> {
        let map: HashMap<Id, Id> = pairs.iter().copied().collect();
        let froms: Vec<u64> = pairs.iter().map(|&(from, _)| self.sig(from)).collect();
        // The walk's memo is the context's for these pairs, kept between
        // calls; an entry is a finished substitution even when the walk
        // fails later.
        let mut memo = self.substituted.remove(pairs).unwrap_or_default();
        let out = self.subs_rec(e, &map, &froms, &mut memo);
        self.substituted.insert(pairs.to_vec(), memo);
        out
    }

    /// [`Ctx::subs`] of `e`; `froms` are the signatures of the replaced
    /// subexpressions, and a node whose signature holds none of them
    /// contains none of them (see [`Ctx::sig`]): it stays as it is, unwalked.
    fn subs_rec(
        &mut self,
        e: Id,
        map: &HashMap<Id, Id>,
        froms: &[u64],
        memo: &mut HashMap<Id, Id>,
    ) -> Result<Id> {
        if let Some(&to) = map.get(&e) {
            return Ok(to);
        }
        let sig = self.sig(e);
        if froms.iter().all(|&f| sig & f != f) {
            return Ok(e);
        }
        if let Some(&d) = memo.get(&e) {
            return Ok(d);
        }
        let kids: Kids = SmallVec::from_slice(self.child_ids(e));
        let out = if kids.is_empty() {
            e
        } else {
            let mut nk: Kids = SmallVec::with_capacity(kids.len());
            let mut changed = false;
            for k in kids {
                let n = self.subs_rec(k, map, froms, memo)?;
                changed |= n != k;
                nk.push(n);
            }
            if changed { self.rebuild(e, &nk)? } else { e }
        };
        memo.insert(e, out);
        Ok(out)
    }

    /// Replaces coordinate `q` (a function of `indep`) by `value`, and each
    /// of its derivatives by the matching total derivative of `value`.
    pub fn subs_coord(&mut self, e: Id, q: Name, indep: Name, value: Id) -> Result<Id> {
        let mut max = 0u8;
        let mut seen = rustc_hash::FxHashSet::default();
        let mut stack = vec![e];
        while let Some(x) = stack.pop() {
            if !seen.insert(x) {
                continue;
            }
            if let Node::Coord { name, order, wrt } = self.node(x)
                && *name == q
                && *wrt == indep
            {
                max = max.max(*order);
            }
            stack.extend(self.children(x));
        }
        let mut pairs = Vec::new();
        let mut v = value;
        for k in 0..=max {
            let c = self.coord_n(q, k, indep);
            pairs.push((c, v));
            if k < max {
                v = self.total_derivative(v, indep)?;
            }
        }
        self.subs(e, &pairs)
    }

    /// Replaces every application of a function that has a body by the body,
    /// with partial derivatives taken of the body.
    /// Expansions are remembered for the life of the context (until a
    /// function is declared), since a model expands every result it binds.
    pub fn expand_definitions(&mut self, e: Id) -> Result<Id> {
        if !self.has_definitions() {
            return Ok(e);
        }
        let mut memo = std::mem::take(&mut self.expanded);
        let out = self.expand_rec(e, None, &mut memo);
        self.expanded = memo;
        out
    }

    /// The expansion of `e` if [`Ctx::expand_definitions`] has expanded it
    /// (or an expression that contains it) since the last declaration.
    pub fn expansion(&self, e: Id) -> Option<Id> {
        self.expanded.get(&e).copied()
    }

    /// Like [`Ctx::expand_definitions`], for the listed functions only.
    pub fn expand_only(&mut self, e: Id, which: &[crate::expr::FnRef]) -> Result<Id> {
        let mut memo = HashMap::default();
        self.expand_rec(e, Some(which), &mut memo)
    }

    fn expand_rec(
        &mut self,
        e: Id,
        which: Option<&[crate::expr::FnRef]>,
        memo: &mut HashMap<Id, Id>,
    ) -> Result<Id> {
        // Without an application there is no definition to expand.
        if self.sig(e) & SIG_APPLY == 0 {
            return Ok(e);
        }
        if let Some(&d) = memo.get(&e) {
            return Ok(d);
        }
        // Only an application to expand is copied out of its node; any
        // other node's children are copied onto the stack.
        let expands = match self.node(e) {
            Node::Apply { f, .. } => {
                self.def(*f).body.is_some() && which.is_none_or(|w| w.contains(f))
            }
            _ => false,
        };
        let out = match expands {
            true => {
                let Node::Apply { f, partials, args } = self.node(e).clone() else {
                    unreachable!("an application");
                };
                let def = self.def(f).clone();
                let mut body = def.body.unwrap_or(e);
                let formals: Vec<Id> = def.params.iter().map(|p| self.param(p)).collect();
                for &i in partials.iter() {
                    if let Some(&x) = formals.get(i as usize) {
                        body = self.diff(body, x)?;
                    }
                }
                let body = self.expand_rec(body, which, memo)?;
                let mut nargs = Vec::with_capacity(args.len());
                for &a in args.iter() {
                    nargs.push(self.expand_rec(a, which, memo)?);
                }
                let pairs: Vec<(Id, Id)> = formals.into_iter().zip(nargs).collect();
                self.subs(body, &pairs)?
            }
            false => {
                let kids: Kids = SmallVec::from_slice(self.child_ids(e));
                if kids.is_empty() {
                    e
                } else {
                    let mut nk: Kids = SmallVec::with_capacity(kids.len());
                    for &k in &kids {
                        nk.push(self.expand_rec(k, which, memo)?);
                    }
                    // A node none of whose children changed is already in
                    // the constructors' form: rebuilding it would only sort
                    // and collect it again.
                    if nk == kids { e } else { self.rebuild(e, &nk)? }
                }
            }
        };
        memo.insert(e, out);
        Ok(out)
    }

    /// The first-order Taylor polynomial of `e` in the `small` symbols about
    /// zero: `e(0) + Σ ∂e/∂xᵢ(0) xᵢ`.
    pub fn linearise(&mut self, e: Id, small: &[Id]) -> Result<Id> {
        let zero = self.int(0);
        let at_zero: Vec<(Id, Id)> = small.iter().map(|&x| (x, zero)).collect();
        let mut terms = vec![self.subs(e, &at_zero)?];
        for &x in small {
            let d = self.diff(e, x)?;
            let d0 = self.subs(d, &at_zero)?;
            terms.push(self.mul(&[d0, x]));
        }
        let sum = self.add(&terms);
        self.simplify(sum)
    }

    /// The coefficient of `x` in `e`, when `e` is linear in `x`.
    pub fn linear_coefficient(&mut self, e: Id, x: Id) -> Result<(Id, Id)> {
        let a = self.diff(e, x)?;
        let da = self.diff(a, x)?;
        if !self.is_identically_zero(da)? {
            return Err(crate::error::Error::NotLinear {
                expr: crate::print::text_short(self, e),
                var: crate::print::text(self, x),
            });
        }
        let zero = self.int(0);
        let rest = self.subs(e, &[(x, zero)])?;
        Ok((a, rest))
    }
}
