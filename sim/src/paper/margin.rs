//! The proof that each study's tolerance ([`Tolerances::REPORT`]) changes no printed
//! number: the whole report is built at those tolerances and at rtol 10⁻¹² in every
//! study, both with [`EXTRA`] more digits in every number (so that the comparison sees
//! the values, not only which side of a rounding boundary they fell), and every number
//! of `report.md` and of the CSV data must agree to within [`MARGIN`] of a unit in the
//! last digit the report prints. A third build, with the elliptic runs at rtol 10⁻⁵,
//! must fail the same comparison, so that the test can fail.
//!
//! Left out, each for its reason: the tolerances themselves where the text states them
//! (`rtol 1e-9`), which differ by construction (the margin of each is stated at its field of [`Tolerances`]); the agreements of (2.3) with the
//! integrated (2.1) in section (f), below 10⁻⁸, which are the integrator's error by
//! design and are checked against their target by the report itself. The SVG
//! coordinates, printed to 0.1 px by the plotter without the extra digits, must agree
//! to one unit, which a coordinate within the error of a rounding boundary may take.

use super::drift::{Token, tokens};
use super::fmt::with_extra_digits;
use super::{AGREEMENT_TARGET, Tolerances, build_with};

/// The extra digits both builds print.
const EXTRA: usize = 3;
/// The largest difference allowed, in units of the last digit the report prints: a fifth,
/// above the worst measured (0.123, a φ of the time-domain data of the crawler
/// retrieval, 1.2·10⁻⁸ rad against its 10⁻⁷) by more than the 0.014 of a unit that
/// swapping glibc's functions for the `libm` crate's moved any number, so that another
/// CPU's libm cannot make it fail.
const MARGIN: f64 = 0.2;

/// The largest difference between two builds of one file, in units of the last digit
/// the report prints, and the line where it is.
#[derive(Debug, Default, Clone, PartialEq)]
struct Worst {
    ratio: f64,
    at: String,
}

/// Compares two builds of one file, both printed with [`EXTRA`] more digits.
fn compare_file(name: &str, a: &str, b: &str) -> Result<Worst, String> {
    let svg = name.ends_with(".svg");
    let boost = if svg { 1.0 } else { 10f64.powi(EXTRA as i32) };
    let mut worst = Worst::default();
    let mut in_f = false;
    for (n, (x, y)) in a.lines().zip(b.lines()).enumerate() {
        if x.starts_with("## ") {
            in_f = x.starts_with("## (f)");
        }
        let (tx, ty) = (tokens(x), tokens(y));
        if tx.len() != ty.len() {
            return Err(format!("{name} line {}: {x} / {y}", n + 1));
        }
        let mut before = "";
        for (p, q) in tx.iter().zip(&ty) {
            match (p, q) {
                (Token::Text(s), Token::Text(t)) if s == t => before = s,
                (Token::Number { value: v, unit, .. }, Token::Number { value: w, .. }) => {
                    let stated = before.ends_with("rtol ") || before.ends_with("atol ");
                    let agreement = in_f && v.abs().max(w.abs()) < AGREEMENT_TARGET;
                    if stated || agreement {
                        continue;
                    }
                    let ratio = (v - w).abs() / (unit * boost);
                    if ratio > worst.ratio {
                        worst = Worst {
                            ratio,
                            at: format!("{name} line {}: {v} against {w}", n + 1),
                        };
                    }
                }
                _ => return Err(format!("{name} line {}: text differs: {x} / {y}", n + 1)),
            }
        }
    }
    if a.lines().count() != b.lines().count() {
        return Err(format!("{name}: the number of lines differs"));
    }
    Ok(worst)
}

/// The worst difference of the report and data, and of the figures, between the report
/// at `tol` and the reference.
fn worst(tol: Tolerances, reference: &[(String, String)]) -> (Worst, Worst) {
    let files = with_extra_digits(EXTRA, || build_with(false, tol))
        .expect("the report builds")
        .files;
    assert_eq!(files.len(), reference.len());
    let (mut text, mut figures) = (Worst::default(), Worst::default());
    for ((name, a), (other, b)) in files.iter().zip(reference) {
        assert_eq!(name, other);
        let w = compare_file(name, a, b).unwrap_or_else(|e| panic!("{e}"));
        let slot = if name.ends_with(".svg") {
            &mut figures
        } else {
            &mut text
        };
        if w.ratio > slot.ratio {
            *slot = w;
        }
    }
    (text, figures)
}

#[test]
fn every_printed_number_is_above_its_studys_integration_error() {
    let reference = with_extra_digits(EXTRA, || build_with(false, Tolerances::uniform(1e-12)))
        .expect("the reference builds")
        .files;
    let (text, figures) = worst(Tolerances::REPORT, &reference);
    eprintln!("at the report's tolerances: {text:?}; figures {figures:?}");
    // Measured 2026-12-22: 0.123 of a unit at worst, in the time-domain data.
    assert!(
        text.ratio <= MARGIN,
        "a printed number moves by {:.3} of a unit in its last digit: {}",
        text.ratio,
        text.at
    );
    assert!(figures.ratio <= 1.0 + 1e-9, "a figure moves: {figures:?}");
    // The comparison can fail: the elliptic runs at rtol 10⁻⁵ move a number of section
    // (g) by many units.
    let loose = Tolerances {
        elliptic: 1e-5,
        elliptic_calm: 1e-5,
        ..Tolerances::REPORT
    };
    let (text, _) = worst(loose, &reference);
    eprintln!("with the elliptic runs at rtol 1e-5: {text:?}");
    assert!(text.ratio > 1.0, "rtol 1e-5 not detected: {text:?}");
}
