//! Contact-loss events: the event-log row (short text, level by the analysis window, exact
//! numbers as extra columns) and the markers on the line, the side profile and the force plot.

use std::sync::Arc;

use rerun::{Points2D, Points3D, Scalars, TextLog, TextLogLevel};

use crate::frames::{ContactLossEvent, LinePlace, MAX_PANTOGRAPHS};

use super::logger::{Logger, LossMarker};
use super::scene::*;

/// Where an event is on the line, for its text and columns.
pub(super) struct EventPlace {
    pub(super) in_window: bool,
    /// Span (from 1, 0 outside the spans), nearest dropper (from 1, 0 if none) and the
    /// distance from it.
    pub(super) line: LinePlace,
    /// The overlap the loss began in (from 0) and its stretch of line (m).
    pub(super) overlap: Option<(usize, [f64; 2])>,
}

impl EventPlace {
    pub(super) fn of(scene: &Scene, x: f64, overlap: Option<usize>) -> EventPlace {
        let g = &scene.g;
        EventPlace {
            overlap: overlap.map(|k| {
                let at = scene.overlap_ranges_m().get(k).copied();
                (k, at.unwrap_or([f64::NAN; 2]))
            }),
            in_window: scene.in_window(x),
            line: LinePlace::of(
                &g.support_x_m,
                g.dropper_node.iter().map(|&n| g.node_x_m[n]),
                x,
            ),
        }
    }
}

/// The event-log line: short enough for the default panel width.
/// e.g. `P1 loss 3.2 ms, gap 1.4 mm, at 316.40 m, span 6, D52 +0.30 m, in window`; on a
/// line of several sections, a loss in an overlap ends with `, in overlap 1 (1020–1200 m)`
/// (overlaps numbered from 1 along the line).
pub(super) fn event_text(ev: &ContactLossEvent, at: &EventPlace, max_gap_m: f64) -> String {
    let l = &at.line;
    let span = if l.span > 0 {
        format!(", span {}", l.span)
    } else {
        String::new()
    };
    let dropper = if l.dropper > 0 {
        format!(", D{} {:+.2} m", l.dropper, l.dropper_offset_m)
    } else {
        String::new()
    };
    let overlap = match at.overlap {
        Some((k, [a, b])) if a.is_finite() && b.is_finite() => {
            format!(", in overlap {} ({a:.0}–{b:.0} m)", k + 1)
        }
        Some((k, _)) => format!(", in overlap {}", k + 1),
        None => String::new(),
    };
    format!(
        "{} loss {:.1} ms, gap {:.1} mm, at {:.2} m{span}{dropper}, {}{overlap}",
        pan_label(ev.pantograph),
        ev.duration_s() * 1e3,
        max_gap_m * 1e3,
        ev.start_m,
        if at.in_window {
            "in window"
        } else {
            "outside window"
        }
    )
}

fn arrow_f64(v: f64) -> rerun::external::arrow::array::ArrayRef {
    Arc::new(rerun::external::arrow::array::Float64Array::from(vec![v]))
}

fn arrow_u32(v: u32) -> rerun::external::arrow::array::ArrayRef {
    Arc::new(rerun::external::arrow::array::UInt32Array::from(vec![v]))
}

fn arrow_bool(v: bool) -> rerun::external::arrow::array::ArrayRef {
    Arc::new(rerun::external::arrow::array::BooleanArray::from(vec![v]))
}

impl Logger {
    pub(super) fn contact_loss(&mut self, ev: &ContactLossEvent) {
        let scene = Arc::clone(&self.scene);
        let t = ns(ev.start_s);
        let d = self.distance_at(t).or(Some(mm(ev.start_m)));
        self.set_time(t, d);
        let at = EventPlace::of(&scene, ev.start_m, ev.overlap);
        // the interval seen step by step that this event closes (the last finished one, or
        // the open one if the event came first)
        let i = ev.pantograph.min(MAX_PANTOGRAPHS - 1);
        let seen = [self.loss_done[i], self.loss_open[i]]
            .into_iter()
            .flatten()
            .filter(|l| (l.start_s - ev.start_s).abs() < 0.01)
            .min_by(|a, b| {
                (a.start_s - ev.start_s)
                    .abs()
                    .total_cmp(&(b.start_s - ev.start_s).abs())
            });
        let max_gap_m = seen.map_or(0.0, |l| l.max_gap_m);
        let level = if at.in_window {
            TextLogLevel::WARN
        } else {
            TextLogLevel::INFO
        };
        let l = &at.line;
        let values = rerun::AnyValues::default()
            .with_component_from_data("pantograph", arrow_u32(ev.pantograph as u32 + 1))
            .with_component_from_data("start_s", arrow_f64(ev.start_s))
            .with_component_from_data("end_s", arrow_f64(ev.end_s))
            .with_component_from_data("duration_ms", arrow_f64(ev.duration_s() * 1e3))
            .with_component_from_data("start_m", arrow_f64(ev.start_m))
            .with_component_from_data("end_m", arrow_f64(ev.end_m))
            .with_component_from_data("in_window", arrow_bool(at.in_window))
            .with_component_from_data("span", arrow_u32(l.span as u32))
            .with_component_from_data("dropper", arrow_u32(l.dropper as u32))
            .with_component_from_data("dropper_offset_m", arrow_f64(l.dropper_offset_m))
            .with_component_from_data("max_gap_mm", arrow_f64(max_gap_m * 1e3));
        // only on a loss in an overlap: the overlap (from 1) and its stretch of line
        let values = match at.overlap {
            Some((k, [a, b])) => values
                .with_component_from_data("overlap", arrow_u32(k as u32 + 1))
                .with_component_from_data("overlap_start_m", arrow_f64(a))
                .with_component_from_data("overlap_end_m", arrow_f64(b)),
            None => values,
        };
        self.log(
            "events/contact_loss",
            &[
                &TextLog::new(event_text(ev, &at, max_gap_m)).with_level(level)
                    as &dyn rerun::AsComponents,
                &values,
            ],
            "contact-loss event",
        );

        // On the force plot: a marker at 0 N at the start of the loss.
        let p = pan_path(ev.pantograph);
        self.log(
            format!("plots/contact_force/{p}/losses"),
            &Scalars::single(0.0),
            "contact-loss marker on the force plot",
        );

        // Marker on the deformed contact wire where the loss started.
        let w = seen
            .map(|l| l.wire_displacement_m)
            .or_else(|| {
                // no matching interval seen: the last wire displacement under this pantograph
                self.last_step
                    .filter(|f| ev.pantograph < f.pantograph_count)
                    .and_then(|f| f.pantographs.get(ev.pantograph).copied())
                    .map(|p| p.wire_displacement_m)
            })
            .unwrap_or(0.0);
        let z = scene.zc(ev.start_m) + scene.k * w;
        let zp = scene.zc(ev.start_m) + PROFILE_DISP_SCALE * w;
        self.markers.push(LossMarker {
            start_s: ev.start_s,
            duration_s: ev.duration_s(),
            span: l.span,
            world: [ev.start_m as f32, 0.0, z as f32],
            profile: profile_xy(ev.start_m, zp),
            label: format!(
                "{} {:.1} ms @ {:.1} m",
                pan_label(ev.pantograph),
                ev.duration_s() * 1e3,
                ev.start_m
            ),
        });
        self.log_markers(ev.start_s);
        self.demo_alert(ev, max_gap_m);
    }

    /// The loss markers so far on the line and the side profile: every loss a red point,
    /// its label shown on hover; the longest loss of each span labelled (one label per
    /// span, so neighbours do not pile up).
    fn log_markers(&mut self, now_s: f64) {
        let shown: Vec<&LossMarker> = self.markers.iter().filter(|m| m.start_s <= now_s).collect();
        let worst: Vec<&LossMarker> = shown
            .iter()
            .filter(|m| {
                !shown.iter().any(|o| {
                    o.span == m.span
                        && (o.duration_s > m.duration_s
                            || (o.duration_s == m.duration_s && o.start_s < m.start_s))
                })
            })
            .copied()
            .collect();
        let world = |l: &[&LossMarker], labelled: bool| {
            Points3D::update_fields()
                .with_positions(l.iter().map(|m| m.world))
                .with_labels(l.iter().map(|m| m.label.clone()))
                .with_show_labels(labelled)
        };
        let profile = |l: &[&LossMarker], labelled: bool| {
            Points2D::update_fields()
                .with_positions(l.iter().map(|m| m.profile))
                .with_labels(l.iter().map(|m| m.label.clone()))
                .with_show_labels(labelled)
        };
        let logs = [
            (
                "events/contact_loss",
                world(&shown, false),
                profile(&shown, false),
            ),
            (
                "events/worst_per_span",
                world(&worst, true),
                profile(&worst, true),
            ),
        ];
        for (prefix, w, p) in logs {
            self.log(format!("world/{prefix}"), &w, "contact-loss markers");
            self.log(
                format!("profile/{prefix}"),
                &p,
                "profile contact-loss markers",
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::tests::geometry;

    /// Span, dropper and window come from the geometry: supports at 0, 20, 40, 60 m, droppers
    /// at nodes 10, 20, 30, ... (x = 5, 10, 15, 25, ... m), window [20, 40] m.
    #[test]
    fn event_place_and_text() {
        let s = Scene::new(geometry(), 20.0).unwrap();
        let ev = ContactLossEvent {
            pantograph: 1,
            start_s: 0.5,
            end_s: 0.5032,
            start_m: 24.0,
            end_m: 24.3,
            overlap: None,
        };
        let at = EventPlace::of(&s, ev.start_m, None);
        assert!(at.in_window);
        assert_eq!(at.line.span, 2);
        assert_eq!(at.line.dropper, 4); // x = 25 m
        assert!((at.line.dropper_offset_m + 1.0).abs() < 1e-12);
        let text = event_text(&ev, &at, 1.44e-3);
        assert_eq!(
            text,
            "P2 loss 3.2 ms, gap 1.4 mm, at 24.00 m, span 2, D4 -1.00 m, in window"
        );
        assert!(text.len() < 75, "{text}");
        let out = EventPlace::of(&s, 12.0, None);
        assert!(!out.in_window);
        assert_eq!(out.line.span, 1);
        assert_eq!(EventPlace::of(&s, 61.0, None).line.span, 0);
    }
}
