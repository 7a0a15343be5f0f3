//! Records a synthetic but plausible run through `pantocat::record`, without the simulation.
//!
//! ```text
//! cargo run --release --example record_synthetic -- out.rrd [--csv out.csv] [--json out.json]
//!     [--steps N] [--no-record] [--spawn | --connect URL] [--sim-us MICROSECONDS]
//!     [--fail | --stop-early | --panic]
//! ```
//!
//! 10 spans × 60 m, 0.25 m nodes, 9 droppers per span, contact wire at 5.3 m, messenger 1.2 m
//! above at the supports with a parabolic sag; one 2-stage pantograph at 300 km/h, dt = 0.5 ms,
//! 12 000 steps; a fake contact force (120 N ± noise, a few intervals at 0 N with
//! `ContactLoss` events), 20 Hz snapshots with a bump travelling under the head, then
//! `Finished`. `--csv`/`--json` write the per-step series and the events the way the real run
//! does, for `tests/e2e/check_rrd.py`. `--sim-us` burns that much CPU per step to stand in
//! for the simulation (default 0); `--no-record` runs the same loop without a recorder.
//! Exit paths: `--fail` ends with `Recorder::fail`, `--stop-early` sends a `Finished` with
//! `stopped_early`, `--panic` panics after the loop (the `Drop` guard keeps `OUT.rrd.XXXXXX.partial`).

use std::io::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use pantocat::frames::{
    ContactLossEvent, FinishedRun, Frame, LineGeometry, MAX_PANTOGRAPHS, PantographState, Snapshot,
    StepFrame,
};
use pantocat::record::{RecordOptions, Recorder, Sink};

const SPANS: usize = 10;
const SPAN_M: f64 = 60.0;
const DX_M: f64 = 0.25;
const DROPPERS_M: [f64; 9] = [5.0, 10.5, 17.0, 23.5, 30.0, 36.5, 43.0, 49.5, 55.0];
const Z_CW: f64 = 5.3;
const ENCUMBRANCE: f64 = 1.2;
const MESSENGER_SAG: f64 = 0.7;
const SPEED_MS: f64 = 300.0 / 3.6;
const DT_S: f64 = 0.5e-3;
const X0_M: f64 = 40.0;
const SNAPSHOT_EVERY: u64 = 100; // 20 Hz at 0.5 ms
const K_CONTACT: f64 = 50_000.0;
/// Intervals of the fake force forced to 0 N: (start time, duration) in seconds.
const LOSSES: [(f64, f64); 4] = [
    (1.2003, 0.0060),
    (2.5001, 0.0025),
    (3.1002, 0.0035),
    (4.7504, 0.0080),
];

struct Args {
    rrd: Option<PathBuf>,
    csv: Option<PathBuf>,
    json: Option<PathBuf>,
    steps: u64,
    sink: Option<Sink>,
    sim_us: u64,
    fail: bool,
    stop_early: bool,
    panic: bool,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        rrd: None,
        csv: None,
        json: None,
        steps: 12_000,
        sink: None,
        sim_us: 0,
        fail: false,
        stop_early: false,
        panic: false,
    };
    let mut no_record = false;
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match arg.as_str() {
            "--csv" => a.csv = Some(value("--csv")?.into()),
            "--json" => a.json = Some(value("--json")?.into()),
            "--steps" => {
                a.steps = value("--steps")?
                    .parse()
                    .map_err(|e| format!("--steps: {e}"))?
            }
            "--sim-us" => {
                a.sim_us = value("--sim-us")?
                    .parse()
                    .map_err(|e| format!("--sim-us: {e}"))?
            }
            "--spawn" => a.sink = Some(Sink::Spawn),
            "--connect" => a.sink = Some(Sink::Connect(value("--connect")?)),
            "--no-record" => no_record = true,
            "--fail" => a.fail = true,
            "--stop-early" => a.stop_early = true,
            "--panic" => a.panic = true,
            "-h" | "--help" => {
                return Err(
                    "usage: record_synthetic [OUT.rrd] [--csv F] [--json F] [--steps N] \
                            [--sim-us US] [--spawn | --connect URL] [--no-record] \
                            [--fail | --stop-early | --panic]"
                        .into(),
                );
            }
            s if s.starts_with("--") => return Err(format!("unknown option {s}")),
            s => a.rrd = Some(s.into()),
        }
    }
    if no_record {
        a.sink = None;
        a.rrd = None;
    } else if a.sink.is_none() {
        a.sink = Some(Sink::Save(a.rrd.clone().ok_or("no output file given")?));
    }
    Ok(a)
}

fn geometry() -> LineGeometry {
    let n = (SPANS as f64 * SPAN_M / DX_M).round() as usize + 1;
    let node_x_m: Vec<f64> = (0..n).map(|i| i as f64 * DX_M).collect();
    let contact_wire_z_m = vec![Z_CW; n];
    let messenger_z_m = node_x_m
        .iter()
        .map(|&x| {
            let s = x.rem_euclid(SPAN_M);
            Z_CW + ENCUMBRANCE - 4.0 * MESSENGER_SAG * s * (SPAN_M - s) / (SPAN_M * SPAN_M)
        })
        .collect();
    let mut dropper_node = Vec::new();
    for span in 0..SPANS {
        for d in DROPPERS_M {
            dropper_node.push(((span as f64 * SPAN_M + d) / DX_M).round() as usize);
        }
    }
    let dropper_static_force_n = vec![150.0; dropper_node.len()];
    LineGeometry {
        node_x_m,
        contact_wire_z_m,
        messenger_z_m,
        support_x_m: (0..=SPANS).map(|i| i as f64 * SPAN_M).collect(),
        dropper_node,
        dropper_static_force_n,
        dropper_top_z_m: Vec::new(),
        dropper_section: Vec::new(),
        section_wires: Vec::new(),
        stitch_wires: Vec::new(),
        stitch_wire_section: Vec::new(),
        dropper_stitch_wire: Vec::new(),
        analysis_window_m: [2.0 * SPAN_M, 8.0 * SPAN_M],
        pantograph_stages: vec![2],
        pantograph_stage_names: vec![vec!["head".into(), "frame".into()]],
    }
}

/// Small deterministic generator (xorshift64*), normal deviates by Box–Muller.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// Uplift of the contact wire at the head (m), a smooth function of the position.
fn uplift_at_head(x: f64) -> f64 {
    let s = x.rem_euclid(SPAN_M) / SPAN_M;
    0.045 + 0.015 * (std::f64::consts::TAU * s).sin().abs() + 0.004 * (x / 3.1).sin()
}

fn busy_wait(us: u64) {
    if us == 0 {
        return;
    }
    let end = Instant::now() + Duration::from_micros(us);
    let mut x = 1.0f64;
    while Instant::now() < end {
        for _ in 0..50 {
            x = (x * 1.000_001).sqrt() + 1e-9;
        }
    }
    std::hint::black_box(x);
}

struct Row {
    step: u64,
    t: f64,
    x: f64,
    raw: f64,
    head: f64,
    wire: f64,
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let t0 = Instant::now();
    let geo = geometry();
    let n_nodes = geo.node_x_m.len();
    let node_x = geo.node_x_m.clone();
    let dropper_node = geo.dropper_node.clone();
    let supports = geo.support_x_m.clone();

    let recorder = args.sink.map(|sink| {
        let options = RecordOptions {
            sink,
            recording_name: "synthetic run at 300 km/h".into(),
            exaggerate: 10.0,
            case_markdown: format!(
                "## Synthetic case (record_synthetic example)\n\n\
                 | parameter | value | source |\n|---|---|---|\n\
                 | spans | {SPANS} × {SPAN_M} m | example |\n\
                 | mesh | {DX_M} m, {n_nodes} nodes | example |\n\
                 | contact wire height | {Z_CW} m | example |\n\
                 | encumbrance | {ENCUMBRANCE} m | example |\n\
                 | speed | 300 km/h | example |\n\
                 | time step | {DT_S} s | example |\n\
                 | pantograph | 2 stages (fake dynamics) | example |\n"
            ),
            demo: false,
            about: pantocat::record::About {
                case: "synthetic".into(),
                description: "synthetic run (record_synthetic example)".into(),
                speed_kmh: 300.0,
                static_force_n: 120.0,
            },
        };
        Recorder::start(geo, options).unwrap_or_else(|e| {
            eprintln!("cannot start the recorder: {e}");
            std::process::exit(1);
        })
    });
    let tx = recorder.as_ref().map(Recorder::sender);
    let send = |f: Frame| {
        if let Some(tx) = &tx {
            tx.send(f).expect("recorder thread alive");
        }
    };

    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut rows: Vec<Row> = Vec::with_capacity(args.steps as usize);
    let mut events: Vec<ContactLossEvent> = Vec::new();
    let mut open_loss: Option<(f64, f64)> = None;
    let mut step_us_total = 0.0;

    for step in 0..args.steps {
        let ts = Instant::now();
        busy_wait(args.sim_us);
        let t = step as f64 * DT_S;
        let x = X0_M + SPEED_MS * t;
        let in_loss = LOSSES.iter().any(|&(s, d)| t >= s && t < s + d);
        let span_phase = std::f64::consts::TAU * x / SPAN_M;
        let dropper_phase = std::f64::consts::TAU * x / 6.5;
        let force = if in_loss {
            0.0
        } else {
            (120.0 + 30.0 * span_phase.sin() + 18.0 * dropper_phase.sin() + 12.0 * rng.normal())
                .max(1.0)
        };
        let wire = uplift_at_head(x);
        let head = if in_loss {
            wire - 0.004
        } else {
            wire + force / K_CONTACT
        };
        let nearest = ((x / SPAN_M).round() as usize).min(SPANS);
        let dist = x - supports[nearest];
        let support_uplift = 0.02 + 0.05 * (-(dist / 20.0).powi(2)).exp();
        let mut stage_displacement_m = [0.0; pantocat::frames::MAX_STAGES];
        stage_displacement_m[0] = head;
        stage_displacement_m[1] = 0.8 * head;
        let mut pantographs = [PantographState::default(); MAX_PANTOGRAPHS];
        pantographs[0] = PantographState {
            x_m: x,
            contact_force_n: force,
            wire_displacement_m: wire,
            stage_displacement_m,
            nearest_support: nearest,
            nearest_support_uplift_m: support_uplift,
            ..Default::default()
        };
        send(Frame::Step(StepFrame {
            step,
            time_s: t,
            pantograph_count: 1,
            pantographs,
        }));
        rows.push(Row {
            step,
            t,
            x,
            raw: force,
            head,
            wire,
        });

        // Contact-loss intervals: start at the first step with F <= 0, end at the next F > 0.
        match (force <= 0.0, open_loss) {
            (true, None) => open_loss = Some((t, x)),
            (false, Some((ts0, xs0))) => {
                let ev = ContactLossEvent {
                    pantograph: 0,
                    start_s: ts0,
                    end_s: t,
                    start_m: xs0,
                    end_m: x,
                    overlap: None,
                };
                events.push(ev);
                send(Frame::ContactLoss(ev));
                open_loss = None;
            }
            _ => {}
        }

        if step % SNAPSHOT_EVERY == 0 {
            let a = wire;
            let contact_wire_m: Vec<f64> = node_x
                .iter()
                .map(|&xn| {
                    let u = xn - x;
                    // bump under the head plus a small wave ahead of it
                    a * (-(u / 12.0).powi(2)).exp()
                        + 0.006 * (-(u / 40.0).powi(2)).exp() * (u / 4.0).sin()
                })
                .collect();
            let messenger_m: Vec<f64> = node_x
                .iter()
                .map(|&xn| 0.55 * a * (-((xn - x) / 18.0).powi(2)).exp())
                .collect();
            let dropper_force_n: Vec<f64> = dropper_node
                .iter()
                .map(|&i| (150.0 - 8_000.0 * (contact_wire_m[i] - messenger_m[i])).max(0.0))
                .collect();
            let dropper_slack = dropper_force_n.iter().map(|&f| f <= 0.0).collect();
            send(Frame::Snapshot(Snapshot {
                step,
                time_s: t,
                contact_wire_m,
                messenger_m,
                dropper_force_n,
                dropper_slack,
                section_wires_m: Vec::new(),
                stitch_wires_m: Vec::new(),
            }));
        }
        step_us_total += ts.elapsed().as_secs_f64() * 1e6;
    }
    if let (Some((ts0, xs0)), Some(last)) = (open_loss, rows.last()) {
        let ev = ContactLossEvent {
            pantograph: 0,
            start_s: ts0,
            end_s: last.t,
            start_m: xs0,
            end_m: last.x,
            overlap: None,
        };
        events.push(ev);
        send(Frame::ContactLoss(ev));
    }

    // "Filtered" force: centred moving average over 20 ms (stands in for the 0-20 Hz filter).
    let half = (0.010 / DT_S) as usize;
    let raw: Vec<f64> = rows.iter().map(|r| r.raw).collect();
    let mut prefix = vec![0.0; raw.len() + 1];
    for (i, f) in raw.iter().enumerate() {
        prefix[i + 1] = prefix[i] + f;
    }
    let filtered: Vec<f64> = (0..raw.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(raw.len()));
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect();
    let n = raw.len().max(1) as f64;
    let mean = raw.iter().sum::<f64>() / n;
    let sd = (raw.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / n).sqrt();
    let report_text = format!(
        "pantocat synthetic run (record_synthetic)\n\
         steps               {}\n\
         mean force          {mean:8.1} N\n\
         std dev             {sd:8.1} N\n\
         max raw             {:8.1} N\n\
         contact losses      {}\n",
        rows.len(),
        raw.iter().cloned().fold(f64::MIN, f64::max),
        events.len()
    );
    send(Frame::Finished(Box::new(FinishedRun {
        report_text,
        filtered_force_n: vec![filtered.clone()],
        time_s: rows.iter().map(|r| r.t).collect(),
        stopped_early: args
            .stop_early
            .then(|| "synthetic early stop (--stop-early)".to_owned()),
        summary: None,
        envelope: None,
    })));
    drop(tx);

    let sim_wall = t0.elapsed().as_secs_f64();
    if args.panic {
        panic!("synthetic panic (--panic): the recorder's Drop guard finalises the file");
    }
    if let Some(recorder) = recorder {
        let result = if args.fail {
            recorder.fail("synthetic failure (--fail)")
        } else {
            recorder.finish()
        };
        match result {
            Ok(stats) => {
                let wall = t0.elapsed().as_secs_f64();
                let size = stats
                    .path
                    .as_ref()
                    .and_then(|p| std::fs::metadata(p).ok())
                    .map(|m| m.len());
                println!(
                    "recorded {} steps, {} snapshots, {} contact losses in {wall:.3} s wall \
                     (loop {sim_wall:.3} s, {:.1} µs/step incl. send); {}",
                    stats.frames,
                    stats.snapshots,
                    events.len(),
                    step_us_total / rows.len().max(1) as f64,
                    match (&stats.path, size) {
                        (Some(p), Some(s)) => format!("{} = {:.2} MB", p.display(), s as f64 / 1e6),
                        _ => "live stream".into(),
                    }
                );
            }
            Err(e) => {
                eprintln!("recording failed: {e}");
                std::process::exit(1);
            }
        }
    } else {
        println!(
            "ran {} steps without recording in {sim_wall:.3} s wall ({:.1} µs/step)",
            rows.len(),
            step_us_total / rows.len().max(1) as f64
        );
    }

    if let Some(path) = &args.csv {
        let mut w = std::io::BufWriter::new(std::fs::File::create(path).expect("create csv"));
        writeln!(
            w,
            "step,time_s,x_m,contact_force_raw_n,contact_force_filtered_n,head_displacement_m,wire_displacement_m"
        )
        .unwrap();
        for (r, f) in rows.iter().zip(&filtered) {
            writeln!(
                w,
                "{},{},{},{},{},{},{}",
                r.step, r.t, r.x, r.raw, f, r.head, r.wire
            )
            .unwrap();
        }
    }
    if let Some(path) = &args.json {
        let evs: Vec<serde_json::Value> = events
            .iter()
            .map(|e| {
                serde_json::json!({
                    "start_s": e.start_s, "end_s": e.end_s,
                    "start_m": e.start_m, "end_m": e.end_m,
                })
            })
            .collect();
        let doc = serde_json::json!({
            "pantographs": [ { "contact_loss_events": evs } ],
        });
        std::fs::write(path, serde_json::to_string_pretty(&doc).unwrap()).expect("write json");
    }
}
