//! What a run returns: the histories of each pantograph, the extremes, the contact-loss
//! events, and how the run ended.

use crate::dynamics::monitor::Extremes;
use crate::dynamics::output::ContactLossEvent;

/// Per-pantograph time series, one entry per step (step 0 = initial state).
#[derive(Clone, Debug, Default)]
pub struct PantographHistory {
    pub x_m: Vec<f64>,
    pub contact_force_n: Vec<f64>,
    /// Head elevation relative to the reference, the contact wire's height at the supports
    /// (m). `head_m` and `wire_m` share this datum: in contact, head − wire = P/k_c.
    pub head_m: Vec<f64>,
    /// Displacement of the last stage from the same reference (m), for the force balance.
    pub last_stage_m: Vec<f64>,
    /// Contact-wire elevation under the head relative to the reference (m): its static
    /// elevation (≤ 0 where it sags) plus its dynamic displacement.
    pub wire_m: Vec<f64>,
}

/// What a run returns.
#[derive(Clone, Debug)]
pub struct RunResult {
    pub time_s: Vec<f64>,
    pub pantographs: Vec<PantographHistory>,
    pub extremes: Extremes,
    pub events: Vec<ContactLossEvent>,
    /// How the run ended: every step done, stopped by the observer, or diverged.
    pub end: RunEnd,
    pub steps_planned: u64,
    pub steps_done: u64,
    pub wall_time_s: f64,
    pub factor_nnz: usize,
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum RunEnd {
    /// Every planned step was done.
    Completed,
    /// The observer asked to stop ([`Observer::should_stop`](super::Observer::should_stop), Ctrl-C in the command line);
    /// the message says when. What was computed is kept.
    Stopped(String),
    /// The run diverged, its constraint solve did not settle, or it could not start; the
    /// message says where and what to try. What was computed up to there is kept.
    Diverged(String),
}

impl RunEnd {
    /// Whether every planned step was done.
    pub fn is_completed(&self) -> bool {
        matches!(self, RunEnd::Completed)
    }

    /// Whether the run diverged (or could not start).
    pub fn is_diverged(&self) -> bool {
        matches!(self, RunEnd::Diverged(_))
    }

    /// Whether the observer stopped the run.
    pub fn is_stopped(&self) -> bool {
        matches!(self, RunEnd::Stopped(_))
    }

    /// Why the run ended before its end, `None` for a completed one (the summary's
    /// `stopped_early`).
    pub fn reason(&self) -> Option<&str> {
        match self {
            RunEnd::Completed => None,
            RunEnd::Stopped(why) | RunEnd::Diverged(why) => Some(why),
        }
    }
}

impl RunResult {
    pub fn simulated_time_s(&self) -> f64 {
        self.time_s.last().copied().unwrap_or(0.0)
    }
}
