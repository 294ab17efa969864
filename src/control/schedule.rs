//! The impulse schedule: equally spaced times t_k = t_first + k T/N (paper 2 Sec. 4.2, 4.4;
//! paper 1 Fig. 7), closed-form so that it costs no memory however long the run.

/// Two impulse times closer than this are the same (communication points carry rounding).
pub const SAME_TIME: f64 = 1e-6;

/// Impulse times t_k = first + k·spacing below `end`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpulseSchedule {
    first: f64,
    spacing: f64,
    end: f64,
}

impl ImpulseSchedule {
    /// `per_orbit` impulses per orbital `period` from `first`, before `end` (infinite: unending).
    /// No impulses when `per_orbit` is 0.
    pub fn new(per_orbit: usize, first: f64, period: f64, end: f64) -> Self {
        let spacing = if per_orbit == 0 { f64::INFINITY } else { period / per_orbit as f64 };
        Self { first, spacing, end }
    }

    /// t_k, when the schedule has it.
    pub fn time(&self, k: usize) -> Option<f64> {
        let t = self.first + k as f64 * self.spacing;
        (t.is_finite() && t < self.end - 1e-9).then_some(t)
    }

    /// How many impulses lie before t (those a run started at t has passed).
    pub fn count_before(&self, t: f64) -> usize {
        if !self.spacing.is_finite() {
            return 0;
        }
        let mut k = ((t - SAME_TIME - self.first) / self.spacing).floor().max(0.0) as usize;
        while k > 0 && self.time(k - 1).is_none_or(|tk| tk >= t - SAME_TIME) {
            k -= 1;
        }
        while self.time(k).is_some_and(|tk| tk < t - SAME_TIME) {
            k += 1;
        }
        k
    }

    /// The impulse due at t after `fired` impulses: t_k with t ≥ t_k − [`SAME_TIME`].
    pub fn due(&self, fired: usize, t: f64) -> Option<f64> {
        self.time(fired).filter(|&tk| t >= tk - SAME_TIME)
    }

    /// The times in [a, b), in order.
    pub fn within(&self, a: f64, b: f64) -> Vec<f64> {
        let times = (self.count_before(a)..).map_while(|k| self.time(k));
        // Strictly increasing: where k·spacing no longer resolves, the list ends.
        let mut last = f64::NEG_INFINITY;
        times.take_while(|&t| t < b - 1e-9 && std::mem::replace(&mut last, t) < t).collect()
    }
}

/// Impulse times t_k = t_first + k T/N in [0, t_f) (paper 2, Sec. 4.2 and 4.4).
pub fn impulse_times(per_orbit: usize, first: f64, period: f64, t_f: f64) -> Vec<f64> {
    ImpulseSchedule::new(per_orbit, first, period, t_f).within(0.0, t_f)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form agrees with counting the times one by one.
    #[test]
    fn counts_agree_with_enumeration() {
        for (n, first, end) in [(4, 0.0, 1e5), (3, 250.0, f64::INFINITY), (20, 0.0, 5944.0 * 3.0)] {
            let s = ImpulseSchedule::new(n, first, 5944.0, end);
            let all: Vec<f64> = (0..200).map_while(|k| s.time(k)).collect();
            for t in [0.0, 1.0, 250.0, 1486.0, 1486.0 + 1e-7, 2972.0, 7000.0, 17832.0, 5e4] {
                let brute = all.iter().filter(|&&tk| tk < t - SAME_TIME).count();
                if brute < all.len() || end.is_finite() {
                    assert_eq!(s.count_before(t), brute, "n {n} first {first} t {t}");
                }
                let w: Vec<f64> =
                    all.iter().copied().filter(|&tk| tk >= t - SAME_TIME && tk < t + 3000.0 - 1e-9).collect();
                assert_eq!(s.within(t, t + 3000.0), w, "n {n} first {first} t {t}");
            }
        }
        assert_eq!(ImpulseSchedule::new(0, 0.0, 5944.0, f64::INFINITY).time(0), None);
    }
}
