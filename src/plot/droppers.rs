//! The dropper-force map of one run (`pantocat run --plot DIR`, `droppers.svg|png`): dropper
//! × time, the force of every dropper at every wire snapshot of the run as a colour (a
//! viridis-like scale from 0 N to the largest force, with its colour bar), slack droppers
//! (the solver's slack state, force 0) in a colour of their own, and pantograph 1's time in
//! the analysis window marked.
//!
//! The samples are the simulation's own snapshots ([`DropperSamples`] is filled from the
//! `Snapshot` frames the recorder also gets), at `--wire-rate` per simulated second. Beyond
//! [`MAX_COLUMNS`] snapshots, neighbouring snapshots share a column, which shows the smallest
//! force among them, and slack if any of them was slack: no slack interval is hidden.

use super::{DrawResult, Figure, font};
use crate::frames::Snapshot;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Largest number of time columns drawn.
pub const MAX_COLUMNS: usize = 400;
/// Number of colour steps of the force scale (cells of one step in a row merge into one).
const LEVELS: usize = 48;
const WIDTH: u32 = 1600;
const HEIGHT: u32 = 720;
const BAR_W: u32 = 250;
/// Colour of a slack dropper's cell.
pub const SLACK: RGBColor = RGBColor(230, 20, 20);
const WINDOW_LINE: RGBColor = RGBColor(20, 20, 20);

/// Dropper forces at every snapshot of a run, as the simulation produced them.
#[derive(Clone, Debug, Default)]
pub struct DropperSamples {
    pub droppers: usize,
    pub time_s: Vec<f64>,
    /// Snapshot-major: `force_n[k * droppers + j]` is dropper j at snapshot k (N, 0 when slack).
    pub force_n: Vec<f64>,
    pub slack: Vec<bool>,
}

impl DropperSamples {
    /// Room for `snapshots` snapshots of `droppers` droppers, allocated once (filling it in
    /// the run allocates nothing).
    pub fn with_capacity(droppers: usize, snapshots: usize) -> Self {
        DropperSamples {
            droppers,
            time_s: Vec::with_capacity(snapshots),
            force_n: Vec::with_capacity(snapshots * droppers),
            slack: Vec::with_capacity(snapshots * droppers),
        }
    }

    /// Appends a snapshot's dropper forces and slack states.
    pub fn push(&mut self, s: &Snapshot) {
        self.time_s.push(s.time_s);
        let n = self.droppers;
        self.force_n
            .extend((0..n).map(|j| s.dropper_force_n.get(j).copied().unwrap_or(0.0)));
        self.slack
            .extend((0..n).map(|j| s.dropper_slack.get(j).copied().unwrap_or(false)));
    }

    pub fn snapshots(&self) -> usize {
        self.time_s.len()
    }
}

/// Everything the dropper map shows.
#[derive(Clone, Debug, Default)]
pub struct DropperMap {
    pub title: String,
    pub samples: DropperSamples,
    /// Pantograph 1's first and last time in the analysis window (s), if it got there.
    pub window_s: Option<[f64; 2]>,
}

/// One drawn cell run: droppers row `j`, time [t0, t1), colour level or slack.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cell {
    j: usize,
    t0: f64,
    t1: f64,
    /// None = slack.
    level: Option<usize>,
}

/// The viridis colour map at `v` in [0, 1] (piecewise linear through 9 of its colours).
pub fn viridis(v: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = v * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + f * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl DropperMap {
    /// The largest force of the map (N), at least 1.
    fn top_n(&self) -> f64 {
        self.samples.force_n.iter().copied().fold(1.0, f64::max)
    }

    /// The drawn cells: columns of at most [`MAX_COLUMNS`], merged along each row where
    /// neighbours have the same colour.
    fn cells(&self) -> Vec<Cell> {
        let s = &self.samples;
        let (ns, nd) = (s.snapshots(), s.droppers);
        if ns == 0 || nd == 0 {
            return Vec::new();
        }
        let per = ns.div_ceil(MAX_COLUMNS);
        let cols = ns.div_ceil(per);
        let step = if ns > 1 {
            (s.time_s[ns - 1] - s.time_s[0]) / (ns - 1) as f64
        } else {
            1.0
        };
        let edge = |c: usize| {
            let k = c * per;
            if k < ns {
                s.time_s[k]
            } else {
                s.time_s[ns - 1] + step
            }
        };
        let top = self.top_n();
        let mut out = Vec::new();
        for j in 0..nd {
            let mut run: Option<Cell> = None;
            for c in 0..cols {
                let ks = c * per..((c + 1) * per).min(ns);
                let slack = ks.clone().any(|k| s.slack[k * nd + j]);
                let f = ks
                    .map(|k| s.force_n[k * nd + j])
                    .fold(f64::INFINITY, f64::min);
                let level = (!slack)
                    .then(|| (((f / top) * LEVELS as f64).floor() as usize).min(LEVELS - 1));
                let cell = Cell {
                    j,
                    t0: edge(c),
                    t1: edge(c + 1),
                    level,
                };
                run = match run {
                    Some(r) if r.level == cell.level => Some(Cell { t1: cell.t1, ..r }),
                    Some(r) => {
                        out.push(r);
                        Some(cell)
                    }
                    None => Some(cell),
                };
            }
            out.extend(run);
        }
        out
    }
}

/// Colour of a force level (its middle).
fn level_color(level: usize) -> RGBColor {
    viridis((level as f64 + 0.5) / LEVELS as f64)
}

impl Figure for DropperMap {
    fn size(&self) -> (u32, u32) {
        (WIDTH, HEIGHT)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let s = &self.samples;
        let root = root.titled(
            &format!(
                "{}: dropper forces, dropper × time ({} droppers, {} snapshots)",
                self.title,
                s.droppers,
                s.snapshots()
            ),
            font(24.0),
        )?;
        let (map_area, bar_area) = root.split_horizontally(WIDTH - BAR_W);
        let cells = self.cells();
        let t0 = s.time_s.first().copied().unwrap_or(0.0);
        let t1 = cells.iter().map(|c| c.t1).fold(t0 + 1e-3, f64::max);
        let nd = s.droppers.max(1) as f64;
        let mut chart = ChartBuilder::on(&map_area)
            .caption(
                "each cell: the dropper's force at that time (N); slack droppers red; dashed: P1 in the analysis window",
                font(16.0),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, 0.0..nd)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("simulated time (s)")
            .x_label_formatter(&|v| format!("{v:.1}"))
            .y_desc("dropper (D1 first along the track)")
            .y_label_formatter(&|v| {
                if *v < nd {
                    format!("D{}", v.floor() as usize + 1)
                } else {
                    String::new()
                }
            })
            .label_style(font(14.0))
            .axis_desc_style(font(15.0))
            .draw()?;
        chart.draw_series(cells.iter().map(|c| {
            let color = c.level.map_or(SLACK, level_color);
            Rectangle::new(
                [(c.t0, c.j as f64), (c.t1, c.j as f64 + 1.0)],
                color.filled(),
            )
        }))?;
        if let Some([wa, wb]) = self.window_s {
            for t in [wa, wb] {
                chart.draw_series(DashedLineSeries::new(
                    vec![(t, 0.0), (t, nd)],
                    8,
                    5,
                    WINDOW_LINE.stroke_width(2),
                ))?;
            }
        }
        self.colour_bar(&bar_area)
    }
}

impl DropperMap {
    /// The colour scale, 0 N to the largest force, and the slack key.
    fn colour_bar<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let top = self.top_n();
        let (x0, x1) = (40, 80);
        let (y_top, y_bot) = (70, HEIGHT as i32 - 190);
        let h = (y_bot - y_top) as f64;
        for l in 0..LEVELS {
            let ya = y_bot - ((l + 1) as f64 * h / LEVELS as f64).round() as i32;
            let yb = y_bot - (l as f64 * h / LEVELS as f64).round() as i32;
            area.draw(&Rectangle::new(
                [(x0, ya), (x1, yb)],
                level_color(l).filled(),
            ))?;
        }
        area.draw(&Rectangle::new(
            [(x0, y_top), (x1, y_bot)],
            BLACK.mix(0.5).stroke_width(1),
        ))?;
        let ticks = 5;
        let left = plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Left,
            plotters::style::text_anchor::VPos::Center,
        );
        for i in 0..=ticks {
            let v = top * i as f64 / ticks as f64;
            let y = y_bot - (h * i as f64 / ticks as f64).round() as i32;
            area.draw(&PathElement::new(vec![(x1, y), (x1 + 6, y)], BLACK))?;
            area.draw(&Text::new(
                format!("{v:.0} N"),
                (x1 + 10, y),
                font(13.0).pos(left),
            ))?;
        }
        area.draw(&Text::new(
            "dropper force (N)",
            (x0 - 10, y_top - 25),
            font(15.0).pos(left),
        ))?;
        let ys = y_bot + 40;
        area.draw(&Rectangle::new(
            [(x0, ys - 10), (x1, ys + 10)],
            SLACK.filled(),
        ))?;
        area.draw(&Text::new(
            "slack (0 N)",
            (x1 + 10, ys),
            font(13.0).pos(left),
        ))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples(ns: usize, nd: usize, f: impl Fn(usize, usize) -> f64) -> DropperSamples {
        let mut s = DropperSamples::with_capacity(nd, ns);
        for k in 0..ns {
            let forces: Vec<f64> = (0..nd).map(|j| f(k, j)).collect();
            s.push(&Snapshot {
                time_s: k as f64 * 0.01,
                dropper_slack: forces.iter().map(|&v| v == 0.0).collect(),
                section_wires_m: Vec::new(),
                dropper_force_n: forces,
                ..Default::default()
            });
        }
        s
    }

    /// Columns never exceed the bound, rows cover the whole time range without gaps, and a
    /// single slack snapshot in a merged column still shows as slack.
    #[test]
    fn cells_cover_every_row_and_keep_slack() {
        let (ns, nd) = (1000, 3);
        let map = DropperMap {
            samples: samples(ns, nd, |k, j| {
                if j == 1 && k == 517 {
                    0.0
                } else {
                    100.0 + k as f64 * 0.1
                }
            }),
            ..Default::default()
        };
        let cells = map.cells();
        for j in 0..nd {
            let row: Vec<&Cell> = cells.iter().filter(|c| c.j == j).collect();
            assert!(row.len() <= MAX_COLUMNS);
            assert!(
                row.windows(2).all(|w| w[0].t1 == w[1].t0),
                "row {j} has gaps"
            );
            assert_eq!(row[0].t0, 0.0);
            let slack = row.iter().filter(|c| c.level.is_none()).count();
            assert_eq!(slack, usize::from(j == 1), "row {j}");
        }
        let slack = cells.iter().find(|c| c.level.is_none()).unwrap();
        assert!(slack.t0 <= 5.17 && 5.17 < slack.t1, "{slack:?}");
    }

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_ne!(viridis(0.5), SLACK);
    }
}
