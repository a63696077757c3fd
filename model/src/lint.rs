//! Warnings about a model that derives: a parameter, function or `let` it
//! declares and never reads. Such a declaration is legal, but it is most
//! often a slip (a formula written with `l` where the model declares `L`),
//! and the derivation would then go on with the wrong physics, silently.

use crate::decl::nfd;
use crate::lang::{ModelError, ModelFile, Spanned};
use rustc_hash::FxHashMap;
use tethys_derive::{Pos, is_name_char, is_name_start};

/// A located warning: the model derives, but a reader should look here.
/// It is located and shown as an error is (`file:line:col: message`).
pub type Warning = ModelError;

/// A declaration that some statement may read: what it is, its name
/// (decomposed, as the parser reads names) and where it is written. The
/// model's run records them as it declares, so that nothing is parsed twice.
#[derive(Clone, Debug)]
pub(crate) struct Declaration {
    what: &'static str,
    name: String,
    written: String,
    pos: Pos,
}

impl Declaration {
    /// `what` (`parameter`, …) named `written`, where `at` starts, its
    /// leading white space skipped.
    pub(crate) fn new(what: &'static str, at: &Spanned) -> Declaration {
        let written = at.text.trim().to_owned();
        let lead = at.text.len() - at.text.trim_start().len();
        let col = at.pos.col + at.text[..lead].chars().count() as u32;
        Declaration {
            what,
            name: nfd(&written),
            written,
            pos: Pos {
                line: at.pos.line,
                col,
            },
        }
    }
}

/// Every declaration of `declared` that no statement of `file` reads, in
/// the order they are declared; `known` are the other names the model
/// declares (its coordinates and their rates, its independent variable).
///
/// A name counts as read when it is a whole name of some text the model
/// parses (a right-hand side, a step, a target, a function's body) or
/// lists (a snapshot or emitted system), so a warning is never given for a
/// name that is read; a name can only escape one when a text reads a
/// different symbol spelled the same, which the parser would refuse.
pub(crate) fn unused(
    file: &ModelFile,
    declared: Vec<Declaration>,
    known: &[String],
) -> Vec<Warning> {
    // Each name is looked up as written and as the parser reads it,
    // decomposed, so that a text's names are found without normalising the
    // text: this runs on every derivation.
    let mut names: FxHashMap<String, usize> = FxHashMap::default();
    for name in known {
        names.insert(name.clone(), OTHER);
    }
    for (i, d) in declared.iter().enumerate() {
        names.insert(d.written.clone(), i);
        names.insert(d.name.clone(), i);
    }
    let mut read = Read {
        names: &names,
        read: vec![false; declared.len()],
        left: declared.len(),
    };
    for st in &file.statements {
        if read.left == 0 {
            break;
        }
        match st.keyword.as_str() {
            "model" | "source" | "independent" | "coordinates" | "parameters" => {}
            "function" | "let" => {
                // Only the body reads names: a function's arguments are its own.
                if let Some((_, body)) = st.body.split_once_top("=") {
                    read.names_in(&body.text);
                }
            }
            _ => read.names_in(&st.body.text),
        }
    }
    declared
        .into_iter()
        .zip(read.read)
        .filter(|(_, read)| !read)
        .map(|(d, _)| Warning {
            path: file.path.clone(),
            pos: d.pos,
            message: format!(
                "the {} `{}` is declared and never read: no expression, step, proof, snapshot or emitted system names it",
                d.what, d.written
            ),
        })
        .collect()
}

/// What [`Read`]'s table gives for a name that is read but declares
/// nothing to warn of (a coordinate, the independent variable), in place
/// of an index into the declarations.
const OTHER: usize = usize::MAX;

/// The declarations read so far, and how many are left unread.
struct Read<'a> {
    names: &'a FxHashMap<String, usize>,
    read: Vec<bool>,
    left: usize,
}

impl Read<'_> {
    /// Marks every declaration whose name is a whole name of `text`,
    /// without the derivative marks that end it (`θ̇` reads θ), as the
    /// expression parser splits names.
    fn names_in(&mut self, text: &str) {
        let mut start = None;
        for (i, c) in text.char_indices() {
            match start {
                Some(_) if is_name_char(c) => {}
                Some(s) => {
                    self.name(&text[s..i]);
                    start = is_name_start(c).then_some(i);
                }
                None => start = is_name_start(c).then_some(i),
            }
        }
        if let Some(s) = start {
            self.name(&text[s..]);
        }
    }

    /// Marks `name` read. A name typed with a precomposed letter that the
    /// table lacks (`ẋ`) is decomposed and split again.
    fn name(&mut self, name: &str) {
        match self.names.get(name) {
            Some(&i) if i != OTHER && !self.read[i] => {
                self.read[i] = true;
                self.left -= 1;
            }
            Some(_) => {}
            None if !name.is_ascii() && !unicode_normalization::is_nfd(name) => {
                self.names_in(&nfd(name));
            }
            None => {}
        }
    }
}

#[cfg(test)]
mod tests {
    //! Unused declarations: found by whole name, never for a name read.

    fn warnings(src: &str) -> Vec<String> {
        let d = crate::run_source("m.model", src).unwrap_or_else(|e| panic!("{e}"));
        d.warnings.iter().map(ToString::to_string).collect()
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
        let w = warnings("model m\nparameters a = 1 [1], ab = 2 [1]\nlet c = ab\nsnapshot s: c\n");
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
    fn a_name_read_through_a_precomposed_dot_is_read() {
        // `\u{1e8f}` is ẏ typed as one character.
        let w = warnings("model m\nfunction y(t) [1]\nlet T = \u{1e8f}²\nsnapshot s: T\n");
        assert!(w.is_empty(), "{w:?}");
    }

    #[test]
    fn a_function_and_a_let_never_read_are_unused() {
        let w = warnings("model m\nfunction u(t) = sin(t)\nlet spare = 2\n");
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w[0].starts_with("m.model:2:10: the function `u`"), "{w:?}");
        assert!(
            w[1].starts_with("m.model:3:5: the let binding `spare`"),
            "{w:?}"
        );
    }
}
