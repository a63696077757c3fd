//! Interned expressions: the [`Ctx`] arena, the [`Node`] language and its
//! canonicalising constructors.
//!
//! Invariants:
//! - every node is stored once, so two [`Id`]s are equal exactly when the
//!   expressions are structurally equal, and comparing them is O(1);
//! - the children of `Add` and `Mul` are flattened, have their like terms and
//!   powers collected, numbers folded, and are sorted by [`Ctx::cmp`], a
//!   structural order that looks at names and numbers, never at `Id`s, hash
//!   seeds or insertion order. The same expression therefore prints the same
//!   way on every run and machine.

use crate::error::{Error, Result};
use crate::number::Rational;
use rustc_hash::FxHashMap as HashMap;

/// How many times [`Ctx::mul`] collects powers that fell apart into new
/// bases; in practice two or three passes reach the fixed point.
const MUL_PASSES: u8 = 16;
use smallvec::SmallVec;
use std::cmp::Ordering;
use std::hash::{Hash, Hasher};

/// How many bits of a [`Ctx::sig`] tell leaves apart; the two above them
/// are [`SIG_MOVING`] and [`SIG_APPLY`].
const LEAF_BITS: u32 = 62;

/// The signature bit of a node that may contain a variable or coordinate:
/// without it, a total derivative is zero.
pub(crate) const SIG_MOVING: u64 = 1 << 62;

/// The signature bit of a node that may contain a function application:
/// without it, there is no definition to expand.
pub(crate) const SIG_APPLY: u64 = 1 << 63;

/// A handle to an interned node.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Id(u32);

impl Id {
    /// The index of this node in its context.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// An interned name.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct Name(u32);

/// A handle to a declared function (a named definition such as `A(S, L)`).
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct FnRef(u32);

/// The elementary functions.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum Func {
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Natural logarithm.
    Ln,
    /// Exponential.
    Exp,
    /// Hyperbolic sine.
    Sinh,
    /// Hyperbolic cosine.
    Cosh,
    /// Inverse cosine.
    Acos,
    /// Inverse hyperbolic cosine.
    Acosh,
}

impl Func {
    /// The function's value at `x` in `f64`.
    #[inline]
    pub fn apply(self, x: f64) -> f64 {
        match self {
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

    /// All functions, for parsers.
    pub const ALL: [Func; 8] = [
        Func::Sin,
        Func::Cos,
        Func::Ln,
        Func::Exp,
        Func::Sinh,
        Func::Cosh,
        Func::Acos,
        Func::Acosh,
    ];

    /// The name in the text notation.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Ln => "ln",
            Func::Exp => "exp",
            Func::Sinh => "sinh",
            Func::Cosh => "cosh",
            Func::Acos => "arccos",
            Func::Acosh => "arcosh",
        }
    }
}

/// One node of the expression language.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// An exact rational number.
    Num(Rational),
    /// A constant parameter (m, ρ, f, h, e, …).
    Param(Name),
    /// An independent variable (t, ν).
    Var(Name),
    /// The `order`-th derivative of coordinate `name` with respect to the
    /// independent variable `wrt`.
    Coord {
        /// The coordinate.
        name: Name,
        /// How many times it is differentiated.
        order: u8,
        /// The independent variable it is a function of.
        wrt: Name,
    },
    /// A sum of at least two terms.
    Add(Box<[Id]>),
    /// A product of at least two factors; a numeric coefficient comes first.
    Mul(Box<[Id]>),
    /// A power with a rational exponent other than 0 and 1.
    Pow(Id, Rational),
    /// An elementary function.
    Fn(Func, Id),
    /// A declared function applied to arguments, differentiated by the
    /// (sorted) argument indices in `partials`.
    Apply {
        /// The function.
        f: FnRef,
        /// Partial derivatives taken, as sorted argument indices.
        partials: Box<[u8]>,
        /// The arguments.
        args: Box<[Id]>,
    },
}

/// A declared function: a name, its formal parameters and, optionally, the
/// body it expands to.
#[derive(Clone, Debug)]
pub struct FuncDef {
    /// Its name as printed (`A`, `σ`, `G̃`).
    pub name: String,
    /// Formal parameter names, used when printing partial derivatives.
    pub params: Vec<String>,
    /// The body, written in the formal parameters as `Param` symbols. `None`
    /// for an opaque function whose value is supplied from outside.
    pub body: Option<Id>,
}

/// The arena that owns and interns every expression.
#[derive(Clone, Debug, Default)]
pub struct Ctx {
    nodes: Vec<Node>,
    /// The signature of each node ([`Ctx::sig`]), beside `nodes`.
    sigs: Vec<u64>,
    /// The node of each hash ([`node_hash`]): the node itself is stored once,
    /// in `nodes`, and a sum or product is looked up from its children's
    /// slice, so that finding an existing node allocates nothing.
    map: HashMap<u64, Id>,
    /// The nodes whose hash another node already had: rare, and looked up
    /// by the node itself.
    collided: HashMap<Node, Id>,
    names: Vec<String>,
    /// The first eight bytes of each name, big-endian and padded with
    /// zeros ([`name_key`]): names compare as these keys do unless the keys
    /// are equal, so the structural order rarely reads the strings.
    name_keys: Vec<u64>,
    name_map: HashMap<String, Name>,
    funcs: Vec<FuncDef>,
    func_map: HashMap<String, FnRef>,
    /// Every expression [`Ctx::expand_definitions`] has expanded, with its
    /// expansion: the units check and the rounding-error comparison reach
    /// each application of a definition through its expansion here, and
    /// results share most of their nodes.
    /// Invariant: valid for the current function bodies; `declare` clears it.
    pub(crate) expanded: HashMap<Id, Id>,
    /// Every presentation made ([`Ctx::present`], [`Ctx::collected`]),
    /// keyed by the expression and whether trigonometric products were
    /// contracted: snapshots and the report present the same items, and
    /// each presentation carries a proof. Invariant: like `expanded`.
    pub(crate) presented: HashMap<(Id, bool), crate::present::Presentation>,
    /// Every expression [`Ctx::simplify`] has simplified, with its result:
    /// a model's steps and the code emitted from them simplify some
    /// expressions more than once. The result depends on the function
    /// bodies through the rounding-error comparison, which expands them.
    /// Invariant: like `expanded`.
    pub(crate) simplified: HashMap<Id, Id>,
    /// The key of each atom that the rounding-error comparison has drawn
    /// values for (the hash of its printed form, `Ctx::atom_key`), which
    /// would otherwise be printed again for every form it compiles.
    /// Invariant: like `expanded`, since a partial derivative of an
    /// application prints its function's parameter names.
    pub(crate) atom_keys: HashMap<Id, u64>,
    /// The partial derivatives taken so far, by the symbol they are taken
    /// by, each the memo of [`Ctx::diff`]'s walk: a derivation takes the
    /// derivatives of many expressions by the same few symbols, and the
    /// expressions share most of their nodes. A derivative depends on
    /// nothing but the two nodes, so the entries hold for the life of the
    /// context.
    pub(crate) partials: HashMap<Id, HashMap<Id, Id>>,
    /// The same for the total derivatives ([`Ctx::total_derivative`]), by
    /// their independent variable.
    pub(crate) totals: HashMap<Name, HashMap<Id, Id>>,
    /// The memo of each substitution made ([`Ctx::subs`]), by its pairs:
    /// a model substitutes the same orbit `R = h²/(f σ)` into several
    /// equations that share most of their nodes. Like the derivatives, a
    /// substitution depends only on the nodes.
    pub(crate) substituted: HashMap<Vec<(Id, Id)>, HashMap<Id, Id>>,
    /// The memos of each change of independent variable
    /// ([`Ctx::change_variable`]), by the old and new variables and the
    /// rate, for the same reason.
    pub(crate) changed: HashMap<(Name, Name, Id), ChangeMemo>,
}

/// The memos of a change of independent variable: of each node, and of
/// each coordinate derivative.
pub(crate) type ChangeMemo = (HashMap<Id, Id>, HashMap<(Name, u8), Id>);

impl Ctx {
    /// An empty context.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty context with room for `n` nodes, so that a derivation's
    /// arena and intern table do not grow (and rehash) a dozen times.
    pub fn with_capacity(n: usize) -> Self {
        Ctx {
            nodes: Vec::with_capacity(n),
            sigs: Vec::with_capacity(n),
            map: HashMap::with_capacity_and_hasher(n, Default::default()),
            ..Self::default()
        }
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.index()]
    }

    /// How many nodes are interned.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether nothing is interned.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    fn intern(&mut self, node: Node) -> Id {
        let h = node_hash(&node);
        if let Some(&id) = self.map.get(&h) {
            if self.nodes[id.index()] == node {
                return id;
            }
            if let Some(&id) = self.collided.get(&node) {
                return id;
            }
        }
        self.insert_new(h, node)
    }

    /// Interns `Add(xs)` (`sum`) or `Mul(xs)`, allocating only for a new node.
    fn intern_seq(&mut self, sum: bool, xs: &[Id]) -> Id {
        let h = seq_hash(sum, xs);
        if let Some(&id) = self.map.get(&h) {
            let same = match &self.nodes[id.index()] {
                Node::Add(ys) => sum && **ys == *xs,
                Node::Mul(ys) => !sum && **ys == *xs,
                _ => false,
            };
            if same {
                return id;
            }
        }
        let node = if sum {
            Node::Add(xs.into())
        } else {
            Node::Mul(xs.into())
        };
        if self.map.contains_key(&h)
            && let Some(&id) = self.collided.get(&node)
        {
            return id;
        }
        self.insert_new(h, node)
    }

    /// Stores a node not yet interned, whose hash is `h`.
    fn insert_new(&mut self, h: u64, node: Node) -> Id {
        let id = Id(u32::try_from(self.nodes.len()).expect("more than 2^32 nodes"));
        match self.map.entry(h) {
            std::collections::hash_map::Entry::Occupied(_) => {
                self.collided.insert(node.clone(), id);
            }
            std::collections::hash_map::Entry::Vacant(slot) => {
                slot.insert(id);
            }
        }
        let sig = self.node_sig(id, &node);
        self.nodes.push(node);
        self.sigs.push(sig);
        id
    }

    /// The signature of a node about to be stored as `id`: a leaf's own bit,
    /// or the union of its children's signatures (with its own bit for an
    /// application).
    fn node_sig(&self, id: Id, node: &Node) -> u64 {
        let own = 1u64 << (id.0 % LEAF_BITS);
        match node {
            Node::Num(_) => 0,
            Node::Param(_) => own,
            Node::Var(_) | Node::Coord { .. } => own | SIG_MOVING,
            Node::Add(xs) | Node::Mul(xs) => xs.iter().fold(0, |a, x| a | self.sigs[x.index()]),
            Node::Pow(b, _) => self.sigs[b.index()],
            Node::Fn(_, x) => self.sigs[x.index()],
            Node::Apply { args, .. } => args
                .iter()
                .fold(own | SIG_APPLY, |a, x| a | self.sigs[x.index()]),
        }
    }

    /// A superset, as a bit set, of the symbols and applications in `id`:
    /// each leaf and application sets one of [`LEAF_BITS`] bits (chosen by
    /// its `Id`, so distinct leaves may share a bit), a node the union of
    /// its children's, and [`SIG_APPLY`] and [`SIG_MOVING`] say whether an
    /// application, or a variable or coordinate, may occur. When a bit of
    /// `x`'s signature is missing from `e`'s, `e` cannot contain `x`: walks
    /// that only change what contains `x` (differentiation by `x`,
    /// substitution of `x`) skip such subtrees. The signature is a filter,
    /// never part of a result, so no output depends on it.
    pub(crate) fn sig(&self, id: Id) -> u64 {
        self.sigs[id.index()]
    }

    /// Whether `e` may contain `x` by their signatures: false only where
    /// it cannot.
    pub(crate) fn may_contain(&self, e: Id, x: Id) -> bool {
        let sx = self.sig(x);
        self.sig(e) & sx == sx
    }

    /// Interns a name.
    pub fn name(&mut self, s: &str) -> Name {
        if let Some(&n) = self.name_map.get(s) {
            return n;
        }
        let n = Name(self.names.len() as u32);
        self.names.push(s.to_owned());
        self.name_keys.push(name_key(s));
        self.name_map.insert(s.to_owned(), n);
        n
    }

    /// Looks up an interned name.
    pub fn find_name(&self, s: &str) -> Option<Name> {
        self.name_map.get(s).copied()
    }

    /// The text of a name.
    pub fn name_str(&self, n: Name) -> &str {
        &self.names[n.0 as usize]
    }

    /// Declares (or redeclares) a function.
    pub fn declare(&mut self, name: &str, params: &[&str], body: Option<Id>) -> FnRef {
        let def = FuncDef {
            name: name.to_owned(),
            params: params.iter().map(|p| (*p).to_owned()).collect(),
            body,
        };
        // A new body changes what applications expand to.
        self.expanded.clear();
        self.presented.clear();
        self.simplified.clear();
        self.atom_keys.clear();
        if let Some(&f) = self.func_map.get(name) {
            self.funcs[f.0 as usize] = def;
            return f;
        }
        let f = FnRef(self.funcs.len() as u32);
        self.funcs.push(def);
        self.func_map.insert(name.to_owned(), f);
        f
    }

    /// Looks up a declared function by name.
    pub fn find_func(&self, name: &str) -> Option<FnRef> {
        self.func_map.get(name).copied()
    }

    /// Whether any declared function has a body to expand.
    pub fn has_definitions(&self) -> bool {
        self.funcs.iter().any(|d| d.body.is_some())
    }

    /// A declared function's definition.
    pub fn def(&self, f: FnRef) -> &FuncDef {
        &self.funcs[f.0 as usize]
    }

    // ----- leaves -------------------------------------------------------

    /// A rational number.
    pub fn num(&mut self, q: Rational) -> Id {
        self.intern(Node::Num(q))
    }

    /// An integer.
    pub fn int(&mut self, n: i64) -> Id {
        self.num(Rational::int(n))
    }

    /// `n / d`; `d` must not be zero.
    pub fn frac(&mut self, n: i64, d: i64) -> Result<Id> {
        let Some(q) = Rational::new(n, d) else {
            let (a, b) = (self.int(n), self.int(d));
            return Err(Error::DivisionByZero {
                expr: crate::print::text_div(self, a, b),
            });
        };
        Ok(self.num(q))
    }

    /// A constant parameter.
    pub fn param(&mut self, s: &str) -> Id {
        let n = self.name(s);
        self.intern(Node::Param(n))
    }

    /// An independent variable.
    pub fn var(&mut self, s: &str) -> Id {
        let n = self.name(s);
        self.intern(Node::Var(n))
    }

    /// The `order`-th derivative of coordinate `name` with respect to `wrt`.
    pub fn coord(&mut self, name: &str, order: u8, wrt: &str) -> Id {
        let name = self.name(name);
        let wrt = self.name(wrt);
        self.intern(Node::Coord { name, order, wrt })
    }

    /// A coordinate node from interned names.
    pub fn coord_n(&mut self, name: Name, order: u8, wrt: Name) -> Id {
        self.intern(Node::Coord { name, order, wrt })
    }

    /// A declared function applied to arguments.
    pub fn apply(&mut self, f: FnRef, args: &[Id]) -> Id {
        self.apply_partial(f, &[], args)
    }

    /// A partial derivative of a declared function, applied to arguments.
    pub fn apply_partial(&mut self, f: FnRef, partials: &[u8], args: &[Id]) -> Id {
        let mut partials = partials.to_vec();
        partials.sort_unstable();
        self.intern(Node::Apply {
            f,
            partials: partials.into(),
            args: args.into(),
        })
    }

    // ----- queries ------------------------------------------------------

    /// The number behind `id`, if it is one.
    pub fn as_num(&self, id: Id) -> Option<&Rational> {
        match self.node(id) {
            Node::Num(q) => Some(q),
            _ => None,
        }
    }

    /// Whether `id` is the number zero.
    pub fn is_zero(&self, id: Id) -> bool {
        self.as_num(id).is_some_and(Rational::is_zero)
    }

    /// Whether `id` is a symbol (a parameter, variable or coordinate).
    pub fn is_symbol(&self, id: Id) -> bool {
        matches!(
            self.node(id),
            Node::Param(_) | Node::Var(_) | Node::Coord { .. }
        )
    }

    /// Splits `k * rest` into its numeric coefficient and the rest.
    pub fn split_coeff(&mut self, id: Id) -> (Rational, Id) {
        match self.node(id) {
            Node::Num(q) => (q.clone(), self.int(1)),
            Node::Mul(fs) => {
                if let Node::Num(q) = self.node(fs[0]) {
                    let q = q.clone();
                    let rest = if fs.len() == 2 {
                        fs[1]
                    } else {
                        let rest: SmallVec<[Id; 8]> = SmallVec::from_slice(&fs[1..]);
                        self.intern_seq(false, &rest)
                    };
                    (q, rest)
                } else {
                    (Rational::ONE, id)
                }
            }
            _ => (Rational::ONE, id),
        }
    }

    /// Whether `needle` occurs in `hay`.
    pub fn contains(&self, hay: Id, needle: Id) -> bool {
        let mut seen = rustc_hash::FxHashSet::default();
        self.contains_rec(hay, needle, &mut seen)
    }

    fn contains_rec(&self, hay: Id, needle: Id, seen: &mut rustc_hash::FxHashSet<Id>) -> bool {
        if hay == needle {
            return true;
        }
        if !self.may_contain(hay, needle) || !seen.insert(hay) {
            return false;
        }
        self.children(hay)
            .iter()
            .any(|&c| self.contains_rec(c, needle, seen))
    }

    /// The direct children of a node, in order.
    pub fn children(&self, id: Id) -> Vec<Id> {
        self.child_ids(id).to_vec()
    }

    /// The direct children of `id`, in order, borrowed: walks over the DAG
    /// use this so that visiting a node allocates nothing.
    pub fn child_ids(&self, id: Id) -> &[Id] {
        match self.node(id) {
            Node::Num(_) | Node::Param(_) | Node::Var(_) | Node::Coord { .. } => &[],
            Node::Add(xs) | Node::Mul(xs) => xs,
            Node::Pow(b, _) => std::slice::from_ref(b),
            Node::Fn(_, x) => std::slice::from_ref(x),
            Node::Apply { args, .. } => args,
        }
    }

    /// Every symbol and opaque function application in `id`, deduplicated and
    /// in structural order.
    pub fn free_atoms(&self, id: Id) -> Vec<Id> {
        let mut v = Vec::new();
        self.visit_atoms(id, |a| {
            v.push(a);
            false
        });
        // The walk meets the atoms in the DAG's order; the structural order,
        // with ties by `Id` (the order of a set by `Id` sorted stably), does
        // not depend on it.
        v.sort_by(|a, b| self.cmp(*a, *b).then(a.cmp(b)));
        v
    }

    /// The free atoms of each of `exprs` in turn ([`Ctx::free_atoms`]), each
    /// atom at its first expression: the atoms an expression adds, in
    /// structural order. One walk serves every expression, where a walk of
    /// each would walk again what they share (a Jacobian's entries, or a
    /// presentation's terms, share most of their nodes).
    pub fn atoms_in_turn(&self, exprs: &[Id]) -> Vec<Id> {
        let mut seen = vec![0u64; self.len().div_ceil(64)];
        let mut out = Vec::new();
        let mut stack = Vec::new();
        for &e in exprs {
            let start = out.len();
            stack.push(e);
            while let Some(x) = stack.pop() {
                let (w, bit) = (x.index() / 64, 1u64 << (x.index() % 64));
                if seen[w] & bit != 0 {
                    continue;
                }
                seen[w] |= bit;
                match self.node(x) {
                    Node::Param(_) | Node::Var(_) | Node::Coord { .. } => out.push(x),
                    Node::Apply { f, args, .. } => {
                        if self.def(*f).body.is_none() {
                            out.push(x);
                        }
                        stack.extend_from_slice(args);
                    }
                    _ => stack.extend_from_slice(self.child_ids(x)),
                }
            }
            out[start..].sort_by(|a, b| self.cmp(*a, *b).then(a.cmp(b)));
        }
        out
    }

    /// Calls `f` on each distinct atom of `id`, the symbols and opaque
    /// applications that [`Ctx::free_atoms`] lists, in no particular order,
    /// until it returns true; whether it did. A question about the atoms
    /// (is there a coordinate?) needs neither the list nor its order.
    pub(crate) fn visit_atoms(&self, id: Id, mut f: impl FnMut(Id) -> bool) -> bool {
        // The nodes met are marked in an array by node, not a hash set: the
        // probes and the mass-matrix checks list the atoms of whole
        // equations, thousands of nodes each.
        let mut seen = vec![0u64; self.len().div_ceil(64)];
        let mut stack = vec![id];
        while let Some(x) = stack.pop() {
            let (w, bit) = (x.index() / 64, 1u64 << (x.index() % 64));
            if seen[w] & bit != 0 {
                continue;
            }
            seen[w] |= bit;
            match self.node(x) {
                Node::Param(_) | Node::Var(_) | Node::Coord { .. } => {
                    if f(x) {
                        return true;
                    }
                }
                Node::Apply { f: g, args, .. } => {
                    if self.def(*g).body.is_none() && f(x) {
                        return true;
                    }
                    stack.extend_from_slice(args);
                }
                _ => stack.extend_from_slice(self.child_ids(x)),
            }
        }
        false
    }

    /// Whether `id` may contain a variable or coordinate, by its signature:
    /// false only where it cannot.
    pub(crate) fn may_move(&self, id: Id) -> bool {
        self.sig(id) & SIG_MOVING != 0
    }

    // ----- structural order --------------------------------------------

    fn rank(&self, id: Id) -> u8 {
        match self.node(id) {
            Node::Num(_) => 0,
            Node::Param(_) => 1,
            Node::Var(_) => 2,
            Node::Coord { .. } => 3,
            Node::Apply { .. } => 4,
            Node::Fn(..) => 5,
            Node::Pow(..) => 6,
            Node::Mul(_) => 7,
            Node::Add(_) => 8,
        }
    }

    /// The canonical structural order. It depends only on the structure of
    /// the two expressions: names compare as strings, numbers by value.
    pub fn cmp(&self, a: Id, b: Id) -> Ordering {
        if a == b {
            return Ordering::Equal;
        }
        let (ra, rb) = (self.rank(a), self.rank(b));
        if ra != rb {
            return ra.cmp(&rb);
        }
        match (self.node(a), self.node(b)) {
            (Node::Num(x), Node::Num(y)) => x.cmp(y),
            (Node::Param(x), Node::Param(y)) | (Node::Var(x), Node::Var(y)) => {
                self.cmp_names(*x, *y)
            }
            (
                Node::Coord {
                    name: n1,
                    order: o1,
                    wrt: w1,
                },
                Node::Coord {
                    name: n2,
                    order: o2,
                    wrt: w2,
                },
            ) => self
                .cmp_names(*n1, *n2)
                .then(o1.cmp(o2))
                .then_with(|| self.cmp_names(*w1, *w2)),
            (
                Node::Apply {
                    f: f1,
                    partials: p1,
                    args: a1,
                },
                Node::Apply {
                    f: f2,
                    partials: p2,
                    args: a2,
                },
            ) => self
                .def(*f1)
                .name
                .cmp(&self.def(*f2).name)
                .then(p1.cmp(p2))
                .then_with(|| self.cmp_slices(a1, a2)),
            (Node::Fn(f1, x1), Node::Fn(f2, x2)) => f1.cmp(f2).then_with(|| self.cmp(*x1, *x2)),
            (Node::Pow(b1, e1), Node::Pow(b2, e2)) => self.cmp(*b1, *b2).then_with(|| e1.cmp(e2)),
            (Node::Mul(x), Node::Mul(y)) | (Node::Add(x), Node::Add(y)) => self.cmp_slices(x, y),
            _ => Ordering::Equal,
        }
    }

    /// The order of two names' strings, from their keys where those differ.
    fn cmp_names(&self, a: Name, b: Name) -> Ordering {
        if a == b {
            return Ordering::Equal;
        }
        let (i, j) = (a.0 as usize, b.0 as usize);
        self.name_keys[i]
            .cmp(&self.name_keys[j])
            .then_with(|| self.names[i].cmp(&self.names[j]))
    }

    fn cmp_slices(&self, a: &[Id], b: &[Id]) -> Ordering {
        for (x, y) in a.iter().zip(b) {
            let c = self.cmp(*x, *y);
            if c != Ordering::Equal {
                return c;
            }
        }
        a.len().cmp(&b.len())
    }

    // ----- canonicalising constructors ----------------------------------

    /// A canonical sum.
    pub fn add(&mut self, terms: &[Id]) -> Id {
        let mut flat: SmallVec<[Id; 16]> = SmallVec::with_capacity(terms.len());
        for &t in terms {
            match self.node(t) {
                Node::Add(xs) => flat.extend(xs.iter().copied()),
                _ => flat.push(t),
            }
        }
        let mut constant = Rational::ZERO;
        // Like terms are grouped by `Id`, in the order they first occur:
        // the order of the groups is fixed by the structural sort below, and
        // terms that arrive sorted, as a rebuilt sum's mostly do, leave it
        // one comparison a term.
        // Made empty, not with a capacity: `SmallVec::with_capacity` returns
        // the 640 bytes of the inline array by value, a `memcpy` call at
        // every sum and product; and the groups are drained below, not moved
        // into an iterator, for the same reason.
        let mut groups = Groups::new();
        for t in flat {
            if let Node::Num(q) = self.node(t) {
                constant = constant.add(q);
                continue;
            }
            let (k, rest) = self.split_coeff(t);
            groups.push((rest, k, Some(t)));
        }
        merge_by_id(&mut groups);
        // Slot 0 is kept for the constant, so that it goes first without
        // shifting the terms.
        let mut out: SmallVec<[Id; 16]> = SmallVec::with_capacity(groups.len() + 1);
        out.push(Id(0));
        for (rest, k, single) in groups.drain(..) {
            if k.is_zero() {
                continue;
            }
            // A term like no other is its own group: scaling its rest by its
            // coefficient would intern the very node again.
            match single {
                Some(t) if self.is_scaled(t, &k, rest) => out.push(t),
                _ => out.push(self.scale(&k, rest)),
            }
        }
        out[1..].sort_by(|a, b| self.cmp(*a, *b));
        let out: &[Id] = if constant.is_zero() {
            &out[1..]
        } else {
            out[0] = self.num(constant);
            &out
        };
        match out.len() {
            0 => self.int(0),
            1 => out[0],
            _ => self.intern_seq(true, out),
        }
    }

    /// Whether `b` is a base that [`Ctx::mul`] and [`Ctx::pow`] leave as it
    /// is: not a number, product, power or sum. Distinct such bases never
    /// collect with each other.
    pub(crate) fn is_plain_base(&self, b: Id) -> bool {
        !matches!(
            self.node(b),
            Node::Num(_) | Node::Mul(_) | Node::Pow(..) | Node::Add(_)
        )
    }

    /// `coeff · Π bᵢ^eᵢ` over distinct plain bases ([`Ctx::is_plain_base`])
    /// and non-zero exponents, the very node that [`Ctx::mul`] of the powers
    /// and the coefficient builds, without collecting: there is nothing to
    /// collect. The monomials of a normal form are such products.
    pub(crate) fn monomial(&mut self, coeff: &Rational, factors: &[(Id, i64)]) -> Id {
        debug_assert!(
            factors
                .iter()
                .all(|&(b, e)| self.is_plain_base(b) && e != 0)
        );
        let mut out: Vec<Id> = Vec::with_capacity(factors.len() + 1);
        for &(b, e) in factors {
            out.push(if e == 1 {
                b
            } else {
                self.intern(Node::Pow(b, Rational::int(e)))
            });
        }
        out.sort_by(|a, b| self.cmp(*a, *b));
        if out.is_empty() {
            return self.num(coeff.clone());
        }
        if coeff.is_one() && out.len() == 1 {
            return out[0];
        }
        if !coeff.is_one() {
            let c = self.num(coeff.clone());
            out.insert(0, c);
        }
        self.intern_seq(false, &out)
    }

    /// `constant + Σ terms` for terms that are neither numbers nor sums and
    /// no two of which differ only by their numeric coefficient: the node
    /// that [`Ctx::add`] builds from them, without grouping like terms.
    pub(crate) fn sum_of_unlike(&mut self, constant: &Rational, mut terms: Vec<Id>) -> Id {
        terms.sort_by(|a, b| self.cmp(*a, *b));
        if !constant.is_zero() {
            let c = self.num(constant.clone());
            terms.insert(0, c);
        }
        match terms.len() {
            0 => self.int(0),
            1 => terms[0],
            _ => self.intern_seq(true, &terms),
        }
    }

    /// Whether `t`, split by [`Ctx::split_coeff`] into `k` and `rest`, is
    /// what [`Ctx::scale`] of them builds: a canonical term, whose
    /// coefficient is neither 0 nor 1 and whose rest is neither a number
    /// nor a product.
    fn is_scaled(&self, t: Id, k: &Rational, rest: Id) -> bool {
        if k.is_one() {
            return rest == t;
        }
        match self.node(t) {
            Node::Mul(fs) => {
                !k.is_zero()
                    && (fs.len() > 2 || !matches!(self.node(fs[1]), Node::Num(_) | Node::Mul(_)))
            }
            _ => false,
        }
    }

    /// `k * x` for an `x` without a numeric coefficient of its own.
    fn scale(&mut self, k: &Rational, x: Id) -> Id {
        if k.is_one() {
            return x;
        }
        if k.is_zero() {
            return self.int(0);
        }
        if let Node::Num(q) = self.node(x) {
            let q = q.mul(k);
            return self.num(q);
        }
        let c = self.num(k.clone());
        let mut fs: SmallVec<[Id; 8]> = SmallVec::new();
        fs.push(c);
        match self.node(x) {
            Node::Mul(xs) => fs.extend(xs.iter().copied()),
            _ => fs.push(x),
        }
        self.intern_seq(false, &fs)
    }

    /// A canonical product.
    pub fn mul(&mut self, factors: &[Id]) -> Id {
        self.mul_pass(factors, MUL_PASSES)
    }

    /// One pass of [`Ctx::mul`]. A collected power of a product, such as
    /// `(N θ̇)^(1/5) (N θ̇)^(−6/5) = N⁻¹ θ̇⁻¹`, falls apart into factors that
    /// may meet others of the same base (`N` in `N θ̈`), and a collected
    /// power of a power may have a new base; then a second pass collects
    /// them, so that `N/N` cancels. A pass can split a power that the one
    /// before built (`√(d x)` meeting `d` in a derivative of `(d x)^(3/2)`),
    /// so passes repeat until none splits; `passes` bounds them.
    fn mul_pass(&mut self, factors: &[Id], passes: u8) -> Id {
        let mut split = false;
        let mut coeff = Rational::ONE;
        // Empty and drained below, for the reason given in `add`.
        let mut powers = Groups::new();
        let mut stack: SmallVec<[Id; 16]> = factors.iter().rev().copied().collect();
        while let Some(f) = stack.pop() {
            match self.node(f) {
                Node::Num(q) => coeff = coeff.mul(q),
                Node::Mul(xs) => stack.extend(xs.iter().rev().copied()),
                Node::Pow(b, e) => powers.push((*b, e.clone(), Some(f))),
                _ => powers.push((f, Rational::ONE, Some(f))),
            }
        }
        merge_by_id(&mut powers);
        if coeff.is_zero() {
            return self.int(0);
        }
        // Slot 0 is kept for the coefficient, as in `add`.
        let mut out: SmallVec<[Id; 16]> = SmallVec::with_capacity(powers.len() + 1);
        out.push(Id(0));
        for (b, e, single) in powers.drain(..) {
            if e.is_zero() {
                continue;
            }
            // Collected powers of a non-zero base cannot fail; a base that is
            // a number raised to a fractional power stays symbolic. A factor
            // like no other that `pow_raw` would intern again is itself.
            let p = match single {
                Some(f) if self.pow_is_itself(b, &e) => f,
                _ => self.pow_raw(b, e),
            };
            // A power whose base is no longer `b`, such as
            // `((sin x)^(−2/5))^(−1) = (sin x)^(2/5)`, may meet another power
            // of its new base.
            // So may a product that was a power's base, as `(d x)^(3/2)
            // (d x)^(−1/2) = d x` next to a `d²`, and a power that was one,
            // as `√(√ẋ) √(√ẋ) = √ẋ` next to a `1/ẋ`.
            let kept_base = match self.node(p) {
                Node::Num(_) => true,
                Node::Mul(_) => false,
                Node::Pow(c, _) => *c == b,
                _ => p == b,
            };
            split |= !kept_base;
            match self.node(p) {
                Node::Num(q) => coeff = coeff.mul(q),
                Node::Mul(xs) => {
                    for &x in xs.iter() {
                        if let Node::Num(q) = self.node(x) {
                            coeff = coeff.mul(q);
                        } else {
                            out.push(x);
                        }
                    }
                }
                _ => out.push(p),
            }
        }
        if coeff.is_zero() {
            return self.int(0);
        }
        if split && passes > 0 {
            let c = self.num(coeff);
            out[0] = c;
            out.rotate_left(1);
            return self.mul_pass(&out, passes - 1);
        }
        out[1..].sort_by(|a, b| self.cmp(*a, *b));
        if out.len() == 1 {
            return self.num(coeff);
        }
        if coeff.is_one() && out.len() == 2 {
            return out[1];
        }
        let out: &[Id] = if coeff.is_one() {
            &out[1..]
        } else {
            out[0] = self.num(coeff);
            &out
        };
        self.intern_seq(false, out)
    }

    /// Whether [`Ctx::pow_raw`] of `b` and `e` is the node `Pow(b, e)` as
    /// it is: `e` is neither 0 nor 1, and `b` is neither a number nor, for
    /// an integer `e`, a power or a product, which it would fold.
    fn pow_is_itself(&self, b: Id, e: &Rational) -> bool {
        !e.is_zero()
            && !e.is_one()
            && match self.node(b) {
                Node::Num(_) => false,
                Node::Pow(..) | Node::Mul(_) => !e.is_integer(),
                _ => true,
            }
    }

    /// `b^e` without the zero checks, for bases known to be non-zero.
    fn pow_raw(&mut self, b: Id, e: Rational) -> Id {
        if e.is_zero() {
            return self.int(1);
        }
        if e.is_one() {
            return b;
        }
        // The base's parts are copied out only where they are used: a clone
        // of a sum would copy its terms.
        match self.node(b) {
            Node::Num(q) => {
                let q = q.clone();
                if let Some(k) = e.to_i64()
                    && q.power_is_small(k)
                    && let Some(v) = q.powi(k)
                {
                    return self.num(v);
                }
                if let Rational::Small(p, r) = e
                    && r > 1
                    && let Ok(r) = u32::try_from(r)
                    && let Some(root) = q.root(r)
                    && root.power_is_small(p)
                    && let Some(v) = root.powi(p)
                {
                    return self.num(v);
                }
                self.intern(Node::Pow(b, e))
            }
            Node::Pow(c, f) if e.is_integer() => {
                let (c, ef) = (*c, f.mul(&e));
                self.pow_raw(c, ef)
            }
            Node::Mul(xs) if e.is_integer() => {
                let xs: SmallVec<[Id; 16]> = SmallVec::from_slice(xs);
                let parts: Vec<Id> = xs.iter().map(|&x| self.pow_raw(x, e.clone())).collect();
                self.mul(&parts)
            }
            _ => self.intern(Node::Pow(b, e)),
        }
    }

    /// `b^e` for a rational `e`.
    pub fn pow(&mut self, b: Id, e: Rational) -> Result<Id> {
        if let Node::Num(q) = self.node(b) {
            if q.is_zero() {
                if e.is_zero() {
                    return Err(Error::ZeroPowZero {
                        expr: crate::print::text_pow(self, b, &e),
                    });
                }
                if e.is_negative() {
                    return Err(Error::DivisionByZero {
                        expr: crate::print::text_pow(self, b, &e),
                    });
                }
                return Ok(self.int(0));
            }
            if q.is_negative() && !e.is_integer() && e.denom() % 2u32 == 0u32.into() {
                return Err(Error::NegativeRoot {
                    expr: crate::print::text_pow(self, b, &e),
                });
            }
        }
        Ok(self.pow_raw(b, e))
    }

    /// `b^n` for an integer `n`.
    pub fn powi(&mut self, b: Id, n: i64) -> Result<Id> {
        self.pow(b, Rational::int(n))
    }

    /// `√x`.
    pub fn sqrt(&mut self, x: Id) -> Result<Id> {
        self.pow(x, Rational::Small(1, 2))
    }

    /// `-x`.
    pub fn neg(&mut self, x: Id) -> Id {
        let m = self.int(-1);
        self.mul(&[m, x])
    }

    /// `a - b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.add(&[a, nb])
    }

    /// `a / b`; an error when `b` is exactly zero.
    pub fn div(&mut self, a: Id, b: Id) -> Result<Id> {
        if self.is_zero(b) {
            return Err(Error::DivisionByZero {
                expr: crate::print::text_div(self, a, b),
            });
        }
        let r = self.pow(b, Rational::int(-1))?;
        Ok(self.mul(&[a, r]))
    }

    /// An elementary function, with its exact values folded and its domain
    /// checked on constants.
    pub fn func(&mut self, f: Func, x: Id) -> Result<Id> {
        if let Node::Num(q) = self.node(x) {
            let q = q.clone();
            let domain = |expected| Error::Domain {
                func: f.name(),
                arg: crate::print::text(self, x),
                expr: crate::print::text_fn(self, f, x),
                expected,
            };
            match f {
                Func::Sin | Func::Sinh if q.is_zero() => return Ok(self.int(0)),
                Func::Cos | Func::Cosh | Func::Exp if q.is_zero() => return Ok(self.int(1)),
                Func::Ln if q.is_one() => return Ok(self.int(0)),
                Func::Ln if q <= Rational::ZERO => return Err(domain("a positive argument")),
                Func::Acos if q.is_one() => return Ok(self.int(0)),
                Func::Acos if q.abs() > Rational::ONE => {
                    return Err(domain("an argument in [-1, 1]"));
                }
                Func::Acosh if q.is_one() => return Ok(self.int(0)),
                Func::Acosh if q < Rational::ONE => return Err(domain("an argument ≥ 1")),
                _ => {}
            }
        }
        // Odd and even symmetry keep a leading minus sign out of the argument.
        let (k, _) = self.split_coeff(x);
        if k.is_negative() && matches!(f, Func::Sin | Func::Cos | Func::Sinh | Func::Cosh) {
            let nx = self.neg(x);
            let inner = self.intern(Node::Fn(f, nx));
            return Ok(match f {
                Func::Sin | Func::Sinh => self.neg(inner),
                _ => inner,
            });
        }
        Ok(self.intern(Node::Fn(f, x)))
    }

    /// `sin x`.
    pub fn sin(&mut self, x: Id) -> Id {
        // Sine has no domain errors, so the fallback is never taken.
        self.func(Func::Sin, x)
            .unwrap_or_else(|_| self.intern(Node::Fn(Func::Sin, x)))
    }

    /// `cos x`.
    pub fn cos(&mut self, x: Id) -> Id {
        // Cosine has no domain errors, so the fallback is never taken.
        self.func(Func::Cos, x)
            .unwrap_or_else(|_| self.intern(Node::Fn(Func::Cos, x)))
    }

    /// Rebuilds a node from new children with the canonical constructors.
    pub fn rebuild(&mut self, id: Id, kids: &[Id]) -> Result<Id> {
        // Matched by reference: a clone of the node would copy the children
        // that `kids` replaces.
        Ok(match self.node(id) {
            Node::Num(_) | Node::Param(_) | Node::Var(_) | Node::Coord { .. } => id,
            Node::Add(_) => self.add(kids),
            Node::Mul(_) => self.mul(kids),
            Node::Pow(_, e) => {
                let e = e.clone();
                self.pow(kids[0], e)?
            }
            &Node::Fn(f, _) => self.func(f, kids[0])?,
            Node::Apply { f, partials, .. } => {
                let f = *f;
                let partials: SmallVec<[u8; 8]> = SmallVec::from_slice(partials);
                self.apply_partial(f, &partials, kids)
            }
        })
    }
}

/// Terms or factors with their coefficients or exponents, as `add` and
/// `mul` collect them, each with the term or factor it came from while it
/// is the only one of its group: on the stack for the usual short sums and
/// products.
type Groups = SmallVec<[(Id, Rational, Option<Id>); 16]>;

/// Sums the numbers of equal `Id`s of `pairs` into the first of them, in
/// place, keeping the order in which the `Id`s first occur; a merged group
/// loses its single origin. Short lists are merged by comparing `Id`s
/// pairwise; longer ones find their repeats in a sort of `(Id, position)`.
fn merge_by_id(pairs: &mut Groups) {
    let n = pairs.len();
    if n <= 16 {
        // Most lists hold no repeat: found without moving a group.
        if !(1..n).any(|r| pairs[..r].iter().any(|p| p.0 == pairs[r].0)) {
            return;
        }
        let mut kept = 0;
        for r in 0..n {
            match (0..kept).find(|&j| pairs[j].0 == pairs[r].0) {
                Some(j) => merge_into(pairs, j, r),
                None => {
                    pairs.swap(kept, r);
                    kept += 1;
                }
            }
        }
        pairs.truncate(kept);
        return;
    }
    let mut keys: SmallVec<[(Id, u32); 32]> = pairs
        .iter()
        .enumerate()
        .map(|(i, p)| (p.0, i as u32))
        .collect();
    keys.sort_unstable();
    if keys.windows(2).all(|w| w[0].0 != w[1].0) {
        return;
    }
    let mut gone: SmallVec<[bool; 32]> = SmallVec::from_elem(false, n);
    let mut first = 0;
    for i in 1..n {
        if keys[i].0 == keys[first].0 {
            merge_into(pairs, keys[first].1 as usize, keys[i].1 as usize);
            gone[keys[i].1 as usize] = true;
        } else {
            first = i;
        }
    }
    let mut i = 0;
    pairs.retain(|_| {
        i += 1;
        !gone[i - 1]
    });
}

/// Adds the number of group `r` to that of the earlier group `j`.
fn merge_into(pairs: &mut Groups, j: usize, r: usize) {
    let q = std::mem::replace(&mut pairs[r].1, Rational::ZERO);
    pairs[j].1 = pairs[j].1.add(&q);
    pairs[j].2 = None;
}

/// The first eight bytes of `s`, big-endian, padded with zeros: when the
/// keys of two strings differ, they are ordered as the strings are (a
/// string that another extends has the smaller key or an equal one).
fn name_key(s: &str) -> u64 {
    let mut b = [0u8; 8];
    let n = s.len().min(8);
    b[..n].copy_from_slice(&s.as_bytes()[..n]);
    u64::from_be_bytes(b)
}

/// The hash under which a node is interned. A sum or product hashes its
/// kind and children as [`seq_hash`] does, so that it can be found from a
/// slice; a hash that two nodes share is resolved by `Ctx::collided`.
fn node_hash(node: &Node) -> u64 {
    match node {
        Node::Add(xs) => seq_hash(true, xs),
        Node::Mul(xs) => seq_hash(false, xs),
        _ => {
            let mut h = rustc_hash::FxHasher::default();
            node.hash(&mut h);
            h.finish()
        }
    }
}

/// The hash of `Add(xs)` (`sum`) or `Mul(xs)`.
fn seq_hash(sum: bool, xs: &[Id]) -> u64 {
    let mut h = rustc_hash::FxHasher::default();
    h.write_u8(if sum { 0xad } else { 0x3c });
    xs.hash(&mut h);
    h.finish()
}
