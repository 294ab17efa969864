//! The controller's parameters as its FMI variables carry them, the checks that name those
//! variables, and the typed configuration of [`crate::control::design`] they make.

use crate::astro::constants::GravityParams;
use crate::astro::kepler::InitialElements as ChiefOrbit;
use crate::astro::magnetic_field::DipoleParams;
use crate::control::asymptotic_lqr::Scaling;
use crate::control::design::{
    ControllerConfig, DesignError, Formulation, HorizonMode, MAX_DESIGN_BYTES, MAX_DESIGN_ECCENTRICITY,
    MAX_DESIGN_STEPS, MAX_PLAN_TIME,
};
use crate::control::hybrid_lqr::{
    CartesianDesign, Eq16Reading, GramianWeights, Reference, RiccatiGrid, Weights,
};
use crate::control::mean_element_law::MeanElementDesign;
use crate::control::riccati::RiccatiMethod;
use crate::control::schedule::SAME_TIME;
use nalgebra::{Matrix3, Vector6};

/// The controller's parameters as its FMI variables carry them (formulation and option codes as
/// Integers); [`ControllerParams::config`] checks them and makes the typed configuration.
/// Defaults: paper 2 Sec. 4.2, 4-impulse hybrid, elliptic reference; paper 1's Table 1 weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerParams {
    /// The chief's nominal initial orbit.
    pub chief: ChiefOrbit,
    /// Gravity constants: μ for both formulations, J2 and R_e of the mean-element map.
    pub gravity: GravityParams,
    /// Field model of the design (replaced by IGRF-14's dipole with `field_from_igrf`).
    pub field: DipoleParams,
    /// Julian date (UTC) of t = 0; 0 = none. Used only with `field_from_igrf`.
    pub start_epoch_jd: f64,
    /// The design dipole and Greenwich angle from IGRF-14 and the ERA at `start_epoch_jd`.
    pub field_from_igrf: bool,
    /// 0: Cartesian hybrid LQR (paper 2); 1: mean-element laws (paper 1).
    pub formulation: i64,
    /// 0: circular reference (eq. 12–13); 1: elliptic (eq. 14–16).
    pub reference: i64,
    /// Eq. 16 reading: 0 osculating, 1 nominal, 2 as printed.
    pub eq16_reading: i64,
    /// PCO radius [m].
    pub r_pco: f64,
    /// Circular PCO phase α0 [rad].
    pub alpha0: f64,
    /// Impulses per orbit (0: Lorentz only).
    pub impulses_per_orbit: i64,
    /// Time of the first impulse [s].
    pub first_impulse: f64,
    /// Horizon t_f in orbital periods of the nominal orbit.
    pub horizon_orbits: f64,
    /// 0 automatic, 1 fixed, 2 receding.
    pub horizon_mode: i64,
    /// S = blockdiag(s_pos·1, s_vel·1).
    pub s: [f64; 2],
    /// Q_ct = blockdiag(q_pos·1, q_vel·1).
    pub q_ct: [f64; 2],
    /// R_ct.
    pub r_ct: f64,
    /// Q_ds = blockdiag(q_pos·1, q_vel·1).
    pub q_ds: [f64; 2],
    /// R_ds = r·1.
    pub r_ds: f64,
    /// Use the Gramian weights of Sec. 4.4 instead of the Q blocks.
    pub gramian_weights: bool,
    /// g_ct, g_ds of the Gramian weights.
    pub gramian_scale: [f64; 2],
    /// Gramian interval in orbits (0: the horizon).
    pub gramian_orbits: f64,
    /// RK4 step of the backward Riccati pass [s].
    pub riccati_step: f64,
    /// Store P every this many Riccati steps.
    pub riccati_store_every: i64,
    /// Integrator of eq. 19a: 0 RK4, 1 Radau IIA.
    pub riccati_method: i64,
    /// Reference differential mean elements δz̄_r (formulation 1).
    pub dz_r: Vector6<f64>,
    /// Q and R of the mean-element laws (formulation 1).
    pub me_weights: [f64; 2],
    /// State scaling: 0 δa/a, 1 SI (formulation 1).
    pub me_scaling: i64,
    /// Gramian and averaging interval in orbits (0: the synodic period; formulation 1).
    pub me_gramian_orbits: f64,
    /// Impulse weight R_k = me_R_k·1 (formulation 1 with impulses, eq. 23).
    pub me_r_k: f64,
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            chief: crate::models::plant::PAPER2_SEC42,
            gravity: GravityParams::default(),
            field: DipoleParams::default(),
            start_epoch_jd: 0.0,
            field_from_igrf: false,
            formulation: 0,
            reference: 1,
            eq16_reading: 1,
            r_pco: 2000.0,
            alpha0: std::f64::consts::FRAC_PI_2,
            impulses_per_orbit: 4,
            first_impulse: 0.0,
            horizon_orbits: 10.0,
            horizon_mode: 0,
            s: [1e6, 1e6],
            q_ct: [1e2, 1e5],
            r_ct: 1e10,
            q_ds: [1e2, 1e5],
            r_ds: 1e10,
            gramian_weights: false,
            gramian_scale: [1e5, 4e11],
            gramian_orbits: 0.0,
            riccati_step: 1.0,
            riccati_store_every: 10,
            riccati_method: 0,
            dz_r: Vector6::zeros(),
            me_weights: [5e7, 1e3],
            me_scaling: 0,
            me_gramian_orbits: 0.0,
            me_r_k: 1e8,
        }
    }
}

/// `name = v` must be positive and finite.
fn positive(name: &str, v: f64) -> Result<f64, String> {
    if v > 0.0 && v.is_finite() { Ok(v) } else { Err(format!("{name} = {v:?} must be positive and finite")) }
}

/// `name = v` must be non-negative and finite.
fn non_negative(name: &str, v: f64) -> Result<f64, String> {
    if v >= 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{name} = {v:?} must be non-negative and finite"))
    }
}

/// `name = code` must be one of `options` (code k is `options[k]`, a description of it).
fn choice<T: Copy>(name: &str, code: i64, options: &[(T, &str)]) -> Result<T, String> {
    usize::try_from(code).ok().and_then(|k| options.get(k)).map(|o| o.0).ok_or_else(|| {
        let list: Vec<String> = options.iter().enumerate().map(|(k, o)| format!("{k} ({})", o.1)).collect();
        format!("{name} = {code} must be one of {}", list.join(", "))
    })
}

impl ControllerParams {
    /// Checks every parameter and makes the typed configuration; errors name the variable.
    pub fn config(&self) -> Result<ControllerConfig, String> {
        let formulation = choice(
            "formulation",
            self.formulation,
            &[(false, "Cartesian, paper 2"), (true, "mean elements, paper 1")],
        )?;
        let impulses_per_orbit = match self.impulses_per_orbit {
            n @ 0..=1000 => n as usize,
            n => return Err(format!("impulses_per_orbit = {n} must lie in 0..=1000")),
        };
        let store_every = match self.riccati_store_every {
            n @ 1..=1_000_000 => n as usize,
            n => return Err(format!("riccati_store_every = {n} must lie in 1..=1000000")),
        };
        let formulation = if formulation { self.mean_element()? } else { self.cartesian()? };
        let config = ControllerConfig {
            chief: self.chief,
            gravity: self.gravity,
            field: self.design_field()?,
            impulses_per_orbit,
            first_impulse: non_negative("first_impulse", self.first_impulse)?,
            horizon_orbits: positive("horizon_orbits", self.horizon_orbits)?,
            grid: RiccatiGrid {
                step: positive("riccati_step", self.riccati_step)?,
                store_every,
                method: choice(
                    "riccati_method",
                    self.riccati_method,
                    &[(RiccatiMethod::Rk4, "RK4"), (RiccatiMethod::Radau5, "Radau IIA, for stiff weights")],
                )?,
            },
            formulation,
        };
        config.validate().map_err(|e| self.explain(&config, e))?;
        Ok(config)
    }

    /// The design's dipole: the parameters B0, R_B, dipole_* and greenwich_angle0, or with
    /// `field_from_igrf` the centred dipole of IGRF-14 at the start epoch
    /// ([`crate::astro::igrf::Coefficients::dipole_params`]: B0 = √(g10² + g11² + h11²), axis
    /// along (g11, h11, g10)) turned by the epoch's IAU 2000 Earth rotation angle at t = 0 and
    /// rotating at omega_E. The plant's IGRF field of degree 1 with the same epoch is this dipole
    /// (up to the rotation rate: the ERA's 7.2921151e-5 rad/s against omega_E, 1.0e-7 of it apart).
    pub fn design_field(&self) -> Result<DipoleParams, String> {
        let epoch = crate::models::start_epoch(self.start_epoch_jd)?;
        if !self.field_from_igrf {
            return Ok(self.field);
        }
        let Some((epoch, coefficients)) = epoch else {
            return Err(
                "field_from_igrf = true needs start_epoch_jd (the Julian date UTC of t = 0): the IGRF-14 dipole is that of a date, and the Greenwich angle its Earth rotation angle"
                    .into(),
            );
        };
        Ok(DipoleParams {
            greenwich0: epoch.earth_rotation_angle(0.0),
            omega_e: self.field.omega_e,
            ..coefficients.dipole_params()
        })
    }

    /// Paper 2's typed parameters.
    fn cartesian(&self) -> Result<Formulation, String> {
        let reference = match choice("reference", self.reference, &[(false, "circular"), (true, "elliptic")])?
        {
            false => Reference::Circular {
                r_pco: positive("R_pco", self.r_pco)?,
                alpha0: finite("alpha0", self.alpha0)?,
            },
            true => {
                let reading = choice(
                    "eq16_reading",
                    self.eq16_reading,
                    &[
                        (Eq16Reading::Osculating, "osculating"),
                        (Eq16Reading::Nominal, "nominal"),
                        (Eq16Reading::Literal, "as printed"),
                    ],
                )?;
                Reference::Elliptic { r_pco: positive("R_pco", self.r_pco)?, reading }
            }
        };
        let block = |pos: (&str, f64), vel: (&str, f64), nonneg: bool| -> Result<_, String> {
            let check = if nonneg { non_negative } else { positive };
            Ok(Weights::block(check(pos.0, pos.1)?, check(vel.0, vel.1)?))
        };
        let weights = Weights {
            s: block(("S_pos", self.s[0]), ("S_vel", self.s[1]), true)?,
            q_ct: block(("Q_ct_pos", self.q_ct[0]), ("Q_ct_vel", self.q_ct[1]), false)?,
            r_ct: positive("R_ct", self.r_ct)?,
            q_ds: block(("Q_ds_pos", self.q_ds[0]), ("Q_ds_vel", self.q_ds[1]), false)?,
            r_ds: Matrix3::identity() * positive("R_ds", self.r_ds)?,
        };
        let gramian = if self.gramian_weights {
            let orbits = non_negative("gramian_orbits", self.gramian_orbits)?;
            let period = crate::astro::kepler::period(self.gravity.mu, self.chief.a);
            let span = if orbits > 0.0 { orbits } else { self.horizon_orbits } * period;
            Some(GramianWeights {
                scale: [
                    positive("gramian_Q_ct", self.gramian_scale[0])?,
                    positive("gramian_Q_ds", self.gramian_scale[1])?,
                ],
                span,
            })
        } else {
            None
        };
        Ok(Formulation::Cartesian(CartesianDesign { reference, weights, gramian }))
    }

    /// Paper 1's typed parameters.
    fn mean_element(&self) -> Result<Formulation, String> {
        for (name, v) in
            ["dz_a", "dz_i", "dz_raan", "dz_q1", "dz_q2", "dz_lambda"].into_iter().zip(self.dz_r.iter())
        {
            finite(name, *v)?;
        }
        let orbits = non_negative("me_gramian_orbits", self.me_gramian_orbits)?;
        Ok(Formulation::MeanElement(MeanElementDesign {
            dz_r: self.dz_r,
            q: positive("me_Q", self.me_weights[0])?,
            r: positive("me_R", self.me_weights[1])?,
            scaling: choice(
                "me_scaling",
                self.me_scaling,
                &[(Scaling::RelativeA, "delta a / a"), (Scaling::Si, "SI")],
            )?,
            gramian_orbits: (orbits > 0.0).then_some(orbits),
            r_k: if self.impulses_per_orbit > 0 { positive("me_R_k", self.me_r_k)? } else { self.me_r_k },
        }))
    }

    /// The horizon mode: `horizon_mode`, or when automatic, fixed if the run ends within the
    /// horizon and receding otherwise (and when the stop time is unknown).
    pub fn horizon_mode(&self, config: &ControllerConfig, stop: Option<f64>) -> Result<HorizonMode, String> {
        let auto = match stop {
            Some(stop) if stop <= config.horizon() + SAME_TIME => HorizonMode::Fixed,
            _ => HorizonMode::Receding,
        };
        choice(
            "horizon_mode",
            self.horizon_mode,
            &[(auto, "automatic"), (HorizonMode::Fixed, "fixed"), (HorizonMode::Receding, "receding")],
        )
    }

    /// A design error as a message naming the variables that set it.
    pub(super) fn explain(&self, config: &ControllerConfig, e: DesignError) -> String {
        let period = config.period();
        let horizon =
            format!("horizon_orbits = {:?} of {period:.0} s (from chief_a and mu)", self.horizon_orbits);
        let impulses = self.impulses_per_orbit as f64 * self.horizon_orbits;
        match e {
            DesignError::Domain(d) => crate::models::named(&d),
            DesignError::Eccentricity(e) => format!(
                "chief_e = {e} exceeds {MAX_DESIGN_ECCENTRICITY}: the perigee passage is too short against the period for the Riccati pass to resolve"
            ),
            DesignError::EllipticReferenceOnCircularOrbit => {
                "chief_e = 0 with reference = 1: eq. 16 divides by e; use the circular reference".into()
            }
            DesignError::EquatorialMeanElements(i) => format!(
                "chief_i = {} deg with formulation = 1: Gauss's equations (paper 1 eq. 5) are singular at i = 0 and 180 deg; use i >= 0.1 deg (the paper's near-equatorial case is 1 deg)",
                i.to_degrees()
            ),
            DesignError::RiccatiSteps(steps) => format!(
                "the Riccati pass needs about {steps:.3e} RK4-step equivalents ({horizon}, riccati_method = {}, riccati_step = {} s, riccati_store_every = {}, {impulses:.3e} impulses), over the limit of {MAX_DESIGN_STEPS:.0e} (a few seconds): lower horizon_orbits or riccati_store_every, or raise riccati_step",
                self.riccati_method, self.riccati_step, self.riccati_store_every
            ),
            DesignError::RiccatiBytes(bytes) => format!(
                "the Riccati solution would store about {:.2} GB ({horizon}, riccati_store_every = {}), over the limit of {:.1} GB: raise riccati_store_every or lower horizon_orbits",
                bytes / 1e9,
                self.riccati_store_every,
                MAX_DESIGN_BYTES / 1e9
            ),
            DesignError::GramianSteps(span) => {
                let name = if self.formulation == 1 { "me_gramian_orbits" } else { "gramian_orbits" };
                format!(
                    "the controllability Gramian over {span:.3e} s needs about {:.3e} steps of 10 s, over the limit of {MAX_DESIGN_STEPS:.0e}: lower {name} (or horizon_orbits)",
                    span / 10.0
                )
            }
            DesignError::NotFinite => {
                let weights = if self.formulation == 1 {
                    format!(
                        "me_Q = {}, me_R = {}, me_R_k = {}",
                        self.me_weights[0], self.me_weights[1], self.me_r_k
                    )
                } else {
                    format!(
                        "S = ({}, {}), Q_ct = ({}, {}), R_ct = {}, Q_ds = ({}, {}), R_ds = {}",
                        self.s[0],
                        self.s[1],
                        self.q_ct[0],
                        self.q_ct[1],
                        self.r_ct,
                        self.q_ds[0],
                        self.q_ds[1],
                        self.r_ds
                    )
                };
                format!(
                    "the design is not finite: the backward Riccati pass (eq. 19a) diverged with {weights} at riccati_step = {} s; these weights are too stiff for the step: set riccati_method = 1 (Radau IIA), lower riccati_step or soften the weights",
                    self.riccati_step
                )
            }
            DesignError::Asymptotic(e) => format!("mean-element design (me_Q, me_R, me_scaling): {e}"),
            DesignError::PastPlanTime(t) => format!(
                "t = {t} s is past {MAX_PLAN_TIME:e} s, the latest time the receding horizon (horizon_mode) plans for"
            ),
        }
    }

    /// Why a parameter does not apply to the chosen design, or None when it does.
    pub(super) fn inapplicable(&self, name: &str) -> Option<&'static str> {
        let me = ["dz_", "me_"].iter().any(|p| name.starts_with(p));
        let cartesian_only =
            ["reference", "eq16_reading", "R_pco", "alpha0", "S_pos", "S_vel", "R_ct", "R_ds"]
                .contains(&name)
                || ["Q_ct_", "Q_ds_", "gramian_"].iter().any(|p| name.starts_with(p));
        let riccati = [
            "horizon_orbits",
            "horizon_mode",
            "riccati_step",
            "riccati_store_every",
            "riccati_method",
            "first_impulse",
        ]
        .contains(&name);
        if name == "start_epoch_jd" && !self.field_from_igrf {
            return Some("field_from_igrf = false (the design uses the epoch only for its IGRF-14 dipole)");
        }
        if ["B0", "R_B", "dipole_coelevation", "dipole_longitude", "greenwich_angle0"].contains(&name)
            && self.field_from_igrf
        {
            return Some(
                "field_from_igrf = true (the design dipole and its Greenwich angle come from IGRF-14 and the Earth rotation angle at start_epoch_jd)",
            );
        }
        if self.formulation != 1 {
            return if me {
                Some("formulation = 0 (the Cartesian law has no mean elements)")
            } else if name == "eq16_reading" && self.reference == 0 {
                Some("reference = 0 (eq. 16 belongs to the elliptic reference)")
            } else if name == "alpha0" && self.reference == 1 {
                Some("reference = 1 (alpha0 is the phase of the circular reference)")
            } else if name.starts_with("gramian_Q") || name == "gramian_orbits" {
                (!self.gramian_weights).then_some("gramian_weights = false")
            } else if name.starts_with("Q_ct_") || name.starts_with("Q_ds_") {
                self.gramian_weights.then_some("gramian_weights = true (the Gramian gives Q_ct and Q_ds)")
            } else if (name.starts_with("Q_ds_") || name == "R_ds" || name == "first_impulse")
                && self.impulses_per_orbit == 0
            {
                Some("impulses_per_orbit = 0 (no impulses)")
            } else {
                None
            };
        }
        if cartesian_only {
            Some("formulation = 1 (a parameter of the Cartesian law)")
        } else if self.impulses_per_orbit == 0 && (riccati || name == "me_R_k") {
            Some(
                "formulation = 1 with impulses_per_orbit = 0 (the asymptotic LQR has no horizon and no impulses)",
            )
        } else if self.impulses_per_orbit > 0 && name == "me_gramian_orbits" {
            Some("formulation = 1 with impulses (the hybrid law of eq. 22-23 uses no Gramian)")
        } else {
            None
        }
    }
}

/// `name = v` must be finite.
fn finite(name: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() { Ok(v) } else { Err(format!("{name} = {v:?} must be finite")) }
}
