//! End of the run: the filtered force, the EN reference lines over the analysis window, the
//! force against position (2-D, x in metres), the dropper-force map, the stress per span and
//! the report.

use rerun::{BarChart, Color, LineStrips2D, Points2D, Radius, Tensor, TextDocument, TextLog};

use crate::frames::{FinishedRun, MAX_PANTOGRAPHS};
use crate::report::Summary;

use super::blueprint;
use super::columns::send_scalar_columns;
use super::logger::Logger;
use super::scene::*;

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
        self.end_layouts(f);
        self.log_static(
            "report",
            &TextDocument::from_markdown(format!("```text\n{}\n```\n", f.report_text)),
            "report",
        );
        if let Some(reason) = &f.stopped_early {
            if let Some(t) = self.outcome.last_time_ns {
                self.set_time(t, self.outcome.last_distance_mm);
            }
            self.log(
                "events/run",
                &TextLog::new(format!("run stopped early: {reason}"))
                    .with_level(rerun::TextLogLevel::ERROR),
                "stopped-early message",
            );
        }
    }

    /// The recording's description completed with the run's end, the demo's caption, and
    /// the layouts: the engineering one refined (its ranges from the run), and with `--demo`
    /// the demo layout, active.
    fn end_layouts(&mut self, f: &FinishedRun) {
        let Some(state) = self.layout.as_mut() else {
            return;
        };
        let force_max_n = f
            .filtered_force_n
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        state.info.run = Some(super::info::RunEnd {
            end_s: f.time_s.last().copied().unwrap_or(0.0),
            force_max_n,
            window_s: self.window_s[0],
        });
        let (info, salt, live) = (state.info.clone(), state.salt, state.live);
        self.log_static(
            super::info::INFO_PATH,
            &super::info::values(&info),
            "the recording's description",
        );
        let losses: Vec<super::rrd_file::LossRow> = f
            .summary
            .iter()
            .flat_map(|s| s.pantographs.iter().enumerate())
            .flat_map(|(i, p)| p.contact_loss_events.iter().map(move |e| (i, e.clone())))
            .collect();
        let demo = blueprint::focus(
            &info,
            &losses,
            blueprint::DEMO_BEFORE_S,
            blueprint::DEMO_AFTER_S,
        );
        self.log_static(
            "demo/caption",
            &TextDocument::from_markdown(blueprint::demo_caption(
                &info,
                demo.loss.as_ref().map(|(_, e)| e),
            )),
            "demo caption",
        );
        let sent =
            blueprint::line_layout_paused(&info, salt.wrapping_add(1)).send(&self.rec, live, true);
        if let Err(e) = sent {
            eprintln!("pantocat: recording: {e}");
            self.outcome.log_errors += 1;
        }
        if self.demo && f.stopped_early.is_none() {
            let sent = blueprint::demo_layout(&info, salt, &demo).send(&self.rec, true, true);
            if let Err(e) = sent {
                eprintln!("pantocat: recording: {e}");
                self.outcome.log_errors += 1;
            }
        }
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

    /// Maximum stress per span, one bar per span and wire at x = the span's number (the
    /// contact wire just left of it, the messenger just right; on a stitched line the
    /// stitch wire in the middle, no bar in a span no stitch wire reaches).
    fn stress_bars(&mut self, s: &Summary) {
        let m = &s.catenary.stress_max_mpa;
        let stitch: Vec<f64> = m.stitch_wire.iter().map(|v| v.unwrap_or(0.0)).collect();
        let (width, side) = if stitch.is_empty() {
            (0.38f32, 0.2)
        } else {
            (0.26, 0.27)
        };
        for (path, values, color, dx) in [
            (
                "plots/stress/contact_wire_max_mpa",
                &m.contact_wire,
                COLOR_CONTACT,
                -side,
            ),
            (
                "plots/stress/messenger_max_mpa",
                &m.messenger,
                COLOR_MESSENGER,
                side,
            ),
            (
                "plots/stress/stitch_wire_max_mpa",
                &stitch,
                COLOR_STITCH,
                0.0,
            ),
        ] {
            if values.is_empty() {
                continue;
            }
            let spans: Vec<f64> = (1..=values.len()).map(|j| j as f64 + dx).collect();
            self.log_static(
                path,
                &BarChart::new(values.clone())
                    .with_abscissa(spans)
                    .with_widths([width])
                    .with_color(color),
                "stress per span",
            );
        }
    }

    /// Dropper force map: an image of droppers (rows, D1 at the top) × snapshots (columns),
    /// each cell the force on the viridis scale from 0 N to the largest, slack droppers red;
    /// with its colour bar, the slack swatch and the axes' labels (2-D view `droppers`).
    /// The exact numbers, slack = 0, stay in the tensor `droppers/force_map_n`.
    fn dropper_map(&mut self) {
        let rows = std::mem::take(&mut self.dropper_rows);
        let times = std::mem::take(&mut self.dropper_times);
        let slack_rows = std::mem::take(&mut self.dropper_slack);
        let nd = self.scene.g.dropper_node.len();
        if rows.is_empty() || nd == 0 {
            return;
        }
        let ns_ = rows.len();
        let top = rows
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
            .fold(1.0f64, f64::max);
        let mut data = Vec::with_capacity(nd * ns_);
        let mut rgb = Vec::with_capacity(nd * ns_ * 3);
        for j in 0..nd {
            for (k, r) in rows.iter().enumerate() {
                let v = r.get(j).copied().unwrap_or(0.0);
                data.push(v);
                let slack = slack_rows
                    .get(k)
                    .and_then(|s| s.get(j))
                    .copied()
                    .unwrap_or(false);
                let c = if slack {
                    let [r, g, b, _] = COLOR_SLACK.to_array();
                    [r, g, b]
                } else {
                    let c = crate::plot::droppers::viridis((v / top).clamp(0.0, 1.0));
                    [c.0, c.1, c.2]
                };
                rgb.extend_from_slice(&c);
            }
        }
        let tensor = rerun::datatypes::TensorData::new(
            vec![nd as u64, ns_ as u64],
            rerun::datatypes::TensorBuffer::F64(data.into()),
        )
        .with_dim_names(["dropper", "snapshot"]);
        self.log_static(
            "droppers/force_map_n",
            &Tensor::new(tensor),
            "dropper-force map",
        );
        let (w, h) = (ns_ as f32, nd as f32);
        self.log_static(
            "droppers/map",
            &rerun::Image::from_rgb24(rgb, [ns_ as u32, nd as u32]),
            "dropper-force map image",
        );
        // colour bar right of the map: 0 N at the bottom, the largest force at the top
        let (bx, bw, levels) = (w * 1.04 + 2.0, (w * 0.03).max(2.0), 32);
        let step = h / levels as f32;
        self.log_static(
            "droppers/colour_bar",
            &rerun::Boxes2D::from_mins_and_sizes(
                (0..levels).map(|l| [bx, h - (l + 1) as f32 * step]),
                std::iter::repeat_n([bw, step], levels),
            )
            .with_colors((0..levels).map(|l| {
                let c = crate::plot::droppers::viridis((l as f64 + 0.5) / levels as f64);
                Color::from_rgb(c.0, c.1, c.2)
            })),
            "colour bar",
        );
        let ticks = [0.0, 0.5 * top, top];
        self.log_static(
            "droppers/colour_bar/labels",
            &Points2D::new(
                ticks
                    .iter()
                    .map(|&v| [bx + bw + 1.0, h - (v / top) as f32 * h])
                    .chain([[bx + bw + 1.0, -0.06 * h]]),
            )
            .with_radii([Radius::new_ui_points(0.1)])
            .with_labels(
                ticks
                    .iter()
                    .map(|v| format!("{v:.0} N"))
                    .chain(["red: slack".to_owned()]),
            )
            .with_show_labels(true),
            "colour bar labels",
        );
        self.log_static(
            "droppers/colour_bar/slack",
            &rerun::Boxes2D::from_mins_and_sizes([[bx, -0.09 * h]], [[bw, 0.05 * h]])
                .with_colors([COLOR_SLACK]),
            "slack swatch",
        );
        // axes: D1 at the top, the last dropper at the bottom; the time under the columns
        let t = |k: usize| times.get(k).copied().unwrap_or(0) as f64 * 1e-9;
        self.log_static(
            "droppers/axes",
            &Points2D::new([
                [-1.0, 0.5],
                [-1.0, h - 0.5],
                [0.0, h + 0.04 * h],
                [w, h + 0.04 * h],
            ])
            .with_radii([Radius::new_ui_points(0.1)])
            .with_labels([
                "D1".to_owned(),
                format!("D{nd}"),
                format!("{:.2} s", t(0)),
                format!("{:.2} s", t(ns_ - 1)),
            ])
            .with_show_labels(true),
            "dropper map axes",
        );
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
        self.log_static(
            "force_x/grid/force",
            &LineStrips2D::new(levels.iter().map(|&v| [fxy(x0, v), fxy(x1, v)]))
                .with_colors([grid_color])
                .with_radii([Radius::new_ui_points(0.5)]),
            "force grid",
        );
        // the grid's values at the left of the view (see blueprint.rs), not in its middle
        // where the reference lines' labels are
        let [a, b] = g.analysis_window_m;
        let span = scene
            .g
            .support_x_m
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(0.0, f64::max);
        let left = (a - span).max(x0);
        self.log_static(
            "force_x/grid/force_labels",
            &Points2D::new(levels.iter().map(|&v| {
                let [x, y] = fxy(left, v);
                [x - 1.5, y]
            }))
            .with_radii([Radius::new_ui_points(0.1)])
            .with_labels(levels.iter().map(|v| format!("{v:.0} N")))
            .with_show_labels(true),
            "force grid labels",
        );
        let fmax = levels.last().copied().unwrap_or(200.0);
        self.log_static(
            "force_x/grid/supports",
            &LineStrips2D::new(g.support_x_m.iter().map(|&x| [fxy(x, 0.0), fxy(x, fmax)]))
                .with_colors([Color::from_rgb(140, 140, 150)])
                .with_radii([Radius::new_ui_points(0.75)]),
            "force supports",
        );
        self.log_static(
            "force_x/grid/support_labels",
            &Points2D::new(g.support_x_m.iter().map(|&x| fxy(x, fmax + 15.0)))
                .with_radii([Radius::new_ui_points(0.1)])
                .with_labels(
                    g.support_x_m
                        .iter()
                        .enumerate()
                        .map(|(j, _)| format!("M{}", j + 1)),
                ),
            "force support labels",
        );
        self.log_static(
            "force_x/grid/droppers",
            &LineStrips2D::new(g.dropper_node.iter().map(|&n| {
                let x = g.node_x_m[n];
                [fxy(x, 0.0), fxy(x, -8.0)]
            }))
            .with_colors([COLOR_DROPPER])
            .with_radii([Radius::new_ui_points(0.5)]),
            "force droppers",
        );
        self.log_static(
            "force_x/analysis_window",
            &LineStrips2D::new([[fxy(a, -20.0), fxy(b, -20.0)]])
                .with_colors([COLOR_WINDOW])
                .with_radii([Radius::new_ui_points(3.0)])
                .with_labels([format!("analysis window {a:.0}–{b:.0} m")]),
            "force window",
        );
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
            self.log_static(
                format!("force_x/{p}/filtered_n"),
                &LineStrips2D::new([strip])
                    .with_colors([FILTERED_COLORS[i % MAX_PANTOGRAPHS]])
                    .with_radii([Radius::new_ui_points(1.0)])
                    .with_labels([format!("{} filtered", pan_label(i))])
                    .with_show_labels(false),
                "force against position",
            );
            if let Some(s) = &f.summary
                && let Some(ps) = s.pantographs.get(i)
            {
                let c = &ps.contact_force;
                let lines: Vec<(f64, String)> = [
                    (c.mean_n, format!("{} Fm {:.0} N", pan_label(i), c.mean_n)),
                    (c.stat_max_n, format!("Fm + 3σ {:.0} N", c.stat_max_n)),
                    (c.stat_min_n, format!("Fm − 3σ {:.0} N", c.stat_min_n)),
                ]
                .into_iter()
                .filter(|(v, _)| v.is_finite())
                .collect();
                self.log_static(
                    format!("force_x/{p}/reference"),
                    &LineStrips2D::new(lines.iter().map(|(v, _)| [fxy(a, *v), fxy(b, *v)]))
                        .with_colors([COLOR_REFERENCE])
                        .with_radii([Radius::new_ui_points(1.0)]),
                    "force references",
                );
                // their labels just right of the window's end, one under the other
                self.log_static(
                    format!("force_x/{p}/reference_labels"),
                    &Points2D::new(lines.iter().map(|(v, _)| {
                        let [x, y] = fxy(b, *v);
                        [x + 2.8 + 5.5 * i as f32, y]
                    }))
                    .with_radii([Radius::new_ui_points(0.1)])
                    .with_labels(lines.iter().map(|(_, l)| l.clone()))
                    .with_show_labels(true),
                    "force reference labels",
                );
                // every loss a red dot (its duration on hover); the longest of each span
                // labelled, so that neighbours do not write over each other
                let events = &ps.contact_loss_events;
                let worst: Vec<&crate::report::EventSummary> = events
                    .iter()
                    .filter(|e| {
                        !events.iter().any(|o| {
                            o.span == e.span
                                && (o.duration_s > e.duration_s
                                    || (o.duration_s == e.duration_s && o.start_s < e.start_s))
                        })
                    })
                    .collect();
                let label =
                    |e: &crate::report::EventSummary| format!("{:.1} ms", e.duration_s * 1e3);
                self.log_static(
                    format!("force_x/{p}/losses"),
                    &Points2D::new(events.iter().map(|e| fxy(e.start_m, 0.0)))
                        .with_colors([COLOR_LOSS])
                        .with_radii([Radius::new_ui_points(5.0)])
                        .with_labels(events.iter().map(label))
                        .with_show_labels(false),
                    "force losses",
                );
                self.log_static(
                    format!("force_x/{p}/worst_per_span"),
                    &Points2D::new(worst.iter().map(|e| fxy(e.start_m, 0.0)))
                        .with_colors([COLOR_LOSS])
                        .with_radii([Radius::new_ui_points(5.0)])
                        .with_labels(worst.iter().map(|e| label(e)))
                        .with_show_labels(true),
                    "force losses",
                );
            }
        }
    }
}
