//! Operation counts of emitted code: what each emitted function costs per
//! call, read from the rendered Rust, so that a reviewer sees a change in cost
//! as a diff of `generated/OPS.md` beside the diff of the code.

use anyhow::{Context, Result};
use proc_macro2::{Delimiter, TokenStream, TokenTree};
use quote::ToTokens;
use std::collections::BTreeMap;
use std::fmt::Write;

/// The arithmetic of one function body. The emitted bodies index the state
/// with integer literals only, so every operator counted is a floating-point
/// one.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Ops {
    /// Binary `+` and `-`.
    pub add: usize,
    /// Binary `*`.
    pub mul: usize,
    /// Binary `/`.
    pub div: usize,
    /// Calls of elementary functions, by name (`sin_cos`, `sqrt`, `powi`, …).
    pub calls: BTreeMap<String, usize>,
}

impl Ops {
    /// Adds the operations of an emitted expression's tree: what
    /// [`count_parsed`] counts in its tokens (a test compares both on every
    /// emitted form). A binary `+ - * /` is an operation and a negation is
    /// none; a method call, and a call of a path through `runtime::`, count
    /// by name.
    pub(crate) fn count_expr(&mut self, e: &syn::Expr) {
        use syn::{BinOp, Expr};
        match e {
            Expr::Binary(b) => {
                match b.op {
                    BinOp::Add(_) | BinOp::Sub(_) => self.add += 1,
                    BinOp::Mul(_) => self.mul += 1,
                    BinOp::Div(_) => self.div += 1,
                    _ => {}
                }
                self.count_expr(&b.left);
                self.count_expr(&b.right);
            }
            Expr::Unary(u) => self.count_expr(&u.expr),
            Expr::Paren(p) => self.count_expr(&p.expr),
            Expr::Reference(r) => self.count_expr(&r.expr),
            Expr::MethodCall(m) => {
                self.count_expr(&m.receiver);
                *self.calls.entry(m.method.to_string()).or_default() += 1;
                m.args.iter().for_each(|a| self.count_expr(a));
            }
            Expr::Call(c) => {
                if let Expr::Path(p) = &*c.func {
                    let segs = &p.path.segments;
                    if segs.len() >= 2 && segs[segs.len() - 2].ident == "runtime" {
                        let name = segs[segs.len() - 1].ident.to_string();
                        *self.calls.entry(name).or_default() += 1;
                    }
                } else {
                    self.count_expr(&c.func);
                }
                c.args.iter().for_each(|a| self.count_expr(a));
            }
            Expr::Array(a) => a.elems.iter().for_each(|x| self.count_expr(x)),
            Expr::Tuple(t) => t.elems.iter().for_each(|x| self.count_expr(x)),
            Expr::Index(i) => {
                self.count_expr(&i.expr);
                self.count_expr(&i.index);
            }
            Expr::Field(f) => self.count_expr(&f.base),
            // Paths and literals hold no operation; nothing else is emitted,
            // and anything else is counted from its tokens.
            Expr::Path(_) | Expr::Lit(_) => {}
            other => self.count(other.to_token_stream()),
        }
    }

    fn count(&mut self, ts: TokenStream) {
        // Whether the previous token ends an operand, which makes a following
        // `-` binary; a `-` after an operator or an opening is a negation.
        let mut after_operand = false;
        let mut prev_dot = false;
        // Whether the tokens just before are `runtime::`, the path of the runtime's
        // elementary functions (`crate::runtime::sin_cos(x)`), counted like methods.
        let mut after_runtime = false;
        let mut prev: Option<TokenTree> = None;
        let mut tokens = ts.into_iter().peekable();
        while let Some(t) = tokens.next() {
            match &t {
                TokenTree::Group(g) => {
                    // Indices are integer literals, so brackets add nothing
                    // but the array of the returned vector.
                    self.count(g.stream());
                    after_operand = true;
                }
                TokenTree::Ident(i) => {
                    let is_call = matches!(tokens.peek(), Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Parenthesis);
                    if (prev_dot || after_runtime) && is_call {
                        *self.calls.entry(i.to_string()).or_default() += 1;
                    }
                    after_operand = true;
                }
                TokenTree::Literal(_) => after_operand = true,
                TokenTree::Punct(p) => {
                    match p.as_char() {
                        '+' if after_operand => self.add += 1,
                        '-' if after_operand => self.add += 1,
                        '*' if after_operand => self.mul += 1,
                        '/' => self.div += 1,
                        _ => {}
                    }
                    after_operand = false;
                }
            }
            prev_dot = matches!(&t, TokenTree::Punct(p) if p.as_char() == '.');
            // `::` is two joint `:` puncts; `runtime` then `:` then `:` sets the flag.
            after_runtime = match (&prev, &t) {
                (Some(TokenTree::Ident(i)), TokenTree::Punct(p)) if p.as_char() == ':' => {
                    *i == "runtime"
                }
                (Some(TokenTree::Punct(q)), TokenTree::Punct(p)) => {
                    after_runtime && q.as_char() == ':' && p.as_char() == ':'
                }
                _ => false,
            };
            prev = Some(t);
        }
    }
}

/// The operation counts of every function in an emitted model file, keyed
/// `module::function`, in file order.
pub fn count_file(src: &str) -> Result<Vec<(String, Ops)>> {
    let file = syn::parse_file(src).context("parsing an emitted file to count its operations")?;
    Ok(count_parsed(&file))
}

/// [`count_file`] of a file already parsed: the emitter counts the tree it
/// formats, rather than parsing its own output again.
pub fn count_parsed(file: &syn::File) -> Vec<(String, Ops)> {
    count_parsed_with(file, &mut BTreeMap::new())
}

/// [`count_parsed`], taking the counts of the functions in `known` (keyed
/// `module::function`, as counted where they were emitted) instead of
/// counting them again from their printed bodies.
pub fn count_parsed_with(
    file: &syn::File,
    known: &mut BTreeMap<String, Ops>,
) -> Vec<(String, Ops)> {
    let mut out = Vec::new();
    walk(&file.items, "", known, &mut out);
    out
}

fn walk(
    items: &[syn::Item],
    path: &str,
    known: &mut BTreeMap<String, Ops>,
    out: &mut Vec<(String, Ops)>,
) {
    for item in items {
        match item {
            syn::Item::Mod(m) => {
                if let Some((_, inner)) = &m.content {
                    walk(inner, &format!("{path}{}::", m.ident), known, out);
                }
            }
            syn::Item::Fn(f) => {
                let name = format!("{path}{}", f.sig.ident);
                let ops = known.remove(&name).unwrap_or_else(|| {
                    let mut ops = Ops::default();
                    ops.count(f.block.to_token_stream());
                    ops
                });
                out.push((name, ops));
            }
            _ => {}
        }
    }
}

/// The operation counts of one function's body, counted from its tokens as
/// [`count_parsed`] counts each function.
pub(crate) fn count_fn(f: &syn::ItemFn) -> Ops {
    let mut ops = Ops::default();
    ops.count(f.block.to_token_stream());
    ops
}

/// The table of `generated/OPS.md`: one row per emitted function, from each
/// model's counts ([`count_file`]) in model order.
pub fn table(header: &str, files: &[(String, Vec<(String, Ops)>)]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<!-- {header} -->\n");
    s.push_str(
        "# Operations per call of the emitted functions\n\n\
         Counted from the emitted Rust by `xtask/src/ops.rs`: binary `+`/`−`, `*`, `/` and calls of \
         elementary functions, per call of each function (loops excepted: the emitted functions \
         have none). The code is emitted from the factored form (see ARCHITECTURE.md); a change \
         in cost shows here as a diff.\n\n\
         | function | add | mul | div | calls |\n|---|---:|---:|---:|---|\n",
    );
    for (model, counts) in files {
        for (f, ops) in counts {
            let calls: Vec<String> = ops.calls.iter().map(|(n, k)| format!("{n} {k}")).collect();
            let _ = writeln!(
                s,
                "| `{model}::{f}` | {} | {} | {} | {} |",
                ops.add,
                ops.mul,
                ops.div,
                calls.join(", ")
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ops(body: &str) -> Ops {
        let src = format!("fn f(x: &[f64], a: f64, b: f64) -> f64 {{ {body} }}");
        count_file(&src).unwrap().remove(0).1
    }

    #[test]
    fn negation_is_not_a_subtraction() {
        let o = ops("-a * b - (-a) / x[0usize]");
        assert_eq!((o.add, o.mul, o.div), (1, 1, 1));
    }

    #[test]
    fn method_calls_are_counted_by_name() {
        let o = ops("let (s, c) = a.sin_cos(); s * c + b.sqrt() + a.sqrt()");
        assert_eq!(o.calls.get("sin_cos"), Some(&1));
        assert_eq!(o.calls.get("sqrt"), Some(&2));
        assert_eq!((o.add, o.mul), (2, 1));
    }

    /// The runtime's functions count by name; other path calls (constructors) do not.
    #[test]
    fn runtime_calls_are_counted_by_name() {
        let o = ops("let (s, c) = crate::runtime::sin_cos(a * b); \
             nalgebra::SVector::from([s - c, runtime_x(s)])");
        assert_eq!(o.calls.get("sin_cos"), Some(&1));
        assert_eq!(o.calls.len(), 1, "{:?}", o.calls);
        assert_eq!((o.add, o.mul), (1, 1));
    }
}
