//! Integrators that advance the formation across one communication step [t, t + H].
//!
//! - Fixed-step classical RK4 (paper 2, Sec. 4.1, h = 0.1 s): H is cut into ⌈H/h⌉ equal substeps,
//!   so the step lands exactly on the communication point whatever H is.
//! - Adaptive DOP853 (Hairer's Dormand–Prince 8(5,3), from the `ode_solvers` crate): an
//!   eighth-order embedded pair with error control, the standard choice for smooth orbital
//!   motion at tight tolerances; it clips its last step to land exactly on t + H.
//!   `ode_solvers` 0.6.2 evaluates its 12th stage at t instead of t + h (its c12 is 0, Hairer's
//!   is 1), which is wrong for time-dependent right-hand sides such as the rotating field; we
//!   therefore integrate the autonomous system [x; t] with ṫ = 1, for which the stage times
//!   are never used.

use super::dynamics::{Forces, State};
use nalgebra::SVector;
use ode_solvers::dop_shared::{OutputType, System};
use ode_solvers::dop853::Dop853;

/// Integration method and its settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Fixed-step RK4 with maximum step h [s].
    Rk4 { step: f64 },
    /// Adaptive DOP853 with relative and absolute tolerances (absolute in m and m/s).
    Dop853 { rel_tol: f64, abs_tol: f64 },
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::Rk4 { step: 0.1 }
    }
}

/// One classical RK4 step of length h.
pub fn rk4_step(forces: &Forces, q_m: f64, t: f64, x: &State, h: f64) -> State {
    let mid = forces.field.orientation(t + 0.5 * h);
    let k1 = forces.derivative(t, q_m, x);
    let (k2, k3) = if forces.reuse_midpoint_field {
        let (k2, b) = forces.derivative_in_field(&mid, q_m, &(x + k1 * (0.5 * h)), None);
        (k2, forces.derivative_in_field(&mid, q_m, &(x + k2 * (0.5 * h)), Some(b)).0)
    } else {
        let k2 = forces.derivative_at(&mid, q_m, &(x + k1 * (0.5 * h)));
        (k2, forces.derivative_at(&mid, q_m, &(x + k2 * (0.5 * h))))
    };
    let k4 = forces.derivative(t + h, q_m, &(x + k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// Number of equal RK4 substeps used for a communication step H with maximum step h.
pub fn rk4_substeps(big_h: f64, h: f64) -> usize {
    // The 1e-9 slack makes H = k·h (up to rounding) take exactly k substeps.
    ((big_h / h) * (1.0 - 1e-9)).ceil().max(1.0) as usize
}

/// The state with time appended, so the system integrated by DOP853 is autonomous.
type Augmented = SVector<f64, 13>;

struct Rhs<'a> {
    forces: &'a Forces,
    q_m: f64,
}

impl System<f64, Augmented> for Rhs<'_> {
    fn system(&self, _t: f64, y: &Augmented, dy: &mut Augmented) {
        let x: State = y.fixed_rows::<12>(0).into_owned();
        dy.fixed_rows_mut::<12>(0).copy_from(&self.forces.derivative(y[12], self.q_m, &x));
        dy[12] = 1.0;
    }
}

/// Adaptive state carried between communication steps (the last accepted step size).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AdaptiveMemory {
    /// Last full accepted step [s]; 0 lets the solver pick its own initial step.
    pub last_step: f64,
}

/// Advances x from t to t + big_h with the chosen integrator; q̂ is held over the step.
pub fn advance(
    forces: &Forces,
    integrator: &Integrator,
    memory: &mut AdaptiveMemory,
    q_m: f64,
    t: f64,
    x: &State,
    big_h: f64,
) -> Result<State, String> {
    match *integrator {
        Integrator::Rk4 { step } => {
            let n = rk4_substeps(big_h, step);
            let h = big_h / n as f64;
            let mut y = *x;
            for k in 0..n {
                y = rk4_step(forces, q_m, t + k as f64 * h, &y, h);
            }
            Ok(y)
        }
        Integrator::Dop853 { rel_tol, abs_tol } => {
            let h0 = memory.last_step.min(big_h);
            let mut solver = Dop853::from_param(
                Rhs { forces, q_m },
                t,
                t + big_h,
                0.0,
                x.push(t),
                rel_tol,
                abs_tol,
                0.9,
                0.0,
                0.333,
                6.0,
                big_h,
                h0,
                1_000_000,
                1000,
                OutputType::Sparse,
            );
            solver.integrate().map_err(|e| format!("DOP853 failed: {e}"))?;
            let ts = solver.x_out();
            if ts.len() >= 3 {
                // The last step is clipped to land on t + H; remember the one before it.
                memory.last_step = ts[ts.len() - 2] - ts[ts.len() - 3];
            }
            let y = solver.y_out().last().ok_or_else(|| "DOP853 returned no state".to_string())?;
            Ok(y.fixed_rows::<12>(0).into_owned())
        }
    }
}
