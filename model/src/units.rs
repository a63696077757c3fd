//! Physical dimensions over the SI base units and the unit notation of the
//! model language (`kg/m`, `m³/s²`, `kg m² s⁻²`, `N·m`, `rad/s`, `1`).
//!
//! Only coherent SI units are accepted: the emitted code computes with bare
//! `f64` values, so a default written in km or degrees would silently be
//! off by a factor. Angles (`rad`, `sr`) are dimensionless, as in SI.

use std::fmt;
use tethys_derive::{Ctx, Func, Id, Node, Rational};

/// The SI base units, in the order of a [`Dim`]'s exponents.
pub const BASE: [&str; 7] = ["kg", "m", "s", "A", "K", "mol", "cd"];

/// A physical dimension: one rational exponent per SI base unit, so that
/// square roots of dimensional quantities keep an exact dimension.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Dim(pub [Rational; 7]);

/// A unit as the model writes it, with its dimension.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Unit {
    /// The unit as written (`kg/m`).
    pub text: String,
    /// Its dimension.
    pub dim: Dim,
}

impl Dim {
    /// A pure number (also angles).
    pub fn one() -> Dim {
        Dim(std::array::from_fn(|_| Rational::ZERO))
    }

    /// The dimension of base unit number `i` of [`BASE`].
    pub fn base(i: usize) -> Dim {
        let mut d = Dim::one();
        d.0[i] = Rational::ONE;
        d
    }

    /// A dimension from integer exponents of kg, m, s, A, K, mol, cd.
    pub fn of(e: [i64; 7]) -> Dim {
        Dim(e.map(Rational::int))
    }

    /// The dimension of energy, kg m² s⁻².
    pub fn energy() -> Dim {
        Dim::of([1, 2, -2, 0, 0, 0, 0])
    }

    /// The dimension of time, s.
    pub fn time() -> Dim {
        Dim::base(2)
    }

    /// Whether this is a pure number.
    pub fn is_one(&self) -> bool {
        self.0.iter().all(Rational::is_zero)
    }

    /// The product of two dimensions.
    pub fn mul(&self, o: &Dim) -> Dim {
        Dim(std::array::from_fn(|i| self.0[i].add(&o.0[i])))
    }

    /// Multiplies by `o` in place, touching only the base units `o` holds:
    /// most dimensions have two or three of the seven.
    fn mul_assign(&mut self, o: &Dim) {
        for (a, b) in self.0.iter_mut().zip(&o.0) {
            if !b.is_zero() {
                *a = a.add(b);
            }
        }
    }

    /// The quotient of two dimensions.
    pub fn div(&self, o: &Dim) -> Dim {
        Dim(std::array::from_fn(|i| self.0[i].sub(&o.0[i])))
    }

    /// This dimension raised to `k`.
    pub fn pow(&self, k: &Rational) -> Dim {
        Dim(std::array::from_fn(|i| self.0[i].mul(k)))
    }
}

/// Named coherent units whose dimension prints beside the base form.
const NAMED: &[(&str, [i64; 7])] = &[
    ("N", [1, 1, -2, 0, 0, 0, 0]),
    ("J", [1, 2, -2, 0, 0, 0, 0]),
    ("W", [1, 2, -3, 0, 0, 0, 0]),
    ("Pa", [1, -1, -2, 0, 0, 0, 0]),
    ("Hz", [0, 0, -1, 0, 0, 0, 0]),
    ("C", [0, 0, 1, 1, 0, 0, 0]),
    ("V", [1, 2, -3, -1, 0, 0, 0]),
    ("Ω", [1, 2, -3, -2, 0, 0, 0]),
    ("S", [-1, -2, 3, 2, 0, 0, 0]),
    ("F", [-1, -2, 4, 2, 0, 0, 0]),
    ("Wb", [1, 2, -2, -1, 0, 0, 0]),
    ("T", [1, 0, -2, -1, 0, 0, 0]),
    ("H", [1, 2, -2, -2, 0, 0, 0]),
];

impl Dim {
    /// The unit as a column header writes it: a named unit where one
    /// matches (`J`), else the base units (`kg m s⁻¹`), `1` for a pure number.
    pub fn symbol(&self) -> String {
        if self.is_one() {
            return "1".to_owned();
        }
        match self.named() {
            Some(n) => n.to_owned(),
            None => self.base_units(),
        }
    }

    /// The named unit this dimension is, if any (`J`, `N`, …).
    fn named(&self) -> Option<&'static str> {
        NAMED
            .iter()
            .find(|(_, e)| Dim::of(*e) == *self)
            .map(|(n, _)| *n)
    }

    /// The dimension in base units: `kg m² s⁻²`.
    fn base_units(&self) -> String {
        let mut parts = Vec::new();
        for (name, e) in BASE.iter().zip(&self.0) {
            if e.is_zero() {
                continue;
            }
            parts.push(match e.to_i64() {
                Some(1) => (*name).to_owned(),
                Some(k) => format!("{name}{}", signed_superscript(k)),
                None => format!("{name}^({e})"),
            });
        }
        parts.join(" ")
    }
}

impl fmt::Display for Dim {
    /// `kg m² s⁻²`, with a named unit in parentheses where one matches
    /// (`kg m² s⁻² (J)`), and `1` for a pure number.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_one() {
            return write!(f, "1 (dimensionless)");
        }
        write!(f, "{}", self.base_units())?;
        if let Some(n) = self.named() {
            write!(f, " ({n})")?;
        }
        Ok(())
    }
}

fn signed_superscript(k: i64) -> String {
    let digits = tethys_derive::print::superscript(k.unsigned_abs());
    if k < 0 {
        format!("⁻{digits}")
    } else {
        digits
    }
}

/// Decimal prefixes, to say what a scaled unit is a multiple of.
const PREFIXES: &[&str] = &[
    "k", "M", "G", "T", "h", "da", "d", "c", "m", "µ", "μ", "u", "n", "p",
];

/// The dimension of one unit symbol, or why it is refused.
fn symbol(s: &str) -> Result<Dim, String> {
    if let Some(i) = BASE.iter().position(|b| *b == s) {
        return Ok(Dim::base(i));
    }
    if matches!(s, "rad" | "sr") {
        return Ok(Dim::one());
    }
    if let Some((_, e)) = NAMED.iter().find(|(n, _)| *n == s) {
        return Ok(Dim::of(*e));
    }
    let scaled = match s {
        "g" => Some("kg"),
        "deg" | "°" => Some("rad"),
        "min" | "h" | "d" | "day" | "yr" => Some("s"),
        "au" | "AU" | "km" | "cm" | "mm" => Some("m"),
        _ => PREFIXES.iter().find_map(|p| {
            let rest = s.strip_prefix(p)?;
            (symbol(rest).is_ok() || rest == "g").then_some(if rest == "g" { "kg" } else { rest })
        }),
    };
    Err(match scaled {
        Some(coherent) => format!(
            "found the unit `{s}`, a multiple of {coherent}, expected a coherent SI unit (write the value in {coherent}), since the emitted code applies no conversion"
        ),
        None => format!(
            "found the unknown unit `{s}`, expected one of {}, rad, sr, {}, or 1",
            BASE.join(", "),
            NAMED.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
        ),
    })
}

/// A unit parser over the characters of one unit expression.
struct UnitParser<'a> {
    chars: Vec<char>,
    i: usize,
    text: &'a str,
}

const SUPERS: &str = "⁰¹²³⁴⁵⁶⁷⁸⁹";

impl UnitParser<'_> {
    fn peek(&self) -> Option<char> {
        self.chars.get(self.i).copied()
    }

    fn skip_ws(&mut self) {
        while self.peek().is_some_and(char::is_whitespace) {
            self.i += 1;
        }
    }

    /// The column (from 0, in characters) where the cursor is.
    fn at(&self) -> usize {
        self.i
    }

    /// `factor ((·|*|/| ) factor)*`, a `/` inverting the one factor after it.
    fn product(&mut self) -> Result<Dim, (usize, String)> {
        let mut d = self.factor()?;
        loop {
            self.skip_ws();
            match self.peek() {
                None | Some(')') => return Ok(d),
                Some('/') => {
                    self.i += 1;
                    d = d.div(&self.factor()?);
                }
                Some('·' | '*' | '⋅') => {
                    self.i += 1;
                    d = d.mul(&self.factor()?);
                }
                Some(_) => d = d.mul(&self.factor()?),
            }
        }
    }

    fn factor(&mut self) -> Result<Dim, (usize, String)> {
        self.skip_ws();
        let start = self.at();
        let base = match self.peek() {
            Some('(') => {
                self.i += 1;
                let d = self.product()?;
                if self.peek() != Some(')') {
                    return Err((self.at(), "expected `)` to close the unit group".into()));
                }
                self.i += 1;
                d
            }
            Some('1') => {
                self.i += 1;
                Dim::one()
            }
            Some(c) if c.is_alphabetic() || c == '°' => {
                let from = self.i;
                while self.peek().is_some_and(|c| c.is_alphabetic() || c == '°') {
                    self.i += 1;
                }
                let s: String = self.chars[from..self.i].iter().collect();
                symbol(&s).map_err(|m| (start, m))?
            }
            _ => {
                return Err((
                    start,
                    format!(
                        "found {} in the unit `{}`, expected a unit symbol such as kg, m or s",
                        self.peek()
                            .map_or("the end".to_owned(), |c| format!("`{c}`")),
                        self.text
                    ),
                ));
            }
        };
        let k = self.exponent()?;
        Ok(base.pow(&k))
    }

    /// `²`, `⁻¹`, `^2`, `^-1`, `^(1/2)` or nothing.
    fn exponent(&mut self) -> Result<Rational, (usize, String)> {
        let start = self.at();
        let bad = |this: &Self| {
            (
                start,
                format!(
                    "found a malformed exponent in the unit `{}`, expected `²`, `⁻¹` or `^2`",
                    this.text
                ),
            )
        };
        if self.peek() == Some('^') {
            self.i += 1;
            let paren = self.peek() == Some('(');
            if paren {
                self.i += 1;
            }
            let from = self.i;
            // A fraction needs parentheses, so that `m^2/s` divides by s.
            while self.peek().is_some_and(|c| {
                c.is_ascii_digit() || matches!(c, '-' | '−') || (paren && c == '/')
            }) {
                self.i += 1;
            }
            let s: String = self.chars[from..self.i].iter().collect();
            if paren {
                if self.peek() != Some(')') {
                    return Err(bad(self));
                }
                self.i += 1;
            }
            let s = s.replace('−', "-");
            let (n, d) = s.split_once('/').unwrap_or((&s, "1"));
            let (Ok(n), Ok(d)) = (n.parse::<i64>(), d.parse::<i64>()) else {
                return Err(bad(self));
            };
            return Rational::new(n, d).ok_or_else(|| bad(self));
        }
        let neg = self.peek() == Some('⁻');
        if neg {
            self.i += 1;
        }
        let mut k: i64 = 0;
        let mut any = false;
        while let Some(d) = self
            .peek()
            .and_then(|c| SUPERS.chars().position(|s| s == c))
        {
            self.i += 1;
            any = true;
            k = k
                .checked_mul(10)
                .and_then(|k| k.checked_add(d as i64))
                .ok_or_else(|| bad(self))?;
        }
        if neg && !any {
            return Err(bad(self));
        }
        if !any {
            return Ok(Rational::ONE);
        }
        Ok(Rational::int(if neg { -k } else { k }))
    }
}

/// Parses a unit such as `kg/m`, `m³ s⁻²`, `N·m`, `rad/s` or `1`. An error
/// gives the character offset into `text` where it was found.
pub fn parse_unit(text: &str) -> Result<Unit, (usize, String)> {
    let mut p = UnitParser {
        chars: text.chars().collect(),
        i: 0,
        text,
    };
    let dim = p.product()?;
    p.skip_ws();
    if p.peek().is_some() {
        return Err((
            p.at(),
            format!(
                "found `{}` in the unit `{text}`, expected a unit symbol, `/` or the end",
                p.peek().unwrap_or(' ')
            ),
        ));
    }
    Ok(Unit {
        text: text.trim().to_owned(),
        dim,
    })
}

/// Why an expression has no consistent dimension. It is returned boxed,
/// so the size difference of its variants costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum Mismatch {
    /// Two terms of one sum differ.
    Sum {
        /// One term and its dimension.
        a: (Id, Dim),
        /// Another and its dimension.
        b: (Id, Dim),
    },
    /// An elementary function of a dimensional argument.
    Argument {
        /// The function.
        f: Func,
        /// The argument and its dimension.
        arg: (Id, Dim),
    },
}

impl Mismatch {
    /// The message, with the terms printed (long ones shortened).
    pub fn describe(&self, ctx: &Ctx) -> String {
        match self {
            Mismatch::Sum { a, b } => format!(
                "the term `{}` is in {} but the term `{}` is in {}, expected every term of a sum to have one dimension",
                short(ctx, a.0),
                a.1,
                short(ctx, b.0),
                b.1
            ),
            Mismatch::Argument { f, arg } => format!(
                "the argument `{}` of {} is in {}, expected a dimensionless argument",
                short(ctx, arg.0),
                f.name(),
                arg.1
            ),
        }
    }
}

/// An expression as text, cut after 60 characters.
fn short(ctx: &Ctx, e: Id) -> String {
    let t = tethys_derive::text(ctx, e);
    if t.chars().count() <= 60 {
        t
    } else {
        format!("{} …", t.chars().take(60).collect::<String>())
    }
}

/// The dimension of every node checked so far, across calls on the same
/// context: the results of a derivation share most of their subexpressions.
///
/// Nodes are dense indices into their context, so the cache is an array by
/// node (a slot number, or none yet) rather than a hash map: looking a child
/// up and growing the cache were about a third of the units check.
#[derive(Debug, Default)]
pub struct DimCache {
    /// By node index: [`UNKNOWN`], [`PENDING`] (on the walk of the call in
    /// progress) or the index of its dimension in `known`.
    slot: Vec<u32>,
    known: Vec<Option<Dim>>,
    /// The walk's stack and its nodes in order, kept between calls so that
    /// a call that finds little new allocates nothing.
    stack: Vec<(Id, bool)>,
    walk: Vec<Id>,
    /// The applications of functions with a body that the last call met
    /// and the context holds no expansion of: expanded, they let the call
    /// be made again ([`dimension`]).
    pub missing: Vec<Id>,
}

/// A node whose dimension has not been asked for.
const UNKNOWN: u32 = u32::MAX;
/// A node on the current walk, whose dimension comes before its parents'.
const PENDING: u32 = u32::MAX - 1;

impl DimCache {
    /// A cache with room for the dimensions of `n` nodes, so that the
    /// array of dimensions, each seven exponents wide, is not copied as it
    /// grows.
    pub fn with_capacity(n: usize) -> Self {
        DimCache {
            slot: Vec::with_capacity(n),
            known: Vec::with_capacity(n),
            ..Default::default()
        }
    }

    /// The dimension of `id`, if it has been worked out.
    fn get(&self, id: Id) -> Option<&Option<Dim>> {
        let s = *self.slot.get(id.index())?;
        self.known.get(usize::try_from(s).ok()?)
    }

    /// The dimension of a child, which the walk puts before its parent.
    fn child(&self, id: Id) -> &Option<Dim> {
        self.get(id)
            .expect("a node's children are checked before it")
    }

    fn insert(&mut self, id: Id, d: Option<Dim>) {
        // A context holds fewer than u32::MAX nodes, each known at most once.
        let n = u32::try_from(self.known.len())
            .ok()
            .filter(|&n| n < PENDING)
            .expect("fewer dimensions than nodes");
        self.known.push(d);
        self.slot[id.index()] = n;
    }

    /// Marks `id` as on the current walk; false if it is known or already on it.
    fn visit(&mut self, id: Id) -> bool {
        let s = &mut self.slot[id.index()];
        if *s != UNKNOWN {
            return false;
        }
        *s = PENDING;
        true
    }

    /// Forgets the walk of a call that stopped at a mismatch, so that a later
    /// call works those nodes out again.
    fn abandon(&mut self, walk: &[Id]) {
        for &id in walk {
            if self.slot[id.index()] == PENDING {
                self.slot[id.index()] = UNKNOWN;
            }
        }
    }
}

/// The nodes of `e` whose dimension is not in `dims` yet, children before
/// parents, each marked pending: a walk that stops at known nodes, since
/// results share most of their nodes with what was checked before.
fn uncached(ctx: &Ctx, e: Id, dims: &mut DimCache) -> Vec<Id> {
    if dims.slot.len() < ctx.len() {
        dims.slot.resize(ctx.len(), UNKNOWN);
    }
    let mut out = std::mem::take(&mut dims.walk);
    out.clear();
    let mut stack = std::mem::take(&mut dims.stack);
    stack.push((e, false));
    while let Some((id, ready)) = stack.pop() {
        if ready {
            out.push(id);
            continue;
        }
        if !dims.visit(id) {
            continue;
        }
        stack.push((id, true));
        match through_definition(ctx, id) {
            Some(Some(x)) => stack.push((x, false)),
            Some(None) => dims.missing.push(id),
            None => {
                for &c in ctx.child_ids(id).iter().rev() {
                    stack.push((c, false));
                }
            }
        }
    }
    dims.stack = stack;
    out
}

/// For an application of a function with a body, `Some` of its expansion
/// if the context holds it; `None` for any other node.
fn through_definition(ctx: &Ctx, id: Id) -> Option<Option<Id>> {
    match ctx.node(id) {
        Node::Apply { f, .. } if ctx.def(*f).body.is_some() => Some(ctx.expansion(id)),
        _ => None,
    }
}

/// The dimension of `e` with its definitions expanded, given the
/// dimension of each symbol (`None` where none was declared); `Ok(None)`
/// when it depends on a symbol without one. Every sum inside `e` is checked
/// for homogeneity among its terms of known dimension, and every argument of
/// an elementary function for being a pure number.
///
/// An application of a function with a body has the dimension of its
/// expansion (none if that is zero: it vanishes from the expanded
/// expression), and a sum is checked over its terms as written, an
/// application being one term. The context holds an expansion once
/// expanded: where it holds none
/// yet, the call lists the application in `dims.missing` and returns
/// `Ok(None)`, and once the caller has expanded those it is made again.
/// The definitions are never expanded into `e` itself, which would build
/// each new result again with every definition written out.
///
/// `dims` caches the dimension of every node seen, across calls on the same
/// context; a function's body never changes once declared, so neither
/// does the dimension of an application of it.
pub fn dimension(
    ctx: &Ctx,
    e: Id,
    symbol: &dyn Fn(&Node) -> Option<Dim>,
    dims: &mut DimCache,
) -> Result<Option<Dim>, Box<Mismatch>> {
    if let Some(d) = dims.get(e) {
        return Ok(d.clone());
    }
    dims.missing.clear();
    let walk = uncached(ctx, e, dims);
    if !dims.missing.is_empty() {
        dims.abandon(&walk);
        dims.walk = walk;
        return Ok(None);
    }
    // One reservation for the walk, where a push at a time grew the array
    // of dimensions, each 7 exponents wide, by copying it several times.
    dims.known.reserve(walk.len());
    for &id in &walk {
        match node_dimension(ctx, id, symbol, dims) {
            Ok(d) => dims.insert(id, d),
            Err(m) => {
                dims.abandon(&walk);
                dims.walk = walk;
                return Err(m);
            }
        }
    }
    dims.walk = walk;
    Ok(dims.get(e).cloned().flatten())
}

/// The dimension of one node, from its children's in `dims`.
fn node_dimension(
    ctx: &Ctx,
    id: Id,
    symbol: &dyn Fn(&Node) -> Option<Dim>,
    dims: &DimCache,
) -> Result<Option<Dim>, Box<Mismatch>> {
    Ok(match ctx.node(id) {
        // Zero is a value of every dimension (`V = 0` for a free particle
        // is an energy), so it has none to check, as a symbol without a
        // unit has none.
        Node::Num(q) if q.is_zero() => None,
        Node::Num(_) => Some(Dim::one()),
        n @ (Node::Param(_) | Node::Var(_) | Node::Coord { .. }) => symbol(n),
        // A definition in the dimension of its expansion; one that expands
        // to zero, such as the derivative of a body by a parameter it does
        // not read, vanishes from the expanded expression, and so has no
        // dimension to check, as a symbol without a unit has none.
        Node::Apply { .. } if through_definition(ctx, id).is_some() => {
            match through_definition(ctx, id) {
                Some(Some(x)) if ctx.is_zero(x) => None,
                Some(Some(x)) => dims.child(x).clone(),
                _ => unreachable!("an application walked through its expansion"),
            }
        }
        // An input in its declared unit, divided by the dimension of
        // each argument it is differentiated by.
        n @ Node::Apply { partials, args, .. } => symbol(n).and_then(|d| {
            partials.iter().try_fold(d, |d, &i| {
                dims.child(args[usize::from(i)]).as_ref().map(|a| d.div(a))
            })
        }),
        Node::Pow(b, k) => dims.child(*b).as_ref().map(|d| d.pow(k)),
        // Most factors are numbers or pure numbers, and most dimensions
        // hold two or three base units: the product is accumulated in
        // place over the exponents that are not zero.
        Node::Mul(xs) => {
            let mut acc = Some(Dim::one());
            for x in xs.iter() {
                match (dims.child(*x), &mut acc) {
                    (Some(d), Some(a)) => a.mul_assign(d),
                    _ => {
                        acc = None;
                        break;
                    }
                }
            }
            acc
        }
        Node::Fn(f, x) => {
            if let Some(d) = dims.child(*x)
                && !d.is_one()
            {
                return Err(Box::new(Mismatch::Argument {
                    f: *f,
                    arg: (*x, d.clone()),
                }));
            }
            Some(Dim::one())
        }
        Node::Add(xs) => {
            let mut first: Option<(Id, Dim)> = None;
            for x in xs.iter() {
                let Some(d) = dims.child(*x) else { continue };
                match &first {
                    None => first = Some((*x, d.clone())),
                    Some((a, da)) if da != d => {
                        return Err(Box::new(Mismatch::Sum {
                            a: (*a, da.clone()),
                            b: (*x, d.clone()),
                        }));
                    }
                    Some(_) => {}
                }
            }
            // A sum with one term of known dimension has that dimension:
            // the others, if consistent at all, must share it.
            first.map(|(_, d)| d)
        }
    })
}

#[cfg(test)]
mod tests {
    //! The unit notation: what parses to which dimension, and what is refused.

    use super::*;

    fn dim(s: &str) -> Dim {
        parse_unit(s).unwrap_or_else(|e| panic!("{s}: {e:?}")).dim
    }

    #[test]
    fn column_symbols_name_a_unit_where_one_matches() {
        assert_eq!(Dim::energy().symbol(), "J");
        assert_eq!(dim("m/s").symbol(), "m s⁻¹");
        assert_eq!(dim("rad").symbol(), "1");
        assert_eq!(Dim::energy().to_string(), "kg m² s⁻² (J)");
    }

    #[test]
    fn notations_of_the_same_dimension_agree() {
        let energy = Dim::energy();
        for s in [
            "J",
            "N m",
            "N·m",
            "kg m² s⁻²",
            "kg m^2 s^-2",
            "kg m²/s²",
            "kg*m^2/s^2",
            "(kg m²)/s²",
            "W s",
        ] {
            assert_eq!(dim(s), energy, "{s}");
        }
        assert_eq!(dim("kg/m"), Dim::of([1, -1, 0, 0, 0, 0, 0]));
        assert_eq!(dim("m³/s²"), Dim::of([0, 3, -2, 0, 0, 0, 0]));
        assert_eq!(dim("rad/s"), Dim::of([0, 0, -1, 0, 0, 0, 0]));
        assert!(dim("1").is_one() && dim("rad").is_one());
        assert_eq!(dim("m^(1/2)").pow(&Rational::int(2)), dim("m"));
    }

    #[test]
    fn scaled_and_unknown_units_are_refused_with_the_coherent_one() {
        let e = parse_unit("km").unwrap_err();
        assert!(
            e.1.contains("a multiple of m") && e.1.contains("write the value in m"),
            "{e:?}"
        );
        let e = parse_unit("kg/deg").unwrap_err();
        assert_eq!(e.0, 3);
        assert!(e.1.contains("multiple of rad"), "{e:?}");
        let e = parse_unit("furlong").unwrap_err();
        assert!(e.1.contains("unknown unit `furlong`"), "{e:?}");
        for bad in ["kg^", "m⁻", "(kg", "kg )", "", "m^x"] {
            assert!(parse_unit(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn dimensions_print_with_their_named_unit() {
        assert_eq!(Dim::energy().to_string(), "kg m² s⁻² (J)");
        assert_eq!(dim("m/s²").to_string(), "m s⁻²");
        assert_eq!(dim("1").to_string(), "1 (dimensionless)");
        assert_eq!(dim("m^(3/2)").to_string(), "m^(3/2)");
    }

    const PENDULUM: &str = "model pendulum
independent t
coordinates θ = 0.1 rad
parameters m = 2 kg, l = 1.5 m, g = 9.81 m/s², k [N m]
let T = m l² θ̇²/2
let V = m g l (1 − cos θ) + k θ²/2
step E = lagrange(T, V)
";

    fn run(src: &str) -> Result<crate::Derivation, String> {
        crate::run_source("p.model", src).map_err(|e| e.to_string())
    }

    #[test]
    fn a_consistent_model_derives() {
        let d = run(PENDULUM).unwrap();
        assert_eq!(d.values["g"].unit.as_ref().unwrap().text, "m/s²");
        assert_eq!(d.values["θ"].value, Some(0.1));
    }

    #[test]
    fn an_inhomogeneous_energy_is_located_and_names_both_dimensions() {
        let e = run(&PENDULUM.replace("m g l (1 − cos θ)", "m g (1 − cos θ)")).unwrap_err();
        assert!(
            e.starts_with("p.model:6:5: `V` is not homogeneous: the term"),
            "{e}"
        );
        assert!(
            e.contains("kg m s⁻² (N)") && e.contains("kg m² s⁻² (J)"),
            "{e}"
        );
    }

    /// An application of a definition has the dimension of its body: the
    /// check reaches it through its expansion, in a sum and in a power.
    #[test]
    fn a_definition_has_the_dimension_of_its_body() {
        let with = |body: &str| {
            let src = PENDULUM
                .replace("let T", &format!("function w(θ) = {body}\nlet T"))
                .replace("m g l (1 − cos θ)", "w (1 − cos θ) + w²/(m g l)");
            run(&src)
        };
        with("m g l").unwrap();
        let e = with("m g").unwrap_err();
        assert!(e.contains("`V` is not homogeneous: the term"), "{e}");
        assert!(e.contains("kg m s⁻² (N)"), "{e}");
    }

    #[test]
    fn energies_must_be_energies() {
        let src = PENDULUM.replace("let T = m l² θ̇²/2", "let T = m l θ̇²/2");
        let e = run(&src).unwrap_err();
        assert_eq!(
            e,
            "p.model:7:19: `T` is in kg m s⁻² (N), expected an energy, kg m² s⁻² (J)"
        );
    }

    #[test]
    fn each_force_is_an_energy_per_unit_of_its_coordinate() {
        let src = PENDULUM
            .replace("k [N m]", "k [N m], Q [N]")
            .replace("lagrange(T, V)", "lagrange(T, V, Q)");
        let e = run(&src).unwrap_err();
        assert_eq!(
            e,
            "p.model:7:25: the force `Q` for θ is in kg m s⁻² (N), expected kg m² s⁻² (J): θ is dimensionless, so its force is an energy"
        );
        run(&src.replace("Q [N]", "Q [J]")).unwrap();
        // A length's force is a force.
        let src = "model cart
independent t
coordinates x = 0 m
parameters m = 1 kg, k = 4 N/m, c = 0.1 kg/s
let T = m ẋ²/2
let V = k x²/2
step E = lagrange(T, V, −c x)
";
        let e = run(src).unwrap_err();
        assert_eq!(
            e,
            "p.model:7:25: the force `−c x` for x is in kg m s⁻¹, expected kg m s⁻² (N): an energy per unit of x, which is in m"
        );
        run(&src.replace("−c x", "−c ẋ")).unwrap();
    }

    #[test]
    fn a_dimensional_argument_of_a_function_is_refused() {
        let e = run(&PENDULUM.replace("cos θ", "cos l")).unwrap_err();
        assert!(
            e.contains("the argument `l` of cos is in m, expected a dimensionless argument"),
            "{e}"
        );
    }

    /// A driving torque τ(t) declared in N m: the equation it enters is
    /// checked with it, and so is its rate, in N m/s.
    #[test]
    fn an_input_carries_its_declared_unit() {
        let src = PENDULUM
            .replace("k [N m]", "k [N m], c [s]")
            .replace("step E", "function τ(t) [N m]\nstep E")
            .replace("lagrange(T, V)", "lagrange(T, V, τ + c τ̇)");
        run(&src).unwrap();
        let e = run(&src.replace("[N m]\nstep", "[N]\nstep")).unwrap_err();
        assert!(
            e.starts_with("p.model:8:25: the force `τ + c τ̇` for θ is in kg m s⁻² (N)"),
            "{e}"
        );
        let e = run(&src.replace("c [s]", "c [1]")).unwrap_err();
        assert!(e.contains("kg m² s⁻³"), "the rate of τ is in N m/s: {e}");
    }

    /// Nothing after a function's arguments is ignored: a unit must be in
    /// brackets, on a function without a body, and be a unit.
    #[test]
    fn text_after_a_functions_arguments_is_a_unit_or_an_error() {
        let with = |decl: &str| run(&PENDULUM.replace("step E", &format!("{decl}\nstep E")));
        let e = with("function τ(t) N m").unwrap_err();
        assert_eq!(
            e,
            "p.model:7:15: found `N m` after the arguments, expected a unit in brackets such as `[N]`, `= BODY` or the end"
        );
        let e = with("function τ(t) [N m = t").unwrap_err();
        assert!(e.starts_with("p.model:7:15: found `[N m`"), "{e}");
        let e = with("function τ(t) [N m] = t").unwrap_err();
        assert!(
            e.contains("on a function with a body, expected no unit"),
            "{e}"
        );
        let e = with("function τ(t) [N furlong]").unwrap_err();
        assert!(
            e.starts_with("p.model:7:18: found the unknown unit `furlong`"),
            "{e}"
        );
    }

    #[test]
    fn symbols_without_units_are_not_checked() {
        let src = PENDULUM
            .replace("g = 9.81 m/s²", "g = 9.81")
            .replace("m g l (1 − cos θ)", "m g (1 − cos θ)");
        run(&src).unwrap();
    }
}
