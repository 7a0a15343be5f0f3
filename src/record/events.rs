//! Contact-loss events: the event-log row (short text, level by the analysis window, exact
//! numbers as extra columns) and the markers on the line, the side profile and the force plot.

use std::sync::Arc;

use rerun::{Points2D, Points3D, Scalars, TextLog, TextLogLevel};

use crate::frames::{ContactLossEvent, MAX_PANTOGRAPHS};

use super::logger::Logger;
use super::scene::*;

/// Where an event is on the line, for its text and columns.
pub(super) struct EventPlace {
    pub(super) in_window: bool,
    /// Span number (1-based), 0 outside the spans.
    pub(super) span: usize,
    /// Nearest dropper number (1-based), 0 if the line has none; and x − x_dropper (m).
    pub(super) dropper: usize,
    pub(super) dropper_offset_m: f64,
}

impl EventPlace {
    pub(super) fn of(scene: &Scene, x: f64) -> EventPlace {
        let (dropper, dropper_offset_m) = scene
            .nearest_dropper(x)
            .map_or((0, 0.0), |(j, dx)| (j + 1, dx));
        EventPlace {
            in_window: scene.in_window(x),
            span: scene.span_of(x).unwrap_or(0),
            dropper,
            dropper_offset_m,
        }
    }
}

/// The event-log line: short enough for the default panel width.
/// e.g. `P1 loss 3.2 ms at 316.40 m, span 6, D52 +0.30 m, in window`.
pub(super) fn event_text(ev: &ContactLossEvent, at: &EventPlace) -> String {
    let span = if at.span > 0 {
        format!(", span {}", at.span)
    } else {
        String::new()
    };
    let dropper = if at.dropper > 0 {
        format!(", D{} {:+.2} m", at.dropper, at.dropper_offset_m)
    } else {
        String::new()
    };
    format!(
        "{} loss {:.1} ms at {:.2} m{span}{dropper}, {}",
        pan_label(ev.pantograph),
        ev.duration_s() * 1e3,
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
        let at = EventPlace::of(&scene, ev.start_m);
        let level = if at.in_window {
            TextLogLevel::WARN
        } else {
            TextLogLevel::INFO
        };
        let values = rerun::AnyValues::default()
            .with_component_from_data("pantograph", arrow_u32(ev.pantograph as u32 + 1))
            .with_component_from_data("start_s", arrow_f64(ev.start_s))
            .with_component_from_data("end_s", arrow_f64(ev.end_s))
            .with_component_from_data("duration_ms", arrow_f64(ev.duration_s() * 1e3))
            .with_component_from_data("start_m", arrow_f64(ev.start_m))
            .with_component_from_data("end_m", arrow_f64(ev.end_m))
            .with_component_from_data("in_window", arrow_bool(at.in_window))
            .with_component_from_data("span", arrow_u32(at.span as u32))
            .with_component_from_data("dropper", arrow_u32(at.dropper as u32))
            .with_component_from_data("dropper_offset_m", arrow_f64(at.dropper_offset_m));
        let r = self.rec.log(
            "events/contact_loss",
            &[
                &TextLog::new(event_text(ev, &at)).with_level(level) as &dyn rerun::AsComponents,
                &values,
            ],
        );
        self.check(r, "contact-loss event");

        // On the force plot: a marker at 0 N at the start of the loss.
        let p = pan_path(ev.pantograph);
        let r = self.rec.log(
            format!("plots/contact_force/{p}/losses"),
            &Scalars::single(0.0),
        );
        self.check(r, "contact-loss marker on the force plot");

        // Marker on the deformed contact wire where the loss started.
        let i = ev.pantograph.min(MAX_PANTOGRAPHS - 1);
        let w = [self.loss_done[i], self.loss_start[i]]
            .into_iter()
            .flatten()
            .filter(|&(t0, _)| (t0 - ev.start_s).abs() < 0.01)
            .min_by(|a, b| {
                (a.0 - ev.start_s)
                    .abs()
                    .total_cmp(&(b.0 - ev.start_s).abs())
            })
            .map(|(_, w)| w)
            .or_else(|| {
                // no matching interval seen: the last wire displacement under this pantograph
                self.last_step
                    .filter(|f| ev.pantograph < f.pantograph_count)
                    .and_then(|f| f.pantographs.get(ev.pantograph).copied())
                    .map(|p| p.wire_displacement_m)
            })
            .unwrap_or(0.0);
        let z = scene.zc(ev.start_m) + scene.k * w;
        let pos = [ev.start_m as f32, 0.0, z as f32];
        let label = format!(
            "{} {:.1} ms @ {:.1} m",
            pan_label(ev.pantograph),
            ev.duration_s() * 1e3,
            ev.start_m
        );
        self.markers.push((ev.start_s, pos, label.clone()));
        let zp = scene.zc(ev.start_m) + PROFILE_DISP_SCALE * w;
        self.profile_markers
            .push((ev.start_s, profile_xy(ev.start_m, zp), label));
        let (pos, labels): (Vec<[f32; 3]>, Vec<String>) = self
            .markers
            .iter()
            .filter(|m| m.0 <= ev.start_s)
            .map(|m| (m.1, m.2.clone()))
            .unzip();
        let r = self.rec.log(
            "world/events/contact_loss",
            &Points3D::update_fields()
                .with_positions(pos)
                .with_labels(labels),
        );
        self.check(r, "contact-loss marker");
        let (pos, labels): (Vec<[f32; 2]>, Vec<String>) = self
            .profile_markers
            .iter()
            .filter(|m| m.0 <= ev.start_s)
            .map(|m| (m.1, m.2.clone()))
            .unzip();
        let r = self.rec.log(
            "profile/events/contact_loss",
            &Points2D::update_fields()
                .with_positions(pos)
                .with_labels(labels),
        );
        self.check(r, "profile contact-loss marker");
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
        };
        let at = EventPlace::of(&s, ev.start_m);
        assert!(at.in_window);
        assert_eq!(at.span, 2);
        assert_eq!(at.dropper, 4); // x = 25 m
        assert!((at.dropper_offset_m + 1.0).abs() < 1e-12);
        let text = event_text(&ev, &at);
        assert_eq!(
            text,
            "P2 loss 3.2 ms at 24.00 m, span 2, D4 -1.00 m, in window"
        );
        assert!(text.len() < 70, "{text}");
        let out = EventPlace::of(&s, 12.0);
        assert!(!out.in_window);
        assert_eq!(out.span, 1);
        assert_eq!(EventPlace::of(&s, 61.0).span, 0);
    }
}
