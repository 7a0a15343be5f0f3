//! The static part of a recording, logged once when it starts: undeformed line, supports,
//! track, analysis window, the styling of the per-snapshot and per-step entities, and the case
//! document.

use rerun::{
    Boxes3D, Color, LineStrips3D, Points3D, Radius, RecordingStream, SeriesLines, TextDocument,
    ViewCoordinates,
};

use crate::frames::MAX_PANTOGRAPHS;

use super::scene::*;
use super::{RecordOptions, TIMELINE_DISTANCE, TIMELINE_SIM_TIME};

pub(super) fn check(res: rerun::RecordingStreamResult<()>, what: &str, errors: &mut u64) {
    if let Err(e) = res {
        if *errors < 5 {
            eprintln!("pantocat: recording: cannot log {what}: {e}");
        }
        *errors += 1;
    }
}

pub(super) fn log_static_scene(
    rec: &RecordingStream,
    s: &Scene,
    o: &RecordOptions,
    errors: &mut u64,
) {
    let g = &s.g;
    let k = fmt_k(s.k);
    let n = g.node_x_m.len();
    let all = 0..n;
    let faint = Color::from_unmultiplied_rgba(150, 150, 150, 110);
    let e = errors;

    for origin in ["world", "closeup"] {
        check(
            rec.log_static(origin, &ViewCoordinates::RIGHT_HAND_Z_UP()),
            origin,
            e,
        );
    }
    check(
        rec.log_static(
            "world/catenary/undeformed/contact_wire",
            &LineStrips3D::new([s.wire(&g.contact_wire_z_m, None, all.clone(), WORLD)])
                .with_colors([faint])
                .with_radii([Radius::new_ui_points(0.75)]),
        ),
        "undeformed contact wire",
        e,
    );
    check(
        rec.log_static(
            "world/catenary/undeformed/messenger_wire",
            &LineStrips3D::new([s.wire(&g.messenger_z_m, None, all.clone(), WORLD)])
                .with_colors([faint])
                .with_radii([Radius::new_ui_points(0.75)]),
        ),
        "undeformed messenger wire",
        e,
    );
    let (strips, _) = s.droppers(None, &all, WORLD);
    check(
        rec.log_static(
            "world/catenary/undeformed/droppers",
            &LineStrips3D::new(strips)
                .with_colors([faint])
                .with_radii([Radius::new_ui_points(0.5)]),
        ),
        "undeformed droppers",
        e,
    );
    check(
        rec.log_static(
            "world/supports",
            &LineStrips3D::new(g.support_x_m.iter().map(|&x| s.support(x, WORLD)))
                .with_colors([Color::from_rgb(140, 140, 150)])
                .with_radii([Radius::new_ui_points(1.5)])
                .with_labels((1..=g.support_x_m.len()).map(|i| format!("M{i}"))),
        ),
        "supports",
        e,
    );
    let (x0, x1) = (g.node_x_m[0] as f32, g.node_x_m[n - 1] as f32);
    let r = RAIL_HALF_GAUGE_M as f32;
    check(
        rec.log_static(
            "world/track",
            &LineStrips3D::new([[[x0, -r, 0.0], [x1, -r, 0.0]], [[x0, r, 0.0], [x1, r, 0.0]]])
                .with_colors([Color::from_rgb(90, 90, 90)])
                .with_radii([Radius::new_ui_points(1.0)]),
        ),
        "track",
        e,
    );
    let [w0, w1] = g.analysis_window_m;
    check(
        rec.log_static(
            "world/analysis_window",
            &LineStrips3D::new([[[w0 as f32, 0.0, 0.0], [w1 as f32, 0.0, 0.0]]])
                .with_colors([Color::from_rgb(60, 200, 90)])
                .with_radii([Radius::new_ui_points(2.5)])
                .with_labels([format!("analysis window {w0:.0}–{w1:.0} m")]),
        ),
        "analysis window",
        e,
    );

    // Styling of the per-snapshot entities (static; per snapshot only the strips change).
    for (prefix, label) in [("world", true), ("closeup", false)] {
        let cw = LineStrips3D::update_fields()
            .with_colors([COLOR_CONTACT])
            .with_radii([Radius::new_ui_points(1.75)]);
        let cw = if label {
            cw.with_labels([format!("contact wire (displacement ×{k})")])
                .with_show_labels(false)
        } else {
            cw
        };
        check(
            rec.log_static(format!("{prefix}/catenary/contact_wire"), &cw),
            "contact wire style",
            e,
        );
        check(
            rec.log_static(
                format!("{prefix}/catenary/messenger_wire"),
                &LineStrips3D::update_fields()
                    .with_colors([COLOR_MESSENGER])
                    .with_radii([Radius::new_ui_points(1.5)]),
            ),
            "messenger style",
            e,
        );
        check(
            rec.log_static(
                format!("{prefix}/catenary/droppers"),
                &LineStrips3D::update_fields().with_radii([Radius::new_ui_points(1.0)]),
            ),
            "dropper style",
            e,
        );
    }
    check(
        rec.log_static(
            "closeup/catenary/undeformed",
            &LineStrips3D::update_fields()
                .with_colors([faint])
                .with_radii([Radius::new_ui_points(0.75)]),
        ),
        "close-up undeformed style",
        e,
    );
    check(
        rec.log_static(
            "closeup/supports",
            &LineStrips3D::update_fields()
                .with_colors([Color::from_rgb(140, 140, 150)])
                .with_radii([Radius::new_ui_points(1.5)]),
        ),
        "close-up supports style",
        e,
    );

    // Pantographs: sizes, colours and labels are static; per step only the centres change.
    let np = s.pantograph_count();
    for i in 0..np {
        let stages = g.pantograph_stages.get(i).copied().unwrap_or(1).max(1);
        let names: Vec<String> = (1..stages)
            .map(|j| {
                g.pantograph_stage_names
                    .get(i)
                    .and_then(|v| v.get(j))
                    .cloned()
                    .unwrap_or_else(|| format!("stage {j}"))
            })
            .collect();
        let pc = PANTOGRAPH_COLORS[i % MAX_PANTOGRAPHS];
        // The close-up is compressed along x: draw its boxes longer so they stay visible.
        let variants = [
            (
                format!("world/pantograph/{i}"),
                HEAD_HALF_SIZE,
                STAGE_HALF_SIZE,
            ),
            (
                format!("closeup/pantograph/{i}"),
                CLOSEUP_HEAD_HALF_SIZE,
                CLOSEUP_STAGE_HALF_SIZE,
            ),
        ];
        for (prefix, head_size, stage_size) in &variants {
            let head = Boxes3D::update_fields()
                .with_half_sizes([*head_size])
                .with_colors([pc])
                .with_fill_mode(rerun::FillMode::Solid);
            let head = if prefix.starts_with("world") {
                head.with_labels([format!("P{i}")])
            } else {
                head
            };
            check(
                rec.log_static(format!("{prefix}/head"), &head),
                "pantograph head style",
                e,
            );
            if stages > 1 {
                check(
                    rec.log_static(
                        format!("{prefix}/stages"),
                        &Boxes3D::update_fields()
                            .with_half_sizes(vec![*stage_size; stages - 1])
                            .with_colors([COLOR_STAGE])
                            .with_fill_mode(rerun::FillMode::Solid)
                            .with_labels(names.clone())
                            .with_show_labels(false),
                    ),
                    "pantograph stage style",
                    e,
                );
            }
            check(
                rec.log_static(
                    format!("{prefix}/frame"),
                    &LineStrips3D::update_fields()
                        .with_colors([COLOR_STAGE])
                        .with_radii([Radius::new_ui_points(2.0)]),
                ),
                "pantograph frame style",
                e,
            );
            check(
                rec.log_static(
                    format!("{prefix}/contact_point"),
                    &Points3D::update_fields().with_radii([Radius::new_ui_points(4.0)]),
                ),
                "contact point style",
                e,
            );
        }
    }
    check(
        rec.log_static(
            "world/events/contact_loss",
            &Points3D::update_fields()
                .with_colors([COLOR_LOSS])
                .with_radii([Radius::new_ui_points(6.0)]),
        ),
        "contact-loss marker style",
        e,
    );

    // Plot styling.
    let styles: [(&str, &str, f32); 4] = [
        ("plots/contact_force/raw", "raw contact force (N)", 1.0),
        ("plots/contact_force/filtered", "0–20 Hz filtered (N)", 2.5),
        ("plots/head/displacement_mm", "head displacement (mm)", 1.5),
        (
            "plots/uplift/nearest_support_mm",
            "uplift at nearest support (mm)",
            1.5,
        ),
    ];
    for (idx, (path, name, width)) in styles.iter().enumerate() {
        let colors: Vec<Color> = (0..np)
            .map(|i| {
                if idx == 0 {
                    let [r, g, b, _] = SERIES_COLORS[i % MAX_PANTOGRAPHS].to_array();
                    Color::from_unmultiplied_rgba(r, g, b, 110)
                } else if idx == 1 {
                    // filtered: bright and contrasting, drawn under the (translucent) raw line
                    [
                        Color::from_rgb(90, 230, 255),
                        Color::from_rgb(255, 230, 80),
                        Color::from_rgb(255, 120, 120),
                        Color::from_rgb(200, 255, 140),
                    ][i % MAX_PANTOGRAPHS]
                } else {
                    SERIES_COLORS[i % MAX_PANTOGRAPHS]
                }
            })
            .collect();
        check(
            rec.log_static(
                *path,
                &SeriesLines::new()
                    .with_names(series_names(name, np))
                    .with_colors(colors)
                    .with_widths(vec![*width; np]),
            ),
            "series style",
            e,
        );
    }

    let mut md = String::new();
    md.push_str(&format!("# {}\n\n", o.recording_name));
    md.push_str(&format!(
        "**Display scale:** vertical displacements are drawn **×{k}** \
         (z = static height + {k} × displacement); x is the position along the track, \
         y = 0 is the track axis. The pantograph stages below the head are drawn at fixed \
         offsets of {STAGE_OFFSET_M} m plus their displacement ×{k}. Forces and plotted \
         displacements are true values.\n\n"
    ));
    md.push_str(&format!(
        "**Timelines:** `{TIMELINE_SIM_TIME}` (simulated time) and `{TIMELINE_DISTANCE}` \
         (position of pantograph 0 along the track in millimetres).\n\n---\n\n"
    ));
    md.push_str(&o.case_markdown);
    check(
        rec.log_static("case", &TextDocument::from_markdown(md)),
        "case document",
        e,
    );
}
