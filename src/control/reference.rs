//! Reference relative trajectories: projected circular orbits (paper 2, Sec. 3.2).

use nalgebra::Vector3;

/// Circular PCO of radius R_pco and phase α0 in the Hill frame (paper 2, eq. 12–13), at mean
/// motion n and time t. Returns (ρ_ref, ρ̇_ref).
pub fn circular_pco(r_pco: f64, n: f64, t: f64, alpha0: f64) -> (Vector3<f64>, Vector3<f64>) {
    let (s, c) = (n * t + alpha0).sin_cos();
    (
        Vector3::new(0.5 * r_pco * s, r_pco * c, r_pco * s),
        Vector3::new(0.5 * r_pco * n * c, -r_pco * n * s, r_pco * n * c),
    )
}

/// Elliptic PCO (paper 2, eq. 14–15) from the chief's true anomaly θ (given as cos θ, sin θ, so
/// that eq. 16 can supply them directly), eccentricity e and θ̇ = h_c / r_c².
pub fn elliptic_pco(
    r_pco: f64,
    e: f64,
    cos_t: f64,
    sin_t: f64,
    theta_dot: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let k = 1.0 + e * cos_t;
    let rho =
        Vector3::new(0.5 * r_pco * cos_t, -0.5 * r_pco * sin_t * (2.0 + e * cos_t) / k, r_pco * cos_t / k);
    let rho_dot = Vector3::new(
        -0.5 * r_pco * sin_t,
        -0.5 * r_pco * (cos_t * (2.0 + e * cos_t) / k + e * sin_t * sin_t / (k * k)),
        -r_pco * sin_t / (k * k),
    ) * theta_dot;
    (rho, rho_dot)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. 15 is the time derivative of eq. 14: check by central differences in θ.
    #[test]
    fn elliptic_rate_is_derivative_of_position() {
        let (r, e, thd) = (2000.0, 0.1, 1.3e-3);
        for k in 0..20 {
            let th: f64 = 0.3 * k as f64;
            let d = 1e-6;
            let (p1, _) = elliptic_pco(r, e, (th + d).cos(), (th + d).sin(), thd);
            let (p0, _) = elliptic_pco(r, e, (th - d).cos(), (th - d).sin(), thd);
            let (_, v) = elliptic_pco(r, e, th.cos(), th.sin(), thd);
            let fd = (p1 - p0) / (2.0 * d) * thd;
            assert!((fd - v).norm() < 1e-7, "{fd} vs {v}");
        }
    }

    /// With e = 0, eq. 14 is the circular PCO of eq. 12 with α0 = π/2.
    #[test]
    fn elliptic_reduces_to_circular() {
        let n = 1.06e-3;
        for k in 0..10 {
            let t = 500.0 * k as f64;
            let th = n * t;
            let (pe, ve) = elliptic_pco(1000.0, 0.0, th.cos(), th.sin(), n);
            let (pc, vc) = circular_pco(1000.0, n, t, std::f64::consts::FRAC_PI_2);
            assert!((pe - pc).norm() < 1e-9 && (ve - vc).norm() < 1e-12);
        }
    }
}
