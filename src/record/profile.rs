//! The static part of the 2-D side profile of the whole line (`profile`): x compressed,
//! z magnified (see [`PROFILE_X_SCALE`], [`PROFILE_Z_SCALE`]), the undeformed wires, masts,
//! the analysis window and the scale note. The deformed wires, droppers and pantographs are
//! logged per snapshot and per step by the logger.

use rerun::{Color, LineStrips2D, Points2D, Radius};

use super::logger::Logger;
use super::scene::*;

pub(super) fn log_static_profile(lg: &mut Logger, s: &Scene) {
    let g = &s.g;
    let faint = Color::from_unmultiplied_rgba(150, 150, 150, 110);
    let n = g.node_x_m.len();
    let wire =
        |z: &[f64]| -> Vec<[f32; 2]> { (0..n).map(|i| profile_xy(g.node_x_m[i], z[i])).collect() };
    lg.log_static(
        "profile/catenary/undeformed",
        &LineStrips2D::new({
            let mut strips = if s.sectioned() {
                let mut strips = s.section_profile(true, None, 0.0, usize::MAX).0;
                strips.extend(s.section_profile(false, None, 0.0, usize::MAX).0);
                strips
            } else {
                vec![wire(&g.contact_wire_z_m), wire(&g.messenger_z_m)]
            };
            strips.extend(s.stitch_profile(None, 0.0, 1));
            strips
        })
        .with_colors([faint])
        .with_radii([Radius::new_ui_points(0.75)]),
        "profile undeformed wires",
    );
    let top = |x: f64| s.zm(x).max(s.zc(x)) + 0.4;
    lg.log_static(
        "profile/supports",
        &LineStrips2D::new(
            g.support_x_m
                .iter()
                .map(|&x| [profile_xy(x, PROFILE_Z0_M), profile_xy(x, top(x))]),
        )
        .with_colors([Color::from_rgb(140, 140, 150)])
        .with_radii([Radius::new_ui_points(1.5)])
        .with_labels((1..=g.support_x_m.len()).map(|i| format!("M{i}"))),
        "profile supports",
    );
    let [a, b] = g.analysis_window_m;
    let zw = PROFILE_Z0_M + 0.1;
    lg.log_static(
        "profile/analysis_window",
        &LineStrips2D::new([[profile_xy(a, zw), profile_xy(b, zw)]])
            .with_colors([COLOR_WINDOW])
            .with_radii([Radius::new_ui_points(3.0)])
            .with_labels([format!("analysis window {a:.0}–{b:.0} m")]),
        "profile analysis window",
    );
    let x0 = g.node_x_m[0];
    lg.log_static(
        "profile/scale",
        &Points2D::new([profile_xy(x0, PROFILE_Z0_M - 0.3)])
            .with_radii([Radius::new_ui_points(0.1)])
            .with_labels([format!(
                "side profile: x ×{} (1 m = {} unit), z magnified {}× relative to x \
                     (heights from {} m), displacements ×{}",
                fmt_k(PROFILE_X_SCALE),
                fmt_k(PROFILE_X_SCALE),
                fmt_k(PROFILE_Z_SCALE / PROFILE_X_SCALE),
                fmt_k(PROFILE_Z0_M),
                fmt_k(PROFILE_DISP_SCALE)
            )]),
        "profile scale note",
    );
    for (path, color, width) in [
        ("profile/catenary/contact_wire", COLOR_CONTACT, 1.75),
        ("profile/catenary/messenger_wire", COLOR_MESSENGER, 1.25),
        ("profile/catenary/droppers", COLOR_DROPPER, 0.75),
        ("profile/catenary/stitch_wires", COLOR_STITCH, 1.0),
    ]
    .into_iter()
    .filter(|(path, ..)| s.stitched() || !path.ends_with("stitch_wires"))
    {
        lg.log_static(
            path,
            &LineStrips2D::update_fields()
                .with_colors([color])
                .with_radii([Radius::new_ui_points(width)]),
            "profile wire style",
        );
    }
    for leaf in ["contact_loss", "worst_per_span"] {
        lg.log_static(
            format!("profile/events/{leaf}"),
            &Points2D::update_fields()
                .with_colors([COLOR_LOSS])
                .with_radii([Radius::new_ui_points(5.0)]),
            "profile loss style",
        );
    }
}
