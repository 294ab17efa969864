//! Controllability Gramian of a linear time-varying system (paper 1, eq. 16) and its
//! eigen-decomposition (nalgebra's symmetric eigensolver).

use nalgebra::{Matrix6, SMatrix, SVector, SymmetricEigen, Vector6};

/// W(t1, t0) = ∫ Φ(t1, τ) B(τ) Bᵀ(τ) Φᵀ(t1, τ) dτ (eq. 16), computed as the solution at t1 of
/// Ẇ = A W + W Aᵀ + B Bᵀ, W(t0) = 0, with RK4 of maximum step `h`.
pub fn controllability_gramian<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: impl Fn(f64) -> SVector<f64, N>,
    t0: f64,
    t1: f64,
    h: f64,
) -> SMatrix<f64, N, N> {
    let f = |t: f64, w: &SMatrix<f64, N, N>| {
        let bt = b(t);
        a * w + w * a.transpose() + bt * bt.transpose()
    };
    let n = ((t1 - t0) / h).ceil().max(1.0) as usize;
    let dt = (t1 - t0) / n as f64;
    let mut w = SMatrix::<f64, N, N>::zeros();
    for k in 0..n {
        let t = t0 + k as f64 * dt;
        let k1 = f(t, &w);
        let k2 = f(t + 0.5 * dt, &(w + k1 * (0.5 * dt)));
        let k3 = f(t + 0.5 * dt, &(w + k2 * (0.5 * dt)));
        let k4 = f(t + dt, &(w + k3 * dt));
        w += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        w = (w + w.transpose()) * 0.5;
    }
    w
}

/// Eigenvalues (ascending) and the matching unit eigenvectors (columns) of a symmetric 6×6 matrix.
pub fn sorted_eigen(w: &Matrix6<f64>) -> (Vector6<f64>, Matrix6<f64>) {
    let eig = SymmetricEigen::new(*w);
    let mut idx: Vec<usize> = (0..6).collect();
    idx.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let mut vals = Vector6::zeros();
    let mut vecs = Matrix6::zeros();
    for (k, &i) in idx.iter().enumerate() {
        vals[k] = eig.eigenvalues[i];
        vecs.set_column(k, &eig.eigenvectors.column(i));
    }
    (vals, vecs)
}

/// Eigenvalues of a general square matrix via nalgebra's real Schur form, with an iteration cap
/// (nalgebra's `complex_eigenvalues` iterates without one and can loop on hard matrices).
pub fn eigenvalues(m: &nalgebra::DMatrix<f64>) -> Result<Vec<nalgebra::Complex<f64>>, String> {
    let schur = nalgebra::Schur::try_new(m.clone(), f64::EPSILON, 100_000)
        .ok_or("the Schur iteration did not converge")?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Vector2};

    /// Double integrator with B = [0; 1] over [0, T]: W = [T³/3 T²/2; T²/2 T].
    #[test]
    fn double_integrator_gramian_is_analytic() {
        let a = Matrix2::new(0.0, 1.0, 0.0, 0.0);
        let t = 7.0;
        let w = controllability_gramian(&a, |_| Vector2::new(0.0, 1.0), 0.0, t, 0.01);
        let exact = Matrix2::new(t.powi(3) / 3.0, t * t / 2.0, t * t / 2.0, t);
        assert!((w - exact).norm() < 1e-10 * exact.norm());
    }

    #[test]
    fn sorted_eigen_pairs_satisfy_the_eigen_equation() {
        let m = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 + if i == j { 4.0 } else { 0.0 });
        let w = m * m.transpose();
        let (vals, vecs) = sorted_eigen(&w);
        for k in 0..6 {
            assert!((w * vecs.column(k) - vecs.column(k) * vals[k]).norm() < 1e-10 * vals[5]);
            if k > 0 {
                assert!(vals[k - 1] <= vals[k]);
            }
        }
    }
}
