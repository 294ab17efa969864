//! The controller's linear model: HCW state matrix A_ct and the Lorentz input vector B_ct(t)
//! along the chief's Keplerian orbit (paper 2, eq. 10a, 11; Sec. 4.1).

use crate::astro::hill_frame::HillFrame;
use crate::astro::kepler::{self, Elements, InitialElements};
use crate::astro::lorentz;
use crate::astro::magnetic_field::{Dipole, DipoleParams};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// The chief's nominal (Keplerian) orbit: the elements at t = 0 and μ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeplerOrbit {
    /// Gravitational parameter [m³/s²].
    pub mu: f64,
    /// Elements at t = 0 (e = 0 for the circular-reference controller).
    pub el: InitialElements,
}

impl KeplerOrbit {
    /// Mean motion n = sqrt(μ/a³).
    pub fn mean_motion(&self) -> f64 {
        kepler::mean_motion(self.mu, self.el.a)
    }

    /// Orbital period [s].
    pub fn period(&self) -> f64 {
        kepler::period(self.mu, self.el.a)
    }

    /// Time of perigee passage t0 = −M0/n [s] (paper 2, Sec. 4.2 takes t0 = 0).
    pub fn perigee_time(&self) -> f64 {
        -self.el.m0 / self.mean_motion()
    }

    /// True anomaly at time t, by Kepler's equation.
    pub fn true_anomaly(&self, t: f64) -> f64 {
        kepler::true_from_mean(self.el.m0 + self.mean_motion() * t, self.el.e)
    }

    /// ECI position and velocity at time t (Kepler's equation solved, Sec. 4.1).
    pub fn state(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let el = Elements {
            a: self.el.a,
            e: self.el.e,
            i: self.el.i,
            raan: self.el.raan,
            argp: self.el.argp,
            nu: self.true_anomaly(t),
        };
        kepler::elements_to_state(self.mu, &el)
    }
}

/// A [`KeplerOrbit`] prepared for fast repeated evaluation: the perifocal rotation and the
/// constants are computed once; the state follows from the eccentric anomaly directly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeplerPropagator {
    orbit: KeplerOrbit,
    c_gp: Matrix3<f64>,
    n: f64,
    b: f64,
}

impl KeplerPropagator {
    /// Prepares the orbit.
    pub fn new(orbit: KeplerOrbit) -> Self {
        Self {
            orbit,
            c_gp: kepler::perifocal_to_eci(orbit.el.raan, orbit.el.i, orbit.el.argp),
            n: orbit.mean_motion(),
            b: orbit.el.a * (1.0 - orbit.el.e * orbit.el.e).sqrt(),
        }
    }

    /// ECI position and velocity at time t: r_P = (a(cos E − e), b sin E),
    /// v_P = n a / (1 − e cos E) (−sin E, (b/a) cos E).
    pub fn state(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let o = &self.orbit.el;
        let (s, c) = kepler::eccentric_anomaly(o.m0 + self.n * t, o.e).sin_cos();
        let k = self.n * o.a / (1.0 - o.e * c);
        let r = self.c_gp * Vector3::new(o.a * (c - o.e), self.b * s, 0.0);
        let v = self.c_gp * Vector3::new(-k * s, k * self.b / o.a * c, 0.0);
        (r, v)
    }
}

/// The linearized continuous-time model (eq. 10a) of one controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianModel {
    /// Orbit along which B_ct is evaluated.
    pub orbit: KeplerOrbit,
    /// Field model (taken at the chief, eq. 10a).
    pub field: Dipole,
    propagator: KeplerPropagator,
}

impl CartesianModel {
    /// The model along `orbit` with the field `field`.
    pub fn new(orbit: KeplerOrbit, field: DipoleParams) -> Self {
        Self { orbit, field: field.into(), propagator: KeplerPropagator::new(orbit) }
    }

    /// HCW state matrix A_ct = [0 1; M N] (eq. 10a, 11), n the chief's mean motion.
    pub fn a_ct(&self) -> Matrix6<f64> {
        let n = self.orbit.mean_motion();
        let mut a = Matrix6::zeros();
        for k in 0..3 {
            a[(k, k + 3)] = 1.0;
        }
        a[(3, 0)] = 3.0 * n * n;
        a[(5, 2)] = -n * n;
        a[(3, 4)] = 2.0 * n;
        a[(4, 3)] = -2.0 * n;
        a
    }

    /// Lorentz input vector B_ct(t) = [0; −C_HG b^× (v_c − ω_E^× r_c)] (eq. 10a), i.e. the Hill-frame
    /// acceleration per unit specific charge, with the field at the chief's Keplerian position.
    pub fn b_ct(&self, t: f64) -> Vector6<f64> {
        let (r, v) = self.propagator.state(t);
        let b = self.field.field(t, &r);
        let v_rel = lorentz::relative_velocity(&self.field.omega_vec(), &r, &v);
        let f_h = HillFrame::rotation(&r, &v) * lorentz::acceleration(1.0, &v_rel, &b);
        Vector6::new(0.0, 0.0, 0.0, f_h.x, f_h.y, f_h.z)
    }
}

/// B_ds = [0; 1] (eq. 10b): an impulse changes the relative velocity only.
pub fn b_ds() -> nalgebra::Matrix6x3<f64> {
    let mut b = nalgebra::Matrix6x3::zeros();
    for k in 0..3 {
        b[(k + 3, k)] = 1.0;
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn propagator_matches_elements_to_state() {
        let o = KeplerOrbit {
            mu: 3.986e14,
            el: InitialElements { a: 7.092e6, e: 0.1, i: 0.7, raan: 0.4, argp: 2.0, m0: 0.3 },
        };
        let p = KeplerPropagator::new(o);
        for k in 0..50 {
            let t = 137.0 * k as f64;
            let ((r1, v1), (r2, v2)) = (o.state(t), p.state(t));
            assert!((r1 - r2).norm() < 1e-6 && (v1 - v2).norm() < 1e-9, "t={t}");
        }
    }
}
