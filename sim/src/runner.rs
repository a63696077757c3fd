//! The generic runner: any emitted `ode` or `mass` system of any model, set
//! up from a case (a file, `--set` overrides or both), integrated through the
//! registry, and written as CSV, a JSON summary and an SVG plot.
//!
//! Nothing here names a model: the registry lists the systems with their
//! state, parameters, inputs and monitored quantities, and the case gives
//! each of them a value by the name the model writes.

use crate::case_file::{Setting, Settings, Value};
use crate::tape::{self, Tape};
use anyhow::{Result, anyhow, bail};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::time::{Duration, Instant};
use tethys_derive::{Ctx, Env, Error as EngineError, Id};
use tethys_generated::dynamic::{self, Entry, Request, Run};
use tethys_generated::runtime::Options;
use tethys_model::{InputText, derivative_input};
use unicode_normalization::UnicodeNormalization;

/// The default number of output rows.
pub const DEFAULT_SAMPLES: usize = 1001;
/// The most output rows a run may write (about 100 MB of CSV for a small state).
pub const MAX_SAMPLES: usize = 1_000_000;
/// The default step limit, which also bounds a span that is too long for the tolerances.
pub const DEFAULT_MAX_STEPS: usize = 1_000_000;

/// A case resolved against the registry: every value of the system known.
#[derive(Clone, Debug)]
pub struct Case {
    /// The system.
    pub entry: &'static Entry,
    /// One value per entry parameter.
    pub params: Vec<f64>,
    /// One value per state variable.
    pub x0: Vec<f64>,
    /// The span of the independent variable.
    pub span: (f64, f64),
    /// DOP853's settings.
    pub options: Options,
    /// The number of output rows.
    pub samples: usize,
    /// One expression per entry input, with where it was set; `None` where
    /// the input is the derivative of another, derived by the engine.
    pub inputs: Vec<InputExpr>,
    /// The columns of the plot (indices into a row, ν being 0).
    pub plot: Vec<usize>,
}

/// How an input gets its value.
#[derive(Clone, Debug)]
pub enum InputExpr {
    /// Written by the user.
    Given(Setting),
    /// The `order`-th derivative of the input at this index.
    Derivative(usize, u8),
}

/// The canonical form of a name for matching: decomposed (so that `Ṡ` typed
/// precomposed equals S + combining dot) with ASCII primes as `′`.
pub fn canon(name: &str) -> String {
    tethys_model::canon_name(name)
}

/// Whether `typed`, a name as the user gives it, names the variable
/// `declared`: the same name, or its ASCII spelling (`theta_dot` for θ̇,
/// `I1` for I₁), for a user who cannot type the model's letters.
pub fn same_name(typed: &str, declared: &str) -> bool {
    tethys_model::spelling::names(typed, declared)
}

/// The index of the variable of `vars` that `name` names.
pub fn position(vars: &[dynamic::Var], name: &str) -> Option<usize> {
    vars.iter().position(|v| same_name(name, v.name))
}

/// "; did you mean `θ₁` (theta1)?" for `typed`, an unknown name, where one
/// of `vars` is close to it ([`tethys_model::spelling::closest`]); empty
/// otherwise.
pub fn did_you_mean<'a>(typed: &str, vars: impl IntoIterator<Item = &'a dynamic::Var>) -> String {
    let vars: Vec<&dynamic::Var> = vars.into_iter().collect();
    match tethys_model::spelling::closest(typed, vars.iter().map(|v| v.name)) {
        Some(near) => format!("; did you mean {}?", tethys_model::spelling::listed(near)),
        None => String::new(),
    }
}

/// The names of `vars` for an error message, each with its ASCII spelling.
pub fn names<'a>(vars: impl IntoIterator<Item = &'a dynamic::Var>) -> String {
    let v: Vec<String> = vars
        .into_iter()
        .map(|v| tethys_model::spelling::listed(v.name))
        .collect();
    if v.is_empty() {
        "none".into()
    } else {
        v.join(", ")
    }
}

/// Every system in the registry, `model/system (kind)`, for error messages and `--list`.
pub fn catalogue() -> String {
    tethys_generated::registry::SYSTEMS
        .iter()
        .map(|e| format!("{} ({})", e.id(), e.kind.word()))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Looks up the case's system.
pub fn entry(s: &Settings) -> Result<&'static Entry> {
    let (model, mloc) = s
        .model
        .as_ref()
        .ok_or_else(|| anyhow!("no model named; expected MODEL/SYSTEM or a case file"))?;
    let (system, sloc) = s
        .system
        .as_ref()
        .ok_or_else(|| anyhow!("no system named; expected MODEL/SYSTEM"))?;
    let reg = tethys_generated::registry::SYSTEMS;
    if !reg.iter().any(|e| e.model == model) {
        bail!(
            "{mloc}: found the unknown model `{model}`, expected one with an emitted ode or mass system: {}",
            catalogue()
        );
    }
    dynamic::find(model, system).ok_or_else(|| {
        let of: Vec<&str> = reg
            .iter()
            .filter(|e| e.model == model)
            .map(|e| e.system)
            .collect();
        anyhow!(
            "{sloc}: found the unknown system `{system}` of model `{model}`, expected one of its emitted ode or mass systems: {}",
            of.join(", ")
        )
    })
}

/// A constant: a number, or an expression of numbers and π.
pub fn constant(what: &str, s: &Setting) -> Result<f64> {
    let v = match &s.value {
        Value::Number(v) => *v,
        // A number in Rust's (and TOML's) notation, `1.5e-3` included, which
        // the model notation does not read.
        Value::Text(t) if t.trim().parse::<f64>().is_ok() => {
            t.trim().parse::<f64>().unwrap_or(f64::NAN)
        }
        Value::Text(t) => {
            let mut ctx = Ctx::new();
            let mut env = Env::new("\u{0}", &[], &["π"]);
            env.params.insert("π".into());
            let names = format!(
                "a number or an expression of numbers and π, with its unit after it: the value of {} is a constant",
                what.nfc().collect::<String>()
            );
            let e = parse_located(&mut ctx, &env, t, s, &names)?;
            let indep = ctx.var("\u{0}");
            let tape = tape::compile(&ctx, &[e], indep, &BTreeMap::new()).map_err(|_| {
                anyhow!(
                    "{}: {what} = {t:?} is not a constant, expected a number or an expression of numbers and π",
                    s.loc
                )
            })?;
            let mut out = [0.0];
            tape.eval_into(0.0, &mut out);
            out[0]
        }
    };
    if !v.is_finite() {
        bail!("{}: {what} = {v}, expected a finite number", s.loc);
    }
    Ok(v)
}

/// A value that may carry a unit after its number (`3 kg`, `2 π rad`, `7.5 m/s`).
/// The unit must have the dimension of `unit`, the one the model declares; the
/// model language admits coherent SI units only, so the number is never scaled.
pub fn quantity(what: &str, s: &Setting, unit: &str) -> Result<f64> {
    let Value::Text(t) = &s.value else {
        return constant(what, s);
    };
    let Some((number, given)) = split_unit(t) else {
        return constant(what, s);
    };
    let name: String = what.nfc().collect();
    if unit.is_empty() {
        bail!(
            "{}: {name} = {t:?} carries the unit {}, but the model declares no unit for {name}; expected a plain number",
            s.loc,
            given.text
        );
    }
    let declared = tethys_model::units::parse_unit(unit)
        .map_err(|(_, e)| anyhow!("the unit {unit:?} of {name} in the registry: {e}"))?;
    if declared.dim != given.dim {
        bail!(
            "{}: {name} = {t:?} is in {} (dimension {}), expected a value in {unit} (dimension {}), the unit the model declares",
            s.loc,
            given.text,
            given.dim,
            declared.dim
        );
    }
    let plain = Setting {
        value: Value::Text(number),
        ..s.clone()
    };
    constant(what, &plain)
}

/// Splits `3 kg m/s²` into the number `3` and the unit `kg m/s²`: the longest
/// tail of whitespace-separated words that is a unit and starts with a letter
/// other than π, or with `1/` (`7 1/s`, as the models write a rate), after a
/// non-empty head.
fn split_unit(text: &str) -> Option<(String, tethys_model::units::Unit)> {
    let words: Vec<&str> = text.split_whitespace().collect();
    (1..words.len()).find_map(|k| {
        let tail = words[k..].join(" ");
        let first = tail.chars().next()?;
        let per = tail
            .strip_prefix('1')
            .is_some_and(|r| r.trim_start().starts_with('/'));
        if !per && (!first.is_alphabetic() || first == 'π') {
            return None;
        }
        let unit = tethys_model::units::parse_unit(&tail).ok()?;
        Some((words[..k].join(" "), unit))
    })
}

/// Parses an expression of a setting, an error pointing into the case file.
/// `names` says what a name in it may be: the parser's own list ("a
/// coordinate, parameter, …") is what a model may name, not a setting.
fn parse_located(ctx: &mut Ctx, env: &Env, text: &str, s: &Setting, names: &str) -> Result<Id> {
    let expected = |p: &tethys_derive::ParseError| {
        if p.found.starts_with("the unknown name") {
            names.to_owned()
        } else {
            p.expected.clone()
        }
    };
    tethys_derive::parse(ctx, env, text).map_err(|e| match (&e, s.start) {
        // A one-line expression in a case file: the error's column is moved
        // into the file, so that it points at the character itself.
        (EngineError::Parse(p), Some((l, c))) if p.pos.line == 1 => {
            let file = s.loc.0.rsplitn(3, ':').nth(2).unwrap_or(&s.loc.0);
            anyhow!(
                "{file}:{l}:{}: found {}, expected {}",
                c + p.pos.col - 1,
                p.found,
                expected(p)
            )
        }
        (EngineError::Parse(p), None) => anyhow!(
            "{}: at column {} of {text:?}: found {}, expected {}",
            s.loc,
            p.pos.col,
            p.found,
            expected(p)
        ),
        _ => anyhow!("{}: {e}", s.loc),
    })
}

/// Resolves settings against the registry: every parameter, initial value and
/// input must be given (or have a model default), and nothing unknown may be set.
pub fn resolve(s: &Settings) -> Result<Case> {
    let e = entry(s)?;
    let id = e.id();
    let mut params = Vec::new();
    let mut seen = BTreeMap::new();
    for (name, set) in &s.params {
        let i = position(e.params, name).ok_or_else(|| {
            anyhow!(
                "{}: found the unknown parameter `{name}`, expected one of {id}'s: {}{}",
                set.loc,
                names(e.params),
                did_you_mean(name, e.params)
            )
        })?;
        seen.insert(i, quantity(name, set, e.params[i].unit)?);
    }
    for (i, v) in e.params.iter().enumerate() {
        match (seen.get(&i), v.default) {
            (Some(&x), _) | (None, Some(x)) => params.push(x),
            (None, None) => bail!(
                "the parameter `{}` of {id} has no value; set it in [parameters] or with --set '{}=…'",
                v.name.nfc().collect::<String>(),
                v.name.nfc().collect::<String>()
            ),
        }
    }
    let x0 = initial_state(e, s)?;
    let span = span(e, s)?;
    let options = options(s)?;
    let samples = match &s.samples {
        None => DEFAULT_SAMPLES,
        Some(set) => {
            let k = constant("samples", set)?;
            if k.fract() != 0.0 || !(2.0..=MAX_SAMPLES as f64).contains(&k) {
                bail!(
                    "{}: samples = {k}, expected a whole number from 2 to {MAX_SAMPLES}",
                    set.loc
                );
            }
            k as usize
        }
    };
    let inputs = inputs(e, s)?;
    let plot = plot(e, s)?;
    for name in s.sweep.keys() {
        if position(e.params, name).is_none() && position(e.state, name).is_none() {
            bail!(
                "{}: cannot sweep `{name}`, expected a parameter or a state variable of {id}",
                s.sweep[name].loc
            );
        }
    }
    Ok(Case {
        entry: e,
        params,
        x0,
        span,
        options,
        samples,
        inputs,
        plot,
    })
}

fn initial_state(e: &Entry, s: &Settings) -> Result<Vec<f64>> {
    let mut x0: Vec<Option<f64>> = e.state.iter().map(|v| v.default).collect();
    for (name, set) in &s.initial {
        let i = position(e.state, name).ok_or_else(|| {
            anyhow!(
                "{}: found the unknown state variable `{name}`, expected one of {}'s: {}{}",
                set.loc,
                e.id(),
                names(e.state),
                did_you_mean(name, e.state)
            )
        })?;
        x0[i] = Some(quantity(name, set, e.state[i].unit)?);
    }
    x0.iter()
        .zip(e.state)
        .map(|(x, v)| {
            x.ok_or_else(|| {
                let n: String = v.name.nfc().collect();
                anyhow!(
                    "the initial value of `{n}` of {} is not set; set it in [initial] or with --set '{n}=…'",
                    e.id()
                )
            })
        })
        .collect()
}

fn span(e: &Entry, s: &Settings) -> Result<(f64, f64)> {
    let indep: String = e.indep.nfc().collect();
    let (a, b) = s.span.as_ref().ok_or_else(|| {
        anyhow!("no span of {indep} is set; expected `span = [start, end]` or --span START:END")
    })?;
    let (x, y) = (constant("span start", a)?, constant("span end", b)?);
    if x == y {
        bail!(
            "{}: the span [{x}, {y}] of {indep} is empty, expected two different ends",
            b.loc
        );
    }
    Ok((x, y))
}

fn options(s: &Settings) -> Result<Options> {
    let mut o = Options::with_tolerances(1e-10, 1e-12);
    o.max_steps = DEFAULT_MAX_STEPS;
    for (k, set) in &s.integrator {
        let v = constant(k, set)?;
        match k.as_str() {
            "rtol" if (10.0 * f64::EPSILON..1.0).contains(&v) => o.rtol = v,
            "rtol" => bail!(
                "{}: rtol = {v}, expected 10·ε ≈ 2.2e-15 ≤ rtol < 1",
                set.loc
            ),
            "atol" if v > 0.0 => o.atol = v,
            "atol" => bail!("{}: atol = {v}, expected a positive number", set.loc),
            "max_steps" if v >= 1.0 && v.fract() == 0.0 && v <= 1e12 => o.max_steps = v as usize,
            "max_steps" => bail!("{}: max_steps = {v}, expected a whole number ≥ 1", set.loc),
            _ => bail!(
                "{}: found the unknown integrator setting `{k}`, expected rtol, atol or max_steps",
                set.loc
            ),
        }
    }
    Ok(o)
}

fn inputs(e: &Entry, s: &Settings) -> Result<Vec<InputExpr>> {
    let mut given: Vec<Option<Setting>> = vec![None; e.inputs.len()];
    for (name, set) in &s.inputs {
        let i = position(e.inputs, name).ok_or_else(|| {
            anyhow!(
                "{}: found the unknown input `{name}`, expected one of {}'s: {}{}",
                set.loc,
                e.id(),
                names(e.inputs),
                did_you_mean(name, e.inputs)
            )
        })?;
        if !matches!(set.value, Value::Text(_) | Value::Number(_)) {
            bail!("{}: expected an expression", set.loc);
        }
        given[i] = Some(set.clone());
    }
    let mut out = Vec::new();
    for (i, v) in e.inputs.iter().enumerate() {
        if let Some(set) = &given[i] {
            out.push(InputExpr::Given(set.clone()));
            continue;
        }
        let derived = derivative_input(e.inputs.iter().map(|w| w.name), v.name)
            .and_then(|(j, k)| given[j].as_ref().map(|_| InputExpr::Derivative(j, k)));
        match derived {
            Some(d) => out.push(d),
            None => {
                let n: String = v.name.nfc().collect();
                bail!(
                    "the input `{n}` of {} has no expression; set it in [inputs] or with --set '{n}=…' (a function of {})",
                    e.id(),
                    e.indep.nfc().collect::<String>()
                )
            }
        }
    }
    Ok(out)
}

fn plot(e: &Entry, s: &Settings) -> Result<Vec<usize>> {
    let Some((cols, loc)) = &s.plot else {
        // By default the coordinates: every state variable that is not a velocity.
        let mut v: Vec<usize> = (0..e.state.len())
            .filter(|&i| tethys_derive::derivative_base(&canon(e.state[i].name)).is_none())
            .map(|i| i + 1)
            .collect();
        if v.is_empty() {
            v = (1..=e.state.len()).collect();
        }
        return Ok(v);
    };
    cols.iter()
        .map(|c| {
            if let Some(i) = position(e.state, c) {
                return Ok(i + 1);
            }
            e.monitors
                .iter()
                .position(|m| same_name(c, m.name))
                .map(|k| 1 + e.state.len() + k)
                .ok_or_else(|| {
                    anyhow!(
                        "{loc}: cannot plot `{c}`, expected a state variable ({}) or a monitored quantity",
                        names(e.state)
                    )
                })
        })
        .collect()
}

/// A setting's value as the runner and the compiled cases read an input.
fn input_text(v: &Value) -> InputText<'_> {
    match v {
        Value::Number(x) => InputText::Number(*x),
        Value::Text(t) => InputText::Text(t),
    }
}

/// The inputs compiled for one case.
pub fn compile_inputs(case: &Case) -> Result<Tape> {
    let e = case.entry;
    let mut ctx = Ctx::new();
    let mut env = Env::new(e.indep, &[], &[]);
    let mut values = BTreeMap::new();
    for (v, &x) in e.params.iter().zip(&case.params) {
        env.params.insert(v.name.to_owned());
        values.insert(v.name.to_owned(), x);
    }
    env.params.insert("π".into());
    let indep = ctx.var(e.indep);
    let indep_name: String = e.indep.nfc().collect();
    let names = format!(
        "a parameter of {}, π or {indep_name}: an input is a function of {indep_name} alone",
        e.id()
    );
    // The given expressions first, then the derivatives of them, so that a
    // derivative may name an input of any place in the sorted list.
    let mut given = Vec::with_capacity(case.inputs.len());
    for input in &case.inputs {
        let InputExpr::Given(set) = input else {
            given.push(None);
            continue;
        };
        let text = input_text(&set.value).source();
        let id = match parse_located(&mut ctx, &env, &text, set, &names) {
            Ok(id) => id,
            Err(err) => {
                let err = locate(&ctx, case, &given, indep, &values).unwrap_or(err);
                let err = unit_hint(err, &text, &e.inputs[given.len()], e.indep);
                return Err(state_hint(err, e));
            }
        };
        given.push(Some(id));
    }
    let mut exprs = Vec::with_capacity(case.inputs.len());
    for (i, input) in case.inputs.iter().enumerate() {
        let (base, order) = match input {
            InputExpr::Given(_) => (i, 0),
            InputExpr::Derivative(j, k) => (*j, *k),
        };
        let Some(mut id) = given[base] else {
            let err = anyhow!(
                "the input `{}` of {} is the derivative of an input that has no expression",
                e.inputs[i].name,
                e.id()
            );
            return Err(locate(&ctx, case, &given, indep, &values).unwrap_or(err));
        };
        for _ in 0..order {
            id = ctx.diff(id, indep)?;
        }
        exprs.push(id);
    }
    tape::compile(&ctx, &exprs, indep, &values)
        .map_err(|err| locate(&ctx, case, &given, indep, &values).unwrap_or_else(|| err.into()))
}

/// `err` with a hint where the input's text is a number and a unit (`7 rad/s`):
/// parameters and initial values take units, but an input is an expression
/// of the independent variable, and its unit is the model's.
fn unit_hint(err: anyhow::Error, text: &str, input: &dynamic::Var, indep: &str) -> anyhow::Error {
    let Some((_, unit)) = split_unit(text) else {
        return err;
    };
    let name: String = input.name.nfc().collect();
    let declared = if input.unit.is_empty() {
        "no unit".to_owned()
    } else {
        format!("the unit {}", input.unit)
    };
    let indep: String = indep.nfc().collect();
    anyhow!(
        "{err:#}; an input is an expression of {indep} without units: leave out `{}` ({name} has {declared}, as the model declares)",
        unit.text
    )
}

/// `err` with a hint where it reports an unknown name: one of the system's
/// state variables (`F = −k x` for a cart at `x`: the user wants a feedback
/// law, which an input cannot be), a name an input may read spelled in
/// ASCII (`nu` for ν: an expression is written in the model's letters), or
/// a slip close to one.
fn state_hint(err: anyhow::Error, entry: &dynamic::Entry) -> anyhow::Error {
    let text = format!("{err:#}");
    let Some(name) = text
        .split("the unknown name `")
        .nth(1)
        .and_then(|rest| rest.split('`').next())
    else {
        return err;
    };
    let name: String = name.nfc().collect();
    if entry.state.iter().any(|v| v.name.nfc().eq(name.chars())) {
        return anyhow!(
            "{text}; `{name}` is a state variable of {}: a force that depends on the state (a feedback law) belongs in the model, as a term of its equations",
            entry.id()
        );
    }
    let readable: Vec<&str> = entry
        .params
        .iter()
        .map(|v| v.name)
        .chain([entry.indep, "π"])
        .collect();
    let shown = |n: &str| n.nfc().collect::<String>();
    if let Some(n) = readable.iter().find(|n| same_name(&name, n)) {
        return anyhow!(
            "{text}; write `{}` for `{name}`: an expression is written in the model's own letters",
            shown(n)
        );
    }
    match tethys_model::spelling::closest(&name, readable) {
        Some(near) => anyhow!("{text}; did you mean `{}`?", shown(near)),
        None => err,
    }
}

/// The first given input expression with a symbol that has no value, as an
/// error located at its place in the case file. Compiling checks every
/// expression anyway, so this walk runs only once something has failed, to
/// name the place of the first expression at fault.
fn locate(
    ctx: &Ctx,
    case: &Case,
    given: &[Option<Id>],
    indep: Id,
    values: &BTreeMap<String, f64>,
) -> Option<anyhow::Error> {
    case.inputs
        .iter()
        .zip(given)
        .enumerate()
        .find_map(|(i, (input, id))| {
            let (InputExpr::Given(set), Some(id)) = (input, id) else {
                return None;
            };
            let err = tape::check(ctx, *id, indep, values).err()?;
            let name = case.entry.inputs[i].name;
            Some(anyhow!("{}: input `{name}`: {err}", set.loc))
        })
}

/// A finished run with its wall time.
#[derive(Debug)]
pub struct Outcome {
    /// The rows and the integrator's counters.
    pub run: Run,
    /// The wall time of the integration (inputs compiled beforehand).
    pub wall: Duration,
    /// The case file whose compiled inputs ran, or `None` where the inputs
    /// were interpreted.
    pub compiled: Option<&'static str>,
}

/// A case's inputs ready to run: compiled to Rust by `cargo xtask derive`
/// (a case file under `model/cases/` with the same inputs), or compiled here
/// into closures.
#[derive(Debug)]
pub enum Inputs {
    /// The inputs of this case file, inlined into the integrator's loop.
    Compiled(&'static dynamic::Compiled),
    /// The inputs interpreted, behind one dynamic call per right-hand side.
    Tape(Tape),
}

/// Each input's text as the compiled cases key it: as written, a number as
/// Rust prints the `f64`, `None` for an input derived from another.
pub fn input_keys(case: &Case) -> Vec<Option<String>> {
    case.inputs
        .iter()
        .map(|i| match i {
            InputExpr::Given(set) => Some(input_text(&set.value).key()),
            InputExpr::Derivative(..) => None,
        })
        .collect()
}

/// The compiled inputs of a case file with the same inputs, if any.
pub fn compiled(case: &Case) -> Option<&'static dynamic::Compiled> {
    if case.inputs.is_empty() {
        return None;
    }
    dynamic::compiled(case.entry.model, case.entry.system, &input_keys(case))
}

/// The case's inputs ready to run: compiled where a case file has them,
/// else compiled into closures for this case.
pub fn prepare(case: &Case) -> Result<Inputs> {
    match compiled(case) {
        Some(c) => Ok(Inputs::Compiled(c)),
        None => compile_inputs(case).map(Inputs::Tape),
    }
}

/// Integrates a case: its inputs prepared, then [`integrate`]d.
pub fn run(case: &Case) -> Result<Outcome> {
    integrate(case, &prepare(case)?)
}

/// Integrates a case with its inputs prepared beforehand by [`prepare`]
/// (or [`compile_inputs`]), from this case or from one that differs from
/// it only in its initial state, span, samples or options; compiled inputs
/// also serve other parameter values, while a tape folds the parameters in,
/// so a case with other parameter values needs its own. A sweep over initial
/// states prepares them once for each group of cases a worker takes.
pub fn integrate(case: &Case, inputs: &Inputs) -> Result<Outcome> {
    let request = Request {
        params: &case.params,
        x0: &case.x0,
        span: case.span,
        options: case.options,
        samples: case.samples,
        monitors: true,
    };
    let start = Instant::now();
    let (run, compiled) = match inputs {
        Inputs::Compiled(c) => ((c.run)(&request), Some(c.source)),
        Inputs::Tape(tape) => ((case.entry.run)(&request, tape.source()), None),
    };
    let run = run.map_err(|err| {
        // The integrator was written for the paper and calls its variable ν
        // in every message; a system in t gets its own name back.
        let indep: String = case.entry.indep.nfc().collect();
        let msg = err.to_string().replace('ν', &indep);
        anyhow!("integration of {} failed: {msg}", case.entry.id())
    })?;
    Ok(Outcome {
        run,
        wall: start.elapsed(),
        compiled,
    })
}

/// A column header: the name with its unit in brackets when the model gives one.
fn header(v: &dynamic::Var) -> String {
    let n: String = v.name.nfc().collect();
    if v.unit.is_empty() {
        n
    } else {
        format!("{n} [{}]", v.unit)
    }
}

/// The column names of a row: ν, the state, the monitors.
pub fn columns(e: &Entry) -> Vec<String> {
    let mut c = vec![e.indep.nfc().collect::<String>()];
    c.extend(e.state.iter().map(header));
    c.extend(e.monitors.iter().map(|m| {
        let n: String = m.name.nfc().collect();
        if m.unit.is_empty() {
            n
        } else {
            format!("{n} [{}]", m.unit)
        }
    }));
    c
}

/// The CSV of a run: a header with units, then one row per sample, every
/// digit an f64 needs to round-trip.
pub fn csv(case: &Case, o: &Outcome) -> String {
    let cols: Vec<String> = columns(case.entry)
        .iter()
        .map(|c| {
            if c.contains(',') || c.contains('"') {
                format!("\"{}\"", c.replace('"', "\"\""))
            } else {
                c.clone()
            }
        })
        .collect();
    let mut out = cols.join(",");
    out.push('\n');
    for row in o.run.rows() {
        let cells: Vec<String> = row.iter().map(|v| format!("{v:?}")).collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// The extremes of one column over the output rows.
fn extremes(o: &Outcome, col: usize) -> (f64, f64) {
    o.run
        .rows()
        .map(|r| r[col])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        })
}

/// The drift of monitor `k`: (initial, final, final − initial, max |m − m₀|).
pub fn drift(case: &Case, o: &Outcome, k: usize) -> (f64, f64, f64, f64) {
    let col = 1 + case.entry.state.len() + k;
    let mut rows = o.run.rows();
    let m0 = rows.next().map_or(f64::NAN, |r| r[col]);
    let mut last = m0;
    let mut worst: f64 = 0.0;
    for r in o.run.rows() {
        last = r[col];
        worst = worst.max((r[col] - m0).abs());
    }
    (m0, last, last - m0, worst)
}

/// The JSON summary: the case, the integrator's statistics, wall time, the
/// extremes of each state variable and the drift of each monitored quantity.
pub fn summary(case: &Case, o: &Outcome) -> serde_json::Value {
    let e = case.entry;
    let mut state = serde_json::Map::new();
    for (i, v) in e.state.iter().enumerate() {
        let (min, max) = extremes(o, i + 1);
        let (first, last) = first_last(o, i + 1);
        state.insert(
            v.name.nfc().collect(),
            serde_json::json!({ "unit": v.unit, "initial": first, "final": last, "min": min, "max": max }),
        );
    }
    let mut monitors = serde_json::Map::new();
    for (k, m) in e.monitors.iter().enumerate() {
        let (m0, m1, d, worst) = drift(case, o, k);
        let rel = if m0 != 0.0 {
            worst / m0.abs()
        } else {
            f64::NAN
        };
        monitors.insert(
            m.name.nfc().collect(),
            serde_json::json!({
                "from": m.module, "unit": m.unit, "initial": m0, "final": m1, "drift": d,
                "max_abs_drift": worst, "max_rel_drift": finite_or_null(rel),
            }),
        );
    }
    let params: serde_json::Map<String, serde_json::Value> = e
        .params
        .iter()
        .zip(&case.params)
        .map(|(v, x)| (v.name.nfc().collect(), serde_json::json!(x)))
        .collect();
    let st = o.run.stats;
    serde_json::json!({
        "model": e.model,
        "system": e.system,
        "kind": e.kind.word(),
        "source": e.source,
        "independent": e.indep.nfc().collect::<String>(),
        "span": [case.span.0, case.span.1],
        "parameters": params,
        "integrator": {
            "method": "DOP853", "rtol": case.options.rtol, "atol": case.options.atol,
            "rhs_evals": st.rhs_evals, "accepted_steps": st.accepted, "rejected_steps": st.rejected,
        },
        "wall_time_s": o.wall.as_secs_f64(),
        "inputs": match o.compiled {
            Some(file) => format!("compiled from {file} by cargo xtask derive"),
            None if e.inputs.is_empty() => "none".to_owned(),
            None => "interpreted".to_owned(),
        },
        "samples": case.samples,
        "state": state,
        "monitors": monitors,
    })
}

fn finite_or_null(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

fn first_last(o: &Outcome, col: usize) -> (f64, f64) {
    let first = o.run.rows().next().map_or(f64::NAN, |r| r[col]);
    let last = o.run.rows().last().map_or(f64::NAN, |r| r[col]);
    (first, last)
}

/// The SVG plot of the chosen columns against the independent variable, one panel each.
pub fn svg(case: &Case, o: &Outcome) -> Result<String> {
    let cols = columns(case.entry);
    let panels: Vec<crate::plot::Panel> = case
        .plot
        .iter()
        .map(|&c| crate::plot::Panel {
            title: format!("{} of {}", cols[c], case.entry.id()),
            x_label: cols[0].clone(),
            y_label: cols[c].clone(),
            series: vec![crate::plot::Series {
                label: cols[c].clone(),
                points: o.run.rows().map(|r| (r[0], r[c])).collect(),
            }],
        })
        .collect();
    crate::plot::render(&panels, 900, 280)
}

/// The lines printed after a run: statistics, wall time, drift of each monitor.
pub fn report(case: &Case, o: &Outcome) -> String {
    let e = case.entry;
    let st = o.run.stats;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} ({}): {} = {} → {}, DOP853 rtol = {:e}, atol = {:e}: {} RHS calls, {} accepted, {} rejected steps, {:.3} ms",
        e.id(),
        e.kind.word(),
        e.indep.nfc().collect::<String>(),
        case.span.0,
        case.span.1,
        case.options.rtol,
        case.options.atol,
        st.rhs_evals,
        st.accepted,
        st.rejected,
        o.wall.as_secs_f64() * 1e3
    );
    if let Some(file) = o.compiled {
        let _ = writeln!(s, "  inputs compiled from {file}");
    }
    for (k, m) in e.monitors.iter().enumerate() {
        let (m0, m1, d, worst) = drift(case, o, k);
        let _ = writeln!(
            s,
            "  {}: {m0:.12e} → {m1:.12e}, drift {d:.3e}, max |Δ| = {worst:.3e}",
            m.name.nfc().collect::<String>()
        );
    }
    s
}

#[cfg(test)]
mod tests {
    //! Numbers with units, as the command line and case files write them.

    use super::split_unit;

    #[test]
    fn a_rate_splits_from_its_number_as_the_models_write_it() {
        let (n, u) = split_unit("7 1/s").expect("a unit");
        assert_eq!((n.as_str(), u.text.as_str()), ("7", "1/s"));
        let (n, u) = split_unit("3 kg m/s²").expect("a unit");
        assert_eq!((n.as_str(), u.text.as_str()), ("3", "kg m/s²"));
        // A fraction and π are numbers, not units.
        assert!(split_unit("2 1/3").is_none());
        assert!(split_unit("2 π").is_none());
    }
}
