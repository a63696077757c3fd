//! Turns a model's `emit` requests into Rust modules: first-order systems
//! with their Jacobians, mass-matrix systems, and plain functions, each with
//! the glue that plugs it into the hand-written runtime of `generated/`.
//!
//! Nothing here knows the tethered satellite: names, parameters and inputs all
//! come from the model.

use crate::codegen::{self, Arg, FnSpec, Input, Output};
use anyhow::{Context, Result, bail};
use proc_macro2::{Ident, Span, TokenStream};
use quote::quote;
use rustc_hash::FxHashMap as HashMap;
use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, Mutex};
use tethys_derive::{Ctx, Id, Node, text};
use tethys_model::spelling::ascii_spelling;
use tethys_model::{Declared, Derivation, EmitKind, EmitSpec};

/// A snake-case ASCII name for an engine symbol: `θ′` → `theta_p`,
/// `Ṡ` → `s_dot`, `Q̃_θ` → `q_tilde_theta`, `μ₂` → `mu2`.
pub fn rust_name(ctx: &Ctx, id: Id) -> String {
    match ctx.node(id) {
        Node::Param(n) | Node::Var(n) => ascii(ctx.name_str(*n)),
        Node::Coord { name, order, wrt } => {
            let base = ascii(ctx.name_str(*name));
            let dots = ctx.name_str(*wrt) == tethys_derive::print::TIME;
            let suffix = match (order, dots) {
                (0, _) => String::new(),
                (1, true) => "_dot".into(),
                (2, true) => "_ddot".into(),
                (1, false) => "_p".into(),
                (2, false) => "_pp".into(),
                (k, _) => format!("_d{k}"),
            };
            // `x_` and `_dot` make `x_dot`: a doubled underscore is not
            // snake case, and rustc warns of it in the emitted code.
            squeeze(&format!("{base}{suffix}"))
        }
        Node::Apply { f, partials, .. } => {
            let base = ascii(&ctx.def(*f).name);
            let parts: String = partials.iter().map(|p| format!("_d{p}")).collect();
            squeeze(&format!("{base}{parts}"))
        }
        _ => "value".into(),
    }
}

/// A snake-case ASCII transliteration of a model name: its spelling on the
/// command line ([`ascii_spelling`]: Greek letters by name, subscript
/// digits as digits, marks as `_tilde`, `_hat`, …) lowercased, so that
/// capitals fold to the small letter's name like Latin ones, and anything
/// else as its code point, so that every character counts. It is a base:
/// [`assign_names`] makes the names of one module distinct and keeps them
/// off Rust keywords and the emitted code's own names.
fn ascii(s: &str) -> String {
    let mut out = String::new();
    for c in ascii_spelling(s).chars() {
        if c.is_ascii_alphanumeric() || c == '_' {
            out.push(c.to_ascii_lowercase());
        } else {
            out.push_str(&format!("_u{:x}", u32::from(c)));
        }
    }
    let mut squeezed = squeeze(&out);
    // A leading underscore or digit would make an unused-variable name or
    // no identifier at all.
    if squeezed.starts_with(|c: char| c == '_' || c.is_ascii_digit()) {
        squeezed.insert(0, 'v');
    }
    squeezed
}

/// `s` with every run of underscores made one.
fn squeeze(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if !(c == '_' && out.ends_with('_')) {
            out.push(c);
        }
    }
    out
}

/// Rust's keywords, strict and reserved, in every edition.
const RUST_KEYWORDS: &[&str] = &[
    "abstract", "as", "async", "await", "become", "box", "break", "const", "continue", "crate",
    "do", "dyn", "else", "enum", "extern", "false", "final", "fn", "for", "gen", "if", "impl",
    "in", "let", "loop", "macro", "match", "mod", "move", "mut", "override", "priv", "pub", "ref",
    "return", "self", "static", "struct", "super", "trait", "true", "try", "type", "typeof",
    "union", "unsafe", "unsized", "use", "virtual", "where", "while", "yield",
];

/// The emitted functions' own arguments, which no symbol's local may take.
const ARGUMENTS: &[&str] = &["x", "p", "u"];

/// What the hand-written glue of a module names: its functions and the
/// locals beside the independent variable's argument, which therefore must
/// not take any of them.
const GLUE: &[&str] = &[
    "a",
    "lu",
    "dm",
    "df",
    "dx",
    "da",
    "jac",
    "r",
    "s",
    "i",
    "j",
    "k",
    "rhs",
    "jacobian",
    "eval",
    "mass_matrix",
    "forces",
    "mass_matrix_jacobian",
    "forces_jacobian",
    "accelerations",
];

/// Whether `name` may not be a symbol's Rust name: a keyword, an argument,
/// a temporary (`t0`, `t1`, …), or, for the independent variable, a name of
/// the glue.
fn reserved(name: &str, indep: bool) -> bool {
    let temp = name
        .strip_prefix('t')
        .is_some_and(|d| !d.is_empty() && d.chars().all(|c| c.is_ascii_digit()));
    temp || RUST_KEYWORDS.contains(&name)
        || ARGUMENTS.contains(&name)
        || (indep && GLUE.contains(&name))
}

/// Distinct Rust names for `symbols` (the independent variable first if
/// `indep` is set): each takes its [`rust_name`] unless that is reserved or
/// taken, and otherwise the first free of `NAME_`, `NAME_2`, `NAME_3`, ….
/// Symbols claim names in a fixed order, those whose model name is already
/// the Rust name first (so `m` stays `m` beside `M`), then those without
/// capitals (θ before Θ), then by model name, so that the result depends on
/// the model alone.
pub fn assign_names(ctx: &Ctx, symbols: &[Id], indep: Option<Id>) -> HashMap<Id, String> {
    let mut order: Vec<(bool, bool, String, String, Id)> = symbols
        .iter()
        .chain(indep.iter())
        .map(|&id| {
            let base = rust_name(ctx, id);
            let shown = text(ctx, id);
            let capital = shown.chars().any(char::is_uppercase);
            (shown != base, capital, shown, base, id)
        })
        .collect();
    order.sort_by(|a, b| (a.0, a.1, &a.2, &a.3).cmp(&(b.0, b.1, &b.2, &b.3)));
    order.dedup_by_key(|x| x.4);
    let mut taken = BTreeSet::new();
    let mut out = HashMap::default();
    for (_, _, _, base, id) in order {
        let is_indep = Some(id) == indep;
        let name = std::iter::once(base.clone())
            .chain(std::iter::once(format!("{base}_")))
            .chain((2..).map(|k| format!("{base}_{k}")))
            .find(|n| !reserved(n, is_indep) && !taken.contains(n))
            .unwrap_or_default();
        taken.insert(name.clone());
        out.insert(id, name);
    }
    out
}

fn ident(s: &str) -> Ident {
    Ident::new(s, Span::call_site())
}

/// What an emitted system reads, classified from its free symbols, and the
/// Rust name of every symbol it binds.
struct Signature {
    /// Constant parameters, by Rust name.
    params: BTreeMap<String, Id>,
    /// Values supplied by the caller at each ν (or t): opaque functions and
    /// prescribed coordinates, by Rust name.
    inputs: BTreeMap<String, Id>,
    /// The Rust name of each state variable, parameter, input and of the
    /// independent variable.
    names: HashMap<Id, String>,
    /// The independent variable's Rust name, the first argument.
    indep: String,
}

fn signature(ctx: &mut Ctx, exprs: &[Id], state: &[Id], indep: &str) -> Result<Signature> {
    let mut params = Vec::new();
    let mut inputs = Vec::new();
    for a in ctx.atoms_in_turn(exprs) {
        if state.contains(&a) {
            continue;
        }
        match ctx.node(a) {
            Node::Var(n) if ctx.name_str(*n) == indep => continue,
            Node::Param(_) => params.push(a),
            Node::Var(_) => bail!(
                "{} is an independent variable other than {indep}",
                text(ctx, a)
            ),
            _ => inputs.push(a),
        }
    }
    let indep_id = ctx.var(indep);
    let symbols: Vec<Id> = state
        .iter()
        .chain(&params)
        .chain(&inputs)
        .copied()
        .collect();
    let names = assign_names(ctx, &symbols, Some(indep_id));
    let by_name = |ids: &[Id]| -> BTreeMap<String, Id> {
        ids.iter().map(|&id| (names[&id].clone(), id)).collect()
    };
    Ok(Signature {
        params: by_name(&params),
        inputs: by_name(&inputs),
        indep: names[&indep_id].clone(),
        names,
    })
}

/// A value as a reader would write it: `5000`, `0.17`, `7.5e-4`, `3.986004418e14`.
fn value_text(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The documentation of a parameter field: its model name, its unit and its
/// default where the model declares them.
fn param_doc(name: &str, declared: Option<&Declared>) -> String {
    let unit = declared
        .and_then(|d| d.unit.as_ref())
        .map(|u| {
            if u.dim.is_one() && u.text == "1" {
                ", dimensionless".to_owned()
            } else {
                format!(", in {}", u.text)
            }
        })
        .unwrap_or_default();
    let default = declared
        .and_then(|d| d.value)
        .map(|v| format!("; default {}", value_text(v)))
        .unwrap_or_default();
    format!(" The parameter `{name}`{unit}{default}.")
}

/// `Params`, with `Default` giving the model's defaults when it declares one
/// for every field (a zero default would be a silent wrong value, so a
/// `Params` with any field undeclared has no `Default`).
fn params_items(
    sig: &Signature,
    ctx: &Ctx,
    declared: &BTreeMap<String, Declared>,
) -> Result<Vec<syn::Item>> {
    let names: Vec<String> = sig.params.values().map(|&id| text(ctx, id)).collect();
    let fields = sig
        .params
        .keys()
        .zip(&names)
        .map(|(k, n)| (k.as_str(), param_doc(n, declared.get(n))));
    let mut items = vec![struct_item(
        "params",
        || {
            quote! {
                /// The model's constant parameters that this system reads.
                #[derive(Clone, Copy, Debug, PartialEq)]
                pub struct Params {}
            }
        },
        fields,
    )?];
    let defaults: Option<Vec<f64>> = names
        .iter()
        .map(|n| declared.get(n).and_then(|d| d.value))
        .collect();
    if let Some(vs) = defaults {
        let mut item = template("default", || {
            quote! {
                impl Default for Params {
                    /// The defaults the model declares.
                    fn default() -> Self {
                        Self {}
                    }
                }
            }
        })?;
        let lits = sig.params.keys().zip(vs);
        default_fields(&mut item, lits).context("the emitted `Default` is not a struct literal")?;
        items.push(item);
    }
    Ok(items)
}

thread_local! {
    /// The items that every module's `Params` and `InputValues` start from,
    /// parsed once per thread (syn's trees cannot cross threads), by name.
    /// Only looked up, never iterated.
    static TEMPLATES: std::cell::RefCell<HashMap<&'static str, syn::Item>> =
        std::cell::RefCell::new(HashMap::default());
}

/// The item of `tokens`, parsed on the first use of `key` on this thread.
fn template(key: &'static str, tokens: impl FnOnce() -> TokenStream) -> Result<syn::Item> {
    if let Some(item) = TEMPLATES.with(|t| t.borrow().get(key).cloned()) {
        return Ok(item);
    }
    let item: syn::Item = syn::parse2(tokens()).context("an emitted item does not parse")?;
    TEMPLATES.with(|t| t.borrow_mut().insert(key, item.clone()));
    Ok(item)
}

/// The struct of the template `key` with a documented `pub NAME: f64`
/// field for each of `fields` (name and documentation), the tree that
/// parsing the struct written out gives.
fn struct_item<'a>(
    key: &'static str,
    tokens: impl FnOnce() -> TokenStream,
    fields: impl Iterator<Item = (&'a str, String)>,
) -> Result<syn::Item> {
    let mut item = template(key, tokens)?;
    let syn::Item::Struct(s) = &mut item else {
        bail!("internal error: the template `{key}` is not a struct");
    };
    let syn::Fields::Named(named) = &mut s.fields else {
        bail!("internal error: the template `{key}` has no named fields");
    };
    let ty = codegen::parsed_type(&quote!(f64))?;
    for (name, doc) in fields {
        named.named.push(syn::Field {
            attrs: vec![codegen::doc_attr(&doc)],
            vis: syn::Visibility::Public(Default::default()),
            mutability: syn::FieldMutability::None,
            ident: Some(ident(name)),
            colon_token: Some(Default::default()),
            ty: ty.clone(),
        });
        named.named.push_punct(Default::default());
    }
    Ok(item)
}

/// Fills the struct literal `Self {}` that `default()` returns with a
/// `name: value` for each of `fields`; `None` if the item is not that.
fn default_fields<'a>(
    item: &mut syn::Item,
    fields: impl Iterator<Item = (&'a String, f64)>,
) -> Option<()> {
    let syn::Item::Impl(i) = item else {
        return None;
    };
    let syn::ImplItem::Fn(f) = i.items.first_mut()? else {
        return None;
    };
    let syn::Stmt::Expr(syn::Expr::Struct(lit), None) = f.block.stmts.first_mut()? else {
        return None;
    };
    for (name, v) in fields {
        lit.fields.push(syn::FieldValue {
            attrs: Vec::new(),
            member: syn::Member::Named(ident(name)),
            colon_token: Some(Default::default()),
            expr: crate::tree::lit(proc_macro2::Literal::f64_unsuffixed(v)),
        });
        lit.fields.push_punct(Default::default());
    }
    Some(())
}

/// The common items: `Params`, `InputValues`, the `Inputs` trait.
fn common_items(
    sig: &Signature,
    ctx: &Ctx,
    indep: &str,
    declared: &BTreeMap<String, Declared>,
) -> Result<Vec<Piece>> {
    let mut items = params_items(sig, ctx, declared)?;
    let docs = sig.inputs.iter().map(|(k, &id)| {
        let name = text(ctx, id);
        let unit = match crate::registry::unit_text(&name, indep, declared).as_str() {
            "" => String::new(),
            "1" => ", dimensionless".to_owned(),
            u => format!(", in {u}"),
        };
        (k.as_str(), format!(" The value of `{name}`{unit}."))
    });
    items.push(struct_item(
        "input_values",
        || {
            quote! {
                /// The values the caller supplies at each point of the independent variable.
                #[derive(Clone, Copy, Debug, Default, PartialEq)]
                pub struct InputValues {}
            }
        },
        docs,
    )?);
    Ok(vec![
        Piece::Items(items),
        Piece::Glue(Glue::Inputs(sig.indep.clone(), indep.to_owned())),
    ])
}

/// The `Inputs` trait and its implementations for closures, over the
/// independent variable `iv` as Rust spells it and `indep` as the model does.
fn inputs_trait(iv: &str, indep: &str) -> TokenStream {
    let iv = ident(iv);
    let at_doc = format!(" The inputs at `{indep}`.");
    quote! {
        /// A source of [`InputValues`]: any closure `Fn(f64) -> InputValues` or trait object.
        pub trait Inputs {
            #[doc = #at_doc]
            fn at(&self, #iv: f64) -> InputValues;
        }
        impl<F: Fn(f64) -> InputValues> Inputs for F {
            fn at(&self, #iv: f64) -> InputValues {
                self(#iv)
            }
        }
        impl Inputs for dyn Fn(f64) -> InputValues + '_ {
            fn at(&self, #iv: f64) -> InputValues {
                self(#iv)
            }
        }
    }
}

/// The bindings of parameters (`p.x`), inputs (`u.x`), the state (`x[i]`)
/// and the independent variable.
fn bindings(sig: &Signature, state: &[Id], indep_id: Option<Id>) -> Vec<Input> {
    let mut out = Vec::new();
    if let Some(v) = indep_id {
        out.push(Input::ident(v, &sig.indep));
    }
    for (i, &s) in state.iter().enumerate() {
        out.push(Input::new(s, &sig.names[&s], quote!(x[#i])));
    }
    for (k, &id) in &sig.params {
        let f = ident(k);
        out.push(Input::new(id, k, quote!(p.#f)));
    }
    for (k, &id) in &sig.inputs {
        let f = ident(k);
        out.push(Input::new(id, k, quote!(u.#f)));
    }
    out
}

fn std_args(indep: &str, n: usize) -> Vec<Arg> {
    vec![
        Arg::new(indep, quote!(f64)),
        Arg::new("x", quote!(&nalgebra::SVector<f64, #n>)),
        Arg::new("p", quote!(&Params)),
        Arg::new("u", quote!(&InputValues)),
    ]
}

/// A function of the standard signature `(ν, x, p, u)` whose documentation
/// is `first` followed by the common lines of its module.
#[allow(clippy::too_many_arguments)]
fn fn_spec(
    name: &str,
    first: impl Into<String>,
    doc: &[String],
    indep: &str,
    n: usize,
    inputs: Vec<Input>,
    outputs: Vec<Id>,
    output: Output,
    attrs: Vec<TokenStream>,
) -> FnSpec {
    let mut lines = vec![first.into()];
    lines.extend_from_slice(doc);
    FnSpec {
        name: name.into(),
        doc: lines,
        args: std_args(indep, n),
        inputs,
        outputs,
        output,
        attrs,
    }
}

fn origin(d: &Derivation, spec: &EmitSpec) -> Vec<String> {
    let eq = spec
        .eq
        .as_deref()
        .map(|e| format!("equation {e}, "))
        .unwrap_or_default();
    vec![format!(
        " Emitted from {eq}`{}` line {}: {}.",
        d.path,
        spec.line,
        spec.items.join(", ")
    )]
}

/// What the registry of emitted systems needs to know of one module: its
/// kind, its state and the parameters and inputs it reads, each as the Rust
/// field name and the model's own spelling.
#[derive(Clone, Debug)]
pub struct ModuleMeta {
    /// The module (system) name.
    pub name: String,
    /// What was emitted.
    pub kind: EmitKind,
    /// The independent variable as the model writes it.
    pub indep: String,
    /// The state variables as the model writes them, in order.
    pub state: Vec<String>,
    /// The parameters: (Rust field, model name), sorted by field.
    pub params: Vec<(String, String)>,
    /// The inputs: (Rust field, model name), sorted by field.
    pub inputs: Vec<(String, String)>,
    /// The named results a function module returns, in order.
    pub outputs: Vec<String>,
    /// The unit of each output where the model's units give one, else empty.
    pub output_units: Vec<String>,
}

/// One module being emitted: what every emit kind needs, and its items so far.
struct Emitting<'a> {
    spec: &'a EmitSpec,
    /// The provenance and state lines every function's doc ends with.
    doc: Vec<String>,
    declared: BTreeMap<String, Declared>,
    indep_id: Option<Id>,
    /// The dimension of the state.
    n: usize,
    /// The module's items so far: the glue as tokens, the functions as
    /// trees, which are built without a parse ([`codegen::emit_item`]).
    items: Vec<Piece>,
    /// The operation counts of each emitted function, by name.
    ops: BTreeMap<String, crate::ops::Ops>,
}

/// An item, or several, of an emitted module.
enum Piece {
    /// Items built already.
    Items(Vec<syn::Item>),
    /// Items that depend only on the key, parsed once per thread.
    Glue(Glue),
    Fn(Box<syn::ItemFn>),
}

/// The glue items that many modules share word for word, by what they
/// depend on: the independent variable (as Rust and as the model spell it),
/// the state's dimension and the number of coordinates.
#[derive(Clone, PartialEq, Eq, Hash)]
enum Glue {
    Inputs(String, String),
    SystemStruct(usize),
    Ode(String, usize),
    Mass(String, usize, usize),
}

impl Glue {
    fn tokens(&self) -> TokenStream {
        match self {
            Glue::Inputs(iv, indep) => inputs_trait(iv, indep),
            Glue::SystemStruct(n) => system_struct(*n),
            Glue::Ode(iv, n) => ode_system(&ident(iv), *n),
            Glue::Mass(iv, n, m) => mass_glue(&ident(iv), *n, *m),
        }
    }
}

/// The glue of one key formatted as a module's items, with the operation
/// counts of its functions by name, in order.
pub(crate) struct GlueText {
    /// The items' lines as prettyplease formats them inside a module.
    text: String,
    /// The operation counts of the glue's functions, by name.
    ops: Vec<(String, crate::ops::Ops)>,
}

/// The glue formatted so far, by key, shared by the pool's threads (text
/// crosses threads where syn's trees cannot): parsing and formatting the
/// glue that every module of a kind repeats word for word cost `cargo xtask
/// derive` several million instructions. Only looked up, never iterated.
static GLUE_TEXT: std::sync::LazyLock<Mutex<HashMap<Glue, Arc<GlueText>>>> =
    std::sync::LazyLock::new(|| Mutex::new(HashMap::default()));

/// The formatted items of `glue`, parsed and formatted on its first use.
fn glue_text(glue: Glue) -> Result<Arc<GlueText>> {
    let lock = || GLUE_TEXT.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(t) = lock().get(&glue) {
        return Ok(Arc::clone(t));
    }
    let file =
        syn::parse2::<syn::File>(glue.tokens()).context("the emitted glue does not parse")?;
    let ops = crate::ops::count_parsed(&file);
    let text = Arc::new(GlueText {
        text: items_text(file.items)?,
        ops,
    });
    // Another thread may have formatted the same glue meanwhile: the text
    // is the same either way.
    lock().insert(glue, Arc::clone(&text));
    Ok(text)
}

/// `items` as prettyplease formats them inside a module: the lines between
/// `pub mod m {` and `}`. prettyplease lays out each item of a module on
/// its own, from a fresh line at the module's indentation, so the lines of
/// a module are those of its items formatted in runs (the test
/// `items_formatted_in_runs_format_the_module`).
fn items_text(items: Vec<syn::Item>) -> Result<String> {
    if items.is_empty() {
        return Ok(String::new());
    }
    let m = syn::ItemMod {
        attrs: Vec::new(),
        vis: syn::Visibility::Public(Default::default()),
        unsafety: None,
        mod_token: Default::default(),
        ident: ident("m"),
        content: Some((Default::default(), items)),
        semi: None,
    };
    let text = unparse_item(syn::Item::Mod(m));
    text.strip_prefix("pub mod m {\n")
        .and_then(|t| t.strip_suffix("}\n"))
        .map(str::to_owned)
        .context("internal error: a module's items do not format between its braces")
}

/// One item formatted as a file of its own.
fn unparse_item(item: syn::Item) -> String {
    prettyplease::unparse(&syn::File {
        shebang: None,
        attrs: Vec::new(),
        items: vec![item],
    })
}

/// The body of an emitted module: its inner doc attribute and its items.
pub struct ModuleBody {
    /// The inner attributes (`#![doc = …]`).
    pub attrs: Vec<syn::Attribute>,
    /// The items, in order: built, or glue formatted already.
    pub(crate) parts: Vec<Part>,
    /// The operation counts of the emitted functions among the items, by
    /// name; the glue's functions are counted from their trees.
    pub ops: BTreeMap<String, crate::ops::Ops>,
}

/// An item of an emitted module, or glue already formatted.
#[allow(
    clippy::large_enum_variant,
    reason = "a module holds a few dozen parts, each moved once"
)]
pub(crate) enum Part {
    /// An item as syn's tree.
    Item(syn::Item),
    /// The glue of one key, formatted.
    Glue(Arc<GlueText>),
}

impl std::fmt::Debug for ModuleBody {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // syn's trees implement `Debug` only with a feature this crate
        // does not need; the counts say what a body holds.
        f.debug_struct("ModuleBody")
            .field("attrs", &self.attrs.len())
            .field("parts", &self.parts.len())
            .finish()
    }
}

/// The parts of `pieces`: the glue formatted, the items as built.
fn parts(pieces: Vec<Piece>) -> Result<Vec<Part>> {
    let mut parts = Vec::new();
    for p in pieces {
        match p {
            Piece::Items(built) => parts.extend(built.into_iter().map(Part::Item)),
            Piece::Glue(g) => parts.push(Part::Glue(glue_text(g)?)),
            Piece::Fn(f) => parts.push(Part::Item(syn::Item::Fn(*f))),
        }
    }
    Ok(parts)
}

impl Emitting<'_> {
    /// The parameter, input and glue items of a signature, and the bindings
    /// of its functions' inputs.
    fn begin(&mut self, ctx: &Ctx, sig: &Signature) -> Result<Vec<Input>> {
        let indep = &self.spec.indep;
        self.items
            .extend(common_items(sig, ctx, indep, &self.declared)?);
        Ok(bindings(sig, &self.spec.state, self.indep_id))
    }

    /// Emits one function of the module.
    #[allow(clippy::too_many_arguments)]
    fn function(
        &mut self,
        ctx: &Ctx,
        sig: &Signature,
        name: &str,
        summary: impl Into<String>,
        inputs: Vec<Input>,
        outputs: Vec<Id>,
        output: Output,
        attrs: Vec<TokenStream>,
    ) -> Result<()> {
        let f = fn_spec(
            name, summary, &self.doc, &sig.indep, self.n, inputs, outputs, output, attrs,
        );
        let (item, ops) = codegen::emit_counted(ctx, &f)?;
        self.ops.insert(name.to_owned(), ops);
        self.items.push(Piece::Fn(Box::new(item)));
        Ok(())
    }
}

/// One `emit` request as a Rust module, with what the registry says of it.
pub fn module(d: &mut Derivation, spec: &EmitSpec) -> Result<(ModuleBody, ModuleMeta)> {
    let ctx = &mut d.ctx;
    let state_doc: Vec<String> = spec
        .state
        .iter()
        .enumerate()
        .map(|(i, &s)| format!("`x[{i}]` = {}", text(ctx, s)))
        .collect();
    let state_line = format!(" The state: {}.", state_doc.join(", "));
    let indep_id = Some(ctx.var(&spec.indep));
    let mut doc = origin(d, spec);
    doc.push(state_line.clone());
    let mod_doc = format!(
        " `{}`: {} of the model `{}`.{}",
        spec.name,
        match spec.kind {
            EmitKind::Ode => "a first-order system x′ = f(x)",
            EmitKind::Mass => "a mass-matrix system `mass_matrix(q) · q̈ = forces(q, q̇)`",
            EmitKind::Function => "functions of the state",
        },
        d.name,
        state_line
    );
    let mut em = Emitting {
        spec,
        doc,
        declared: d.values.clone(),
        indep_id,
        n: spec.state.len(),
        items: Vec::new(),
        ops: BTreeMap::new(),
    };
    let ctx = &mut d.ctx;
    let sig = match spec.kind {
        EmitKind::Function => function_module(ctx, &mut em)?,
        EmitKind::Ode => ode_module(ctx, &mut em)?,
        EmitKind::Mass => mass_module(ctx, &mut em)?,
    };
    let mut meta = module_meta(&d.ctx, spec, &sig);
    meta.output_units = spec
        .items
        .iter()
        .map(|n| d.item(n).and_then(|i| i.unit.clone()).unwrap_or_default())
        .collect();
    let attrs = syn::parse2::<syn::File>(quote!(#![doc = #mod_doc]))
        .context("the module's doc does not parse")?
        .attrs;
    let parts = parts(em.items)?;
    Ok((
        ModuleBody {
            attrs,
            parts,
            ops: em.ops,
        },
        meta,
    ))
}

/// What the registry records of an emitted module.
fn module_meta(ctx: &Ctx, spec: &EmitSpec, sig: &Signature) -> ModuleMeta {
    let named = |m: &BTreeMap<String, Id>| -> Vec<(String, String)> {
        m.iter()
            .map(|(k, &id)| (k.clone(), text(ctx, id)))
            .collect()
    };
    ModuleMeta {
        name: spec.name.clone(),
        kind: spec.kind,
        indep: spec.indep.clone(),
        state: spec.state.iter().map(|&s| text(ctx, s)).collect(),
        params: named(&sig.params),
        inputs: named(&sig.inputs),
        outputs: spec.items.clone(),
        output_units: Vec::new(),
    }
}

/// `emit function`: `eval` of the listed expressions, factored with the
/// definitions folded, as for the mass system.
fn function_module(ctx: &mut Ctx, em: &mut Emitting) -> Result<Signature> {
    let spec = em.spec;
    let mut exprs = Vec::with_capacity(spec.exprs.len());
    for &e in &spec.exprs {
        // A derived result is simplified already; a `let` is not.
        let e = if ctx.is_simplified(e) {
            e
        } else {
            ctx.simplify(e)?
        };
        let e = crate::factor::distribute(ctx, e);
        let e = crate::factor::factored(ctx, e)?;
        exprs.push(ctx.expand_definitions(e)?);
    }
    let sig = signature(ctx, &exprs, &spec.state, &spec.indep)?;
    let inputs = em.begin(ctx, &sig)?;
    let output = if exprs.len() == 1 {
        Output::Scalar
    } else {
        Output::Array
    };
    let summary = format!(" {} at the given state.", spec.items.join(", "));
    em.function(ctx, &sig, "eval", summary, inputs, exprs, output, vec![])?;
    Ok(sig)
}

/// `emit ode`: x′ = f(x) with its Jacobian and the runtime glue.
fn ode_module(ctx: &mut Ctx, em: &mut Emitting) -> Result<Signature> {
    let spec = em.spec;
    let n = em.n;
    let unknowns = expanded(ctx, &spec.unknowns)?;
    let solved = ode_solved(ctx, spec, &unknowns)?;
    let rhs = ode_rhs(ctx, spec, &unknowns, &solved)?;
    let sig = signature(ctx, &rhs, &spec.state, &spec.indep)?;
    let inputs = em.begin(ctx, &sig)?;
    let jac: Vec<Id> = codegen::jacobian(ctx, &rhs, &spec.state)?
        .into_iter()
        .flatten()
        .collect();
    em.function(
        ctx,
        &sig,
        "rhs",
        " The right-hand side x′ = f(x).",
        inputs.clone(),
        rhs,
        Output::Vector,
        vec![quote!(#[inline])],
    )?;
    em.function(
        ctx,
        &sig,
        "jacobian",
        " The Jacobian ∂f/∂x, row i holding ∂fᵢ/∂x.",
        inputs,
        jac,
        Output::Matrix { rows: n, cols: n },
        vec![],
    )?;
    em.items.push(Piece::Glue(Glue::SystemStruct(n)));
    em.items.push(Piece::Glue(Glue::Ode(sig.indep.clone(), n)));
    Ok(sig)
}

/// The `System` of a first-order module.
fn ode_system(iv: &Ident, n: usize) -> TokenStream {
    quote! {
        impl<I: Inputs> crate::runtime::System<#n> for System<I> {
            fn rhs(&mut self, #iv: f64, x: &nalgebra::SVector<f64, #n>) -> nalgebra::SVector<f64, #n> {
                let u = self.inputs.at(#iv);
                rhs(#iv, x, &self.params, &u)
            }
        }
    }
}

/// Each expression with its definitions written out.
fn expanded(ctx: &mut Ctx, es: &[Id]) -> Result<Vec<Id>> {
    let mut out = Vec::with_capacity(es.len());
    for &e in es {
        out.push(
            ctx.expand_definitions(e)
                .with_context(|| format!("expanding {}", text(ctx, e)))?,
        );
    }
    Ok(out)
}

/// Each equation solved for its own unknown. Each is linear in the unknowns;
/// a diagonal coefficient matrix is solved symbolically by one division per
/// row, and any other coupling is an error that points to `emit mass`.
fn ode_solved(ctx: &mut Ctx, spec: &EmitSpec, unknowns: &[Id]) -> Result<Vec<Id>> {
    let exprs = expanded(ctx, &spec.exprs)?;
    let mut solved = Vec::new();
    for (i, &e) in exprs.iter().enumerate() {
        for (j, &u) in unknowns.iter().enumerate() {
            if i != j {
                let c = ctx.diff(e, u)?;
                if !ctx.is_identically_zero(c)? {
                    bail!(
                        "`emit ode {}`: equation {} contains {}; an ode needs each equation in its own unknown (use `emit mass`)",
                        spec.name,
                        spec.items[i],
                        text(ctx, u)
                    );
                }
            }
        }
        // Solved with definitions such as σ still folded, so that the
        // factored form keeps 1/σ one factor, then expanded.
        let folded = ctx.simplify(spec.exprs[i])?;
        let (a, b) = ctx
            .linear_coefficient(folded, spec.unknowns[i])
            .with_context(|| format!("solving {} for {}", spec.items[i], text(ctx, unknowns[i])))?;
        let nb = ctx.neg(b);
        let q = crate::factor::quotient(ctx, nb, a)?;
        solved.push(ctx.expand_definitions(q)?);
    }
    Ok(solved)
}

/// x′: each state variable's derivative is another state variable or one of
/// the solved unknowns.
fn ode_rhs(ctx: &mut Ctx, spec: &EmitSpec, unknowns: &[Id], solved: &[Id]) -> Result<Vec<Id>> {
    let indep_name = ctx.name(&spec.indep);
    let mut rhs = Vec::new();
    for &s in &spec.state {
        let ds = ctx.total_derivative(s, indep_name)?;
        if let Some(k) = spec.state.iter().position(|&x| x == ds) {
            rhs.push(spec.state[k]);
        } else if let Some(k) = unknowns.iter().position(|&u| u == ds) {
            rhs.push(solved[k]);
        } else {
            bail!(
                "`emit ode {}`: the derivative {} of state {} is neither in the state nor an unknown",
                spec.name,
                text(ctx, ds),
                text(ctx, s)
            );
        }
    }
    Ok(rhs)
}

/// M_ij = ∂E_i/∂ü_j and F = −E at ü = 0, formed with definitions such as
/// A(S, L) still folded and in factored form, so that CSE computes each
/// definition once, then expanded.
fn mass_parts(ctx: &mut Ctx, spec: &EmitSpec) -> Result<(Vec<Id>, Vec<Id>)> {
    let (mut mm, mut ff) = (Vec::new(), Vec::new());
    let zero = ctx.int(0);
    let zeros: Vec<(Id, Id)> = spec.unknowns.iter().map(|&u| (u, zero)).collect();
    for &e in &spec.exprs {
        let e = ctx.simplify(e)?;
        for &u in &spec.unknowns {
            let d = ctx.diff(e, u)?;
            let d = ctx.simplify(d)?;
            let d = crate::factor::factored(ctx, d)?;
            mm.push(ctx.expand_definitions(d)?);
        }
        let r = ctx.subs(e, &zeros)?;
        let r = ctx.neg(r);
        let r = crate::factor::distribute(ctx, r);
        let r = crate::factor::factored(ctx, r)?;
        ff.push(ctx.expand_definitions(r)?);
    }
    Ok((mm, ff))
}

/// `emit mass`: M, F and their partials by the state, solved numerically,
/// never inverted symbolically.
fn mass_module(ctx: &mut Ctx, em: &mut Emitting) -> Result<Signature> {
    let spec = em.spec;
    let (n, m) = (em.n, spec.unknowns.len());
    if n != 2 * m {
        bail!(
            "`emit mass {}`: the state must list each coordinate and its velocity, {} entries",
            spec.name,
            2 * m
        );
    }
    let (mm, ff) = mass_parts(ctx, spec)?;
    // The partial derivatives by the state, for the Jacobian of the
    // first-order system: ∂q̈/∂x_k = M⁻¹ (∂F/∂x_k − ∂M/∂x_k q̈).
    let dm: Vec<Id> = codegen::jacobian(ctx, &mm, &spec.state)?
        .into_iter()
        .flatten()
        .collect();
    let df: Vec<Id> = codegen::jacobian(ctx, &ff, &spec.state)?
        .into_iter()
        .flatten()
        .collect();
    let all: Vec<Id> = mm
        .iter()
        .chain(&ff)
        .chain(&dm)
        .chain(&df)
        .copied()
        .collect();
    let sig = signature(ctx, &all, &spec.state, &spec.indep)?;
    let inputs = em.begin(ctx, &sig)?;
    let parts = [
        (
            "mass_matrix",
            " The mass matrix: entry (i, j) is ∂E_i/∂q̈_j, E_i the i-th equation of motion.",
            mm,
            Output::Matrix { rows: m, cols: m },
        ),
        (
            "forces",
            " The generalised forces: `mass_matrix(q) · q̈ = forces(q, q̇)`.",
            ff,
            Output::Vector,
        ),
        (
            "mass_matrix_jacobian",
            " The partial derivatives of the mass matrix by the state: row i·m + j holds ∂M_ij/∂x.",
            dm,
            Output::Matrix {
                rows: m * m,
                cols: n,
            },
        ),
        (
            "forces_jacobian",
            " The Jacobian ∂F/∂x of the generalised forces, row i holding ∂F_i/∂x.",
            df,
            Output::Matrix { rows: m, cols: n },
        ),
    ];
    for (name, summary, exprs, output) in parts {
        em.function(
            ctx,
            &sig,
            name,
            summary,
            inputs.clone(),
            exprs,
            output,
            vec![],
        )?;
    }
    em.items.push(Piece::Glue(Glue::SystemStruct(n)));
    em.items
        .push(Piece::Glue(Glue::Mass(sig.indep.clone(), n, m)));
    Ok(sig)
}

/// The accelerations, the first-order Jacobian and the `System` of a
/// mass-matrix module. The state holds (q, q̇) pairs; q̈ comes from an LU
/// solve.
fn mass_glue(iv: &Ident, n: usize, m: usize) -> TokenStream {
    let vel: Vec<usize> = (0..m).map(|i| 2 * i + 1).collect();
    let pos_idx: Vec<usize> = (0..m).map(|i| 2 * i).collect();
    let acc: Vec<usize> = (0..m).collect();
    quote! {
        /// The accelerations q̈ = M⁻¹ F by an LU decomposition, or `None` where M is singular.
        #[must_use]
        pub fn accelerations(#iv: f64, x: &nalgebra::SVector<f64, #n>, p: &Params, u: &InputValues) -> Option<nalgebra::SVector<f64, #m>> {
            mass_matrix(#iv, x, p, u).lu().solve(&forces(#iv, x, p, u))
        }
        /// The Jacobian ∂f/∂x of the first-order system x′ = f(x), row i holding ∂fᵢ/∂x,
        /// from ∂q̈/∂x_k = M⁻¹ (∂F/∂x_k − ∂M/∂x_k q̈); `None` where M is singular.
        #[must_use]
        pub fn jacobian(#iv: f64, x: &nalgebra::SVector<f64, #n>, p: &Params, u: &InputValues) -> Option<nalgebra::SMatrix<f64, #n, #n>> {
            let lu = mass_matrix(#iv, x, p, u).lu();
            let a = lu.solve(&forces(#iv, x, p, u))?;
            let dm = mass_matrix_jacobian(#iv, x, p, u);
            crate::runtime::mass::jacobian(|r| lu.solve(r), &a, |r, k| dm[(r, k)], &forces_jacobian(#iv, x, p, u))
        }
        impl<I: Inputs> crate::runtime::System<#n> for System<I> {
            fn rhs(&mut self, #iv: f64, x: &nalgebra::SVector<f64, #n>) -> nalgebra::SVector<f64, #n> {
                let u = self.inputs.at(#iv);
                // A singular mass matrix yields NaN, which the integrator reports with ν and the state.
                let a = accelerations(#iv, x, &self.params, &u).unwrap_or_else(|| nalgebra::SVector::<f64, #m>::repeat(f64::NAN));
                let mut dx = nalgebra::SVector::<f64, #n>::zeros();
                #( dx[#pos_idx] = x[#vel]; )*
                #( dx[#vel] = a[#acc]; )*
                dx
            }
        }
    }
}

/// The state dimension and the `System` that binds parameters and inputs,
/// shared by first-order and mass-matrix modules alike.
fn system_struct(n: usize) -> TokenStream {
    quote! {
        /// The dimension of the state.
        pub const N: usize = #n;
        /// The system with its parameters and inputs, ready for the runtime's integrators.
        #[derive(Clone, Copy, Debug)]
        pub struct System<I> {
            /// The parameters.
            pub params: Params,
            /// The inputs.
            pub inputs: I,
        }
    }
}

/// The whole emitted file of a model, one inline module per `emit`: its
/// text, the registry's view of each module, and the operation counts of
/// its functions for `generated/OPS.md`.
#[derive(Debug)]
pub struct ModelFile {
    /// The formatted file.
    pub text: String,
    /// One entry per emitted module, in model order.
    pub modules: Vec<ModuleMeta>,
    /// The operation counts of every function, counted on the tree that
    /// was formatted ([`crate::ops::count_parsed`]).
    pub ops: Vec<(String, crate::ops::Ops)>,
}

/// The module `spec` emits, as the item of the file without its items and
/// the items themselves, with its metadata; an error is located at the
/// `emit` statement like every other model error. The module's emitted
/// functions' operation counts come with it, keyed `module::function` as
/// [`crate::ops::count_parsed`] names them.
fn module_item(
    d: &mut Derivation,
    spec: &EmitSpec,
    ops: &mut BTreeMap<String, crate::ops::Ops>,
) -> Result<(syn::ItemMod, Vec<Part>, ModuleMeta)> {
    let path = d.path.clone();
    let located = |e: anyhow::Error| {
        anyhow::anyhow!("{path}:{}: cannot emit `{}`: {e:#}", spec.pos, spec.name)
    };
    let (body, meta) = module(d, spec).map_err(located)?;
    // The model checked the name already; a name that is still no Rust
    // identifier is an error here, never a panic in `Ident::new`.
    let name: Ident = syn::parse_str(&spec.name).map_err(|e| {
        located(anyhow::anyhow!(
            "`{}` is not a Rust identifier: {e}",
            spec.name
        ))
    })?;
    let mut m: syn::ItemMod = syn::parse2(quote!(pub mod #name {}))
        .map_err(|e| located(anyhow::anyhow!("the module does not parse: {e}")))?;
    m.attrs = body.attrs;
    for (f, counted) in body.ops {
        ops.insert(format!("{name}::{f}"), counted);
    }
    Ok((m, body.parts, meta))
}

/// One module of a model's emitted file, formatted on its own: the files'
/// modules are emitted in parallel, each from its own copy of the
/// derivation, and [`assemble`] joins them.
#[derive(Debug)]
pub struct ModuleText {
    /// The module's item, formatted as prettyplease formats it in the file.
    pub text: String,
    /// What the registry records of it.
    pub meta: ModuleMeta,
    /// The operation counts of its functions, keyed `module::function`.
    pub ops: Vec<(String, crate::ops::Ops)>,
}

/// The module of `d`'s `emit` statement `index`, formatted ([`ModuleText`]).
pub fn module_text(d: &mut Derivation, index: usize) -> Result<ModuleText> {
    let Some(spec) = d.emits.get(index).cloned() else {
        bail!(
            "internal error: the model `{}` has no emit statement {index}",
            d.name
        );
    };
    let mut counted = BTreeMap::new();
    let (head, parts, meta) = module_item(d, &spec, &mut counted)?;
    let name = head.ident.to_string();
    // prettyplease formats a file's items one after the other, each from
    // its own tree, so a file of this item alone formats it as the model's
    // whole file does; the module's items are formatted in runs between
    // its glue, formatted once ([`items_text`]).
    let text = unparse_item(syn::Item::Mod(head));
    let mut text = text
        .strip_suffix("}\n")
        .context("internal error: a module does not end in a brace")?
        .to_owned();
    let mut ops = Vec::new();
    let mut run = Vec::new();
    for part in parts {
        match part {
            Part::Item(item) => {
                if let syn::Item::Fn(f) = &item {
                    let key = format!("{name}::{}", f.sig.ident);
                    let o = counted
                        .remove(&key)
                        .unwrap_or_else(|| crate::ops::count_fn(f));
                    ops.push((key, o));
                }
                run.push(item);
            }
            Part::Glue(g) => {
                text.push_str(&items_text(std::mem::take(&mut run))?);
                text.push_str(&g.text);
                ops.extend(
                    g.ops
                        .iter()
                        .map(|(f, o)| (format!("{name}::{f}"), o.clone())),
                );
            }
        }
    }
    text.push_str(&items_text(run)?);
    text.push_str("}\n");
    Ok(ModuleText { text, meta, ops })
}

/// The emitted file of the model `name` read from `path`, from its modules
/// in model order ([`module_text`]).
pub fn assemble(name: &str, path: &str, modules: Vec<ModuleText>) -> Result<ModelFile> {
    let doc = format!(" The code emitted from the model `{name}` ({path}).");
    let tree = syn::parse2::<syn::File>(quote!(#![doc = #doc]))
        .context("the file's doc does not parse")?;
    let mut text = codegen::render_tree(&codegen::generated_header(path), &tree);
    let mut metas = Vec::with_capacity(modules.len());
    let mut ops = Vec::new();
    for m in modules {
        text.push_str(&m.text);
        metas.push(m.meta);
        ops.extend(m.ops);
    }
    Ok(ModelFile {
        text,
        modules: metas,
        ops,
    })
}

/// The emitted file of a model ([`ModelFile`]): every module in turn, on
/// this thread, as `cargo xtask derive` makes them on several.
pub fn model_file(d: &mut Derivation) -> Result<ModelFile> {
    let mut modules = Vec::with_capacity(d.emits.len());
    for i in 0..d.emits.len() {
        modules.push(module_text(d, i)?);
    }
    assemble(&d.name.clone(), &d.path.clone(), modules)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A module formatted whole is its head, then its items formatted in
    /// runs and its glue formatted on its own, then its brace: the text
    /// [`module_text`] assembles, here for every kind of glue between items
    /// long enough to break over lines.
    #[test]
    fn items_formatted_in_runs_format_the_module() {
        let long: syn::Item = syn::parse2(quote! {
            /// A function whose lines break.
            pub fn f(x: &nalgebra::SVector<f64, 8usize>, p: &Params) -> nalgebra::SVector<f64, 2usize> {
                let t0 = x[0usize] * p.mass_of_the_station + x[1usize] * p.mass_of_the_subsatellite - x[2usize] * x[3usize] / p.tether_length;
                nalgebra::SVector::from([t0 * t0 * t0 - p.mass_of_the_station, (t0 + p.tether_length).sqrt() * crate::runtime::sin_cos(t0).0])
            }
        })
        .unwrap();
        let short: syn::Item = syn::parse2(quote!(
            pub const K: f64 = 1.0;
        ))
        .unwrap();
        let glue = [
            Glue::Inputs("nu".into(), "ν".into()),
            Glue::SystemStruct(8),
            Glue::Ode("t".into(), 4),
            Glue::Mass("nu".into(), 8, 4),
        ];
        let doc = " A module.";
        let mut head: syn::ItemMod = syn::parse2(quote!(
            pub mod name {}
        ))
        .unwrap();
        head.attrs = syn::parse2::<syn::File>(quote!(#![doc = #doc]))
            .unwrap()
            .attrs;
        let mut whole = head.clone();
        let mut text = unparse_item(syn::Item::Mod(head))
            .strip_suffix("}\n")
            .unwrap()
            .to_owned();
        for g in glue {
            let items = syn::parse2::<syn::File>(g.tokens()).unwrap().items;
            let content = &mut whole.content.as_mut().unwrap().1;
            content.extend([long.clone(), short.clone()]);
            content.extend(items);
            text.push_str(&items_text(vec![long.clone(), short.clone()]).unwrap());
            text.push_str(&glue_text(g).unwrap().text);
        }
        text.push_str("}\n");
        let formatted = unparse_item(syn::Item::Mod(whole));
        // The long function's statements break over lines, indented past
        // the function's body.
        assert!(formatted.contains("\n                "), "{formatted}");
        assert_eq!(text, formatted);
    }
}
