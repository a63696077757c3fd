//! DOPRI5: the explicit Runge–Kutta pair of order 5(4) by Dormand and Prince, with 4th-order dense output.
//!
//! The coefficients and the step follow Hairer's `dopri5.f`: seven stages of
//! which the last is the first of the next step (FSAL), so an accepted step
//! costs six right-hand-side calls, and Shampine's dense output that needs
//! no extra calls.

use nalgebra::SVector;

use super::solution::{Interpolant, Solution};
use super::{Integrator, Options, Rhs, Scheme, System, Tol, drive};

pub(crate) const C2: f64 = 0.2;
pub(crate) const C3: f64 = 0.3;
pub(crate) const C4: f64 = 0.8;
pub(crate) const C5: f64 = 8.0 / 9.0;
pub(crate) const A21: f64 = 0.2;
pub(crate) const A31: f64 = 3.0 / 40.0;
pub(crate) const A32: f64 = 9.0 / 40.0;
pub(crate) const A41: f64 = 44.0 / 45.0;
pub(crate) const A42: f64 = -56.0 / 15.0;
pub(crate) const A43: f64 = 32.0 / 9.0;
pub(crate) const A51: f64 = 19372.0 / 6561.0;
pub(crate) const A52: f64 = -25360.0 / 2187.0;
pub(crate) const A53: f64 = 64448.0 / 6561.0;
pub(crate) const A54: f64 = -212.0 / 729.0;
pub(crate) const A61: f64 = 9017.0 / 3168.0;
pub(crate) const A62: f64 = -355.0 / 33.0;
pub(crate) const A63: f64 = 46732.0 / 5247.0;
pub(crate) const A64: f64 = 49.0 / 176.0;
pub(crate) const A65: f64 = -5103.0 / 18656.0;
pub(crate) const A71: f64 = 35.0 / 384.0;
pub(crate) const A73: f64 = 500.0 / 1113.0;
pub(crate) const A74: f64 = 125.0 / 192.0;
pub(crate) const A75: f64 = -2187.0 / 6784.0;
pub(crate) const A76: f64 = 11.0 / 84.0;
pub(crate) const E1: f64 = 71.0 / 57600.0;
pub(crate) const E3: f64 = -71.0 / 16695.0;
pub(crate) const E4: f64 = 71.0 / 1920.0;
pub(crate) const E5: f64 = -17253.0 / 339200.0;
pub(crate) const E6: f64 = 22.0 / 525.0;
pub(crate) const E7: f64 = -1.0 / 40.0;
pub(crate) const D1: f64 = -12715105075.0 / 11282082432.0;
pub(crate) const D3: f64 = 87487479700.0 / 32700410799.0;
pub(crate) const D4: f64 = -10690763975.0 / 1880347072.0;
pub(crate) const D5: f64 = 701980252875.0 / 199316789632.0;
pub(crate) const D6: f64 = -1453857185.0 / 822651844.0;
pub(crate) const D7: f64 = 69997945.0 / 29380423.0;

/// The DOPRI5 integrator: order 5 with an embedded order-4 error estimate and 4th-order dense output.
///
/// It is cheaper per step than [`Dop853`](super::Dop853) (six calls per
/// accepted step, dense output for free) and pays off at loose tolerances.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Dopri5 {
    /// The settings used for every run.
    pub options: Options,
}

impl Dopri5 {
    /// An integrator with the given settings.
    pub fn new(options: Options) -> Self {
        Self { options }
    }

    /// Integrates `sys` from `(nu0, x0)` to `nu1`; `nu1 < nu0` integrates backward.
    ///
    /// # Errors
    ///
    /// See [`Integrator::integrate`].
    pub fn integrate<const N: usize, S: System<N>>(
        &self,
        sys: &mut S,
        nu0: f64,
        nu1: f64,
        x0: SVector<f64, N>,
    ) -> Result<Solution<N>, super::IntegrationFailure<N>> {
        drive::<Stages<N>, S, N>(&self.options, sys, nu0, nu1, x0)
    }
}

impl Integrator for Dopri5 {
    fn integrate<const N: usize, S: System<N>>(
        &self,
        sys: &mut S,
        nu0: f64,
        nu1: f64,
        x0: SVector<f64, N>,
    ) -> Result<Solution<N>, super::IntegrationFailure<N>> {
        Dopri5::integrate(self, sys, nu0, nu1, x0)
    }
}

/// The stages of the last attempted step; `k[i]` is Hairer's stage `i + 1`.
#[derive(Debug, Clone)]
pub(crate) struct Stages<const N: usize> {
    h: f64,
    y: SVector<f64, N>,
    y_new: SVector<f64, N>,
    k: [SVector<f64, N>; 7],
}

impl<const N: usize> Scheme<N> for Stages<N> {
    const HINIT_ORDER: f64 = 5.0;
    const EXPO_BASE: f64 = 0.2;
    const BETA_WEIGHT: f64 = 0.75;
    const SAFETY: f64 = 0.9;
    const FAC_MIN: f64 = 0.2;
    const FAC_MAX: f64 = 10.0;
    const BETA: f64 = 0.04;

    fn new() -> Self {
        let z = SVector::zeros();
        Self {
            h: 0.0,
            y: z,
            y_new: z,
            k: [z; 7],
        }
    }

    #[inline]
    fn attempt<S: System<N>>(
        &mut self,
        f: &mut Rhs<'_, S, N>,
        nu: f64,
        y: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        h: f64,
        tol: Tol,
    ) -> (SVector<f64, N>, f64) {
        let y = *y;
        let k1 = *f0;
        let k2 = f.eval(nu + C2 * h, &(y + k1 * (h * A21)));
        let k3 = f.eval(nu + C3 * h, &(y + (k1 * A31 + k2 * A32) * h));
        let k4 = f.eval(nu + C4 * h, &(y + (k1 * A41 + k2 * A42 + k3 * A43) * h));
        let k5 = f.eval(
            nu + C5 * h,
            &(y + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h),
        );
        let k6 = f.eval(
            nu + h,
            &(y + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h),
        );
        let y_new = y + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h;
        // The FSAL stage is needed for the error estimate, so unlike DOP853
        // it is evaluated before the step is accepted.
        let k7 = f.eval(nu + h, &y_new);
        let e = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
        let sk = y.zip_map(&y_new, |a, b| tol.atol + tol.rtol * a.abs().max(b.abs()));
        let err = (e.component_div(&sk).norm_squared() / N as f64).sqrt();

        self.h = h;
        self.y = y;
        self.y_new = y_new;
        self.k = [k1, k2, k3, k4, k5, k6, k7];
        (y_new, err)
    }

    fn end_derivative<S: System<N>>(&mut self, _f: &mut Rhs<'_, S, N>) -> SVector<f64, N> {
        self.k[6]
    }

    fn interpolant<S: System<N>>(&mut self, _f: &mut Rhs<'_, S, N>) -> Interpolant<N> {
        let (h, y) = (self.h, self.y);
        let [k1, _, k3, k4, k5, k6, k7] = self.k;
        let ydiff = self.y_new - y;
        let bspl = k1 * h - ydiff;
        let c3 = ydiff - k7 * h - bspl;
        let c4 = (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h;
        Interpolant::Dopri5([y, ydiff, bspl, c3, c4])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector1;

    #[test]
    fn rows_sum_to_c_and_weights_are_consistent() {
        let rows = [
            (C2, A21),
            (C3, A31 + A32),
            (C4, A41 + A42 + A43),
            (C5, A51 + A52 + A53 + A54),
            (1.0, A61 + A62 + A63 + A64 + A65),
            (1.0, A71 + A73 + A74 + A75 + A76),
        ];
        for (c, sum) in rows {
            assert!((sum - c).abs() < 1e-14, "row with c = {c}: {sum}");
        }
        assert!((E1 + E3 + E4 + E5 + E6 + E7).abs() < 1e-15);
        // The dense-output weights vanish in sum, since the extension must
        // stay consistent whatever the stages are.
        assert!((D1 + D3 + D4 + D5 + D6 + D7).abs() < 1e-12);
    }

    fn fixed_step_error(n: usize) -> f64 {
        let mut sys = |nu: f64, x: &Vector1<f64>| x * nu.cos();
        let mut f = Rhs {
            sys: &mut sys,
            evals: 0,
        };
        let mut st = <Stages<1> as Scheme<1>>::new();
        let tol = Tol {
            rtol: 1.0,
            atol: 1.0,
        };
        let h = 6.0 / n as f64;
        let mut y = Vector1::new(1.0);
        for i in 0..n {
            let nu = h * i as f64;
            let f0 = f.eval(nu, &y);
            y = st.attempt(&mut f, nu, &y, &f0, h, tol).0;
        }
        (y[0] - 6f64.sin().exp()).abs()
    }

    #[test]
    fn global_error_scales_with_order_5() {
        let order = (fixed_step_error(40) / fixed_step_error(80)).log2();
        assert!((4.6..5.5).contains(&order), "observed order {order}");
    }
}
