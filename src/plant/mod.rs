//! The formation plant: chief and deputy in ECI under two-body gravity, J2 and the Lorentz
//! force on the charged deputy, with impulsive Δv events (paper 2, Sec. 2 and 4.1).

pub mod dynamics;
pub mod integrator;

use crate::astro::hill_frame::HillFrame;
use crate::astro::kepler::{self, Elements};
use dynamics::{Forces, State, join, split};
use integrator::{AdaptiveMemory, Integrator, OrientationMemo};
use nalgebra::Vector3;

/// What the plant receives at a communication point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantInputs {
    /// Specific charge q̂ = q/m of the deputy [C/kg], held over the step.
    pub q_m: f64,
    /// Commanded impulse Δv in the chief's Hill frame [m/s] (eq. 10b).
    pub dv_hill: Vector3<f64>,
    /// Impulse counter: the impulse is applied when this differs from the value at the last
    /// applied impulse (0 before the first), so the n-th commanded impulse carries count n.
    pub impulse_count: i64,
}

/// Actuator errors (for Monte Carlo dispersions): the factors between what is commanded and what
/// acts. Exactly 1 (the default) leaves every command as it is, bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuator {
    /// Applied Δv = `impulse_scale` × commanded Δv (a thruster magnitude error).
    pub impulse_scale: f64,
    /// Specific charge acting in the Lorentz force = `charge_scale` × commanded q̂ (a
    /// charge-control error).
    pub charge_scale: f64,
}

impl Default for Actuator {
    fn default() -> Self {
        Self { impulse_scale: 1.0, charge_scale: 1.0 }
    }
}

impl Actuator {
    /// The specific charge that acts for a commanded `q_m` [C/kg].
    pub fn charge(&self, q_m: f64) -> f64 {
        self.charge_scale * q_m
    }

    /// The Δv applied for a commanded `dv` [m/s].
    pub fn impulse(&self, dv: &Vector3<f64>) -> Vector3<f64> {
        self.impulse_scale * dv
    }
}

/// The propagated formation.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    /// Forces acting.
    pub forces: Forces,
    /// Integration method.
    pub integrator: Integrator,
    /// Current time [s].
    pub t: f64,
    /// Current state [r_c, v_c, ρ_G, ρ̇_G].
    pub x: State,
    /// Sum of the applied impulse magnitudes [m/s].
    pub dv_total: f64,
    /// Number of impulses applied.
    pub impulses_applied: i64,
    /// Value of the impulse counter input when the last impulse was applied.
    pub last_impulse_count: i64,
    /// Step-size memory of the adaptive integrator.
    pub memory: AdaptiveMemory,
    /// Actuator errors between the commanded inputs and what acts.
    pub actuator: Actuator,
    /// The field orientation at the end of the last RK4 step: the next step's start and the
    /// outputs' field at the deputy take it when their time is that same value (a cache, equal
    /// in any comparison).
    orientation_memo: OrientationMemo,
}

impl Plant {
    /// Places the chief at its elements and the deputy at the Hill relative state (ρ_H, ρ̇_H),
    /// through the inverse of eq. 5 (paper 2, Sec. 4.1).
    pub fn new(
        forces: Forces,
        integrator: Integrator,
        t0: f64,
        chief: &Elements,
        rho_h: &Vector3<f64>,
        rho_dot_h: &Vector3<f64>,
    ) -> Self {
        let (r_c, v_c) = kepler::elements_to_state(forces.gravity.mu, chief);
        Self::from_chief_state(forces, integrator, t0, (&r_c, &v_c), rho_h, rho_dot_h)
    }

    /// As [`Plant::new`], from the chief's ECI state.
    pub fn from_chief_state(
        forces: Forces,
        integrator: Integrator,
        t0: f64,
        (r_c, v_c): (&Vector3<f64>, &Vector3<f64>),
        rho_h: &Vector3<f64>,
        rho_dot_h: &Vector3<f64>,
    ) -> Self {
        let (r_c, v_c) = (*r_c, *v_c);
        let frame = HillFrame::new(&r_c, &v_c, &forces.perturbation(&r_c));
        let (rho, rho_dot) = frame.to_eci(rho_h, rho_dot_h);
        Self {
            forces,
            integrator,
            t: t0,
            x: join(&r_c, &v_c, &rho, &rho_dot),
            dv_total: 0.0,
            impulses_applied: 0,
            last_impulse_count: 0,
            memory: AdaptiveMemory::default(),
            actuator: Actuator::default(),
            orientation_memo: OrientationMemo::default(),
        }
    }

    /// Chief ECI position and velocity.
    pub fn chief(&self) -> (Vector3<f64>, Vector3<f64>) {
        let (r, v, _, _) = split(&self.x);
        (r, v)
    }

    /// Deputy ECI position and velocity.
    pub fn deputy(&self) -> (Vector3<f64>, Vector3<f64>) {
        let (r, v, rho, rho_dot) = split(&self.x);
        (r + rho, v + rho_dot)
    }

    /// The chief's Hill frame now (Ċ_HG includes the chief's J2 perturbation, eq. 4b).
    pub fn hill_frame(&self) -> HillFrame {
        let (r_c, v_c) = self.chief();
        HillFrame::new(&r_c, &v_c, &self.forces.perturbation(&r_c))
    }

    /// Relative state in the Hill frame (eq. 5).
    pub fn hill_state(&self) -> (Vector3<f64>, Vector3<f64>) {
        let (_, _, rho, rho_dot) = split(&self.x);
        self.hill_frame().to_hill(&rho, &rho_dot)
    }

    /// Field at the deputy [T], ECI (kept for the first RK4 stage of a step from here).
    pub fn field_at_deputy(&mut self) -> Vector3<f64> {
        let r_d = self.deputy().0;
        self.orientation_memo.field_at(&self.forces.field, self.t, &r_d)
    }

    /// Applies an impulse Δv given in the Hill frame: ρ̇_H jumps by Δv (eq. 10b), i.e. the
    /// deputy's ECI velocity by C_GH Δv.
    pub fn apply_impulse(&mut self, dv_hill: &Vector3<f64>) {
        let dv = self.hill_frame().vector_to_eci(dv_hill);
        for k in 0..3 {
            self.x[9 + k] += dv[k];
        }
        self.dv_total += dv_hill.norm();
        self.impulses_applied += 1;
    }

    /// The impulse rule: applies the commanded Δv, scaled by the actuator's `impulse_scale`, if
    /// `impulse_count` changed since the last one applied (so a held or repeated input is
    /// applied once). True when it was applied.
    pub fn apply_commanded_impulse(&mut self, inputs: &PlantInputs) -> bool {
        if inputs.impulse_count == self.last_impulse_count {
            return false;
        }
        self.apply_impulse(&self.actuator.impulse(&inputs.dv_hill));
        self.last_impulse_count = inputs.impulse_count;
        true
    }

    /// One communication step [t, t + h]: first the commanded impulse (impulse rule), then the
    /// integration with the acting specific charge (the actuator's scale × q̂) held constant.
    pub fn step(&mut self, inputs: &PlantInputs, h: f64) -> Result<(), String> {
        self.apply_commanded_impulse(inputs);
        self.x = integrator::advance_with(
            &self.forces,
            &self.integrator,
            &mut self.memory,
            &mut self.orientation_memo,
            self.actuator.charge(inputs.q_m),
            self.t,
            &self.x,
            h,
        )?;
        if !self.x.as_slice().iter().fold(true, |all, v| all & v.is_finite()) {
            return Err(format!("state became non-finite at t = {} s", self.t));
        }
        self.t += h;
        Ok(())
    }
}
