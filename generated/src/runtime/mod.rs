//! Hand-written numeric runtime: adaptive Dormand–Prince integrators for the emitted systems.
//!
//! The emitted code describes a first-order system `x' = f(ν, x)` by
//! implementing [`System`]; [`Dop853`] (order 8 with 7th-order dense output)
//! and [`Dopri5`] (order 5 with 4th-order dense output) integrate it with
//! Hairer's step-size control. Both return a [`Solution`] that can be sampled
//! anywhere in the integrated range, or an [`IntegrationFailure`] that keeps
//! the partial solution and says what went wrong at which ν.
//!
//! ```
//! use nalgebra::{SVector, Vector2};
//! use tethys_generated::runtime::{Dop853, Options};
//!
//! // The harmonic oscillator x'' = -x as a first-order system.
//! let mut sys = |_nu: f64, x: &SVector<f64, 2>| Vector2::new(x[1], -x[0]);
//! let opts = Options { rtol: 1e-12, atol: 1e-12, ..Options::default() };
//! let sol = Dop853::new(opts).integrate(&mut sys, 0.0, 1.0, Vector2::new(1.0, 0.0))?;
//! let (nu, x) = sol.last();
//! assert_eq!(nu, 1.0);
//! assert!((x[0] - 1f64.cos()).abs() < 1e-11);
//! assert!((sol.sample(0.5).unwrap()[0] - 0.5f64.cos()).abs() < 1e-11);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod dop853;
mod dopri5;
mod error;
pub mod mass;
mod solution;
mod trig;

use nalgebra::SVector;

pub use dop853::Dop853;
pub use dopri5::Dopri5;
pub use error::{IntegrationError, IntegrationFailure};
pub use solution::{Solution, Stats};
pub use trig::{sin_cos, sin_cos2};

use solution::{Interpolant, Segment};

/// A first-order system `x' = f(ν, x)` with a fixed-size state.
///
/// The independent variable is called ν (`nu`) because the project
/// integrates in true anomaly. `rhs` takes `&mut self` so that a system can
/// keep scratch space or counters without interior mutability.
///
/// Closures `FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>` implement this
/// trait; their parameter types usually need annotating, e.g.
/// `|nu: f64, x: &SVector<f64, 2>| ...`.
pub trait System<const N: usize> {
    /// Evaluates the right-hand side `f(ν, x)`.
    fn rhs(&mut self, nu: f64, x: &SVector<f64, N>) -> SVector<f64, N>;
}

impl<const N: usize, F> System<N> for F
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    fn rhs(&mut self, nu: f64, x: &SVector<f64, N>) -> SVector<f64, N> {
        self(nu, x)
    }
}

/// Settings of an integration run.
///
/// The controller parameters (`safety`, `fac_min`, `fac_max`, `beta`) are
/// `None` by default, which selects the defaults of Hairer's codes for the
/// chosen method (DOP853: 0.9, 0.333, 6, 0; DOPRI5: 0.9, 0.2, 10, 0.04).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Relative tolerance; must be finite and at least 10·ε ≈ 2.2e-15.
    pub rtol: f64,
    /// Absolute tolerance; must be finite and positive, since a zero `atol`
    /// divides by zero when a component passes through 0.
    pub atol: f64,
    /// The maximum number of attempted (accepted plus rejected) steps.
    pub max_steps: usize,
    /// The first step size; its sign is ignored. `None` estimates it as
    /// Hairer's `HINIT` does.
    pub h_init: Option<f64>,
    /// The largest step size; `None` means the length of the interval.
    pub h_max: Option<f64>,
    /// The smallest step size the controller may ask for before the run
    /// fails with [`IntegrationError::StepSizeUnderflow`]. Independently of
    /// it, a step below 10·ε·|ν| always counts as an underflow.
    pub h_min: f64,
    /// Safety factor of the step-size formula, in (1e-4, 1).
    pub safety: Option<f64>,
    /// Lower bound of `h_new / h`, in (0, 1].
    pub fac_min: Option<f64>,
    /// Upper bound of `h_new / h`, at least 1.
    pub fac_max: Option<f64>,
    /// Lund stabilisation (the PI part of the controller), in [0, 0.2].
    pub beta: Option<f64>,
    /// Record the dense output (one interpolating polynomial per step). When
    /// false, DOP853 saves three right-hand-side calls per step and the
    /// solution holds only the endpoints.
    pub dense: bool,
}

impl Default for Options {
    /// Tolerances suited to the project's libration problems, dense output on.
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 1e-12,
            max_steps: 100_000,
            h_init: None,
            h_max: None,
            h_min: 0.0,
            safety: None,
            fac_min: None,
            fac_max: None,
            beta: None,
            dense: true,
        }
    }
}

impl Options {
    /// The defaults with the given tolerances.
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol,
            ..Self::default()
        }
    }
}

/// Something that integrates a [`System`] over an interval; implemented by [`Dop853`] and [`Dopri5`].
pub trait Integrator {
    /// Integrates `sys` from `(nu0, x0)` to `nu1`, forward or backward.
    ///
    /// # Errors
    ///
    /// Returns an [`IntegrationFailure`] with the partial solution when the
    /// options or inputs are invalid, the step size underflows, the
    /// right-hand side becomes non-finite, or the step limit is reached.
    fn integrate<const N: usize, S: System<N>>(
        &self,
        sys: &mut S,
        nu0: f64,
        nu1: f64,
        x0: SVector<f64, N>,
    ) -> Result<Solution<N>, IntegrationFailure<N>>;
}

/// A [`System`] with a call counter, so that [`Stats::rhs_evals`] is exact.
pub(crate) struct Rhs<'a, S, const N: usize> {
    sys: &'a mut S,
    evals: u64,
}

impl<S: System<N>, const N: usize> Rhs<'_, S, N> {
    #[inline(always)]
    pub(crate) fn eval(&mut self, nu: f64, x: &SVector<f64, N>) -> SVector<f64, N> {
        self.evals += 1;
        self.sys.rhs(nu, x)
    }
}

/// The two tolerances, passed together to the error norms.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tol {
    pub(crate) rtol: f64,
    pub(crate) atol: f64,
}

/// One embedded Runge–Kutta pair with its dense output, as used by [`drive`].
///
/// A scheme keeps the stages of the step it attempted last, so that
/// `end_derivative` and `interpolant` can reuse them after acceptance.
pub(crate) trait Scheme<const N: usize> {
    /// The order `IORD` in the initial-step formula of `HINIT`.
    const HINIT_ORDER: f64;
    /// `EXPO1 = BASE - beta * BETA_WEIGHT` is the error exponent of the controller.
    const EXPO_BASE: f64;
    /// See [`Self::EXPO_BASE`].
    const BETA_WEIGHT: f64;
    /// Hairer's default safety factor.
    const SAFETY: f64;
    /// Hairer's default `FAC1`.
    const FAC_MIN: f64;
    /// Hairer's default `FAC2`.
    const FAC_MAX: f64;
    /// Hairer's default `BETA`.
    const BETA: f64;

    /// A scheme with zeroed stage storage.
    fn new() -> Self;

    /// Attempts a step of size `h` from `(nu, y)` where `f0 = f(nu, y)`.
    ///
    /// Returns the new state and the scaled error norm (accept if <= 1).
    fn attempt<S: System<N>>(
        &mut self,
        f: &mut Rhs<'_, S, N>,
        nu: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        h: f64,
        tol: Tol,
    ) -> (SVector<f64, N>, f64);

    /// `f` at the end of the last attempted step, reusing a stage when the pair is FSAL.
    fn end_derivative<S: System<N>>(&mut self, f: &mut Rhs<'_, S, N>) -> SVector<f64, N>;

    /// The dense output of the last attempted step; must follow `end_derivative`.
    fn interpolant<S: System<N>>(&mut self, f: &mut Rhs<'_, S, N>) -> Interpolant<N>;
}

/// The validated settings, with the method's defaults filled in.
#[derive(Debug, Clone, Copy)]
struct Params {
    tol: Tol,
    max_steps: u64,
    h_init: Option<f64>,
    h_max: f64,
    h_min: f64,
    safety: f64,
    fac_min: f64,
    fac_max: f64,
    beta: f64,
}

impl Params {
    fn resolve<M: Scheme<N>, const N: usize>(
        o: &Options,
        nu0: f64,
        nu1: f64,
        x0: &SVector<f64, N>,
    ) -> Result<Self, IntegrationError> {
        let bad = |name: String, value: f64, expected: &'static str| {
            Err(IntegrationError::InvalidOptions {
                name,
                value,
                expected,
                nu: nu0,
                state: x0.iter().copied().collect(),
            })
        };
        let min_rtol = 10.0 * f64::EPSILON;
        if !nu0.is_finite() {
            return bad("nu0".into(), nu0, "a finite start of the interval");
        }
        if !nu1.is_finite() {
            return bad("nu1".into(), nu1, "a finite end of the interval");
        }
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return bad(format!("x0[{i}]"), x0[i], "a finite initial state");
        }
        if !(o.rtol.is_finite() && o.rtol >= min_rtol) {
            return bad("rtol".into(), o.rtol, "a finite value >= 2.2e-15 (10·ε)");
        }
        if !(o.atol.is_finite() && o.atol > 0.0) {
            return bad("atol".into(), o.atol, "a finite value > 0");
        }
        if o.max_steps == 0 {
            return bad("max_steps".into(), 0.0, "at least 1");
        }
        if let Some(h) = o.h_init
            && !(h.is_finite() && h != 0.0)
        {
            return bad("h_init".into(), h, "a finite, nonzero step size");
        }
        if let Some(h) = o.h_max
            && !(h.is_finite() && h > 0.0)
        {
            return bad("h_max".into(), h, "a finite value > 0");
        }
        if !(o.h_min.is_finite() && o.h_min >= 0.0) {
            return bad("h_min".into(), o.h_min, "a finite value >= 0");
        }
        let safety = o.safety.unwrap_or(M::SAFETY);
        if !(safety > 1e-4 && safety < 1.0) {
            return bad("safety".into(), safety, "a value in (1e-4, 1)");
        }
        let fac_min = o.fac_min.unwrap_or(M::FAC_MIN);
        if !(fac_min > 0.0 && fac_min <= 1.0) {
            return bad("fac_min".into(), fac_min, "a value in (0, 1]");
        }
        let fac_max = o.fac_max.unwrap_or(M::FAC_MAX);
        if !(fac_max.is_finite() && fac_max >= 1.0) {
            return bad("fac_max".into(), fac_max, "a finite value >= 1");
        }
        let beta = o.beta.unwrap_or(M::BETA);
        if !(0.0..=0.2).contains(&beta) {
            return bad("beta".into(), beta, "a value in [0, 0.2]");
        }
        // A zero-length interval has no natural maximum step; any positive
        // value does since no step is taken.
        let span = (nu1 - nu0).abs();
        let h_max = o.h_max.unwrap_or(if span > 0.0 { span } else { 1.0 });
        Ok(Self {
            tol: Tol {
                rtol: o.rtol,
                atol: o.atol,
            },
            max_steps: o.max_steps as u64,
            h_init: o.h_init,
            h_max,
            h_min: o.h_min,
            safety,
            fac_min,
            fac_max,
            beta,
        })
    }
}

/// Hairer's step-size controller with Lund stabilisation (`dop853.f`, `dopri5.f`).
#[derive(Debug, Clone, Copy)]
struct Controller {
    expo1: f64,
    beta: f64,
    /// `1 / fac_min`: the largest allowed `h / h_new`.
    facc1: f64,
    /// `1 / fac_max`: the smallest allowed `h / h_new`.
    facc2: f64,
    safety: f64,
    facold: f64,
    h_max: f64,
    posneg: f64,
    /// True if the previous attempt was rejected; then the next step may not grow.
    reject: bool,
}

impl Controller {
    fn new<M: Scheme<N>, const N: usize>(p: &Params, posneg: f64) -> Self {
        Self {
            expo1: M::EXPO_BASE - p.beta * M::BETA_WEIGHT,
            beta: p.beta,
            facc1: 1.0 / p.fac_min,
            facc2: 1.0 / p.fac_max,
            safety: p.safety,
            facold: 1e-4,
            h_max: p.h_max,
            posneg,
            reject: false,
        }
    }

    /// err^expo1, the error's share of the step-size factor.
    ///
    /// DOP853 with β = 0 has expo1 = 1/8, and three square roots take a few cycles each
    /// where `powf` takes tens, on every step. They may differ from `powf` in the last
    /// bit, which moves the next step size by an ulp: a heuristic choice, not part of
    /// any result's accuracy, and the paper report and the step counts come out the same.
    #[inline]
    fn err_pow(&self, err: f64) -> f64 {
        if self.expo1 == 0.125 {
            err.sqrt().sqrt().sqrt()
        } else {
            err.powf(self.expo1)
        }
    }

    /// The next step size after accepting a step of size `h` with error `err`.
    fn accept(&mut self, err: f64, h: f64) -> f64 {
        let fac11 = self.err_pow(err);
        // DOP853's default β = 0 makes the divisor facold⁰ = 1 exactly; skipping the
        // second `powf` of every step then changes no bit.
        let fac = if self.beta == 0.0 {
            fac11
        } else {
            fac11 / self.facold.powf(self.beta)
        };
        let fac = self.facc2.max(self.facc1.min(fac / self.safety));
        let mut h_new = h / fac;
        self.facold = err.max(1e-4);
        if h_new.abs() > self.h_max {
            h_new = self.posneg * self.h_max;
        }
        if self.reject {
            h_new = self.posneg * h_new.abs().min(h.abs());
        }
        self.reject = false;
        h_new
    }

    /// The retry step size after rejecting a step of size `h` with error `err > 1`.
    fn reject(&mut self, err: f64, h: f64) -> f64 {
        let fac11 = self.err_pow(err);
        self.reject = true;
        h / self.facc1.min(fac11 / self.safety)
    }

    /// The retry step size after a step produced NaN or an infinity.
    ///
    /// No error estimate exists then, so the step shrinks by the largest
    /// allowed factor, as if the error had been huge.
    fn reject_non_finite(&mut self, h: f64) -> f64 {
        self.reject = true;
        h / self.facc1
    }
}

/// True if every component is finite.
///
/// x·0 is ±0 for finite x and NaN for an infinity or NaN, so the sum of the products is
/// zero exactly when all are finite: one pass of vector arithmetic and one comparison
/// instead of a branch per component.
fn all_finite<const N: usize>(v: &SVector<f64, N>) -> bool {
    (v * 0.0).sum() == 0.0
}

/// The initial step size, as Hairer's `HINIT` computes it.
///
/// It chooses `h` so that an explicit Euler step is small relative to the
/// tolerances and `h^order · max(|f0|, |f'|) = 0.01`. It costs one call of `f`.
fn hinit<S: System<N>, const N: usize>(
    f: &mut Rhs<'_, S, N>,
    nu: f64,
    y: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    posneg: f64,
    order: f64,
    p: &Params,
) -> f64 {
    let sk = y.map(|yi| p.tol.atol + p.tol.rtol * yi.abs());
    let dnf = f0.component_div(&sk).norm_squared();
    let dny = y.component_div(&sk).norm_squared();
    let h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    let h = posneg * h.min(p.h_max);
    let y1 = y + f0 * h;
    let f1 = f.eval(nu + h, &y1);
    if !all_finite(&f1) {
        // The Euler probe already left the domain of f, so no curvature
        // estimate exists; a much smaller step lets the controller take over.
        return h * 1e-3;
    }
    let der2 = (f1 - f0).component_div(&sk).norm() / h;
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        1e-6_f64.max(h.abs() * 1e-3)
    } else {
        (0.01 / der12).powf(1.0 / order)
    };
    posneg * (100.0 * h.abs()).min(h1).min(p.h_max)
}

/// Segments reserved at the first step: a 20-orbit run keeps 700 to 1,300 (the paper
/// report's 78 runs), which then fit without a copy. Pages that no segment reaches are
/// never touched, so a shorter run costs no more memory than it uses.
const FIRST_SEGMENTS: usize = 2048;

/// Makes room for one more segment, growing the vector fourfold (from
/// [`FIRST_SEGMENTS`]) when it is full.
///
/// A 20-orbit run of a 12-state system keeps about a thousand segments of 0.8 kB. The
/// doubling of `Vec::push` copied each run's dense output about once more and faulted in
/// the pages of every copy; a fourfold step from 256 still copied 256 or 1,280 segments
/// in each run of the report (13 million instructions of its 1.078 billion).
fn reserve_segment<T>(v: &mut Vec<T>) {
    if v.len() == v.capacity() {
        v.reserve(if v.is_empty() {
            FIRST_SEGMENTS
        } else {
            3 * v.len()
        });
    }
}

/// The integration loop shared by all schemes; it follows `DOPCOR` / `DP86CO` of Hairer's codes.
pub(crate) fn drive<M: Scheme<N>, S: System<N>, const N: usize>(
    options: &Options,
    sys: &mut S,
    nu0: f64,
    nu1: f64,
    x0: SVector<f64, N>,
) -> Result<Solution<N>, IntegrationFailure<N>> {
    let mut sol = Solution::start(nu0, nu1, x0, options.dense);
    let p = match Params::resolve::<M, N>(options, nu0, nu1, &x0) {
        Ok(p) => p,
        Err(error) => {
            return Err(IntegrationFailure {
                error,
                partial: Box::new(sol),
            });
        }
    };
    if nu0 == nu1 {
        sol.complete = true;
        return Ok(sol);
    }

    let posneg = if nu1 > nu0 { 1.0 } else { -1.0 };
    let mut f = Rhs { sys, evals: 0 };
    let mut stats = Stats::default();
    let mut scheme = M::new();
    let mut nu = nu0;
    let mut y = x0;

    // Every exit goes through this, so that the partial solution always
    // carries the last good state and the counters up to the failure.
    let finish = |mut sol: Solution<N>,
                  stats: Stats,
                  nu: f64,
                  y: SVector<f64, N>,
                  error: Option<IntegrationError>| {
        sol.nu_last = nu;
        sol.x_last = y;
        sol.stats = stats;
        match error {
            None => {
                sol.complete = true;
                Ok(sol)
            }
            Some(error) => Err(IntegrationFailure {
                error,
                partial: Box::new(sol),
            }),
        }
    };
    let state = |y: &SVector<f64, N>| y.iter().copied().collect::<Vec<f64>>();

    let mut f0 = f.eval(nu, &y);
    if !all_finite(&f0) {
        stats.rhs_evals = f.evals;
        let error = IntegrationError::NonFiniteState {
            nu,
            h: 0.0,
            state: state(&y),
        };
        return finish(sol, stats, nu, y, Some(error));
    }
    let mut h = match p.h_init {
        Some(h) => posneg * h.abs().min(p.h_max),
        None => hinit(&mut f, nu, &y, &f0, posneg, M::HINIT_ORDER, &p),
    };
    let mut ctl = Controller::new::<M, N>(&p, posneg);
    // True while the latest rejections were caused by NaN or infinities, so
    // that an underflow caused by them is reported as what it is.
    let mut non_finite = false;

    loop {
        stats.rhs_evals = f.evals;
        if stats.steps() >= p.max_steps {
            let error = IntegrationError::StepLimitExceeded {
                nu,
                target: nu1,
                max_steps: options.max_steps,
                state: state(&y),
            };
            return finish(sol, stats, nu, y, Some(error));
        }
        // Hairer's test `0.1·|h| <= ε·|ν|`: below it ν + h rounds to
        // (nearly) ν and the step makes no progress.
        // The smallest normal f64 is part of the floor so that a step that
        // underflowed to zero (as on an interval of 1e-300) reports a floor
        // it actually failed to reach.
        let h_floor = p
            .h_min
            .max(10.0 * f64::EPSILON * nu.abs())
            .max(f64::MIN_POSITIVE);
        if h.abs() <= 10.0 * f64::EPSILON * nu.abs() || h.abs() < h_floor {
            let error = if non_finite {
                IntegrationError::NonFiniteState {
                    nu,
                    h,
                    state: state(&y),
                }
            } else {
                IntegrationError::StepSizeUnderflow {
                    nu,
                    h,
                    h_floor,
                    state: state(&y),
                }
            };
            return finish(sol, stats, nu, y, Some(error));
        }
        // Stretching the last step by up to 1% avoids a tiny final step.
        let last = (nu + 1.01 * h - nu1) * posneg > 0.0;
        if last {
            h = nu1 - nu;
        }

        let (y_new, err) = scheme.attempt(&mut f, nu, &y, &f0, h, p.tol);
        if !(err.is_finite() && all_finite(&y_new)) {
            h = ctl.reject_non_finite(h);
            stats.rejected += 1;
            non_finite = true;
            continue;
        }
        if err > 1.0 {
            h = ctl.reject(err, h);
            stats.rejected += 1;
            non_finite = false;
            continue;
        }
        let f1 = scheme.end_derivative(&mut f);
        if !all_finite(&f1) {
            h = ctl.reject_non_finite(h);
            stats.rejected += 1;
            non_finite = true;
            continue;
        }
        // The last step ends exactly at nu1, not at the rounded nu + h.
        let nu_new = if last { nu1 } else { nu + h };
        if options.dense {
            reserve_segment(&mut sol.segments);
            let interp = scheme.interpolant(&mut f);
            if !interp.is_finite() {
                h = ctl.reject_non_finite(h);
                stats.rejected += 1;
                non_finite = true;
                continue;
            }
            sol.segments.push(Segment {
                nu_start: nu,
                nu_end: nu_new,
                h,
                interp,
            });
        }
        let h_next = ctl.accept(err, h);
        stats.accepted += 1;
        non_finite = false;
        nu = nu_new;
        y = y_new;
        f0 = f1;
        if last {
            stats.rhs_evals = f.evals;
            return finish(sol, stats, nu, y, None);
        }
        h = h_next;
    }
}

#[cfg(test)]
mod tests;
