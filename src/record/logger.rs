//! The recorder's state ([`Logger`]): the recording stream, the one way everything is logged
//! ([`Logger::log`] / [`Logger::log_static`] record and check: a refusal is counted and said,
//! never silently lost), and the per-step columns, buffered and sent in blocks.
//!
//! The other parts of the recording add to the `Logger` from the files above it: the static
//! scene (`static_scene.rs`, `profile.rs`, `demo_scene.rs`), the wire snapshots
//! (`snapshot.rs`), contact-loss events (`events.rs`), the end of the run (`finished.rs`,
//! `envelope.rs`); `thread.rs` hands each frame to them. None of them is imported here.

use std::sync::Arc;

use rerun::{
    AsComponents, Boxes3D, Color, EntityPath, LineStrips3D, Points2D, Points3D, RecordingStream,
    TimeCell,
};

use crate::frames::{MAX_PANTOGRAPHS, StepFrame};

use super::columns::{send_scalar_columns, time_columns};
use super::demo_pantograph::pantograph_strips;
use super::flat_strips::FlatStrips;
use super::info::RecordingInfo;
use super::scene::*;
use super::snapshot_rows::SnapshotRows;
use super::{SCALAR_BATCH_ROWS, TIMELINE_DISTANCE, TIMELINE_SIM_TIME};

/// What the recorder thread hands back.
#[derive(Default)]
pub(super) struct Outcome {
    pub(super) frames: u64,
    pub(super) snapshots: u64,
    pub(super) last_time_ns: Option<i64>,
    pub(super) last_distance_mm: Option<i64>,
    pub(super) log_errors: u64,
}

pub(super) struct Logger {
    pub(super) rec: RecordingStream,
    pub(super) scene: Arc<Scene>,
    pub(super) outcome: Outcome,
    /// Latest step frame.
    pub(super) last_step: Option<StepFrame>,
    /// Per-step history of (sim_time ns, distance mm), for events and the filtered force.
    pub(super) history: Vec<(i64, i64)>,
    /// Per pantograph: buffered per-step columns.
    pans: Vec<PanColumns>,
    /// Per pantograph: the loss going on, and the last finished one (the event arrives when
    /// the loss ends).
    pub(super) loss_open: [Option<OpenLoss>; MAX_PANTOGRAPHS],
    pub(super) loss_done: [Option<OpenLoss>; MAX_PANTOGRAPHS],
    /// Per pantograph: first and last step time (s) with the contact point in the analysis
    /// window (the report's window of samples).
    pub(super) window_s: [Option<[f64; 2]>; MAX_PANTOGRAPHS],
    /// Contact-loss markers logged so far (the 3-D line and the side profile).
    pub(super) markers: Vec<LossMarker>,
    /// Node of every support, for the uplift series.
    pub(super) support_nodes: Vec<usize>,
    /// Dropper force at every snapshot (N, row = snapshot), and the snapshot times (ns).
    pub(super) dropper_rows: Vec<Vec<f64>>,
    pub(super) dropper_times: Vec<i64>,
    /// Which droppers were slack at every snapshot.
    pub(super) dropper_slack: Vec<Vec<bool>>,
    /// Per pantograph: its contact point's position at every step (m), for the force against
    /// position.
    pub(super) pan_x: Vec<Vec<f64>>,
    /// Send the demo layout when the run ends (`run --demo`).
    pub(super) demo: bool,
    /// What the layouts sent when the run ends are made from.
    pub(super) layout: Option<LayoutState>,
    /// Snapshots not sent yet (`snapshot.rs`).
    pub(super) snapshot_rows: SnapshotRows,
}

/// The recording's description and layout salt, for the layouts sent when the run ends.
pub(super) struct LayoutState {
    pub(super) info: RecordingInfo,
    pub(super) salt: u64,
    /// A live sink (the layouts are made active) rather than a file (default only).
    pub(super) live: bool,
}

impl Logger {
    pub(super) fn new(rec: RecordingStream, scene: Arc<Scene>) -> Logger {
        let support_nodes = scene.support_nodes();
        Logger {
            rec,
            outcome: Outcome::default(),
            last_step: None,
            history: Vec::new(),
            pans: (0..scene.pantograph_count())
                .map(|_| PanColumns::default())
                .collect(),
            loss_open: [None; MAX_PANTOGRAPHS],
            loss_done: [None; MAX_PANTOGRAPHS],
            window_s: [None; MAX_PANTOGRAPHS],
            markers: Vec::new(),
            support_nodes,
            dropper_rows: Vec::new(),
            dropper_times: Vec::new(),
            dropper_slack: Vec::new(),
            pan_x: vec![Vec::new(); scene.pantograph_count()],
            demo: false,
            layout: None,
            snapshot_rows: Default::default(),
            scene,
        }
    }

    /// Logs `archetype` at `path` on the current time and checks the outcome: a refusal is
    /// counted and, for the first few, said on stderr naming `what`.
    pub(super) fn log(
        &mut self,
        path: impl Into<EntityPath>,
        archetype: &impl AsComponents,
        what: &str,
    ) {
        let r = self.rec.log(path, archetype);
        self.check(r, what);
    }

    /// Logs `archetype` at `path` as static data (on no timeline), checked as [`Logger::log`].
    pub(super) fn log_static(
        &mut self,
        path: impl Into<EntityPath>,
        archetype: &impl AsComponents,
        what: &str,
    ) {
        let r = self.rec.log_static(path, archetype);
        self.check(r, what);
    }

    /// Checks the outcome of a call that sent several things at once (column batches).
    pub(super) fn check(&mut self, res: rerun::RecordingStreamResult<()>, what: &str) {
        if let Err(e) = res {
            if self.outcome.log_errors < 5 {
                eprintln!("pantocat: recording: cannot log {what}: {e}");
            }
            self.outcome.log_errors += 1;
        }
    }

    pub(super) fn set_time(&self, time_ns: i64, distance_mm: Option<i64>) {
        self.rec
            .set_time(TIMELINE_SIM_TIME, TimeCell::from_duration_nanos(time_ns));
        if let Some(d) = distance_mm {
            self.rec.set_time_sequence(TIMELINE_DISTANCE, d);
        }
    }

    /// Distance of pantograph 1 at a simulated time (from the step history).
    pub(super) fn distance_at(&self, time_ns: i64) -> Option<i64> {
        if self.history.is_empty() {
            return None;
        }
        let i = self.history.partition_point(|&(t, _)| t <= time_ns);
        Some(self.history[i.saturating_sub(1)].1)
    }

    pub(super) fn step(&mut self, f: StepFrame) {
        self.outcome.frames += 1;
        let count = f
            .pantograph_count
            .clamp(1, MAX_PANTOGRAPHS)
            .min(self.pans.len());
        let t = ns(f.time_s);
        let d = mm(f.pantographs[0].x_m);
        self.history.push((t, d));
        self.outcome.last_time_ns = Some(t);
        self.outcome.last_distance_mm = Some(d);
        self.last_step = Some(f);

        let scene = Arc::clone(&self.scene);
        for (i, p) in f.pantographs[..count].iter().enumerate() {
            // Contact-loss intervals: where they start (the marker's height) and how deep.
            if p.contact_force_n <= 0.0 {
                let open = self.loss_open[i].get_or_insert(OpenLoss {
                    start_s: f.time_s,
                    wire_displacement_m: p.wire_displacement_m,
                    max_gap_m: 0.0,
                });
                // as the report takes it from the history: wire − head, one datum
                let gap =
                    (p.static_contact_wire_m + p.wire_displacement_m) - p.stage_displacement_m[0];
                open.max_gap_m = open.max_gap_m.max(gap);
            } else if let Some(started) = self.loss_open[i].take() {
                self.loss_done[i] = Some(started);
            }
            if scene.in_window(p.x_m) {
                let w = self.window_s[i].get_or_insert([f.time_s, f.time_s]);
                w[1] = f.time_s;
            }
            self.pan_x[i].push(p.x_m);
            let b = &mut self.pans[i];
            b.times.push(t);
            b.dists.push(d);
            b.raw.push(p.contact_force_n);
            b.head_mm.push(p.stage_displacement_m[0] * 1e3);
            if scene.sectioned() {
                b.shares
                    .resize_with(scene.section_count(), ShareColumn::default);
                for share in &p.wire_shares {
                    if let Some(c) = b.shares.get_mut(usize::from(share.section)) {
                        c.times.push(t);
                        c.dists.push(d);
                        c.force_n.push(share.force_n);
                    }
                }
            }
            let pose = scene.pantograph(i, p, WORLD);
            b.train.push([p.x_m as f32, 0.0, 0.0]);
            let demo = pantograph_strips(pose.head[2] + HEAD_HALF_SIZE[2]);
            for strip in demo.strips() {
                b.bow.push(strip.iter().copied());
            }
            b.world.push(&pose);
            b.close
                .push(&scene.closeup_pantograph(i, p, Place::closeup(p.x_m)));
            let z = scene.zc(p.x_m) + PROFILE_DISP_SCALE * p.wire_displacement_m;
            b.profile.push(profile_xy(p.x_m, z));
            b.profile_color.push(if p.contact_force_n > 0.0 {
                PANTOGRAPH_COLORS[i % MAX_PANTOGRAPHS]
            } else {
                COLOR_LOSS
            });
        }
        if self
            .pans
            .first()
            .is_some_and(|b| b.times.len() >= SCALAR_BATCH_ROWS)
        {
            self.flush_columns();
        }
    }

    /// Sends the snapshots kept so far.
    pub(super) fn flush_snapshots(&mut self) {
        if self.snapshot_rows.len() == 0 {
            return;
        }
        let rows = std::mem::take(&mut self.snapshot_rows);
        let r = rows.send(&self.rec);
        self.check(r, "wire snapshots");
    }

    /// Sends the buffered per-step columns (scalars and poses) of every pantograph, and the
    /// buffered snapshots.
    pub(super) fn flush_columns(&mut self) {
        self.flush_snapshots();
        for i in 0..self.pans.len() {
            if self.pans[i].times.is_empty() {
                continue;
            }
            let next = self.pans[i].empty_like();
            let b = std::mem::replace(&mut self.pans[i], next);
            let r = b.send(&self.rec, i);
            self.check(r, "per-step columns");
        }
    }

    /// Number of pantographs with per-step columns.
    pub(super) fn pans_len(&self) -> usize {
        self.pans.len()
    }
}

/// A contact loss seen step by step: its start, the wire's displacement there (for the
/// marker) and the largest head–wire gap so far (m).
#[derive(Clone, Copy, Debug)]
pub(super) struct OpenLoss {
    pub(super) start_s: f64,
    pub(super) wire_displacement_m: f64,
    pub(super) max_gap_m: f64,
}

/// Buffered per-step columns of one pantograph.
#[derive(Default)]
struct PanColumns {
    times: Vec<i64>,
    dists: Vec<i64>,
    raw: Vec<f64>,
    head_mm: Vec<f64>,
    /// On a line of several sections, each section's contact-wire share of the force, at the
    /// steps where that wire is under the head (index = section).
    shares: Vec<ShareColumn>,
    world: PoseColumns,
    close: PoseColumns,
    profile: Vec<[f32; 2]>,
    profile_color: Vec<Color>,
    /// The demo scene: the train's position and the pantograph's arms and bow (4 strips a
    /// step, in the train's frame).
    train: Vec<[f32; 3]>,
    bow: FlatStrips<3>,
}

/// One contact wire's share of a pantograph's force (N), at the steps it is under the head.
#[derive(Default)]
struct ShareColumn {
    times: Vec<i64>,
    dists: Vec<i64>,
    force_n: Vec<f64>,
}

impl ShareColumn {
    fn empty_like(&self) -> Self {
        ShareColumn {
            times: room_for(&self.times),
            dists: room_for(&self.dists),
            force_n: room_for(&self.force_n),
        }
    }
}

/// Entity path of the share of section `section`'s contact wire (0-based; named from 1) in
/// pantograph `i`'s force.
pub(super) fn share_path(i: usize, section: usize) -> String {
    format!(
        "plots/contact_force/{}/section{}_n",
        pan_path(i),
        section + 1
    )
}

/// An empty `Vec` with room for as many items as `v` holds.
fn room_for<T, U>(v: &[U]) -> Vec<T> {
    Vec::with_capacity(v.len())
}

impl PanColumns {
    /// No rows, with room for a block as large as `self` (the next block grows no buffer).
    fn empty_like(&self) -> Self {
        PanColumns {
            times: room_for(&self.times),
            dists: room_for(&self.dists),
            raw: room_for(&self.raw),
            head_mm: room_for(&self.head_mm),
            shares: self.shares.iter().map(ShareColumn::empty_like).collect(),
            world: self.world.empty_like(),
            close: self.close.empty_like(),
            profile: room_for(&self.profile),
            profile_color: room_for(&self.profile_color),
            train: room_for(&self.train),
            bow: self.bow.empty_like(),
        }
    }

    fn send(self, rec: &RecordingStream, i: usize) -> rerun::RecordingStreamResult<()> {
        let p = pan_path(i);
        let tc = || time_columns(&self.times, &self.dists);
        send_scalar_columns(
            rec,
            &format!("plots/contact_force/{p}/raw_n"),
            &self.times,
            &self.dists,
            self.raw,
        )?;
        send_scalar_columns(
            rec,
            &format!("plots/head/{p}/displacement_mm"),
            &self.times,
            &self.dists,
            self.head_mm,
        )?;
        for (k, c) in self.shares.into_iter().enumerate() {
            if !c.times.is_empty() {
                send_scalar_columns(rec, &share_path(i, k), &c.times, &c.dists, c.force_n)?;
            }
        }
        self.world
            .send(rec, &format!("world/pantograph/{p}"), tc())?;
        self.close
            .send(rec, &format!("closeup/{p}/pantograph"), tc())?;
        let rows = self.times.len();
        rec.send_columns(
            format!("profile/pantograph/{p}"),
            tc(),
            Points2D::update_fields()
                .with_positions(self.profile)
                .with_colors(self.profile_color)
                .columns(std::iter::repeat_n(1, rows))?,
        )?;
        rec.send_columns(
            format!("world/trains/{p}"),
            tc(),
            rerun::Transform3D::update_fields()
                .with_many_translation(self.train)
                .columns(std::iter::repeat_n(1, rows))?,
        )?;
        let per_row = self.bow.len() / rows.max(1);
        let mut bow = LineStrips3D::update_fields();
        bow.strips = Some(self.bow.into_batch(LineStrips3D::descriptor_strips())?);
        rec.send_columns(
            format!("world/trains/{p}/pantograph"),
            tc(),
            bow.columns(std::iter::repeat_n(per_row, rows))?,
        )
    }
}

/// Buffered per-step poses of one pantograph in one view.
#[derive(Default)]
struct PoseColumns {
    head: Vec<[f32; 3]>,
    lower: Vec<[f32; 3]>,
    lower_len: Vec<usize>,
    frame: FlatStrips<3>,
    contact: Vec<[f32; 3]>,
    contact_color: Vec<Color>,
}

impl PoseColumns {
    fn empty_like(&self) -> Self {
        PoseColumns {
            head: room_for(&self.head),
            lower: room_for(&self.lower),
            lower_len: room_for(&self.lower_len),
            frame: self.frame.empty_like(),
            contact: room_for(&self.contact),
            contact_color: room_for(&self.contact_color),
        }
    }

    fn push(&mut self, pose: &PantographPose) {
        self.head.push(pose.head);
        self.lower_len.push(pose.lower().len());
        self.lower.extend_from_slice(pose.lower());
        self.frame.push(pose.frame().iter().copied());
        self.contact.push(pose.contact);
        self.contact_color.push(if pose.in_contact {
            COLOR_IN_CONTACT
        } else {
            COLOR_LOSS
        });
    }

    fn send(
        self,
        rec: &RecordingStream,
        base: &str,
        times: [rerun::TimeColumn; 2],
    ) -> rerun::RecordingStreamResult<()> {
        let rows = self.head.len();
        let ones = std::iter::repeat_n(1, rows);
        rec.send_columns(
            format!("{base}/head"),
            times.clone(),
            Boxes3D::update_fields()
                .with_centers(self.head)
                .columns(ones.clone())?,
        )?;
        if !self.lower.is_empty() {
            rec.send_columns(
                format!("{base}/stages"),
                times.clone(),
                Boxes3D::update_fields()
                    .with_centers(self.lower)
                    .columns(self.lower_len.iter().copied())?,
            )?;
        }
        let mut frame = LineStrips3D::update_fields();
        frame.strips = Some(self.frame.into_batch(LineStrips3D::descriptor_strips())?);
        rec.send_columns(
            format!("{base}/frame"),
            times.clone(),
            frame.columns(ones.clone())?,
        )?;
        rec.send_columns(
            format!("{base}/contact_point"),
            times,
            Points3D::update_fields()
                .with_positions(self.contact)
                .with_colors(self.contact_color)
                .columns(ones)?,
        )
    }
}

/// A contact-loss marker on the line and the side profile.
pub(super) struct LossMarker {
    pub(super) start_s: f64,
    pub(super) duration_s: f64,
    pub(super) span: usize,
    pub(super) world: [f32; 3],
    pub(super) profile: [f32; 2],
    pub(super) label: String,
}
