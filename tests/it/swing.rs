//! The pumped swing of `model/models/swing.model`: a function of time with a
//! body, the length ℓ(t) = ℓ₀ (1 + ε cos Ωt), whose rate ℓ̇ must reach the
//! emitted equation as the derivative of that body.

use nalgebra::SVector;
use tethys_derive::eval::SplitMix;
use tethys_generated::emitted::swing::motion;

/// φ̈ of m ℓ² φ̈ + 2 m ℓ ℓ̇ φ̇ + m g ℓ sin φ = 0, written by hand.
fn by_hand(t: f64, phi: f64, phi_dot: f64, p: &motion::Params) -> f64 {
    let l = p.ell0 * (1.0 + p.epsilon * (p.omega * t).cos());
    let l_dot = -p.ell0 * p.epsilon * p.omega * (p.omega * t).sin();
    -2.0 * l_dot / l * phi_dot - p.g / l * phi.sin()
}

/// The emitted accelerations agree with the hand-written equation at random
/// times, states and parameters; without ℓ̇ they would differ by
/// 2 ℓ̇ φ̇ / ℓ, of the order of ε Ω φ̇.
#[test]
fn the_emitted_swing_has_the_rate_of_its_length() {
    let mut rng = SplitMix(7);
    let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.next_f64();
    for _ in 0..200 {
        let p = motion::Params {
            ell0: u(0.5, 2.0),
            epsilon: u(0.01, 0.3),
            g: u(1.0, 20.0),
            m: u(0.1, 5.0),
            omega: u(1.0, 10.0),
        };
        let (t, phi, phi_dot) = (u(0.0, 20.0), u(-1.0, 1.0), u(-2.0, 2.0));
        let x = SVector::<f64, 2>::new(phi, phi_dot);
        let a = motion::accelerations(t, &x, &p, &motion::InputValues {})
            .expect("M = m ℓ² is regular")[0];
        let want = by_hand(t, phi, phi_dot, &p);
        assert!(
            (a - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "t = {t}, φ = {phi}, φ̇ = {phi_dot}: emitted {a}, by hand {want}"
        );
    }
}
