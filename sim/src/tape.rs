//! Input expressions in the model's own notation, compiled once into a flat tape.
//!
//! A case file writes an input such as `G̃ = "0.1 sin(ν)"`. The engine's
//! parser reads it (so the notation is the model's), parameters are replaced
//! by the case's values and constant subexpressions folded, and what is left
//! becomes a list of three-address instructions over a register file that one
//! loop evaluates: no tree walk, no allocation, no lookup per call. All inputs
//! of a system share one tape, so a subexpression they have in common (the
//! engine interns equal expressions) is computed once.

use std::cell::Cell;
use std::collections::BTreeMap;
use tethys_derive::{Ctx, Func, Id, Node};
use tethys_generated::dynamic::InputSource;

/// One instruction: the destination register, then the operands.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Add(u32, u32, u32),
    Sub(u32, u32, u32),
    Mul(u32, u32, u32),
    Div(u32, u32, u32),
    /// `a + k`, `a · k`, `k / a` and `k − a` with the constant in the
    /// instruction: one load fewer, and most inputs are laws with numeric
    /// coefficients.
    AddK(u32, u32, f64),
    MulK(u32, u32, f64),
    KDiv(u32, f64, u32),
    KSub(u32, f64, u32),
    Powi(u32, u32, i32),
    Powf(u32, u32, f64),
    Sqrt(u32, u32),
    Func(u32, Func, u32),
}

/// Compiled input expressions of one independent variable.
#[derive(Debug)]
pub struct Tape {
    ops: Vec<Op>,
    /// Registers: 0 holds the independent variable, constants are set once,
    /// every other register is written by exactly one instruction before it
    /// is read. Cells because [`InputSource::eval`] takes `&self` (a tape
    /// belongs to one run and is never shared between threads), and a cell,
    /// unlike a `RefCell`, costs nothing to read or write.
    regs: Vec<Cell<f64>>,
    /// The register of each output, in order.
    outputs: Vec<u32>,
}

/// Why an expression cannot become a tape.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TapeError {
    /// A symbol that has no value at run time: a coordinate, an unknown
    /// function, another independent variable.
    #[error(
        "`{0}` has no value here; an input may read only the independent variable {1}, the model's parameters and π"
    )]
    Unbound(String, String),
}

/// Builds a tape for `exprs`, in which `indep` is the independent variable
/// and every parameter has a value in `params` (by name as the model writes it).
pub fn compile(
    ctx: &Ctx,
    exprs: &[Id],
    indep: Id,
    params: &BTreeMap<String, f64>,
) -> Result<Tape, TapeError> {
    let mut b = Builder {
        ops: Vec::new(),
        regs: vec![0.0],
        reg_of: BTreeMap::new(),
        constant: BTreeMap::new(),
    };
    b.reg_of.insert(indep, 0);
    for id in ctx.topological(exprs) {
        b.node(ctx, id, indep, params)?;
    }
    let mut outputs = Vec::with_capacity(exprs.len());
    for &e in exprs {
        outputs.push(b.reg(e));
    }
    Ok(Tape {
        ops: live(b.ops, &outputs),
        regs: b.regs.into_iter().map(Cell::new).collect(),
        outputs,
    })
}

/// The instructions whose result an output needs, in order. Every node gets
/// instructions when it is visited, but a product reads `b` for a factor `b⁻¹`
/// and a sum subtracts `x` for a term `−x`, so those nodes' own results may be
/// read by nothing.
fn live(ops: Vec<Op>, outputs: &[u32]) -> Vec<Op> {
    let mut needed: std::collections::BTreeSet<u32> = outputs.iter().copied().collect();
    let mut kept = Vec::with_capacity(ops.len());
    for op in ops.into_iter().rev() {
        let (d, reads) = match op {
            Op::Add(d, a, b) | Op::Sub(d, a, b) | Op::Mul(d, a, b) | Op::Div(d, a, b) => {
                (d, [Some(a), Some(b)])
            }
            Op::Powi(d, a, _)
            | Op::Powf(d, a, _)
            | Op::Sqrt(d, a)
            | Op::Func(d, _, a)
            | Op::AddK(d, a, _)
            | Op::MulK(d, a, _)
            | Op::KDiv(d, _, a)
            | Op::KSub(d, _, a) => (d, [Some(a), None]),
        };
        if needed.contains(&d) {
            needed.extend(reads.into_iter().flatten());
            kept.push(op);
        }
    }
    kept.reverse();
    kept
}

struct Builder {
    ops: Vec<Op>,
    regs: Vec<f64>,
    /// The register that holds each node's value.
    reg_of: BTreeMap<Id, u32>,
    /// The nodes whose value is a known constant.
    constant: BTreeMap<Id, f64>,
}

impl Builder {
    fn reg(&mut self, id: Id) -> u32 {
        if let Some(&r) = self.reg_of.get(&id) {
            return r;
        }
        // A constant gets its register only when an instruction or an output
        // reads it.
        let v = self.constant.get(&id).copied().unwrap_or(f64::NAN);
        let r = self.push_reg(v);
        self.reg_of.insert(id, r);
        r
    }

    fn push_reg(&mut self, v: f64) -> u32 {
        self.regs.push(v);
        u32::try_from(self.regs.len() - 1).unwrap_or(u32::MAX)
    }

    fn node(
        &mut self,
        ctx: &Ctx,
        id: Id,
        indep: Id,
        params: &BTreeMap<String, f64>,
    ) -> Result<(), TapeError> {
        if id == indep {
            return Ok(());
        }
        let unbound = || {
            TapeError::Unbound(
                tethys_derive::text(ctx, id),
                tethys_derive::text(ctx, indep),
            )
        };
        let cst = |b: &Self, c: &Id| b.constant.get(c).copied();
        match ctx.node(id) {
            Node::Num(q) => {
                self.constant.insert(id, q.to_f64());
            }
            Node::Param(n) => {
                let name = ctx.name_str(*n);
                let v = match name {
                    "π" => std::f64::consts::PI,
                    _ => *params.get(name).ok_or_else(unbound)?,
                };
                self.constant.insert(id, v);
            }
            Node::Var(_) | Node::Coord { .. } | Node::Apply { .. } => return Err(unbound()),
            Node::Add(xs) => {
                let acc = self.sum(ctx, xs);
                self.settle(id, acc);
            }
            Node::Mul(xs) => {
                let acc = self.product(ctx, xs);
                self.settle(id, acc);
            }
            Node::Pow(base, q) => {
                let integer = q.to_i64().and_then(|k| i32::try_from(k).ok());
                if let Some(v) = cst(self, base) {
                    let value = match integer {
                        Some(k) => v.powi(k),
                        None => v.powf(q.to_f64()),
                    };
                    self.constant.insert(id, value);
                    return Ok(());
                }
                let a = self.reg(*base);
                let d = match integer {
                    Some(k) => self.power(a, k),
                    None if q.to_f64() == 0.5 => self.op(move |d| Op::Sqrt(d, a)),
                    None => self.op(move |d| Op::Powf(d, a, q.to_f64())),
                };
                self.reg_of.insert(id, d);
            }
            Node::Fn(func, x) => {
                if let Some(v) = cst(self, x) {
                    self.constant.insert(id, func.apply(v));
                    return Ok(());
                }
                let a = self.reg(*x);
                let d = self.push_reg(0.0);
                self.ops.push(Op::Func(d, *func, a));
                self.reg_of.insert(id, d);
            }
        }
        Ok(())
    }

    /// A new register written by the instruction `make` builds for it.
    fn op(&mut self, make: impl FnOnce(u32) -> Op) -> u32 {
        let d = self.push_reg(0.0);
        self.ops.push(make(d));
        d
    }

    /// Records a sum's or product's value: a folded constant or a register.
    fn settle(&mut self, id: Id, acc: Acc) {
        match acc {
            Acc::Const(v) => {
                self.constant.insert(id, v);
            }
            Acc::Reg(r) => {
                self.reg_of.insert(id, r);
            }
        }
    }

    /// The factor `x` as (register, exponent sign): a factor `b⁻¹` is `b`
    /// divided by, so that `k/(1 + k ν)` costs one division, not a power.
    fn factor(&mut self, ctx: &Ctx, x: Id) -> (u32, bool) {
        if let Node::Pow(b, q) = ctx.node(x)
            && q.to_i64() == Some(-1)
            && !self.constant.contains_key(b)
        {
            return (self.reg(*b), false);
        }
        (self.reg(x), true)
    }

    /// A product: its constants folded into one, then multiplications and
    /// divisions through registers.
    fn product(&mut self, ctx: &Ctx, xs: &[Id]) -> Acc {
        let mut k = 1.0;
        let mut factors = Vec::new();
        for x in xs {
            match self.constant.get(x) {
                Some(v) => k *= v,
                None => factors.push(self.factor(ctx, *x)),
            }
        }
        // Numerators first, so that a division needs a register of its own
        // on top only when there is no numerator.
        factors.sort_by_key(|&(_, up)| !up);
        let Some(&(first, up)) = factors.first() else {
            return Acc::Const(k);
        };
        // With no numerator, the constant is one: `k/(1 + k ν)` is one division.
        let mut acc = if up {
            first
        } else {
            let top = k;
            k = 1.0;
            self.op(move |d| Op::KDiv(d, top, first))
        };
        for &(r, up) in &factors[1..] {
            acc = self.op(move |d| {
                if up {
                    Op::Mul(d, acc, r)
                } else {
                    Op::Div(d, acc, r)
                }
            });
        }
        if k == -1.0 {
            acc = self.op(move |d| Op::KSub(d, 0.0, acc));
        } else if k != 1.0 {
            acc = self.op(move |d| Op::MulK(d, acc, k));
        }
        Acc::Reg(acc)
    }

    /// A sum: its constants folded into one; a term `−x` is subtracted.
    fn sum(&mut self, ctx: &Ctx, xs: &[Id]) -> Acc {
        let mut k = 0.0;
        let mut terms = Vec::new();
        for x in xs {
            if let Some(v) = self.constant.get(x) {
                k += v;
                continue;
            }
            terms.push(match self.negated(ctx, *x) {
                Some(r) => (r, false),
                None => (self.reg(*x), true),
            });
        }
        terms.sort_by_key(|&(_, plus)| !plus);
        let Some(&(first, plus)) = terms.first() else {
            return Acc::Const(k);
        };
        let mut acc = if plus {
            first
        } else {
            let rk = k;
            k = 0.0;
            self.op(move |d| Op::KSub(d, rk, first))
        };
        for &(r, plus) in &terms[1..] {
            acc = self.op(move |d| {
                if plus {
                    Op::Add(d, acc, r)
                } else {
                    Op::Sub(d, acc, r)
                }
            });
        }
        if k != 0.0 {
            acc = self.op(move |d| Op::AddK(d, acc, k));
        }
        Acc::Reg(acc)
    }

    /// For a term −1·x₁·x₂…, the register of x₁·x₂… (computed here if it is
    /// not already), so that the sum subtracts it.
    fn negated(&mut self, ctx: &Ctx, x: Id) -> Option<u32> {
        let Node::Mul(ys) = ctx.node(x) else {
            return None;
        };
        let first = ys.first()?;
        if self.constant.get(first) != Some(&-1.0) {
            return None;
        }
        match self.product(ctx, &ys[1..]) {
            Acc::Reg(r) => Some(r),
            Acc::Const(_) => None,
        }
    }

    /// `a^k` for an integer k: small powers as multiplications (and one
    /// division for a negative k), others by `powi`.
    fn power(&mut self, a: u32, k: i32) -> u32 {
        let n = k.unsigned_abs();
        if !(1..=4).contains(&n) {
            return self.op(move |d| Op::Powi(d, a, k));
        }
        let mut up = a;
        if n >= 2 {
            let sq = self.op(move |d| Op::Mul(d, a, a));
            up = match n {
                4 => self.op(move |d| Op::Mul(d, sq, sq)),
                3 => self.op(move |d| Op::Mul(d, sq, a)),
                _ => sq,
            };
        }
        if k < 0 {
            up = self.op(move |d| Op::KDiv(d, 1.0, up));
        }
        up
    }
}

/// A sum's or product's value while it is built.
enum Acc {
    Const(f64),
    Reg(u32),
}

impl Tape {
    /// The number of instructions, for reports and tests.
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    /// Whether every output is a constant.
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// The outputs at `nu`, written into `out` (one per compiled expression).
    #[inline]
    pub fn eval_into(&self, nu: f64, out: &mut [f64]) {
        let r = self.regs.as_slice();
        let get = |i: u32| r[i as usize].get();
        r[0].set(nu);
        for op in &self.ops {
            let (d, v) = match *op {
                Op::Add(d, a, b) => (d, get(a) + get(b)),
                Op::Sub(d, a, b) => (d, get(a) - get(b)),
                Op::Mul(d, a, b) => (d, get(a) * get(b)),
                Op::Div(d, a, b) => (d, get(a) / get(b)),
                Op::AddK(d, a, k) => (d, get(a) + k),
                Op::MulK(d, a, k) => (d, get(a) * k),
                Op::KDiv(d, k, a) => (d, k / get(a)),
                Op::KSub(d, k, a) => (d, k - get(a)),
                Op::Powi(d, a, k) => (d, get(a).powi(k)),
                Op::Powf(d, a, k) => (d, get(a).powf(k)),
                Op::Sqrt(d, a) => (d, get(a).sqrt()),
                Op::Func(d, f, a) => (d, f.apply(get(a))),
            };
            r[d as usize].set(v);
        }
        for (o, &k) in out.iter_mut().zip(&self.outputs) {
            *o = get(k);
        }
    }
}

impl InputSource for Tape {
    #[inline]
    fn eval(&self, nu: f64, out: &mut [f64]) {
        self.eval_into(nu, out)
    }
}

#[cfg(test)]
mod tests {
    //! Tapes against the engine's own evaluation of the same expressions.

    use super::*;
    use tethys_derive::{Env, Point, parse};

    fn tape(src: &[&str], params: &[(&str, f64)]) -> (Ctx, Vec<Id>, Tape) {
        let mut ctx = Ctx::new();
        let mut env = Env::new("ν", &[], &[]);
        env.params = params.iter().map(|(n, _)| (*n).to_owned()).collect();
        env.params.insert("π".into());
        let exprs: Vec<Id> = src
            .iter()
            .map(|s| parse(&mut ctx, &env, s).unwrap())
            .collect();
        let nu = ctx.var("ν");
        let values = params.iter().map(|(n, v)| ((*n).to_owned(), *v)).collect();
        let t = compile(&ctx, &exprs, nu, &values).unwrap();
        (ctx, exprs, t)
    }

    #[test]
    fn tapes_agree_with_the_engine() {
        let srcs = [
            "0.1 sin(ν)",
            "a cos(2ν)² + √(1 + ν²) − 3/ν",
            "exp(−ν/τ) (1 + a ν)^(3/2)",
            "a + 2",
            "sinh(ν) ln(2 + ν) + cosh(a ν)",
            "2 π ν",
            "a/(1 + a ν) − ν − 1/ν² + ν^(-3) − (ν − a)⁴",
            "−ν",
        ];
        let params = [("a", 0.3), ("τ", 2.5)];
        let (mut ctx, exprs, t) = tape(&srcs, &params);
        let mut out = vec![0.0; srcs.len()];
        for k in 1..40 {
            let nu = 0.173 * k as f64;
            t.eval_into(nu, &mut out);
            let mut point = Point::new();
            point.insert(ctx.var("ν"), nu);
            for (n, v) in params.iter().chain(&[("π", std::f64::consts::PI)]) {
                let id = ctx.param(n);
                point.insert(id, *v);
            }
            for (i, &e) in exprs.iter().enumerate() {
                let want = ctx.eval(e, &point).unwrap();
                assert!(
                    (out[i] - want).abs() <= 1e-13 * want.abs().max(1.0),
                    "{}: {} vs {want} at ν = {nu}",
                    srcs[i],
                    out[i]
                );
            }
        }
        // The linear law k/(1 + k ν) is k ν, 1 + that, and one division.
        let (_, _, linear) = tape(&["a/(1 + a ν)"], &params);
        assert_eq!(linear.len(), 3, "{:?}", linear.ops);
        // `a + 2` is folded away entirely.
        t.eval_into(1.0, &mut out);
        assert_eq!(out[3], 2.3);
    }

    #[test]
    fn a_coordinate_or_unknown_parameter_has_no_value() {
        let mut ctx = Ctx::new();
        let env = Env::new("ν", &["θ"], &["b"]);
        let e = parse(&mut ctx, &env, "θ + b ν").unwrap();
        let nu = ctx.var("ν");
        let err = compile(&ctx, &[e], nu, &BTreeMap::new()).unwrap_err();
        assert!(err.to_string().starts_with("`"), "{err}");
        assert!(err.to_string().contains("has no value here"), "{err}");
    }
}
