//! A compiled form of expressions for evaluation at many points: the shared
//! nodes of the expressions as one flat instruction list, children before
//! parents, over a value buffer that is reused from point to point. The
//! numeric probe of every proof evaluates both sides at up to 200 points;
//! walking the tree with a memo table per point cost far more than the
//! arithmetic.

use crate::error::{Error, Result};
use crate::expr::{Ctx, Func, Id, Node};

/// One instruction: its operands are earlier slots of the value buffer.
#[derive(Clone, Debug)]
enum Op {
    Const(f64),
    /// The value of input `k`.
    Input(usize),
    /// The sum of the slots `args[lo..hi]`.
    Add(u32, u32),
    /// The product of the slots `args[lo..hi]`.
    Mul(u32, u32),
    Powi(u32, i32),
    Powf(u32, f64),
    Fn(Func, u32),
}

/// Expressions compiled over a fixed list of inputs.
///
/// Invariant: every operand of instruction `i` is a slot `< i`, so one pass in
/// order evaluates everything; the outputs are slots.
#[derive(Clone, Debug)]
pub struct Tape {
    ops: Vec<Op>,
    args: Vec<u32>,
    outputs: Vec<u32>,
}

impl Ctx {
    /// Compiles `roots` over `inputs`, the symbols and opaque applications
    /// whose values each evaluation supplies, in that order. A symbol that
    /// `roots` use and `inputs` does not list is an [`Error::Unbound`].
    pub fn tape(&self, roots: &[Id], inputs: &[Id]) -> Result<Tape> {
        let mut slot = Slots::new(self);
        let mut t = Tape {
            ops: Vec::new(),
            args: Vec::new(),
            outputs: Vec::with_capacity(roots.len()),
        };
        for (k, &x) in inputs.iter().enumerate() {
            slot.set(x, t.ops.len() as u32);
            t.ops.push(Op::Input(k));
        }
        for &r in roots {
            let s = self.compile(r, &mut slot, &mut t, None)?;
            t.outputs.push(s);
        }
        Ok(t)
    }

    /// Compiles `roots` over their free atoms, each made an input the first
    /// time it is met; the atoms are returned in input order.
    pub fn tape_over_atoms(&self, roots: &[Id]) -> Result<(Tape, Vec<Id>)> {
        let mut slot = Slots::new(self);
        self.tape_with(roots, &mut slot)
    }

    /// [`Ctx::tape_over_atoms`] of the expressions with their definitions
    /// expanded, without expanding them: each application of a function
    /// with a body is computed through its expansion, which is expanded
    /// once per context (`Ctx::expanded`) where the expressions, most of
    /// them new, would each be expanded whole. The tape computes a
    /// definition's value once and uses it where the application occurs,
    /// as the application's node is shared.
    pub(crate) fn tape_through_definitions(&mut self, roots: &[Id]) -> Result<(Tape, Vec<Id>)> {
        loop {
            let mut slot = Slots::new(self);
            slot.through = true;
            let out = self.tape_with(roots, &mut slot)?;
            if slot.missing.is_empty() {
                return Ok(out);
            }
            // An application met for the first time in this context is
            // expanded, and the tape compiled again with its expansion.
            for a in slot.missing {
                self.expand_definitions(a)?;
            }
        }
    }

    fn tape_with(&self, roots: &[Id], slot: &mut Slots) -> Result<(Tape, Vec<Id>)> {
        let mut t = Tape {
            ops: Vec::new(),
            args: Vec::new(),
            outputs: Vec::with_capacity(roots.len()),
        };
        let mut atoms = Vec::new();
        for &r in roots {
            let s = self.compile(r, slot, &mut t, Some(&mut atoms))?;
            t.outputs.push(s);
        }
        Ok((t, atoms))
    }

    /// Appends the instructions of `root` not yet on the tape, depth first
    /// with an explicit stack, so that deep expressions stay off the call
    /// stack. With `atoms`, a symbol not yet on the tape becomes the next
    /// input and is listed there; without, it is unbound.
    fn compile(
        &self,
        root: Id,
        slot: &mut Slots,
        t: &mut Tape,
        mut atoms: Option<&mut Vec<Id>>,
    ) -> Result<u32> {
        let mut stack = vec![(root, false)];
        while let Some((id, ready)) = stack.pop() {
            if slot.get(id).is_some() {
                continue;
            }
            let alias = self.computed_as(id, slot);
            if !ready {
                if let Some(to) = alias {
                    stack.push((id, true));
                    stack.push((to, false));
                    continue;
                }
                // A node with operands is met again once they are compiled;
                // a leaf (a number or an atom) is compiled now, as it was
                // when it was met again at once.
                let pending = |c: &Id| slot.get(*c).is_none();
                match self.node(id) {
                    Node::Add(xs) | Node::Mul(xs) => {
                        stack.push((id, true));
                        stack.extend(xs.iter().filter(|c| pending(c)).map(|&c| (c, false)));
                        continue;
                    }
                    Node::Pow(b, _) | Node::Fn(_, b) => {
                        stack.push((id, true));
                        if pending(b) {
                            stack.push((*b, false));
                        }
                        continue;
                    }
                    _ => {}
                }
            }
            if let Some(to) = alias {
                let s = slot.at(to);
                slot.set(id, s);
                continue;
            }
            let op = match atoms.as_deref_mut() {
                Some(list) if is_atom(self.node(id)) => {
                    list.push(id);
                    Op::Input(list.len() - 1)
                }
                _ => self.instruction(id, slot, &mut t.args)?,
            };
            slot.set(id, t.ops.len() as u32);
            t.ops.push(op);
        }
        Ok(slot.at(root))
    }

    /// The expansion that node `id` is computed as, when `slot` compiles
    /// through definitions and `id` applies a function with a body; an
    /// application not yet expanded is listed as missing.
    fn computed_as(&self, id: Id, slot: &mut Slots) -> Option<Id> {
        if !slot.through {
            return None;
        }
        let Node::Apply { f, .. } = self.node(id) else {
            return None;
        };
        self.def(*f).body?;
        let x = self.expanded.get(&id).copied();
        if x.is_none() {
            slot.missing.push(id);
        }
        x
    }

    fn instruction(&self, id: Id, slot: &Slots, args: &mut Vec<u32>) -> Result<Op> {
        let mut range = |xs: &[Id]| {
            let lo = args.len() as u32;
            args.extend(xs.iter().map(|&x| slot.at(x)));
            (lo, args.len() as u32)
        };
        Ok(match self.node(id) {
            Node::Num(q) => Op::Const(q.to_f64()),
            Node::Param(_) | Node::Var(_) | Node::Coord { .. } | Node::Apply { .. } => {
                return Err(Error::Unbound {
                    name: crate::print::text(self, id),
                });
            }
            Node::Add(xs) => {
                let (lo, hi) = range(xs);
                Op::Add(lo, hi)
            }
            Node::Mul(xs) => {
                let (lo, hi) = range(xs);
                Op::Mul(lo, hi)
            }
            Node::Pow(b, k) => match k.to_i64().and_then(|k| i32::try_from(k).ok()) {
                Some(k) => Op::Powi(slot.at(*b), k),
                None => Op::Powf(slot.at(*b), k.to_f64()),
            },
            Node::Fn(f, x) => Op::Fn(*f, slot.at(*x)),
        })
    }
}

/// The tape slot of each node compiled so far, indexed by the node's
/// [`Id`]: an array as long as the context, where a hash map cost a lookup
/// per edge of the expression, and most of a compilation.
struct Slots {
    slots: Vec<u32>,
    /// Whether applications of functions with a body are computed through
    /// their expansions ([`Ctx::tape_through_definitions`]).
    through: bool,
    /// The applications met whose expansion the context does not hold yet.
    missing: Vec<Id>,
}

impl Slots {
    /// No slot for any node of `ctx`.
    fn new(ctx: &Ctx) -> Self {
        Slots {
            slots: vec![u32::MAX; ctx.len()],
            through: false,
            missing: Vec::new(),
        }
    }

    /// The slot of `id`, if it has one.
    fn get(&self, id: Id) -> Option<u32> {
        Some(self.slots[id.index()]).filter(|&s| s != u32::MAX)
    }

    /// The slot of `id`, which has one: every operand is compiled before
    /// the instruction that reads it.
    fn at(&self, id: Id) -> u32 {
        self.slots[id.index()]
    }

    fn set(&mut self, id: Id, slot: u32) {
        self.slots[id.index()] = slot;
    }
}

/// `x^k` as [`f64::powi`] computes it, by the square-and-multiply of the
/// runtime's `__powidf2` (the same multiplications in the same order, and
/// one division for a negative `k`, so the same bits; a test compares the
/// two), but inline: most powers on a tape are squares and inverses, a
/// multiplication or a division each, where the call to the runtime cost
/// several times the arithmetic.
#[inline]
pub(crate) fn powi(x: f64, k: i32) -> f64 {
    let (mut a, mut n, mut r) = (x, k.unsigned_abs(), 1.0);
    loop {
        if n & 1 == 1 {
            r *= a;
        }
        n >>= 1;
        if n == 0 {
            break;
        }
        a *= a;
    }
    if k < 0 { 1.0 / r } else { r }
}

/// [`powi`] at every lane, the steps of the square-and-multiply taken for
/// all lanes at once, as they are the same steps at each.
#[inline]
fn powi_lanes(x: [f64; LANES], k: i32) -> [f64; LANES] {
    let (mut a, mut n, mut r) = (x, k.unsigned_abs(), [1.0; LANES]);
    loop {
        if n & 1 == 1 {
            for (r, a) in r.iter_mut().zip(&a) {
                *r *= a;
            }
        }
        n >>= 1;
        if n == 0 {
            break;
        }
        for x in &mut a {
            *x *= *x;
        }
    }
    if k < 0 { r.map(|r| 1.0 / r) } else { r }
}

/// Whether a node is a symbol or an opaque application: a value the tape
/// takes as an input.
fn is_atom(n: &Node) -> bool {
    matches!(
        n,
        Node::Param(_) | Node::Var(_) | Node::Coord { .. } | Node::Apply { .. }
    )
}

impl Tape {
    /// Evaluates every output at `inputs` (in the order the tape was compiled
    /// with) into `out`, using `buf` as the value buffer. The arithmetic is
    /// the same, operation for operation, as [`Ctx::eval`]'s.
    pub fn eval(&self, inputs: &[f64], buf: &mut Vec<f64>, out: &mut Vec<f64>) {
        buf.clear();
        buf.reserve(self.ops.len());
        for op in &self.ops {
            let v = match *op {
                Op::Const(c) => c,
                Op::Input(k) => inputs[k],
                Op::Add(lo, hi) => {
                    let mut s = 0.0;
                    for &a in &self.args[lo as usize..hi as usize] {
                        s += buf[a as usize];
                    }
                    s
                }
                Op::Mul(lo, hi) => {
                    let mut s = 1.0;
                    for &a in &self.args[lo as usize..hi as usize] {
                        s *= buf[a as usize];
                    }
                    s
                }
                Op::Powi(b, k) => powi(buf[b as usize], k),
                Op::Powf(b, k) => buf[b as usize].powf(k),
                Op::Fn(f, x) => f.apply(buf[x as usize]),
            };
            buf.push(v);
        }
        out.clear();
        out.extend(self.outputs.iter().map(|&s| buf[s as usize]));
    }
}

/// How many points [`Tape::eval_lanes`] evaluates in one pass.
pub const LANES: usize = 8;

impl Tape {
    /// Evaluates every output at [`LANES`] points at once: `inputs[k]` holds
    /// input `k` at each point, and `out` receives each output at each
    /// point. Each point sees exactly the operations of [`Tape::eval`], in
    /// the same order, so the values are the same to the bit; one pass over
    /// the instructions serves all the points, and the sums and products
    /// run lane by lane.
    pub fn eval_lanes(
        &self,
        inputs: &[[f64; LANES]],
        buf: &mut Vec<[f64; LANES]>,
        out: &mut Vec<[f64; LANES]>,
    ) {
        buf.clear();
        buf.reserve(self.ops.len());
        for op in &self.ops {
            let v = match *op {
                Op::Const(c) => [c; LANES],
                Op::Input(k) => inputs[k],
                Op::Add(lo, hi) => {
                    let mut s = [0.0; LANES];
                    for &a in &self.args[lo as usize..hi as usize] {
                        let x = &buf[a as usize];
                        for l in 0..LANES {
                            s[l] += x[l];
                        }
                    }
                    s
                }
                Op::Mul(lo, hi) => {
                    let mut s = [1.0; LANES];
                    for &a in &self.args[lo as usize..hi as usize] {
                        let x = &buf[a as usize];
                        for l in 0..LANES {
                            s[l] *= x[l];
                        }
                    }
                    s
                }
                Op::Powi(b, k) => powi_lanes(buf[b as usize], k),
                Op::Powf(b, k) => buf[b as usize].map(|x| x.powf(k)),
                Op::Fn(f, x) => buf[x as usize].map(|x| f.apply(x)),
            };
            buf.push(v);
        }
        out.clear();
        out.extend(self.outputs.iter().map(|&s| buf[s as usize]));
    }
}

impl Tape {
    /// The value of every output at `inputs` and a first-order bound on its
    /// absolute rounding error, by the rules of [`Ctx::error_bound`]
    /// (operation for operation the same arithmetic, so the same numbers),
    /// into `out`; `buf` and `parts` are reused scratch space.
    pub(crate) fn bounds(
        &self,
        inputs: &[f64],
        buf: &mut Vec<(f64, f64)>,
        parts: &mut Vec<(f64, f64)>,
        out: &mut Vec<(f64, f64)>,
    ) {
        use crate::sound::{U, fn_bound, power_bound, product_bound};
        buf.clear();
        buf.reserve(self.ops.len());
        for op in &self.ops {
            let r = match *op {
                Op::Const(c) => (c, U * c.abs()),
                Op::Input(k) => (inputs[k], 0.0),
                Op::Add(lo, hi) => {
                    let args = &self.args[lo as usize..hi as usize];
                    let (mut v, mut err, mut abs) = (0.0, 0.0, 0.0);
                    for &a in args {
                        let (va, ea) = buf[a as usize];
                        v += va;
                        err += ea;
                        abs += va.abs();
                    }
                    (v, err + U * abs * args.len() as f64)
                }
                Op::Mul(lo, hi) => {
                    parts.clear();
                    parts.extend(
                        self.args[lo as usize..hi as usize]
                            .iter()
                            .map(|&a| buf[a as usize]),
                    );
                    product_bound(parts)
                }
                Op::Powi(b, k) => power_bound(buf[b as usize], f64::from(k), Some(k)),
                Op::Powf(b, k) => power_bound(buf[b as usize], k, None),
                Op::Fn(f, x) => {
                    let (vx, ex) = buf[x as usize];
                    fn_bound(f, vx, ex)
                }
            };
            buf.push(r);
        }
        out.clear();
        out.extend(self.outputs.iter().map(|&s| buf[s as usize]));
    }
}

#[cfg(test)]
mod tests {
    use crate::generate::{Gen, Scope, unit_point};
    use crate::{Ctx, Env, parse};

    /// A square's error-bound slope, `2 |b|` ([`crate::sound::power_bound`]),
    /// is what the general `|k| |b|^(k − 1)` gives by `powf`, to the bit:
    /// `powf(x, 1)` is `x`, over magnitudes from subnormal to infinite.
    #[test]
    fn a_square_slope_is_the_powf_slope() {
        let mut rng = crate::eval::SplitMix(11);
        let mut xs = vec![
            0.0,
            1e-310,
            1e300,
            f64::INFINITY,
            f64::MIN_POSITIVE,
            f64::MAX,
        ];
        xs.extend(
            (0..4000).map(|_| rng.next_f64() * 10f64.powi((rng.next_u64() % 600) as i32 - 300)),
        );
        for x in xs {
            let general = 2.0f64 * x.powf(2.0 - 1.0);
            assert_eq!((2.0 * x).to_bits(), general.to_bits(), "{x:e}");
        }
    }

    /// The inline power is `f64::powi` to the bit, over values of every
    /// kind (subnormal, huge, negative, infinite, NaN) and exponents from
    /// the usual small ones to the extremes of `i32`.
    #[test]
    fn inline_powi_is_powi_to_the_bit() {
        let mut rng = crate::eval::SplitMix(7);
        let mut xs = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            3.0,
            1e-310,
            -1e300,
            f64::INFINITY,
        ];
        xs.extend([f64::NEG_INFINITY, f64::NAN, f64::MIN_POSITIVE, f64::MAX]);
        xs.extend((0..200).map(|_| (rng.next_f64() - 0.5) * 4.0));
        let mut ks: Vec<i32> = (-70..=70).collect();
        ks.extend([i32::MIN, i32::MIN + 1, i32::MAX, 1 << 20, -(1 << 20) - 3]);
        for &x in &xs {
            for &k in &ks {
                let (want, got) = (x.powi(k), super::powi(x, k));
                assert!(
                    want.to_bits() == got.to_bits() || (want.is_nan() && got.is_nan()),
                    "{x:e}^{k}: powi {want:e}, inline {got:e}"
                );
            }
        }
    }

    /// The tape gives the tree walk's value, to the bit, on generated
    /// expressions: the same operations in the same order.
    #[test]
    fn tape_agrees_with_eval_on_generated_expressions() {
        let mut compared = 0;
        for seed in 0..400 {
            let mut ctx = Ctx::new();
            let scope = Scope::new(&mut ctx);
            let e = Gen::new(seed, 4).expr(&mut ctx, &scope);
            let Ok(e) = ctx.expand_definitions(e) else {
                continue;
            };
            let point = unit_point(&ctx, e);
            let Ok(want) = ctx.eval(e, &point) else {
                continue;
            };
            let atoms: Vec<_> = point.keys().copied().collect();
            let values: Vec<f64> = point.values().copied().collect();
            let tape = ctx.tape(&[e, e], &atoms).unwrap();
            let (mut buf, mut out) = (Vec::new(), Vec::new());
            tape.eval(&values, &mut buf, &mut out);
            assert!(
                out[0].to_bits() == want.to_bits() || (out[0].is_nan() && want.is_nan()),
                "seed {seed}: tape {} against eval {want}",
                out[0]
            );
            assert_eq!(out[0].to_bits(), out[1].to_bits());
            compared += 1;
        }
        assert!(compared > 300, "only {compared} expressions evaluated");
    }

    /// A tape through definitions computes the expression with its
    /// definitions expanded: over the same atoms, to rounding.
    #[test]
    fn a_tape_through_definitions_computes_the_expansion() {
        let mut ctx = Ctx::new();
        let env = Env::new("t", &["x", "y"], &["a", "u", "v"]);
        let body = parse(&mut ctx, &env, "a u^2 + cos(v)").unwrap();
        let f = ctx.declare("F", &["u", "v"], Some(body));
        let (x, y) = (
            parse(&mut ctx, &env, "x").unwrap(),
            parse(&mut ctx, &env, "y").unwrap(),
        );
        let fx = ctx.apply(f, &[x, y]);
        let fxy = ctx.apply_partial(f, &[0], &[x, y]);
        let e = parse(&mut ctx, &env, "1/(2 + x y)").unwrap();
        let e = ctx.mul(&[e, fx, fx, fxy]);
        let (tape, mut atoms) = ctx.tape_through_definitions(&[e]).unwrap();
        let expanded = ctx.expand_definitions(e).unwrap();
        let (want_tape, mut want_atoms) = ctx.tape_over_atoms(&[expanded]).unwrap();
        let point = |atoms: &[crate::Id], ctx: &Ctx| -> Vec<f64> {
            atoms
                .iter()
                .map(|&a| 0.5 + crate::print::text(ctx, a).len() as f64 / 7.0)
                .collect()
        };
        let (mut buf, mut out, mut want) = (Vec::new(), Vec::new(), Vec::new());
        tape.eval(&point(&atoms, &ctx), &mut buf, &mut out);
        want_tape.eval(&point(&want_atoms, &ctx), &mut buf, &mut want);
        assert!(
            (out[0] - want[0]).abs() <= 1e-12 * want[0].abs(),
            "{out:?} {want:?}"
        );
        atoms.sort();
        want_atoms.sort();
        assert_eq!(atoms, want_atoms);
    }

    /// The lanes give the single-point evaluation's values, to the bit.
    #[test]
    fn lanes_agree_with_single_points() {
        let mut ctx = Ctx::new();
        let env = Env::new("t", &["x", "y"], &["a"]);
        // Powers from -5 to 7, which the lanes take by one square-and-multiply.
        let text = "a sin(x)^3/(1 + y^2) - x^(1/3) exp(-y) + 2 + y^7/(a + x)^5";
        let e = parse(&mut ctx, &env, text).unwrap();
        let atoms: Vec<_> = ["a", "x", "y"]
            .iter()
            .map(|s| parse(&mut ctx, &env, s).unwrap())
            .collect();
        let tape = ctx.tape(&[e], &atoms).unwrap();
        let mut lanes = vec![[0.0; super::LANES]; atoms.len()];
        for (k, lane) in lanes.iter_mut().enumerate() {
            for (l, v) in lane.iter_mut().enumerate() {
                *v = 0.1 + 0.37 * (k as f64) + 0.173 * (l as f64);
            }
        }
        let (mut lbuf, mut lout) = (Vec::new(), Vec::new());
        tape.eval_lanes(&lanes, &mut lbuf, &mut lout);
        let (mut buf, mut out) = (Vec::new(), Vec::new());
        for l in 0..super::LANES {
            let point: Vec<f64> = lanes.iter().map(|lane| lane[l]).collect();
            tape.eval(&point, &mut buf, &mut out);
            assert_eq!(out[0].to_bits(), lout[0][l].to_bits(), "lane {l}");
        }
    }

    #[test]
    fn a_symbol_without_an_input_is_unbound() {
        let mut ctx = Ctx::new();
        let env = Env::new("t", &["x"], &["a"]);
        let e = parse(&mut ctx, &env, "a sin(x) + 1").unwrap();
        let x = parse(&mut ctx, &env, "x").unwrap();
        let err = ctx.tape(&[e], &[x]).unwrap_err();
        assert!(err.to_string().contains('a'), "{err}");
    }

    #[test]
    fn one_tape_evaluates_at_many_points() {
        let mut ctx = Ctx::new();
        let env = Env::new("t", &["x"], &[]);
        let e = parse(&mut ctx, &env, "x^2 + 3 x").unwrap();
        let x = parse(&mut ctx, &env, "x").unwrap();
        let tape = ctx.tape(&[e], &[x]).unwrap();
        let (mut buf, mut out) = (Vec::new(), Vec::new());
        for v in [0.0, 1.0, -2.5] {
            tape.eval(&[v], &mut buf, &mut out);
            assert_eq!(out, [v * v + 3.0 * v]);
        }
    }
}
