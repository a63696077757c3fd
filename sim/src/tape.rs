//! Input expressions in the model's own notation, compiled once into a flat tape.
//!
//! A case file writes an input such as `G̃ = "0.1 sin(ν)"`. The engine's
//! parser reads it (so the notation is the model's), parameters are replaced
//! by the case's values and constant subexpressions folded, and what is left
//! becomes a list of three-address instructions over a register file that one
//! loop evaluates: no tree walk, no allocation, no lookup per call. All inputs
//! of a system share one tape, so a subexpression they have in common (the
//! engine interns equal expressions) is computed once.

use std::cell::RefCell;
use std::collections::BTreeMap;
use tethys_derive::{Ctx, Func, Id, Node};
use tethys_generated::dynamic::InputSource;

/// One instruction: the destination register, then the operands.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Add(u32, u32, u32),
    Mul(u32, u32, u32),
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
    /// is read. A `RefCell` because [`InputSource::eval`] takes `&self`; a
    /// tape belongs to one run and is never shared between threads.
    regs: RefCell<Vec<f64>>,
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
        ops: b.ops,
        regs: RefCell::new(b.regs),
        outputs,
    })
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
            Node::Add(xs) | Node::Mul(xs) => {
                let add = matches!(ctx.node(id), Node::Add(_));
                let (init, f): (f64, fn(f64, f64) -> f64) = if add {
                    (0.0, |a, b| a + b)
                } else {
                    (1.0, |a, b| a * b)
                };
                // Constants fold into one; the rest chain through registers.
                let mut k = init;
                let mut regs = Vec::new();
                for x in xs.iter() {
                    match cst(self, x) {
                        Some(v) => k = f(k, v),
                        None => regs.push(self.reg(*x)),
                    }
                }
                if regs.is_empty() {
                    self.constant.insert(id, k);
                    return Ok(());
                }
                let mut acc = regs[0];
                let rest = regs[1..].to_vec();
                if k != init {
                    let rk = self.push_reg(k);
                    acc = self.binary(add, rk, acc);
                }
                for r in rest {
                    acc = self.binary(add, acc, r);
                }
                self.reg_of.insert(id, acc);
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
                let d = self.push_reg(0.0);
                self.ops.push(match integer {
                    Some(k) => Op::Powi(d, a, k),
                    None if q.to_f64() == 0.5 => Op::Sqrt(d, a),
                    None => Op::Powf(d, a, q.to_f64()),
                });
                self.reg_of.insert(id, d);
            }
            Node::Fn(func, x) => {
                if let Some(v) = cst(self, x) {
                    self.constant.insert(id, apply(*func, v));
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

    fn binary(&mut self, add: bool, a: u32, b: u32) -> u32 {
        let d = self.push_reg(0.0);
        self.ops.push(if add {
            Op::Add(d, a, b)
        } else {
            Op::Mul(d, a, b)
        });
        d
    }
}

#[inline]
fn apply(f: Func, x: f64) -> f64 {
    match f {
        Func::Sin => x.sin(),
        Func::Cos => x.cos(),
        Func::Ln => x.ln(),
        Func::Exp => x.exp(),
        Func::Sinh => x.sinh(),
        Func::Cosh => x.cosh(),
        Func::Acos => x.acos(),
        Func::Acosh => x.acosh(),
    }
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
        let mut regs = self.regs.borrow_mut();
        let r = regs.as_mut_slice();
        r[0] = nu;
        for op in &self.ops {
            match *op {
                Op::Add(d, a, b) => r[d as usize] = r[a as usize] + r[b as usize],
                Op::Mul(d, a, b) => r[d as usize] = r[a as usize] * r[b as usize],
                Op::Powi(d, a, k) => r[d as usize] = r[a as usize].powi(k),
                Op::Powf(d, a, k) => r[d as usize] = r[a as usize].powf(k),
                Op::Sqrt(d, a) => r[d as usize] = r[a as usize].sqrt(),
                Op::Func(d, f, a) => r[d as usize] = apply(f, r[a as usize]),
            }
        }
        for (o, &k) in out.iter_mut().zip(&self.outputs) {
            *o = r[k as usize];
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
