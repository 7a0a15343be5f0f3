//! What flows to a recorder: the per-step frames, wire snapshots and contact-loss events the
//! simulation gives ([`crate::dynamics::output`], re-exported here) and, at the end, the
//! results of the analysis ([`FinishedRun`]). Nothing here knows about Rerun or files.

pub use crate::case::{MAX_PANTOGRAPHS, MAX_STAGES};
pub use crate::dynamics::output::*;
use crate::report::Summary;

/// What flows from the simulation (and, at the end, from the metrics) to a recorder.
/// `Step` is sent every step and stays unboxed so that sending it never allocates.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum Frame {
    Step(StepFrame),
    /// Consecutive steps sent as one block of at most [`STEP_BLOCK`] (one wake-up of the
    /// recorder per block instead of one per step); frames of other kinds are sent after the
    /// block of the steps before them.
    Steps(Vec<StepFrame>),
    Snapshot(Snapshot),
    /// Sent when a contact-loss interval ends (or the run ends during one).
    ContactLoss(ContactLossEvent),
    /// Sent once after the run: the statistics and the filtered force, for the recording.
    Finished(Box<FinishedRun>),
}

/// Most steps in one [`Frame::Steps`] block.
pub const STEP_BLOCK: usize = 64;

/// The results a recorder shows at the end of a run.
#[derive(Clone, Debug)]
pub struct FinishedRun {
    /// The report table as text (what `pantocat run` prints).
    pub report_text: String,
    /// Per pantograph: the contact force low-pass filtered to `run.filter_cutoff_hz` at every
    /// step (N), aligned with `time_s`.
    pub filtered_force_n: Vec<Vec<f64>>,
    /// Simulated time of every step (s).
    pub time_s: Vec<f64>,
    /// Whether the run stopped early (divergence, Ctrl-C) and why.
    pub stopped_early: Option<String>,
    /// The report's numbers (statistics over the analysis window, events, stresses), for the
    /// reference lines and end-of-run plots; `None` leaves those out.
    pub summary: Option<Box<Summary>>,
    /// The uplift envelope along the line (the monitor's, every step), if known.
    pub envelope: Option<Box<UpliftEnvelope>>,
}
