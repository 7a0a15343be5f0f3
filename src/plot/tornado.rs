//! The tornado chart of an influence study (`pantocat influence --plot`): one row per
//! parameter, ranked as the table (rank 1 at the top), and for each the change of one
//! statistic when the parameter is moved by −step (one bar) and by +step (the other bar)
//! from its base value; one panel per speed, all on the same scale. The bars are the only
//! rectangles of their colours in the file (the legend draws thick lines), so a reader can
//! take their lengths back from an SVG.

use super::{DrawResult, Figure, font, padded};
use crate::report::Statistic;
use crate::study::influence::{Deltas, Influence};
use crate::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

const LOW: RGBColor = RGBColor(40, 100, 200);
const HIGH: RGBColor = RGBColor(230, 120, 20);
const PANEL_W: u32 = 430;
const ROW_H: u32 = 34;

/// Which statistic a tornado shows (the field names of the influence JSON).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stat {
    MeanN,
    StdN,
    StatMinN,
    MaxN,
    UpliftMaxMm,
    LossPercent,
}

impl Stat {
    pub const ALL: [Stat; 6] = [
        Stat::StdN,
        Stat::MeanN,
        Stat::StatMinN,
        Stat::MaxN,
        Stat::UpliftMaxMm,
        Stat::LossPercent,
    ];

    /// The statistic of the table it shows.
    pub fn statistic(self) -> Statistic {
        match self {
            Stat::MeanN => Statistic::Mean,
            Stat::StdN => Statistic::Std,
            Stat::StatMinN => Statistic::StatMin,
            Stat::MaxN => Statistic::Max,
            Stat::UpliftMaxMm => Statistic::Uplift,
            Stat::LossPercent => Statistic::Loss,
        }
    }

    /// The JSON field name (`std_n`, ...).
    pub fn key(self) -> &'static str {
        self.statistic().name()
    }

    /// What it is, for the title and the axis.
    pub fn name(self) -> &'static str {
        match self {
            Stat::MeanN => "mean contact force Fm",
            Stat::StdN => "standard deviation σ of the filtered force",
            Stat::StatMinN => "statistical minimum Fm − 3σ",
            Stat::MaxN => "actual maximum of the filtered force",
            Stat::UpliftMaxMm => "largest uplift at a support",
            Stat::LossPercent => "contact loss",
        }
    }

    pub fn unit(self) -> &'static str {
        self.statistic().unit()
    }

    pub fn of(self, d: &Deltas) -> f64 {
        d.get(self.statistic()).unwrap_or(f64::NAN)
    }

    /// The statistic named `s` (a JSON field name; `std`, `mean`, `min`, `max`, `uplift`,
    /// `loss` are accepted too); otherwise an input error naming `flag` and the choices.
    pub fn parse(flag: &str, s: &str) -> Result<Stat> {
        let s = s.trim();
        let alias = match s {
            "std" | "sigma" => Some(Stat::StdN),
            "mean" | "fm" => Some(Stat::MeanN),
            "min" | "stat_min" => Some(Stat::StatMinN),
            "max" => Some(Stat::MaxN),
            "uplift" => Some(Stat::UpliftMaxMm),
            "loss" => Some(Stat::LossPercent),
            _ => None,
        };
        alias
            .or_else(|| Stat::ALL.into_iter().find(|k| k.key() == s))
            .ok_or_else(|| {
                let keys: Vec<&str> = Stat::ALL.iter().map(|k| k.key()).collect();
                Error::input(
                    flag,
                    format!(
                        "`{s}` is not a statistic of the study: choose one of {}",
                        keys.join(", ")
                    ),
                )
            })
    }
}

/// One speed's bars, in the order of [`Tornado::labels`].
#[derive(Clone, Debug, Default)]
pub struct TornadoPanel {
    pub title: String,
    /// Change of the statistic at −step, at +step (in its unit).
    pub low: Vec<f64>,
    pub high: Vec<f64>,
}

/// A tornado chart.
#[derive(Clone, Debug, Default)]
pub struct Tornado {
    pub title: String,
    /// The x axis: what the bars measure, with the unit.
    pub axis: String,
    pub low_label: String,
    pub high_label: String,
    /// Parameter names, rank 1 first (drawn at the top).
    pub labels: Vec<String>,
    pub panels: Vec<TornadoPanel>,
}

impl Tornado {
    /// The chart of `stat` from an influence study. The bars are the changes from the base
    /// run (`minus − base`, `plus − base`) when the study ran it (its
    /// [`SpeedDelta::values`](crate::study::influence::SpeedDelta)); otherwise the central
    /// difference on both sides (−Δ, +Δ), which the axis then says.
    pub fn of_influence(r: &Influence, stat: Stat) -> Tornado {
        let pct = format!("{}", r.step * 100.0);
        let sided = r
            .ranking
            .iter()
            .all(|p| p.per_speed.iter().all(|s| s.values.is_some()));
        let panels = r
            .speeds_kmh
            .iter()
            .enumerate()
            .map(|(j, v)| {
                let mut panel = TornadoPanel {
                    title: format!("{v} km/h"),
                    ..TornadoPanel::default()
                };
                for p in &r.ranking {
                    let (lo, hi) = match p.per_speed.get(j) {
                        Some(s) => match &s.values {
                            Some(v) if sided => (
                                stat.of(&v.minus) - stat.of(&v.base),
                                stat.of(&v.plus) - stat.of(&v.base),
                            ),
                            _ => {
                                let d = stat.of(&s.delta_per_step);
                                (-d, d)
                            }
                        },
                        None => (0.0, 0.0),
                    };
                    panel.low.push(lo);
                    panel.high.push(hi);
                }
                panel
            })
            .collect();
        let how = if sided {
            "from the base run"
        } else {
            "(central difference, ±)"
        };
        Tornado {
            title: format!(
                "{}: change of the {} for each parameter moved by ±{pct} %",
                r.case,
                stat.name()
            ),
            axis: format!("change of {} ({}) {how}", stat.key(), stat.unit()),
            low_label: format!("parameter −{pct} %"),
            high_label: format!("parameter +{pct} %"),
            labels: r
                .ranking
                .iter()
                .map(|p| format!("{}. {}", p.rank, p.name))
                .collect(),
            panels,
        }
    }

    /// Width of the parameter-name column (px): the longest name at the label font.
    fn label_width(&self) -> u32 {
        let chars = self
            .labels
            .iter()
            .map(|l| l.chars().count())
            .max()
            .unwrap_or(8);
        (chars as f64 * 7.6) as u32 + 30
    }
}

impl Figure for Tornado {
    fn size(&self) -> (u32, u32) {
        let k = self.panels.len().max(1) as u32;
        let n = self.labels.len().max(1) as u32;
        (self.label_width() + k * PANEL_W, 190 + n * ROW_H)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let outer = root;
        let root = root.titled(&self.title, font(19.0))?;
        let n = self.labels.len();
        let lw = self.label_width();
        let breaks: Vec<i32> = (1..self.panels.len())
            .map(|j| (lw + j as u32 * PANEL_W) as i32)
            .collect();
        let areas = root.split_by_breakpoints(breaks, Vec::<i32>::new());
        // one scale for every panel, so bars compare across speeds
        let ext = self
            .panels
            .iter()
            .flat_map(|p| p.low.iter().chain(&p.high))
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let (_, ext) = padded(-ext, ext, 0.22);
        let row_of = |i: usize| (n - 1 - i) as f64;
        for (j, (area, panel)) in areas.iter().zip(&self.panels).enumerate() {
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, font(17.0))
                .margin(8)
                .margin_right(14)
                .x_label_area_size(48)
                .y_label_area_size(if j == 0 { lw } else { 0 })
                .build_cartesian_2d(-ext..ext, -0.6..n as f64 - 0.4)?;
            chart
                .configure_mesh()
                .disable_y_mesh()
                .y_labels(0)
                .light_line_style(WHITE.mix(0.0))
                .bold_line_style(BLACK.mix(0.1))
                .x_desc(&self.axis)
                .x_labels(7)
                .x_label_formatter(&|v| format!("{v:.1}"))
                .label_style(font(13.0))
                .axis_desc_style(font(14.0))
                .draw()?;
            chart.draw_series([PathElement::new(
                vec![(0.0, -0.6), (0.0, n as f64 - 0.4)],
                BLACK,
            )])?;
            let bar = |v: f64, y0: f64, y1: f64, c: RGBColor| {
                Rectangle::new([(0.0, y0), (v, y1)], c.filled())
            };
            chart
                .draw_series(
                    panel
                        .low
                        .iter()
                        .enumerate()
                        .map(|(i, &v)| bar(v, row_of(i) + 0.02, row_of(i) + 0.4, LOW)),
                )?
                .label(&self.low_label)
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], LOW.stroke_width(12)));
            chart
                .draw_series(
                    panel
                        .high
                        .iter()
                        .enumerate()
                        .map(|(i, &v)| bar(v, row_of(i) - 0.4, row_of(i) - 0.02, HIGH)),
                )?
                .label(&self.high_label)
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], HIGH.stroke_width(12))
                });
            // the value at the end of each bar
            let value = |v: f64, y: f64| {
                let pos = if v >= 0.0 {
                    Pos::new(HPos::Left, VPos::Center)
                } else {
                    Pos::new(HPos::Right, VPos::Center)
                };
                let gap = ext * 0.015 * if v >= 0.0 { 1.0 } else { -1.0 };
                Text::new(format!("{v:+.2}"), (v + gap, y), font(12.0).pos(pos))
            };
            chart.draw_series(
                panel
                    .low
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| value(v, row_of(i) + 0.21)),
            )?;
            chart.draw_series(
                panel
                    .high
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| value(v, row_of(i) - 0.21)),
            )?;
            if j == 0 {
                // the parameter names, right-aligned left of the first panel's axis
                let style = font(13.0).pos(Pos::new(HPos::Right, VPos::Center));
                for (i, label) in self.labels.iter().enumerate() {
                    let (px, py) = chart.backend_coord(&(-ext, row_of(i)));
                    outer.draw(&Text::new(label.as_str(), (px - 8, py), style.clone()))?;
                }
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::LowerLeft)
                    .background_style(WHITE.mix(0.9))
                    .border_style(BLACK.mix(0.4))
                    .label_font(font(13.0))
                    .draw()?;
            }
        }
        Ok(())
    }
}
