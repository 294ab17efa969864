//! The Hill frame F_H of the chief: rotation C_HG, its rate, and relative states (paper 2, eq. 1–5).

use nalgebra::{Matrix3, Vector3};

/// Rotation C_HG from ECI to the chief's Hill frame and its time derivative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HillFrame {
    /// C_HG (paper 2, eq. 2a): rows r̂_c, (h_c × r_c)/|h_c × r_c|, ĥ_c.
    pub c_hg: Matrix3<f64>,
    /// Ċ_HG (paper 2, eq. 2b), from eq. 3 and eq. 4a–4c.
    pub c_hg_dot: Matrix3<f64>,
}

/// d/dt (x/|x|) = ẋ/|x| − (xᵀẋ) x/|x|³ (paper 2, eq. 3); returns (x̂, d x̂/dt).
#[inline(always)]
fn unit_and_rate(x: &Vector3<f64>, x_dot: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let n = x.norm();
    let u = x / n;
    (u, x_dot / n - x.dot(x_dot) / (n * n * n) * x)
}

impl HillFrame {
    /// Frame of a chief at ECI state (r_c, v_c) feeling the perturbing acceleration f_p
    /// (everything but the central term; it enters ḣ_c = r_c × f_p, eq. 4b).
    #[inline(always)]
    pub fn new(r_c: &Vector3<f64>, v_c: &Vector3<f64>, f_p: &Vector3<f64>) -> Self {
        let h = r_c.cross(v_c);
        let h_dot = r_c.cross(f_p);
        let (e1, e1_dot) = unit_and_rate(r_c, v_c);
        let x2 = h.cross(r_c);
        let x2_dot = h_dot.cross(r_c) + h.cross(v_c); // eq. 4c
        let (e2, e2_dot) = unit_and_rate(&x2, &x2_dot);
        let (e3, e3_dot) = unit_and_rate(&h, &h_dot);
        Self {
            c_hg: Matrix3::from_rows(&[e1.transpose(), e2.transpose(), e3.transpose()]),
            c_hg_dot: Matrix3::from_rows(&[e1_dot.transpose(), e2_dot.transpose(), e3_dot.transpose()]),
        }
    }

    /// C_HG alone (eq. 2a), without its rate.
    pub fn rotation(r_c: &Vector3<f64>, v_c: &Vector3<f64>) -> Matrix3<f64> {
        let e1 = r_c.normalize();
        let e3 = r_c.cross(v_c).normalize();
        Matrix3::from_rows(&[e1.transpose(), e3.cross(&e1).transpose(), e3.transpose()])
    }

    /// Hill-frame relative state from the ECI one: ρ_H = C_HG ρ_G, ρ̇_H = Ċ_HG ρ_G + C_HG ρ̇_G (eq. 5).
    #[inline(always)]
    pub fn to_hill(&self, rho_g: &Vector3<f64>, rho_dot_g: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        (self.c_hg * rho_g, self.c_hg_dot * rho_g + self.c_hg * rho_dot_g)
    }

    /// Inverse of eq. 5 (paper 2, Sec. 4.1): ρ_G = C_GH ρ_H, ρ̇_G = C_GH (ρ̇_H − Ċ_HG ρ_G).
    pub fn to_eci(&self, rho_h: &Vector3<f64>, rho_dot_h: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let c_gh = self.c_hg.transpose();
        let rho_g = c_gh * rho_h;
        (rho_g, c_gh * (rho_dot_h - self.c_hg_dot * rho_g))
    }

    /// Rotates a Hill-frame vector (e.g. an impulse Δv, eq. 10b) into ECI.
    pub fn vector_to_eci(&self, x_h: &Vector3<f64>) -> Vector3<f64> {
        self.c_hg.transpose() * x_h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_is_orthonormal_and_rate_matches_finite_difference() {
        let mu = 3.986e14;
        let r = Vector3::new(6.5e6, 1.2e6, 2.0e6);
        let v = Vector3::new(-1.5e3, 6.9e3, 2.2e3);
        let f = HillFrame::new(&r, &v, &Vector3::zeros());
        assert!((f.c_hg * f.c_hg.transpose() - Matrix3::identity()).norm() < 1e-14);
        assert!((HillFrame::rotation(&r, &v) - f.c_hg).norm() < 1e-14);
        // Propagate the Kepler motion a hair forward and backward to difference C_HG.
        let acc = |r: &Vector3<f64>| -mu / r.norm().powi(3) * r;
        let dt = 1e-3;
        let a = acc(&r);
        let (rp, vp) = (r + v * dt + 0.5 * a * dt * dt, v + a * dt);
        let (rm, vm) = (r - v * dt + 0.5 * a * dt * dt, v - a * dt);
        let fd = (HillFrame::new(&rp, &vp, &Vector3::zeros()).c_hg
            - HillFrame::new(&rm, &vm, &Vector3::zeros()).c_hg)
            / (2.0 * dt);
        assert!((fd - f.c_hg_dot).norm() < 1e-9 * f.c_hg_dot.norm(), "{fd} vs {}", f.c_hg_dot);
    }
}
