//! End of the run: the filtered force, the EN reference lines over the analysis window, the
//! force against position (2-D, x in metres), the dropper-force map, the stress per span and
//! the report.

use rerun::{BarChart, Color, LineStrips2D, Points2D, Radius, Tensor, TextDocument, TextLog};

use crate::frames::{FinishedRun, MAX_PANTOGRAPHS};
use crate::report::Summary;

use super::logger::{Logger, send_scalar_columns};
use super::scene::*;

/// Force against position (2-D view `force_x`): x' = x × [`PROFILE_X_SCALE`] (the side
/// profile's x), y' = −F × this (per N; y points down in 2-D views).
pub const FORCE_X_SCALE_PER_N: f64 = 0.1;

fn fxy(x_m: f64, f_n: f64) -> [f32; 2] {
    [
        (x_m * PROFILE_X_SCALE) as f32,
        (-f_n * FORCE_X_SCALE_PER_N) as f32,
    ]
}

impl Logger {
    pub(super) fn finished(&mut self, f: &FinishedRun) {
        self.flush_columns();
        let np = f.filtered_force_n.len().min(MAX_PANTOGRAPHS);
        for (i, series) in f.filtered_force_n.iter().take(np).enumerate() {
            let rows = series.len().min(f.time_s.len());
            let times: Vec<i64> = f.time_s[..rows].iter().map(|&t| ns(t)).collect();
            let dists: Vec<i64> = times
                .iter()
                .map(|&t| self.distance_at(t).unwrap_or(0))
                .collect();
            let r = send_scalar_columns(
                &self.rec,
                &format!("plots/contact_force/{}/filtered_n", pan_path(i)),
                &times,
                &dists,
                series[..rows].to_vec(),
            );
            self.check(r, "filtered force");
        }
        if let Some(s) = &f.summary {
            self.reference_lines(s);
            self.stress_bars(s);
        }
        self.force_against_position(f);
        self.dropper_map();
        if let Some(env) = &f.envelope {
            self.uplift_envelope(env);
        }
        if self.demo && f.stopped_early.is_none() {
            self.demo_layout(f);
        }
        let r = self.rec.log_static(
            "report",
            &TextDocument::from_markdown(format!("```text\n{}\n```\n", f.report_text)),
        );
        self.check(r, "report");
        if let Some(reason) = &f.stopped_early {
            if let Some(t) = self.outcome.last_time_ns {
                self.set_time(t, self.outcome.last_distance_mm);
            }
            let r = self.rec.log(
                "events/run",
                &TextLog::new(format!("run stopped early: {reason}"))
                    .with_level(rerun::TextLogLevel::ERROR),
            );
            self.check(r, "stopped-early message");
        }
    }

    /// The demo's loop (simulated time, ns): around the worst (longest) contact loss in the
    /// analysis window, else pantograph 1's time in the window, else the whole run.
    pub(super) fn demo_loop(&self, f: &FinishedRun) -> (i64, i64) {
        let end = f.time_s.last().copied().unwrap_or(0.0);
        let worst = f
            .summary
            .iter()
            .flat_map(|s| s.pantographs.iter())
            .flat_map(|p| p.contact_loss_events.iter())
            .filter(|e| e.in_window)
            .max_by(|a, b| a.duration_s.total_cmp(&b.duration_s));
        let (a, b) = match (worst, self.window_s[0]) {
            (Some(e), _) => (
                (e.start_s - super::blueprint::DEMO_BEFORE_S).max(0.0),
                (e.end_s + super::blueprint::DEMO_AFTER_S).min(end),
            ),
            (None, Some([w0, w1])) => (w0, w1),
            (None, None) => (0.0, end),
        };
        (ns(a), ns(b.max(a)))
    }

    fn demo_layout(&mut self, f: &FinishedRun) {
        let range = self.demo_loop(f);
        let bp =
            super::blueprint::demo_blueprint(self.scene.k, self.scene.pantograph_count(), range);
        let r = bp.send(
            &self.rec,
            rerun::blueprint::BlueprintActivation {
                make_active: true,
                make_default: true,
            },
        );
        self.check(r, "demo layout");
    }

    /// A horizontal line on the force plot from t0 to t1 (two samples).
    fn hline(&mut self, path: &str, t0: f64, t1: f64, value: f64) {
        let times = [ns(t0), ns(t1)];
        let dists = [
            self.distance_at(times[0]).unwrap_or(0),
            self.distance_at(times[1]).unwrap_or(0),
        ];
        let r = send_scalar_columns(&self.rec, path, &times, &dists, vec![value; 2]);
        self.check(r, "reference line");
    }

    /// Fm, Fm ± 3σ over the analysis window (where they were computed), 0 N over the run.
    fn reference_lines(&mut self, s: &Summary) {
        if let (Some(&(t0, _)), Some(&(t1, _))) = (self.history.first(), self.history.last()) {
            self.hline(
                "plots/contact_force/zero_n",
                t0 as f64 * 1e-9,
                t1 as f64 * 1e-9,
                0.0,
            );
        }
        for (i, p) in s.pantographs.iter().enumerate().take(MAX_PANTOGRAPHS) {
            let Some([w0, w1]) = self.window_s[i] else {
                continue;
            };
            let f = &p.contact_force;
            let base = format!("plots/contact_force/{}", pan_path(i));
            for (name, v) in [
                ("fm_n", f.mean_n),
                ("fm_plus_3s_n", f.stat_max_n),
                ("fm_minus_3s_n", f.stat_min_n),
            ] {
                if v.is_finite() {
                    self.hline(&format!("{base}/{name}"), w0, w1, v);
                }
            }
        }
    }

    fn stress_bars(&mut self, s: &Summary) {
        let m = &s.catenary.stress_max_mpa;
        for (path, values, color) in [
            (
                "plots/stress/contact_wire_max_mpa",
                &m.contact_wire,
                COLOR_CONTACT,
            ),
            (
                "plots/stress/messenger_max_mpa",
                &m.messenger,
                COLOR_MESSENGER,
            ),
        ] {
            let r = self
                .rec
                .log_static(path, &BarChart::new(values.clone()).with_color(color));
            self.check(r, "stress per span");
        }
    }

    /// Dropper force map: a tensor of droppers × snapshots (N; slack = 0).
    fn dropper_map(&mut self) {
        let rows = std::mem::take(&mut self.dropper_rows);
        let nd = self.scene.g.dropper_node.len();
        if rows.is_empty() || nd == 0 {
            return;
        }
        let ns_ = rows.len();
        let mut data = Vec::with_capacity(nd * ns_);
        for j in 0..nd {
            data.extend(rows.iter().map(|r| r.get(j).copied().unwrap_or(0.0)));
        }
        let tensor = rerun::datatypes::TensorData::new(
            vec![nd as u64, ns_ as u64],
            rerun::datatypes::TensorBuffer::F64(data.into()),
        )
        .with_dim_names(["dropper", "snapshot"]);
        let r = self
            .rec
            .log_static("droppers/force_map_n", &Tensor::new(tensor));
        self.check(r, "dropper-force map");
    }

    /// Force against position in a 2-D view, with supports, droppers, the window and the
    /// EN reference lines; static (the whole run at once).
    fn force_against_position(&mut self, f: &FinishedRun) {
        let scene = std::sync::Arc::clone(&self.scene);
        let g = &scene.g;
        let (x0, x1) = (g.node_x_m[0], g.node_x_m[g.node_x_m.len() - 1]);
        // Grid: 0, 100, 200, ... N and the supports (M1, ...), the droppers as ticks.
        let top = f
            .filtered_force_n
            .iter()
            .flatten()
            .copied()
            .fold(200.0f64, f64::max);
        let levels: Vec<f64> = (0..=((top / 100.0).ceil() as usize))
            .map(|k| k as f64 * 100.0)
            .collect();
        let grid_color = Color::from_unmultiplied_rgba(150, 150, 150, 90);
        let r = self.rec.log_static(
            "force_x/grid/force",
            &LineStrips2D::new(levels.iter().map(|&v| [fxy(x0, v), fxy(x1, v)]))
                .with_colors([grid_color])
                .with_radii([Radius::new_ui_points(0.5)])
                .with_labels(levels.iter().map(|v| format!("{v:.0} N"))),
        );
        self.check(r, "force grid");
        let fmax = levels.last().copied().unwrap_or(200.0);
        let r = self.rec.log_static(
            "force_x/grid/supports",
            &LineStrips2D::new(g.support_x_m.iter().map(|&x| [fxy(x, 0.0), fxy(x, fmax)]))
                .with_colors([Color::from_rgb(140, 140, 150)])
                .with_radii([Radius::new_ui_points(0.75)]),
        );
        self.check(r, "force supports");
        let r = self.rec.log_static(
            "force_x/grid/support_labels",
            &Points2D::new(g.support_x_m.iter().map(|&x| fxy(x, fmax + 15.0)))
                .with_radii([Radius::new_ui_points(0.1)])
                .with_labels(
                    g.support_x_m
                        .iter()
                        .enumerate()
                        .map(|(j, _)| format!("M{}", j + 1)),
                ),
        );
        self.check(r, "force support labels");
        let r = self.rec.log_static(
            "force_x/grid/droppers",
            &LineStrips2D::new(g.dropper_node.iter().map(|&n| {
                let x = g.node_x_m[n];
                [fxy(x, 0.0), fxy(x, -8.0)]
            }))
            .with_colors([COLOR_DROPPER])
            .with_radii([Radius::new_ui_points(0.5)]),
        );
        self.check(r, "force droppers");
        let [a, b] = g.analysis_window_m;
        let r = self.rec.log_static(
            "force_x/analysis_window",
            &LineStrips2D::new([[fxy(a, -20.0), fxy(b, -20.0)]])
                .with_colors([COLOR_WINDOW])
                .with_radii([Radius::new_ui_points(3.0)])
                .with_labels([format!("analysis window {a:.0}–{b:.0} m")]),
        );
        self.check(r, "force window");
        // Per pantograph: the filtered force along its own position, and the references.
        for (i, series) in f.filtered_force_n.iter().take(MAX_PANTOGRAPHS).enumerate() {
            let Some(xs) = self.pan_x.get(i) else {
                continue;
            };
            let n = xs.len().min(series.len());
            if n < 2 {
                continue;
            }
            let p = pan_path(i);
            let strip: Vec<[f32; 2]> = (0..n).map(|k| fxy(xs[k], series[k])).collect();
            let r = self.rec.log_static(
                format!("force_x/{p}/filtered_n"),
                &LineStrips2D::new([strip])
                    .with_colors([FILTERED_COLORS[i % MAX_PANTOGRAPHS]])
                    .with_radii([Radius::new_ui_points(1.0)])
                    .with_labels([format!("{} filtered", pan_label(i))])
                    .with_show_labels(false),
            );
            self.check(r, "force against position");
            if let Some(s) = &f.summary
                && let Some(ps) = s.pantographs.get(i)
            {
                let c = &ps.contact_force;
                let lines: Vec<(f64, String)> = [
                    (c.mean_n, format!("{} Fm {:.0} N", pan_label(i), c.mean_n)),
                    (c.stat_max_n, format!("Fm+3σ {:.0} N", c.stat_max_n)),
                    (c.stat_min_n, format!("Fm−3σ {:.0} N", c.stat_min_n)),
                ]
                .into_iter()
                .filter(|(v, _)| v.is_finite())
                .collect();
                let r = self.rec.log_static(
                    format!("force_x/{p}/reference"),
                    &LineStrips2D::new(lines.iter().map(|(v, _)| [fxy(a, *v), fxy(b, *v)]))
                        .with_colors([COLOR_REFERENCE])
                        .with_radii([Radius::new_ui_points(1.0)])
                        .with_labels(lines.iter().map(|(_, l)| l.clone())),
                );
                self.check(r, "force references");
                let (pos, labels): (Vec<[f32; 2]>, Vec<String>) = ps
                    .contact_loss_events
                    .iter()
                    .map(|e| (fxy(e.start_m, 0.0), format!("{:.1} ms", e.duration_s * 1e3)))
                    .unzip();
                let r = self.rec.log_static(
                    format!("force_x/{p}/losses"),
                    &Points2D::new(pos)
                        .with_colors([COLOR_LOSS])
                        .with_radii([Radius::new_ui_points(5.0)])
                        .with_labels(labels),
                );
                self.check(r, "force losses");
            }
        }
    }
}
