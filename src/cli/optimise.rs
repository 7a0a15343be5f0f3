//! `pantocat optimise` (alias `optimize`): Bayesian optimisation (or a particle swarm, or
//! random search) over bounded design parameters (the library's `study::optimise`). Prints the best parameters and a table of the baseline
//! against the best at each speed; optional case file of the best (`--out`), JSON and a Rerun
//! recording of the history (`--save`). No feasible point is exit 1.

use super::args::OptimiseArgs;
use super::case_args::input_file;
use super::output;
use super::signals;
use super::study_args::{jobs_of, parse_list};
use pantocat::assess::{Limits, UpliftSpace};
use pantocat::study::Study;
use pantocat::study::optimise::{
    Bound, Constraint, Method, Optimisation, Over, Problem, Progress, Statistic, Stats, bayes,
};
use pantocat::{Error, Result};
use std::sync::Mutex;

/// The outputs, checked before the run.
struct Outputs {
    out: Option<output::Target>,
    json: Option<output::Target>,
    save: Option<output::Target>,
}

pub fn optimise(args: OptimiseArgs) -> Result<()> {
    let problem = problem_of(&args)?;
    let outputs = plan_outputs(&args)?;
    signals::check("the runs")?;
    let started = std::time::Instant::now();
    let runs = problem.runs();
    eprintln!(
        "optimising {} parameters ({}): {} evaluations (budget {}), {} runs on {} threads, seed {}",
        problem.bounds.len(),
        method_plan(&problem),
        problem.evaluations(),
        problem.budget,
        runs,
        problem.study.jobs,
        problem.seed
    );
    let bar = super::progress::runs_bar("optimise", runs as u64, args.quiet);
    let total = problem.evaluations();
    let last = Mutex::new(String::new());
    let progress = |p: Progress| match p {
        Progress::Run => bar.inc(1),
        Progress::Evaluated { evaluation, best } => {
            let msg = match best {
                Some(b) => format!("eval {evaluation}/{total}, best {b:.3}"),
                None => format!("eval {evaluation}/{total}, none feasible"),
            };
            if let Ok(mut l) = last.lock() {
                *l = msg.clone();
            }
            bar.set_message(msg);
        }
    };
    signals::on_first_signal(
        "stopping: an interrupted optimisation writes nothing (signal again to quit at once)",
    );
    signals::announce("optimise");
    let result = problem.run(&signals::stop_flag(), &progress);
    bar.finish_and_clear();
    let result = result?;
    let wall_s = started.elapsed().as_secs_f64();
    print!("{}", table(&problem, &result, wall_s));
    let mut written: Result<()> = Ok(());
    if let Some(t) = &outputs.json {
        let text = serde_json::to_string_pretty(&result)
            .map_err(|e| Error::Run(format!("the result cannot be written as JSON: {e}")));
        written = written.and(text.and_then(|j| output::write(t, &j)));
    }
    if let (Some(t), Some(best)) = (&outputs.out, &result.best) {
        let text = problem.case_text(&best.parameters, &header(&problem, &result));
        written = written.and(text.and_then(|s| output::write(t, &s)));
    }
    if let Some(t) = &outputs.save {
        written = written.and(save(t, &problem, &result));
    }
    written?;
    if result.best.is_none() {
        return Err(Error::Run(format!(
            "no feasible variant: none of the {} evaluated points meets every constraint without contact loss or divergence{}",
            result.evaluations,
            if outputs.out.is_some() {
                " (no --out file written)"
            } else {
                ""
            }
        )));
    }
    Ok(())
}

#[cfg(feature = "record")]
fn save(t: &output::Target, problem: &Problem, result: &Optimisation) -> Result<()> {
    super::optimise_save::save(t, problem, result)
}

#[cfg(not(feature = "record"))]
fn save(_: &output::Target, _: &Problem, _: &Optimisation) -> Result<()> {
    Err(Error::input(
        "--save",
        "needs the Rerun recording: build with the `record` feature (the default)",
    ))
}

/// The problem from the arguments, checked (exit 2 on bad input, before any run).
fn problem_of(args: &OptimiseArgs) -> Result<Problem> {
    let jobs = jobs_of(args.jobs)?;
    let objective = Statistic::parse(&args.objective, "--objective")?;
    let over = match args.over.as_str() {
        "mean" => Over::Mean,
        _ => Over::Worst,
    };
    let mut constraints = Vec::new();
    let mut assess_limits = false;
    for c in &args.constraints {
        if c.trim() == "assess" {
            assess_limits = true;
        } else {
            constraints.push(Constraint::parse(c)?);
        }
    }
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
    if args.save.is_some() && cfg!(not(feature = "record")) {
        return Err(Error::input(
            "--save",
            "needs the Rerun recording: build with the `record` feature (the default)",
        ));
    }
    let mut study = Study::load(&args.case.case)?;
    study.sets = args.case.set.clone();
    study.jobs = jobs;
    let base = study.base_case(None)?;
    if assess_limits {
        constraints.extend(assess_constraints(&args.limits, &base)?);
    }
    let bounds = args
        .vary
        .iter()
        .map(|v| Bound::parse(v, &base))
        .collect::<Result<Vec<_>>>()?;
    let problem = Problem {
        method: Method::parse(&args.method, "--method")?,
        speeds_kmh: speeds.unwrap_or_else(|| vec![base.run.speed_kmh]),
        study,
        bounds,
        objective,
        over,
        constraints,
        budget: args.budget,
        seed: args.seed,
    };
    problem.check()?;
    Ok(problem)
}

/// `--constraint assess`: every criterion of the limit set that the case can be assessed on,
/// as constraints at every speed (each speed as a line speed); said on stderr.
fn assess_constraints(limits: &str, base: &pantocat::case::Case) -> Result<Vec<Constraint>> {
    let limits = Limits::load(limits)?;
    let uplift = base
        .supports
        .steady_arm_uplift_space_m
        .map(|space_m| UpliftSpace {
            space_m,
            provenance: String::new(),
        });
    let used = pantocat::assess::constraints(&limits, uplift.as_ref());
    for c in &limits.criteria {
        let status = if used.iter().any(|(u, _)| u.id == c.id) {
            c.tag.words()
        } else {
            "not assessed: the case gives no supports.steady_arm_uplift_space_m"
        };
        eprintln!("--constraint assess: {} ({status})", c.text);
    }
    Ok(used.into_iter().map(|(_, k)| k).collect())
}

fn plan_outputs(args: &OptimiseArgs) -> Result<Outputs> {
    let input = input_file(&args.case.case);
    let mut planned = output::plan_given(
        &[input.as_deref()],
        &[
            ("--out", args.out.as_deref()),
            ("--json", args.json.as_deref()),
            ("--save", args.save.as_deref()),
        ],
        |_| Vec::new(),
    )?;
    Ok(Outputs {
        out: planned.take("--out"),
        json: planned.take("--json"),
        save: planned.take("--save"),
    })
}

/// What the problem asks, in words.
fn goal(p: &Problem) -> String {
    let speeds: Vec<String> = p.speeds_kmh.iter().map(|v| super::num(*v)).collect();
    let mut s = format!(
        "minimise the {} {} ({}) over {} km/h",
        p.over.name(),
        p.objective.name(),
        p.objective.describe(),
        speeds.join(", ")
    );
    if !p.constraints.is_empty() {
        let c: Vec<String> = p.constraints.iter().map(Constraint::text).collect();
        s.push_str(&format!(" subject to {}", c.join(", ")));
    }
    s.push_str(" and no contact loss in the window");
    s
}

/// How the method spends the budget, in words.
fn method_plan(p: &Problem) -> String {
    match p.method {
        Method::Bayes => format!(
            "{}: {} start points, then {} a batch",
            p.method.describe(),
            bayes::initial_points(p.bounds.len(), p.budget),
            bayes::BATCH_POINTS
        ),
        Method::Pso => format!(
            "{}: {} particles × {} generations",
            p.method.describe(),
            p.particles(),
            p.budget / p.particles()
        ),
        Method::Random => p.method.describe().to_string(),
    }
}

/// A parameter value as the case files write it (a float keeps its `.0`), with `(lo)` or
/// `(hi)` when it is on a bound.
fn value_text(b: &Bound, v: f64) -> String {
    let mark = if v == b.lo {
        " (lo)"
    } else if v == b.hi {
        " (hi)"
    } else {
        ""
    };
    format!("{v:?}{mark}")
}

/// The header comment of the `--out` file.
fn header(p: &Problem, r: &Optimisation) -> String {
    format!(
        "Optimised by `pantocat optimise {}` ({}, seed {}, {} evaluations):\n{}.\nThe values marked \"from pantocat optimise\" come from this optimisation; objective {:.6} (baseline {}).\n",
        p.study.name,
        p.method.describe(),
        r.seed,
        r.evaluations,
        goal(p),
        r.best
            .as_ref()
            .and_then(|b| b.objective)
            .unwrap_or(f64::NAN),
        r.baseline
            .objective
            .map(|o| format!("{o:.6}"))
            .unwrap_or_else(|| "none".into())
    )
}

/// The result as text: the goal, the parameters (bounds, baseline, best), the objective, and
/// baseline against best at each speed.
pub fn table(p: &Problem, r: &Optimisation, wall_s: f64) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(out, "optimise {}: {}", r.case, goal(p));
    let _ = writeln!(
        out,
        "{}: {} evaluations (budget {}), seed {}, {:.1} s wall",
        method_plan(p),
        r.evaluations,
        r.budget,
        r.seed,
        wall_s
    );
    let feasible = r.history.iter().filter(|e| e.feasible).count();
    let _ = writeln!(out, "feasible points: {feasible} of {}", r.evaluations);
    parameters(&mut out, r);
    objective(&mut out, r);
    per_speed(&mut out, r);
    out
}

/// The table's parameter block: each bound, its baseline and best value.
fn parameters(out: &mut String, r: &Optimisation) {
    use std::fmt::Write as _;
    let w = r
        .bounds
        .iter()
        .map(|b| b.path.chars().count())
        .max()
        .unwrap_or(9)
        .max(9);
    let best: Vec<String> = r
        .bounds
        .iter()
        .enumerate()
        .map(|(i, b)| {
            r.best
                .as_ref()
                .map(|p| value_text(b, p.parameters.0[i].1))
                .unwrap_or_else(|| "-".into())
        })
        .collect();
    let bw = best
        .iter()
        .map(|s| s.chars().count())
        .max()
        .unwrap_or(4)
        .max(4);
    let _ = writeln!(
        out,
        "\n{:<w$} {:>12} {:>12} {:>12} {:>bw$}  unit",
        "parameter", "lo", "hi", "baseline", "best"
    );
    for (b, best) in r.bounds.iter().zip(&best) {
        let _ = writeln!(
            out,
            "{:<w$} {:>12} {:>12} {:>12} {:>bw$}  {}",
            b.path,
            super::num(b.lo),
            super::num(b.hi),
            super::num(b.base),
            best,
            b.unit
        );
    }
    if let Some(b) = r.best.as_ref().filter(|b| !b.on_bound.is_empty()) {
        let _ = writeln!(
            out,
            "(lo)/(hi): {} of {} parameters ended on a bound: a wider range may go further",
            b.on_bound.len(),
            r.bounds.len()
        );
    }
}

/// The objective line: baseline and best, and the change.
fn objective(out: &mut String, r: &Optimisation) {
    use std::fmt::Write as _;
    let obj = |o: Option<f64>| o.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
    let _ = write!(
        out,
        "\nobjective ({} {}): baseline {}{}",
        r.over.name(),
        r.objective,
        obj(r.baseline.objective),
        match &r.baseline.infeasible {
            Some(why) => format!(" (infeasible: {why})"),
            None => String::new(),
        }
    );
    match &r.best {
        Some(b) => {
            let change = match (r.baseline.objective, b.objective) {
                (Some(a), Some(c)) if a != 0.0 => format!(" ({:+.1} %)", 100.0 * (c - a) / a.abs()),
                _ => String::new(),
            };
            let _ = writeln!(out, " → best {}{change}", obj(b.objective));
        }
        None => {
            let _ = writeln!(out, " → no feasible variant");
        }
    }
}

/// The statistics of the baseline and the best point at every speed.
fn per_speed(out: &mut String, r: &Optimisation) {
    use std::fmt::Write as _;
    let _ = write!(out, "\n{:>6}  {:<8}", "km/h", "point");
    for (st, w) in Statistic::ALL.iter().zip(OPTIMISE_WIDTHS) {
        let _ = write!(out, " {:>w$}", st.header());
    }
    out.push('\n');
    let row = |out: &mut String, v: f64, label: &str, s: Option<&Stats>| {
        let speed = if label == "baseline" {
            format!("{v:.1}")
        } else {
            String::new()
        };
        match s {
            Some(s) => {
                let _ = write!(out, "{speed:>6}  {label:<8}");
                for (st, w) in Statistic::ALL.iter().zip(OPTIMISE_WIDTHS) {
                    let _ = write!(out, " {:>w$.p$}", st.of(s), p = st.decimals());
                }
                out.push('\n');
            }
            None => {
                let _ = writeln!(out, "{speed:>6}  {label:<8} (no summary)");
            }
        }
    };
    for &v in &r.speeds_kmh {
        let at = |list: &[Stats]| list.iter().find(|s| s.speed_kmh == v).copied();
        row(out, v, "baseline", at(&r.baseline.per_speed).as_ref());
        if let Some(b) = &r.best {
            row(out, v, "best", at(&b.per_speed).as_ref());
        }
    }
}

/// Column widths of the optimiser's table (in the order of `Statistic::ALL`).
const OPTIMISE_WIDTHS: [usize; 8] = [8, 7, 8, 8, 8, 8, 7, 10];
