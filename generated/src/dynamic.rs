//! The dynamic face of the emitted systems, on which one generic runner dispatches.
//!
//! Each emitted `ode` or `mass` system has an [`Entry`] in the emitted
//! [`registry`](crate::registry): its model, its state, parameters and inputs
//! with their names as the model writes them, the quantities it can monitor
//! (the model's `emit function` outputs of the same state) and a function that
//! integrates it from plain slices. The runner knows no model: it looks a
//! system up by name, fills the slices and reads the rows back, so adding a
//! model adds no runner code.
//!
//! The integration itself is [`run`], monomorphised for each system by the
//! registry, so the right-hand side is the emitted code called directly; only
//! the inputs cross a `dyn` boundary, once per right-hand-side call.

use crate::runtime::{Dop853, IntegrationError, Options, Solution, Stats, System};
use nalgebra::SVector;
use std::any::Any;

/// What kind of system an entry integrates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A first-order system x′ = f(x).
    Ode,
    /// A mass-matrix system M q̈ = F, solved by LU at each call.
    Mass,
}

impl Kind {
    /// The model language's word for it (`emit ode`, `emit mass`).
    pub fn word(self) -> &'static str {
        match self {
            Kind::Ode => "ode",
            Kind::Mass => "mass",
        }
    }
}

/// A named value of a system: a state variable, a parameter or an input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Var {
    /// The name as the model writes it (`θ′`, `μ₂`, `G̃`).
    pub name: &'static str,
    /// Its unit as the model declares it; empty where the model gives none.
    pub unit: &'static str,
    /// The default value the model declares, if any.
    pub default: Option<f64>,
}

impl Var {
    /// A variable with its unit and default.
    pub const fn new(name: &'static str, unit: &'static str, default: Option<f64>) -> Self {
        Self {
            name,
            unit,
            default,
        }
    }
}

/// A quantity the runner evaluates along the solution: one output of an
/// `emit function` of the same model and state, such as a Jacobi integral.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Monitor {
    /// The output's name in the model (`J`).
    pub name: &'static str,
    /// The emitted function module it comes from (`jacobi`).
    pub module: &'static str,
    /// Its unit from the model's units (`J`), empty where it has none.
    pub unit: &'static str,
}

/// The inputs of a system, the model's functions of the independent
/// variable, filled in the order of [`Entry::inputs`].
pub trait InputSource {
    /// Writes the inputs at `nu` into `out`, one per entry input.
    fn eval(&self, nu: f64, out: &mut [f64]);
}

impl<F: Fn(f64, &mut [f64])> InputSource for F {
    #[inline]
    fn eval(&self, nu: f64, out: &mut [f64]) {
        self(nu, out)
    }
}

/// What to integrate: the slices follow the order of the entry's lists.
#[derive(Clone, Copy, Debug)]
pub struct Request<'a> {
    /// One value per [`Entry::params`].
    pub params: &'a [f64],
    /// The initial state, one value per [`Entry::state`].
    pub x0: &'a [f64],
    /// The span (start, end) of the independent variable.
    pub span: (f64, f64),
    /// The integrator's settings (DOP853); `dense` is forced on.
    pub options: Options,
    /// The number of evenly spaced output rows, both ends included (≥ 2).
    pub samples: usize,
    /// Whether to evaluate the monitored quantities at each row.
    pub monitors: bool,
}

/// A finished integration: rows of `[ν, x…, monitors…]`, and the dense
/// solution for callers that sample it themselves.
#[derive(Debug)]
pub struct Run {
    /// The number of values in each row: 1 + state + monitors (0 if off).
    pub width: usize,
    /// The rows, flattened.
    pub rows: Vec<f64>,
    /// The integrator's counters.
    pub stats: Stats,
    /// The dense solution, a [`Solution<N>`] behind [`Any`] so that a caller
    /// that knows the system's dimension can take it back whole.
    pub solution: Box<dyn Any + Send>,
}

impl Run {
    /// The dense solution as the `Solution<N>` it is, or `None` for another `N`.
    pub fn into_solution<const N: usize>(self) -> Option<Solution<N>> {
        self.solution.downcast::<Solution<N>>().ok().map(|b| *b)
    }
}

impl Run {
    /// The rows one by one; the width is at least 1.
    pub fn rows(&self) -> impl Iterator<Item = &[f64]> {
        self.rows.chunks(self.width.max(1))
    }
}

/// Why a run failed; every variant says where.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RunError {
    /// A slice of the request has the wrong length.
    #[error("expected {expected} {what}, got {got}")]
    Arity {
        /// What was miscounted.
        what: &'static str,
        /// How many the system has.
        expected: usize,
        /// How many were given.
        got: usize,
    },
    /// Fewer than two output rows were asked for.
    #[error("expected at least 2 output samples (both ends of the span), got {0}")]
    Samples(usize),
    /// The mass matrix has no LU solution at a state reached by the run.
    #[error(
        "the mass matrix M is singular at {indep} = {nu:?} (M q̈ = F has no unique solution there); the state is {state:?}"
    )]
    Singular {
        /// The independent variable's name.
        indep: &'static str,
        /// Where.
        nu: f64,
        /// The state there.
        state: Vec<f64>,
    },
    /// The integrator failed: step limit, step-size underflow, a non-finite state.
    #[error("{0}")]
    Integration(IntegrationError),
}

/// The function an entry runs: integrates its system for a request.
pub type RunFn = fn(&Request<'_>, &dyn InputSource) -> Result<Run, RunError>;

/// One emitted system as the registry describes it.
#[derive(Clone, Copy, Debug)]
pub struct Entry {
    /// The model's name (`tss`).
    pub model: &'static str,
    /// The model file it was emitted from.
    pub source: &'static str,
    /// The system's name (`libration`).
    pub system: &'static str,
    /// Its kind.
    pub kind: Kind,
    /// The independent variable (`ν`, `t`).
    pub indep: &'static str,
    /// The state, in order.
    pub state: &'static [Var],
    /// The parameters the system and its monitors read, sorted by Rust name.
    pub params: &'static [Var],
    /// The inputs, sorted by Rust name.
    pub inputs: &'static [Var],
    /// The monitored quantities, in model order.
    pub monitors: &'static [Monitor],
    /// Integrates the system.
    pub run: RunFn,
}

impl Entry {
    /// `model/system`, how the command line names it.
    pub fn id(&self) -> String {
        format!("{}/{}", self.model, self.system)
    }
}

/// The inputs of a case file under `model/cases/`, compiled to Rust by
/// `cargo xtask derive` (`generated/src/cases.rs`), with the registry's glue
/// for its system instantiated for them: the inputs inline into the
/// integrator's loop, as in a program written by hand for that case.
///
/// A case matches when it names the same system and gives every input the
/// same text (the derivatives of inputs the runner derives match as `None`);
/// the parameters are read from the request at run time, so a case with
/// other parameter values, initial state, span or options matches too.
#[derive(Clone, Copy, Debug)]
pub struct Compiled {
    /// The case file, relative to the workspace root.
    pub source: &'static str,
    /// The model's name.
    pub model: &'static str,
    /// The system's name.
    pub system: &'static str,
    /// Each entry input's text as the case file writes it (a number as Rust's
    /// `{:?}` prints the `f64`), in the entry's order; `None` for an input
    /// the runner derives from another.
    pub inputs: &'static [Option<&'static str>],
    /// The inputs at a point for the given parameters (one per entry
    /// parameter), into `out` (one per entry input); NaN in every slot of
    /// `out` when either slice has the wrong length.
    pub eval: fn(f64, &[f64], &mut [f64]),
    /// Integrates the system with these inputs.
    pub run: fn(&Request<'_>) -> Result<Run, RunError>,
}

/// The compiled inputs for a case of `model/system` whose inputs read
/// `inputs`, if `cargo xtask derive` compiled a case file with those.
pub fn compiled(model: &str, system: &str, inputs: &[Option<String>]) -> Option<&'static Compiled> {
    crate::cases::CASES.iter().find(|c| {
        c.model == model
            && c.system == system
            && c.inputs.len() == inputs.len()
            && c.inputs.iter().zip(inputs).all(|(a, b)| *a == b.as_deref())
    })
}

/// The entry of `model/system`, if the registry has it.
pub fn find(model: &str, system: &str) -> Option<&'static Entry> {
    crate::registry::SYSTEMS
        .iter()
        .find(|e| e.model == model && e.system == system)
}

/// Checks that a request gives one value per parameter, before the registry's
/// glue reads them by position.
pub fn check_params(p: &[f64], expected: usize) -> Result<(), RunError> {
    if p.len() == expected {
        Ok(())
    } else {
        Err(RunError::Arity {
            what: "parameter values",
            expected,
            got: p.len(),
        })
    }
}

/// Integrates `sys` for the request with DOP853 and samples it evenly.
///
/// `monitor` writes the monitored quantities at a row; `singular` says
/// whether the mass matrix is singular at a state (always false for an ode),
/// checked at the start and where the integrator fails so that such a
/// failure is named for what it is.
pub fn run<const N: usize, S: System<N>>(
    mut sys: S,
    r: &Request<'_>,
    indep: &'static str,
    n_monitors: usize,
    monitor: impl Fn(f64, &SVector<f64, N>, &mut [f64]),
    singular: impl Fn(f64, &SVector<f64, N>) -> bool,
) -> Result<Run, RunError> {
    if r.x0.len() != N {
        return Err(RunError::Arity {
            what: "initial state values",
            expected: N,
            got: r.x0.len(),
        });
    }
    if r.samples < 2 {
        return Err(RunError::Samples(r.samples));
    }
    let x0 = SVector::<f64, N>::from_column_slice(r.x0);
    let (a, b) = r.span;
    if singular(a, &x0) {
        return Err(RunError::Singular {
            indep,
            nu: a,
            state: r.x0.to_vec(),
        });
    }
    let options = Options {
        dense: true,
        ..r.options
    };
    let sol = Dop853::new(options)
        .integrate(&mut sys, a, b, x0)
        .map_err(|f| {
            let x = SVector::<f64, N>::from_column_slice(f.error.state());
            if singular(f.error.nu(), &x) {
                RunError::Singular {
                    indep,
                    nu: f.error.nu(),
                    state: f.error.state().to_vec(),
                }
            } else {
                RunError::Integration(f.error)
            }
        })?;
    let m = if r.monitors { n_monitors } else { 0 };
    let width = 1 + N + m;
    let mut rows = Vec::with_capacity(width * r.samples);
    let mut out = vec![0.0; m];
    // Dense output covers the whole span, so every sample exists.
    for (nu, x) in sol.sample_uniform(r.samples).unwrap_or_default() {
        rows.push(nu);
        rows.extend_from_slice(x.as_slice());
        if m > 0 {
            monitor(nu, &x, &mut out);
            rows.extend_from_slice(&out);
        }
    }
    Ok(Run {
        width,
        rows,
        stats: sol.stats(),
        solution: Box::new(sol),
    })
}

#[cfg(test)]
mod tests {
    //! The registry's glue against the emitted code called directly.

    use super::*;
    use crate::emitted::tss::{jacobi, libration};

    fn request<'a>(params: &'a [f64], x0: &'a [f64], span: (f64, f64)) -> Request<'a> {
        Request {
            params,
            x0,
            span,
            options: Options::with_tolerances(1e-10, 1e-12),
            samples: 11,
            monitors: true,
        }
    }

    #[test]
    fn the_registry_runs_libration_exactly_as_the_direct_path() {
        let e = find("tss", "libration").expect("tss/libration is registered");
        assert_eq!(e.kind, Kind::Ode);
        let names: Vec<&str> = e.inputs.iter().map(|v| v.name).collect();
        assert_eq!(names, ["G\u{303}", "Q\u{303}_φ", "Q\u{303}_θ"]);
        let g = |nu: f64| 0.01 * nu.sin();
        let src = |nu: f64, out: &mut [f64]| {
            out[0] = g(nu);
            out[1] = 0.0;
            out[2] = 0.0;
        };
        let x0 = [0.0, 0.0, 0.1, 0.0];
        let run = (e.run)(&request(&[0.1], &x0, (0.0, 10.0)), &src).unwrap();
        assert_eq!(run.width, 1 + 4 + 1);
        let mut sys = libration::System {
            params: libration::Params { e: 0.1 },
            inputs: |nu: f64| libration::InputValues {
                g_tilde: g(nu),
                ..Default::default()
            },
        };
        let sol = Dop853::new(Options::with_tolerances(1e-10, 1e-12))
            .integrate(&mut sys, 0.0, 10.0, x0.into())
            .unwrap();
        assert_eq!(run.stats, sol.stats());
        for (row, (nu, x)) in run.rows().zip(sol.sample_uniform(11).unwrap()) {
            assert_eq!(row[0], nu);
            assert_eq!(&row[1..5], x.as_slice());
            let j = jacobi::eval(nu, &x, &jacobi::Params {}, &jacobi::InputValues {});
            assert_eq!(row[5], j);
        }
    }

    #[test]
    fn a_zero_mass_is_a_singular_mass_matrix_at_the_start() {
        let e = find("tss", "orbit_libration").expect("registered");
        assert_eq!(e.kind, Kind::Mass);
        let src = |_: f64, out: &mut [f64]| out.fill(1.0);
        let params = vec![0.0; e.params.len()];
        let x0 = [7e6, 0.0, 0.0, 1e-3, 0.0, 0.0, 0.0, 0.0];
        let err = (e.run)(&request(&params, &x0, (0.0, 1.0)), &src).unwrap_err();
        assert!(
            matches!(err, RunError::Singular { nu, .. } if nu == 0.0),
            "{err}"
        );
        assert!(
            err.to_string()
                .contains("mass matrix M is singular at t = 0")
        );
    }

    #[test]
    fn wrong_lengths_are_errors_not_panics() {
        let e = find("tss", "libration").unwrap();
        let src = |_: f64, out: &mut [f64]| out.fill(0.0);
        let err = (e.run)(&request(&[], &[0.0; 4], (0.0, 1.0)), &src).unwrap_err();
        assert_eq!(err.to_string(), "expected 1 parameter values, got 0");
        let err = (e.run)(&request(&[0.0], &[0.0; 3], (0.0, 1.0)), &src).unwrap_err();
        assert_eq!(err.to_string(), "expected 4 initial state values, got 3");
        assert!(find("tss", "nope").is_none());
    }
}
