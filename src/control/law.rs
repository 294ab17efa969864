//! What a designed control law gives the controller, whichever formulation: the command at one
//! communication point from the measured states (paper 2 eq. 17, 20a–b; paper 1 eq. 7, 19, 22–23),
//! with the cost densities of the hybrid cost (paper 2 eq. 18) that the command implies.

use nalgebra::{Matrix6, Vector3, Vector6};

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
    /// Impulse cost eᵀQ_ds e + νᵀR_ds ν of an impulse here (the Cartesian law leaves it 0 at a
    /// point without one, where it is never booked).
    pub impulse_cost: f64,
}

/// A designed law of either formulation.
pub trait ControlLaw: Send {
    /// The command at t from the measurement; `impulse` is t_k when an impulse fires here.
    fn command(&self, t: f64, m: &Measurement, impulse: Option<f64>) -> Command;
    /// [`ControlLaw::command`] written into `out` (the FMU's outputs at every point), where a law
    /// can fill it without a copy of the whole command.
    fn command_into(&self, t: f64, m: &Measurement, impulse: Option<f64>, out: &mut Command) {
        *out = self.command(t, m, impulse);
    }
    /// Eq. 18's terminal density eᵀ S e at the point of `c` (0 for a law without a terminal
    /// term): computed when the cost is read, not at every point.
    fn terminal_cost(&self, _c: &Command) -> f64 {
        0.0
    }
    /// Every stored gain is finite (a backward Riccati pass that diverged is not).
    fn is_finite(&self) -> bool;
    /// Bytes the design holds (the stored Riccati solution).
    fn memory_bytes(&self) -> usize;
}

/// xᵀ M x, as (xᵀ M) x with each sum taken in index order: the operations nalgebra's
/// `(x.transpose() * m * x)[0]` performs, so the same bits (checked in the tests), without its
/// generic product machinery.
pub fn quad(m: &Matrix6<f64>, x: &Vector6<f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..6 {
        let mut row = 0.0;
        for i in 0..6 {
            row += x[i] * m[(i, j)];
        }
        s += row * x[j];
    }
    s
}

/// A weight matrix of eq. 18 prepared for its quadratic forms xᵀ M x: when M is diagonal (the
/// block-diagonal weights of paper 2 Sec. 4.2), Σ (x_j M_jj) x_j, which is [`quad`] bit for bit
/// for a finite x (the off-diagonal products there are exact zeros added to the sums), in 6
/// products instead of 42; any other M, or a non-finite x, takes [`quad`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadForm {
    m: Matrix6<f64>,
    diagonal: Option<Vector6<f64>>,
}

impl QuadForm {
    /// Prepares M (diagonal when every off-diagonal entry is zero).
    pub fn new(m: &Matrix6<f64>) -> Self {
        let off_diagonal_zero = (0..6).all(|i| (0..6).all(|j| i == j || m[(i, j)] == 0.0));
        Self { m: *m, diagonal: off_diagonal_zero.then(|| m.diagonal()) }
    }

    /// xᵀ M x.
    pub fn eval(&self, x: &Vector6<f64>) -> f64 {
        match &self.diagonal {
            Some(d) if x.as_slice().iter().fold(true, |all, v| all & v.is_finite()) => {
                let mut s = 0.0;
                for j in 0..6 {
                    s += x[j] * d[j] * x[j];
                }
                s
            }
            _ => quad(&self.m, x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator of values in [−1, 1).
    fn values(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// [`quad`] and [`QuadForm::eval`] equal nalgebra's (xᵀ M x) bit for bit: general, symmetric
    /// and diagonal M (with zero and negative entries), x over six decades, and non-finite x.
    #[test]
    fn quadratic_forms_give_the_nalgebra_bits() {
        let reference = |m: &Matrix6<f64>, x: &Vector6<f64>| (x.transpose() * m * x)[0];
        let mut r = values(12_345);
        for k in 0..30_000 {
            let mut m = Matrix6::from_fn(|_, _| r() * 1e3);
            match k % 3 {
                0 => {}
                1 => m = m + m.transpose(),
                _ => {
                    m = Matrix6::from_diagonal(&Vector6::from_fn(
                        |i, _| if i == k % 6 { 0.0 } else { r() * 1e5 },
                    ))
                }
            }
            let x = Vector6::from_fn(|_, _| r() * 10f64.powf(3.0 * r()));
            let want = reference(&m, &x).to_bits();
            assert_eq!(quad(&m, &x).to_bits(), want, "{m} {x}");
            let form = QuadForm::new(&m);
            assert_eq!(form.diagonal.is_some(), k % 3 == 2);
            assert_eq!(form.eval(&x).to_bits(), want, "{m} {x}");
        }
        let d = QuadForm::new(&Matrix6::from_diagonal(&Vector6::new(1e2, 1e2, 1e2, 1e5, 1e5, 1e5)));
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            let x = Vector6::new(1.0, bad, 3.0, 0.1, 0.2, 0.3);
            assert_eq!(d.eval(&x).to_bits(), reference(&d.m, &x).to_bits());
        }
    }
}
