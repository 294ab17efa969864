//! Geomagnetic Lorentz acceleration on a charged spacecraft (paper 1 eq. 12–13, paper 2 eq. 9a).

use nalgebra::Vector3;

/// Velocity relative to the co-rotating field, v_rel = v − ω_E × r (paper 1, eq. 13).
#[inline(always)]
pub fn relative_velocity(omega: &Vector3<f64>, r: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    v - omega.cross(r)
}

/// Lorentz acceleration f_L = q̂ v_rel × b (paper 1 eq. 12; paper 2 eq. 9a with E = 0), q̂ = q/m.
#[inline(always)]
pub fn acceleration(q_m: f64, v_rel: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    q_m * v_rel.cross(b)
}
