//! Case files: TOML that names a model's emitted system and sets its values.
//!
//! ```toml
//! model = "tss"
//! system = "libration"
//! span = [0, "40 π"]
//!
//! [parameters]
//! e = 0.1
//!
//! [initial]
//! "θ" = 0
//! "θ′" = 0
//! "φ" = 0.1
//! "φ′" = 0
//!
//! [inputs]
//! "G̃" = "−0.01 sin(ν)"
//! "Q̃_θ" = "0"
//! "Q̃_φ" = "0"
//!
//! [integrator]
//! rtol = 1e-10
//! atol = 1e-12
//!
//! [output]
//! samples = 1001
//! plot = ["θ", "φ"]
//!
//! [sweep]
//! e = "0:0.2:3"
//! ```
//!
//! A number may be written as a constant expression in the model's notation
//! (`"40 π"`, `"1/3"`). Every value keeps where it was set (`case.toml:9:5`,
//! or the `--set` that overrode it), so that an error names its place.

use anyhow::{Result, anyhow, bail};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;
use toml::Spanned;

/// A number, or a constant expression in the model's notation.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Value {
    /// A TOML number.
    Number(f64),
    /// Text: a constant expression, an input expression or a sweep range.
    Text(String),
}

/// Where a value was set, for error messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Loc(pub String);

impl std::fmt::Display for Loc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// A value with its place.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// The value as written.
    pub value: Value,
    /// Where.
    pub loc: Loc,
    /// Where the text of the value starts (line, column), so that an error
    /// inside an expression can point at its character; `None` for `--set`.
    pub start: Option<(u32, u32)>,
}

/// Everything a case sets, by the name the model gives each value.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Settings {
    /// The model and where it was named.
    pub model: Option<(String, Loc)>,
    /// The system and where it was named.
    pub system: Option<(String, Loc)>,
    /// The span of the independent variable.
    pub span: Option<(Setting, Setting)>,
    /// Parameters, by name.
    pub params: BTreeMap<String, Setting>,
    /// Initial values of the state, by name.
    pub initial: BTreeMap<String, Setting>,
    /// Input expressions, by name.
    pub inputs: BTreeMap<String, Setting>,
    /// `rtol`, `atol`, `max_steps`.
    pub integrator: BTreeMap<String, Setting>,
    /// The number of output rows.
    pub samples: Option<Setting>,
    /// The columns to plot.
    pub plot: Option<(Vec<String>, Loc)>,
    /// Sweep ranges, by name of a parameter or initial value.
    pub sweep: BTreeMap<String, Setting>,
}

type Table = BTreeMap<Spanned<String>, Spanned<Value>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    model: Spanned<String>,
    system: Spanned<String>,
    span: Option<Spanned<Vec<Spanned<Value>>>>,
    #[serde(default)]
    parameters: Table,
    #[serde(default)]
    initial: Table,
    #[serde(default)]
    inputs: Table,
    #[serde(default)]
    integrator: Option<Integrator>,
    #[serde(default)]
    output: Option<Output>,
    #[serde(default)]
    sweep: Table,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Integrator {
    rtol: Option<Spanned<Value>>,
    atol: Option<Spanned<Value>>,
    max_steps: Option<Spanned<Value>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Output {
    samples: Option<Spanned<Value>>,
    plot: Option<Spanned<Vec<String>>>,
}

pub use tethys_model::line_col;

/// Reads a case file; `shown` is how errors name it.
pub fn read(path: &Path, shown: &str) -> Result<Settings> {
    let src = std::fs::read_to_string(path).map_err(|e| anyhow!("{shown}: cannot read: {e}"))?;
    parse(&src, shown)
}

/// Parses case-file text.
pub fn parse(src: &str, shown: &str) -> Result<Settings> {
    let file: File = toml::from_str(src).map_err(|e| {
        let at = e
            .span()
            .map(|s| line_col(src, s.start))
            .map(|(l, c)| format!(":{l}:{c}"))
            .unwrap_or_default();
        anyhow!("{shown}{at}: {}", e.message().trim_end())
    })?;
    let loc = |at: usize| {
        let (l, c) = line_col(src, at);
        Loc(format!("{shown}:{l}:{c}"))
    };
    let setting = |v: &Spanned<Value>| {
        let start = v.span().start;
        // A string's text starts after its opening quote.
        let text_at = match v.get_ref() {
            Value::Text(_) => start + 1,
            Value::Number(_) => start,
        };
        Setting {
            value: v.get_ref().clone(),
            loc: loc(start),
            start: Some(line_col(src, text_at)),
        }
    };
    let table = |t: &Table| -> BTreeMap<String, Setting> {
        t.iter()
            .map(|(k, v)| (k.get_ref().clone(), setting(v)))
            .collect()
    };
    let mut s = Settings {
        model: Some((file.model.get_ref().clone(), loc(file.model.span().start))),
        system: Some((file.system.get_ref().clone(), loc(file.system.span().start))),
        params: table(&file.parameters),
        initial: table(&file.initial),
        inputs: table(&file.inputs),
        sweep: table(&file.sweep),
        ..Settings::default()
    };
    if let Some(span) = &file.span {
        match span.get_ref().as_slice() {
            [a, b] => s.span = Some((setting(a), setting(b))),
            other => bail!(
                "{}: span has {} values, expected two: [start, end]",
                loc(span.span().start),
                other.len()
            ),
        }
    }
    if let Some(i) = &file.integrator {
        for (k, v) in [
            ("rtol", &i.rtol),
            ("atol", &i.atol),
            ("max_steps", &i.max_steps),
        ] {
            if let Some(v) = v {
                s.integrator.insert(k.into(), setting(v));
            }
        }
    }
    if let Some(o) = &file.output {
        s.samples = o.samples.as_ref().map(setting);
        s.plot = o
            .plot
            .as_ref()
            .map(|p| (p.get_ref().clone(), loc(p.span().start)));
    }
    Ok(s)
}

/// Splits a `--set name=value` or `--sweep name=range` argument.
pub fn split_assignment(flag: &str, arg: &str) -> Result<(String, Setting)> {
    let (name, value) = arg
        .split_once('=')
        .ok_or_else(|| anyhow!("{flag} {arg:?}: expected NAME=VALUE"))?;
    let name = name.trim();
    if name.is_empty() {
        bail!("{flag} {arg:?}: expected a name before `=`");
    }
    let value = value.trim();
    let value = match value.parse::<f64>() {
        Ok(v) => Value::Number(v),
        Err(_) => Value::Text(value.to_owned()),
    };
    Ok((
        name.to_owned(),
        Setting {
            value,
            loc: Loc(format!("{flag} {arg}")),
            start: None,
        },
    ))
}

#[cfg(test)]
mod tests {
    //! Case files parse with every value located, and bad ones name their place.

    use super::*;

    const CASE: &str = "model = \"tss\"\nsystem = \"libration\"\nspan = [0, \"4 π\"]\n\n[parameters]\ne = 0.1\n\n[inputs]\n\"G̃\" = \"0.1 sin(ν)\"\n";

    #[test]
    fn values_keep_their_places() {
        let s = parse(CASE, "case.toml").unwrap();
        assert_eq!(s.model.as_ref().unwrap().0, "tss");
        let e = &s.params["e"];
        assert_eq!(e.value, Value::Number(0.1));
        assert_eq!(e.loc.0, "case.toml:6:5");
        let g = &s.inputs["G̃"];
        // `G̃` is two characters, G and a combining tilde.
        assert_eq!(g.loc.0, "case.toml:9:8");
        assert_eq!(g.start, Some((9, 9)));
        let (a, b) = s.span.clone().unwrap();
        assert_eq!(a.value, Value::Number(0.0));
        assert_eq!(b.value, Value::Text("4 π".into()));
    }

    #[test]
    fn unknown_keys_and_bad_types_are_located() {
        let err = parse(&format!("{CASE}\n[output]\nsample = 3\n"), "c.toml").unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.starts_with("c.toml:12:1: unknown field `sample`"),
            "{msg}"
        );
        let err = parse("model = \"tss\"\nsystem = 3\n", "c.toml").unwrap_err();
        assert!(err.to_string().starts_with("c.toml:2:10: "), "{err}");
        let err = parse("model = \"tss\"\nsystem = \"l\"\nspan = [1]\n", "c.toml").unwrap_err();
        assert_eq!(
            err.to_string(),
            "c.toml:3:8: span has 1 values, expected two: [start, end]"
        );
        let err = parse("model = \"tss\"\n", "c.toml").unwrap_err();
        assert!(err.to_string().contains("missing field `system`"), "{err}");
    }

    #[test]
    fn assignments_split_at_the_first_equals_sign() {
        let (n, s) = split_assignment("--set", "G̃=0.1 sin(ν)").unwrap();
        assert_eq!(n, "G̃");
        assert_eq!(s.value, Value::Text("0.1 sin(ν)".into()));
        let (_, s) = split_assignment("--set", "e=0.25").unwrap();
        assert_eq!(s.value, Value::Number(0.25));
        assert!(split_assignment("--set", "e").is_err());
        assert!(split_assignment("--set", "=1").is_err());
    }
}
