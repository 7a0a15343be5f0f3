//! The recorder thread's loop: every [`Frame`] from the simulation goes to the part of the
//! [`Logger`] that draws it (per-step columns in `logger.rs`, wire snapshots in
//! `snapshot.rs`, contact losses in `events.rs`, the end of the run in `finished.rs`). The
//! one module that calls up into all of them, so that none of them calls back.

use crossbeam_channel::Receiver;

use crate::frames::Frame;

use super::logger::{Logger, Outcome};

impl Logger {
    /// Draws the frames until every sender is gone (or a stop is asked), then sends what is
    /// still buffered; hands back what the recorder thread saw.
    pub(super) fn run(mut self, rx: Receiver<Frame>, stop_rx: Receiver<()>) -> Outcome {
        loop {
            crossbeam_channel::select! {
                recv(rx) -> msg => match msg {
                    Ok(frame) => self.frame(frame),
                    Err(_) => break, // all senders dropped and the channel is drained
                },
                recv(stop_rx) -> _ => break,
            }
        }
        self.flush_columns();
        self.outcome
    }

    /// Hands one frame to the part of the logger that draws it.
    fn frame(&mut self, frame: Frame) {
        match frame {
            Frame::Step(step) => self.step(step),
            Frame::Steps(steps) => {
                for step in steps {
                    self.step(step);
                }
            }
            Frame::Snapshot(snap) => self.snapshot(&snap),
            Frame::ContactLoss(ev) => self.contact_loss(&ev),
            Frame::Finished(f) => self.finished(&f),
        }
    }
}
