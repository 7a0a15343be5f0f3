//! The library's front door: a case in, the run and its statistics out, in one call
//! ([`simulate`]). What the command line's `run` does, without its outputs.

use crate::Result;
use crate::case::Case;
use crate::dynamics::simulation::{self, Model, Observer, RunResult};
use crate::report::{Summary, analyse};

/// A finished run: the model it ran on, its raw histories and how it ended
/// ([`RunResult::end`]), and its statistics.
pub struct Simulated {
    /// The model built from the case (the catenary's static state, the pantographs).
    pub model: Model,
    /// The time series, extremes and events of the run, and how it ended.
    pub result: RunResult,
    /// The statistics (what `pantocat run --json` writes).
    pub summary: Summary,
    /// The filtered contact force per pantograph, one sample per step.
    pub filtered_force_n: Vec<Vec<f64>>,
}

/// Builds the model of `case` (validation, shape finding), runs it to its end and computes
/// its statistics. `observer` sees every step, snapshot and contact loss as it happens
/// ([`simulation::NoObserver`] for none).
///
/// Fails on a case outside its ranges, a static configuration that cannot exist, or a run
/// that cannot start (a matrix that cannot be factorised). A run that diverges or that the
/// observer stops returns `Ok`: [`RunResult::end`] says so, and the summary covers what was
/// computed.
pub fn simulate(case: &Case, observer: &mut dyn Observer) -> Result<Simulated> {
    let model = Model::build(case)?;
    let result = simulation::try_run(&model, observer)?;
    let analysis = analyse(&model, &result);
    Ok(Simulated {
        model,
        result,
        summary: analysis.summary,
        filtered_force_n: analysis.filtered_force_n,
    })
}
