//! The uplift envelope along the line (2-D view `uplift_envelope`), logged when the run ends:
//! the largest and smallest displacement from the static shape over the run at every node,
//! contact wire and messenger, from the simulation monitor (every step, not the snapshots).
//! x' = x × [`PROFILE_X_SCALE`] as in the side profile and the force against position,
//! y' = −uplift (mm) × [`UPLIFT_SCALE_PER_MM`] (y points down in 2-D views).

use rerun::{Color, LineStrips2D, Points2D, Radius};

use crate::frames::UpliftEnvelope;

use super::logger::Logger;
use super::scene::*;

/// Vertical scale of the uplift envelope view (units per mm).
pub const UPLIFT_SCALE_PER_MM: f64 = 0.3;

fn uxy(x_m: f64, uplift_mm: f64) -> [f32; 2] {
    [
        (x_m * PROFILE_X_SCALE) as f32,
        (-uplift_mm * UPLIFT_SCALE_PER_MM) as f32,
    ]
}

const COLOR_CW_MIN: Color = rgb(170, 100, 20);
const COLOR_MW_MIN: Color = rgb(50, 100, 170);

impl Logger {
    pub(super) fn uplift_envelope(&mut self, env: &UpliftEnvelope) {
        let scene = std::sync::Arc::clone(&self.scene);
        let g = &scene.g;
        let xs = &g.node_x_m;
        let n = xs.len();
        let all = [
            &env.contact_wire_max_m,
            &env.contact_wire_min_m,
            &env.messenger_max_m,
            &env.messenger_min_m,
        ];
        if n < 2 || all.iter().any(|v| v.len() != n) {
            return;
        }
        let (x0, x1) = (xs[0], xs[n - 1]);
        let strip =
            |v: &[f64]| -> Vec<[f32; 2]> { (0..n).map(|i| uxy(xs[i], v[i] * 1e3)).collect() };
        for (path, v, color, width, label) in [
            (
                "uplift_envelope/contact_wire/max_mm",
                &env.contact_wire_max_m,
                COLOR_CONTACT,
                1.5,
                "contact wire, largest uplift",
            ),
            (
                "uplift_envelope/contact_wire/min_mm",
                &env.contact_wire_min_m,
                COLOR_CW_MIN,
                1.0,
                "contact wire, smallest",
            ),
            (
                "uplift_envelope/messenger_wire/max_mm",
                &env.messenger_max_m,
                COLOR_MESSENGER,
                1.5,
                "messenger, largest uplift",
            ),
            (
                "uplift_envelope/messenger_wire/min_mm",
                &env.messenger_min_m,
                COLOR_MW_MIN,
                1.0,
                "messenger, smallest",
            ),
        ] {
            self.log_static(
                path,
                &LineStrips2D::new([strip(v)])
                    .with_colors([color])
                    .with_radii([Radius::new_ui_points(width)])
                    .with_labels([label])
                    .with_show_labels(false),
                "uplift envelope",
            );
        }
        // grid: every 20 mm over the range, masts with their labels
        let mm = |v: &Vec<f64>, f: fn(f64, f64) -> f64, init: f64| {
            v.iter().fold(init, |a, &b| f(a, b * 1e3))
        };
        let top = all.iter().map(|v| mm(v, f64::max, 0.0)).fold(0.0, f64::max);
        let bottom = all.iter().map(|v| mm(v, f64::min, 0.0)).fold(0.0, f64::min);
        let levels: Vec<f64> = ((bottom / 20.0).floor() as i64..=(top / 20.0).ceil() as i64)
            .map(|k| k as f64 * 20.0)
            .collect();
        let grid = Color::from_unmultiplied_rgba(150, 150, 150, 90);
        self.log_static(
            "uplift_envelope/grid/levels",
            &LineStrips2D::new(levels.iter().map(|&v| [uxy(x0, v), uxy(x1, v)]))
                .with_colors([grid])
                .with_radii([Radius::new_ui_points(0.5)])
                .with_labels(levels.iter().map(|v| format!("{v:.0} mm"))),
            "uplift grid",
        );
        let (lo, hi) = (
            levels.first().copied().unwrap_or(0.0),
            levels.last().copied().unwrap_or(0.0),
        );
        self.log_static(
            "uplift_envelope/grid/supports",
            &LineStrips2D::new(g.support_x_m.iter().map(|&x| [uxy(x, lo), uxy(x, hi)]))
                .with_colors([Color::from_rgb(140, 140, 150)])
                .with_radii([Radius::new_ui_points(0.75)])
                .with_labels((1..=g.support_x_m.len()).map(|j| format!("M{j}"))),
            "uplift supports",
        );
        // the largest contact-wire uplift at each support, as the report gives it
        let nodes = scene.support_nodes();
        let at: Vec<f64> = nodes
            .iter()
            .map(|&i| env.contact_wire_max_m[i] * 1e3)
            .collect();
        self.log_static(
            "uplift_envelope/at_supports_mm",
            &Points2D::new(nodes.iter().zip(&at).map(|(&i, &u)| uxy(xs[i], u)))
                .with_colors([COLOR_WINDOW])
                .with_radii([Radius::new_ui_points(4.0)])
                .with_labels(at.iter().map(|u| format!("{u:.1} mm"))),
            "uplift at supports",
        );
        let [a, b] = g.analysis_window_m;
        self.log_static(
            "uplift_envelope/analysis_window",
            &LineStrips2D::new([[uxy(a, lo - 5.0), uxy(b, lo - 5.0)]])
                .with_colors([COLOR_WINDOW])
                .with_radii([Radius::new_ui_points(3.0)])
                .with_labels([format!("analysis window {a:.0}–{b:.0} m")]),
            "uplift window",
        );
    }
}
