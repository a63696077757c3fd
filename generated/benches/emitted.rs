//! The emitted right-hand side of (1.8): one evaluation, and a 20-orbit
//! integration with a linear deployment law, counting RHS calls.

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
    c.bench_function("integrate_1_8_20_orbits", |b| {
        b.iter(|| run(black_box(1e-10)))
    });
}

criterion_group!(group, benches);
criterion_main!(group);
