//! ASCII spellings of a model's names, for the people and programs that
//! cannot type θ̇ or I₁: the command line and case files accept
//! `theta_dot` and `I1`, and the emitted Rust code names its variables by
//! the same spelling, lowercased (`theta_dot`, `i1`).

use unicode_normalization::UnicodeNormalization;

/// Greek letters by name, small and capital.
const GREEK: &[(char, char, &str)] = &[
    ('α', 'Α', "alpha"),
    ('β', 'Β', "beta"),
    ('γ', 'Γ', "gamma"),
    ('δ', 'Δ', "delta"),
    ('ε', 'Ε', "epsilon"),
    ('ζ', 'Ζ', "zeta"),
    ('η', 'Η', "eta"),
    ('θ', 'Θ', "theta"),
    ('ι', 'Ι', "iota"),
    ('κ', 'Κ', "kappa"),
    ('λ', 'Λ', "lambda"),
    ('μ', 'Μ', "mu"),
    ('ν', 'Ν', "nu"),
    ('ξ', 'Ξ', "xi"),
    ('ο', 'Ο', "omicron"),
    ('π', 'Π', "pi"),
    ('ρ', 'Ρ', "rho"),
    ('σ', 'Σ', "sigma"),
    ('ς', 'Σ', "sigma"),
    ('τ', 'Τ', "tau"),
    ('υ', 'Υ', "upsilon"),
    ('φ', 'Φ', "phi"),
    ('ϕ', 'Φ', "phi"),
    ('χ', 'Χ', "chi"),
    ('ψ', 'Ψ', "psi"),
    ('ω', 'Ω', "omega"),
];

/// Letters of physics outside the Greek alphabet, by name: ℓ₀ is `ell0`.
const LETTERS: &[(char, &str)] = &[('ℓ', "ell"), ('ħ', "hbar"), ('ℏ', "hbar")];

/// Combining marks by name, so that θ, θ̃, θ̂ and θ̄ get distinct spellings.
const MARKS: &[(char, &str)] = &[
    ('\u{300}', "grave"),
    ('\u{301}', "acute"),
    ('\u{302}', "hat"),
    ('\u{303}', "tilde"),
    ('\u{304}', "bar"),
    ('\u{305}', "bar"),
    ('\u{306}', "breve"),
    ('\u{307}', "dot"),
    ('\u{308}', "ddot"),
    ('\u{30a}', "ring"),
    ('\u{30c}', "check"),
    ('\u{20d7}', "vec"),
];

/// The subscript digits, in order.
const SUBSCRIPTS: &str = "₀₁₂₃₄₅₆₇₈₉";

/// `name` spelled in ASCII as a user would type it: Greek letters by name
/// (`Θ` as `Theta`), subscript digits as digits, marks as `_dot`, `_tilde`,
/// …; Latin letters keep their case, so `M` and `m` stay two names. Primes
/// are kept (a user types them as `'`, which [`crate::canon_name`] reads as
/// `′`), and so is any other character, which the user can type as written.
pub fn ascii_spelling(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for c in name.trim().nfd() {
        if let Some((l, _, g)) = GREEK.iter().find(|(l, u, _)| *l == c || *u == c) {
            if *l == c {
                out.push_str(g);
            } else {
                out.push(g.as_bytes()[0].to_ascii_uppercase().into());
                out.push_str(&g[1..]);
            }
        } else if let Some((_, n)) = LETTERS.iter().find(|(k, _)| *k == c) {
            out.push_str(n);
        } else if let Some((_, m)) = MARKS.iter().find(|(k, _)| *k == c) {
            if !out.ends_with('_') {
                out.push('_');
            }
            out.push_str(m);
        } else if let Some(d) = SUBSCRIPTS.chars().position(|x| x == c) {
            out.push(char::from(b'0' + d as u8));
        } else {
            out.push(c);
        }
    }
    out
}

/// Whether `typed`, a name as a user gives it (on the command line or in a
/// case file), names `declared`, a name as the model declares it: the same
/// name decomposed ([`crate::canon_name`]), or its [`ascii_spelling`].
pub fn names(typed: &str, declared: &str) -> bool {
    let typed = crate::canon_name(typed);
    typed == crate::canon_name(declared) || crate::canon_name(&ascii_spelling(declared)) == typed
}

/// `declared` as an error message lists it: with its ASCII spelling after
/// it where that differs (`θ̇ (theta_dot)`, `G̃′ (G_tilde')`).
pub fn listed(declared: &str) -> String {
    let shown: String = declared.nfc().collect();
    let ascii = ascii_spelling(declared)
        .replace('″', "''")
        .replace('′', "'");
    if ascii == shown || !ascii.is_ascii() {
        shown
    } else {
        format!("{shown} ({ascii})")
    }
}

/// The name of `candidates` that `typed`, an unknown name, most likely
/// misspells, for a "did you mean": the closest by edit distance, to a
/// candidate's letters (decomposed) or to its ASCII spelling, if it is within one edit (two for a name of five letters or
/// more, where a swap of two letters is a common slip) and closer than the
/// name's length; the first of equals, so that the answer follows the
/// candidates' order.
pub fn closest<'a>(typed: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let typed = crate::canon_name(typed);
    let len = typed.chars().count();
    let reach = if len >= 5 { 2 } else { 1 };
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = strsim::levenshtein(&typed, &crate::canon_name(c)).min(strsim::levenshtein(
            &typed,
            &crate::canon_name(&ascii_spelling(c)),
        ));
        if d > 0 && d <= reach && d < len && best.is_none_or(|(b, _)| d < b) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    //! The ASCII spellings a user may type for a model's names.

    use super::*;

    #[test]
    fn greek_subscripts_and_dots_are_spelled_out() {
        assert_eq!(ascii_spelling("θ̇"), "theta_dot");
        assert_eq!(ascii_spelling("θ̈₁"), "theta_ddot1");
        assert_eq!(ascii_spelling("I₁"), "I1");
        assert_eq!(ascii_spelling("Ω"), "Omega");
        assert_eq!(ascii_spelling("ℓ₀"), "ell0");
        assert_eq!(ascii_spelling("G̃"), "G_tilde");
        assert_eq!(ascii_spelling("θ′"), "theta′");
        assert_eq!(ascii_spelling("x_dot"), "x_dot");
    }

    #[test]
    fn a_typed_spelling_names_its_declaration_and_no_other() {
        assert!(names("theta_dot", "θ̇"));
        assert!(names("psi_dot", "ψ\u{307}"));
        assert!(names("I1", "I₁"));
        assert!(names("theta'", "θ′"));
        assert!(names("θ̇", "θ̇"));
        // Case tells a cart's M from its pendulum's m.
        assert!(!names("m", "M"));
        assert!(!names("theta", "θ̇"));
        assert!(!names("Theta", "θ"));
        assert!(!names("i1", "I₁"));
    }

    #[test]
    fn a_misspelt_name_finds_the_closest_within_two_edits() {
        let names = ["θ₁", "θ̇₁", "m₁", "m₂", "g"];
        assert_eq!(closest("tehta1", names), Some("θ₁"));
        assert_eq!(closest("theta_dto1", names), Some("θ̇₁"));
        assert_eq!(closest("θ₃", names), Some("θ₁"));
        assert_eq!(closest("m3", names), Some("m₁"));
        // Nothing within reach, and no guess for a one-letter name.
        assert_eq!(closest("omega", names), None);
        assert_eq!(closest("k", names), None);
        // Two edits are a slip in a long name, a different name in a short one.
        assert_eq!(closest("mu2", ["ν"]), None);
    }

    #[test]
    fn a_listed_name_shows_its_spelling() {
        assert_eq!(listed("θ̇"), "θ̇ (theta_dot)");
        assert_eq!(listed("m"), "m");
        assert_eq!(listed("I₁"), "I₁ (I1)");
        assert_eq!(listed("G̃′"), "G̃′ (G_tilde')");
        assert!(names("G_tilde'", "G̃′"));
    }
}
