//! The result of an integration: endpoints, statistics and the optional dense output.

use nalgebra::SVector;

/// Counters of one integration run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Number of calls of [`System::rhs`](super::System::rhs), including those for
    /// the initial-step estimate and for the dense output.
    pub rhs_evals: u64,
    /// Number of accepted steps.
    pub accepted: u64,
    /// Number of rejected steps, counting the first step too (Hairer's codes do
    /// not count rejections before the first acceptance) and counting steps
    /// rejected because the right-hand side returned NaN or an infinity.
    pub rejected: u64,
}

impl Stats {
    /// Attempted steps, accepted plus rejected; this is what `max_steps` limits.
    pub fn steps(&self) -> u64 {
        self.accepted + self.rejected
    }
}

/// The polynomial coefficients of one step's continuous extension.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Interpolant<const N: usize> {
    /// DOP853's 7th-order dense output, `CONT(1..8)` of Hairer's `dop853.f`.
    Dop853([SVector<f64, N>; 8]),
    /// DOPRI5's 4th-order dense output, `CONT(1..5)` of Hairer's `dopri5.f`.
    Dopri5([SVector<f64, N>; 5]),
}

impl<const N: usize> Interpolant<N> {
    /// Evaluates the extension at `s = (ν - ν_start) / h`, with `s` in [0, 1].
    pub(crate) fn eval(&self, s: f64) -> SVector<f64, N> {
        let s1 = 1.0 - s;
        match self {
            // This is CONTD8 of dop853.f, nested the same way so that the
            // rounding matches the reference implementation.
            Self::Dop853(c) => {
                let conmid = c[4] + (c[5] + (c[6] + c[7] * s) * s1) * s;
                c[0] + (c[1] + (c[2] + (c[3] + conmid * s1) * s) * s1) * s
            }
            // This is CONTD5 of dopri5.f.
            Self::Dopri5(c) => c[0] + (c[1] + (c[2] + (c[3] + c[4] * s1) * s) * s1) * s,
        }
    }

    /// True if every coefficient is finite, so that sampling cannot produce NaN.
    pub(crate) fn is_finite(&self) -> bool {
        // x·0 is ±0 for finite x and NaN otherwise: summing the products coefficient by
        // coefficient is vector arithmetic, and the sum is zero exactly when all are finite.
        let all = |c: &[SVector<f64, N>]| {
            let zero = SVector::<f64, N>::zeros();
            c.iter().fold(zero, |acc, v| acc + v * 0.0) == zero
        };
        match self {
            Self::Dop853(c) => all(c),
            Self::Dopri5(c) => all(c),
        }
    }
}

/// One accepted step with its continuous extension.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Segment<const N: usize> {
    /// ν at the start of the step.
    pub(crate) nu_start: f64,
    /// ν at the end of the step; equal to the next segment's `nu_start`.
    pub(crate) nu_end: f64,
    /// The step size used to build the interpolant (the parameter scale).
    pub(crate) h: f64,
    /// The interpolation coefficients.
    pub(crate) interp: Interpolant<N>,
}

/// The outcome of [`Solution::lookup`].
enum Lookup<const N: usize> {
    /// The answer, found without a search.
    Done(Option<SVector<f64, N>>),
    /// Search the segments for the first whose `dir · nu_end` is not below `key`.
    Search { dir: f64, key: f64 },
}

/// The trajectory computed by an integrator.
///
/// It always holds the initial and the last accepted state; with
/// [`Options::dense`](super::Options::dense) it also holds one interpolating
/// polynomial per accepted step, so that [`sample`](Self::sample) works at
/// every ν in the integrated range. A solution that came out of an
/// [`IntegrationFailure`](super::IntegrationFailure) is partial:
/// [`is_complete`](Self::is_complete) is false and [`last`](Self::last) is the
/// last good state, short of [`target`](Self::target).
#[derive(Debug, Clone, PartialEq)]
pub struct Solution<const N: usize> {
    pub(crate) nu0: f64,
    pub(crate) x0: SVector<f64, N>,
    pub(crate) target: f64,
    pub(crate) nu_last: f64,
    pub(crate) x_last: SVector<f64, N>,
    pub(crate) dense: bool,
    pub(crate) complete: bool,
    pub(crate) segments: Vec<Segment<N>>,
    pub(crate) stats: Stats,
}

impl<const N: usize> Solution<N> {
    /// A solution that so far holds only the initial state.
    pub(crate) fn start(nu0: f64, target: f64, x0: SVector<f64, N>, dense: bool) -> Self {
        Self {
            nu0,
            x0,
            target,
            nu_last: nu0,
            x_last: x0,
            dense,
            complete: false,
            segments: Vec::new(),
            stats: Stats::default(),
        }
    }

    /// The initial ν and state.
    pub fn first(&self) -> (f64, SVector<f64, N>) {
        (self.nu0, self.x0)
    }

    /// The last accepted ν and state: the end of the interval if the run is complete.
    pub fn last(&self) -> (f64, SVector<f64, N>) {
        (self.nu_last, self.x_last)
    }

    /// The end of the interval that was requested.
    pub fn target(&self) -> f64 {
        self.target
    }

    /// True only if the integration reached [`target`](Self::target).
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    /// True if dense output was recorded.
    pub fn is_dense(&self) -> bool {
        self.dense
    }

    /// Counters of the run (for a partial solution: up to the failure).
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Number of recorded dense-output segments (one per accepted step when dense).
    pub fn num_segments(&self) -> usize {
        self.segments.len()
    }

    /// The ν values at which steps ended, in integration order, starting with the initial ν.
    ///
    /// Without dense output only the two endpoints are known.
    pub fn step_nus(&self) -> Vec<f64> {
        if self.dense {
            std::iter::once(self.nu0)
                .chain(self.segments.iter().map(|s| s.nu_end))
                .collect()
        } else if self.nu_last == self.nu0 {
            vec![self.nu0]
        } else {
            vec![self.nu0, self.nu_last]
        }
    }

    /// The state at `nu`, or `None` if `nu` lies outside the integrated range.
    ///
    /// With dense output this evaluates the step's interpolating polynomial,
    /// found by binary search. Without dense output only the two endpoints
    /// are available and every interior `nu` gives `None`.
    pub fn sample(&self, nu: f64) -> Option<SVector<f64, N>> {
        match self.lookup(nu) {
            Lookup::Done(x) => x,
            Lookup::Search { dir, key } => {
                let i = self.segments.partition_point(|s| dir * s.nu_end < key);
                self.eval_in(i, nu)
            }
        }
    }

    /// [`sample`](Self::sample) for a `nu` at or past the one of the previous call, in the
    /// direction of integration, with `cursor` the segment that call found: the segment
    /// is found by walking on from there, which for evenly spaced samples is a step or
    /// two instead of a binary search over the whole run. The answer is the same, since
    /// every segment before the cursor ends before the previous `nu`.
    fn sample_from(&self, nu: f64, cursor: &mut usize) -> Option<SVector<f64, N>> {
        match self.lookup(nu) {
            Lookup::Done(x) => x,
            Lookup::Search { dir, key } => {
                while *cursor < self.segments.len() && dir * self.segments[*cursor].nu_end < key {
                    *cursor += 1;
                }
                self.eval_in(*cursor, nu)
            }
        }
    }

    /// What [`sample`](Self::sample) answers without a search (an endpoint, or `None`
    /// outside the dense range), or the key to search the segments for.
    fn lookup(&self, nu: f64) -> Lookup<N> {
        if nu == self.nu0 {
            return Lookup::Done(Some(self.x0));
        }
        if nu == self.nu_last {
            return Lookup::Done(Some(self.x_last));
        }
        if !self.dense || !nu.is_finite() {
            return Lookup::Done(None);
        }
        // Multiplying by the direction turns a backward run into an
        // increasing sequence, so one search serves both directions.
        let dir = if self.target >= self.nu0 { 1.0 } else { -1.0 };
        let key = dir * nu;
        if key < dir * self.nu0 || key > dir * self.nu_last {
            return Lookup::Done(None);
        }
        Lookup::Search { dir, key }
    }

    /// The dense output of segment `i` at `nu`.
    fn eval_in(&self, i: usize, nu: f64) -> Option<SVector<f64, N>> {
        let seg = self.segments.get(i)?;
        Some(seg.interp.eval((nu - seg.nu_start) / seg.h))
    }

    /// `k` samples evenly spaced from the initial ν to the last ν, both included.
    ///
    /// Returns `None` if some interior point cannot be sampled, i.e. when the
    /// solution has no dense output and `k > 2`. `k = 1` gives the initial state.
    pub fn sample_uniform(&self, k: usize) -> Option<Vec<(f64, SVector<f64, N>)>> {
        let span = self.nu_last - self.nu0;
        // The points advance in the direction of integration (ν0 + span·i/(k − 1) is
        // monotone in i under rounding too), so each search walks on from the last.
        let mut cursor = 0;
        (0..k)
            .map(|i| {
                // The last point is set exactly, since the rounded sum could
                // land just outside the range and sample to `None`.
                let nu = if i + 1 == k && k > 1 {
                    self.nu_last
                } else {
                    self.nu0 + span * (i as f64) / ((k - 1).max(1) as f64)
                };
                self.sample_from(nu, &mut cursor).map(|x| (nu, x))
            })
            .collect()
    }
}
