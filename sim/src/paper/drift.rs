//! The drift check of the committed report: the report built now against the files in
//! `docs/paper/`, text exactly and numbers to the precision they are printed with.
//!
//! Two numbers agree when they differ by at most one unit in the last digit the
//! committed file prints, or by at most [`ABS_FLOOR`]. A different libm changes the
//! last bit of a sin or exp, and through the integrators' step-size choices results by
//! about their global error; each study's tolerance is chosen so that every printed
//! number agrees with an rtol-10⁻¹² run to within 0.2 of a unit in its last digit
//! (`paper::margin`), so such a change moves a number by one unit at most, where it
//! lay within the error of a rounding boundary. The numbers that are themselves
//! integration errors (the agreement of (2.3) with the integrated (2.1)) lie below the
//! floor. The numbers of points in the figures and rows in the data never depend on
//! the data.

use anyhow::{Result, bail};
use std::path::Path;

/// Differences below this are integrator error and never count as drift: the (2.3)
/// agreements are a few 10⁻⁹.
pub const ABS_FLOOR: f64 = 1e-8;

/// A piece of a file: text, or a number with the size of a unit in its last digit.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Token<'a> {
    Text(&'a str),
    Number {
        value: f64,
        unit: f64,
        text: &'a str,
    },
}

/// The length of the number starting at `s[i..]` (`-1.25e-3`, `140`, `0.5`), or 0.
fn number_len(b: &[u8], i: usize) -> usize {
    let mut j = i;
    if j < b.len() && b[j] == b'-' {
        j += 1;
    }
    let digits = |mut j: usize| {
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        j
    };
    let int_end = digits(j);
    if int_end == j {
        return 0;
    }
    j = int_end;
    if j + 1 < b.len() && b[j] == b'.' && b[j + 1].is_ascii_digit() {
        j = digits(j + 1);
    }
    if j + 1 < b.len() && (b[j] == b'e' || b[j] == b'E') {
        let k = if b[j + 1] == b'-' || b[j + 1] == b'+' {
            j + 2
        } else {
            j + 1
        };
        let end = digits(k);
        if end > k {
            j = end;
        }
    }
    j - i
}

/// The unit in the last printed digit of a number's text.
fn unit_of(text: &str) -> f64 {
    let (mantissa, exp) = match text.find(['e', 'E']) {
        Some(p) => (&text[..p], text[p + 1..].parse::<i32>().unwrap_or(0)),
        None => (text, 0),
    };
    let decimals = mantissa.find('.').map_or(0, |p| mantissa.len() - p - 1) as i32;
    10f64.powi(exp - decimals)
}

/// Splits text into numbers and the text between them. A digit glued to a letter or
/// underscore before it (`x1`, `Q_S2`, `#1f5fbf`) is text, so names never parse as numbers.
pub(super) fn tokens(s: &str) -> Vec<Token<'_>> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let (mut i, mut text_start) = (0, 0);
    while i < b.len() {
        let glued =
            i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'#');
        let n = if glued { 0 } else { number_len(b, i) };
        if n == 0 {
            i += 1;
            continue;
        }
        let text = &s[i..i + n];
        match text.parse::<f64>() {
            Ok(value) => {
                if text_start < i {
                    out.push(Token::Text(&s[text_start..i]));
                }
                out.push(Token::Number {
                    value,
                    unit: unit_of(text),
                    text,
                });
                i += n;
                text_start = i;
            }
            Err(_) => i += n,
        }
    }
    if text_start < b.len() {
        out.push(Token::Text(&s[text_start..]));
    }
    out
}

/// The first difference between a committed file and its fresh version, as a message
/// naming the line, or `None` when they agree.
pub fn first_difference(committed: &str, fresh: &str) -> Option<String> {
    let (a, b): (Vec<&str>, Vec<&str>) = (committed.lines().collect(), fresh.lines().collect());
    for (n, (x, y)) in a.iter().zip(&b).enumerate() {
        if x == y {
            continue;
        }
        let (tx, ty) = (tokens(x), tokens(y));
        let same = tx.len() == ty.len()
            && tx.iter().zip(&ty).all(|(p, q)| match (p, q) {
                (Token::Text(s), Token::Text(t)) => s == t,
                (Token::Number { value: v, unit, .. }, Token::Number { value: w, .. }) => {
                    (v - w).abs() <= unit.max(ABS_FLOOR) * (1.0 + 1e-9)
                }
                _ => false,
            });
        if !same {
            return Some(format!(
                "line {}: committed\n    {}\n  now\n    {}",
                n + 1,
                excerpt(x),
                excerpt(y)
            ));
        }
    }
    (a.len() != b.len()).then(|| {
        format!(
            "the committed file has {} lines, the fresh one {}",
            a.len(),
            b.len()
        )
    })
}

/// A line cut to a readable length.
fn excerpt(line: &str) -> String {
    const MAX: usize = 240;
    match line.char_indices().nth(MAX) {
        Some((i, _)) => format!("{}…", &line[..i]),
        None => line.to_string(),
    }
}

/// Compares the report's files with the directory `dir`: every file must exist and agree
/// (see the module documentation), and the directory must hold no other file.
pub fn check(dir: &Path, files: &[(String, String)]) -> Result<()> {
    let mut problems = Vec::new();
    for (name, fresh) in files {
        let path = dir.join(name);
        match std::fs::read_to_string(&path) {
            Ok(committed) => {
                if let Some(d) = first_difference(&committed, fresh) {
                    problems.push(format!("{}: {d}", path.display()));
                }
            }
            Err(e) => problems.push(format!("{}: cannot read it: {e}", path.display())),
        }
    }
    if let Ok(entries) = std::fs::read_dir(dir) {
        let mut extra: Vec<String> = entries
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| !files.iter().any(|(f, _)| f == n))
            .collect();
        extra.sort();
        for n in extra {
            problems.push(format!(
                "{}: not written by the report any more",
                dir.join(n).display()
            ));
        }
    }
    if !problems.is_empty() {
        bail!(
            "the report in {} is stale ({} file(s)); run `cargo xtask paper` and commit the result:\n{}",
            dir.display(),
            problems.len(),
            problems.join("\n")
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Numbers agree to one unit in their last printed digit; text must be identical.
    #[test]
    fn numbers_agree_to_their_last_digit() {
        assert_eq!(first_difference("θ = 0.1235 rad", "θ = 0.1236 rad"), None);
        assert!(first_difference("θ = 0.1235 rad", "θ = 0.1237 rad").is_some());
        assert_eq!(first_difference("x 1.25e-3", "x 1.26e-3"), None);
        assert!(first_difference("x 1.25e-3", "x 1.28e-3").is_some());
        // Integration errors below the floor agree whatever their digits.
        assert_eq!(first_difference("Δ 3.1e-10", "Δ 7.9e-9"), None);
        assert!(first_difference("Δ 3.1e-8", "Δ 5.2e-8").is_some());
        assert!(first_difference("Δ 3.1e-6", "Δ 3.4e-6").is_some());
        assert!(first_difference("**holds**", "**fails**").is_some());
        assert!(first_difference("a 140", "a 140 1").is_some());
        assert!(first_difference("a\nb", "a").is_some());
        // Names with digits are text: Q_S2 vs Q_S3 is a difference, not a number.
        assert!(first_difference("Q_S2", "Q_S3").is_some());
        assert!(first_difference("stroke=\"#1f5fbf\"", "stroke=\"#1f5fbe\"").is_some());
        assert_eq!(
            first_difference(
                "<polyline points=\"78.0,30.1 78.4,31.2\"/>",
                "<polyline points=\"78.1,30.1 78.4,31.3\"/>"
            ),
            None
        );
    }

    #[test]
    fn units_of_printed_numbers() {
        assert_eq!(unit_of("140"), 1.0);
        assert!((unit_of("0.1235") - 1e-4).abs() < 1e-18);
        assert!((unit_of("1.25e-3") - 1e-5).abs() < 1e-20);
        assert!((unit_of("-7.5e4") - 1e3).abs() < 1e-9);
    }
}
