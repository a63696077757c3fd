//! The report's sections on section 5 of the paper: Fig. 2, the 20-orbit runs of (1.8)
//! with their verdicts, the analytic solution (2.3), and the elliptic-orbit repeat.

use super::fmt::sig;
use super::study::{
    DEFAULT_START, E_ELLIPTIC, ORBITS, Run, SAMPLES, STARTS, Study, atol, index, orbits,
};
use super::{AGREEMENT_TARGET, Out, verdicts};
use crate::analytic::{self, Forcing};
use crate::cases::{LAWS, LawName, MODES, Mode, SCHEMES, SchemeName};
use crate::plot::{Panel, Series, render};
use anyhow::Result;
use std::fmt::Write as _;

/// Samples of Fig. 2 and its CSV.
const FIG2_SAMPLES: usize = 401;

/// (b) Fig. 2: L(N) and S(N) for the four laws in retrieval S−/L+.
pub fn fig2(md: &mut String, out: &mut Out, study: &Study) -> Result<()> {
    let order = [LawName::Sin, LawName::Lin, LawName::Exp, LawName::Hyp];
    let cases: Vec<_> = order
        .iter()
        .map(|&l| study.case(Mode::Retrieval, SchemeName::Intermediate, l))
        .collect();
    let nu_f = cases[0].nu_f();
    let mut csv = String::from("N,L_km,S_sin_km,S_lin_km,S_exp_km,S_hyp_km\n");
    let mut series: Vec<Series> = std::iter::once("L".to_string())
        .chain(order.iter().map(|l| format!("S_{}", l.label())))
        .map(|label| Series {
            label,
            points: Vec::with_capacity(FIG2_SAMPLES),
        })
        .collect();
    // The paper's ordering "from top to bottom S_sin, S_lin, S_exp, S_hyp" is checked
    // at every interior sample, so that a crossing anywhere is reported.
    let mut ordered = true;
    for i in 0..FIG2_SAMPLES {
        let nu = nu_f * i as f64 / (FIG2_SAMPLES - 1) as f64;
        let n = orbits(nu);
        let states: Vec<_> = cases
            .iter()
            .map(|c| c.profile.state(nu))
            .collect::<std::result::Result<_, _>>()?;
        let l = states[0].l / 1e3;
        write!(csv, "{},{}", sig(n, 4), sig(l, 6))?;
        series[0].points.push((n, l));
        for (j, s) in states.iter().enumerate() {
            write!(csv, ",{}", sig(s.s / 1e3, 6))?;
            series[j + 1].points.push((n, s.s / 1e3));
        }
        csv.push('\n');
        if i > 0 && i + 1 < FIG2_SAMPLES {
            ordered &= states.windows(2).all(|w| w[0].s > w[1].s) && l > states[0].s / 1e3;
        }
    }
    let panel = Panel {
        title: "Fig. 2: retrieval S−/L+ (L0 = 100 km → 150 km, S0 = 100 km → 10 km)".into(),
        x_label: "N (orbits)".into(),
        y_label: "S, L (km)".into(),
        series,
    };
    out.add("fig2.svg", render(&[panel], 820, 500)?);
    out.add("fig2.csv", csv);
    if !ordered {
        out.mismatch("Fig. 2: the curves are not ordered L > S_sin > S_lin > S_exp > S_hyp".into());
    }
    writeln!(md, "## (b) Fig. 2\n\n![Fig. 2](fig2.svg)\n")?;
    writeln!(
        md,
        "Data: `fig2.csv`. ν_f = {} (20 orbits); p̃_f = {}; δ: {}.\n",
        sig(nu_f, 6),
        sig(cases[0].profile.law().p_tilde_f(), 6),
        cases
            .iter()
            .map(|c| format!("{} {}", c.law.label(), sig(c.delta(), 4)))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    writeln!(
        md,
        "The paper's ordering (L on top, then S_sin, S_lin, S_exp, S_hyp from top to bottom) \
         {} at every interior sample.\n",
        if ordered {
            "holds"
        } else {
            "does **not** hold"
        }
    )?;
    Ok(())
}

/// The header of a runs table.
const RUNS_HEADER: &str = "| mode | scheme | law | δ | max\\|θ\\| run | max\\|θ\\| final orbit | \
    θ half-range final | max\\|φ\\| after orbit 1 | max\\|φ\\| final orbit | φ half-range final |\n\
    |---|---|---|---:|---:|---:|---:|---:|---:|---:|";

/// One table of the measures of 24 runs.
fn runs_table(md: &mut String, study: &Study, runs: &[Run]) -> Result<()> {
    writeln!(md, "{RUNS_HEADER}")?;
    for (mi, mode) in MODES.iter().enumerate() {
        for (si, scheme) in SCHEMES.iter().enumerate() {
            for (li, law) in LAWS.iter().enumerate() {
                let i = index(mi, si, li);
                let m = &runs[i].measures;
                writeln!(
                    md,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    mode.label(),
                    scheme.label(),
                    law.label(),
                    sig(study.cases[i].delta(), 3),
                    sig(m.theta_run, 4),
                    sig(m.theta_final, 4),
                    sig(m.theta_half, 4),
                    sig(m.phi_after, 4),
                    sig(m.phi_final, 4),
                    sig(m.phi_half, 4)
                )?;
            }
        }
    }
    writeln!(md)?;
    Ok(())
}

/// The θ(N), φ(N) plots of one eccentricity's runs, one file per mode and scheme.
fn plots(md: &mut String, out: &mut Out, runs: &[Run], e: f64) -> Result<()> {
    for (mi, mode) in MODES.iter().enumerate() {
        for (si, scheme) in SCHEMES.iter().enumerate() {
            let curve = |li: usize, c: usize| Series {
                label: LAWS[li].label().into(),
                points: runs[index(mi, si, li)]
                    .samples
                    .iter()
                    .map(|(nu, x)| (orbits(*nu), x[c]))
                    .collect(),
            };
            let panel = |sym: &str, c: usize| Panel {
                title: format!("{sym}(N), {} {}, e = {e}", scheme.label(), mode.label()),
                x_label: "N (orbits)".into(),
                y_label: format!("{sym} (rad)"),
                series: (0..LAWS.len()).map(|li| curve(li, c)).collect(),
            };
            let name = format!("theta_phi_{}_{}_e{e}.svg", mode.label(), scheme.label());
            out.add(&name, render(&[panel("θ", 0), panel("φ", 2)], 900, 360)?);
            writeln!(md, "![{name}]({name})\n")?;
        }
    }
    Ok(())
}

/// (e) The 20-orbit comparison from every start, the plots of the default start, and
/// the verdicts judged from all starts.
pub fn runs(md: &mut String, out: &mut Out, study: &Study) -> Result<()> {
    writeln!(md, "## (e) The 20-orbit comparison\n")?;
    writeln!(
        md,
        "(1.8) with e = 0, Q̃ = 0, DOP853 rtol {:e}, atol {:e} for the conventional \
         retrieval (which tumbles from the perturbed start), rtol {:e}, atol {:e} for the \
         other cases of the {} law (which (h) compares with, at the tolerance of its own \
         runs), rtol {:e}, atol {:e} for the other cases, whose printed numbers \
         that looser tolerance leaves as they are; from three initial states \
         (θ′ = φ′ = 0 in each): {}. The tether at rest on the local vertical stays in the \
         orbital plane (φ ≡ 0 is invariant), so the out-of-plane claims are judged from the \
         other two. max|·| is the largest deviation from the local vertical; the half-range \
         (max − min)/2 over the final orbit is the oscillation about the quasi-static offset \
         −(2/3)G̃. max|φ| over the whole run would be φ0 in every case where the libration \
         decays, so the maximum after the first orbit is given instead. Each extreme is \
         refined on the dense output from {SAMPLES} samples.\n",
        study.tol.circular,
        atol(study.tol.circular),
        study.tol.time_calm,
        atol(study.tol.time_calm),
        super::time::PLOT_LAW.label(),
        study.tol.circular_calm,
        atol(study.tol.circular_calm),
        STARTS
            .iter()
            .map(|s| format!("{} ({})", s.key, s.label))
            .collect::<Vec<_>>()
            .join("; ")
    )?;
    for (i, start) in STARTS.iter().enumerate() {
        writeln!(md, "### From the {} start: {}\n", start.key, start.label)?;
        runs_table(md, study, &study.circular[i])?;
        for (c, run) in study.cases.iter().zip(&study.circular[i]) {
            out.say(format_args!(
                "run {} {}: max|θ| {:.3e} final {:.3e}, max|φ| after orbit 1 {:.3e} final {:.3e}, {} RHS calls",
                start.key,
                c.name(),
                run.measures.theta_run,
                run.measures.theta_final,
                run.measures.phi_after,
                run.measures.phi_final,
                run.rhs_evals
            ));
        }
    }
    writeln!(md, "### θ(N), φ(N) from the default start\n")?;
    plots(md, out, &study.circular[DEFAULT_START], 0.0)?;
    let runs: Vec<&[Run]> = study.circular.iter().map(Vec::as_slice).collect();
    verdicts::section(
        md,
        &runs,
        &[0, 1, 2],
        "circular orbit, e = 0, all three starts",
    )
}

/// The forcings of the (2.3) check.
pub const FORCINGS: [Forcing; 3] = [
    Forcing::Free,
    Forcing::Constant {
        theta: 1e-3,
        phi: -5e-4,
    },
    Forcing::Periodic {
        theta: 1e-3,
        phi: -5e-4,
        omega: 1.0,
    },
];
/// Comparison points of the (2.3) check.
const ANALYTIC_SAMPLES: usize = 1001;

/// (f) (2.3) against the integrated (2.1) for every case and the three forcings.
pub fn analytic(md: &mut String, out: &mut Out, study: &Study) -> Result<()> {
    writeln!(
        md,
        "## (f) The analytic solution (2.3) against the integrated (2.1)\n"
    )?;
    writeln!(
        md,
        "θ = −(2/3)G̃ + (1/p̃)[C sin(δ_θν + φ1) + (1/δ_θ)∫₀^ν sin δ_θ(ν − τ) Q̂_θ(τ) dτ], \
         φ = (1/p̃)[D sin(δ_φν + φ2) + (1/δ_φ)∫₀^ν sin δ_φ(ν − τ) Q̂_φ(τ) dτ], δ_θ = √(3 − δ), \
         δ_φ = √(4 − δ), Q̂ = p̃Q̃, with C, φ1, D, φ2 fitted to the default start. Three \
         forcings: none; constant, Q̃_θ = 10⁻³, Q̃_φ = −5·10⁻⁴, for which the convolution has \
         the closed form [p̃ − cos kν − (G̃0/k) sin kν]/(k² + δ) (k² + δ = 3 for θ, 4 for φ); \
         and once per orbit, Q̃_θ = 10⁻³ cos ν, Q̃_φ = −5·10⁻⁴ sin ν, for which the \
         convolution is evaluated as sin kν ∫cos kτ Q̂ dτ − cos kν ∫sin kτ Q̂ dτ, the running \
         integrals by three-point Gauss–Legendre quadrature on each of the {} grid \
         intervals. `tss::linear` is integrated for the three forcings side by side with \
         DOP853 at rtol {:e}, atol {:e} in retrieval, where φ grows to 1 rad, and at rtol \
         {:e}, atol {:e} in deployment, where the differences are smaller, and compared at \
         {ANALYTIC_SAMPLES} points over 20 \
         orbits. The differences are the integrator's error, printed to 2 digits.\n",
        ANALYTIC_SAMPLES - 1,
        study.tol.linear,
        atol(study.tol.linear),
        study.tol.linear_deployment,
        atol(study.tol.linear_deployment)
    )?;
    writeln!(
        md,
        "| mode | scheme | law | C | D | max Δθ, Δφ free | constant Q̃ | periodic Q̃ | ≤ 1e-8 |\n\
         |---|---|---|---:|---:|---:|---:|---:|:---:|"
    )?;
    let x0 = STARTS[DEFAULT_START].x0;
    let mut worst: f64 = 0.0;
    for (i, case) in study.cases.iter().enumerate() {
        let fit = analytic::Analytic::fit(case, x0, 0.0, 0.0)?;
        let rtol = study.tol.linear_for(case);
        let cmp = analytic::compare(case, x0, &FORCINGS, ANALYTIC_SAMPLES, (rtol, atol(rtol)))?;
        let m = cmp.agreements.iter().map(|g| g.max()).fold(0.0, f64::max);
        worst = worst.max(m);
        let ok = m <= AGREEMENT_TARGET;
        out.say(format_args!(
            "(2.3) vs (2.1) {}: max difference {m:.2e}, {} RHS calls",
            case.name(),
            cmp.rhs_evals
        ));
        if !ok {
            out.mismatch(format!(
                "(2.3) and the integrated (2.1) differ by {m:.2e} > {AGREEMENT_TARGET:e} for {}",
                case.name()
            ));
        }
        let g = &cmp.agreements;
        let pair = |j: usize| format!("{}, {}", sig(g[j].theta, 2), sig(g[j].phi, 2));
        let (mi, rest) = (i / 12, i % 12);
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            MODES[mi].label(),
            SCHEMES[rest / 4].label(),
            LAWS[rest % 4].label(),
            sig(fit.c, 4),
            sig(fit.d, 4),
            pair(0),
            pair(1),
            pair(2),
            if ok { "yes" } else { "**no**" }
        )?;
    }
    writeln!(
        md,
        "\nWorst difference over all 24 cases and the three forcings: {} (target ≤ \
         {AGREEMENT_TARGET:e}).\n",
        sig(worst, 2)
    )?;
    Ok(())
}

/// (g) The runs repeated on an elliptic orbit from the default start.
pub fn elliptic(md: &mut String, out: &mut Out, study: &Study) -> Result<()> {
    writeln!(
        md,
        "## (g) Beyond the paper: elliptic orbit, e = {E_ELLIPTIC}\n\n\
         (2.3) holds only for e = 0, so the elliptic check repeats the 20-orbit comparison \
         (e) with (1.8) at e = {E_ELLIPTIC}, from the default start. S(ν), L(ν) keep their \
         circular-orbit form, so by (1.7) G̃ = G̃_law + σ′/σ with σ = 1 + e cos ν. {ORBITS} \
         orbits of ν, DOP853 rtol {:e}, atol {:e} for the conventional retrieval, which \
         tumbles, and rtol {:e}, atol {:e} for the other cases: looser than (e): at them \
         every number of this section still agrees with an rtol-10⁻¹² run to within a fifth \
         of a unit in its last digit, as at the tolerance of every other section \
         (`sim/src/paper/margin.rs`).\n",
        study.tol.elliptic,
        atol(study.tol.elliptic),
        study.tol.elliptic_calm,
        atol(study.tol.elliptic_calm)
    )?;
    runs_table(md, study, &study.elliptic)?;
    plots(md, out, &study.elliptic, E_ELLIPTIC)?;
    verdicts::section(
        md,
        &[&study.elliptic],
        &[DEFAULT_START],
        "elliptic orbit, e = 0.1, the default start",
    )
}
