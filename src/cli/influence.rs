//! `pantocat influence`: which parameters matter, ranked. Each parameter is moved by ±step
//! (relative) around its case value, every variant runs at every speed (the library's
//! `study::influence`), and the central differences are printed as a table ranked by |Δσ|,
//! with optional JSON and CSV.

use super::args::InfluenceArgs;
use super::output;
use super::signals;
use super::study_args::{jobs_of, parse_list};
use pantocat::plot::{self, tornado::Stat, tornado::Tornado};
use pantocat::study::influence::{self, Deltas, Influence, Parameter};
use pantocat::study::{self, Study};
use pantocat::{Error, Result};

/// Most parameters in one study (each is two runs per speed).
const MAX_PARAMS: usize = 100;

/// An influence study set up from its arguments, not yet run: the parameters, the speeds
/// and the study (every parameter at ±step at every speed). The local run ([`influence`]) and
/// a job directory (`pantocat plan`, `collect`) are both made from it.
pub(crate) struct Setup {
    pub study: Study,
    params: Vec<Parameter>,
    speeds: Vec<f64>,
}

/// Sets an influence study up. `text` is the case text when it is already at hand (a job
/// directory's copy); otherwise the case named by the arguments is read.
pub(crate) fn setup(args: &InfluenceArgs, text: Option<super::job::CaseText>) -> Result<Setup> {
    influence::check_step(args.step)?;
    let jobs = jobs_of(args.jobs)?;
    let speeds = match &args.speeds {
        Some(s) if s.trim().is_empty() => {
            return Err(Error::input(
                "--speeds",
                "is empty: give at least one speed, e.g. 250,300",
            ));
        }
        Some(s) => Some(parse_list(s, "--speeds")?),
        None => None,
    };
    if args.params.len() > MAX_PARAMS {
        return Err(Error::input(
            "--param",
            format!(
                "{} parameters: at most {MAX_PARAMS} are allowed (each is two runs per speed)",
                args.params.len()
            ),
        ));
    }
    let mut base_study = match text {
        Some(t) => t.study(&args.case.case),
        None => Study::load(&args.case.case)?,
    };
    base_study.sets = args.case.set.clone();
    base_study.jobs = jobs;
    let base = base_study.base_case(None)?;
    let speeds = speeds.unwrap_or_else(|| vec![base.run.speed_kmh]);
    let params: Vec<Parameter> = if args.params.is_empty() {
        let (params, skipped) = influence::default_parameters(&base);
        for p in skipped {
            eprintln!(
                "pantocat: skipping {p}: it is 0 in this case (a relative step cannot move it)"
            );
        }
        params
    } else {
        let mut params: Vec<Parameter> = Vec::new();
        for p in &args.params {
            let p = p.trim();
            if p == "run.speed_kmh" {
                return Err(Error::input(
                    "--param run.speed_kmh",
                    "the speed is not a design parameter here: give the speeds with --speeds",
                ));
            }
            let q = Parameter::of(&base, p).map_err(|e| match e {
                Error::Input { field, message } => Error::Input {
                    field: format!("--param {field}"),
                    message,
                },
                other => other,
            })?;
            if params.iter().any(|o| o.path == q.path) {
                return Err(Error::input(
                    format!("--param {p}"),
                    "is given twice: give each parameter once",
                ));
            }
            params.push(q);
        }
        params
    };
    if params.is_empty() {
        return Err(Error::input(
            "--param",
            "no parameter to vary (every default one is 0 in this case): name some with --param",
        ));
    }
    for s in &args.case.set {
        let set_path = s.split_once('=').map(|(p, _)| p.trim()).unwrap_or("");
        if params.iter().any(|p| p.path == set_path) {
            return Err(Error::input(
                "--set",
                format!(
                    "`--set {s}` would be replaced by the ±step variants of `{set_path}`: drop it (the --set value would not be the centre)"
                ),
            ));
        }
    }
    Ok(Setup {
        // with the base case at every speed (each side of a tornado bar is measured from it)
        study: influence::study_with_base(&base_study, &params, args.step, &speeds),
        params,
        speeds,
    })
}

pub fn influence(args: InfluenceArgs) -> Result<()> {
    signals::on_first_signal(
        "stopping: a ranking needs every run, so an interrupted influence study writes nothing (signal again to quit at once)",
    );
    let setup = setup(&args, None)?;
    let (study, params, speeds, jobs) =
        (&setup.study, &setup.params, &setup.speeds, setup.study.jobs);
    let stat = match &args.plot {
        Some(_) => Some(Stat::parse("--plot-stat", &args.plot_stat)?),
        None => None,
    };
    // every variant loaded and validated at every speed before anything runs
    let runs = study.prepare()?;
    let (json, csv, plot_target) = plan_outputs(&args)?;
    signals::check("the runs")?;
    eprintln!(
        "running {} parameters × 2 × {} speeds + {} base = {} runs on {jobs} threads",
        params.len(),
        speeds.len(),
        speeds.len(),
        runs.len()
    );
    let bar = super::progress::runs_bar("influence", runs.len() as u64, args.quiet);
    signals::announce(&format!("influence: {} runs", runs.len()));
    let outcomes = study::run_planned(&runs, jobs, &signals::stop_flag(), &|_| bar.inc(1));
    bar.finish_and_clear();
    let plot = plot_target.as_ref().zip(stat).map(|((t, f), s)| (t, *f, s));
    setup.finish(&args, &outcomes?, json.as_ref(), csv.as_ref(), plot)
}

impl Setup {
    /// Ranks the outcomes of the study's runs (in its order), prints the table, writes the
    /// JSON, CSV and tornado chart, and returns the study's outcome (the first failed
    /// parameter's error).
    pub(crate) fn finish(
        &self,
        args: &InfluenceArgs,
        outcomes: &[study::Outcome],
        json: Option<&output::Target>,
        csv: Option<&output::Target>,
        plot: Option<(&output::Target, plot::Format, Stat)>,
    ) -> Result<()> {
        let (params, speeds) = (&self.params, &self.speeds);
        let result = influence::from_outcomes(&args.case.case, params, args.step, speeds, outcomes)
            .map_err(|e| match e {
                Error::Interrupted(m) => Error::Interrupted(format!(
                    "{m}; nothing is written (a ranking needs every run)"
                )),
                other => other,
            })?;
        print!("{}", table(&result));
        // every output staged, then all put in place or none
        let mut batch = output::Batch::default();
        if let Some(t) = json {
            let text = serde_json::to_string_pretty(&result)
                .map_err(|e| Error::Run(format!("the ranking cannot be written as JSON: {e}")));
            batch.add_text(t, text);
        }
        if let Some(t) = csv {
            batch.add_text(t, csv_text(&result));
        }
        if let Some((t, format, stat)) = plot {
            let figure = Tornado::of_influence(&result, stat);
            batch.add(t, plot::render(&figure, format));
        }
        batch.commit()?;
        for f in &result.failed {
            eprintln!(
                "pantocat: {} left out of the ranking: {}",
                f.path, f.message
            );
        }
        match result.failed.first() {
            Some(f) => Err(f.error.clone()),
            None => Ok(()),
        }
    }
}

/// The checked outputs: `--json`, `--csv`, and `--plot` with its format.
type Outputs = (
    Option<output::Target>,
    Option<output::Target>,
    Option<(output::Target, plot::Format)>,
);

fn plan_outputs(args: &InfluenceArgs) -> Result<Outputs> {
    super::study_args::output_targets(
        &args.case.case,
        args.json.as_deref(),
        args.csv.as_deref(),
        args.plot.as_deref(),
    )
}

/// The ranking as a table: one row per parameter (its first speed), the other speeds on the
/// lines below it.
pub fn table(r: &Influence) -> String {
    use std::fmt::Write as _;
    let pct = super::num(r.step * 100.0);
    let speeds: Vec<String> = r.speeds_kmh.iter().map(|v| super::num(*v)).collect();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "influence on {} at {} km/h: change of each statistic per +{pct} % of the parameter (central difference over ±{pct} %), ranked by |Δσ|",
        r.case,
        speeds.join(", ")
    );
    let w = r
        .ranking
        .iter()
        .map(|p| p.name.chars().count())
        .max()
        .unwrap_or(9)
        .max(9);
    let _ = write!(
        out,
        "{:>4}  {:<w$} {:>11} {:<6} {:>6}",
        "rank", "parameter", "base", "unit", "km/h"
    );
    for (st, cw) in Deltas::STATISTICS.iter().zip(INFLUENCE_WIDTHS) {
        let _ = write!(out, " {:>cw$}", format!("Δ{}", st.wide_header()));
    }
    out.push('\n');
    for p in &r.ranking {
        for (i, s) in p.per_speed.iter().enumerate() {
            let d = &s.delta_per_step;
            let (rank, path, base, unit) = if i == 0 {
                (
                    p.rank.to_string(),
                    p.name.as_str(),
                    super::num(p.base),
                    p.unit,
                )
            } else {
                (String::new(), "", String::new(), "")
            };
            let _ = write!(
                out,
                "{rank:>4}  {path:<w$} {base:>11} {unit:<6} {:>6.1}",
                s.speed_kmh
            );
            for (st, cw) in Deltas::STATISTICS.iter().zip(INFLUENCE_WIDTHS) {
                let x = d.get(*st).unwrap_or(f64::NAN);
                let _ = write!(out, " {x:>cw$.p$}", p = st.decimals());
            }
            out.push('\n');
        }
    }
    out
}

/// Column widths of the influence table's statistics (in the order of `Deltas::STATISTICS`).
const INFLUENCE_WIDTHS: [usize; 6] = [8, 8, 10, 8, 10, 8];

/// One CSV row per parameter and speed (through the `csv` crate: a path with a comma is
/// quoted).
pub fn csv_text(r: &Influence) -> Result<String> {
    let header = ["rank", "path", "base", "unit", "speed_kmh"]
        .into_iter()
        .map(String::from)
        .chain(Deltas::STATISTICS.iter().map(|st| st.name().to_string()))
        .collect::<Vec<_>>();
    let rows = r.ranking.iter().flat_map(|p| {
        p.per_speed.iter().map(move |s| {
            let d = &s.delta_per_step;
            [
                p.rank.to_string(),
                p.path.clone(),
                p.base.to_string(),
                p.unit.to_string(),
                s.speed_kmh.to_string(),
            ]
            .into_iter()
            .chain(
                Deltas::STATISTICS
                    .iter()
                    .map(|&st| d.get(st).unwrap_or(f64::NAN).to_string()),
            )
            .collect::<Vec<_>>()
        })
    });
    output::csv_text(std::iter::once(header).chain(rows))
}
