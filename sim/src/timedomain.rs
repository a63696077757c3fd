//! The time-domain six-coordinate system with prescribed S(t), L(t) against the
//! satellite approximation (1.8), and the control forces Q_S, Q_L it needs.
//!
//! `orbit_libration` is Lagrange's equations (1.5) for R, ν, θ, φ in time t, with S, L
//! and their rates as inputs; `controls` is the solution of the S and L equations of
//! (1.5) for Q_S, Q_L. Both are emitted from `model/models/tss.model`.
//!
//! **The orbit.** The paper's circular orbit of the mass centre at 400 km above Earth's
//! equatorial radius: f = μ⊕ = 3.986004418·10¹⁴ m³/s², R0 = 6378.137 km + 400 km,
//! h = √(f R0) (a circular orbit, (1.6) with e = 0), so ω = h/R0² = √(f/R0³) and one
//! orbit lasts 2π/ω ≈ 5554 s.
//!
//! **S(t), L(t).** The profiles of `tethys_model::deploy` are functions of the true
//! anomaly. On the unperturbed circular orbit ν = ωt, so the time-domain inputs are
//! S(t) = S(ωt), Ṡ = ω S′(ωt), S̈ = ω² S″(ωt), and the same for L; the deployment lasts
//! t_f = ν_f/ω. The six-coordinate system is then free to let its own ν(t) drift
//! away from ωt, and its R(t) away from R0: that is the perturbation of the orbit by the
//! tether that (1.8) leaves out.
//!
//! **Scaling.** The state is integrated in τ = ωt with the components
//! (R/R0, Ṙ/(R0ω), ν, ν̇/ω, θ, θ̇/ω, φ, φ̇/ω), all of order one, so that DOP853's
//! scalar tolerances mean the same for every component; the right-hand side is the
//! emitted one, in SI units, rescaled.

use crate::cases::Case;
use crate::last::Last;
use crate::simulate::{self, InitialState};
use anyhow::{Context, Result, anyhow, bail};
use nalgebra::SVector;
use std::f64::consts::PI;
use tethys_generated::emitted::tss::{controls, orbit_libration};
use tethys_generated::runtime::{Dop853, Options, Solution, System};
use tethys_model::deploy::ProfileState;

/// Earth's gravitational parameter f = GM⊕, m³/s².
pub const EARTH_MU: f64 = 3.986_004_418e14;
/// Earth's equatorial radius, m.
pub const EARTH_RADIUS: f64 = 6.378_137e6;
/// The altitude of the paper's circular orbit in this study, m.
pub const ALTITUDE: f64 = 400.0e3;

/// A circular Kepler orbit of the mass centre: f, R0, h and ω.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// The gravitational parameter f of (1.4), m³/s².
    pub f: f64,
    /// The orbit radius R0, m.
    pub r0: f64,
    /// The specific angular momentum h = R²ν̇ of (1.6), m²/s.
    pub h: f64,
    /// The angular rate ω = h/R0², rad/s.
    pub omega: f64,
}

impl Orbit {
    /// The circular orbit of radius `r0` about a body of parameter `f`.
    pub fn circular(f: f64, r0: f64) -> Self {
        let h = (f * r0).sqrt();
        Self {
            f,
            r0,
            h,
            omega: h / (r0 * r0),
        }
    }

    /// The 400 km circular orbit of this study.
    pub fn leo_400km() -> Self {
        Self::circular(EARTH_MU, EARTH_RADIUS + ALTITUDE)
    }

    /// The orbital period 2π/ω, s.
    pub fn period(&self) -> f64 {
        2.0 * PI / self.omega
    }
}

/// The time-domain inputs at t = τ/ω: S, Ṡ, S̈, L, L̇, L̈ from the ν-profile at ν = τ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeInputs {
    /// S(t), m.
    pub s: f64,
    /// Ṡ = ω S′, m/s.
    pub s_dot: f64,
    /// S̈ = ω² S″, m/s².
    pub s_ddot: f64,
    /// L(t), m.
    pub l: f64,
    /// L̇ = ω L′, m/s.
    pub l_dot: f64,
    /// L̈ = ω² L″, m/s².
    pub l_ddot: f64,
}

impl TimeInputs {
    /// Maps a ν-profile state to time derivatives on the circular orbit ν = ωt.
    pub fn from_profile(st: &ProfileState, omega: f64) -> Self {
        Self {
            s: st.s,
            s_dot: omega * st.ds,
            s_ddot: omega * omega * st.d2s,
            l: st.l,
            l_dot: omega * st.dl,
            l_ddot: omega * omega * st.d2l,
        }
    }

    /// The inputs of the emitted `orbit_libration`.
    pub fn orbit(&self) -> orbit_libration::InputValues {
        orbit_libration::InputValues {
            l: self.l,
            l_dot: self.l_dot,
            s: self.s,
            s_dot: self.s_dot,
        }
    }

    /// The inputs of the emitted `controls`.
    pub fn controls(&self) -> controls::InputValues {
        controls::InputValues {
            l: self.l,
            l_ddot: self.l_ddot,
            l_dot: self.l_dot,
            s: self.s,
            s_ddot: self.s_ddot,
        }
    }
}

/// One case of the prescribed-motion study on one orbit.
#[derive(Debug, Clone, Copy)]
pub struct TimeDomain<'a> {
    /// The scheme, mode and law, with its ν-profile.
    pub case: &'a Case,
    /// The circular orbit ν = ωt that maps the ν-profile to time.
    pub orbit: Orbit,
}

impl TimeDomain<'_> {
    /// The inputs at τ = ωt, or an error outside [0, ν_f] or where the profile fails.
    pub fn inputs(&self, tau: f64) -> Result<TimeInputs> {
        let st = self
            .case
            .profile
            .state(tau)
            .with_context(|| format!("S, L of {} at ν = ωt = {tau}", self.case.name()))?;
        Ok(TimeInputs::from_profile(&st, self.orbit.omega))
    }

    /// The parameters of `orbit_libration`: no non-potential forces on R, ν, θ, φ.
    pub fn orbit_params(&self) -> orbit_libration::Params {
        let p = self.case.profile.params();
        orbit_libration::Params {
            f: self.orbit.f,
            m: p.m(),
            mu2: p.mu2(),
            q_nu: 0.0,
            q_phi: 0.0,
            q_r: 0.0,
            q_theta: 0.0,
            rho: p.rho(),
        }
    }

    /// The parameters of `controls`.
    pub fn control_params(&self) -> controls::Params {
        let p = self.case.profile.params();
        controls::Params {
            f: self.orbit.f,
            m: p.m(),
            mu2: p.mu2(),
            rho: p.rho(),
        }
    }

    /// The SI state (R, Ṙ, ν, ν̇, θ, θ̇, φ, φ̇) of a scaled state.
    pub fn unscale(&self, y: &SVector<f64, 8>) -> SVector<f64, 8> {
        let (r0, w) = (self.orbit.r0, self.orbit.omega);
        SVector::from([
            y[0] * r0,
            y[1] * r0 * w,
            y[2],
            y[3] * w,
            y[4],
            y[5] * w,
            y[6],
            y[7] * w,
        ])
    }

    /// The scaled initial state: R = R0, Ṙ = 0, ν = 0, ν̇ = ω (the circular orbit), and the
    /// libration state with θ̇ = ω θ′, φ̇ = ω φ′ (ν̇ = ω at t = 0).
    pub fn initial(&self, x0: InitialState) -> SVector<f64, 8> {
        SVector::from([1.0, 0.0, 0.0, 1.0, x0.theta, x0.dtheta, x0.phi, x0.dphi])
    }

    /// Q_S, Q_L in newtons at τ on a scaled state, with the inputs `u` at τ.
    pub fn controls_at(&self, tau: f64, y: &SVector<f64, 8>, u: &TimeInputs) -> Result<[f64; 2]> {
        let q = controls::eval(
            tau / self.orbit.omega,
            &self.unscale(y),
            &self.control_params(),
            &u.controls(),
        );
        if !(q[0].is_finite() && q[1].is_finite()) {
            bail!(
                "Q_S, Q_L of {} are not finite at t = {} s",
                self.case.name(),
                tau / self.orbit.omega
            );
        }
        Ok(q)
    }

    /// Integrates `orbit_libration` over the whole deployment, τ ∈ [0, ν_f].
    pub fn integrate(&self, x0: InitialState, rtol: f64, atol: f64) -> Result<Solution<8>> {
        let td = *self;
        let mut sys = Scaled {
            td,
            params: self.orbit_params(),
            // The profile's own `Option`, not `inputs(tau).ok()`: that wrapped every
            // stage's S, L in an error context (anyhow's `with_context`, a call that does
            // not inline, 1.9 million instructions over the report) only to drop it.
            inputs: Last::new(move |tau| {
                let st = td.case.profile.state(tau).ok()?;
                Some(TimeInputs::from_profile(&st, td.orbit.omega))
            }),
        };
        let mut opts = Options::with_tolerances(rtol, atol);
        opts.max_steps = simulate::DEFAULT_MAX_STEPS;
        Dop853::new(opts)
            .integrate(&mut sys, 0.0, self.case.nu_f(), self.initial(x0))
            .map_err(|f| {
                let raw = f.error.state();
                let si: Vec<f64> = if raw.len() == 8 {
                    self.unscale(&SVector::from_column_slice(raw)).as_slice().to_vec()
                } else {
                    raw.to_vec()
                };
                anyhow!(
                    "integration of orbit_libration for {} failed at t = {} s (\"ν\" below is τ = ωt): {}; \
                     the last good state there is {}",
                    self.case.name(),
                    f.error.nu() / self.orbit.omega,
                    f.error,
                    simulate::named_state(
                        &["R", "Ṙ", "ν", "ν̇", "θ", "θ̇", "φ", "φ̇"],
                        &si
                    )
                )
            })
    }
}

/// q̈ = M⁻¹F of `orbit_libration` by a Cholesky factorisation, or `None` where M is not
/// positive definite.
///
/// M is the Hessian of the kinetic energy in the velocities, symmetric and positive
/// definite wherever the system is regular, so Cholesky applies and costs about half
/// the general LU with pivoting of the emitted `accelerations`; the test
/// `cholesky_matches_the_emitted_lu` checks that both give the same q̈.
pub fn accelerations(
    t: f64,
    x: &SVector<f64, 8>,
    p: &orbit_libration::Params,
    u: &orbit_libration::InputValues,
) -> Option<SVector<f64, 4>> {
    let m = orbit_libration::mass_matrix(t, x, p, u);
    Some(m.cholesky()?.solve(&orbit_libration::forces(t, x, p, u)))
}

/// `orbit_libration` in τ = ωt with the scaled state.
struct Scaled<'a, F> {
    td: TimeDomain<'a>,
    params: orbit_libration::Params,
    /// The inputs at τ, `None` where the profile failed, kept for the repeat call at
    /// τ + h that DOP853 makes in every accepted step.
    inputs: Last<Option<TimeInputs>, F>,
}

impl<F: FnMut(f64) -> Option<TimeInputs>> System<8> for Scaled<'_, F> {
    fn rhs(&mut self, tau: f64, y: &SVector<f64, 8>) -> SVector<f64, 8> {
        let (r0, w) = (self.td.orbit.r0, self.td.orbit.omega);
        // A failure of the profile becomes NaN, which the integrator reports as a
        // non-finite state with the last good τ and state.
        let Some(u) = self.inputs.at(tau) else {
            return SVector::repeat(f64::NAN);
        };
        let x = self.td.unscale(y);
        let Some(a) = accelerations(tau / w, &x, &self.params, &u.orbit()) else {
            return SVector::repeat(f64::NAN);
        };
        let w2 = w * w;
        SVector::from([
            y[1],
            a[0] / (r0 * w2),
            y[3],
            a[1] / w2,
            y[5],
            a[2] / w2,
            y[7],
            a[3] / w2,
        ])
    }
}

/// One sample of the comparison, at t = τ/ω.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// The number of orbits N = τ/2π.
    pub n: f64,
    /// Time t, s.
    pub t: f64,
    /// (R − R0)/R0.
    pub r_rel: f64,
    /// ν − ωt, rad.
    pub nu_drift: f64,
    /// θ of the six-coordinate system.
    pub theta: f64,
    /// φ of the six-coordinate system.
    pub phi: f64,
    /// θ of (1.8) at ν = ωt.
    pub theta_18: f64,
    /// φ of (1.8) at ν = ωt.
    pub phi_18: f64,
    /// Q_S, N.
    pub q_s: f64,
    /// Q_L, N.
    pub q_l: f64,
}

/// The comparison of one case: extremes over the run and the samples.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// ε = max S²A/R0², the tether's moment of inertia over the orbit's, per unit mass.
    pub eps_max: f64,
    /// max |θ − θ_(1.8)|.
    pub max_dtheta: f64,
    /// max |φ − φ_(1.8)|.
    pub max_dphi: f64,
    /// max |θ(t) − θ_(1.8)(ν(t))|: the difference at equal true anomaly rather than equal time.
    pub max_dtheta_same_nu: f64,
    /// max |φ(t) − φ_(1.8)(ν(t))|.
    pub max_dphi_same_nu: f64,
    /// max |R − R0|/R0.
    pub max_r_rel: f64,
    /// max |ν − ωt|.
    pub max_nu_drift: f64,
    /// (min, max) of Q_S, N.
    pub q_s: (f64, f64),
    /// (min, max) of Q_L, N.
    pub q_l: (f64, f64),
    /// RHS calls of the six-coordinate run.
    pub rhs_evals: u64,
    /// The samples, evenly spaced in t from 0 to t_f.
    pub rows: Vec<Row>,
}

/// Integrates the six-coordinate system over the case's deployment and compares it at
/// `k` times with `sat`, the dense output of the (1.8) run (e = 0, Q̃ = 0) of the same case
/// from the same `x0`.
pub fn compare(
    case: &Case,
    orbit: Orbit,
    x0: InitialState,
    (rtol, atol): (f64, f64),
    k: usize,
    sat: &dyn Fn(f64) -> Option<SVector<f64, 4>>,
) -> Result<Comparison> {
    if k < 2 {
        bail!("the comparison needs at least 2 samples, got {k}");
    }
    if sat(0.0) != Some(SVector::from(x0.to_array())) || sat(case.nu_f()).is_none() {
        bail!(
            "the (1.8) run given for {} does not start from the same state or end at ν_f",
            case.name()
        );
    }
    let td = TimeDomain { case, orbit };
    let sol = td.integrate(x0, rtol, atol)?;
    let samples = sol
        .sample_uniform(k)
        .context("the time-domain solution has no dense output")?;
    let nu_f = case.nu_f();
    let mut c = Comparison {
        eps_max: 0.0,
        max_dtheta: 0.0,
        max_dphi: 0.0,
        max_dtheta_same_nu: 0.0,
        max_dphi_same_nu: 0.0,
        max_r_rel: 0.0,
        max_nu_drift: 0.0,
        q_s: (f64::MAX, f64::MIN),
        q_l: (f64::MAX, f64::MIN),
        rhs_evals: sol.stats().rhs_evals,
        rows: Vec::with_capacity(k),
    };
    let p = case.profile.params();
    for (tau, y) in samples {
        let s18 = sat(tau).with_context(|| format!("(1.8) has no state at ν = {tau}"))?;
        let u = td.inputs(tau)?;
        let q = td.controls_at(tau, &y, &u)?;
        // S = L at the end of some schemes, up to rounding that A(S, L) would reject.
        let a = p.a(u.s.min(u.l), u.l).context("A(S, L) along the run")?;
        c.eps_max = c.eps_max.max(u.s * u.s * a / (orbit.r0 * orbit.r0));
        // The same comparison at the six-coordinate system's own ν, where (1.8) has it.
        let nu = y[2].clamp(0.0, nu_f);
        if let Some(s_nu) = sat(nu) {
            c.max_dtheta_same_nu = c.max_dtheta_same_nu.max((y[4] - s_nu[0]).abs());
            c.max_dphi_same_nu = c.max_dphi_same_nu.max((y[6] - s_nu[2]).abs());
        }
        let row = Row {
            n: tau / (2.0 * PI),
            t: tau / orbit.omega,
            r_rel: y[0] - 1.0,
            nu_drift: y[2] - tau,
            theta: y[4],
            phi: y[6],
            theta_18: s18[0],
            phi_18: s18[2],
            q_s: q[0],
            q_l: q[1],
        };
        c.max_dtheta = c.max_dtheta.max((row.theta - row.theta_18).abs());
        c.max_dphi = c.max_dphi.max((row.phi - row.phi_18).abs());
        c.max_r_rel = c.max_r_rel.max(row.r_rel.abs());
        c.max_nu_drift = c.max_nu_drift.max(row.nu_drift.abs());
        c.q_s = (c.q_s.0.min(q[0]), c.q_s.1.max(q[0]));
        c.q_l = (c.q_l.0.min(q[1]), c.q_l.1.max(q[1]));
        c.rows.push(row);
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cases::{LawName, Mode, SchemeName};
    use crate::simulate::DEFAULT_INITIAL;

    fn case(scheme: SchemeName, mode: Mode, orbits: f64) -> Case {
        Case::new(scheme, mode, LawName::Hyp, None, orbits).unwrap()
    }

    /// The orbit is the one the report states: 400 km, period ≈ 92.6 min.
    #[test]
    fn leo_orbit() {
        let o = Orbit::leo_400km();
        assert!((o.r0 - 6_778_137.0).abs() < 1e-6);
        assert!((o.period() - 5553.6).abs() < 0.1, "{}", o.period());
        assert!((o.h - o.r0 * o.r0 * o.omega).abs() < 1e-6 * o.h);
    }

    /// Ṡ = ω S′ and S̈ = ω² S″: the inputs against central differences of S(ωt) in t.
    #[test]
    fn inputs_are_time_derivatives() {
        let c = case(SchemeName::Intermediate, Mode::Deployment, 20.0);
        let td = TimeDomain {
            case: &c,
            orbit: Orbit::leo_400km(),
        };
        let w = td.orbit.omega;
        let t = 30_000.0;
        let dt = 20.0;
        let at = |t: f64| td.inputs(w * t).unwrap();
        let (m, u, p) = (at(t - dt), at(t), at(t + dt));
        for (name, lo, mid, hi, d1, d2) in [
            ("S", m.s, u.s, p.s, u.s_dot, u.s_ddot),
            ("L", m.l, u.l, p.l, u.l_dot, u.l_ddot),
        ] {
            let fd1 = (hi - lo) / (2.0 * dt);
            let fd2 = (hi - 2.0 * mid + lo) / (dt * dt);
            assert!((fd1 - d1).abs() <= 1e-6 * d1.abs(), "{name}̇: {fd1} vs {d1}");
            assert!((fd2 - d2).abs() <= 1e-4 * d2.abs(), "{name}̈: {fd2} vs {d2}");
        }
    }

    /// Q_S, Q_L of the emitted `controls` at t = 0 against Lagrange's equations (1.5) for
    /// S and L evaluated by hand from T (1.2) and V (1.4), with ∂(S²A)/∂S, ∂(S²A)/∂L by
    /// central differences of the model's A(S, L), at a state off the local vertical.
    #[test]
    fn controls_at_t0_match_an_independent_evaluation() {
        let c = case(SchemeName::Intermediate, Mode::Deployment, 20.0);
        let orbit = Orbit::leo_400km();
        let td = TimeDomain { case: &c, orbit };
        let w = orbit.omega;
        let (r, nu_dot, th, th_dot, ph, ph_dot) =
            (orbit.r0 * 1.001, w * 0.999, 0.2, 0.3 * w, 0.1, -0.2 * w);
        let x = SVector::from([r, 5.0, 0.0, nu_dot, th, th_dot, ph, ph_dot]);
        let u = td.inputs(0.0).unwrap();
        assert!(u.l_dot != 0.0 && u.s_ddot != 0.0 && u.l_ddot != 0.0);
        let q = controls::eval(0.0, &x, &td.control_params(), &u.controls());

        let p = c.profile.params();
        let (m, rho, mu2, f) = (p.m(), p.rho(), p.mu2(), orbit.f);
        let (s, l) = (u.s, u.l);
        let mu3 = rho * l / m;
        let b = mu2 * (1.0 - mu2);
        let s2a = |s: f64, l: f64| s * s * p.a(s, l).unwrap();
        let (hs, hl) = (1e-3 * s, 1e-3 * l);
        let d_s = (s2a(s + hs, l) - s2a(s - hs, l)) / (2.0 * hs);
        let d_l = (s2a(s, l + hl) - s2a(s, l - hl)) / (2.0 * hl);
        let w2 = (th_dot + nu_dot).powi(2) * ph.cos().powi(2) + ph_dot * ph_dot;
        let grad = 3.0 * th.cos().powi(2) * ph.cos().powi(2) - 1.0;
        let dv = |d: f64| -f * m / r * d / (2.0 * r * r) * grad;
        let mu3_dot = rho * u.l_dot / m;
        let q_s = m * (b * u.s_ddot - mu2 * mu3_dot * u.l_dot - mu2 * mu3 * u.l_ddot)
            - 0.5 * m * d_s * w2
            + dv(d_s);
        let q_l = m
            * (mu3_dot * (1.0 - 2.0 * mu3) * u.l_dot + mu3 * (1.0 - mu3) * u.l_ddot
                - mu2 * mu3_dot * u.s_dot
                - mu2 * mu3 * u.s_ddot)
            - 0.5
                * m
                * (d_l * w2 + rho / m * (1.0 - 2.0 * mu3) * u.l_dot * u.l_dot
                    - 2.0 * mu2 * rho / m * u.s_dot * u.l_dot)
            + dv(d_l);
        assert!(
            (q[0] - q_s).abs() <= 1e-7 * q_s.abs(),
            "Q_S {} vs {q_s}",
            q[0]
        );
        assert!(
            (q[1] - q_l).abs() <= 1e-6 * q_l.abs(),
            "Q_L {} vs {q_l}",
            q[1]
        );
        // The tension that holds the sub-satellite at 10 km: about 3ω²S times the
        // reduced mass m μ1 μ2, pulling inwards.
        let static_tension = 3.0 * w * w * s * m * (1.0 - mu2 - mu3) * mu2;
        assert!(
            q[0] < 0.0 && (-q[0] / static_tension - 1.0).abs() < 0.5,
            "{}",
            q[0]
        );
    }

    /// The six-coordinate system stays close to (1.8), within a bound that follows from
    /// the mass ratio ε = max S²A/R0², and its orbit stays within a band set by ε.
    ///
    /// The tether's gravity-gradient force on the mass centre is at most 3ε times the
    /// central one; started on the point-mass circular orbit, the epicycle it forces
    /// displaces R by up to 2·3ε R0 (asserted with slack as ≤ 8ε, and ≥ 2ε, which
    /// fails if the tether's effect on the orbit were lost). That changes the
    /// libration's restoring coefficient 3f/R³ and ν̇ by O(10ε) relative, so its phase,
    /// at libration frequencies ≤ 2 per radian of ν, drifts by at most 18ε ν_f and
    /// Δθ, Δφ ≤ 18 ε ν_f · max(|θ|, |φ|) of the run; ν − ωt ≤ 12 ε ν_f.
    #[test]
    fn time_domain_agrees_with_1_8_within_the_mass_ratio_bound() {
        let orbit = Orbit::leo_400km();
        for (scheme, mode) in [
            (SchemeName::Conventional, Mode::Retrieval),
            (SchemeName::Intermediate, Mode::Deployment),
        ] {
            let c = case(scheme, mode, 20.0);
            let sat = simulate::integrate(&c, 0.0, DEFAULT_INITIAL, 1e-10, 1e-12).unwrap();
            let cmp = compare(&c, orbit, DEFAULT_INITIAL, (1e-10, 1e-12), 1001, &|nu| {
                sat.sample(nu)
            })
            .unwrap();
            let eps = cmp.eps_max;
            assert!((2e-5..5e-5).contains(&eps), "ε = {eps}");
            let amp = cmp
                .rows
                .iter()
                .map(|r| r.theta_18.abs().max(r.phi_18.abs()))
                .fold(0.0, f64::max);
            let bound = 18.0 * eps * c.nu_f() * amp;
            let name = c.name();
            assert!(
                cmp.max_dtheta <= bound,
                "{name}: Δθ {} > {bound}",
                cmp.max_dtheta
            );
            assert!(
                cmp.max_dphi <= bound,
                "{name}: Δφ {} > {bound}",
                cmp.max_dphi
            );
            assert!(
                (2.0 * eps..=8.0 * eps).contains(&cmp.max_r_rel),
                "{name}: |R − R0|/R0 = {} outside [2ε, 8ε], ε = {eps}",
                cmp.max_r_rel
            );
            assert!(cmp.max_nu_drift <= 12.0 * eps * c.nu_f(), "{name}");
            // At t = 0 both systems start from the same state.
            let r0 = &cmp.rows[0];
            assert_eq!((r0.theta, r0.phi), (r0.theta_18, r0.phi_18));
        }
    }

    /// The Cholesky solve gives the q̈ of the emitted LU solve, off the local vertical and
    /// with the tether moving, to rounding.
    #[test]
    fn cholesky_matches_the_emitted_lu() {
        let c = case(SchemeName::Intermediate, Mode::Retrieval, 20.0);
        let orbit = Orbit::leo_400km();
        let td = TimeDomain { case: &c, orbit };
        let w = orbit.omega;
        for (i, nu) in [0.0, 13.0, 77.0].into_iter().enumerate() {
            let u = td.inputs(nu).unwrap().orbit();
            let f = i as f64;
            let x = SVector::from([
                orbit.r0 * (1.0 + 1e-4 * f),
                3.0 - f,
                nu,
                w * (1.0 + 1e-3 * f),
                0.3 - 0.2 * f,
                0.1 * w,
                0.2 * f - 0.1,
                -0.3 * w,
            ]);
            let p = td.orbit_params();
            let a = accelerations(nu / w, &x, &p, &u).unwrap();
            let b = orbit_libration::accelerations(nu / w, &x, &p, &u).unwrap();
            for k in 0..4 {
                assert!(
                    (a[k] - b[k]).abs() <= 1e-12 * b.amax(),
                    "ν = {nu}: q̈[{k}] {} vs {}",
                    a[k],
                    b[k]
                );
            }
        }
    }

    /// A state that blows up at once (θ̇ = 10²⁰⁰) is an integration error that names
    /// the system and t, not a panic.
    #[test]
    fn integration_failure_is_an_error() {
        let c = case(SchemeName::Crawler, Mode::Deployment, 1.0);
        let td = TimeDomain {
            case: &c,
            orbit: Orbit::leo_400km(),
        };
        let bad = InitialState {
            theta: 0.0,
            dtheta: 1e200,
            phi: 0.1,
            dphi: 0.0,
        };
        let e = td.integrate(bad, 1e-10, 1e-12).unwrap_err().to_string();
        assert!(e.contains("orbit_libration") && e.contains("t = "), "{e}");
    }
}
