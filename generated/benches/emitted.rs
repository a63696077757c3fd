//! The emitted right-hand side of (1.8): one evaluation, beside the engine's
//! interpreted evaluation of the same equations, and a 20-orbit integration
//! with a linear deployment law, counting RHS calls.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::SVector;
use std::hint::black_box;
use tethys_generated::emitted::tss::libration;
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

fn run(rtol: f64) -> (SVector<f64, 4>, u64) {
    let sys = libration::System {
        params: libration::Params { e: 0.0 },
        inputs,
    };
    let mut c = Counting(sys, 0);
    let x0 = SVector::<f64, 4>::new(0.1, 0.0, 0.1, 0.0);
    let mut opts = Options::with_tolerances(rtol, 1e-12);
    opts.dense = false;
    let sol = Dop853::new(opts)
        .integrate(&mut c, 0.0, nu_f(), x0)
        .expect("the integration succeeds");
    (sol.last().1, c.1)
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
    c.bench_function("integrate_1_8_20_orbits", |b| {
        b.iter(|| run(black_box(1e-10)))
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

criterion_group!(group, benches);
criterion_main!(group);
