//! The cases of section 5: scheme end states from the table, law choice and default δ.
//!
//! Every length here is in metres, because `tethys_model::deploy` works in SI units.

use anyhow::{Context, Result, bail};
use clap::ValueEnum;
use std::f64::consts::PI;
use tethys_model::deploy::{LawSpec, Params, Profile, Scheme, delta_range};

/// One kilometre in metres; the table of section 5 is given in kilometres.
pub const KM: f64 = 1.0e3;

/// The three deployment/retrieval schemes compared in section 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SchemeName {
    /// L = S throughout.
    Conventional,
    /// L constant; the sub-satellite crawls along the deployed tether.
    Crawler,
    /// S+/L− in deployment, S−/L+ in retrieval (section 3).
    Intermediate,
}

/// Deployment (S grows) or retrieval (S shrinks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Mode {
    /// S0 = 10 km to S_f = 100 km.
    Deployment,
    /// S0 = 100 km to S_f = 10 km.
    Retrieval,
}

/// The four laws p̃(ν) of (2.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LawName {
    /// Hyperbolic, δ > 0.
    Hyp,
    /// Exponential, δ = (ln p̃_f/ν_f)².
    Exp,
    /// Linear, δ = 0.
    Lin,
    /// Sinusoidal, δ < 0.
    Sin,
}

/// All schemes in the order of the paper's table.
pub const SCHEMES: [SchemeName; 3] = [
    SchemeName::Conventional,
    SchemeName::Crawler,
    SchemeName::Intermediate,
];
/// Both modes in the order of the paper's table.
pub const MODES: [Mode; 2] = [Mode::Deployment, Mode::Retrieval];
/// All laws in the order of (2.5).
pub const LAWS: [LawName; 4] = [LawName::Hyp, LawName::Exp, LawName::Lin, LawName::Sin];

impl SchemeName {
    /// The lower-case name used on the command line and in file names.
    pub fn label(self) -> &'static str {
        match self {
            SchemeName::Conventional => "conventional",
            SchemeName::Crawler => "crawler",
            SchemeName::Intermediate => "intermediate",
        }
    }
}

impl Mode {
    /// The lower-case name used on the command line and in file names.
    pub fn label(self) -> &'static str {
        match self {
            Mode::Deployment => "deployment",
            Mode::Retrieval => "retrieval",
        }
    }
}

impl LawName {
    /// The short name used on the command line and in file names.
    pub fn label(self) -> &'static str {
        match self {
            LawName::Hyp => "hyp",
            LawName::Exp => "exp",
            LawName::Lin => "lin",
            LawName::Sin => "sin",
        }
    }
}

/// The end states of the table of section 5 for a scheme and mode.
pub fn table_scheme(name: SchemeName, mode: Mode) -> Scheme {
    let (s0, sf) = match mode {
        Mode::Deployment => (10.0 * KM, 100.0 * KM),
        Mode::Retrieval => (100.0 * KM, 10.0 * KM),
    };
    match (name, mode) {
        (SchemeName::Conventional, _) => Scheme::Conventional { s0, sf },
        (SchemeName::Crawler, _) => Scheme::Crawler {
            s0,
            sf,
            l: 100.0 * KM,
        },
        (SchemeName::Intermediate, Mode::Deployment) => Scheme::Intermediate {
            s0,
            sf,
            l0: 150.0 * KM,
            lf: 100.0 * KM,
        },
        (SchemeName::Intermediate, Mode::Retrieval) => Scheme::Intermediate {
            s0,
            sf,
            l0: 100.0 * KM,
            lf: 150.0 * KM,
        },
    }
}

/// ν_f = 2π·N for a deployment lasting N orbits, after checking N.
pub fn nu_f_of_orbits(orbits: f64) -> Result<f64> {
    if !(orbits.is_finite() && orbits > 0.0) {
        bail!("--orbits must be a finite number > 0, got {orbits}");
    }
    Ok(2.0 * PI * orbits)
}

/// The law with its δ: the given one, or the default midpoint of the admissible half-range of (2.7).
///
/// The default for `hyp` is the midpoint of [0, δ2] and for `sin` the midpoint of [δ1, 0],
/// because both end points are degenerate (δ = 0 is the linear law, and at δ1 or δ2 the
/// derivative p̃′ vanishes at one end, so the motion stops being strictly monotone).
pub fn law_spec(law: LawName, delta: Option<f64>, p_tilde_f: f64, nu_f: f64) -> Result<LawSpec> {
    let range = delta_range(p_tilde_f, nu_f).context("the δ range (2.7)")?;
    let check = |d: f64, lo: f64, hi: f64, what: &str| -> Result<f64> {
        if !d.is_finite() || d <= lo || d >= hi {
            bail!(
                "--delta {} is outside the admissible range of (2.7) for the {what} law: \
                 need {} < δ < {} (p̃_f = {p_tilde_f:.6}, ν_f = {nu_f:.6})",
                crate::simulate::num(d),
                crate::simulate::num(lo),
                crate::simulate::num(hi)
            );
        }
        Ok(d)
    };
    match law {
        LawName::Hyp => {
            let d = match delta {
                Some(d) => check(d, 0.0, range.hi.min(3.0), "hyperbolic")?,
                None => 0.5 * range.hi,
            };
            Ok(LawSpec::Hyperbolic { delta: d })
        }
        LawName::Sin => {
            let d = match delta {
                Some(d) => check(d, range.lo, 0.0, "sinusoidal")?,
                None => 0.5 * range.lo,
            };
            Ok(LawSpec::Sinusoidal { delta: d })
        }
        LawName::Exp | LawName::Lin => {
            if delta.is_some() {
                bail!(
                    "--delta only applies to the hyp and sin laws; the {} law fixes δ",
                    law.label()
                );
            }
            Ok(if law == LawName::Exp {
                LawSpec::Exponential
            } else {
                LawSpec::Linear
            })
        }
    }
}

/// A fully specified and validated deployment or retrieval.
#[derive(Debug, Clone)]
pub struct Case {
    /// The scheme.
    pub scheme: SchemeName,
    /// Deployment or retrieval.
    pub mode: Mode,
    /// The law p̃(ν).
    pub law: LawName,
    /// The validated motion S(ν), L(ν) and G̃(ν).
    pub profile: Profile,
}

impl Case {
    /// Builds a case with the paper's masses and the table's lengths.
    pub fn new(
        scheme: SchemeName,
        mode: Mode,
        law: LawName,
        delta: Option<f64>,
        orbits: f64,
    ) -> Result<Self> {
        let params = Params::paper();
        let nu_f = nu_f_of_orbits(orbits)?;
        let s = table_scheme(scheme, mode);
        let p_tilde_f = s
            .p_tilde_f(&params)
            .with_context(|| format!("p̃_f of the {} scheme", scheme.label()))?;
        let spec = law_spec(law, delta, p_tilde_f, nu_f)?;
        let profile = Profile::new(params, s, spec, nu_f).with_context(|| {
            format!(
                "the {} {} with the {} law is not admissible",
                scheme.label(),
                mode.label(),
                law.label()
            )
        })?;
        Ok(Self {
            scheme,
            mode,
            law,
            profile,
        })
    }

    /// δ of (2.2) for this law.
    pub fn delta(&self) -> f64 {
        self.profile.law().delta()
    }

    /// ν_f = 2π·orbits.
    pub fn nu_f(&self) -> f64 {
        self.profile.nu_f()
    }

    /// A short name such as `intermediate/retrieval/sin`.
    pub fn name(&self) -> String {
        format!(
            "{}/{}/{}",
            self.scheme.label(),
            self.mode.label(),
            self.law.label()
        )
    }
}
