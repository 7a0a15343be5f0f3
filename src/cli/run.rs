//! `pantocat run`: one case, its report on stdout, optional CSV and JSON, and a recording.

use super::args::RunArgs;
use super::case_args::{input_file, load};
use super::output::{self, Target};
use super::progress::simulate;
use super::signals;
use pantocat::frames::Frame;
use pantocat::plot;
use pantocat::report;
use pantocat::simulation::Model;
use pantocat::{Error, Result};
use std::path::PathBuf;
use std::sync::Arc;

/// Largest `--exaggerate`: displacements of ~0.1 m drawn ×10⁴ are already a kilometre.
const MAX_EXAGGERATE: f64 = 1e4;

/// The recorder's temporary file beside `<path>` (`<path>.partial`), which no other output
/// may take.
fn recorder_partial(t: &Target) -> Vec<PathBuf> {
    if t.flag == "--save" {
        let mut s = t.path.as_os_str().to_owned();
        s.push(".partial");
        vec![PathBuf::from(s)]
    } else {
        Vec::new()
    }
}

/// Checks the recording flags that need no case.
fn check_record_flags(args: &RunArgs) -> Result<()> {
    let r = &args.record;
    if !(r.exaggerate.is_finite() && r.exaggerate > 0.0 && r.exaggerate <= MAX_EXAGGERATE) {
        return Err(Error::input(
            "--exaggerate",
            format!(
                "{} is not allowed: must be > 0 and at most {MAX_EXAGGERATE:e} (the vertical scale of the drawn deformation)",
                super::num(r.exaggerate)
            ),
        ));
    }
    #[cfg(not(feature = "record"))]
    if r.spawn || r.connect.is_some() || r.serve || r.save.is_some() {
        return Err(Error::input(
            "--save/--spawn/--connect/--serve",
            "this build has no recording: rebuild with the default feature `record`",
        ));
    }
    Ok(())
}

/// Steps between wire snapshots for `--wire-rate` (snapshots per simulated second), which
/// must lie in (0, 1/dt]: at most one snapshot per step.
fn snapshot_every(wire_rate: f64, dt_s: f64) -> Result<u64> {
    let max = 1.0 / dt_s;
    if !(wire_rate.is_finite() && wire_rate > 0.0 && wire_rate <= max * (1.0 + 1e-12)) {
        return Err(Error::input(
            "--wire-rate",
            format!(
                "{} is not allowed: must be > 0 and at most {} (snapshots per simulated second: one per step of integration.dt_s = {} s)",
                super::num(wire_rate),
                super::num(max),
                super::num(dt_s)
            ),
        ));
    }
    Ok(((1.0 / (wire_rate * dt_s)).round() as u64).max(1))
}

/// The outputs of a run, checked before anything is computed.
struct Outputs {
    csv: Option<Target>,
    json: Option<Target>,
    save: Option<Target>,
    plot: Option<(Target, plot::Format)>,
}

fn plan_outputs(args: &RunArgs) -> Result<Outputs> {
    let save = args.record.save_path();
    let format = args
        .plot
        .as_deref()
        .map(|p| plot::Format::of_path("--plot", p))
        .transpose()?;
    let input = input_file(&args.case.case);
    let mut planned = output::plan_given(
        &[input.as_deref()],
        &[
            ("--csv", args.csv.as_deref()),
            ("--json", args.json.as_deref()),
            ("--save", save.as_deref()),
            ("--plot", args.plot.as_deref()),
        ],
        recorder_partial,
    )?;
    Ok(Outputs {
        csv: planned.take("--csv"),
        json: planned.take("--json"),
        save: planned.take("--save"),
        plot: planned.take("--plot").zip(format),
    })
}

pub fn run(args: RunArgs) -> Result<()> {
    check_record_flags(&args)?;
    let (case, source) = load(&args.case.case, args.speed, &args.case.set)?;
    let every = snapshot_every(args.record.wire_rate, case.integration.dt_s)?;
    let outputs = plan_outputs(&args)?;
    signals::check("building the model")?;
    let model = Arc::new(Model::build(&case)?);
    signals::check("the first step")?;

    #[cfg(feature = "record")]
    let recorder = super::recording::open(
        &args.record,
        outputs.save.as_ref().map(|t| t.path.as_path()),
        &model,
        &source,
    )?;
    #[cfg(feature = "record")]
    let tx = recorder.as_ref().map(|r| r.sender());
    #[cfg(not(feature = "record"))]
    let tx: Option<crossbeam_channel::Sender<Frame>> = {
        let _ = (&source, &outputs.save);
        None
    };
    let snaps = tx.as_ref().map(|_| every);

    let label = format!("{} at {} km/h", case.name, case.run.speed_kmh);
    let result = match simulate(model.clone(), tx, snaps, args.quiet, &label) {
        Ok(r) => r,
        Err(e) => {
            #[cfg(feature = "record")]
            if let Some(rec) = recorder {
                let _ = rec.fail(&e.to_string());
            }
            return Err(e);
        }
    };
    let analysis = report::analyse(&model, &result);
    let text = report::table(&analysis.summary);
    print!("{text}");
    // every output is attempted even if one fails; the first failure is reported
    let mut written: Result<()> = Ok(());
    if let Some(t) = &outputs.csv {
        written = written.and(output::write(
            t,
            &report::csv(&result, &analysis.filtered_force_n),
        ));
    }
    if let Some(t) = &outputs.json {
        let json = serde_json::to_string_pretty(&analysis.summary)
            .map_err(|e| Error::Run(format!("the summary cannot be written as JSON: {e}")));
        written = written.and(json.and_then(|j| output::write(t, &j)));
    }
    if let Some((t, format)) = &outputs.plot {
        let figure = plot::force::ForcePlot::of_run(&model, &result, &analysis);
        written =
            written.and(plot::render(&figure, *format).and_then(|b| output::write_bytes(t, &b)));
    }
    #[cfg(feature = "record")]
    if let Some(rec) = recorder {
        let fin = pantocat::frames::FinishedRun {
            report_text: text.clone(),
            filtered_force_n: analysis.filtered_force_n.clone(),
            time_s: result.time_s.clone(),
            stopped_early: result.stopped_early.clone(),
            summary: Some(Box::new(analysis.summary.clone())),
        };
        let _ = rec.sender().send(Frame::Finished(Box::new(fin)));
        written = written.and(super::recording::end(
            rec,
            result.stopped_early.as_deref(),
            args.record.serve,
        ));
    }
    written?;
    match &result.stopped_early {
        Some(msg) if result.diverged => Err(Error::Run(format!(
            "{msg}; the results above cover what was computed"
        ))),
        Some(msg) => Err(Error::Interrupted(format!(
            "{}; the results above cover what was computed",
            msg.strip_prefix("interrupted ").unwrap_or(msg)
        ))),
        None => Ok(()),
    }
}
