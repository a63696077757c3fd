//! `tethys-model`: models written in the model language, the interpreter
//! that derives them with the engine, and the numeric deployment laws of the
//! paper's sections 2–5.
//!
//! The paper's model is `models/tss.model`; it reads side by side with
//! Pascal, Djebli & El Bakkali (2001).

pub mod decl;
pub mod deploy;
pub mod lang;
pub mod lint;
pub mod render;
pub mod run;
pub mod spelling;
pub mod units;

pub use decl::Declared;
pub use lang::{ModelError, ModelFile};
pub use run::{
    Derivation, EmitKind, EmitSpec, Item, ProofRecord, SnapshotSpec, run_file, run_source,
};

/// The directory that holds the models, relative to the workspace root.
pub const MODEL_DIR: &str = "model/models";

/// Every `*.model` file of [`MODEL_DIR`] under `root`, as paths relative to
/// `root` with `/` separators, sorted by file name: a model is a file, and
/// the sorted order makes the derivation order (and so every output) the
/// same on every machine, whatever order the file system lists them in.
pub fn model_paths(root: &std::path::Path) -> Result<Vec<String>, ModelError> {
    sorted_files(root, MODEL_DIR, "model", "model")
}

/// Every `*.toml` of [`CASE_DIR`] under `root`, as [`model_paths`] lists the
/// models; none when the directory does not exist, since a tree need not
/// have case files.
pub fn case_paths(root: &std::path::Path) -> Result<Vec<String>, ModelError> {
    if !root.join(CASE_DIR).exists() {
        return Ok(Vec::new());
    }
    sorted_files(root, CASE_DIR, "toml", "case")
}

/// The files `dir/NAME.ext` under `root`, relative to `root` with `/`
/// separators, sorted by name; `kind` names them in errors.
fn sorted_files(
    root: &std::path::Path,
    dir: &str,
    ext: &str,
    kind: &str,
) -> Result<Vec<String>, ModelError> {
    let fail = |message: String| ModelError {
        path: dir.into(),
        pos: tethys_derive::Pos { line: 1, col: 1 },
        message,
    };
    let entries = std::fs::read_dir(root.join(dir))
        .map_err(|e| fail(format!("cannot list the {kind} directory: {e}")))?;
    let mut names = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| fail(format!("cannot list the {kind} directory: {e}")))?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else {
            return Err(fail(format!(
                "found the file name {name:?}, which is not UTF-8, expected {kind} files named NAME.{ext}"
            )));
        };
        if name.ends_with(&format!(".{ext}")) && !name.starts_with('.') {
            names.push(name.to_owned());
        }
    }
    names.sort();
    Ok(names.into_iter().map(|n| format!("{dir}/{n}")).collect())
}

/// The directory that holds the case files, relative to the workspace root.
pub const CASE_DIR: &str = "model/cases";

/// The canonical form of a name for matching, as the runner and the compiled
/// case files match a case's names against a system's: trimmed, decomposed
/// (so that `Ṡ` typed precomposed equals S + combining dot), with ASCII
/// primes as `′` and `″`.
pub fn canon_name(name: &str) -> String {
    use unicode_normalization::UnicodeNormalization;
    name.trim()
        .replace("''", "″")
        .replace('\'', "′")
        .nfd()
        .collect()
}

/// A number in the model notation, which has no `e` exponent: `1.5e-3`
/// becomes `(1.5 10^(-3))`, exact as a rational, so that it rounds back to
/// the same f64. The runner reads a case's numbers through it, and
/// `cargo xtask derive` compiles them through it, so both see one expression.
pub fn number_text(v: f64) -> String {
    let s = format!("{v:?}");
    match s.split_once('e') {
        Some((m, k)) => format!("({m} 10^({k}))"),
        None => s,
    }
}

/// A case's input as written: a number, or the text of an expression.
///
/// The runner and `cargo xtask derive` both read inputs through it, so that
/// the key a compiled case is looked up by and the text the engine parses are
/// one rule, not two copies that could drift apart.
#[derive(Clone, Copy, Debug)]
pub enum InputText<'a> {
    /// A number (TOML's), as parsed.
    Number(f64),
    /// Text: an expression, or a number written as a string.
    Text(&'a str),
}

impl InputText<'_> {
    /// The text the compiled case inputs are keyed by: as written, a number
    /// as Rust prints the `f64` (so that `0.5` and `5e-1` share one key).
    pub fn key(self) -> String {
        match self {
            InputText::Number(x) => format!("{x:?}"),
            InputText::Text(t) => t.to_owned(),
        }
    }

    /// The text the engine parses: a number, or text that reads as one, in
    /// the model notation ([`number_text`]), anything else as written.
    pub fn source(self) -> String {
        match self {
            InputText::Number(x) => number_text(x),
            InputText::Text(t) => match t.trim().parse::<f64>() {
                Ok(x) => number_text(x),
                Err(_) => t.to_owned(),
            },
        }
    }
}

/// The input that `name` is a derivative of, and the order, when that input
/// is among `inputs`: `Ṡ` of `S` is (index of S, 1), `θ″` of `θ` is 2. Names
/// match by [`canon_name`]. A case that leaves such an input out gets it
/// derived by the engine from the one it gives, in the runner and in the
/// compiled cases alike.
pub fn derivative_input<'a>(
    inputs: impl IntoIterator<Item = &'a str>,
    name: &str,
) -> Option<(usize, u8)> {
    let (base, order) = tethys_derive::derivative_base(&canon_name(name))?;
    let base = canon_name(&base);
    let i = inputs.into_iter().position(|n| canon_name(n) == base)?;
    Some((i, order))
}

/// Line and column (from 1, in characters) of byte offset `at` of `src`.
pub fn line_col(src: &str, at: usize) -> (u32, u32) {
    let before = &src[..at.min(src.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (
        u32::try_from(line).unwrap_or(u32::MAX),
        u32::try_from(col).unwrap_or(u32::MAX),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_number_is_keyed_as_rust_prints_it_and_parsed_in_the_model_notation() {
        assert_eq!(InputText::Number(5e-1).key(), "0.5");
        assert_eq!(InputText::Number(1.5e-3).source(), "0.0015");
        assert_eq!(InputText::Number(1.5e-30).source(), "(1.5 10^(-30))");
        // Text that reads as a number keeps its spelling as the key but is
        // parsed as the number, so `"1e30"` and `1e30` parse alike.
        assert_eq!(InputText::Text(" 1e30").key(), " 1e30");
        assert_eq!(InputText::Text(" 1e30").source(), "(1 10^(30))");
        assert_eq!(InputText::Text("cos(2 t)").source(), "cos(2 t)");
    }

    /// A function of time with a body, a prescribed length ℓ(t): ℓ̇ is the
    /// derivative of the body. The body's `t` once read as the independent
    /// variable instead of the argument, so that ℓ̇ expanded to zero, and
    /// with it every term of ℓ̇ in the emitted code.
    #[test]
    fn a_function_of_time_with_a_body_has_the_derivative_of_its_body() {
        let src = "model ft
independent t
coordinates x = 0 m
parameters a = 1 m, k = 2 1/s
function ℓ(t) = a (1 + k² t²)
let r = d/dt(ℓ)
prove r is 2 a k² t expanding
";
        let d = run_source("ft.model", src).unwrap_or_else(|e| panic!("{e}"));
        let r = d
            .proofs
            .iter()
            .find(|p| p.name == "r")
            .expect("r is proved");
        assert!(r.proof.holds(), "{:?}", r.proof);
        // A body names only its arguments and the parameters: a time it
        // does not take as an argument is an error, not a constant.
        let e = run_source("ft.model", &src.replace("ℓ(t) =", "ℓ =")).unwrap_err();
        assert!(e.to_string().starts_with("ft.model:5:"), "{e}");
        assert!(e.to_string().contains("the unknown name `t`"), "{e}");
    }

    #[test]
    fn a_target_written_through_a_body_fails_with_the_hint_to_expand() {
        // `0` for V: zero is a value of every dimension, an energy here.
        let src = "model fb
independent t
coordinates x = 0 m, ẋ = 0 m/s
parameters m = 1 kg, F₀ = 1 N, ω = 1 1/s
function F(t) = F₀ cos(ω t)
let T = m ẋ²/2
step E = lagrange(T, 0, F)
prove E_x is m ẍ − F₀ cos(ω t)
";
        let proof = |src: &str| {
            let d = run_source("fb.model", src).unwrap_or_else(|e| panic!("{e}"));
            d.proofs.into_iter().next().expect("one proof")
        };
        // F is a symbol of the derived equation, so the target written
        // through F's body is not it; with the body expanded it is.
        let kept = proof(src);
        assert!(!kept.proof.holds());
        assert!(kept.holds_expanded);
        let expanded = proof(&src.replace("− F₀ cos(ω t)\n", "− F₀ cos(ω t) expanding\n"));
        assert!(expanded.proof.holds(), "{:?}", expanded.proof);
        assert!(!expanded.holds_expanded);
        // A target wrong either way gets no hint.
        let wrong = proof(&src.replace("m ẍ −", "2 m ẍ −"));
        assert!(!wrong.proof.holds() && !wrong.holds_expanded);
    }

    #[test]
    fn an_input_named_as_a_derivative_finds_its_base_by_canonical_name() {
        let inputs = ["S", "\u{1E60}", "θ", "θ''", "θ₁"];
        // `Ṡ` typed precomposed (U+1E60) and decomposed are one name.
        assert_eq!(derivative_input(inputs, "S\u{307}"), Some((0, 1)));
        assert_eq!(derivative_input(inputs, "\u{1E60}"), Some((0, 1)));
        assert_eq!(derivative_input(inputs, "θ″"), Some((2, 2)));
        assert_eq!(derivative_input(inputs, "θ₁"), None);
        assert_eq!(derivative_input(["x"], "ẏ"), None);
    }
}
