//! The `pantocat` command line: list and show cases, run one (report, CSV, JSON, Rerun
//! recording), validate against EN 50318, sweep speeds.

use clap::{Parser, Subcommand};
use pantocat::case::{self, Case, CaseError};
use pantocat::frames::{ContactLossEvent, Frame, Snapshot, StepFrame};
use pantocat::report;
use pantocat::simulation::{self, Model, Observer};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

#[derive(Parser)]
#[command(
    name = "pantocat",
    version,
    about = "Pantograph–catenary dynamic interaction: FE catenary, lumped-mass pantograph, penalty contact; EN 50318 statistics and Rerun replay"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List the built-in cases.
    Cases,
    /// Print a case resolved, with units and provenance.
    Show {
        /// Built-in case name or a TOML file.
        case: String,
        /// Override a value: --set integration.dt_s=0.00025 (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Run a case: report table, optional CSV/JSON, and a Rerun recording (default
    /// pantocat.rrd).
    Run(RunArgs),
    /// Run en50318 at 250 and 300 km/h and compare every statistic with EN 50318:2002.
    Validate {
        /// Write both summaries as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Run a case at several speeds, or for several values of one parameter (an influence
    /// study), in parallel; one row per run.
    Sweep {
        case: String,
        /// Speeds in km/h: a list (200,250,300) or a range start:end:step.
        #[arg(long, default_value = "200:320:20")]
        speeds: String,
        /// Vary this case value instead of the speed, e.g. pantograph[0].static_force_n.
        #[arg(long, requires = "values")]
        param: Option<String>,
        /// Values of --param: a list or a range start:end:step.
        #[arg(long)]
        values: Option<String>,
        /// Speed for a --param sweep (km/h); default: the case's.
        #[arg(long, allow_negative_numbers = true)]
        speed: Option<f64>,
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Write the rows as CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
}

#[derive(clap::Args)]
struct RunArgs {
    /// Built-in case name or a TOML file.
    #[arg(default_value = "en50318")]
    case: String,
    /// Train speed (km/h); default: the case's run.speed_kmh.
    #[arg(long, allow_negative_numbers = true)]
    speed: Option<f64>,
    /// Override a value: --set integration.dt_s=0.00025 (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// Write the per-step time series.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write the summary as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write a Rerun recording here (default pantocat.rrd unless --no-save or another sink).
    #[arg(long)]
    save: Option<PathBuf>,
    /// Do not write a recording.
    #[arg(long, conflicts_with = "save")]
    no_save: bool,
    /// Open a Rerun viewer (the `rerun` binary on PATH) and stream to it.
    #[arg(long)]
    spawn: bool,
    /// Stream to a running viewer, e.g. rerun+http://127.0.0.1:9876/proxy.
    #[arg(long)]
    connect: Option<String>,
    /// Serve the web viewer on http://127.0.0.1:9090 (build with --features web).
    #[arg(long)]
    serve: bool,
    /// Wire-geometry snapshots per simulated second.
    #[arg(long, default_value_t = 50.0)]
    wire_rate: f64,
    /// Vertical scale of the displayed deformation.
    #[arg(long, default_value_t = 20.0)]
    exaggerate: f64,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

/// A failure with its exit code: 2 for bad input, 1 for a failed run.
struct Failure {
    code: u8,
    message: String,
}

impl From<CaseError> for Failure {
    fn from(e: CaseError) -> Self {
        Failure {
            code: 2,
            message: e.to_string(),
        }
    }
}

fn fail(code: u8, message: impl Into<String>) -> Failure {
    Failure {
        code,
        message: message.into(),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Cases => {
            for (name, text) in case::BUILTIN {
                let c = Case::from_toml(text).expect("built-in cases are valid");
                println!("{name:<18} {}", c.description);
            }
            Ok(0)
        }
        Command::Show { case, set } => load(&case, None, &set).map(|(c, src)| {
            print!("{}", case::describe(&c, &src));
            0
        }),
        Command::Run(args) => run(args),
        Command::Validate { json } => validate(json),
        Command::Sweep {
            case,
            speeds,
            param,
            values,
            speed,
            set,
            csv,
        } => match (param, values) {
            (Some(p), Some(v)) => parse_list(&v, "--values")
                .and_then(|vals| sweep(&case, Axis::Param(p, vals, speed), &set, csv)),
            _ => parse_list(&speeds, "--speeds")
                .and_then(|vals| sweep(&case, Axis::Speed(vals), &set, csv)),
        },
    };
    match r {
        Ok(code) => ExitCode::from(code),
        Err(f) => {
            eprintln!("error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

/// Loads a case, applies `--set` overrides and `--speed`, validates.
fn load(name: &str, speed: Option<f64>, set: &[String]) -> Result<(Case, String), Failure> {
    let (_, source) = Case::load(name)?;
    let mut value: toml::Value = toml::from_str(&source).map_err(|e| fail(2, e.to_string()))?;
    for s in set {
        let (path, v) = s.split_once('=').ok_or_else(|| {
            fail(
                2,
                format!("`--set {s}`: expected PATH=VALUE, e.g. integration.dt_s=0.00025"),
            )
        })?;
        let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {v}"))
            .map(|mut t| t.remove("v").expect("v"))
            .unwrap_or_else(|_| toml::Value::String(v.to_string()));
        set_path(&mut value, path.trim(), parsed)
            .map_err(|m| fail(2, format!("`--set {s}`: {m}")))?;
    }
    if let Some(v) = speed {
        set_path(&mut value, "run.speed_kmh", toml::Value::Float(v)).map_err(|m| fail(2, m))?;
    }
    let text = toml::to_string(&value).map_err(|e| fail(2, e.to_string()))?;
    let case = Case::from_toml(&text).map_err(|mut e| {
        if speed.is_some() && e.field == "run.speed_kmh" {
            e.field = "--speed (run.speed_kmh)".into();
        }
        Failure::from(e)
    })?;
    Ok((case, source))
}

fn set_path(root: &mut toml::Value, path: &str, v: toml::Value) -> Result<(), String> {
    let mut cur = root;
    let parts: Vec<&str> = path.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        let (key, index) = match part.split_once('[') {
            Some((k, rest)) => (
                k,
                Some(
                    rest.trim_end_matches(']')
                        .parse::<usize>()
                        .map_err(|_| format!("bad index in `{part}`"))?,
                ),
            ),
            None => (*part, None),
        };
        let table = cur
            .as_table_mut()
            .ok_or_else(|| format!("`{path}`: `{key}` is not inside a table"))?;
        if i + 1 == parts.len() && index.is_none() {
            table.insert(key.to_string(), v);
            return Ok(());
        }
        let next = table
            .get_mut(key)
            .ok_or_else(|| format!("`{path}`: no field `{key}`"))?;
        cur = match index {
            Some(k) => next
                .as_array_mut()
                .and_then(|a| a.get_mut(k))
                .ok_or_else(|| format!("`{path}`: no element {k} in `{key}`"))?,
            None => next,
        };
        if i + 1 == parts.len() {
            *cur = v;
            return Ok(());
        }
    }
    Ok(())
}

fn build(case: &Case) -> Result<Model, Failure> {
    Model::build(case).map_err(|e| fail(2, format!("static configuration: {e}")))
}

/// Writes a file atomically: to `<path>.partial`, then renamed, so a failure never leaves a
/// truncated file at `path`.
fn write_atomic(path: &Path, text: &str) -> Result<(), Failure> {
    let tmp = partial_path(path);
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            fail(1, format!("cannot write {}: {e}", path.display()))
        })
}

fn partial_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

/// Forwards the simulation's output to the recorder channel and the progress counter.
struct Forward {
    tx: Option<crossbeam_channel::Sender<Frame>>,
    snapshot_every: Option<u64>,
    progress: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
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

fn stop_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let f = Arc::new(AtomicBool::new(false));
        let g = f.clone();
        let _ = ctrlc::set_handler(move || g.store(true, Ordering::Relaxed));
        f
    })
    .clone()
}

/// Runs the model on its own thread, with a progress bar after the first second.
fn simulate(
    model: Arc<Model>,
    tx: Option<crossbeam_channel::Sender<Frame>>,
    snapshot_every: Option<u64>,
    quiet: bool,
    label: &str,
) -> simulation::RunResult {
    let progress = Arc::new(AtomicU64::new(0));
    let stop = stop_flag();
    let steps = model.steps();
    let mut obs = Forward {
        tx,
        snapshot_every,
        progress: progress.clone(),
        stop,
    };
    let m = model.clone();
    let handle = std::thread::Builder::new()
        .name("simulation".into())
        .spawn(move || simulation::run(&m, &mut obs))
        .expect("spawn the simulation thread");
    let started = std::time::Instant::now();
    let bar = indicatif::ProgressBar::hidden();
    bar.set_length(steps);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:40}] {pos}/{len} steps, {elapsed} (eta {eta})",
        )
        .expect("template")
        .progress_chars("=> "),
    );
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
    handle.join().expect("the simulation thread does not panic")
}

#[cfg(feature = "record")]
fn open_recorder(
    args: &RunArgs,
    model: &Model,
    source: &str,
) -> Result<Option<pantocat::record::Recorder>, Failure> {
    use pantocat::record::{RecordOptions, Recorder, Sink};
    let sink = if args.spawn {
        Sink::Spawn
    } else if let Some(url) = &args.connect {
        Sink::Connect(url.clone())
    } else if args.serve {
        #[cfg(feature = "web")]
        {
            Sink::Serve {
                web_port: 9090,
                grpc_port: 9876,
            }
        }
        #[cfg(not(feature = "web"))]
        {
            return Err(fail(
                2,
                "`--serve` needs the web viewer: build with `cargo build --release --features web`",
            ));
        }
    } else if args.no_save {
        return Ok(None);
    } else {
        Sink::Save(
            args.save
                .clone()
                .unwrap_or_else(|| PathBuf::from("pantocat.rrd")),
        )
    };
    let case_markdown = format!(
        "# {}\n\n{}\n\nVertical deformation shown ×{} (exaggerated).\n\n```text\n{}```\n\n## Case file\n\n```toml\n{}\n```\n",
        model.case.name,
        model.case.description,
        args.exaggerate,
        case::describe(&model.case, source),
        source
    );
    let options = RecordOptions {
        sink,
        recording_name: format!("{} at {} km/h", model.case.name, model.case.run.speed_kmh),
        exaggerate: args.exaggerate,
        case_markdown,
    };
    Recorder::start(model.geometry(), options)
        .map(Some)
        .map_err(|e| fail(e.exit_code(), e.to_string()))
}

fn run(args: RunArgs) -> Result<u8, Failure> {
    if !(args.wire_rate.is_finite() && args.wire_rate > 0.0) {
        return Err(fail(
            2,
            format!(
                "`--wire-rate`: {} is not allowed: must be > 0 (snapshots per simulated second)",
                args.wire_rate
            ),
        ));
    }
    if !(args.exaggerate.is_finite() && args.exaggerate > 0.0) {
        return Err(fail(
            2,
            format!(
                "`--exaggerate`: {} is not allowed: must be > 0",
                args.exaggerate
            ),
        ));
    }
    let (case, source) = load(&args.case, args.speed, &args.set)?;
    let model = Arc::new(build(&case)?);
    let dt = case.integration.dt_s;
    let snapshot_every = ((1.0 / (args.wire_rate * dt)).round() as u64).max(1);

    #[cfg(feature = "record")]
    let recorder = open_recorder(&args, &model, &source)?;
    #[cfg(not(feature = "record"))]
    {
        let _ = &source;
        if args.spawn || args.connect.is_some() || args.serve || args.save.is_some() {
            return Err(fail(
                2,
                "this build has no recording: rebuild with the default feature `record`",
            ));
        }
    }
    #[cfg(feature = "record")]
    let tx = recorder.as_ref().map(|r| r.sender());
    #[cfg(not(feature = "record"))]
    let tx: Option<crossbeam_channel::Sender<Frame>> = None;
    let snaps = tx.as_ref().map(|_| snapshot_every);

    let label = format!("{} at {} km/h", case.name, case.run.speed_kmh);
    let result = simulate(model.clone(), tx, snaps, args.quiet, &label);
    let analysis = report::analyse(&model, &result);
    let text = report::table(&analysis.summary);
    print!("{text}");
    if let Some(p) = &args.csv {
        write_atomic(p, &report::csv(&result, &analysis.filtered_force_n))?;
    }
    if let Some(p) = &args.json {
        let json = serde_json::to_string_pretty(&analysis.summary).expect("summary serialises");
        write_atomic(p, &json)?;
    }
    #[cfg(feature = "record")]
    if let Some(rec) = recorder {
        let fin = pantocat::frames::FinishedRun {
            report_text: text.clone(),
            filtered_force_n: analysis.filtered_force_n.clone(),
            time_s: result.time_s.clone(),
            stopped_early: result.stopped_early.clone(),
        };
        let _ = rec.sender().send(Frame::Finished(Box::new(fin)));
        if args.serve && result.stopped_early.is_none() {
            // the servers live as long as the recorder: keep them up until Ctrl-C
            eprintln!(
                "serving the web viewer at http://127.0.0.1:9090 (gRPC rerun+http://127.0.0.1:9876/proxy); Ctrl-C to stop"
            );
            let stop = stop_flag();
            while !stop.load(Ordering::Relaxed) {
                std::thread::sleep(std::time::Duration::from_millis(100));
            }
        }
        let stats = match &result.stopped_early {
            Some(msg) => rec.fail(msg),
            None => rec.finish(),
        }
        .map_err(|e| fail(e.exit_code(), e.to_string()))?;
        if let Some(p) = stats.path {
            eprintln!(
                "recording: {} ({} frames, {} snapshots); open it with `rerun {}`",
                p.display(),
                stats.frames,
                stats.snapshots,
                p.display()
            );
        }
    }
    if let Some(msg) = &result.stopped_early {
        eprintln!("error: {msg}; the results above cover what was computed");
        return Ok(if result.diverged { 1 } else { 130 });
    }
    Ok(0)
}

fn validate(json: Option<PathBuf>) -> Result<u8, Failure> {
    let runs: Vec<(f64, Arc<Model>)> = [250.0, 300.0]
        .iter()
        .map(|&v| {
            let (case, _) = load("en50318", Some(v), &[])?;
            Ok((v, Arc::new(build(&case)?)))
        })
        .collect::<Result<_, Failure>>()?;
    let results: Vec<_> = std::thread::scope(|s| {
        let hs: Vec<_> = runs
            .iter()
            .map(|(v, m)| {
                let m = m.clone();
                let label = format!("en50318 at {v} km/h");
                s.spawn(move || simulate(m, None, None, false, &label))
            })
            .collect();
        hs.into_iter().map(|h| h.join().expect("run")).collect()
    });
    let mut all_ok = true;
    let mut summaries = Vec::new();
    println!("EN 50318:2002 validation of the reference model (case en50318)");
    println!(
        "{:<32}{:>6}  {:>9}  {:>15}",
        "quantity", "km/h", "pantocat", "EN 50318 range"
    );
    for ((v, model), result) in runs.iter().zip(&results) {
        let a = report::analyse(model, result);
        if let Some(r) = &result.stopped_early {
            return Err(fail(1, format!("en50318 at {v} km/h: {r}")));
        }
        for (name, unit, x, lo, hi, ok) in report::en50318_check(&a.summary).expect("250/300") {
            all_ok &= ok;
            println!(
                "{:<32}{:>6}  {:>9.2}  {:>15}  {}",
                format!("{name} ({unit})"),
                v,
                x,
                format!("{lo} – {hi}"),
                if ok { "ok" } else { "OUTSIDE" }
            );
        }
        summaries.push(a.summary);
    }
    if let Some(p) = json {
        write_atomic(
            &p,
            &serde_json::to_string_pretty(&summaries).expect("serialises"),
        )?;
    }
    let n_ok = summaries
        .iter()
        .map(|s| {
            report::en50318_check(s)
                .expect("250/300")
                .iter()
                .filter(|r| r.5)
                .count()
        })
        .sum::<usize>();
    println!("{n_ok} of 16 inside the EN 50318:2002 ranges");
    Ok(if all_ok { 0 } else { 1 })
}

/// What a sweep varies.
enum Axis {
    Speed(Vec<f64>),
    /// A case value (dotted path), its values, and the speed.
    Param(String, Vec<f64>, Option<f64>),
}

fn parse_list(s: &str, flag: &str) -> Result<Vec<f64>, Failure> {
    let bad = || {
        fail(
            2,
            format!("`{flag} {s}`: expected a list like 200,250,300 or a range start:end:step"),
        )
    };
    if s.contains(':') {
        let p: Vec<f64> = s
            .split(':')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad())?;
        if p.len() != 3 || p[2].is_nan() || p[2] <= 0.0 || p[1] < p[0] {
            return Err(bad());
        }
        let n = ((p[1] - p[0]) / p[2] + 1e-9).floor() as usize;
        Ok((0..=n).map(|i| p[0] + i as f64 * p[2]).collect())
    } else {
        s.split(',')
            .map(|x| x.trim().parse::<f64>().map_err(|_| bad()))
            .collect()
    }
}

fn sweep(name: &str, axis: Axis, set: &[String], csv: Option<PathBuf>) -> Result<u8, Failure> {
    use rayon::prelude::*;
    let (key, values) = match &axis {
        Axis::Speed(v) => ("speed_kmh".to_string(), v.clone()),
        Axis::Param(p, v, _) => (p.clone(), v.clone()),
    };
    let models: Vec<(f64, Model)> = values
        .iter()
        .map(|&v| {
            let (c, _) = match &axis {
                Axis::Speed(_) => load(name, Some(v), set)?,
                Axis::Param(p, _, speed) => {
                    let mut set = set.to_vec();
                    set.push(format!("{p}={v}"));
                    load(name, *speed, &set)?
                }
            };
            Ok((v, build(&c)?))
        })
        .collect::<Result<_, Failure>>()?;
    eprintln!(
        "running {} values of {key} on {} threads",
        models.len(),
        rayon::current_num_threads()
    );
    let rows: Vec<(f64, report::Summary)> = models
        .par_iter()
        .map(|(v, m)| {
            let r = simulation::run(m, &mut simulation::NoObserver);
            (*v, report::analyse(m, &r).summary)
        })
        .collect();
    let header = format!(
        "{key},mean_n,std_n,stat_max_n,stat_min_n,max_n,min_n,loss_percent,uplift_max_mm,loss_events"
    );
    println!(
        "{:>8} {:>8} {:>8} {:>9} {:>9} {:>8} {:>8} {:>7} {:>9} {:>7}",
        if matches!(axis, Axis::Speed(_)) {
            "km/h"
        } else {
            "value"
        },
        "Fm N",
        "σ N",
        "Fm+3σ N",
        "Fm−3σ N",
        "max N",
        "min N",
        "loss %",
        "uplift mm",
        "events"
    );
    let mut out = header;
    out.push('\n');
    for (v, s) in &rows {
        let p = &s.pantographs[0];
        let f = &p.contact_force;
        let ev = p.contact_loss_events.iter().filter(|e| e.in_window).count();
        let row = [
            f.mean_n,
            f.std_n,
            f.stat_max_n,
            f.stat_min_n,
            f.max_n,
            f.min_n,
            f.loss_percent,
            p.uplift_max_mm,
        ];
        let [m, sd, smax, smin, max, min, loss, up] = row;
        println!(
            "{v:>8.1} {m:>8.2} {sd:>8.2} {smax:>9.2} {smin:>9.2} {max:>8.2} {min:>8.2} {loss:>7.3} {up:>9.2} {ev:>7}"
        );
        out.push_str(&format!("{v}"));
        for x in row {
            out.push_str(&format!(",{x}"));
        }
        out.push_str(&format!(",{ev}\n"));
        if let Some(r) = &s.stopped_early {
            eprintln!("  {v} km/h: {r}");
        }
    }
    if let Some(p) = csv {
        write_atomic(&p, &out)?;
    }
    Ok(0)
}
