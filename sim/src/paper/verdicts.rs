//! The three claims of section 5, judged from every initial state and several measures,
//! each stated as holding, failing, or depending on the state, with the numbers.
//!
//! Thresholds: "a few times less" needs every ratio other/intermediate ≥ 2;
//! "considerably less" every ratio ≥ 1.5; "the same order of magnitude" the largest and
//! smallest of the three schemes within a factor 10, for each law.

use super::fmt::sig;
use super::study::{Measures, Run, STARTS, index};
use crate::cases::LAWS;
use anyhow::Result;
use std::fmt::Write as _;

/// A named reduction of a run's [`Measures`] to one number.
type Measure = (&'static str, fn(&Measures) -> f64);
/// The judgement of a claim from one start's runs and one measure.
type Judge<'a> = &'a dyn Fn(&[Run], fn(&Measures) -> f64) -> Cell;

/// The in-plane measures.
const THETA: [Measure; 3] = [
    ("max\\|θ\\| over the run", |m| m.theta_run),
    ("max\\|θ\\| over the final orbit", |m| m.theta_final),
    ("θ half-range over the final orbit", |m| m.theta_half),
];

/// The out-of-plane measures; max|φ| over the whole run is φ0 whenever the libration
/// decays, so the maximum after the first orbit takes its place.
const PHI: [Measure; 3] = [
    ("max\\|φ\\| after the first orbit", |m| m.phi_after),
    ("max\\|φ\\| over the final orbit", |m| m.phi_final),
    ("φ half-range over the final orbit", |m| m.phi_half),
];

/// The judgement of one claim from one start and one measure.
#[derive(Debug, Clone, PartialEq)]
struct Cell {
    /// Whether the claim holds; `None` where the measure is zero (φ ≡ 0 at rest).
    holds: Option<bool>,
    /// The numbers behind it.
    text: String,
}

/// (min, max) over the four laws of other/intermediate for one mode.
fn ratio_range(runs: &[Run], mode: usize, other: usize, f: fn(&Measures) -> f64) -> (f64, f64) {
    let mut r = (f64::MAX, f64::MIN);
    for li in 0..LAWS.len() {
        let q = f(&runs[index(mode, other, li)].measures) / f(&runs[index(mode, 2, li)].measures);
        r = (r.0.min(q), r.1.max(q));
    }
    r
}

/// Whether every run of a mode has a zero measure (φ ≡ 0 when started at rest).
fn all_zero(runs: &[Run], mode: usize, f: fn(&Measures) -> f64) -> bool {
    (0..3).all(|si| (0..LAWS.len()).all(|li| f(&runs[index(mode, si, li)].measures) == 0.0))
}

/// "Less" claims: the intermediate scheme's measure is `factor` times below both others.
fn less_cell(runs: &[Run], mode: usize, f: fn(&Measures) -> f64, factor: f64, weak: &str) -> Cell {
    if all_zero(runs, mode, f) {
        return Cell {
            holds: None,
            text: "n/a (≡ 0)".into(),
        };
    }
    let c = ratio_range(runs, mode, 0, f);
    let k = ratio_range(runs, mode, 1, f);
    let (holds, word) = if c.0 >= factor && k.0 >= factor {
        (true, "holds")
    } else if c.0 > 1.0 && k.0 > 1.0 {
        (false, weak)
    } else {
        (false, "fails")
    };
    Cell {
        holds: Some(holds),
        text: format!(
            "conv./int. {}–{}, crawl./int. {}–{}: {word}",
            sig(c.0, 3),
            sig(c.1, 3),
            sig(k.0, 3),
            sig(k.1, 3)
        ),
    }
}

/// "Same order of magnitude": the three schemes within a factor 10 for every law.
fn same_order_cell(runs: &[Run], mode: usize, f: fn(&Measures) -> f64) -> Cell {
    if all_zero(runs, mode, f) {
        return Cell {
            holds: None,
            text: "n/a (≡ 0)".into(),
        };
    }
    let mut spread: f64 = 1.0;
    for li in 0..LAWS.len() {
        let v: Vec<f64> = (0..3)
            .map(|si| f(&runs[index(mode, si, li)].measures))
            .collect();
        let hi = v.iter().copied().fold(f64::MIN, f64::max);
        let lo = v.iter().copied().fold(f64::MAX, f64::min);
        spread = spread.max(hi / lo);
    }
    let holds = spread < 10.0;
    Cell {
        holds: Some(holds),
        text: format!(
            "largest/smallest ≤ {}: {}",
            sig(spread, 3),
            if holds { "holds" } else { "fails" }
        ),
    }
}

/// The verdict over the starts: holds, fails, or depends on the state.
fn overall(cells: &[Cell]) -> &'static str {
    let judged: Vec<bool> = cells.iter().filter_map(|c| c.holds).collect();
    if judged.is_empty() {
        "n/a"
    } else if judged.iter().all(|&h| h) {
        "**holds**"
    } else if judged.iter().all(|&h| !h) {
        "**fails**"
    } else {
        "**depends on the state**"
    }
}

/// One claim's table: a row per measure, a column per start, and the verdict.
fn claim_table(
    md: &mut String,
    runs: &[&[Run]],
    starts: &[&str],
    measures: &[Measure],
    cell: Judge<'_>,
) -> Result<()> {
    write!(md, "| measure |")?;
    for s in starts {
        write!(md, " {s} |")?;
    }
    writeln!(md, " verdict |")?;
    writeln!(md, "|---|{}---|", "---|".repeat(starts.len()))?;
    for (name, f) in measures {
        let cells: Vec<Cell> = runs.iter().map(|r| cell(r, *f)).collect();
        write!(md, "| {name} |")?;
        for c in &cells {
            write!(md, " {} |", c.text)?;
        }
        writeln!(md, " {} |", overall(&cells))?;
    }
    writeln!(md)?;
    Ok(())
}

/// The three claims judged from the given runs (`runs[start][case]`), one column per start.
pub fn section(md: &mut String, runs: &[&[Run]], starts: &[usize], label: &str) -> Result<()> {
    writeln!(md, "### Verdicts on the claims of section 5 ({label})\n")?;
    writeln!(
        md,
        "Ratios are measure(other scheme)/measure(intermediate), min–max over the four laws \
         (conv. conventional, crawl. crawler, int. intermediate). \"A few times less\" is taken \
         to need every ratio ≥ 2, \"considerably less\" every ratio ≥ 1.5, and \"the same order \
         of magnitude\" the three schemes within a factor 10 for each law. A claim **holds** \
         or **fails** when it does so from every start, and **depends on the state** otherwise; \
         started at rest, φ ≡ 0, so the out-of-plane claims cannot be judged there (n/a).\n"
    )?;
    let names: Vec<&str> = starts.iter().map(|&i| STARTS[i].key).collect();
    writeln!(
        md,
        "1. *In deployment, the amplitude of the oscillations in the orbital plane of a system \
         with the intermediate scheme is a few times less than for a system with the \
         conventional and crawler schemes.*\n"
    )?;
    claim_table(md, runs, &names, &THETA, &|r, f| {
        less_cell(r, 0, f, 2.0, "smaller, not a few times")
    })?;
    writeln!(
        md,
        "2. *The amplitude of the oscillations out of the orbital plane (deployment) is of the \
         same order of magnitude for all three schemes.*\n"
    )?;
    claim_table(md, runs, &names, &PHI, &|r, f| same_order_cell(r, 0, f))?;
    writeln!(
        md,
        "3. *In retrieval, the amplitudes of the final oscillations both in the orbital plane \
         and out of it are considerably less for the intermediate scheme than for the other \
         two.*\n"
    )?;
    let both: Vec<Measure> = THETA.iter().chain(PHI.iter()).copied().collect();
    claim_table(md, runs, &names, &both, &|r, f| {
        less_cell(r, 1, f, 1.5, "smaller, not considerably")
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(h: Option<bool>) -> Cell {
        Cell {
            holds: h,
            text: String::new(),
        }
    }

    /// The verdict over starts distinguishes all four outcomes and ignores n/a cells.
    #[test]
    fn overall_verdicts() {
        assert_eq!(overall(&[cell(Some(true)), cell(None)]), "**holds**");
        assert_eq!(
            overall(&[cell(Some(false)), cell(Some(false))]),
            "**fails**"
        );
        assert_eq!(
            overall(&[cell(Some(true)), cell(Some(false))]),
            "**depends on the state**"
        );
        assert_eq!(overall(&[cell(None)]), "n/a");
    }
}
