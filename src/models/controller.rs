//! The Cartesian hybrid LQR controller (paper 2) as an FMU model: its variable table and the
//! glue to [`crate::control::hybrid_lqr`]. The Riccati pass runs when initialization ends.

use super::plant::PAPER2_SEC42;
use crate::analysis::gramian;
use crate::astro::constants::{GravityParams, MU_EARTH, R_EARTH};
use crate::astro::kepler::InitialElements as ChiefOrbit;
use crate::astro::magnetic_field::DipoleParams;
use crate::control::asymptotic_lqr::{AsymptoticLqr, MeanElementHybrid, MeanElementTracker, Scaling};
use crate::control::hybrid_lqr::{
    Eq16Reading, HybridLqr, Measurement, Reference, RiccatiGrid, Weights, impulse_times,
};
use crate::control::linear_model::{CartesianModel, KeplerOrbit};
use crate::control::mean_element_model::{MeanElementModel, synodic_orbits};
use crate::control::riccati::HybridRiccati;
use crate::fmi::bytes::{ByteReader, ByteWriter};
use crate::fmi::log::Logger;
use crate::fmi::model::{Causality, DefaultExperiment, DiscreteUpdate, Feedthrough, Model, Table, Variable};
use crate::fmi::status::ModelError;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use std::sync::OnceLock;

/// Most RK4 steps one design may take (Riccati pass, Gramian): a few seconds on one core.
pub const MAX_DESIGN_STEPS: f64 = 2e6;
/// Largest nominal eccentricity the design accepts: above it the perigee passage is too short
/// against the period for the Riccati pass (eq. 19a) to resolve within [`MAX_DESIGN_STEPS`].
pub const MAX_DESIGN_ECCENTRICITY: f64 = 0.99;
/// Most bytes one design may store (the Riccati solution).
pub const MAX_DESIGN_BYTES: f64 = 1e9;

/// Parameters of the controller FMU (defaults: paper 2 Sec. 4.2, 4-impulse hybrid, elliptic reference).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerParams {
    /// The chief's nominal initial orbit.
    pub chief: ChiefOrbit,
    /// Gravitational parameter [m³/s²].
    pub mu: f64,
    /// Field model used in B_ct.
    pub field: DipoleParams,
    /// 0: circular reference (eq. 12–13, model with e = 0); 1: elliptic (eq. 14–16).
    pub reference: i64,
    /// Eq. 16 reading: 0 osculating l, e of the measured chief; 1 nominal l, e.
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
    /// Use Q_ct = g_ct Ξ_nz Ξ_nzᵀ, Q_ds = g_ds Ξ_z Ξ_zᵀ from the Gramian (Sec. 4.4) instead.
    pub gramian_weights: bool,
    /// g_ct, g_ds of the Gramian weights.
    pub gramian_scale: [f64; 2],
    /// Gramian interval in orbits (0: the horizon).
    pub gramian_orbits: f64,
    /// RK4 step of the backward Riccati pass [s].
    pub riccati_step: f64,
    /// 0: Cartesian hybrid LQR (paper 2); 1: mean-element asymptotic LQR (paper 1).
    pub formulation: i64,
    /// Gravity constants of the mean-element map and drift (formulation 1).
    pub gravity: GravityParams,
    /// Reference differential mean elements δz̄_r = [δa, δi, δΩ, δq1, δq2, δλ] (formulation 1).
    pub dz_r: Vector6<f64>,
    /// Q and R of the asymptotic LQR (formulation 1).
    pub me_weights: [f64; 2],
    /// State scaling for the Gramian: 0 δa/a, 1 SI (formulation 1).
    pub me_scaling: i64,
    /// Gramian and averaging interval in orbits (0: the synodic period).
    pub me_gramian_orbits: f64,
    /// Impulse input weight R_k = me_R_k·1 (formulation 1 with impulses, eq. 23).
    pub me_r_k: f64,
    /// Store P every this many RK4 steps.
    pub riccati_store_every: i64,
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            chief: PAPER2_SEC42,
            mu: MU_EARTH,
            field: DipoleParams::default(),
            reference: 1,
            eq16_reading: 1,
            r_pco: 2000.0,
            alpha0: std::f64::consts::FRAC_PI_2,
            impulses_per_orbit: 4,
            first_impulse: 0.0,
            horizon_orbits: 10.0,
            s: [1e6, 1e6],
            q_ct: [1e2, 1e5],
            r_ct: 1e10,
            q_ds: [1e2, 1e5],
            r_ds: 1e10,
            gramian_weights: false,
            gramian_scale: [1e5, 4e11],
            gramian_orbits: 0.0,
            riccati_step: 1.0,
            formulation: 0,
            gravity: GravityParams::default(),
            dz_r: Vector6::zeros(),
            me_weights: [5e7, 1e3],
            me_scaling: 0,
            me_gramian_orbits: 0.0,
            me_r_k: 1e8,
            riccati_store_every: 10,
        }
    }
}

impl ControllerParams {
    /// Validates every parameter; errors name the variable.
    pub fn validate(&self) -> Result<(), String> {
        self.chief.validate("chief_", R_EARTH)?;
        if self.chief.e > MAX_DESIGN_ECCENTRICITY {
            return Err(format!(
                "chief_e = {} exceeds {MAX_DESIGN_ECCENTRICITY}: the perigee passage is too short against the period for the Riccati pass to resolve",
                self.chief.e
            ));
        }
        let positive = [
            ("mu", self.mu),
            ("R_pco", self.r_pco),
            ("horizon_orbits", self.horizon_orbits),
            ("Q_ct_pos", self.q_ct[0]),
            ("Q_ct_vel", self.q_ct[1]),
            ("R_ct", self.r_ct),
            ("Q_ds_pos", self.q_ds[0]),
            ("Q_ds_vel", self.q_ds[1]),
            ("R_ds", self.r_ds),
            ("gramian_Q_ct", self.gramian_scale[0]),
            ("gramian_Q_ds", self.gramian_scale[1]),
            ("riccati_step", self.riccati_step),
        ];
        for (name, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!("{name} = {v:?} must be positive and finite"));
            }
        }
        for (name, v) in [
            ("S_pos", self.s[0]),
            ("S_vel", self.s[1]),
            ("first_impulse", self.first_impulse),
            ("gramian_orbits", self.gramian_orbits),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(format!("{name} = {v:?} must be non-negative and finite"));
            }
        }
        for (name, v) in [("alpha0", self.alpha0)].into_iter().chain(
            ["dz_a", "dz_i", "dz_raan", "dz_q1", "dz_q2", "dz_lambda"]
                .into_iter()
                .zip(self.dz_r.iter().copied()),
        ) {
            if !v.is_finite() {
                return Err(format!("{name} = {v:?} must be finite"));
            }
        }
        self.gravity.validate()?;
        if !(0..=1000).contains(&self.impulses_per_orbit) {
            return Err(format!("impulses_per_orbit = {} must lie in 0..=1000", self.impulses_per_orbit));
        }
        if !(1..=1_000_000).contains(&self.riccati_store_every) {
            return Err(format!(
                "riccati_store_every = {} must lie in 1..=1000000",
                self.riccati_store_every
            ));
        }
        self.field.validate()?;
        self.check_budget()?;
        if !(0..=1).contains(&self.formulation) {
            return Err(format!(
                "formulation = {} must be 0 (Cartesian, paper 2) or 1 (mean elements, paper 1)",
                self.formulation
            ));
        }
        if self.formulation == 1 {
            for (name, v) in
                [("me_Q", self.me_weights[0]), ("me_R", self.me_weights[1]), ("R_e", self.gravity.r_e)]
            {
                if v.is_nan() || v <= 0.0 {
                    return Err(format!("{name} = {v:?} must be positive"));
                }
            }
            if self.me_gramian_orbits.is_nan() || self.me_gramian_orbits < 0.0 {
                return Err(format!("me_gramian_orbits = {} must be non-negative", self.me_gramian_orbits));
            }
            if !(0..=1).contains(&self.me_scaling) {
                return Err(format!("me_scaling = {} must be 0 (delta a / a) or 1 (SI)", self.me_scaling));
            }
            let i = self.chief.i.to_degrees();
            if !(0.1..=179.9).contains(&i) {
                return Err(format!(
                    "chief_i = {i} deg with formulation = 1: Gauss's equations (paper 1 eq. 5) are singular at i = 0 and 180 deg; use i >= 0.1 deg (the paper's near-equatorial case is 1 deg)"
                ));
            }
            if self.impulses_per_orbit > 0 && (self.me_r_k.is_nan() || self.me_r_k <= 0.0) {
                return Err(format!("me_R_k = {} must be positive", self.me_r_k));
            }
            return Ok(());
        }
        if !(0..=1).contains(&self.reference) {
            return Err(format!("reference = {} must be 0 (circular) or 1 (elliptic)", self.reference));
        }
        if !(0..=1).contains(&self.eq16_reading) {
            return Err(format!(
                "eq16_reading = {} must be 0 (osculating) or 1 (nominal)",
                self.eq16_reading
            ));
        }
        if self.reference == 1 && self.chief.e <= 0.0 {
            return Err(
                "chief_e = 0 with reference = 1: eq. 16 divides by e; use the circular reference".into()
            );
        }
        Ok(())
    }

    /// The design's work and memory, estimated before it runs and refused over [`MAX_DESIGN_STEPS`]
    /// and [`MAX_DESIGN_BYTES`], naming what sets them.
    fn check_budget(&self) -> Result<(), String> {
        let period = self.period();
        let t_f = self.horizon_orbits * period;
        let impulses = self.impulses_per_orbit as f64 * self.horizon_orbits;
        let horizon =
            format!("horizon_orbits = {:?} of {period:.0} s (from chief_a and mu)", self.horizon_orbits);
        let riccati = self.formulation == 0 || self.impulses_per_orbit > 0;
        if riccati {
            let segments = (impulses + 1.0).min(usize::MAX as f64) as usize;
            let (steps, nodes) =
                HybridRiccati::cost(t_f, self.riccati_step, self.riccati_store_every as usize, segments);
            if steps.is_nan() || steps > MAX_DESIGN_STEPS {
                return Err(format!(
                    "the Riccati pass needs about {steps:.3e} RK4 steps ({horizon}, riccati_step = {} s, riccati_store_every = {}, {impulses:.3e} impulses), over the limit of {MAX_DESIGN_STEPS:.0e} (a few seconds): lower horizon_orbits or riccati_store_every, or raise riccati_step",
                    self.riccati_step, self.riccati_store_every
                ));
            }
            let bytes = nodes * 2.0 * 21.0 * 8.0 + impulses * 8.0;
            if bytes.is_nan() || bytes > MAX_DESIGN_BYTES {
                return Err(format!(
                    "the Riccati solution would store about {:.2} GB ({nodes:.3e} nodes; {horizon}), over the limit of {:.1} GB: raise riccati_store_every or lower horizon_orbits",
                    bytes / 1e9,
                    MAX_DESIGN_BYTES / 1e9
                ));
            }
        }
        // The Gramian passes integrate at 10 s steps.
        let gramian = if self.formulation == 1 {
            let orbits = if self.me_gramian_orbits > 0.0 {
                self.me_gramian_orbits
            } else {
                synodic_orbits(period, self.field.omega_e, 0.05) as f64
            };
            Some(("me_gramian_orbits", orbits * period))
        } else if self.gramian_weights {
            Some((
                "gramian_orbits",
                if self.gramian_orbits > 0.0 { self.gramian_orbits * period } else { t_f },
            ))
        } else {
            None
        };
        if let Some((name, span)) = gramian
            && (span.is_nan() || span / 10.0 > MAX_DESIGN_STEPS)
        {
            return Err(format!(
                "the controllability Gramian over {span:.3e} s needs about {:.3e} steps of 10 s, over the limit of {MAX_DESIGN_STEPS:.0e}: lower {name} (or horizon_orbits)",
                span / 10.0
            ));
        }
        Ok(())
    }

    /// The nominal Keplerian orbit of the chief.
    pub fn nominal_orbit(&self) -> KeplerOrbit {
        let c = &self.chief;
        KeplerOrbit { mu: self.mu, el: *c }
    }

    /// Orbital period of the nominal orbit [s].
    pub fn period(&self) -> f64 {
        crate::astro::kepler::period(self.mu, self.chief.a)
    }

    /// Designs the controller these parameters describe (runs the Riccati pass).
    /// Designs the law these parameters select (runs the Riccati pass or the Gramian + CARE).
    /// A design whose solution is not finite (a Riccati pass that diverged for stiff weights) is
    /// refused, naming the weights and the step.
    pub fn design(&self) -> Result<Law, String> {
        let law = if self.formulation == 1 {
            Law::MeanElement(Box::new(self.design_mean_element()?))
        } else {
            Law::Cartesian(Box::new(self.design_cartesian()))
        };
        if !law.is_finite() {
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
            return Err(format!(
                "the design is not finite: the backward Riccati pass (eq. 19a) diverged with {weights} at riccati_step = {} s; these weights are too stiff for the step: lower riccati_step or soften the weights",
                self.riccati_step
            ));
        }
        Ok(law)
    }

    /// Paper 1: the model about z̄_r = chief mean elements + δz̄_r, Gramian over the synodic period
    /// (or `me_gramian_orbits`), asymptotic LQR with Q = me_Q·1, R = me_R.
    pub fn design_mean_element(&self) -> Result<MeanLaw, String> {
        let z0 = self.chief.nonsingular() + self.dz_r;
        let model = MeanElementModel::new(self.gravity, self.field, z0);
        let orbits = if self.me_gramian_orbits > 0.0 {
            self.me_gramian_orbits
        } else {
            synodic_orbits(model.period(), self.field.omega_e, 0.05) as f64
        };
        let scaling = if self.me_scaling == 0 { Scaling::RelativeA } else { Scaling::Si };
        let tracker = MeanElementTracker { gravity: self.gravity, dz_r: self.dz_r };
        if self.impulses_per_orbit > 0 {
            let t_f = self.horizon_orbits * model.period();
            let impulses =
                impulse_times(self.impulses_per_orbit as usize, self.first_impulse, model.period(), t_f);
            let grid = RiccatiGrid {
                step: self.riccati_step,
                store_every: self.riccati_store_every as usize,
                method: Default::default(),
            };
            let [q, r] = self.me_weights;
            let h = MeanElementHybrid::design(model, scaling, q, r, self.me_r_k, impulses, t_f, grid);
            return Ok(MeanLaw { tracker, kind: MeanKind::Hybrid(h) });
        }
        let lqr = AsymptoticLqr::design(
            model,
            scaling,
            orbits * model.period(),
            self.me_weights[0],
            self.me_weights[1],
            10.0,
        )
        .map_err(|e| format!("mean-element design (me_Q, me_R, me_scaling): {e}"))?;
        Ok(MeanLaw { tracker, kind: MeanKind::Asymptotic(lqr) })
    }

    /// Paper 2: the Cartesian hybrid LQR.
    pub fn design_cartesian(&self) -> HybridLqr {
        let nominal = self.nominal_orbit();
        let (orbit, reference) = if self.reference == 0 {
            (
                KeplerOrbit { el: ChiefOrbit { e: 0.0, ..nominal.el }, ..nominal },
                Reference::Circular { r_pco: self.r_pco, alpha0: self.alpha0 },
            )
        } else {
            let reading = if self.eq16_reading == 0 { Eq16Reading::Osculating } else { Eq16Reading::Nominal };
            (nominal, Reference::Elliptic { r_pco: self.r_pco, reading })
        };
        let model = CartesianModel::new(orbit, self.field);
        let t_f = self.horizon_orbits * self.period();
        let mut weights = Weights {
            s: Weights::block(self.s[0], self.s[1]),
            q_ct: Weights::block(self.q_ct[0], self.q_ct[1]),
            r_ct: self.r_ct,
            q_ds: Weights::block(self.q_ds[0], self.q_ds[1]),
            r_ds: Matrix3::identity() * self.r_ds,
        };
        if self.gramian_weights {
            let (q_ct, q_ds) = gramian_weights(&model, self.gramian_scale, self.gramian_span(t_f));
            weights.q_ct = q_ct;
            weights.q_ds = q_ds;
        }
        let impulses =
            impulse_times(self.impulses_per_orbit as usize, self.first_impulse, self.period(), t_f);
        HybridLqr::design(
            model,
            nominal,
            reference,
            weights,
            impulses,
            t_f,
            RiccatiGrid {
                step: self.riccati_step,
                store_every: self.riccati_store_every as usize,
                method: Default::default(),
            },
        )
    }

    fn gramian_span(&self, t_f: f64) -> f64 {
        if self.gramian_orbits > 0.0 { self.gramian_orbits * self.period() } else { t_f }
    }
}

/// Paper 2 Sec. 4.4: Q_ct = g_ct Ξ_nz Ξ_nzᵀ and Q_ds = g_ds Ξ_z Ξ_zᵀ from the eigenvectors of the
/// controllability Gramian of eq. 10a over [0, span] (Ξ_z: the smallest eigenvalue).
pub fn gramian_weights(model: &CartesianModel, scale: [f64; 2], span: f64) -> (Matrix6<f64>, Matrix6<f64>) {
    let w = gramian::controllability_gramian(&model.a_ct(), |t| model.b_ct(t), 0.0, span, 10.0);
    let (_, vecs) = gramian::sorted_eigen(&w);
    let z = vecs.column(0);
    let mut q_ct = Matrix6::zeros();
    for k in 1..6 {
        q_ct += vecs.column(k) * vecs.column(k).transpose();
    }
    (q_ct * scale[0], z * z.transpose() * scale[1])
}

/// The designed control law of one formulation.
pub enum Law {
    /// Paper 2: Cartesian hybrid LQR.
    Cartesian(Box<HybridLqr>),
    /// Paper 1: mean-element laws.
    MeanElement(Box<MeanLaw>),
}

/// A paper 1 law: the error and reference from the measured states, and the feedback.
pub struct MeanLaw {
    /// Mean-element error and reference position.
    pub tracker: MeanElementTracker,
    /// The feedback.
    pub kind: MeanKind,
}

/// The two paper 1 feedbacks.
#[allow(clippy::large_enum_variant)] // held once per instance, behind the Box of `Law`
pub enum MeanKind {
    /// Asymptotic LQR on the controllable subspace (eq. 19–21), Lorentz only.
    Asymptotic(AsymptoticLqr),
    /// Continuous/impulsive law on the full state (eq. 22–23).
    Hybrid(MeanElementHybrid),
}

impl MeanKind {
    fn impulses(&self) -> &[f64] {
        match self {
            MeanKind::Asymptotic(_) => &[],
            MeanKind::Hybrid(h) => &h.impulses,
        }
    }
}

impl Law {
    /// Every stored gain and Riccati node is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            Law::Cartesian(l) => l.riccati.is_finite(),
            Law::MeanElement(m) => match &m.kind {
                MeanKind::Asymptotic(a) => a.p_ss.iter().chain(a.g.iter()).all(|x| x.is_finite()),
                MeanKind::Hybrid(h) => h.riccati.is_finite(),
            },
        }
    }

    /// Impulse times of the law (empty for Lorentz-only laws).
    pub fn impulses(&self) -> &[f64] {
        match self {
            Law::Cartesian(l) => &l.impulses,
            Law::MeanElement(m) => m.kind.impulses(),
        }
    }
}

/// Outputs at the current communication point, and the cost terms they imply.
#[derive(Clone, Copy, Debug, Default)]
struct Command {
    e_minus: Vector6<f64>,
    x: Vector6<f64>,
    rho_ref: Vector3<f64>,
    rho_dot_ref: Vector3<f64>,
    q_m: f64,
    dv: Vector3<f64>,
    pending: bool,
    next_impulse: f64,
    /// The chief state input is a usable orbit (a master may pass zeros before the first step).
    valid: bool,
    /// State cost density before and after any impulse here (eᵀQ_ct e, or x̂_cᵀ Q x̂_c).
    state_cost: [f64; 2],
    /// Input cost density R u².
    input_cost: f64,
    /// Impulse cost eᵀQ_ds e + νᵀR_ds ν of an impulse here.
    impulse_cost: f64,
    /// Terminal cost density eᵀ S e at this point.
    terminal: f64,
}

/// The controller FMU model.
pub struct ControllerModel {
    /// Parameters.
    pub p: ControllerParams,
    /// Inputs: the measured relative and chief states.
    pub m: Measurement,
    /// Input: deputy ECI position and velocity (formulation 1).
    pub deputy: (Vector3<f64>, Vector3<f64>),
    law: Option<Law>,
    t: f64,
    fired: usize,
    cost_continuous: f64,
    cost_impulses: f64,
    /// Weight (h/2) of the current point's ½ state cost in the trapezoid of the step that ended here.
    pending_half_step: f64,
    /// The current point's impulse and cost are booked (event mode books them before the step).
    point_committed: bool,
    /// A warning about unset inputs was logged in this run.
    warned_inputs: bool,
    cmd: Command,
}

impl super::HasField for ControllerModel {
    fn field(&self) -> &DipoleParams {
        &self.p.field
    }
    fn field_mut(&mut self) -> &mut DipoleParams {
        &mut self.p.field
    }
}

impl ControllerModel {
    fn quad(m: &Matrix6<f64>, e: &Vector6<f64>) -> f64 {
        (e.transpose() * m * e)[0]
    }

    /// Running cost of eq. 18 up to now, excluding the terminal term.
    fn running_cost(&self) -> f64 {
        self.cost_continuous + self.cost_impulses + 0.5 * self.pending_half_step * self.cmd.state_cost[0]
    }

    fn total_cost(&self) -> f64 {
        self.running_cost() + 0.5 * self.cmd.terminal
    }

    /// Books the current point once: closes the trapezoid of the step that ended here with the
    /// pre-impulse state cost and fires a due impulse (eq. 18's impulse term). In FMI 2 and FMI 3
    /// step mode this happens at the start of the step; in FMI 3 event mode at the event.
    fn commit_point(&mut self) {
        if self.point_committed {
            return;
        }
        let c = self.cmd;
        if c.valid {
            self.cost_continuous += 0.5 * self.pending_half_step * c.state_cost[0];
            self.pending_half_step = 0.0;
            if c.pending {
                self.cost_impulses += 0.5 * c.impulse_cost;
                self.fired += 1;
            }
        }
        self.point_committed = true;
    }

    /// Names the inputs that make the measurement unusable (never set, or zero).
    fn missing_inputs(&self) -> &'static str {
        match self.law {
            Some(Law::MeanElement(_)) => "r_c_*, v_c_*, r_d_*, v_d_*",
            _ => "r_c_*, v_c_*",
        }
    }

    /// The Cartesian law's command (paper 2, eq. 17, 20a, 20b).
    fn cartesian(&self, l: &HybridLqr) -> Command {
        let t = self.t;
        let (rho_ref, rho_dot_ref) = l.reference_state(t, &self.m.r_c, &self.m.v_c);
        let e_minus = HybridLqr::error(&self.m, &(rho_ref, rho_dot_ref));
        let pending = self.fired < l.impulses.len() && t >= l.impulses[self.fired] - 1e-6;
        let dv = if pending { l.impulse(l.impulses[self.fired], &e_minus) } else { Vector3::zeros() };
        let mut e_plus = e_minus;
        for k in 0..3 {
            e_plus[3 + k] += dv[k];
        }
        let next = l.impulses.get(self.fired + pending as usize).copied().unwrap_or(l.t_f);
        let w = &l.weights;
        let q_m = l.charge(t, &e_plus);
        Command {
            e_minus,
            x: Vector6::zeros(),
            rho_ref,
            rho_dot_ref,
            q_m,
            dv,
            pending,
            next_impulse: next,
            valid: true,
            state_cost: [Self::quad(&w.q_ct, &e_minus), Self::quad(&w.q_ct, &e_plus)],
            input_cost: w.r_ct * q_m * q_m,
            impulse_cost: Self::quad(&w.q_ds, &e_minus) + (dv.transpose() * w.r_ds * dv)[0],
            terminal: Self::quad(&w.s, &e_minus),
        }
    }

    /// The mean-element laws' command (paper 1, eq. 7, 19, 22–23).
    fn mean_element(&self, law: &MeanLaw) -> Command {
        let (r_c, v_c) = (&self.m.r_c, &self.m.v_c);
        let x = law.tracker.error((r_c, v_c), (&self.deputy.0, &self.deputy.1));
        let (rho_ref, rho_dot_ref) = law.tracker.reference_hill(r_c, v_c);
        let e = HybridLqr::error(&self.m, &(rho_ref, rho_dot_ref));
        let q = self.p.me_weights[0];
        let base = Command {
            e_minus: e,
            x,
            rho_ref,
            rho_dot_ref,
            next_impulse: self.p.horizon_orbits * self.p.period(),
            valid: true,
            ..Default::default()
        };
        match &law.kind {
            MeanKind::Asymptotic(lqr) => {
                let q_m = lqr.charge(self.t, &x);
                let state = q * lqr.x_hat_c(&x).norm_squared();
                Command { q_m, state_cost: [state, state], input_cost: lqr.r * q_m * q_m, ..base }
            }
            MeanKind::Hybrid(h) => {
                let t = self.t;
                let pending = self.fired < h.impulses.len() && t >= h.impulses[self.fired] - 1e-6;
                let (dv, x_plus) =
                    if pending { h.impulse(h.impulses[self.fired], &x) } else { (Vector3::zeros(), x) };
                let q_m = h.charge(t, &x_plus);
                Command {
                    q_m,
                    dv,
                    pending,
                    next_impulse: h.impulses.get(self.fired + pending as usize).copied().unwrap_or(h.t_f),
                    state_cost: [q * h.scaled_norm2(&x), q * h.scaled_norm2(&x_plus)],
                    input_cost: h.r * q_m * q_m,
                    impulse_cost: h.r_k * dv.norm_squared(),
                    ..base
                }
            }
        }
    }
}

fn table() -> Vec<Variable<ControllerModel>> {
    use Causality::{Input, Output, Parameter};
    let mut t = Table::<ControllerModel>::default();
    t.real_param(
        "chief_a",
        "m",
        "Chief nominal initial semimajor axis (B_ct orbit, Sec. 4.1)",
        None,
        None,
        |m, _| m.p.chief.a,
        |m, _, v| m.p.chief.a = v,
    )
    .real_param(
        "chief_e",
        "1",
        "Chief nominal eccentricity (0 <= e < 1; the circular reference uses e = 0 in its model)",
        Some(0.0),
        Some(MAX_DESIGN_ECCENTRICITY),
        |m, _| m.p.chief.e,
        |m, _, v| m.p.chief.e = v,
    )
    .real_param(
        "chief_i",
        "rad",
        "Chief nominal inclination",
        Some(0.0),
        Some(std::f64::consts::PI),
        |m, _| m.p.chief.i,
        |m, _, v| m.p.chief.i = v,
    )
    .real_param(
        "chief_raan",
        "rad",
        "Chief nominal right ascension of the ascending node",
        None,
        None,
        |m, _| m.p.chief.raan,
        |m, _, v| m.p.chief.raan = v,
    )
    .real_param(
        "chief_argp",
        "rad",
        "Chief nominal argument of perigee",
        None,
        None,
        |m, _| m.p.chief.argp,
        |m, _, v| m.p.chief.argp = v,
    )
    .real_param(
        "chief_M0",
        "rad",
        "Chief nominal mean anomaly at t = 0 (0: t0 = 0 is the perigee passage)",
        None,
        None,
        |m, _| m.p.chief.m0,
        |m, _, v| m.p.chief.m0 = v,
    )
    .real_param(
        "mu",
        "m3/s2",
        "Earth gravitational parameter",
        None,
        None,
        |m, _| m.p.mu,
        |m, _, v| m.p.mu = v,
    );
    super::field_parameters(&mut t);
    t
        .integer("reference", "Reference orbit: 0 = circular PCO (eq. 12-13, HCW model with e = 0), 1 = elliptic PCO (eq. 14-16)", Parameter, Some(0), Some(1), |m| m.p.reference, Some(|m, v| m.p.reference = v))
        .integer("eq16_reading", "Eq. 16 reading: 0 = l, e osculating from the measured chief state; 1 = l, e of the nominal elements", Parameter, Some(0), Some(1), |m| m.p.eq16_reading, Some(|m, v| m.p.eq16_reading = v))
        .real_param("R_pco", "m", "Radius of the projected circular orbit", None, None, |m, _| m.p.r_pco, |m, _, v| m.p.r_pco = v)
        .real_param("alpha0", "rad", "Initial phase of the circular PCO (eq. 12)", None, None, |m, _| m.p.alpha0, |m, _, v| m.p.alpha0 = v)
        .integer("impulses_per_orbit", "Impulses per orbit, equally spaced (0 = Lorentz only)", Parameter, Some(0), Some(1000), |m| m.p.impulses_per_orbit, Some(|m, v| m.p.impulses_per_orbit = v))
        .real_param("first_impulse", "s", "Time of the first impulse", None, None, |m, _| m.p.first_impulse, |m, _, v| m.p.first_impulse = v)
        .real_param("horizon_orbits", "1", "Horizon t_f of the hybrid cost, in nominal orbital periods", None, None, |m, _| m.p.horizon_orbits, |m, _, v| m.p.horizon_orbits = v)
        .real_param("S_pos", "1", "Terminal weight S, position block (S = blockdiag(S_pos 1, S_vel 1), eq. 18)", None, None, |m, _| m.p.s[0], |m, _, v| m.p.s[0] = v)
        .real_param("S_vel", "1", "Terminal weight S, velocity block", None, None, |m, _| m.p.s[1], |m, _, v| m.p.s[1] = v)
        .real_param("Q_ct_pos", "1", "Continuous state weight Q_ct, position block", None, None, |m, _| m.p.q_ct[0], |m, _, v| m.p.q_ct[0] = v)
        .real_param("Q_ct_vel", "1", "Continuous state weight Q_ct, velocity block", None, None, |m, _| m.p.q_ct[1], |m, _, v| m.p.q_ct[1] = v)
        .real_param("R_ct", "1", "Continuous input weight R_ct (specific charge)", None, None, |m, _| m.p.r_ct, |m, _, v| m.p.r_ct = v)
        .real_param("Q_ds_pos", "1", "Impulse state weight Q_ds, position block", None, None, |m, _| m.p.q_ds[0], |m, _, v| m.p.q_ds[0] = v)
        .real_param("Q_ds_vel", "1", "Impulse state weight Q_ds, velocity block", None, None, |m, _| m.p.q_ds[1], |m, _, v| m.p.q_ds[1] = v)
        .real_param("R_ds", "1", "Impulse input weight R_ds = R_ds 1", None, None, |m, _| m.p.r_ds, |m, _, v| m.p.r_ds = v)
        .boolean("gramian_weights", "Use the Gramian weights of Sec. 4.4 (Q_ct = gramian_Q_ct Xi_nz Xi_nz^T, Q_ds = gramian_Q_ds Xi_z Xi_z^T) instead of the blocks", Parameter, |m| m.p.gramian_weights as i64, Some(|m, v| m.p.gramian_weights = v != 0))
        .real_param("gramian_Q_ct", "1", "Scale of Q_ct with Gramian weights", None, None, |m, _| m.p.gramian_scale[0], |m, _, v| m.p.gramian_scale[0] = v)
        .real_param("gramian_Q_ds", "1", "Scale of Q_ds with Gramian weights", None, None, |m, _| m.p.gramian_scale[1], |m, _, v| m.p.gramian_scale[1] = v)
        .real_param("gramian_orbits", "1", "Interval of the controllability Gramian in orbits (0: the horizon)", None, None, |m, _| m.p.gramian_orbits, |m, _, v| m.p.gramian_orbits = v)
        .real_param("riccati_step", "s", "RK4 step of the backward Riccati pass (eq. 19a)", None, None, |m, _| m.p.riccati_step, |m, _, v| m.p.riccati_step = v)
        .integer("riccati_store_every", "P(t) is stored every this many Riccati steps (Hermite interpolation between)", Parameter, Some(1), Some(1_000_000), |m| m.p.riccati_store_every, Some(|m, v| m.p.riccati_store_every = v))
        .integer("formulation", "Control formulation: 0 = Cartesian hybrid LQR (Vatankhahghadim & Damaren 2017), 1 = mean-element asymptotic LQR (Sobiesiak & Damaren 2015; chief_* are then mean elements)", Parameter, Some(0), Some(1), |m| m.p.formulation, Some(|m, v| m.p.formulation = v))
        .real_param("J2", "1", "J2 of the osculating-to-mean map and the secular drift (formulation 1)", None, None, |m, _| m.p.gravity.j2, |m, _, v| m.p.gravity.j2 = v)
        .real_param("R_e", "m", "Earth equatorial radius of the J2 terms (formulation 1)", None, None, |m, _| m.p.gravity.r_e, |m, _, v| m.p.gravity.r_e = v)
        .real_param("dz_a", "m", "Reference differential mean semimajor axis (formulation 1, paper 1 Table 1)", None, None, |m, _| m.p.dz_r[0], |m, _, v| m.p.dz_r[0] = v)
        .real_param("dz_i", "rad", "Reference differential mean inclination (formulation 1)", None, None, |m, _| m.p.dz_r[1], |m, _, v| m.p.dz_r[1] = v)
        .real_param("dz_raan", "rad", "Reference differential mean RAAN (formulation 1)", None, None, |m, _| m.p.dz_r[2], |m, _, v| m.p.dz_r[2] = v)
        .real_param("dz_q1", "1", "Reference differential mean q1 = e cos(omega) (formulation 1)", None, None, |m, _| m.p.dz_r[3], |m, _, v| m.p.dz_r[3] = v)
        .real_param("dz_q2", "1", "Reference differential mean q2 = e sin(omega) (formulation 1)", None, None, |m, _| m.p.dz_r[4], |m, _, v| m.p.dz_r[4] = v)
        .real_param("dz_lambda", "rad", "Reference differential mean latitude lambda = M + omega (formulation 1)", None, None, |m, _| m.p.dz_r[5], |m, _, v| m.p.dz_r[5] = v)
        .real_param("me_Q", "1", "State weight Q = me_Q 1 on the controllable coordinates (formulation 1, eq. 20)", None, None, |m, _| m.p.me_weights[0], |m, _, v| m.p.me_weights[0] = v)
        .real_param("me_R", "1", "Input weight R (formulation 1, eq. 19-21)", None, None, |m, _| m.p.me_weights[1], |m, _, v| m.p.me_weights[1] = v)
        .integer("me_scaling", "State scaling of the Gramian (formulation 1): 0 = delta a / a, 1 = SI (delta a in m)", Parameter, Some(0), Some(1), |m| m.p.me_scaling, Some(|m, v| m.p.me_scaling = v))
        .real_param("me_R_k", "1", "Impulse weight R_k = me_R_k 1 of the continuous/impulsive law (formulation 1 with impulses, eq. 22-23)", None, None, |m, _| m.p.me_r_k, |m, _, v| m.p.me_r_k = v)
        .real_param("me_gramian_orbits", "1", "Gramian and averaging interval in orbits (formulation 1; 0 = the synodic period)", None, None, |m, _| m.p.me_gramian_orbits, |m, _, v| m.p.me_gramian_orbits = v)
        .real_vec3("rho", "m", "Measured deputy position relative to the chief, Hill frame", Input, false, |m, k| m.m.rho[k], Some(|m, k, v| m.m.rho[k] = v))
        .real_vec3("rhodot", "m/s", "Measured deputy velocity relative to the chief, Hill frame", Input, false, |m, k| m.m.rho_dot[k], Some(|m, k, v| m.m.rho_dot[k] = v))
        .real_vec3("r_c", "m", "Measured chief position, ECI", Input, false, |m, k| m.m.r_c[k], Some(|m, k, v| m.m.r_c[k] = v))
        .real_vec3("v_c", "m/s", "Measured chief velocity, ECI", Input, false, |m, k| m.m.v_c[k], Some(|m, k, v| m.m.v_c[k] = v))
        .real_vec3("r_d", "m", "Measured deputy position, ECI (used by formulation 1)", Input, false, |m, k| m.deputy.0[k], Some(|m, k, v| m.deputy.0[k] = v))
        .real_vec3("v_d", "m/s", "Measured deputy velocity, ECI (used by formulation 1)", Input, false, |m, k| m.deputy.1[k], Some(|m, k, v| m.deputy.1[k] = v))
        .real("next_impulse_time", "s", "Time of the next impulse after this point (the horizon end when none is left)", Output, |m, _| m.cmd.next_impulse, None)
        .discrete(1)
        .feedthrough(1, Feedthrough::All)
        .real("q_m", "C/kg", "Commanded specific charge (eq. 20a), with P(t+) and the post-impulse error at an impulse time", Output, |m, _| m.cmd.q_m, None)
        .real_vec3("dv", "m/s", "Commanded impulse in the Hill frame (eq. 20b); non-zero only at the communication point of an impulse", Output, true, |m, k| m.cmd.dv[k], None)
        .integer("impulse_count", "Number of impulses commanded so far, including one at this point (wire to the plant's impulse_count)", Output, None, None, |m| m.fired as i64 + m.cmd.pending as i64, None)
        .real_vec3("e_pos", "m", "Tracking error rho - rho_ref (eq. 17), before any impulse at this point", Output, false, |m, k| m.cmd.e_minus[k], None)
        .real_vec3("e_vel", "m/s", "Tracking error rhodot - rhodot_ref (eq. 17), before any impulse at this point", Output, false, |m, k| m.cmd.e_minus[k + 3], None)
        .real_vec3("rho_ref", "m", "Reference relative position (eq. 12 or 14), Hill frame", Output, false, |m, k| m.cmd.rho_ref[k], None)
        .real_vec3("rhodot_ref", "m/s", "Reference relative velocity (eq. 13 or 15), Hill frame", Output, false, |m, k| m.cmd.rho_dot_ref[k], None)
        .real("J_running", "1", "Hybrid cost of eq. 18 accrued so far (trapezoid over communication points), without the terminal term", Output, |m, _| m.running_cost(), None)
        .real("J", "1", "J_running plus the terminal term 1/2 e^T S e at this point (equals eq. 18 at t_f)", Output, |m, _| m.total_cost(), None)
        .real("x_a", "m", "Mean-element error x = (z_d - z_c) - dz_r, semimajor axis (formulation 1, eq. 7)", Output, |m, _| m.cmd.x[0], None)
        .real("x_i", "rad", "Mean-element error, inclination (formulation 1)", Output, |m, _| m.cmd.x[1], None)
        .real("x_raan", "rad", "Mean-element error, RAAN (formulation 1)", Output, |m, _| m.cmd.x[2], None)
        .real("x_q1", "1", "Mean-element error, q1 (formulation 1)", Output, |m, _| m.cmd.x[3], None)
        .real("x_q2", "1", "Mean-element error, q2 (formulation 1)", Output, |m, _| m.cmd.x[4], None)
        .real("x_lambda", "rad", "Mean-element error, mean latitude (formulation 1)", Output, |m, _| m.cmd.x[5], None)
        .feedthrough(25, Feedthrough::All);
    t.build()
}

impl Model for ControllerModel {
    const IDENTIFIER: &'static str = "HybridLqrController";
    const DESCRIPTION: &'static str = "Cartesian hybrid LQR (Vatankhahghadim & Damaren 2017): specific-charge command (Lorentz force) and impulsive thrusts tracking a circular or elliptic PCO";
    const EXPERIMENT: DefaultExperiment = DefaultExperiment { start: 0.0, stop: 59438.0, step: 0.1 };

    fn new() -> Self {
        Self {
            p: ControllerParams::default(),
            m: Measurement::default(),
            deputy: (Vector3::zeros(), Vector3::zeros()),
            law: None,
            t: 0.0,
            fired: 0,
            cost_continuous: 0.0,
            cost_impulses: 0.0,
            pending_half_step: 0.0,
            point_committed: false,
            warned_inputs: false,
            cmd: Command::default(),
        }
    }

    fn variables() -> &'static [Variable<Self>] {
        static VARS: OnceLock<Vec<Variable<ControllerModel>>> = OnceLock::new();
        VARS.get_or_init(table)
    }

    fn initialize(&mut self, start_time: f64, _log: &dyn Logger) -> Result<(), ModelError> {
        self.p.validate()?;
        let law = self.p.design()?;
        self.fired = law.impulses().partition_point(|&tk| tk < start_time - 1e-6);
        self.law = Some(law);
        self.t = start_time;
        self.cost_continuous = 0.0;
        self.cost_impulses = 0.0;
        self.pending_half_step = 0.0;
        self.point_committed = false;
        self.warned_inputs = false;
        Ok(())
    }

    fn update_outputs(&mut self) {
        let Some(law) = &self.law else { return };
        let h = self.m.r_c.cross(&self.m.v_c).norm();
        let deputy_ok = match law {
            Law::Cartesian(_) => true,
            Law::MeanElement(_) => {
                self.deputy.0.norm() > 1.0 && self.deputy.0.cross(&self.deputy.1).norm() > 0.0
            }
        };
        if !(self.m.r_c.norm() > 1.0 && h > 0.0 && h.is_finite() && deputy_ok) {
            // No measurement yet: command nothing, keep any due impulse pending.
            let next =
                law.impulses().get(self.fired).copied().unwrap_or(self.p.horizon_orbits * self.p.period());
            self.cmd = Command { next_impulse: next, ..Default::default() };
            return;
        }
        self.cmd = match law {
            Law::Cartesian(l) => self.cartesian(l),
            Law::MeanElement(me) => self.mean_element(me),
        };
    }

    fn next_event_time(&self) -> Option<f64> {
        self.law.as_ref().and_then(|l| l.impulses().get(self.fired + self.cmd.pending as usize).copied())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &dyn Logger) -> Result<(), ModelError> {
        // The outputs of this point are current (the FMI layer refreshes them before a step).
        if self.law.is_none() {
            return Err("controller not initialized".into());
        }
        let c = self.cmd;
        if c.valid && !(c.q_m.is_finite() && c.dv.iter().all(|v| v.is_finite())) {
            return Err(format!(
                "the command at t = {t} s is not finite (q_m = {}, dv = {:?}): the measured states give no usable error (for formulation 1: no bound chief or deputy orbit for the mean elements)",
                c.q_m,
                c.dv.as_slice()
            )
            .into());
        }
        self.commit_point();
        if c.valid {
            // The charge is held over the step (zero-order hold), so its term is exact.
            self.cost_continuous += 0.5 * h * (0.5 * c.state_cost[1] + c.input_cost);
            self.pending_half_step = 0.5 * h;
        } else if !self.warned_inputs {
            self.warned_inputs = true;
            log.warning(&format!(
                "inputs {} are zero or not a usable orbit at t = {t} s: nothing is commanded until they are set (wire the plant's outputs of the same names)",
                self.missing_inputs()
            ));
        }
        self.point_committed = false;
        self.t = t + h;
        Ok(())
    }

    /// Event mode: a due impulse fires now (its Δv is in the outputs the importer read); the
    /// importer then iterates once more so the plant's jump reaches the charge command.
    fn update_discrete_states(&mut self, log: &dyn Logger) -> Result<DiscreteUpdate, ModelError> {
        if self.law.is_none() {
            return Err("controller not initialized".into());
        }
        let before = self.fired;
        self.commit_point();
        let fired = self.fired != before;
        if fired {
            log.event(&format!(
                "impulse {} commanded at t = {} s: dv = {:?} m/s (Hill)",
                self.fired,
                self.t,
                self.cmd.dv.as_slice()
            ));
        }
        Ok(DiscreteUpdate { needs_update: fired, ..Default::default() })
    }

    fn save_internal(&self, w: &mut ByteWriter) {
        w.bool(self.law.is_some());
        w.f64(self.t);
        w.i64(self.fired as i64);
        w.f64(self.cost_continuous);
        w.f64(self.cost_impulses);
        w.f64(self.pending_half_step);
        w.bool(self.point_committed);
    }

    fn load_internal(&mut self, r: &mut ByteReader, previous: &mut Self) -> Result<(), ModelError> {
        let designed = r.bool()?;
        let (t, fired) = (r.f64()?, r.i64()?);
        let (cc, ci, ph) = (r.f64()?, r.f64()?, r.f64()?);
        let committed = r.bool()?;
        if !r.at_end() {
            return Err("FMU state: trailing bytes after the controller state".into());
        }
        if !(t.is_finite() && cc.is_finite() && ci.is_finite() && ph.is_finite()) {
            return Err("FMU state: the controller's time or cost is not finite".into());
        }
        if designed {
            // The same validation as initialization before the law is designed again.
            self.p.validate()?;
        }
        // The designed law is a function of the parameters: take it over when they are unchanged,
        // otherwise redo it (it is never stored in the bytes).
        let reuse = designed && previous.p == self.p && previous.law.is_some();
        let law = if designed && !reuse { Some(self.p.design()?) } else { None };
        let n = if reuse { previous.law.as_ref() } else { law.as_ref() }.map_or(0, |l| l.impulses().len());
        if fired < 0 || fired as usize > n {
            return Err(format!("FMU state: {fired} impulses fired, the schedule has {n}").into());
        }
        // Only now, with the state accepted, is the previous instance's law taken.
        self.law = if reuse { previous.law.take() } else { law };
        self.t = t;
        self.fired = fired as usize;
        self.cost_continuous = cc;
        self.cost_impulses = ci;
        self.pending_half_step = ph;
        self.point_committed = committed;
        Ok(())
    }
}
