//! The force figure of one run (`pantocat run --plot`): per pantograph, the contact force raw
//! and low-pass filtered against the position in metres, with the analysis window shaded,
//! the reference lines Fm, Fm ± 3σ (over the window, where they are computed) and 0 N, the
//! supports and droppers marked and every contact loss marked on the 0 N line; below it the
//! pan-head and the contact wire under it (elevation from the wire's height at the
//! supports, mm) with the largest uplift at each support.

use super::{
    DrawResult, Figure, Key, Panel, SUPPORT, WINDOW, decimate, font, legend, legend_corner, padded,
    panel,
};
use crate::catenary::MAX_WIRES_AT_HEAD;
use crate::dynamics::output::WireShare;
use crate::dynamics::simulation::{Model, RunResult};
use crate::report::Analysis;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Points per plotted series at most (min/max decimation, two per bucket).
const BUCKETS: usize = 1500;
const WIDTH: u32 = 1600;
/// Room right of the plots for the legends (px).
const LEGEND_W: u32 = 290;
const FORCE_H: u32 = 430;
const ELEV_H: u32 = 280;
const TITLE_H: u32 = 50;

pub(crate) const RAW: RGBColor = RGBColor(160, 178, 205);
pub(crate) const FILTERED: RGBColor = RGBColor(20, 60, 160);
const BAND: RGBColor = RGBColor(215, 110, 0);
const DROPPER: RGBColor = RGBColor(0, 130, 110);
const LOSS: RGBColor = RGBColor(220, 0, 0);
const HEAD: RGBColor = RGBColor(150, 40, 150);
const WIRE: RGBColor = RGBColor(20, 60, 160);

/// One pantograph's traces, one sample per step.
#[derive(Clone, Debug, Default)]
pub struct PantographTrace {
    /// Panel heading, e.g. "pantograph 1: EN 50318 reference pantograph".
    pub title: String,
    /// Contact point along the track (m).
    pub x_m: Vec<f64>,
    pub raw_n: Vec<f64>,
    pub filtered_n: Vec<f64>,
    /// Pan-head elevation from the contact wire's height at the supports (mm).
    pub head_mm: Vec<f64>,
    /// Contact-wire elevation under the head, same datum (mm).
    pub wire_mm: Vec<f64>,
    /// Fm and σ of the filtered force over the window (N).
    pub mean_n: f64,
    pub std_n: f64,
    /// Contact losses: (start, end) along the track (m), and whether in the window.
    pub losses_m: Vec<(f64, f64, bool)>,
    /// On a line of several tension sections, each section's contact-wire share of the raw
    /// force where that wire is under the head (the raw force is their sum); empty otherwise.
    pub shares: Vec<ShareTrace>,
}

/// One contact wire's share of a pantograph's force along the line.
#[derive(Clone, Debug, Default)]
pub struct ShareTrace {
    /// Tension section (from 0; shown from 1).
    pub section: usize,
    pub x_m: Vec<f64>,
    pub force_n: Vec<f64>,
}

/// The shares' colours, section by section (apart from the raw and filtered force's).
const SHARE_COLORS: [RGBColor; 4] = [
    RGBColor(230, 120, 0),
    RGBColor(0, 150, 60),
    RGBColor(170, 0, 170),
    RGBColor(120, 90, 0),
];

impl ShareTrace {
    /// Each section's share from the shares at every step (`shares[k]` at `x_m[k]`): a trace
    /// per section met, in the order of the sections, covering the steps where its wire is
    /// under the head.
    pub fn of_steps(x_m: &[f64], shares: &[[WireShare; MAX_WIRES_AT_HEAD]]) -> Vec<ShareTrace> {
        let mut out: Vec<ShareTrace> = Vec::new();
        for (&x, at) in x_m.iter().zip(shares) {
            for sh in at.iter().filter(|sh| sh.section != u16::MAX) {
                let section = usize::from(sh.section);
                let t = match out.iter().position(|t| t.section == section) {
                    Some(i) => &mut out[i],
                    None => {
                        out.push(ShareTrace {
                            section,
                            ..Default::default()
                        });
                        out.last_mut().expect("just pushed")
                    }
                };
                t.x_m.push(x);
                t.force_n.push(sh.force_n);
            }
        }
        out.sort_by_key(|t| t.section);
        out
    }
}

/// Everything the force figure shows.
#[derive(Clone, Debug, Default)]
pub struct ForcePlot {
    pub title: String,
    pub cutoff_hz: f64,
    /// Analysis window along the track (m).
    pub window_m: [f64; 2],
    pub support_x_m: Vec<f64>,
    pub dropper_x_m: Vec<f64>,
    /// (support position m, largest contact-wire uplift there over the run mm).
    pub support_uplift_mm: Vec<(f64, f64)>,
    pub pantographs: Vec<PantographTrace>,
}

impl ForcePlot {
    /// The figure of a finished run (its statistics from `analysis`).
    pub fn of_run(model: &Model, result: &RunResult, analysis: &Analysis) -> ForcePlot {
        let s = &analysis.summary;
        let cat = &model.catenary;
        let pantographs = result
            .pantographs
            .iter()
            .zip(&s.pantographs)
            .enumerate()
            .map(|(i, (h, p))| PantographTrace {
                title: format!("pantograph {}: {}", i + 1, p.name),
                x_m: h.x_m.clone(),
                raw_n: h.contact_force_n.clone(),
                filtered_n: analysis
                    .filtered_force_n
                    .get(i)
                    .cloned()
                    .unwrap_or_default(),
                head_mm: h.head_m.iter().map(|v| v * 1e3).collect(),
                wire_mm: h.wire_m.iter().map(|v| v * 1e3).collect(),
                mean_n: p.contact_force.mean_n,
                std_n: p.contact_force.std_n,
                losses_m: p
                    .contact_loss_events
                    .iter()
                    .map(|e| (e.start_m, e.end_m, e.in_window))
                    .collect(),
                shares: Vec::new(),
            })
            .collect();
        ForcePlot {
            title: format!("{} at {} km/h", s.case, s.speed_kmh),
            cutoff_hz: s.filter_cutoff_hz,
            window_m: s.analysis_window_m,
            support_x_m: cat.supports.iter().map(|x| x.x_m).collect(),
            dropper_x_m: cat.droppers.iter().map(|d| d.x_m).collect(),
            support_uplift_mm: cat
                .supports
                .iter()
                .zip(&result.extremes.support_uplift_max_m)
                .map(|(s, u)| (s.x_m, u * 1e3))
                .collect(),
            pantographs,
        }
    }

    /// The figure with each contact wire's share of pantograph i's force, from the shares at
    /// every step (`shares[i][k]`, aligned with the run's steps), on a line of several
    /// tension sections (`sectioned`); a line of one section keeps its figure as it is.
    pub fn with_shares(
        mut self,
        sectioned: bool,
        shares: &[Vec<[WireShare; MAX_WIRES_AT_HEAD]>],
    ) -> ForcePlot {
        if sectioned {
            for (p, s) in self.pantographs.iter_mut().zip(shares) {
                p.shares = ShareTrace::of_steps(&p.x_m, s);
            }
        }
        self
    }

    /// The x range shown: every pantograph's path.
    fn x_range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for p in &self.pantographs {
            for &x in &p.x_m {
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
        if lo < hi {
            (lo, hi)
        } else {
            padded(lo, hi, 0.0)
        }
    }
}

impl Figure for ForcePlot {
    fn size(&self) -> (u32, u32) {
        let n = self.pantographs.len().max(1) as u32;
        (WIDTH, TITLE_H + n * (FORCE_H + ELEV_H))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let root = root.titled(
            &format!("{}: contact force along the line", self.title),
            font(24.0),
        )?;
        let (xlo, xhi) = self.x_range();
        let rows = root.split_evenly((self.pantographs.len().max(1), 1));
        for (p, area) in self.pantographs.iter().zip(rows) {
            let (top, bottom) = area.split_vertically(FORCE_H);
            self.force_panel(&top, p, (xlo, xhi))?;
            self.elevation_panel(&bottom, p, (xlo, xhi))?;
        }
        Ok(())
    }
}

impl ForcePlot {
    fn force_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        p: &PantographTrace,
        (xlo, xhi): (f64, f64),
    ) -> DrawResult<DB> {
        let fmax = p.raw_n.iter().copied().fold(0.0, f64::max);
        let fmin = p.raw_n.iter().copied().fold(0.0, f64::min);
        let (ylo, yhi) = padded(fmin.min(p.mean_n - 3.0 * p.std_n), fmax, 0.06);
        let in_window = p.losses_m.iter().filter(|l| l.2).count();
        let caption = format!(
            "{}: Fm {:.1} N, σ {:.1} N over the window; {} contact losses ({} in the window)",
            p.title,
            p.mean_n,
            p.std_n,
            p.losses_m.len(),
            in_window
        );
        let mut chart = panel(
            area,
            &Panel {
                caption: &caption,
                caption_size: 18.0,
                x: (xlo, xhi),
                y: (ylo, yhi),
                x_desc: "position along the track (m)",
                y_desc: "contact force (N)",
                legend_w: LEGEND_W,
                window: Some(self.window_m),
                verticals: &self.support_x_m,
            },
        )?;
        let [wa, wb] = self.window_m;
        let tick = 0.04 * (yhi - ylo);
        chart.draw_series(
            self.dropper_x_m
                .iter()
                .filter(|x| (xlo..=xhi).contains(*x))
                .map(|&x| PathElement::new(vec![(x, ylo), (x, ylo + tick)], DROPPER)),
        )?;
        chart.draw_series(LineSeries::new(decimate(&p.x_m, &p.raw_n, BUCKETS), RAW))?;
        chart.draw_series(LineSeries::new(
            decimate(&p.x_m, &p.filtered_n, BUCKETS),
            FILTERED.stroke_width(2),
        ))?;
        for t in &p.shares {
            chart.draw_series(LineSeries::new(
                decimate(&t.x_m, &t.force_n, BUCKETS),
                SHARE_COLORS[t.section % SHARE_COLORS.len()],
            ))?;
        }
        let (a, b) = (wa.max(xlo), wb.min(xhi));
        chart.draw_series([PathElement::new(vec![(xlo, 0.0), (xhi, 0.0)], BLACK)])?;
        chart.draw_series([PathElement::new(
            vec![(a, p.mean_n), (b, p.mean_n)],
            BLACK.stroke_width(2),
        )])?;
        let lo3 = p.mean_n - 3.0 * p.std_n;
        let hi3 = p.mean_n + 3.0 * p.std_n;
        let dash = |y: f64| DashedLineSeries::new(vec![(a, y), (b, y)], 8, 5, BAND.stroke_width(2));
        chart.draw_series(dash(hi3))?;
        chart.draw_series(dash(lo3))?;
        if !p.losses_m.is_empty() {
            chart.draw_series(p.losses_m.iter().map(|&(s, e, _)| {
                PathElement::new(vec![(s, 0.0), (e, 0.0)], LOSS.stroke_width(4))
            }))?;
            chart.draw_series(
                p.losses_m
                    .iter()
                    .map(|&(s, _, _)| TriangleMarker::new((s, 0.0), 6, LOSS.filled())),
            )?;
        }
        let mut keys = vec![
            (Key::Fill(WINDOW), format!("analysis window {wa}–{wb} m")),
            (Key::Line(SUPPORT, 1), "support (mast)".to_string()),
            (Key::Tick(DROPPER), "dropper".to_string()),
            (Key::Line(RAW, 2), "raw".to_string()),
            (
                Key::Line(FILTERED, 2),
                format!("filtered 0–{} Hz", self.cutoff_hz),
            ),
            (Key::Line(BLACK, 2), format!("Fm = {:.1} N", p.mean_n)),
            (
                Key::Dashed(BAND),
                format!("Fm ± 3σ = {lo3:.1} / {hi3:.1} N"),
            ),
            (Key::Line(BLACK, 1), "0 N".to_string()),
        ];
        if !p.losses_m.is_empty() {
            keys.push((Key::Triangle(LOSS), "contact loss (raw F ≤ 0)".to_string()));
        }
        for t in &p.shares {
            keys.push((
                Key::Line(SHARE_COLORS[t.section % SHARE_COLORS.len()], 2),
                format!("section {} contact wire (raw)", t.section + 1),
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

    fn elevation_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        p: &PantographTrace,
        (xlo, xhi): (f64, f64),
    ) -> DrawResult<DB> {
        let ups: Vec<(f64, f64)> = self
            .support_uplift_mm
            .iter()
            .copied()
            .filter(|(x, _)| (xlo..=xhi).contains(x))
            .collect();
        let all = p
            .head_mm
            .iter()
            .chain(&p.wire_mm)
            .chain(ups.iter().map(|u| &u.1))
            .copied();
        let (lo, hi) = all.fold((0.0f64, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        let (ylo, yhi) = padded(lo, hi, 0.08);
        let mut chart = panel(
            area,
            &Panel {
                caption: "pan-head and contact wire under it: elevation from the wire's height at the supports",
                caption_size: 15.0,
                x: (xlo, xhi),
                y: (ylo, yhi),
                x_desc: "position along the track (m)",
                y_desc: "elevation (mm)",
                legend_w: LEGEND_W,
                window: Some(self.window_m),
                verticals: &self.support_x_m,
            },
        )?;
        chart.draw_series(LineSeries::new(decimate(&p.x_m, &p.wire_mm, BUCKETS), WIRE))?;
        chart.draw_series(LineSeries::new(decimate(&p.x_m, &p.head_mm, BUCKETS), HEAD))?;
        chart.draw_series(
            ups.iter()
                .map(|&(x, u)| Circle::new((x, u), 5, DROPPER.filled())),
        )?;
        let keys = [
            (
                Key::Line(WIRE, 2),
                "contact wire under the head".to_string(),
            ),
            (Key::Line(HEAD, 2), "pan-head".to_string()),
            (Key::Dot(DROPPER), "largest uplift at a support".to_string()),
            (Key::Line(SUPPORT, 1), "support (mast)".to_string()),
        ];
        legend(
            area,
            legend_corner(area, LEGEND_W),
            LEGEND_W as i32 - 30,
            &keys,
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shares of every step become one trace per section, each over the steps where its
    /// wire is under the head, in section order whatever order the wires come in; where two
    /// wires share, the traces add up to the force given.
    #[test]
    fn shares_become_one_trace_per_section() {
        let none = WireShare::default();
        let sh = |section: u16, force_n: f64| WireShare { section, force_n };
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let steps = [
            [sh(0, 100.0), none],
            [sh(0, 70.0), sh(1, 30.0)],
            [sh(1, 60.0), sh(0, 40.0)],
            [sh(1, 90.0), none],
            [none, none],
        ];
        let t = ShareTrace::of_steps(&x, &steps);
        assert_eq!(t.len(), 2);
        assert_eq!((t[0].section, t[1].section), (0, 1));
        assert_eq!(t[0].x_m, [0.0, 1.0, 2.0]);
        assert_eq!(t[0].force_n, [100.0, 70.0, 40.0]);
        assert_eq!(t[1].x_m, [1.0, 2.0, 3.0]);
        assert_eq!(t[1].force_n, [30.0, 60.0, 90.0]);
        // a line of one section keeps its figure: no share traces
        let p = ForcePlot {
            pantographs: vec![PantographTrace {
                x_m: x.to_vec(),
                ..Default::default()
            }],
            ..Default::default()
        };
        assert!(
            p.with_shares(false, &[steps.to_vec()]).pantographs[0]
                .shares
                .is_empty()
        );
    }
}
