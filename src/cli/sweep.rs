//! `pantocat sweep`: one case run for several speeds, or for several values of one case
//! field (an influence study), in parallel; one table row per run.
//!
//! The list is bounded ([`MAX_VALUES`](super::study_args::MAX_VALUES)) and checked before anything runs (every value is loaded
//! and validated as a case); each model is built by the worker that runs it, so memory holds
//! at most one model per worker, not one per value.

use super::args::SweepArgs;
use super::output;
use super::signals;
use super::study_args::{jobs_of, output_targets, parse_list};
use pantocat::case;
use pantocat::plot::{
    self,
    sweep::{SweepPlot, SweepRow},
};
use pantocat::report::{Statistic, Summary};
use pantocat::study::{self, Study, Variant};
use pantocat::{Error, Result};

/// What a sweep varies: a case field (dotted path; `run.speed_kmh` for a speed sweep).
struct Axis {
    /// The case path, also the CSV column name (`speed_kmh` for a speed sweep).
    key: String,
    /// The table's column header: the path and its unit.
    label: String,
    unit: &'static str,
}

/// The arguments of a sweep, refused where they would be ignored or contradict each other.
fn axis_and_values(args: &SweepArgs) -> Result<(Axis, Vec<f64>)> {
    let (key, path, values) = match (&args.param, &args.values) {
        (Some(p), Some(v)) => {
            let p = p.trim().to_string();
            if args.speed.is_some() && p == "run.speed_kmh" {
                return Err(Error::input(
                    "--speed",
                    "cannot be combined with `--param run.speed_kmh`: each value of --values is the speed of its run (or use --speeds)",
                ));
            }
            (p.clone(), p, parse_list(v, "--values")?)
        }
        (None, None) => {
            let speeds = args.speeds.as_deref().unwrap_or("200:320:20");
            let values = parse_list(speeds, "--speeds")?;
            ("speed_kmh".to_string(), "run.speed_kmh".to_string(), values)
        }
        // clap makes --param and --values require each other; kept total for safety
        _ => {
            return Err(Error::input(
                "--param/--values",
                "give both --param and --values, or neither (a speed sweep)",
            ));
        }
    };
    for s in &args.case.set {
        let set_path = s.split_once('=').map(|(p, _)| p.trim()).unwrap_or("");
        if set_path == path {
            return Err(Error::input(
                "--set",
                format!(
                    "`--set {s}` would be replaced by each value of the sweep over `{path}`: drop it"
                ),
            ));
        }
    }
    let field = path.rsplit('.').next().unwrap_or(&path);
    let unit = case::unit_of(field);
    // the parameter as an engineer reads it (the stage's name from the case); the CSV and
    // JSON keep the path
    let label = if args.param.is_none() {
        "km/h".to_string()
    } else {
        let base = case::load(&args.case.case, None, &args.case.set).ok();
        case::readable_name(base.as_ref().map(|l| &l.case), &path)
    };
    Ok((Axis { key, label, unit }, values))
}

/// A sweep set up from its arguments, not yet run: what varies, its values, and the study
/// (one run per value). The local run ([`sweep`]) and a job directory (`pantocat plan`,
/// `collect`) are both made from it, so they run and report the same thing.
pub(crate) struct Setup {
    axis: Axis,
    values: Vec<f64>,
    pub study: Study,
}

/// Sets a sweep up. `text` is the case text when it is already at hand (a job directory's
/// copy); otherwise the case named by the arguments is read.
pub(crate) fn setup(args: &SweepArgs, text: Option<super::job::CaseText>) -> Result<Setup> {
    let (axis, values) = axis_and_values(args)?;
    let jobs = jobs_of(args.jobs)?;
    // the study: a speed sweep is the base case at each speed, a parameter sweep one
    // variant per value at one speed
    let mut study = match text {
        Some(t) => t.study(&args.case.case),
        None => Study::load(&args.case.case)?,
    };
    study.sets = args.case.set.clone();
    study.jobs = jobs;
    if args.param.is_none() {
        study.speeds_kmh = values.clone();
    } else {
        study.variants = values
            .iter()
            .map(|&v| {
                let text = study::variant::set_text(v);
                Variant::new(&text, [format!("{}={text}", axis.key)])
            })
            .collect();
        study.speeds_kmh = args.speed.into_iter().collect();
    }
    Ok(Setup {
        axis,
        values,
        study,
    })
}

impl Setup {
    /// Prints and writes the outcomes of the study's runs (in its order) and returns the
    /// sweep's outcome ([`print_and_write`]); then draws the figure, if asked for
    /// (`en50318`: draw the EN 50318 ranges, see [`figure`]).
    pub(crate) fn finish(
        &self,
        outcomes: Vec<study::Outcome>,
        csv: Option<&output::Target>,
        json: Option<&output::Target>,
        plot: Option<(&output::Target, plot::Format, bool)>,
    ) -> Result<()> {
        let rows: Vec<(f64, Result<Summary>)> = self
            .values
            .iter()
            .zip(outcomes)
            .map(|(&v, o)| (v, o.summary))
            .collect();
        let mut batch = output::Batch::default();
        let outcome = print_and_write(&self.axis, &rows, csv, json, &mut batch);
        if let Some((t, format, en50318)) = plot {
            let figure = figure(&self.study.name, &self.axis, &rows, en50318);
            batch.add(t, plot::render(&figure, format));
        }
        // the outputs together (all or none); then an interruption or a failed run is the
        // sweep's outcome
        batch.commit()?;
        outcome
    }
}

pub fn sweep(args: SweepArgs) -> Result<()> {
    let setup = setup(&args, None)?;
    // every value loaded and validated before anything runs (cheap: no model is built)
    let runs = setup.study.prepare()?;
    let (json, csv, plot_target) = output_targets(
        &args.case.case,
        args.json.as_deref(),
        args.csv.as_deref(),
        args.plot.as_deref(),
    )?;
    signals::check("the runs")?;
    let jobs = setup.study.jobs;
    eprintln!(
        "running {} values of {} on {jobs} threads",
        runs.len(),
        setup.axis.key
    );
    let bar = super::progress::runs_bar("sweep", runs.len() as u64, args.quiet);
    signals::announce(&format!("sweep: {} runs", runs.len()));
    let outcomes = study::run_planned(&runs, jobs, &signals::stop_flag(), &|_| bar.inc(1));
    bar.finish_and_clear();
    let outcomes = outcomes?;
    let en50318 = args.param.is_none() && args.case.set.is_empty() && setup.study.name == "en50318";
    let plot = plot_target.as_ref().map(|(t, f)| (t, *f, en50318));
    setup.finish(outcomes, csv.as_ref(), json.as_ref(), plot)
}

/// The sweep figure of the rows that have a summary. The EN 50318 ranges are drawn for a
/// speed sweep of the unmodified reference case only: they are the reference model's.
fn figure(case: &str, axis: &Axis, rows: &[(f64, Result<Summary>)], en50318: bool) -> SweepPlot {
    let rows: Vec<SweepRow> = rows
        .iter()
        .filter_map(|(v, r)| r.as_ref().ok().map(|s| (v, s)))
        .map(|(&x, s)| SweepRow::of(x, &s.pantographs[0]))
        .collect();
    let speeds: Vec<f64> = rows.iter().map(|r| r.x).collect();
    let (x_label, what) = if axis.key == "speed_kmh" {
        ("speed (km/h)".to_string(), "speed".to_string())
    } else {
        (axis.label.clone(), axis.key.clone())
    };
    SweepPlot {
        title: format!("{case}: contact force statistics (pantograph 1, filtered) against {what}"),
        x_label,
        ranges: if en50318 {
            SweepPlot::en50318_ranges(&speeds)
        } else {
            Vec::new()
        },
        ranges_label: "EN 50318:2002 acceptance range".to_string(),
        rows,
    }
}

/// The statistics of pantograph 1 in the sweep's table and CSV, with the table's column widths.
const SWEEP_COLUMNS: [(Statistic, usize); 8] = [
    (Statistic::Mean, 8),
    (Statistic::Std, 8),
    (Statistic::StatMax, 9),
    (Statistic::StatMin, 9),
    (Statistic::Max, 8),
    (Statistic::Min, 8),
    (Statistic::Loss, 7),
    (Statistic::Uplift, 9),
];

/// Prints the table of the rows done, writes them as CSV and JSON (`{"axis", "unit",
/// "runs": [{"value", "summary"} or {"value", "error", "exit_code"}]}`, the summary as
/// `run --json` writes it), and returns the sweep's outcome: interrupted (130) if any run
/// was stopped, else the first failure, else Ok.
fn print_and_write(
    axis: &Axis,
    rows: &[(f64, Result<Summary>)],
    csv: Option<&output::Target>,
    json: Option<&output::Target>,
    batch: &mut output::Batch,
) -> Result<()> {
    use std::fmt::Write as _;
    let width = axis.label.chars().count().max(8);
    let mut head = format!("{:>width$}", axis.label);
    let mut csv_rows = vec![vec![axis.key.to_string()]];
    for (st, w) in SWEEP_COLUMNS {
        let _ = write!(head, " {:>w$}", st.wide_header());
        csv_rows[0].push(st.name().to_string());
    }
    println!("{head} {:>7} {:>6} {:>6}", "events", "v/c", "γ");
    csv_rows[0].extend(["loss_events", "v_over_c", "amplification"].map(String::from));
    let unit = if axis.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", axis.unit)
    };
    let (mut interrupted, mut diverged) = (0, 0);
    let mut failure: Option<&Error> = None;
    let mut runs_json = Vec::with_capacity(rows.len());
    for (v, row) in rows {
        let s = match row {
            Ok(s) => s,
            Err(Error::Interrupted(_)) => {
                interrupted += 1;
                continue;
            }
            Err(e) => {
                eprintln!("  {}{unit}: {e}", axis.fmt(*v));
                failure = failure.or(Some(e));
                runs_json.push(serde_json::json!({
                    "value": v, "error": e.to_string(), "exit_code": e.exit_code()
                }));
                continue;
            }
        };
        if json.is_some() {
            let summary = serde_json::to_value(s)
                .map_err(|e| Error::Run(format!("a summary cannot be written as JSON: {e}")))?;
            runs_json.push(serde_json::json!({ "value": v, "summary": summary }));
        }
        csv_rows.push(print_row(axis, width, *v, s));
        if let Some(r) = &s.stopped_early {
            diverged += 1;
            eprintln!("  {}{unit}: {r}", axis.fmt(*v));
        }
    }
    // staged together: the caller puts them in place (all or none)
    if let Some(t) = csv {
        batch.add_text(t, output::csv_text(csv_rows));
    }
    if let Some(t) = json {
        let doc = serde_json::json!({ "axis": axis.key, "unit": axis.unit, "runs": runs_json });
        let text = serde_json::to_string_pretty(&doc)
            .map_err(|e| Error::Run(format!("the sweep cannot be written as JSON: {e}")));
        batch.add_text(t, text);
    }
    outcome(rows.len(), interrupted, failure, diverged)
}

/// Prints the table row of a run at `v`; returns its CSV record (the values in full).
fn print_row(axis: &Axis, width: usize, v: f64, s: &Summary) -> Vec<String> {
    use std::fmt::Write as _;
    let p = &s.pantographs[0];
    let ev = p.contact_loss_events.iter().filter(|e| e.in_window).count();
    let row = SWEEP_COLUMNS.map(|(st, _)| st.of_pantograph(p));
    // the line-design figures at the run's speed (a `!` marks v/c above the design rule)
    let (vc, gamma, warn) = s
        .line_figures
        .as_ref()
        .map_or((f64::NAN, f64::NAN, ""), |l| {
            let warn = if l.v_over_c_warning { "!" } else { "" };
            (l.v_over_c, l.amplification, warn)
        });
    let mut line = format!("{:>width$}", axis.fmt(v));
    for ((st, w), x) in SWEEP_COLUMNS.into_iter().zip(row) {
        let _ = write!(line, " {x:>w$.p$}", p = st.decimals());
    }
    println!(
        "{line} {ev:>7} {:>6} {gamma:>6.2}",
        format!("{vc:.3}{warn}")
    );
    std::iter::once(v)
        .chain(row)
        .map(|x| x.to_string())
        .chain([ev.to_string(), vc.to_string(), gamma.to_string()])
        .collect()
}

/// The sweep's outcome from its counts: interrupted (130) if any run was stopped, else the
/// first failure, else an error if any run diverged, else Ok.
fn outcome(
    runs: usize,
    interrupted: usize,
    failure: Option<&Error>,
    diverged: usize,
) -> Result<()> {
    if interrupted > 0 {
        return Err(Error::Interrupted(format!(
            "{} of {runs} runs done; the rows above are those",
            runs - interrupted
        )));
    }
    if let Some(e) = failure {
        return Err(e.clone());
    }
    if diverged > 0 {
        return Err(Error::Run(format!(
            "{diverged} of {runs} runs diverged (their rows cover what was computed)"
        )));
    }
    Ok(())
}

impl Axis {
    /// A value for the table: speeds with one decimal, other values as given.
    fn fmt(&self, v: f64) -> String {
        if self.key == "speed_kmh" {
            format!("{v:.1}")
        } else {
            format!("{v}")
        }
    }
}
