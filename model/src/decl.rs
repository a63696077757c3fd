//! The declarations of coordinates and parameters, with their optional
//! values and units: `parameters m = 5000 kg, ρ = 7.5e-4 kg/m, f [m³/s²]`,
//! `coordinates θ = 0.1 rad, θ̇ = 0 rad/s`, and the older space-separated
//! lists of bare names (`parameters m ρ f`).

use crate::lang::{ModelError, Spanned, advance};
use crate::units::{Unit, parse_unit};
use std::path::Path;
use tethys_derive::Pos;
use unicode_normalization::UnicodeNormalization;

/// What the model declares about one coordinate or parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Declared {
    /// A parameter's default value, or a coordinate's initial value.
    pub value: Option<f64>,
    /// A coordinate's initial rate (`θ̇ = 0` in `coordinates`).
    pub rate: Option<f64>,
    /// The unit, in coherent SI.
    pub unit: Option<Unit>,
    /// Where it is declared.
    pub pos: Pos,
}

/// One entry of a declaration list.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// The name as written.
    pub name: String,
    /// The value after `=`, if any.
    pub value: Option<f64>,
    /// The unit, if any.
    pub unit: Option<Unit>,
    /// Where the name is.
    pub pos: Pos,
}

impl Entry {
    /// The name with its position.
    pub fn spanned(&self) -> Spanned {
        Spanned {
            text: self.name.clone(),
            pos: self.pos,
        }
    }
}

fn error(path: &Path, pos: Pos, message: impl Into<String>) -> ModelError {
    ModelError {
        path: path.to_owned(),
        pos,
        message: message.into(),
    }
}

/// The entries of the body of a `coordinates` or `parameters` statement:
/// comma-separated `NAME`, `NAME = VALUE [UNIT]` or `NAME [UNIT]`, where a
/// comma-free run of bare names is the older form and declares each.
pub fn entries(path: &Path, body: &Spanned) -> Result<Vec<Entry>, ModelError> {
    let mut out = Vec::new();
    for piece in body.split_top(',') {
        if piece.text.is_empty() {
            return Err(error(
                path,
                piece.pos,
                "found an empty entry, expected a name between the commas",
            ));
        }
        if piece.text.contains('=') || piece.text.contains('[') {
            out.push(entry(path, &piece)?);
            continue;
        }
        let mut offset = 0;
        for word in piece.text.split_whitespace() {
            let at = piece.text[offset..]
                .find(word)
                .map_or(offset, |i| i + offset);
            offset = at + word.len();
            out.push(Entry {
                name: word.nfd().collect(),
                value: None,
                unit: None,
                pos: advance(piece.pos, &piece.text[..at]),
            });
        }
    }
    Ok(out)
}

/// One `NAME = VALUE [UNIT]`, `NAME = VALUE UNIT` or `NAME [UNIT]`.
fn entry(path: &Path, piece: &Spanned) -> Result<Entry, ModelError> {
    let text = piece.text.as_str();
    let at = |offset: usize| advance(piece.pos, &text[..offset]);
    let name_end = text.find(['=', '[']).unwrap_or(text.len());
    let name = text[..name_end].trim();
    if name.is_empty() || name.contains(char::is_whitespace) {
        return Err(error(
            path,
            piece.pos,
            format!(
                "found `{}` before `{}`, expected one name",
                name,
                &text[name_end..name_end + 1]
            ),
        ));
    }
    let mut rest_at = name_end;
    let mut value = None;
    if text[name_end..].starts_with('=') {
        let after = name_end + 1;
        let lead = text[after..].len() - text[after..].trim_start().len();
        let start = after + lead;
        let len = number_len(&text[start..]);
        if len == 0 {
            return Err(error(
                path,
                at(start),
                format!(
                    "found `{}` after `{name} =`, expected a number such as 5000, −0.5 or 7.5e-4",
                    text[start..].split_whitespace().next().unwrap_or("nothing")
                ),
            ));
        }
        let literal = text[start..start + len].replace('−', "-");
        let v: f64 = literal.parse().map_err(|_| {
            error(
                path,
                at(start),
                format!("found the malformed number `{literal}`, expected a decimal number"),
            )
        })?;
        if !v.is_finite() {
            return Err(error(
                path,
                at(start),
                format!("found `{literal}`, which overflows f64, expected a finite value"),
            ));
        }
        value = Some(v);
        rest_at = start + len;
    }
    let rest = text[rest_at..].trim();
    let unit = if rest.is_empty() {
        None
    } else {
        let lead = text[rest_at..].len() - text[rest_at..].trim_start().len();
        let start = rest_at + lead;
        let inner = match rest.strip_prefix('[') {
            Some(r) => r.strip_suffix(']').ok_or_else(|| {
                error(
                    path,
                    at(start),
                    format!("found `{rest}`, expected `]` to close the unit"),
                )
            })?,
            None => rest,
        };
        let inner_at = start + usize::from(rest.starts_with('['));
        let u = parse_unit(inner).map_err(|(k, m)| {
            let off: usize = inner.chars().take(k).map(char::len_utf8).sum();
            error(path, at(inner_at + off), m)
        })?;
        Some(u)
    };
    // The parser reads names decomposed (`é` as e and an accent), so the
    // declaration is stored the same way, however it was typed.
    Ok(Entry {
        name: name.nfd().collect(),
        value,
        unit,
        pos: piece.pos,
    })
}

/// The length in bytes of the decimal number at the start of `s`:
/// `[+−-]digits[.digits][e[+−-]digits]`, or 0 if there is none. Words such
/// as `inf` and `NaN`, which `f64::from_str` would accept, are not numbers.
fn number_len(s: &str) -> usize {
    let b: Vec<(usize, char)> = s.char_indices().collect();
    let mut i = 0;
    let sign = |c: char| matches!(c, '+' | '-' | '−');
    if b.first().is_some_and(|&(_, c)| sign(c)) {
        i += 1;
    }
    let digits = |i: &mut usize| {
        let from = *i;
        while b.get(*i).is_some_and(|&(_, c)| c.is_ascii_digit()) {
            *i += 1;
        }
        *i > from
    };
    let int = digits(&mut i);
    let mut frac = false;
    if b.get(i).is_some_and(|&(_, c)| c == '.') {
        let mut j = i + 1;
        frac = digits(&mut j);
        if frac || int {
            i = j;
        }
    }
    if !int && !frac {
        return 0;
    }
    if b.get(i).is_some_and(|&(_, c)| c == 'e' || c == 'E') {
        let mut j = i + 1;
        if b.get(j).is_some_and(|&(_, c)| sign(c)) {
            j += 1;
        }
        if digits(&mut j) {
            i = j;
        }
    }
    b.get(i).map_or(s.len(), |&(k, _)| k)
}

/// `s` in canonical decomposition (NFD), the form in which the parser reads
/// names and the model keeps them.
pub fn nfd(s: &str) -> String {
    s.nfd().collect()
}

/// The coordinate that `name` is the dotted first derivative of (`θ̇₁` or
/// `θ₁̇` → `θ₁`), if it has exactly one combining dot.
pub fn undotted(name: &str) -> Option<String> {
    let nfd: String = name.nfd().collect();
    if nfd.matches('\u{307}').count() != 1 {
        return None;
    }
    let base: String = nfd.chars().filter(|&c| c != '\u{307}').collect();
    Some(base.nfc().collect())
}

#[cfg(test)]
mod tests {
    //! Declaration lists: the old and new forms, values, units and the
    //! located errors for malformed entries.

    use super::*;

    fn parse(s: &str) -> Result<Vec<Entry>, ModelError> {
        let body = Spanned {
            text: s.to_owned(),
            pos: Pos { line: 3, col: 12 },
        };
        entries(Path::new("x.model"), &body)
    }

    #[test]
    fn old_and_new_forms() {
        let e = parse("m ρ f").unwrap();
        let names: Vec<_> = e.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["m", "ρ", "f"]);
        assert_eq!(e[2].pos, Pos { line: 3, col: 16 });
        let e = parse("m = 5000 kg, ρ = 7.5e-4 kg/m, f [m³/s²], e = −0.5, μ₂ = 0.17").unwrap();
        assert_eq!(e.len(), 5);
        assert_eq!(
            (e[0].value, e[0].unit.as_ref().unwrap().text.as_str()),
            (Some(5000.0), "kg")
        );
        assert_eq!(e[1].value, Some(7.5e-4));
        assert_eq!(e[2].value, None);
        assert_eq!(e[2].unit.as_ref().unwrap().text, "m³/s²");
        assert_eq!((e[3].value, e[3].unit.as_ref()), (Some(-0.5), None));
        assert_eq!(e[4].pos, Pos { line: 3, col: 63 });
        let e = parse("l = 2 [m]").unwrap();
        assert_eq!(e[0].unit.as_ref().unwrap().text, "m");
    }

    #[test]
    fn malformed_entries_are_located() {
        let msg = |s: &str| parse(s).unwrap_err().to_string();
        assert_eq!(
            msg("m = heavy"),
            "x.model:3:16: found `heavy` after `m =`, expected a number such as 5000, −0.5 or 7.5e-4"
        );
        assert!(msg("m = inf").contains("expected a number"));
        assert!(msg("m = 1e999 kg").contains("overflows"));
        assert!(msg("m = 5 km").starts_with("x.model:3:18: found the unit `km`"));
        assert!(msg("a b = 1").contains("expected one name"));
        assert!(msg("m, , ρ").contains("empty entry"));
        assert!(msg("m [kg").contains("`]`"));
    }

    #[test]
    fn dotted_names_name_their_coordinate() {
        assert_eq!(undotted("θ̇₁").as_deref(), Some("θ₁"));
        assert_eq!(undotted("θ₁̇").as_deref(), Some("θ₁"));
        assert_eq!(undotted("Ṡ").as_deref(), Some("S"));
        assert_eq!(undotted("θ"), None);
        assert_eq!(undotted("θ̈"), None);
    }
}
