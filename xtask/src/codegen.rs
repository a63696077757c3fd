//! Emits straight-line, allocation-free Rust functions from engine expressions.
//!
//! A [`FnSpec`] names the function, binds the engine's symbols (and opaque
//! function applications) to Rust expressions and lists the expressions to
//! compute. [`emit`] shares every subexpression used more than once through a
//! `let tN = …;` binding, computes a sine and a cosine of the same argument
//! with one `sin_cos`, turns small integer powers into multiplications and
//! folds rational constants into `f64` literals. [`render_file`] parses the
//! emitted items and formats them with prettyplease behind a `@generated`
//! header.
//!
//! The output depends only on the expressions' structure and the order of the
//! engine's topological walk, so emitting the same model twice gives
//! byte-identical text.

use crate::tree;
use anyhow::{Context, Result, bail, ensure};
use proc_macro2::{Ident, Literal, Span, TokenStream, TokenTree};
use quote::{ToTokens, format_ident, quote};
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::collections::BTreeSet;
use syn::Expr;
use tethys_derive::{Ctx, Func, Id, Node, Rational};

/// The largest integer power written out as repeated multiplication; larger
/// ones fall back to `powi`, since a chain of dozens of factors would be both
/// slower and less accurate than the library routine.
const MAX_CHAIN: i64 = 16;

/// One argument of the emitted function's signature.
#[derive(Clone, Debug)]
pub struct Arg {
    /// The argument's name, a snake-case identifier. An argument that no used
    /// input refers to is emitted with a leading underscore, so the generated
    /// code has no unused variables.
    pub name: String,
    /// Its type, e.g. `quote!(&nalgebra::SVector<f64, 6>)` or `quote!(f64)`.
    pub ty: TokenStream,
}

impl Arg {
    /// An argument `name: ty`.
    pub fn new(name: &str, ty: TokenStream) -> Self {
        Self {
            name: name.to_owned(),
            ty,
        }
    }
}

/// Binds an engine node (a parameter, variable, coordinate or opaque function
/// application) to a value available at run time.
#[derive(Clone, Debug)]
pub struct Input {
    /// The engine node the value stands for.
    pub node: Id,
    /// The local the value is read into, a snake-case identifier such as
    /// `theta_dot`. Names of the form `t<digits>` are reserved for
    /// temporaries.
    pub local: String,
    /// The Rust expression giving the value (`x[1]`, `p.mu2`, `nu`). When it
    /// is the bare identifier `local`, no `let` is emitted.
    pub value: TokenStream,
}

impl Input {
    /// Binds `node` to the local `local`, read from `value`.
    pub fn new(node: Id, local: &str, value: TokenStream) -> Self {
        Self {
            node,
            local: local.to_owned(),
            value,
        }
    }

    /// Whether the value is the bare identifier `local`, which needs no
    /// `let` (the same test as comparing the value's text with `local`,
    /// without printing it).
    fn is_bare(&self) -> bool {
        let mut tokens = self.value.clone().into_iter();
        matches!(
            (tokens.next(), tokens.next()),
            (Some(TokenTree::Ident(i)), None) if i == self.local
        )
    }

    /// Binds `node` to a function argument (or other identifier in scope) of
    /// the same name.
    pub fn ident(node: Id, name: &str) -> Self {
        let value = Ident::new(name, Span::call_site()).into_token_stream();
        Self::new(node, name, value)
    }
}

/// The shape of the emitted function's result.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Output {
    /// A single `f64`; needs exactly one output expression.
    Scalar,
    /// A tuple `(f64, …)` of every output in order.
    Tuple,
    /// An array `[f64; N]`.
    Array,
    /// A column vector `nalgebra::SVector<f64, N>`.
    Vector,
    /// A matrix `nalgebra::SMatrix<f64, R, C>`, outputs given row by row.
    Matrix {
        /// Number of rows.
        rows: usize,
        /// Number of columns.
        cols: usize,
    },
}

/// Everything [`emit`] needs to write one function.
#[derive(Clone, Debug)]
pub struct FnSpec {
    /// The function's name, a snake-case identifier.
    pub name: String,
    /// Documentation lines, e.g. the equation number and the model line.
    pub doc: Vec<String>,
    /// The signature's arguments, in order.
    pub args: Vec<Arg>,
    /// The bindings of engine symbols to run-time values.
    pub inputs: Vec<Input>,
    /// The expressions to compute, with definitions already expanded.
    pub outputs: Vec<Id>,
    /// How the outputs are returned.
    pub output: Output,
    /// Extra attributes for the item, such as `quote!(#[inline])`.
    pub attrs: Vec<TokenStream>,
}

/// Operator precedence of an emitted expression, loosest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    /// `a + b`, `a - b`.
    Sum,
    /// `a * b`, `a / b`.
    Product,
    /// `-a`.
    Unary,
    /// Identifiers, literals, method calls and parenthesised expressions.
    Postfix,
}

/// An emitted expression and what its parent needs to know to place it.
///
/// The expression is syn's tree, built directly: the tree that parsing its
/// tokens would give (`tree::expr`), so that prettyplease formats it alike,
/// without the tokens and their parse.
#[derive(Clone)]
struct Code {
    expr: Expr,
    prec: Prec,
    /// How to spell the expression as a method receiver when it is a bare
    /// literal, which needs an `_f64` suffix there (`2.0_f64.sqrt()`): its
    /// magnitude, and how many times it is negated (`(-2.0_f64).sqrt()`).
    recv: Option<(usize, f64)>,
    /// Whether the expression starts with a method call on a literal, which a
    /// leading minus must not touch (`-2.0_f64.sqrt()` reads as `-(2.0.sqrt())`
    /// and clippy flags it).
    lit_method: bool,
}

impl Code {
    fn new(expr: Expr, prec: Prec) -> Self {
        Self {
            expr,
            prec,
            recv: None,
            lit_method: false,
        }
    }

    fn ident(name: &Ident) -> Self {
        Self::new(tree::ident_expr(name.clone()), Prec::Postfix)
    }

    /// The expression in parentheses unless it binds at least as tightly as
    /// `min`.
    fn at_least(self, min: Prec) -> Expr {
        if self.prec >= min {
            self.expr
        } else {
            tree::paren(self.expr)
        }
    }

    /// The expression as the receiver of a method call.
    fn receiver(self) -> Result<Expr> {
        if let Some((negs, mag)) = self.recv {
            let mut r = float_literal(mag, true)?;
            for _ in 0..negs {
                r = tree::paren(tree::neg(r));
            }
            return Ok(r);
        }
        Ok(self.at_least(Prec::Postfix))
    }

    /// `self.name(args)`.
    fn method(self, name: &str, args: Vec<Expr>) -> Result<Code> {
        let lit_method = self.recv.is_some() || self.lit_method;
        let recv = self.receiver()?;
        Ok(Code {
            expr: tree::method(recv, name, args),
            prec: Prec::Postfix,
            recv: None,
            lit_method,
        })
    }

    /// `-self`, parenthesised only where the minus would otherwise bind to
    /// the wrong operand or double up.
    fn neg(self) -> Code {
        if let Some((negs, mag)) = self.recv {
            // A negative literal receiver needs its suffix and parentheses.
            return Code {
                recv: Some((negs + 1, mag)),
                ..Code::new(tree::neg(self.expr), Prec::Unary)
            };
        }
        if self.lit_method || self.prec == Prec::Sum || self.prec == Prec::Unary {
            return Code::new(tree::neg(tree::paren(self.expr)), Prec::Unary);
        }
        // `-a * b` parses as `(-a) * b`, which is exactly `-(a * b)` in IEEE
        // arithmetic, so a product keeps its product precedence; its tree
        // negates the product's first factor, as the parse of its tokens does.
        if self.prec == Prec::Product {
            return Code::new(tree::neg_leftmost(self.expr), Prec::Product);
        }
        Code::new(tree::neg(self.expr), Prec::Unary)
    }
}

/// An expression together with a pending sign, so that a sum can subtract
/// a negative term instead of adding its negation.
struct Signed {
    neg: bool,
    code: Code,
}

impl Signed {
    fn pos(code: Code) -> Self {
        Self { neg: false, code }
    }

    fn plain(self) -> Code {
        if self.neg { self.code.neg() } else { self.code }
    }
}

/// `a * b * …`, each factor parenthesised unless it is postfix.
fn times(parts: Vec<Code>) -> Expr {
    let mut parts = parts.into_iter();
    let first = parts.next().expect("a product has a factor");
    let mut e = first.at_least(Prec::Postfix);
    for c in parts {
        e = tree::binary(e, '*', c.at_least(Prec::Postfix));
    }
    e
}

/// The shortest round-trip spelling of `v`, which is deterministic and never
/// has more digits than an `f64` holds.
fn float_literal(v: f64, suffixed: bool) -> Result<Expr> {
    ensure!(v.is_finite(), "constant {v} is not finite");
    ensure!(v >= 0.0, "internal error: negative literal {v}");
    let mut s = format!("{v:?}");
    if suffixed {
        s.push_str("_f64");
    }
    let lit: Literal = s
        .parse()
        .map_err(|e| anyhow::anyhow!("cannot spell {v} as a literal: {e}"))?;
    Ok(tree::lit(lit))
}

/// A constant, with its sign kept apart.
fn constant(v: f64) -> Result<Signed> {
    let neg = v.is_sign_negative() && v != 0.0;
    let mag = v.abs();
    if let Some((name, _)) = STD_CONSTANTS
        .iter()
        .find(|(_, c)| c.to_bits() == mag.to_bits())
    {
        // Clippy rejects a literal spelling of a std constant, and the named
        // constant is the same bits.
        let path = tree::path(&["std", "f64", "consts", name]);
        return Ok(Signed {
            neg,
            code: Code::new(path, Prec::Postfix),
        });
    }
    Ok(Signed {
        neg,
        code: Code {
            expr: float_literal(mag, false)?,
            prec: Prec::Postfix,
            recv: Some((0, mag)),
            lit_method: false,
        },
    })
}

/// The constants of [`STD_CONSTANTS`] spelled as `{:?}` does.
static STD_DIGITS: std::sync::LazyLock<Vec<String>> = std::sync::LazyLock::new(|| {
    STD_CONSTANTS
        .iter()
        .map(|(_, c)| format!("{c:?}"))
        .collect()
});

/// The standard library's constants, which clippy's `approx_constant` lint
/// wants spelled by name.
const STD_CONSTANTS: [(&str, f64); 19] = [
    ("E", std::f64::consts::E),
    ("FRAC_1_PI", std::f64::consts::FRAC_1_PI),
    ("FRAC_1_SQRT_2", std::f64::consts::FRAC_1_SQRT_2),
    ("FRAC_2_PI", std::f64::consts::FRAC_2_PI),
    ("FRAC_2_SQRT_PI", std::f64::consts::FRAC_2_SQRT_PI),
    ("FRAC_PI_2", std::f64::consts::FRAC_PI_2),
    ("FRAC_PI_3", std::f64::consts::FRAC_PI_3),
    ("FRAC_PI_4", std::f64::consts::FRAC_PI_4),
    ("FRAC_PI_6", std::f64::consts::FRAC_PI_6),
    ("FRAC_PI_8", std::f64::consts::FRAC_PI_8),
    ("LN_10", std::f64::consts::LN_10),
    ("LN_2", std::f64::consts::LN_2),
    ("LOG10_E", std::f64::consts::LOG10_E),
    ("LOG2_E", std::f64::consts::LOG2_E),
    ("LOG2_10", std::f64::consts::LOG2_10),
    ("LOG10_2", std::f64::consts::LOG10_2),
    ("PI", std::f64::consts::PI),
    ("SQRT_2", std::f64::consts::SQRT_2),
    ("TAU", std::f64::consts::TAU),
];

/// What kind of power a `Pow` node is, for emission.
enum PowForm {
    /// `b^n` for a small integer `n ≠ 0`.
    Int(i64),
    /// `b^(k/2)` for a small odd `k`: `|k| div 2` copies of `b` and a root.
    Half(i64),
    /// Anything else, through `powi`/`powf`.
    General,
}

fn pow_form(e: &Rational) -> PowForm {
    match e {
        Rational::Small(n, 1) if n.abs() <= MAX_CHAIN => PowForm::Int(*n),
        Rational::Small(k, 2) if k.abs() <= 2 * MAX_CHAIN + 1 => PowForm::Half(*k),
        _ => PowForm::General,
    }
}

/// Whether the power repeats its base, so that a compound base must be
/// computed once into a temporary.
fn repeats_base(e: &Rational) -> bool {
    match pow_form(e) {
        PowForm::Int(n) => n.abs() >= 2,
        PowForm::Half(k) => k.abs() >= 3,
        PowForm::General => false,
    }
}

/// One `let` of an emitted body: the names it binds (one, the pair of a
/// `sin_cos`, or the two pairs of a `sin_cos2`) and the value.
struct Let {
    names: Vec<Ident>,
    value: Expr,
}

impl Let {
    /// The statement as syn parses it.
    fn stmt(self) -> syn::Stmt {
        let pat = |ident: Ident| {
            syn::Pat::Ident(syn::PatIdent {
                attrs: Vec::new(),
                by_ref: None,
                mutability: None,
                ident,
                subpat: None,
            })
        };
        let tuple = |elems: Vec<syn::Pat>| {
            syn::Pat::Tuple(syn::PatTuple {
                attrs: Vec::new(),
                paren_token: Default::default(),
                elems: elems.into_iter().collect(),
            })
        };
        let mut names = self.names;
        let pat = match names.len() {
            1 => pat(names.remove(0)),
            4 => {
                let second = names.split_off(2);
                tuple(vec![
                    tuple(names.into_iter().map(pat).collect()),
                    tuple(second.into_iter().map(pat).collect()),
                ])
            }
            _ => tuple(names.into_iter().map(pat).collect()),
        };
        syn::Stmt::Local(syn::Local {
            attrs: Vec::new(),
            let_token: Default::default(),
            pat,
            init: Some(syn::LocalInit {
                eq_token: Default::default(),
                expr: Box::new(self.value),
                diverge: None,
            }),
            semi_token: Default::default(),
        })
    }
}

/// The state of one emission.
struct Emitter<'a> {
    ctx: &'a Ctx,
    /// The local (or temporary) each input or shared node is referenced by.
    names: HashMap<Id, Ident>,
    /// Inputs, by node.
    inputs: HashMap<Id, usize>,
    /// Expressions of nodes computed inline, waiting for their one use.
    inline: HashMap<Id, Signed>,
    /// Unnamed powers as numerator and denominator factors, waiting for
    /// their one use: a product splices them into its own factors.
    pow_parts: HashMap<Id, (Vec<Code>, Vec<Code>)>,
    /// Statements emitted so far.
    stmts: Vec<Let>,
    /// The name of the last statement when it is a simple `let`, so a
    /// scalar function does not end in `let t = …; t`.
    last_let: Option<Ident>,
    next_temp: usize,
    /// Every literal emitted, to decide whether `approx_constant` can fire.
    literals: Vec<f64>,
    /// The code of each constant's magnitude emitted so far, by its bits.
    /// Only looked up, never iterated.
    constants: HashMap<u64, Code>,
}

impl Emitter<'_> {
    fn describe(&self, id: Id) -> String {
        tethys_derive::text(self.ctx, id)
    }

    fn is_atom(&self, id: Id) -> bool {
        self.inputs.contains_key(&id) || matches!(self.ctx.node(id), Node::Num(_))
    }

    fn temp(&mut self) -> Ident {
        let t = format_ident!("t{}", self.next_temp);
        self.next_temp += 1;
        t
    }

    fn lit(&mut self, v: f64) -> Result<Signed> {
        self.literals.push(v.abs());
        // A function repeats its few coefficients hundreds of times; each
        // magnitude is spelled and parsed into a literal once.
        let mag = v.abs().to_bits();
        if let Some(code) = self.constants.get(&mag) {
            let neg = v.is_sign_negative() && v != 0.0;
            return Ok(Signed {
                neg,
                code: code.clone(),
            });
        }
        let c = constant(v)?;
        self.constants.insert(mag, c.code.clone());
        Ok(c)
    }

    /// The expression for an already-visited node: its name, its literal, or
    /// its inline code (consumed, since an unnamed node has one use).
    fn take(&mut self, id: Id) -> Result<Signed> {
        if let Some(n) = self.names.get(&id) {
            return Ok(Signed::pos(Code::ident(n)));
        }
        if let Node::Num(q) = self.ctx.node(id) {
            return self.lit(q.to_f64());
        }
        if let Some((num, den)) = self.pow_parts.remove(&id) {
            return self.product(1.0, false, num, den);
        }
        self.inline.remove(&id).with_context(|| {
            format!(
                "internal error: {} used before it is computed",
                self.describe(id)
            )
        })
    }

    /// Pushes the factors that node `id` contributes to a product: an unnamed
    /// power is written out into the numerator or denominator.
    fn push_factor(
        &mut self,
        id: Id,
        neg: &mut bool,
        num: &mut Vec<Code>,
        den: &mut Vec<Code>,
    ) -> Result<()> {
        if let Some((n, d)) = self.pow_parts.remove(&id) {
            num.extend(n);
            den.extend(d);
            return Ok(());
        }
        let s = self.take(id)?;
        *neg ^= s.neg;
        num.push(s.code);
        Ok(())
    }

    fn push_pow(
        &mut self,
        id: Id,
        b: Id,
        e: &Rational,
        num: &mut Vec<Code>,
        den: &mut Vec<Code>,
    ) -> Result<()> {
        if let Node::Num(q) = self.ctx.node(b)
            && let PowForm::Half(k) = pow_form(e)
        {
            // A root of a constant is folded here: `sqrt` is correctly rounded
            // and repeated multiplication is exact IEEE arithmetic, so the
            // literal is the same on every machine.
            let q = q.to_f64();
            ensure!(
                q >= 0.0,
                "square root of the negative constant {q} in {}",
                self.describe(id)
            );
            let r = q.sqrt();
            let mut v = r;
            for _ in 0..(k.abs() - 1) / 2 {
                v *= q;
            }
            let c = self.lit(v)?.code;
            if k < 0 {
                den.push(c)
            } else {
                num.push(c)
            }
            return Ok(());
        }
        match pow_form(e) {
            PowForm::Int(n) => {
                let base = self.base(b)?;
                let side = if n < 0 { den } else { num };
                for _ in 0..n.abs() {
                    side.push(base.clone());
                }
            }
            PowForm::Half(k) => {
                let base = self.base(b)?;
                let root = base.clone().method("sqrt", Vec::new())?;
                let side = if k < 0 { den } else { num };
                for _ in 0..(k.abs() - 1) / 2 {
                    side.push(base.clone());
                }
                side.push(root);
            }
            PowForm::General => {
                let base = self.take(b)?.plain();
                let code = if let Some(n) = e.to_i64().and_then(|n| i32::try_from(n).ok()) {
                    base.method("powi", vec![tree::lit(Literal::i32_unsuffixed(n))])?
                } else {
                    let x = e.to_f64();
                    self.literals.push(x.abs());
                    let lit = float_literal(x.abs(), false)?;
                    let arg = if x < 0.0 { tree::neg(lit) } else { lit };
                    base.method("powf", vec![arg])?
                };
                num.push(code);
            }
        }
        Ok(())
    }

    /// The base of a power. A base that is repeated is named or atomic, so
    /// cloning its code does not duplicate work; otherwise it is consumed.
    fn base(&mut self, b: Id) -> Result<Code> {
        Ok(self.take(b)?.plain())
    }

    /// `k · num / den`, with the sign of `k` kept apart.
    fn product(&mut self, k: f64, mut neg: bool, num: Vec<Code>, den: Vec<Code>) -> Result<Signed> {
        if k < 0.0 {
            neg = !neg;
        }
        let k = k.abs();
        let mut parts: Vec<Code> = Vec::new();
        if k != 1.0 || num.is_empty() {
            parts.push(self.lit(k)?.code);
        }
        parts.extend(num);
        if den.is_empty() && parts.len() == 1 {
            let code = parts.pop().expect("one part");
            return Ok(Signed { neg, code });
        }
        let lit_method = parts[0].lit_method;
        let mut e = times(parts);
        if !den.is_empty() {
            let d = if den.len() == 1 {
                den.into_iter()
                    .next()
                    .expect("one factor")
                    .at_least(Prec::Postfix)
            } else {
                tree::paren(times(den))
            };
            e = tree::binary(e, '/', d);
        }
        let mut code = Code::new(e, Prec::Product);
        code.lit_method = lit_method;
        Ok(Signed { neg, code })
    }

    /// The expression for `id` from its children's.
    fn render(&mut self, id: Id) -> Result<Signed> {
        match self.ctx.node(id).clone() {
            Node::Num(q) => self.lit(q.to_f64()),
            Node::Param(_) | Node::Var(_) | Node::Coord { .. } | Node::Apply { .. } => {
                bail!("internal error: {} is not bound", self.describe(id))
            }
            Node::Add(xs) => {
                let mut terms = Vec::with_capacity(xs.len());
                for &x in xs.iter() {
                    terms.push(self.take(x)?);
                }
                // Lead with a positive term where there is one, so that a
                // constant such as −1 reads `x - 1.0` rather than `-1.0 + x`.
                let all_neg = terms.iter().all(|t| t.neg);
                if let Some(i) = terms.iter().position(|t| !t.neg) {
                    let t = terms.remove(i);
                    terms.insert(0, t);
                }
                // Left to right, as the sum's tokens parse.
                let mut terms = terms.into_iter();
                let first = terms.next().expect("a sum has terms").code;
                let lit_method = first.lit_method;
                let mut e = first.at_least(Prec::Sum);
                for t in terms {
                    let flip = t.neg != all_neg;
                    let op = if flip { '-' } else { '+' };
                    e = tree::binary(e, op, t.code.at_least(Prec::Product));
                }
                Ok(Signed {
                    neg: all_neg,
                    code: Code {
                        lit_method,
                        ..Code::new(e, Prec::Sum)
                    },
                })
            }
            Node::Mul(xs) => {
                let mut k = 1.0;
                let mut rest: &[Id] = &xs;
                if let Node::Num(q) = self.ctx.node(xs[0]) {
                    k = q.to_f64();
                    rest = &xs[1..];
                }
                let (mut neg, mut num, mut den) = (false, Vec::new(), Vec::new());
                for &x in rest {
                    self.push_factor(x, &mut neg, &mut num, &mut den)?;
                }
                self.product(k, neg, num, den)
            }
            Node::Pow(b, e) => {
                let (mut num, mut den) = (Vec::new(), Vec::new());
                self.push_pow(id, b, &e, &mut num, &mut den)?;
                self.product(1.0, false, num, den)
            }
            Node::Fn(f, x) => {
                let arg = self.take(x)?.plain();
                let m = match f {
                    Func::Sin => "sin",
                    Func::Cos => "cos",
                    Func::Ln => "ln",
                    Func::Exp => "exp",
                    Func::Sinh => "sinh",
                    Func::Cosh => "cosh",
                    Func::Acos => "acos",
                    Func::Acosh => "acosh",
                };
                Ok(Signed::pos(arg.method(m, Vec::new())?))
            }
        }
    }

    /// Binds `code` to a fresh temporary for node `id`.
    fn bind(&mut self, id: Id, code: Code) {
        let t = self.temp();
        self.stmts.push(Let {
            names: vec![t.clone()],
            value: code.expr,
        });
        self.last_let = Some(t.clone());
        self.names.insert(id, t);
    }
}

fn check_ident(what: &str, s: &str) -> Result<Ident> {
    let ok_chars = s
        .chars()
        .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    let starts = s
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_lowercase() || c == '_');
    ensure!(
        ok_chars && starts,
        "{what} `{s}` is not a snake-case ASCII identifier"
    );
    // A snake-case ASCII word is one identifier token; syn's parse of it
    // refuses only `_` and the keywords, and costs a tokenizer and a parse
    // for each of the thousands of locals a model's functions bind.
    ensure!(
        !SYN_KEYWORDS.contains(&s),
        "{what} `{s}` is not an identifier: expected identifier, found keyword `{s}`"
    );
    Ok(Ident::new(s, Span::call_site()))
}

/// The words syn does not parse as an identifier (`syn::Ident`'s parse):
/// `_` and the keywords.
const SYN_KEYWORDS: [&str; 52] = [
    "_", "abstract", "as", "async", "await", "become", "box", "break", "const", "continue",
    "crate", "do", "dyn", "else", "enum", "extern", "false", "final", "fn", "for", "if", "impl",
    "in", "let", "loop", "macro", "match", "mod", "move", "mut", "override", "priv", "pub", "ref",
    "return", "Self", "self", "static", "struct", "super", "trait", "true", "try", "type",
    "typeof", "unsafe", "unsized", "use", "virtual", "where", "while", "yield",
];

fn is_temp_name(s: &str) -> bool {
    s.strip_prefix('t')
        .is_some_and(|d| !d.is_empty() && d.chars().all(|c| c.is_ascii_digit()))
}

fn collect_idents(ts: &TokenStream, out: &mut HashSet<String>) {
    for tt in ts.clone() {
        match tt {
            TokenTree::Ident(i) => {
                out.insert(i.to_string());
            }
            TokenTree::Group(g) => collect_idents(&g.stream(), out),
            _ => {}
        }
    }
}

/// Emits one function as tokens (an item for [`render_file`]).
pub fn emit(ctx: &Ctx, spec: &FnSpec) -> Result<TokenStream> {
    Ok(emit_item(ctx, spec)?.into_token_stream())
}

/// Emits one function as syn's tree: the signature parsed, the body built
/// directly ([`crate::tree`]), the same tree as the parse of [`emit`]'s tokens.
pub fn emit_item(ctx: &Ctx, spec: &FnSpec) -> Result<syn::ItemFn> {
    Ok(emit_counted(ctx, spec)?.0)
}

/// [`emit_item`] with the operation counts of the function's body, counted
/// on the tokens each statement's tree is built from: the same tokens that
/// printing the body gives, so the counts are those of
/// [`crate::ops::count_parsed`] without printing the tree back to tokens.
pub fn emit_counted(ctx: &Ctx, spec: &FnSpec) -> Result<(syn::ItemFn, crate::ops::Ops)> {
    let fn_name = check_ident("function name", &spec.name)?;
    emit_inner(ctx, spec, fn_name).with_context(|| format!("emitting `{}`", spec.name))
}

fn emit_inner(ctx: &Ctx, spec: &FnSpec, fn_name: Ident) -> Result<(syn::ItemFn, crate::ops::Ops)> {
    check_output_count(spec)?;
    let inputs = checked_inputs(ctx, spec)?;
    let (reach, order) = reachable(ctx, spec, &inputs);
    check_bound(ctx, &order, &inputs)?;
    let shape = Shape::of(ctx, spec, &order, &inputs);
    let mut em = Emitter {
        ctx,
        names: HashMap::default(),
        inputs,
        inline: HashMap::default(),
        pow_parts: HashMap::default(),
        stmts: Vec::new(),
        last_let: None,
        next_temp: 0,
        literals: Vec::new(),
        constants: HashMap::default(),
    };
    let used_idents = em.read_inputs(spec, &reach)?;
    em.body(&order, &shape)?;
    // Outputs: a root used more than once is named; take() hands out a name
    // any number of times and inline code exactly once.
    let mut results = Vec::with_capacity(spec.outputs.len());
    for &r in &spec.outputs {
        results.push(em.take(r)?.plain().expr);
    }
    let (ret_ty, ret) = em.returned(spec.output, results);
    let args = arguments(spec, &used_idents)?;
    let allows = allowances(spec, &em.literals);
    let mut item = signature_item(spec, fn_name, args, &ret_ty, allows)?;
    // The counts of each statement's value and of the result add up to
    // those of the body's tokens (`ops::count_parsed`): a statement's
    // `let`, pattern and `;` hold no operation.
    let mut ops = crate::ops::Ops::default();
    for l in em.stmts {
        ops.count_expr(&l.value);
        item.block.stmts.push(l.stmt());
    }
    ops.count_expr(&ret);
    item.block.stmts.push(syn::Stmt::Expr(ret, None));
    Ok((item, ops))
}

fn check_output_count(spec: &FnSpec) -> Result<()> {
    let n = spec.outputs.len();
    match spec.output {
        Output::Scalar => ensure!(n == 1, "a scalar function needs one output, not {n}"),
        Output::Matrix { rows, cols } => ensure!(
            rows * cols == n && n > 0,
            "a {rows}×{cols} matrix needs {} outputs, not {n}",
            rows * cols
        ),
        Output::Tuple | Output::Array | Output::Vector => {
            ensure!(n > 0, "a function needs at least one output");
        }
    }
    Ok(())
}

/// The inputs by node, after checking that arguments and locals are
/// identifiers, distinct, clear of the temporaries and of each other, and
/// that each binds a symbol or an opaque application.
fn checked_inputs(ctx: &Ctx, spec: &FnSpec) -> Result<HashMap<Id, usize>> {
    let mut arg_names = BTreeSet::new();
    for a in &spec.args {
        check_ident("argument", &a.name)?;
        ensure!(
            arg_names.insert(a.name.clone()),
            "argument `{}` appears twice",
            a.name
        );
    }
    let mut inputs = HashMap::default();
    let mut locals = BTreeSet::new();
    for (i, inp) in spec.inputs.iter().enumerate() {
        check_ident("input local", &inp.local)?;
        ensure!(
            !is_temp_name(&inp.local),
            "input local `{}` clashes with the temporaries t0, t1, …",
            inp.local
        );
        ensure!(
            locals.insert(inp.local.clone()),
            "input local `{}` appears twice",
            inp.local
        );
        let bare = inp.is_bare();
        ensure!(
            bare || !arg_names.contains(&inp.local),
            "input local `{}` would shadow the argument of that name",
            inp.local
        );
        ensure!(
            is_symbol(ctx.node(inp.node)),
            "input `{}` binds {}, which is not a symbol or function application",
            inp.local,
            tethys_derive::text(ctx, inp.node)
        );
        if inputs.insert(inp.node, i).is_some() {
            bail!("{} is bound twice", tethys_derive::text(ctx, inp.node));
        }
    }
    Ok(inputs)
}

fn is_symbol(node: &Node) -> bool {
    matches!(
        node,
        Node::Param(_) | Node::Var(_) | Node::Coord { .. } | Node::Apply { .. }
    )
}

/// The nodes to compute, in dependency order: those reachable from the
/// outputs without entering an input (an opaque application's arguments are
/// the caller's business).
fn reachable(ctx: &Ctx, spec: &FnSpec, inputs: &HashMap<Id, usize>) -> (HashSet<Id>, Vec<Id>) {
    let mut reach = HashSet::default();
    let mut stack: Vec<Id> = spec.outputs.clone();
    while let Some(x) = stack.pop() {
        if !reach.insert(x) || inputs.contains_key(&x) {
            continue;
        }
        stack.extend(ctx.children(x));
    }
    let order: Vec<Id> = ctx
        .topological(&spec.outputs)
        .into_iter()
        .filter(|x| reach.contains(x))
        .collect();
    (reach, order)
}

/// Every symbol the outputs read must be an input.
fn check_bound(ctx: &Ctx, order: &[Id], inputs: &HashMap<Id, usize>) -> Result<()> {
    let mut unbound = Vec::new();
    for &x in order {
        if !inputs.contains_key(&x) && is_symbol(ctx.node(x)) {
            let what = match ctx.node(x) {
                Node::Apply { f, .. } if ctx.def(*f).body.is_some() => {
                    " (expand definitions first)"
                }
                _ => "",
            };
            unbound.push(format!("{}{what}", tethys_derive::text(ctx, x)));
        }
    }
    ensure!(unbound.is_empty(), "no input binds {}", unbound.join(", "));
    Ok(())
}

/// How the nodes are used: how often each is referenced, which need a name
/// regardless (bases of repeated powers), and the sin/cos pairs of one
/// argument, computed by one `sin_cos`.
struct Shape {
    uses: HashMap<Id, usize>,
    forced: HashSet<Id>,
    partner: HashMap<Id, (Id, Id)>,
}

impl Shape {
    fn of(ctx: &Ctx, spec: &FnSpec, order: &[Id], inputs: &HashMap<Id, usize>) -> Self {
        let mut uses: HashMap<Id, usize> = HashMap::default();
        for &r in &spec.outputs {
            *uses.entry(r).or_default() += 1;
        }
        let mut forced = HashSet::default();
        let mut trig: HashMap<(Func, Id), Id> = HashMap::default();
        for &x in order {
            if inputs.contains_key(&x) {
                continue;
            }
            for c in ctx.children(x) {
                *uses.entry(c).or_default() += 1;
            }
            match ctx.node(x) {
                Node::Pow(b, e) if repeats_base(e) => {
                    forced.insert(*b);
                }
                Node::Fn(f @ (Func::Sin | Func::Cos), a) => {
                    trig.insert((*f, *a), x);
                }
                _ => {}
            }
        }
        // The pairs are looked up by node, so the map's order never shows.
        let mut partner: HashMap<Id, (Id, Id)> = HashMap::default();
        for (&(f, a), &s) in &trig {
            if f == Func::Sin
                && let Some(&c) = trig.get(&(Func::Cos, a))
            {
                partner.insert(s, (s, c));
                partner.insert(c, (s, c));
            }
        }
        Shape {
            uses,
            forced,
            partner,
        }
    }
}

impl Emitter<'_> {
    /// Reads the used inputs into locals, in the order they were given;
    /// returns the identifiers their values mention (the arguments used).
    fn read_inputs(&mut self, spec: &FnSpec, reach: &HashSet<Id>) -> Result<HashSet<String>> {
        let mut used_idents = HashSet::default();
        for inp in &spec.inputs {
            if !reach.contains(&inp.node) {
                continue;
            }
            let local = Ident::new(&inp.local, Span::call_site());
            collect_idents(&inp.value, &mut used_idents);
            if !inp.is_bare() {
                let value =
                    tree::expr(inp.value.clone()).context("an input's value does not parse")?;
                self.stmts.push(Let {
                    names: vec![local.clone()],
                    value,
                });
            }
            self.names.insert(inp.node, local);
        }
        Ok(used_idents)
    }

    /// The statements computing every node in `order`: shared nodes named,
    /// sin/cos pairs by one `sin_cos`, the rest inline at their one use.
    fn body(&mut self, order: &[Id], shape: &Shape) -> Result<()> {
        let ctx = self.ctx;
        for (at, &x) in order.iter().enumerate() {
            if self.is_atom(x) || self.names.contains_key(&x) {
                continue;
            }
            if let Some(&pair) = shape.partner.get(&x) {
                let second = self.ready_pair(pair, &order[at + 1..], shape);
                self.sin_cos(pair, second)?;
                continue;
            }
            let named = shape.uses.get(&x).copied().unwrap_or(0) > 1 || shape.forced.contains(&x);
            if !named && let Node::Pow(b, e) = ctx.node(x) {
                // An unnamed power waits as factors, so that a product can
                // write `a * x * x / y` instead of nesting
                // `a * (x * x) * (1.0 / y)`.
                let (mut num, mut den) = (Vec::new(), Vec::new());
                self.push_pow(x, *b, e, &mut num, &mut den)?;
                self.pow_parts.insert(x, (num, den));
                continue;
            }
            let code = self.render(x)?;
            if named {
                self.bind(x, code.plain());
            } else {
                self.inline.insert(x, code);
            }
        }
        Ok(())
    }

    /// The argument of a sin or cos node.
    fn trig_arg(&self, x: Id) -> Id {
        let Node::Fn(_, a) = *self.ctx.node(x) else {
            unreachable!("partners are functions")
        };
        a
    }

    /// Whether a value is a local already, so that its sin_cos can move to an
    /// earlier statement.
    fn is_local(&self, a: Id) -> bool {
        self.inputs.contains_key(&a) || self.names.contains_key(&a)
    }

    /// The next sin/cos pair in `rest` that can share one `sin_cos2` with
    /// `pair`: both arguments locals already, and not the same argument.
    fn ready_pair(&self, pair: (Id, Id), rest: &[Id], shape: &Shape) -> Option<(Id, Id)> {
        let a = self.trig_arg(pair.0);
        if !self.is_local(a) {
            return None;
        }
        rest.iter().find_map(|y| {
            let &other = shape.partner.get(y)?;
            let b = self.trig_arg(other.0);
            (other != pair && b != a && !self.names.contains_key(y) && self.is_local(b))
                .then_some(other)
        })
    }

    /// One `sin_cos` of a pair's argument, or one `sin_cos2` of two pairs.
    fn sin_cos(&mut self, (s, c): (Id, Id), second: Option<(Id, Id)>) -> Result<()> {
        let arg = self.take(self.trig_arg(s))?.plain().expr;
        let (ts, tc) = (self.temp(), self.temp());
        // The runtime's sin_cos rather than `f64::sin_cos`: see its documentation.
        let (names, value) = match second {
            None => (
                vec![ts.clone(), tc.clone()],
                tree::call(&["crate", "runtime", "sin_cos"], vec![arg]),
            ),
            Some((s2, c2)) => {
                let arg2 = self.take(self.trig_arg(s2))?.plain().expr;
                let (ts2, tc2) = (self.temp(), self.temp());
                self.names.insert(s2, ts2.clone());
                self.names.insert(c2, tc2.clone());
                (
                    vec![ts.clone(), tc.clone(), ts2, tc2],
                    tree::call(&["crate", "runtime", "sin_cos2"], vec![arg, arg2]),
                )
            }
        };
        self.stmts.push(Let { names, value });
        self.last_let = None;
        self.names.insert(s, ts);
        self.names.insert(c, tc);
        Ok(())
    }

    /// The return type and the returned expression of the function.
    fn returned(&mut self, output: Output, mut results: Vec<Expr>) -> (TokenStream, Expr) {
        let n = results.len();
        let nlit = Literal::usize_unsuffixed(n);
        match output {
            Output::Scalar => {
                let mut r = results.pop().expect("one output");
                if let Some(t) = &self.last_let
                    && matches!(&r, Expr::Path(p) if p.path.is_ident(t))
                    && let Some(last) = self.stmts.pop()
                {
                    r = last.value;
                }
                (quote!(f64), r)
            }
            Output::Tuple => {
                let tys = std::iter::repeat_n(quote!(f64), n);
                if n == 1 {
                    (quote!((f64,)), tree::tuple(results, true))
                } else {
                    (quote!((#(#tys),*)), tree::tuple(results, false))
                }
            }
            Output::Array => (quote!([f64; #nlit]), tree::array(results)),
            Output::Vector => (
                quote!(nalgebra::SVector<f64, #nlit>),
                tree::call(&["nalgebra", "SVector", "from"], vec![tree::array(results)]),
            ),
            Output::Matrix { rows, cols } => {
                let (r, c) = (
                    Literal::usize_unsuffixed(rows),
                    Literal::usize_unsuffixed(cols),
                );
                (
                    quote!(nalgebra::SMatrix<f64, #r, #c>),
                    tree::call(
                        &["nalgebra", "SMatrix", "from_row_slice"],
                        vec![tree::reference(tree::array(results))],
                    ),
                )
            }
        }
    }
}

/// The parameter list; an argument the body never reads is `_`-prefixed.
fn arguments(spec: &FnSpec, used: &HashSet<String>) -> Result<Vec<syn::FnArg>> {
    spec.args
        .iter()
        .map(|a| {
            let name = if used.contains(&a.name) {
                format_ident!("{}", a.name)
            } else {
                format_ident!("_{}", a.name)
            };
            Ok(syn::FnArg::Typed(syn::PatType {
                attrs: Vec::new(),
                pat: Box::new(syn::Pat::Ident(syn::PatIdent {
                    attrs: Vec::new(),
                    by_ref: None,
                    mutability: None,
                    ident: name,
                    subpat: None,
                })),
                colon_token: Default::default(),
                ty: Box::new(parsed_type(&a.ty)?),
            }))
        })
        .collect()
}

thread_local! {
    /// The types of the emitted signatures parsed so far on this thread, by
    /// their text (syn's trees cannot cross threads): a model's functions
    /// share a few. Only looked up, never iterated.
    static PARSED_TYPES: std::cell::RefCell<HashMap<String, syn::Type>> =
        std::cell::RefCell::new(HashMap::default());
}

/// The type of `ty`, parsed on its first use on this thread.
pub(crate) fn parsed_type(ty: &TokenStream) -> Result<syn::Type> {
    let key = ty.to_string();
    if let Some(t) = PARSED_TYPES.with(|m| m.borrow().get(&key).cloned()) {
        return Ok(t);
    }
    let t: syn::Type = syn::parse2(ty.clone()).context("an emitted type does not parse")?;
    PARSED_TYPES.with(|m| m.borrow_mut().insert(key, t.clone()));
    Ok(t)
}

thread_local! {
    /// The documentation attributes made so far on this thread, by text:
    /// every function of a module ends its documentation with the module's
    /// lines, and escaping and classifying a literal costs more than a
    /// lookup. Only looked up, never iterated.
    static DOC_ATTRS: std::cell::RefCell<HashMap<String, syn::Attribute>> =
        std::cell::RefCell::new(HashMap::default());
}

/// `#[doc = "…"]`, as syn parses it.
pub(crate) fn doc_attr(text: &str) -> syn::Attribute {
    if let Some(a) = DOC_ATTRS.with(|d| d.borrow().get(text).cloned()) {
        return a;
    }
    let value = tree::lit(Literal::string(text));
    let a = outer_attr(syn::Meta::NameValue(syn::MetaNameValue {
        path: syn::Path::from(Ident::new("doc", Span::call_site())),
        eq_token: Default::default(),
        value,
    }));
    DOC_ATTRS.with(|d| d.borrow_mut().insert(text.to_owned(), a.clone()));
    a
}

fn outer_attr(meta: syn::Meta) -> syn::Attribute {
    syn::Attribute {
        pound_token: Default::default(),
        style: syn::AttrStyle::Outer,
        bracket_token: Default::default(),
        meta,
    }
}

/// The function's item with an empty body: its documentation, `attrs`
/// (parsed), `#[must_use]` and its signature, built as syn parses
/// `#[doc = …] … #[must_use] pub fn name(args) -> ret {}`.
fn signature_item(
    spec: &FnSpec,
    name: Ident,
    args: Vec<syn::FnArg>,
    ret: &TokenStream,
    attrs: Vec<TokenStream>,
) -> Result<syn::ItemFn> {
    let mut all: Vec<syn::Attribute> = spec
        .doc
        .iter()
        .map(|d| {
            if d.is_empty() {
                doc_attr("")
            } else {
                doc_attr(&format!(" {d}"))
            }
        })
        .collect();
    for a in attrs.into_iter().chain(spec.attrs.iter().cloned()) {
        let parsed = syn::parse::Parser::parse2(syn::Attribute::parse_outer, a)
            .context("an emitted attribute does not parse")?;
        all.extend(parsed);
    }
    all.push(outer_attr(syn::Meta::Path(syn::Path::from(Ident::new(
        "must_use",
        Span::call_site(),
    )))));
    let output = syn::ReturnType::Type(Default::default(), Box::new(parsed_type(ret)?));
    Ok(syn::ItemFn {
        attrs: all,
        vis: syn::Visibility::Public(Default::default()),
        sig: syn::Signature {
            constness: None,
            asyncness: None,
            unsafety: None,
            abi: None,
            fn_token: Default::default(),
            ident: name,
            generics: syn::Generics::default(),
            paren_token: Default::default(),
            inputs: args.into_iter().collect(),
            variadic: None,
            output,
        },
        block: Box::new(syn::Block {
            brace_token: Default::default(),
            stmts: Vec::new(),
        }),
    })
}

/// The lint allowances emitted code needs, each with its reason.
fn allowances(spec: &FnSpec, literals: &[f64]) -> Vec<TokenStream> {
    let mut allows = Vec::new();
    // Each distinct literal once, against the constants' digits spelled
    // once for the whole command: a function repeats its few coefficients
    // hundreds of times, and spelling the constants for every function
    // cost more than its literals.
    let mut distinct: Vec<u64> = literals.iter().map(|v| v.to_bits()).collect();
    distinct.sort_unstable();
    distinct.dedup();
    if distinct
        .iter()
        .any(|&b| near_std_constant(f64::from_bits(b), &STD_DIGITS))
    {
        allows.push(quote!(#[allow(
            clippy::approx_constant,
            reason = "a model coefficient is close to a std constant without being it"
        )]));
    }
    if spec.args.len() > 7 {
        allows.push(quote!(#[allow(
            clippy::too_many_arguments,
            reason = "the signature mirrors the model's inputs"
        )]));
    }
    allows
}

/// Whether clippy's `approx_constant` fires on literal `v`: it does when the
/// literal's digits are a truncation or rounding of a std constant's. Exact
/// constants never get here, since they are spelled by name.
/// `digits` are the constants of [`STD_CONSTANTS`] spelled as `{:?}` does.
fn near_std_constant(v: f64, digits: &[String]) -> bool {
    let exact = STD_CONSTANTS
        .iter()
        .any(|(_, c)| c.to_bits() == v.to_bits());
    if exact {
        return false;
    }
    let s = format!("{v:?}");
    s.len() >= 4 && digits.iter().any(|c| c.starts_with(&s[..s.len() - 1]))
}

/// The Jacobian `∂outputs[i]/∂wrt[j]`, row by row, without simplification
/// (the canonical constructors already fold constants and collect terms;
/// [`jacobian_simplified`] also normalises each entry).
pub fn jacobian(ctx: &mut Ctx, outputs: &[Id], wrt: &[Id]) -> Result<Vec<Vec<Id>>> {
    let mut rows = Vec::with_capacity(outputs.len());
    for &f in outputs {
        let mut row = Vec::with_capacity(wrt.len());
        for &x in wrt {
            let d = ctx.diff(f, x).with_context(|| {
                format!(
                    "differentiating {} by {}",
                    tethys_derive::text(ctx, f),
                    tethys_derive::text(ctx, x)
                )
            })?;
            row.push(d);
        }
        rows.push(row);
    }
    Ok(rows)
}

/// [`jacobian`] with every entry brought to the engine's simplified form.
/// Simplification can make large entries slower to evaluate (it puts them
/// over one denominator), so it is a choice, not the default.
pub fn jacobian_simplified(ctx: &mut Ctx, outputs: &[Id], wrt: &[Id]) -> Result<Vec<Vec<Id>>> {
    let mut rows = jacobian(ctx, outputs, wrt)?;
    for row in &mut rows {
        for d in row.iter_mut() {
            *d = ctx
                .simplify(*d)
                .with_context(|| format!("simplifying {}", tethys_derive::text(ctx, *d)))?;
        }
    }
    Ok(rows)
}

/// The usual first header line for a file emitted from `source`.
pub fn generated_header(source: &str) -> String {
    format!("@generated by `cargo xtask derive` from {source}; do not edit.")
}

/// Renders a whole module: `header` as `//` comment lines (rustfmt leaves a
/// file alone when one of its first lines says `@generated`), then `items`
/// parsed as a file and formatted by prettyplease. Items may start with inner
/// attributes such as `#![doc = "…"]`.
pub fn render_file(header: &str, items: Vec<TokenStream>) -> Result<String> {
    Ok(render_parsed(header, items)?.0)
}

/// [`render_file`], with the parsed tree that was formatted.
pub fn render_parsed(header: &str, items: Vec<TokenStream>) -> Result<(String, syn::File)> {
    let tokens: TokenStream = items.into_iter().collect();
    let file: syn::File =
        syn::parse2(tokens).context("the emitted tokens do not parse as a Rust file")?;
    Ok((render_tree(header, &file), file))
}

/// [`render_file`] of a tree: `header` as comment lines, then the file
/// formatted by prettyplease.
pub fn render_tree(header: &str, file: &syn::File) -> String {
    let mut out = String::new();
    for line in header.lines() {
        let line = line.trim_end();
        if line.starts_with("//") {
            out.push_str(line);
        } else if line.is_empty() {
            out.push_str("//");
        } else {
            out.push_str("// ");
            out.push_str(line);
        }
        out.push('\n');
    }
    if !out.is_empty() {
        out.push('\n');
    }
    out.push_str(&prettyplease::unparse(file));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// sin(θ)² + cos(θ)·θ′ + θ³, with θ and θ′ read from a state vector.
    fn toy() -> (Ctx, FnSpec) {
        let mut ctx = Ctx::new();
        let th = ctx.coord("θ", 0, "t");
        let thd = ctx.coord("θ", 1, "t");
        let s = ctx.sin(th);
        let c = ctx.cos(th);
        let s2 = ctx.powi(s, 2).unwrap();
        let cd = ctx.mul(&[c, thd]);
        let t3 = ctx.powi(th, 3).unwrap();
        let e = ctx.add(&[s2, cd, t3]);
        let spec = FnSpec {
            name: "toy".into(),
            doc: vec!["Equation (1): sin²θ + cos θ θ̇ + θ³.".into()],
            args: vec![Arg::new("x", quote!(&[f64; 2])), Arg::new("t", quote!(f64))],
            inputs: vec![
                Input::new(th, "theta", quote!(x[0])),
                Input::new(thd, "theta_dot", quote!(x[1])),
            ],
            outputs: vec![e],
            output: Output::Scalar,
            attrs: vec![],
        };
        (ctx, spec)
    }

    fn render(ctx: &Ctx, spec: &FnSpec) -> String {
        let item = emit(ctx, spec).unwrap();
        render_file(&generated_header("tests"), vec![item]).unwrap()
    }

    #[test]
    fn toy_function() {
        let (ctx, spec) = toy();
        let text = render(&ctx, &spec);
        assert_eq!(text.matches("sin_cos").count(), 1, "{text}");
        assert!(!text.contains("powi") && !text.contains("powf"), "{text}");
        assert!(
            text.starts_with("// @generated by `cargo xtask derive` from tests; do not edit.\n")
        );
        assert!(text.contains("/// Equation (1)"), "{text}");
        assert!(text.contains("theta * theta * theta"), "{text}");
        // The unused time argument is underscored rather than allowed.
        assert!(text.contains("_t: f64"), "{text}");
        syn::parse_file(&text).unwrap();
    }

    /// Two angles the function reads share one `sin_cos2`; a third angle that
    /// is computed (θ − φ) keeps its own `sin_cos`, after what it needs.
    #[test]
    fn sin_cos_pairs_of_two_angles_share_one_call() {
        let mut ctx = Ctx::new();
        let th = ctx.coord("θ", 0, "t");
        let ph = ctx.coord("φ", 0, "t");
        let mut terms = Vec::new();
        for a in [th, ph] {
            let (s, c) = (ctx.sin(a), ctx.cos(a));
            terms.push(ctx.mul(&[s, c]));
        }
        let neg = ctx.neg(ph);
        let d = ctx.add(&[th, neg]);
        let (s, c) = (ctx.sin(d), ctx.cos(d));
        terms.push(ctx.add(&[s, c]));
        let e = ctx.mul(&terms);
        let spec = FnSpec {
            name: "angles".into(),
            doc: vec!["Three angles.".into()],
            args: vec![Arg::new("x", quote!(&[f64; 2]))],
            inputs: vec![
                Input::new(th, "theta", quote!(x[0])),
                Input::new(ph, "phi", quote!(x[1])),
            ],
            outputs: vec![e],
            output: Output::Scalar,
            attrs: vec![],
        };
        let text = render(&ctx, &spec);
        assert_eq!(text.matches("sin_cos2(").count(), 1, "{text}");
        assert_eq!(text.matches("sin_cos(").count(), 1, "{text}");
        assert!(text.contains("sin_cos2(theta, phi)"), "{text}");
        syn::parse_file(&text).unwrap();
    }

    #[test]
    fn deterministic() {
        let (ctx, spec) = toy();
        let a = render(&ctx, &spec);
        let (ctx2, spec2) = toy();
        assert_eq!(a, render(&ctx2, &spec2));
        assert_eq!(a, render(&ctx, &spec));
    }

    #[test]
    fn shared_subexpressions_and_signs() {
        let mut ctx = Ctx::new();
        let a = ctx.param("a");
        let x = ctx.var("x");
        let ax = ctx.add(&[a, x]);
        let inv2 = ctx.powi(ax, -2).unwrap();
        let half = ctx.frac(3, 2).unwrap();
        let root = ctx.sqrt(ax).unwrap();
        let m = ctx.mul(&[half, root]);
        let one = ctx.int(1);
        let nm = ctx.neg(m);
        let out1 = ctx.add(&[nm, one, inv2]);
        let out2 = ctx.mul(&[a, root]);
        let spec = FnSpec {
            name: "f".into(),
            doc: vec![],
            args: vec![Arg::new("p", quote!(&Params)), Arg::new("x", quote!(f64))],
            inputs: vec![Input::new(a, "a", quote!(p.a)), Input::ident(x, "x")],
            outputs: vec![out1, out2, out1],
            output: Output::Vector,
            attrs: vec![quote!(#[inline])],
        };
        let text = render(&ctx, &spec);
        assert!(text.contains("let t0 = a + x;"), "{text}");
        assert!(text.contains("t0.sqrt()"), "{text}");
        assert!(text.contains("1.0 / (t0 * t0)"), "{text}");
        assert!(text.contains("- 1.5 *"), "{text}");
        assert!(text.contains("-> nalgebra::SVector<f64, 3>"), "{text}");
        assert!(
            text.contains("nalgebra::SVector::from([t2, a * t1, t2])"),
            "{text}"
        );
        assert!(!text.contains("let x = x"), "{text}");
        syn::parse_file(&text).unwrap();
    }

    #[test]
    fn unbound_symbol_is_an_error() {
        let (ctx, mut spec) = toy();
        spec.inputs.pop();
        let err = format!("{:#}", emit(&ctx, &spec).unwrap_err());
        assert!(err.contains("no input binds"), "{err}");
    }

    #[test]
    fn jacobian_of_toy() {
        let (mut ctx, spec) = toy();
        let wrt: Vec<Id> = spec.inputs.iter().map(|i| i.node).collect();
        let j = jacobian(&mut ctx, &spec.outputs, &wrt).unwrap();
        assert_eq!(j.len(), 1);
        assert_eq!(j[0].len(), 2);
        assert_eq!(tethys_derive::text(&ctx, j[0][1]), "cos θ");
    }
}
/// Every node form at once. The same model, emitted into a scratch crate,
/// compiled clean under `clippy -D warnings` and matched `Ctx::eval` exactly;
/// here the text is checked for the forms that matter.
#[cfg(test)]
mod forms {
    use super::*;
    use tethys_derive::{Env, parse};

    #[test]
    fn every_form() {
        let mut ctx = Ctx::new();
        let env = Env::new("t", &["θ", "r"], &["m", "g", "l", "k"]);
        let srcs = [
            "m l² θ̈ + m g l sin θ − k r ṙ cos θ",
            "−m g − k r² − 1/3",
            "(r + l)^(−1/2) − (r+l)^(5/2) + 2^(1/3) r + sin(1/2) − 3 sin(−θ) cos(θ)",
            "−(r + l) k / (m g)",
            "√2 r + arcosh(1 + r²) + ln(m) exp(−g) + r^(1/3) + 22/7 θ",
            "sinh(r) cosh(r) + cos(2 θ) − sin(2θ) + r^(-3) + (m + g)^3",
            "exp(−1/2) + arccos(−1/3) r − 1/r − r^20 + (sin θ)^(3/2) − 7071/10000",
            "−(r + θ)^(−1/2) − θ̇^(5/2) r − 2^(5/2) − (1+r)^(1/3) cos(r+θ) sin(r + θ)",
        ];
        let mut outs = vec![];
        for s in srcs {
            outs.push(parse(&mut ctx, &env, s).unwrap());
        }
        let names: Vec<(&str, Id, String)> = vec![
            ("theta", ctx.coord("θ", 0, "t"), "x[0]".into()),
            ("theta_dot", ctx.coord("θ", 1, "t"), "x[1]".into()),
            ("theta_ddot", ctx.coord("θ", 2, "t"), "x[2]".into()),
            ("r", ctx.coord("r", 0, "t"), "x[3]".into()),
            ("r_dot", ctx.coord("r", 1, "t"), "x[4]".into()),
            ("m", ctx.param("m"), "p[0]".into()),
            ("g", ctx.param("g"), "p[1]".into()),
            ("l", ctx.param("l"), "p[2]".into()),
            ("k", ctx.param("k"), "p[3]".into()),
        ];
        let mut inputs = vec![];
        for (n, id, v) in &names {
            inputs.push(Input::new(*id, n, v.parse().unwrap()));
        }
        let mut items = vec![];
        for (name, output, ids) in [
            ("vecf", Output::Vector, outs.clone()),
            ("matf", Output::Matrix { rows: 2, cols: 4 }, outs.clone()),
            ("tupf", Output::Tuple, outs.clone()),
            ("arrf", Output::Array, outs.clone()),
            ("scal2", Output::Scalar, vec![outs[2]]),
            ("scal1", Output::Scalar, vec![outs[1]]),
        ] {
            let spec = FnSpec {
                name: name.into(),
                doc: vec!["Doc.".into(), "".into(), "More.".into()],
                args: vec![
                    Arg::new("x", quote!(&[f64; 5])),
                    Arg::new("p", quote!(&[f64; 4])),
                    Arg::new("t", quote!(f64)),
                ],
                inputs: inputs.clone(),
                outputs: ids,
                output,
                attrs: vec![],
            };
            // The counts taken while emitting are those of the printed body.
            let (item, ops) = emit_counted(&ctx, &spec).unwrap();
            let file = syn::File {
                shebang: None,
                attrs: vec![],
                items: vec![syn::Item::Fn(item.clone())],
            };
            assert_eq!(
                crate::ops::count_parsed(&file),
                vec![(name.to_owned(), ops)]
            );
            items.push(item.into_token_stream());
        }
        let text = render_file(&generated_header("forms"), items).unwrap();
        syn::parse_file(&text).unwrap();
        for want in [
            "(-0.5_f64).exp()",
            "0.5_f64.sin()",
            "2.0_f64.powf(0.3333333333333333)",
            "r.powi(20)",
            "t3 * t3 * t3.sqrt()",
            "1.0 / (r * r * r)",
            "std::f64::consts::SQRT_2",
            "5.656854249492381",
            "clippy::approx_constant",
            "nalgebra::SMatrix::from_row_slice(",
            "-> (f64, f64, f64, f64, f64, f64, f64, f64)",
            "-> [f64; 8]",
        ] {
            assert!(text.contains(want), "{want} missing from\n{text}");
        }
        // Only the four functions that contain 7071/10000 need the allow.
        assert_eq!(text.matches("clippy::approx_constant").count(), 4);
    }
}
