//! Warnings about a model that derives: a parameter, function or `let` it
//! declares and never reads. Such a declaration is legal, but it is most
//! often a slip (a formula written with `l` where the model declares `L`),
//! and the derivation would then go on with the wrong physics, silently.

use crate::decl::{self, nfd};
use crate::lang::{ModelFile, Spanned};
use std::collections::BTreeSet;
use std::fmt;
use std::path::PathBuf;
use tethys_derive::Pos;

/// A located warning: the model derives, but a reader should look here.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    /// The model file.
    pub path: PathBuf,
    /// Where the declaration is.
    pub pos: Pos,
    /// What is wrong, in a sentence.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}",
            self.path.display(),
            self.pos.line,
            self.pos.col,
            self.message
        )
    }
}

/// A declaration that some statement may read: what it is, its name
/// (decomposed, as the parser reads names) and where it is written.
struct Declaration {
    what: &'static str,
    name: String,
    written: String,
    pos: Pos,
}

/// Every parameter, function and `let` of `file` that no statement reads,
/// in the order they are declared.
///
/// A name counts as read when it is a whole name of some text the model
/// parses (a right-hand side, a step, a target, a function's body) or
/// lists (a snapshot or emitted system), so a warning is never given for a
/// name that is read; a name can only escape one when a text reads a
/// different symbol spelled the same, which the parser would refuse.
pub fn unused(file: &ModelFile) -> Vec<Warning> {
    let mut declared = Vec::new();
    let mut read = BTreeSet::new();
    for st in &file.statements {
        match st.keyword.as_str() {
            "model" | "source" | "independent" | "coordinates" => {}
            "parameters" => parameters(&st.body, &mut declared),
            "function" => function(&st.body, &mut declared, &mut read),
            "let" => match st.body.split_once_top("=") {
                Some((name, rhs)) => {
                    declared.push(declaration("let binding", &name));
                    names_in(&rhs.text, &mut read);
                }
                None => names_in(&st.body.text, &mut read),
            },
            _ => names_in(&st.body.text, &mut read),
        }
    }
    declared
        .into_iter()
        .filter(|d| !read.contains(&d.name))
        .map(|d| Warning {
            path: file.path.clone(),
            pos: d.pos,
            message: format!(
                "the {} `{}` is declared and never read: no expression, step, proof, snapshot or emitted system names it",
                d.what, d.written
            ),
        })
        .collect()
}

fn declaration(what: &'static str, name: &Spanned) -> Declaration {
    let written = name.text.trim().to_owned();
    let lead = name.text.len() - name.text.trim_start().len();
    let col = name.pos.col + name.text[..lead].chars().count() as u32;
    Declaration {
        what,
        name: nfd(&written),
        written,
        pos: Pos {
            line: name.pos.line,
            col,
        },
    }
}

fn parameters(body: &Spanned, declared: &mut Vec<Declaration>) {
    // The model ran, so its declaration lists parse.
    let Ok(entries) = decl::entries(&PathBuf::new(), body) else {
        return;
    };
    for e in entries {
        declared.push(Declaration {
            what: "parameter",
            name: nfd(&e.name),
            written: e.name,
            pos: e.pos,
        });
    }
}

/// `function NAME(ARGS) [UNIT] = BODY`: the name is declared; only the body
/// reads names (its arguments are its own).
fn function(body: &Spanned, declared: &mut Vec<Declaration>, read: &mut BTreeSet<String>) {
    let (head, def) = match body.split_once_top("=") {
        Some((h, d)) => (h, Some(d)),
        None => (body.clone(), None),
    };
    let end = head.text.find(['(', '[']).unwrap_or(head.text.len());
    declared.push(declaration("function", &head.slice(0, end)));
    if let Some(def) = def {
        names_in(&def.text, read);
    }
}

/// Adds every whole name of `text` to `read`, decomposed, without the
/// derivative marks that end it (`θ̇` reads θ), as the expression parser
/// splits names.
fn names_in(text: &str, read: &mut BTreeSet<String>) {
    let text = nfd(text);
    let mut name = String::new();
    for c in text.chars() {
        let continues = !name.is_empty() && name_char(c);
        if continues || name.is_empty() && name_start(c) {
            name.push(c);
        } else {
            if !name.is_empty() {
                read.insert(std::mem::take(&mut name));
            }
            if name_start(c) {
                name.push(c);
            }
        }
    }
    if !name.is_empty() {
        read.insert(name);
    }
}

/// The characters a name starts with, as the expression parser reads them.
fn name_start(c: char) -> bool {
    c.is_alphabetic() && c != '∂' && c != '√'
}

/// The characters a name goes on with: letters, digits, subscripts, `_`
/// and the combining marks other than the derivative dots.
fn name_char(c: char) -> bool {
    name_start(c)
        || c.is_ascii_digit()
        || ('₀'..='₉').contains(&c)
        || c == '_'
        || ('\u{300}'..='\u{36f}').contains(&c) && !matches!(c, '\u{307}' | '\u{308}')
}

#[cfg(test)]
mod tests {
    //! Unused declarations: found by whole name, never for a name read.

    use super::*;

    fn warnings(src: &str) -> Vec<String> {
        let file = ModelFile::parse(std::path::Path::new("m.model"), src).unwrap();
        unused(&file).iter().map(ToString::to_string).collect()
    }

    #[test]
    fn a_parameter_read_under_another_case_is_unused() {
        let w = warnings(
            "model m\ncoordinates x = 0 m, ẋ = 0 m/s\nparameters m = 1 kg, L = 1 m, l = 1 m\nlet T = m/2 ẋ² l/l\nsnapshot s: T\n",
        );
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].starts_with("m.model:3:22: the parameter `L`"), "{w:?}");
    }

    #[test]
    fn a_name_inside_a_longer_name_is_not_read() {
        let w =
            warnings("model m\nparameters a = 1 [1], ab = 2 [1]\nlet c = ab\nemit function f: c\n");
        assert_eq!(
            w,
            [
                "m.model:2:12: the parameter `a` is declared and never read: no expression, step, proof, snapshot or emitted system names it"
            ]
        );
    }

    #[test]
    fn names_read_with_dots_subscripts_or_in_lists_are_read() {
        let w = warnings(
            "model m\ncoordinates θ₁ = 0 rad, θ̇₁ = 0 rad/s\nparameters ℓ₀ = 1 m\nfunction ω(t) [1/s]\nlet T = ℓ₀² θ̇₁ ω̇\nsnapshot s: T\n",
        );
        assert!(w.is_empty(), "{w:?}");
    }

    #[test]
    fn a_function_and_a_let_never_read_are_unused() {
        let w = warnings("model m\nfunction u(t) [1] = sin(t)\nlet spare = 2\n");
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w[0].starts_with("m.model:2:10: the function `u`"), "{w:?}");
        assert!(
            w[1].starts_with("m.model:3:5: the let binding `spare`"),
            "{w:?}"
        );
    }
}
