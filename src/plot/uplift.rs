//! The uplift envelope of one run (`pantocat run --plot DIR`, `uplift.svg|png`): the largest
//! and smallest displacement from the static shape over the whole run at every node of the
//! line, contact wire above, messenger below, with the supports (masts) marked and the
//! largest contact-wire uplift at each support (the number the report and the JSON give,
//! `catenary.uplift_at_supports`) as a dot on the envelope.
//!
//! The envelope is the simulation monitor's own (`Extremes::{contact_wire,messenger}_uplift_
//! {max,min}_m`, updated every step), not recomputed from snapshots.

use super::{
    DrawResult, Figure, Key, Panel, SUPPORT, WINDOW, font, legend, legend_corner, padded, panel,
};
use crate::dynamics::simulation::{Model, RunResult};
use plotters::coord::Shift;
use plotters::prelude::*;

const WIDTH: u32 = 1600;
const LEGEND_W: u32 = 300;
const PANEL_H: u32 = 380;
const TITLE_H: u32 = 50;

/// Colour of the envelope's upper bound (largest uplift).
pub const MAX: RGBColor = RGBColor(200, 40, 30);
/// Colour of the envelope's lower bound (largest downward displacement).
pub const MIN: RGBColor = RGBColor(30, 90, 190);
const BAND: RGBColor = RGBColor(235, 200, 190);
/// The dots at the supports: the largest contact-wire uplift there.
pub const AT_SUPPORT: RGBColor = RGBColor(0, 130, 110);

/// One wire's envelope.
#[derive(Clone, Debug, Default)]
pub struct WireEnvelope {
    pub name: String,
    /// Largest and smallest displacement from the static shape at every node (mm).
    pub max_mm: Vec<f64>,
    pub min_mm: Vec<f64>,
}

/// Everything the uplift figure shows.
#[derive(Clone, Debug, Default)]
pub struct UpliftPlot {
    pub title: String,
    /// Position of every node along the track (m).
    pub node_x_m: Vec<f64>,
    /// Contact wire, messenger.
    pub wires: Vec<WireEnvelope>,
    pub support_x_m: Vec<f64>,
    /// Largest contact-wire uplift at every support (mm), from the monitor's support series.
    pub support_uplift_mm: Vec<f64>,
    pub window_m: [f64; 2],
}

impl UpliftPlot {
    /// The envelope of a finished run (`title`: "case at V km/h").
    pub fn of_run(model: &Model, result: &RunResult, title: &str, window_m: [f64; 2]) -> Self {
        let ex = &result.extremes;
        let mm = |v: &[f64]| v.iter().map(|u| u * 1e3).collect::<Vec<_>>();
        UpliftPlot {
            title: title.to_string(),
            node_x_m: model.catenary.node_x_m.clone(),
            wires: vec![
                WireEnvelope {
                    name: "contact wire".into(),
                    max_mm: mm(&ex.contact_wire_uplift_max_m),
                    min_mm: mm(&ex.contact_wire_uplift_min_m),
                },
                WireEnvelope {
                    name: "messenger wire".into(),
                    max_mm: mm(&ex.messenger_uplift_max_m),
                    min_mm: mm(&ex.messenger_uplift_min_m),
                },
            ],
            support_x_m: model.catenary.supports.iter().map(|s| s.x_m).collect(),
            support_uplift_mm: mm(&ex.support_uplift_max_m),
            window_m,
        }
    }

    fn x_range(&self) -> (f64, f64) {
        match (self.node_x_m.first(), self.node_x_m.last()) {
            (Some(&a), Some(&b)) if a < b => (a, b),
            _ => (0.0, 1.0),
        }
    }
}

impl Figure for UpliftPlot {
    fn size(&self) -> (u32, u32) {
        (WIDTH, TITLE_H + self.wires.len().max(1) as u32 * PANEL_H)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let root = root.titled(
            &format!(
                "{}: uplift envelope along the line (largest and smallest over the run)",
                self.title
            ),
            font(24.0),
        )?;
        let rows = root.split_evenly((self.wires.len().max(1), 1));
        for (i, (w, area)) in self.wires.iter().zip(rows).enumerate() {
            self.wire_panel(&area, w, i == 0)?;
        }
        Ok(())
    }
}

impl UpliftPlot {
    fn wire_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        w: &WireEnvelope,
        contact: bool,
    ) -> DrawResult<DB> {
        let (xlo, xhi) = self.x_range();
        let n = self.node_x_m.len().min(w.max_mm.len()).min(w.min_mm.len());
        let (lo, hi) = w.min_mm[..n]
            .iter()
            .chain(&w.max_mm[..n])
            .fold((0.0f64, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        let (ylo, yhi) = padded(lo, hi, 0.08);
        let (k, top) =
            w.max_mm[..n]
                .iter()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |(k, m), (i, &v)| if v > m { (i, v) } else { (k, m) },
                );
        let caption = format!(
            "{}: largest uplift {:.1} mm at {:.1} m, largest drop {:.1} mm",
            w.name,
            top,
            self.node_x_m.get(k).copied().unwrap_or(0.0),
            -lo
        );
        let mut chart = panel(
            area,
            &Panel {
                caption: &caption,
                caption_size: 18.0,
                x: (xlo, xhi),
                y: (ylo, yhi),
                x_desc: "position along the track (m)",
                y_desc: "displacement from the static shape (mm)",
                legend_w: LEGEND_W,
                window: Some(self.window_m),
                verticals: &self.support_x_m,
            },
        )?;
        let band: Vec<(f64, f64)> = (0..n)
            .map(|i| (self.node_x_m[i], w.max_mm[i]))
            .chain((0..n).rev().map(|i| (self.node_x_m[i], w.min_mm[i])))
            .collect();
        chart.draw_series([Polygon::new(band, BAND.mix(0.6).filled())])?;
        chart.draw_series([PathElement::new(vec![(xlo, 0.0), (xhi, 0.0)], BLACK)])?;
        let line = |v: &[f64]| (0..n).map(|i| (self.node_x_m[i], v[i])).collect::<Vec<_>>();
        chart.draw_series(LineSeries::new(line(&w.max_mm), MAX.stroke_width(2)))?;
        chart.draw_series(LineSeries::new(line(&w.min_mm), MIN.stroke_width(2)))?;
        // mast labels along the top
        let label_y = yhi - 0.04 * (yhi - ylo);
        chart.draw_series(
            self.support_x_m
                .iter()
                .enumerate()
                .filter(|(_, x)| (xlo..=xhi).contains(*x))
                .map(|(j, &x)| {
                    Text::new(
                        format!("M{}", j + 1),
                        (x, label_y),
                        font(12.0).pos(plotters::style::text_anchor::Pos::new(
                            plotters::style::text_anchor::HPos::Center,
                            plotters::style::text_anchor::VPos::Top,
                        )),
                    )
                }),
        )?;
        let [wa, wb] = self.window_m;
        let mut keys = vec![
            (Key::Line(MAX, 2), "largest uplift over the run".to_string()),
            (Key::Line(MIN, 2), "smallest (largest drop)".to_string()),
            (Key::Fill(BAND), "range at each point".to_string()),
            (
                Key::Line(SUPPORT, 1),
                "support (mast) M1, M2, …".to_string(),
            ),
            (Key::Fill(WINDOW), format!("analysis window {wa}–{wb} m")),
        ];
        if contact {
            chart.draw_series(
                self.support_x_m
                    .iter()
                    .zip(&self.support_uplift_mm)
                    .filter(|(x, _)| (xlo..=xhi).contains(*x))
                    .map(|(&x, &u)| Circle::new((x, u), 5, AT_SUPPORT.filled())),
            )?;
            let (j, best) = self.support_uplift_mm.iter().enumerate().fold(
                (0, f64::NEG_INFINITY),
                |(k, m), (i, &v)| if v > m { (i, v) } else { (k, m) },
            );
            keys.push((
                Key::Dot(AT_SUPPORT),
                if best.is_finite() {
                    format!("at a support (max {best:.1} mm, M{})", j + 1)
                } else {
                    "largest uplift at a support".to_string()
                },
            ));
        }
        legend(
            area,
            legend_corner(area, LEGEND_W),
            LEGEND_W as i32 - 30,
            &keys,
        )?;
        Ok(())
    }
}
