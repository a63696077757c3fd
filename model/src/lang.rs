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
        // A message quotes the model's text, which may hold characters that
        // print as nothing (a BOM, a NUL, a zero-width space); they are
        // shown by their code points so that the reader sees what was found.
        write!(
            f,
            "{}:{}: {}",
            self.path.display(),
            self.pos,
            escape_invisible(&self.message)
        )
    }
}

/// Whether `c` prints as nothing or moves the text around: control
/// characters other than the line break, format characters such as the
/// byte-order mark, zero-width and bidirectional marks.
fn invisible(c: char) -> bool {
    (c.is_control() && c != '\n')
        || matches!(
            c,
            '\u{ad}'
                | '\u{200b}'..='\u{200f}'
                | '\u{2028}'..='\u{202e}'
                | '\u{2060}'..='\u{2064}'
                | '\u{2066}'..='\u{2069}'
                | '\u{feff}'
        )
}

/// `s` with every invisible character written as `<U+XXXX>`.
pub fn escape_invisible(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if invisible(c) {
            out.push_str(&format!("<U+{:04X}>", c as u32));
        } else {
            out.push(c);
        }
    }
    out
}

/// The text of a model file read as bytes: UTF-8, or an error at the line
/// and column of the first byte that is not.
pub fn decode(path: &Path, bytes: Vec<u8>) -> Result<String, ModelError> {
    String::from_utf8(bytes).map_err(|e| {
        let good = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        // The prefix up to the bad byte is valid UTF-8 by definition.
        let before = std::str::from_utf8(&bytes[..good]).unwrap_or_default();
        // The bad sequence is `error_len` bytes long, or runs to the end of
        // a file cut in the middle of a character.
        let len = e.utf8_error().error_len().unwrap_or(bytes.len() - good);
        let bad = bytes[good..good + len].iter().map(|b| format!("0x{b:02X}"));
        ModelError {
            path: path.to_owned(),
            pos: advance(Pos { line: 1, col: 1 }, before),
            message: format!(
                "found {} {}, which {} not UTF-8, expected UTF-8 text",
                if len == 1 { "the byte" } else { "the bytes" },
                bad.collect::<Vec<_>>().join(" "),
                if len == 1 { "is" } else { "are" }
            ),
        }
    })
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
        // A byte-order mark at the start says how the file is encoded and is
        // not part of its text; editors on some systems write one.
        let src = src.strip_prefix('\u{feff}').unwrap_or(src);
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

    /// The words of this text, separated by white space or commas, each
    /// with its own position.
    pub fn words(&self) -> Vec<Spanned> {
        let mut out = Vec::new();
        let mut start = None;
        for (i, c) in self.text.char_indices() {
            let sep = c.is_whitespace() || c == ',';
            match (sep, start) {
                (true, Some(s)) => {
                    out.push(self.slice(s, i));
                    start = None;
                }
                (false, None) => start = Some(i),
                _ => {}
            }
        }
        if let Some(s) = start {
            out.push(self.slice(s, self.text.len()));
        }
        out
    }

    /// The top-level terms of a sum as written, each with its sign (`true`
    /// for a minus): `a + b (c − d) − e` gives `a`, `b (c − d)` and `e`. A
    /// `+` or `−` is a binary operator at depth zero after an operand; after
    /// an operator, an opening or at the start it is a sign of its own term.
    pub fn top_terms(&self) -> Vec<(bool, Spanned)> {
        let mut out = Vec::new();
        let mut depth = 0i32;
        let (mut start, mut minus) = (0, false);
        let mut after_operand = false;
        for (i, c) in self.text.char_indices() {
            match c {
                '(' | '[' | '{' => depth += 1,
                ')' | ']' | '}' => depth -= 1,
                '+' | '−' | '-' if depth == 0 && after_operand => {
                    out.push((minus, self.slice(start, i)));
                    start = i + c.len_utf8();
                    minus = c != '+';
                    after_operand = false;
                    continue;
                }
                '+' | '−' | '-' if depth == 0 && self.text[start..i].trim().is_empty() => {
                    minus ^= c != '+';
                    start = i + c.len_utf8();
                    continue;
                }
                _ => {}
            }
            if !c.is_whitespace() {
                after_operand = !matches!(c, '*' | '/' | '^' | '·' | '(' | '[' | '{' | '=' | ',');
            }
        }
        out.push((minus, self.slice(start, self.text.len())));
        out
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

#[cfg(test)]
mod tests {
    use super::Spanned;
    use tethys_derive::Pos;

    fn terms(s: &str) -> Vec<(bool, String)> {
        let sp = Spanned {
            text: s.to_owned(),
            pos: Pos { line: 1, col: 1 },
        };
        sp.top_terms()
            .into_iter()
            .map(|(m, t)| (m, t.text))
            .collect()
    }

    #[test]
    fn top_terms_split_at_binary_signs_only() {
        let t = terms("θ″ cos²φ + 2 G̃ (θ′ + 1) cos²φ − φ′ (θ′ − 1) sin(2φ) + 3/(2σ) x^-2");
        let texts: Vec<&str> = t.iter().map(|(_, s)| s.as_str()).collect();
        assert_eq!(
            texts,
            [
                "θ″ cos²φ",
                "2 G̃ (θ′ + 1) cos²φ",
                "φ′ (θ′ − 1) sin(2φ)",
                "3/(2σ) x^-2"
            ]
        );
        assert_eq!(
            t.iter().map(|(m, _)| *m).collect::<Vec<_>>(),
            [false, false, true, false]
        );
    }

    #[test]
    fn signs_before_a_term_fold_into_its_sign() {
        assert_eq!(terms("− a − −b"), [(true, "a".into()), (false, "b".into())]);
    }
}
