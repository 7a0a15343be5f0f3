//! Optimisation over bounded parameters: the case's design values (paths of `--set`) each in
//! `[lo, hi]`, an objective statistic of the summary (worst or mean over the speeds) to
//! minimise, constraints on any statistic at every speed, a budget of evaluations and a seed.
//!
//! The optimiser is `argmin`'s particle swarm (SPSO 2011, Zambrano-Bigiarini et al. 2013): it
//! needs no gradient (the statistics of a run are not smooth in the design values), it keeps
//! every particle inside the bounds (positions are clamped to them, so a bound is reached
//! exactly), and a whole generation is known before any of it is evaluated, so each
//! generation is one [`Study`] of variants × speeds run in parallel ([`super::run_planned`]).
//! The swarm moves in the unit cube `[0, 1]^k`, mapped affinely to the bounds, so that
//! parameters of different units weigh alike. Its random numbers come from a Xoshiro256++
//! generator seeded with [`Problem::seed`]: the same problem and seed give the same history.
//!
//! A point is *feasible* if every run of it gives a summary that did not stop early
//! (divergence), has no contact loss inside the analysis window and meets every constraint.
//! An infeasible point is a result (its reason is kept), never an error; the swarm sees it as
//! [`INFEASIBLE_COST`] plus its relative constraint violation, so it is always worse than any
//! feasible point and the least violating is preferred. The best is the feasible point of
//! lowest objective (the first if tied); it is evaluated once more on its own, so its
//! statistics are those of a plain `pantocat run` of the case file written from it.

use super::{Outcome, Planned, Study, Variant, value_at};
use crate::case::{self, Case};
use crate::metrics::ForceStatistics;
use crate::report::Summary;
use crate::{Error, Result};
use argmin::core::{CostFunction, Executor};
use argmin::solver::particleswarm::ParticleSwarm;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::SeedableRng;
use serde::Serialize;
use serde::ser::SerializeMap;
use std::cell::RefCell;
use std::sync::atomic::AtomicBool;

/// The swarm's cost of an infeasible point (plus its violation): above any statistic.
pub const INFEASIBLE_COST: f64 = 1e9;
/// The cost of a point none of whose runs gave a summary (it diverged at once, or its model
/// cannot be built).
pub const FAILED_COST: f64 = 1e12;
/// Most evaluations one optimisation may ask for.
pub const MAX_BUDGET: usize = 100_000;
/// Most parameters.
pub const MAX_PARAMETERS: usize = 10;
/// The comment `--set` gives a replaced value (`case::source::SET_COMMENT`); the case text
/// written from a point replaces it on the optimised values.
const SET_COMMENT: &str = "set on the command line";

/// An argument echoed in a message, cut to a readable length.
fn echo(s: &str) -> String {
    const MAX: usize = 60;
    if s.chars().count() <= MAX {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(MAX).collect::<String>())
    }
}

/// A statistic of pantograph 1's summary at one speed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Statistic {
    Mean,
    Std,
    StatMax,
    StatMin,
    Max,
    Min,
    Loss,
    Uplift,
}

/// (statistic, its JSON name, what it is).
const STATISTICS: &[(Statistic, &str, &str)] = &[
    (Statistic::Mean, "mean_n", "mean Fm (N)"),
    (Statistic::Std, "std_n", "standard deviation σ (N)"),
    (Statistic::StatMax, "stat_max_n", "Fm + 3σ (N)"),
    (Statistic::StatMin, "stat_min_n", "Fm − 3σ (N)"),
    (Statistic::Max, "max_n", "actual maximum (N)"),
    (Statistic::Min, "min_n", "actual minimum (N)"),
    (Statistic::Loss, "loss_percent", "contact loss (%)"),
    (
        Statistic::Uplift,
        "uplift_max_mm",
        "largest uplift at a support (mm)",
    ),
];

impl Statistic {
    /// The JSON name (`std_n`), as in `run --json`.
    pub fn name(self) -> &'static str {
        STATISTICS
            .iter()
            .find(|s| s.0 == self)
            .map(|s| s.1)
            .unwrap_or("")
    }

    /// What it is, with its unit.
    pub fn describe(self) -> &'static str {
        STATISTICS
            .iter()
            .find(|s| s.0 == self)
            .map(|s| s.2)
            .unwrap_or("")
    }

    /// A statistic by its JSON name, or that name without the unit suffix (`std`, `stat_min`,
    /// `loss`, `uplift_max`); `flag` names the argument in the error.
    pub fn parse(name: &str, flag: &str) -> Result<Statistic> {
        let n = name.trim();
        STATISTICS
            .iter()
            .find(|(_, full, _)| {
                *full == n
                    || full
                        .rsplit_once('_')
                        .is_some_and(|(short, _)| !n.is_empty() && short == n)
            })
            .map(|s| s.0)
            .ok_or_else(|| {
                Error::input(
                    flag,
                    format!(
                        "`{}` is not a statistic: allowed are {}",
                        echo(n),
                        STATISTICS
                            .iter()
                            .map(|s| s.1)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })
    }

    /// Its value in one speed's statistics.
    pub fn of(self, s: &Stats) -> f64 {
        let f = &s.contact_force;
        match self {
            Statistic::Mean => f.mean_n,
            Statistic::Std => f.std_n,
            Statistic::StatMax => f.stat_max_n,
            Statistic::StatMin => f.stat_min_n,
            Statistic::Max => f.max_n,
            Statistic::Min => f.min_n,
            Statistic::Loss => f.loss_percent,
            Statistic::Uplift => s.uplift_max_mm,
        }
    }
}

/// How the objective combines the speeds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Over {
    /// The largest value over the speeds (the objective is minimised).
    Worst,
    /// The mean over the speeds.
    Mean,
}

impl Over {
    pub fn name(self) -> &'static str {
        match self {
            Over::Worst => "worst",
            Over::Mean => "mean",
        }
    }

    fn combine(self, values: &[f64]) -> f64 {
        match self {
            Over::Worst => values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Over::Mean => values.iter().sum::<f64>() / values.len() as f64,
        }
    }
}

/// A constraint `STATISTIC OP VALUE` (OP one of `>=`, `>`, `<=`, `<`), met at every speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constraint {
    pub statistic: Statistic,
    /// True for `>=` / `>` (a lower limit), false for `<=` / `<`.
    pub lower: bool,
    /// Whether equality is allowed (`>=`, `<=`).
    pub inclusive: bool,
    pub value: f64,
}

impl Constraint {
    /// Parses `stat_min_n>=20` (spaces allowed); errors name `--constraint ARG`.
    pub fn parse(arg: &str) -> Result<Constraint> {
        let flag = format!("--constraint {}", echo(arg));
        let ops = [
            (">=", true, true),
            ("<=", false, true),
            (">", true, false),
            ("<", false, false),
        ];
        let (at, op, lower, inclusive) = ops
            .iter()
            .filter_map(|&(op, lower, inclusive)| arg.find(op).map(|i| (i, op, lower, inclusive)))
            .min_by_key(|&(i, op, _, _)| (i, std::cmp::Reverse(op.len())))
            .ok_or_else(|| {
                Error::input(
                    &flag,
                    "expected STATISTIC OP VALUE with OP one of >=, >, <=, <, e.g. 'stat_min_n>=20'",
                )
            })?;
        let statistic = Statistic::parse(&arg[..at], &flag)?;
        let v = arg[at + op.len()..].trim();
        let value = v
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| {
                Error::input(
                    &flag,
                    format!("`{v}` is not a finite number: expected e.g. 'stat_min_n>=20'"),
                )
            })?;
        Ok(Constraint {
            statistic,
            lower,
            inclusive,
            value,
        })
    }

    /// The constraint as written (`stat_min_n >= 20`).
    pub fn text(&self) -> String {
        let op = match (self.lower, self.inclusive) {
            (true, true) => ">=",
            (true, false) => ">",
            (false, true) => "<=",
            (false, false) => "<",
        };
        format!("{} {op} {}", self.statistic.name(), self.value)
    }

    /// How far a value is from meeting it, relative to the limit's scale (0 when met; a
    /// NaN value is violated by 1).
    pub fn violation(&self, s: &Stats) -> f64 {
        let x = self.statistic.of(s);
        if x.is_nan() {
            return 1.0;
        }
        let met = match (self.lower, self.inclusive) {
            (true, true) => x >= self.value,
            (true, false) => x > self.value,
            (false, true) => x <= self.value,
            (false, false) => x < self.value,
        };
        if met {
            0.0
        } else {
            // a strict limit met with equality is violated by a little, not by nothing
            ((x - self.value).abs() / (self.value.abs() + 1.0)).max(1e-9)
        }
    }
}

/// One bounded parameter: a case path and its range.
#[derive(Clone, Debug, Serialize)]
pub struct Bound {
    pub path: String,
    pub lo: f64,
    pub hi: f64,
    /// Its value in the base case (it may lie outside the bounds).
    pub base: f64,
    pub unit: &'static str,
}

impl Bound {
    /// Parses `PATH=LO:HI` against the base case: the path must be a real-valued field, LO
    /// and HI finite with LO < HI. Errors name `--vary ARG`. (Whether the bounds are valid
    /// case values is checked by [`Problem::check`].)
    pub fn parse(arg: &str, base: &Case) -> Result<Bound> {
        let flag = format!("--vary {}", echo(arg));
        let (path, range) = arg.split_once('=').ok_or_else(|| {
            Error::input(
                &flag,
                "expected PATH=LO:HI, e.g. pantograph[0].static_force_n=60:90",
            )
        })?;
        let path = path.trim();
        let (lo, hi) = range.split_once(':').ok_or_else(|| {
            Error::input(
                &flag,
                format!(
                    "`{}` is not a range: expected LO:HI, e.g. 60:90",
                    range.trim()
                ),
            )
        })?;
        let num = |s: &str, which: &str| -> Result<f64> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    Error::input(
                        &flag,
                        format!("{which} `{}` is not a finite number", s.trim()),
                    )
                })
        };
        let (lo, hi) = (num(lo, "LO")?, num(hi, "HI")?);
        if lo >= hi {
            return Err(Error::input(
                &flag,
                format!("LO = {lo} is not below HI = {hi}: give LO < HI"),
            ));
        }
        if path == "run.speed_kmh" {
            return Err(Error::input(
                &flag,
                "the speed is not a design parameter here: give the speeds with --speeds",
            ));
        }
        let base_value = value_at(base, path).map_err(|e| match e {
            Error::Input { message, .. } => Error::input(&flag, format!("`{path}` {message}")),
            other => other,
        })?;
        let field = path.rsplit('.').next().unwrap_or(path);
        Ok(Bound {
            path: path.to_string(),
            lo,
            hi,
            base: base_value,
            unit: case::unit_of(field),
        })
    }

    /// The value at `u` in [0, 1] (clamped): lo + u (hi − lo), exactly lo at 0 and hi at 1.
    pub fn at(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if u == 1.0 {
            self.hi
        } else {
            self.lo + u * (self.hi - self.lo)
        }
    }
}

/// One speed's statistics of pantograph 1: the fields of `run --json`'s
/// `pantographs[0].contact_force`, plus `uplift_max_mm`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stats {
    pub speed_kmh: f64,
    #[serde(flatten)]
    pub contact_force: ForceStatistics,
    pub uplift_max_mm: f64,
}

impl Stats {
    pub fn of(s: &Summary) -> Stats {
        let p = &s.pantographs[0];
        Stats {
            speed_kmh: s.speed_kmh,
            contact_force: p.contact_force,
            uplift_max_mm: p.uplift_max_mm,
        }
    }
}

/// Parameter values by path, serialised as a JSON object in the order of the bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct Values(pub Vec<(String, f64)>);

impl Serialize for Values {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// One evaluated point.
#[derive(Clone, Debug, Serialize)]
pub struct Point {
    /// The objective (None when a run gave no summary).
    pub objective: Option<f64>,
    pub parameters: Values,
    pub feasible: bool,
    /// Why it is infeasible.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub infeasible: Option<String>,
    /// One entry per speed that gave a summary.
    pub per_speed: Vec<Stats>,
}

/// One entry of the history (the point, without its per-speed statistics).
#[derive(Clone, Debug, Serialize)]
pub struct Evaluation {
    /// 1, 2, … in the order the swarm asked for them.
    pub evaluation: usize,
    pub parameters: Values,
    pub objective: Option<f64>,
    pub feasible: bool,
    /// The best feasible objective up to and including this evaluation.
    pub best_so_far: Option<f64>,
}

/// An optimisation problem.
#[derive(Clone, Debug)]
pub struct Problem {
    /// The base case, its common overrides and the worker count.
    pub study: Study,
    pub bounds: Vec<Bound>,
    pub speeds_kmh: Vec<f64>,
    pub objective: Statistic,
    pub over: Over,
    pub constraints: Vec<Constraint>,
    /// Most evaluations (points; each is one run per speed).
    pub budget: usize,
    pub seed: u64,
}

/// The result of an optimisation (also the `--json` document).
#[derive(Clone, Debug, Serialize)]
pub struct Optimisation {
    pub case: String,
    /// The objective statistic's name (`std_n`).
    pub objective: &'static str,
    pub over: Over,
    pub speeds_kmh: Vec<f64>,
    pub constraints: Vec<String>,
    pub bounds: Vec<Bound>,
    pub seed: u64,
    pub budget: usize,
    /// Points the swarm evaluated (≤ budget: whole generations).
    pub evaluations: usize,
    pub particles: usize,
    pub baseline: Baseline,
    /// None if no evaluated point was feasible.
    pub best: Option<Point>,
    pub history: Vec<Evaluation>,
}

/// The base case's own evaluation.
#[derive(Clone, Debug, Serialize)]
pub struct Baseline {
    pub objective: Option<f64>,
    pub feasible: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub infeasible: Option<String>,
    pub per_speed: Vec<Stats>,
}

/// What the optimiser reports as it goes.
pub enum Progress {
    /// One run (one point at one speed) finished.
    Run,
    /// A point was evaluated: its number and the best feasible objective so far.
    Evaluated {
        evaluation: usize,
        best: Option<f64>,
    },
}

impl Problem {
    /// Checks the problem before anything runs: bounds, speeds, budget, and that the base
    /// case with every parameter at its lower bound, then at its upper bound, is a valid case
    /// at every speed (a bound outside a field's allowed range is named by its `--vary`).
    pub fn check(&self) -> Result<()> {
        if self.bounds.is_empty() {
            return Err(Error::input(
                "--vary",
                "no parameter to vary: give at least one --vary PATH=LO:HI",
            ));
        }
        if self.bounds.len() > MAX_PARAMETERS {
            return Err(Error::input(
                "--vary",
                format!(
                    "{} parameters: at most {MAX_PARAMETERS} are allowed",
                    self.bounds.len()
                ),
            ));
        }
        for (i, b) in self.bounds.iter().enumerate() {
            if self.bounds[..i].iter().any(|o| o.path == b.path) {
                return Err(Error::input(
                    format!("--vary {}", b.path),
                    "is given twice: give each parameter once",
                ));
            }
            for s in &self.study.sets {
                if s.split_once('=').map(|(p, _)| p.trim()) == Some(b.path.as_str()) {
                    return Err(Error::input(
                        "--set",
                        format!(
                            "`--set {s}` would be replaced by the optimised `{}`: drop it",
                            b.path
                        ),
                    ));
                }
            }
        }
        if self.speeds_kmh.is_empty() {
            return Err(Error::input(
                "--speeds",
                "is empty: give at least one speed",
            ));
        }
        if !(4..=MAX_BUDGET).contains(&self.budget) {
            return Err(Error::input(
                "--budget",
                format!(
                    "{} is not allowed: the budget (evaluations) must be 4 to {MAX_BUDGET}",
                    self.budget
                ),
            ));
        }
        for (side, u) in [("LO", 0.0), ("HI", 1.0)] {
            let x = vec![u; self.bounds.len()];
            for &v in &self.speeds_kmh {
                self.study
                    .case_of(Some(&self.variant(&x)), Some(v))
                    .map_err(|e| match e {
                        Error::Input { field, message } => {
                            let b = self.bounds.iter().find(|b| b.path == field);
                            match b {
                                Some(b) => Error::input(
                                    format!("--vary {}={}:{}", b.path, b.lo, b.hi),
                                    format!(
                                        "{side}: {}",
                                        message.split(" [from `--set").next().unwrap_or("")
                                    ),
                                ),
                                None => Error::Input { field, message },
                            }
                        }
                        other => other,
                    })?;
            }
        }
        Ok(())
    }

    /// Particles per generation: 10 + 2k (SPSO's usual size for a few parameters), fewer if
    /// the budget would not give two generations.
    pub fn particles(&self) -> usize {
        (10 + 2 * self.bounds.len()).min(self.budget / 2).max(2)
    }

    /// Points the swarm will evaluate: whole generations within the budget.
    pub fn evaluations(&self) -> usize {
        let n = self.particles();
        n * (self.budget / n)
    }

    /// The parameter values of a point of the unit cube.
    pub fn values(&self, x: &[f64]) -> Values {
        Values(
            self.bounds
                .iter()
                .zip(x)
                .map(|(b, &u)| (b.path.clone(), b.at(u)))
                .collect(),
        )
    }

    /// The variant of a point (its values as `--set` overrides, written to read back exactly).
    pub fn variant(&self, x: &[f64]) -> Variant {
        Problem::variant_of(&self.values(x))
    }

    /// The variant that sets these values.
    pub fn variant_of(values: &Values) -> Variant {
        let sets: Vec<String> = values.0.iter().map(|(p, v)| format!("{p}={v:?}")).collect();
        Variant::new(&sets.join(" "), sets.clone())
    }

    /// Evaluates points (each at every speed) as one study run in parallel. A point whose
    /// case is not valid, or whose run fails, is infeasible; a stop is the error.
    pub fn evaluate(
        &self,
        points: &[Vec<f64>],
        stop: &AtomicBool,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Vec<Point>> {
        let mut runs = Vec::new();
        let mut invalid: Vec<Option<String>> = vec![None; points.len()];
        for (i, x) in points.iter().enumerate() {
            let v = self.variant(x);
            let cases: Result<Vec<Case>> = self
                .speeds_kmh
                .iter()
                .map(|&s| self.study.case_of(Some(&v), Some(s)))
                .collect();
            match cases {
                Ok(cs) => {
                    runs.extend(
                        cs.into_iter()
                            .zip(&self.speeds_kmh)
                            .map(|(case, &s)| Planned {
                                variant: i,
                                speed_kmh: Some(s),
                                case,
                            }),
                    )
                }
                Err(e) => invalid[i] = Some(format!("not a valid case: {e}")),
            }
        }
        let outcomes =
            super::run_planned(&runs, self.study.jobs, stop, &|_| progress(Progress::Run))?;
        if let Some(e) = outcomes.iter().find_map(|o| match &o.summary {
            Err(e @ Error::Interrupted(_)) => Some(e.clone()),
            _ => None,
        }) {
            return Err(e);
        }
        Ok(points
            .iter()
            .enumerate()
            .map(|(i, x)| {
                let mine: Vec<&Outcome> = outcomes.iter().filter(|o| o.variant == i).collect();
                self.point(x, &mine, invalid[i].take())
            })
            .collect())
    }

    /// A point from its runs' outcomes (one per speed).
    fn point(&self, x: &[f64], outcomes: &[&Outcome], invalid: Option<String>) -> Point {
        let parameters = self.values(x);
        let mut why = invalid;
        let mut per_speed = Vec::new();
        for o in outcomes {
            let v = o.speed_kmh.unwrap_or(f64::NAN);
            match &o.summary {
                Ok(s) => {
                    let st = Stats::of(s);
                    if why.is_none() {
                        why = self.infeasibility(s, &st);
                    }
                    per_speed.push(st);
                }
                Err(e) => {
                    why.get_or_insert_with(|| format!("at {v} km/h: {e}"));
                }
            }
        }
        let objective = (per_speed.len() == self.speeds_kmh.len() && !per_speed.is_empty())
            .then(|| {
                let vals: Vec<f64> = per_speed.iter().map(|s| self.objective.of(s)).collect();
                self.over.combine(&vals)
            })
            .filter(|o| !o.is_nan());
        if objective.is_none() && why.is_none() {
            why = Some("the objective is not a number".into());
        }
        Point {
            objective,
            parameters,
            feasible: why.is_none(),
            infeasible: why,
            per_speed,
        }
    }

    /// Why one speed's run makes its point infeasible, if it does.
    fn infeasibility(&self, s: &Summary, st: &Stats) -> Option<String> {
        let v = s.speed_kmh;
        if let Some(why) = &s.stopped_early {
            return Some(format!("at {v} km/h the run stopped early: {why}"));
        }
        let p = &s.pantographs[0];
        if p.contact_loss_events.iter().any(|e| e.in_window) || p.contact_force.loss_percent > 0.0 {
            return Some(format!(
                "at {v} km/h contact is lost inside the analysis window ({:.3} %)",
                p.contact_force.loss_percent
            ));
        }
        self.constraints
            .iter()
            .find(|c| c.violation(st) > 0.0)
            .map(|c| {
                format!(
                    "at {v} km/h {} = {:.3} does not meet {}",
                    c.statistic.name(),
                    c.statistic.of(st),
                    c.text()
                )
            })
    }

    /// The swarm's cost of a point: the objective if feasible, else [`INFEASIBLE_COST`] plus
    /// its constraint violations and contact loss (or [`FAILED_COST`] without summaries).
    fn cost(&self, p: &Point) -> f64 {
        match (p.feasible, p.objective) {
            (true, Some(o)) => o,
            _ if p.per_speed.len() < self.speeds_kmh.len() => FAILED_COST,
            _ => {
                let v: f64 = p
                    .per_speed
                    .iter()
                    .map(|s| {
                        self.constraints.iter().map(|c| c.violation(s)).sum::<f64>()
                            + s.contact_force.loss_percent / 100.0
                    })
                    .sum();
                INFEASIBLE_COST * (1.0 + v.min(1e3))
            }
        }
    }

    /// The base case itself, evaluated at every speed.
    pub fn baseline(
        &self,
        stop: &AtomicBool,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Baseline> {
        let runs = self
            .speeds_kmh
            .iter()
            .map(|&s| {
                Ok(Planned {
                    variant: 0,
                    speed_kmh: Some(s),
                    case: self.study.case_of(None, Some(s))?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let outcomes =
            super::run_planned(&runs, self.study.jobs, stop, &|_| progress(Progress::Run))?;
        if let Some(e) = outcomes.iter().find_map(|o| match &o.summary {
            Err(e @ Error::Interrupted(_)) => Some(e.clone()),
            _ => None,
        }) {
            return Err(e);
        }
        let refs: Vec<&Outcome> = outcomes.iter().collect();
        let p = self.point(&[], &refs, None);
        Ok(Baseline {
            objective: p.objective,
            feasible: p.feasible,
            infeasible: p.infeasible,
            per_speed: p.per_speed,
        })
    }

    /// Runs the optimisation: the baseline, then the swarm over whole generations within the
    /// budget, then the best point once more on its own. A stop (the flag) is
    /// [`Error::Interrupted`].
    pub fn run(
        &self,
        stop: &AtomicBool,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Optimisation> {
        self.check()?;
        let baseline = self.baseline(stop, progress)?;
        let k = self.bounds.len();
        let particles = self.particles();
        let generations = self.budget / particles;
        let swarm = Swarm {
            problem: self,
            stop,
            progress,
            history: RefCell::new(Vec::new()),
            best: RefCell::new(None),
            error: RefCell::new(None),
        };
        let solver = ParticleSwarm::new((vec![0.0; k], vec![1.0; k]), particles)
            .with_rng_generator(Xoshiro256PlusPlus::seed_from_u64(self.seed));
        let ran = Executor::new(&swarm, solver)
            .configure(|s| s.max_iters(generations as u64 - 1))
            .run();
        if let Some(e) = swarm.error.borrow_mut().take() {
            return Err(e);
        }
        if let Err(e) = ran {
            return Err(Error::Run(format!("the optimiser failed: {e}")));
        }
        let history = swarm.history.into_inner();
        let best = match swarm.best.into_inner() {
            Some((x, _)) => {
                let again = self.evaluate(&[x], stop, progress)?;
                again.into_iter().next()
            }
            None => None,
        };
        Ok(Optimisation {
            case: self.study.name.clone(),
            objective: self.objective.name(),
            over: self.over,
            speeds_kmh: self.speeds_kmh.clone(),
            constraints: self.constraints.iter().map(Constraint::text).collect(),
            bounds: self.bounds.clone(),
            seed: self.seed,
            budget: self.budget,
            evaluations: history.len(),
            particles,
            baseline,
            best,
            history,
        })
    }

    /// The base case text with the best values (and the common overrides) edited in with
    /// `toml_edit`, comments kept: each optimised value is marked `# from pantocat optimise`,
    /// each common `--set` keeps its `# set on the command line`, and `header` (comment lines)
    /// goes on top.
    pub fn case_text(&self, values: &Values, header: &str) -> Result<String> {
        const HELD: &str = "# pantocat-optimise-held-mark";
        let mark = format!("# {SET_COMMENT}");
        let first = case::load_text(
            &self.study.name,
            self.study.text.clone(),
            None,
            &self.study.sets,
        )?;
        let held = first.resolved.replace(&mark, HELD);
        let sets: Vec<String> = values.0.iter().map(|(p, v)| format!("{p}={v:?}")).collect();
        let second = case::load_text(&self.study.name, held, None, &sets)?;
        let body = second
            .resolved
            .replace(&mark, "# from pantocat optimise")
            .replace(HELD, &mark);
        let mut out = String::new();
        for line in header.lines() {
            out.push_str("# ");
            out.push_str(line);
            out.push('\n');
        }
        out.push_str(&body);
        Ok(out)
    }
}

/// The cost function the swarm sees: each generation is one parallel study; the history and
/// the best are kept here, in the order of evaluation.
struct Swarm<'a> {
    problem: &'a Problem,
    stop: &'a AtomicBool,
    progress: &'a (dyn Fn(Progress) + Sync),
    history: RefCell<Vec<Evaluation>>,
    /// The best feasible point so far (unit-cube position, objective).
    best: RefCell<Option<(Vec<f64>, f64)>>,
    /// The error that ended the optimisation (a stop), returned to the caller.
    error: RefCell<Option<Error>>,
}

impl CostFunction for &Swarm<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        Ok(self.bulk_cost(std::slice::from_ref(x))?[0])
    }

    fn bulk_cost<P>(&self, params: &[P]) -> std::result::Result<Vec<f64>, argmin::core::Error>
    where
        P: std::borrow::Borrow<Vec<f64>>,
    {
        let points: Vec<Vec<f64>> = params.iter().map(|p| p.borrow().clone()).collect();
        let evaluated = match self.problem.evaluate(&points, self.stop, self.progress) {
            Ok(e) => e,
            Err(e) => {
                let msg = e.to_string();
                *self.error.borrow_mut() = Some(e);
                return Err(argmin::core::Error::msg(msg));
            }
        };
        let mut history = self.history.borrow_mut();
        let mut best = self.best.borrow_mut();
        let mut costs = Vec::with_capacity(points.len());
        for (x, p) in points.into_iter().zip(evaluated) {
            if let (true, Some(o)) = (p.feasible, p.objective)
                && best.as_ref().is_none_or(|b| o < b.1)
            {
                *best = Some((x, o));
            }
            costs.push(self.problem.cost(&p));
            let n = history.len() + 1;
            let best_so_far = best.as_ref().map(|b| b.1);
            history.push(Evaluation {
                evaluation: n,
                parameters: p.parameters,
                objective: p.objective,
                feasible: p.feasible,
                best_so_far,
            });
            (self.progress)(Progress::Evaluated {
                evaluation: n,
                best: best_so_far,
            });
        }
        Ok(costs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_parse_by_name_and_short_name() {
        assert_eq!(Statistic::parse("std", "-").unwrap(), Statistic::Std);
        assert_eq!(Statistic::parse("std_n", "-").unwrap(), Statistic::Std);
        assert_eq!(
            Statistic::parse("stat_min", "-").unwrap(),
            Statistic::StatMin
        );
        assert_eq!(
            Statistic::parse("uplift_max_mm", "-").unwrap(),
            Statistic::Uplift
        );
        assert_eq!(Statistic::parse("loss", "-").unwrap(), Statistic::Loss);
        let e = Statistic::parse("sigma", "--objective").unwrap_err();
        assert_eq!(e.field(), Some("--objective"));
        assert!(e.to_string().contains("std_n"), "{e}");
    }

    #[test]
    fn constraints_parse_and_measure_violation() {
        let c = Constraint::parse("stat_min_n>=20").unwrap();
        assert_eq!(
            (c.statistic, c.lower, c.inclusive, c.value),
            (Statistic::StatMin, true, true, 20.0)
        );
        let c = Constraint::parse(" mean_n < 140 ").unwrap();
        assert_eq!(
            (c.statistic, c.lower, c.inclusive, c.value),
            (Statistic::Mean, false, false, 140.0)
        );
        for bad in ["stat_min_n=20", "nope>=1", "std_n>=x", "std_n>=inf", ">=3"] {
            let e = Constraint::parse(bad).unwrap_err();
            assert!(e.field().unwrap().starts_with("--constraint"), "{bad}: {e}");
        }
        let mut f = ForceStatistics {
            mean_n: 100.0,
            std_n: 30.0,
            stat_max_n: 190.0,
            stat_min_n: 10.0,
            max_n: 180.0,
            min_n: 40.0,
            loss_percent: 0.0,
            samples: 10,
        };
        let s = |f: ForceStatistics| Stats {
            speed_kmh: 300.0,
            contact_force: f,
            uplift_max_mm: 50.0,
        };
        let c = Constraint::parse("stat_min_n>0").unwrap();
        assert_eq!(c.violation(&s(f)), 0.0);
        f.stat_min_n = 0.0;
        assert!(
            c.violation(&s(f)) > 0.0,
            "a strict limit met with equality is violated"
        );
        f.stat_min_n = -9.0;
        assert!((c.violation(&s(f)) - 9.0).abs() < 1e-12);
    }

    #[test]
    fn bounds_parse_map_and_refuse() {
        let (c, _) = Case::load("en50318").unwrap();
        let b = Bound::parse("pantograph[0].static_force_n=100:140", &c).unwrap();
        assert_eq!((b.lo, b.hi, b.base, b.unit), (100.0, 140.0, 120.0, "N"));
        assert_eq!(b.at(0.0), 100.0);
        assert_eq!(b.at(1.0), 140.0);
        assert_eq!(b.at(0.5), 120.0);
        assert_eq!(b.at(-3.0), 100.0);
        for bad in [
            "pantograph[0].static_force_n",
            "pantograph[0].static_force_n=100",
            "pantograph[0].static_force_n=140:100",
            "pantograph[0].static_force_n=100:100",
            "pantograph[0].static_force_n=a:3",
            "pantograph[0].nope=1:2",
            "line.spans=1:3",
            "run.speed_kmh=200:300",
        ] {
            let e = Bound::parse(bad, &c).unwrap_err();
            assert_eq!(e.exit_code(), 2, "{bad}");
            assert!(e.field().unwrap().starts_with("--vary"), "{bad}: {e}");
        }
    }
}
