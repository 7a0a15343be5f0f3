//! `pantocat assess`: a case run at several speeds (the study module, in parallel) and every
//! pantograph checked against a limit set (`pantocat::assess`): one block per speed and
//! pantograph (value, limit, margin, PASS/FAIL), the verdict, and optional JSON, CSV and a
//! figure of each figure against the speed with its limits and the pass region.

use super::args::AssessArgs;
use super::output;
use super::signals;
use super::study_args::{jobs_of, output_targets, parse_list};
use pantocat::assess::{self, Assessment, Limits, UpliftSpace};
use pantocat::case;
use pantocat::plot::{
    self,
    assess::{AssessPanel, AssessPlot, LimitCurve, Series},
};
use pantocat::report::Summary;
use pantocat::study::optimise::{Statistic, Stats};
use pantocat::study::{self, Study};
use pantocat::{Error, Result};

/// The steady-arm uplift space of the case, with its provenance comment.
fn uplift_space(loaded: &case::Loaded) -> Option<UpliftSpace> {
    let path = "supports.steady_arm_uplift_space_m";
    loaded
        .case
        .supports
        .steady_arm_uplift_space_m
        .map(|space_m| UpliftSpace {
            space_m,
            provenance: loaded
                .provenance
                .get(path)
                .cloned()
                .unwrap_or_else(|| "no provenance given".into()),
        })
}

pub fn assess(args: AssessArgs) -> Result<()> {
    let limits = Limits::load(&args.limits)?;
    let jobs = jobs_of(args.jobs)?;
    let mut study = Study::load(&args.case.case)?;
    study.sets = args.case.set.clone();
    study.jobs = jobs;
    let loaded = case::load_text(&args.case.case, study.text().to_string(), None, &study.sets)?;
    let speeds = match &args.speeds {
        Some(s) => parse_list(s, "--speeds")?,
        None => vec![loaded.case.run.speed_kmh],
    };
    if let Some(l) = args.line_speed
        && !speeds.iter().any(|v| (v - l).abs() < 1e-9)
    {
        return Err(Error::input(
            "--line-speed",
            format!(
                "{} km/h is not one of --speeds: the line speed must be one of the speeds assessed",
                super::num(l)
            ),
        ));
    }
    study.speeds_kmh = speeds.clone();
    // every run loaded and validated before anything runs
    let runs = study.prepare()?;
    let (json, csv, plot_target) = output_targets(
        &args.case.case,
        args.json.as_deref(),
        args.csv.as_deref(),
        args.plot.as_deref(),
    )?;
    let uplift = uplift_space(&loaded);
    // the limits and how they apply, before the runs (a long study shows them at once)
    let mut preview = assess::assess(
        &loaded.case.name,
        &limits,
        uplift.as_ref(),
        args.line_speed,
        &[],
    );
    preview.speeds_kmh = speeds.clone();
    print!("{}", preview.criteria_text());
    signals::check("the runs")?;
    eprintln!(
        "assess {}: {} speeds on {jobs} threads",
        loaded.case.name,
        runs.len()
    );
    let bar = super::progress::runs_bar("assess", runs.len() as u64, args.quiet);
    signals::announce(&format!("assess: {} runs", runs.len()));
    let outcomes = study::run_planned(&runs, jobs, &signals::stop_flag(), &|_| bar.inc(1));
    bar.finish_and_clear();
    let outcomes = outcomes?;
    let results: Vec<(f64, Result<Summary>)> = speeds
        .iter()
        .zip(outcomes)
        .map(|(&v, o)| (v, o.summary))
        .collect();
    let a = assess::assess(
        &loaded.case.name,
        &limits,
        uplift.as_ref(),
        args.line_speed,
        &results,
    );
    print!("{}", a.table());
    // every output is attempted even if one fails; the first failure is reported
    let mut written: Result<()> = Ok(());
    if let Some(t) = &csv {
        written = written.and(output::write(t, &a.csv()));
    }
    if let Some(t) = &json {
        written = written.and(a.json().and_then(|j| output::write(t, &j)));
    }
    if let Some((t, format)) = &plot_target {
        let figure = figure(&a, &limits, uplift.as_ref(), &results);
        written =
            written.and(plot::render(&figure, *format).and_then(|b| output::write_bytes(t, &b)));
    }
    // an interruption first, then a failed run, then a failed write, then the verdict
    let interrupted = results
        .iter()
        .filter(|(_, r)| matches!(r, Err(Error::Interrupted(_))))
        .count();
    if interrupted > 0 {
        return Err(Error::Interrupted(format!(
            "{} of {} runs done; the rows above are those",
            results.len() - interrupted,
            results.len()
        )));
    }
    if let Some(f) = a.failed_runs.first() {
        let e = results
            .iter()
            .find_map(|(v, r)| match r {
                Err(e) if (v - f.speed_kmh).abs() < 1e-9 => Some(e.clone()),
                _ => None,
            })
            .unwrap_or_else(|| Error::Run(format!("the run at {} km/h: {}", f.speed_kmh, f.error)));
        return Err(e);
    }
    written?;
    if args.strict && !a.verdict.pass {
        return Err(Error::Verdict(format!(
            "the verdict is FAIL (--strict): {}",
            a.verdict.text
        )));
    }
    Ok(())
}

/// The panel title of a statistic (`σ (N)`).
fn panel_title(s: Statistic) -> String {
    let header = s.header();
    let name = header.trim_end_matches(s.unit()).trim();
    format!("{name} ({})", s.unit())
}

/// The figure: one panel per assessed statistic, each pantograph's values against the speed,
/// the limits (speed-only limits on a fine grid; a limit that depends on Fm at the speeds
/// assessed, one curve per pantograph).
fn figure(
    a: &Assessment,
    limits: &Limits,
    uplift: Option<&UpliftSpace>,
    results: &[(f64, Result<Summary>)],
) -> AssessPlot {
    let used = assess::constraints(limits, uplift);
    let done: Vec<&Summary> = results
        .iter()
        .filter_map(|(_, r)| r.as_ref().ok())
        .filter(|s| s.stopped_early.is_none())
        .collect();
    let pantographs = done.first().map_or(0, |s| s.pantographs.len());
    let (vlo, vhi) = a
        .speeds_kmh
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let mut stats: Vec<Statistic> = Vec::new();
    for (c, _) in &used {
        if !stats.contains(&c.statistic) {
            stats.push(c.statistic);
        }
    }
    let panels = stats
        .iter()
        .map(|&stat| {
            let series = (0..pantographs)
                .map(|i| {
                    let points: Vec<(f64, f64)> = done
                        .iter()
                        .map(|s| (s.speed_kmh, stat.of(&Stats::of_pantograph(s, i))))
                        .collect();
                    let failing = a
                        .rows
                        .iter()
                        .filter(|r| r.pantograph == i + 1)
                        .filter(|r| {
                            r.checks
                                .iter()
                                .any(|c| c.statistic == stat.name() && !c.pass)
                        })
                        .filter_map(|r| {
                            points
                                .iter()
                                .find(|p| (p.0 - r.speed_kmh).abs() < 1e-9)
                                .copied()
                        })
                        .collect();
                    let name = done
                        .first()
                        .map(|s| s.pantographs[i].name.clone())
                        .unwrap_or_default();
                    Series {
                        label: format!("pantograph {} ({name})", i + 1),
                        points,
                        failing,
                    }
                })
                .collect();
            let mut curves = Vec::new();
            for (c, k) in used.iter().filter(|(c, _)| c.statistic == stat) {
                let upper = !k.lower;
                if k.per_mean == 0.0 {
                    let n = 100;
                    let points = (0..=n)
                        .map(|j| {
                            let v = vlo + (vhi - vlo) * j as f64 / n as f64;
                            let mut st = done
                                .first()
                                .map(|s| Stats::of(s))
                                .unwrap_or_else(|| empty_stats(v));
                            st.speed_kmh = v;
                            (v, k.limit(&st))
                        })
                        .collect();
                    curves.push(LimitCurve {
                        label: c.text.clone(),
                        points,
                        upper,
                    });
                } else {
                    for i in 0..pantographs {
                        let points = done
                            .iter()
                            .map(|s| (s.speed_kmh, k.limit(&Stats::of_pantograph(s, i))))
                            .collect();
                        let who = if pantographs > 1 {
                            format!(" (pantograph {})", i + 1)
                        } else {
                            String::new()
                        };
                        curves.push(LimitCurve {
                            label: format!("{}{who}", c.text),
                            points,
                            upper,
                        });
                    }
                }
            }
            AssessPanel {
                title: panel_title(stat),
                series,
                limits: curves,
            }
        })
        .collect();
    let verdict = if a.verdict.pass { "PASS" } else { "FAIL" };
    AssessPlot {
        title: format!(
            "{} against the limits `{}`: {verdict}",
            a.case, a.limits_name
        ),
        panels,
    }
}

/// Statistics of nothing at speed `v`, for a limit that depends on the speed only.
fn empty_stats(v: f64) -> Stats {
    Stats {
        speed_kmh: v,
        contact_force: pantocat::metrics::ForceStatistics {
            mean_n: 0.0,
            std_n: 0.0,
            stat_max_n: 0.0,
            stat_min_n: 0.0,
            max_n: 0.0,
            min_n: 0.0,
            loss_percent: 0.0,
            samples: 0,
        },
        uplift_max_mm: 0.0,
    }
}
