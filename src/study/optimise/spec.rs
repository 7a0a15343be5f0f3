//! The optimisation's specification as the command line gives it: the statistic to minimise
//! ([`Statistic`], [`Over`]), the constraints ([`Constraint`]) and the bounded parameters
//! ([`Bound`]), each parsed with a message naming the flag, the value and what is allowed;
//! and the per-speed statistics they are measured on ([`Stats`]).

use crate::case::{self, Case};
use crate::metrics::ForceStatistics;
use crate::quote::echo;
use crate::report::Summary;
use crate::study::value_at;
use crate::{Error, Result};
use serde::Serialize;
use serde::ser::SerializeMap;

pub use crate::report::Statistic;

impl Statistic {
    /// Its value in one speed's statistics.
    pub fn of(self, s: &Stats) -> f64 {
        self.value(&s.contact_force, s.uplift_max_mm)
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

    pub(super) fn combine(self, values: &[f64]) -> f64 {
        match self {
            Over::Worst => values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Over::Mean => values.iter().sum::<f64>() / values.len() as f64,
        }
    }
}

/// A constraint `STATISTIC OP LIMIT` (OP one of `>=`, `>`, `<=`, `<`), met at every speed.
/// The limit is `value` on the command line; a limit set (`--constraint assess`) also gives
/// limits that depend on the speed and on the mean force: at one speed the limit is
/// `value + per_kmh·v + per_kmh2·v² + per_mean·Fm` (v in km/h, Fm pantograph 1's mean force).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constraint {
    pub statistic: Statistic,
    /// True for `>=` / `>` (a lower limit), false for `<=` / `<`.
    pub lower: bool,
    /// Whether equality is allowed (`>=`, `<=`).
    pub inclusive: bool,
    /// The constant part of the limit.
    pub value: f64,
    /// The limit's terms in v (km/h), v² and Fm (N); 0 for a constant limit.
    pub per_kmh: f64,
    pub per_kmh2: f64,
    pub per_mean: f64,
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
        Ok(Constraint::constant(statistic, lower, inclusive, value))
    }

    /// A constraint with a constant limit.
    pub fn constant(statistic: Statistic, lower: bool, inclusive: bool, value: f64) -> Constraint {
        Constraint {
            statistic,
            lower,
            inclusive,
            value,
            per_kmh: 0.0,
            per_kmh2: 0.0,
            per_mean: 0.0,
        }
    }

    /// The limit at one speed's statistics.
    pub fn limit(&self, s: &Stats) -> f64 {
        let v = s.speed_kmh;
        let mut limit = self.value;
        // the terms that are 0 are left out, so a constant limit is exactly `value`
        if self.per_kmh2 != 0.0 {
            limit += self.per_kmh2 * v * v;
        }
        if self.per_kmh != 0.0 {
            limit += self.per_kmh * v;
        }
        if self.per_mean != 0.0 {
            limit += self.per_mean * s.contact_force.mean_n;
        }
        limit
    }

    /// The comparison (`>=`, `>`, `<=`, `<`).
    pub fn op(&self) -> &'static str {
        match (self.lower, self.inclusive) {
            (true, true) => ">=",
            (true, false) => ">",
            (false, true) => "<=",
            (false, false) => "<",
        }
    }

    /// The limit as a formula (`70`, `0.00097·v² + 70`, `0.3·mean_n`).
    pub fn limit_text(&self) -> String {
        let mut terms = Vec::new();
        if self.per_kmh2 != 0.0 {
            terms.push(format!("{}·v²", self.per_kmh2));
        }
        if self.per_kmh != 0.0 {
            terms.push(format!("{}·v", self.per_kmh));
        }
        if self.per_mean != 0.0 {
            terms.push(format!("{}·{}", self.per_mean, Statistic::Mean.name()));
        }
        if self.value != 0.0 || terms.is_empty() {
            terms.push(format!("{}", self.value));
        }
        terms.join(" + ").replace("+ -", "− ")
    }

    /// The constraint as written (`stat_min_n >= 20`, `mean_n <= 0.00097·v² + 70`).
    pub fn text(&self) -> String {
        format!(
            "{} {} {}",
            self.statistic.name(),
            self.op(),
            self.limit_text()
        )
    }

    /// Whether a value meets the constraint's limit at `limit`.
    pub fn meets(&self, x: f64, limit: f64) -> bool {
        match (self.lower, self.inclusive) {
            (true, true) => x >= limit,
            (true, false) => x > limit,
            (false, true) => x <= limit,
            (false, false) => x < limit,
        }
    }

    /// The signed margin of a value, relative to the limit's scale: negative when it meets
    /// the limit with room, positive when it violates it (`(limit − x) / (|limit| + 1)` for a
    /// lower limit); the quantity the Bayesian optimiser's constraint surrogate models.
    pub fn margin(&self, s: &Stats) -> f64 {
        let x = self.statistic.of(s);
        let limit = self.limit(s);
        let d = if self.lower { limit - x } else { x - limit };
        d / (limit.abs() + 1.0)
    }

    /// How far a value is from meeting it, relative to the limit's scale (0 when met; a
    /// NaN value is violated by 1).
    pub fn violation(&self, s: &Stats) -> f64 {
        let x = self.statistic.of(s);
        let limit = self.limit(s);
        if x.is_nan() || limit.is_nan() {
            return 1.0;
        }
        if self.meets(x, limit) {
            0.0
        } else {
            // a strict limit met with equality is violated by a little, not by nothing
            ((x - limit).abs() / (limit.abs() + 1.0)).max(1e-9)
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
    /// case values is checked by [`super::Problem::check`].)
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

    /// The position of the base value in [0, 1], if it lies inside the bounds: the one
    /// position [`Bound::at`] maps to the base value exactly (`lo + u (hi − lo)` may miss it
    /// by a unit in the last place, and a baseline point must be the base case itself).
    pub fn base_position(&self) -> Option<f64> {
        (self.lo..=self.hi)
            .contains(&self.base)
            .then(|| ((self.base - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0))
    }

    /// The value at `u` in [0, 1] (clamped): lo + u (hi − lo), exactly lo at 0, hi at 1 and
    /// the base value at [`Bound::base_position`].
    pub fn at(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if u == 1.0 {
            self.hi
        } else if self.base_position() == Some(u) {
            self.base
        } else {
            self.lo + u * (self.hi - self.lo)
        }
    }
}

/// One speed's statistics of pantograph 1: the fields of `run --json`'s
/// `pantographs[0].contact_force`, plus `uplift_max_mm`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Stats {
    pub speed_kmh: f64,
    #[serde(flatten)]
    pub contact_force: ForceStatistics,
    pub uplift_max_mm: f64,
}

impl Stats {
    /// Pantograph 1's statistics.
    pub fn of(s: &Summary) -> Stats {
        Stats::of_pantograph(s, 0)
    }

    /// Pantograph `i`'s statistics (0 = the first).
    pub fn of_pantograph(s: &Summary, i: usize) -> Stats {
        let p = &s.pantographs[i];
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
        // a value inside the bounds has a position that gives it back exactly
        let d = Bound::parse("pantograph[0].stages[1].damping_ns_per_m=0:350", &c).unwrap();
        assert_eq!(d.base, 90.0);
        let u = d.base_position().unwrap();
        assert_ne!(u * 350.0, 90.0, "the plain map misses the base value here");
        assert_eq!(d.at(u), 90.0);
        let outside = Bound::parse("pantograph[0].stages[1].damping_ns_per_m=100:350", &c);
        assert_eq!(outside.unwrap().base_position(), None);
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
