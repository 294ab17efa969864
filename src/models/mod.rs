//! The FMU models: the plant and the controller as [`crate::fmi::model::Model`] implementations
//! (exported at the crate root with [`crate::export_models!`]).

/// Implements [`SharedParams`] for a model whose parameter block `p` holds `chief`, `gravity`,
/// `field` and `start_epoch_jd`.
macro_rules! shared_params_in_p {
    ($model:ty) => {
        impl super::SharedParams for $model {
            fn chief(&self) -> &crate::astro::kepler::InitialElements {
                &self.p.chief
            }
            fn chief_mut(&mut self) -> &mut crate::astro::kepler::InitialElements {
                &mut self.p.chief
            }
            fn gravity(&self) -> &crate::astro::constants::GravityParams {
                &self.p.gravity
            }
            fn gravity_mut(&mut self) -> &mut crate::astro::constants::GravityParams {
                &mut self.p.gravity
            }
            fn field(&self) -> &crate::astro::magnetic_field::DipoleParams {
                &self.p.field
            }
            fn field_mut(&mut self) -> &mut crate::astro::magnetic_field::DipoleParams {
                &mut self.p.field
            }
            fn start_epoch_jd(&self) -> f64 {
                self.p.start_epoch_jd
            }
            fn start_epoch_jd_mut(&mut self) -> &mut f64 {
                &mut self.p.start_epoch_jd
            }
        }
    };
}

pub mod controller;
pub mod plant;

use crate::astro::constants::GravityParams;
use crate::astro::epoch::StartEpoch;
use crate::astro::igrf::Coefficients;
use crate::astro::kepler::InitialElements;
use crate::astro::magnetic_field::DipoleParams;
use crate::astro::{OutOfDomain, Quantity};
use crate::fmi::model::Table;

/// A model with the physical parameters both models share: the chief's elements, gravity and the
/// field. Their variables are declared once, in [`shared_parameters`].
trait SharedParams {
    fn chief(&self) -> &InitialElements;
    fn chief_mut(&mut self) -> &mut InitialElements;
    fn gravity(&self) -> &GravityParams;
    fn gravity_mut(&mut self) -> &mut GravityParams;
    fn field(&self) -> &DipoleParams;
    fn field_mut(&mut self) -> &mut DipoleParams;
    fn start_epoch_jd(&self) -> f64;
    fn start_epoch_jd_mut(&mut self) -> &mut f64;
}

/// The absolute epoch of t = 0 from `start_epoch_jd` (0: none), with the IGRF-14 coefficients
/// of its decimal year (evaluated once; the secular variation over a run of days, at most
/// ~0.1 % of |B| per year, is neglected). Refused, naming `start_epoch_jd`, outside
/// 1900.0–2030.0 (IGRF-14's validity; JD 2415020.5–2462502.5) or when not a usable Julian date.
pub fn start_epoch(jd: f64) -> Result<Option<(StartEpoch, Coefficients)>, String> {
    if jd == 0.0 {
        return Ok(None);
    }
    let err = |e: &dyn std::fmt::Display| {
        format!("start_epoch_jd = {jd:?} (Julian date UTC of t = 0; 0 = none): {e}")
    };
    let epoch = StartEpoch::from_julian_date_utc(jd).map_err(|e| err(&e))?;
    let coefficients = Coefficients::at(epoch.decimal_year(0.0)).map_err(|e| err(&e))?;
    Ok(Some((epoch, coefficients)))
}

/// Description of `start_epoch_jd`, shared by both models.
const START_EPOCH_DESCRIPTION: &str = "Absolute epoch of t = 0 as a Julian date in UTC (0 = none, the default), carried as a Real because the variable table has no String type (an f64 Julian date resolves about 40 us). When set: the Earth rotation angle is the IAU 2000 ERA of the epoch + t (IERS Conventions 2010 eq. 5.15, UT1 = UTC) instead of greenwich_angle0 + omega_E t (so greenwich_angle0 must stay 0), and IGRF-14 takes the Gauss coefficients of the epoch's decimal year, evaluated once at initialization (the secular variation over the run is neglected); plant: field_model = 1 needs it; controller: used only with field_from_igrf. Must lie in 1900.0-2030.0 (JD 2415020.5-2462502.5), the validity of IGRF-14";

/// The variable that carries a physical quantity: the same name in both models.
pub fn variable(q: Quantity) -> &'static str {
    match q {
        Quantity::Mu => "mu",
        Quantity::EquatorialRadius => "R_e",
        Quantity::J2 => "J2",
        Quantity::SemimajorAxis => "chief_a",
        Quantity::Eccentricity => "chief_e",
        Quantity::Inclination => "chief_i",
        Quantity::Raan => "chief_raan",
        Quantity::ArgPerigee => "chief_argp",
        Quantity::MeanAnomaly => "chief_M0",
        Quantity::PerigeeRadius => "the perigee radius chief_a (1 - chief_e)",
        Quantity::EarthRotationRate => "omega_E",
        Quantity::FieldStrength => "B0",
        Quantity::FieldRadius => "R_B",
        Quantity::DipoleCoelevation => "dipole_coelevation",
        Quantity::DipoleLongitude => "dipole_longitude",
        Quantity::GreenwichAngle => "greenwich_angle0",
    }
}

/// An out-of-domain parameter as a message naming its variable.
pub fn named(e: &OutOfDomain) -> String {
    format!("{} = {:?}: {}", variable(e.quantity), e.value, e.requirement)
}

/// The shared parameters, declared once for both models. `chief` says what the elements are to
/// the model ("initial" for the plant, "nominal initial" for the controller's design), `m0` what
/// its mean anomaly is, `e_max` the largest eccentricity it accepts.
#[rustfmt::skip]
fn shared_parameters<M: SharedParams>(t: &mut Table<M>, chief: &str, m0: &str, e_max: f64) {
    t.real_param("chief_a", "m", &format!("Chief {chief} semimajor axis"), None, None, |m, _| m.chief().a, |m, _, v| m.chief_mut().a = v)
        .real_param("chief_e", "1", &format!("Chief {chief} eccentricity (0 <= e < 1)"), Some(0.0), Some(e_max), |m, _| m.chief().e, |m, _, v| m.chief_mut().e = v)
        .real_param("chief_i", "rad", &format!("Chief {chief} inclination"), Some(0.0), Some(std::f64::consts::PI), |m, _| m.chief().i, |m, _, v| m.chief_mut().i = v)
        .real_param("chief_raan", "rad", &format!("Chief {chief} right ascension of the ascending node"), None, None, |m, _| m.chief().raan, |m, _, v| m.chief_mut().raan = v)
        .real_param("chief_argp", "rad", &format!("Chief {chief} argument of perigee"), None, None, |m, _| m.chief().argp, |m, _, v| m.chief_mut().argp = v)
        .real_param("chief_M0", "rad", m0, None, None, |m, _| m.chief().m0, |m, _, v| m.chief_mut().m0 = v)
        .real_param("mu", "m3/s2", "Earth gravitational parameter mu (eq. 6)", None, None, |m, _| m.gravity().mu, |m, _, v| m.gravity_mut().mu = v)
        .real_param("R_e", "m", "Earth equatorial radius R_e: J2 reference radius (eq. 8) and the surface of the perigee check", None, None, |m, _| m.gravity().r_e, |m, _, v| m.gravity_mut().r_e = v)
        .real_param("J2", "1", "Second zonal harmonic J2 of the Earth's gravity (eq. 8; in the controller: the secular drift of the nominal orbit of each receding-horizon window, and formulation 1's mean-element map and drift)", None, None, |m, _| m.gravity().j2, |m, _, v| m.gravity_mut().j2 = v)
        .real_param("omega_E", "rad/s", "Earth rotation rate (field co-rotation and v_rel = v - omega_E x r)", None, None, |m, _| m.field().omega_e, |m, _, v| m.field_mut().omega_e = v)
        .real_param("B0", "T", "Dipole field strength at the magnetic equator on the reference sphere (default DGRF 1975: 30696 nT)", None, None, |m, _| m.field().b0, |m, _, v| m.field_mut().b0 = v)
        .real_param("R_B", "m", "Reference radius of the dipole field (IGRF: 6371.2 km)", None, None, |m, _| m.field().r_ref, |m, _, v| m.field_mut().r_ref = v)
        .real_param("dipole_coelevation", "rad", "Coelevation of the dipole axis (southern-pointing, direction of g11, h11, g10) in the Earth-fixed frame (DGRF 1975: 168.7 deg)", None, None, |m, _| m.field().coelevation, |m, _, v| m.field_mut().coelevation = v)
        .real_param("dipole_longitude", "rad", "East longitude of the dipole axis in the Earth-fixed frame (DGRF 1975: 109.5 deg)", None, None, |m, _| m.field().east_longitude, |m, _, v| m.field_mut().east_longitude = v)
        .real_param("greenwich_angle0", "rad", "Greenwich sidereal angle at t = 0 (without start_epoch_jd: the Earth-fixed frame turns by greenwich_angle0 + omega_E t)", None, None, |m, _| m.field().greenwich0, |m, _, v| m.field_mut().greenwich0 = v)
        .real_param("start_epoch_jd", "d", START_EPOCH_DESCRIPTION, None, None, |m, _| m.start_epoch_jd(), |m, _, v| *m.start_epoch_jd_mut() = v);
}
