//! The Cartesian hybrid LQR of paper 2 (Sec. 3.3): tracking error (eq. 17), continuous charge
//! law (eq. 20a) and impulse law (eq. 20b) over the stored hybrid Riccati solution (eq. 19).

use super::linear_model::{CartesianModel, KeplerOrbit, b_ds};
use super::reference;
use super::riccati::{ContinuousProblem, HybridRiccati, ImpulseProblem, RiccatiMethod, Side};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// How eq. 16 obtains the chief's l and e.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Eq16Reading {
    /// l and e of the osculating orbit of the measured chief state.
    Osculating,
    /// l and e of the chief's nominal (initial) elements; r_c, v_c, h_c still measured.
    Nominal,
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

/// Measured chief state and relative state in the Hill frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurement {
    /// ρ_H [m].
    pub rho: Vector3<f64>,
    /// ρ̇_H [m/s].
    pub rho_dot: Vector3<f64>,
    /// Chief ECI position [m].
    pub r_c: Vector3<f64>,
    /// Chief ECI velocity [m/s].
    pub v_c: Vector3<f64>,
}

/// A designed hybrid LQR: model, weights, impulse times and the Riccati solution.
pub struct HybridLqr {
    /// Linear model (its orbit has e = 0 for the circular reference).
    pub model: CartesianModel,
    /// The chief's nominal orbit (for eq. 16, nominal reading).
    pub nominal: KeplerOrbit,
    /// Reference trajectory.
    pub reference: Reference,
    /// Weights.
    pub weights: Weights,
    /// Impulse times t_k, sorted, in [0, t_f).
    pub impulses: Vec<f64>,
    /// Horizon t_f [s].
    pub t_f: f64,
    /// Stored P(t).
    pub riccati: HybridRiccati,
}

/// Integration and storage grid of the Riccati pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RiccatiGrid {
    /// Integration step [s].
    pub step: f64,
    /// P is stored every this many steps.
    pub store_every: usize,
    /// Integrator of eq. 19a (default RK4; Radau IIA for stiff weights).
    pub method: RiccatiMethod,
}

/// Impulse times t_k = t_first + k T/N in [0, t_f) (paper 2, Sec. 4.2 and 4.4).
pub fn impulse_times(per_orbit: usize, first: f64, period: f64, t_f: f64) -> Vec<f64> {
    if per_orbit == 0 {
        return vec![];
    }
    let dt = period / per_orbit as f64;
    (0..).map(|k| first + k as f64 * dt).take_while(|&t| t < t_f - 1e-9).collect()
}

impl HybridLqr {
    /// Designs the controller: solves the hybrid Riccati equation (eq. 19) on `grid`.
    pub fn design(
        model: CartesianModel,
        nominal: KeplerOrbit,
        reference: Reference,
        weights: Weights,
        impulses: Vec<f64>,
        t_f: f64,
        grid: RiccatiGrid,
    ) -> HybridLqr {
        let b = |t: f64| model.b_ct(t);
        let cont = ContinuousProblem { a: model.a_ct(), b: &b, q: weights.q_ct, r: weights.r_ct };
        let riccati = HybridRiccati::solve_with(
            grid.method,
            &cont,
            &|_| weights.impulse_problem(),
            &weights.s,
            &impulses,
            t_f,
            grid.step,
            grid.store_every,
        );
        HybridLqr { model, nominal, reference, weights, impulses, t_f, riccati }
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
                let orbit = &self.model.orbit;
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
                    Eq16Reading::Nominal => {
                        (self.nominal.el.a * (1.0 - self.nominal.el.e.powi(2)), self.nominal.el.e)
                    }
                };
                // Eq. 16a–b; the angle is re-normalized so cos²θ + sin²θ = 1 when l, e are nominal.
                let (c, s) = ((l - r) / (e * r), l * r_c.dot(v_c) / (e * h * r));
                let theta = s.atan2(c);
                reference::elliptic_pco(r_pco, e, theta.cos(), theta.sin(), h / (r * r))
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
        -(self.model.b_ct(t).transpose() * self.riccati.p(t, side) * e)[0] / self.weights.r_ct
    }

    /// Impulse ν_k at t_k from e(t_k⁻) (eq. 20b).
    pub fn impulse(&self, t_k: f64, e_minus: &Vector6<f64>) -> Vector3<f64> {
        self.weights.impulse_problem().impulse(&self.riccati.p(t_k, Side::After), e_minus)
    }

    /// The optimal cost-to-go ½ e₀ᵀ P(t₀⁻) e₀ from the state e₀ at t₀ (before any impulse at t₀).
    pub fn cost_to_go(&self, t: f64, e: &Vector6<f64>) -> f64 {
        0.5 * (e.transpose() * self.riccati.p(t, Side::Before) * e)[0]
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
