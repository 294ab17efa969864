//! The Cartesian hybrid LQR of paper 2 (Sec. 3.3): its parameters, the tracking error (eq. 17),
//! the continuous charge law (eq. 20a) and the impulse law (eq. 20b) over the stored hybrid
//! Riccati solution (eq. 19) of one design window.

use super::law::{Command, ControlLaw, Measurement, quad};
use super::linear_model::{CartesianModel, KeplerOrbit, b_ds};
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
}

impl HybridLqr {
    /// Designs the controller: solves the hybrid Riccati equation (eq. 19) over `window` on `grid`.
    pub fn design(
        model: CartesianModel,
        nominal: KeplerOrbit,
        reference: Reference,
        weights: Weights,
        window: Window,
        grid: RiccatiGrid,
    ) -> HybridLqr {
        let start = window.start;
        let b = |tau: f64| model.b_ct(start + tau);
        let cont = ContinuousProblem { a: model.a_ct(), b: &b, q: weights.q_ct, r: weights.r_ct };
        let riccati = HybridRiccati::solve(
            grid.method,
            &cont,
            &|_| weights.impulse_problem(),
            &weights.s,
            &window.relative_impulses(),
            window.end - start,
            grid.step,
            grid.store_every,
        );
        HybridLqr {
            model,
            nominal,
            reference,
            weights,
            start,
            impulses: window.impulses,
            t_f: window.end,
            riccati,
        }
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
                let (c, s) = if reading == Eq16Reading::Literal {
                    (c, s)
                } else {
                    // Re-normalized so that cos²θ + sin²θ = 1.
                    let theta = s.atan2(c);
                    (theta.cos(), theta.sin())
                };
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
    pub fn charge_on(&self, t: f64, e: &Vector6<f64>, side: Side) -> f64 {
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
}

impl ControlLaw for HybridLqr {
    /// Eq. 17, then eq. 20b for a due impulse and eq. 20a from the post-impulse error.
    fn command(&self, t: f64, m: &Measurement, impulse: Option<f64>) -> Command {
        let (rho_ref, rho_dot_ref) = self.reference_state(t, &m.r_c, &m.v_c);
        let e_minus = Self::error(m, &(rho_ref, rho_dot_ref));
        let dv = impulse.map_or_else(Vector3::zeros, |t_k| self.impulse(t_k, &e_minus));
        let mut e_plus = e_minus;
        for k in 0..3 {
            e_plus[3 + k] += dv[k];
        }
        let w = &self.weights;
        let q_m = self.charge(t, &e_plus);
        Command {
            e_minus,
            x: Vector6::zeros(),
            rho_ref,
            rho_dot_ref,
            q_m,
            dv,
            state_cost: [quad(&w.q_ct, &e_minus), quad(&w.q_ct, &e_plus)],
            input_cost: w.r_ct * q_m * q_m,
            impulse_cost: quad(&w.q_ds, &e_minus) + (dv.transpose() * w.r_ds * dv)[0],
            terminal: quad(&w.s, &e_minus),
        }
    }

    fn is_finite(&self) -> bool {
        self.riccati.is_finite()
    }

    fn memory_bytes(&self) -> usize {
        self.riccati.memory_bytes() + self.impulses.len() * 8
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
