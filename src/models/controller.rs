//! The Cartesian hybrid LQR controller (paper 2) as an FMU model: its variable table and the
//! glue to [`crate::control::hybrid_lqr`]. The Riccati pass runs when initialization ends.

use super::plant::ChiefOrbit;
use crate::analysis::gramian;
use crate::astro::constants::{MU_EARTH, R_EARTH};
use crate::astro::magnetic_field::DipoleParams;
use crate::control::hybrid_lqr::{
    Eq16Reading, HybridLqr, Measurement, Reference, RiccatiGrid, Weights, impulse_times,
};
use crate::control::linear_model::{CartesianModel, KeplerOrbit};
use crate::fmi::bytes::{ByteReader, ByteWriter};
use crate::fmi::model::{Causality, DefaultExperiment, Feedthrough, Model, Table, Variable};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use std::sync::OnceLock;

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
    /// Store P every this many RK4 steps.
    pub riccati_store_every: i64,
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            chief: ChiefOrbit::PAPER2_SEC42,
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
            riccati_store_every: 10,
        }
    }
}

impl ControllerParams {
    /// Validates every parameter; errors name the variable.
    pub fn validate(&self) -> Result<(), String> {
        self.chief.validate("chief_", R_EARTH)?;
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
            if v.is_nan() || v <= 0.0 {
                return Err(format!("{name} = {v} must be positive"));
            }
        }
        for (name, v) in [
            ("S_pos", self.s[0]),
            ("S_vel", self.s[1]),
            ("first_impulse", self.first_impulse),
            ("gramian_orbits", self.gramian_orbits),
        ] {
            if v.is_nan() || v < 0.0 {
                return Err(format!("{name} = {v} must be non-negative"));
            }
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
        if !(0..=1000).contains(&self.impulses_per_orbit) {
            return Err(format!("impulses_per_orbit = {} must lie in 0..=1000", self.impulses_per_orbit));
        }
        if !(1..=1_000_000).contains(&self.riccati_store_every) {
            return Err(format!(
                "riccati_store_every = {} must lie in 1..=1000000",
                self.riccati_store_every
            ));
        }
        if self.horizon_orbits * self.period() / self.riccati_step > 1e8 {
            return Err(format!(
                "riccati_step = {} s is too small for the horizon (over 1e8 steps)",
                self.riccati_step
            ));
        }
        Ok(())
    }

    /// The nominal Keplerian orbit of the chief.
    pub fn nominal_orbit(&self) -> KeplerOrbit {
        let c = &self.chief;
        KeplerOrbit { mu: self.mu, a: c.a, e: c.e, i: c.i, raan: c.raan, argp: c.argp, m0: c.m0 }
    }

    /// Orbital period of the nominal orbit [s].
    pub fn period(&self) -> f64 {
        crate::astro::kepler::period(self.mu, self.chief.a)
    }

    /// Designs the controller these parameters describe (runs the Riccati pass).
    pub fn design(&self) -> HybridLqr {
        let nominal = self.nominal_orbit();
        let (orbit, reference) = if self.reference == 0 {
            (
                KeplerOrbit { e: 0.0, ..nominal },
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
            RiccatiGrid { step: self.riccati_step, store_every: self.riccati_store_every as usize },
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

/// Outputs at the current communication point.
#[derive(Clone, Copy, Debug, Default)]
struct Command {
    e_minus: Vector6<f64>,
    rho_ref: Vector3<f64>,
    rho_dot_ref: Vector3<f64>,
    q_m: f64,
    dv: Vector3<f64>,
    pending: bool,
    next_impulse: f64,
    /// The chief state input is a usable orbit (a master may pass zeros before the first step).
    valid: bool,
}

/// The controller FMU model.
pub struct ControllerModel {
    /// Parameters.
    pub p: ControllerParams,
    /// Inputs: the measured relative and chief states.
    pub m: Measurement,
    lqr: Option<HybridLqr>,
    t: f64,
    fired: usize,
    cost_continuous: f64,
    cost_impulses: f64,
    /// Weight (h/2) of the current point's ½eᵀQe in the trapezoid of the step that ended here.
    pending_half_step: f64,
    cmd: Command,
}

impl ControllerModel {
    fn quad(m: &Matrix6<f64>, e: &Vector6<f64>) -> f64 {
        (e.transpose() * m * e)[0]
    }

    /// Running cost of eq. 18 up to now, excluding the terminal term.
    fn running_cost(&self) -> f64 {
        let Some(l) = &self.lqr else { return 0.0 };
        self.cost_continuous
            + self.cost_impulses
            + 0.5 * self.pending_half_step * Self::quad(&l.weights.q_ct, &self.cmd.e_minus)
    }

    fn total_cost(&self) -> f64 {
        let Some(l) = &self.lqr else { return 0.0 };
        self.running_cost() + 0.5 * Self::quad(&l.weights.s, &self.cmd.e_minus)
    }
}

fn table() -> Vec<Variable<ControllerModel>> {
    use Causality::{Input, Output, Parameter};
    let mut t = Table::<ControllerModel>::default();
    t.real_param("chief_a", "m", "Chief nominal initial semimajor axis (B_ct orbit, Sec. 4.1)", None, None, |m, _| m.p.chief.a, |m, _, v| m.p.chief.a = v)
        .real_param("chief_e", "1", "Chief nominal eccentricity (0 <= e < 1; the circular reference uses e = 0 in its model)", Some(0.0), Some(1.0), |m, _| m.p.chief.e, |m, _, v| m.p.chief.e = v)
        .real_param("chief_i", "rad", "Chief nominal inclination", Some(0.0), Some(std::f64::consts::PI), |m, _| m.p.chief.i, |m, _, v| m.p.chief.i = v)
        .real_param("chief_raan", "rad", "Chief nominal right ascension of the ascending node", None, None, |m, _| m.p.chief.raan, |m, _, v| m.p.chief.raan = v)
        .real_param("chief_argp", "rad", "Chief nominal argument of perigee", None, None, |m, _| m.p.chief.argp, |m, _, v| m.p.chief.argp = v)
        .real_param("chief_M0", "rad", "Chief nominal mean anomaly at t = 0 (0: t0 = 0 is the perigee passage)", None, None, |m, _| m.p.chief.m0, |m, _, v| m.p.chief.m0 = v)
        .real_param("mu", "m3/s2", "Earth gravitational parameter", None, None, |m, _| m.p.mu, |m, _, v| m.p.mu = v)
        .real_param("omega_E", "rad/s", "Earth rotation rate", None, None, |m, _| m.p.field.omega_e, |m, _, v| m.p.field.omega_e = v)
        .real_param("B0", "T", "Dipole field strength on the reference sphere (default DGRF 1975)", None, None, |m, _| m.p.field.b0, |m, _, v| m.p.field.b0 = v)
        .real_param("R_B", "m", "Reference radius of the dipole field", None, None, |m, _| m.p.field.r_ref, |m, _, v| m.p.field.r_ref = v)
        .real_param("dipole_coelevation", "rad", "Coelevation of the (southern-pointing) dipole axis, Earth-fixed", None, None, |m, _| m.p.field.coelevation, |m, _, v| m.p.field.coelevation = v)
        .real_param("dipole_longitude", "rad", "East longitude of the dipole axis, Earth-fixed", None, None, |m, _| m.p.field.east_longitude, |m, _, v| m.p.field.east_longitude = v)
        .real_param("greenwich_angle0", "rad", "Greenwich sidereal angle at t = 0", None, None, |m, _| m.p.field.greenwich0, |m, _, v| m.p.field.greenwich0 = v)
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
        .integer("riccati_store_every", "P(t) is stored every this many Riccati steps (Hermite interpolation between)", Parameter, Some(1), None, |m| m.p.riccati_store_every, Some(|m, v| m.p.riccati_store_every = v))
        .real_vec3("rho", "m", "Measured deputy position relative to the chief, Hill frame", Input, false, |m, k| m.m.rho[k], Some(|m, k, v| m.m.rho[k] = v))
        .real_vec3("rhodot", "m/s", "Measured deputy velocity relative to the chief, Hill frame", Input, false, |m, k| m.m.rho_dot[k], Some(|m, k, v| m.m.rho_dot[k] = v))
        .real_vec3("r_c", "m", "Measured chief position, ECI", Input, false, |m, k| m.m.r_c[k], Some(|m, k, v| m.m.r_c[k] = v))
        .real_vec3("v_c", "m/s", "Measured chief velocity, ECI", Input, false, |m, k| m.m.v_c[k], Some(|m, k, v| m.m.v_c[k] = v))
        .real("next_impulse_time", "s", "Time of the next impulse after this point (the horizon end when none is left)", Output, |m, _| m.cmd.next_impulse, None)
        .discrete(1)
        .real("q_m", "C/kg", "Commanded specific charge (eq. 20a), with P(t+) and the post-impulse error at an impulse time", Output, |m, _| m.cmd.q_m, None)
        .real_vec3("dv", "m/s", "Commanded impulse in the Hill frame (eq. 20b); non-zero only at the communication point of an impulse", Output, true, |m, k| m.cmd.dv[k], None)
        .integer("impulse_count", "Number of impulses commanded so far, including one at this point (wire to the plant's impulse_count)", Output, None, None, |m| m.fired as i64 + m.cmd.pending as i64, None)
        .real_vec3("e_pos", "m", "Tracking error rho - rho_ref (eq. 17), before any impulse at this point", Output, false, |m, k| m.cmd.e_minus[k], None)
        .real_vec3("e_vel", "m/s", "Tracking error rhodot - rhodot_ref (eq. 17), before any impulse at this point", Output, false, |m, k| m.cmd.e_minus[k + 3], None)
        .real_vec3("rho_ref", "m", "Reference relative position (eq. 12 or 14), Hill frame", Output, false, |m, k| m.cmd.rho_ref[k], None)
        .real_vec3("rhodot_ref", "m/s", "Reference relative velocity (eq. 13 or 15), Hill frame", Output, false, |m, k| m.cmd.rho_dot_ref[k], None)
        .real("J_running", "1", "Hybrid cost of eq. 18 accrued so far (trapezoid over communication points), without the terminal term", Output, |m, _| m.running_cost(), None)
        .real("J", "1", "J_running plus the terminal term 1/2 e^T S e at this point (equals eq. 18 at t_f)", Output, |m, _| m.total_cost(), None)
        .feedthrough(19, Feedthrough::All);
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
            lqr: None,
            t: 0.0,
            fired: 0,
            cost_continuous: 0.0,
            cost_impulses: 0.0,
            pending_half_step: 0.0,
            cmd: Command::default(),
        }
    }

    fn variables() -> &'static [Variable<Self>] {
        static VARS: OnceLock<Vec<Variable<ControllerModel>>> = OnceLock::new();
        VARS.get_or_init(table)
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), String> {
        self.p.validate()?;
        self.lqr = Some(self.p.design());
        self.t = start_time;
        self.fired =
            self.lqr.as_ref().map_or(0, |l| l.impulses.partition_point(|&tk| tk < start_time - 1e-6));
        self.cost_continuous = 0.0;
        self.cost_impulses = 0.0;
        self.pending_half_step = 0.0;
        Ok(())
    }

    fn update_outputs(&mut self) {
        let Some(l) = &self.lqr else { return };
        let t = self.t;
        let next = l.impulses.get(self.fired).copied().unwrap_or(l.t_f);
        let h = self.m.r_c.cross(&self.m.v_c).norm();
        if !(self.m.r_c.norm() > 1.0 && h > 0.0 && h.is_finite()) {
            // No measurement yet: command nothing, keep any due impulse pending.
            self.cmd = Command { next_impulse: next, ..Default::default() };
            return;
        }
        let (rho_ref, rho_dot_ref) = l.reference_state(t, &self.m.r_c, &self.m.v_c);
        let e_minus = HybridLqr::error(&self.m, &(rho_ref, rho_dot_ref));
        let pending = self.fired < l.impulses.len() && t >= l.impulses[self.fired] - 1e-6;
        let dv = if pending { l.impulse(l.impulses[self.fired], &e_minus) } else { Vector3::zeros() };
        let mut e_plus = e_minus;
        for k in 0..3 {
            e_plus[3 + k] += dv[k];
        }
        let next = if pending { l.impulses.get(self.fired + 1).copied().unwrap_or(l.t_f) } else { next };
        self.cmd = Command {
            e_minus,
            rho_ref,
            rho_dot_ref,
            q_m: l.charge(t, &e_plus),
            dv,
            pending,
            next_impulse: next,
            valid: true,
        };
    }

    fn next_event_time(&self) -> Option<f64> {
        self.lqr.as_ref().and_then(|l| l.impulses.get(self.fired + self.cmd.pending as usize).copied())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        // The outputs of this point are current (the FMI layer refreshes them before a step).
        let l = self.lqr.as_ref().ok_or("controller not initialized")?;
        let c = self.cmd;
        let w = &l.weights;
        if !c.valid {
            self.t = t + h;
            return Ok(());
        }
        // Close the trapezoid of the previous step with this point's pre-impulse error.
        self.cost_continuous += 0.5 * self.pending_half_step * Self::quad(&w.q_ct, &c.e_minus);
        if c.pending {
            self.cost_impulses +=
                0.5 * (Self::quad(&w.q_ds, &c.e_minus) + (c.dv.transpose() * w.r_ds * c.dv)[0]);
            self.fired += 1;
        }
        let mut e_plus = c.e_minus;
        for k in 0..3 {
            e_plus[3 + k] += c.dv[k];
        }
        // The charge is held over the step (zero-order hold), so its term is exact.
        self.cost_continuous += 0.5 * h * (0.5 * Self::quad(&w.q_ct, &e_plus) + w.r_ct * c.q_m * c.q_m);
        self.pending_half_step = 0.5 * h;
        self.t = t + h;
        Ok(())
    }

    fn save_internal(&self, w: &mut ByteWriter) {
        w.bool(self.lqr.is_some());
        w.f64(self.t);
        w.i64(self.fired as i64);
        w.f64(self.cost_continuous);
        w.f64(self.cost_impulses);
        w.f64(self.pending_half_step);
    }

    fn load_internal(&mut self, r: &mut ByteReader) -> Result<(), String> {
        let designed = r.bool()?;
        let (t, fired) = (r.f64()?, r.i64()?);
        let (cc, ci, ph) = (r.f64()?, r.f64()?, r.f64()?);
        // The Riccati solution is a function of the parameters: redo it rather than store it.
        self.lqr = if designed { Some(self.p.design()) } else { None };
        let n = self.lqr.as_ref().map_or(0, |l| l.impulses.len());
        if fired < 0 || fired as usize > n {
            return Err(format!("FMU state: {fired} impulses fired, the schedule has {n}"));
        }
        self.t = t;
        self.fired = fired as usize;
        self.cost_continuous = cc;
        self.cost_impulses = ci;
        self.pending_half_step = ph;
        Ok(())
    }
}
