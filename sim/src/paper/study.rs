//! The computations behind the report: the 24 cases of section 5, built once, the runs
//! of (1.8) from each initial state, and the measures taken from them.

use crate::cases::{Case, LAWS, LawName, MODES, Mode, SCHEMES, SchemeName};
use crate::last::Last;
use crate::simulate::{self, DEFAULT_INITIAL, InitialState};
use anyhow::{Context, Result, anyhow, bail};
use nalgebra::SVector;
use std::f64::consts::PI;
use tethys_generated::emitted::tss::{libration, libration_circular};
use tethys_generated::runtime::{Dop853, Options, Solution};

/// Orbits of every run, as in section 5.
pub const ORBITS: f64 = 20.0;
/// The DOP853 relative tolerance of each study of the report; the absolute tolerance is a
/// hundredth of it ([`atol`]). Each is the loosest power of ten at which every number
/// the report prints from that study agrees with a run at rtol 10⁻¹² to within a fifth
/// of a unit in its last printed digit (0.123 at worst; `sim/src/paper/margin.rs`
/// proves it on the whole report), so that a looser tolerance changes no printed value beyond what a different libm or
/// CPU could. DOP853's steps scale like tol^(−1/8), so each loosening is worth its
/// margin only where the printed digits allow a factor of ten or more.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// The (1.8) runs on the circular orbit of the conventional retrieval, the three
    /// starts side by side. 10⁻⁹: the tumbling run from the perturbed start (θ passes
    /// 4 rad) moves its θ half-range by 0.02 of a unit in the 4th digit; at 10⁻⁸ by 0.3,
    /// at 10⁻⁷ by 4. The circular runs of the other cases of the time-domain law
    /// (`time::PLOT_LAW`), whose default start that comparison samples, are integrated
    /// at the tolerance of their time-domain run ([`Self::time_for`]).
    pub circular: f64,
    /// The circular (1.8) runs of the 15 cases that neither tumble (the conventional
    /// retrieval, from the perturbed start) nor feed the time-domain comparison:
    /// 10⁻⁶, at which their printed numbers move by less than 0.06 of a unit (the worst
    /// of the whole report at these tolerances, an elliptic run, is that); at 10⁻⁵ by
    /// 0.61 (the crawler retrieval's max|θ| from the default start).
    pub circular_calm: f64,
    /// The (1.8) run at e = 0.1 from the default start of the conventional retrieval,
    /// which tumbles. 10⁻⁷: at most 0.056 of a unit (max|θ| 6.381); at 10⁻⁶ 0.6.
    pub elliptic: f64,
    /// The elliptic runs of the other 20 cases. 10⁻⁶: at most 0.046 of a unit (the
    /// intermediate deployment, linear law, max|φ| of the final orbit); at 10⁻⁵ 0.74.
    pub elliptic_calm: f64,
    /// The (2.1) runs compared with (2.3). 10⁻¹⁰, kept: the numbers this study prints
    /// are the integrator's error itself, which must stay below the 10⁻⁸ the report asks
    /// (2.5·10⁻⁹ at worst here, 2.6·10⁻⁸ at 10⁻⁹).
    pub linear: f64,
    /// The (2.1) runs of the deployment cases, whose libration shrinks: 10⁻⁹, at which
    /// their agreement with (2.3) is 1.1·10⁻⁹ at worst, a ninth of the 10⁻⁸ asked.
    pub linear_deployment: f64,
    /// The time-domain six-coordinate run of the conventional retrieval, whose libration
    /// grows largest (φ to about 1 rad). 10⁻⁹: its error in θ, φ (≈ 7·10⁻⁹ rad) is below
    /// a tenth of the 10⁻⁷ rad the data print; at 10⁻⁸ it is 10⁻⁷.
    pub time: f64,
    /// The other five time-domain runs and the circular (1.8) runs they are compared
    /// with: 10⁻⁸, at which their data move by 0.11 of a unit at most (the crawler
    /// retrieval's φ, 10⁻⁷ rad a unit); at 10⁻⁷ by 1.9.
    pub time_calm: f64,
}

impl Tolerances {
    /// The tolerances the report is built with.
    pub const REPORT: Self = Self {
        circular: 1e-9,
        circular_calm: 1e-6,
        elliptic: 1e-7,
        elliptic_calm: 1e-6,
        linear: crate::analytic::RTOL,
        linear_deployment: 1e-9,
        time: 1e-9,
        time_calm: 1e-8,
    };

    /// The tolerance of the circular (1.8) runs of `case`: [`Self::circular`] for the
    /// conventional retrieval, whose run from the perturbed start tumbles; for the other
    /// cases the time-domain comparison samples, the tolerance of that comparison's run,
    /// so that the two solutions it subtracts carry errors of one size; and
    /// [`Self::circular_calm`] for the rest.
    pub fn circular_for(&self, case: &Case) -> f64 {
        if largest(case) {
            self.circular
        } else if case.law == super::time::PLOT_LAW {
            self.time_for(case)
        } else {
            self.circular_calm
        }
    }

    /// The tolerance of the (2.1) run of `case`: [`Self::linear_deployment`] in
    /// deployment, [`Self::linear`] in retrieval, where φ grows to 1 rad.
    pub fn linear_for(&self, case: &Case) -> f64 {
        match case.mode {
            Mode::Deployment => self.linear_deployment,
            Mode::Retrieval => self.linear,
        }
    }

    /// The tolerance of the elliptic run of `case`: [`Self::elliptic`] for the
    /// conventional retrieval, which tumbles, [`Self::elliptic_calm`] for the rest.
    pub fn elliptic_for(&self, case: &Case) -> f64 {
        if largest(case) {
            self.elliptic
        } else {
            self.elliptic_calm
        }
    }

    /// The tolerance of the time-domain run of `case`: [`Self::time`] for the
    /// conventional retrieval, [`Self::time_calm`] for the rest.
    pub fn time_for(&self, case: &Case) -> f64 {
        if largest(case) {
            self.time
        } else {
            self.time_calm
        }
    }

    /// The same relative tolerance for every study, for a reference run.
    pub fn uniform(rtol: f64) -> Self {
        Self {
            circular: rtol,
            circular_calm: rtol,
            elliptic: rtol,
            elliptic_calm: rtol,
            linear: rtol,
            linear_deployment: rtol,
            time: rtol,
            time_calm: rtol,
        }
    }
}

/// True for the conventional retrieval, the scheme whose libration grows largest: from
/// the perturbed start its circular run tumbles, and its time-domain run's φ reaches
/// about 1 rad; its runs get the tightest tolerance of each study.
fn largest(case: &Case) -> bool {
    case.scheme == SchemeName::Conventional && case.mode == Mode::Retrieval
}

/// The absolute tolerance that goes with a relative tolerance in the report: a hundredth.
///
/// ```
/// assert_eq!(tethys_sim::paper::atol(1e-9), 1e-11);
/// assert_eq!(tethys_sim::paper::atol(1e-7), 1e-9);
/// ```
pub fn atol(rtol: f64) -> f64 {
    // Two fewer in the decimal exponent, so that 1e-9 gives the double nearest 1e-11, as
    // the literal would and the report prints it; rtol/100 is 1.0000000000000001e-11.
    let s = format!("{rtol:e}");
    s.split_once('e')
        .and_then(|(m, e)| format!("{m}e{}", e.parse::<i32>().ok()? - 2).parse().ok())
        .unwrap_or(rtol / 100.0)
}

/// Samples per run, evenly spaced in ν over the 20 orbits (50 per orbit, about 25 per
/// libration period): the plots and the measures use the same samples.
pub const SAMPLES: usize = 1001;
/// Samples per orbit, so that the final orbit and the first one are whole index ranges.
const PER_ORBIT: usize = 50;

/// One initial state of the libration, with its name in the report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    /// A short name for tables and progress lines.
    pub key: &'static str,
    /// The state as the report describes it.
    pub label: &'static str,
    /// (θ, θ′, φ, φ′) at ν = 0.
    pub x0: InitialState,
}

/// The initial states the verdicts are judged from: at rest on the local vertical, the
/// default of `simulate` (an out-of-plane offset) and a start perturbed in both planes.
pub const STARTS: [Start; 3] = [
    Start {
        key: "rest",
        label: "at rest on the local vertical, θ0 = φ0 = 0",
        x0: InitialState {
            theta: 0.0,
            dtheta: 0.0,
            phi: 0.0,
            dphi: 0.0,
        },
    },
    Start {
        key: "default",
        label: "the default, θ0 = 0, φ0 = 0.1",
        x0: DEFAULT_INITIAL,
    },
    Start {
        key: "perturbed",
        label: "perturbed, θ0 = φ0 = 0.1",
        x0: InitialState {
            theta: 0.1,
            dtheta: 0.0,
            phi: 0.1,
            dphi: 0.0,
        },
    },
];
/// The index of the default start in [`STARTS`], the one plotted and used in time.
pub const DEFAULT_START: usize = 1;

/// The index of a case in [`Study::cases`], in the order of the paper's table and (2.5).
pub fn index(mode: usize, scheme: usize, law: usize) -> usize {
    (mode * SCHEMES.len() + scheme) * LAWS.len() + law
}

/// The measures of one run, from its samples with each extreme refined on the dense output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measures {
    /// max |θ| over [0, ν_f].
    pub theta_run: f64,
    /// max |θ| over the final orbit [ν_f − 2π, ν_f].
    pub theta_final: f64,
    /// (max θ − min θ)/2 over the final orbit.
    pub theta_half: f64,
    /// max |φ| after the first orbit, [2π, ν_f]: over the whole run it is φ0 whenever
    /// the libration decays, so it could not tell the schemes apart.
    pub phi_after: f64,
    /// max |φ| over the final orbit.
    pub phi_final: f64,
    /// (max φ − min φ)/2 over the final orbit.
    pub phi_half: f64,
    /// The mean of θ over the run (trapezoidal rule on the samples).
    pub theta_mean: f64,
    /// The mean of θ over the final orbit.
    pub theta_mean_final: f64,
}

/// One run of (1.8): its samples and measures.
#[derive(Debug, Clone)]
pub struct Run {
    /// [`SAMPLES`] evenly spaced (ν, state) pairs from 0 to ν_f.
    pub samples: Vec<(f64, SVector<f64, 4>)>,
    /// The measures.
    pub measures: Measures,
    /// Right-hand-side calls of the integrator (of the stacked system on the circular orbit).
    pub rhs_evals: u64,
}

/// The state of the three starts side by side.
type Stacked = SVector<f64, 12>;

/// Everything integrated in ν: the 24 cases and their runs.
#[derive(Debug)]
pub struct Study {
    /// The 24 cases, by mode, then scheme, then law (the order of the table and of (2.5)).
    pub cases: Vec<Case>,
    /// The runs on the circular orbit, `circular[start][case]`.
    pub circular: Vec<Vec<Run>>,
    /// The runs at e = 0.1 from the default start, `elliptic[case]`.
    pub elliptic: Vec<Run>,
    /// The dense solutions of the circular runs, the three starts side by side, for the
    /// cases of the time-domain law ([`super::time::PLOT_LAW`]) only: that comparison
    /// samples the default start's at its own times. The other 18, about 0.8 MB each,
    /// are dropped once measured, so that their memory is reused rather than faulted in.
    stacked: Vec<Option<Solution<12>>>,
    /// The tolerances the runs were integrated with.
    pub tol: Tolerances,
}

/// The eccentricity of the elliptic-orbit runs.
pub const E_ELLIPTIC: f64 = 0.1;

impl Study {
    /// Builds every case once and runs (1.8) for each start on the circular orbit and for
    /// the default start on the elliptic one, at the tolerances `tol`.
    pub fn new(tol: Tolerances) -> Result<Self> {
        let mut cases = Vec::with_capacity(24);
        for mode in MODES {
            for scheme in SCHEMES {
                for law in LAWS {
                    cases.push(Case::new(scheme, mode, law, None, ORBITS)?);
                }
            }
        }
        let mut circular: Vec<Vec<Run>> = vec![Vec::with_capacity(24); STARTS.len()];
        let mut stacked = Vec::with_capacity(24);
        for c in &cases {
            let sol = integrate_starts(c, tol.circular_for(c))?;
            let samples = sol
                .sample_uniform(SAMPLES)
                .context("the solution has no dense output")?;
            for (i, runs) in circular.iter_mut().enumerate() {
                let own: Vec<(f64, SVector<f64, 4>)> =
                    samples.iter().map(|(nu, y)| (*nu, part(y, i))).collect();
                let dense = |nu: f64| sol.sample(nu).map(|y| part(&y, i));
                runs.push(Run {
                    measures: Measures::new(&dense, &own),
                    samples: own,
                    rhs_evals: sol.stats().rhs_evals,
                });
            }
            stacked.push((c.law == super::time::PLOT_LAW).then_some(sol));
        }
        let elliptic = cases
            .iter()
            .map(|c| Run::new(c, E_ELLIPTIC, DEFAULT_INITIAL, tol.elliptic_for(c)))
            .collect::<Result<_>>()?;
        Ok(Self {
            cases,
            circular,
            elliptic,
            stacked,
            tol,
        })
    }

    /// The dense circular-orbit solution of the case at `case` from the start at `start`,
    /// if it was kept: only the cases of the time-domain law are.
    pub fn dense(
        &self,
        start: usize,
        case: usize,
    ) -> Option<impl Fn(f64) -> Option<SVector<f64, 4>> + '_> {
        let sol = self.stacked.get(case)?.as_ref()?;
        Some(move |nu| sol.sample(nu).map(|y| part(&y, start)))
    }

    /// The case of a mode, scheme and law.
    pub fn case(&self, mode: Mode, scheme: SchemeName, law: LawName) -> &Case {
        fn pos<T: PartialEq>(v: &[T], x: T) -> usize {
            v.iter().position(|y| *y == x).unwrap_or(0)
        }
        &self.cases[index(pos(&MODES, mode), pos(&SCHEMES, scheme), pos(&LAWS, law))]
    }
}

/// The state of start `i` in a stacked state.
fn part(y: &Stacked, i: usize) -> SVector<f64, 4> {
    y.fixed_rows::<4>(4 * i).into_owned()
}

/// Integrates (1.8) on the circular orbit (Q̃ = 0), with the system emitted for e = 0,
/// from the three [`STARTS`] side by side, as one 12-state system: the starts share
/// G̃(ν), evaluated once per stage, and one step-size sequence, which the error norm over
/// all twelve components sets; at the relative tolerance `rtol`.
pub fn integrate_starts(case: &Case, rtol: f64) -> Result<Solution<12>> {
    let law = *case.profile.law();
    let params = libration_circular::Params {};
    let mut g_tilde = Last::new(|nu| law.g_tilde(nu).unwrap_or(f64::NAN));
    let rhs = |nu: f64, y: &Stacked| {
        let u = libration_circular::InputValues {
            g_tilde: g_tilde.at(nu),
            q_tilde_phi: 0.0,
            q_tilde_theta: 0.0,
        };
        let mut out = Stacked::zeros();
        for i in 0..STARTS.len() {
            let d = libration_circular::rhs(nu, &part(y, i), &params, &u);
            out.fixed_rows_mut::<4>(4 * i).copy_from(&d);
        }
        out
    };
    let mut y0 = Stacked::zeros();
    for (i, s) in STARTS.iter().enumerate() {
        y0.fixed_rows_mut::<4>(4 * i)
            .copy_from(&SVector::from(s.x0.to_array()));
    }
    let names = ["θ", "θ′", "φ", "φ′"].repeat(STARTS.len());
    dop853(case, "from the three starts", &names, rhs, y0, rtol)
}

/// Integrates (1.8) at eccentricity `e` (Q̃ = 0) from `x0` with the emitted system,
/// called directly: the same right-hand side as the generic runner of `simulate`, bit
/// for bit, without the registry's inputs filled by name at every stage; at the relative
/// tolerance `rtol`.
pub fn integrate_orbit(case: &Case, e: f64, x0: InitialState, rtol: f64) -> Result<Solution<4>> {
    let params = libration::Params { e };
    // The law's G̃ is kept for the repeat ν; the orbit's term is computed at every call,
    // outside the kept branch, so that its cos ν is the emitted right-hand side's own
    // (see `simulate::orbit_g_tilde`). For e = 0 it adds −0·sin ν/1 = ∓0, which leaves
    // every G̃ but a zero's sign as `simulate::g_tilde` gives it.
    let mut law_g = Last::new(|nu| case.profile.g_tilde(nu).unwrap_or(f64::NAN));
    let rhs = |nu: f64, y: &SVector<f64, 4>| {
        let u = libration::InputValues {
            g_tilde: simulate::orbit_g_tilde(law_g.at(nu), e, nu),
            q_tilde_phi: 0.0,
            q_tilde_theta: 0.0,
        };
        libration::rhs(nu, y, &params, &u)
    };
    let what = format!("at e = {e}");
    dop853(
        case,
        &what,
        &["θ", "θ′", "φ", "φ′"],
        rhs,
        SVector::from(x0.to_array()),
        rtol,
    )
}

/// Integrates `rhs` over the whole deployment with DOP853 at the relative tolerance `rtol`
/// (and [`atol`]) with dense output; a failure names the case, `what` was integrated, ν and the last good
/// state by `names`.
fn dop853<const N: usize>(
    case: &Case,
    what: &str,
    names: &[&str],
    rhs: impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    y0: SVector<f64, N>,
    rtol: f64,
) -> Result<Solution<N>> {
    let mut opts = Options::with_tolerances(rtol, atol(rtol));
    opts.max_steps = simulate::DEFAULT_MAX_STEPS;
    let sol = Dop853::new(opts)
        .integrate(&mut { rhs }, 0.0, case.nu_f(), y0)
        .map_err(|f| {
            anyhow!(
                "integration of (1.8) for {} {what} failed: {}; the last good state, at \
                 ν = {:?}, is {}",
                case.name(),
                f.error,
                f.error.nu(),
                simulate::named_state(names, f.error.state())
            )
        })?;
    if !sol.is_complete() {
        bail!(
            "integration of (1.8) for {} {what} stopped at ν = {} before ν_f = {}",
            case.name(),
            sol.last().0,
            case.nu_f()
        );
    }
    Ok(sol)
}

impl Run {
    /// Integrates (1.8) for `case` at eccentricity `e` from `x0` at the relative tolerance
    /// `rtol` and takes its measures.
    pub fn new(case: &Case, e: f64, x0: InitialState, rtol: f64) -> Result<Self> {
        let sol = integrate_orbit(case, e, x0, rtol)?;
        let samples = sol
            .sample_uniform(SAMPLES)
            .context("the solution has no dense output")?;
        let measures = Measures::new(&|nu| sol.sample(nu), &samples);
        Ok(Self {
            samples,
            measures,
            rhs_evals: sol.stats().rhs_evals,
        })
    }
}

impl Measures {
    /// Takes the measures of a 20-orbit run from its [`SAMPLES`] samples and its dense
    /// output `dense`.
    fn new(sol: Dense<'_>, s: &[(f64, SVector<f64, 4>)]) -> Self {
        let last = s.len() - 1;
        let final_orbit = last.saturating_sub(PER_ORBIT)..=last;
        let after_first = PER_ORBIT.min(last)..=last;
        let abs = |x: f64| x.abs();
        let neg = |x: f64| -x;
        let id = |x: f64| x;
        let half = |c, w: &std::ops::RangeInclusive<usize>| {
            0.5 * (extreme(sol, s, c, w.clone(), id) + extreme(sol, s, c, w.clone(), neg))
        };
        Self {
            theta_run: extreme(sol, s, 0, 0..=last, abs),
            theta_final: extreme(sol, s, 0, final_orbit.clone(), abs),
            theta_half: half(0, &final_orbit),
            phi_after: extreme(sol, s, 2, after_first, abs),
            phi_final: extreme(sol, s, 2, final_orbit.clone(), abs),
            phi_half: half(2, &final_orbit),
            theta_mean: mean(s, 0, 0..=last),
            theta_mean_final: mean(s, 0, final_orbit),
        }
    }
}

/// A run's dense output: the state at any ν of the run.
type Dense<'a> = &'a dyn Fn(f64) -> Option<SVector<f64, 4>>;

/// The largest f(x[c]) over the samples of `window`, refined at an interior maximum by the
/// vertex of the parabola through it and its neighbours, evaluated on the dense output.
///
/// `f` is generic, not `&dyn Fn`, so that it inlines into the scan, and the best value so
/// far is kept instead of recomputed: the scan was two dynamic calls a sample (9.8 million
/// instructions over the report's 768 scans of up to 1,001 samples).
fn extreme(
    sol: Dense<'_>,
    s: &[(f64, SVector<f64, 4>)],
    c: usize,
    window: std::ops::RangeInclusive<usize>,
    f: impl Fn(f64) -> f64,
) -> f64 {
    let (lo, hi) = (*window.start(), *window.end());
    let mut best = lo;
    let mut b = f(s[lo].1[c]);
    for i in window {
        let v = f(s[i].1[c]);
        if v > b {
            best = i;
            b = v;
        }
    }
    if best == lo || best == hi {
        return b;
    }
    let (a, d) = (f(s[best - 1].1[c]), f(s[best + 1].1[c]));
    let curv = a - 2.0 * b + d;
    if curv >= 0.0 {
        return b;
    }
    let t = 0.5 * (a - d) / curv;
    let h = s[best + 1].0 - s[best].0;
    let nu = s[best].0 + t.clamp(-1.0, 1.0) * h;
    sol(nu).map_or(b, |x| f(x[c]).max(b))
}

/// The mean of x[c] over the samples of `window` by the trapezoidal rule.
fn mean(s: &[(f64, SVector<f64, 4>)], c: usize, window: std::ops::RangeInclusive<usize>) -> f64 {
    let (lo, hi) = (*window.start(), *window.end());
    if hi <= lo {
        return s[lo].1[c];
    }
    let inner: f64 = (lo + 1..hi).map(|i| s[i].1[c]).sum();
    (inner + 0.5 * (s[lo].1[c] + s[hi].1[c])) / (hi - lo) as f64
}

/// N = ν/2π, the number of orbits.
pub fn orbits(nu: f64) -> f64 {
    nu / (2.0 * PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The report's circular-orbit tolerance changes no printed digit: the measures of
    /// the run with the largest libration (conventional retrieval from the perturbed
    /// start, where θ passes 2 rad) agree with an rtol-10⁻¹² run to a fifth of a unit in
    /// their fourth digit (the whole report: `paper::margin`).
    #[test]
    fn tolerance_is_far_below_the_printed_digits() {
        let case = Case::new(
            SchemeName::Conventional,
            Mode::Retrieval,
            LawName::Exp,
            None,
            ORBITS,
        )
        .unwrap();
        let x0 = STARTS[2].x0;
        let stacked = integrate_starts(&case, Tolerances::REPORT.circular).unwrap();
        let samples: Vec<_> = stacked
            .sample_uniform(SAMPLES)
            .unwrap()
            .iter()
            .map(|(nu, y)| (*nu, part(y, 2)))
            .collect();
        let coarse = Measures::new(&|nu| stacked.sample(nu).map(|y| part(&y, 2)), &samples);
        let sol = simulate::integrate(&case, 0.0, x0, 1e-12, 1e-14).unwrap();
        let fine = Measures::new(&|nu| sol.sample(nu), &sol.sample_uniform(SAMPLES).unwrap());
        for (a, b) in [
            (coarse.theta_run, fine.theta_run),
            (coarse.theta_final, fine.theta_final),
            (coarse.theta_half, fine.theta_half),
            (coarse.phi_after, fine.phi_after),
            (coarse.phi_final, fine.phi_final),
            (coarse.phi_half, fine.phi_half),
            (coarse.theta_mean, fine.theta_mean),
        ] {
            // A fifth of a unit in the 4th significant digit, as the report prints it.
            let unit = 10f64.powi(b.abs().max(1e-3).log10().floor() as i32 - 3);
            assert!((a - b).abs() <= 0.2 * unit, "{a} vs {b}");
        }
        assert!(
            coarse.phi_final > 0.5,
            "not the large libration: {coarse:?}"
        );
    }

    /// The refined extremes of a known function are exact to the dense output's accuracy,
    /// and better than the raw samples.
    #[test]
    fn measures_of_a_short_run() {
        let case = Case::new(
            SchemeName::Intermediate,
            Mode::Retrieval,
            LawName::Exp,
            None,
            ORBITS,
        )
        .unwrap();
        let rtol = Tolerances::REPORT.circular;
        let run = Run::new(&case, 0.0, DEFAULT_INITIAL, rtol).unwrap();
        let m = run.measures;
        let sol = simulate::integrate(&case, 0.0, DEFAULT_INITIAL, rtol, atol(rtol)).unwrap();
        // A brute-force maximum on 40 times more points agrees with the refined one.
        let fine = sol.sample_uniform(40 * (SAMPLES - 1) + 1).unwrap();
        let start = fine.len() - 1 - 40 * PER_ORBIT;
        let brute = fine[start..]
            .iter()
            .map(|(_, x)| x[2].abs())
            .fold(0.0, f64::max);
        // The brute force still undershoots the peak by about (kh)²/8 ≈ 5·10⁻⁶ relative.
        assert!(
            m.phi_final >= brute && m.phi_final <= brute * (1.0 + 1e-5),
            "{} vs {brute}",
            m.phi_final
        );
        let raw = run.samples[SAMPLES - 1 - PER_ORBIT..]
            .iter()
            .map(|(_, x)| x[2].abs())
            .fold(0.0, f64::max);
        assert!(m.phi_final >= raw);
        // In retrieval φ grows, so its maximum after the first orbit exceeds φ0 = 0.1.
        assert!(m.phi_after > 0.1 && m.phi_final <= m.phi_after);
        assert!(m.phi_half <= m.phi_final && m.theta_half <= m.theta_final);
    }
}
