//! The first-order Jacobian of a mass-matrix system, shared by every emitted
//! `emit mass` module: the state holds (q, q̇) pairs and q̈ = M⁻¹ F, so
//! ∂q̈/∂x_k = M⁻¹ (∂F/∂x_k − ∂M/∂x_k q̈) with one LU solve per state variable.

use nalgebra::{SMatrix, SVector};

/// The Jacobian ∂f/∂x of x′ = f(x) for a state of `N = 2M` entries
/// (q₀, q̇₀, q₁, q̇₁, …), from `solve` (M⁻¹ by its LU), the accelerations `a`, the partials
/// `dm(i·M + j, k)` = ∂M_ij/∂x_k and `df` = ∂F/∂x; `None` where M is singular.
pub fn jacobian<const N: usize, const M: usize>(
    solve: impl Fn(&SVector<f64, M>) -> Option<SVector<f64, M>>,
    a: &SVector<f64, M>,
    dm: impl Fn(usize, usize) -> f64,
    df: &SMatrix<f64, M, N>,
) -> Option<SMatrix<f64, N, N>> {
    let mut jac = SMatrix::<f64, N, N>::zeros();
    for i in 0..M {
        jac[(2 * i, 2 * i + 1)] = 1.0;
    }
    for k in 0..N {
        let mut r = SVector::<f64, M>::zeros();
        for i in 0..M {
            let mut s = df[(i, k)];
            for j in 0..M {
                s -= dm(i * M + j, k) * a[j];
            }
            r[i] = s;
        }
        let da = solve(&r)?;
        for i in 0..M {
            jac[(2 * i + 1, k)] = da[i];
        }
    }
    Some(jac)
}
