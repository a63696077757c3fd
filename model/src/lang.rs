//! The model language: a line-oriented text format in which a model states
//! its symbols, definitions, energies, derivation steps, proofs against the
//! literature and what to emit. Every statement keeps its position, so that
//! errors point at `file:line:col`.
//!
//! A statement starts at column 1; a line that starts with white space
//! continues the statement above. `#` starts a comment. A statement may end
//! with `@ (1.8)`, the equation of the paper it reads beside.

use std::fmt;
use std::path::{Path, PathBuf};
use tethys_derive::Pos;

/// A located piece of source text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Spanned {
    /// The text, exactly as in the file (continuation lines included).
    pub text: String,
    /// Where it starts.
    pub pos: Pos,
}

/// One statement of a model file.
#[derive(Clone, Debug)]
pub struct Statement {
    /// The keyword (`coordinates`, `function`, `let`, `step`, `prove`, …).
    pub keyword: String,
    /// What follows the keyword, up to the equation tag.
    pub body: Spanned,
    /// The equation label after `@`, if any.
    pub eq: Option<String>,
    /// The line the statement starts on.
    pub line: u32,
}

/// A model file, split into statements.
#[derive(Clone, Debug)]
pub struct ModelFile {
    /// Its path, as given (relative to the workspace root when possible).
    pub path: PathBuf,
    /// Its statements in order.
    pub statements: Vec<Statement>,
}

/// An error in a model file: where, what was found, what was expected.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModelError {
    /// The model file.
    pub path: PathBuf,
    /// The position in it.
    pub pos: Pos,
    /// What went wrong.
    pub message: String,
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.path.display(), self.pos, self.message)
    }
}

impl std::error::Error for ModelError {}

/// The keywords a statement may start with.
pub const KEYWORDS: &[&str] = &[
    "model",
    "source",
    "independent",
    "coordinates",
    "parameters",
    "function",
    "let",
    "step",
    "prove",
    "snapshot",
    "emit",
];

impl ModelFile {
    /// Splits `src` into statements.
    pub fn parse(path: &Path, src: &str) -> Result<ModelFile, ModelError> {
        let mut statements: Vec<Statement> = Vec::new();
        let mut current: Option<(u32, String)> = None;
        let finish =
            |cur: Option<(u32, String)>, out: &mut Vec<Statement>| -> Result<(), ModelError> {
                if let Some((line, text)) = cur {
                    out.push(split_statement(path, line, &text)?);
                }
                Ok(())
            };
        for (i, raw) in src.lines().enumerate() {
            let line_no = i as u32 + 1;
            let line = strip_comment(raw);
            if line.trim().is_empty() {
                continue;
            }
            if line.starts_with(char::is_whitespace) {
                match current.as_mut() {
                    Some((_, text)) => {
                        text.push('\n');
                        text.push_str(line);
                    }
                    None => {
                        return Err(ModelError {
                            path: path.to_owned(),
                            pos: Pos {
                                line: line_no,
                                col: 1,
                            },
                            message:
                                "found an indented line, expected a statement starting at column 1"
                                    .into(),
                        });
                    }
                }
            } else {
                finish(current.take(), &mut statements)?;
                current = Some((line_no, line.to_owned()));
            }
        }
        finish(current.take(), &mut statements)?;
        Ok(ModelFile {
            path: path.to_owned(),
            statements,
        })
    }
}

fn strip_comment(line: &str) -> &str {
    match line.find('#') {
        Some(i) => &line[..i],
        None => line,
    }
}

fn split_statement(path: &Path, line: u32, text: &str) -> Result<Statement, ModelError> {
    let kw_len = text.find(char::is_whitespace).unwrap_or(text.len());
    let keyword = &text[..kw_len];
    if !KEYWORDS.contains(&keyword) {
        return Err(ModelError {
            path: path.to_owned(),
            pos: Pos { line, col: 1 },
            message: format!(
                "found `{keyword}`, expected one of: {}",
                KEYWORDS.join(", ")
            ),
        });
    }
    let rest = &text[kw_len..];
    // The equation tag is the last ` @ ` of the statement.
    let (body, eq) = match rest.rfind('@') {
        Some(i) => (&rest[..i], Some(rest[i + 1..].trim().to_owned())),
        None => (rest, None),
    };
    let lead = body.len() - body.trim_start().len();
    let start = kw_len + lead;
    let pos = pos_in(line, text, start);
    Ok(Statement {
        keyword: keyword.to_owned(),
        body: Spanned {
            text: body.trim().to_owned(),
            pos,
        },
        eq,
        line,
    })
}

/// The position of byte offset `offset` of a statement that starts at `line`.
pub fn pos_in(line: u32, text: &str, offset: usize) -> Pos {
    let before = &text[..offset.min(text.len())];
    let l = line + before.matches('\n').count() as u32;
    let col = match before.rfind('\n') {
        Some(i) => before[i + 1..].chars().count() as u32 + 1,
        None => before.chars().count() as u32 + 1,
    };
    Pos { line: l, col }
}

impl Spanned {
    /// The sub-span of bytes `start..end` of this text.
    pub fn slice(&self, start: usize, end: usize) -> Spanned {
        let piece = &self.text[start..end];
        let lead = piece.len() - piece.trim_start().len();
        let at = advance(self.pos, &self.text[..start + lead]);
        Spanned {
            text: piece.trim().to_owned(),
            pos: at,
        }
    }

    /// Splits at top-level occurrences of `sep` (outside parentheses).
    pub fn split_top(&self, sep: char) -> Vec<Spanned> {
        let mut out = Vec::new();
        let mut depth = 0i32;
        let mut start = 0;
        for (i, c) in self.text.char_indices() {
            match c {
                '(' => depth += 1,
                ')' => depth -= 1,
                _ if c == sep && depth == 0 => {
                    out.push(self.slice(start, i));
                    start = i + c.len_utf8();
                }
                _ => {}
            }
        }
        out.push(self.slice(start, self.text.len()));
        out
    }

    /// Splits at the first top-level `sep`.
    pub fn split_once_top(&self, sep: &str) -> Option<(Spanned, Spanned)> {
        let mut depth = 0i32;
        for (i, c) in self.text.char_indices() {
            match c {
                '(' => depth += 1,
                ')' => depth -= 1,
                _ if depth == 0 && self.text[i..].starts_with(sep) => {
                    return Some((self.slice(0, i), self.slice(i + sep.len(), self.text.len())));
                }
                _ => {}
            }
        }
        None
    }
}

/// The position reached after reading `text` from `pos`.
pub fn advance(pos: Pos, text: &str) -> Pos {
    let mut p = pos;
    for c in text.chars() {
        if c == '\n' {
            p.line += 1;
            p.col = 1;
        } else {
            p.col += 1;
        }
    }
    p
}
