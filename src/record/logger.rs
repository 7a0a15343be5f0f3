//! The recorder thread: turns [`Frame`]s into Rerun calls (per-step columns, per-snapshot
//! wire shapes, events, the end-of-run series and report).

use std::sync::Arc;

use crossbeam_channel::Receiver;
use rerun::{
    Boxes3D, Color, LineStrips3D, Points3D, RecordingStream, Scalars, TextDocument, TextLog,
    TimeCell,
};

use crate::frames::{ContactLossEvent, FinishedRun, Frame, MAX_PANTOGRAPHS, Snapshot, StepFrame};

use super::scene::*;
use super::static_scene::check;
use super::{PANTOGRAPH_VISUAL_PERIOD_S, SCALAR_BATCH_ROWS, TIMELINE_DISTANCE, TIMELINE_SIM_TIME};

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
    rec: RecordingStream,
    scene: Arc<Scene>,
    outcome: Outcome,
    /// Latest step frame, and whether its pose was logged.
    last_step: Option<StepFrame>,
    last_step_logged: bool,
    next_visual_ns: i64,
    /// Per-step history of (sim_time ns, distance mm), for events and the filtered force.
    history: Vec<(i64, i64)>,
    // Scalar column buffers (row width = `width`).
    width: usize,
    buf_time: Vec<i64>,
    buf_dist: Vec<i64>,
    buf_raw: Vec<f64>,
    buf_head: Vec<f64>,
    buf_uplift: Vec<f64>,
    /// Per pantograph: buffered world poses, sent as columns with the scalars.
    poses: Vec<PoseColumns>,
    /// Per pantograph: (time, wire displacement) where the current loss started, and where
    /// the last finished one started (the event arrives when the loss ends).
    loss_start: [Option<(f64, f64)>; MAX_PANTOGRAPHS],
    loss_done: [Option<(f64, f64)>; MAX_PANTOGRAPHS],
    /// Contact-loss markers logged so far: (start_s, position, label).
    markers: Vec<(f64, [f32; 3], String)>,
}

impl Logger {
    pub(super) fn new(rec: RecordingStream, scene: Arc<Scene>) -> Logger {
        let width = scene.pantograph_count();
        let cap = SCALAR_BATCH_ROWS * width;
        Logger {
            rec,
            scene,
            outcome: Outcome::default(),
            last_step: None,
            last_step_logged: true,
            next_visual_ns: i64::MIN,
            history: Vec::new(),
            width,
            buf_time: Vec::with_capacity(SCALAR_BATCH_ROWS),
            buf_dist: Vec::with_capacity(SCALAR_BATCH_ROWS),
            buf_raw: Vec::with_capacity(cap),
            buf_head: Vec::with_capacity(cap),
            buf_uplift: Vec::with_capacity(cap),
            poses: (0..MAX_PANTOGRAPHS)
                .map(|_| PoseColumns::default())
                .collect(),
            loss_start: [None; MAX_PANTOGRAPHS],
            loss_done: [None; MAX_PANTOGRAPHS],
            markers: Vec::new(),
        }
    }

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
        self.end_of_stream();
        self.outcome
    }

    fn check(&mut self, res: rerun::RecordingStreamResult<()>, what: &str) {
        check(res, what, &mut self.outcome.log_errors);
    }

    fn set_time(&self, time_ns: i64, distance_mm: Option<i64>) {
        self.rec
            .set_time(TIMELINE_SIM_TIME, TimeCell::from_duration_nanos(time_ns));
        if let Some(d) = distance_mm {
            self.rec.set_time_sequence(TIMELINE_DISTANCE, d);
        }
    }

    /// Distance of pantograph 0 at a simulated time (from the step history).
    fn distance_at(&self, time_ns: i64) -> Option<i64> {
        if self.history.is_empty() {
            return None;
        }
        let i = self.history.partition_point(|&(t, _)| t <= time_ns);
        Some(self.history[i.saturating_sub(1)].1)
    }

    fn frame(&mut self, frame: Frame) {
        match frame {
            Frame::Step(step) => self.step(step),
            Frame::Snapshot(snap) => self.snapshot(&snap),
            Frame::ContactLoss(ev) => self.contact_loss(&ev),
            Frame::Finished(f) => self.finished(&f),
        }
    }

    fn step(&mut self, f: StepFrame) {
        self.outcome.frames += 1;
        let count = f.pantograph_count.clamp(1, MAX_PANTOGRAPHS);
        let t = ns(f.time_s);
        let d = mm(f.pantographs[0].x_m);
        self.history.push((t, d));
        self.outcome.last_time_ns = Some(t);
        self.outcome.last_distance_mm = Some(d);

        // Track the start of contact-loss intervals (for the marker height).
        for (i, p) in f.pantographs[..count].iter().enumerate() {
            if p.contact_force_n <= 0.0 {
                if self.loss_start[i].is_none() {
                    self.loss_start[i] = Some((f.time_s, p.wire_displacement_m));
                }
            } else if let Some(started) = self.loss_start[i].take() {
                self.loss_done[i] = Some(started);
            }
        }

        // Scalars, buffered into columns.
        if count != self.width {
            self.flush_columns();
            self.width = count;
        }
        self.buf_time.push(t);
        self.buf_dist.push(d);
        for p in &f.pantographs[..count] {
            self.buf_raw.push(p.contact_force_n);
            self.buf_head.push(p.stage_displacement_m[0] * 1e3);
            self.buf_uplift.push(p.nearest_support_uplift_m * 1e3);
        }
        if self.buf_time.len() >= SCALAR_BATCH_ROWS {
            self.flush_columns();
        }

        // Pantograph poses, possibly decimated.
        self.last_step = Some(f);
        self.last_step_logged = false;
        if t >= self.next_visual_ns {
            self.next_visual_ns = t.saturating_add(ns(PANTOGRAPH_VISUAL_PERIOD_S));
            self.push_world_poses(&f, t, d);
            self.last_step_logged = true;
        }
    }

    fn push_world_poses(&mut self, f: &StepFrame, t: i64, d: i64) {
        let count = f.pantograph_count.clamp(1, MAX_PANTOGRAPHS);
        for i in 0..count {
            let pose = self.scene.pantograph(i, &f.pantographs[i], WORLD);
            let b = &mut self.poses[i];
            b.times.push(t);
            b.dists.push(d);
            b.head.push(pose.head);
            b.lower_len.push(pose.lower.len());
            b.lower.extend_from_slice(&pose.lower);
            b.frame.push(pose.frame);
            b.contact.push(pose.contact);
            b.contact_color.push(if pose.in_contact {
                COLOR_IN_CONTACT
            } else {
                COLOR_LOSS
            });
        }
    }

    fn flush_poses(&mut self) {
        for i in 0..self.poses.len() {
            if self.poses[i].times.is_empty() {
                continue;
            }
            let b = std::mem::take(&mut self.poses[i]);
            let r = b.send(&self.rec, &format!("world/pantograph/{i}"));
            self.check(r, "pantograph poses");
        }
    }

    /// Logs the pantographs within `window` of `dx` at the current time (close-up).
    fn log_pantographs(&mut self, f: &StepFrame, prefix: &str, at: Place, window: f64) {
        let count = f.pantograph_count.clamp(1, MAX_PANTOGRAPHS);
        for i in 0..count {
            let p = &f.pantographs[i];
            if (p.x_m - at.dx).abs() > window {
                continue;
            }
            let pose = self.scene.pantograph(i, p, at);
            let base = format!("{prefix}/pantograph/{i}");
            let r = self.rec.log(
                format!("{base}/head"),
                &Boxes3D::update_fields().with_centers([pose.head]),
            );
            self.check(r, "pantograph head");
            if !pose.lower.is_empty() {
                let r = self.rec.log(
                    format!("{base}/stages"),
                    &Boxes3D::update_fields().with_centers(pose.lower),
                );
                self.check(r, "pantograph stages");
            }
            let r = self.rec.log(
                format!("{base}/frame"),
                &LineStrips3D::update_fields().with_strips([pose.frame]),
            );
            self.check(r, "pantograph frame");
            let color = if pose.in_contact {
                COLOR_IN_CONTACT
            } else {
                COLOR_LOSS
            };
            let r = self.rec.log(
                format!("{base}/contact_point"),
                &Points3D::update_fields()
                    .with_positions([pose.contact])
                    .with_colors([color]),
            );
            self.check(r, "contact point");
        }
    }

    /// Sends the buffered per-step columns (scalars and world poses).
    fn flush_columns(&mut self) {
        self.flush_poses();
        let rows = self.buf_time.len();
        if rows == 0 {
            return;
        }
        let width = self.width;
        let series: [(&str, Vec<f64>); 3] = [
            ("plots/contact_force/raw", std::mem::take(&mut self.buf_raw)),
            (
                "plots/head/displacement_mm",
                std::mem::take(&mut self.buf_head),
            ),
            (
                "plots/uplift/nearest_support_mm",
                std::mem::take(&mut self.buf_uplift),
            ),
        ];
        for (path, values) in series {
            let r = send_scalar_columns(
                &self.rec,
                path,
                &self.buf_time,
                &self.buf_dist,
                values,
                width,
            );
            self.check(r, path);
        }
        self.buf_time.clear();
        self.buf_dist.clear();
        let cap = SCALAR_BATCH_ROWS * width;
        self.buf_raw.reserve(cap);
        self.buf_head.reserve(cap);
        self.buf_uplift.reserve(cap);
    }

    fn snapshot(&mut self, s: &Snapshot) {
        self.outcome.snapshots += 1;
        let scene = Arc::clone(&self.scene);
        let g = &scene.g;
        let t = ns(s.time_s);
        let d = self.last_step.map(|f| mm(f.pantographs[0].x_m));
        self.set_time(t, d);
        let all = 0..g.node_x_m.len();

        let cw = scene.wire(
            &g.contact_wire_z_m,
            Some(&s.contact_wire_m),
            all.clone(),
            WORLD,
        );
        let r = self.rec.log(
            "world/catenary/contact_wire",
            &LineStrips3D::update_fields().with_strips([cw]),
        );
        self.check(r, "contact wire");
        let mw = scene.wire(&g.messenger_z_m, Some(&s.messenger_m), all.clone(), WORLD);
        let r = self.rec.log(
            "world/catenary/messenger_wire",
            &LineStrips3D::update_fields().with_strips([mw]),
        );
        self.check(r, "messenger wire");
        let (strips, colors) = scene.droppers(Some(s), &all, WORLD);
        let r = self.rec.log(
            "world/catenary/droppers",
            &LineStrips3D::update_fields()
                .with_strips(strips)
                .with_colors(colors),
        );
        self.check(r, "droppers");

        // Close-up around pantograph 0, in coordinates relative to its contact point.
        let Some(step) = self.last_step else {
            return;
        };
        let xh = step.pantographs[0].x_m;
        let h = CLOSEUP_HALF_WIDTH_M;
        let range = scene.node_range(xh - h, xh + h);
        let near = Place::closeup(xh);
        let cw = scene.wire(
            &g.contact_wire_z_m,
            Some(&s.contact_wire_m),
            range.clone(),
            near,
        );
        let r = self.rec.log(
            "closeup/catenary/contact_wire",
            &LineStrips3D::update_fields().with_strips([cw]),
        );
        self.check(r, "close-up contact wire");
        let mw = scene.wire(&g.messenger_z_m, Some(&s.messenger_m), range.clone(), near);
        let r = self.rec.log(
            "closeup/catenary/messenger_wire",
            &LineStrips3D::update_fields().with_strips([mw]),
        );
        self.check(r, "close-up messenger wire");
        let (strips, colors) = scene.droppers(Some(s), &range, near);
        let r = self.rec.log(
            "closeup/catenary/droppers",
            &LineStrips3D::update_fields()
                .with_strips(strips)
                .with_colors(colors),
        );
        self.check(r, "close-up droppers");
        let r = self.rec.log(
            "closeup/catenary/undeformed",
            &LineStrips3D::update_fields().with_strips([
                scene.wire(&g.contact_wire_z_m, None, range.clone(), near),
                scene.wire(&g.messenger_z_m, None, range.clone(), near),
            ]),
        );
        self.check(r, "close-up undeformed wires");
        let supports: Vec<(usize, f64)> = g
            .support_x_m
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, x)| (x - xh).abs() <= h)
            .collect();
        let r = self.rec.log(
            "closeup/supports",
            &LineStrips3D::update_fields()
                .with_strips(supports.iter().map(|&(_, x)| scene.support(x, near)))
                .with_labels(supports.iter().map(|&(i, _)| format!("M{}", i + 1))),
        );
        self.check(r, "close-up supports");
        self.log_pantographs(&step, "closeup", near, h);
    }

    fn contact_loss(&mut self, ev: &ContactLossEvent) {
        let scene = Arc::clone(&self.scene);
        let t = ns(ev.start_s);
        let d = self.distance_at(t).or(Some(mm(ev.start_m)));
        self.set_time(t, d);
        let text = format!(
            "contact loss, pantograph {}: t = {:.4} s, x = {:.2} m, for {:.2} ms ({:.2} m, to x = {:.2} m)",
            ev.pantograph,
            ev.start_s,
            ev.start_m,
            ev.duration_s() * 1e3,
            ev.end_m - ev.start_m,
            ev.end_m
        );
        let values = rerun::AnyValues::default()
            .with_component_from_data("pantograph", arrow_u32(ev.pantograph as u32))
            .with_component_from_data("start_s", arrow_f64(ev.start_s))
            .with_component_from_data("end_s", arrow_f64(ev.end_s))
            .with_component_from_data("start_m", arrow_f64(ev.start_m))
            .with_component_from_data("end_m", arrow_f64(ev.end_m));
        let r = self.rec.log(
            "events/contact_loss",
            &[
                &TextLog::new(text).with_level(rerun::TextLogLevel::WARN)
                    as &dyn rerun::AsComponents,
                &values,
            ],
        );
        self.check(r, "contact-loss event");

        // Marker on the deformed contact wire where the loss started.
        let i = ev.pantograph.min(MAX_PANTOGRAPHS - 1);
        let w = [self.loss_done[i], self.loss_start[i]]
            .into_iter()
            .flatten()
            .filter(|&(t0, _)| (t0 - ev.start_s).abs() < 0.01)
            .min_by(|a, b| {
                (a.0 - ev.start_s)
                    .abs()
                    .total_cmp(&(b.0 - ev.start_s).abs())
            })
            .map(|(_, w)| w)
            .or_else(|| {
                // no matching interval seen: the last wire displacement under this pantograph
                self.last_step
                    .filter(|f| ev.pantograph < f.pantograph_count)
                    .and_then(|f| f.pantographs.get(ev.pantograph).copied())
                    .map(|p| p.wire_displacement_m)
            })
            .unwrap_or(0.0);
        let pos = [
            ev.start_m as f32,
            0.0,
            (scene.zc(ev.start_m) + scene.k * w) as f32,
        ];
        let label = format!(
            "loss P{} {:.1} ms @ {:.1} m",
            ev.pantograph,
            ev.duration_s() * 1e3,
            ev.start_m
        );
        self.markers.push((ev.start_s, pos, label));
        let (pos, labels): (Vec<[f32; 3]>, Vec<String>) = self
            .markers
            .iter()
            .filter(|m| m.0 <= ev.start_s)
            .map(|m| (m.1, m.2.clone()))
            .unzip();
        let r = self.rec.log(
            "world/events/contact_loss",
            &Points3D::update_fields()
                .with_positions(pos)
                .with_labels(labels),
        );
        self.check(r, "contact-loss marker");
    }

    fn finished(&mut self, f: &FinishedRun) {
        self.flush_columns();
        let np = f.filtered_force_n.len().clamp(0, MAX_PANTOGRAPHS);
        if np > 0 {
            let rows = f
                .filtered_force_n
                .iter()
                .take(np)
                .map(Vec::len)
                .chain([f.time_s.len()])
                .min()
                .unwrap_or(0);
            let times: Vec<i64> = f.time_s[..rows].iter().map(|&t| ns(t)).collect();
            let dists: Vec<i64> = times
                .iter()
                .map(|&t| self.distance_at(t).unwrap_or(0))
                .collect();
            let mut values = Vec::with_capacity(rows * np);
            for r in 0..rows {
                for series in f.filtered_force_n.iter().take(np) {
                    values.push(series[r]);
                }
            }
            let r = send_scalar_columns(
                &self.rec,
                "plots/contact_force/filtered",
                &times,
                &dists,
                values,
                np,
            );
            self.check(r, "filtered force");
        }
        let r = self.rec.log_static(
            "report",
            &TextDocument::from_markdown(format!("```text\n{}\n```\n", f.report_text)),
        );
        self.check(r, "report");
        if let Some(reason) = &f.stopped_early {
            if let Some(t) = self.outcome.last_time_ns {
                self.set_time(t, self.outcome.last_distance_mm);
            }
            let r = self.rec.log(
                "events/run",
                &TextLog::new(format!("run stopped early: {reason}"))
                    .with_level(rerun::TextLogLevel::ERROR),
            );
            self.check(r, "stopped-early message");
        }
    }

    fn end_of_stream(&mut self) {
        self.flush_columns();
        if !self.last_step_logged
            && let Some(f) = self.last_step
        {
            self.push_world_poses(&f, ns(f.time_s), mm(f.pantographs[0].x_m));
            self.last_step_logged = true;
            self.flush_columns();
        }
    }
}

/// Buffered per-step poses of one pantograph (world view).
#[derive(Default)]
struct PoseColumns {
    times: Vec<i64>,
    dists: Vec<i64>,
    head: Vec<[f32; 3]>,
    lower: Vec<[f32; 3]>,
    lower_len: Vec<usize>,
    frame: Vec<Vec<[f32; 3]>>,
    contact: Vec<[f32; 3]>,
    contact_color: Vec<Color>,
}

impl PoseColumns {
    fn send(self, rec: &RecordingStream, base: &str) -> rerun::RecordingStreamResult<()> {
        let rows = self.times.len();
        let ones = std::iter::repeat_n(1, rows);
        rec.send_columns(
            format!("{base}/head"),
            time_columns(&self.times, &self.dists),
            Boxes3D::update_fields()
                .with_centers(self.head)
                .columns(ones.clone())?,
        )?;
        if !self.lower.is_empty() {
            rec.send_columns(
                format!("{base}/stages"),
                time_columns(&self.times, &self.dists),
                Boxes3D::update_fields()
                    .with_centers(self.lower)
                    .columns(self.lower_len.iter().copied())?,
            )?;
        }
        rec.send_columns(
            format!("{base}/frame"),
            time_columns(&self.times, &self.dists),
            LineStrips3D::update_fields()
                .with_strips(self.frame)
                .columns(ones.clone())?,
        )?;
        rec.send_columns(
            format!("{base}/contact_point"),
            time_columns(&self.times, &self.dists),
            Points3D::update_fields()
                .with_positions(self.contact)
                .with_colors(self.contact_color)
                .columns(ones)?,
        )
    }
}

fn time_columns(times_ns: &[i64], dists_mm: &[i64]) -> [rerun::TimeColumn; 2] {
    [
        rerun::TimeColumn::new_duration_nanos(TIMELINE_SIM_TIME, times_ns.iter().copied()),
        rerun::TimeColumn::new_sequence(TIMELINE_DISTANCE, dists_mm.iter().copied()),
    ]
}

fn arrow_f64(v: f64) -> rerun::external::arrow::array::ArrayRef {
    Arc::new(rerun::external::arrow::array::Float64Array::from(vec![v]))
}

fn arrow_u32(v: u32) -> rerun::external::arrow::array::ArrayRef {
    Arc::new(rerun::external::arrow::array::UInt32Array::from(vec![v]))
}

/// One chunk of `values.len() / width` rows of `width` scalars each, on both timelines.
fn send_scalar_columns(
    rec: &RecordingStream,
    path: &str,
    times_ns: &[i64],
    dists_mm: &[i64],
    values: Vec<f64>,
    width: usize,
) -> rerun::RecordingStreamResult<()> {
    let rows = times_ns.len();
    debug_assert_eq!(values.len(), rows * width);
    let columns = Scalars::new(values).columns(std::iter::repeat_n(width, rows))?;
    rec.send_columns(path, time_columns(times_ns, dists_mm), columns)
}
