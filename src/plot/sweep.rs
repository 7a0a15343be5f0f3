//! The sweep figure (`pantocat sweep --plot`): Fm, σ, Fm − 3σ and the actual maximum of the
//! filtered force against the speed (or the swept value), the contact loss on a second axis,
//! and, where given, acceptance ranges drawn as bars at their speed (the EN 50318 ranges of
//! the reference model at 250 and 300 km/h).

use super::{DrawResult, Figure, font, padded};
use crate::report::{PantographSummary, Statistic};
use plotters::coord::Shift;
use plotters::prelude::*;

const COLORS: [RGBColor; 4] = [
    RGBColor(20, 60, 160),
    RGBColor(230, 120, 20),
    RGBColor(200, 0, 60),
    RGBColor(0, 130, 110),
];
const LOSS: RGBColor = RGBColor(110, 110, 110);

/// One run of the sweep.
#[derive(Clone, Copy, Debug, Default)]
pub struct SweepRow {
    /// The swept value (km/h for a speed sweep).
    pub x: f64,
    /// The force statistics of [`SweepPlot::FORCES`] (N), in its order.
    pub forces: [f64; 4],
    /// Contact loss (%), on the right axis.
    pub loss_percent: f64,
}

impl SweepRow {
    /// The row of a pantograph's summary at `x`.
    pub fn of(x: f64, p: &PantographSummary) -> SweepRow {
        SweepRow {
            x,
            forces: SweepPlot::FORCES.map(|st| st.of_pantograph(p)),
            loss_percent: Statistic::Loss.of_pantograph(p),
        }
    }
}

/// An acceptance range at one x: (low, high) for each force statistic of
/// [`SweepPlot::SERIES`] (None where not given).
#[derive(Clone, Debug, Default)]
pub struct RangeAt {
    pub x: f64,
    pub ranges: [Option<(f64, f64)>; 4],
}

#[derive(Clone, Debug, Default)]
pub struct SweepPlot {
    pub title: String,
    /// The x axis, with its unit.
    pub x_label: String,
    pub rows: Vec<SweepRow>,
    /// Ranges to draw, and their legend label.
    pub ranges: Vec<RangeAt>,
    pub ranges_label: String,
}

impl SweepPlot {
    /// The force statistics drawn, on the left axis.
    pub const FORCES: [Statistic; 4] = [
        Statistic::Mean,
        Statistic::Std,
        Statistic::StatMin,
        Statistic::Max,
    ];
    /// Their legend labels, in the order of [`SweepPlot::FORCES`].
    pub const SERIES: [&'static str; 4] = ["Fm", "σ", "Fm − 3σ", "actual max"];

    /// The EN 50318:2002 ranges at 250 and 300 km/h (reference notes §1), for a speed
    /// sweep of the reference model: those of the sweep's speeds at which they are given.
    pub fn en50318_ranges(speeds_kmh: &[f64]) -> Vec<RangeAt> {
        use crate::report::EN50318_RANGES as R;
        let pick = Self::FORCES.map(|st| {
            R.iter()
                .position(|r| r.statistic == st)
                .expect("every force statistic drawn has an EN 50318 range")
        });
        [250.0, 300.0]
            .into_iter()
            .filter(|v| speeds_kmh.iter().any(|s| (s - v).abs() < 1e-9))
            .map(|v| RangeAt {
                x: v,
                ranges: pick.map(|k| Some(if v == 250.0 { R[k].at_250 } else { R[k].at_300 })),
            })
            .collect()
    }
}

impl Figure for SweepPlot {
    fn size(&self) -> (u32, u32) {
        (1200, 700)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let xs = self.rows.iter().map(|r| r.x);
        let (xlo, xhi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
        let (xlo, xhi) = padded(xlo, xhi, 0.05);
        let values = self
            .rows
            .iter()
            .flat_map(|r| r.forces)
            .chain(
                self.ranges
                    .iter()
                    .flat_map(|r| r.ranges.iter().flatten().flat_map(|&(a, b)| [a, b])),
            )
            .chain([0.0]);
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let (ylo, yhi) = padded(lo, hi, 0.06);
        let yhi = yhi + 0.18 * (yhi - ylo);
        let loss_hi = self.rows.iter().map(|r| r.loss_percent).fold(0.0, f64::max);
        let loss_hi = if loss_hi > 0.0 { loss_hi * 1.3 } else { 1.0 };
        // the right axis shares the left one's zero: its range is the left one's scaled
        let loss_lo = if yhi > 0.0 { loss_hi * ylo / yhi } else { 0.0 };
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, font(21.0))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .right_y_label_area_size(65)
            .build_cartesian_2d(xlo..xhi, ylo..yhi)?
            .set_secondary_coord(xlo..xhi, loss_lo..loss_hi);
        chart
            .configure_mesh()
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.08))
            .x_desc(&self.x_label)
            .y_desc("contact force statistic (N)")
            .y_label_formatter(&|v| format!("{v:.0}"))
            .x_label_formatter(&|v| tick(*v, xhi - xlo))
            .label_style(font(14.0))
            .axis_desc_style(font(15.0))
            .draw()?;
        chart
            .configure_secondary_axes()
            .y_desc("contact loss (%)")
            .y_label_formatter(&|v| {
                if *v < -1e-12 {
                    String::new()
                } else {
                    tick(*v, loss_hi)
                }
            })
            .label_style(font(14.0))
            .axis_desc_style(font(15.0))
            .draw()?;
        chart.draw_series([PathElement::new(vec![(xlo, 0.0), (xhi, 0.0)], BLACK)])?;
        let half = 0.01 * (xhi - xlo);
        for (k, name) in Self::SERIES.iter().enumerate() {
            let c = COLORS[k];
            let bars: Vec<_> = self
                .ranges
                .iter()
                .filter_map(|r| r.ranges[k].map(|(a, b)| (r.x, a, b)))
                .map(|(x, a, b)| {
                    Rectangle::new([(x - half, a), (x + half, b)], c.mix(0.3).filled())
                })
                .collect();
            chart.draw_series(bars)?;
            let pts: Vec<(f64, f64)> = self.rows.iter().map(|r| (r.x, r.forces[k])).collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))?
                .label(*name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?;
        }
        if !self.ranges.is_empty() {
            chart
                .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
                .label(&self.ranges_label)
                .legend(|(x, y)| {
                    Rectangle::new([(x + 6, y - 7), (x + 12, y + 7)], BLACK.mix(0.3).filled())
                });
        }
        // the loss of each run as a marker on a stem from 0 (a run is a point: nothing is
        // drawn between speeds)
        let loss: Vec<(f64, f64)> = self.rows.iter().map(|r| (r.x, r.loss_percent)).collect();
        chart.draw_secondary_series(
            loss.iter()
                .map(|&(x, v)| PathElement::new(vec![(x, 0.0), (x, v)], LOSS.stroke_width(2))),
        )?;
        chart
            .draw_secondary_series(
                loss.iter()
                    .map(|&p| TriangleMarker::new(p, 6, LOSS.filled())),
            )?
            .label("contact loss (%, right axis; 0 on both axes at one height)")
            .legend(|(x, y)| TriangleMarker::new((x + 9, y), 6, LOSS.filled()));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font(font(13.0))
            .draw()?;
        Ok(())
    }
}

/// A tick label: whole numbers on a wide axis, else as many decimals as the span needs.
fn tick(v: f64, span: f64) -> String {
    let decimals = if span >= 20.0 {
        0
    } else {
        (2.0 - span.log10().floor()).clamp(0.0, 6.0) as usize
    };
    format!("{v:.decimals$}")
}
