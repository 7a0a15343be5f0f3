//! Running one model on its own thread, with a progress bar after the first second, and the
//! observer that forwards the simulation's frames to the recorder; the bar over the runs of
//! a study (`sweep`, `influence`, `optimise`).
//!
//! Bars are drawn on stderr only when it is a terminal (indicatif hides them otherwise), never
//! with `--quiet`, and fill the terminal's width (`{wide_bar}`), so they fit 80 columns.
//! Several runs side by side (`validate`) share one [`indicatif::MultiProgress`]: one line each.

use super::signals;
use pantocat::catenary::MAX_WIRES_AT_HEAD;
use pantocat::dynamics::simulation::{self, Model, Observer};
use pantocat::frames::{ContactLossEvent, Frame, STEP_BLOCK, Snapshot, StepFrame, WireShare};
use pantocat::plot::droppers::DropperSamples;
use pantocat::{Error, Result};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Forwards the simulation's output to the recorder channel and the progress counter, and
/// stops the run when the stop flag is set.
pub struct Forward {
    pub tx: Option<crossbeam_channel::Sender<Frame>>,
    pub snapshot_every: Option<u64>,
    pub progress: Arc<AtomicU64>,
    pub stop: Arc<AtomicBool>,
    /// The dropper forces of every snapshot, kept for the dropper-force figure.
    pub droppers: Option<DropperSamples>,
    /// Track the uplift envelope (for the recording and the figures).
    pub envelope: bool,
    /// The run's label, announced at its first step ([`signals::announce`]); `None` once
    /// announced.
    pub announce: Option<String>,
    /// Per pantograph, the contact wires' shares of its force at every step (for the force
    /// figure on a line of several sections).
    pub shares: Option<Vec<Vec<[WireShare; MAX_WIRES_AT_HEAD]>>>,
    /// Steps not sent yet: they go as one block of [`STEP_BLOCK`] ([`Frame::Steps`]), and
    /// before any other frame.
    pub block: Vec<StepFrame>,
}

impl Forward {
    /// Sends the steps kept so far (before another frame, and at the end of the run).
    pub fn flush(&mut self) {
        if self.block.is_empty() {
            return;
        }
        let block = std::mem::replace(&mut self.block, Vec::with_capacity(STEP_BLOCK));
        if let Some(tx) = &self.tx
            && tx.send(Frame::Steps(block)).is_err()
        {
            self.tx = None;
        }
    }

    fn send(&mut self, frame: Frame) {
        self.flush();
        if let Some(tx) = &self.tx
            && tx.send(frame).is_err()
        {
            self.tx = None;
        }
    }
}

impl Observer for Forward {
    fn step(&mut self, frame: &StepFrame) {
        if let Some(label) = self.announce.take() {
            signals::announce(&format!("stepping: {label}"));
        }
        if frame.step.is_multiple_of(64) {
            self.progress.store(frame.step, Ordering::Relaxed);
        }
        if let Some(shares) = &mut self.shares {
            let n = frame.pantograph_count.min(frame.pantographs.len());
            shares.resize_with(n, Vec::new);
            for (s, p) in shares.iter_mut().zip(&frame.pantographs[..n]) {
                s.push(p.wire_shares);
            }
        }
        if self.tx.is_some() {
            self.block.push(*frame);
            if self.block.len() >= STEP_BLOCK {
                self.flush();
            }
        }
    }
    fn snapshot_every(&self) -> Option<u64> {
        self.snapshot_every
    }
    fn snapshot(&mut self, s: &Snapshot) {
        if let Some(d) = &mut self.droppers {
            d.push(s);
        }
        if self.tx.is_some() {
            self.send(Frame::Snapshot(s.clone()));
        }
    }
    fn contact_loss(&mut self, e: &ContactLossEvent) {
        self.send(Frame::ContactLoss(*e));
    }
    fn should_stop(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
    fn uplift_envelope(&self) -> bool {
        self.envelope
    }
}

/// The message of a panic payload (`&str` or `String`), for an error report.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "no message".into())
}

/// The error for a simulation that panicked (a bug, never an input problem): exit 1.
pub fn panicked(label: &str, payload: &(dyn std::any::Any + Send)) -> Error {
    Error::Run(format!(
        "{label}: the simulation stopped on an internal error (a bug, please report it): {}",
        panic_message(payload)
    ))
}

/// What a run keeps besides its result.
pub struct Keep {
    /// Forward snapshots every this many steps (to the recorder, to the dropper samples).
    pub snapshot_every: Option<u64>,
    /// Keep the dropper forces of every snapshot (needs `snapshot_every`).
    pub droppers: bool,
    /// Track the uplift envelope.
    pub envelope: bool,
    /// Keep the contact wires' shares of the force at every step.
    pub shares: bool,
}

/// What a run kept besides its result ([`Keep`]).
pub type Kept = (
    Option<DropperSamples>,
    Option<Vec<Vec<[WireShare; MAX_WIRES_AT_HEAD]>>>,
);

/// Runs the model on its own thread, with a progress bar after the first second (none if
/// `quiet`). A panic in the simulation becomes `Error::Run`; the sender `tx` is dropped with
/// the thread either way, so the recorder sees the end of the stream.
pub fn simulate(
    model: Arc<Model>,
    tx: Option<crossbeam_channel::Sender<Frame>>,
    snapshot_every: Option<u64>,
    quiet: bool,
    label: &str,
) -> Result<simulation::RunResult> {
    let keep = Keep {
        snapshot_every,
        droppers: false,
        envelope: false,
        shares: false,
    };
    simulate_keeping(model, tx, keep, quiet, label, None).map(|(r, _)| r)
}

/// [`simulate`], keeping what `keep` asks for, its bar in `multi` if given (one line per run
/// when runs go side by side).
pub fn simulate_keeping(
    model: Arc<Model>,
    tx: Option<crossbeam_channel::Sender<Frame>>,
    keep: Keep,
    quiet: bool,
    label: &str,
    multi: Option<&indicatif::MultiProgress>,
) -> Result<(simulation::RunResult, Kept)> {
    let progress = Arc::new(AtomicU64::new(0));
    let steps = model.steps();
    let droppers = match (keep.droppers, keep.snapshot_every) {
        (true, Some(every)) => Some(DropperSamples::with_capacity(
            model.catenary.droppers.len(),
            (steps / every.max(1)) as usize + 2,
        )),
        _ => None,
    };
    let mut obs = Forward {
        tx,
        snapshot_every: keep.snapshot_every,
        progress: progress.clone(),
        stop: signals::stop_flag(),
        droppers,
        envelope: keep.envelope,
        shares: keep.shares.then(|| {
            (0..model.pantographs.len())
                .map(|_| Vec::with_capacity(steps as usize + 1))
                .collect()
        }),
        announce: Some(label.to_string()),
        block: Vec::with_capacity(STEP_BLOCK),
    };
    let m = model.clone();
    let handle = std::thread::Builder::new()
        .name("simulation".into())
        .spawn(move || {
            let r = simulation::run(&m, &mut obs);
            obs.flush();
            (r, (obs.droppers, obs.shares))
        })
        .map_err(|e| Error::Run(format!("cannot start the simulation thread: {e}")))?;
    let started = std::time::Instant::now();
    let bar = indicatif::ProgressBar::hidden();
    bar.set_length(steps);
    bar.set_style(style(
        "{msg} [{wide_bar}] {percent:>3}% {elapsed}, eta {eta}",
    ));
    bar.set_message(label.to_string());
    let mut shown = false;
    while !handle.is_finished() {
        std::thread::sleep(std::time::Duration::from_millis(50));
        if !quiet && !shown && started.elapsed().as_secs_f64() > 1.0 {
            match multi {
                Some(m) => {
                    m.add(bar.clone());
                }
                None => bar.set_draw_target(indicatif::ProgressDrawTarget::stderr()),
            }
            shown = true;
        }
        bar.set_position(progress.load(Ordering::Relaxed));
    }
    bar.finish_and_clear();
    if let Some(m) = multi {
        m.remove(&bar);
    }
    handle.join().map_err(|p| panicked(label, p.as_ref()))
}

/// A bar style from `template`, `=> ` as its characters.
fn style(template: &str) -> indicatif::ProgressStyle {
    indicatif::ProgressStyle::with_template(template)
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
}

/// One bar over the `len` runs of a study named `what` (`sweep`, `influence`, ...), drawn
/// only on a terminal and not if `quiet`; its message (set by the caller) goes last.
pub fn runs_bar(what: &str, len: u64, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(style(
        "{prefix} {pos}/{len} runs [{wide_bar}] {elapsed}, eta {eta} {msg}",
    ));
    bar.set_prefix(what.to_string());
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    bar
}
