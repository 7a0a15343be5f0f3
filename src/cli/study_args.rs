//! What the study commands (`sweep`, `influence`, `optimise`, `assess`, `collect`) share:
//! the value lists of `--speeds`/`--values`, the worker count of `--jobs`, and their
//! `--json`/`--csv`/`--plot` outputs checked before anything runs.

use super::case_args::input_file;
use super::output;
use pantocat::plot;
use pantocat::{Error, Result};
use std::path::Path;

/// Most runs in one sweep: each value is a model build and a full run.
pub const MAX_VALUES: usize = 1000;
/// Most worker threads (`--jobs`).
const MAX_JOBS: usize = 256;

/// Parses a list (200,250,300) or a range (start:end:step, both ends included) of at most
/// [`MAX_VALUES`] finite values.
pub fn parse_list(s: &str, flag: &str) -> Result<Vec<f64>> {
    let bad = |why: String| {
        Error::input(
            flag,
            format!(
                "`{}`: {why}; expected a list like 200,250,300 or a range start:end:step",
                super::echo(s)
            ),
        )
    };
    let number = |x: &str| -> Result<f64> {
        let v = x
            .trim()
            .parse::<f64>()
            .map_err(|_| bad(format!("`{}` is not a number", super::echo(x.trim()))))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(bad(format!("{v} is not a finite number")))
        }
    };
    let values: Vec<f64> = if s.contains(':') {
        let p: Vec<f64> = s.split(':').map(number).collect::<Result<_>>()?;
        let [start, end, step] = p[..] else {
            return Err(bad(format!("a range has 3 parts, not {}", p.len())));
        };
        if step <= 0.0 {
            return Err(bad(format!("the step {} must be > 0", super::num(step))));
        }
        if end < start {
            return Err(bad(format!(
                "the end {} is below the start {}",
                super::num(end),
                super::num(start)
            )));
        }
        // counted in floating point before anything is allocated
        let count = ((end - start) / step + 1e-9).floor() + 1.0;
        if count.is_nan() || count > MAX_VALUES as f64 {
            return Err(bad(format!(
                "the range gives {} values; at most {MAX_VALUES} are allowed (each is a model build and a run): use a coarser step",
                super::num(count)
            )));
        }
        (0..count as usize)
            .map(|i| start + i as f64 * step)
            .collect()
    } else {
        let n = s.split(',').count();
        if n > MAX_VALUES {
            return Err(bad(format!(
                "{n} values; at most {MAX_VALUES} are allowed (each is a model build and a run)"
            )));
        }
        s.split(',').map(number).collect::<Result<_>>()?
    };
    Ok(values)
}

/// The worker threads for `--jobs`: default (or 0) one per core, at most [`MAX_JOBS`].
pub fn jobs_of(jobs: Option<usize>) -> Result<usize> {
    match jobs {
        Some(0) | None => Ok(rayon::current_num_threads()),
        Some(n) if n <= MAX_JOBS => Ok(n),
        Some(n) => Err(Error::input(
            "--jobs",
            format!("{n} is not allowed: at most {MAX_JOBS} worker threads"),
        )),
    }
}

/// The checked `--json`, `--csv` and `--plot` outputs of a study of `case` (each may be
/// absent).
pub(crate) type Targets = (
    Option<output::Target>,
    Option<output::Target>,
    Option<(output::Target, plot::Format)>,
);

/// The `--json`, `--csv` and `--plot` outputs of a study of `case`, checked.
pub(crate) fn output_targets(
    case: &str,
    json: Option<&Path>,
    csv: Option<&Path>,
    plot: Option<&Path>,
) -> Result<Targets> {
    let format = plot
        .map(|p| plot::Format::of_path("--plot", p))
        .transpose()?;
    let input = input_file(case);
    let mut planned = output::plan_given(
        &[input.as_deref()],
        &[("--json", json), ("--csv", csv), ("--plot", plot)],
        |_| Vec::new(),
    )?;
    Ok((
        planned.take("--json"),
        planned.take("--csv"),
        planned.take("--plot").zip(format),
    ))
}

/// The `--json` and `--csv` outputs of a study of `case`, checked (each may be absent).
pub(crate) fn json_csv_targets(
    case: &str,
    json: Option<&Path>,
    csv: Option<&Path>,
) -> Result<(Option<output::Target>, Option<output::Target>)> {
    let (json, csv, _) = output_targets(case, json, csv, None)?;
    Ok((json, csv))
}
