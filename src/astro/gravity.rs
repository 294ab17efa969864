//! Two-body gravity plus the J2 zonal perturbation (paper 2, eq. 6 and 8).

use super::constants::GravityParams;
use nalgebra::Vector3;

/// Point-mass acceleration −μ r / |r|³ (paper 2, eq. 6).
#[inline(always)]
pub fn two_body(mu: f64, r: &Vector3<f64>) -> Vector3<f64> {
    let rn2 = r.norm_squared();
    -mu / (rn2 * rn2.sqrt()) * r
}

/// J2 perturbing acceleration f_p (paper 2, eq. 8), ECI components, ĝ3 the ECI 3-axis.
#[inline(always)]
pub fn j2_perturbation(g: &GravityParams, r: &Vector3<f64>) -> Vector3<f64> {
    let rn2 = r.norm_squared();
    let rn = rn2.sqrt();
    let k = 1.5 * g.mu * g.j2 * g.r_e * g.r_e / (rn2 * rn2 * rn);
    let z = r.z;
    let s = 5.0 * z * z / rn2 - 1.0;
    Vector3::new(k * s * r.x, k * s * r.y, k * (s - 2.0) * z)
}

/// Total gravitational acceleration, two-body plus J2 (eq. 6 with eq. 8), sharing |r| between
/// the two terms: −μ r/r³ + (3μJ2R²/2r⁵)[(5z²/r² − 1) r − 2z ĝ3].
#[inline(always)]
pub fn acceleration(g: &GravityParams, r: &Vector3<f64>) -> Vector3<f64> {
    let rn2 = r.norm_squared();
    let inv_r3 = 1.0 / (rn2 * rn2.sqrt());
    let k = 1.5 * g.j2 * g.r_e * g.r_e / rn2;
    let s = 5.0 * r.z * r.z / rn2 - 1.0;
    let radial = -g.mu * inv_r3 * (1.0 - k * s);
    Vector3::new(radial * r.x, radial * r.y, radial * r.z - 2.0 * g.mu * inv_r3 * k * r.z)
}

/// J2 potential energy per unit mass, U_J2 = μ J2 R² (3 sin²φ − 1) / (2 r³), with f_p = −∇U_J2.
pub fn j2_potential(g: &GravityParams, r: &Vector3<f64>) -> f64 {
    let rn = r.norm();
    let s2 = (r.z / rn).powi(2);
    g.mu * g.j2 * g.r_e * g.r_e * (3.0 * s2 - 1.0) / (2.0 * rn * rn * rn)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The combined acceleration equals the two terms evaluated separately.
    #[test]
    fn combined_acceleration_is_two_body_plus_j2() {
        let g = GravityParams::default();
        for r in [
            Vector3::new(4.1e6, -3.3e6, 4.4e6),
            Vector3::new(7.0e6, 0.0, 0.0),
            Vector3::new(0.0, 1.0e5, -6.9e6),
        ] {
            let separate = two_body(g.mu, &r) + j2_perturbation(&g, &r);
            assert!((acceleration(&g, &r) - separate).norm() < 1e-14 * separate.norm());
        }
    }

    /// f_p must be minus the gradient of the J2 potential (checked by central differences).
    #[test]
    fn j2_is_gradient_of_potential() {
        let g = GravityParams::default();
        let r = Vector3::new(4.1e6, -3.3e6, 4.4e6);
        let f = j2_perturbation(&g, &r);
        let h = 1.0;
        for k in 0..3 {
            let mut dp = r;
            let mut dm = r;
            dp[k] += h;
            dm[k] -= h;
            let grad = (j2_potential(&g, &dp) - j2_potential(&g, &dm)) / (2.0 * h);
            assert!((f[k] + grad).abs() < 1e-9 * f.norm(), "component {k}: {} vs {}", f[k], -grad);
        }
    }
}
