//! Printers: plain text in the paper's notation (θ̇, θ′, cos²φ, fractions),
//! which [`parse`](crate::parse()) reads back, and LaTeX that renders on
//! GitHub.

use crate::expr::{Ctx, Func, Id, Node};
use crate::number::Rational;
use rustc_hash::FxHashMap as HashMap;

/// The independent variable whose derivatives print as dots; all others
/// print as primes.
pub const TIME: &str = "t";

#[derive(Clone, Copy, PartialEq, Eq)]
enum Style {
    Text,
    Latex,
}

/// Plain text in the paper's notation.
pub fn text(ctx: &Ctx, e: Id) -> String {
    let mut p = Printer {
        ctx,
        style: Style::Text,
        budget: usize::MAX,
        names: &no_names(),
        defining: None,
    };
    p.expr(e, 0)
}

/// LaTeX, for GitHub's math blocks.
pub fn latex(ctx: &Ctx, e: Id) -> String {
    let mut p = Printer {
        ctx,
        style: Style::Latex,
        budget: usize::MAX,
        names: &no_names(),
        defining: None,
    };
    p.expr(e, 0)
}

/// The written-out size of a subexpression, roughly in characters, from
/// which [`text_shared`] names it when it occurs more than once.
pub const SHARED_MIN: u64 = 32;

/// An expression printed with its repeated subexpressions named: the
/// tree of an expression can be exponentially larger than its graph (a
/// derivative of 2,422 nodes prints in 13 MB), and this form is bounded by
/// the graph, each named subexpression written out once.
#[derive(Clone, Debug)]
pub struct Shared {
    /// The named subexpressions, each after every name it uses: its name
    /// (`Q₁`, `Q₂`, … in text, `Q_{1}` in LaTeX), the node it stands for
    /// and its printed form.
    pub defs: Vec<(String, Id, String)>,
    /// The expression itself, in which the names occur.
    pub text: String,
}

/// [`text`] with every subexpression that occurs more than once and
/// writes out to at least [`SHARED_MIN`] characters printed as a name of
/// its own; the parser reads it back with the names bound
/// ([`Env::bindings`](crate::parse::Env::bindings)), one definition after
/// the other.
pub fn text_shared(ctx: &Ctx, e: Id) -> Shared {
    shared(ctx, e, Style::Text, Naming::REPEATED)
}

/// [`latex`] with repeated subexpressions named, as in [`text_shared`].
pub fn latex_shared(ctx: &Ctx, e: Id) -> Shared {
    shared(ctx, e, Style::Latex, Naming::REPEATED)
}

/// Which subexpressions [`text_shared`] names: those that occur at least
/// `uses` times as a child and write out to at least `size`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Naming {
    pub uses: u32,
    pub size: u64,
}

impl Naming {
    /// The printers' choice: repeated and large.
    pub const REPEATED: Naming = Naming {
        uses: 2,
        size: SHARED_MIN,
    };
    /// Every node with children but the root, for tests: each is then
    /// printed in the context of a name.
    #[cfg(test)]
    pub const ALL: Naming = Naming { uses: 1, size: 0 };
}

/// [`text_shared`] with the subexpressions of `naming` named.
pub(crate) fn text_named(ctx: &Ctx, e: Id, naming: Naming) -> Shared {
    shared(ctx, e, Style::Text, naming)
}

/// The size of `e` written out as a tree, roughly in characters (a node
/// counts one, a number by its length), saturating: computed over the
/// graph, so in time linear in it however large the tree.
pub fn written_size(ctx: &Ctx, e: Id) -> u64 {
    let (order, sizes, _) = tree_sizes(ctx, e);
    order.last().map_or(1, |&r| sizes[&r])
}

/// The nodes of `e`, children first; the written-out size of each; and
/// how many times each occurs as a child.
fn tree_sizes(ctx: &Ctx, e: Id) -> (Vec<Id>, HashMap<Id, u64>, HashMap<Id, u32>) {
    let order = ctx.topological(&[e]);
    let mut sizes: HashMap<Id, u64> = HashMap::default();
    let mut uses: HashMap<Id, u32> = HashMap::default();
    for &n in &order {
        // A number's words are about four bits, 1.2 digits, each.
        let own = match ctx.node(n) {
            Node::Num(q) => 1 + q.words() * 6 / 5,
            _ => 1,
        };
        let mut size = own;
        for c in ctx.children(n) {
            size = size.saturating_add(sizes[&c]);
            *uses.entry(c).or_insert(0) += 1;
        }
        sizes.insert(n, size);
    }
    (order, sizes, uses)
}

fn shared(ctx: &Ctx, e: Id, style: Style, naming: Naming) -> Shared {
    let (order, sizes, uses) = tree_sizes(ctx, e);
    let named: Vec<Id> = order
        .iter()
        .copied()
        .filter(|&n| {
            n != e
                && uses.get(&n).copied().unwrap_or(0) >= naming.uses
                && sizes[&n] >= naming.size
                && !ctx.children(n).is_empty()
        })
        .collect();
    let stem = free_stem(ctx, named.len());
    let mut names: HashMap<Id, String> = HashMap::default();
    let mut plain = Vec::with_capacity(named.len());
    for (k, &n) in named.iter().enumerate() {
        let name = format!("{stem}{}", subscript(k as u64 + 1));
        let shown = match style {
            Style::Text => name.clone(),
            Style::Latex => latex_name(&name),
        };
        names.insert(n, shown);
        plain.push(name);
    }
    let mut p = Printer {
        ctx,
        style,
        budget: usize::MAX,
        names: &names,
        defining: None,
    };
    let mut defs = Vec::with_capacity(named.len());
    for (name, &n) in plain.into_iter().zip(&named) {
        p.defining = Some(n);
        let body = p.body(n);
        defs.push((name, n, body));
    }
    p.defining = None;
    let text = p.expr(e, 0);
    Shared { defs, text }
}

/// A stem for `count` names `Q₁`, `Q₂`, … that no name or function of
/// `ctx` already has: `Q`, or `QQ`, `QQQ` … when one does.
fn free_stem(ctx: &Ctx, count: usize) -> String {
    let mut stem = "Q".to_owned();
    while (1..=count as u64).any(|k| {
        let name = format!("{stem}{}", subscript(k));
        ctx.find_name(&name).is_some() || ctx.find_func(&name).is_some()
    }) {
        stem.push('Q');
    }
    stem
}

/// The longest text of an expression that a message quotes whole.
const SHORT: usize = 120;

/// [`text`] for messages: an expression longer than 120 characters is
/// cut to its first 60 and last 40, so that an error about a huge
/// expression stays readable.
pub fn text_short(ctx: &Ctx, e: Id) -> String {
    // A message never prints more than a few thousand nodes: the tree of a
    // shared expression can be exponentially larger than its graph.
    let mut p = Printer {
        ctx,
        style: Style::Text,
        budget: 4 * SHORT,
        names: &no_names(),
        defining: None,
    };
    let s = p.expr(e, 0);
    let n = s.chars().count();
    if n <= SHORT {
        return s;
    }
    let head: String = s.chars().take(60).collect();
    let tail: String = s.chars().skip(n - 40).collect();
    format!("{head} … {tail} ({n} characters)")
}

/// `a/b` as text, without building it: for messages about divisions that
/// have no value, such as `a/0`.
pub(crate) fn text_div(ctx: &Ctx, a: Id, b: Id) -> String {
    let mut p = Printer {
        ctx,
        style: Style::Text,
        budget: usize::MAX,
        names: &no_names(),
        defining: None,
    };
    let num = p.wrap(a, P_POW);
    let den = p.wrap(b, P_POW);
    format!("{num}/{den}")
}

/// `b^k` as text, without building it: for messages about powers that have
/// no value, such as `0⁰`, `1/0²` or `√(−4)`.
pub(crate) fn text_pow(ctx: &Ctx, b: Id, k: &Rational) -> String {
    let mut p = Printer {
        ctx,
        style: Style::Text,
        budget: usize::MAX,
        names: &no_names(),
        defining: None,
    };
    if k.is_zero() {
        return format!("{}⁰", p.wrap_tight(b));
    }
    if k.is_negative() {
        return format!("1/{}", p.power(b, &k.neg()));
    }
    p.power(b, k)
}

/// `f(x)` as text, without building it: for messages about functions
/// applied outside their domain, such as `ln(−3)`.
pub(crate) fn text_fn(ctx: &Ctx, f: Func, x: Id) -> String {
    let mut p = Printer {
        ctx,
        style: Style::Text,
        budget: usize::MAX,
        names: &no_names(),
        defining: None,
    };
    p.func(f, x, None)
}

const SUPERSCRIPTS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
const SUBSCRIPTS: [char; 10] = ['₀', '₁', '₂', '₃', '₄', '₅', '₆', '₇', '₈', '₉'];

/// The subscript form of a number, as in the names `Q₁₂` of
/// [`text_shared`].
fn subscript(n: u64) -> String {
    n.to_string()
        .chars()
        .map(|c| SUBSCRIPTS[c.to_digit(10).unwrap_or(0) as usize])
        .collect()
}

/// The superscript form of a small positive integer.
pub fn superscript(n: u64) -> String {
    n.to_string()
        .chars()
        .map(|c| SUPERSCRIPTS[c.to_digit(10).unwrap_or(0) as usize])
        .collect()
}

struct Printer<'a> {
    ctx: &'a Ctx,
    style: Style,
    /// How many more nodes a message may print before the rest is elided
    /// as `…`; `usize::MAX` for the printers whose output is read back.
    budget: usize,
    /// Subexpressions printed as a name rather than written out (see
    /// [`text_shared`]); empty for the ordinary printers.
    names: &'a HashMap<Id, String>,
    /// The named subexpression whose definition is being printed: written
    /// out, though it has a name.
    defining: Option<Id>,
}

/// No names: every subexpression is written out.
fn no_names() -> HashMap<Id, String> {
    HashMap::default()
}

/// Precedence levels: a child printed below its parent's level is wrapped.
const P_ADD: u8 = 1;
const P_MUL: u8 = 2;
const P_POW: u8 = 3;
const P_ATOM: u8 = 4;

impl Printer<'_> {
    fn prec(&self, e: Id) -> u8 {
        if self.is_named(e) {
            return P_ATOM;
        }
        match self.ctx.node(e) {
            Node::Add(_) => P_ADD,
            Node::Mul(_) => P_MUL,
            Node::Num(q) if !q.is_integer() || q.is_negative() => P_MUL,
            Node::Pow(_, k) if k.is_negative() || !k.is_integer() => P_MUL,
            Node::Pow(..) => P_POW,
            Node::Fn(..) => P_POW,
            _ => P_ATOM,
        }
    }

    fn wrap(&mut self, e: Id, min: u8) -> String {
        let s = self.expr(e, min);
        if self.prec(e) < min {
            match self.style {
                Style::Text => format!("({s})"),
                Style::Latex => format!("\\left({s}\\right)"),
            }
        } else {
            s
        }
    }

    fn expr(&mut self, e: Id, _min: u8) -> String {
        if self.budget == 0 {
            return "…".to_owned();
        }
        self.budget -= 1;
        if self.is_named(e)
            && let Some(name) = self.names.get(&e)
        {
            return name.clone();
        }
        self.body(e)
    }

    /// The node `e` written out, its children printed by [`Printer::expr`].
    fn body(&mut self, e: Id) -> String {
        match self.ctx.node(e).clone() {
            Node::Num(q) => self.number(&q),
            Node::Param(n) | Node::Var(n) => self.name(self.ctx.name_str(n)),
            Node::Coord { name, order, wrt } => {
                let dots = self.ctx.name_str(wrt) == TIME;
                self.coordinate(self.ctx.name_str(name), order, dots)
            }
            Node::Apply { f, partials, args } => self.apply(f, &partials, &args),
            Node::Fn(f, x) => self.func(f, x, None),
            Node::Pow(..) | Node::Mul(_) => self.product(e),
            Node::Add(xs) => {
                let mut out = String::new();
                for (i, &t) in xs.iter().enumerate() {
                    let k = self.coefficient(t);
                    let neg = k.is_negative();
                    let body = if neg {
                        self.product_signed(t, true)
                    } else {
                        self.wrap(t, P_ADD)
                    };
                    if i == 0 {
                        if neg {
                            out.push_str(self.minus());
                        }
                        out.push_str(&body);
                    } else if neg {
                        out.push_str(match self.style {
                            Style::Text => " − ",
                            Style::Latex => " - ",
                        });
                        out.push_str(&body);
                    } else {
                        out.push_str(" + ");
                        out.push_str(&body);
                    }
                }
                out
            }
        }
    }

    fn minus(&self) -> &'static str {
        match self.style {
            Style::Text => "−",
            Style::Latex => "-",
        }
    }

    fn number(&self, q: &Rational) -> String {
        let neg = q.is_negative();
        let a = q.abs();
        let body = if a.is_integer() {
            a.to_string()
        } else {
            match self.style {
                Style::Text => format!("{}/{}", a.numer(), a.denom()),
                Style::Latex => format!("\\frac{{{}}}{{{}}}", a.numer(), a.denom()),
            }
        };
        if neg {
            format!("{}{body}", self.minus())
        } else {
            body
        }
    }

    fn name(&self, s: &str) -> String {
        match self.style {
            Style::Text => s.to_owned(),
            Style::Latex => latex_name(s),
        }
    }

    /// A function's formal parameter: a rate named as it prints (an
    /// abbreviation's `ẋ`) is written as the rate, `\dot{x}` in LaTeX.
    fn param(&self, p: &str) -> String {
        match crate::parse::derivative_parts(p) {
            Some((base, order, dots)) => self.coordinate(&base, order, dots),
            None => self.name(p),
        }
    }

    /// A coordinate or its derivative. Dots go on the letter and the
    /// subscript after them, `θ̇₁` and `\dot{\theta}_{1}`, as papers write
    /// them; primes go after the whole name, `θ₁′`.
    fn coordinate(&self, name: &str, order: u8, dots: bool) -> String {
        if order == 0 || !dots {
            return self.derivative(&self.name(name), order, dots);
        }
        match self.style {
            Style::Text => {
                let (stem, tail) = split_subscript(name);
                format!("{}{tail}", self.derivative(stem, order, dots))
            }
            Style::Latex => {
                let (base, sub) = latex_parts(name);
                let d = self.derivative(&base, order, dots);
                if sub.is_empty() {
                    d
                } else {
                    format!("{d}_{{{sub}}}")
                }
            }
        }
    }

    fn derivative(&self, base: &str, order: u8, dots: bool) -> String {
        if order == 0 {
            return base.to_owned();
        }
        match (self.style, dots) {
            (Style::Text, true) => match order {
                1 => format!("{base}\u{307}"),
                2 => format!("{base}\u{308}"),
                3 => format!("{base}\u{20db}"),
                _ => format!("{base}⁽{}⁾", superscript(order as u64)),
            },
            (Style::Text, false) => match order {
                1 => format!("{base}′"),
                2 => format!("{base}″"),
                3 => format!("{base}‴"),
                _ => format!("{base}⁽{}⁾", superscript(order as u64)),
            },
            (Style::Latex, true) => match order {
                1 => format!("\\dot{{{base}}}"),
                2 => format!("\\ddot{{{base}}}"),
                3 => format!("\\dddot{{{base}}}"),
                _ => format!("{base}^{{({order})}}"),
            },
            (Style::Latex, false) => match order {
                1..=3 => format!("{base}{}", "'".repeat(order as usize)),
                _ => format!("{base}^{{({order})}}"),
            },
        }
    }

    fn apply(&mut self, f: crate::expr::FnRef, partials: &[u8], args: &[Id]) -> String {
        let def = self.ctx.def(f);
        let fname = self.name(&def.name);
        // Arguments are left out when they are the formal parameters
        // themselves, as in `A` for `A(S, L)`, or print as them, as the rates
        // of an abbreviation `k(L, L̇, …)` do; the parser restores them.
        let default = args.len() == def.params.len()
            && args
                .iter()
                .zip(&def.params)
                .all(|(&a, p)| match self.ctx.node(a) {
                    Node::Var(n) | Node::Param(n) => self.ctx.name_str(*n) == p,
                    Node::Coord { name, order: 0, .. } => self.ctx.name_str(*name) == p,
                    Node::Coord { .. } => crate::text(self.ctx, a) == *p,
                    _ => false,
                });
        let head = if partials.is_empty() {
            fname
        } else if def.params.len() == 1 {
            // A function of time at time itself takes dots, ω̇, as a
            // coordinate does; of anything else, primes, σ′(ν).
            let dots = default && def.params[0] == TIME;
            self.coordinate(&def.name, partials.len() as u8, dots)
        } else {
            let n = partials.len();
            let mut wrt = String::new();
            let mut i = 0;
            while i < n {
                let mut j = i;
                while j < n && partials[j] == partials[i] {
                    j += 1;
                }
                let p = def
                    .params
                    .get(partials[i] as usize)
                    .map_or("?", String::as_str);
                let pn = self.param(p);
                let k = j - i;
                match self.style {
                    Style::Text => {
                        wrt.push('∂');
                        wrt.push_str(&pn);
                        if k > 1 {
                            wrt.push_str(&superscript(k as u64));
                        }
                    }
                    Style::Latex => {
                        wrt.push_str("\\partial ");
                        wrt.push_str(&pn);
                        if k > 1 {
                            wrt.push_str(&format!("^{{{k}}}"));
                        }
                    }
                }
                i = j;
            }
            match self.style {
                Style::Text => {
                    let sup = if n > 1 {
                        superscript(n as u64)
                    } else {
                        String::new()
                    };
                    format!("∂{sup}{fname}/{wrt}")
                }
                Style::Latex => {
                    let sup = if n > 1 {
                        format!("^{{{n}}}")
                    } else {
                        String::new()
                    };
                    format!("\\frac{{\\partial{sup} {fname}}}{{{wrt}}}")
                }
            }
        };
        if default {
            return head;
        }
        let parts: Vec<String> = args.iter().map(|&a| self.expr(a, 0)).collect();
        match self.style {
            Style::Text => format!("{head}({})", parts.join(", ")),
            Style::Latex => format!("{head}\\left({}\\right)", parts.join(", ")),
        }
    }

    fn func(&mut self, f: Func, x: Id, power: Option<u64>) -> String {
        let arg = if self.prec(x) == P_ATOM {
            let s = self.expr(x, 0);
            match (self.style, power) {
                (Style::Text, Some(_)) => s,
                _ => format!(" {s}"),
            }
        } else {
            match self.style {
                Style::Text => format!("({})", self.expr(x, 0)),
                Style::Latex => format!("\\left({}\\right)", self.expr(x, 0)),
            }
        };
        match self.style {
            Style::Text => {
                let sup = power.map(superscript).unwrap_or_default();
                format!("{}{sup}{arg}", f.name())
            }
            Style::Latex => {
                let name = match f {
                    Func::Sin => "\\sin",
                    Func::Cos => "\\cos",
                    Func::Ln => "\\ln",
                    Func::Exp => "\\exp",
                    Func::Sinh => "\\sinh",
                    Func::Cosh => "\\cosh",
                    Func::Acos => "\\arccos",
                    Func::Acosh => "\\operatorname{arcosh}",
                };
                let sup = power.map(|p| format!("^{{{p}}}")).unwrap_or_default();
                format!("{name}{sup}{arg}")
            }
        }
    }

    /// A power with a positive exponent.
    fn power(&mut self, b: Id, k: &Rational) -> String {
        if k.is_one() {
            return self.wrap(b, P_POW);
        }
        if let (Node::Fn(f, x), Some(n)) = (self.ctx.node(b).clone(), k.to_i64())
            && (2..=9).contains(&n)
            && !self.is_named(b)
        {
            return self.func(f, x, Some(n as u64));
        }
        if *k == Rational::Small(1, 2) {
            return match self.style {
                Style::Text => format!("√{}", self.wrap_tight(b)),
                Style::Latex => format!("\\sqrt{{{}}}", self.expr(b, 0)),
            };
        }
        let base = self.wrap_tight(b);
        match (self.style, k.to_i64()) {
            (Style::Text, Some(n)) => format!("{base}{}", superscript(n as u64)),
            (Style::Text, None) => format!("{base}^({k})"),
            (Style::Latex, Some(n)) => format!("{base}^{{{n}}}"),
            (Style::Latex, None) => format!("{base}^{{{}/{}}}", k.numer(), k.denom()),
        }
    }

    /// A base for `^` and `√`: anything but a plain symbol is wrapped. A
    /// partial derivative `∂A/∂x` is wrapped too, since `∂A/∂x²` reads as
    /// the second derivative.
    fn wrap_tight(&mut self, b: Id) -> String {
        let s = self.expr(b, 0);
        let atomic = self.is_named(b)
            || match self.ctx.node(b) {
                Node::Param(_) | Node::Var(_) | Node::Coord { .. } => true,
                Node::Apply { f, partials, .. } => {
                    partials.is_empty() || self.ctx.def(*f).params.len() == 1
                }
                Node::Num(q) => q.is_integer() && !q.is_negative(),
                _ => false,
            };
        if atomic {
            s
        } else {
            match self.style {
                Style::Text => format!("({s})"),
                Style::Latex => format!("\\left({s}\\right)"),
            }
        }
    }

    fn product(&mut self, e: Id) -> String {
        let k = coefficient(self.ctx, e);
        if k.is_negative() {
            format!("{}{}", self.minus(), self.product_signed(e, true))
        } else {
            self.product_signed(e, false)
        }
    }

    /// A product, printed as `num / den`; with `abs`, a negative
    /// coefficient is printed without its sign.
    fn product_signed(&mut self, e: Id, abs: bool) -> String {
        let factors: Vec<Id> = match self.ctx.node(e) {
            Node::Mul(xs) => xs.to_vec(),
            _ => vec![e],
        };
        let mut coeff = Rational::ONE;
        let mut num: Vec<(Id, Rational)> = Vec::new();
        let mut den: Vec<(Id, Rational)> = Vec::new();
        for f in factors {
            match self.ctx.node(f) {
                _ if self.is_named(f) => num.push((f, Rational::ONE)),
                Node::Num(q) => coeff = coeff.mul(q),
                Node::Pow(b, k) if k.is_negative() => den.push((*b, k.neg())),
                Node::Pow(b, k) => num.push((*b, k.clone())),
                _ => num.push((f, Rational::ONE)),
            }
        }
        if abs {
            coeff = coeff.abs();
        }
        let (cn, cd) = numerator_denominator(&coeff);
        let mut top: Vec<String> = Vec::new();
        if !cn.is_one() || num.is_empty() {
            top.push(self.number(&cn));
        }
        for (b, k) in &num {
            // `power` wraps a sum in parentheses, as a product needs.
            let s = self.power(*b, k);
            top.push(s);
        }
        let mut bottom: Vec<String> = Vec::new();
        if let Some(cd) = cd {
            bottom.push(cd);
        }
        for (b, k) in &den {
            bottom.push(self.power(*b, k));
        }
        let sep = match self.style {
            Style::Text => " ",
            Style::Latex => " ",
        };
        let top_s = top.join(sep);
        if bottom.is_empty() {
            return top_s;
        }
        let bottom_s = bottom.join(sep);
        match self.style {
            Style::Text => {
                // `d/d…` would read as the operator d/dt, so a numerator
                // that ends in the name `d` (`d`, `sinh d`) is parenthesised.
                let t = if top.len() > 1 || ends_in_lone_d(&top_s) {
                    format!("({top_s})")
                } else {
                    top_s
                };
                let b = if bottom.len() > 1 {
                    format!("({bottom_s})")
                } else {
                    bottom_s
                };
                format!("{t}/{b}")
            }
            Style::Latex => format!("\\frac{{{top_s}}}{{{bottom_s}}}"),
        }
    }
}

impl Printer<'_> {
    /// Whether `e` prints as its name.
    fn is_named(&self, e: Id) -> bool {
        self.defining != Some(e) && self.names.contains_key(&e)
    }

    /// The numeric coefficient of a term as printed: a named term has none.
    fn coefficient(&self, e: Id) -> Rational {
        if self.is_named(e) {
            Rational::ONE
        } else {
            coefficient(self.ctx, e)
        }
    }
}

/// The numerator of `q` as a number and its denominator as printed, `None`
/// for one; a small number without the big integers of the general case.
fn numerator_denominator(q: &Rational) -> (Rational, Option<String>) {
    if let Rational::Small(n, d) = q {
        return (Rational::int(*n), (*d != 1).then(|| d.to_string()));
    }
    let d = q.denom();
    let d = (d != 1.into()).then(|| d.to_string());
    (Rational::from_big(q.numer(), 1.into()), d)
}

/// The numeric coefficient of a term.
fn coefficient(ctx: &Ctx, e: Id) -> Rational {
    match ctx.node(e) {
        Node::Num(q) => q.clone(),
        Node::Mul(xs) => match ctx.node(xs[0]) {
            Node::Num(q) => q.clone(),
            _ => Rational::ONE,
        },
        _ => Rational::ONE,
    }
}

/// A name split before its subscript: `θ₁` → (`θ`, `₁`), `x_tip` →
/// (`x`, `_tip`), `θ` → (`θ`, ``).
fn split_subscript(s: &str) -> (&str, &str) {
    let at = s
        .char_indices()
        .skip(1)
        .find(|&(_, c)| c == '_' || "₀₁₂₃₄₅₆₇₈₉".contains(c))
        .map_or(s.len(), |(i, _)| i);
    s.split_at(at)
}

/// The LaTeX form of a name in the text notation: Greek letters, tildes,
/// subscripts after `_` or as subscript digits.
pub fn latex_name(s: &str) -> String {
    let (base, sub) = latex_parts(s);
    if sub.is_empty() {
        base
    } else {
        format!("{base}_{{{sub}}}")
    }
}

/// The LaTeX base and subscript (without `_{…}`) of a name.
fn latex_parts(s: &str) -> (String, String) {
    let mut base = String::new();
    let mut sub = String::new();
    let mut tilde = false;
    let mut in_sub = false;
    for c in s.chars() {
        if c == '\u{303}' {
            tilde = true;
            continue;
        }
        if c == '_' {
            in_sub = true;
            continue;
        }
        // The subscript digits ₀ … ₉ are consecutive code points.
        if ('₀'..='₉').contains(&c) {
            sub.push(char::from(b'0' + (u32::from(c) - u32::from('₀')) as u8));
            continue;
        }
        let out = if in_sub { &mut sub } else { &mut base };
        match greek(c) {
            Some(g) => {
                out.push_str(g);
                out.push(' ');
            }
            None => out.push(c),
        }
    }
    let base = base.trim_end().to_owned();
    let base = if tilde {
        format!("\\tilde{{{base}}}")
    } else {
        base
    };
    let base = if base.chars().count() > 1 && !base.starts_with('\\') {
        format!("\\mathrm{{{base}}}")
    } else {
        base
    };
    (base, sub.trim_end().to_owned())
}

fn greek(c: char) -> Option<&'static str> {
    Some(match c {
        'α' => "\\alpha",
        'β' => "\\beta",
        'γ' => "\\gamma",
        'δ' => "\\delta",
        'ε' => "\\varepsilon",
        'θ' => "\\theta",
        'λ' => "\\lambda",
        'μ' => "\\mu",
        'ν' => "\\nu",
        'π' => "\\pi",
        'ρ' => "\\rho",
        'σ' => "\\sigma",
        'τ' => "\\tau",
        'φ' => "\\varphi",
        'ω' => "\\omega",
        'ζ' => "\\zeta",
        'η' => "\\eta",
        'ι' => "\\iota",
        'κ' => "\\kappa",
        'ξ' => "\\xi",
        'υ' => "\\upsilon",
        'χ' => "\\chi",
        'ψ' => "\\psi",
        'ϑ' => "\\vartheta",
        'ϕ' => "\\phi",
        'ℓ' => "\\ell",
        'Γ' => "\\Gamma",
        'Θ' => "\\Theta",
        'Λ' => "\\Lambda",
        'Ξ' => "\\Xi",
        'Π' => "\\Pi",
        'Σ' => "\\Sigma",
        'Φ' => "\\Phi",
        'Ψ' => "\\Psi",
        'Ω' => "\\Omega",
        'Δ' => "\\Delta",
        _ => return None,
    })
}

/// Whether `s` ends in the name `d` on its own, as `d` and `sinh d` do and
/// `Nd` or `∂d` do not: followed by `/d`, it would read as d/d….
fn ends_in_lone_d(s: &str) -> bool {
    let Some(rest) = s.strip_suffix('d') else {
        return false;
    };
    rest.chars()
        .next_back()
        .is_none_or(|c| c == ' ' || c == '(' || c == ',')
}
