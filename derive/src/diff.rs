//! Calculus: partial derivatives, total derivatives along an independent
//! variable, and the change of independent variable.

use crate::error::{Error, Result};
use crate::expr::{Ctx, Func, Id, Name, Node, SIG_MOVING};
use crate::number::Rational;
use rustc_hash::FxHashMap as HashMap;
use smallvec::SmallVec;

impl Ctx {
    /// `∂e/∂x`, where `x` is a parameter, a variable or a coordinate
    /// derivative (a velocity such as `θ̇` counts as its own symbol).
    pub fn diff(&mut self, e: Id, x: Id) -> Result<Id> {
        if !self.is_symbol(x) {
            return Err(Error::NotAVariable {
                expr: crate::print::text_short(self, x),
            });
        }
        // The walk's memo is the context's for `x`, kept between calls; an
        // entry is a finished derivative even when the walk fails later.
        let mut memo = self.partials.remove(&x).unwrap_or_default();
        let needs = self.sig(x);
        let d = self.diff_rec(
            e,
            needs,
            &mut |ctx, leaf| Ok(if leaf == x { ctx.int(1) } else { ctx.int(0) }),
            &mut memo,
        );
        self.partials.insert(x, memo);
        d
    }

    /// The derivative of `e` along `indep`, by the chain rule: every
    /// coordinate that is a function of `indep` gains one order.
    pub fn total_derivative(&mut self, e: Id, indep: Name) -> Result<Id> {
        // The context's memo for `indep`, as in `diff`.
        let mut memo = self.totals.remove(&indep).unwrap_or_default();
        let d = self.diff_rec(
            e,
            SIG_MOVING,
            &mut |ctx, leaf| match ctx.node(leaf).clone() {
                Node::Param(_) => Ok(ctx.int(0)),
                Node::Var(n) if n == indep => Ok(ctx.int(1)),
                Node::Coord { name, order, wrt } if wrt == indep => match order.checked_add(1) {
                    Some(next) => Ok(ctx.coord_n(name, next, wrt)),
                    None => Err(Error::OrderTooHigh {
                        expr: crate::print::text_short(ctx, leaf),
                        max: u8::MAX,
                    }),
                },
                Node::Var(n) | Node::Coord { wrt: n, .. } => Err(Error::WrongVariable {
                    expr: crate::print::text_short(ctx, leaf),
                    var: ctx.name_str(n).to_owned(),
                    indep: ctx.name_str(indep).to_owned(),
                }),
                _ => unreachable!("leaves are symbols"),
            },
            &mut memo,
        );
        self.totals.insert(indep, memo);
        d
    }

    /// The derivative of `e`, with `leaf` the derivative of each symbol;
    /// a node whose signature lacks a bit of `needs` holds nothing whose
    /// derivative is not zero (see [`Ctx::sig`]), so its derivative is zero
    /// without a walk: most of a large expression does not contain the one
    /// symbol a partial derivative is taken by.
    fn diff_rec(
        &mut self,
        e: Id,
        needs: u64,
        leaf: &mut dyn FnMut(&mut Ctx, Id) -> Result<Id>,
        memo: &mut HashMap<Id, Id>,
    ) -> Result<Id> {
        if self.sig(e) & needs != needs {
            return Ok(self.int(0));
        }
        if let Some(&d) = memo.get(&e) {
            return Ok(d);
        }
        // The node's parts are copied out (children onto the stack), since
        // differentiation interns while it works on them.
        let d = match self.node(e) {
            Node::Num(_) => self.int(0),
            Node::Param(_) | Node::Var(_) | Node::Coord { .. } => leaf(self, e)?,
            Node::Add(xs) => {
                let xs: SmallVec<[Id; 16]> = SmallVec::from_slice(xs);
                let mut ds: SmallVec<[Id; 16]> = SmallVec::with_capacity(xs.len());
                for &x in xs.iter() {
                    ds.push(self.diff_rec(x, needs, leaf, memo)?);
                }
                self.add(&ds)
            }
            Node::Mul(xs) => {
                let xs: SmallVec<[Id; 16]> = SmallVec::from_slice(xs);
                let mut terms: SmallVec<[Id; 16]> = SmallVec::with_capacity(xs.len());
                let mut fs = xs.clone();
                for i in 0..xs.len() {
                    let di = self.diff_rec(xs[i], needs, leaf, memo)?;
                    if self.is_zero(di) {
                        continue;
                    }
                    fs[i] = di;
                    terms.push(self.mul(&fs));
                    fs[i] = xs[i];
                }
                self.add(&terms)
            }
            _ => self.diff_other(e, needs, leaf, memo)?,
        };
        memo.insert(e, d);
        Ok(d)
    }

    /// [`Ctx::diff_rec`] of a power, an elementary function or an application.
    fn diff_other(
        &mut self,
        e: Id,
        needs: u64,
        leaf: &mut dyn FnMut(&mut Ctx, Id) -> Result<Id>,
        memo: &mut HashMap<Id, Id>,
    ) -> Result<Id> {
        // Only an application's parts are cloned; a power's and a function's
        // are copied out.
        let node = match self.node(e) {
            &Node::Pow(b, ref k) => Node::Pow(b, k.clone()),
            &Node::Fn(f, x) => Node::Fn(f, x),
            n => n.clone(),
        };
        Ok(match node {
            Node::Pow(b, k) => {
                let db = self.diff_rec(b, needs, leaf, memo)?;
                if self.is_zero(db) {
                    self.int(0)
                } else {
                    let km1 = k.sub(&Rational::ONE);
                    let p = self.pow(b, km1)?;
                    let kk = self.num(k);
                    self.mul(&[kk, p, db])
                }
            }
            Node::Fn(f, x) => {
                let dx = self.diff_rec(x, needs, leaf, memo)?;
                if self.is_zero(dx) {
                    self.int(0)
                } else {
                    let outer = self.dfunc(f, x, e)?;
                    self.mul(&[outer, dx])
                }
            }
            Node::Apply { f, partials, args } => {
                let mut terms = Vec::new();
                for (i, &a) in args.iter().enumerate() {
                    let da = self.diff_rec(a, needs, leaf, memo)?;
                    if self.is_zero(da) {
                        continue;
                    }
                    let mut p = partials.to_vec();
                    p.push(i as u8);
                    let g = self.apply_partial(f, &p, &args);
                    terms.push(self.mul(&[g, da]));
                }
                self.add(&terms)
            }
            _ => unreachable!("numbers, symbols, sums and products are differentiated in diff_rec"),
        })
    }

    /// The derivative of the outer function `f` at `x`; `fx` is `f(x)`.
    fn dfunc(&mut self, f: Func, x: Id, fx: Id) -> Result<Id> {
        Ok(match f {
            Func::Sin => self.cos(x),
            Func::Cos => {
                let s = self.sin(x);
                self.neg(s)
            }
            Func::Ln => self.powi(x, -1)?,
            Func::Exp => fx,
            Func::Sinh => self.func(Func::Cosh, x)?,
            Func::Cosh => self.func(Func::Sinh, x)?,
            Func::Acos => {
                // d/dx arccos x = -1/√(1 - x²)
                let x2 = self.powi(x, 2)?;
                let one = self.int(1);
                let r = self.sub(one, x2);
                let s = self.pow(r, Rational::Small(-1, 2))?;
                self.neg(s)
            }
            Func::Acosh => {
                let x2 = self.powi(x, 2)?;
                let one = self.int(1);
                let r = self.sub(x2, one);
                self.pow(r, Rational::Small(-1, 2))?
            }
        })
    }

    /// Rewrites `e`, a function of the independent variable `old`, in terms
    /// of the new independent variable `new`, which is a coordinate of
    /// `old` whose rate `d new/d old` is `rate` (an expression in the
    /// variable `new` and in coordinates of `new`).
    ///
    /// Each `q⁽ᵏ⁾` in `old` becomes `(rate · d/dnew)ᵏ q`; the coordinate
    /// `new` itself becomes the variable `new`.
    pub fn change_variable(&mut self, e: Id, old: Name, new: Name, rate: Id) -> Result<Id> {
        // The context's memos for this change, as in `diff`.
        let key = (old, new, rate);
        let (mut memo, mut coord_memo) = self.changed.remove(&key).unwrap_or_default();
        let out = self.change_rec(e, old, new, rate, &mut memo, &mut coord_memo);
        self.changed.insert(key, (memo, coord_memo));
        out
    }

    fn change_rec(
        &mut self,
        e: Id,
        old: Name,
        new: Name,
        rate: Id,
        memo: &mut HashMap<Id, Id>,
        cm: &mut HashMap<(Name, u8), Id>,
    ) -> Result<Id> {
        if let Some(&d) = memo.get(&e) {
            return Ok(d);
        }
        let out = match *self.node(e) {
            Node::Coord { name, order, wrt } if wrt == old => {
                self.changed_coord(name, order, new, rate, cm)?
            }
            Node::Var(n) if n == old => {
                return Err(Error::WrongVariable {
                    expr: crate::print::text_short(self, e),
                    var: self.name_str(old).to_owned(),
                    indep: self.name_str(new).to_owned(),
                });
            }
            Node::Num(_) | Node::Param(_) | Node::Var(_) | Node::Coord { .. } => e,
            _ => {
                let kids: SmallVec<[Id; 16]> = SmallVec::from_slice(self.child_ids(e));
                let mut nk: SmallVec<[Id; 16]> = SmallVec::with_capacity(kids.len());
                for k in kids {
                    nk.push(self.change_rec(k, old, new, rate, memo, cm)?);
                }
                self.rebuild(e, &nk)?
            }
        };
        memo.insert(e, out);
        Ok(out)
    }

    fn changed_coord(
        &mut self,
        name: Name,
        order: u8,
        new: Name,
        rate: Id,
        cm: &mut HashMap<(Name, u8), Id>,
    ) -> Result<Id> {
        if let Some(&d) = cm.get(&(name, order)) {
            return Ok(d);
        }
        let out = if order == 0 {
            if name == new {
                self.intern_var(new)
            } else {
                self.coord_n(name, 0, new)
            }
        } else {
            let lower = self.changed_coord(name, order - 1, new, rate, cm)?;
            let d = self.total_derivative(lower, new)?;
            self.mul(&[rate, d])
        };
        cm.insert((name, order), out);
        Ok(out)
    }

    fn intern_var(&mut self, n: Name) -> Id {
        let s = self.name_str(n).to_owned();
        self.var(&s)
    }
}
