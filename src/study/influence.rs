//! Parameter influence: each parameter moved by ±step (relative) around its case value, one
//! run each at every speed; the central difference (S(+) − S(−))/2 of each statistic is its
//! change, in its own unit, per +step of the parameter. Ranked by |Δσ| (the largest over the
//! speeds), as section 5 of Zhou & Zhang ranks the design parameters.

use super::{Outcome, Study, Variant, value_at};
use crate::case::{self, Case};
use crate::report::{Statistic, Summary};
use crate::{Error, Result};
use serde::Serialize;

/// One parameter of an influence study.
#[derive(Clone, Debug, Serialize)]
pub struct Parameter {
    pub path: String,
    /// As an engineer reads it, with its unit ([`case::readable_name`]): for tables and
    /// charts; the path stays the key.
    pub name: String,
    /// Its value in the base case.
    pub base: f64,
    pub unit: &'static str,
}

impl Parameter {
    /// The parameter at `path` in `case`: a real number, not zero (a relative step of zero
    /// moves nothing); otherwise an input error naming the path.
    pub fn of(case: &Case, path: &str) -> Result<Parameter> {
        let path = path.trim();
        let base = value_at(case, path)?;
        if base == 0.0 {
            return Err(Error::input(
                path,
                "is 0 in this case: a relative step cannot move it",
            ));
        }
        let field = path.rsplit('.').next().unwrap_or(path);
        Ok(Parameter {
            path: path.to_string(),
            name: case::readable_name(Some(case), path),
            base,
            unit: case::unit_of(field),
        })
    }
}

/// The paper's list for a case: every stage of pantograph\[0\] (stiffness, damping, mass), its
/// static force, the contact-wire and messenger tensions, the dropper stiffness. Returns the
/// parameters and the paths skipped because they are 0 in this case.
pub fn default_parameters(case: &Case) -> (Vec<Parameter>, Vec<String>) {
    let mut paths = Vec::new();
    if let Some(p) = case.pantographs.first() {
        for i in 0..p.stages.len() {
            for f in ["stiffness_n_per_m", "damping_ns_per_m", "mass_kg"] {
                paths.push(format!("pantograph[0].stages[{i}].{f}"));
            }
        }
        paths.push("pantograph[0].static_force_n".to_string());
    }
    paths.push("contact_wire.tension_n".to_string());
    paths.push("messenger_wire.tension_n".to_string());
    paths.push("droppers.stiffness_n_per_m".to_string());
    let mut params = Vec::new();
    let mut skipped = Vec::new();
    for p in paths {
        match Parameter::of(case, &p) {
            Ok(q) => params.push(q),
            Err(_) => skipped.push(p),
        }
    }
    (params, skipped)
}

/// Checks a relative step: finite, 0 < step < 1.
pub fn check_step(step: f64) -> Result<()> {
    if step.is_finite() && step > 0.0 && step < 1.0 {
        Ok(())
    } else {
        Err(Error::input(
            "--step",
            format!("{step} is not allowed: the relative step must be > 0 and < 1 (0.1 = ±10 %)"),
        ))
    }
}

/// The variants of an influence study: for each parameter, −step then +step.
pub fn variants(params: &[Parameter], step: f64) -> Vec<Variant> {
    params
        .iter()
        .flat_map(|p| {
            let pct = crate::quote::num(step * 100.0);
            let mut minus = Variant::number(&p.path, p.base * (1.0 - step));
            let mut plus = Variant::number(&p.path, p.base * (1.0 + step));
            minus.label = format!("{} (−{pct} %)", minus.label);
            plus.label = format!("{} (+{pct} %)", plus.label);
            [minus, plus]
        })
        .collect()
}

/// The change of each statistic per +step of a parameter, in the statistic's unit.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct Deltas {
    pub mean_n: f64,
    pub std_n: f64,
    pub stat_min_n: f64,
    pub max_n: f64,
    pub uplift_max_mm: f64,
    pub loss_percent: f64,
}

impl Deltas {
    /// The statistics a [`Deltas`] holds, in the order of the influence table and CSV.
    pub const STATISTICS: [Statistic; 6] = [
        Statistic::Mean,
        Statistic::Std,
        Statistic::StatMin,
        Statistic::Max,
        Statistic::Uplift,
        Statistic::Loss,
    ];

    /// The change of one statistic (None for those a study does not follow).
    pub fn get(&self, s: Statistic) -> Option<f64> {
        match s {
            Statistic::Mean => Some(self.mean_n),
            Statistic::Std => Some(self.std_n),
            Statistic::StatMin => Some(self.stat_min_n),
            Statistic::Max => Some(self.max_n),
            Statistic::Uplift => Some(self.uplift_max_mm),
            Statistic::Loss => Some(self.loss_percent),
            Statistic::StatMax | Statistic::Min => None,
        }
    }

    /// The statistics of pantograph 1 in a summary, as a [`Deltas`] of values.
    pub fn of(s: &Summary) -> Deltas {
        let p = &s.pantographs[0];
        let f = &p.contact_force;
        Deltas {
            mean_n: f.mean_n,
            std_n: f.std_n,
            stat_min_n: f.stat_min_n,
            max_n: f.max_n,
            uplift_max_mm: p.uplift_max_mm,
            loss_percent: f.loss_percent,
        }
    }

    /// (plus − minus) / 2, statistic by statistic.
    pub fn central(minus: &Deltas, plus: &Deltas) -> Deltas {
        let d = |a: f64, b: f64| (b - a) / 2.0;
        Deltas {
            mean_n: d(minus.mean_n, plus.mean_n),
            std_n: d(minus.std_n, plus.std_n),
            stat_min_n: d(minus.stat_min_n, plus.stat_min_n),
            max_n: d(minus.max_n, plus.max_n),
            uplift_max_mm: d(minus.uplift_max_mm, plus.uplift_max_mm),
            loss_percent: d(minus.loss_percent, plus.loss_percent),
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct SpeedDelta {
    pub speed_kmh: f64,
    pub delta_per_step: Deltas,
    /// The statistics themselves at −step, at the base value and at +step (present when the
    /// study ran the base case too: [`study_with_base`]); a tornado chart's bars are
    /// `minus − base` and `plus − base`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub values: Option<Sides>,
}

/// The statistics (values, not changes) of one parameter at one speed on both sides of the
/// base.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Sides {
    pub minus: Deltas,
    pub base: Deltas,
    pub plus: Deltas,
}

/// One parameter's influence at every speed.
#[derive(Clone, Debug, Serialize)]
pub struct Ranked {
    pub path: String,
    /// The readable name ([`Parameter::name`]).
    pub name: String,
    pub base: f64,
    pub unit: &'static str,
    /// 1 = the largest |Δσ| over the speeds.
    pub rank: usize,
    pub per_speed: Vec<SpeedDelta>,
}

impl Ranked {
    /// The largest |Δσ| over the speeds (the ranking key).
    pub fn key(&self) -> f64 {
        self.per_speed
            .iter()
            .map(|s| s.delta_per_step.std_n.abs())
            .fold(0.0, f64::max)
    }
}

/// The result of an influence study (also the `--json` document).
#[derive(Clone, Debug, Serialize)]
pub struct Influence {
    pub case: String,
    pub step: f64,
    pub speeds_kmh: Vec<f64>,
    /// Largest |Δσ| first.
    pub ranking: Vec<Ranked>,
    /// Parameters left out of the ranking because a run of theirs failed.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub failed: Vec<Failure>,
}

/// A parameter whose runs did not all give a summary (its model could not be built, or a
/// run diverged).
#[derive(Clone, Debug, Serialize)]
pub struct Failure {
    pub path: String,
    /// The first failed run of this parameter and why.
    pub message: String,
    /// The error itself (its exit code is the command's).
    #[serde(skip)]
    pub error: Error,
}

/// The study of `params` around `base` (its variants: [`variants`]) at `speeds_kmh`.
pub fn study(base: &Study, params: &[Parameter], step: f64, speeds_kmh: &[f64]) -> Study {
    let mut s = base.clone();
    s.variants = variants(params, step);
    s.speeds_kmh = speeds_kmh.to_vec();
    s
}

/// [`study`] with the base case (no override) as a last variant, so that each side's change
/// from the base is known (one more run per speed); [`from_outcomes`] then fills
/// [`SpeedDelta::values`].
pub fn study_with_base(base: &Study, params: &[Parameter], step: f64, speeds_kmh: &[f64]) -> Study {
    let mut s = study(base, params, step, speeds_kmh);
    s.variants.push(Variant::base());
    s
}

/// The ranked influence from the outcomes of [`study`] (in its order: per parameter −, +,
/// each at every speed) or of [`study_with_base`] (the base runs last). An interrupted run
/// is the error, and so is a failed base run (every side is measured from it); a parameter
/// with a failed run is left out of the ranking and listed in [`Influence::failed`].
pub fn from_outcomes(
    case: &str,
    params: &[Parameter],
    step: f64,
    speeds_kmh: &[f64],
    outcomes: &[Outcome],
) -> Result<Influence> {
    let n = speeds_kmh.len();
    let with_base = outcomes.len() == (params.len() * 2 + 1) * n;
    if outcomes.len() != params.len() * 2 * n && !with_base {
        return Err(Error::Run(format!(
            "{} outcomes for {} parameters at {n} speeds",
            outcomes.len(),
            params.len()
        )));
    }
    if let Some(e) = outcomes.iter().find_map(|o| match &o.summary {
        Err(e @ Error::Interrupted(_)) => Some(e),
        _ => None,
    }) {
        return Err(e.clone());
    }
    let base: Vec<Deltas> = if with_base {
        outcomes[params.len() * 2 * n..]
            .iter()
            .zip(speeds_kmh)
            .map(|(o, v)| match &o.summary {
                Ok(s) => match &s.stopped_early {
                    Some(why) => Err(Error::Run(format!("the base case at {v} km/h: {why}"))),
                    None => Ok(Deltas::of(s)),
                },
                Err(e) => Err(e.clone()),
            })
            .collect::<Result<_>>()?
    } else {
        Vec::new()
    };
    let mut ranking = Vec::with_capacity(params.len());
    let mut failed = Vec::new();
    'params: for (k, p) in params.iter().enumerate() {
        let mut per_speed = Vec::with_capacity(n);
        for (j, &v) in speeds_kmh.iter().enumerate() {
            let get = |side: usize| -> Result<Deltas> {
                let o = &outcomes[(2 * k + side) * n + j];
                let label = format!(
                    "{} {} {}% at {v} km/h",
                    p.path,
                    if side == 0 { "−" } else { "+" },
                    step * 100.0
                );
                match &o.summary {
                    Ok(s) => match &s.stopped_early {
                        Some(why) => Err(Error::Run(format!("{label}: {why}"))),
                        None => Ok(Deltas::of(s)),
                    },
                    Err(Error::Statics(m)) => Err(Error::Statics(format!("{label}: {m}"))),
                    Err(e) => Err(Error::Run(format!("{label}: {e}"))),
                }
            };
            let (minus, plus) = match (get(0), get(1)) {
                (Ok(m), Ok(p)) => (m, p),
                (Err(e), _) | (_, Err(e)) => {
                    failed.push(Failure {
                        path: p.path.clone(),
                        message: e.to_string(),
                        error: e,
                    });
                    continue 'params;
                }
            };
            per_speed.push(SpeedDelta {
                speed_kmh: v,
                delta_per_step: Deltas::central(&minus, &plus),
                values: base.get(j).map(|&b| Sides {
                    minus,
                    base: b,
                    plus,
                }),
            });
        }
        ranking.push(Ranked {
            path: p.path.clone(),
            name: p.name.clone(),
            base: p.base,
            unit: p.unit,
            rank: 0,
            per_speed,
        });
    }
    ranking.sort_by(|a, b| b.key().total_cmp(&a.key()));
    for (i, r) in ranking.iter_mut().enumerate() {
        r.rank = i + 1;
    }
    Ok(Influence {
        case: case.to_string(),
        step,
        speeds_kmh: speeds_kmh.to_vec(),
        ranking,
        failed,
    })
}
