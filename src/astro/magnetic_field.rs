//! Tilted-dipole geomagnetic field rotating with the Earth (Wertz, App. H; paper 2 eq. 9a).
//!
//! B(r) = B0 (R_B/|r|)³ [3 (m̂·r̂) r̂ − m̂], with m̂ the dipole axis, fixed in the Earth and pointing
//! into the southern hemisphere (direction of the IGRF terms (g11, h11, g10)), so that at the
//! magnetic equator B = B0 (R_B/r)³ points north and at the magnetic poles |B| = 2 B0 (R_B/r)³.

use super::{OutOfDomain, Quantity};
use nalgebra::Vector3;

/// Dipole strength B0 [T] of DGRF 1975 (g10 = −30100 nT, g11 = −2013 nT, h11 = 5675 nT).
pub const B0_1975: f64 = 30_696e-9;
/// Reference radius of the IGRF expansion R_B [m].
pub const R_IGRF: f64 = 6_371.2e3;
/// Coelevation of m̂ from the geographic north pole, DGRF 1975 [rad] (168.7°).
pub const COELEVATION_1975: f64 = 168.7 * std::f64::consts::PI / 180.0;
/// East longitude of m̂, DGRF 1975 [rad] (109.5°).
pub const EAST_LONGITUDE_1975: f64 = 109.5 * std::f64::consts::PI / 180.0;

/// Parameters of the rotating tilted dipole. Defaults: DGRF epoch 1975 (the epoch of Wertz's
/// tables), Greenwich angle 0 at t = 0, ω_E = 7.2921159e-5 rad/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DipoleParams {
    /// Dipole field strength at the magnetic equator on the reference sphere B0 [T].
    pub b0: f64,
    /// Reference radius R_B [m].
    pub r_ref: f64,
    /// Coelevation of the dipole axis m̂ in the Earth-fixed frame [rad].
    pub coelevation: f64,
    /// East longitude of the dipole axis m̂ in the Earth-fixed frame [rad].
    pub east_longitude: f64,
    /// Greenwich sidereal angle at t = 0 [rad].
    pub greenwich0: f64,
    /// Earth rotation rate ω_E [rad/s].
    pub omega_e: f64,
}

impl Default for DipoleParams {
    fn default() -> Self {
        Self {
            b0: B0_1975,
            r_ref: R_IGRF,
            coelevation: COELEVATION_1975,
            east_longitude: EAST_LONGITUDE_1975,
            greenwich0: 0.0,
            omega_e: super::constants::OMEGA_EARTH,
        }
    }
}

impl DipoleParams {
    /// Checks the parameters are usable: angles and rate finite, B0 ≥ 0, reference radius > 0.
    pub fn validate(&self) -> Result<(), OutOfDomain> {
        for (q, v) in [
            (Quantity::EarthRotationRate, self.omega_e),
            (Quantity::DipoleCoelevation, self.coelevation),
            (Quantity::DipoleLongitude, self.east_longitude),
            (Quantity::GreenwichAngle, self.greenwich0),
        ] {
            OutOfDomain::check(v.is_finite(), q, v, "must be finite")?;
        }
        OutOfDomain::check(
            self.b0 >= 0.0 && self.b0.is_finite(),
            Quantity::FieldStrength,
            self.b0,
            "must be non-negative and finite",
        )?;
        OutOfDomain::check(
            self.r_ref > 0.0 && self.r_ref.is_finite(),
            Quantity::FieldRadius,
            self.r_ref,
            "must be positive and finite",
        )
    }

    /// Dipole axis m̂ in ECI at time t: the Earth-fixed axis rotated by the Greenwich angle
    /// θ_g = θ_g0 + ω_E t about the ECI 3-axis.
    pub fn axis_eci(&self, t: f64) -> Vector3<f64> {
        let (st, ct) = self.coelevation.sin_cos();
        let lon = self.east_longitude + self.greenwich0 + self.omega_e * t;
        let (sl, cl) = lon.sin_cos();
        Vector3::new(st * cl, st * sl, ct)
    }

    /// Field vector b_G [T] at ECI position r and time t.
    pub fn field(&self, t: f64, r: &Vector3<f64>) -> Vector3<f64> {
        self.field_with_axis(&self.axis_eci(t), r)
    }

    /// Field for a known ECI axis m̂ (lets a caller reuse m̂ for several positions at one time).
    #[inline(always)]
    pub fn field_with_axis(&self, m_hat: &Vector3<f64>, r: &Vector3<f64>) -> Vector3<f64> {
        let rn2 = r.norm_squared();
        let rn = rn2.sqrt();
        let ratio = self.r_ref / rn;
        let k = self.b0 * ratio * ratio * ratio;
        let mr = m_hat.dot(r) / rn;
        k * (3.0 * mr / rn * r - m_hat)
    }

    /// Earth angular velocity vector ω_E ĝ3 [rad/s].
    pub fn omega_vec(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, self.omega_e)
    }
}

/// A dipole prepared for repeated evaluation: the Earth-fixed axis is computed once, so the
/// axis at time t costs one rotation by the Greenwich angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dipole {
    /// The parameters.
    pub params: DipoleParams,
    axis_ef: Vector3<f64>,
}

impl From<DipoleParams> for Dipole {
    fn from(params: DipoleParams) -> Self {
        let (st, ct) = params.coelevation.sin_cos();
        let (sl, cl) = params.east_longitude.sin_cos();
        Self { params, axis_ef: Vector3::new(st * cl, st * sl, ct) }
    }
}

impl Dipole {
    /// Dipole axis m̂ in ECI at time t (as [`DipoleParams::axis_eci`]): the Earth-fixed axis
    /// turned by the Greenwich angle θ_g0 + ω_E t.
    pub fn axis_eci(&self, t: f64) -> Vector3<f64> {
        self.axis_at_angle(self.params.greenwich0 + self.params.omega_e * t)
    }

    /// The dipole axis m̂ in the Earth-fixed frame (what [`Dipole::axis_at_angle`] turns).
    pub fn axis_earth_fixed(&self) -> Vector3<f64> {
        self.axis_ef
    }

    /// Dipole axis m̂ in ECI when the Earth-fixed frame is turned by `rotation_angle` [rad] about
    /// the common 3-axis (a Greenwich angle, or the IAU 2000 Earth rotation angle of an absolute
    /// epoch, [`crate::astro::epoch::StartEpoch::earth_rotation_angle`]).
    pub fn axis_at_angle(&self, rotation_angle: f64) -> Vector3<f64> {
        let (s, c) = rotation_angle.sin_cos();
        let m = &self.axis_ef;
        Vector3::new(c * m.x - s * m.y, s * m.x + c * m.y, m.z)
    }

    /// Field vector b_G [T] at ECI position r and time t.
    pub fn field(&self, t: f64, r: &Vector3<f64>) -> Vector3<f64> {
        self.params.field_with_axis(&self.axis_eci(t), r)
    }

    /// Earth angular velocity vector [rad/s].
    pub fn omega_vec(&self) -> Vector3<f64> {
        self.params.omega_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prepared_dipole_matches_parameters() {
        let p = DipoleParams { greenwich0: 0.3, ..Default::default() };
        let d = Dipole::from(p);
        let r = Vector3::new(5.0e6, -4.0e6, 2.0e6);
        for t in [0.0, 1234.5, 86_000.0] {
            assert!((d.field(t, &r) - p.field(t, &r)).norm() < 1e-12 * p.field(t, &r).norm());
        }
    }
}
