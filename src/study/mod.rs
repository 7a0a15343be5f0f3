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
//! - [`variant`]: [`Variant`] and the values of case fields by path;
//! - [`influence`]: central differences of the statistics over relative parameter steps,
//!   ranked (`pantocat influence`);
//! - [`optimise`]: a particle swarm over bounded parameters, each generation one study
//!   (`pantocat optimise`).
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
pub mod optimise;
pub mod variant;

pub use variant::{Variant, value_at};

use crate::case::{self, Case};
use crate::report::{self, Summary};
use crate::simulation::{self, Model, Observer};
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
        }
    }

    /// A study of a case built in code (it is written as TOML, which the overrides edit).
    pub fn from_case(case: &Case) -> Result<Study> {
        let text = toml::to_string(case)
            .map_err(|e| Error::input("", format!("the case cannot be written as TOML: {e}")))?;
        Ok(Study::from_text(&case.name, text))
    }

    /// The base case with the common overrides, at `speed_kmh` (None: its own), validated.
    pub fn base_case(&self, speed_kmh: Option<f64>) -> Result<Case> {
        Ok(case::load_text(&self.name, self.text.clone(), speed_kmh, &self.sets)?.case)
    }

    /// The case of one variant at one speed, validated.
    pub fn case_of(&self, variant: Option<&Variant>, speed_kmh: Option<f64>) -> Result<Case> {
        let mut sets = self.sets.clone();
        if let Some(v) = variant {
            sets.extend(v.sets.iter().cloned());
        }
        Ok(case::load_text(&self.name, self.text.clone(), speed_kmh, &sets)?.case)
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
        for (i, v) in variants.iter().enumerate() {
            for &s in &speeds {
                runs.push(Planned {
                    variant: i,
                    speed_kmh: s,
                    case: self.case_of(*v, s)?,
                });
            }
        }
        Ok(runs)
    }

    /// Prepares ([`Study::prepare`]) and runs the study. `done` is called with each run's
    /// index as it finishes (from the worker threads).
    pub fn run(&self, stop: &AtomicBool, done: &(dyn Fn(usize) + Sync)) -> Result<Vec<Outcome>> {
        let runs = self.prepare()?;
        run_planned(&runs, self.jobs, stop, done)
    }
}

/// Runs planned runs on `jobs` worker threads (0 = one per core), in parallel; the outcomes
/// are in the order of `runs`. A stop (the flag set) ends the runs in progress at their next
/// step and skips those not started: their outcome is [`Error::Interrupted`].
pub fn run_planned(
    runs: &[Planned],
    jobs: usize,
    stop: &AtomicBool,
    done: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Outcome>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("study-{i}"))
        .build()
        .map_err(|e| Error::Run(format!("cannot start the worker threads: {e}")))?;
    Ok(pool.install(|| {
        use rayon::prelude::*;
        runs.par_iter()
            .enumerate()
            .map(|(i, r)| {
                let summary = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    run_one(&r.case, stop)
                }))
                .unwrap_or_else(|p| {
                    Err(Error::Run(format!(
                        "internal error (a bug, please report it): {}",
                        panic_message(p.as_ref())
                    )))
                });
                done(i);
                Outcome {
                    variant: r.variant,
                    speed_kmh: r.speed_kmh,
                    summary,
                }
            })
            .collect()
    }))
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
    if result.stopped_early.is_some() && !result.diverged {
        return Err(Error::Interrupted(result.stopped_early.unwrap_or_default()));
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
