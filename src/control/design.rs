//! The controller's configuration, checked as a whole before any work, and its design over one
//! window [start, end] of the horizon (paper 2 eq. 19; paper 1 eq. 19–23). Errors name physical
//! quantities; the FMI glue names the variables.

use super::hybrid_lqr::{CartesianDesign, Reference, RiccatiGrid, Window};
use super::law::ControlLaw;
use super::linear_model::{InputTable, KeplerOrbit, MAX_INPUT_TABLE_NODES};
use super::mean_element_law::MeanElementDesign;
use super::riccati::HybridRiccati;
use super::schedule::ImpulseSchedule;
use crate::astro::OutOfDomain;
use crate::astro::constants::GravityParams;
use crate::astro::kepler::{self, InitialElements};
use crate::astro::magnetic_field::DipoleParams;

/// Most RK4 steps one design may take (Riccati pass, Gramian): a few seconds on one core.
pub const MAX_DESIGN_STEPS: f64 = 2e6;
/// Largest nominal eccentricity the design accepts: above it the perigee passage is too short
/// against the period for the Riccati pass (eq. 19a) to resolve within [`MAX_DESIGN_STEPS`].
pub const MAX_DESIGN_ECCENTRICITY: f64 = 0.99;
/// Most bytes one design may store (the Riccati solution of one window and its B_ct table).
pub const MAX_DESIGN_BYTES: f64 = 1e9;
/// Latest time a receding horizon plans for [s] (about 300 years): the windows' times keep a
/// resolution far below the Riccati step (1e10 s carries 2e-6 s).
pub const MAX_PLAN_TIME: f64 = 1e10;
/// Step of the Gramian integrations [s].
const GRAMIAN_STEP: f64 = 10.0;

/// The formulation and its own parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)] // one per instance, built once at initialization
pub enum Formulation {
    /// Paper 2: the Cartesian hybrid LQR.
    Cartesian(CartesianDesign),
    /// Paper 1: the mean-element laws.
    MeanElement(MeanElementDesign),
}

/// How the horizon of a Riccati design meets a run of any length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HorizonMode {
    /// One design on [0, t_f]: past t_f, P = S and no impulses.
    Fixed,
    /// Receding horizon: at each window start j t_f the next window is designed backward from S
    /// (one window held at a time, so memory does not grow with the run).
    Receding,
}

/// Everything a design needs; built by the FMI glue from its variables.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    /// The chief's nominal initial elements (mean elements for paper 1).
    pub chief: InitialElements,
    /// Gravity constants (μ for both; J2 and R_e of the mean-element map).
    pub gravity: GravityParams,
    /// Field model of the design.
    pub field: DipoleParams,
    /// Impulses per orbit (0: Lorentz only).
    pub impulses_per_orbit: usize,
    /// Time of the first impulse [s].
    pub first_impulse: f64,
    /// Horizon t_f (the window length) in nominal orbits.
    pub horizon_orbits: f64,
    /// Grid of the Riccati pass.
    pub grid: RiccatiGrid,
    /// The formulation.
    pub formulation: Formulation,
}

/// Why a configuration has no design.
#[derive(Clone, Debug, PartialEq)]
pub enum DesignError {
    /// Chief elements, gravity or field out of their domain.
    Domain(OutOfDomain),
    /// The nominal eccentricity is over [`MAX_DESIGN_ECCENTRICITY`].
    Eccentricity(f64),
    /// The elliptic reference (eq. 16 divides by e) on a circular nominal orbit.
    EllipticReferenceOnCircularOrbit,
    /// Gauss's equations (paper 1 eq. 5) are singular at i = 0 and π (the inclination, rad).
    EquatorialMeanElements(f64),
    /// The Riccati pass of one window would take this many steps.
    RiccatiSteps(f64),
    /// The Riccati solution of one window would store this many bytes.
    RiccatiBytes(f64),
    /// The controllability Gramian over this span [s] would take too many steps.
    GramianSteps(f64),
    /// The design is not finite: the backward Riccati pass diverged.
    NotFinite,
    /// The asymptotic design failed (CARE).
    Asymptotic(String),
    /// A receding horizon asked to plan past [`MAX_PLAN_TIME`] (the time, s).
    PastPlanTime(f64),
}

impl From<OutOfDomain> for DesignError {
    fn from(e: OutOfDomain) -> Self {
        DesignError::Domain(e)
    }
}

impl std::fmt::Display for DesignError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DesignError::Domain(e) => write!(f, "{e}"),
            DesignError::Eccentricity(e) => write!(f, "eccentricity {e} over {MAX_DESIGN_ECCENTRICITY}"),
            DesignError::EllipticReferenceOnCircularOrbit => {
                write!(f, "elliptic reference on a circular orbit")
            }
            DesignError::EquatorialMeanElements(i) => write!(f, "mean elements singular at i = {i} rad"),
            DesignError::RiccatiSteps(n) => write!(f, "Riccati pass of {n:.3e} steps"),
            DesignError::RiccatiBytes(b) => write!(f, "Riccati solution of {b:.3e} bytes"),
            DesignError::GramianSteps(s) => write!(f, "Gramian over {s:.3e} s"),
            DesignError::NotFinite => write!(f, "the backward Riccati pass diverged"),
            DesignError::Asymptotic(e) => write!(f, "{e}"),
            DesignError::PastPlanTime(t) => {
                write!(f, "t = {t} s is past the planning range of {MAX_PLAN_TIME:e} s")
            }
        }
    }
}

impl ControllerConfig {
    /// The chief's nominal Keplerian orbit.
    pub fn nominal_orbit(&self) -> KeplerOrbit {
        KeplerOrbit { mu: self.gravity.mu, el: self.chief }
    }

    /// Period the schedule and horizon count in: the nominal orbit's (paper 1: the reference's).
    pub fn period(&self) -> f64 {
        match &self.formulation {
            Formulation::Cartesian(_) => kepler::period(self.gravity.mu, self.chief.a),
            Formulation::MeanElement(d) => d.model(&self.chief, self.gravity, self.field).period(),
        }
    }

    /// The window length t_f [s].
    pub fn horizon(&self) -> f64 {
        self.horizon_orbits * self.period()
    }

    /// The law has a Riccati pass and so a horizon (paper 1's asymptotic LQR has neither).
    pub fn has_horizon(&self) -> bool {
        matches!(self.formulation, Formulation::Cartesian(_)) || self.impulses_per_orbit > 0
    }

    /// The impulse schedule: within the horizon (fixed), or unending (receding).
    pub fn schedule(&self, mode: HorizonMode) -> ImpulseSchedule {
        let end = if mode == HorizonMode::Fixed { self.horizon() } else { f64::INFINITY };
        ImpulseSchedule::new(self.impulses_per_orbit, self.first_impulse, self.period(), end)
    }

    /// Window j: [j t_f, (j + 1) t_f] with its impulses.
    pub fn window(&self, j: u64, schedule: &ImpulseSchedule) -> Window {
        let t_f = self.horizon();
        let (start, end) = (j as f64 * t_f, (j + 1) as f64 * t_f);
        Window { start, end, impulses: schedule.within(start, end) }
    }

    /// Checks the configuration as a whole, and the work and memory of one window's design
    /// against [`MAX_DESIGN_STEPS`] and [`MAX_DESIGN_BYTES`], before any of it runs.
    pub fn validate(&self) -> Result<(), DesignError> {
        self.gravity.validate()?;
        self.field.validate()?;
        self.chief.validate(self.gravity.r_e)?;
        if self.chief.e > MAX_DESIGN_ECCENTRICITY {
            return Err(DesignError::Eccentricity(self.chief.e));
        }
        match &self.formulation {
            Formulation::Cartesian(c) => {
                if matches!(c.reference, Reference::Elliptic { .. }) && self.chief.e <= 0.0 {
                    return Err(DesignError::EllipticReferenceOnCircularOrbit);
                }
            }
            Formulation::MeanElement(_) => {
                if !(0.1..=179.9).contains(&self.chief.i.to_degrees()) {
                    return Err(DesignError::EquatorialMeanElements(self.chief.i));
                }
            }
        }
        let t_f = self.horizon();
        if self.has_horizon() {
            let impulses = self.impulses_per_orbit as f64 * self.horizon_orbits;
            let segments = (impulses + 1.0).min(usize::MAX as f64) as usize;
            let (steps, nodes) =
                HybridRiccati::cost(self.grid.method, t_f, self.grid.step, self.grid.store_every, segments);
            if steps.is_nan() || steps > MAX_DESIGN_STEPS {
                return Err(DesignError::RiccatiSteps(steps));
            }
            // The B_ct table of eq. 20a (Cartesian only; none past its node limit).
            let table = match &self.formulation {
                Formulation::Cartesian(_) => {
                    let n = InputTable::nodes(&self.nominal_orbit(), 0.0, t_f);
                    if n <= MAX_INPUT_TABLE_NODES as f64 { n * 24.0 } else { 0.0 }
                }
                Formulation::MeanElement(_) => 0.0,
            };
            let bytes = nodes * 2.0 * 21.0 * 8.0 + impulses * 8.0 + table;
            if bytes.is_nan() || bytes > MAX_DESIGN_BYTES {
                return Err(DesignError::RiccatiBytes(bytes));
            }
        }
        let gramian = match &self.formulation {
            Formulation::MeanElement(d) if self.impulses_per_orbit == 0 => {
                Some(d.gramian_span_orbits(self.period(), self.field.omega_e) * self.period())
            }
            Formulation::Cartesian(c) => c.gramian.map(|g| g.span),
            _ => None,
        };
        if let Some(span) = gramian
            && (span.is_nan() || span / GRAMIAN_STEP > MAX_DESIGN_STEPS)
        {
            return Err(DesignError::GramianSteps(span));
        }
        Ok(())
    }

    /// Designs the law over `window` (ignored by the asymptotic LQR, which has no horizon).
    pub fn design(&self, window: Option<Window>) -> Result<Box<dyn ControlLaw>, DesignError> {
        // Without a window given, the first: [0, t_f].
        let window = window.unwrap_or_else(|| self.window(0, &self.schedule(HorizonMode::Fixed)));
        let law: Box<dyn ControlLaw> = match &self.formulation {
            Formulation::Cartesian(c) => {
                Box::new(c.design(self.nominal_orbit(), &self.gravity, self.field, window, self.grid))
            }
            Formulation::MeanElement(d) => {
                let model = d.model(&self.chief, self.gravity, self.field);
                let window = self.has_horizon().then_some(window);
                Box::new(d.design(model, window, self.grid).map_err(DesignError::Asymptotic)?)
            }
        };
        if law.is_finite() { Ok(law) } else { Err(DesignError::NotFinite) }
    }
}

/// The law in force and the window it was designed for. In receding mode the next window is
/// designed when a run reaches its start; only one is held.
pub struct Plan {
    config: ControllerConfig,
    mode: HorizonMode,
    schedule: ImpulseSchedule,
    window: u64,
    law: Box<dyn ControlLaw>,
    /// The window length t_f of `config` (computed once: the closed loop asks for the window's
    /// end at every point).
    horizon: f64,
}

impl Plan {
    /// Designs the window that holds `t`.
    pub fn new(config: ControllerConfig, mode: HorizonMode, t: f64) -> Result<Self, DesignError> {
        let schedule = config.schedule(mode);
        let horizon = config.horizon();
        let window = Self::index(&config, horizon, mode, t)?;
        let law = config.design(Some(config.window(window, &schedule)))?;
        Ok(Self { config, mode, schedule, window, law, horizon })
    }

    /// The window holding t (a point within [`SAME_TIME`] of a window start belongs to it).
    fn index(config: &ControllerConfig, horizon: f64, mode: HorizonMode, t: f64) -> Result<u64, DesignError> {
        if mode == HorizonMode::Fixed || !config.has_horizon() {
            return Ok(0);
        }
        if t.is_nan() || t > MAX_PLAN_TIME {
            return Err(DesignError::PastPlanTime(t));
        }
        Ok(((t + super::schedule::SAME_TIME) / horizon).floor().max(0.0) as u64)
    }

    /// The current window holds t.
    pub fn covers(&self, t: f64) -> bool {
        Self::index(&self.config, self.horizon, self.mode, t).is_ok_and(|j| j == self.window)
    }

    /// Makes the law current for time t: true when a new window was designed.
    pub fn advance(&mut self, t: f64) -> Result<bool, DesignError> {
        let j = Self::index(&self.config, self.horizon, self.mode, t)?;
        if j == self.window {
            return Ok(false);
        }
        // The new window replaces the old: at most two are held, while the new one is built.
        self.law = self.config.design(Some(self.config.window(j, &self.schedule)))?;
        self.window = j;
        Ok(true)
    }

    /// The law of the current window.
    pub fn law(&self) -> &dyn ControlLaw {
        self.law.as_ref()
    }

    /// The impulse schedule.
    pub fn schedule(&self) -> &ImpulseSchedule {
        &self.schedule
    }

    /// The horizon mode.
    pub fn mode(&self) -> HorizonMode {
        self.mode
    }

    /// Index of the current window.
    pub fn window(&self) -> u64 {
        self.window
    }

    /// End of the current window [s]; the largest double for a law without a horizon.
    pub fn window_end(&self) -> f64 {
        if self.config.has_horizon() { (self.window + 1) as f64 * self.horizon } else { f64::MAX }
    }
}
