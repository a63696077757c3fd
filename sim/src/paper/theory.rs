//! The report's sections on sections 3 and 4 of the paper: the two roots of (2.10) and
//! why p+ is kept (3.2)–(3.3), the constant-angle solution (4.3)–(4.4) against the
//! exponential-law runs, and the small-mass approximations (4.5)–(4.7) against the exact X.

use super::fmt::sig;
use super::study::{DEFAULT_START, STARTS, Study};
use crate::cases::{LawName, MODES, Mode, SCHEMES, SchemeName, table_scheme};
use anyhow::Result;
use std::fmt::Write as _;
use tethys_model::deploy::{Params, Scheme, constant_angle_p_tilde_f, constant_angle_theta0};

/// Points of [0, ν_f] at which the signs of p′∓ are counted.
const ROOT_SAMPLES: usize = 401;

/// (c) Section 3: both roots p∓ of (2.10), their slopes (3.3), and the sign (3.1) needs.
pub fn roots(md: &mut String, study: &Study) -> Result<()> {
    writeln!(
        md,
        "## (c) Section 3: the two roots of (2.10), and why p+ is kept\n"
    )?;
    writeln!(
        md,
        "(3.2) p∓ = (β ∓ √Δ)/(2α); (3.3) p′∓ = β′/(2α) ∓ Δ′/(4α√Δ), β′ = 2Kμ2μ3⁰qq′, with Δ′ \
         in the general form 2ββ′ − 4α(γ′ − 2A0p̃p̃′) (equal to the paper's \
         −4K²μ2μ3⁰q²q′μ1 + 8μ2(1 − μ2)A0p̃p̃′, `profile::tests::root_derivatives_eq_3_3`). \
         (3.1) needs p′ > 0 in deployment and p′ < 0 in retrieval. The signs are counted at \
         {ROOT_SAMPLES} points of [0, ν_f] for every law; the roots are shown for the \
         exponential law.\n"
    )?;
    writeln!(
        md,
        "| mode | scheme | p− at 0 | p+ at 0 | p− at ν_f | p+ at ν_f | p′− with the sign of (3.1) | \
         p′+ with the sign of (3.1) | p− > 0 (2.12) |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|"
    )?;
    for mode in MODES {
        for scheme in [SchemeName::Crawler, SchemeName::Intermediate] {
            let sign = if mode == Mode::Deployment { 1.0 } else { -1.0 };
            let (mut minus_ok, mut plus_ok, mut minus_positive, mut total) = (0, 0, 0, 0);
            for law in [LawName::Hyp, LawName::Exp, LawName::Lin, LawName::Sin] {
                let pr = &study.case(mode, scheme, law).profile;
                for i in 0..ROOT_SAMPLES {
                    let r = pr.roots(pr.nu_f() * i as f64 / (ROOT_SAMPLES - 1) as f64)?;
                    minus_ok += usize::from(sign * r.dp_minus > 0.0);
                    plus_ok += usize::from(sign * r.dp_plus > 0.0);
                    minus_positive += usize::from(r.p_minus > 0.0);
                    total += 1;
                }
            }
            let pr = &study.case(mode, scheme, LawName::Exp).profile;
            let (a, b) = (pr.roots(0.0)?, pr.roots(pr.nu_f())?);
            writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {minus_ok} of {total} | {plus_ok} of {total} | \
                 {minus_positive} of {total} |",
                mode.label(),
                scheme.label(),
                sig(a.p_minus, 4),
                sig(a.p_plus, 4),
                sig(b.p_minus, 4),
                sig(b.p_plus, 4)
            )?;
        }
    }
    writeln!(
        md,
        "\np+ starts at p = 1 and ends at p_f, the table's end states, and moves the way (3.1) \
         needs at every point; p− moves the other way at every point, as (3.3) shows from the \
         signs of β′ and Δ′ (S+/L−: q′ < 0, Δ′ > 0 ⇒ p′− < 0; S−/L+ reversed; crawler β′ = 0), \
         and it does not pass through the end states either. Only p+ remains. For the \
         table's cases p− is moreover negative, which (2.12) excludes on its own.\n"
    )?;
    Ok(())
}

/// (d) (4.3)–(4.4): the constant angle θ0 against the mean θ of the exponential-law runs,
/// for which G̃ = ln p̃_f/ν_f is constant.
pub fn constant_angle(md: &mut String, study: &Study) -> Result<()> {
    writeln!(
        md,
        "## (d) Section 4: the constant angle (4.3)–(4.4) and the small-mass X (4.5)–(4.7)\n"
    )?;
    writeln!(
        md,
        "The exponential law has a constant G̃ = ln p̃_f/ν_f, so (1.8) has the particular \
         solution θ ≡ θ0 with sin 2θ0 = −(4/3)G̃ (4.3), and ln p̃_f = −(3/4)ν_f sin 2θ0 (4.4) \
         gives p̃_f back. Every other solution librates about it: the mean θ of the \
         exponential-law runs, over the whole run and over the final orbit, is compared \
         with θ0 (the linear offset of (2.3) is −(2/3)G̃).\n"
    )?;
    write!(
        md,
        "| mode | scheme | p̃_f | G̃ | θ0 (4.3) | p̃_f by (4.4) | −(2/3)G̃ |"
    )?;
    for s in &STARTS {
        write!(md, " mean θ, {} |", s.key)?;
    }
    writeln!(md, " mean θ final orbit, {} |", STARTS[DEFAULT_START].key)?;
    writeln!(md, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")?;
    for (mi, mode) in MODES.iter().enumerate() {
        for (si, scheme) in SCHEMES.iter().enumerate() {
            let case = study.case(*mode, *scheme, LawName::Exp);
            let law = case.profile.law();
            let (pf, nu_f) = (law.p_tilde_f(), law.nu_f());
            let g = law.g0();
            let theta0 = constant_angle_theta0(pf, nu_f)?;
            let back = constant_angle_p_tilde_f((2.0 * theta0).sin(), nu_f);
            write!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} |",
                mode.label(),
                scheme.label(),
                sig(pf, 4),
                sig(g, 4),
                sig(theta0, 4),
                sig(back, 4),
                sig(-2.0 / 3.0 * g, 4)
            )?;
            let i = super::study::index(mi, si, 1);
            for runs in &study.circular {
                write!(md, " {} |", sig(runs[i].measures.theta_mean, 4))?;
            }
            writeln!(
                md,
                " {} |",
                sig(
                    study.circular[DEFAULT_START][i].measures.theta_mean_final,
                    4
                )
            )?;
        }
    }
    let smallest: Vec<bool> = (0..MODES.len())
        .map(|mi| {
            let t = |si: usize| {
                let law = study.cases[super::study::index(mi, si, 1)].profile.law();
                constant_angle_theta0(law.p_tilde_f(), law.nu_f()).map_or(f64::NAN, f64::abs)
            };
            t(2) < t(0) && t(2) < t(1)
        })
        .collect();
    writeln!(
        md,
        "\nSection 4 concludes from (4.3) that the deviation θ0 is reduced by a smaller X in \
         deployment and a larger X in retrieval, so by the intermediate scheme: |θ0| is \
         smallest for the intermediate scheme in deployment: {}; in retrieval: {}.\n",
        if smallest[0] { "yes" } else { "**no**" },
        if smallest[1] { "yes" } else { "**no**" }
    )?;
    Ok(())
}

/// The schemes (4.5)–(4.7) are about, with their names in the table.
fn approx_schemes() -> [(Mode, SchemeName, &'static str); 6] {
    [
        (
            Mode::Deployment,
            SchemeName::Conventional,
            "conventional (not in the paper)",
        ),
        (Mode::Deployment, SchemeName::Crawler, "crawler, X_S"),
        (
            Mode::Deployment,
            SchemeName::Intermediate,
            "intermediate, X_LS",
        ),
        (
            Mode::Retrieval,
            SchemeName::Conventional,
            "conventional (not in the paper)",
        ),
        (Mode::Retrieval, SchemeName::Crawler, "crawler, X_S"),
        (
            Mode::Retrieval,
            SchemeName::Intermediate,
            "intermediate, X_LS",
        ),
    ]
}

/// The small-mass approximations (4.5)–(4.7) against the exact X for the table's cases.
pub fn small_mass(md: &mut String) -> Result<()> {
    let params = Params::paper();
    writeln!(
        md,
        "(4.5) and (4.6) approximate X² = A_f/A0 and X² − 1 (see docs/errata.md), so they are \
         compared with the exact X² and their square roots with the exact X, for the paper's \
         masses (μ2 = 0.17, far from μ2 ≪ 1) and for a station 1000 times heavier.\n"
    )?;
    writeln!(
        md,
        "| mode | scheme | X exact | X² exact | (4.5) | (4.5)/X² − 1 | √(4.5)/X − 1 | (4.6) | X² − 1 | \
         (4.5)/X² − 1, heavy station |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"
    )?;
    let heavy = Params::new(1000.0 * params.m(), params.m2(), params.rho())?;
    for (mode, scheme, name) in approx_schemes() {
        let s = table_scheme(scheme, mode);
        let x = s.x_exact(&params)?;
        let a = s.x_squared_approx(&params)?;
        let h = s.x_squared_approx(&heavy)? / s.x_exact(&heavy)?.powi(2) - 1.0;
        writeln!(
            md,
            "| {} | {name} | {} | {} | {} | {} | {} | {} | {} | {} |",
            mode.label(),
            sig(x, 4),
            sig(x * x, 4),
            sig(a, 4),
            sig(a / (x * x) - 1.0, 3),
            sig(a.sqrt() / x - 1.0, 3),
            sig(s.x_squared_minus_one_approx(&params)?, 4),
            sig(x * x - 1.0, 4),
            sig(h, 3)
        )?;
    }
    writeln!(md)?;
    comparison_4_7(md, &params)
}

/// (4.7): X_LS² − X_S² by the approximation and exactly, with a, b, a1, b1.
fn comparison_4_7(md: &mut String, params: &Params) -> Result<()> {
    writeln!(
        md,
        "(4.7) compares the intermediate scheme with the crawler scheme, X_LS² − X_S² ≈ \
         (1 + a)/(1 + b) − (1 + a1)/(1 + b1); the paper's premises are a = a1, b > b1 in \
         deployment and b = b1, a > a1 in retrieval.\n"
    )?;
    writeln!(
        md,
        "| mode | a | b | a1 | b1 | (4.7) | exact X_LS² − X_S² | sign as the paper says |\n\
         |---|---:|---:|---:|---:|---:|---:|:---:|"
    )?;
    for mode in MODES {
        let crawl: Scheme = table_scheme(SchemeName::Crawler, mode);
        let inter: Scheme = table_scheme(SchemeName::Intermediate, mode);
        let (a, b) = inter.approx_ab(params)?;
        let (a1, b1) = crawl.approx_ab(params)?;
        let approx = (1.0 + a) / (1.0 + b) - (1.0 + a1) / (1.0 + b1);
        let exact = inter.x_exact(params)?.powi(2) - crawl.x_exact(params)?.powi(2);
        // The paper: X_LS < X_S in deployment, X_LS > X_S in retrieval.
        let want = if mode == Mode::Deployment { -1.0 } else { 1.0 };
        let ok = approx.signum() == want && exact.signum() == want;
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            mode.label(),
            sig(a, 4),
            sig(b, 4),
            sig(a1, 4),
            sig(b1, 4),
            sig(approx, 4),
            sig(exact, 4),
            if ok { "yes" } else { "**no**" }
        )?;
    }
    writeln!(md)?;
    Ok(())
}
