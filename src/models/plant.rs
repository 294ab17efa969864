//! The formation plant as an FMU model: its variable table and the glue to [`crate::plant`].

use crate::astro::constants::GravityParams;
use crate::astro::igrf;
use crate::astro::kepler::{self, InitialElements as ChiefOrbit};
use crate::astro::lorentz;
use crate::astro::magnetic_field::DipoleParams;
use crate::astro::mean_elements;
use crate::control::reference;
use crate::fmi::bytes::{ByteReader, ByteWriter};
use crate::fmi::log::Logger;
use crate::fmi::model::{Causality, DefaultExperiment, DiscreteUpdate, Feedthrough, Model, Table, Variable};
use crate::fmi::status::ModelError;
use crate::plant::dynamics::{EarthRotation, Field, FieldModel, Forces, State};
use crate::plant::integrator::Integrator;
use crate::plant::{Actuator, Plant, PlantInputs};
use nalgebra::{Matrix3x6, Vector3};
use std::sync::OnceLock;

/// Paper 2, Sec. 4.2: a = 7092 km, e = 0.1, i = 0, ω = Ω = π/4, starting at perigee.
pub const PAPER2_SEC42: ChiefOrbit = ChiefOrbit {
    a: 7.092e6,
    e: 0.1,
    i: 0.0,
    raan: std::f64::consts::FRAC_PI_4,
    argp: std::f64::consts::FRAC_PI_4,
    m0: 0.0,
};

/// Parameters of the plant FMU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantParams {
    /// Chief's initial orbit.
    pub chief: ChiefOrbit,
    /// Deputy's initial position relative to the chief, Hill frame [m].
    pub rho0: Vector3<f64>,
    /// Deputy's initial velocity relative to the chief, Hill frame [m/s].
    pub rho_dot0: Vector3<f64>,
    /// Gravity constants.
    pub gravity: GravityParams,
    /// Dipole parameters (the field with `field_model = 0`; ω_E of v_rel always).
    pub field: DipoleParams,
    /// 0: tilted dipole; 1: IGRF-14.
    pub field_model: i64,
    /// IGRF truncation degree (1..=13).
    pub igrf_degree: i64,
    /// RK4's second midpoint stage reuses the first's IGRF field (a cached evaluation).
    pub igrf_midpoint_reuse: bool,
    /// Julian date (UTC) of t = 0; 0 = no absolute epoch.
    pub start_epoch_jd: f64,
    /// The chief_* elements are Brouwer mean elements (converted to osculating at initialization).
    pub chief_mean: bool,
    /// J2 on.
    pub j2: bool,
    /// Lorentz force on.
    pub lorentz: bool,
    /// 0: RK4, 1: DOP853.
    pub integrator: i64,
    /// RK4 maximum step [s].
    pub rk4_step: f64,
    /// DOP853 relative tolerance.
    pub rel_tol: f64,
    /// DOP853 absolute tolerance [m, m/s].
    pub abs_tol: f64,
    /// Thruster magnitude error: applied Δv = impulse_scale × commanded dv (1: exact).
    pub impulse_scale: f64,
    /// Charge-control error: acting specific charge = charge_scale × commanded q_m (1: exact).
    pub charge_scale: f64,
}

impl Default for PlantParams {
    /// Paper 2, Sec. 4.2, the deputy on the 2 km elliptic PCO (eq. 14–15 at θ = 0).
    fn default() -> Self {
        let chief = PAPER2_SEC42;
        let gravity = GravityParams::default();
        let rp = chief.a * (1.0 - chief.e);
        let h = (gravity.mu * chief.a * (1.0 - chief.e * chief.e)).sqrt();
        let (rho0, rho_dot0) = reference::elliptic_pco(2000.0, chief.e, 1.0, 0.0, h / (rp * rp));
        Self {
            chief,
            rho0,
            rho_dot0,
            gravity,
            field: DipoleParams::default(),
            field_model: 0,
            igrf_degree: igrf::MAX_DEGREE as i64,
            igrf_midpoint_reuse: false,
            start_epoch_jd: 0.0,
            chief_mean: false,
            j2: true,
            lorentz: true,
            integrator: 0,
            rk4_step: 0.1,
            rel_tol: 1e-12,
            abs_tol: 1e-6,
            impulse_scale: 1.0,
            charge_scale: 1.0,
        }
    }
}

impl PlantParams {
    /// Validates every parameter; the error names the variable.
    pub fn validate(&self) -> Result<(), String> {
        if self.igrf_midpoint_reuse && !(self.field_model == 1 && self.integrator == 0) {
            return Err(format!(
                "igrf_midpoint_reuse = true does not apply with field_model = {}, integrator = {}: it caches the IGRF-14 field (field_model = 1) between RK4's midpoint stages (integrator = 0)",
                self.field_model, self.integrator
            ));
        }
        let g = &self.gravity;
        g.validate().map_err(|e| super::named(&e))?;
        self.field.validate().map_err(|e| super::named(&e))?;
        for (name, v, ok) in [
            ("rk4_step", self.rk4_step, self.rk4_step >= 1e-6),
            ("rel_tol", self.rel_tol, self.rel_tol > 0.0),
            ("abs_tol", self.abs_tol, self.abs_tol > 0.0),
        ] {
            if !(ok && v.is_finite()) {
                let bound = if name == "rk4_step" { "at least 1e-6 s" } else { "positive" };
                return Err(format!("{name} = {v:?} must be {bound} and finite"));
            }
        }
        for (name, v) in [("impulse_scale", self.impulse_scale), ("charge_scale", self.charge_scale)] {
            if !(v > 0.0 && v <= MAX_ACTUATOR_SCALE) {
                return Err(format!(
                    "{name} = {v:?} must be positive, finite and at most {MAX_ACTUATOR_SCALE:?} (a factor on the commanded value; 1 = exact)"
                ));
            }
        }
        for (name, v) in [("rho0", &self.rho0), ("rhodot0", &self.rho_dot0)] {
            if v.iter().any(|c| !c.is_finite()) {
                return Err(format!("deputy_{name}_* = {:?} must be finite", v.as_slice()));
            }
        }
        self.chief.validate(g.r_e).map_err(|e| super::named(&e))?;
        if !(0..=1).contains(&self.integrator) {
            return Err(format!("integrator = {} must be 0 (RK4) or 1 (DOP853)", self.integrator));
        }
        self.geomagnetic_field().map(|_| ())
    }

    /// The field these parameters select, with its checks (errors name the variables):
    /// `field_model` 0 (dipole) or 1 (IGRF-14, which needs `start_epoch_jd`), `igrf_degree` in
    /// 1..=13 and only with IGRF, `start_epoch_jd` in 1900.0–2030.0 and not together with a
    /// non-zero `greenwich_angle0` (the ERA replaces it); with IGRF the dipole's B0, R_B and axis
    /// do not apply and must stay at their defaults.
    pub fn geomagnetic_field(&self) -> Result<Field, String> {
        let igrf = match self.field_model {
            0 => false,
            1 => true,
            m => return Err(format!("field_model = {m} must be 0 (tilted dipole) or 1 (IGRF-14)")),
        };
        let max = igrf::MAX_DEGREE as i64;
        let degree = match self.igrf_degree {
            n @ 1.. if n <= max => n as usize,
            n => return Err(format!("igrf_degree = {n} must lie in 1..={max}")),
        };
        if !igrf && self.igrf_degree != max {
            return Err(format!(
                "igrf_degree = {} does not apply with field_model = 0 (the tilted dipole): leave it at its default ({max})",
                self.igrf_degree
            ));
        }
        let epoch = super::start_epoch(self.start_epoch_jd)?;
        if epoch.is_some() && self.field.greenwich0 != 0.0 {
            return Err(format!(
                "start_epoch_jd = {:?} and greenwich_angle0 = {:?} both set the Earth's rotation angle: with an epoch it is the IAU 2000 Earth rotation angle; leave greenwich_angle0 at 0",
                self.start_epoch_jd, self.field.greenwich0
            ));
        }
        let model = match (igrf, epoch) {
            (false, _) => FieldModel::Dipole,
            (true, None) => {
                return Err(
                    "field_model = 1 (IGRF-14) needs start_epoch_jd (the Julian date UTC of t = 0): the coefficients are those of a date, and the Earth rotation angle comes from it"
                        .into(),
                );
            }
            (true, Some((_, coefficients))) => {
                let d = DipoleParams::default();
                for (name, v, v0) in [
                    ("B0", self.field.b0, d.b0),
                    ("R_B", self.field.r_ref, d.r_ref),
                    ("dipole_coelevation", self.field.coelevation, d.coelevation),
                    ("dipole_longitude", self.field.east_longitude, d.east_longitude),
                ] {
                    if v.to_bits() != v0.to_bits() {
                        return Err(format!(
                            "{name} = {v:?} does not apply with field_model = 1 (IGRF-14 gives the field): leave it at its default ({v0:?})"
                        ));
                    }
                }
                FieldModel::Igrf { coefficients, degree }
            }
        };
        let rotation = epoch.map_or(EarthRotation::Uniform, |(e, _)| EarthRotation::Era(e));
        Ok(Field { dipole: self.field.into(), model, rotation })
    }

    /// The force model these parameters describe (after [`Self::validate`]; an invalid field
    /// selection is the error of [`Self::geomagnetic_field`]).
    pub fn forces(&self) -> Result<Forces, String> {
        let field = self.geomagnetic_field()?;
        Ok(Forces {
            gravity: self.gravity,
            field,
            j2: self.j2,
            lorentz: self.lorentz,
            reuse_midpoint_field: self.igrf_midpoint_reuse,
        })
    }

    /// The actuator errors these parameters describe.
    pub fn actuator(&self) -> Actuator {
        Actuator { impulse_scale: self.impulse_scale, charge_scale: self.charge_scale }
    }

    /// The integrator these parameters describe.
    pub fn integrator(&self) -> Integrator {
        if self.integrator == 1 {
            Integrator::Dop853 { rel_tol: self.rel_tol, abs_tol: self.abs_tol }
        } else {
            Integrator::Rk4 { step: self.rk4_step }
        }
    }

    /// A plant at the initial state these parameters describe (the error of [`Self::forces`]
    /// for an invalid field selection; call [`Self::validate`] first for the other checks).
    pub fn build(&self, t0: f64) -> Result<Plant, String> {
        let forces = self.forces()?;
        let mut plant = if self.chief_mean {
            let (r, v) = mean_elements::state_from_mean(&self.chief.nonsingular(), &self.gravity);
            Plant::from_chief_state(forces, self.integrator(), t0, (&r, &v), &self.rho0, &self.rho_dot0)
        } else {
            Plant::new(forces, self.integrator(), t0, &self.chief.elements(), &self.rho0, &self.rho_dot0)
        };
        plant.actuator = self.actuator();
        Ok(plant)
    }
}

/// Output values: all refreshed once after a step or a state change, `f_l` alone after q_m
/// changed (from the cached `v_rel` and `b`; the other outputs do not depend on the inputs).
#[derive(Clone, Copy, Debug, Default)]
struct Outputs {
    /// The measured states rho, rho_dot, r_c, v_c, r_d, v_d as the columns ([`RHO`] ..
    /// [`V_D`]): column-major, their 18 values lie in the order of their consecutive value
    /// references, so the variable table declares them as one run (one copy per get).
    measured: Matrix3x6<f64>,
    b: Vector3<f64>,
    /// Deputy velocity relative to the co-rotating field, v_rel = v_d - ω_E × r_d (for f_l).
    v_rel: Vector3<f64>,
    f_l: Vector3<f64>,
}

/// Columns of [`Outputs::measured`].
const RHO: usize = 0;
const RHO_DOT: usize = 1;
const R_C: usize = 2;
const V_C: usize = 3;
const R_D: usize = 4;
const V_D: usize = 5;

/// The plant FMU model.
pub struct PlantModel {
    /// Parameters.
    pub p: PlantParams,
    /// Inputs.
    pub u: PlantInputs,
    /// The plant, once initialized.
    pub plant: Option<Plant>,
    out: Outputs,
    /// Which regime warnings were logged in this run (charge, impulse).
    warned: [bool; 2],
}

/// Largest impulse_scale and charge_scale accepted: an order of magnitude, far beyond any
/// actuator error a dispersion study means.
pub const MAX_ACTUATOR_SCALE: f64 = 10.0;
/// Most RK4 substeps one communication step may take (about 2.5 s on one core).
pub const MAX_RK4_SUBSTEPS: f64 = 1e7;
/// Specific charges above this warn: ten times the largest the papers' controllers command
/// (3.1e-3 C/kg), beyond the charging the Lorentz-augmented formation studies assume.
pub const WARN_Q_M: f64 = 0.03;
/// Impulses above this warn: far beyond formation-keeping thrust (the papers' are ~0.02 m/s).
pub const WARN_DV: f64 = 100.0;
/// RK4 steps longer than this fraction of the orbital period warn: RK4's position error grows as
/// h⁴, from 8e-6 m per orbit at 0.1 s (the J2 test) to about 1 m at T/3000 (2 s at 7092 km).
pub const WARN_RK4_FRACTION: f64 = 1.0 / 3000.0;

shared_params_in_p!(PlantModel);

impl PlantModel {
    /// Warns once per run about inputs outside the regime the model is meant for.
    fn warn_regime(&mut self, log: &dyn Logger) {
        let q = self.u.q_m;
        if q.abs() > WARN_Q_M && !self.warned[0] {
            self.warned[0] = true;
            log.warning(&format!(
                "q_m = {q} C/kg exceeds {WARN_Q_M} C/kg, far beyond the charging the model is meant for"
            ));
        }
        // |Δv| only when the warning can still fire for a pending impulse (not every step).
        if self.warned[1] {
            return;
        }
        let pending = self.plant.as_ref().is_some_and(|p| p.last_impulse_count != self.u.impulse_count);
        let dv = if pending { self.u.dv_hill.norm() } else { 0.0 };
        if pending && dv > WARN_DV {
            self.warned[1] = true;
            log.warning(&format!(
                "an impulse of {dv} m/s exceeds {WARN_DV} m/s, far beyond formation-keeping thrust"
            ));
        }
    }

    /// |r_c| − R_e and |r_d| − R_e (the event indicators and the altitude outputs, computed when
    /// read: few masters read them, and the step tests the impact on squares); None before
    /// initialization.
    fn altitudes(&self) -> Option<[f64; 2]> {
        let p = self.plant.as_ref()?;
        let r_e = p.forces.gravity.r_e;
        Some([p.chief().0.norm() - r_e, p.deputy().0.norm() - r_e])
    }

    fn plant(&self) -> Result<&Plant, ModelError> {
        self.plant.as_ref().ok_or_else(|| "plant not initialized".into())
    }

    fn plant_mut(&mut self) -> Result<&mut Plant, ModelError> {
        self.plant.as_mut().ok_or_else(|| "plant not initialized".into())
    }

    /// dx/dt at the current time and state (eq. 6a, 7, 9a), the same function RK4 and DOP853
    /// integrate; zero before initialization.
    fn derivative(&self) -> State {
        self.plant
            .as_ref()
            .map_or(State::zeros(), |p| p.forces.derivative(p.t, p.actuator.charge(self.u.q_m), &p.x))
    }

    /// Chief osculating [a, e, i, Ω, ω, θ], computed on demand (few masters read them).
    fn osculating(&self) -> [f64; 6] {
        let Some(p) = &self.plant else { return [0.0; 6] };
        let (r_c, v_c) =
            (self.out.measured.column(R_C).into_owned(), self.out.measured.column(V_C).into_owned());
        let el = kepler::state_to_elements(p.forces.gravity.mu, &r_c, &v_c);
        [el.a, el.e, el.i, el.raan, el.argp, el.nu]
    }
}

fn table() -> Vec<Variable<PlantModel>> {
    use Causality::{Input, Local, Output, Parameter};
    let mut t = Table::<PlantModel>::default();
    super::shared_parameters(
        &mut t,
        "initial",
        "Chief mean anomaly at the start time (0: the run starts at perigee passage)",
        kepler::MAX_ECCENTRICITY,
    );
    t.real_vec3("deputy_rho0", "m", "Deputy initial position relative to the chief in the chief's Hill frame (x radial, y along-track, z orbit normal)", Parameter, false, |m, k| m.p.rho0[k], Some(|m, k, v| m.p.rho0[k] = v))
        .run(3, |m| m.p.rho0.as_slice(), Some(|m| m.p.rho0.as_mut_slice()))
        .real_vec3("deputy_rhodot0", "m/s", "Deputy initial velocity relative to the chief, Hill frame (d/dt of deputy_rho0, eq. 5b)", Parameter, false, |m, k| m.p.rho_dot0[k], Some(|m, k, v| m.p.rho_dot0[k] = v))
        .run(3, |m| m.p.rho_dot0.as_slice(), Some(|m| m.p.rho_dot0.as_mut_slice()))
        .boolean("chief_mean_elements", "The chief_* elements are Brouwer mean elements (first order, Schaub & Junkins App. F), converted to osculating at initialization", Parameter, |m| m.p.chief_mean as i64, Some(|m, v| m.p.chief_mean = v != 0))
        .boolean("enable_J2", "Include the J2 perturbation on chief and deputy", Parameter, |m| m.p.j2 as i64, Some(|m, v| m.p.j2 = v != 0))
        .boolean("enable_lorentz", "Include the Lorentz force on the charged deputy", Parameter, |m| m.p.lorentz as i64, Some(|m, v| m.p.lorentz = v != 0))
        .integer("field_model", "Geomagnetic field of the Lorentz force (eq. 9a) and of B_*: 0 = tilted dipole co-rotating with the Earth (B0, R_B, dipole_coelevation, dipole_longitude; the papers' model), 1 = IGRF-14 of IAGA V-MOD (degree igrf_degree, coefficients of the decimal year at start_epoch_jd, which it needs)", Parameter, Some(0), Some(1), |m| m.p.field_model, Some(|m, v| m.p.field_model = v))
        .integer("igrf_degree", "Truncation degree N of IGRF-14 (field_model = 1): 1..=13, 13 = the full main field, 1 = the centred dipole (g10, g11, h11) of the epoch", Parameter, Some(1), Some(13), |m| m.p.igrf_degree, Some(|m, v| m.p.igrf_degree = v))
        .boolean("igrf_midpoint_reuse", "Cached IGRF-14 evaluation (field_model = 1, integrator = 0): RK4's second midpoint stage takes the field of its first, the two points a h^2/4 (about 2 cm at 0.1 s) apart; relative field error below 1e-8, a quarter fewer field evaluations", Parameter, |m| m.p.igrf_midpoint_reuse as i64, Some(|m, v| m.p.igrf_midpoint_reuse = v != 0))
        .integer("integrator", "Integration method: 0 = fixed-step RK4 (step rk4_step), 1 = adaptive DOP853 (rel_tol, abs_tol)", Parameter, Some(0), Some(1), |m| m.p.integrator, Some(|m, v| m.p.integrator = v))
        .real_param("rk4_step", "s", "Maximum RK4 step; each communication step is cut into equal substeps no longer than this", None, None, |m, _| m.p.rk4_step, |m, _, v| m.p.rk4_step = v)
        .real_param("rel_tol", "1", "DOP853 relative tolerance", None, None, |m, _| m.p.rel_tol, |m, _, v| m.p.rel_tol = v)
        .real_param("abs_tol", "1", "DOP853 absolute tolerance (applies to m and m/s state components)", None, None, |m, _| m.p.abs_tol, |m, _, v| m.p.abs_tol = v)
        .real("q_m", "C/kg", "Deputy specific charge q/m, held constant over the communication step (the charge acting is charge_scale q_m)", Input, |m, _| m.u.q_m, Some(|m, _, v| m.u.q_m = v))
        .real_vec3("dv", "m/s", "Impulse delta-v in the chief's Hill frame, applied (times impulse_scale) once when impulse_count changes: at the start of the next step (co-simulation) or at the event (event mode, Model Exchange)", Input, true, |m, k| m.u.dv_hill[k], Some(|m, k, v| m.u.dv_hill[k] = v))
        .run(3, |m| m.u.dv_hill.as_slice(), Some(|m| m.u.dv_hill.as_mut_slice()))
        .integer("impulse_count", "Impulse counter: when it differs from its value at the last applied impulse (0 before the first), dv is applied once, at the start of the next step (co-simulation) or in event mode (fmi2NewDiscreteStates / fmi3UpdateDiscreteStates)", Input, None, None, |m| m.u.impulse_count, Some(|m, v| m.u.impulse_count = v))
        .real_vec3("rho", "m", "Deputy position relative to the chief, Hill frame (eq. 5a)", Output, false, |m, k| m.out.measured[(k, RHO)], None)
        .real_vec3("rhodot", "m/s", "Deputy velocity relative to the chief, Hill frame (eq. 5b)", Output, false, |m, k| m.out.measured[(k, RHO_DOT)], None)
        .real_vec3("r_c", "m", "Chief position, ECI (continuous state)", Output, false, |m, k| m.out.measured[(k, R_C)], None)
        .nominal(3, 7e6)
        .real_vec3("v_c", "m/s", "Chief velocity, ECI (continuous state)", Output, false, |m, k| m.out.measured[(k, V_C)], None)
        .nominal(3, 7.5e3)
        .real_vec3("r_d", "m", "Deputy position, ECI", Output, false, |m, k| m.out.measured[(k, R_D)], None)
        .real_vec3("v_d", "m/s", "Deputy velocity, ECI", Output, false, |m, k| m.out.measured[(k, V_D)], None)
        .run(18, |m| m.out.measured.as_slice(), None)
        .real("chief_osc_a", "m", "Chief osculating semimajor axis", Output, |m, _| m.osculating()[0], None)
        .real("chief_osc_e", "1", "Chief osculating eccentricity", Output, |m, _| m.osculating()[1], None)
        .real("chief_osc_i", "rad", "Chief osculating inclination", Output, |m, _| m.osculating()[2], None)
        .real("chief_osc_raan", "rad", "Chief osculating right ascension of the ascending node (0 for an equatorial orbit)", Output, |m, _| m.osculating()[3], None)
        .real("chief_osc_argp", "rad", "Chief osculating argument of perigee (from the ECI 1-axis for an equatorial orbit)", Output, |m, _| m.osculating()[4], None)
        .real("chief_true_anomaly", "rad", "Chief osculating true anomaly", Output, |m, _| m.osculating()[5], None)
        .real_vec3("B", "T", "Geomagnetic field at the deputy, ECI (the model of field_model)", Output, false, |m, k| m.out.b[k], None)
        .run(3, |m| m.out.b.as_slice(), None)
        .real_vec3("f_L", "m/s2", "Lorentz acceleration on the deputy for the current effective specific charge charge_scale q_m, ECI", Output, false, |m, k| m.out.f_l[k], None)
        .run(3, |m| m.out.f_l.as_slice(), None)
        .feedthrough(3, Feedthrough::Inputs(&["q_m"]))
        .real("dv_total", "m/s", "Sum of the magnitudes of the impulses applied so far (each impulse_scale times the commanded dv)", Output, |m, _| m.plant.as_ref().map_or(0.0, |p| p.dv_total), None)
        .discrete(1)
        .integer("impulses_applied", "Number of impulses applied so far", Output, None, None, |m| m.plant.as_ref().map_or(0, |p| p.impulses_applied), None)
        .real("altitude_chief", "m", "Chief distance above the sphere of radius R_e, |r_c| - R_e (event indicator: impact at 0)", Output, |m, _| m.altitudes().map_or(0.0, |a| a[0]), None)
        .real("altitude_deputy", "m", "Deputy distance above the sphere of radius R_e, |r_d| - R_e (event indicator: impact at 0)", Output, |m, _| m.altitudes().map_or(0.0, |a| a[1]), None)
        .real_vec3("rho_eci", "m", "Deputy position relative to the chief, ECI (continuous state, eq. 7)", Local, false, |m, k| m.plant.as_ref().map_or(0.0, |p| p.x[6 + k]), None)
        .nominal(3, 1e3)
        .real_vec3("rhodot_eci", "m/s", "Deputy velocity relative to the chief, ECI (continuous state)", Local, false, |m, k| m.plant.as_ref().map_or(0.0, |p| p.x[9 + k]), None)
        .nominal(3, 1.0)
        .real_vec3("der(r_c)", "m/s", "Time derivative of r_c (eq. 6a)", Local, false, |m, k| m.derivative()[k], None)
        .derivatives_of(3, "r_c_")
        .real_vec3("der(v_c)", "m/s2", "Time derivative of v_c: gravity with J2 (eq. 6a, 8)", Local, false, |m, k| m.derivative()[3 + k], None)
        .derivatives_of(3, "v_c_")
        .real_vec3("der(rho_eci)", "m/s", "Time derivative of rho_eci (eq. 7)", Local, false, |m, k| m.derivative()[6 + k], None)
        .derivatives_of(3, "rho_eci_")
        .real_vec3("der(rhodot_eci)", "m/s2", "Time derivative of rhodot_eci: differential gravity and the Lorentz force (eq. 7, 9a)", Local, false, |m, k| m.derivative()[9 + k], None)
        .derivatives_of(3, "rhodot_eci_")
        .feedthrough(3, Feedthrough::Inputs(&["q_m"]))
        // Appended after every other variable so that the value references above stay as they were.
        .real_param("impulse_scale", "1", "Thruster magnitude error (Monte Carlo dispersions): the applied impulse is impulse_scale times the commanded dv (0 < impulse_scale <= 10; 1 = exact)", None, Some(MAX_ACTUATOR_SCALE), |m, _| m.p.impulse_scale, |m, _, v| m.p.impulse_scale = v)
        .real_param("charge_scale", "1", "Charge-control error (Monte Carlo dispersions): the specific charge acting in the Lorentz force (eq. 9a; f_L_*, der(rhodot_eci_*)) is charge_scale times the commanded q_m (0 < charge_scale <= 10; 1 = exact)", None, Some(MAX_ACTUATOR_SCALE), |m, _| m.p.charge_scale, |m, _, v| m.p.charge_scale = v);
    t.build()
}

impl Model for PlantModel {
    const IDENTIFIER: &'static str = "FormationPlant";
    const DESCRIPTION: &'static str = "Chief and charged deputy in Earth orbit (ECI): two-body + J2 gravity, geomagnetic Lorentz force on the deputy (tilted dipole co-rotating with the Earth), impulsive delta-v";
    const EXPERIMENT: DefaultExperiment = DefaultExperiment { start: 0.0, stop: 5944.0, step: 1.0 };

    fn new() -> Self {
        Self {
            p: PlantParams::default(),
            u: PlantInputs::default(),
            plant: None,
            out: Outputs::default(),
            warned: [false; 2],
        }
    }

    fn variables() -> &'static [Variable<Self>] {
        static VARS: OnceLock<Vec<Variable<PlantModel>>> = OnceLock::new();
        VARS.get_or_init(table)
    }

    fn initialize(
        &mut self,
        start_time: f64,
        _stop_time: Option<f64>,
        log: &dyn Logger,
    ) -> Result<(), ModelError> {
        self.p.validate()?;
        self.plant = Some(self.p.build(start_time)?);
        self.warned = [false; 2];
        let period = kepler::period(self.p.gravity.mu, self.p.chief.a);
        if self.p.integrator == 0 && self.p.rk4_step > WARN_RK4_FRACTION * period {
            log.warning(&format!(
                "rk4_step = {} s is longer than T/3000 = {:.2} s of this orbit: RK4's position error grows as h^4 (about 1 m per orbit at T/3000); use a shorter rk4_step or integrator = 1",
                self.p.rk4_step,
                WARN_RK4_FRACTION * period
            ));
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &dyn Logger) -> Result<(), ModelError> {
        // h / rk4_step ≤ MAX_RK4_SUBSTEPS, without a division per step (a NaN is over it).
        if self.p.integrator == 0 && (h > MAX_RK4_SUBSTEPS * self.p.rk4_step || h.is_nan()) {
            let n = h / self.p.rk4_step;
            return Err(ModelError::Discard(format!(
                "a communication step of {h} s needs {n:.3e} RK4 substeps of rk4_step = {} s, over the limit of {MAX_RK4_SUBSTEPS:.0e} per step (a few seconds): take shorter communication steps or a larger rk4_step",
                self.p.rk4_step
            )));
        }
        self.warn_regime(log);
        let u = self.u;
        let plant = self.plant_mut()?;
        plant.t = t;
        plant.step(&u, h)?;
        // |r| ≤ R_e as |r|² ≤ R_e² (no square root per step); the altitudes for the message only.
        let r_e2 = plant.forces.gravity.r_e * plant.forces.gravity.r_e;
        if plant.chief().0.norm_squared() > r_e2 && plant.deputy().0.norm_squared() > r_e2 {
            return Ok(());
        }
        let mut z = [0.0; 2];
        self.event_indicators(&mut z)?;
        if let Some(k) = z.iter().position(|h| *h <= 0.0) {
            let who = ["chief", "deputy"][k];
            return Err(format!(
                "impact: the {who} is {:.3e} m inside the sphere of radius R_e at t = {} s (|r| <= R_e)",
                -z[k],
                t + h
            )
            .into());
        }
        Ok(())
    }

    /// Event mode: a changed impulse_count applies its Δv now, as a jump of the deputy velocity;
    /// a spacecraft below R_e (the event indicators crossed zero) ends the run.
    fn update_discrete_states(&mut self, log: &dyn Logger) -> Result<DiscreteUpdate, ModelError> {
        let u = self.u;
        let plant = self.plant_mut()?;
        let jumped = plant.apply_commanded_impulse(&u);
        if jumped {
            log.event(&format!(
                "impulse {} applied at t = {} s: dv = {:?} m/s (Hill) times impulse_scale = {:?}",
                plant.impulses_applied,
                plant.t,
                u.dv_hill.as_slice(),
                plant.actuator.impulse_scale
            ));
        }
        let (t, mut z) = (plant.t, [0.0; 2]);
        self.event_indicators(&mut z)?;
        let terminate = z.iter().any(|h| *h <= 0.0);
        if terminate {
            log.warning(&format!(
                "impact at t = {t} s: altitude_chief = {:.3e} m, altitude_deputy = {:.3e} m (at or below R_e); the run ends",
                z[0], z[1]
            ));
        }
        Ok(DiscreteUpdate { needs_update: false, state_jumped: jumped, terminate })
    }

    const CONTINUOUS_STATES: usize = 12;
    const EVENT_INDICATORS: usize = 2;

    fn event_indicator_variables() -> &'static [&'static str] {
        &["altitude_chief", "altitude_deputy"]
    }

    fn continuous_states(&self, x: &mut [f64]) -> Result<(), ModelError> {
        x.copy_from_slice(self.plant()?.x.as_slice());
        Ok(())
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        self.plant_mut()?.x.copy_from_slice(x);
        Ok(())
    }

    fn set_time(&mut self, t: f64) -> Result<(), ModelError> {
        self.plant_mut()?.t = t;
        Ok(())
    }

    fn derivatives(&self, dx: &mut [f64]) -> Result<(), ModelError> {
        self.plant()?;
        dx.copy_from_slice(self.derivative().as_slice());
        Ok(())
    }

    /// |r_c| - R_e and |r_d| - R_e.
    fn event_indicators(&self, z: &mut [f64]) -> Result<(), ModelError> {
        z[..2].copy_from_slice(&self.altitudes().ok_or("plant not initialized")?);
        Ok(())
    }

    fn update_outputs(&mut self) {
        let Some(p) = &mut self.plant else { return };
        let (rho, rho_dot) = p.hill_state();
        let (r_c, v_c) = p.chief();
        let (r_d, v_d) = p.deputy();
        let b = p.field_at_deputy();
        let v_rel = lorentz::relative_velocity(&p.forces.field.omega_vec(), &r_d, &v_d);
        let f_l = Vector3::zeros();
        let measured = Matrix3x6::from_columns(&[rho, rho_dot, r_c, v_c, r_d, v_d]);
        self.out = Outputs { measured, b, v_rel, f_l };
        self.update_feedthrough();
    }

    /// f_L, the only output that depends on an input (q_m), from the field and relative
    /// velocity of the last full update: the same operations as before the split, so the
    /// same bits.
    fn update_feedthrough(&mut self) {
        let Some(p) = &self.plant else { return };
        let (b, v_rel) = (&self.out.b, &self.out.v_rel);
        self.out.f_l = if p.forces.lorentz {
            lorentz::acceleration(p.actuator.charge(self.u.q_m), v_rel, b)
        } else {
            Vector3::zeros()
        };
    }

    fn save_internal(&self, w: &mut ByteWriter) {
        w.bool(self.plant.is_some());
        if let Some(p) = &self.plant {
            w.f64(p.t);
            w.f64s(p.x.as_slice());
            w.f64(p.dv_total);
            w.i64(p.impulses_applied);
            w.i64(p.last_impulse_count);
            w.f64(p.memory.last_step);
        }
    }

    fn load_internal(&mut self, r: &mut ByteReader, _previous: &mut Self) -> Result<(), ModelError> {
        self.plant = None;
        if r.bool()? {
            // The same validation as initialization before anything is built from the parameters.
            self.p.validate()?;
            let mut p = self.p.build(0.0)?;
            p.t = r.f64()?;
            let x = r.f64s()?;
            if x.len() != p.x.len() {
                return Err(
                    format!("FMU state: plant state has {} values, expected {}", x.len(), p.x.len()).into()
                );
            }
            p.x.copy_from_slice(&x);
            p.dv_total = r.f64()?;
            p.impulses_applied = r.i64()?;
            p.last_impulse_count = r.i64()?;
            p.memory.last_step = r.f64()?;
            let finite = p.t.is_finite() && p.x.iter().all(|v| v.is_finite()) && p.dv_total.is_finite();
            if !finite || p.dv_total < 0.0 || !(p.memory.last_step >= 0.0 && p.memory.last_step.is_finite()) {
                return Err(
                    "FMU state: the plant's time, state, dv_total or step memory is not finite".into()
                );
            }
            self.plant = Some(p);
        }
        Ok(())
    }
}
