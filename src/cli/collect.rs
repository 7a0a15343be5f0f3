//! `pantocat collect DIR [--json F] [--csv F]`: the results of a job directory assembled
//! into the study's table, JSON and CSV by the local command's own code (`sweep` or
//! `influence`, set up again from the plan's arguments and the directory's copy of the
//! case), so they are exactly what the local run gives (apart from wall times).
//!
//! A job without a result or error file is missing: they are listed, nothing is written, and
//! the exit code is 1. A failed job (its `I.error.json`) is reported as the local command
//! reports a failed run, with the same exit code.

use super::args::{Cli, CollectArgs, Command};
use super::job::{self, JobDir};
use super::{influence, sweep};
use clap::Parser;
use pantocat::study::{Outcome, Study, jobs};
use pantocat::{Error, Result};

pub fn collect(args: CollectArgs) -> Result<()> {
    super::signals::on_first_signal(
        "stopping: an interrupted collect writes nothing (signal again to quit at once)",
    );
    let d = job::open(&args.dir)?;
    let argv = std::iter::once("pantocat".to_string()).chain(d.plan.study.iter().cloned());
    let cli = Cli::try_parse_from(argv).map_err(|e| {
        Error::input(
            format!("{} study", jobs::PLAN_FILE),
            format!(
                "`{}` cannot be read by this pantocat: {}",
                d.plan.study.join(" "),
                e.to_string().lines().next().unwrap_or_default()
            ),
        )
    })?;
    match cli.command {
        Command::Sweep(a) => {
            let setup = sweep::setup(&a, Some(d.case_text_and_files()?))?;
            let outcomes = gather(&d, &setup.study)?;
            let (json, csv) = super::study_args::json_csv_targets(
                &a.case.case,
                args.json.as_deref(),
                args.csv.as_deref(),
            )?;
            setup.finish(outcomes, csv.as_ref(), json.as_ref(), None)
        }
        Command::Influence(a) => {
            let setup = influence::setup(&a, Some(d.case_text_and_files()?))?;
            let outcomes = gather(&d, &setup.study)?;
            let (json, csv) = super::study_args::json_csv_targets(
                &a.case.case,
                args.json.as_deref(),
                args.csv.as_deref(),
            )?;
            setup.finish(&a, &outcomes, json.as_ref(), csv.as_ref(), None)
        }
        _ => Err(Error::input(
            format!("{} study", jobs::PLAN_FILE),
            format!(
                "`{}` is not a study pantocat plans (sweep, influence)",
                d.plan.study.join(" ")
            ),
        )),
    }
}

/// The outcome of every job, in order: its summary, or its error. The study set up again
/// must give the very job list of the directory (else it was edited: exit 2); jobs with
/// neither a result nor an error are listed and are an error (exit 1).
fn gather(d: &JobDir, study: &Study) -> Result<Vec<Outcome>> {
    let runs = study.prepare()?;
    let files = study.files.as_deref().cloned().unwrap_or_default();
    if jobs::jobs_of(study, &runs, &files)? != d.jobs {
        return Err(Error::File {
            path: d.dir.join(jobs::JOBS_FILE),
            message: format!(
                "does not match the study of {} (was it edited?): plan the study again",
                jobs::PLAN_FILE
            ),
            input: true,
        });
    }
    let mut outcomes = Vec::with_capacity(d.jobs.len());
    let mut missing = Vec::new();
    let mut failed = 0;
    super::signals::announce(&format!("collecting {} results", d.jobs.len()));
    for j in &d.jobs {
        super::signals::check("reading the results: nothing is written")?;
        let summary = match d.result(j)? {
            Some(r) => r.summary()?,
            None => match d.error(j) {
                Some(e) => {
                    failed += 1;
                    eprintln!(
                        "pantocat: job {} ({}) failed (exit {}): {}",
                        j.index, j.label, e.exit_code, e.message
                    );
                    outcomes.push(Outcome {
                        variant: j.index,
                        speed_kmh: j.speed()?,
                        summary: Err(e.error.to_error()),
                    });
                    continue;
                }
                None => {
                    missing.push(j);
                    continue;
                }
            },
        };
        outcomes.push(Outcome {
            variant: j.index,
            speed_kmh: j.speed()?,
            summary: Ok(summary),
        });
    }
    if !missing.is_empty() {
        for j in &missing {
            eprintln!("pantocat: job {} ({}) has no result", j.index, j.label);
        }
        let list: Vec<String> = missing.iter().map(|j| j.index.to_string()).collect();
        return Err(Error::Run(format!(
            "{} of {} jobs have no result ({}), {failed} failed; nothing written. Run them: `pantocat job {dir} --index I`, or `sbatch --array={} {dir}/{}`",
            missing.len(),
            d.jobs.len(),
            list.join(", "),
            list.join(","),
            super::plan::SBATCH_FILE,
            dir = d.dir.display(),
        )));
    }
    Ok(outcomes)
}
