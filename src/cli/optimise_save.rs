//! The Rerun recording of `pantocat optimise --save`: the history (the objective of each
//! evaluation, feasible and infeasible apart, and the best so far, on an `evaluation`
//! timeline) and the filtered contact force of the baseline and the best at each speed on one
//! plot per speed (on a `position_mm` timeline, over the analysis window). The baseline and
//! the best are run once more here for their time series. Written in memory, then to the
//! checked path atomically. Feature `record` only.

use super::output;
use pantocat::case::Case;
use pantocat::dynamics::simulation::{self, Model, NoObserver};
use pantocat::record::APPLICATION_ID;
use pantocat::report;
use pantocat::study::optimise::{Optimisation, Problem};
use pantocat::{Error, Result};
use rerun::{RecordingStream, Scalars, SeriesLines, SeriesPoints, TextDocument, TimeColumn};

/// Most force samples per series (the window is decimated evenly to at most this many).
const MAX_SAMPLES: usize = 2000;

fn rec_err(e: impl std::fmt::Display) -> Error {
    Error::Record(format!("the optimisation recording: {e}"))
}

/// Filtered force of pantograph 1 over the window: (position in mm, force in N), decimated.
fn force_series(case: &Case) -> Result<(Vec<i64>, Vec<f64>)> {
    let model = Model::build(case)?;
    let result = simulation::run(&model, &mut NoObserver);
    let analysis = report::analyse(&model, &result);
    let [a, b] = case.analysis_window_m();
    let x = &result.pantographs[0].x_m;
    let f = &analysis.filtered_force_n[0];
    let inside: Vec<usize> = (0..x.len().min(f.len()))
        .filter(|&i| (a..=b).contains(&x[i]))
        .collect();
    let every = inside.len().div_ceil(MAX_SAMPLES).max(1);
    let picked: Vec<usize> = inside.into_iter().step_by(every).collect();
    Ok((
        picked
            .iter()
            .map(|&i| (x[i] * 1000.0).round() as i64)
            .collect(),
        picked.iter().map(|&i| f[i]).collect(),
    ))
}

pub fn save(target: &output::Target, problem: &Problem, r: &Optimisation) -> Result<()> {
    // the cases to draw: baseline and best at each speed
    let mut cases: Vec<(String, Case)> = Vec::new();
    for &v in &problem.speeds_kmh {
        let label = format!("force/{}_kmh", super::num(v));
        cases.push((
            format!("{label}/baseline"),
            problem.study.case_of(None, Some(v))?,
        ));
        if let Some(best) = &r.best {
            cases.push((
                format!("{label}/best"),
                problem
                    .study
                    .case_of(Some(&Problem::variant_of(&best.parameters)), Some(v))?,
            ));
        }
    }
    let series: Vec<Result<(Vec<i64>, Vec<f64>)>> = std::thread::scope(|s| {
        let handles: Vec<_> = cases
            .iter()
            .map(|(_, c)| s.spawn(move || force_series(c)))
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(Error::Run("a recording run panicked".into())))
            })
            .collect()
    });
    let (rec, storage) = rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_name(format!("optimise {}", r.case))
        .memory()
        .map_err(rec_err)?;
    log_history(&rec, problem, r).map_err(rec_err)?;
    let speeds: Vec<String> = problem.speeds_kmh.iter().map(|&v| super::num(v)).collect();
    pantocat::record::optimise_recording(&rec, &speeds)?;
    for ((path, _), s) in cases.iter().zip(series) {
        let (pos, force) = s?;
        rec.log_static(
            path.as_str(),
            &SeriesLines::new()
                .with_names([path.rsplit('/').next().unwrap_or("")])
                .with_colors([if path.ends_with("/best") {
                    rerun::Color::from_rgb(90, 200, 120)
                } else {
                    rerun::Color::from_rgb(170, 170, 180)
                }])
                .with_widths([if path.ends_with("/best") { 2.0 } else { 1.25 }]),
        )
        .map_err(rec_err)?;
        let n = force.len();
        let columns = Scalars::new(force)
            .columns(std::iter::repeat_n(1, n))
            .map_err(rec_err)?;
        rec.send_columns(
            path.as_str(),
            [TimeColumn::new_sequence("position_mm", pos)],
            columns,
        )
        .map_err(rec_err)?;
    }
    rec.flush_blocking().map_err(rec_err)?;
    let bytes = storage.drain_as_bytes().map_err(rec_err)?;
    output::write_bytes(target, &bytes)
}

/// The history on the `evaluation` timeline, and the summary: the parameters as a table
/// (readable names; the case paths beside them), the objective and the statistics.
fn log_history(
    rec: &RecordingStream,
    problem: &Problem,
    r: &Optimisation,
) -> rerun::RecordingStreamResult<()> {
    let name = r.objective;
    rec.log_static(
        "history/objective",
        &SeriesPoints::new()
            .with_names([format!("{name} (feasible)")])
            .with_colors([rerun::Color::from_rgb(80, 170, 255)]),
    )?;
    rec.log_static(
        "history/infeasible",
        &SeriesPoints::new()
            .with_names([format!("{name} (infeasible)")])
            .with_colors([rerun::Color::from_rgb(130, 130, 130)]),
    )?;
    rec.log_static(
        "history/best_so_far",
        &SeriesLines::new()
            .with_names(["best so far"])
            .with_colors([rerun::Color::from_rgb(90, 200, 120)])
            .with_widths([2.0]),
    )?;
    if let Some(o) = r.baseline.objective {
        rec.log_static(
            "history/baseline",
            &SeriesLines::new()
                .with_names(["baseline"])
                .with_colors([rerun::Color::from_rgb(170, 170, 180)]),
        )?;
        for n in [1, r.evaluations.max(1)] {
            rec.set_time_sequence("evaluation", n as i64);
            rec.log("history/baseline", &Scalars::new([o]))?;
        }
    }
    for e in &r.history {
        rec.set_time_sequence("evaluation", e.evaluation as i64);
        if let Some(o) = e.objective {
            let path = if e.feasible {
                "history/objective"
            } else {
                "history/infeasible"
            };
            rec.log(path, &Scalars::new([o]))?;
        }
        if let Some(b) = e.best_so_far {
            rec.log("history/best_so_far", &Scalars::new([b]))?;
        }
    }
    rec.reset_time();
    rec.log_static("summary", &TextDocument::from_markdown(summary(problem, r)))?;
    Ok(())
}

/// The summary document (markdown).
fn summary(problem: &Problem, r: &Optimisation) -> String {
    use std::fmt::Write as _;
    let base = problem.study.case_of(None, None).ok();
    let speeds: Vec<String> = r.speeds_kmh.iter().map(|&v| super::num(v)).collect();
    let mut md = format!(
        "# Optimisation of {}\n\nMinimise the {} {} over {} km/h{}; {} evaluations (seed {}).\n\n",
        r.case,
        match r.over {
            pantocat::study::optimise::Over::Worst => "worst",
            pantocat::study::optimise::Over::Mean => "mean",
        },
        r.objective,
        speeds.join(", "),
        if r.constraints.is_empty() {
            String::new()
        } else {
            format!(" subject to {}", r.constraints.join(", "))
        },
        r.evaluations,
        r.seed
    );
    md.push_str("| parameter | lower | upper | baseline | best | case path |\n|---|---:|---:|---:|---:|---|\n");
    for b in &r.bounds {
        let best = r
            .best
            .as_ref()
            .and_then(|p| p.parameters.0.iter().find(|(k, _)| *k == b.path))
            .map(|(_, v)| *v);
        let best_text = match best {
            Some(v) if v <= b.lo || v >= b.hi => format!("{} (at the bound)", super::num(v)),
            Some(v) => format!("{v:.6}"),
            None => "-".into(),
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {best_text} | `{}` |",
            pantocat::case::readable_name(base.as_ref(), &b.path),
            super::num(b.lo),
            super::num(b.hi),
            super::num(b.base),
            b.path
        );
    }
    let _ = writeln!(
        md,
        "\n**Objective**: baseline {} → best {}.",
        r.baseline
            .objective
            .map_or_else(|| "-".into(), |v| format!("{v:.3}")),
        r.best
            .as_ref()
            .and_then(|p| p.objective)
            .map_or_else(|| "no feasible point".into(), |v| format!("{v:.3}"))
    );
    md
}
