//! Paper 1's laws on the mean-element error (eq. 7): Psiaki's asymptotic LQR on the controllable
//! part (eq. 19–21), Lorentz only; or, with impulses, the continuous/impulsive law of eq. 22–23.

use super::asymptotic_lqr::{AsymptoticLqr, MeanElementHybrid, MeanElementTracker, Scaling};
use super::hybrid_lqr::{HybridLqr, RiccatiGrid, Window};
use super::law::{Command, ControlLaw, Measurement};
use super::mean_element_model::{MeanElementModel, synodic_orbits};
use crate::astro::constants::GravityParams;
use crate::astro::kepler::InitialElements;
use crate::astro::magnetic_field::DipoleParams;
use nalgebra::{Vector3, Vector6};

/// Paper 1's design parameters (its Table 1 and Sec. V).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanElementDesign {
    /// Reference differential mean elements δz̄_r = [δa, δi, δΩ, δq1, δq2, δλ].
    pub dz_r: Vector6<f64>,
    /// State weight Q = q·1 on the (scaled) state.
    pub q: f64,
    /// Charge weight R.
    pub r: f64,
    /// State scaling of the Gramian and the weights.
    pub scaling: Scaling,
    /// Gramian and averaging interval in orbits (None: the synodic period).
    pub gramian_orbits: Option<f64>,
    /// Impulse weight R_k = r_k·1 (eq. 23; used with impulses).
    pub r_k: f64,
}

impl MeanElementDesign {
    /// The linear model about z̄_r = the chief's mean elements + δz̄_r.
    pub fn model(
        &self,
        chief: &InitialElements,
        gravity: GravityParams,
        field: DipoleParams,
    ) -> MeanElementModel {
        MeanElementModel::new(gravity, field, chief.nonsingular() + self.dz_r)
    }

    /// The Gramian interval in orbits: the given one or the synodic period.
    pub fn gramian_span_orbits(&self, period: f64, omega_e: f64) -> f64 {
        self.gramian_orbits.unwrap_or_else(|| synodic_orbits(period, omega_e, 0.05) as f64)
    }

    /// Designs the law: the hybrid law of eq. 22–23 over `window` when it has impulses to plan,
    /// else the asymptotic LQR (which needs no horizon).
    pub fn design(
        &self,
        model: MeanElementModel,
        window: Option<Window>,
        grid: RiccatiGrid,
    ) -> Result<MeanElementLaw, String> {
        let tracker = MeanElementTracker { gravity: model.gravity, dz_r: self.dz_r };
        let kind = match window {
            Some(w) => MeanKind::Hybrid(MeanElementHybrid::design(
                model,
                self.scaling,
                [self.q, self.r, self.r_k],
                w,
                grid,
            )),
            None => {
                let span =
                    self.gramian_span_orbits(model.period(), model.field.params.omega_e) * model.period();
                MeanKind::Asymptotic(AsymptoticLqr::design(model, self.scaling, span, self.q, self.r, 10.0)?)
            }
        };
        Ok(MeanElementLaw { tracker, q: self.q, kind })
    }
}

/// A designed paper 1 law: the error and reference from the measured states, and the feedback.
pub struct MeanElementLaw {
    /// Mean-element error and reference position.
    pub tracker: MeanElementTracker,
    /// State weight q of Q = q·1 (for the cost).
    pub q: f64,
    /// The feedback.
    pub kind: MeanKind,
}

/// The two paper 1 feedbacks.
#[allow(clippy::large_enum_variant)] // held once per instance, boxed as a `dyn ControlLaw`
pub enum MeanKind {
    /// Asymptotic LQR on the controllable subspace (eq. 19–21), Lorentz only.
    Asymptotic(AsymptoticLqr),
    /// Continuous/impulsive law on the full state (eq. 22–23).
    Hybrid(MeanElementHybrid),
}

impl ControlLaw for MeanElementLaw {
    /// Eq. 7 from both measured ECI states, then eq. 19 or eq. 23 and 22.
    fn command(&self, t: f64, m: &Measurement, impulse: Option<f64>) -> Command {
        let x = self.tracker.error((&m.r_c, &m.v_c), (&m.r_d, &m.v_d));
        let (rho_ref, rho_dot_ref) = self.tracker.reference_hill(&m.r_c, &m.v_c);
        let base = Command {
            e_minus: HybridLqr::error(m, &(rho_ref, rho_dot_ref)),
            x,
            rho_ref,
            rho_dot_ref,
            ..Default::default()
        };
        let q = self.q;
        match &self.kind {
            MeanKind::Asymptotic(lqr) => {
                let q_m = lqr.charge(t, &x);
                let state = q * lqr.x_hat_c(&x).norm_squared();
                Command { q_m, state_cost: [state, state], input_cost: lqr.r * q_m * q_m, ..base }
            }
            MeanKind::Hybrid(h) => {
                let (dv, x_plus) = impulse.map_or((Vector3::zeros(), x), |t_k| h.impulse(t_k, &x));
                let q_m = h.charge(t, &x_plus);
                Command {
                    q_m,
                    dv,
                    state_cost: [q * h.scaled_norm2(&x), q * h.scaled_norm2(&x_plus)],
                    input_cost: h.r * q_m * q_m,
                    impulse_cost: h.r_k * dv.norm_squared(),
                    ..base
                }
            }
        }
    }

    fn is_finite(&self) -> bool {
        match &self.kind {
            MeanKind::Asymptotic(a) => a.p_ss.iter().chain(a.g.iter()).all(|x| x.is_finite()),
            MeanKind::Hybrid(h) => h.riccati.is_finite(),
        }
    }

    fn memory_bytes(&self) -> usize {
        match &self.kind {
            MeanKind::Asymptotic(_) => std::mem::size_of::<AsymptoticLqr>(),
            MeanKind::Hybrid(h) => h.riccati.memory_bytes() + h.impulses.len() * 8,
        }
    }
}
