//! The planar n-link pendulum shared by the `pendulum` bench and the
//! `pendulum_values` example, so that both derive exactly the same system.
//!
//! Link k has a point mass `m_k` at its end and length `l_k`; the angles
//! θ1..θn are absolute, measured from the downward vertical, and gravity is
//! `g`. Mass k sits at `x_k = Σ_{i≤k} l_i sin θ_i`, `y_k = −Σ_{i≤k} l_i cos θ_i`,
//! so `T = ½ Σ m_k (ẋ_k² + ẏ_k²)` and `V = g Σ m_k y_k`. With
//! [`Masses::Unit`] every `m_k` and `l_k` is the number 1.

use tethys_derive::{Ctx, Id, Name, Node};

/// Whether masses and lengths are symbols or the number 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Masses {
    /// Every mass and length is 1.
    Unit,
    /// Mass `m_k` and length `l_k` are parameters.
    Symbolic,
}

impl Masses {
    /// The label used in bench ids and in the example's JSON.
    pub fn label(self) -> &'static str {
        match self {
            Masses::Unit => "unit",
            Masses::Symbolic => "symbolic",
        }
    }
}

/// T and V with the names that Lagrange's equations need.
pub struct Built {
    /// Kinetic energy.
    pub kin: Id,
    /// Potential energy.
    pub pot: Id,
    /// The coordinates θ1..θn.
    pub names: Vec<Name>,
    /// Time.
    pub t: Name,
}

/// Mass and length of link `k` (1-based): parameters or the number 1.
fn link(ctx: &mut Ctx, k: usize, masses: Masses) -> (Id, Id) {
    match masses {
        Masses::Unit => (ctx.int(1), ctx.int(1)),
        Masses::Symbolic => (ctx.param(&format!("m{k}")), ctx.param(&format!("l{k}"))),
    }
}

/// Builds T and V for `n` links.
pub fn build(ctx: &mut Ctx, n: usize, masses: Masses) -> Built {
    let t = ctx.name("t");
    let g = ctx.param("g");
    let names: Vec<Name> = (1..=n).map(|k| ctx.name(&format!("θ{k}"))).collect();
    let mut x = ctx.int(0);
    let mut y = ctx.int(0);
    let mut kinetic = Vec::with_capacity(n);
    let mut heights = Vec::with_capacity(n);
    for (k, &q) in names.iter().enumerate() {
        let (m, l) = link(ctx, k + 1, masses);
        let th = ctx.coord_n(q, 0, t);
        let s = ctx.sin(th);
        let c = ctx.cos(th);
        let ls = ctx.mul(&[l, s]);
        let lc = ctx.mul(&[l, c]);
        x = ctx.add(&[x, ls]);
        y = ctx.sub(y, lc);
        let xd = ctx.total_derivative(x, t).expect("ẋ");
        let yd = ctx.total_derivative(y, t).expect("ẏ");
        let xd2 = ctx.powi(xd, 2).expect("ẋ²");
        let yd2 = ctx.powi(yd, 2).expect("ẏ²");
        let v2 = ctx.add(&[xd2, yd2]);
        kinetic.push(ctx.mul(&[m, v2]));
        heights.push(ctx.mul(&[m, y]));
    }
    let half = ctx.frac(1, 2).expect("1/2");
    let sum = ctx.add(&kinetic);
    let kin = ctx.mul(&[half, sum]);
    let hsum = ctx.add(&heights);
    let pot = ctx.mul(&[g, hsum]);
    Built { kin, pot, names, t }
}

/// Lagrange's equations of `built`, not yet simplified.
#[allow(dead_code)] // The bench uses it; the example handles errors itself.
pub fn equations(ctx: &mut Ctx, built: &Built) -> Vec<Id> {
    ctx.lagrange_equations(built.kin, built.pot, &built.names, built.t, &[])
        .expect("lagrange")
}

/// The whole derivation: build, form and simplify every equation.
#[allow(dead_code)] // The bench uses it; the example handles errors itself.
pub fn derive(ctx: &mut Ctx, n: usize, masses: Masses) -> Vec<Id> {
    let built = build(ctx, n, masses);
    let eqs = equations(ctx, &built);
    eqs.into_iter()
        .map(|e| ctx.simplify(e).expect("simplify"))
        .collect()
}

/// Top-level terms of a canonical equation (its numerator's terms when it
/// is a fraction).
#[allow(dead_code)] // The bench and `pendulum_values` use it; `pendulum_loop` does not.
pub fn terms(ctx: &Ctx, e: Id) -> usize {
    match ctx.node(e) {
        Node::Add(xs) => xs.len(),
        Node::Mul(fs) => fs
            .iter()
            .map(|&f| match ctx.node(f) {
                Node::Add(xs) => xs.len(),
                _ => 1,
            })
            .max()
            .unwrap_or(1),
        _ => 1,
    }
}
