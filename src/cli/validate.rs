//! `pantocat validate`: the en50318 case at 250 and 300 km/h against EN 50318:2002.

use super::args::ValidateArgs;
use super::case_args::load;
use super::output;
use super::progress::{Keep, panicked, simulate_keeping};
use super::signals;
use pantocat::dynamics::simulation::{Model, RunEnd, RunResult};
use pantocat::report;
use pantocat::{Error, Result};
use std::sync::Arc;

/// The EN 50318 statistics and ranges of a summary (250 or 300 km/h only).
fn check(s: &report::Summary) -> Result<Vec<report::CheckRow>> {
    report::en50318_check(s).ok_or_else(|| {
        Error::Run(format!(
            "EN 50318 gives ranges at 250 and 300 km/h only, not at {} km/h",
            s.speed_kmh
        ))
    })
}

pub fn validate(args: ValidateArgs) -> Result<()> {
    let json = match &args.json {
        Some(p) => output::plan(&[], &[("--json", p)], |_| Vec::new())?.pop(),
        None => None,
    };
    let runs: Vec<(f64, Arc<Model>)> = [250.0, 300.0]
        .iter()
        .map(|&v| {
            let (case, _) = load("en50318", Some(v), &[])?;
            signals::check("the runs")?;
            Ok((v, Arc::new(Model::build(&case)?)))
        })
        .collect::<Result<_>>()?;
    // both runs side by side, one bar line each
    let multi = indicatif::MultiProgress::new();
    let results: Vec<RunResult> = std::thread::scope(|s| {
        let hs: Vec<_> = runs
            .iter()
            .map(|(v, m)| {
                let m = m.clone();
                let label = format!("en50318 at {v} km/h");
                let multi = &multi;
                let keep = Keep {
                    snapshot_every: None,
                    droppers: false,
                    envelope: false,
                    shares: false,
                };
                (
                    label.clone(),
                    s.spawn(move || {
                        simulate_keeping(m, None, keep, false, &label, Some(multi)).map(|r| r.0)
                    }),
                )
            })
            .collect();
        hs.into_iter()
            .map(|(label, h)| h.join().map_err(|p| panicked(&label, p.as_ref()))?)
            .collect::<Result<_>>()
    })?;
    for ((v, _), result) in runs.iter().zip(&results) {
        match &result.end {
            RunEnd::Diverged(r) => {
                return Err(Error::Run(format!("en50318 at {v} km/h: {r}")));
            }
            RunEnd::Stopped(r) => {
                return Err(Error::Interrupted(format!(
                    "en50318 at {v} km/h {}; nothing validated",
                    r.strip_prefix("interrupted ").unwrap_or(r)
                )));
            }
            RunEnd::Completed => {}
        }
    }
    let mut n_ok = 0;
    let mut n_all = 0;
    let mut summaries = Vec::new();
    println!("EN 50318:2002 validation of the reference model (case en50318)");
    println!(
        "{:<32}{:>6}  {:>9}  {:>15}",
        "quantity", "km/h", "pantocat", "EN 50318 range"
    );
    for ((v, model), result) in runs.iter().zip(&results) {
        let a = report::analyse(model, result);
        for (name, unit, x, lo, hi, ok) in check(&a.summary)? {
            n_all += 1;
            n_ok += usize::from(ok);
            println!(
                "{:<32}{:>6}  {:>9.2}  {:>15}  {}",
                format!("{name} ({unit})"),
                v,
                x,
                format!("{lo} – {hi}"),
                if ok { "ok" } else { "OUTSIDE" }
            );
        }
        summaries.push(a.summary);
    }
    if let Some(t) = &json {
        let text = serde_json::to_string_pretty(&summaries)
            .map_err(|e| Error::Run(format!("the summaries cannot be written as JSON: {e}")))?;
        output::write(t, &text)?;
    }
    println!("{n_ok} of {n_all} inside the EN 50318:2002 ranges");
    if n_ok == n_all {
        Ok(())
    } else {
        Err(Error::Run(format!(
            "{} of {n_all} statistics outside the EN 50318:2002 ranges",
            n_all - n_ok
        )))
    }
}
