//! The hybrid LQR controller as an FMU model: its variable table, the checks that name its
//! variables, and the glue to [`crate::control`] (design when initialization ends, the command at
//! each communication point, the impulse bookkeeping and the cost of eq. 18).

mod params;

pub use params::ControllerParams;

use crate::control::cost::HybridCost;
use crate::control::design::{Formulation, HorizonMode, MAX_DESIGN_ECCENTRICITY, Plan};
use crate::control::law::{Command, Measurement};
use crate::control::schedule::SAME_TIME;
use crate::fmi::bytes::{ByteReader, ByteWriter};
use crate::fmi::log::Logger;
use crate::fmi::model::{Causality, DefaultExperiment, DiscreteUpdate, Feedthrough, Model, Table, Variable};
use crate::fmi::status::ModelError;
use nalgebra::Matrix3x6;
use std::sync::OnceLock;

/// The outputs at the current communication point.
#[derive(Clone, Copy, Debug, Default)]
struct Outputs {
    cmd: Command,
    /// An impulse fires at this point.
    pending: bool,
    next_impulse: f64,
    /// The measured states are usable (a master may pass zeros before the first step).
    valid: bool,
}

/// The controller FMU model.
pub struct ControllerModel {
    /// Parameters.
    pub p: ControllerParams,
    /// Inputs: the measured states rho, rho_dot, r_c, v_c, r_d, v_d as the columns (the fields
    /// of [`Measurement`] in its order). Column-major, their 18 values lie in the order of their
    /// consecutive value references: the variable table declares them as one run, so a master's
    /// set of all 18 is one copy.
    pub measured: Matrix3x6<f64>,
    plan: Option<Plan>,
    /// The law needs the deputy's ECI state (formulation 1).
    needs_deputy: bool,
    t: f64,
    /// Impulses fired so far (the index of the next in the schedule).
    fired: usize,
    cost: HybridCost,
    /// The current point's impulse and cost are booked (event mode books them before the step).
    point_committed: bool,
    /// Warnings logged in this run: unset inputs, past a fixed horizon.
    warned: [bool; 2],
    out: Outputs,
}

shared_params_in_p!(ControllerModel);

impl ControllerModel {
    /// Refuses a parameter set away from its default where the chosen design does not use it.
    fn refuse_inapplicable(&self) -> Result<(), String> {
        let default = Self::new();
        for v in Self::variables().iter().filter(|v| v.causality == Causality::Parameter) {
            let (value, dflt) = (v.value(self), v.value(&default));
            if value.to_bits() != dflt.to_bits()
                && let Some(why) = self.p.inapplicable(&v.name)
            {
                return Err(format!(
                    "{} = {value:?} does not apply with {why}: leave it at its default ({dflt:?})",
                    v.name
                ));
            }
        }
        Ok(())
    }

    /// Books the current point once: closes the trapezoid of the step that ended here with the
    /// pre-impulse state cost and fires a due impulse (eq. 18's impulse term). In FMI 2 and FMI 3
    /// step mode this happens at the start of the step; in FMI 3 event mode at the event.
    fn commit_point(&mut self) {
        if self.point_committed {
            return;
        }
        let o = &self.out;
        if o.valid {
            self.cost.close_point(&o.cmd, o.pending);
            self.fired += o.pending as usize;
        }
        self.point_committed = true;
    }

    /// Names the inputs that make the measurement unusable (never set, or zero).
    fn missing_inputs(&self) -> &'static str {
        if self.needs_deputy { "r_c_*, v_c_*, r_d_*, v_d_*" } else { "r_c_*, v_c_*" }
    }

    /// The measured states as the control law takes them (copies of the input columns).
    pub fn measurement(&self) -> Measurement {
        let c = |k: usize| self.measured.column(k).into_owned();
        Measurement { rho: c(0), rho_dot: c(1), r_c: c(2), v_c: c(3), r_d: c(4), v_d: c(5) }
    }

    fn plan(&self) -> Result<&Plan, ModelError> {
        self.plan.as_ref().ok_or_else(|| "controller not initialized".into())
    }
}

fn table() -> Vec<Variable<ControllerModel>> {
    use Causality::{Input, Output, Parameter};
    let mut t = Table::<ControllerModel>::default();
    super::shared_parameters(
        &mut t,
        "nominal initial",
        "Chief nominal mean anomaly at t = 0 (0: t = 0 is the perigee passage)",
        MAX_DESIGN_ECCENTRICITY,
    );
    t
        .integer("reference", "Reference orbit: 0 = circular PCO (eq. 12-13, HCW model with e = 0), 1 = elliptic PCO (eq. 14-16)", Parameter, Some(0), Some(1), |m| m.p.reference, Some(|m, v| m.p.reference = v))
        .integer("eq16_reading", "Eq. 16 reading (reference = 1): 0 = l, e osculating from the measured chief state, angle re-normalized; 1 = l, e of the nominal elements, angle re-normalized; 2 = as printed, cos and sin of eq. 16 with the nominal l, e fed to eq. 14-15 unchanged", Parameter, Some(0), Some(2), |m| m.p.eq16_reading, Some(|m, v| m.p.eq16_reading = v))
        .real_param("R_pco", "m", "Radius of the projected circular orbit", None, None, |m, _| m.p.r_pco, |m, _, v| m.p.r_pco = v)
        .real_param("alpha0", "rad", "Initial phase of the circular PCO (eq. 12)", None, None, |m, _| m.p.alpha0, |m, _, v| m.p.alpha0 = v)
        .integer("impulses_per_orbit", "Impulses per orbit, equally spaced (0 = Lorentz only)", Parameter, Some(0), Some(1000), |m| m.p.impulses_per_orbit, Some(|m, v| m.p.impulses_per_orbit = v))
        .real_param("first_impulse", "s", "Time of the first impulse", None, None, |m, _| m.p.first_impulse, |m, _, v| m.p.first_impulse = v)
        .real_param("horizon_orbits", "1", "Horizon t_f of the hybrid cost (the window of the receding horizon), in nominal orbital periods", None, None, |m, _| m.p.horizon_orbits, |m, _, v| m.p.horizon_orbits = v)
        .integer("horizon_mode", "How the Riccati design meets the run: 0 = automatic (fixed when the stop time is known and within the horizon, else receding), 1 = fixed (one design on [0, t_f]; past t_f, P = S and no impulses), 2 = receding (each window [j t_f, (j+1) t_f] designed backward from S when the run reaches it)", Parameter, Some(0), Some(2), |m| m.p.horizon_mode, Some(|m, v| m.p.horizon_mode = v))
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
        .real_param("riccati_step", "s", "Step of the backward Riccati pass (eq. 19a)", None, None, |m, _| m.p.riccati_step, |m, _, v| m.p.riccati_step = v)
        .integer("riccati_store_every", "P(t) is stored every this many Riccati steps (Hermite interpolation between)", Parameter, Some(1), Some(1_000_000), |m| m.p.riccati_store_every, Some(|m, v| m.p.riccati_store_every = v))
        .integer("riccati_method", "Integrator of the backward Riccati pass (eq. 19a): 0 = RK4 (the reference for non-stiff weights), 1 = Radau IIA, fifth order, L-stable (stiff weights, e.g. paper 1 with SI scaling)", Parameter, Some(0), Some(1), |m| m.p.riccati_method, Some(|m, v| m.p.riccati_method = v))
        .boolean("field_from_igrf", "Take the design dipole from IGRF-14 at start_epoch_jd (which it needs): B0, coelevation and east longitude of the centred dipole (g10, g11, h11) of the epoch's decimal year, R_B = 6371.2 km, and the Greenwich angle at t = 0 from the IAU 2000 Earth rotation angle of the epoch, so that the design matches a plant with field_model = 1 and the same epoch to first order; B0, R_B, dipole_coelevation, dipole_longitude and greenwich_angle0 then stay at their defaults", Parameter, |m| m.p.field_from_igrf as i64, Some(|m, v| m.p.field_from_igrf = v != 0))
        .integer("formulation", "Control formulation: 0 = Cartesian hybrid LQR (Vatankhahghadim & Damaren 2017), 1 = mean-element asymptotic LQR (Sobiesiak & Damaren 2015; chief_* are then mean elements)", Parameter, Some(0), Some(1), |m| m.p.formulation, Some(|m, v| m.p.formulation = v))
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
        .real_vec3("rho", "m", "Measured deputy position relative to the chief, Hill frame", Input, false, |m, k| m.measured[(k, 0)], Some(|m, k, v| m.measured[(k, 0)] = v))
        .real_vec3("rhodot", "m/s", "Measured deputy velocity relative to the chief, Hill frame", Input, false, |m, k| m.measured[(k, 1)], Some(|m, k, v| m.measured[(k, 1)] = v))
        .real_vec3("r_c", "m", "Measured chief position, ECI", Input, false, |m, k| m.measured[(k, 2)], Some(|m, k, v| m.measured[(k, 2)] = v))
        .real_vec3("v_c", "m/s", "Measured chief velocity, ECI", Input, false, |m, k| m.measured[(k, 3)], Some(|m, k, v| m.measured[(k, 3)] = v))
        .real_vec3("r_d", "m", "Measured deputy position, ECI (used by formulation 1)", Input, false, |m, k| m.measured[(k, 4)], Some(|m, k, v| m.measured[(k, 4)] = v))
        .real_vec3("v_d", "m/s", "Measured deputy velocity, ECI (used by formulation 1)", Input, false, |m, k| m.measured[(k, 5)], Some(|m, k, v| m.measured[(k, 5)] = v))
        .run(18, |m| m.measured.as_slice(), Some(|m| m.measured.as_mut_slice()))
        .real("next_impulse_time", "s", "Time of the next impulse after this point (when none is left: the end of the design window; the largest double for the asymptotic LQR, which has no horizon)", Output, |m, _| m.out.next_impulse, None)
        .discrete(1)
        .feedthrough(1, Feedthrough::All)
        .real("q_m", "C/kg", "Commanded specific charge (eq. 20a), with P(t+) and the post-impulse error at an impulse time", Output, |m, _| m.out.cmd.q_m, None)
        .real_vec3("dv", "m/s", "Commanded impulse in the Hill frame (eq. 20b); non-zero only at the communication point of an impulse", Output, true, |m, k| m.out.cmd.dv[k], None)
        .run(3, |m| m.out.cmd.dv.as_slice(), None)
        .integer("impulse_count", "Number of impulses commanded so far, including one at this point (wire to the plant's impulse_count)", Output, None, None, |m| m.fired as i64 + m.out.pending as i64, None)
        .real_vec3("e_pos", "m", "Tracking error rho - rho_ref (eq. 17), before any impulse at this point", Output, false, |m, k| m.out.cmd.e_minus[k], None)
        .real_vec3("e_vel", "m/s", "Tracking error rhodot - rhodot_ref (eq. 17), before any impulse at this point", Output, false, |m, k| m.out.cmd.e_minus[k + 3], None)
        .run(6, |m| m.out.cmd.e_minus.as_slice(), None)
        .real_vec3("rho_ref", "m", "Reference relative position (eq. 12 or 14), Hill frame", Output, false, |m, k| m.out.cmd.rho_ref[k], None)
        .run(3, |m| m.out.cmd.rho_ref.as_slice(), None)
        .real_vec3("rhodot_ref", "m/s", "Reference relative velocity (eq. 13 or 15), Hill frame", Output, false, |m, k| m.out.cmd.rho_dot_ref[k], None)
        .run(3, |m| m.out.cmd.rho_dot_ref.as_slice(), None)
        .real("J_running", "1", "Hybrid cost of eq. 18 accrued so far (trapezoid over communication points), without the terminal term", Output, |m, _| m.cost.running(&m.out.cmd), None)
        .real("J", "1", "J_running plus the terminal term 1/2 e^T S e at this point (equals eq. 18 at t_f)", Output, |m, _| m.cost.total(&m.out.cmd, m.plan.as_ref().map_or(0.0, |p| p.law().terminal_cost(&m.out.cmd))), None)
        .real("x_a", "m", "Mean-element error x = (z_d - z_c) - dz_r, semimajor axis (formulation 1, eq. 7)", Output, |m, _| m.out.cmd.x[0], None)
        .real("x_i", "rad", "Mean-element error, inclination (formulation 1)", Output, |m, _| m.out.cmd.x[1], None)
        .real("x_raan", "rad", "Mean-element error, RAAN (formulation 1)", Output, |m, _| m.out.cmd.x[2], None)
        .real("x_q1", "1", "Mean-element error, q1 (formulation 1)", Output, |m, _| m.out.cmd.x[3], None)
        .real("x_q2", "1", "Mean-element error, q2 (formulation 1)", Output, |m, _| m.out.cmd.x[4], None)
        .real("x_lambda", "rad", "Mean-element error, mean latitude (formulation 1)", Output, |m, _| m.out.cmd.x[5], None)
        .run(6, |m| m.out.cmd.x.as_slice(), None)
        .feedthrough(25, Feedthrough::All);
    t.build()
}

impl Model for ControllerModel {
    const IDENTIFIER: &'static str = "HybridLqrController";
    const DESCRIPTION: &'static str = "Hybrid LQR of Lorentz-augmented formation flight: specific-charge command (Lorentz force) and impulsive thrusts; Cartesian (Vatankhahghadim & Damaren 2017) or mean-element (Sobiesiak & Damaren 2015) formulation";
    const EXPERIMENT: DefaultExperiment = DefaultExperiment { start: 0.0, stop: 59438.0, step: 0.1 };

    fn new() -> Self {
        Self {
            p: ControllerParams::default(),
            measured: Matrix3x6::zeros(),
            plan: None,
            needs_deputy: false,
            t: 0.0,
            fired: 0,
            cost: HybridCost::default(),
            point_committed: false,
            warned: [false; 2],
            out: Outputs::default(),
        }
    }

    fn variables() -> &'static [Variable<Self>] {
        static VARS: OnceLock<Vec<Variable<ControllerModel>>> = OnceLock::new();
        VARS.get_or_init(table)
    }

    fn initialize(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
        log: &dyn Logger,
    ) -> Result<(), ModelError> {
        self.refuse_inapplicable()?;
        let config = self.p.config()?;
        let mode = self.p.horizon_mode(&config, stop_time)?;
        let plan = Plan::new(config, mode, start_time).map_err(|e| self.p.explain(&config, e))?;
        if config.has_horizon() {
            let t_f = config.horizon();
            log.event(&match mode {
                HorizonMode::Fixed => format!("horizon: fixed, one design on [0, {t_f:.1}] s"),
                HorizonMode::Receding => format!(
                    "horizon: receding, windows of {t_f:.1} s ({} orbits) designed as the run reaches them (stop time {})",
                    self.p.horizon_orbits,
                    stop_time.map_or("unknown".into(), |s| format!("{s} s"))
                ),
            });
        }
        self.needs_deputy = matches!(config.formulation, Formulation::MeanElement(_));
        self.fired = plan.schedule().count_before(start_time);
        self.plan = Some(plan);
        self.t = start_time;
        self.cost = HybridCost::default();
        self.point_committed = false;
        self.warned = [false; 2];
        Ok(())
    }

    fn update_outputs(&mut self) {
        let Some(plan) = &self.plan else { return };
        let schedule = plan.schedule();
        let due = schedule.due(self.fired, self.t);
        let next =
            |pending: bool| schedule.time(self.fired + pending as usize).unwrap_or_else(|| plan.window_end());
        let m = self.measurement();
        if m.usable(self.needs_deputy) {
            let next_impulse = next(due.is_some());
            // In place: the command is some 200 bytes, written once per point.
            plan.law().command_into(self.t, &m, due, &mut self.out.cmd);
            let o = &mut self.out;
            (o.pending, o.next_impulse, o.valid) = (due.is_some(), next_impulse, true);
        } else {
            // No measurement yet: command nothing, keep any due impulse pending.
            self.out = Outputs { next_impulse: next(false), ..Default::default() };
        }
    }

    fn next_event_time(&self) -> Option<f64> {
        self.plan.as_ref().and_then(|p| p.schedule().time(self.fired + self.out.pending as usize))
    }

    fn do_step(&mut self, t: f64, h: f64, log: &dyn Logger) -> Result<(), ModelError> {
        // The outputs of this point are current (the FMI layer refreshes them before a step).
        self.plan()?;
        // By reference: the outputs (a whole Command) are some 300 bytes.
        let (valid, c) = (self.out.valid, &self.out.cmd);
        if valid && !(c.q_m.is_finite() && c.dv.iter().all(|v| v.is_finite())) {
            return Err(format!(
                "the command at t = {t} s is not finite (q_m = {}, dv = {:?}): the measured states give no usable error (for formulation 1: no bound chief or deputy orbit for the mean elements)",
                c.q_m,
                c.dv.as_slice()
            )
            .into());
        }
        self.commit_point();
        if valid {
            self.cost.book_step(&self.out.cmd, h);
        } else if !self.warned[0] {
            self.warned[0] = true;
            log.warning(&format!(
                "inputs {} are zero or not a usable orbit at t = {t} s: nothing is commanded until they are set (wire the plant's outputs of the same names)",
                self.missing_inputs()
            ));
        }
        self.point_committed = false;
        self.t = t + h;
        let Some(plan) = self.plan.as_mut() else { return Err("controller not initialized".into()) };
        match plan.advance(self.t) {
            Ok(true) => log.event(&format!(
                "receding horizon: window {} designed, [{:.1}, {:.1}] s",
                plan.window(),
                self.t,
                plan.window_end()
            )),
            Ok(false) => {}
            Err(e) => {
                let config = self.p.config()?;
                return Err(
                    format!("receding horizon at t = {} s: {}", self.t, self.p.explain(&config, e)).into()
                );
            }
        }
        if plan.mode() == HorizonMode::Fixed && self.t > plan.window_end() + SAME_TIME && !self.warned[1] {
            self.warned[1] = true;
            log.warning(&format!(
                "t = {} s is past the fixed horizon t_f = {:.1} s: the law now uses P = S and fires no impulses (set horizon_mode = 2 for the receding horizon)",
                self.t,
                plan.window_end()
            ));
        }
        Ok(())
    }

    /// Event mode: a due impulse fires now (its Δv is in the outputs the importer read); the
    /// importer then iterates once more so the plant's jump reaches the charge command.
    fn update_discrete_states(&mut self, log: &dyn Logger) -> Result<DiscreteUpdate, ModelError> {
        self.plan()?;
        let before = self.fired;
        self.commit_point();
        let fired = self.fired != before;
        if fired {
            log.event(&format!(
                "impulse {} commanded at t = {} s: dv = {:?} m/s (Hill)",
                self.fired,
                self.t,
                self.out.cmd.dv.as_slice()
            ));
        }
        Ok(DiscreteUpdate { needs_update: fired, ..Default::default() })
    }

    fn save_internal(&self, w: &mut ByteWriter) {
        w.i64(match self.plan.as_ref().map(|p| p.mode()) {
            None => 0,
            Some(HorizonMode::Fixed) => 1,
            Some(HorizonMode::Receding) => 2,
        });
        w.f64(self.t);
        w.i64(self.fired as i64);
        for x in self.cost.to_array() {
            w.f64(x);
        }
        w.bool(self.point_committed);
    }

    fn load_internal(&mut self, r: &mut ByteReader, previous: &mut Self) -> Result<(), ModelError> {
        let mode = r.i64()?;
        let (t, fired) = (r.f64()?, r.i64()?);
        let cost = [r.f64()?, r.f64()?, r.f64()?];
        let committed = r.bool()?;
        if !r.at_end() {
            return Err("FMU state: trailing bytes after the controller state".into());
        }
        let mode = match mode {
            0 => None,
            1 => Some(HorizonMode::Fixed),
            2 => Some(HorizonMode::Receding),
            m => return Err(format!("FMU state: unknown horizon mode {m}").into()),
        };
        let cost = HybridCost::from_array(cost)
            .filter(|_| t.is_finite())
            .ok_or("FMU state: the controller's time or cost is not finite")?;
        // The design is a function of the parameters, the mode and the window: take the previous
        // instance's over when they agree, otherwise redo it (it is never stored in the bytes).
        let mut fresh = None;
        let mut reuse = false;
        if let Some(mode) = mode {
            self.refuse_inapplicable()?;
            let config = self.p.config()?;
            reuse = previous.p == self.p
                && previous.plan.as_ref().is_some_and(|p| p.mode() == mode && p.covers(t));
            if !reuse {
                fresh = Some(Plan::new(config, mode, t).map_err(|e| self.p.explain(&config, e))?);
            }
        }
        let schedule = fresh.as_ref().or(previous.plan.as_ref().filter(|_| reuse)).map(|p| *p.schedule());
        let limit = schedule.map_or(0, |s| s.count_before(t) + 1);
        if fired < 0 || fired as usize > limit {
            return Err(format!(
                "FMU state: {fired} impulses fired by t = {t} s, the schedule has at most {limit}"
            )
            .into());
        }
        // Only now, with the state accepted, is the previous instance's design taken.
        self.plan = if reuse { previous.plan.take() } else { fresh };
        self.needs_deputy = self.p.formulation == 1;
        self.t = t;
        self.fired = fired as usize;
        self.cost = cost;
        self.point_committed = committed;
        Ok(())
    }
}
