//! Optimisation over bounded parameters: the case's design values (paths of `--set`) each in
//! `[lo, hi]`, an objective statistic of the summary (worst or mean over the speeds) to
//! minimise, constraints on any statistic at every speed, a budget of evaluations and a seed.
//!
//! Three methods ([`Method`]), each asking for batches of points of the unit cube `[0, 1]^k`
//! (mapped affinely to the bounds, so that parameters of different units weigh alike), each
//! batch one [`Study`] of variants × speeds run in parallel ([`super::run_planned`]):
//! - [`Method::Bayes`] (the default): Bayesian optimisation, a Gaussian-process surrogate of
//!   the objective and of each constraint and the expected improvement ([`bayes`]), from a
//!   Latin-hypercube start that includes the baseline and both bounds of every parameter;
//! - [`Method::Pso`]: `argmin`'s particle swarm (SPSO 2011, `swarm`), a generation a batch;
//! - [`Method::Random`]: uniform random points, the benchmark's yardstick.
//!
//! Their random numbers come from a Xoshiro256++ generator seeded with [`Problem::seed`] and
//! nothing depends on the thread count: the same problem and seed give the same history.
//! How they compare, measured: `examples/optimise_bench.rs` and docs/optimisation.md.
//!
//! A point is *feasible* if every run of it gives a summary that did not stop early
//! (divergence), has no contact loss inside the analysis window and meets every constraint.
//! An infeasible point is a result (its reason is kept), never an error; the swarm sees it as
//! [`INFEASIBLE_COST`] plus its relative constraint violation, so it is always worse than any
//! feasible point and the least violating is preferred. The best is the feasible point of
//! lowest objective (the first if tied); it is evaluated once more on its own, so its
//! statistics are those of a plain `pantocat run` of the case file written from it.

pub mod bayes;
mod design;
mod gp;
mod spec;
#[cfg(feature = "optimise")]
mod swarm;
mod track;

pub use spec::{Bound, Constraint, Over, Statistic, Stats, Values};

use super::{Outcome, Planned, Study, Variant};
use crate::case::{self, Case};
use crate::report::Summary;
use crate::{Error, Result};
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::SeedableRng;
use serde::Serialize;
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
// The comment `--set` gives a replaced value: the case text written from a point replaces
// it on the optimised values.
use crate::case::SET_COMMENT;

/// The optimisation method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Bayesian optimisation (Gaussian process, expected improvement): the default.
    Bayes,
    /// Particle swarm (SPSO 2011).
    Pso,
    /// Uniform random points.
    Random,
}

impl Method {
    /// The names `--method` takes.
    pub const NAMES: [&'static str; 3] = ["bayes", "pso", "random"];

    pub fn name(self) -> &'static str {
        match self {
            Method::Bayes => "bayes",
            Method::Pso => "pso",
            Method::Random => "random",
        }
    }

    /// What it is, in words.
    pub fn describe(self) -> &'static str {
        match self {
            Method::Bayes => "Bayesian optimisation (Gaussian process, expected improvement)",
            Method::Pso => "particle swarm",
            Method::Random => "random search",
        }
    }

    /// A method by name (`flag` names the argument in the error).
    pub fn parse(name: &str, flag: &str) -> Result<Method> {
        match name.trim() {
            "bayes" => Ok(Method::Bayes),
            "pso" => Ok(Method::Pso),
            "random" => Ok(Method::Random),
            other => Err(Error::input(
                flag,
                format!(
                    "`{other}` is not a method: allowed are {}",
                    Method::NAMES.join(", ")
                ),
            )),
        }
    }
}

/// What evaluates a batch of unit-cube points: [`Problem::evaluate`] ([`Direct`]) unless a
/// caller puts something in front of it (the benchmark's cache of evaluated points).
pub trait Evaluate {
    /// The points' results, in order (one parallel study).
    fn evaluate(
        &self,
        problem: &Problem,
        points: &[Vec<f64>],
        stop: &AtomicBool,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Vec<Point>>;

    /// The base case's result ([`Problem::baseline`]).
    fn baseline(
        &self,
        problem: &Problem,
        stop: &AtomicBool,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Point> {
        problem.baseline(stop, progress)
    }
}

/// Runs every point ([`Problem::evaluate`]).
pub struct Direct;

impl Evaluate for Direct {
    fn evaluate(
        &self,
        problem: &Problem,
        points: &[Vec<f64>],
        stop: &AtomicBool,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Vec<Point>> {
        problem.evaluate(points, stop, progress)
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
    /// It failed outright, not by a constraint: a run gave no summary or stopped early, or
    /// contact was lost in the window (its objective, if any, is not one to model).
    #[serde(skip)]
    pub failed: bool,
    /// The parameters at a bound, by path: `"lo"` or `"hi"` (the best point's only).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub on_bound: Vec<OnBound>,
}

/// A parameter of the best point that ended on one of its bounds.
#[derive(Clone, Debug, Serialize)]
pub struct OnBound {
    pub path: String,
    /// `"lo"` or `"hi"`.
    pub bound: &'static str,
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
    pub method: Method,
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
    pub method: Method,
    /// Points evaluated (≤ budget: the swarm runs whole generations).
    pub evaluations: usize,
    /// The swarm's particles per generation (`pso` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub particles: Option<usize>,
    /// The points of the Bayesian optimiser's space-filling start (`bayes` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_points: Option<usize>,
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
        if cfg!(not(feature = "optimise")) && self.method == Method::Pso {
            return Err(Error::input(
                "--method",
                "pso: the particle swarm is argmin's, left out of this build (cargo feature `optimise`); bayes and random are built in",
            ));
        }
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
                            // the field blamed, or a bound the message names (a rule that
                            // ties fields together, e.g. the speed below the wave speed of
                            // the varied tension, blames the speed given with --speeds)
                            let b =
                                self.bounds.iter().find(|b| b.path == field).or_else(|| {
                                    self.bounds.iter().find(|b| names(&message, &b.path))
                                });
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

    /// The swarm's particles per generation: 10 + 2k (SPSO's usual size for a few
    /// parameters), fewer if the budget would not give two generations.
    pub fn particles(&self) -> usize {
        (10 + 2 * self.bounds.len()).min(self.budget / 2).max(2)
    }

    /// Points that will be evaluated: the budget (the swarm: whole generations within it).
    pub fn evaluations(&self) -> usize {
        match self.method {
            Method::Pso => {
                let n = self.particles();
                n * (self.budget / n)
            }
            Method::Bayes | Method::Random => self.budget,
        }
    }

    /// The baseline's position in the unit cube, if every parameter's base value lies inside
    /// its bounds ([`Bound::base_position`], which maps back to it exactly).
    pub fn baseline_position(&self) -> Option<Vec<f64>> {
        self.bounds.iter().map(Bound::base_position).collect()
    }

    /// Runs the evaluations will take: one per point and speed, the baseline's and the
    /// best's re-run included (the Bayesian start reuses the baseline's).
    pub fn runs(&self) -> usize {
        let reused =
            usize::from(self.method == Method::Bayes && self.baseline_position().is_some());
        (self.evaluations() + 2 - reused) * self.speeds_kmh.len()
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
        let mut failed = invalid.is_some();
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
                    failed |= self.lost_or_stopped(s);
                    per_speed.push(st);
                }
                Err(e) => {
                    failed = true;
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
        if objective.is_none() {
            failed = true;
            if why.is_none() {
                why = Some("the objective is not a number".into());
            }
        }
        Point {
            objective,
            parameters,
            feasible: why.is_none(),
            infeasible: why,
            per_speed,
            failed,
            on_bound: Vec::new(),
        }
    }

    /// Whether a run stopped early or lost contact inside the window.
    fn lost_or_stopped(&self, s: &Summary) -> bool {
        let p = &s.pantographs[0];
        s.stopped_early.is_some()
            || p.contact_loss_events.iter().any(|e| e.in_window)
            || p.contact_force.loss_percent > 0.0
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
    #[cfg(feature = "optimise")]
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

    /// The base case itself, evaluated at every speed (its parameters are its base values
    /// only when they lie inside the bounds, otherwise empty).
    pub fn baseline(
        &self,
        stop: &AtomicBool,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Point> {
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
        let x = self.baseline_position().unwrap_or_default();
        Ok(self.point(&x, &refs, None))
    }

    /// Runs the optimisation: the baseline, then the method within the budget, then the best
    /// point once more on its own. A stop (the flag) is [`Error::Interrupted`].
    pub fn run(
        &self,
        stop: &AtomicBool,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Optimisation> {
        self.run_with(&Direct, stop, progress)
    }

    /// As [`Problem::run`], every point (the baseline and the best's re-run on its own
    /// included) evaluated by `evaluator`.
    pub fn run_with(
        &self,
        evaluator: &dyn Evaluate,
        stop: &AtomicBool,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<Optimisation> {
        self.check()?;
        let base = evaluator.baseline(self, stop, progress)?;
        let mut tracker = track::Tracker::new(self, evaluator, stop, progress);
        match self.method {
            Method::Bayes => {
                let start = self.baseline_position().map(|x| (x, base.clone()));
                bayes::search(&mut tracker, start)?;
            }
            #[cfg(feature = "optimise")]
            Method::Pso => {
                let cell = std::cell::RefCell::new(tracker);
                swarm::fly(&cell, self.particles(), self.budget / self.particles())?;
                tracker = cell.into_inner();
            }
            #[cfg(not(feature = "optimise"))]
            Method::Pso => unreachable!("refused by check()"),
            Method::Random => {
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(self.seed);
                let k = self.bounds.len();
                let xs: Vec<Vec<f64>> = (0..self.budget)
                    .map(|_| design::uniform_point(&mut rng, k))
                    .collect();
                for chunk in xs.chunks(16) {
                    tracker.evaluate(chunk.to_vec())?;
                }
            }
        }
        let best = match tracker.best_position() {
            Some(x) => {
                let again = evaluator.evaluate(self, std::slice::from_ref(&x), stop, progress)?;
                again.into_iter().next().map(|mut p| {
                    p.on_bound = self.on_bound(&x);
                    p
                })
            }
            None => None,
        };
        let evaluations = tracker.len();
        Ok(Optimisation {
            case: self.study.name.clone(),
            objective: self.objective.name(),
            over: self.over,
            speeds_kmh: self.speeds_kmh.clone(),
            constraints: self.constraints.iter().map(Constraint::text).collect(),
            bounds: self.bounds.clone(),
            seed: self.seed,
            budget: self.budget,
            method: self.method,
            evaluations,
            particles: (self.method == Method::Pso).then(|| self.particles()),
            initial_points: (self.method == Method::Bayes)
                .then(|| bayes::initial_points(self.bounds.len(), self.budget)),
            baseline: Baseline {
                objective: base.objective,
                feasible: base.feasible,
                infeasible: base.infeasible,
                per_speed: base.per_speed,
            },
            best,
            history: tracker.history,
        })
    }

    /// The parameters of a unit-cube point that lie on a bound.
    pub fn on_bound(&self, x: &[f64]) -> Vec<OnBound> {
        self.bounds
            .iter()
            .zip(x)
            .filter_map(|(b, &u)| {
                let v = b.at(u);
                let bound = if v == b.lo {
                    "lo"
                } else if v == b.hi {
                    "hi"
                } else {
                    return None;
                };
                Some(OnBound {
                    path: b.path.clone(),
                    bound,
                })
            })
            .collect()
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

/// Whether `message` names the field `path` (as a whole path: `contact_wire.tension_n` is
/// not named by `contact_wire.tension_n_max`).
fn names(message: &str, path: &str) -> bool {
    message.match_indices(path).any(|(i, _)| {
        let after = message[i + path.len()..].chars().next();
        !after.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '[' || c == '.')
    })
}
