//! Running one model on its own thread, with a progress bar after the first second, and the
//! observer that forwards the simulation's frames to the recorder.

use super::signals;
use pantocat::frames::{ContactLossEvent, Frame, Snapshot, StepFrame};
use pantocat::simulation::{self, Model, Observer};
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
}

impl Observer for Forward {
    fn step(&mut self, frame: &StepFrame) {
        if frame.step.is_multiple_of(64) {
            self.progress.store(frame.step, Ordering::Relaxed);
        }
        if let Some(tx) = &self.tx
            && tx.send(Frame::Step(*frame)).is_err()
        {
            self.tx = None;
        }
    }
    fn snapshot_every(&self) -> Option<u64> {
        self.snapshot_every
    }
    fn snapshot(&mut self, s: &Snapshot) {
        if let Some(tx) = &self.tx
            && tx.send(Frame::Snapshot(s.clone())).is_err()
        {
            self.tx = None;
        }
    }
    fn contact_loss(&mut self, e: &ContactLossEvent) {
        if let Some(tx) = &self.tx
            && tx.send(Frame::ContactLoss(*e)).is_err()
        {
            self.tx = None;
        }
    }
    fn should_stop(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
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
    let progress = Arc::new(AtomicU64::new(0));
    let steps = model.steps();
    let mut obs = Forward {
        tx,
        snapshot_every,
        progress: progress.clone(),
        stop: signals::stop_flag(),
    };
    let m = model.clone();
    let handle = std::thread::Builder::new()
        .name("simulation".into())
        .spawn(move || simulation::run(&m, &mut obs))
        .map_err(|e| Error::Run(format!("cannot start the simulation thread: {e}")))?;
    let started = std::time::Instant::now();
    let bar = indicatif::ProgressBar::hidden();
    bar.set_length(steps);
    let style = indicatif::ProgressStyle::with_template(
        "{msg} [{bar:40}] {pos}/{len} steps, {elapsed} (eta {eta})",
    )
    .map(|s| s.progress_chars("=> "))
    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_message(label.to_string());
    let mut shown = false;
    while !handle.is_finished() {
        std::thread::sleep(std::time::Duration::from_millis(50));
        if !quiet && !shown && started.elapsed().as_secs_f64() > 1.0 {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            shown = true;
        }
        bar.set_position(progress.load(Ordering::Relaxed));
    }
    bar.finish_and_clear();
    handle.join().map_err(|p| panicked(label, p.as_ref()))
}
