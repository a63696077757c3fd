//! The emitted right-hand side of (1.8): one evaluation, beside the engine's
//! interpreted evaluation of the same equations, and a 20-orbit integration
//! with a linear deployment law, counting RHS calls.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::SVector;
use std::hint::black_box;
use tethys_generated::emitted::tss::{libration, libration_circular};
use tethys_generated::runtime::{Dop853, Options, System};

const PF: f64 = 10.0;

fn nu_f() -> f64 {
    40.0 * std::f64::consts::PI
}

/// G̃ of the linear law p̃ = 1 + (p̃_f − 1) ν/ν_f.
fn inputs(nu: f64) -> libration::InputValues {
    libration::InputValues {
        g_tilde: (PF - 1.0) / (nu_f() + (PF - 1.0) * nu),
        q_tilde_theta: 0.0,
        q_tilde_phi: 0.0,
    }
}

/// Counts the calls the integrator makes.
struct Counting<S>(S, u64);

impl<S: System<4>> System<4> for Counting<S> {
    fn rhs(&mut self, nu: f64, x: &SVector<f64, 4>) -> SVector<f64, 4> {
        self.1 += 1;
        self.0.rhs(nu, x)
    }
}

/// The README's 20-orbit run (linear law, φ0 = θ0 = 0.1 at rest) of either
/// (1.8) system, with the number of RHS calls it took.
fn run_system<S: System<4>>(sys: S, rtol: f64) -> (SVector<f64, 4>, u64) {
    let mut c = Counting(sys, 0);
    let x0 = SVector::<f64, 4>::new(0.1, 0.0, 0.1, 0.0);
    let mut opts = Options::with_tolerances(rtol, 1e-12);
    opts.dense = false;
    let sol = Dop853::new(opts)
        .integrate(&mut c, 0.0, nu_f(), x0)
        .expect("the integration succeeds");
    (sol.last().1, c.1)
}

/// The general-e system at e = 0.
fn run(rtol: f64) -> (SVector<f64, 4>, u64) {
    let sys = libration::System {
        params: libration::Params { e: 0.0 },
        inputs,
    };
    run_system(sys, rtol)
}

/// The e = 0 system, which `sim` integrates on a circular orbit.
fn run_circular(rtol: f64) -> (SVector<f64, 4>, u64) {
    let sys = libration_circular::System {
        params: libration_circular::Params {},
        inputs: |nu: f64| {
            let u = inputs(nu);
            libration_circular::InputValues {
                g_tilde: u.g_tilde,
                q_tilde_theta: u.q_tilde_theta,
                q_tilde_phi: u.q_tilde_phi,
            }
        },
    };
    run_system(sys, rtol)
}

fn benches(c: &mut Criterion) {
    let (x, calls) = run(1e-10);
    let (xr, _) = run(1e-13);
    eprintln!(
        "20 orbits of (1.8): {calls} RHS calls, |x − x(rtol 1e-13)| = {:.2e}",
        (x - xr).norm()
    );
    let p = libration::Params { e: 0.1 };
    let u = inputs(1.0);
    let x0 = SVector::<f64, 4>::new(0.1, 0.02, 0.1, -0.01);
    c.bench_function("rhs_1_8", |b| {
        b.iter(|| libration::rhs(black_box(1.0), black_box(&x0), &p, &u))
    });
    interpreted(c, &x0);
    against_hand_written(c);
    let (xc, calls_c) = run_circular(1e-10);
    eprintln!(
        "20 orbits of the e = 0 system: {calls_c} RHS calls, |x − x(general e)| = {:.2e}",
        (xc - x).norm()
    );
    c.bench_function("integrate_1_8_20_orbits", |b| {
        b.iter(|| run(black_box(1e-10)))
    });
    c.bench_function("integrate_1_8_circular_20_orbits", |b| {
        b.iter(|| run_circular(black_box(1e-10)))
    });
}

/// The engine's own evaluation of (1.8) solved for θ″ and φ″, at the point
/// of `rhs_1_8`: what code generation saves over interpreting the derived
/// expressions. It checks that both give the same accelerations first.
fn interpreted(c: &mut Criterion, x0: &SVector<f64, 4>) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../model/models/tss.model");
    let mut d = tethys_model::run_file(std::path::Path::new(path), "model/models/tss.model")
        .expect("the model derives");
    let spec = d
        .emits
        .iter()
        .find(|e| e.name == "libration")
        .expect("the model emits libration")
        .clone();
    let ctx = &mut d.ctx;
    let mut solved = Vec::new();
    for (&e, &u) in spec.exprs.iter().zip(&spec.unknowns) {
        let (a, rest) = ctx.linear_coefficient(e, u).expect("linear in θ″, φ″");
        let minus = ctx.neg(rest);
        let s = ctx.div(minus, a).expect("a nonzero coefficient");
        solved.push(ctx.expand_definitions(s).expect("definitions expand"));
    }
    let u = inputs(1.0);
    let value = |name: &str| match name {
        "θ" => x0[0],
        "θ′" => x0[1],
        "φ" => x0[2],
        "φ′" => x0[3],
        "e" => 0.1,
        "ν" => 1.0,
        "G̃" => u.g_tilde,
        "Q̃_θ" => u.q_tilde_theta,
        "Q̃_φ" => u.q_tilde_phi,
        other => panic!("no value for {other}"),
    };
    let mut point = tethys_derive::Point::new();
    for &s in &solved {
        for a in ctx.free_atoms(s) {
            point.insert(a, value(&tethys_derive::text(ctx, a)));
        }
    }
    let emitted = libration::rhs(1.0, x0, &libration::Params { e: 0.1 }, &u);
    for (k, &s) in solved.iter().enumerate() {
        let v = ctx.eval(s, &point).expect("the point evaluates");
        let w = emitted[2 * k + 1];
        assert!((v - w).abs() <= 1e-12 * w.abs().max(1.0), "{v} ≠ {w}");
    }
    c.bench_function("rhs_1_8_interpreted", |b| {
        b.iter(|| {
            let th = ctx.eval(solved[0], black_box(&point)).expect("evaluates");
            let ph = ctx.eval(solved[1], black_box(&point)).expect("evaluates");
            (th, ph)
        })
    });
}

/// The paper's (1.8) solved for θ″ and φ″, written by hand as one would
/// for speed: the yardstick of the emitted right-hand sides.
/// θ″ = Q̃_θ/cos²φ − 2 G̃ (θ′ + 1) + 2 φ′ (θ′ + 1) tan φ − 3/(2σ) sin 2θ,
/// φ″ = Q̃_φ − 2 G̃ φ′ − ((θ′ + 1)²/2 + 3/(2σ) cos²θ) sin 2φ.
#[inline]
fn hand_1_8(nu: f64, x: &SVector<f64, 4>, e: f64, u: &libration::InputValues) -> SVector<f64, 4> {
    hand_1_8_k(3.0 / (1.0 + e * nu.cos()), x, u)
}

/// (1.8) by hand at e = 0, where 3/σ is 3.
#[inline]
fn hand_1_8_circular(x: &SVector<f64, 4>, u: &libration::InputValues) -> SVector<f64, 4> {
    hand_1_8_k(3.0, x, u)
}

#[inline]
fn hand_1_8_k(k: f64, x: &SVector<f64, 4>, u: &libration::InputValues) -> SVector<f64, 4> {
    // The sin/cos the emitted code calls (both angles in one call), so that the
    // two differ in their arithmetic only.
    let ((st, ct), (sp, cp)) = tethys_generated::runtime::sin_cos2(x[0], x[2]);
    let w = 1.0 + x[1];
    let th =
        u.q_tilde_theta / (cp * cp) - 2.0 * u.g_tilde * w + 2.0 * x[3] * w * sp / cp - k * st * ct;
    let ph = u.q_tilde_phi - 2.0 * u.g_tilde * x[3] - (w * w + k * ct * ct) * sp * cp;
    SVector::from([x[1], th, x[3], ph])
}

/// 1,024 states and anomalies spread over the libration range, the same for
/// every function timed.
fn points() -> Vec<(f64, SVector<f64, 4>)> {
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    (0..1024)
        .map(|_| {
            let nu = 8.0 * next();
            let x = SVector::<f64, 4>::new(next(), 0.2 * next(), next(), 0.2 * next());
            (nu, x)
        })
        .collect()
}

/// The emitted (1.8) beside the hand-written one at the same 1,024 points,
/// for general e (at e = 0.1) and for the e = 0 system; each pair is checked
/// equal first.
fn against_hand_written(c: &mut Criterion) {
    let pts = points();
    let u = libration::InputValues {
        g_tilde: 0.03,
        q_tilde_theta: 1e-3,
        q_tilde_phi: -2e-3,
    };
    let uc = libration_circular::InputValues {
        g_tilde: u.g_tilde,
        q_tilde_theta: u.q_tilde_theta,
        q_tilde_phi: u.q_tilde_phi,
    };
    let p = libration::Params { e: 0.1 };
    let close =
        |a: SVector<f64, 4>, b: SVector<f64, 4>| (a - b).norm() <= 1e-12 * b.norm().max(1.0);
    for (nu, x) in &pts {
        assert!(close(
            libration::rhs(*nu, x, &p, &u),
            hand_1_8(*nu, x, 0.1, &u)
        ));
        let circ = libration_circular::rhs(*nu, x, &libration_circular::Params {}, &uc);
        assert!(close(circ, hand_1_8_circular(x, &u)));
        let general = libration::rhs(*nu, x, &libration::Params { e: 0.0 }, &u);
        assert!(close(circ, general));
    }
    let mut g = c.benchmark_group("rhs_1_8_1024_points");
    g.bench_function("emitted_general_e", |b| {
        b.iter(|| {
            let mut acc = SVector::<f64, 4>::zeros();
            for (nu, x) in black_box(&pts) {
                acc += libration::rhs(*nu, x, &p, &u);
            }
            acc
        })
    });
    g.bench_function("hand_written_general_e", |b| {
        b.iter(|| {
            let mut acc = SVector::<f64, 4>::zeros();
            for (nu, x) in black_box(&pts) {
                acc += hand_1_8(*nu, x, black_box(0.1), &u);
            }
            acc
        })
    });
    g.bench_function("emitted_circular", |b| {
        b.iter(|| {
            let mut acc = SVector::<f64, 4>::zeros();
            for (nu, x) in black_box(&pts) {
                acc += libration_circular::rhs(*nu, x, &libration_circular::Params {}, &uc);
            }
            acc
        })
    });
    g.bench_function("hand_written_circular", |b| {
        b.iter(|| {
            let mut acc = SVector::<f64, 4>::zeros();
            for (_, x) in black_box(&pts) {
                acc += hand_1_8_circular(x, &u);
            }
            acc
        })
    });
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
