//! Input expressions evaluated at every point of a step at once, one
//! operation at a time over sixteen lanes.
//!
//! The closures of [`crate::tape`] evaluate the inputs at one point per
//! call, and the emitted right-hand side pays a dynamic call (and the
//! register spills around it) for each of its evaluations. The integrator
//! announces the points of a step before it takes it
//! ([`tethys_generated::runtime::System::announce`]), so the registry's glue
//! asks for all of them in one call, and this program computes each
//! operation for all the points in a loop the compiler turns into packed
//! arithmetic.
//!
//! Invariant: every lane gets exactly the bits the closures give at that
//! point. The program is built by the same rules, in the same order, as the
//! closures: a sum or product from the engine's start value, term by term,
//! with its leading constants folded; `0 + x` is `x` and `1·x` is `x` where
//! the closures drop them (and only there: a sum of more than four terms
//! that are not constants starts from its folded constant, as the closures'
//! loop does); `x⁻¹` is `1/x`, `x²` is `x·x`, other powers `powi` and
//! `powf`. The test `lanes_give_the_bits_of_the_closures` holds them to it.

use std::cell::RefCell;
use std::collections::BTreeMap;
use tethys_derive::{Ctx, Func, Id, Node};

/// How many points one pass computes.
pub const LANES: usize = 16;

type Lanes = [f64; LANES];

/// An operand: a constant, the independent variable, or a register.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Arg {
    K(f64),
    Nu,
    R(usize),
}

/// A power or an elementary function of one operand.
#[derive(Clone, Copy, Debug)]
enum Unary {
    Recip,
    Square,
    Powi(i32),
    Powf(f64),
    Func(Func),
}

impl Unary {
    fn of(q: &tethys_derive::Rational) -> Unary {
        match q.to_i64().and_then(|k| i32::try_from(k).ok()) {
            Some(-1) => Unary::Recip,
            Some(2) => Unary::Square,
            Some(k) => Unary::Powi(k),
            None => Unary::Powf(q.to_f64()),
        }
    }

    /// What the closures compute of a constant operand (the engine's `powi`).
    fn fold(self, x: f64) -> f64 {
        match self {
            Unary::Recip => x.powi(-1),
            Unary::Square => x.powi(2),
            Unary::Powi(k) => x.powi(k),
            Unary::Powf(q) => x.powf(q),
            Unary::Func(f) => f.apply(x),
        }
    }
}

/// What an instruction computes before its forms.
#[derive(Clone, Copy, Debug)]
enum Op {
    Add(Arg, Arg),
    Mul(Arg, Arg),
    Unary(Unary, Arg),
    /// The operand itself (in its forms): `k ν`, `1 + k ν`.
    Id(Arg),
}

/// `b + a·x`, rounded as written (the product first). Every form is one:
/// `x` is `(1, −0)`, since `1·x` is `x` and `−0 + x` is `x` for every `x`,
/// NaN and zeros included, and `a·x` is `(a, −0)`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Form {
    a: f64,
    b: f64,
}

const PLAIN: Form = Form { a: 1.0, b: -0.0 };

impl Form {
    fn is_plain(self) -> bool {
        self.a.to_bits() == PLAIN.a.to_bits() && self.b.to_bits() == PLAIN.b.to_bits()
    }

    /// Whether the form has no offset: `x` or `a·x`.
    fn is_scaled(self) -> bool {
        self.b.to_bits() == PLAIN.b.to_bits()
    }
}

/// One instruction: `post(op(pre(operand)))`, where `pre` applies only to
/// the operand of a unary operation or of [`Op::Id`]. Constants that the
/// closures of [`crate::tape`] carry as forms ride here the same way, so
/// that `k/(1 + k ν)` is the one instruction `k·(1/(1 + k·ν))`.
#[derive(Clone, Copy, Debug)]
struct Instr {
    op: Op,
    pre: Form,
    post: Form,
}

/// The inputs of one tape as a program over lanes.
#[derive(Debug)]
pub(crate) struct Program {
    /// Instruction `i` writes register `i`.
    ops: Vec<Instr>,
    outs: Vec<Arg>,
    /// The registers, reused by every pass.
    regs: RefCell<Vec<Lanes>>,
}

impl Program {
    /// The program of `exprs`, whose symbols the caller has checked are
    /// bound ([`crate::tape::check`]); an unbound one reads as NaN.
    pub(crate) fn new(ctx: &Ctx, exprs: &[Id], indep: Id, params: &BTreeMap<String, f64>) -> Self {
        let mut b = Builder {
            ops: Vec::new(),
            args: BTreeMap::new(),
        };
        for id in ctx.topological(exprs) {
            let a = b.node(ctx, id, indep, params);
            b.args.insert(id, a);
        }
        let outs: Vec<Arg> = exprs.iter().map(|e| b.args[e]).collect();
        let (ops, outs) = fuse(b.ops, outs);
        Program {
            regs: RefCell::new(vec![[0.0; LANES]; ops.len()]),
            ops,
            outs,
        }
    }

    /// The instructions of one pass.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.ops.len()
    }

    /// Writes output `i` at `points[j]` into `out[i · points.len() + j]`,
    /// [`LANES`] points a pass.
    pub(crate) fn eval(&self, points: &[f64], out: &mut [f64]) {
        let n = points.len();
        if self.outs.is_empty() || n == 0 || out.len() < n * self.outs.len() {
            return;
        }
        let mut regs = self.regs.borrow_mut();
        if let Ok(nu) = <&Lanes>::try_from(points) {
            self.pass(&mut regs, nu);
            for (i, chunk) in out.chunks_exact_mut(LANES).enumerate() {
                if let Ok(dst) = <&mut Lanes>::try_from(chunk) {
                    self.write(&regs, nu, i, dst);
                }
            }
            return;
        }
        for (c, pts) in points.chunks(LANES).enumerate() {
            let mut nu = [0.0; LANES];
            nu[..pts.len()].copy_from_slice(pts);
            self.pass(&mut regs, &nu);
            let mut lanes = [0.0; LANES];
            for i in 0..self.outs.len() {
                self.write(&regs, &nu, i, &mut lanes);
                let at = i * n + c * LANES;
                out[at..at + pts.len()].copy_from_slice(&lanes[..pts.len()]);
            }
        }
    }

    /// Runs every instruction over the lanes of `nu`.
    fn pass(&self, regs: &mut [Lanes], nu: &Lanes) {
        for (i, op) in self.ops.iter().enumerate() {
            // Each instruction reads only registers before its own.
            let (done, rest) = regs.split_at_mut(i);
            let Some(dst) = rest.first_mut() else { break };
            let src = Src { regs: done, nu };
            let post = op.post;
            match op.op {
                Op::Add(a, b) => src.zip(dst, post, a, b, |x, y| x + y),
                Op::Mul(a, b) => src.zip(dst, post, a, b, |x, y| x * y),
                Op::Unary(u, a) => apply(dst, post, u, &src.formed(a, op.pre)),
                Op::Id(a) => map(dst, post, &src.formed(a, op.pre), |x| x),
            }
        }
    }

    /// Output `i` of the last pass.
    fn write(&self, regs: &[Lanes], nu: &Lanes, i: usize, dst: &mut Lanes) {
        match self.outs[i] {
            Arg::K(c) => *dst = [c; LANES],
            Arg::Nu => *dst = *nu,
            Arg::R(r) => *dst = regs[r],
        }
    }
}

/// What an instruction reads: the registers before its own and ν.
struct Src<'a> {
    regs: &'a [Lanes],
    nu: &'a Lanes,
}

impl Src<'_> {
    /// The lanes of `a`, by value (a constant is copied to every lane).
    fn get(&self, a: Arg) -> Lanes {
        match a {
            Arg::K(c) => [c; LANES],
            Arg::Nu => *self.nu,
            Arg::R(r) => self.regs.get(r).copied().unwrap_or([f64::NAN; LANES]),
        }
    }

    /// The lanes of a register or of ν, by reference.
    #[inline(always)]
    fn lanes(&self, a: Arg) -> Option<&Lanes> {
        match a {
            Arg::K(_) => None,
            Arg::Nu => Some(self.nu),
            Arg::R(r) => self.regs.get(r),
        }
    }

    /// The lanes of `a` in the form `pre`.
    #[inline(always)]
    fn formed(&self, a: Arg, pre: Form) -> Lanes {
        let x = self.get(a);
        if pre.is_plain() {
            return x;
        }
        let Form { a, b } = pre;
        std::array::from_fn(|j| b + a * x[j])
    }

    /// `f` lane by lane into `dst`, in the form `post`; a constant operand
    /// stays a scalar, so that each loop reads at most two arrays in place.
    #[inline(always)]
    fn zip(&self, dst: &mut Lanes, post: Form, a: Arg, b: Arg, f: impl Fn(f64, f64) -> f64) {
        match (a, b, self.lanes(a), self.lanes(b)) {
            (_, _, Some(x), Some(y)) => store(dst, post, |j| f(x[j], y[j])),
            (Arg::K(c), _, None, Some(y)) => store(dst, post, |j| f(c, y[j])),
            (_, Arg::K(c), Some(x), None) => store(dst, post, |j| f(x[j], c)),
            (a, b, _, _) => {
                let (x, y) = (self.get(a), self.get(b));
                store(dst, post, |j| f(x[j], y[j]));
            }
        }
    }
}

/// `post(f(j))` into each lane `j` of `dst`.
#[inline(always)]
fn store(dst: &mut Lanes, post: Form, f: impl Fn(usize) -> f64) {
    if post.is_plain() {
        for (j, d) in dst.iter_mut().enumerate() {
            *d = f(j);
        }
    } else {
        let Form { a, b } = post;
        for (j, d) in dst.iter_mut().enumerate() {
            *d = b + a * f(j);
        }
    }
}

/// The unary operation lane by lane into `dst`, as the closures write it.
fn apply(dst: &mut Lanes, post: Form, u: Unary, x: &Lanes) {
    match u {
        Unary::Recip => map(dst, post, x, |v| 1.0 / v),
        Unary::Square => map(dst, post, x, |v| v * v),
        Unary::Powi(k) => map(dst, post, x, |v| v.powi(k)),
        Unary::Powf(q) => map(dst, post, x, |v| v.powf(q)),
        Unary::Func(Func::Sin) => map(dst, post, x, f64::sin),
        Unary::Func(Func::Cos) => map(dst, post, x, f64::cos),
        Unary::Func(Func::Ln) => map(dst, post, x, f64::ln),
        Unary::Func(Func::Exp) => map(dst, post, x, f64::exp),
        Unary::Func(Func::Sinh) => map(dst, post, x, f64::sinh),
        Unary::Func(Func::Cosh) => map(dst, post, x, f64::cosh),
        Unary::Func(Func::Acos) => map(dst, post, x, f64::acos),
        Unary::Func(Func::Acosh) => map(dst, post, x, f64::acosh),
    }
}

#[inline(always)]
fn map(dst: &mut Lanes, post: Form, x: &Lanes, f: impl Fn(f64) -> f64) {
    store(dst, post, |j| f(x[j]));
}

/// Takes the constant factors and offsets of single-use registers into the
/// forms of the instructions that compute them, as the closures do (see
/// [`Form`]): `c·r` and `c + r` into `r`'s `post` (an offset only where `r`
/// has none yet), and a plain `k ν` or `1 + k ν` into the `pre` of the one
/// unary operation that reads it. Each rewrite performs the same roundings
/// in the same order; the instructions that become aliases are removed.
fn fuse(mut ops: Vec<Instr>, outs: Vec<Arg>) -> (Vec<Instr>, Vec<Arg>) {
    let mut uses = vec![0usize; ops.len()];
    let count = |a: Arg, uses: &mut Vec<usize>| {
        if let Arg::R(r) = a {
            uses[r] += 1;
        }
    };
    for i in &ops {
        match i.op {
            Op::Add(a, b) | Op::Mul(a, b) => {
                count(a, &mut uses);
                count(b, &mut uses);
            }
            Op::Unary(_, a) | Op::Id(a) => count(a, &mut uses),
        }
    }
    for &o in &outs {
        count(o, &mut uses);
    }
    let mut alias: Vec<Arg> = (0..ops.len()).map(Arg::R).collect();
    let mut dead = vec![false; ops.len()];
    let real = |a: Arg, alias: &[Arg]| match a {
        Arg::R(r) => alias[r],
        a => a,
    };
    for i in 0..ops.len() {
        let op = match ops[i].op {
            Op::Add(a, b) => Op::Add(real(a, &alias), real(b, &alias)),
            Op::Mul(a, b) => Op::Mul(real(a, &alias), real(b, &alias)),
            Op::Unary(u, a) => Op::Unary(u, real(a, &alias)),
            Op::Id(a) => Op::Id(real(a, &alias)),
        };
        ops[i].op = op;
        let into = match op {
            Op::Mul(Arg::K(c), x) | Op::Mul(x, Arg::K(c)) => Some((x, Form { a: c, b: -0.0 })),
            Op::Add(Arg::K(c), x) | Op::Add(x, Arg::K(c)) => Some((x, Form { a: 1.0, b: c })),
            _ => None,
        };
        match into {
            Some((Arg::R(r), f)) if uses[r] == 1 && ops[i].post.is_plain() => {
                let post = ops[r].post;
                let merged = if f.b.to_bits() == PLAIN.b.to_bits() && post.is_plain() {
                    Some(f)
                } else if f.a == 1.0 && post.is_scaled() {
                    Some(Form { a: post.a, b: f.b })
                } else {
                    None
                };
                if let Some(m) = merged {
                    ops[r].post = m;
                    uses[r] = uses[i];
                    alias[i] = Arg::R(r);
                    dead[i] = true;
                }
            }
            Some((Arg::Nu, f)) if ops[i].post.is_plain() => {
                ops[i] = Instr {
                    op: Op::Id(Arg::Nu),
                    pre: PLAIN,
                    post: f,
                };
            }
            _ => {}
        }
        if let Op::Unary(u, Arg::R(r)) = ops[i].op
            && uses[r] == 1
            && ops[i].pre.is_plain()
            && let Op::Id(x) = ops[r].op
            && ops[r].pre.is_plain()
        {
            ops[i].op = Op::Unary(u, x);
            ops[i].pre = ops[r].post;
            dead[r] = true;
        }
    }
    compact(ops, outs, &alias, &dead)
}

/// The live instructions, renumbered, and the outputs read through the aliases.
fn compact(
    ops: Vec<Instr>,
    outs: Vec<Arg>,
    alias: &[Arg],
    dead: &[bool],
) -> (Vec<Instr>, Vec<Arg>) {
    let mut new = vec![usize::MAX; ops.len()];
    let mut kept = Vec::new();
    let at = |a: Arg, new: &[usize]| match a {
        Arg::R(r) => match alias[r] {
            Arg::R(q) => Arg::R(new[q]),
            a => a,
        },
        a => a,
    };
    for (i, mut ins) in ops.into_iter().enumerate() {
        if dead[i] {
            continue;
        }
        ins.op = match ins.op {
            Op::Add(a, b) => Op::Add(at(a, &new), at(b, &new)),
            Op::Mul(a, b) => Op::Mul(at(a, &new), at(b, &new)),
            Op::Unary(u, a) => Op::Unary(u, at(a, &new)),
            Op::Id(a) => Op::Id(at(a, &new)),
        };
        new[i] = kept.len();
        kept.push(ins);
    }
    let outs = outs.into_iter().map(|o| at(o, &new)).collect();
    (kept, outs)
}

struct Builder {
    ops: Vec<Instr>,
    args: BTreeMap<Id, Arg>,
}

impl Builder {
    fn push(&mut self, op: Op) -> Arg {
        self.ops.push(Instr {
            op,
            pre: PLAIN,
            post: PLAIN,
        });
        Arg::R(self.ops.len() - 1)
    }

    fn node(&mut self, ctx: &Ctx, id: Id, indep: Id, params: &BTreeMap<String, f64>) -> Arg {
        if id == indep {
            return Arg::Nu;
        }
        match ctx.node(id) {
            Node::Num(q) => Arg::K(q.to_f64()),
            Node::Param(n) => Arg::K(match ctx.name_str(*n) {
                "π" => std::f64::consts::PI,
                name => params.get(name).copied().unwrap_or(f64::NAN),
            }),
            Node::Var(_) | Node::Coord { .. } | Node::Apply { .. } => Arg::K(f64::NAN),
            Node::Add(xs) => self.fold(xs, 0.0, |x, y| x + y, Op::Add),
            Node::Mul(xs) => self.fold(xs, 1.0, |x, y| x * y, Op::Mul),
            Node::Pow(base, q) => self.unary(self.args[base], Unary::of(q)),
            Node::Fn(f, x) => self.unary(self.args[x], Unary::Func(*f)),
        }
    }

    fn unary(&mut self, x: Arg, u: Unary) -> Arg {
        match x {
            Arg::K(c) => Arg::K(u.fold(c)),
            x => self.push(Op::Unary(u, x)),
        }
    }

    /// A sum or product by the closures' rules (see the module's invariant).
    fn fold(
        &mut self,
        xs: &[Id],
        start: f64,
        f: fn(f64, f64) -> f64,
        op: fn(Arg, Arg) -> Op,
    ) -> Arg {
        let terms: Vec<Arg> = xs.iter().map(|x| self.args[x]).collect();
        let mut acc = start;
        let mut rest = terms.iter().copied().peekable();
        while let Some(Arg::K(c)) = rest.next_if(|a| matches!(a, Arg::K(_))) {
            acc = f(acc, c);
        }
        let rest: Vec<Arg> = rest.collect();
        let long = rest.len() > 4;
        let mut acc = Arg::K(acc);
        for t in rest {
            acc = match (acc, t) {
                (Arg::K(a), Arg::K(b)) => Arg::K(f(a, b)),
                // The closures drop a start of 0 (sum) or 1 (product) before
                // an operand that is not a constant, except in a long sum.
                (Arg::K(a), t) if a == start && !(long && start == 0.0) => t,
                (a, t) => self.push(op(a, t)),
            };
        }
        acc
    }
}
