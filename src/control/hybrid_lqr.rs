//! The Cartesian hybrid LQR of paper 2 (Sec. 3.3): its parameters, the tracking error (eq. 17),
//! the continuous charge law (eq. 20a) and the impulse law (eq. 20b) over the stored hybrid
//! Riccati solution (eq. 19) of one design window.

use super::law::{Command, ControlLaw, Measurement, QuadForm, quad};
use super::linear_model::{CartesianModel, InputTable, KeplerOrbit, b_ds};
use super::mean_element_model::MeanElementModel;
use super::reference;
use super::riccati::{ContinuousProblem, HybridRiccati, ImpulseProblem, RiccatiMethod, Side};
use super::schedule::SAME_TIME;
use crate::analysis::gramian;
use crate::astro::constants::GravityParams;
use crate::astro::kepler::{self, InitialElements};
use crate::astro::magnetic_field::DipoleParams;
use crate::astro::mean_elements::{mean_from_state, state_from_mean};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// How eq. 16 gives the chief's true anomaly from the measured r_c, v_c, h_c.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Eq16Reading {
    /// l and e of the osculating orbit of the measured chief state; θ re-normalized.
    Osculating,
    /// l and e of the chief's nominal (initial) elements; θ re-normalized.
    Nominal,
    /// As printed: cos θ and sin θ of eq. 16a–b with the nominal l, e, fed to eq. 14–15 unchanged
    /// (not exactly a unit pair when the measured orbit is not the nominal one).
    Literal,
}

/// The reference relative trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reference {
    /// Circular PCO, eq. 12–13, with phase α0 (the model then assumes e = 0).
    Circular { r_pco: f64, alpha0: f64 },
    /// Elliptic PCO, eq. 14–16.
    Elliptic { r_pco: f64, reading: Eq16Reading },
}

/// The weights of the hybrid cost (eq. 18).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    /// Terminal weight S.
    pub s: Matrix6<f64>,
    /// Continuous state weight Q_ct.
    pub q_ct: Matrix6<f64>,
    /// Continuous input weight R_ct.
    pub r_ct: f64,
    /// Impulse state weight Q_ds.
    pub q_ds: Matrix6<f64>,
    /// Impulse input weight R_ds.
    pub r_ds: Matrix3<f64>,
}

/// Integration and storage grid of the Riccati pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RiccatiGrid {
    /// Integration step [s].
    pub step: f64,
    /// P is stored every this many steps.
    pub store_every: usize,
    /// Integrator of eq. 19a (RK4; Radau IIA for stiff weights).
    pub method: RiccatiMethod,
}

/// The interval one Riccati pass covers: [start, end], with the impulse times in [start, end).
#[derive(Clone, Debug, PartialEq)]
pub struct Window {
    /// Start [s]; P(end) = S.
    pub start: f64,
    /// End t_f [s].
    pub end: f64,
    /// Impulse times in [start, end), sorted, absolute [s].
    pub impulses: Vec<f64>,
}

impl Window {
    /// The impulse times relative to the start (those within [`SAME_TIME`] of it at 0 exactly).
    pub fn relative_impulses(&self) -> Vec<f64> {
        self.impulses
            .iter()
            .map(|&t| if (t - self.start).abs() < SAME_TIME { 0.0 } else { t - self.start })
            .collect()
    }
}

/// Paper 2's design parameters: the reference, the weights of eq. 18 and how Q is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianDesign {
    /// Reference trajectory.
    pub reference: Reference,
    /// S, Q_ct, R_ct, Q_ds, R_ds (Q_ct and Q_ds replaced by the Gramian's when `gramian` is set).
    pub weights: Weights,
    /// Sec. 4.4: Q_ct = g_ct Ξ_nz Ξ_nzᵀ, Q_ds = g_ds Ξ_z Ξ_zᵀ from the Gramian over `span` [s].
    pub gramian: Option<GramianWeights>,
}

/// Scales and interval of the Gramian weights (paper 2 Sec. 4.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GramianWeights {
    /// g_ct, g_ds.
    pub scale: [f64; 2],
    /// Interval of the Gramian [s], from t = 0.
    pub span: f64,
}

impl CartesianDesign {
    /// The linear model: along the nominal orbit, or with e = 0 for the circular reference.
    pub fn model(&self, nominal: KeplerOrbit, field: DipoleParams) -> CartesianModel {
        let orbit = match self.reference {
            Reference::Circular { .. } => {
                KeplerOrbit { el: InitialElements { e: 0.0, ..nominal.el }, ..nominal }
            }
            Reference::Elliptic { .. } => nominal,
        };
        CartesianModel::new(orbit, field)
    }

    /// Designs the law over `window` (the Riccati pass of eq. 19 on `grid`), its model along the
    /// nominal orbit carried to the window start by the J2 secular drift.
    pub fn design(
        &self,
        nominal: KeplerOrbit,
        gravity: &GravityParams,
        field: DipoleParams,
        window: Window,
        grid: RiccatiGrid,
    ) -> HybridLqr {
        let model = self.model(drifted(nominal, gravity, window.start), field);
        let mut weights = self.weights;
        if let Some(g) = self.gramian {
            (weights.q_ct, weights.q_ds) = gramian_weights(&model, g.scale, g.span);
        }
        HybridLqr::design(model, nominal, self.reference, weights, window, grid)
    }
}

/// The Keplerian orbit osculating the chief at the window start t: the nominal state at t = 0
/// taken to Brouwer mean elements, carried by their J2 secular rates (paper 1 eq. 2–4) to t and
/// back to osculating. A later receding-horizon window's B_ct then follows the chief, which the
/// Keplerian orbit from t = 0 leaves by degrees per day. At t = 0 it is the nominal orbit itself.
pub fn drifted(nominal: KeplerOrbit, gravity: &GravityParams, t: f64) -> KeplerOrbit {
    if t == 0.0 {
        return nominal;
    }
    let g = GravityParams { mu: nominal.mu, ..*gravity };
    let (r0, v0) = nominal.state(0.0);
    let mean = MeanElementModel::new(g, DipoleParams::default(), mean_from_state(&r0, &v0, &g));
    let (r, v) = state_from_mean(&mean.reference(t), &g);
    let el = kepler::state_to_elements(nominal.mu, &r, &v);
    let n = kepler::mean_motion(nominal.mu, el.a);
    let m0 = kepler::mean_from_true(el.nu, el.e) - n * t;
    KeplerOrbit {
        el: InitialElements { a: el.a, e: el.e, i: el.i, raan: el.raan, argp: el.argp, m0 },
        ..nominal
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

/// A designed hybrid LQR: model, weights, the window's impulse times and its Riccati solution.
pub struct HybridLqr {
    /// Linear model (its orbit has e = 0 for the circular reference).
    pub model: CartesianModel,
    /// The chief's nominal orbit (for eq. 16, nominal reading).
    pub nominal: KeplerOrbit,
    /// Reference trajectory.
    pub reference: Reference,
    /// Weights.
    pub weights: Weights,
    /// Start of the design window [s].
    pub start: f64,
    /// Impulse times t_k, sorted, in [start, t_f).
    pub impulses: Vec<f64>,
    /// Horizon end t_f [s].
    pub t_f: f64,
    /// Stored P(t − start).
    pub riccati: HybridRiccati,
    /// B_ct over [start, t_f], tabulated at design time for eq. 20a; None: B_ct is evaluated at
    /// every call (a window too long for [`linear_model::MAX_INPUT_TABLE_NODES`]).
    ///
    /// [`linear_model::MAX_INPUT_TABLE_NODES`]: super::linear_model::MAX_INPUT_TABLE_NODES
    pub input_table: Option<InputTable>,
    /// Q_ct, Q_ds and S of `weights` prepared for the cost densities of eq. 18 at every point
    /// (the paper's block-diagonal weights take the diagonal path).
    forms: CostForms,
}

/// The weight matrices of eq. 18's quadratic forms, prepared once per design.
struct CostForms {
    q_ct: QuadForm,
    q_ds: QuadForm,
    s: QuadForm,
}

impl CostForms {
    fn new(w: &Weights) -> Self {
        Self { q_ct: QuadForm::new(&w.q_ct), q_ds: QuadForm::new(&w.q_ds), s: QuadForm::new(&w.s) }
    }
}

impl HybridLqr {
    /// Designs the controller: tabulates B_ct over `window` ([`InputTable`]) and solves the hybrid
    /// Riccati equation (eq. 19) there on `grid`, eq. 19a taking B_ct from the same table as
    /// eq. 20a (two evaluations of Kepler's equation, the field and the Hill rotation per RK4 step
    /// saved; the table's error, below 5e-13 of |B_ct|, is far below the pass's own).
    pub fn design(
        model: CartesianModel,
        nominal: KeplerOrbit,
        reference: Reference,
        weights: Weights,
        window: Window,
        grid: RiccatiGrid,
    ) -> HybridLqr {
        let input_table = InputTable::new(&model, window.start, window.end);
        let riccati = Self::riccati_pass(&model, &weights, &window, grid, input_table.as_ref());
        HybridLqr {
            model,
            nominal,
            reference,
            weights,
            start: window.start,
            impulses: window.impulses,
            t_f: window.end,
            riccati,
            input_table,
            forms: CostForms::new(&weights),
        }
    }

    /// This design with its Riccati pass redone on `grid`, eq. 19a's B_ct(t) evaluated from the
    /// model at every RK4 stage instead of read from the table: the reference the tabulated pass
    /// is checked against (master/tests/controller_speed_equivalence.rs).
    pub fn as_written(&self, grid: RiccatiGrid) -> HybridLqr {
        let window = Window { start: self.start, end: self.t_f, impulses: self.impulses.clone() };
        HybridLqr {
            riccati: Self::riccati_pass(&self.model, &self.weights, &window, grid, None),
            input_table: InputTable::new(&self.model, self.start, self.t_f),
            impulses: window.impulses,
            forms: CostForms::new(&self.weights),
            ..*self
        }
    }

    /// The hybrid Riccati pass of eq. 19 over `window` on `grid`, B_ct from `table` (or from the
    /// model where there is none or outside it).
    fn riccati_pass(
        model: &CartesianModel,
        weights: &Weights,
        window: &Window,
        grid: RiccatiGrid,
        table: Option<&InputTable>,
    ) -> HybridRiccati {
        let start = window.start;
        let b = |tau: f64| {
            let [x, y, z] = input_f(model, table, start + tau);
            Vector6::new(0.0, 0.0, 0.0, x, y, z)
        };
        let cont = ContinuousProblem { a: model.a_ct(), b: &b, q: weights.q_ct, r: weights.r_ct };
        HybridRiccati::solve(
            grid.method,
            &cont,
            &|_| weights.impulse_problem(),
            &weights.s,
            &window.relative_impulses(),
            window.end - start,
            grid.step,
            grid.store_every,
        )
    }

    /// P at time t, on the given side of an impulse.
    pub fn p(&self, t: f64, side: Side) -> Matrix6<f64> {
        self.riccati.p(t - self.start, side)
    }

    /// Reference state (ρ_ref, ρ̇_ref) at time t from the measured chief state.
    pub fn reference_state(
        &self,
        t: f64,
        r_c: &Vector3<f64>,
        v_c: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        match self.reference {
            Reference::Circular { r_pco, alpha0 } => {
                // Phase from the nominal orbit at t = 0, continuous across windows.
                let orbit = &self.nominal;
                reference::circular_pco(r_pco, orbit.mean_motion(), t - orbit.perigee_time(), alpha0)
            }
            Reference::Elliptic { r_pco, reading } => {
                let mu = self.nominal.mu;
                let h_vec = r_c.cross(v_c);
                let (r, h) = (r_c.norm(), h_vec.norm());
                let (l, e) = match reading {
                    Eq16Reading::Osculating => {
                        let e_vec = v_c.cross(&h_vec) / mu - r_c / r;
                        (h * h / mu, e_vec.norm())
                    }
                    Eq16Reading::Nominal | Eq16Reading::Literal => {
                        (self.nominal.el.a * (1.0 - self.nominal.el.e.powi(2)), self.nominal.el.e)
                    }
                };
                // Eq. 16a–b.
                let (c, s) = ((l - r) / (e * r), l * r_c.dot(v_c) / (e * h * r));
                let (c, s) = if reading == Eq16Reading::Literal { (c, s) } else { unit(c, s) };
                reference::elliptic_pco(r_pco, e, c, s, h / (r * r))
            }
        }
    }

    /// Tracking error e_H = [ρ_H − ρ_ref; ρ̇_H − ρ̇_ref] (eq. 17) for the reference (ρ_ref, ρ̇_ref).
    pub fn error(m: &Measurement, reference: &(Vector3<f64>, Vector3<f64>)) -> Vector6<f64> {
        let (p, v) = (m.rho - reference.0, m.rho_dot - reference.1);
        Vector6::new(p.x, p.y, p.z, v.x, v.y, v.z)
    }

    /// Specific charge u_ct = −R_ct⁻¹ B_ctᵀ(t) P(t) e(t) (eq. 20a), with P(t⁺) at an impulse time.
    pub fn charge(&self, t: f64, e: &Vector6<f64>) -> f64 {
        self.charge_on(t, e, Side::After)
    }

    /// Eq. 20a with P taken on the given side of t (Before: the limit from the left at an impulse).
    /// B_ct = [0; f] comes from the window's [`InputTable`] (direct evaluation outside it), and
    /// only the rows 3–5 of P that it selects are interpolated; this equals
    /// [`HybridLqr::charge_direct`] to the table's interpolation error (about 1e-13 relative).
    pub fn charge_on(&self, t: f64, e: &Vector6<f64>, side: Side) -> f64 {
        let f = input_f(&self.model, self.input_table.as_ref(), t);
        let g = self.riccati.lower_rows_times(t - self.start, side, &f);
        -(g[0] * e[0] + g[1] * e[1] + g[2] * e[2] + g[3] * e[3] + g[4] * e[4] + g[5] * e[5])
            / self.weights.r_ct
    }

    /// Eq. 20a evaluated as written, −R_ct⁻¹ B_ct(t)ᵀ P(t) e with B_ct(t) from the model and the
    /// whole interpolated P: the reference [`HybridLqr::charge_on`] is checked against.
    pub fn charge_direct(&self, t: f64, e: &Vector6<f64>, side: Side) -> f64 {
        -(self.model.b_ct(t).transpose() * self.p(t, side) * e)[0] / self.weights.r_ct
    }

    /// Impulse ν_k at t_k from e(t_k⁻) (eq. 20b).
    pub fn impulse(&self, t_k: f64, e_minus: &Vector6<f64>) -> Vector3<f64> {
        self.weights.impulse_problem().impulse(&self.p(t_k, Side::After), e_minus)
    }

    /// The optimal cost-to-go ½ e₀ᵀ P(t₀⁻) e₀ from the state e₀ at t₀ (before any impulse at t₀).
    pub fn cost_to_go(&self, t: f64, e: &Vector6<f64>) -> f64 {
        0.5 * quad(&self.p(t, Side::Before), e)
    }

    /// [`ControlLaw::command`] with eq. 20a evaluated as written ([`HybridLqr::charge_direct`]):
    /// the reference the tabulated law is checked against (tests/controller_speed_equivalence.rs).
    pub fn command_direct(&self, t: f64, m: &Measurement, impulse: Option<f64>) -> Command {
        let mut c = Command::default();
        self.command_with(t, m, impulse, |e| self.charge_direct(t, e, Side::After), &mut c);
        c
    }

    /// Eq. 17, then eq. 20b for a due impulse and eq. 20a (by `charge`) from the post-impulse error.
    fn command_with(
        &self,
        t: f64,
        m: &Measurement,
        impulse: Option<f64>,
        charge: impl Fn(&Vector6<f64>) -> f64,
        out: &mut Command,
    ) {
        let (rho_ref, rho_dot_ref) = self.reference_state(t, &m.r_c, &m.v_c);
        let e_minus = Self::error(m, &(rho_ref, rho_dot_ref));
        let dv = impulse.map_or_else(Vector3::zeros, |t_k| self.impulse(t_k, &e_minus));
        let mut e_plus = e_minus;
        for k in 0..3 {
            e_plus[3 + k] += dv[k];
        }
        let w = &self.weights;
        let f = &self.forms;
        debug_assert!(f.q_ct == QuadForm::new(&w.q_ct) && f.q_ds == QuadForm::new(&w.q_ds));
        let q_m = charge(&e_plus);
        // Eq. 18's densities. Without an impulse here e⁺ = e⁻ (ν = 0 adds exact zeros), so the
        // post-impulse state cost is the pre-impulse one, and the impulse term is never booked
        // (`HybridCost::close_point` takes it only at an impulse): both are skipped per point.
        let state_minus = f.q_ct.eval(&e_minus);
        let (state_plus, impulse_cost) = match impulse {
            Some(_) => (f.q_ct.eval(&e_plus), f.q_ds.eval(&e_minus) + (dv.transpose() * w.r_ds * dv)[0]),
            None => (state_minus, 0.0),
        };
        *out = Command {
            e_minus,
            x: Vector6::zeros(),
            rho_ref,
            rho_dot_ref,
            q_m,
            dv,
            state_cost: [state_minus, state_plus],
            input_cost: w.r_ct * q_m * q_m,
            impulse_cost,
        };
    }

    /// [`ControlLaw::command`] with every term of eq. 18 evaluated at every point (the post-impulse
    /// state cost and the impulse cost also without an impulse): the form the per-point skipping
    /// of [`HybridLqr::command_with`] is checked against, bit for bit (tests below).
    #[cfg(test)]
    fn command_all_terms(&self, t: f64, m: &Measurement, impulse: Option<f64>) -> Command {
        let (rho_ref, rho_dot_ref) = self.reference_state(t, &m.r_c, &m.v_c);
        let e_minus = Self::error(m, &(rho_ref, rho_dot_ref));
        let dv = impulse.map_or_else(Vector3::zeros, |t_k| self.impulse(t_k, &e_minus));
        let mut e_plus = e_minus;
        for k in 0..3 {
            e_plus[3 + k] += dv[k];
        }
        let (w, f) = (&self.weights, &self.forms);
        let q_m = self.charge(t, &e_plus);
        Command {
            e_minus,
            x: Vector6::zeros(),
            rho_ref,
            rho_dot_ref,
            q_m,
            dv,
            state_cost: [f.q_ct.eval(&e_minus), f.q_ct.eval(&e_plus)],
            input_cost: w.r_ct * q_m * q_m,
            impulse_cost: f.q_ds.eval(&e_minus) + (dv.transpose() * w.r_ds * dv)[0],
        }
    }
}

impl ControlLaw for HybridLqr {
    /// Eq. 17, then eq. 20b for a due impulse and eq. 20a from the post-impulse error.
    fn command(&self, t: f64, m: &Measurement, impulse: Option<f64>) -> Command {
        let mut c = Command::default();
        self.command_into(t, m, impulse, &mut c);
        c
    }

    fn command_into(&self, t: f64, m: &Measurement, impulse: Option<f64>, out: &mut Command) {
        self.command_with(t, m, impulse, |e| self.charge(t, e), out);
    }

    fn terminal_cost(&self, c: &Command) -> f64 {
        self.forms.s.eval(&c.e_minus)
    }

    fn is_finite(&self) -> bool {
        self.riccati.is_finite()
    }

    fn memory_bytes(&self) -> usize {
        self.riccati.memory_bytes()
            + self.impulses.len() * 8
            + self.input_table.as_ref().map_or(0, InputTable::memory_bytes)
    }
}

/// The lower half f(t) of B_ct(t) = [0; f(t)] (eq. 10a): from the window's table, or from the
/// model where there is none or t is outside it.
fn input_f(model: &CartesianModel, table: Option<&InputTable>, t: f64) -> [f64; 3] {
    table.and_then(|b| b.get(t)).unwrap_or_else(|| {
        let b = model.b_ct(t);
        [b[3], b[4], b[5]]
    })
}

/// (c, s) / √(c² + s²): the re-normalization of eq. 16a–b so that cos²θ + sin²θ = 1, equal to
/// (cos θ, sin θ) of θ = atan2(s, c) but for rounding, without the three transcendental calls.
/// Where the norm is 0 or not finite the angle route is kept (atan2 of zeros or infinities).
fn unit(c: f64, s: f64) -> (f64, f64) {
    // √(c² + s²) rather than hypot (a libm call several times slower): c and s are of order 1
    // here, and a square that overflows or underflows gives ∞ or 0 and the angle route.
    let n = (c * c + s * s).sqrt();
    if n > 0.0 && n.is_finite() {
        (c / n, s / n)
    } else {
        let theta = s.atan2(c);
        (theta.cos(), theta.sin())
    }
}

impl Weights {
    /// The impulse part of the problem (eq. 10b, 19b).
    pub fn impulse_problem(&self) -> ImpulseProblem {
        ImpulseProblem { b: b_ds(), q: self.q_ds, r: self.r_ds }
    }

    /// Block-diagonal weights as in paper 2, Sec. 4.2: blockdiag(pos·1, vel·1).
    pub fn block(pos: f64, vel: f64) -> Matrix6<f64> {
        Matrix6::from_diagonal(&Vector6::new(pos, pos, pos, vel, vel, vel))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::astro::constants::MU_EARTH;
    use crate::control::schedule::impulse_times;

    /// Paper 2 Sec. 4.2: the chief (a = 7092 km, e = 0.1, Ω = ω = π/4, inclined by `i`), the
    /// weights of Table 1, 4 impulses per orbit from t = 0, RK4 at 1 s stored every 10 steps; the
    /// window [j·2T, (j+1)·2T] of a receding horizon of two orbits.
    fn paper2(i: f64, j: f64) -> HybridLqr {
        let el = InitialElements {
            a: 7.092e6,
            e: 0.1,
            i,
            raan: std::f64::consts::FRAC_PI_4,
            argp: std::f64::consts::FRAC_PI_4,
            m0: 0.0,
        };
        let nominal = KeplerOrbit { mu: MU_EARTH, el };
        let period = nominal.period();
        let (start, end) = (j * 2.0 * period, (j + 1.0) * 2.0 * period);
        let impulses: Vec<f64> =
            impulse_times(4, 0.0, period, end).into_iter().filter(|&t| t >= start - SAME_TIME).collect();
        let weights = Weights {
            s: Weights::block(1e6, 1e6),
            q_ct: Weights::block(1e2, 1e5),
            r_ct: 1e10,
            q_ds: Weights::block(1e2, 1e5),
            r_ds: Matrix3::identity() * 1e10,
        };
        let reference = Reference::Elliptic { r_pco: 2000.0, reading: Eq16Reading::Literal };
        let grid = RiccatiGrid { step: 1.0, store_every: 10, method: RiccatiMethod::Rk4 };
        let model = CartesianModel::new(nominal, DipoleParams::default());
        HybridLqr::design(model, nominal, reference, weights, Window { start, end, impulses }, grid)
    }

    /// The tabulated eq. 20a ([`HybridLqr::charge_on`]) against eq. 20a as written
    /// ([`HybridLqr::charge_direct`]) at 3000 times spread over the window, at every impulse time on
    /// both sides and a microsecond either side of it, at the window's ends and past them (where
    /// B_ct is evaluated directly): the difference is at most 1e-12 of the scale |B_ct| ‖(P e)₃..₅‖
    /// / R_ct of the product (the table's interpolation error is below 2e-12 of |B_ct| and mostly
    /// far below, see linear_model.rs; measured here: 1e-13), for an equatorial and an inclined
    /// chief, in a first and a later window.
    #[test]
    fn tabulated_charge_equals_eq_20a_as_written() {
        let e = Vector6::new(12.0, -30.0, 7.5, 0.011, 0.004, -0.02);
        for (i, j) in [(0.0, 0.0), (1.2, 0.0), (0.0, 3.0)] {
            let lqr = paper2(i, j);
            assert!(lqr.input_table.is_some());
            assert_eq!(lqr.impulses.len(), 8, "two orbits of 4 impulses");
            let (t0, t1) = (lqr.start, lqr.t_f);
            let mut times: Vec<(f64, Side)> = (0..3000)
                .map(|k| (t0 + (t1 - t0) * ((k as f64 * 0.618_033_988_749_895) % 1.0), Side::After))
                .collect();
            for &t_k in &lqr.impulses {
                for dt in [-1e-6, 0.0, 1e-6] {
                    times.extend([(t_k + dt, Side::Before), (t_k + dt, Side::After)]);
                }
            }
            for t in [t0, t1, t1 + 1.0, t1 + 100.0] {
                times.extend([(t, Side::Before), (t, Side::After)]);
            }
            let mut worst = 0.0f64;
            for (t, side) in times {
                let (tab, direct) = (lqr.charge_on(t, &e, side), lqr.charge_direct(t, &e, side));
                let pe = lqr.p(t, side) * e;
                let scale = lqr.model.b_ct(t).norm() * pe.fixed_rows::<3>(3).norm() / lqr.weights.r_ct;
                let err = (tab - direct).abs() / scale;
                assert!(err <= 1e-12, "i = {i}, window {j}, t = {t} ({side:?}): {tab:e} vs {direct:e}");
                worst = worst.max(err);
            }
            println!("i = {i}, window {j}: largest difference {worst:.3e} of the scale");
        }
    }

    /// The command with the eq. 18 terms skipped where they are not booked gives the bits of the
    /// form that evaluates them all ([`HybridLqr::command_all_terms`]) in every field the cost
    /// and the outputs read: all of them at an impulse, all but the impulse cost (then 0)
    /// without one, for errors over several decades, at times across the window and at every
    /// impulse time, with the block-diagonal (diagonal path) and a full weight Q_ct.
    #[test]
    fn skipped_cost_terms_give_the_all_terms_bits() {
        let bits = |c: &Command| {
            let mut v: Vec<u64> = c
                .e_minus
                .iter()
                .chain(&c.rho_ref)
                .chain(&c.rho_dot_ref)
                .chain(&c.dv)
                .map(|x| x.to_bits())
                .collect();
            v.extend([c.q_m, c.state_cost[0], c.state_cost[1], c.input_cost].map(f64::to_bits));
            v
        };
        let mut full = paper2(0.3, 0.0);
        full.weights.q_ct[(0, 4)] = 3.0;
        full.weights.q_ct[(4, 0)] = 3.0;
        full.forms = CostForms::new(&full.weights);
        for lqr in [paper2(0.3, 0.0), full] {
            let (r, v) = lqr.nominal.state(0.0);
            let mut times: Vec<f64> = (0..400).map(|k| lqr.start + k as f64 * 37.1).collect();
            times.extend(&lqr.impulses);
            for (k, &t) in times.iter().enumerate() {
                let s = 10f64.powi(k as i32 % 7 - 3);
                let m = Measurement {
                    rho: Vector3::new(900.0, -1200.0, 400.0) * s,
                    rho_dot: Vector3::new(0.4, -0.9, 1.1) * s,
                    r_c: r * (1.0 + 1e-4 * (k as f64).sin()),
                    v_c: v,
                    r_d: Vector3::zeros(),
                    v_d: Vector3::zeros(),
                };
                for impulse in [None, Some(t)] {
                    let (a, b) = (lqr.command(t, &m, impulse), lqr.command_all_terms(t, &m, impulse));
                    assert_eq!(bits(&a), bits(&b), "t = {t}, impulse {impulse:?}");
                    let want = if impulse.is_some() { b.impulse_cost } else { 0.0 };
                    assert_eq!(a.impulse_cost.to_bits(), want.to_bits());
                }
            }
        }
    }

    /// The re-normalization by the norm equals cos and sin of atan2 to a few units in the last
    /// place, over magnitudes from 1e-3 to 1e3 and every quadrant (including the axes); zeros keep
    /// the angle route's (cos 0, sin 0).
    #[test]
    fn normalization_equals_the_angle_route() {
        let mut worst = 0.0f64;
        for k in 0..20_000 {
            let phi = k as f64 * 0.000_314_159_265_358_979_3 * 1.000_01 - 3.2;
            let r = 10f64.powf(((k * 7919) % 6001) as f64 / 1000.0 - 3.0);
            let (c, s) = (r * phi.cos(), r * phi.sin());
            let theta = s.atan2(c);
            let (uc, us) = unit(c, s);
            worst = worst.max((uc - theta.cos()).abs()).max((us - theta.sin()).abs());
        }
        for (c, s) in [(1.0, 0.0), (0.0, 1.0), (-2.0, 0.0), (0.0, -3.0)] {
            let theta = f64::atan2(s, c);
            let (uc, us) = unit(c, s);
            worst = worst.max((uc - theta.cos()).abs()).max((us - theta.sin()).abs());
        }
        println!("largest difference {worst:.3e}");
        assert!(worst <= 4.0 * f64::EPSILON, "{worst:e}");
        assert_eq!(unit(0.0, 0.0), (1.0, 0.0));
    }
}
