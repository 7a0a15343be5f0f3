//! Tests of the recorder: exit paths, files, sinks.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crossbeam_channel::Sender;

use super::*;
use crate::frames::{
    ContactLossEvent, FinishedRun, Frame, LineGeometry, MAX_STAGES, PantographState, Snapshot,
    StepFrame,
};

/// The temporary files `<name>.XXXXXX.partial` of a destination.
fn partials(path: &Path) -> Vec<PathBuf> {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    std::fs::read_dir(path.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            n.starts_with(&format!("{name}.")) && n.ends_with(".partial")
        })
        .collect()
}

pub(super) fn geometry() -> LineGeometry {
    let n = 3 * 40 + 1; // 3 spans of 20 m, 0.5 m nodes
    let node_x_m: Vec<f64> = (0..n).map(|i| i as f64 * 0.5).collect();
    LineGeometry {
        contact_wire_z_m: vec![5.3; n],
        messenger_z_m: node_x_m
            .iter()
            .map(|x| 6.5 - 0.02 * (x % 20.0) * (20.0 - x % 20.0))
            .collect(),
        node_x_m,
        support_x_m: vec![0.0, 20.0, 40.0, 60.0],
        dropper_node: vec![10, 20, 30, 50, 60, 70, 90, 100, 110],
        dropper_static_force_n: vec![100.0; 9],
        dropper_top_z_m: Vec::new(),
        dropper_section: Vec::new(),
        stitch_wires: Vec::new(),
        stitch_wire_section: Vec::new(),
        dropper_stitch_wire: Vec::new(),
        section_wires: Vec::new(),
        analysis_window_m: [20.0, 40.0],
        pantograph_stages: vec![3, 2],
        pantograph_stage_names: vec![
            vec!["head".into(), "upper".into(), "lower".into()],
            vec!["head".into(), "frame".into()],
        ],
    }
}

pub(super) fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pantocat-record-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::remove_file(&path).ok();
    for p in partials(&path) {
        std::fs::remove_file(p).ok();
    }
    path
}

pub(super) fn options(sink: Sink) -> RecordOptions {
    RecordOptions {
        sink,
        recording_name: "test".into(),
        exaggerate: 20.0,
        case_markdown: "# case".into(),
        demo: false,
        about: Default::default(),
    }
}

/// Sends `steps` steps of two pantographs, a snapshot every 10, one loss, `Finished`.
fn send_run(tx: &Sender<Frame>, steps: u64) {
    send_run_losing_at(tx, steps, 20);
}

/// [`send_run`] with the loss from step `loss` to `loss + 5` (1 ms steps, 10 m/s).
fn send_run_losing_at(tx: &Sender<Frame>, steps: u64, loss: u64) {
    let n = geometry().node_x_m.len();
    for step in 0..steps {
        let t = step as f64 * 1e-3;
        let mut f = StepFrame {
            step,
            time_s: t,
            pantograph_count: 2,
            ..Default::default()
        };
        for (i, p) in f.pantographs.iter_mut().take(2).enumerate() {
            let mut d = [0.0; MAX_STAGES];
            d[..3].copy_from_slice(&[0.03, 0.02, 0.01]);
            *p = PantographState {
                x_m: 5.0 + 20.0 * i as f64 + 10.0 * t,
                contact_force_n: if (loss..loss + 5).contains(&step) {
                    0.0
                } else {
                    100.0
                },
                wire_displacement_m: 0.03,
                stage_displacement_m: d,
                nearest_support: 0,
                nearest_support_uplift_m: 0.01,
                ..Default::default()
            };
        }
        tx.send(Frame::Step(f)).unwrap();
        if step % 10 == 0 {
            tx.send(Frame::Snapshot(Snapshot {
                step,
                time_s: t,
                contact_wire_m: vec![0.01; n],
                messenger_m: vec![0.005; n],
                dropper_force_n: vec![50.0; 9],
                dropper_slack: (0..9).map(|j| j == 4).collect(),
                section_wires_m: Vec::new(),
                stitch_wires_m: Vec::new(),
            }))
            .unwrap();
        }
        if step == loss + 5 {
            let (t0, t1) = (loss as f64 * 1e-3, (loss + 5) as f64 * 1e-3);
            tx.send(Frame::ContactLoss(ContactLossEvent {
                pantograph: 0,
                start_s: t0,
                end_s: t1,
                start_m: 5.0 + 10.0 * t0,
                end_m: 5.0 + 10.0 * t1,
                overlap: None,
            }))
            .unwrap();
        }
    }
    tx.send(Frame::Finished(Box::new(FinishedRun {
        report_text: "report".into(),
        filtered_force_n: vec![vec![100.0; steps as usize]; 2],
        time_s: (0..steps).map(|s| s as f64 * 1e-3).collect(),
        stopped_early: None,
        summary: None,
        envelope: None,
    })))
    .unwrap();
}

fn has_footer(path: &Path) -> bool {
    let bytes = std::fs::read(path).unwrap();
    bytes.len() > 16
        && bytes[bytes.len() - 16..]
            .windows(8)
            .any(|w| w == b"RRF2FOOT")
}

#[test]
fn save_finish_writes_a_complete_file() {
    let path = temp_path("finish.rrd");
    let rec = Recorder::start(geometry(), options(Sink::Save(path.clone()))).unwrap();
    assert!(partials(&path).len() == 1 && !path.exists());
    let tx = rec.sender();
    let sim = std::thread::spawn(move || send_run(&tx, 3000));
    sim.join().unwrap();
    let stats = rec.finish().unwrap();
    assert_eq!((stats.frames, stats.snapshots), (3000, 300));
    assert_eq!(stats.path.as_deref(), Some(path.as_path()));
    assert!(partials(&path).is_empty());
    assert!(has_footer(&path), "no RRD footer");
}

#[test]
fn fail_still_finalises() {
    let path = temp_path("fail.rrd");
    let rec = Recorder::start(geometry(), options(Sink::Save(path.clone()))).unwrap();
    send_run(&rec.sender(), 100);
    let stats = rec.fail("diverged").unwrap();
    assert_eq!(stats.frames, 100);
    assert!(has_footer(&path));
}

#[test]
fn drop_keeps_the_partial_file_finalised() {
    let path = temp_path("dropped.rrd");
    let rec = Recorder::start(geometry(), options(Sink::Save(path.clone()))).unwrap();
    send_run(&rec.sender(), 100);
    drop(rec);
    assert!(!path.exists());
    let kept = partials(&path);
    assert_eq!(kept.len(), 1);
    assert!(has_footer(&kept[0]));
}

#[test]
fn drop_does_not_wait_forever_for_a_live_sender() {
    let path = temp_path("stuck.rrd");
    let rec = Recorder::start(geometry(), options(Sink::Save(path.clone()))).unwrap();
    let tx = rec.sender(); // kept alive on purpose
    send_run(&tx, 10);
    let t = Instant::now();
    drop(rec);
    assert!(t.elapsed() < Duration::from_secs(20));
    let kept = partials(&path);
    assert_eq!(kept.len(), 1);
    assert!(has_footer(&kept[0]));
    assert!(tx.send(Frame::Step(StepFrame::default())).is_err());
}

#[test]
fn connect_without_a_viewer_does_not_block() {
    // A port that nobody listens on.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let t = Instant::now();
    // asked for plainly, a viewer that is not there is an error before the run
    let e = Recorder::start(geometry(), options(Sink::Connect(url.clone())));
    assert!(e.is_err_and(|e| e.exit_code() == 1 && e.to_string().contains("--best-effort")));
    let best_effort = Sink::BestEffort(Box::new(Sink::Connect(url)));
    let rec = Recorder::start(geometry(), options(best_effort)).unwrap();
    send_run(&rec.sender(), 20_000);
    let stats = rec.finish().unwrap();
    assert_eq!(stats.frames, 20_000);
    assert!(t.elapsed() < Duration::from_secs(15), "{:?}", t.elapsed());
}

#[test]
fn bad_input_is_an_error() {
    let mut g = geometry();
    g.contact_wire_z_m.pop();
    let e = Recorder::start(g, options(Sink::Save(temp_path("bad.rrd"))));
    assert!(e.is_err());
    let e = Recorder::start(
        geometry(),
        options(Sink::Connect("http://example.com/catalog".into())),
    );
    assert!(e.is_err());
    let e = Recorder::start(
        geometry(),
        options(Sink::Save(PathBuf::from("/nonexistent-dir/x.rrd"))),
    );
    let e = e.err().unwrap();
    assert!(e.to_string().contains("does not exist"), "{e}");
    assert_eq!(e.exit_code(), 2);
    let e = Recorder::start(geometry(), options(Sink::Connect("not a url".into())));
    assert_eq!(e.err().unwrap().field(), Some("--connect"));
}

/// A writer that fails like a full disk after `room` bytes.
struct FullDisk {
    room: usize,
}

impl std::io::Write for FullDisk {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.room == 0 {
            return Err(std::io::Error::from_raw_os_error(28)); // ENOSPC
        }
        let n = buf.len().min(self.room);
        self.room -= n;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl file_sink::Durable for FullDisk {
    fn sync(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_full_disk_is_reported_as_such() {
    let (sink, state) = file_sink::FileSink::new(FullDisk { room: 100_000 }).unwrap();
    let rec = super::custom_stream(RecordingStreamBuilder::new("t"), Box::new(sink)).unwrap();
    for i in 0..20_000 {
        rec.set_time_sequence("i", i);
        rec.log("x", &rerun::Scalars::new([i as f64])).unwrap();
    }
    let e = rec.flush_with_timeout(Duration::from_secs(30)).unwrap_err();
    assert!(e.to_string().contains("no space left on device"), "{e}");
    drop(rec);
    let text = file_sink::state_error(&state).expect("the error is kept");
    assert!(text.contains("no space left on device"), "{text}");
}

/// A saved recording read back: its description, and its losses as the event log holds them
/// (the one loss `send_run` sends, on pantograph 1 at 5.2 m, before the window [20, 40] m).
#[test]
fn a_saved_recording_reads_back_its_description_and_losses() {
    let path = temp_path("readback.rrd");
    let rec = Recorder::start(geometry(), options(Sink::Save(path.clone()))).unwrap();
    send_run(&rec.sender(), 300);
    rec.finish().unwrap();
    let file = RrdFile::load(&path, "").unwrap();
    let info = file.info().unwrap().expect("a description");
    assert_eq!(info.line_m, [0.0, 60.0]);
    assert_eq!(info.window_m, [20.0, 40.0]);
    assert_eq!((info.spans, info.pantographs), (3, 2));
    let run = info.run.expect("completed when the run ended");
    assert!((run.end_s - 0.299).abs() < 1e-12);
    let losses = file.contact_losses().unwrap();
    assert_eq!(losses.len(), 1);
    let (p, e) = &losses[0];
    assert_eq!(*p, 0);
    assert_eq!(
        (e.start_s, e.end_s, e.start_m, e.end_m),
        (0.020, 0.025, 5.2, 5.25)
    );
    assert!(!e.in_window);
    // span 1 (0–20 m), nearest dropper D1 at node 10 = 5 m
    assert_eq!((e.span, e.dropper), (1, 1));
    assert!((e.dropper_offset_m - 0.2).abs() < 1e-12);
    // the steps 20–24 of send_run are the loss: wire 0.03 m above the reference, head 0.03
    assert!((e.max_gap_mm - 0.0).abs() < 1e-9, "{}", e.max_gap_mm);
}

/// `serve --at-worst` sends the recording reordered, not changed: the layout first, then the
/// static data, then the data from the loop's start on, then the earlier data; every row of
/// every entity is there once, and the file's own layouts are left out.
#[cfg(feature = "web")]
#[test]
fn focused_messages_start_at_the_loop_and_keep_every_row() {
    use rerun::external::re_log_types::{LogMsg, StoreKind};
    let path = temp_path("focused.rrd");
    let rec = Recorder::start(geometry(), options(Sink::Save(path.clone()))).unwrap();
    send_run(&rec.sender(), 3000);
    rec.finish().unwrap();
    let file = RrdFile::load(&path, "").unwrap();
    let rows = |msgs: &[LogMsg]| {
        let mut n: std::collections::BTreeMap<String, usize> = Default::default();
        for m in msgs {
            if let LogMsg::ArrowMsg(s, a) = m
                && s.kind() == StoreKind::Recording
            {
                let c = rerun::log::Chunk::from_arrow_msg(a).unwrap();
                *n.entry(c.entity_path().to_string()).or_default() += c.num_rows();
            }
        }
        n
    };
    let (msgs, focus) = serve::focused_messages(&file, serve::ServeLayout::AtWorst).unwrap();
    assert_eq!(rows(&msgs), rows(&file.messages), "every row, once");
    // the loss is at 0.020–0.025 s: the loop from 0 (0.020 − 0.25, clamped) to 0.775 s
    assert_eq!(focus.loop_ns, (0, 775_000_000));
    let first_temporal = msgs.iter().position(|m| match m {
        LogMsg::ArrowMsg(s, a) if s.kind() == StoreKind::Recording => {
            rerun::log::Chunk::from_arrow_msg(a)
                .unwrap()
                .timelines()
                .contains_key(&TIMELINE_SIM_TIME.into())
        }
        _ => false,
    });
    let activation = msgs
        .iter()
        .position(|m| matches!(m, LogMsg::BlueprintActivationCommand(_)))
        .unwrap();
    assert!(
        activation < first_temporal.unwrap(),
        "the layout before the data"
    );
    let blueprints = msgs
        .iter()
        .filter(|m| matches!(m, LogMsg::BlueprintActivationCommand(_)))
        .count();
    assert_eq!(blueprints, 1, "only the new layout is activated");
    // a loss at 2.0 s: the loop from 1.75 s; the first data sent start there
    let path = temp_path("focused-late.rrd");
    let rec = Recorder::start(geometry(), options(Sink::Save(path.clone()))).unwrap();
    send_run_losing_at(&rec.sender(), 3000, 2000);
    rec.finish().unwrap();
    let file = RrdFile::load(&path, "").unwrap();
    let (msgs, focus) = serve::focused_messages(&file, serve::ServeLayout::AtWorst).unwrap();
    assert_eq!(rows(&msgs), rows(&file.messages));
    assert_eq!(focus.loop_ns, (1_750_000_000, 2_755_000_000));
    let times: Vec<i64> = msgs
        .iter()
        .filter_map(|m| match m {
            LogMsg::ArrowMsg(s, a) if s.kind() == StoreKind::Recording => {
                let c = rerun::log::Chunk::from_arrow_msg(a).unwrap();
                let t = c
                    .timelines()
                    .get(&TIMELINE_SIM_TIME.into())?
                    .times_raw()
                    .to_vec();
                t.into_iter().min()
            }
            _ => None,
        })
        .collect();
    assert!(
        times[0] >= focus.loop_ns.0,
        "the first data sent start at the loop: {}",
        times[0]
    );
    let back = times.iter().position(|&t| t < focus.loop_ns.0).unwrap();
    assert!(times[..back].iter().all(|&t| t >= focus.loop_ns.0));
    assert!(
        times[back..].iter().all(|&t| t < focus.loop_ns.0),
        "then only the earlier data"
    );
}
