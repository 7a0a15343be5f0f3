//! The railway scene of the demo view: ground, ballast, sleepers and rails, masts drawn at
//! their true thickness, and for every pantograph a train car with a single-arm pantograph on
//! its roof that follows the head, a 10 cm scale bar and a camera riding with it (a pinhole
//! in the train's frame: a 2-D view through it shows the line in perspective). When a
//! contact loss happens, the camera's picture says so in red for a moment.
//!
//! Entities (train frame: x from the pantograph's contact point, y across, z above rail):
//! * `world/scenery/{ground,ballast,sleepers,rails,masts}` (static);
//! * `world/trains/p{n}`: `Transform3D`, the translation (x of pantograph n, 0, 0) per step;
//! * `world/trains/p{n}/{car,base}` (static), `…/pantograph` (per step: arms and bow at the
//!   drawn head height, the same as in the 3-D line view), `…/scale_bar` (static);
//! * `world/trains/p{n}/camera` (static pinhole), `…/camera/alert` (2-D, in the picture).
//!
//! The 3-D line view leaves `world/scenery` and the cameras out; the demo's camera view
//! leaves out the engineering drawing of the pantograph and the thin display lines.

use rerun::{Boxes3D, Color, LineStrips3D, Pinhole, Points2D, Radius, Transform3D};

use crate::frames::ContactLossEvent;

use super::demo_pantograph::ROOF_Z_M;
use super::logger::Logger;
use super::scene::*;

/// Size of the demo camera's picture (px).
pub const CAMERA_WIDTH_PX: u32 = 1280;
pub const CAMERA_HEIGHT_PX: u32 = 720;
/// Its focal length (px): about 70° across.
const CAMERA_FOCAL_PX: f32 = 900.0;
/// Camera and the point it looks at, in the train's frame (m).
const CAMERA_EYE: [f32; 3] = [-11.0, 1.6, 6.5];
const CAMERA_TARGET: [f32; 3] = [22.0, -0.4, 4.9];
/// How long the camera's "contact lost" note stays after a loss ends (simulated s).
const ALERT_HOLD_S: f64 = 0.25;

const COLOR_CAR: Color = rgb(226, 228, 232);
const COLOR_CAR_STRIPE: Color = rgb(40, 90, 170);
const COLOR_WINDOW_BAND: Color = rgb(40, 52, 70);
const COLOR_ARM: Color = rgb(70, 72, 78);
const COLOR_BOW: Color = rgb(30, 30, 32);

/// The mean span (m) of the scene's line.
fn span_m(s: &Scene) -> f64 {
    let x = &s.g.support_x_m;
    match (x.first(), x.last()) {
        (Some(a), Some(b)) if x.len() > 1 => (b - a) / (x.len() - 1) as f64,
        _ => 0.0,
    }
}

/// The demo camera of pantograph `i` (its entity path, with the leading slash).
pub fn demo_camera_path(i: usize) -> String {
    format!("/world/trains/{}/camera", pan_path(i))
}

fn train_path(i: usize) -> String {
    format!("world/trains/{}", pan_path(i))
}

/// The camera's rotation: the columns are its right, down and forward axes in the train
/// frame (camera space is right-down-forward; the frame is x forward, y left, z up).
fn camera_rotation() -> [[f32; 3]; 3] {
    let sub = |a: [f32; 3], b: [f32; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let cross = |a: [f32; 3], b: [f32; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let unit = |a: [f32; 3]| {
        let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        [a[0] / n, a[1] / n, a[2] / n]
    };
    let forward = unit(sub(CAMERA_TARGET, CAMERA_EYE));
    let right = unit(cross(forward, [0.0, 0.0, 1.0]));
    let down = cross(forward, right);
    [right, down, forward]
}

/// The static scene: scenery along the line, and per pantograph its car, the pantograph's
/// base, the scale bar and the camera.
pub(super) fn log_static_demo_scene(lg: &mut Logger, s: &Scene) {
    let g = &s.g;
    let (x0, x1) = (
        g.node_x_m[0] as f32,
        g.node_x_m[g.node_x_m.len() - 1] as f32,
    );
    let (xm, hl) = (0.5 * (x0 + x1), 0.5 * (x1 - x0) + 80.0);
    lg.log_static(
        "world/scenery/ground",
        &Boxes3D::from_centers_and_half_sizes([[xm, 0.0, -0.06]], [[hl, 60.0, 0.05]])
            .with_colors([rgb(116, 140, 92)])
            .with_fill_mode(rerun::FillMode::Solid),
        "ground",
    );
    lg.log_static(
        "world/scenery/ballast",
        &Boxes3D::from_centers_and_half_sizes([[xm, 0.0, 0.1]], [[hl, 1.9, 0.1]])
            .with_colors([rgb(150, 140, 128)])
            .with_fill_mode(rerun::FillMode::Solid),
        "ballast",
    );
    let n_sleepers = ((x1 - x0) / 0.6).floor() as usize + 1;
    lg.log_static(
        "world/scenery/sleepers",
        &Boxes3D::from_centers_and_half_sizes(
            (0..n_sleepers).map(|k| [x0 + 0.6 * k as f32, 0.0, 0.23]),
            std::iter::repeat_n([0.12, 1.3, 0.04], n_sleepers),
        )
        .with_colors([rgb(105, 96, 88)])
        .with_fill_mode(rerun::FillMode::Solid),
        "sleepers",
    );
    let r = RAIL_HALF_GAUGE_M as f32;
    lg.log_static(
        "world/scenery/rails",
        &LineStrips3D::new([[[x0, -r, 0.3], [x1, -r, 0.3]], [[x0, r, 0.3], [x1, r, 0.3]]])
            .with_colors([rgb(190, 192, 196)])
            .with_radii([Radius::new_scene_units(0.04)]),
        "rails",
    );
    lg.log_static(
        "world/scenery/masts",
        &LineStrips3D::new(g.support_x_m.iter().map(|&x| s.support(x, WORLD)))
            .with_colors([rgb(120, 124, 130)])
            .with_radii([Radius::new_scene_units(0.09)]),
        "masts",
    );
    let [zc, k] = [
        g.contact_wire_z_m.iter().copied().fold(f64::MIN, f64::max) as f32,
        s.k as f32,
    ];
    let (rot, wide) = (camera_rotation(), CAMERA_WIDTH_PX as f32);
    for i in 0..s.pantograph_count() {
        let t = train_path(i);
        lg.log_static(
            format!("{t}/car"),
            &Boxes3D::from_centers_and_half_sizes(
                [
                    [-4.0, 0.0, 2.45], // body
                    [-4.0, 0.0, 3.82], // roof
                    [-4.0, 0.0, 2.65], // window band
                    [-4.0, 0.0, 1.45], // stripe
                    [-12.0, 0.0, 0.7], // bogies
                    [4.0, 0.0, 0.7],
                ],
                [
                    [12.5, 1.45, 1.35],
                    [12.3, 1.2, 0.08],
                    [11.0, 1.47, 0.3],
                    [12.3, 1.47, 0.08],
                    [1.4, 1.2, 0.35],
                    [1.4, 1.2, 0.35],
                ],
            )
            .with_colors([
                COLOR_CAR,
                rgb(190, 192, 198),
                COLOR_WINDOW_BAND,
                COLOR_CAR_STRIPE,
                rgb(50, 50, 55),
                rgb(50, 50, 55),
            ])
            .with_fill_mode(rerun::FillMode::Solid),
            "train car",
        );
        lg.log_static(
            format!("{t}/base"),
            &Boxes3D::from_centers_and_half_sizes(
                [[-0.6, 0.0, ROOF_Z_M + 0.12], [-0.35, 0.0, ROOF_Z_M + 0.26]],
                [[1.0, 0.55, 0.08], [0.12, 0.4, 0.06]],
            )
            .with_colors([COLOR_ARM])
            .with_fill_mode(rerun::FillMode::Solid),
            "pantograph base",
        );
        lg.log_static(
            format!("{t}/pantograph"),
            &LineStrips3D::update_fields()
                .with_colors([COLOR_ARM, COLOR_BOW, COLOR_BOW, COLOR_ARM])
                .with_radii([
                    Radius::new_scene_units(0.05),
                    Radius::new_scene_units(0.035),
                    Radius::new_scene_units(0.035),
                    Radius::new_scene_units(0.03),
                ]),
            "pantograph style",
        );
        // 10 cm of real uplift as drawn (× K), beside the pantograph
        let (bx, by, top) = (1.2f32, -1.25f32, zc + k * 0.1);
        lg.log_static(
            format!("{t}/scale_bar"),
            &LineStrips3D::new([
                vec![[bx, by, zc], [bx, by, top]],
                vec![[bx - 0.15, by, zc], [bx + 0.15, by, zc]],
                vec![[bx - 0.15, by, top], [bx + 0.15, by, top]],
            ])
            .with_colors([Color::WHITE])
            .with_radii([Radius::new_scene_units(0.025)]),
            "scale bar",
        );
        let cam = format!("{t}/camera");
        lg.log_static(
            cam.as_str(),
            &Transform3D::from_translation(CAMERA_EYE).with_mat3x3(rot),
            "camera pose",
        );
        lg.log_static(
            cam.as_str(),
            &Pinhole::from_focal_length_and_resolution(
                [CAMERA_FOCAL_PX, CAMERA_FOCAL_PX],
                [wide, CAMERA_HEIGHT_PX as f32],
            )
            .with_camera_xyz(rerun::components::ViewCoordinates::RDF)
            .with_image_plane_distance(0.5),
            "camera",
        );
        // what the picture's scales are, in its bottom-left corner
        lg.log_static(
            format!("{cam}/key"),
            &Points2D::new([[340.0, CAMERA_HEIGHT_PX as f32 - 30.0]])
                .with_radii([Radius::new_ui_points(0.1)])
                .with_colors([Color::WHITE])
                .with_labels([format!(
                    "white bar: 10 cm of real uplift · masts {:.0} m apart · wire movement ×{}",
                    span_m(s),
                    fmt_k(s.k)
                )])
                .with_show_labels(true),
            "camera key",
        );
        lg.log_static(
            format!("{cam}/alert"),
            &Points2D::update_fields()
                .with_colors([COLOR_LOSS])
                .with_radii([Radius::new_ui_points(9.0)])
                .with_show_labels(true),
            "alert style",
        );
    }
}

impl Logger {
    /// In the demo camera's picture: "contact lost" from the start of a loss to
    /// [`ALERT_HOLD_S`] after its end, at the top of the picture.
    pub(super) fn demo_alert(&mut self, ev: &ContactLossEvent, max_gap_m: f64) {
        let cam = format!("{}/alert", &demo_camera_path(ev.pantograph)[1..]);
        let text = format!(
            "CONTACT LOST: {} off the wire for {:.1} ms (up to {:.1} mm) at {:.0} m",
            pan_label(ev.pantograph),
            ev.duration_s() * 1e3,
            max_gap_m * 1e3,
            ev.start_m
        );
        let t = ns(ev.start_s);
        self.set_time(t, self.distance_at(t));
        self.log(
            cam.as_str(),
            &Points2D::update_fields()
                .with_positions([[CAMERA_WIDTH_PX as f32 * 0.5, 48.0]])
                .with_labels([text]),
            "loss alert",
        );
        let t = ns(ev.end_s + ALERT_HOLD_S);
        self.set_time(t, self.distance_at(t));
        self.log(
            cam.as_str(),
            &Points2D::clear_fields(),
            "loss alert cleared",
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The camera's axes are orthonormal and it looks forward along the track.
    #[test]
    fn camera_looks_forward() {
        let [r, d, f] = camera_rotation();
        let dot = |a: [f32; 3], b: [f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        for (a, b) in [(r, d), (d, f), (r, f)] {
            assert!(dot(a, b).abs() < 1e-5);
        }
        for a in [r, d, f] {
            assert!((dot(a, a) - 1.0).abs() < 1e-5);
        }
        assert!(f[0] > 0.9 && d[2] < 0.0 && r[1] < 0.0);
    }
}
