//! Emits `generated/src/registry.rs`: one `tethys_generated::dynamic::Entry` per emitted `ode` or
//! `mass` system of every model, with the glue that integrates it from plain
//! slices, so that one generic runner can run any model without code of its own.
//!
//! A system's monitors are the outputs of the model's `emit function` modules
//! over the same state whose inputs the system also has: the runner can then
//! evaluate them from the same parameters and inputs.

use crate::codegen;
use crate::emit::ModuleMeta;
use anyhow::{Context, Result};
use proc_macro2::{Ident, Span, TokenStream};
use quote::quote;
use std::collections::BTreeMap;
use tethys_model::{Declared, EmitKind};
use unicode_normalization::UnicodeNormalization;

/// What the registry needs of one model: its name, file and emitted modules.
#[derive(Clone, Debug)]
pub struct ModelMeta {
    /// The model's name.
    pub name: String,
    /// The model file, relative to the workspace root.
    pub path: String,
    /// Its emitted modules, in model order.
    pub modules: Vec<ModuleMeta>,
    /// The values and units the model declares, by name.
    pub values: BTreeMap<String, Declared>,
}

/// The base name and order of a derivative as the model writes it:
/// `θ′` → (θ, 1), `Ṙ` → (R, 1), `θ̇₁` → (θ₁, 1), `θ` → (θ, 0).
fn base_order(name: &str) -> (String, u8) {
    match tethys_derive::derivative_base(name) {
        Some((base, k)) => (base.nfc().collect(), k),
        None => (name.nfc().collect(), 0),
    }
}

/// A `Var` of the state: its unit is the coordinate's divided by the
/// independent variable's once per order, and its initial value is the
/// declared value (order 0) or rate (order 1).
fn state_var(name: &str, indep: &str, values: &BTreeMap<String, Declared>) -> TokenStream {
    let (base, k) = base_order(name);
    let d = values
        .get(&base)
        .or_else(|| values.get(&base.nfd().collect::<String>()));
    let default = match k {
        0 => d.and_then(|d| d.value),
        1 => d.and_then(|d| d.rate),
        _ => None,
    };
    var_lit(name, &unit_text(name, indep, values), default)
}

/// The unit of a state variable or input from the model's declarations: the
/// declared one, or for a derivative (`θ̇`, `S′`) the base's per the
/// independent variable's; empty where the model declares none.
pub(crate) fn unit_text(name: &str, indep: &str, values: &BTreeMap<String, Declared>) -> String {
    let (base, k) = base_order(name);
    let d = values
        .get(&base)
        .or_else(|| values.get(&base.nfd().collect::<String>()));
    let unit = d.and_then(|d| d.unit.as_ref()).map(|u| u.text.clone());
    let per = if indep == "t" {
        "s".to_owned()
    } else {
        values
            .get(indep)
            .and_then(|d| d.unit.as_ref())
            .map_or_else(|| indep.to_owned(), |u| u.text.clone())
    };
    match (unit, k) {
        (None, _) => String::new(),
        (Some(u), 0) => u,
        (Some(u), 1) if u == per => "1".into(),
        (Some(u), 1) => format!("{u}/{per}"),
        (Some(u), k) => format!("{u}/{per}^{k}"),
    }
}

/// A `Var` of a parameter, with its declared unit and default.
fn param_var(name: &str, values: &BTreeMap<String, Declared>) -> TokenStream {
    let d = values.get(name);
    let unit = d
        .and_then(|d| d.unit.as_ref())
        .map(|u| u.text.clone())
        .unwrap_or_default();
    var_lit(name, &unit, d.and_then(|d| d.value))
}

fn var_lit(name: &str, unit: &str, default: Option<f64>) -> TokenStream {
    let default = match default {
        Some(v) => {
            let v = proc_macro2::Literal::f64_unsuffixed(v);
            quote!(Some(#v))
        }
        None => quote!(None),
    };
    quote!(Var::new(#name, #unit, #default))
}

fn ident(s: &str) -> Ident {
    Ident::new(s, Span::call_site())
}

/// The whole registry file.
pub fn registry_file(models: &[ModelMeta]) -> Result<String> {
    let mut entries = Vec::new();
    let mut fns = Vec::new();
    for m in models {
        for sys in systems(m) {
            let (entry, glue) = system(m, sys, &monitors(m, sys));
            entries.push(entry);
            fns.push(glue);
        }
    }
    let sources: Vec<&str> = models.iter().map(|m| m.path.as_str()).collect();
    let tokens = quote! {
        #![doc = " The registry of every emitted `ode` and `mass` system, which the generic runner dispatches on."]
        use crate::dynamic::{Entry, InputSource, Kind, Monitor, Request, Run, RunError, Var};
        /// Every emitted system, by model (in derive order) and then in model order.
        pub static SYSTEMS: &[Entry] = &[];
        #(#fns)*
    };
    let mut file: syn::File =
        syn::parse2(tokens).context("the registry's tokens do not parse as a Rust file")?;
    // The entries are struct literals of paths, literals, calls and one
    // closure each, which `tree::expr` builds without syn's general parser
    // (a quarter of the file's parse).
    let systems = file.items.iter_mut().find_map(|item| match item {
        syn::Item::Static(s) if s.ident == "SYSTEMS" => Some(s),
        _ => None,
    });
    let systems = systems.context("internal error: the registry has no SYSTEMS")?;
    *systems.expr = crate::tree::expr(quote!(&[ #(#entries),* ]))
        .context("the registry's entries do not parse")?;
    Ok(codegen::render_tree(
        &codegen::generated_header(&sources.join(", ")),
        &file,
    ))
}

/// The model's `ode` and `mass` systems, each of which has an entry.
pub(crate) fn systems(m: &ModelMeta) -> impl Iterator<Item = &ModuleMeta> {
    m.modules.iter().filter(|s| s.kind != EmitKind::Function)
}

/// The monitors of a system: the model's `emit function` modules over the
/// same state that read no input the system lacks.
fn monitors<'a>(m: &'a ModelMeta, sys: &ModuleMeta) -> Vec<&'a ModuleMeta> {
    m.modules
        .iter()
        .filter(|f| f.kind == EmitKind::Function && f.state == sys.state)
        .filter(|f| {
            f.inputs
                .iter()
                .all(|(_, i)| sys.inputs.iter().any(|(_, j)| i == j))
        })
        .collect()
}

/// The parameters of a system's entry, as the model writes them, in the
/// entry's order: the system's and its monitors', one slot per model name
/// (each module may give a name its own Rust field), in name order.
pub(crate) fn entry_params(m: &ModelMeta, sys: &ModuleMeta) -> Vec<String> {
    let monitors = monitors(m, sys);
    let mut params = std::collections::BTreeSet::new();
    for (_, name) in sys
        .params
        .iter()
        .chain(monitors.iter().flat_map(|f| &f.params))
    {
        params.insert(name.clone());
    }
    params.into_iter().collect()
}

/// The entry of one system and the function that runs it.
fn system(m: &ModelMeta, sys: &ModuleMeta, monitors: &[&ModuleMeta]) -> (TokenStream, TokenStream) {
    let names = entry_params(m, sys);
    let params: BTreeMap<&str, &str> = names.iter().map(|n| (n.as_str(), n.as_str())).collect();
    let slot: BTreeMap<&str, usize> = params.keys().enumerate().map(|(i, k)| (*k, i)).collect();
    let islot: BTreeMap<&str, usize> = sys
        .inputs
        .iter()
        .enumerate()
        .map(|(i, (_, name))| (name.as_str(), i))
        .collect();
    let fname = ident(&format!("run_{}_{}", m.name, sys.name));
    let (model, source, name, indep) = (&m.name, &m.path, &sys.name, &sys.indep);
    let kind = match sys.kind {
        EmitKind::Mass => quote!(Kind::Mass),
        _ => quote!(Kind::Ode),
    };
    let state: Vec<TokenStream> = sys
        .state
        .iter()
        .map(|s| state_var(s, &sys.indep, &m.values))
        .collect();
    let pvars: Vec<TokenStream> = params.values().map(|s| param_var(s, &m.values)).collect();
    let ivars: Vec<TokenStream> = sys
        .inputs
        .iter()
        .map(|(_, s)| state_var(s, &sys.indep, &m.values))
        .collect();
    let mons: Vec<TokenStream> = monitors
        .iter()
        .flat_map(|f| {
            f.outputs.iter().enumerate().map(|(k, o)| {
                let module = &f.name;
                let unit = f.output_units.get(k).cloned().unwrap_or_default();
                quote!(Monitor { name: #o, module: #module, unit: #unit })
            })
        })
        .collect();
    let entry = quote! {
        Entry {
            model: #model,
            source: #source,
            system: #name,
            kind: #kind,
            indep: #indep,
            state: &[ #(#state),* ],
            params: &[ #(#pvars),* ],
            inputs: &[ #(#ivars),* ],
            monitors: &[ #(#mons),* ],
            run: |r, inputs| #fname(r, inputs),
        }
    };
    let n = sys.state.len();
    let ni = sys.inputs.len();
    let nm = mons.len();
    let np = params.len();
    let model_mod = ident(&m.name);
    let sys_mod = ident(&sys.name);
    let sys_params = struct_lit(&sys.params, &slot, quote!(p));
    let sys_inputs = struct_lit(&sys.inputs, &islot, quote!(v));
    let monitor_body = monitor_body(&model_mod, monitors, &slot, &islot, (n, ni));
    let read = read_inputs(ni);
    let singular = match sys.kind {
        EmitKind::Mass => quote! {
            |t: f64, x: &nalgebra::SVector<f64, #n>| {
                #read
                s::accelerations(t, x, &params, &s::InputValues #sys_inputs).is_none()
            }
        },
        _ => quote!(|_: f64, _: &nalgebra::SVector<f64, #n>| false),
    };
    let values = if ni == 0 {
        quote! {
            let _ = inputs;
            let values = |_: f64| s::InputValues {};
        }
    } else {
        quote! {
            let values = move |t: f64| {
                #read
                s::InputValues #sys_inputs
            };
        }
    };
    let doc = format!(" Runs `{}/{}` for the generic runner.", m.name, sys.name);
    let glue = quote! {
        #[doc = #doc]
        #[doc = ""]
        #[doc = " Generic over the inputs, so that inputs known at compile time (a compiled case, Rust closures) are inlined into the integrator's loop; the registry's entry takes them as `dyn InputSource`."]
        pub fn #fname<I: InputSource + ?Sized>(r: &Request<'_>, inputs: &I) -> Result<Run, RunError> {
            use crate::emitted::#model_mod::#sys_mod as s;
            let p = r.params;
            crate::dynamic::check_params(p, #np)?;
            let params = s::Params #sys_params;
            #values
            let system = s::System { params, inputs: values };
            crate::dynamic::run::<#n, _>(system, r, #indep, #nm, #monitor_body, #singular)
        }
    };
    (entry, glue)
}

/// The statements that read the `ni` inputs at `t` into `v`; a system without
/// inputs reads none, with no call of the source at all.
fn read_inputs(ni: usize) -> TokenStream {
    if ni == 0 {
        return quote!(let _ = t;);
    }
    quote! {
        let mut v = [0.0f64; #ni];
        inputs.eval(t, &mut v);
    }
}

/// `{ field: p[slot], … }` for the fields of a struct read from a slice.
fn struct_lit(
    fields: &[(String, String)],
    slot: &BTreeMap<&str, usize>,
    from: TokenStream,
) -> TokenStream {
    let f: Vec<Ident> = fields.iter().map(|(k, _)| ident(k)).collect();
    let i: Vec<usize> = fields.iter().map(|(_, n)| slot[n.as_str()]).collect();
    quote!({ #( #f: #from[#i], )* })
}

/// The closure that writes every monitor's outputs into a row.
fn monitor_body(
    model_mod: &Ident,
    monitors: &[&ModuleMeta],
    slot: &BTreeMap<&str, usize>,
    islot: &BTreeMap<&str, usize>,
    (n, ni): (usize, usize),
) -> TokenStream {
    if monitors.is_empty() {
        return quote!(|_: f64, _: &nalgebra::SVector<f64, #n>, _: &mut [f64]| {});
    }
    let mut calls = Vec::new();
    let mut at = 0usize;
    for f in monitors {
        let module = ident(&f.name);
        let pl = struct_lit(&f.params, slot, quote!(p));
        let il = struct_lit(&f.inputs, islot, quote!(v));
        let k = f.outputs.len();
        let store = if k == 1 {
            quote!(out[#at] = value;)
        } else {
            let end = at + k;
            quote!(out[#at..#end].copy_from_slice(&value);)
        };
        calls.push(quote! {
            {
                use crate::emitted::#model_mod::#module as m;
                let value = m::eval(t, x, &m::Params #pl, &m::InputValues #il);
                #store
            }
        });
        at += k;
    }
    // A monitor that reads no input (a Jacobi integral, an energy) costs no
    // evaluation of the inputs at each row.
    let read = if monitors.iter().any(|f| !f.inputs.is_empty()) {
        read_inputs(ni)
    } else {
        TokenStream::new()
    };
    quote! {
        |t: f64, x: &nalgebra::SVector<f64, #n>, out: &mut [f64]| {
            #read
            #(#calls)*
        }
    }
}
