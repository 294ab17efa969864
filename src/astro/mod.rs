//! Orbital mechanics: pure functions on nalgebra types, no state.

pub mod constants;
pub mod epoch;
pub mod gravity;
pub mod hill_frame;
pub mod igrf;
pub mod kepler;
pub mod lorentz;
pub mod magnetic_field;
pub mod mean_elements;

/// A physical quantity of the astrodynamics models (the FMI glue maps each to its variable).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Gravitational parameter μ.
    Mu,
    /// Equatorial radius R_e.
    EquatorialRadius,
    /// Second zonal harmonic J2.
    J2,
    /// Semimajor axis a.
    SemimajorAxis,
    /// Eccentricity e.
    Eccentricity,
    /// Inclination i.
    Inclination,
    /// Right ascension of the ascending node Ω.
    Raan,
    /// Argument of perigee ω.
    ArgPerigee,
    /// Mean anomaly at the start M0.
    MeanAnomaly,
    /// Perigee radius a (1 − e).
    PerigeeRadius,
    /// Earth rotation rate ω_E.
    EarthRotationRate,
    /// Dipole strength B0.
    FieldStrength,
    /// Reference radius of the field.
    FieldRadius,
    /// Coelevation of the dipole axis.
    DipoleCoelevation,
    /// East longitude of the dipole axis.
    DipoleLongitude,
    /// Greenwich angle at t = 0.
    GreenwichAngle,
}

/// A parameter outside its physical domain: which quantity, its value, and what is required.
#[derive(Clone, Debug, PartialEq)]
pub struct OutOfDomain {
    /// The quantity.
    pub quantity: Quantity,
    /// Its value.
    pub value: f64,
    /// What the model requires, in words (names physical quantities, no FMI variables).
    pub requirement: String,
}

impl OutOfDomain {
    /// `quantity` = `value` violates `requirement`.
    pub fn new(quantity: Quantity, value: f64, requirement: impl Into<String>) -> Self {
        Self { quantity, value, requirement: requirement.into() }
    }

    /// Checks `ok`, else the error.
    pub fn check(ok: bool, quantity: Quantity, value: f64, requirement: &str) -> Result<(), Self> {
        if ok { Ok(()) } else { Err(Self::new(quantity, value, requirement)) }
    }
}

impl std::fmt::Display for OutOfDomain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?} = {:?}: {}", self.quantity, self.value, self.requirement)
    }
}
