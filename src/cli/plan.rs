//! `pantocat plan STUDY-ARGS... --out DIR`: a study (`sweep` or `influence`, the same
//! arguments) written as a job directory instead of being run (the format:
//! `pantocat::study::jobs`), with `DIR/slurm.sbatch`, a Slurm job array of
//! `pantocat job DIR --index $SLURM_ARRAY_TASK_ID`.
//!
//! Every run is loaded and validated first, as the local command does, and its model built
//! (the static shape found: once per distinct line), so bad input fails here (exit 2) and not
//! in a thousand array tasks. The files the cases refer to (`irregularity.profile_file`) are
//! copied into `DIR/files/` by hash, and the runs are validated on those copies.

use super::args::{InfluenceArgs, PlanArgs, PlanStudy, SweepArgs};
use super::{influence, output, sweep};
use pantocat::study::jobs::{self, Plan};
use pantocat::{Error, Result};
use std::path::{Path, PathBuf};

/// The sbatch script's name in the job directory.
pub const SBATCH_FILE: &str = "slurm.sbatch";
/// Slurm's task logs, one per array task.
pub const LOGS_DIR: &str = "logs";

pub fn plan(args: PlanArgs) -> Result<()> {
    let out = args.out.clone().ok_or_else(|| {
        Error::input(
            "--out",
            "is required: the job directory to write, e.g. `--out study-jobs`",
        )
    })?;
    let (argv, mut study) = match &args.study {
        PlanStudy::Sweep(a) => {
            refuse_outputs(a.json.as_deref(), a.csv.as_deref())?;
            (sweep_argv(a), sweep::setup(a, None)?.study)
        }
        PlanStudy::Influence(a) => {
            refuse_outputs(a.json.as_deref(), a.csv.as_deref())?;
            (influence_argv(a), influence::setup(a, None)?.study)
        }
    };
    // every run loaded and validated before anything is written; then again on the text of
    // the files that are copied, which is what the jobs will read
    let runs = study.prepare()?;
    let files = jobs::read_files(&study, &runs)?;
    study.files = Some(std::sync::Arc::new(files.clone()));
    let runs = study.prepare()?;
    check_max_running(args.max_running, runs.len())?;
    super::signals::announce("checking the models");
    check_models(&study, &runs)?;
    let list = jobs::jobs_of(&study, &runs, &files)?;
    let plan = Plan {
        format: jobs::FORMAT.to_string(),
        pantocat: env!("CARGO_PKG_VERSION").to_string(),
        study: argv,
        jobs: list.len(),
    };
    let plan_text = serde_json::to_string_pretty(&plan)
        .map_err(|e| Error::Run(format!("the plan cannot be written as JSON: {e}")))?
        + "\n";
    let jobs_text = jobs::to_jsonl(&list)?;
    let dir = prepare_dir(&out, &plan_text, &jobs_text)?;
    let sbatch = sbatch_text(&dir, &plan, args.max_running)?;
    let case = &list[0];
    write(&dir.join(&case.case), study.text())?;
    let mut copied = std::collections::BTreeSet::new();
    for f in list.iter().flat_map(|j| &j.files) {
        if copied.insert(&f.path) {
            write(&dir.join(&f.path), &files[&f.name])?;
        }
    }
    write(&dir.join(jobs::JOBS_FILE), &jobs_text)?;
    write(&dir.join(SBATCH_FILE), &sbatch)?;
    // the plan last: a directory with plan.json is complete
    write(&dir.join(jobs::PLAN_FILE), &plan_text)?;
    let last = list.len() - 1;
    println!(
        "planned {} jobs in {}\n  slurm:   sbatch {}\n  locally: seq 0 {last} | xargs -P 2 -I{{}} pantocat job {} --index {{}}\n  then:    pantocat collect {}",
        list.len(),
        dir.display(),
        dir.join(SBATCH_FILE).display(),
        dir.display(),
        dir.display()
    );
    Ok(())
}

/// `--max-running K`: 1 to the number of jobs (a larger throttle is no throttle, and Slurm
/// refuses absurd ones at submission).
fn check_max_running(k: Option<usize>, jobs: usize) -> Result<()> {
    match k {
        Some(k) if k == 0 || k > jobs => Err(Error::input(
            "--max-running",
            format!(
                "{k} is not allowed: at least 1 and at most the number of jobs ({jobs}) array tasks run at a time"
            ),
        )),
        _ => Ok(()),
    }
}

/// Builds the model of every run, as its job will (the static shape found), once per
/// distinct case apart from the speed: a variant whose statics fail is refused here, naming
/// it, not in its array task.
fn check_models(study: &pantocat::study::Study, runs: &[pantocat::study::Planned]) -> Result<()> {
    let mut seen = std::collections::HashSet::new();
    for (i, r) in runs.iter().enumerate() {
        let mut key = r.case.clone();
        key.run.speed_kmh = 0.0;
        let key = toml::to_string(&key).unwrap_or_default();
        if !seen.insert(key) {
            continue;
        }
        super::signals::check("checking the runs' models")?;
        if let Err(e) = pantocat::dynamics::simulation::Model::build(&r.case) {
            let which = study
                .variants
                .get(r.variant)
                .map(|v| format!("variant `{}`", super::echo(&v.sets.join(", "))))
                .unwrap_or_else(|| format!("run {i}"));
            let tell = |m: String| {
                format!(
                    "{m} (in the {which}: `pantocat plan` builds every run's model before it writes the jobs)"
                )
            };
            return Err(match e {
                Error::Input { field, message } => Error::Input {
                    field,
                    message: tell(message),
                },
                Error::Statics(m) => Error::Statics(tell(m)),
                Error::Run(m) => Error::Run(tell(m)),
                other => other,
            });
        }
    }
    Ok(())
}

/// `--json` and `--csv` belong to `collect`, which writes the study's outputs.
fn refuse_outputs(json: Option<&Path>, csv: Option<&Path>) -> Result<()> {
    for (flag, given) in [("--json", json), ("--csv", csv)] {
        if given.is_some() {
            return Err(Error::input(
                flag,
                format!(
                    "is not written by `plan`: give it to `pantocat collect DIR {flag} FILE` once the jobs are done"
                ),
            ));
        }
    }
    Ok(())
}

/// The arguments of a sweep as a command line (`collect` parses it again).
fn sweep_argv(a: &SweepArgs) -> Vec<String> {
    let mut v = vec!["sweep".to_string(), a.case.case.clone()];
    v.extend(a.case.set.iter().map(|s| format!("--set={s}")));
    v.extend(a.speeds.iter().map(|s| format!("--speeds={s}")));
    v.extend(a.param.iter().map(|s| format!("--param={s}")));
    v.extend(a.values.iter().map(|s| format!("--values={s}")));
    v.extend(a.speed.iter().map(|s| format!("--speed={s:?}")));
    v
}

/// The arguments of an influence study as a command line (`collect` parses it again).
fn influence_argv(a: &InfluenceArgs) -> Vec<String> {
    let mut v = vec!["influence".to_string(), a.case.case.clone()];
    v.extend(a.case.set.iter().map(|s| format!("--set={s}")));
    v.extend(a.params.iter().map(|s| format!("--param={s}")));
    v.push(format!("--step={:?}", a.step));
    v.extend(a.speeds.iter().map(|s| format!("--speeds={s}")));
    v
}

/// Creates the job directory (and its `cases`, `results`, `logs`) and returns its canonical
/// path. An existing directory must be empty or hold this very plan (planning again is
/// harmless: the results stay); one that holds another plan is refused.
fn prepare_dir(out: &Path, plan_text: &str, jobs_text: &str) -> Result<PathBuf> {
    let refuse = |message: String| Error::File {
        path: out.to_path_buf(),
        message: format!("--out: {message}"),
        input: true,
    };
    if std::fs::symlink_metadata(out).is_ok_and(|m| m.is_symlink())
        && std::fs::metadata(out).is_err()
    {
        return Err(refuse(
            "is a symbolic link that leads nowhere: give a directory, or a path that does not exist yet".into(),
        ));
    }
    match std::fs::metadata(out) {
        Ok(m) if !m.is_dir() => return Err(refuse("exists and is not a directory".into())),
        Ok(_) => {
            let same = |name: &str, text: &str| {
                std::fs::read_to_string(out.join(name)).is_ok_and(|t| t == text)
            };
            let empty = std::fs::read_dir(out)
                .map_err(|e| refuse(format!("cannot be read: {e}")))?
                .next()
                .is_none();
            let same_plan = same(jobs::PLAN_FILE, plan_text) && same(jobs::JOBS_FILE, jobs_text);
            if !empty && !same_plan {
                return Err(refuse(
                    "is not empty and holds no plan, or another plan: choose a new directory (a job directory holds one study)".into(),
                ));
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(refuse(format!("cannot be examined: {e}"))),
    }
    for sub in [
        jobs::CASES_DIR,
        jobs::FILES_DIR,
        jobs::RESULTS_DIR,
        LOGS_DIR,
    ] {
        std::fs::create_dir_all(out.join(sub))
            .map_err(|e| refuse(format!("cannot create {sub}/ in it: {e}")))?;
    }
    std::fs::canonicalize(out).map_err(|e| refuse(format!("cannot be resolved: {e}")))
}

/// Writes a file of the job directory atomically.
fn write(path: &Path, text: &str) -> Result<()> {
    output::write(&output::resolve("--out", path)?, text)
}

/// The job-array script: every task runs `pantocat job DIR --index $SLURM_ARRAY_TASK_ID`
/// with this binary and this directory by absolute path (a batch node has neither our PATH
/// nor our working directory).
fn sbatch_text(dir: &Path, plan: &Plan, max_running: Option<usize>) -> Result<String> {
    let exe = std::env::current_exe()
        .and_then(std::fs::canonicalize)
        .map_err(|e| Error::Run(format!("cannot find the pantocat binary's path: {e}")))?;
    for (what, p) in [
        ("the job directory", dir),
        ("the pantocat binary", exe.as_path()),
    ] {
        let s = p.to_string_lossy();
        if s.chars()
            .any(|c| c.is_whitespace() || c == '\'' || c == '"' || c == '%' || c == '\\')
        {
            return Err(Error::File {
                path: p.to_path_buf(),
                message: format!(
                    "the path of {what} holds a space, quote, % or backslash, which #SBATCH lines cannot carry: use a plain path"
                ),
                input: true,
            });
        }
    }
    let last = plan.jobs - 1;
    let throttle = max_running.map(|k| format!("%{k}")).unwrap_or_default();
    let dir = dir.display();
    let exe = exe.display();
    Ok(format!(
        "#!/bin/sh
# pantocat job array: {n} jobs of `pantocat {study}` (planned by pantocat {version}).
# Submit with `sbatch {dir}/{SBATCH_FILE}`; options given to sbatch override the lines below.
# A task whose result exists exits at once: submitting again runs only the missing jobs
# (or name them: sbatch --array=3,5 ...). Then: pantocat collect {dir}
#SBATCH --job-name=pantocat
#SBATCH --array=0-{last}{throttle}
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --chdir={dir}
#SBATCH --output={dir}/{LOGS_DIR}/%a.out
exec {exe} job {dir} --index \"$SLURM_ARRAY_TASK_ID\"
",
        n = plan.jobs,
        // one comment line, whatever the arguments hold
        study = plan.study.join(" ").replace(|c: char| c.is_control(), " "),
        version = plan.pantocat,
    ))
}
