//! syn's tree of an emitted expression: its nodes built one by one
//! ([`binary`], [`method`], [`call`], …, as `codegen` builds the bodies),
//! or built straight from its tokens ([`expr`]).
//!
//! The emitted code uses a small part of Rust: literals, paths, `+ - * /`,
//! unary minus, parentheses, method calls, fields, indexing, calls of paths,
//! arrays, tuples, `&`, struct literals and closures of untyped parameters
//! (the registry's entries). For those, [`expr`] builds the same tree that
//! `syn::parse2::<syn::Expr>` would, by precedence climbing over the token
//! trees, without syn's general parser (its lookahead and speculative forks
//! cost most of `cargo xtask derive`'s formatting). Tokens outside that part
//! go to syn, so the tree is always syn's; the checked-in files, formatted
//! from it by prettyplease, are the test that both agree.

use proc_macro2::{Delimiter, Punct, Spacing, Span, TokenStream, TokenTree};
use syn::punctuated::Punctuated;
use syn::{Expr, Token};

/// The expression of `ts`, as `syn::parse2::<syn::Expr>` gives it.
pub fn expr(ts: TokenStream) -> syn::Result<Expr> {
    let tokens: Vec<TokenTree> = ts.into_iter().collect();
    if let Some(e) = Parser::new(&tokens).whole() {
        return Ok(e);
    }
    syn::parse2(tokens.into_iter().collect())
}

/// A cursor over one level of token trees.
struct Parser<'a> {
    tokens: &'a [TokenTree],
    at: usize,
}

/// The binary operators of the subset, loosest first.
fn binop(c: char) -> Option<(u8, syn::BinOp)> {
    let s = Span::call_site();
    Some(match c {
        '+' => (1, syn::BinOp::Add(Token![+](s))),
        '-' => (1, syn::BinOp::Sub(Token![-](s))),
        '*' => (2, syn::BinOp::Mul(Token![*](s))),
        '/' => (2, syn::BinOp::Div(Token![/](s))),
        _ => return None,
    })
}

fn path_expr(segments: Vec<proc_macro2::Ident>) -> Expr {
    let mut path = syn::Path {
        leading_colon: None,
        segments: Punctuated::new(),
    };
    for ident in segments {
        path.segments.push(syn::PathSegment::from(ident));
    }
    Expr::Path(syn::ExprPath {
        attrs: Vec::new(),
        qself: None,
        path,
    })
}

/// A one-segment path, such as a local.
pub fn ident_expr(ident: proc_macro2::Ident) -> Expr {
    path_expr(vec![ident])
}

/// The path of these segments (`std::f64::consts::PI`).
pub fn path(segments: &[&str]) -> Expr {
    path_expr(
        segments
            .iter()
            .map(|s| proc_macro2::Ident::new(s, Span::call_site()))
            .collect(),
    )
}

/// A literal.
pub fn lit(l: proc_macro2::Literal) -> Expr {
    Expr::Lit(syn::ExprLit {
        attrs: Vec::new(),
        lit: syn::Lit::new(l),
    })
}

/// `(e)`.
pub fn paren(e: Expr) -> Expr {
    Expr::Paren(syn::ExprParen {
        attrs: Vec::new(),
        paren_token: syn::token::Paren::default(),
        expr: Box::new(e),
    })
}

/// `-e`.
pub fn neg(e: Expr) -> Expr {
    Expr::Unary(syn::ExprUnary {
        attrs: Vec::new(),
        op: syn::UnOp::Neg(Token![-](Span::call_site())),
        expr: Box::new(e),
    })
}

/// A product or quotient with its first factor negated: the tree of a
/// minus before the tokens of `e` (`-a * b / c` is `((-a) * b) / c`).
pub fn neg_leftmost(e: Expr) -> Expr {
    match e {
        Expr::Binary(mut b) if matches!(b.op, syn::BinOp::Mul(_) | syn::BinOp::Div(_)) => {
            let left = std::mem::replace(&mut *b.left, Expr::PLACEHOLDER);
            *b.left = neg_leftmost(left);
            Expr::Binary(b)
        }
        e => neg(e),
    }
}

/// `left op right` for one of `+ - * /`.
pub fn binary(left: Expr, op: char, right: Expr) -> Expr {
    let (_, op) = binop(op).expect("an operator of the subset");
    Expr::Binary(syn::ExprBinary {
        attrs: Vec::new(),
        left: Box::new(left),
        op,
        right: Box::new(right),
    })
}

/// `receiver.name(args)`.
pub fn method(receiver: Expr, name: &str, args: Vec<Expr>) -> Expr {
    Expr::MethodCall(syn::ExprMethodCall {
        attrs: Vec::new(),
        receiver: Box::new(receiver),
        dot_token: Token![.](Span::call_site()),
        method: proc_macro2::Ident::new(name, Span::call_site()),
        turbofish: None,
        paren_token: syn::token::Paren::default(),
        args: args.into_iter().collect(),
    })
}

/// A call of the function at the path of these segments.
pub fn call(segments: &[&str], args: Vec<Expr>) -> Expr {
    Expr::Call(syn::ExprCall {
        attrs: Vec::new(),
        func: Box::new(path(segments)),
        paren_token: syn::token::Paren::default(),
        args: args.into_iter().collect(),
    })
}

/// `[a, b, …]`.
pub fn array(elems: Vec<Expr>) -> Expr {
    Expr::Array(syn::ExprArray {
        attrs: Vec::new(),
        bracket_token: syn::token::Bracket::default(),
        elems: elems.into_iter().collect(),
    })
}

/// `(a, b, …)`, with a trailing comma if `trailing` (`(a,)`).
pub fn tuple(elems: Vec<Expr>, trailing: bool) -> Expr {
    let mut elems: Punctuated<Expr, Token![,]> = elems.into_iter().collect();
    if trailing {
        elems.push_punct(Token![,](Span::call_site()));
    }
    Expr::Tuple(syn::ExprTuple {
        attrs: Vec::new(),
        paren_token: syn::token::Paren::default(),
        elems,
    })
}

/// `&e`.
pub fn reference(e: Expr) -> Expr {
    Expr::Reference(syn::ExprReference {
        attrs: Vec::new(),
        and_token: Token![&](Span::call_site()),
        mutability: None,
        expr: Box::new(e),
    })
}

impl<'a> Parser<'a> {
    fn new(tokens: &'a [TokenTree]) -> Self {
        Parser { tokens, at: 0 }
    }

    fn peek(&self) -> Option<&'a TokenTree> {
        self.tokens.get(self.at)
    }

    fn punct(&self) -> Option<&'a Punct> {
        match self.peek() {
            Some(TokenTree::Punct(p)) => Some(p),
            _ => None,
        }
    }

    /// The whole slice as one expression, or `None` outside the subset.
    fn whole(&mut self) -> Option<Expr> {
        let e = self.binary(0)?;
        (self.at == self.tokens.len()).then_some(e)
    }

    /// Operands joined by operators binding tighter than `min`, left to
    /// right, as syn associates them.
    fn binary(&mut self, min: u8) -> Option<Expr> {
        let mut left = self.unary()?;
        while let Some(p) = self.punct() {
            // `+=`, `->` and the like are joint puncts: outside the subset.
            if p.spacing() == Spacing::Joint {
                return None;
            }
            let Some((prec, op)) = binop(p.as_char()) else {
                break;
            };
            if prec <= min {
                break;
            }
            self.at += 1;
            let right = self.binary(prec)?;
            left = Expr::Binary(syn::ExprBinary {
                attrs: Vec::new(),
                left: Box::new(left),
                op,
                right: Box::new(right),
            });
        }
        Some(left)
    }

    fn unary(&mut self) -> Option<Expr> {
        let Some(p) = self.punct() else {
            return self.postfix();
        };
        // A joint punct is part of an operator outside the subset (`&&`, `->`).
        if p.spacing() == Spacing::Joint {
            return None;
        }
        let s = Span::call_site();
        match p.as_char() {
            // A closure, a primary expression of its own.
            '|' => self.postfix(),
            '-' => {
                self.at += 1;
                let e = self.unary()?;
                Some(Expr::Unary(syn::ExprUnary {
                    attrs: Vec::new(),
                    op: syn::UnOp::Neg(Token![-](s)),
                    expr: Box::new(e),
                }))
            }
            '&' => {
                self.at += 1;
                // `&mut` is outside the subset.
                if matches!(self.peek(), Some(TokenTree::Ident(i)) if i == "mut") {
                    return None;
                }
                let e = self.unary()?;
                Some(Expr::Reference(syn::ExprReference {
                    attrs: Vec::new(),
                    and_token: Token![&](s),
                    mutability: None,
                    expr: Box::new(e),
                }))
            }
            _ => None,
        }
    }

    /// A primary expression and its method calls, fields and indices.
    fn postfix(&mut self) -> Option<Expr> {
        let mut e = self.primary()?;
        loop {
            match self.peek() {
                Some(TokenTree::Punct(p))
                    if p.as_char() == '.' && p.spacing() == Spacing::Alone =>
                {
                    self.at += 1;
                    let Some(TokenTree::Ident(name)) = self.peek() else {
                        return None;
                    };
                    self.at += 1;
                    e = match self.peek() {
                        Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Parenthesis => {
                            self.at += 1;
                            let (args, _) = list(g.stream())?;
                            Expr::MethodCall(syn::ExprMethodCall {
                                attrs: Vec::new(),
                                receiver: Box::new(e),
                                dot_token: Token![.](Span::call_site()),
                                method: name.clone(),
                                turbofish: None,
                                paren_token: syn::token::Paren::default(),
                                args,
                            })
                        }
                        // A field such as `p.mu2` (never a tuple index here).
                        _ if !name.to_string().starts_with("r#") => Expr::Field(syn::ExprField {
                            attrs: Vec::new(),
                            base: Box::new(e),
                            dot_token: Token![.](Span::call_site()),
                            member: syn::Member::Named(name.clone()),
                        }),
                        _ => return None,
                    };
                }
                Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Bracket => {
                    self.at += 1;
                    let index = sub(g.stream())?;
                    e = Expr::Index(syn::ExprIndex {
                        attrs: Vec::new(),
                        expr: Box::new(e),
                        bracket_token: syn::token::Bracket::default(),
                        index: Box::new(index),
                    });
                }
                _ => return Some(e),
            }
        }
    }

    fn primary(&mut self) -> Option<Expr> {
        let t = self.peek()?;
        self.at += 1;
        match t {
            TokenTree::Literal(l) => Some(Expr::Lit(syn::ExprLit {
                attrs: Vec::new(),
                lit: syn::Lit::new(l.clone()),
            })),
            TokenTree::Ident(first) => {
                // Keywords (`let`, `if`, `true`, …) start other syntax; of
                // the path keywords only `crate` is emitted.
                if KEYWORDS.iter().any(|k| first == k) {
                    return None;
                }
                let mut segments = vec![first.clone()];
                while self.colon2() {
                    let Some(TokenTree::Ident(i)) = self.peek() else {
                        return None;
                    };
                    self.at += 1;
                    segments.push(i.clone());
                }
                // A path followed by `!` or `<` (a macro, generics) is outside the subset.
                if matches!(self.punct(), Some(p) if matches!(p.as_char(), '!' | '<' | ':')) {
                    return None;
                }
                let path = path_expr(segments);
                match self.peek() {
                    Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Parenthesis => {
                        self.at += 1;
                        let (args, _) = list(g.stream())?;
                        Some(Expr::Call(syn::ExprCall {
                            attrs: Vec::new(),
                            func: Box::new(path),
                            paren_token: syn::token::Paren::default(),
                            args,
                        }))
                    }
                    // `Name { field: value, … }` is a struct literal.
                    Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Brace => {
                        self.at += 1;
                        let Expr::Path(p) = path else { return None };
                        struct_literal(p.path, g.stream())
                    }
                    _ => Some(path),
                }
            }
            TokenTree::Group(g) => match g.delimiter() {
                Delimiter::Parenthesis => {
                    let (elems, single) = list(g.stream())?;
                    if single {
                        let e = elems.into_iter().next()?;
                        Some(Expr::Paren(syn::ExprParen {
                            attrs: Vec::new(),
                            paren_token: syn::token::Paren::default(),
                            expr: Box::new(e),
                        }))
                    } else {
                        Some(Expr::Tuple(syn::ExprTuple {
                            attrs: Vec::new(),
                            paren_token: syn::token::Paren::default(),
                            elems,
                        }))
                    }
                }
                Delimiter::Bracket => {
                    // `[x; n]` has a `;`, which `list` refuses; one element
                    // without a comma is still an array.
                    let (elems, _) = list(g.stream())?;
                    Some(Expr::Array(syn::ExprArray {
                        attrs: Vec::new(),
                        bracket_token: syn::token::Bracket::default(),
                        elems,
                    }))
                }
                _ => None,
            },
            TokenTree::Punct(p) if p.as_char() == '|' && p.spacing() == Spacing::Alone => {
                self.closure()
            }
            TokenTree::Punct(_) => None,
        }
    }

    /// A closure of untyped parameters after its opening `|`: `|r, x| body`,
    /// its body the rest of the expression, as syn parses it.
    fn closure(&mut self) -> Option<Expr> {
        let s = Span::call_site();
        let mut inputs = Punctuated::new();
        loop {
            match self.peek()? {
                // `_` is a wildcard pattern, not a binding.
                TokenTree::Ident(i)
                    if !KEYWORDS.iter().any(|k| i == k) && i != "crate" && i != "_" =>
                {
                    self.at += 1;
                    inputs.push_value(syn::Pat::Ident(syn::PatIdent {
                        attrs: Vec::new(),
                        by_ref: None,
                        mutability: None,
                        ident: i.clone(),
                        subpat: None,
                    }));
                }
                _ => return None,
            }
            match self.punct()? {
                p if p.as_char() == ',' => {
                    self.at += 1;
                    inputs.push_punct(Token![,](s));
                }
                p if p.as_char() == '|' && p.spacing() == Spacing::Alone => {
                    self.at += 1;
                    break;
                }
                _ => return None,
            }
        }
        let body = self.binary(0)?;
        Some(Expr::Closure(syn::ExprClosure {
            attrs: Vec::new(),
            lifetimes: None,
            constness: None,
            movability: None,
            asyncness: None,
            capture: None,
            or1_token: Token![|](s),
            inputs,
            or2_token: Token![|](s),
            output: syn::ReturnType::Default,
            body: Box::new(body),
        }))
    }

    /// Consumes a `::` if one follows.
    fn colon2(&mut self) -> bool {
        match (self.tokens.get(self.at), self.tokens.get(self.at + 1)) {
            (Some(TokenTree::Punct(a)), Some(TokenTree::Punct(b)))
                if a.as_char() == ':' && a.spacing() == Spacing::Joint && b.as_char() == ':' =>
            {
                self.at += 2;
                true
            }
            _ => false,
        }
    }
}

/// `path { field: value, … }`, a trailing comma kept as syn keeps it;
/// `None` for other fields (`..rest`, shorthand, tuple indices).
fn struct_literal(path: syn::Path, ts: TokenStream) -> Option<Expr> {
    let tokens: Vec<TokenTree> = ts.into_iter().collect();
    let mut p = Parser::new(&tokens);
    let mut fields = Punctuated::new();
    while p.at < tokens.len() {
        let Some(TokenTree::Ident(name)) = p.peek() else {
            return None;
        };
        p.at += 1;
        match p.punct() {
            Some(c) if c.as_char() == ':' && c.spacing() == Spacing::Alone => p.at += 1,
            _ => return None,
        }
        let expr = p.binary(0)?;
        fields.push_value(syn::FieldValue {
            attrs: Vec::new(),
            member: syn::Member::Named(name.clone()),
            colon_token: Some(Token![:](Span::call_site())),
            expr,
        });
        match p.peek() {
            None => break,
            Some(TokenTree::Punct(c)) if c.as_char() == ',' => {
                p.at += 1;
                fields.push_punct(Token![,](Span::call_site()));
            }
            Some(_) => return None,
        }
    }
    Some(Expr::Struct(syn::ExprStruct {
        attrs: Vec::new(),
        qself: None,
        path,
        brace_token: syn::token::Brace::default(),
        fields,
        dot2_token: None,
        rest: None,
    }))
}

/// The expression filling a group, such as an index.
fn sub(ts: TokenStream) -> Option<Expr> {
    let tokens: Vec<TokenTree> = ts.into_iter().collect();
    Parser::new(&tokens).whole()
}

/// Comma-separated expressions, as syn keeps them (a trailing comma too);
/// whether it is one expression without a comma, which parentheses make a
/// parenthesised expression rather than a tuple.
fn list(ts: TokenStream) -> Option<(Punctuated<Expr, Token![,]>, bool)> {
    let tokens: Vec<TokenTree> = ts.into_iter().collect();
    let mut out = Punctuated::new();
    let mut p = Parser::new(&tokens);
    let mut commas = 0;
    while p.at < tokens.len() {
        let e = p.binary(0)?;
        out.push_value(e);
        match p.peek() {
            None => break,
            Some(TokenTree::Punct(c)) if c.as_char() == ',' => {
                p.at += 1;
                commas += 1;
                out.push_punct(Token![,](Span::call_site()));
            }
            Some(_) => return None,
        }
    }
    let single = commas == 0 && out.len() == 1;
    Some((out, single))
}

/// Rust's keywords but `crate`, strict and reserved, and the literals
/// `true` and `false`: an identifier token that is one of them is not a
/// path of the subset.
const KEYWORDS: [&str; 52] = [
    "as", "async", "await", "break", "const", "continue", "dyn", "else", "enum", "extern", "false",
    "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref",
    "return", "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe",
    "use", "where", "while", "abstract", "become", "box", "do", "final", "macro", "override",
    "priv", "typeof", "unsized", "virtual", "yield", "try", "gen", "union",
];

#[cfg(test)]
mod tests {
    //! The tree built here against syn's parse of the same tokens, compared
    //! through prettyplease, which parenthesises by the tree: a different
    //! association or kind of node prints differently.

    use super::*;
    use quote::quote;

    fn printed(e: Expr) -> String {
        let f: syn::File = syn::parse2(quote!(fn f() { let a = #e; })).unwrap();
        prettyplease::unparse(&f)
    }

    fn same_as_syn(ts: TokenStream) {
        let tokens: Vec<TokenTree> = ts.clone().into_iter().collect();
        let ours = Parser::new(&tokens)
            .whole()
            .unwrap_or_else(|| panic!("outside the subset: {ts}"));
        let theirs: Expr = syn::parse2(ts.clone()).unwrap();
        assert_eq!(printed(ours), printed(theirs), "{ts}");
    }

    #[test]
    fn the_emitted_forms_build_the_tree_syn_parses() {
        let neg = quote!(-);
        same_as_syn(quote!(a * b - c / d + e));
        same_as_syn(quote!(a - b - c));
        same_as_syn(quote!(x #neg #neg a * b));
        same_as_syn(quote!(-a * b / (c + d) * e));
        same_as_syn(quote!(-(a + b) - -2.5));
        same_as_syn(quote!(2.0_f64.sqrt() * (-3.0_f64).sqrt()));
        same_as_syn(quote!(
            x[0usize] * p.mu2 + u.f_theta.powi(-3) - t1.powf(-0.5)
        ));
        same_as_syn(quote!(crate::runtime::sin_cos(th * 2.0)));
        same_as_syn(quote!(std::f64::consts::PI * r.sqrt().ln()));
        same_as_syn(quote!(nalgebra::SVector::from([a, b - c, -d])));
        same_as_syn(quote!(nalgebra::SMatrix::from_row_slice(&[a, b, c, d])));
        same_as_syn(quote!((a,)));
        same_as_syn(quote!((a, b * c)));
        same_as_syn(quote!([a]));
        same_as_syn(quote!(&[
            Entry {
                model: "m",
                state: &[Var::new("θ", "rad", Some(0.5)), Var::new("x", "", None)],
                run: |r, inputs| run_m(r, inputs),
            },
            Entry {
                kind: Kind::Mass,
                monitors: &[Monitor {
                    name: "H",
                    unit: "J"
                }],
                run: |r| f(r) + g(r) * 2.0
            }
        ]));
        same_as_syn(quote!(|a| a.sqrt() - 1.0));
    }

    #[test]
    fn other_syntax_is_left_to_syn() {
        for ts in [
            quote!(a as f64 + b),
            quote!(if a { b } else { c }),
            quote!(a < b),
            quote!(v[0].0),
            quote!(f::<f64>(a)),
            quote!(true),
            quote!(S { a }),
            quote!(S { a: 1, ..b }),
            quote!(Self { a: 1 }),
            quote!(|a: f64| a),
            quote!(|_| 1.0),
            quote!(move |a| a),
            quote!(|| a),
            quote!([0.0; 3]),
            quote!(a += 1),
            quote!(&mut a),
            quote!(m!(a)),
        ] {
            let tokens: Vec<TokenTree> = ts.clone().into_iter().collect();
            assert!(Parser::new(&tokens).whole().is_none(), "{ts}");
            let theirs: Expr = syn::parse2(ts.clone()).unwrap();
            assert_eq!(printed(expr(ts).unwrap()), printed(theirs));
        }
    }
}
