//! Equations of motion of the formation in ECI (paper 2, eq. 6–9).
//!
//! State x = [r_c, v_c, ρ_G, ρ̇_G]: the chief's absolute state and the deputy's position and
//! velocity relative to it, both in ECI. Carrying ρ_G instead of r_d is eq. 7 exactly and keeps
//! the relative state at full precision (no cancellation of two 7000 km positions).

use crate::astro::constants::GravityParams;
use crate::astro::epoch::StartEpoch;
use crate::astro::igrf::Coefficients;
use crate::astro::magnetic_field::{Dipole, DipoleParams};
use crate::astro::{gravity, lorentz};
use nalgebra::{SVector, Vector3};

/// How the Earth-fixed frame turns about the ECI 3-axis: the rotation angle θ(t).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EarthRotation {
    /// θ = θ_g0 + ω_E t with the dipole parameters' `greenwich0` and `omega_e` (no absolute
    /// epoch: the papers' model).
    Uniform,
    /// The IAU 2000 Earth rotation angle at the start epoch + t (IERS Conventions 2010 eq. 5.15,
    /// UT1 ≈ UTC; [`StartEpoch::earth_rotation_angle`]).
    Era(StartEpoch),
}

/// Which geomagnetic field acts on the charged deputy.
// The IGRF variant holds its 1.7 kB of coefficients inline so that the force model stays `Copy`
// and is read without an indirection in every derivative; there is one per plant.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FieldModel {
    /// The tilted dipole of [`Field::dipole`] (paper 2 eq. 9a; Wertz App. H).
    Dipole,
    /// IGRF-14 with the Gauss coefficients of one date (the start epoch; the secular variation
    /// during a run is neglected), truncated at `degree` (1..=13; 1 is the centred dipole).
    Igrf {
        /// Gauss coefficients [nT].
        coefficients: Coefficients,
        /// Truncation degree N.
        degree: usize,
    },
}

/// The geomagnetic field in ECI: a model in the Earth-fixed frame and the Earth's rotation.
/// The dipole parameters also give ω_E of the co-rotating plasma, v_rel = v − ω_E × r
/// (paper 1 eq. 13), for every model; with an epoch the field turns by the ERA, whose rate
/// (7.2921151e-5 rad/s) differs from the default ω_E by 1.0e-7 of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Field {
    /// The dipole (the field of [`FieldModel::Dipole`]; its `omega_e` is the ω_E of v_rel and,
    /// with `greenwich0`, the uniform rotation).
    pub dipole: Dipole,
    /// Which field.
    pub model: FieldModel,
    /// How the Earth-fixed frame turns.
    pub rotation: EarthRotation,
}

impl From<Dipole> for Field {
    fn from(dipole: Dipole) -> Self {
        Self { dipole, model: FieldModel::Dipole, rotation: EarthRotation::Uniform }
    }
}

impl From<DipoleParams> for Field {
    fn from(p: DipoleParams) -> Self {
        Dipole::from(p).into()
    }
}

/// The field's orientation at one time, shared by several evaluations (RK4's two midpoint
/// stages, chief and deputy): the Earth rotation angle and the dipole axis m̂ in ECI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orientation {
    /// Rotation angle of the Earth-fixed frame [rad].
    pub angle: f64,
    /// Dipole axis in ECI (for [`FieldModel::Dipole`]; zero otherwise).
    pub axis: Vector3<f64>,
}

impl Field {
    /// Rotation angle θ(t) of the Earth-fixed frame [rad].
    pub fn rotation_angle(&self, t: f64) -> f64 {
        match self.rotation {
            EarthRotation::Uniform => self.dipole.params.greenwich0 + self.dipole.params.omega_e * t,
            EarthRotation::Era(epoch) => epoch.earth_rotation_angle(t),
        }
    }

    /// The orientation at time t. For the dipole with uniform rotation the axis is
    /// [`Dipole::axis_eci`] bit for bit.
    pub fn orientation(&self, t: f64) -> Orientation {
        let angle = self.rotation_angle(t);
        let axis = match self.model {
            FieldModel::Dipole => self.dipole.axis_at_angle(angle),
            FieldModel::Igrf { .. } => Vector3::zeros(),
        };
        Orientation { angle, axis }
    }

    /// Field b_G [T] at ECI position r for a known orientation. IGRF at r = 0 (no field there) is
    /// NaN, as the dipole's is, so the state goes non-finite and the step is refused.
    #[inline(always)]
    pub fn field_at(&self, o: &Orientation, r: &Vector3<f64>) -> Vector3<f64> {
        match &self.model {
            FieldModel::Dipole => self.dipole.params.field_with_axis(&o.axis, r),
            FieldModel::Igrf { coefficients, degree } => {
                coefficients.field_eci(*degree, o.angle, r).unwrap_or_else(|_| Vector3::repeat(f64::NAN))
            }
        }
    }

    /// Field b_G [T] at ECI position r and time t.
    pub fn field(&self, t: f64, r: &Vector3<f64>) -> Vector3<f64> {
        self.field_at(&self.orientation(t), r)
    }

    /// Earth angular velocity vector ω_E ĝ3 of v_rel [rad/s].
    pub fn omega_vec(&self) -> Vector3<f64> {
        self.dipole.omega_vec()
    }
}

/// Formation state [r_c, v_c, ρ_G, ρ̇_G] in ECI [m, m/s].
pub type State = SVector<f64, 12>;

/// Physical model of the plant: which forces act, with which constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Forces {
    /// Gravity constants (μ, R_e, J2).
    pub gravity: GravityParams,
    /// Geomagnetic field model and Earth rotation.
    pub field: Field,
    /// Include the J2 perturbation on both spacecraft.
    pub j2: bool,
    /// Include the Lorentz force on the deputy.
    pub lorentz: bool,
    /// RK4's second midpoint stage takes the field of its first (a cached evaluation for the
    /// costly IGRF: the two points are a h²/4, about 2 cm at h = 0.1 s, apart).
    pub reuse_midpoint_field: bool,
}

impl Default for Forces {
    fn default() -> Self {
        Self {
            gravity: GravityParams::default(),
            field: DipoleParams::default().into(),
            j2: true,
            lorentz: true,
            reuse_midpoint_field: false,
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
    #[inline(always)]
    pub fn perturbation(&self, r: &Vector3<f64>) -> Vector3<f64> {
        if self.j2 { gravity::j2_perturbation(&self.gravity, r) } else { Vector3::zeros() }
    }

    /// Gravitational acceleration (eq. 6): two-body plus J2 when enabled.
    #[inline(always)]
    pub fn gravity(&self, r: &Vector3<f64>) -> Vector3<f64> {
        if self.j2 { gravity::acceleration(&self.gravity, r) } else { gravity::two_body(self.gravity.mu, r) }
    }

    /// Lorentz acceleration on the deputy at (t, r_d, v_d) for specific charge q̂ (eq. 9a).
    pub fn lorentz(&self, t: f64, q_m: f64, r_d: &Vector3<f64>, v_d: &Vector3<f64>) -> Vector3<f64> {
        self.lorentz_at(&self.field.orientation(t), q_m, r_d, v_d)
    }

    /// As [`Forces::lorentz`], for the field orientation at t already computed.
    #[inline(always)]
    fn lorentz_at(&self, o: &Orientation, q_m: f64, r_d: &Vector3<f64>, v_d: &Vector3<f64>) -> Vector3<f64> {
        if !self.lorentz || q_m == 0.0 {
            return Vector3::zeros();
        }
        self.lorentz_in(q_m, &self.field.field_at(o, r_d), r_d, v_d)
    }

    /// Eq. 9a in the field b at the deputy.
    #[inline(always)]
    fn lorentz_in(&self, q_m: f64, b: &Vector3<f64>, r_d: &Vector3<f64>, v_d: &Vector3<f64>) -> Vector3<f64> {
        let v_rel = lorentz::relative_velocity(&self.field.omega_vec(), r_d, v_d);
        lorentz::acceleration(q_m, &v_rel, b)
    }

    /// As [`Forces::derivative_at`], with the field at the deputy given (`Some`) or evaluated
    /// and returned, for RK4's midpoint reuse ([`Forces::reuse_midpoint_field`]).
    pub fn derivative_in_field(
        &self,
        o: &Orientation,
        q_m: f64,
        x: &State,
        b: Option<Vector3<f64>>,
    ) -> (State, Vector3<f64>) {
        let (d, b) = self.parts_derivative_in_field(o, q_m, &Parts::of(x), b);
        (d.state(), b)
    }

    /// [`Forces::derivative_in_field`] over the state's parts.
    #[inline(always)]
    pub fn parts_derivative_in_field(
        &self,
        o: &Orientation,
        q_m: f64,
        x: &Parts,
        b: Option<Vector3<f64>>,
    ) -> (Parts, Vector3<f64>) {
        let r_d = x.r_c + x.rho;
        let v_d = x.v_c + x.rho_dot;
        let b = b.unwrap_or_else(|| self.field.field_at(o, &r_d));
        let a_c = self.gravity(&x.r_c);
        let f =
            if !self.lorentz || q_m == 0.0 { Vector3::zeros() } else { self.lorentz_in(q_m, &b, &r_d, &v_d) };
        let a_rel = self.gravity(&r_d) - a_c + f;
        (Parts { r_c: x.v_c, v_c: a_c, rho: x.rho_dot, rho_dot: a_rel }, b)
    }

    /// Time derivative of the state (eq. 6a and eq. 7 with f_ct from eq. 9a), q̂ held constant.
    pub fn derivative(&self, t: f64, q_m: f64, x: &State) -> State {
        self.derivative_at(&self.field.orientation(t), q_m, x)
    }

    /// As [`Forces::derivative`], for the field orientation at t already computed (RK4's two
    /// midpoint stages share it).
    pub fn derivative_at(&self, o: &Orientation, q_m: f64, x: &State) -> State {
        self.parts_derivative_at(o, q_m, &Parts::of(x)).state()
    }

    /// [`Forces::derivative_at`] over the state's parts (eq. 6a, 7, 9a): the same operations on
    /// the same values, so the same bits, without a 12-vector built and taken apart per stage.
    #[inline(always)]
    pub fn parts_derivative_at(&self, o: &Orientation, q_m: f64, x: &Parts) -> Parts {
        let r_d = x.r_c + x.rho;
        let v_d = x.v_c + x.rho_dot;
        let a_c = self.gravity(&x.r_c);
        let a_rel = self.gravity(&r_d) - a_c + self.lorentz_at(o, q_m, &r_d, &v_d);
        Parts { r_c: x.v_c, v_c: a_c, rho: x.rho_dot, rho_dot: a_rel }
    }
}

/// A state [`State`] (or its derivative) as its four 3-vectors (r_c, v_c, ρ_G, ρ̇_G): RK4 works
/// on these, so that each stage's derivative and combination is written over the parts the
/// equations of motion use instead of being split from and joined into a 12-vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parts {
    /// Chief position r_c (or its rate).
    pub r_c: Vector3<f64>,
    /// Chief velocity v_c (or its rate).
    pub v_c: Vector3<f64>,
    /// Relative position ρ_G (or its rate).
    pub rho: Vector3<f64>,
    /// Relative velocity ρ̇_G (or its rate).
    pub rho_dot: Vector3<f64>,
}

impl Parts {
    /// The parts of a state.
    pub fn of(x: &State) -> Self {
        let (r_c, v_c, rho, rho_dot) = split(x);
        Self { r_c, v_c, rho, rho_dot }
    }

    /// The state of these parts.
    pub fn state(&self) -> State {
        join(&self.r_c, &self.v_c, &self.rho, &self.rho_dot)
    }

    /// self + k s, element by element (the same operations as on the 12-vectors).
    #[inline(always)]
    pub fn plus_scaled(&self, k: &Parts, s: f64) -> Self {
        Self {
            r_c: self.r_c + k.r_c * s,
            v_c: self.v_c + k.v_c * s,
            rho: self.rho + k.rho * s,
            rho_dot: self.rho_dot + k.rho_dot * s,
        }
    }
}
