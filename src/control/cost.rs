//! The hybrid cost of paper 2 eq. 18, accrued online over the communication points: the state
//! term by the trapezoid rule, the input term exactly (the charge is held over a step), ½ on each
//! impulse term (the reading eq. 19b implies), the terminal term at the current point.

use super::law::Command;

/// Cost accrued so far.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HybridCost {
    continuous: f64,
    impulses: f64,
    /// Weight (h/2) of the current point's ½ state cost in the trapezoid of the step that ended here.
    pending_half_step: f64,
}

impl HybridCost {
    /// Closes the trapezoid of the step that ended at this point with the pre-impulse state cost,
    /// and books an impulse fired here.
    pub fn close_point(&mut self, c: &Command, impulse: bool) {
        self.continuous += 0.5 * self.pending_half_step * c.state_cost[0];
        self.pending_half_step = 0.0;
        if impulse {
            self.impulses += 0.5 * c.impulse_cost;
        }
    }

    /// Books a step of length h from this point: the charge's term (held, so exact) and the first
    /// half of the trapezoid of the state term, the post-impulse cost.
    pub fn book_step(&mut self, c: &Command, h: f64) {
        self.continuous += 0.5 * h * (0.5 * c.state_cost[1] + c.input_cost);
        self.pending_half_step = 0.5 * h;
    }

    /// Running cost up to this point, without the terminal term.
    pub fn running(&self, c: &Command) -> f64 {
        self.continuous + self.impulses + 0.5 * self.pending_half_step * c.state_cost[0]
    }

    /// The running cost plus ½ eᵀ S e at this point, `terminal` = eᵀ S e (eq. 18 when the point
    /// is t_f).
    pub fn total(&self, c: &Command, terminal: f64) -> f64 {
        self.running(c) + 0.5 * terminal
    }

    /// The three accumulators, for an FMU state.
    pub fn to_array(&self) -> [f64; 3] {
        [self.continuous, self.impulses, self.pending_half_step]
    }

    /// From [`HybridCost::to_array`]; None unless all are finite.
    pub fn from_array(a: [f64; 3]) -> Option<Self> {
        a.iter().all(|x| x.is_finite()).then_some(Self {
            continuous: a[0],
            impulses: a[1],
            pending_half_step: a[2],
        })
    }
}
