//! The linearized mean-differential-element model of paper 1 (Sec. II–III): J2 secular rates
//! A(z̄) (eq. 2–4), their Jacobian Ã (eq. 11, derived analytically from eq. 2–4), Gauss's
//! variational equations B(z) in LVLH (eq. 5), and the Lorentz input B̃(t) = B(z̄_r(t))(v_rel × b)
//! along the reference with its mean J2 drift (eq. 14–15).
//!
//! Element order z = [a, i, Ω, q1, q2, λ], q1 = e cos ω, q2 = e sin ω, λ = M + ω; SI units
//! (m, rad). The osculating-to-mean Jacobian ∂ε/∂z is taken as identity, as paper 1 allows.

use crate::astro::constants::GravityParams;
use crate::astro::kepler;
use crate::astro::lorentz;
use crate::astro::magnetic_field::{Dipole, DipoleParams};
use nalgebra::{Matrix3, Matrix6, Matrix6x3, Vector3, Vector6};

/// Secular rates (Ω̇, ω̇, Ṁ) of the mean elements under J2 (paper 1, eq. 2–4).
pub fn secular_rates(g: &GravityParams, z: &Vector6<f64>) -> (f64, f64, f64) {
    let (a, i, q1, q2) = (z[0], z[1], z[3], z[4]);
    let eta2 = 1.0 - q1 * q1 - q2 * q2;
    let eta = eta2.sqrt();
    let n = (g.mu / (a * a * a)).sqrt();
    let k = g.j2 * n * (g.r_e / (a * eta2)).powi(2);
    let c = i.cos();
    (-1.5 * k * c, 0.75 * k * (5.0 * c * c - 1.0), n + 0.75 * k * eta * (3.0 * c * c - 1.0))
}

/// The drift vector A(z̄) = [0, 0, Ω̇, −q2 ω̇, q1 ω̇, Ṁ + ω̇] (paper 1, eq. 2).
pub fn drift(g: &GravityParams, z: &Vector6<f64>) -> Vector6<f64> {
    let (raan_dot, argp_dot, m_dot) = secular_rates(g, z);
    Vector6::new(0.0, 0.0, raan_dot, -z[4] * argp_dot, z[3] * argp_dot, m_dot + argp_dot)
}

/// Ã = ∂A/∂z̄ (paper 1, eq. 11), differentiated analytically from eq. 2–4.
pub fn drift_jacobian(g: &GravityParams, z: &Vector6<f64>) -> Matrix6<f64> {
    let (a, i, q1, q2) = (z[0], z[1], z[3], z[4]);
    let eta2 = 1.0 - q1 * q1 - q2 * q2;
    let eta = eta2.sqrt();
    let n = (g.mu / (a * a * a)).sqrt();
    let k = g.j2 * n * (g.r_e / (a * eta2)).powi(2);
    let (s, c) = i.sin_cos();
    let (f5, f3) = (5.0 * c * c - 1.0, 3.0 * c * c - 1.0);
    let argp_dot = 0.75 * k * f5;
    // K = J2 n (R/p)² ∝ a^(-7/2) η^(-4): ∂K/∂a = −7K/(2a), ∂K/∂q_j = 4K q_j/η².
    let d_raan = [21.0 / 4.0 * k * c / a, 1.5 * k * s, -6.0 * k * c * q1 / eta2, -6.0 * k * c * q2 / eta2];
    let d_argp =
        [-21.0 / 8.0 * k * f5 / a, -7.5 * k * c * s, 3.0 * k * f5 * q1 / eta2, 3.0 * k * f5 * q2 / eta2];
    let d_m = [
        -1.5 * n / a - 21.0 / 8.0 * k * eta * f3 / a,
        -4.5 * k * eta * c * s,
        2.25 * k * f3 * q1 / eta,
        2.25 * k * f3 * q2 / eta,
    ];
    let cols = [0, 1, 3, 4];
    let mut j = Matrix6::zeros();
    for (m, &col) in cols.iter().enumerate() {
        j[(2, col)] = d_raan[m];
        j[(3, col)] = -q2 * d_argp[m];
        j[(4, col)] = q1 * d_argp[m];
        j[(5, col)] = d_m[m] + d_argp[m];
    }
    j[(3, 4)] -= argp_dot;
    j[(4, 3)] += argp_dot;
    j
}

/// Orbit geometry of a nonsingular element set: radius, true latitude θ = ω + f, e cos f, e sin f.
struct Geometry {
    p: f64,
    r: f64,
    h: f64,
    theta: f64,
    e_cos_f: f64,
    e_sin_f: f64,
}

fn geometry(mu: f64, z: &Vector6<f64>) -> Geometry {
    let (a, q1, q2, lambda) = (z[0], z[3], z[4], z[5]);
    let e = (q1 * q1 + q2 * q2).sqrt();
    let argp = if e > 0.0 { q2.atan2(q1) } else { 0.0 };
    let f = kepler::true_from_mean(lambda - argp, e);
    let theta = argp + f;
    let (st, ct) = theta.sin_cos();
    let p = a * (1.0 - e * e);
    let e_cos_f = q1 * ct + q2 * st;
    let e_sin_f = q1 * st - q2 * ct;
    Geometry { p, r: p / (1.0 + e_cos_f), h: (mu * p).sqrt(), theta, e_cos_f, e_sin_f }
}

/// Gauss's variational equations for [a, i, Ω, q1, q2, λ] with the acceleration in LVLH
/// (r̂, θ̂, ĥ) (paper 1, eq. 5). Singular at i = 0 (the 1/sin i, 1/tan i terms).
pub fn gauss(mu: f64, z: &Vector6<f64>) -> Matrix6x3<f64> {
    let Geometry { p, r, h, theta, e_cos_f, e_sin_f } = geometry(mu, z);
    let (a, i, q1, q2) = (z[0], z[1], z[3], z[4]);
    let eta = (1.0 - q1 * q1 - q2 * q2).sqrt();
    let (st, ct) = theta.sin_cos();
    let (si, ti) = (i.sin(), i.tan());
    let mut b = Matrix6x3::zeros();
    b[(0, 0)] = 2.0 * a * a * e_sin_f / h;
    b[(0, 1)] = 2.0 * a * a * p / (r * h);
    b[(1, 2)] = r * ct / h;
    b[(2, 2)] = r * st / (h * si);
    b[(3, 0)] = p * st / h;
    b[(3, 1)] = ((p + r) * ct + r * q1) / h;
    b[(3, 2)] = r * q2 * st / (h * ti);
    b[(4, 0)] = -p * ct / h;
    b[(4, 1)] = ((p + r) * st + r * q2) / h;
    b[(4, 2)] = -r * q1 * st / (h * ti);
    b[(5, 0)] = -p * e_cos_f / (h * (1.0 + eta)) - 2.0 * r * eta / h;
    b[(5, 1)] = (p + r) * e_sin_f / (h * (1.0 + eta));
    b[(5, 2)] = -r * st / (h * ti);
    b
}

/// ECI position, velocity and the rotation C_LG (rows r̂, θ̂, ĥ) of an element set taken as
/// osculating.
pub fn state_and_lvlh(mu: f64, z: &Vector6<f64>) -> (Vector3<f64>, Vector3<f64>, Matrix3<f64>) {
    let (q1, q2) = (z[3], z[4]);
    let e = (q1 * q1 + q2 * q2).sqrt();
    let argp = if e > 0.0 { q2.atan2(q1) } else { 0.0 };
    let el = kepler::Elements {
        a: z[0],
        e,
        i: z[1],
        raan: z[2],
        argp,
        nu: kepler::true_from_mean(z[5] - argp, e),
    };
    let (r, v) = kepler::elements_to_state(mu, &el);
    let h = r.cross(&v).normalize();
    let rh = r.normalize();
    let c = Matrix3::from_rows(&[rh.transpose(), h.cross(&rh).transpose(), h.transpose()]);
    (r, v, c)
}

/// The mean-element model of one formation: constants, field and the reference elements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanElementModel {
    /// Gravity constants (μ, R_e, J2).
    pub gravity: GravityParams,
    /// Field model.
    pub field: Dipole,
    /// Reference mean elements z̄_r at t = 0 (chief plus the reference differential elements).
    pub z0: Vector6<f64>,
}

impl MeanElementModel {
    /// The model about the reference z̄_r(0) = z0.
    pub fn new(gravity: GravityParams, field: DipoleParams, z0: Vector6<f64>) -> Self {
        Self { gravity, field: field.into(), z0 }
    }

    /// z̄_r(t): a and i constant, Ω, λ drifting linearly and (q1, q2) rotating at ω̇ (eq. 2–4).
    pub fn reference(&self, t: f64) -> Vector6<f64> {
        let (raan_dot, argp_dot, m_dot) = secular_rates(&self.gravity, &self.z0);
        let (s, c) = (argp_dot * t).sin_cos();
        let z = &self.z0;
        Vector6::new(
            z[0],
            z[1],
            z[2] + raan_dot * t,
            c * z[3] - s * z[4],
            s * z[3] + c * z[4],
            z[5] + (m_dot + argp_dot) * t,
        )
    }

    /// State matrix Ã at the reference (constant: a, e, i have no secular drift).
    pub fn a_tilde(&self) -> Matrix6<f64> {
        drift_jacobian(&self.gravity, &self.z0)
    }

    /// Lorentz input B̃(t) = B(z̄_r(t)) C_LG (v_rel × b) (eq. 15): element rates per unit q/m.
    pub fn b_tilde(&self, t: f64) -> Vector6<f64> {
        let z = self.reference(t);
        let (r, v, c_lg) = state_and_lvlh(self.gravity.mu, &z);
        let b = self.field.field(t, &r);
        let v_rel = lorentz::relative_velocity(&self.field.omega_vec(), &r, &v);
        gauss(self.gravity.mu, &z) * (c_lg * lorentz::acceleration(1.0, &v_rel, &b))
    }

    /// Keplerian period of the reference [s].
    pub fn period(&self) -> f64 {
        kepler::period(self.gravity.mu, self.z0[0])
    }
}

/// Number of orbits after which the orbit and the co-rotating field nearly repeat together: the
/// smallest k with k T within `tol` sidereal days of a whole number of days (paper 1 Sec. III:
/// 15 orbits for its LEO cases).
pub fn synodic_orbits(period: f64, omega_e: f64, tol: f64) -> usize {
    let day = std::f64::consts::TAU / omega_e;
    (1..1000)
        .find(|&k| {
            let days = k as f64 * period / day;
            days >= 0.5 && (days - days.round()).abs() < tol
        })
        .unwrap_or(1000)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn z_paper(i_deg: f64) -> Vector6<f64> {
        Vector6::new(6.892e6, i_deg.to_radians(), 0.3, 0.001, 0.0005, 0.7)
    }

    /// The analytic Jacobian of eq. 2–4 against central differences.
    #[test]
    fn drift_jacobian_matches_finite_differences() {
        let g = GravityParams::default();
        for i_deg in [1.0, 45.0, 90.0, 98.0] {
            let z = z_paper(i_deg);
            let j = drift_jacobian(&g, &z);
            // Steps large enough that the differences of drift[5] ≈ n are not lost to rounding.
            let steps = [10.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5];
            for col in 0..6 {
                let mut zp = z;
                let mut zm = z;
                zp[col] += steps[col];
                zm[col] -= steps[col];
                let fd = (drift(&g, &zp) - drift(&g, &zm)) / (2.0 * steps[col]);
                for row in 0..6 {
                    let scale = j.column(col).amax().max(1e-30);
                    assert!(
                        (fd[row] - j[(row, col)]).abs() <= 1e-6 * scale + 1e-24,
                        "i={i_deg} ({row},{col}): fd {} vs {}",
                        fd[row],
                        j[(row, col)]
                    );
                }
            }
        }
    }

    /// Gauss's equations against finite differences of the elements under a small impulse.
    #[test]
    fn gauss_equations_match_finite_differences_of_elements() {
        let mu = 3.986e14;
        let z = Vector6::new(6.945e6, 0.6, 0.4, 0.02, -0.01, 1.3);
        let (r, v, c_lg) = state_and_lvlh(mu, &z);
        let b = gauss(mu, &z);
        for k in 0..3 {
            let dv = 1e-3;
            let mut u = Vector3::zeros();
            u[k] = dv;
            let to_z = |r: &Vector3<f64>, v: &Vector3<f64>| {
                let el = kepler::state_to_elements(mu, r, v);
                let (q1, q2) = (el.e * el.argp.cos(), el.e * el.argp.sin());
                let m = kepler::mean_from_true(el.nu, el.e);
                Vector6::new(el.a, el.i, el.raan, q1, q2, el.argp + m)
            };
            let zp = to_z(&r, &(v + c_lg.transpose() * u));
            let zm = to_z(&r, &(v - c_lg.transpose() * u));
            let mut fd = (zp - zm) / (2.0 * dv);
            fd[5] = ((zp[5] - zm[5] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI)
                / (2.0 * dv);
            for row in 0..6 {
                let exact = b[(row, k)];
                // Rounding of the element itself (a ~ 7e6 m) divided by the 2 dv difference.
                let noise = 1e-15 * z[row].abs().max(1.0) / dv;
                assert!(
                    (fd[row] - exact).abs() < 1e-5 * exact.abs() + 10.0 * noise,
                    "({row},{k}): {} vs {exact}",
                    fd[row]
                );
            }
        }
    }

    #[test]
    fn synodic_period_of_paper_orbits() {
        let omega = crate::astro::constants::OMEGA_EARTH;
        let t = |a: f64| kepler::period(3.986e14, a);
        assert_eq!(synodic_orbits(t(6.892e6), omega, 0.05), 15);
        assert_eq!(synodic_orbits(t(6.945033e6), omega, 0.05), 15);
        assert_eq!(synodic_orbits(t(7.092e6), omega, 0.05), 14);
    }
}
