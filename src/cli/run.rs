//! `pantocat run`: one case, its report on stdout, optional CSV and JSON, and a recording.

use super::args::RunArgs;
use super::case_args::{input_file, load};
use super::output::{self, Target};
use super::progress::{Keep, simulate_keeping};
use super::run_plot::{self, Planned, RunData};
use super::signals;
use pantocat::dynamics::simulation::{Model, RunEnd};
use pantocat::frames::Frame;
use pantocat::report;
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
    if r.spawn || r.connect.is_some() || r.serve || r.save.is_some() || args.demo {
        return Err(Error::input(
            "--save/--spawn/--connect/--serve/--demo",
            "this build has no recording: rebuild with the default feature `record`",
        ));
    }
    let live: Vec<&str> = [
        (r.spawn, "--spawn"),
        (r.connect.is_some(), "--connect"),
        (r.serve, "--serve"),
    ]
    .into_iter()
    .filter_map(|(on, flag)| on.then_some(flag))
    .collect();
    if live.len() > 1 {
        return Err(Error::input(
            live.join("/"),
            format!(
                "{} each stream the run to a viewer: give one of them (and --save FILE.rrd to keep a file as well)",
                live.join(" and ")
            ),
        ));
    }
    if r.best_effort && live.is_empty() {
        return Err(Error::input(
            "--best-effort",
            "lets the run go on without a viewer that cannot be reached: it goes with --spawn, --connect or --serve",
        ));
    }
    if args.demo && r.save_path().is_none() && !r.spawn && r.connect.is_none() && !r.serve {
        return Err(Error::input(
            "--demo",
            "sets the layout of the recording, and this run records nothing (--no-save): drop --no-save, or give --save FILE.rrd, --spawn, --connect or --serve",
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
    plot: Option<Planned>,
    /// The figures need the dropper forces of every snapshot.
    droppers: bool,
}

fn plan_outputs(args: &RunArgs) -> Result<Outputs> {
    let save = args.record.save_path();
    let request = args.plot.as_deref().map(run_plot::request).transpose()?;
    let plot_paths = match (&args.plot, &request) {
        (Some(p), Some(r)) => run_plot::planned(p, r),
        _ => Vec::new(),
    };
    let droppers = request.as_ref().is_some_and(|r| r.needs_droppers());
    let input = input_file(&args.case.case);
    let mut outputs = vec![
        ("--csv", args.csv.as_deref()),
        ("--json", args.json.as_deref()),
        ("--save", save.as_deref()),
    ];
    outputs.extend(plot_paths.iter().map(|p| ("--plot", Some(p.as_path()))));
    let mut planned = output::plan_given(&[input.as_deref()], &outputs, recorder_partial)?;
    Ok(Outputs {
        csv: planned.take("--csv"),
        json: planned.take("--json"),
        save: planned.take("--save"),
        plot: request.and_then(|r| Planned::take(&mut planned, r)),
        droppers,
    })
}

/// The uplift envelope of the run, for the recording.
#[cfg(feature = "record")]
fn envelope(
    result: &pantocat::dynamics::simulation::RunResult,
) -> pantocat::frames::UpliftEnvelope {
    let ex = &result.extremes;
    pantocat::frames::UpliftEnvelope {
        contact_wire_max_m: ex.contact_wire_uplift_max_m.clone(),
        contact_wire_min_m: ex.contact_wire_uplift_min_m.clone(),
        messenger_max_m: ex.messenger_uplift_max_m.clone(),
        messenger_min_m: ex.messenger_uplift_min_m.clone(),
    }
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
        args.demo,
    )?;
    #[cfg(feature = "record")]
    let tx = recorder.as_ref().map(|r| r.sender());
    #[cfg(not(feature = "record"))]
    let tx: Option<crossbeam_channel::Sender<Frame>> = {
        let _ = (&source, &outputs.save);
        None
    };
    let keep = Keep {
        snapshot_every: (tx.is_some() || outputs.droppers).then_some(every),
        droppers: outputs.droppers,
        envelope: tx.is_some() || outputs.droppers,
        shares: outputs.plot.is_some() && model.catenary.sections() > 1,
    };

    let label = format!("{} at {} km/h", case.name, case.run.speed_kmh);
    let (result, (droppers, shares)) =
        match simulate_keeping(model.clone(), tx, keep, args.quiet, &label, None) {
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
    // every output staged, then all put in place or none (each failure reported)
    let mut batch = output::Batch::default();
    let data = RunData {
        model: &model,
        result: &result,
        analysis: &analysis,
        droppers,
        shares,
    };
    let figures_dropped = stage_outputs(&args, &outputs, &data, &mut batch);
    // with a recording: the outcome of the files and the recording together
    #[cfg(feature = "record")]
    let written = match recorder {
        Some(rec) => finish_recording(rec, &text, &data, batch, args.record.serve),
        None => batch.commit(),
    };
    #[cfg(not(feature = "record"))]
    let written = batch.commit();
    // a signal that came after the last step (while the outputs were written, or while a
    // stalled viewer was waited for) still means the user interrupted: 130, like one during
    // the run, whose message said the results were being written
    let signalled_after = result.end.is_completed() && signals::stopped();
    let interrupted = result.end.is_stopped() || signalled_after;
    match written {
        // a stop asked for by a signal exits 130 whatever else failed (a viewer that stalled
        // is often why the user pressed Ctrl-C); the failure is still reported
        Err(e) if interrupted => eprintln!("error: {e}"),
        other => other?,
    }
    exit_status(&result.end, signalled_after, figures_dropped)
}

/// Stages the run's `--csv`, `--json` and `--plot` outputs in `batch`; returns whether the
/// figures were dropped (a signal while they were drawn, or a figure that failed).
fn stage_outputs(
    args: &RunArgs,
    outputs: &Outputs,
    data: &RunData,
    batch: &mut output::Batch,
) -> bool {
    let (result, analysis) = (data.result, data.analysis);
    if let Some(t) = &outputs.csv {
        batch.add_text(t, Ok(report::csv(result, &analysis.filtered_force_n)));
    }
    if let Some(t) = &outputs.json {
        let json = serde_json::to_string_pretty(&analysis.summary)
            .map_err(|e| Error::Run(format!("the summary cannot be written as JSON: {e}")));
        batch.add_text(t, json);
    }
    let Some(planned) = &outputs.plot else {
        return false;
    };
    signals::announce("drawing the figures");
    // staged apart: a signal while they are drawn drops them all, the rest is written
    let mut figures = output::Batch::default();
    match run_plot::stage(planned, data, &mut figures) {
        Ok(()) => {
            batch.absorb(figures);
            false
        }
        Err(e) => {
            eprintln!(
                "pantocat: {e}: --plot {} is not written",
                args.plot
                    .as_deref()
                    .unwrap_or(std::path::Path::new(""))
                    .display()
            );
            true
        }
    }
}

/// Sends the finished run to the recorder, writes the files of `batch`, then ends the
/// recording: the files first (there while a run is served); the recording is a sink of its
/// own: if it fails, the files written are named, and if both fail, both are reported.
#[cfg(feature = "record")]
fn finish_recording(
    rec: pantocat::record::Recorder,
    text: &str,
    data: &RunData,
    batch: output::Batch,
    serve: bool,
) -> Result<()> {
    let (result, analysis) = (data.result, data.analysis);
    let fin = pantocat::frames::FinishedRun {
        report_text: text.to_string(),
        filtered_force_n: analysis.filtered_force_n.clone(),
        time_s: result.time_s.clone(),
        stopped_early: result.end.reason().map(str::to_string),
        summary: Some(Box::new(analysis.summary.clone())),
        envelope: Some(Box::new(envelope(result))),
    };
    let _ = rec.sender().send(Frame::Finished(Box::new(fin)));
    let files = batch.commit_named();
    let recorded = super::recording::end(rec, result.end.reason(), serve);
    match (files, recorded) {
        (Err(a), Err(b)) => {
            eprintln!("error: {a}");
            Err(b)
        }
        (Ok(done), Err(b)) => {
            if !done.is_empty() {
                eprintln!(
                    "pantocat: written, though the recording failed: {}",
                    done.join(", ")
                );
            }
            Err(b)
        }
        (files, Ok(())) => files.map(|_| ()),
    }
}

/// The command's outcome from how the run ended: a diverged run exits 1, a stopped one 130
/// (also one signalled after its last step), with what the results above cover.
fn exit_status(end: &RunEnd, signalled_after: bool, figures_dropped: bool) -> Result<()> {
    match end {
        RunEnd::Diverged(msg) => Err(Error::Run(format!(
            "{msg}; the results above cover what was computed"
        ))),
        RunEnd::Stopped(msg) => Err(Error::Interrupted(format!(
            "{}; the results above cover what was computed",
            msg.strip_prefix("interrupted ").unwrap_or(msg)
        ))),
        RunEnd::Completed if signalled_after => Err(Error::Interrupted(
            if figures_dropped {
                "after the last step; the results above and the other outputs are complete, the figures are not written"
            } else {
                "after the last step; the results above and the outputs are complete"
            }
            .into(),
        )),
        RunEnd::Completed => Ok(()),
    }
}
