//! Design studies: one case run for a list of variants × a list of speeds, in parallel, each
//! run giving its [`Summary`] or its error.
//!
//! A variant is a list of case overrides by field path, in the syntax of `--set`
//! (`pantograph[0].static_force_n=132`), applied after the study's common overrides
//! ([`Study::sets`]) and before the speed. Every run's case is loaded and validated before
//! any run starts ([`Study::prepare`]: cheap, no model is built), so bad input fails the
//! whole study at once; each model is then built inside the worker that runs it, so memory
//! holds at most one model per worker. A run that fails (its model cannot be built, it
//! diverges, it panics) is a result, not a crash: its [`Outcome::summary`] is the error.
//!
//! Runs that differ only in pantograph fields (same line, mesh, integration, speed; see
//! [`batch::lockstep_compatible`]) are stepped together in lock-step batches on one factor
//! ([`plan_batches`], `dynamics::batch`) when [`Study::batch`] (or `PANTOCAT_BATCH`) allows
//! more than one lane: the same outcomes, bit for bit on the band factor. The default is 8
//! lanes ([`DEFAULT_BATCH`]; `PANTOCAT_BATCH=1` runs each variant on its own).
//!
//! - [`variant`]: [`Variant`] and the values of case fields by path;
//! - [`jobs`]: the study as a list of independent jobs for a batch system (`pantocat plan`,
//!   `job`, `collect`);
//! - [`influence`]: central differences of the statistics over relative parameter steps,
//!   ranked (`pantocat influence`);
//! - [`optimise`]: Bayesian optimisation (or a particle swarm, or random search) over bounded
//!   parameters, each batch of points one study (`pantocat optimise`).
//!
//! `pantocat sweep` and `pantocat influence` are built on it.
//!
//! # Example
//!
//! A case built in code, two variants of the static force at one speed, on one thread:
//!
//! ```
//! use pantocat::case::Case;
//! use pantocat::study::{Study, Variant};
//! use std::sync::atomic::AtomicBool;
//!
//! # fn main() -> pantocat::Result<()> {
//! let (mut case, _) = Case::load("en50318")?;
//! // a short run on a coarse mesh, to keep the example quick
//! case.line.element_length_m = 0.5;
//! case.run.end_m = Some(150.0);
//! case.run.analysis_window_m = Some([100.0, 150.0]);
//!
//! let mut study = Study::from_case(&case)?;
//! study.variants = vec![
//!     Variant::new("F0 = 110 N", ["pantograph[0].static_force_n=110"]),
//!     Variant::new("F0 = 130 N", ["pantograph[0].static_force_n=130"]),
//! ];
//! study.speeds_kmh = vec![250.0];
//! study.jobs = 1;
//! let outcomes = study.run(&AtomicBool::new(false), &|_| {})?;
//!
//! assert_eq!(outcomes.len(), 2);
//! let fm = |i: usize| -> pantocat::Result<f64> {
//!     let s = outcomes[i].summary.as_ref().map_err(|e| e.clone())?;
//!     Ok(s.pantographs[0].contact_force.mean_n)
//! };
//! // the mean contact force follows the static force, almost one to one
//! let slope = (fm(1)? - fm(0)?) / 20.0;
//! assert!((0.9..1.05).contains(&slope), "dFm/dF0 = {slope}");
//! # Ok(())
//! # }
//! ```

pub mod influence;
pub mod jobs;
pub mod optimise;
pub mod variant;

pub use variant::{Variant, value_at};

use crate::case::{self, Case};
use crate::catenary::Catenary;
use crate::dynamics::batch;
use crate::dynamics::simulation::{self, Model, Observer, RunEnd};
use crate::pantograph::Pantograph;
use crate::report::{self, Summary};
use crate::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};

/// A study: a base case, common overrides, variants and speeds.
#[derive(Clone, Debug)]
pub struct Study {
    /// The case name or file path given (for messages and [`case::Loaded::name`]).
    pub name: String,
    /// The base case's TOML text.
    text: String,
    /// Overrides applied to every variant, first (`--set`).
    pub sets: Vec<String>,
    /// The variants; empty means one variant, the base case itself.
    pub variants: Vec<Variant>,
    /// The speeds (km/h) each variant runs at; empty means each at its case's own
    /// `run.speed_kmh`.
    pub speeds_kmh: Vec<f64>,
    /// Worker threads: 0 = one per core, 1 = everything on one thread.
    pub jobs: usize,
    /// Most runs stepped together in one lock-step batch when they differ only in
    /// pantograph fields ([`batch::lockstep_compatible`]); 1 runs each on its own (the A/B
    /// switch). Default [`default_batch`] (8 unless `PANTOCAT_BATCH` says otherwise).
    pub batch: usize,
    /// The files the case refers to, by their text (a job directory's copies); None: read
    /// from the disk, relative to the case file.
    pub files: Option<std::sync::Arc<case::CaseFiles>>,
}

/// An error of one run of a study, saying which run (`which`: the variant and the speed);
/// the field blamed stays the same.
fn in_run(e: Error, which: &str) -> Error {
    if which.is_empty() {
        return e;
    }
    let tell = |m: String| format!("{m} (in the run {which})");
    match e {
        Error::Input { field, message } => Error::Input {
            field,
            message: tell(message),
        },
        Error::File {
            path,
            message,
            input,
        } => Error::File {
            path,
            message: tell(message),
            input,
        },
        Error::Statics(m) => Error::Statics(tell(m)),
        Error::Run(m) => Error::Run(tell(m)),
        other => other,
    }
}

/// One run of a study, loaded and validated, not yet built.
#[derive(Clone, Debug)]
pub struct Planned {
    /// Index into [`Study::variants`] (0 for the base case when there are none).
    pub variant: usize,
    /// The speed given to the run, None for the case's own.
    pub speed_kmh: Option<f64>,
    pub case: Case,
}

/// What one run of a study gave.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub variant: usize,
    pub speed_kmh: Option<f64>,
    /// The run's summary (one that diverged has `stopped_early` set and covers what was
    /// computed), or why there is none: [`Error::Interrupted`] if the stop flag ended it.
    pub summary: Result<Summary>,
}

impl Study {
    /// A study of a built-in case or a case file (read once, here).
    pub fn load(name_or_path: &str) -> Result<Study> {
        Ok(Study::from_text(
            name_or_path,
            case::read_source(name_or_path)?,
        ))
    }

    /// A study of a case given as TOML text.
    pub fn from_text(name: &str, text: String) -> Study {
        Study {
            name: name.to_string(),
            text,
            sets: Vec::new(),
            variants: Vec::new(),
            speeds_kmh: Vec::new(),
            jobs: 0,
            batch: default_batch(),
            files: None,
        }
    }

    /// A study of a case built in code (it is written as TOML, which the overrides edit).
    pub fn from_case(case: &Case) -> Result<Study> {
        let text = toml::to_string(case)
            .map_err(|e| Error::input("", format!("the case cannot be written as TOML: {e}")))?;
        Ok(Study::from_text(&case.name, text))
    }

    /// The base case's TOML text, as read.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The base case with the common overrides, at `speed_kmh` (None: its own), validated.
    pub fn base_case(&self, speed_kmh: Option<f64>) -> Result<Case> {
        self.case_of(None, speed_kmh)
    }

    /// The case of one variant at one speed, validated.
    pub fn case_of(&self, variant: Option<&Variant>, speed_kmh: Option<f64>) -> Result<Case> {
        let mut sets = self.sets.clone();
        if let Some(v) = variant {
            sets.extend(v.sets.iter().cloned());
        }
        Ok(case::load_text_with(
            &self.name,
            self.text.clone(),
            speed_kmh,
            &sets,
            self.files.as_deref(),
        )?
        .case)
    }

    /// Every run (variants in order, each at every speed), loaded and validated: the first
    /// bad one is the error.
    pub fn prepare(&self) -> Result<Vec<Planned>> {
        let speeds: Vec<Option<f64>> = if self.speeds_kmh.is_empty() {
            vec![None]
        } else {
            self.speeds_kmh.iter().map(|&v| Some(v)).collect()
        };
        let variants: Vec<Option<&Variant>> = if self.variants.is_empty() {
            vec![None]
        } else {
            self.variants.iter().map(Some).collect()
        };
        let mut runs = Vec::with_capacity(variants.len() * speeds.len());
        let several = variants.len() * speeds.len() > 1;
        for (i, v) in variants.iter().enumerate() {
            for &s in &speeds {
                let case = self.case_of(*v, s).map_err(|e| {
                    if !several {
                        return e;
                    }
                    let mut which = v.map(|v| v.label.clone()).unwrap_or_default();
                    if let Some(s) = s {
                        if !which.is_empty() {
                            which.push(' ');
                        }
                        which.push_str(&format!("at {} km/h", crate::quote::num(s)));
                    }
                    in_run(e, &which)
                })?;
                runs.push(Planned {
                    variant: i,
                    speed_kmh: s,
                    case,
                });
            }
        }
        Ok(runs)
    }

    /// Prepares ([`Study::prepare`]) and runs the study. `done` is called with each run's
    /// index as it finishes (from the worker threads).
    pub fn run(&self, stop: &AtomicBool, done: &(dyn Fn(usize) + Sync)) -> Result<Vec<Outcome>> {
        let runs = self.prepare()?;
        run_planned_batched(&runs, self.jobs, self.batch, stop, done)
    }
}

/// Lanes per lock-step batch when nothing says otherwise: [`DEFAULT_BATCH`], or the
/// environment variable `PANTOCAT_BATCH` (1: no batching), capped at [`batch::MAX_LANES`].
pub fn default_batch() -> usize {
    std::env::var("PANTOCAT_BATCH")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .unwrap_or(DEFAULT_BATCH)
        .clamp(1, batch::MAX_LANES)
}

/// Lanes per batch by default: 8. Measured (`examples/batch_bench.rs`, one thread): the same
/// 8 variants in lock-step 1.4–1.6× the throughput of 8 separate runs; on 2 threads
/// `pantocat influence en50318 --speeds 300` 14.0–14.9 s batched against 17.3 s unbatched, the
/// README's optimisation example 22.1 s against 31.2 s (outputs identical).
pub const DEFAULT_BATCH: usize = 8;

/// Groups of run indices to step together: runs that are [`batch::lockstep_compatible`]
/// with each other, in order of first appearance; a class of m runs is cut into
/// max(⌈m/batch⌉, min(workers, m)) batches of near-equal size, so no worker idles while
/// another has a long batch. `batch` ≤ 1: one run per group.
pub fn plan_batches(runs: &[Planned], workers: usize, batch: usize) -> Vec<Vec<usize>> {
    let batch = batch.clamp(1, batch::MAX_LANES);
    if batch == 1 {
        return (0..runs.len()).map(|i| vec![i]).collect();
    }
    let mut classes: Vec<Vec<usize>> = Vec::new();
    for (i, r) in runs.iter().enumerate() {
        match classes
            .iter_mut()
            .find(|c| batch::lockstep_compatible(&runs[c[0]].case, &r.case))
        {
            Some(c) => c.push(i),
            None => classes.push(vec![i]),
        }
    }
    let mut groups = Vec::new();
    for c in classes {
        let m = c.len();
        let parts = m.div_ceil(batch).max(workers.clamp(1, m));
        let (base, extra) = (m / parts, m % parts);
        let mut at = 0;
        for p in 0..parts {
            let len = base + usize::from(p < extra);
            groups.push(c[at..at + len].to_vec());
            at += len;
        }
    }
    groups
}

/// Runs planned runs on `jobs` worker threads (0 = one per core), in parallel; the outcomes
/// are in the order of `runs`. A stop (the flag set) ends the runs in progress at their next
/// step and skips those not started: their outcome is [`Error::Interrupted`].
///
/// Runs that differ only in pantograph fields are stepped together in lock-step batches of
/// up to [`default_batch`] runs ([`plan_batches`], `dynamics::batch`; `PANTOCAT_BATCH=1`
/// turns it off): the same outcomes, bit for bit.
pub fn run_planned(
    runs: &[Planned],
    jobs: usize,
    stop: &AtomicBool,
    done: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Outcome>> {
    run_planned_batched(runs, jobs, default_batch(), stop, done)
}

/// As [`run_planned`], with at most `batch` runs per lock-step batch (1: each on its own).
pub fn run_planned_batched(
    runs: &[Planned],
    jobs: usize,
    batch: usize,
    stop: &AtomicBool,
    done: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Outcome>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("study-{i}"))
        .build()
        .map_err(|e| Error::Run(format!("cannot start the worker threads: {e}")))?;
    let mut groups = plan_batches(runs, pool.current_num_threads(), batch);
    // the largest groups first, each worker taking the next group when it is free (longest
    // processing time first): a batch of 8 costs about 5 runs, and one started last would
    // leave the other workers idle while it finishes
    groups.sort_by_key(|g| std::cmp::Reverse(g.len()));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let workers = pool.current_num_threads().min(groups.len()).max(1);
    let summaries: Vec<Vec<(usize, Result<Summary>)>> = pool.install(|| {
        use rayon::prelude::*;
        let run_group = |g: &Vec<usize>| -> Vec<(usize, Result<Summary>)> {
            let cases: Vec<&Case> = g.iter().map(|&i| &runs[i].case).collect();
            let summaries = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                if cases.len() == 1 {
                    vec![run_one(cases[0], stop)]
                } else {
                    run_batch(&cases, stop)
                }
            }))
            .unwrap_or_else(|p| {
                let e = Error::Run(format!(
                    "internal error (a bug, please report it): {}",
                    panic_message(p.as_ref())
                ));
                vec![Err(e); cases.len()]
            });
            for &i in g {
                done(i);
            }
            g.iter().copied().zip(summaries).collect()
        };
        let take = |_| {
            let mut mine = Vec::new();
            loop {
                let at = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(g) = groups.get(at) else {
                    return mine;
                };
                mine.push(run_group(g));
            }
        };
        (0..workers)
            .into_par_iter()
            .with_max_len(1)
            .flat_map_iter(take)
            .collect()
    });
    let mut by_run: Vec<Option<Result<Summary>>> = (0..runs.len()).map(|_| None).collect();
    for (i, s) in summaries.into_iter().flatten() {
        by_run[i] = Some(s);
    }
    Ok(runs
        .iter()
        .zip(by_run)
        .map(|(r, s)| Outcome {
            variant: r.variant,
            speed_kmh: r.speed_kmh,
            summary: s
                .unwrap_or_else(|| Err(Error::Run("internal error: a run was not planned".into()))),
        })
        .collect())
}

/// Runs of cases that are [`batch::lockstep_compatible`] in one lock-step batch; each
/// outcome is what [`run_one`] gives for its case (to round-off), the errors included: a
/// case whose own pantographs are refused gets its error, and the others still run.
pub fn run_batch(cases: &[&Case], stop: &AtomicBool) -> Vec<Result<Summary>> {
    if stop.load(Ordering::Relaxed) {
        return cases
            .iter()
            .map(|_| Err(Error::Interrupted("not started".into())))
            .collect();
    }
    let mut out: Vec<Option<Result<Summary>>> = cases.iter().map(|_| None).collect();
    // the checks of Model::build in its order: the case and its pantographs, the catenary,
    // the chains
    let mut lanes: Vec<(usize, Vec<Pantograph>)> = Vec::with_capacity(cases.len());
    for (i, c) in cases.iter().enumerate() {
        match Model::pantographs_of(c) {
            Ok(p) => lanes.push((i, p)),
            Err(e) => out[i] = Some(Err(e)),
        }
    }
    if let Some(&(first, _)) = lanes.first() {
        match Catenary::build(cases[first]) {
            Err(e) => {
                for (i, _) in &lanes {
                    out[*i] = Some(Err(e.clone()));
                }
                lanes.clear();
            }
            Ok(catenary) => {
                lanes.retain(|(i, p)| match Model::check_chains(cases[*i], p) {
                    Ok(()) => true,
                    Err(e) => {
                        out[*i] = Some(Err(e));
                        false
                    }
                });
                if let Some(&(first, _)) = lanes.first() {
                    run_lanes(cases, catenary, &lanes, first, stop, &mut out);
                }
            }
        }
    }
    out.into_iter()
        .map(|s| s.unwrap_or_else(|| Err(Error::Run("internal error: a lane was not run".into()))))
        .collect()
}

/// The lock-step run of the lanes that passed the checks, and their summaries.
fn run_lanes(
    cases: &[&Case],
    catenary: Catenary,
    lanes: &[(usize, Vec<Pantograph>)],
    first: usize,
    stop: &AtomicBool,
    out: &mut [Option<Result<Summary>>],
) {
    let mut model = Model {
        case: cases[first].clone(),
        catenary,
        pantographs: lanes[0].1.clone(),
    };
    let pans: Vec<Vec<Pantograph>> = lanes.iter().map(|(_, p)| p.clone()).collect();
    let results = match batch::run_lockstep(&model, &pans, &|| stop.load(Ordering::Relaxed)) {
        Ok(r) => r,
        Err(e) => lanes
            .iter()
            .map(|_| simulation::failed_start(&model, &e))
            .collect(),
    };
    let k = lanes.len() as f64;
    for ((i, p), mut result) in lanes.iter().zip(results) {
        if let RunEnd::Stopped(why) = result.end {
            out[*i] = Some(Err(Error::Interrupted(why)));
            continue;
        }
        // each lane's share of the batch's wall time
        result.wall_time_s /= k;
        model.case = cases[*i].clone();
        model.pantographs = p.clone();
        out[*i] = Some(Ok(report::analyse(&model, &result).summary));
    }
}

/// An observer that only obeys the stop flag.
struct StopOnly<'a>(&'a AtomicBool);

impl Observer for StopOnly<'_> {
    fn should_stop(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// One run: builds the model here (in the worker), runs it to the end or a stop.
pub fn run_one(case: &Case, stop: &AtomicBool) -> Result<Summary> {
    if stop.load(Ordering::Relaxed) {
        return Err(Error::Interrupted("not started".into()));
    }
    let model = Model::build(case)?;
    let result = simulation::run(&model, &mut StopOnly(stop));
    if let RunEnd::Stopped(why) = result.end {
        return Err(Error::Interrupted(why));
    }
    Ok(report::analyse(&model, &result).summary)
}

/// The message of a panic payload (`&str` or `String`).
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "no message".into())
}
