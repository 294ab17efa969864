//! What a designed control law gives the controller, whichever formulation: the command at one
//! communication point from the measured states (paper 2 eq. 17, 20a–b; paper 1 eq. 7, 19, 22–23),
//! with the cost densities of the hybrid cost (paper 2 eq. 18) that the command implies.

use nalgebra::{Vector3, Vector6};

/// The measured states: the deputy relative to the chief in the chief's Hill frame, and both ECI
/// states (the deputy's is used by the mean-element laws only).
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
    /// Deputy ECI position [m].
    pub r_d: Vector3<f64>,
    /// Deputy ECI velocity [m/s].
    pub v_d: Vector3<f64>,
}

impl Measurement {
    /// The chief state (and the deputy's, when `deputy`) can be an orbit: r above 1 m, h > 0.
    /// A master may pass zeros before the first step.
    pub fn usable(&self, deputy: bool) -> bool {
        let orbit = |r: &Vector3<f64>, v: &Vector3<f64>| {
            let h = r.cross(v).norm();
            r.norm() > 1.0 && h > 0.0 && h.is_finite()
        };
        orbit(&self.r_c, &self.v_c) && (!deputy || orbit(&self.r_d, &self.v_d))
    }
}

/// One point's command, and the densities of eq. 18 it implies.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    /// Tracking error e(t⁻) = [ρ − ρ_ref; ρ̇ − ρ̇_ref] before any impulse here (eq. 17).
    pub e_minus: Vector6<f64>,
    /// Mean-element error x (paper 1 eq. 7); zero for the Cartesian law.
    pub x: Vector6<f64>,
    /// Reference relative position, Hill frame [m].
    pub rho_ref: Vector3<f64>,
    /// Reference relative velocity, Hill frame [m/s].
    pub rho_dot_ref: Vector3<f64>,
    /// Specific charge [C/kg] (eq. 20a or paper 1 eq. 19, 22), from the state after any impulse.
    pub q_m: f64,
    /// Impulse [m/s] in the Hill frame (eq. 20b or paper 1 eq. 23); zero without one.
    pub dv: Vector3<f64>,
    /// State cost density before and after any impulse here (eᵀQ_ct e, or x_sᵀ Q x_s).
    pub state_cost: [f64; 2],
    /// Input cost density R u².
    pub input_cost: f64,
    /// Impulse cost eᵀQ_ds e + νᵀR_ds ν of an impulse here.
    pub impulse_cost: f64,
    /// Terminal cost density eᵀ S e at this point.
    pub terminal: f64,
}

/// A designed law of either formulation.
pub trait ControlLaw: Send {
    /// The command at t from the measurement; `impulse` is t_k when an impulse fires here.
    fn command(&self, t: f64, m: &Measurement, impulse: Option<f64>) -> Command;
    /// Every stored gain is finite (a backward Riccati pass that diverged is not).
    fn is_finite(&self) -> bool;
    /// Bytes the design holds (the stored Riccati solution).
    fn memory_bytes(&self) -> usize;
}

/// xᵀ M x.
pub fn quad(m: &nalgebra::Matrix6<f64>, x: &Vector6<f64>) -> f64 {
    (x.transpose() * m * x)[0]
}
