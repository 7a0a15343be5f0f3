//! Contact loss detected during the run, step by step (the same intervals as
//! `metrics::contact_loss_events` finds in a whole series; tested there).

use crate::dynamics::output::ContactLossEvent;

/// Incremental contact-loss detector for use inside the time loop (no allocation).
///
/// Feed every step with [`push`](Self::push); an event is returned at the first sample with
/// `F > 0` after a run of `F ≤ 0`. [`finish`](Self::finish) closes an interval still open
/// at the last sample fed.
#[derive(Clone, Copy, Debug)]
pub struct LossDetector {
    pantograph: usize,
    /// `(time, x)` of the first sample of the open interval.
    open: Option<(f64, f64)>,
    /// `(time, x)` of the last sample fed.
    last: Option<(f64, f64)>,
}

impl LossDetector {
    pub fn new(pantograph: usize) -> Self {
        Self {
            pantograph,
            open: None,
            last: None,
        }
    }

    /// Feeds one sample; returns the interval that this sample closes, if any.
    pub fn push(&mut self, time_s: f64, x_m: f64, force_n: f64) -> Option<ContactLossEvent> {
        self.last = Some((time_s, x_m));
        if force_n <= 0.0 {
            if self.open.is_none() {
                self.open = Some((time_s, x_m));
            }
            None
        } else {
            self.open
                .take()
                .map(|start| self.event(start, (time_s, x_m)))
        }
    }

    /// Closes an open interval at the last sample fed (None if contact at the end).
    pub fn finish(&mut self) -> Option<ContactLossEvent> {
        let start = self.open.take()?;
        let end = self.last.unwrap_or(start);
        Some(self.event(start, end))
    }

    fn event(
        &self,
        (start_s, start_m): (f64, f64),
        (end_s, end_m): (f64, f64),
    ) -> ContactLossEvent {
        ContactLossEvent {
            pantograph: self.pantograph,
            start_s,
            end_s,
            start_m,
            overlap: None,
            end_m,
        }
    }
}
