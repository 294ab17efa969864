//! Equations of motion of the formation in ECI (paper 2, eq. 6–9).
//!
//! State x = [r_c, v_c, ρ_G, ρ̇_G]: the chief's absolute state and the deputy's position and
//! velocity relative to it, both in ECI. Carrying ρ_G instead of r_d is eq. 7 exactly and keeps
//! the relative state at full precision (no cancellation of two 7000 km positions).

use crate::astro::constants::GravityParams;
use crate::astro::magnetic_field::{Dipole, DipoleParams};
use crate::astro::{gravity, lorentz};
use nalgebra::{SVector, Vector3};

/// Formation state [r_c, v_c, ρ_G, ρ̇_G] in ECI [m, m/s].
pub type State = SVector<f64, 12>;

/// Physical model of the plant: which forces act, with which constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Forces {
    /// Gravity constants (μ, R_e, J2).
    pub gravity: GravityParams,
    /// Geomagnetic field model.
    pub field: Dipole,
    /// Include the J2 perturbation on both spacecraft.
    pub j2: bool,
    /// Include the Lorentz force on the deputy.
    pub lorentz: bool,
}

impl Default for Forces {
    fn default() -> Self {
        Self {
            gravity: GravityParams::default(),
            field: DipoleParams::default().into(),
            j2: true,
            lorentz: true,
        }
    }
}

/// Splits a state into (r_c, v_c, ρ_G, ρ̇_G).
pub fn split(x: &State) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    (
        x.fixed_rows::<3>(0).into_owned(),
        x.fixed_rows::<3>(3).into_owned(),
        x.fixed_rows::<3>(6).into_owned(),
        x.fixed_rows::<3>(9).into_owned(),
    )
}

/// Joins (r_c, v_c, ρ_G, ρ̇_G) into a state.
pub fn join(r_c: &Vector3<f64>, v_c: &Vector3<f64>, rho: &Vector3<f64>, rho_dot: &Vector3<f64>) -> State {
    let mut x = State::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(r_c);
    x.fixed_rows_mut::<3>(3).copy_from(v_c);
    x.fixed_rows_mut::<3>(6).copy_from(rho);
    x.fixed_rows_mut::<3>(9).copy_from(rho_dot);
    x
}

impl Forces {
    /// Perturbing acceleration f_p (J2, eq. 8) at r, zero when J2 is off.
    pub fn perturbation(&self, r: &Vector3<f64>) -> Vector3<f64> {
        if self.j2 { gravity::j2_perturbation(&self.gravity, r) } else { Vector3::zeros() }
    }

    /// Gravitational acceleration (eq. 6): two-body plus J2 when enabled.
    pub fn gravity(&self, r: &Vector3<f64>) -> Vector3<f64> {
        if self.j2 { gravity::acceleration(&self.gravity, r) } else { gravity::two_body(self.gravity.mu, r) }
    }

    /// Lorentz acceleration on the deputy at (t, r_d, v_d) for specific charge q̂ (eq. 9a).
    pub fn lorentz(&self, t: f64, q_m: f64, r_d: &Vector3<f64>, v_d: &Vector3<f64>) -> Vector3<f64> {
        self.lorentz_with_axis(&self.field.axis_eci(t), q_m, r_d, v_d)
    }

    /// As [`Forces::lorentz`], for the dipole axis m̂(t) already computed.
    fn lorentz_with_axis(
        &self,
        axis: &Vector3<f64>,
        q_m: f64,
        r_d: &Vector3<f64>,
        v_d: &Vector3<f64>,
    ) -> Vector3<f64> {
        if !self.lorentz || q_m == 0.0 {
            return Vector3::zeros();
        }
        let b = self.field.params.field_with_axis(axis, r_d);
        let v_rel = lorentz::relative_velocity(&self.field.omega_vec(), r_d, v_d);
        lorentz::acceleration(q_m, &v_rel, &b)
    }

    /// Time derivative of the state (eq. 6a and eq. 7 with f_ct from eq. 9a), q̂ held constant.
    pub fn derivative(&self, t: f64, q_m: f64, x: &State) -> State {
        self.derivative_with_axis(&self.field.axis_eci(t), q_m, x)
    }

    /// As [`Forces::derivative`], for the dipole axis m̂(t) already computed (RK4's two midpoint
    /// stages share it).
    pub fn derivative_with_axis(&self, axis: &Vector3<f64>, q_m: f64, x: &State) -> State {
        let (r_c, v_c, rho, rho_dot) = split(x);
        let r_d = r_c + rho;
        let v_d = v_c + rho_dot;
        let a_c = self.gravity(&r_c);
        let a_rel = self.gravity(&r_d) - a_c + self.lorentz_with_axis(axis, q_m, &r_d, &v_d);
        join(&v_c, &a_c, &rho_dot, &a_rel)
    }
}
