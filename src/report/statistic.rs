//! The statistics of one pantograph's contact force that the studies compare and the
//! optimiser takes as its objective, in one table ([`STATISTICS`]: JSON key, unit, what it is,
//! column headers, the report's labels, decimals). The run's report, the sweep, influence and
//! optimise tables, their CSV headers, the EN 50318 values, the objective names `--objective`
//! takes and the assessment's columns are made from it; each table keeps only its own layout
//! (column widths; the report prints every value with 2 decimals).

use crate::metrics::ForceStatistics;
use crate::quote::echo;
use crate::report::PantographSummary;
use crate::{Error, Result};

/// A statistic of a pantograph's summary: of the filtered contact force over the analysis
/// window (EN 50317), and the largest uplift at a support.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Statistic {
    Mean,
    Std,
    StatMax,
    StatMin,
    Max,
    Min,
    Loss,
    Uplift,
}

/// What is said about one [`Statistic`] (a row of [`STATISTICS`]).
#[derive(Debug)]
pub struct StatisticInfo {
    pub statistic: Statistic,
    /// The JSON key, as in `run --json` (`pantographs[i].contact_force.std_n`,
    /// `pantographs[i].uplift_max_mm`), in the CSV headers and for `--objective`.
    pub key: &'static str,
    pub unit: &'static str,
    /// What it is, with its unit.
    pub describe: &'static str,
    /// A table column's header, unit included (the sweep's; the influence's after a Δ).
    pub wide_header: &'static str,
    /// The header of a narrow column (the optimiser's table, the assessment's panels).
    pub header: &'static str,
    /// Its row label in the run's report (`pantocat run`, [`crate::report::table`]), unit
    /// after the value; `None`: not a row there (the report gives the uplift at the supports
    /// the pantograph passes, a figure of its own).
    pub report_label: Option<&'static str>,
    /// Decimals in the study tables.
    pub decimals: usize,
}

/// Every statistic, in the order of the sweep's table and CSV (and of [`Statistic::ALL`]).
pub static STATISTICS: [StatisticInfo; 8] = [
    StatisticInfo {
        statistic: Statistic::Mean,
        key: "mean_n",
        unit: "N",
        describe: "mean Fm (N)",
        wide_header: "Fm N",
        header: "Fm N",
        report_label: Some("mean Fm"),
        decimals: 2,
    },
    StatisticInfo {
        statistic: Statistic::Std,
        key: "std_n",
        unit: "N",
        describe: "standard deviation σ (N)",
        wide_header: "σ N",
        header: "σ N",
        report_label: Some("standard deviation σ"),
        decimals: 2,
    },
    StatisticInfo {
        statistic: Statistic::StatMax,
        key: "stat_max_n",
        unit: "N",
        describe: "Fm + 3σ (N)",
        wide_header: "Fm + 3σ N",
        header: "Fm+3σ N",
        report_label: Some("statistical max Fm + 3σ"),
        decimals: 2,
    },
    StatisticInfo {
        statistic: Statistic::StatMin,
        key: "stat_min_n",
        unit: "N",
        describe: "Fm − 3σ (N)",
        wide_header: "Fm − 3σ N",
        header: "Fm−3σ N",
        report_label: Some("statistical min Fm − 3σ"),
        decimals: 2,
    },
    StatisticInfo {
        statistic: Statistic::Max,
        key: "max_n",
        unit: "N",
        describe: "actual maximum (N)",
        wide_header: "max N",
        header: "max N",
        report_label: Some("actual max"),
        decimals: 2,
    },
    StatisticInfo {
        statistic: Statistic::Min,
        key: "min_n",
        unit: "N",
        describe: "actual minimum (N)",
        wide_header: "min N",
        header: "min N",
        report_label: Some("actual min"),
        decimals: 2,
    },
    StatisticInfo {
        statistic: Statistic::Loss,
        key: "loss_percent",
        unit: "%",
        describe: "contact loss (%)",
        wide_header: "loss %",
        header: "loss %",
        report_label: Some("contact loss (raw F <= 0)"),
        decimals: 3,
    },
    StatisticInfo {
        statistic: Statistic::Uplift,
        key: "uplift_max_mm",
        unit: "mm",
        describe: "largest uplift at a support (mm)",
        wide_header: "uplift mm",
        header: "uplift mm",
        report_label: None,
        decimals: 2,
    },
];

impl Statistic {
    /// Every statistic, in the table's order.
    pub const ALL: [Statistic; 8] = [
        Statistic::Mean,
        Statistic::Std,
        Statistic::StatMax,
        Statistic::StatMin,
        Statistic::Max,
        Statistic::Min,
        Statistic::Loss,
        Statistic::Uplift,
    ];

    /// Its row of [`STATISTICS`].
    pub fn info(self) -> &'static StatisticInfo {
        &STATISTICS[self as usize]
    }

    /// The JSON name (`std_n`), as in `run --json`.
    pub fn name(self) -> &'static str {
        self.info().key
    }

    /// What it is, with its unit.
    pub fn describe(self) -> &'static str {
        self.info().describe
    }

    /// A narrow table column's header (`Fm+3σ N`).
    pub fn header(self) -> &'static str {
        self.info().header
    }

    /// A table column's header (`Fm + 3σ N`).
    pub fn wide_header(self) -> &'static str {
        self.info().wide_header
    }

    /// Its unit (`N`, `%`, `mm`).
    pub fn unit(self) -> &'static str {
        self.info().unit
    }

    /// Decimals in the study tables.
    pub fn decimals(self) -> usize {
        self.info().decimals
    }

    /// Its value from a pantograph's force statistics and the largest uplift at a support.
    pub fn value(self, f: &ForceStatistics, uplift_max_mm: f64) -> f64 {
        match self {
            Statistic::Mean => f.mean_n,
            Statistic::Std => f.std_n,
            Statistic::StatMax => f.stat_max_n,
            Statistic::StatMin => f.stat_min_n,
            Statistic::Max => f.max_n,
            Statistic::Min => f.min_n,
            Statistic::Loss => f.loss_percent,
            Statistic::Uplift => uplift_max_mm,
        }
    }

    /// Its value in a pantograph's summary.
    pub fn of_pantograph(self, p: &PantographSummary) -> f64 {
        self.value(&p.contact_force, p.uplift_max_mm)
    }

    /// A statistic by its JSON name, or that name without the unit suffix (`std`, `stat_min`,
    /// `loss`, `uplift_max`); `flag` names the argument in the error.
    pub fn parse(name: &str, flag: &str) -> Result<Statistic> {
        let n = name.trim();
        STATISTICS
            .iter()
            .find(|s| {
                s.key == n
                    || s.key
                        .rsplit_once('_')
                        .is_some_and(|(short, _)| !n.is_empty() && short == n)
            })
            .map(|s| s.statistic)
            .ok_or_else(|| {
                Error::input(
                    flag,
                    format!(
                        "`{}` is not a statistic: allowed are {}",
                        echo(n),
                        STATISTICS
                            .iter()
                            .map(|s| s.key)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `info` indexes the table by the enum's order: each row must sit at its statistic's
    /// place, and every key must be a field of `run --json` (serialised, not copied).
    #[test]
    fn the_table_is_in_the_enums_order_and_its_keys_are_the_json_fields() {
        for (i, s) in Statistic::ALL.iter().enumerate() {
            assert_eq!(STATISTICS[i].statistic, *s);
            assert_eq!(*s as usize, i);
        }
        let f = ForceStatistics {
            mean_n: 1.0,
            std_n: 2.0,
            stat_max_n: 3.0,
            stat_min_n: 4.0,
            max_n: 5.0,
            min_n: 6.0,
            loss_percent: 7.0,
            samples: 9,
        };
        let json = serde_json::to_value(f).unwrap();
        for s in Statistic::ALL {
            let v = if s == Statistic::Uplift {
                8.0
            } else {
                json[s.name()].as_f64().unwrap_or(f64::NAN)
            };
            assert_eq!(s.value(&f, 8.0), v, "{}", s.name());
            assert_eq!(Statistic::parse(s.name(), "-").unwrap(), s);
        }
    }
}
