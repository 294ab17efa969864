//! Continuous algebraic Riccati equation 0 = PA + AᵀP − P G P + Q (paper 1, eq. 20, with
//! G = B̂_ss B̂_ssᵀ). No maintained pure-Rust CARE solver exists (nalgebra has no ordered Schur
//! form), so: the matrix-sign-function method on the Hamiltonian (Roberts; Newton iteration with
//! determinant scaling), then Newton–Kleinman refinement, whose Lyapunov steps are solved in
//! Kronecker form (n ≤ 6 here). The result is checked by its residual.

use nalgebra::DMatrix;

/// Relative residual ‖PA + AᵀP − PGP + Q‖ / (‖PA‖ + ‖AᵀP‖ + ‖PGP‖ + ‖Q‖).
pub fn residual(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>, p: &DMatrix<f64>) -> f64 {
    let (pa, pgp) = (p * a, p * g * p);
    let r = &pa + pa.transpose() - &pgp + q;
    r.norm() / (2.0 * pa.norm() + pgp.norm() + q.norm())
}

/// Solves A_kᵀ X + X A_k = −C for X (Kronecker form of the Lyapunov equation).
fn lyapunov(ak: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = ak.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let akt = ak.transpose();
    // vec(Aᵀ X + X A) = (I ⊗ Aᵀ + Aᵀ ⊗ I) vec(X), column-major vec.
    let m = id.kronecker(&akt) + akt.kronecker(&id);
    let rhs = DMatrix::from_iterator(n * n, 1, c.iter().map(|v| -v));
    let x = m.lu().solve(&rhs)?;
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    Some((&x + x.transpose()) * 0.5)
}

/// The stabilizing solution P of the CARE, or an error saying why there is none.
pub fn solve_care(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, String> {
    let n = a.nrows();
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let mut z = h;
    for _ in 0..100 {
        let inv = z.clone().try_inverse().ok_or("Hamiltonian has eigenvalues on the imaginary axis")?;
        let det = z.determinant().abs();
        let c = if det.is_finite() && det > 0.0 { det.powf(-1.0 / (2 * n) as f64) } else { 1.0 };
        let next = (&z * c + inv / c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if change < 1e-13 {
            break;
        }
    }
    let id = DMatrix::<f64>::identity(n, n);
    // [W12; W22 + I] P = −[W11 + I; W21] (least squares).
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n)).copy_from(&(z.view((n, n), (n, n)) + &id));
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(z.view((0, 0), (n, n)) + &id)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-z.view((n, 0), (n, n))));
    let mut p = lhs.svd(true, true).solve(&rhs, 1e-14).map_err(|e| format!("CARE: {e}"))?;
    p = (&p + p.transpose()) * 0.5;
    // Newton–Kleinman: (A − G P_k)ᵀ P_{k+1} + P_{k+1} (A − G P_k) = −(Q + P_k G P_k).
    for _ in 0..4 {
        let ak = a - g * &p;
        let c = q + &p * g * &p;
        match lyapunov(&ak, &c) {
            Some(next) => p = next,
            None => break,
        }
    }
    let res = residual(a, g, q, &p);
    if res.is_nan() || res >= 1e-9 {
        return Err(format!("CARE residual {res:e} after refinement"));
    }
    let closed = a - g * &p;
    if crate::analysis::gramian::eigenvalues(&closed)?.iter().any(|l| l.re >= 0.0) {
        return Err("CARE solution is not stabilizing".into());
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scalar CARE 2ap − g p² + q = 0 has p = (a + sqrt(a² + g q)) / g.
    #[test]
    fn scalar_care_has_the_closed_form_solution() {
        let (a, g, q) = (0.3, 2.0, 5.0);
        let p = solve_care(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, g),
            &DMatrix::from_element(1, 1, q),
        )
        .unwrap();
        let exact = (a + (a * a + g * q).sqrt()) / g;
        assert!((p[(0, 0)] - exact).abs() < 1e-12 * exact);
    }

    /// Double integrator with unit weights: P = [√3 1; 1 √3].
    #[test]
    fn double_integrator_care() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let g = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let p = solve_care(&a, &g, &q).unwrap();
        let s3 = 3f64.sqrt();
        let exact = DMatrix::from_row_slice(2, 2, &[s3, 1.0, 1.0, s3]);
        assert!((p - exact).norm() < 1e-12);
    }
}
