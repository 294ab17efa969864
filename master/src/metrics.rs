//! Performance measures of a closed-loop run (paper 2, the definitions under Table 1, and Table 2).

use nalgebra::{Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// One communication point of a closed-loop run.
#[derive(Clone, Copy, Debug, Default)]
pub struct Sample {
    /// Time [s].
    pub t: f64,
    /// Tracking error e_H = [δρ_H; δρ̇_H] before any impulse at this point (eq. 17).
    pub e: Vector6<f64>,
    /// Specific charge held over the step that starts here [C/kg].
    pub q_m: f64,
    /// |f_ct| at this point for that charge [N/kg].
    pub f_ct: f64,
}

/// The measures reported in paper 2's Tables 1 and 2.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Hybrid cost J (eq. 18).
    pub cost: f64,
    /// ‖q̂‖: RMS specific charge [C/kg].
    pub rms_charge: f64,
    /// ‖f_ct‖: RMS Lorentz acceleration [N/kg].
    pub rms_lorentz: f64,
    /// ‖f_ds‖ = sqrt(Σ ν_kᵀν_k / N) [N·s/kg].
    pub impulse_rms: f64,
    /// ‖δρ_H‖: RMS position error [m].
    pub rms_position: f64,
    /// ‖δρ̇_H‖: RMS velocity error [m/s].
    pub rms_velocity: f64,
    /// max |e_H,i| per Hill axis [m].
    pub max_position: [f64; 3],
    /// max ‖δρ_H‖ [m] (paper 1, Sec. V).
    pub max_position_norm: f64,
    /// Mean Σ|ν_k| per orbit [m/s].
    pub dv_per_orbit: f64,
    /// max |q̂| [C/kg].
    pub max_charge: f64,
    /// Number of impulses.
    pub impulses: usize,
    /// Horizon [s].
    pub horizon: f64,
}

/// Paper 2's measures accumulated online, one sample at a time, so a run's memory does not grow
/// with its length: error RMS by the trapezoid rule, charge and Lorentz RMS by the rectangle rule
/// (the charge is held over each step), impulse sums as impulses come.
#[derive(Clone, Debug, Default)]
pub struct Accumulator {
    first: Option<Sample>,
    last: Option<Sample>,
    pos: f64,
    vel: f64,
    q2: f64,
    f2: f64,
    /// ‖δρ_H‖² and ‖δρ̇_H‖² of the last sample (its half of the next trapezoid).
    last_squares: [f64; 2],
    max_position: [f64; 3],
    /// max ‖δρ_H‖², whose root is max ‖δρ_H‖ (the root is monotone and correctly rounded).
    max_position_norm_sq: f64,
    max_charge: f64,
    impulses: usize,
    impulse_sum_sq: f64,
    impulse_sum_abs: f64,
}

impl Accumulator {
    /// Takes the next sample (times increasing).
    pub fn sample(&mut self, s: &Sample) {
        let (p, v) = (s.e.fixed_rows::<3>(0).norm_squared(), s.e.fixed_rows::<3>(3).norm_squared());
        if let Some(w0) = &self.last {
            let h = s.t - w0.t;
            self.pos += 0.5 * h * (self.last_squares[0] + p);
            self.vel += 0.5 * h * (self.last_squares[1] + v);
            self.q2 += h * w0.q_m * w0.q_m;
            self.f2 += h * w0.f_ct * w0.f_ct;
        } else {
            self.first = Some(*s);
        }
        for (k, m) in self.max_position.iter_mut().enumerate() {
            *m = m.max(s.e[k].abs());
        }
        self.max_charge = self.max_charge.max(s.q_m.abs());
        self.max_position_norm_sq = self.max_position_norm_sq.max(p);
        self.last_squares = [p, v];
        self.last = Some(*s);
    }

    /// Takes an impulse ν_k [m/s].
    pub fn impulse(&mut self, dv: &Vector3<f64>) {
        self.impulses += 1;
        self.impulse_sum_sq += dv.norm_squared();
        self.impulse_sum_abs += dv.norm();
    }

    /// The measures over [first sample, last sample], with the hybrid cost `cost` and the chief
    /// period [s] for the Δv per orbit.
    pub fn finish(&self, cost: f64, period: f64) -> Metrics {
        let (Some(first), Some(last)) = (&self.first, &self.last) else {
            return Metrics { cost, ..Default::default() };
        };
        let span = last.t - first.t;
        if span <= 0.0 {
            return Metrics { cost, ..Default::default() };
        }
        let n = self.impulses;
        Metrics {
            cost,
            rms_charge: (self.q2 / span).sqrt(),
            rms_lorentz: (self.f2 / span).sqrt(),
            impulse_rms: if n == 0 { 0.0 } else { (self.impulse_sum_sq / n as f64).sqrt() },
            rms_position: (self.pos / span).sqrt(),
            rms_velocity: (self.vel / span).sqrt(),
            max_position: self.max_position,
            max_position_norm: self.max_position_norm_sq.sqrt(),
            // `+ 0.0`: an empty sum is -0.0.
            dv_per_orbit: self.impulse_sum_abs / (span / period) + 0.0,
            max_charge: self.max_charge,
            impulses: n,
            horizon: span,
        }
    }
}

/// The measures of a stored run (the [`Accumulator`] over `samples` and `impulses`).
pub fn compute(samples: &[Sample], impulses: &[Vector3<f64>], cost: f64, period: f64) -> Metrics {
    let mut acc = Accumulator::default();
    samples.iter().for_each(|s| acc.sample(s));
    impulses.iter().for_each(|v| acc.impulse(v));
    acc.finish(cost, period)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The batch computation the online accumulator replaced (windows of stored samples).
    fn batch(samples: &[Sample], impulses: &[Vector3<f64>], cost: f64, period: f64) -> Metrics {
        let n = samples.len();
        let span = samples[n - 1].t - samples[0].t;
        let (mut pos, mut vel, mut q2, mut f2) = (0.0, 0.0, 0.0, 0.0);
        let (mut max_position, mut max_charge, mut max_norm) = ([0.0f64; 3], 0.0f64, 0.0f64);
        for w in samples.windows(2) {
            let h = w[1].t - w[0].t;
            let p = |s: &Sample| s.e.fixed_rows::<3>(0).norm_squared();
            let v = |s: &Sample| s.e.fixed_rows::<3>(3).norm_squared();
            pos += 0.5 * h * (p(&w[0]) + p(&w[1]));
            vel += 0.5 * h * (v(&w[0]) + v(&w[1]));
            q2 += h * w[0].q_m * w[0].q_m;
            f2 += h * w[0].f_ct * w[0].f_ct;
        }
        for s in samples {
            for (k, m) in max_position.iter_mut().enumerate() {
                *m = m.max(s.e[k].abs());
            }
            max_charge = max_charge.max(s.q_m.abs());
            max_norm = max_norm.max(s.e.fixed_rows::<3>(0).norm());
        }
        let sum_sq: f64 = impulses.iter().map(|v| v.norm_squared()).sum();
        let sum_abs: f64 = impulses.iter().map(|v| v.norm()).sum();
        Metrics {
            cost,
            rms_charge: (q2 / span).sqrt(),
            rms_lorentz: (f2 / span).sqrt(),
            impulse_rms: (sum_sq / impulses.len() as f64).sqrt(),
            rms_position: (pos / span).sqrt(),
            rms_velocity: (vel / span).sqrt(),
            max_position,
            max_position_norm: max_norm,
            dv_per_orbit: sum_abs / (span / period) + 0.0,
            max_charge,
            impulses: impulses.len(),
            horizon: span,
        }
    }

    #[test]
    fn online_equals_batch_bit_for_bit() {
        // A deterministic irregular signal (xorshift), uneven steps as at impulse cuts.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut t = 0.0;
        let samples: Vec<Sample> = (0..5000)
            .map(|_| {
                t += 0.1 * (1.0 + next());
                Sample {
                    t,
                    e: Vector6::from_fn(|_, _| 100.0 * next()),
                    q_m: 1e-3 * next(),
                    f_ct: 1e-4 * next().abs(),
                }
            })
            .collect();
        let imps: Vec<Vector3<f64>> = (0..17).map(|_| Vector3::from_fn(|_, _| 0.02 * next())).collect();
        let (online, stored) =
            (compute(&samples, &imps, 3.5e9, 5943.8), batch(&samples, &imps, 3.5e9, 5943.8));
        assert_eq!(format!("{online:?}"), format!("{stored:?}"));
        assert!(online.rms_position > 0.0 && online.impulses == 17);
    }

    #[test]
    fn rms_of_constant_signals() {
        let samples: Vec<Sample> = (0..=100)
            .map(|k| Sample {
                t: k as f64,
                e: Vector6::new(3.0, 4.0, 0.0, 0.0, 0.0, 2.0),
                q_m: -1e-3,
                f_ct: 2e-4,
            })
            .collect();
        let imps = [Vector3::new(0.0, 3.0, 4.0), Vector3::new(0.0, 0.0, 0.0)];
        let m = compute(&samples, &imps, 7.0, 50.0);
        assert!((m.rms_position - 5.0).abs() < 1e-12 && (m.rms_velocity - 2.0).abs() < 1e-12);
        assert!((m.rms_charge - 1e-3).abs() < 1e-15 && (m.rms_lorentz - 2e-4).abs() < 1e-15);
        assert!((m.impulse_rms - (25.0f64 / 2.0).sqrt()).abs() < 1e-12);
        assert!((m.dv_per_orbit - 2.5).abs() < 1e-12);
        assert_eq!(m.max_position, [3.0, 4.0, 0.0]);
    }
}
