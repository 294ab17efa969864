//! Paper 1, Sec. IV: Kalman decomposition of the Lorentz-augmented mean-element system with the
//! controllability Gramian's eigenvectors (T = [T_c T_u], T⁻¹ = Tᵀ), and Psiaki's asymptotic LQR
//! on the controllable part (eq. 18–21), with its closed-loop Floquet multipliers (eq. 24).

use super::care;
use super::mean_element_model::MeanElementModel;
use crate::analysis::gramian;
use nalgebra::{Complex, DMatrix, Matrix6, SMatrix, SVector, Vector6};

/// The controllable part has five states.
pub type Vector5 = SVector<f64, 5>;
/// 5×5 matrix.
pub type Matrix5 = SMatrix<f64, 5, 5>;

/// How the error state is scaled before the Gramian is formed (its eigenvectors depend on units).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scaling {
    /// SI: δa in metres, angles in radians.
    Si,
    /// δa divided by the reference a (all six components dimensionless or radians).
    RelativeA,
}

impl Scaling {
    /// The diagonal D of x_s = D x.
    pub fn diagonal(&self, a: f64) -> Vector6<f64> {
        match self {
            Scaling::Si => Vector6::repeat(1.0),
            Scaling::RelativeA => Vector6::new(1.0 / a, 1.0, 1.0, 1.0, 1.0, 1.0),
        }
    }
}

/// A designed asymptotic LQR (paper 1, eq. 19–21).
pub struct AsymptoticLqr {
    /// The linear model.
    pub model: MeanElementModel,
    /// x_s = D x.
    pub d: Vector6<f64>,
    /// Gramian interval [s].
    pub span: f64,
    /// Gramian eigenvalues, ascending (index 0 is ν0's).
    pub eigenvalues: Vector6<f64>,
    /// T = [T_c T_u]: columns 0..5 the controllable eigenvectors (largest first), column 5 ν0.
    pub t: Matrix6<f64>,
    /// Â = Tᵀ Ã_s T.
    pub a_hat: Matrix6<f64>,
    /// Input weight R.
    pub r: f64,
    /// G = B̂_ss B̂_ssᵀ (eq. 21, R⁻¹ included).
    pub g: Matrix5,
    /// Asymptotic Riccati solution P_ss (eq. 20).
    pub p_ss: Matrix5,
}

impl AsymptoticLqr {
    /// Designs the controller: Gramian over [0, span] (eq. 16), T from its eigenvectors, B̂_ss from
    /// the average over the same interval (eq. 21), P_ss from eq. 20 with Q = q·1, step h [s].
    pub fn design(
        model: MeanElementModel,
        scaling: Scaling,
        span: f64,
        q: f64,
        r: f64,
        h: f64,
    ) -> Result<Self, String> {
        let d = scaling.diagonal(model.z0[0]);
        let dm = Matrix6::from_diagonal(&d);
        let dinv = Matrix6::from_diagonal(&d.map(|x| 1.0 / x));
        let a_s = dm * model.a_tilde() * dinv;
        let w = gramian::controllability_gramian(&a_s, |t| dm * model.b_tilde(t), 0.0, span, h);
        let (eigenvalues, vecs) = gramian::sorted_eigen(&w);
        let mut t = Matrix6::zeros();
        for k in 0..5 {
            t.set_column(k, &vecs.column(5 - k));
        }
        t.set_column(5, &vecs.column(0));
        let a_hat = t.transpose() * a_s * t;
        // Eq. 21: B̂_ss B̂_ssᵀ = (1/Δt) ∫ B̂_c R⁻¹ B̂_cᵀ dτ (trapezoid rule).
        let n = (span / h).ceil().max(1.0) as usize;
        let dt = span / n as f64;
        let mut g = Matrix5::zeros();
        for k in 0..=n {
            let bc = Self::b_c(&t, &(dm * model.b_tilde(k as f64 * dt)));
            let wgt = if k == 0 || k == n { 0.5 } else { 1.0 };
            g += bc * bc.transpose() * (wgt * dt / (span * r));
        }
        let a_c: Matrix5 = a_hat.fixed_view::<5, 5>(0, 0).into_owned();
        let to_d = |m: &Matrix5| DMatrix::from_column_slice(5, 5, m.as_slice());
        let p = care::solve_care(&to_d(&a_c), &to_d(&g), &(DMatrix::identity(5, 5) * q))?;
        let p_ss = Matrix5::from_column_slice(p.as_slice());
        Ok(Self { model, d, span, eigenvalues, t, a_hat, r, g, p_ss })
    }

    fn b_c(t: &Matrix6<f64>, b_s: &Vector6<f64>) -> Vector5 {
        (t.transpose() * b_s).fixed_rows::<5>(0).into_owned()
    }

    /// B̂(t) = Tᵀ D B̃(t): the transformed input; its last entry (ν0's) should be nearly zero.
    pub fn b_hat(&self, t: f64) -> Vector6<f64> {
        self.t.transpose() * Matrix6::from_diagonal(&self.d) * self.model.b_tilde(t)
    }

    /// ν0, the uncontrollable direction, in the scaled coordinates.
    pub fn nu0(&self) -> Vector6<f64> {
        self.t.column(5).into_owned()
    }

    /// u = −R⁻¹ B̂_cᵀ(t) P_ss x̂_c (eq. 19) for the mean-element error x (SI).
    pub fn charge(&self, t: f64, x: &Vector6<f64>) -> f64 {
        let xh = self.t.transpose() * x.component_mul(&self.d);
        let bc: Vector5 = self.b_hat(t).fixed_rows::<5>(0).into_owned();
        -(bc.transpose() * self.p_ss * xh.fixed_rows::<5>(0))[0] / self.r
    }

    /// Monodromy matrix of the closed loop in x̂ over [0, period] (eq. 24), RK4 with step at most
    /// h and at most 1/‖A_cl‖ (sampled over the period), so the fast closed-loop modes stay inside
    /// RK4's stability region.
    pub fn monodromy(&self, period: f64, h: f64) -> Result<Matrix6<f64>, String> {
        let mut gain = SMatrix::<f64, 5, 6>::zeros();
        gain.fixed_view_mut::<5, 5>(0, 0).copy_from(&self.p_ss);
        let a_cl = |t: f64| {
            let b = self.b_hat(t);
            let bc: Vector5 = b.fixed_rows::<5>(0).into_owned();
            self.a_hat - b * (bc.transpose() * gain) / self.r
        };
        let samples = (period / h).ceil() as usize;
        let peak = (0..=samples).map(|k| a_cl(k as f64 * period / samples as f64).norm()).fold(0.0, f64::max);
        let step = h.min(1.0 / peak.max(1e-300));
        let n = (period / step).ceil() as usize;
        if n > 50_000_000 {
            return Err(format!("closed loop too stiff for the monodromy (peak rate {peak:e} 1/s)"));
        }
        let dt = period / n as f64;
        let mut phi = Matrix6::identity();
        for k in 0..n {
            let t = k as f64 * dt;
            let (a0, am, a1) = (a_cl(t), a_cl(t + 0.5 * dt), a_cl(t + dt));
            let k1 = a0 * phi;
            let k2 = am * (phi + k1 * (0.5 * dt));
            let k3 = am * (phi + k2 * (0.5 * dt));
            let k4 = a1 * (phi + k3 * dt);
            phi += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        }
        if phi.iter().all(|v| v.is_finite()) { Ok(phi) } else { Err("monodromy matrix is not finite".into()) }
    }

    /// Floquet multipliers of the closed loop over one period, sorted by magnitude.
    pub fn floquet_multipliers(&self, period: f64, h: f64) -> Result<Vec<Complex<f64>>, String> {
        let phi = self.monodromy(period, h)?;
        let mut m = gramian::eigenvalues(&DMatrix::from_column_slice(6, 6, phi.as_slice()))?;
        m.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
        Ok(m)
    }
}

/// The mean-element error and the reference position from measured ECI states (paper 1, eq. 7):
/// x = (z̄_d − z̄_c) − δz̄_r, with both mean element sets from the same Brouwer map.
pub struct MeanElementTracker {
    /// Gravity constants of the osculating ↔ mean map.
    pub gravity: crate::astro::constants::GravityParams,
    /// Reference differential mean elements δz̄_r.
    pub dz_r: Vector6<f64>,
}

/// Paper 1 eq. 22–23 (the continuous/impulsive law of its Ref. 13): the full mean-element state,
/// a hybrid Riccati solution with the Lorentz input B̃(t) and impulses through Gauss's
/// equations, B_k = B(z̄_r(t_k)) (eq. 5); Q_k = 0 and S = 0 (the paper states neither).
pub struct MeanElementHybrid {
    /// The linear model.
    pub model: MeanElementModel,
    /// x_s = D x.
    pub d: Vector6<f64>,
    /// Continuous input weight R.
    pub r: f64,
    /// Impulse input weight R_k (R_k = r_k·1).
    pub r_k: f64,
    /// Start of the design window [s].
    pub start: f64,
    /// Impulse times, sorted, in [start, t_f).
    pub impulses: Vec<f64>,
    /// Horizon end [s].
    pub t_f: f64,
    /// Stored P(t − start) in the scaled coordinates.
    pub riccati: super::riccati::HybridRiccati,
}

impl MeanElementHybrid {
    /// Designs the law over `window`: Q = q·1 on the scaled state, R = r, R_k = r_k·1.
    pub fn design(
        model: MeanElementModel,
        scaling: Scaling,
        [q, r, r_k]: [f64; 3],
        window: super::hybrid_lqr::Window,
        grid: super::hybrid_lqr::RiccatiGrid,
    ) -> Self {
        let start = window.start;
        let d = scaling.diagonal(model.z0[0]);
        let dm = Matrix6::from_diagonal(&d);
        let dinv = Matrix6::from_diagonal(&d.map(|x| 1.0 / x));
        let b = |tau: f64| dm * model.b_tilde(start + tau);
        let cont = super::riccati::ContinuousProblem {
            a: dm * model.a_tilde() * dinv,
            b: &b,
            q: Matrix6::identity() * q,
            r,
        };
        let imp = |tau: f64| Self::impulse_problem_of(&model, &d, r_k, start + tau);
        let riccati = super::riccati::HybridRiccati::solve(
            grid.method,
            &cont,
            &imp,
            &Matrix6::zeros(),
            &window.relative_impulses(),
            window.end - start,
            grid.step,
            grid.store_every,
        );
        Self { model, d, r, r_k, start, impulses: window.impulses, t_f: window.end, riccati }
    }

    /// The impulse problem at t_k: x_s⁺ = x_s⁻ + D B(z̄_r(t_k)) ν, Q_k = 0, R_k = r_k·1.
    fn impulse_problem_of(
        model: &MeanElementModel,
        d: &Vector6<f64>,
        r_k: f64,
        t: f64,
    ) -> super::riccati::ImpulseProblem {
        let b = Matrix6::from_diagonal(d)
            * super::mean_element_model::gauss(model.gravity.mu, &model.reference(t));
        super::riccati::ImpulseProblem { b, q: Matrix6::zeros(), r: nalgebra::Matrix3::identity() * r_k }
    }

    fn impulse_problem(&self, t: f64) -> super::riccati::ImpulseProblem {
        Self::impulse_problem_of(&self.model, &self.d, self.r_k, t)
    }

    /// u = −R⁻¹ B̃ᵀ(t) P(t) x (eq. 22), with P(t⁺) at an impulse time.
    pub fn charge(&self, t: f64, x: &Vector6<f64>) -> f64 {
        let b = Matrix6::from_diagonal(&self.d) * self.model.b_tilde(t);
        -(b.transpose()
            * self.riccati.p(t - self.start, super::riccati::Side::After)
            * x.component_mul(&self.d))[0]
            / self.r
    }

    /// ν_k = −R_k⁻¹ B_kᵀ [P(t_k⁻) − Q_k] x(t_k⁻) (eq. 23) in LVLH [m/s], and x(t_k⁺).
    pub fn impulse(&self, t_k: f64, x_minus: &Vector6<f64>) -> (nalgebra::Vector3<f64>, Vector6<f64>) {
        let imp = self.impulse_problem(t_k);
        let p_plus = self.riccati.p(t_k - self.start, super::riccati::Side::After);
        let nu = imp.impulse(&p_plus, &x_minus.component_mul(&self.d));
        let b = super::mean_element_model::gauss(self.model.gravity.mu, &self.model.reference(t_k));
        (nu, x_minus + b * nu)
    }

    /// Scaled state cost density x_sᵀ x_s (times q gives xᵀQx).
    pub fn scaled_norm2(&self, x: &Vector6<f64>) -> f64 {
        x.component_mul(&self.d).norm_squared()
    }
}

/// Wraps an angle difference into (−π, π].
fn wrap_pi(x: f64) -> f64 {
    let y = (x + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if y == -std::f64::consts::PI { std::f64::consts::PI } else { y }
}

impl MeanElementTracker {
    /// x = (z̄_d − z̄_c) − δz̄_r with the angle differences wrapped.
    pub fn error(
        &self,
        (r_c, v_c): (&nalgebra::Vector3<f64>, &nalgebra::Vector3<f64>),
        (r_d, v_d): (&nalgebra::Vector3<f64>, &nalgebra::Vector3<f64>),
    ) -> Vector6<f64> {
        use crate::astro::mean_elements::mean_from_state;
        let mut x =
            mean_from_state(r_d, v_d, &self.gravity) - mean_from_state(r_c, v_c, &self.gravity) - self.dz_r;
        for k in [2, 5] {
            x[k] = wrap_pi(x[k]);
        }
        x
    }

    /// Reference relative state in the chief's Hill frame: the deputy on z̄_c + δz̄_r against the
    /// chief on z̄_c, both through the same mean → osculating map, so its error cancels.
    pub fn reference_hill(
        &self,
        r_c: &nalgebra::Vector3<f64>,
        v_c: &nalgebra::Vector3<f64>,
    ) -> (nalgebra::Vector3<f64>, nalgebra::Vector3<f64>) {
        use crate::astro::mean_elements::{mean_from_state, state_from_mean};
        let zc = mean_from_state(r_c, v_c, &self.gravity);
        let (rc, vc) = state_from_mean(&zc, &self.gravity);
        let (rd, vd) = state_from_mean(&(zc + self.dz_r), &self.gravity);
        let fp = crate::astro::gravity::j2_perturbation(&self.gravity, r_c);
        crate::astro::hill_frame::HillFrame::new(r_c, v_c, &fp).to_hill(&(rd - rc), &(vd - vc))
    }
}

impl AsymptoticLqr {
    /// The controllable coordinates x̂_c = T_cᵀ D x.
    pub fn x_hat_c(&self, x: &Vector6<f64>) -> Vector5 {
        (self.t.transpose() * x.component_mul(&self.d)).fixed_rows::<5>(0).into_owned()
    }
}
