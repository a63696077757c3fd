//! Simplification to a canonical form and the zero-equivalence proof.
//!
//! An expression is brought to a [`RatFn`] over *atoms*: symbols, opaque
//! function applications, sines and cosines of single angles, radicals and
//! other elementary functions of canonical arguments. Sines and cosines of
//! sums and integer multiples are expanded by the addition formulas, and
//! `sin²x` is rewritten as `1 − cos²x`, which decides every identity of
//! `sin²x + cos²x = 1` and of the multiple-angle formulas. A radical
//! `b^(p/q)` becomes the atom `b^(1/q)` with the rule `(b^(1/q))^q = b`.

use crate::error::{Error, Result};
use crate::expr::{Ctx, Func, Id, Node};
use crate::number::Rational;
use crate::poly::{Mono, Poly, RatFn};
use crate::work;
use rustc_hash::FxHashMap as HashMap;
use smallvec::SmallVec;
use std::collections::BTreeMap;
use std::rc::Rc;

/// The largest exponent of an atom, and the largest multiplicity times
/// degree of a denominator factor, that a normal form may hold. Beyond it
/// simplification is an error rather than an overflow of the `i32`
/// exponents of [`Mono`] (or a computation that never ends).
pub const MAX_EXPONENT: u32 = 1 << 16;

/// The largest exponent in `r`, counting a denominator factor `f^k` as
/// `k` times the largest exponent in `f`.
fn degree(r: &RatFn) -> u64 {
    let poly = |p: &Poly| {
        p.monomials()
            .flat_map(|m| m.0.iter().map(|&(_, e)| u64::from(e.unsigned_abs())))
            .max()
            .unwrap_or(0)
    };
    let den = r
        .den
        .iter()
        .map(|(f, k)| poly(f).saturating_mul(u64::from(*k)))
        .max()
        .unwrap_or(0);
    poly(&r.num).max(den)
}

/// The work units that one factor or coefficient word of a result's term
/// costs (see [`Normalizer::to_expr`]).
const TERM_WORK: u64 = 4;

/// How an atom takes part in the reduction rules.
#[derive(Clone, Debug)]
enum AtomRule {
    Plain,
    /// `sin a`, whose partner `cos a` is the given atom.
    Sin(u32),
    /// `cos a`.
    Cos,
    /// `b^(1/q)`, with `rule` the reduced normal form of `b` when it is a
    /// polynomial: the rule `(b^(1/q))^q = b`. It is computed once, when the
    /// atom is made, and only from atoms made before it, which is what keeps
    /// the reduction finite: were it recomputed from `b` at each reduction,
    /// the normal form of a nested radical such as `√(√(cos 2y))` would need
    /// the rules of its own atoms while they are being made, without end.
    Radical {
        q: u32,
        rule: Option<Poly>,
    },
    /// `b^(1/q)` when a finer root `b^(1/(k q))` of the same base, the atom
    /// `of`, came later: the rule `b^(1/q) = (b^(1/(k q)))^k`, so that
    /// `√a` and `(a^(1/4))²` are one value.
    Power {
        of: u32,
        k: u32,
    },
}

/// Brings expressions to normal form. One normalizer numbers its atoms
/// once, so the normal forms it produces can be compared and combined.
#[derive(Debug)]
pub struct Normalizer<'a> {
    ctx: &'a mut Ctx,
    atoms: Vec<Id>,
    rules: Vec<AtomRule>,
    index: HashMap<Id, u32>,
    memo: HashMap<Id, Rc<RatFn>>,
    /// The radical atoms of each canonical base, with their root orders.
    radicals: BTreeMap<Id, Vec<(u32, u32)>>,
    trig: bool,
    /// Whether exp, sinh and cosh are expanded over exponential atoms.
    exponentials: bool,
    /// Whether an exp, sinh or cosh was kept as an atom.
    exp_atoms: bool,
    /// The reduction rules of [`Normalizer::square_rules`], built when first
    /// asked for and kept up to date as atoms with rules are made: every
    /// argument of a sine or cosine is reduced.
    rule_cache: Option<Rc<SquareRules>>,
}

/// The reduction rules by atom: the degree at which the atom is rewritten
/// and the polynomial that its power of that degree becomes.
type SquareRules = BTreeMap<u32, (u32, Poly)>;

impl<'a> Normalizer<'a> {
    /// A normalizer; with `trig`, sines and cosines are expanded and
    /// reduced, and exp, sinh and cosh expanded over exponential atoms.
    pub fn new(ctx: &'a mut Ctx, trig: bool) -> Self {
        Normalizer {
            ctx,
            // Sized for a usual normal form, so that the arrays and maps do
            // not grow (and the maps rehash) four or five times on the way.
            atoms: Vec::with_capacity(32),
            rules: Vec::with_capacity(32),
            index: HashMap::with_capacity_and_hasher(32, Default::default()),
            memo: HashMap::with_capacity_and_hasher(64, Default::default()),
            radicals: BTreeMap::new(),
            trig,
            exponentials: trig,
            exp_atoms: false,
            rule_cache: None,
        }
    }

    /// This normalizer with exp, sinh and cosh kept as atoms of canonical
    /// arguments: the form that simplification prints. Over exponential
    /// atoms `exp(2x)` is `exp(x)²` and `cosh x` a sum of two exponentials,
    /// which decide identities but read worse than what was written.
    pub fn keeping_exponentials(mut self) -> Self {
        self.exponentials = false;
        self
    }

    /// The context.
    pub fn ctx(&mut self) -> &mut Ctx {
        self.ctx
    }

    fn atom(&mut self, id: Id, rule: AtomRule) -> u32 {
        if let Some(&i) = self.index.get(&id) {
            return i;
        }
        let i = self.atoms.len() as u32;
        // The rule's polynomial is made only for a cache that is kept: most
        // atoms are made before the rules are first asked for.
        if let Some(cache) = &mut self.rule_cache
            && let Some(entry) = square_rule(&rule)
        {
            Rc::make_mut(cache).insert(i, entry);
        }
        self.atoms.push(id);
        self.rules.push(rule);
        self.index.insert(id, i);
        i
    }

    fn atom_fn(&mut self, id: Id) -> RatFn {
        let i = self.atom(id, AtomRule::Plain);
        RatFn::poly(Poly::term(Mono::atom(i, 1), Rational::ONE))
    }

    /// The sine and cosine atoms of angle `a` as rational functions.
    fn sin_cos_atoms(&mut self, a: Id) -> (RatFn, RatFn) {
        // The constructors fold sin(−a) to −sin a, which is not an atom; the
        // atoms are therefore always those of the angle with a positive
        // coefficient, and the sign goes on the sine.
        let (k, _) = self.ctx.split_coeff(a);
        if k.is_negative() {
            let pa = self.ctx.neg(a);
            let (s, c) = self.sin_cos_atoms(pa);
            return (s.neg(), c);
        }
        let c = self.ctx.cos(a);
        let s = self.ctx.sin(a);
        let ci = self.atom(c, AtomRule::Cos);
        let si = self.atom(s, AtomRule::Sin(ci));
        (
            RatFn::poly(Poly::term(Mono::atom(si, 1), Rational::ONE)),
            RatFn::poly(Poly::term(Mono::atom(ci, 1), Rational::ONE)),
        )
    }

    /// The canonical expression of `e`, used for atoms' arguments.
    fn canonical(&mut self, e: Id) -> Result<Id> {
        if self.ctx.is_symbol(e) || self.ctx.as_num(e).is_some() {
            return Ok(e);
        }
        Ok(self.canonical_form(e)?.0)
    }

    /// The canonical expression of `e` and the reduced normal form it is
    /// the expression of.
    fn canonical_form(&mut self, e: Id) -> Result<(Id, RatFn)> {
        let r = self.normal(e)?;
        let r = self.reduce(&r)?;
        Ok((self.to_expr(&r)?, r))
    }

    /// `r` if its exponents are within [`MAX_EXPONENT`]; `e` names it.
    fn bounded(&self, r: RatFn, e: Id) -> Result<RatFn> {
        if degree(&r) > u64::from(MAX_EXPONENT) {
            return Err(Error::ExponentTooLarge {
                expr: crate::print::text_short(self.ctx, e),
                max: MAX_EXPONENT,
            });
        }
        Ok(r)
    }

    /// The normal form of `e`, shared with the memo: most subexpressions
    /// are met once, and a copy for the memo would cost as much as the form.
    pub fn normal(&mut self, e: Id) -> Result<Rc<RatFn>> {
        if let Some(r) = self.memo.get(&e) {
            return Ok(Rc::clone(r));
        }
        // The node's parts are copied out (children onto the stack), since
        // the normalizer interns while it works on them.
        let r = match self.ctx.node(e) {
            Node::Num(q) => RatFn::constant(q.clone()),
            Node::Param(_) | Node::Var(_) | Node::Coord { .. } => self.atom_fn(e),
            Node::Apply { .. } => self.normal_apply(e)?,
            Node::Add(xs) => {
                let xs: SmallVec<[Id; 16]> = SmallVec::from_slice(xs);
                self.normal_sum(&xs, e)?
            }
            Node::Mul(xs) => {
                let xs: SmallVec<[Id; 16]> = SmallVec::from_slice(xs);
                self.normal_product(&xs, e)?
            }
            Node::Pow(b, k) => {
                let (b, k) = (*b, k.clone());
                self.normal_pow(b, &k, e)?
            }
            &Node::Fn(f, x) => self.normal_fn(f, x, e)?,
        };
        let r = Rc::new(r);
        self.memo.insert(e, Rc::clone(&r));
        Ok(r)
    }

    /// The normal form of the product `e` of `xs`. Where no factor has a
    /// denominator, the factors of one term are multiplied into one term
    /// first and the sums after it, so that a sum is copied once, not once
    /// for every factor after it: a product of polynomials is the same
    /// polynomial in any order. Otherwise the factors are multiplied in
    /// their order, as the cancellation of denominator factors goes.
    fn normal_product(&mut self, xs: &[Id], e: Id) -> Result<RatFn> {
        let mut factors: SmallVec<[Rc<RatFn>; 16]> = SmallVec::with_capacity(xs.len());
        for &x in xs {
            factors.push(self.normal(x)?);
        }
        if factors.iter().any(|f| !f.den.is_empty()) {
            let mut acc = RatFn::constant(Rational::ONE);
            for n in &factors {
                acc = self.bounded(acc.mul(n), e)?;
            }
            return Ok(acc);
        }
        let (mut mono, mut coeff) = (Mono::one(), Rational::ONE);
        let mut sums: SmallVec<[&Poly; 4]> = SmallVec::new();
        for f in &factors {
            match f.num.0.as_slice() {
                [] => return Ok(RatFn::constant(Rational::ZERO)),
                [(m, q)] => {
                    mono = mono.mul(m);
                    coeff = coeff.mul(q);
                    // Checked at each factor, as the products of the other
                    // path are: the exponents must not overflow on the way.
                    if mono.0.iter().any(|p| p.1.unsigned_abs() > MAX_EXPONENT) {
                        return Err(Error::ExponentTooLarge {
                            expr: crate::print::text_short(self.ctx, e),
                            max: MAX_EXPONENT,
                        });
                    }
                }
                _ => sums.push(&f.num),
            }
        }
        let mut acc = RatFn::poly(Poly::term(mono, coeff));
        for s in sums {
            acc = self.bounded(RatFn::poly(acc.num.mul(s)), e)?;
        }
        Ok(acc)
    }

    /// The atom of the application `e` with its arguments canonical.
    fn normal_apply(&mut self, e: Id) -> Result<RatFn> {
        let Node::Apply { f, partials, args } = self.ctx.node(e).clone() else {
            unreachable!("an application");
        };
        let mut cargs = Vec::with_capacity(args.len());
        for &a in args.iter() {
            cargs.push(self.canonical(a)?);
        }
        let id = self.ctx.apply_partial(f, &partials, &cargs);
        Ok(self.atom_fn(id))
    }

    /// The normal form of the sum `e` of `xs`. Polynomial terms are summed
    /// in place, so that a sum of many terms costs its size rather than its
    /// size squared.
    fn normal_sum(&mut self, xs: &[Id], e: Id) -> Result<RatFn> {
        let mut polys = Vec::new();
        let mut acc = RatFn::constant(Rational::ZERO);
        for &x in xs {
            let n = self.normal(x)?;
            if n.den.is_empty() {
                polys.push(n);
            } else {
                acc = self.bounded(acc.add(&n), e)?;
            }
        }
        let poly = Poly::sum(polys.iter().map(|r| &r.num));
        self.bounded(acc.add(&RatFn::poly(poly)), e)
    }

    /// The normal form of the power `e = b^k`.
    fn normal_pow(&mut self, b: Id, k: &Rational, e: Id) -> Result<RatFn> {
        if !k.is_integer() {
            return self.radical(b, k, e);
        }
        let too_large = |ctx: &Ctx| Error::ExponentTooLarge {
            expr: crate::print::text_short(ctx, e),
            max: MAX_EXPONENT,
        };
        // A number raised to a power too large to compute stays an atom.
        if let Some(q) = self.ctx.as_num(b)
            && !k.to_i64().is_some_and(|k| q.power_is_small(k))
        {
            return Ok(self.atom_fn(e));
        }
        let nb = self.normal(b)?;
        let k = k.to_i64().filter(|&k| match nb.num.as_constant() {
            Some(c) if nb.den.is_empty() => c.power_is_small(k),
            _ => degree(&nb).saturating_mul(k.unsigned_abs()) <= u64::from(MAX_EXPONENT),
        });
        let Some(k) = k else {
            return Err(too_large(self.ctx));
        };
        nb.powi(k).ok_or_else(|| Error::DivisionByZero {
            expr: crate::print::text_short(self.ctx, e),
        })
    }

    /// The normal form of the elementary function `e = f(x)`.
    fn normal_fn(&mut self, f: Func, x: Id, e: Id) -> Result<RatFn> {
        match f {
            Func::Sin | Func::Cos if self.trig => {
                let (s, c) = self.expand_sin_cos(x)?;
                Ok(if f == Func::Sin { s } else { c })
            }
            Func::Exp if self.exponentials => self.expand_exp(x),
            Func::Sinh | Func::Cosh if self.exponentials => {
                // sinh x = (eˣ − e⁻ˣ)/2 and cosh x = (eˣ + e⁻ˣ)/2, over the
                // exponential atoms, decide cosh² − sinh² = 1 and the
                // multiple-argument formulas as the sine rules do theirs.
                let ex = self.expand_exp(x)?;
                let inv = ex.inv().ok_or_else(|| Error::DivisionByZero {
                    expr: crate::print::text_short(self.ctx, e),
                })?;
                let half = RatFn::constant(Rational::Small(1, 2));
                let sum = if f == Func::Sinh {
                    ex.add(&inv.neg())
                } else {
                    ex.add(&inv)
                };
                self.bounded(sum.mul(&half), e)
            }
            _ => {
                if matches!(f, Func::Exp | Func::Sinh | Func::Cosh) {
                    self.exp_atoms = true;
                }
                let cx = self.canonical(x)?;
                let id = self.ctx.func(f, cx)?;
                if let Node::Num(q) = self.ctx.node(id) {
                    Ok(RatFn::constant(q.clone()))
                } else {
                    Ok(self.atom_fn(id))
                }
            }
        }
    }

    /// `b^k` for a non-integer `k = p/q`: the atom `b^(1/q)` to the `p`;
    /// `e` is the power, for messages.
    fn radical(&mut self, b: Id, k: &Rational, e: Id) -> Result<RatFn> {
        let max = i64::from(MAX_EXPONENT);
        let (p, q) = match (i64::try_from(k.numer()), i64::try_from(k.denom())) {
            (Ok(p), Ok(q)) if p.abs() <= max && q <= max => (p, q),
            // A number to such a power stays an atom, like any number to a
            // power too large to compute.
            _ if self.ctx.as_num(b).is_some() => return Ok(self.atom_fn(e)),
            _ => {
                return Err(Error::ExponentTooLarge {
                    expr: crate::print::text_short(self.ctx, e),
                    max: MAX_EXPONENT,
                });
            }
        };
        let (cb, rb) = self.canonical_form(b)?;
        let root_exp = Rational::new(1, q).unwrap_or(Rational::ONE);
        let root = self.ctx.pow(cb, root_exp)?;
        if let Some(r) = self.ctx.as_num(root) {
            if !r.power_is_small(p) {
                // Like any number to a power too large to compute.
                let id = self.ctx.pow(cb, k.clone())?;
                return Ok(self.atom_fn(id));
            }
            return self
                .normal(root)?
                .powi(p)
                .ok_or_else(|| Error::DivisionByZero {
                    expr: crate::print::text_short(self.ctx, e),
                });
        }
        // `q ≤ MAX_EXPONENT` and `|p| ≤ MAX_EXPONENT` fit in a `u32`, `i32`.
        let q = q as u32;
        // A Laurent polynomial base, such as cosh x = (eˣ + e⁻ˣ)/2, is a rule
        // too: the rewrite only lowers the radical's exponent.
        let rule = rb.den.is_empty().then_some(rb.num);
        let (i, p) = self.root_atom(cb, root, q, p as i32, rule);
        Ok(RatFn::poly(Poly::term(Mono::atom(i, p), Rational::ONE)))
    }

    /// The atom for `cb^(1/q)` and the exponent that makes `cb^(p/q)` of
    /// it. A root of the same base of an order that `q` divides serves as
    /// it is (`√a = (a^(1/4))²`); roots of orders that divide `q` are
    /// rewritten to powers of the new one, so that whatever order the
    /// roots come in, powers of one base meet in one atom.
    fn root_atom(&mut self, cb: Id, root: Id, q: u32, p: i32, rule: Option<Poly>) -> (u32, i32) {
        let roots = self.radicals.get(&cb).cloned().unwrap_or_default();
        let max = i64::from(MAX_EXPONENT);
        for &(qj, j) in &roots {
            let scaled = i64::from(p) * i64::from(qj / q.max(1));
            if qj.is_multiple_of(q) && scaled.abs() <= max {
                return (j, scaled as i32);
            }
        }
        let i = self.atom(root, AtomRule::Radical { q, rule });
        for &(qj, j) in &roots {
            if q.is_multiple_of(qj) {
                self.rules[j as usize] = AtomRule::Power { of: i, k: q / qj };
                if let Some(cache) = &mut self.rule_cache
                    && let Some(entry) = square_rule(&self.rules[j as usize])
                {
                    Rc::make_mut(cache).insert(j, entry);
                }
            }
        }
        self.radicals.entry(cb).or_default().push((q, i));
        (i, p)
    }

    /// `exp x` over exponential atoms: for a polynomial argument
    /// `c₀ + Σ (pᵢ/qᵢ) mᵢ`, the product `exp(c₀) Π exp(mᵢ/qᵢ)^pᵢ`, so that
    /// `exp(x) exp(−x) = 1` and `exp(2x) = exp(x)²`. A term with a large
    /// coefficient, and an argument with a denominator, stay one atom.
    fn expand_exp(&mut self, x: Id) -> Result<RatFn> {
        let (cx, r) = self.canonical_form(x)?;
        if !r.den.is_empty() {
            let id = self.ctx.func(Func::Exp, cx)?;
            return Ok(self.atom_fn(id));
        }
        let mut out = RatFn::constant(Rational::ONE);
        let terms: Vec<(Mono, Rational)> = r
            .num
            .0
            .iter()
            .map(|(m, q)| (m.clone(), q.clone()))
            .collect();
        for (m, q) in terms {
            let me = self.mono_expr(&m)?;
            let small = |n: Option<i64>| n.filter(|n| n.unsigned_abs() <= 64);
            let p = small(i64::try_from(q.numer()).ok());
            let d = small(i64::try_from(q.denom()).ok());
            let factor = match (p, d) {
                (Some(p), Some(d)) => {
                    let k = self.ctx.frac(1, d)?;
                    let arg = self.ctx.mul(&[k, me]);
                    let id = self.ctx.func(Func::Exp, arg)?;
                    let a = self.atom_fn(id);
                    a.powi(p).ok_or_else(|| Error::DivisionByZero {
                        expr: crate::print::text_short(self.ctx, id),
                    })?
                }
                _ => {
                    let k = self.ctx.num(q);
                    let arg = self.ctx.mul(&[k, me]);
                    let id = self.ctx.func(Func::Exp, arg)?;
                    self.atom_fn(id)
                }
            };
            out = self.bounded(out.mul(&factor), x)?;
        }
        Ok(out)
    }

    /// `(sin x, cos x)` expanded over the atoms of the argument.
    fn expand_sin_cos(&mut self, x: Id) -> Result<(RatFn, RatFn)> {
        // The argument is reduced first, like any atom's, so that
        // `cos(N sin²N)` and `cos(N (1 − cos²N))` are one atom and
        // `sin(a^(3/2))`, whose normal form holds `(√a)³` before the rule
        // `(√a)² = a` makes it `a √a`, is expanded as `sin(a √a)` is.
        let nx = self.normal(x)?;
        let nx = self.reduce(&nx)?;
        let linear = nx.den.is_empty()
            && nx
                .num
                .monomials()
                .all(|m| m.is_one() || (m.0.len() == 1 && m.0[0].1 == 1));
        if !linear {
            let cx = self.to_expr(&nx)?;
            return Ok(self.sin_cos_atoms(cx));
        }
        // The sum starts from its first term's sine and cosine, which is
        // what the addition formulas give from sin 0 = 0 and cos 0 = 1.
        let mut sc: Option<(RatFn, RatFn)> = None;
        let terms: Vec<(Mono, Rational)> = nx
            .num
            .0
            .iter()
            .map(|(m, q)| (m.clone(), q.clone()))
            .collect();
        for (m, q) in terms {
            let (ts, tc) = if m.is_one() {
                let angle = self.ctx.num(q);
                self.sin_cos_atoms(angle)
            } else {
                let atom = self.atoms[m.0[0].0 as usize];
                match q.to_i64() {
                    Some(n) if n.unsigned_abs() <= 64 => {
                        let (s1, c1) = self.sin_cos_atoms(atom);
                        multiple_angle(&s1, &c1, n)
                    }
                    _ => {
                        let k = self.ctx.num(q);
                        let angle = self.ctx.mul(&[k, atom]);
                        self.sin_cos_atoms(angle)
                    }
                }
            };
            sc = Some(match sc {
                None => (ts, tc),
                Some((s, c)) => angle_sum(&s, &c, &ts, &tc),
            });
        }
        Ok(sc.unwrap_or_else(|| {
            (
                RatFn::constant(Rational::ZERO),
                RatFn::constant(Rational::ONE),
            )
        }))
    }

    /// The reduction rules of the atoms made so far, built once for each
    /// set of rules.
    fn square_rules(&mut self) -> Rc<SquareRules> {
        if let Some(r) = &self.rule_cache {
            return Rc::clone(r);
        }
        let r = Rc::new(self.build_square_rules());
        self.rule_cache = Some(Rc::clone(&r));
        r
    }

    fn build_square_rules(&self) -> SquareRules {
        let mut rules = BTreeMap::new();
        for (i, rule) in self.rules.iter().enumerate() {
            if let Some(entry) = square_rule(rule) {
                rules.insert(i as u32, entry);
            }
        }
        rules
    }

    /// Applies the reduction rules to numerator and denominator factors.
    /// A denominator factor that they reduce to zero, such as
    /// `sin²x + cos²x − 1`, is a division by zero.
    pub fn reduce(&mut self, r: &RatFn) -> Result<RatFn> {
        let rules = self.square_rules();
        if rules.is_empty() {
            return Ok(r.clone());
        }
        let mut out = RatFn::poly(r.num.reduce_squares(&rules));
        for (f, k) in &r.den {
            let g = RatFn::poly(f.reduce_squares(&rules));
            match g.powi(-i64::from(*k)) {
                Some(inv) => out = out.mul(&inv),
                None => {
                    let one = self.ctx.int(1);
                    let fe = self.poly_expr(f)?;
                    return Err(Error::DivisionByZero {
                        expr: crate::print::text_div(self.ctx, one, fe),
                    });
                }
            }
        }
        Ok(out)
    }

    /// Whether `r` is identically zero on the domain where it is defined.
    pub fn is_zero(&mut self, r: &RatFn) -> Result<bool> {
        let rules = self.square_rules();
        // Clearing negative exponents multiplies by a non-zero monomial, which
        // does not change whether the numerator vanishes, and makes the
        // reduction rules apply to every power. A rule's right-hand side may
        // bring negative exponents back (`(b^(1/5))⁵ = b` with `7^(−3/2)` in
        // `b`), met after the lifted powers were reduced; so the clearing is
        // repeated until no negative exponent is left, a few times at most.
        let mut p = r.num.clone();
        for _ in 0..8 {
            let lift = negative_exponents_cleared(&p);
            if lift.is_one() && p.is_poly() {
                break;
            }
            p = p.shift(&lift).reduce_squares(&rules);
            if p.is_zero() {
                return Ok(true);
            }
            if lift.is_one() {
                break;
            }
        }
        Ok(p.reduce_squares(&rules).is_zero())
    }

    fn mono_expr(&mut self, m: &Mono) -> Result<Id> {
        let mut fs = Vec::with_capacity(m.0.len());
        for &(a, e) in &m.0 {
            let base = self.atoms[a as usize];
            fs.push(self.ctx.powi(base, e as i64)?);
        }
        Ok(self.ctx.mul(&fs))
    }

    fn poly_expr(&mut self, p: &Poly) -> Result<Id> {
        let atoms = &self.atoms;
        let plain = p.monomials().all(|m| {
            m.0.iter()
                .all(|&(a, _)| self.ctx.is_plain_base(atoms[a as usize]))
        });
        if plain {
            return Ok(self.plain_poly_expr(p));
        }
        let mut terms = Vec::with_capacity(p.len());
        for (m, q) in &p.0 {
            // Each term of the result costs its factors and digits: the size
            // of what a computation returns is bounded with its time, so that
            // the result can be printed, parsed and proved in the same order
            // of time (a polynomial of 30,000 terms is a megabyte of text).
            if !work::charge(TERM_WORK * (1 + m.0.len() as u64 + q.words())) {
                return Ok(self.ctx.int(0));
            }
            let me = self.mono_expr(m)?;
            let k = self.ctx.num(q.clone());
            terms.push(self.ctx.mul(&[k, me]));
        }
        Ok(self.ctx.add(&terms))
    }

    /// [`Normalizer::poly_expr`] of a polynomial over plain atoms: each
    /// monomial is already a product of distinct powers and the terms are
    /// unlike, so the expression is built without collecting either again
    /// (the same nodes, at a fraction of the cost).
    fn plain_poly_expr(&mut self, p: &Poly) -> Id {
        let mut terms = Vec::with_capacity(p.len());
        let mut constant = Rational::ZERO;
        let mut factors: Vec<(Id, i64)> = Vec::new();
        for (m, q) in p.terms() {
            if !work::charge(TERM_WORK * (1 + m.0.len() as u64 + q.words())) {
                return self.ctx.int(0);
            }
            if m.is_one() {
                constant = q.clone();
                continue;
            }
            factors.clear();
            factors.extend(
                m.0.iter()
                    .map(|&(a, e)| (self.atoms[a as usize], i64::from(e))),
            );
            terms.push(self.ctx.monomial(q, &factors));
        }
        self.ctx.sum_of_unlike(&constant, terms)
    }

    /// The expression of a normal form.
    pub fn to_expr(&mut self, r: &RatFn) -> Result<Id> {
        let num = self.poly_expr(&r.num)?;
        let mut fs = vec![num];
        for (f, k) in &r.den {
            let fe = self.poly_expr(f)?;
            fs.push(self.ctx.powi(fe, -(*k as i64))?);
        }
        Ok(self.ctx.mul(&fs))
    }
}

/// The reduction rule of an atom, if it has one: the degree at which it is
/// rewritten and what that power becomes.
fn square_rule(rule: &AtomRule) -> Option<(u32, Poly)> {
    match rule {
        AtomRule::Sin(ci) => {
            let rhs = Poly::one().sub(&Poly::term(Mono::atom(*ci, 2), Rational::ONE));
            Some((2, rhs))
        }
        AtomRule::Radical { q, rule: Some(b) } => Some((*q, b.clone())),
        AtomRule::Power { of, k } => {
            let rhs = Poly::term(Mono::atom(*of, *k as i32), Rational::ONE);
            Some((1, rhs))
        }
        AtomRule::Radical { rule: None, .. } | AtomRule::Plain | AtomRule::Cos => None,
    }
}

/// The monomial that clears every negative exponent of `p`.
fn negative_exponents_cleared(p: &Poly) -> Mono {
    let content = p.mono_content();
    Mono(
        content
            .0
            .iter()
            .filter(|p| p.1 < 0)
            .map(|&(a, e)| (a, -e))
            .collect(),
    )
}

/// `(sin na, cos na)` from `(sin a, cos a)` by repeated angle addition.
/// From `sin 0 = 0` and `cos 0 = 1`: the first step of the sums is a copy.
fn multiple_angle(s1: &RatFn, c1: &RatFn, n: i64) -> (RatFn, RatFn) {
    if n == 0 {
        return (
            RatFn::constant(Rational::ZERO),
            RatFn::constant(Rational::ONE),
        );
    }
    let (mut s, mut c) = (s1.clone(), c1.clone());
    for _ in 1..n.unsigned_abs() {
        (s, c) = angle_sum(&s, &c, s1, c1);
    }
    if n < 0 { (s.neg(), c) } else { (s, c) }
}

/// `(sin(u + v), cos(u + v))` from the sines and cosines of `u` and `v`:
/// `sin u cos v + cos u sin v` and `cos u cos v − sin u sin v`.
fn angle_sum(su: &RatFn, cu: &RatFn, sv: &RatFn, cv: &RatFn) -> (RatFn, RatFn) {
    let s = su.mul(cv).add(&cu.mul(sv));
    let c = cu.mul(cv).add(&su.mul(sv).neg());
    (s, c)
}

impl Ctx {
    /// The canonical form of `e`: a single fraction over factored
    /// denominators, like terms collected, trigonometric identities applied.
    ///
    /// The canonical form decides identities, but it is not always a form to
    /// evaluate in `f64`: `cos(64 θ)` expands to a polynomial of degree 64
    /// with coefficients near 10¹⁸. Where its rounding error bound is much
    /// worse than the input's ([`Ctx::evaluates_as_well`]), the result is
    /// the input with its parts simplified instead, `cos(64 θ)` as it is.
    pub fn simplify(&mut self, e: Id) -> Result<Id> {
        if let Some(&s) = self.simplified.get(&e) {
            return Ok(s);
        }
        let r = work::budgeted(|| self.simplify_sound(e));
        let (s, fixed) = self.within_budget(r, e)?;
        self.simplified.insert(e, s);
        // A canonical form without exponentials is its own canonical form,
        // so simplifying it again returns it unchanged (the property test
        // `a_canonical_result_simplifies_to_itself`): the emitted code
        // simplifies many a derived result again, which is then a lookup.
        // A result rebuilt from simplified parts is not a fixed point (its
        // canonical form may evaluate as well as it does) and is not
        // remembered as one.
        if fixed {
            self.simplified.entry(s).or_insert(s);
        }
        Ok(s)
    }

    /// Whether `e` is a result that [`Ctx::simplify`] returned (and has not
    /// forgotten since): a caller that needs a simplified form takes it as
    /// it is. Simplifying a result rebuilt from simplified parts again
    /// redoes all the work, since it is no fixed point (tss_drag's drag
    /// forces, about 1 ms each). The answer does not depend on the map's
    /// order.
    pub fn is_simplified(&self, e: Id) -> bool {
        self.simplified.values().any(|&s| s == e)
    }

    /// The canonical form of `e` if it evaluates about as well as `e`, else
    /// `e` rebuilt from its simplified parts; whether the result is a fixed
    /// point of [`Ctx::simplify`].
    fn simplify_sound(&mut self, e: Id) -> Result<(Id, bool)> {
        let (s, fixed) = self.simplify_canonical(e)?;
        if s == e || self.evaluates_as_well(s, e).unwrap_or(true) {
            return Ok((s, fixed));
        }
        let parts: SmallVec<[Id; 16]> = SmallVec::from_slice(self.child_ids(e));
        let mut simplified = Vec::with_capacity(parts.len());
        for p in parts {
            simplified.push(self.simplify_sound(p)?.0);
        }
        Ok((self.rebuild(e, &simplified)?, false))
    }

    /// The canonical form of `e`, with exp, sinh and cosh as written where
    /// that is proved equal; whether no exponential was met, which makes
    /// the form its own canonical form.
    fn simplify_canonical(&mut self, e: Id) -> Result<(Id, bool)> {
        {
            let (kept, saw_exponentials) = self.canonical_expr(e, false)?;
            if !saw_exponentials {
                return Ok((kept, true));
            }
            // Over exponential atoms `exp(2x)` is `exp(x)²` and `cosh x` a sum
            // of two exponentials: forms that decide identities such as
            // `exp(x) exp(−x) = 1` but read worse than what was written. The
            // form with exp, sinh and cosh kept is printed when it is proved
            // equal to the one over exponential atoms; the latter also finds
            // the divisions by zero that the former cannot see.
            let (expanded, _) = self.canonical_expr(e, true)?;
            let d = self.sub(kept, expanded);
            let form = if self.is_identically_zero(d)? {
                kept
            } else {
                expanded
            };
            Ok((form, false))
        }
    }

    /// The canonical expression of `e`, with exp, sinh and cosh over
    /// exponential atoms or kept; whether any was met.
    fn canonical_expr(&mut self, e: Id, exponentials: bool) -> Result<(Id, bool)> {
        let mut n = Normalizer::new(self, true);
        if !exponentials {
            n = n.keeping_exponentials();
        }
        let r = n.normal(e)?;
        let r = n.reduce(&r)?;
        Ok((n.to_expr(&r)?, n.exp_atoms))
    }

    /// The result of a budgeted computation on `e`, or the error that names
    /// `e` and the budget it exceeded.
    fn within_budget<T>(&self, r: std::result::Result<Result<T>, u64>, e: Id) -> Result<T> {
        r.unwrap_or_else(|max| {
            Err(Error::TooLarge {
                expr: crate::print::text_short(self, e),
                max,
            })
        })
    }

    /// Expands products and powers over sums into one fraction, without
    /// trigonometric rewriting.
    pub fn expand(&mut self, e: Id) -> Result<Id> {
        let r = work::budgeted(|| {
            let mut n = Normalizer::new(self, false);
            let r = n.normal(e)?;
            n.to_expr(&r)
        });
        self.within_budget(r, e)
    }

    /// Whether `e` is identically zero (a proof, not a numeric test).
    pub fn is_identically_zero(&mut self, e: Id) -> Result<bool> {
        // A number is its own normal form: the question needs no normalizer
        // (the mass-matrix checks ask it of many a zero).
        if let Node::Num(q) = self.node(e) {
            return Ok(q.is_zero());
        }
        let r = work::budgeted(|| {
            let mut n = Normalizer::new(self, true);
            let r = n.normal(e)?;
            n.is_zero(&r)
        });
        self.within_budget(r, e)
    }
}
