//! Input expressions in the model's own notation, compiled once into closures.
//!
//! A case file writes an input such as `G̃ = "0.1 sin(ν)"`. The engine's
//! parser reads it (so the notation is the model's), parameters are replaced
//! by the case's values and constant subexpressions folded, and what is left
//! becomes a tree of closures, each node compiled once for the kinds of its
//! operands, in which values pass in machine registers from child to parent:
//! no instruction dispatch, no register file in memory, no allocation and no
//! lookup per call.
//!
//! Every operation is the engine's own, in the engine's order (a sum adds
//! its terms left to right, a product multiplies its factors, `x⁻¹` is
//! `powi(−1)`, `x^(1/2)` is `powf(0.5)`), so an input evaluates to exactly
//! what [`Ctx::eval`] gives; only the sign of a zero may differ. Where that
//! order allows, a constant factor or offset rides with its operand instead
//! of costing a closure of its own, and a power or function takes its
//! operand's and its reader's constants into its own closure, so that
//! `k/(1 + k ν)` is the one closure `k·(1/(1 + k·ν))`. A subexpression that
//! several others read (the engine interns equal expressions, and all inputs
//! of a system share one tape) is computed once per call into a slot.

use std::cell::Cell;
use std::collections::BTreeMap;
use tethys_derive::{Ctx, Func, Id, Node};
use tethys_generated::dynamic::InputSource;

/// The per-call values of the shared subexpressions.
type Scratch = [Cell<f64>];

/// A borrowed closure of the independent variable.
type Eval<'a> = &'a dyn Fn(f64, &Scratch) -> f64;

/// A compiled subexpression: its value at the independent variable.
type Code = Box<dyn Fn(f64, &Scratch) -> f64 + Send>;

/// A compiled node that closures can read as it is.
enum Ready {
    /// A value known when the tape is built.
    Const(f64),
    /// A shared subexpression, computed once per call into this slot.
    Slot(usize),
    /// A closure or the independent variable, with a factor or offset that
    /// is applied on the way out.
    Lin(Base, Form),
}

/// The operand of a [`Ready::Lin`].
enum Base {
    Nu,
    Code(Code),
}

/// What a node compiles to: ready, or a power or function of a ready
/// operand whose closure is built once its reader has given it its form.
enum Val {
    Ready(Ready),
    Pending(Unary, Box<Ready>, Form),
}

/// How constants apply to an operand `x`.
#[derive(Clone, Copy)]
enum Form {
    /// `x`.
    Plain,
    /// `a·x`.
    Scaled(f64),
    /// `b + a·x`; a sum `c + x` is `c + 1·x`, which rounds the same.
    Affine(f64, f64),
}

impl Ready {
    /// The value at `nu`.
    #[inline]
    fn get(&self, nu: f64, s: &Scratch) -> f64 {
        let (x, form) = match self {
            Ready::Const(c) => return *c,
            Ready::Slot(i) => return s[*i].get(),
            Ready::Lin(Base::Nu, form) => (nu, form),
            Ready::Lin(Base::Code(f), form) => (f(nu, s), form),
        };
        match form {
            Form::Plain => x,
            Form::Scaled(a) => a * x,
            Form::Affine(a, b) => b + a * x,
        }
    }

    /// A copy, for every value that holds no closure.
    fn copied(&self) -> Option<Ready> {
        Some(match self {
            Ready::Const(c) => Ready::Const(*c),
            Ready::Slot(i) => Ready::Slot(*i),
            Ready::Lin(Base::Nu, form) => Ready::Lin(Base::Nu, *form),
            Ready::Lin(Base::Code(_), _) => return None,
        })
    }
}

impl Val {
    fn konst(&self) -> Option<f64> {
        match self {
            Val::Ready(Ready::Const(c)) => Some(*c),
            _ => None,
        }
    }

    /// The form of a value that has one.
    fn form(&self) -> Option<Form> {
        match self {
            Val::Ready(Ready::Lin(_, f)) | Val::Pending(_, _, f) => Some(*f),
            Val::Ready(_) => None,
        }
    }

    /// The same operand with another form.
    fn reform(self, form: Form) -> Val {
        match self {
            Val::Ready(Ready::Lin(b, _)) => Val::Ready(Ready::Lin(b, form)),
            Val::Pending(op, x, _) => Val::Pending(op, x, form),
            v => v,
        }
    }

    /// The value with its closure built.
    fn ready(self) -> Ready {
        match self {
            Val::Ready(r) => r,
            Val::Pending(op, x, form) => {
                Ready::Lin(Base::Code(op.compile(*x, form, ToCode)), Form::Plain)
            }
        }
    }
}

/// A value that a closure reads; one type per kind of [`Ready`], so that
/// each closure is compiled for the kinds of its operands.
trait Get: Send + 'static {
    fn get(&self, nu: f64, s: &Scratch) -> f64;
}

struct K(f64);
struct Nu;
struct SlotOf(usize);
struct Dyn(Code);
struct Scaled<X>(f64, X);
struct Affine<X>(f64, f64, X);
/// A power or function `F` of `X`.
struct Apply<X, F>(X, F);

impl Get for K {
    #[inline(always)]
    fn get(&self, _: f64, _: &Scratch) -> f64 {
        self.0
    }
}
impl Get for Nu {
    #[inline(always)]
    fn get(&self, nu: f64, _: &Scratch) -> f64 {
        nu
    }
}
impl Get for SlotOf {
    #[inline(always)]
    fn get(&self, _: f64, s: &Scratch) -> f64 {
        s[self.0].get()
    }
}
impl Get for Dyn {
    #[inline(always)]
    fn get(&self, nu: f64, s: &Scratch) -> f64 {
        (self.0)(nu, s)
    }
}
impl<X: Get> Get for Scaled<X> {
    #[inline(always)]
    fn get(&self, nu: f64, s: &Scratch) -> f64 {
        self.0 * self.1.get(nu, s)
    }
}
impl<X: Get> Get for Affine<X> {
    #[inline(always)]
    fn get(&self, nu: f64, s: &Scratch) -> f64 {
        self.1 + self.0 * self.2.get(nu, s)
    }
}
impl<X: Get, F: Fn(f64) -> f64 + Send + 'static> Get for Apply<X, F> {
    #[inline(always)]
    fn get(&self, nu: f64, s: &Scratch) -> f64 {
        (self.1)(self.0.get(nu, s))
    }
}

/// Binds `$g` to the [`Get`] of the ready value `$v` and evaluates `$body`
/// once for each kind.
macro_rules! with_get {
    ($v:expr, |$g:ident| $body:expr) => {
        match $v {
            Ready::Const(c) => {
                let $g = K(c);
                $body
            }
            Ready::Slot(i) => {
                let $g = SlotOf(i);
                $body
            }
            Ready::Lin(Base::Nu, Form::Plain) => {
                let $g = Nu;
                $body
            }
            Ready::Lin(Base::Nu, Form::Scaled(a)) => {
                let $g = Scaled(a, Nu);
                $body
            }
            Ready::Lin(Base::Nu, Form::Affine(a, b)) => {
                let $g = Affine(a, b, Nu);
                $body
            }
            Ready::Lin(Base::Code(f), Form::Plain) => {
                let $g = Dyn(f);
                $body
            }
            Ready::Lin(Base::Code(f), Form::Scaled(a)) => {
                let $g = Scaled(a, Dyn(f));
                $body
            }
            Ready::Lin(Base::Code(f), Form::Affine(a, b)) => {
                let $g = Affine(a, b, Dyn(f));
                $body
            }
        }
    };
}

/// What becomes of a value once the type of its [`Get`] is known: a closure
/// of its own, or the writer of all outputs with the value compiled in.
trait Sink {
    type Out;
    fn take<G: Get>(self, g: G) -> Self::Out;
}

/// A closure of its own.
struct ToCode;

impl Sink for ToCode {
    type Out = Code;
    fn take<G: Get>(self, g: G) -> Code {
        Box::new(move |nu, s| g.get(nu, s))
    }
}

/// The writer of `n` ≤ 4 outputs: the first `n` constants of `tmpl`, and
/// the value at position `at`.
struct ToWriter {
    tmpl: [f64; 4],
    n: usize,
    at: usize,
}

impl Sink for ToWriter {
    type Out = Source;
    fn take<G: Get>(self, g: G) -> Source {
        let ToWriter { tmpl, n, at } = self;
        let [a, b, c, d] = tmpl;
        match n {
            1 => Box::new(WriteN { tmpl: [a], at, g }),
            2 => Box::new(WriteN {
                tmpl: [a, b],
                at,
                g,
            }),
            3 => Box::new(WriteN {
                tmpl: [a, b, c],
                at,
                g,
            }),
            _ => Box::new(WriteN {
                tmpl: [a, b, c, d],
                at,
                g,
            }),
        }
    }
}

/// The writer of `N` outputs of which the one at `at` is `g` and the others
/// constants: the template copied whole (a fixed number of stores), then
/// `g`, compiled in.
struct WriteN<const N: usize, G> {
    tmpl: [f64; N],
    at: usize,
    g: G,
}

impl<const N: usize, G: Get> InputSource for WriteN<N, G> {
    fn eval(&self, nu: f64, out: &mut [f64]) {
        let Some(head) = out.get_mut(..N) else {
            let g = |nu, s: &Scratch| self.g.get(nu, s);
            return short(&self.tmpl, Some((self.at, &g)), nu, &[], out);
        };
        head.copy_from_slice(&self.tmpl);
        if let Some(o) = head.get_mut(self.at) {
            *o = self.g.get(nu, &[]);
        }
    }
}

/// `g` in the form `form`, given to `sink`.
fn finish<G: Get, S: Sink>(g: G, form: Form, sink: S) -> S::Out {
    match form {
        Form::Plain => sink.take(g),
        Form::Scaled(a) => sink.take(Scaled(a, g)),
        Form::Affine(a, b) => sink.take(Affine(a, b, g)),
    }
}

fn binary<A: Get, B: Get>(a: A, b: B, op: impl Fn(f64, f64) -> f64 + Send + 'static) -> Code {
    Box::new(move |nu, s| op(a.get(nu, s), b.get(nu, s)))
}

/// The value as one closure.
fn code(v: Ready) -> Code {
    match v {
        Ready::Lin(Base::Code(f), Form::Plain) => f,
        v => with_get!(v, |g| ToCode.take(g)),
    }
}

/// A unary operation of the engine: a power or an elementary function.
#[derive(Clone, Copy, Debug)]
enum Unary {
    Powi(i32),
    Powf(f64),
    Func(Func),
}

impl Unary {
    /// Exactly what the engine's evaluation computes.
    fn apply(self, x: f64) -> f64 {
        match self {
            Unary::Powi(k) => x.powi(k),
            Unary::Powf(q) => x.powf(q),
            Unary::Func(f) => f.apply(x),
        }
    }

    /// The operation on `x`, in `form`, as one closure compiled for the
    /// kind of `x`. `powi` is written out for the exponents whose
    /// multiplications it performs in this same order (`x·x`, `1/x`), so the
    /// value is the same.
    fn compile<S: Sink>(self, x: Ready, form: Form, sink: S) -> S::Out {
        with_get!(x, |g| match self {
            Unary::Powi(-1) => finish(Apply(g, |x| 1.0 / x), form, sink),
            Unary::Powi(2) => finish(Apply(g, |x| x * x), form, sink),
            Unary::Powi(k) => finish(Apply(g, move |x: f64| x.powi(k)), form, sink),
            Unary::Powf(q) => finish(Apply(g, move |x: f64| x.powf(q)), form, sink),
            Unary::Func(Func::Sin) => finish(Apply(g, f64::sin), form, sink),
            Unary::Func(Func::Cos) => finish(Apply(g, f64::cos), form, sink),
            Unary::Func(Func::Ln) => finish(Apply(g, f64::ln), form, sink),
            Unary::Func(Func::Exp) => finish(Apply(g, f64::exp), form, sink),
            Unary::Func(Func::Sinh) => finish(Apply(g, f64::sinh), form, sink),
            Unary::Func(Func::Cosh) => finish(Apply(g, f64::cosh), form, sink),
            Unary::Func(Func::Acos) => finish(Apply(g, f64::acos), form, sink),
            Unary::Func(Func::Acosh) => finish(Apply(g, f64::acosh), form, sink),
        })
    }
}

/// One output: a constant, or a closure.
enum Out {
    K(f64),
    F(Code),
}

/// All outputs at once: what the registry's glue calls.
type Source = Box<dyn InputSource + Send>;

/// The source of `outs`. Where no subexpression is shared, there are at most
/// four outputs and at most one of them is not a constant (a law and zeros,
/// the usual case), the constants are copied from a template and the other
/// is compiled into the writer itself: one call, no test per output.
fn source(outs: Vec<Val>, slots: Vec<Code>) -> Source {
    let live = outs.iter().filter(|o| o.konst().is_none()).count();
    if live > 1 || outs.len() > 4 || !slots.is_empty() {
        let outs: Vec<Out> = outs
            .into_iter()
            .map(|v| match v.ready() {
                Ready::Const(c) => Out::K(c),
                v => Out::F(code(v)),
            })
            .collect();
        return Box::new(Shared {
            scratch: slots.iter().map(|_| Cell::new(0.0)).collect(),
            slots,
            outs,
        });
    }
    let mut sink = ToWriter {
        tmpl: [0.0; 4],
        n: outs.len(),
        at: usize::MAX,
    };
    let mut call = None;
    for (i, o) in outs.into_iter().enumerate() {
        match o.konst() {
            Some(c) => sink.tmpl[i] = c,
            None => {
                sink.at = i;
                call = Some(o);
            }
        }
    }
    match call {
        Some(Val::Pending(op, x, form)) => op.compile(*x, form, sink),
        Some(Val::Ready(r)) => with_get!(r, |g| sink.take(g)),
        None => sink.take(K(0.0)),
    }
}

/// Any outputs, with the shared subexpressions computed first.
struct Shared {
    /// The shared subexpressions, in an order in which each reads only
    /// slots before its own.
    slots: Vec<Code>,
    /// Their values during a call. Cells because [`InputSource::eval`]
    /// takes `&self` (a tape belongs to one run and is never shared between
    /// threads), and a cell, unlike a `RefCell`, costs nothing to use.
    scratch: Vec<Cell<f64>>,
    outs: Vec<Out>,
}

impl InputSource for Shared {
    fn eval(&self, nu: f64, out: &mut [f64]) {
        let s = self.scratch.as_slice();
        for (cell, f) in s.iter().zip(&self.slots) {
            cell.set(f(nu, s));
        }
        for (o, v) in out.iter_mut().zip(&self.outs) {
            *o = match v {
                Out::K(c) => *c,
                Out::F(f) => f(nu, s),
            };
        }
    }
}

/// The writer of [`ToWriter`] into a buffer shorter than the outputs: what fits, as a longer
/// one keeps its tail.
#[cold]
#[inline(never)]
fn short(tmpl: &[f64], call: Option<(usize, Eval<'_>)>, nu: f64, s: &Scratch, out: &mut [f64]) {
    for (i, (o, c)) in out.iter_mut().zip(tmpl).enumerate() {
        *o = match call {
            Some((j, f)) if j == i => f(nu, s),
            _ => *c,
        };
    }
}

/// Compiled input expressions of one independent variable.
pub struct Tape {
    /// Writes one value per compiled expression, in order.
    source: Source,
    /// How many.
    outputs: usize,
    /// The shared subexpressions.
    shared: usize,
    /// The arithmetic operations and function calls of one evaluation.
    ops: usize,
}

impl std::fmt::Debug for Tape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tape")
            .field("outputs", &self.outputs)
            .field("shared", &self.shared)
            .field("ops", &self.ops)
            .finish()
    }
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
    let order = ctx.topological(exprs);
    let mut b = Builder {
        vals: BTreeMap::new(),
        uses: uses(ctx, &order, exprs),
        slots: Vec::new(),
        ops: 0,
    };
    for &id in &order {
        let v = b.node(ctx, id, indep, params)?;
        b.settle(id, v);
    }
    let outs: Vec<Val> = exprs.iter().map(|&e| b.take(e)).collect();
    Ok(Tape {
        outputs: exprs.len(),
        shared: b.slots.len(),
        source: source(outs, b.slots),
        ops: b.ops,
    })
}

/// Checks that every symbol of `e` has a value, as [`compile`] does but
/// without building anything, so that a caller can name the place of the one
/// expression that fails.
pub fn check(ctx: &Ctx, e: Id, indep: Id, params: &BTreeMap<String, f64>) -> Result<(), TapeError> {
    for id in ctx.topological(&[e]) {
        let bound = match ctx.node(id) {
            _ if id == indep => true,
            Node::Param(n) => {
                let name = ctx.name_str(*n);
                name == "π" || params.contains_key(name)
            }
            Node::Var(_) | Node::Coord { .. } | Node::Apply { .. } => false,
            _ => true,
        };
        if !bound {
            return Err(unbound(ctx, id, indep));
        }
    }
    Ok(())
}

/// The error for the symbol `id`, which has no value.
fn unbound(ctx: &Ctx, id: Id, indep: Id) -> TapeError {
    TapeError::Unbound(
        tethys_derive::text(ctx, id),
        tethys_derive::text(ctx, indep),
    )
}

/// How many times each node is read: by its parents and as an output.
fn uses(ctx: &Ctx, order: &[Id], exprs: &[Id]) -> BTreeMap<Id, usize> {
    let mut n = BTreeMap::new();
    for &id in order {
        let kids: &[Id] = match ctx.node(id) {
            Node::Add(xs) | Node::Mul(xs) => xs,
            Node::Pow(b, _) | Node::Fn(_, b) => std::slice::from_ref(b),
            _ => &[],
        };
        for k in kids.iter().chain(exprs.iter().filter(|&&e| e == id)) {
            *n.entry(*k).or_insert(0) += 1;
        }
    }
    n
}

struct Builder {
    /// The compiled value of each node not yet read by its last reader.
    vals: BTreeMap<Id, Val>,
    uses: BTreeMap<Id, usize>,
    slots: Vec<Code>,
    ops: usize,
}

impl Builder {
    /// Records a node's value; a closure that more than one reader needs
    /// becomes a slot, computed once per call.
    fn settle(&mut self, id: Id, v: Val) {
        let shared = self.uses.get(&id).copied().unwrap_or(0) > 1;
        let v = match v {
            Val::Ready(Ready::Lin(Base::Code(_), _)) | Val::Pending(..) if shared => {
                self.slots.push(code(v.ready()));
                Val::Ready(Ready::Slot(self.slots.len() - 1))
            }
            v => v,
        };
        self.vals.insert(id, v);
    }

    /// The value of `id` for one of its readers: a closure moves to its only
    /// reader, anything else is copied.
    fn take(&mut self, id: Id) -> Val {
        if let Some(Val::Ready(r)) = self.vals.get(&id)
            && let Some(copy) = r.copied()
        {
            return Val::Ready(copy);
        }
        self.vals
            .remove(&id)
            .unwrap_or(Val::Ready(Ready::Const(f64::NAN)))
    }

    fn node(
        &mut self,
        ctx: &Ctx,
        id: Id,
        indep: Id,
        params: &BTreeMap<String, f64>,
    ) -> Result<Val, TapeError> {
        if id == indep {
            return Ok(Val::Ready(Ready::Lin(Base::Nu, Form::Plain)));
        }
        let unbound = || unbound(ctx, id, indep);
        Ok(match ctx.node(id) {
            Node::Num(q) => Val::Ready(Ready::Const(q.to_f64())),
            Node::Param(n) => Val::Ready(Ready::Const(match ctx.name_str(*n) {
                "π" => std::f64::consts::PI,
                name => *params.get(name).ok_or_else(unbound)?,
            })),
            Node::Var(_) | Node::Coord { .. } | Node::Apply { .. } => return Err(unbound()),
            Node::Add(xs) => self.fold(xs, 0.0, Builder::add),
            Node::Mul(xs) => self.fold(xs, 1.0, Builder::mul),
            Node::Pow(base, q) => {
                let op = match q.to_i64().and_then(|k| i32::try_from(k).ok()) {
                    Some(k) => Unary::Powi(k),
                    None => Unary::Powf(q.to_f64()),
                };
                self.unary(*base, op)
            }
            Node::Fn(f, x) => self.unary(*x, Unary::Func(*f)),
        })
    }

    fn unary(&mut self, x: Id, op: Unary) -> Val {
        match self.take(x) {
            Val::Ready(Ready::Const(c)) => Val::Ready(Ready::Const(op.apply(c))),
            v => {
                self.ops += 1;
                Val::Pending(op, Box::new(v.ready()), Form::Plain)
            }
        }
    }

    /// A sum or product, from the engine's starting value `start`, term by
    /// term in the engine's order. Up to four terms nest closures of two
    /// operands; a longer one is one closure that loops, so that the depth
    /// of the calls stays the depth of the expression.
    fn fold(&mut self, xs: &[Id], start: f64, step: fn(&mut Self, Val, Val) -> Val) -> Val {
        let vals: Vec<Val> = xs.iter().map(|&x| self.take(x)).collect();
        let mut acc = start;
        let mut rest = vals.into_iter().peekable();
        while let Some(c) = rest.next_if(|v| v.konst().is_some()) {
            acc = step(self, Val::Ready(Ready::Const(acc)), c)
                .konst()
                .unwrap_or(f64::NAN);
        }
        let rest: Vec<Val> = rest.collect();
        if rest.len() <= 4 {
            let acc = Val::Ready(Ready::Const(acc));
            return rest.into_iter().fold(acc, |acc, v| step(self, acc, v));
        }
        self.ops += rest.len();
        let rest: Vec<Ready> = rest.into_iter().map(Val::ready).collect();
        let sum = start == 0.0;
        let f: Code = Box::new(move |nu, s| {
            let mut acc = acc;
            for v in &rest {
                let x = v.get(nu, s);
                acc = if sum { acc + x } else { acc * x };
            }
            acc
        });
        Val::Ready(Ready::Lin(Base::Code(f), Form::Plain))
    }

    /// `acc + t`, with a constant taken into the form of the other operand
    /// where the rounding is the same.
    fn add(&mut self, acc: Val, t: Val) -> Val {
        match (acc.konst(), t.konst()) {
            (Some(a), Some(b)) => return Val::Ready(Ready::Const(a + b)),
            // 0 + x is x (up to the sign of a zero).
            (Some(0.0), None) => return t,
            _ => {}
        }
        let (c, x) = match (acc.konst(), t.konst()) {
            (Some(c), None) => (c, &t),
            (None, Some(c)) => (c, &acc),
            _ => (f64::NAN, &t),
        };
        let form = match x.form() {
            _ if c.is_nan() => None,
            Some(Form::Plain) => Some(Form::Affine(1.0, c)),
            Some(Form::Scaled(a)) => Some(Form::Affine(a, c)),
            _ => None,
        };
        self.ops += 1;
        match form {
            Some(f) if acc.konst().is_some() => t.reform(f),
            Some(f) => acc.reform(f),
            None => self.binary(acc, t, |x, y| x + y),
        }
    }

    /// `acc · t`, with a constant taken into the form of the other operand
    /// where the rounding is the same.
    fn mul(&mut self, acc: Val, t: Val) -> Val {
        match (acc.konst(), t.konst()) {
            (Some(a), Some(b)) => return Val::Ready(Ready::Const(a * b)),
            // 1 · x is x exactly.
            (Some(1.0), None) => return t,
            _ => {}
        }
        let (c, x) = match (acc.konst(), t.konst()) {
            (Some(c), None) => (c, &t),
            (None, Some(c)) => (c, &acc),
            _ => (f64::NAN, &t),
        };
        let plain = !c.is_nan() && matches!(x.form(), Some(Form::Plain));
        self.ops += 1;
        match () {
            () if plain && acc.konst().is_some() => t.reform(Form::Scaled(c)),
            () if plain => acc.reform(Form::Scaled(c)),
            () => self.binary(acc, t, |x, y| x * y),
        }
    }

    /// `op(a, b)` as a closure compiled for the kinds of both.
    fn binary(
        &mut self,
        a: Val,
        b: Val,
        op: impl Fn(f64, f64) -> f64 + Copy + Send + 'static,
    ) -> Val {
        let (a, b) = (a.ready(), b.ready());
        let f = with_get!(a, |ga| with_get!(b, |gb| binary(ga, gb, op)));
        Val::Ready(Ready::Lin(Base::Code(f), Form::Plain))
    }
}

impl Tape {
    /// The arithmetic operations and function calls of one evaluation, for
    /// reports and tests.
    pub fn len(&self) -> usize {
        self.ops
    }

    /// Whether every output is a constant.
    pub fn is_empty(&self) -> bool {
        self.ops == 0
    }

    /// The outputs at `nu`, written into `out` (one per compiled expression).
    #[inline]
    pub fn eval_into(&self, nu: f64, out: &mut [f64]) {
        self.source.eval(nu, out);
    }

    /// The tape as the registry's glue calls it: passed as this, rather than
    /// as the tape, an evaluation is one dynamic call, not two.
    pub fn source(&self) -> &dyn InputSource {
        &*self.source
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
    use tethys_derive::eval::SplitMix;
    use tethys_derive::{Env, Point, Rational, parse};

    const PARAMS: [(&str, f64); 2] = [("a", 0.3), ("τ", 2.5)];

    fn tape(src: &[&str]) -> (Ctx, Vec<Id>, Tape) {
        let mut ctx = Ctx::new();
        let mut env = Env::new("ν", &[], &[]);
        env.params = PARAMS.iter().map(|(n, _)| (*n).to_owned()).collect();
        env.params.insert("π".into());
        let exprs: Vec<Id> = src
            .iter()
            .map(|s| parse(&mut ctx, &env, s).unwrap())
            .collect();
        let t = compile_all(&mut ctx, &exprs);
        (ctx, exprs, t)
    }

    fn compile_all(ctx: &mut Ctx, exprs: &[Id]) -> Tape {
        let values = PARAMS.iter().map(|(n, v)| ((*n).to_owned(), *v)).collect();
        let nu = ctx.var("ν");
        compile(ctx, exprs, nu, &values).unwrap()
    }

    /// The engine's value of each expression at `nu`.
    fn engine(ctx: &mut Ctx, exprs: &[Id], nu: f64) -> Vec<f64> {
        let mut point = Point::new();
        point.insert(ctx.var("ν"), nu);
        for (n, v) in PARAMS.iter().chain(&[("π", std::f64::consts::PI)]) {
            let id = ctx.param(n);
            point.insert(id, *v);
        }
        exprs
            .iter()
            .map(|&e| ctx.eval(e, &point).unwrap())
            .collect()
    }

    /// The same value, up to the sign of a zero; two NaNs agree.
    fn same(a: f64, b: f64) -> bool {
        a == b || (a.is_nan() && b.is_nan())
    }

    /// Checks `t` against the engine at 39 points, and returns how many
    /// values were finite.
    fn agrees(ctx: &mut Ctx, exprs: &[Id], t: &Tape, what: &dyn Fn(usize) -> String) -> usize {
        let mut out = vec![0.0; exprs.len()];
        let mut finite = 0;
        for k in 1..40 {
            let nu = 0.173 * f64::from(k) - 1.7;
            t.eval_into(nu, &mut out);
            for (i, want) in engine(ctx, exprs, nu).into_iter().enumerate() {
                assert!(
                    same(out[i], want),
                    "{}: {} vs {want} at ν = {nu}",
                    what(i),
                    out[i]
                );
                finite += usize::from(want.is_finite());
            }
        }
        finite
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
            "ν + ν² + ν³ + sin(ν) + cos(ν) + exp(a ν) + 7",
            "arccos(ν/9) arcosh(2 + ν²) ν² τ a",
        ];
        let (mut ctx, exprs, t) = tape(&srcs);
        let finite = agrees(&mut ctx, &exprs, &t, &|i| srcs[i].to_owned());
        assert!(finite > 300, "{finite}");
        // The linear law k/(1 + k ν) is k·ν, 1 + that, its reciprocal and
        // a product: the engine's k·(1 + k ν)⁻¹.
        let (_, _, linear) = tape(&["a/(1 + a ν)"]);
        assert_eq!(linear.len(), 4, "{linear:?}");
        assert_eq!(linear.shared, 0);
        // `a + 2` is folded away entirely.
        let mut out = vec![0.0; srcs.len()];
        t.eval_into(1.0, &mut out);
        assert_eq!(out[3], 2.3);
        let (_, _, constant) = tape(&["a + 2", "π τ"]);
        assert!(constant.is_empty());
    }

    #[test]
    fn a_shared_subexpression_is_computed_once_per_call() {
        let srcs = ["sin(a ν + 1)", "sin(a ν + 1)² + ν", "exp(sin(a ν + 1))"];
        let (mut ctx, exprs, t) = tape(&srcs);
        assert_eq!(t.shared, 1, "{t:?}");
        agrees(&mut ctx, &exprs, &t, &|i| srcs[i].to_owned());
    }

    #[test]
    fn a_coordinate_or_unknown_parameter_has_no_value() {
        let mut ctx = Ctx::new();
        let env = Env::new("ν", &["θ"], &["b", "π"]);
        let e = parse(&mut ctx, &env, "θ + b ν").unwrap();
        let nu = ctx.var("ν");
        let err = compile(&ctx, &[e], nu, &BTreeMap::new()).unwrap_err();
        assert!(err.to_string().starts_with("`"), "{err}");
        assert!(err.to_string().contains("has no value here"), "{err}");
        assert_eq!(check(&ctx, e, nu, &BTreeMap::new()), Err(err));
        let b = [("b".to_owned(), 1.0)].into_iter().collect();
        let err = check(&ctx, e, nu, &b).unwrap_err();
        assert!(err.to_string().starts_with("`θ"), "{err}");
        let e = parse(&mut ctx, &env, "b ν + π").unwrap();
        assert_eq!(check(&ctx, e, nu, &b), Ok(()));
    }

    /// Random expressions over ν, the parameters and numbers, built with the
    /// engine's constructors: sums and products of up to seven terms, powers
    /// with the exponents the engine writes out or not, every elementary
    /// function, and subexpressions reused from a pool so that some are
    /// shared.
    struct Gen {
        rng: SplitMix,
        pool: Vec<Id>,
    }

    impl Gen {
        fn pick(&mut self, n: usize) -> usize {
            (self.rng.next_u64() % n as u64) as usize
        }

        fn expr(&mut self, ctx: &mut Ctx, depth: u32) -> Id {
            if depth == 0 || self.pick(5) == 0 {
                return self.leaf(ctx);
            }
            let e = match self.pick(6) {
                0 | 1 => {
                    let kids: Vec<Id> = (0..2 + self.pick(6))
                        .map(|_| self.expr(ctx, depth - 1))
                        .collect();
                    if self.pick(2) == 0 {
                        ctx.add(&kids)
                    } else {
                        ctx.mul(&kids)
                    }
                }
                2 => {
                    let b = self.expr(ctx, depth - 1);
                    let q = [
                        (-3, 1),
                        (-2, 1),
                        (-1, 1),
                        (2, 1),
                        (3, 1),
                        (5, 1),
                        (1, 2),
                        (-1, 2),
                        (3, 2),
                        (1, 3),
                    ][self.pick(10)];
                    ctx.pow(b, Rational::new(q.0, q.1).expect("a fraction"))
                        .unwrap_or(b)
                }
                3 => {
                    let x = self.expr(ctx, depth - 1);
                    let f = Func::ALL[self.pick(Func::ALL.len())];
                    ctx.func(f, x).unwrap_or(x)
                }
                4 if !self.pool.is_empty() => {
                    let i = self.pick(self.pool.len());
                    self.pool[i]
                }
                _ => {
                    let (a, b) = (self.expr(ctx, depth - 1), self.expr(ctx, depth - 1));
                    ctx.sub(a, b)
                }
            };
            self.pool.push(e);
            e
        }

        fn leaf(&mut self, ctx: &mut Ctx) -> Id {
            match self.pick(6) {
                0 | 1 => ctx.var("ν"),
                2 => ctx.param(PARAMS[self.pick(2)].0),
                3 => ctx.param("π"),
                _ => {
                    let n = self.pick(19) as i64 - 9;
                    let d = 1 + self.pick(4) as i64;
                    ctx.frac(n, d).unwrap_or_else(|_| ctx.int(1))
                }
            }
        }
    }

    #[test]
    fn generated_inputs_evaluate_exactly_as_the_engine() {
        let (mut finite, mut shared) = (0, 0);
        for seed in 0..300u64 {
            let mut ctx = Ctx::new();
            let mut g = Gen {
                rng: SplitMix(seed),
                pool: Vec::new(),
            };
            let exprs: Vec<Id> = (0..3).map(|_| g.expr(&mut ctx, 4)).collect();
            let t = compile_all(&mut ctx, &exprs);
            shared += usize::from(t.shared > 0);
            let texts: Vec<String> = exprs
                .iter()
                .map(|&e| tethys_derive::text(&ctx, e))
                .collect();
            finite += agrees(&mut ctx, &exprs, &t, &|i| {
                format!("seed {seed}: {}", texts[i])
            });
        }
        // The generator reaches what it is meant to: finite values and
        // shared subexpressions.
        assert!(finite > 10_000, "{finite}");
        assert!(shared > 30, "{shared}");
    }
}
