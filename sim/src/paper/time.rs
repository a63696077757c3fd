//! The report's time-domain section: the six-coordinate system with prescribed S(t),
//! L(t) against (1.8), reusing the (1.8) runs of the default start, and the control
//! forces Q_S, Q_L along it.

use super::Out;
use super::fmt::{push_decimals, push_sig, sig};
use super::study::{DEFAULT_START, ORBITS, STARTS, Study, Tolerances, atol};
use crate::cases::{LawName, MODES, Mode, SchemeName};
use crate::plot::{Panel, Series, render};
use crate::timedomain::{self, ALTITUDE, Comparison, Orbit};
use anyhow::{Context, Result};
use std::f64::consts::PI;
use std::fmt::Write as _;

/// What the time-domain numbers mean, in the report after the table.
const ORBIT_EPS_NOTE: &str = "Reading the table: the mass centre starts on the point-mass \
    circular orbit, but the tether's gravity-gradient force on it (1.4) is up to 3ε of the \
    central force, so R oscillates on an epicycle, mostly below R0, with |R − R0| up to about 6ε·R0 \
    (≈ 1.2 km), and the mean motion is larger than ω: ν runs ahead of ωt by up to ~10⁻² rad in 20 orbits. \
    θ and φ are angles from the local vertical, which follows ν, so at equal time they agree \
    with (1.8) far better than the ν drift (10⁻⁵–10⁻⁴ rad in deployment). In retrieval the \
    libration amplitudes grow as p̃ shrinks (to about 1 rad in φ in the conventional \
    scheme), and the differences grow with them, to 1–2 % of the amplitude; the test \
    `time_domain_agrees_with_1_8_within_the_mass_ratio_bound` asserts Δθ, Δφ ≤ 18 ε ν_f \
    max(|θ|, |φ|), 2ε ≤ max|R − R0|/R0 ≤ 8ε and |ν − ωt| ≤ 12 ε ν_f. Q_S is the tension \
    that holds the sub-satellite, ≈ −3ω²S·mμ1μ2 (−27 N at 10 km, −270 N at 100 km), with a \
    small part for accelerating it; Q_L is the force on the tether at the station, tens of \
    newtons at most.";

/// The law of the time-domain runs: each costs about five (1.8) runs, so the study is
/// made for one law, for every scheme and mode.
pub const PLOT_LAW: LawName = LawName::Hyp;
/// Samples per time-domain run, evenly spaced in t (about 25 per libration period).
pub const SAMPLES: usize = 1001;

/// The description of the study, before its table.
fn intro(md: &mut String, orbit: &Orbit, tol: &Tolerances) -> Result<()> {
    let x0 = STARTS[DEFAULT_START].x0;
    let t_f = 2.0 * PI * ORBITS / orbit.omega;
    writeln!(
        md,
        "## (h) Beyond the paper: the time-domain six-coordinate system\n"
    )?;
    writeln!(
        md,
        "`orbit_libration` (Lagrange's equations (1.5) for R, ν, θ, φ in time, with Q_R = Q_ν = \
         Q_θ = Q_φ = 0) is integrated with S(t), L(t) prescribed, and compared with (1.8) \
         (e = 0, Q̃ = 0), the satellite approximation, over the same run (the run of (e) from \
         the default start), for the hyperbolic law in every scheme and mode. \
         **Orbit:** circular at {alt} km above Earth's equatorial radius, f = {f:e} m³/s², \
         R0 = {r0} km, h = √(f R0) = {h} m²/s, ω = h/R0² = {w} rad/s, \
         period 2π/ω = {period} s; 20 orbits last t_f = {tf} s ({hours} h). \
         **S(t), L(t):** the ν-profiles of (e) on the unperturbed orbit ν = ωt: S(t) = S(ωt), \
         Ṡ = ω S′(ωt), S̈ = ω² S″(ωt), the same for L. \
         **Initial state:** R = R0, Ṙ = 0, ν = 0, ν̇ = ω, θ = {th}, θ̇ = ω θ′ = {dth}, \
         φ = {ph} rad, φ̇ = ω φ′ = {dph}, as in (e). \
         **Integration:** DOP853 in τ = ωt on the state (R/R0, Ṙ/(R0ω), ν, ν̇/ω, θ, θ̇/ω, φ, φ̇/ω), \
         rtol {rtol:e}, atol {atol:e} for the conventional retrieval, whose libration grows \
         largest, and rtol {rtol_d:e}, atol {atol_d:e} for the other cases, the tolerances \
         of the (1.8) runs they are compared with; q̈ = M⁻¹F by a Cholesky factorisation of the \
         mass matrix. \
         **Compared** at {SAMPLES} times evenly spaced in [0, t_f]: Δθ = θ(t) − θ_(1.8)(ωt) \
         (equal time) and θ(t) − θ_(1.8)(ν(t)) (equal true anomaly), the same for φ; \
         the orbit's perturbation (R − R0)/R0 and the drift ν − ωt. \
         ε = max S²A/R0² is the ratio of the tether's moment of inertia about G to the \
         orbit's, m S²A/(m R0²): the size of every term (1.8) leaves out. \
         **Controls:** Q_S, Q_L of `controls` (the S and L equations of (1.5) solved for the \
         forces that the prescribed motion needs) along the trajectory, in newtons with \
         m = 5000 kg, m2 = 850 kg, ρ = 7.5·10⁻⁴ kg/m. In the conventional scheme S and L are \
         one coordinate, and the force on it is Q_S + Q_L; in the crawler scheme Q_L holds \
         the deployed length fixed.\n",
        alt = ALTITUDE / 1e3,
        f = orbit.f,
        r0 = sig(orbit.r0 / 1e3, 7),
        h = sig(orbit.h, 7),
        w = sig(orbit.omega, 7),
        period = sig(orbit.period(), 5),
        tf = sig(t_f, 6),
        hours = sig(t_f / 3600.0, 4),
        rtol = tol.time,
        atol = atol(tol.time),
        rtol_d = tol.time_calm,
        atol_d = atol(tol.time_calm),
        th = x0.theta,
        dth = x0.dtheta,
        ph = x0.phi,
        dph = x0.dphi,
    )?;
    Ok(())
}

/// The header of the time-domain table.
const HEADER: &str = "| mode | scheme | law | ε | max\\|Δθ\\| (t) | max\\|Δφ\\| (t) | max\\|Δθ\\| (ν) | \
    max\\|Δφ\\| (ν) | max\\|R − R0\\|/R0 | max\\|ν − ωt\\| | Q_S (N) | Q_L (N) |\n\
    |---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|";

/// (h) The six-coordinate system in time with prescribed S(t), L(t), against (1.8),
/// and the control forces Q_S, Q_L along it.
pub fn section(md: &mut String, out: &mut Out, study: &Study) -> Result<()> {
    let orbit = Orbit::leo_400km();
    intro(md, &orbit, &study.tol)?;
    writeln!(md, "{HEADER}")?;
    let x0 = STARTS[DEFAULT_START].x0;
    let mut worst = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut plotted: Vec<(Mode, SchemeName, Comparison)> = Vec::new();
    for (i, case) in study
        .cases
        .iter()
        .enumerate()
        .filter(|(_, c)| c.law == PLOT_LAW)
    {
        let sat = study.dense(DEFAULT_START, i).with_context(|| {
            format!("the study kept no dense (1.8) solution for {}", case.name())
        })?;
        let rtol = study.tol.time_for(case);
        let c = timedomain::compare(case, orbit, x0, (rtol, atol(rtol)), SAMPLES, &sat)?;
        out.say(format_args!(
            "time domain {}: max|Δθ| {:.2e}, max|Δφ| {:.2e}, |R−R0|/R0 ≤ {:.2e}, \
             |ν−ωt| ≤ {:.2e}, Q_S ∈ [{:.4}, {:.4}] N, Q_L ∈ [{:.4}, {:.4}] N, {} RHS calls",
            case.name(),
            c.max_dtheta,
            c.max_dphi,
            c.max_r_rel,
            c.max_nu_drift,
            c.q_s.0,
            c.q_s.1,
            c.q_l.0,
            c.q_l.1,
            c.rhs_evals
        ));
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} … {} | {} … {} |",
            case.mode.label(),
            case.scheme.label(),
            case.law.label(),
            sig(c.eps_max, 4),
            sig(c.max_dtheta, 3),
            sig(c.max_dphi, 3),
            sig(c.max_dtheta_same_nu, 3),
            sig(c.max_dphi_same_nu, 3),
            sig(c.max_r_rel, 4),
            sig(c.max_nu_drift, 4),
            sig(c.q_s.0, 4),
            sig(c.q_s.1, 4),
            sig(c.q_l.0, 4),
            sig(c.q_l.1, 4)
        )?;
        worst = (
            worst.0.max(c.max_dtheta),
            worst.1.max(c.max_dphi),
            worst.2.max(c.max_r_rel),
            worst.3.max(c.max_nu_drift),
        );
        if case.law == PLOT_LAW {
            let name = format!(
                "timedomain_{}_{}_{}.csv",
                case.mode.label(),
                case.scheme.label(),
                case.law.label()
            );
            out.add(&name, csv(&c));
            plotted.push((case.mode, case.scheme, c));
        }
    }
    writeln!(
        md,
        "\nOver the six cases: max|Δθ| = {}, max|Δφ| = {} rad, max|R − R0|/R0 = {} ({} m), \
         max|ν − ωt| = {} rad.\n",
        sig(worst.0, 3),
        sig(worst.1, 3),
        sig(worst.2, 4),
        sig(worst.2 * orbit.r0, 4),
        sig(worst.3, 4)
    )?;
    writeln!(md, "{ORBIT_EPS_NOTE}\n")?;
    plots(md, out, &plotted)
}

/// The difference and control-force plots of the plotted law, one pair per mode.
fn plots(md: &mut String, out: &mut Out, plotted: &[(Mode, SchemeName, Comparison)]) -> Result<()> {
    let law = PLOT_LAW.label();
    for mode in MODES {
        let runs: Vec<&(Mode, SchemeName, Comparison)> =
            plotted.iter().filter(|(m, _, _)| *m == mode).collect();
        let series = |pick: &dyn Fn(&timedomain::Row) -> f64| -> Vec<Series> {
            runs.iter()
                .map(|(_, scheme, c)| Series {
                    label: scheme.label().into(),
                    points: c.rows.iter().map(|r| (r.n, pick(r))).collect(),
                })
                .collect()
        };
        let panel = |title: &str, y: &str, pick: &dyn Fn(&timedomain::Row) -> f64| Panel {
            title: format!("{title}, {} {law}", mode.label()),
            x_label: "N (orbits)".into(),
            y_label: y.into(),
            series: series(pick),
        };
        let diff = [
            panel("θ − θ(1.8)", "Δθ (rad)", &|r| r.theta - r.theta_18),
            panel("φ − φ(1.8)", "Δφ (rad)", &|r| r.phi - r.phi_18),
            panel("(R − R0)/R0", "(R − R_0)/R_0", &|r| r.r_rel),
            panel("ν − ωt", "ν − ωt (rad)", &|r| r.nu_drift),
        ];
        let forces = [
            panel("Q_S", "Q_S (N)", &|r| r.q_s),
            panel("Q_L", "Q_L (N)", &|r| r.q_l),
        ];
        let d = format!("timedomain_diff_{}_{law}.svg", mode.label());
        let q = format!("timedomain_controls_{}_{law}.svg", mode.label());
        out.add(&d, render(&diff, 900, 320)?);
        out.add(&q, render(&forces, 900, 360)?);
        writeln!(md, "![{d}]({d})\n\n![{q}]({q})\n")?;
    }
    writeln!(
        md,
        "Data of the plotted law ({law}): `timedomain_<mode>_<scheme>_{law}.csv` \
         (N, t, (R − R0)/R0, ν − ωt, θ, φ, θ and φ of (1.8) at ν = ωt, their differences, \
         Q_S, Q_L), every integrated column to a fixed number of decimals: the angles to \
         10⁻⁷ rad, (R − R0)/R0 to 10⁻⁹, ν − ωt to 10⁻⁸ rad, Q_S to 10⁻⁴ N, Q_L to 10⁻⁵ N.\n"
    )?;
    Ok(())
}

/// The CSV of a comparison: one row per sample. N and t, which no integration
/// computes, are printed to significant digits; every integrated column to a fixed
/// number of decimals, the same absolute quantum in every row, since these columns pass
/// through zero, where significant digits would print integration error: the angles
/// and their differences to 10⁻⁷ rad (the resolution at which the table prints the
/// smallest max|Δθ|, and ten times the error of both integrations at their tolerances),
/// (R − R0)/R0 to 10⁻⁹, ν − ωt to 10⁻⁸ rad, Q_S to 10⁻⁴ N and Q_L to 10⁻⁵ N.
pub fn csv(c: &Comparison) -> String {
    // About 110 bytes a row.
    let mut out = String::with_capacity(128 * (c.rows.len() + 1));
    out.push_str("N,t_s,R_rel,nu_drift,theta,phi,theta_1_8,phi_1_8,dtheta,dphi,Q_S_N,Q_L_N\n");
    for r in &c.rows {
        push_sig(&mut out, r.n, 6);
        out.push(',');
        push_sig(&mut out, r.t, 7);
        let cells = [
            (r.r_rel, 9),
            (r.nu_drift, 8),
            (r.theta, 7),
            (r.phi, 7),
            (r.theta_18, 7),
            (r.phi_18, 7),
            (r.theta - r.theta_18, 7),
            (r.phi - r.phi_18, 7),
            (r.q_s, 4),
            (r.q_l, 5),
        ];
        for (x, d) in cells {
            out.push(',');
            push_decimals(&mut out, x, d);
        }
        out.push('\n');
    }
    out
}
