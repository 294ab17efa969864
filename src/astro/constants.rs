//! Physical constants and their defaults (paper 2, Sec. 2.2; NOTES.md for the field model).

use super::{OutOfDomain, Quantity};

/// Earth's gravitational parameter μ_e [m³/s²] (paper 2, below eq. 6).
pub const MU_EARTH: f64 = 3.986e14;
/// Earth's equatorial radius R_e [m] (paper 2, below eq. 8).
pub const R_EARTH: f64 = 6.378e6;
/// Second zonal harmonic J2 [-] (paper 2, below eq. 8).
pub const J2_EARTH: f64 = 1.083e-3;
/// Earth's sidereal rotation rate ω_E [rad/s] (paper 2 Sec. 2.2, read per NOTES.md as 360.9856 deg/day).
pub const OMEGA_EARTH: f64 = 7.292_115_9e-5;

/// Gravity model parameters: two-body plus J2 (paper 2, eq. 6–8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GravityParams {
    /// Gravitational parameter μ [m³/s²].
    pub mu: f64,
    /// Reference (equatorial) radius R_e [m].
    pub r_e: f64,
    /// Second zonal harmonic J2 [-]; 0 switches the perturbation off.
    pub j2: f64,
}

impl Default for GravityParams {
    fn default() -> Self {
        Self { mu: MU_EARTH, r_e: R_EARTH, j2: J2_EARTH }
    }
}

/// Largest |J2| accepted: the J2 terms (eq. 8) and the first-order mean-element theory assume a
/// small oblateness (the Earth's is 1.08e-3).
pub const MAX_J2: f64 = 0.01;

impl GravityParams {
    /// μ and R_e positive and finite, |J2| at most [`MAX_J2`].
    pub fn validate(&self) -> Result<(), OutOfDomain> {
        OutOfDomain::check(
            self.mu > 0.0 && self.mu.is_finite(),
            Quantity::Mu,
            self.mu,
            "must be positive and finite",
        )?;
        OutOfDomain::check(
            self.r_e > 0.0 && self.r_e.is_finite(),
            Quantity::EquatorialRadius,
            self.r_e,
            "must be positive and finite",
        )?;
        OutOfDomain::check(
            self.j2.abs() <= MAX_J2,
            Quantity::J2,
            self.j2,
            &format!("must lie in [-{MAX_J2}, {MAX_J2}] (the Earth's is 1.08e-3)"),
        )
    }
}
