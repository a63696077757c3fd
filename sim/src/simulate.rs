//! Integration of the nonlinear libration equations (1.8) for one case, amplitudes and CSV output.

use crate::cases::Case;
use anyhow::{Result, anyhow, bail};
use std::f64::consts::PI;
use tethys_generated::dynamic::{self, Request, RunError};
use tethys_generated::emitted::tss::libration;
use tethys_generated::runtime::{Options, Solution};

/// The initial libration state (θ, θ′, φ, φ′) at ν = 0, in radians and radians per radian of ν.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialState {
    /// θ(0).
    pub theta: f64,
    /// θ′(0).
    pub dtheta: f64,
    /// φ(0).
    pub phi: f64,
    /// φ′(0).
    pub dphi: f64,
}

/// The default initial state: the tether on the local vertical in the orbital plane at
/// rest relative to the orbital frame (θ = θ′ = 0), with a 0.1 rad out-of-plane offset.
///
/// The paper does not state its initial state. θ = θ′ = 0 lets the deployment itself
/// excite the in-plane motion through the 2G̃ term, which is what the schemes are compared
/// on. The out-of-plane equation has no forcing, so φ ≡ 0 would stay 0 and hide any
/// difference; φ(0) = 0.1 rad is small enough for (2.1) to be a fair linearisation.
pub const DEFAULT_INITIAL: InitialState = InitialState {
    theta: 0.0,
    dtheta: 0.0,
    phi: 0.1,
    dphi: 0.0,
};

impl InitialState {
    /// The state vector in the order of the emitted systems.
    pub fn to_array(self) -> [f64; 4] {
        [self.theta, self.dtheta, self.phi, self.dphi]
    }

    /// Rejects non-finite components, which would make the integrator fail obscurely.
    pub fn check(self) -> Result<Self> {
        for (name, v) in [
            ("--theta0", self.theta),
            ("--dtheta0", self.dtheta),
            ("--phi0", self.phi),
            ("--dphi0", self.dphi),
        ] {
            if !v.is_finite() {
                bail!("{name} must be finite, got {v}");
            }
        }
        if self.phi.abs() >= 0.5 * PI {
            bail!(
                "--phi0 must satisfy |φ0| < π/2, where (1.8) is regular, got {}",
                self.phi
            );
        }
        Ok(self)
    }
}

/// The largest `--samples`: a million rows make a CSV of about 100 MB.
pub const MAX_SAMPLES: usize = 1_000_000;

/// Checks the number of CSV rows: both end points, and at most [`MAX_SAMPLES`].
pub fn check_samples(k: usize) -> Result<usize> {
    if k < 2 {
        bail!("--samples must be at least 2 (both end points), got {k}");
    }
    if k > MAX_SAMPLES {
        bail!("--samples must be at most {MAX_SAMPLES}, got {k}");
    }
    Ok(k)
}

/// The memory one accepted step's dense output takes: DOP853's interpolant of the
/// four-state system (8 × 4 coefficients) with its step bounds, 288 bytes (the
/// allocation of 2²⁴ steps that `--max-steps 20000000` once asked for was 4.83 GB).
pub const DENSE_BYTES_PER_STEP: usize = 288;

/// The most steps a run may take: the dense output of every accepted step is kept in
/// memory until the CSV and the amplitudes are sampled from it, so the step limit bounds
/// the memory, to about 1.2 GB here (counting the doubling of its vector).
pub const MAX_MAX_STEPS: usize = 4_000_000;

/// Checks the step limit, which is also the bound on the memory of the dense output.
pub fn check_max_steps(n: usize) -> Result<usize> {
    if n == 0 {
        bail!("--max-steps must be at least 1, got 0");
    }
    if n > MAX_MAX_STEPS {
        let gb = |steps: usize| (steps.next_power_of_two() * DENSE_BYTES_PER_STEP) as f64 / 1e9;
        bail!(
            "--max-steps {n} could keep up to {:.1} GB of dense output in memory ({DENSE_BYTES_PER_STEP} bytes a step), expected at most {MAX_MAX_STEPS} steps ({:.1} GB)",
            gb(n),
            gb(MAX_MAX_STEPS)
        );
    }
    Ok(n)
}

/// A number as the user would type it: plain for moderate magnitudes, scientific
/// (`1e-8`, not `0.00000001`) for very small or large ones.
pub fn num(x: f64) -> String {
    let a = x.abs();
    if x.is_finite() && a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Checks the eccentricity: (1.6) needs 0 ≤ e < 1.
pub fn check_e(e: f64) -> Result<f64> {
    if !(e.is_finite() && (0.0..1.0).contains(&e)) {
        bail!("--e must satisfy 0 ≤ e < 1, got {e}");
    }
    Ok(e)
}

/// Checks a relative tolerance; the runtime needs it finite and at least 10·ε.
pub fn check_rtol(rtol: f64) -> Result<f64> {
    if !(rtol.is_finite() && rtol > 0.0 && rtol < 1.0) {
        bail!(
            "--rtol must be a number with 0 < rtol < 1, got {}",
            num(rtol)
        );
    }
    if rtol < 10.0 * f64::EPSILON {
        bail!(
            "--rtol must be at least 10·ε ≈ {:e}, got {}",
            10.0 * f64::EPSILON,
            num(rtol)
        );
    }
    Ok(rtol)
}

/// G̃(ν) to use in (1.8) on an orbit of eccentricity e.
///
/// The prescribed motion S(ν), L(ν) is the circular-orbit one of the case. By (1.7),
/// S̃ = Sσ√A, so on an elliptic orbit p̃ gains the factor σ(ν)/σ(0) and G̃ gains
/// σ′/σ = −e sin ν/(1 + e cos ν); for e = 0 this is exactly the law's G̃. A failure of
/// the law (ν outside [0, ν_f]) becomes NaN, which the integrator reports as a
/// non-finite state instead of panicking.
pub fn g_tilde(case: &Case, e: f64, nu: f64) -> f64 {
    let g = case.profile.g_tilde(nu).unwrap_or(f64::NAN);
    // The circular orbit, the common case, needs no trigonometry.
    if e == 0.0 {
        return g;
    }
    orbit_g_tilde(g, e, nu)
}

/// The law's G̃ value `g` with the orbit's σ′/σ = −e sin ν/(1 + e cos ν) added, which
/// [`g_tilde`] and the paper's elliptic runs share.
///
/// It takes sin ν and cos ν from the standard library's `sin` and `cos` (glibc's), the
/// functions the emitted (1.8) calls for its own 1/(1 + e cos ν): where the two are
/// inlined into one right-hand side, the compiler computes cos ν once for both, and pairs
/// sin ν with it. libm's `sin_cos` here, as before, cost a second reduction of ν by π/2
/// per stage (15–20 million instructions in the paper report).
#[inline]
pub fn orbit_g_tilde(g: f64, e: f64, nu: f64) -> f64 {
    g - e * nu.sin() / (1.0 + e * nu.cos())
}

/// The default limit on DOP853 steps: twenty orbits take about a thousand steps, and
/// the head-room covers tumbling cases.
pub const DEFAULT_MAX_STEPS: usize = 2_000_000;

/// Integrates (1.8) with Q̃ = 0 over the whole deployment [0, ν_f] with DOP853 and dense output.
pub fn integrate(
    case: &Case,
    e: f64,
    x0: InitialState,
    rtol: f64,
    atol: f64,
) -> Result<Solution<4>> {
    integrate_with(case, e, x0, rtol, atol, DEFAULT_MAX_STEPS)
}

/// [`integrate_with`] that reports its progress: `progress(ν)` is called at every
/// right-hand-side evaluation, with the ν it is evaluated at.
pub fn integrate_observed(
    case: &Case,
    e: f64,
    x0: InitialState,
    rtol: f64,
    atol: f64,
    max_steps: usize,
    progress: &mut dyn FnMut(f64),
) -> Result<Solution<4>> {
    let progress = std::cell::RefCell::new(progress);
    let inputs = |nu: f64| {
        (progress.borrow_mut())(nu);
        libration::InputValues {
            g_tilde: g_tilde(case, e, nu),
            q_tilde_phi: 0.0,
            q_tilde_theta: 0.0,
        }
    };
    solve(case, e, x0, rtol, atol, max_steps, inputs)
}

/// [`integrate`] with a given step limit.
///
/// A failure (step limit, step-size underflow, a non-finite state) is an error that
/// names ν and the last good state (θ, θ′, φ, φ′) there; the partial solution is
/// dropped, so it can never be written as if it were complete.
pub fn integrate_with(
    case: &Case,
    e: f64,
    x0: InitialState,
    rtol: f64,
    atol: f64,
    max_steps: usize,
) -> Result<Solution<4>> {
    let inputs = |nu: f64| libration::InputValues {
        g_tilde: g_tilde(case, e, nu),
        q_tilde_phi: 0.0,
        q_tilde_theta: 0.0,
    };
    solve(case, e, x0, rtol, atol, max_steps, inputs)
}

/// Integrates (1.8) with the given inputs; see [`integrate_with`].
fn solve(
    case: &Case,
    e: f64,
    x0: InitialState,
    rtol: f64,
    atol: f64,
    max_steps: usize,
    inputs: impl Fn(f64) -> libration::InputValues,
) -> Result<Solution<4>> {
    // The generic runner, as `cargo xtask run` uses it: the registry's entry
    // for (1.8), its inputs filled by name from the emitted `InputValues`. On
    // a circular orbit it is the system emitted with e = 0 folded in, which
    // computes neither cos ν nor 1/(1 + e cos ν).
    let (system, params): (&str, &[f64]) = if e == 0.0 {
        ("libration_circular", &[])
    } else {
        ("libration", std::slice::from_ref(&e))
    };
    let entry = dynamic::find("tss", system)
        .ok_or_else(|| anyhow!("the registry has no tss/{system}; run `cargo xtask derive`"))?;
    let slot = |name: &str| {
        entry
            .inputs
            .iter()
            .position(|v| v.name == name)
            .ok_or_else(|| anyhow!("tss/{system} has no input {name}"))
    };
    let (g, qp, qt) = (slot("G\u{303}")?, slot("Q\u{303}_φ")?, slot("Q\u{303}_θ")?);
    let source = |nu: f64, out: &mut [f64]| {
        let u = inputs(nu);
        out[g] = u.g_tilde;
        out[qp] = u.q_tilde_phi;
        out[qt] = u.q_tilde_theta;
    };
    let mut options = Options::with_tolerances(rtol, atol);
    options.max_steps = max_steps;
    let request = Request {
        params,
        x0: &x0.to_array(),
        span: (0.0, case.nu_f()),
        options,
        samples: 2,
        monitors: false,
    };
    let run = (entry.run)(&request, &source).map_err(|err| {
        let (nu, state) = match &err {
            RunError::Integration(f) => (f.nu(), f.state().to_vec()),
            RunError::Singular { nu, state, .. } => (*nu, state.clone()),
            _ => (0.0, x0.to_array().to_vec()),
        };
        anyhow!(
            "integration of (1.8) for {} failed: {err}; the last good state, at ν = {nu:?}, is {}",
            case.name(),
            named_state(&["θ", "θ′", "φ", "φ′"], &state)
        )
    })?;
    let sol = run
        .into_solution::<4>()
        .ok_or_else(|| anyhow!("tss/{system} did not return a four-variable solution"))?;
    if !sol.is_complete() {
        bail!(
            "integration of (1.8) for {} stopped at ν = {} before ν_f = {}",
            case.name(),
            sol.last().0,
            case.nu_f()
        );
    }
    Ok(sol)
}

/// `θ = …, θ′ = …` with every digit an f64 needs to round-trip, so that a failure can
/// be reproduced from its message.
pub fn named_state(names: &[&str], x: &[f64]) -> String {
    names
        .iter()
        .zip(x)
        .map(|(n, v)| format!("{n} = {v:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Amplitudes of θ and φ.
///
/// "Amplitude" is max |angle| over a window: the largest deviation from the local
/// vertical, which includes the quasi-static offset −(2/3)G̃ of (2.3). The half-range
/// (max − min)/2 over the final orbit is the oscillation amplitude about that offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Amplitudes {
    /// max |θ| over [0, ν_f].
    pub theta_run: f64,
    /// max |φ| over [0, ν_f].
    pub phi_run: f64,
    /// max |θ| over the final orbit [ν_f − 2π, ν_f].
    pub theta_final: f64,
    /// max |φ| over the final orbit.
    pub phi_final: f64,
    /// (max θ − min θ)/2 over the final orbit.
    pub theta_final_half_range: f64,
    /// (max φ − min φ)/2 over the final orbit.
    pub phi_final_half_range: f64,
}

/// Dense samples per orbit used for the amplitudes; the libration periods are about
/// half an orbit, so 400 points per orbit resolve each peak to better than 1e-4 relative.
const AMPLITUDE_SAMPLES_PER_ORBIT: f64 = 400.0;

/// Computes [`Amplitudes`] from the dense output.
pub fn amplitudes(sol: &Solution<4>, nu_f: f64) -> Result<Amplitudes> {
    amplitudes_observed(sol, nu_f, &mut |_| {})
}

/// [`amplitudes`] that reports its progress: `progress(ν)` at every sample.
pub fn amplitudes_observed(
    sol: &Solution<4>,
    nu_f: f64,
    progress: &mut dyn FnMut(f64),
) -> Result<Amplitudes> {
    let k = ((nu_f / (2.0 * PI)) * AMPLITUDE_SAMPLES_PER_ORBIT).ceil() as usize + 1;
    let k = k.max(2);
    // The samples are visited one at a time and never collected: a long run needs
    // 400 per orbit, which would take gigabytes as a vector.
    let (nu0, nu1) = (sol.first().0, sol.last().0);
    let samples = (0..k).map(|i| {
        let nu = if i + 1 == k {
            nu1
        } else {
            // The same formula as `Solution::sample_uniform`, so the points are too.
            nu0 + (nu1 - nu0) * (i as f64) / ((k - 1) as f64)
        };
        sol.sample(nu)
            .map(|x| (nu, x))
            .ok_or_else(|| anyhow!("the solution has no dense output at ν = {nu}"))
    });
    let final_start = (nu_f - 2.0 * PI).max(0.0);
    let mut a = Amplitudes {
        theta_run: 0.0,
        phi_run: 0.0,
        theta_final: 0.0,
        phi_final: 0.0,
        theta_final_half_range: 0.0,
        phi_final_half_range: 0.0,
    };
    let (mut tmin, mut tmax, mut pmin, mut pmax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for sample in samples {
        let (nu, x) = sample?;
        progress(nu);
        let (t, p) = (x[0], x[2]);
        a.theta_run = a.theta_run.max(t.abs());
        a.phi_run = a.phi_run.max(p.abs());
        if nu >= final_start {
            a.theta_final = a.theta_final.max(t.abs());
            a.phi_final = a.phi_final.max(p.abs());
            tmin = tmin.min(t);
            tmax = tmax.max(t);
            pmin = pmin.min(p);
            pmax = pmax.max(p);
        }
    }
    a.theta_final_half_range = 0.5 * (tmax - tmin);
    a.phi_final_half_range = 0.5 * (pmax - pmin);
    Ok(a)
}

/// The CSV `nu,theta,dtheta,phi,dphi` at `k` evenly spaced ν from 0 to ν_f inclusive.
pub fn csv(sol: &Solution<4>, k: usize) -> Result<String> {
    check_samples(k)?;
    if !sol.is_complete() {
        bail!(
            "the solution ends at ν = {} before ν = {}; a partial run is never written",
            sol.last().0,
            sol.target()
        );
    }
    let samples = sol
        .sample_uniform(k)
        .ok_or_else(|| anyhow!("the solution has no dense output"))?;
    let mut out = String::from("nu,theta,dtheta,phi,dphi\n");
    for (nu, x) in samples {
        out.push_str(&format!(
            "{nu:.17e},{:.17e},{:.17e},{:.17e},{:.17e}\n",
            x[0], x[1], x[2], x[3]
        ));
    }
    Ok(out)
}
