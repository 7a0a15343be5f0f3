//! The static part of a recording, logged once when it starts: undeformed line, supports,
//! track, analysis window, the styling of the per-snapshot and per-step entities, and the case
//! document.

use rerun::{
    Boxes3D, Color, LineStrips3D, Points2D, Points3D, Radius, SeriesLines, SeriesPoints,
    TextDocument, ViewCoordinates,
};

use crate::frames::MAX_PANTOGRAPHS;

use super::logger::Logger;
use super::profile::log_static_profile;
use super::scene::*;
use super::{RecordOptions, TIMELINE_DISTANCE, TIMELINE_SIM_TIME};

/// Logs the static scene through `lg` (its scene); refusals are counted in its outcome.
pub(super) fn log_static_scene(lg: &mut Logger, o: &RecordOptions) {
    let s = std::sync::Arc::clone(&lg.scene);
    log_static_world(lg, &s);
    super::demo_scene::log_static_demo_scene(lg, &s);
    log_snapshot_styles(lg, &s);
    log_pantograph_styles(lg, &s);
    log_static_profile(lg, &s);
    log_plot_styles(lg, &s);
    log_case_document(lg, &s, o);
}

/// The view coordinates of the 3-D views, and the line as built: undeformed wires and
/// droppers, masts, track and analysis window.
fn log_static_world(lg: &mut Logger, s: &Scene) {
    let g = &s.g;
    let n = g.node_x_m.len();
    let all = 0..n;
    let faint = Color::from_unmultiplied_rgba(150, 150, 150, 110);

    let np = s.pantograph_count();
    let mut origins = vec!["world".to_owned()];
    origins.extend((0..np).map(|i| format!("closeup/{}", pan_path(i))));
    for origin in &origins {
        lg.log_static(origin.as_str(), &ViewCoordinates::RIGHT_HAND_Z_UP(), origin);
    }
    let (cw, mw) = if s.sectioned() {
        (
            s.section_strips(true, None, &all, WORLD).0,
            s.section_strips(false, None, &all, WORLD).0,
        )
    } else {
        (
            vec![s.wire(&g.contact_wire_z_m, None, all.clone(), WORLD)],
            vec![s.wire(&g.messenger_z_m, None, all.clone(), WORLD)],
        )
    };
    lg.log_static(
        "world/catenary/undeformed/contact_wire",
        &LineStrips3D::new(cw)
            .with_colors([faint])
            .with_radii([Radius::new_ui_points(0.75)]),
        "undeformed contact wire",
    );
    lg.log_static(
        "world/catenary/undeformed/messenger_wire",
        &LineStrips3D::new(mw)
            .with_colors([faint])
            .with_radii([Radius::new_ui_points(0.75)]),
        "undeformed messenger wire",
    );
    if s.stitched() {
        lg.log_static(
            "world/catenary/undeformed/stitch_wires",
            &LineStrips3D::new(s.stitch_strips(None, &all, WORLD))
                .with_colors([faint])
                .with_radii([Radius::new_ui_points(0.75)]),
            "undeformed stitch wires",
        );
    }
    let (strips, _) = s.droppers(None, &all, WORLD);
    lg.log_static(
        "world/catenary/undeformed/droppers",
        &LineStrips3D::new(strips)
            .with_colors([faint])
            .with_radii([Radius::new_ui_points(0.5)]),
        "undeformed droppers",
    );
    lg.log_static(
        "world/supports",
        &LineStrips3D::new(g.support_x_m.iter().map(|&x| s.support(x, WORLD)))
            .with_colors([Color::from_rgb(140, 140, 150)])
            .with_radii([Radius::new_ui_points(1.5)])
            .with_labels((1..=g.support_x_m.len()).map(|i| format!("M{i}"))),
        "supports",
    );
    let (x0, x1) = (g.node_x_m[0] as f32, g.node_x_m[n - 1] as f32);
    let r = RAIL_HALF_GAUGE_M as f32;
    lg.log_static(
        "world/track",
        &LineStrips3D::new([[[x0, -r, 0.0], [x1, -r, 0.0]], [[x0, r, 0.0], [x1, r, 0.0]]])
            .with_colors([Color::from_rgb(90, 90, 90)])
            .with_radii([Radius::new_ui_points(1.0)]),
        "track",
    );
    let [w0, w1] = g.analysis_window_m;
    lg.log_static(
        "world/analysis_window",
        &LineStrips3D::new([[[w0 as f32, 0.0, 0.0], [w1 as f32, 0.0, 0.0]]])
            .with_colors([Color::from_rgb(60, 200, 90)])
            .with_radii([Radius::new_ui_points(2.5)])
            .with_labels([format!("analysis window {w0:.0}–{w1:.0} m")]),
        "analysis window",
    );
}

/// Styling of the per-snapshot entities (static; per snapshot only the strips change), in the
/// 3-D line and in every close-up.
fn log_snapshot_styles(lg: &mut Logger, s: &Scene) {
    let k = fmt_k(s.k);
    let faint = Color::from_unmultiplied_rgba(150, 150, 150, 110);
    let np = s.pantograph_count();
    let mut prefixes = vec![("world".to_owned(), true)];
    prefixes.extend((0..np).map(|i| (format!("closeup/{}", pan_path(i)), false)));
    for (prefix, label) in &prefixes {
        let cw = LineStrips3D::update_fields()
            .with_colors([COLOR_CONTACT])
            .with_radii([Radius::new_ui_points(1.75)]);
        let cw = if *label {
            cw.with_labels([format!("contact wire (displacement ×{k})")])
                .with_show_labels(false)
        } else {
            cw
        };
        lg.log_static(
            format!("{prefix}/catenary/contact_wire"),
            &cw,
            "contact wire style",
        );
        lg.log_static(
            format!("{prefix}/catenary/messenger_wire"),
            &LineStrips3D::update_fields()
                .with_colors([COLOR_MESSENGER])
                .with_radii([Radius::new_ui_points(1.5)]),
            "messenger style",
        );
        if s.stitched() {
            lg.log_static(
                format!("{prefix}/catenary/stitch_wires"),
                &LineStrips3D::update_fields()
                    .with_colors([COLOR_STITCH])
                    .with_radii([Radius::new_ui_points(1.25)]),
                "stitch wire style",
            );
        }
        lg.log_static(
            format!("{prefix}/catenary/droppers"),
            &LineStrips3D::update_fields().with_radii([Radius::new_ui_points(1.0)]),
            "dropper style",
        );
        if *label {
            continue;
        }
        lg.log_static(
            format!("{prefix}/catenary/undeformed"),
            &LineStrips3D::update_fields()
                .with_colors([faint])
                .with_radii([Radius::new_ui_points(0.75)]),
            "close-up undeformed style",
        );
        lg.log_static(
            format!("{prefix}/supports"),
            &LineStrips3D::update_fields()
                .with_colors([Color::from_rgb(140, 140, 150)])
                .with_radii([Radius::new_ui_points(1.5)]),
            "close-up supports style",
        );
    }
}

/// Pantographs: sizes, colours and labels are static; per step only the centres change. And
/// the contact-loss markers' style.
fn log_pantograph_styles(lg: &mut Logger, s: &Scene) {
    let g = &s.g;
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
        let pp = pan_path(i);
        // The close-up is compressed along x: draw its boxes longer so they stay visible.
        let variants = [
            (
                format!("world/pantograph/{pp}"),
                HEAD_HALF_SIZE,
                STAGE_HALF_SIZE,
            ),
            (
                format!("closeup/{pp}/pantograph"),
                CLOSEUP_HEAD_HALF_SIZE,
                CLOSEUP_STAGE_HALF_SIZE,
            ),
        ];
        for (prefix, head_size, stage_size) in &variants {
            let head = Boxes3D::update_fields()
                .with_half_sizes([*head_size])
                .with_colors([pc])
                .with_fill_mode(rerun::FillMode::Solid)
                .with_labels([pan_label(i)]);
            lg.log_static(format!("{prefix}/head"), &head, "pantograph head style");
            if stages > 1 {
                lg.log_static(
                    format!("{prefix}/stages"),
                    &Boxes3D::update_fields()
                        .with_half_sizes(vec![*stage_size; stages - 1])
                        .with_colors([COLOR_STAGE])
                        .with_fill_mode(rerun::FillMode::Solid)
                        .with_labels(names.clone())
                        .with_show_labels(false),
                    "pantograph stage style",
                );
            }
            lg.log_static(
                format!("{prefix}/frame"),
                &LineStrips3D::update_fields()
                    .with_colors([COLOR_STAGE])
                    .with_radii([Radius::new_ui_points(2.0)]),
                "pantograph frame style",
            );
            lg.log_static(
                format!("{prefix}/contact_point"),
                &Points3D::update_fields().with_radii([Radius::new_ui_points(4.0)]),
                "contact point style",
            );
        }
        lg.log_static(
            format!("profile/pantograph/{pp}"),
            &Points2D::update_fields()
                .with_radii([Radius::new_ui_points(6.0)])
                .with_labels([pan_label(i)]),
            "profile pantograph style",
        );
    }
    for leaf in ["contact_loss", "worst_per_span"] {
        lg.log_static(
            format!("world/events/{leaf}"),
            &Points3D::update_fields()
                .with_colors([COLOR_LOSS])
                .with_radii([Radius::new_ui_points(6.0)]),
            "contact-loss marker style",
        );
    }
}

/// The `case` document: display scales, timelines, then the case with its provenance.
fn log_case_document(lg: &mut Logger, s: &Scene, o: &RecordOptions) {
    let k = fmt_k(s.k);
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
         (position of pantograph 1 along the track in millimetres).\n\n---\n\n"
    ));
    md.push_str(&o.case_markdown);
    lg.log_static("case", &TextDocument::from_markdown(md), "case document");
}

/// Names, colours and widths of every plotted series (static), and the legend document.
fn log_plot_styles(lg: &mut Logger, s: &Scene) {
    let np = s.pantograph_count();
    let line = |name: String, color: Color, width: f32| {
        SeriesLines::new()
            .with_names([name])
            .with_colors([color])
            .with_widths([width])
    };
    for i in 0..np {
        let (pl, pp) = (pan_label(i), pan_path(i));
        let [r, g, b, _] = SERIES_COLORS[i % MAX_PANTOGRAPHS].to_array();
        let base = format!("plots/contact_force/{pp}");
        let styles = [
            (
                "raw_n",
                line(
                    format!("{pl} raw (N)"),
                    Color::from_unmultiplied_rgba(r, g, b, 110),
                    1.0,
                ),
            ),
            (
                "filtered_n",
                line(
                    format!("{pl} filtered (N)"),
                    FILTERED_COLORS[i % MAX_PANTOGRAPHS],
                    2.5,
                ),
            ),
            (
                "fm_n",
                line(format!("{pl} Fm (window)"), COLOR_REFERENCE, 1.5),
            ),
            (
                "fm_plus_3s_n",
                line(format!("{pl} Fm + 3σ"), COLOR_REFERENCE, 1.0),
            ),
            (
                "fm_minus_3s_n",
                line(format!("{pl} Fm − 3σ"), COLOR_REFERENCE, 1.0),
            ),
        ];
        for (leaf, style) in styles {
            lg.log_static(format!("{base}/{leaf}"), &style, "series style");
        }
        for k in 0..s.section_count() {
            lg.log_static(
                super::logger::share_path(i, k),
                &line(
                    format!("{pl} section {} contact wire (N)", k + 1),
                    SHARE_COLORS[k % SHARE_COLORS.len()],
                    1.25,
                ),
                "wire share style",
            );
        }
        lg.log_static(
            format!("{base}/losses"),
            &SeriesPoints::new()
                .with_names([format!("{pl} contact loss (start)")])
                .with_colors([COLOR_LOSS])
                .with_markers([rerun::components::MarkerShape::Down])
                .with_marker_sizes([8.0]),
            "loss marker style",
        );
        lg.log_static(
            format!("plots/head/{pp}/displacement_mm"),
            &line(
                format!("{pl} head displacement (mm)"),
                SERIES_COLORS[i % MAX_PANTOGRAPHS],
                1.5,
            ),
            "series style",
        );
    }
    lg.log_static(
        "plots/contact_force/zero_n",
        &line("0 N".into(), Color::from_rgb(120, 120, 120), 1.0),
        "series style",
    );
    let g = &s.g;
    let ns = g.support_x_m.len().max(1);
    for (j, x) in g.support_x_m.iter().enumerate() {
        // a hue wheel over the supports, so neighbours differ
        let h = j as f32 / ns as f32;
        let c = hue(h);
        lg.log_static(
            format!("plots/uplift/m{}_mm", j + 1),
            &line(format!("M{} at {x:.0} m (mm)", j + 1), c, 1.25),
            "uplift style",
        );
    }
    lg.log_static(
        "plots/droppers/force_n",
        &rerun::BarChart::update_fields().with_color(COLOR_DROPPER_BAR),
        "dropper bar style",
    );
    lg.log_static("legend", &TextDocument::from_markdown(legend(s)), "legend");
}

/// The force shares of the sections' contact wires (section 1, 2, ...), apart from the raw
/// and filtered sums' colours.
const SHARE_COLORS: [Color; 4] = [
    rgb(255, 120, 60),
    rgb(120, 230, 120),
    rgb(230, 120, 255),
    rgb(255, 230, 90),
];

/// A saturated colour of hue h ∈ [0, 1).
fn hue(h: f32) -> Color {
    let f = |n: f32| {
        let k = (n + h * 6.0) % 6.0;
        (255.0 * (1.0 - (k.min(4.0 - k).clamp(0.0, 1.0)) * 0.75)) as u8
    };
    Color::from_rgb(f(5.0), f(3.0), f(1.0))
}

/// What every view and colour means (the `legend` document).
fn legend(s: &Scene) -> String {
    let k = fmt_k(s.k);
    let text = format!(
        "# Legend\n\n\
         Pantographs are numbered **P1, P2, …** as in the report and the CSV (`x_m` is P1, \
         `x2_m` P2). Supports (masts) are **M1, M2, …**, spans **1, 2, …** (span j between \
         Mj and Mj+1), droppers **D1, D2, …** along the line.\n\n\
         **Colours:** orange = contact wire, light blue = messenger wire, grey = droppers \
         (**red = slack**), faint grey = the static (undeformed) shape, green bar = analysis \
         window, blue/magenta boxes = pantograph heads P1/P2, green dot = contact point in \
         contact, **red dot = contact lost**, big red points = contact-loss events.\n\n\
         **Scales:** 3-D views draw vertical displacements ×{k}. Close-ups: x − x_head ×{cx}, \
         displacement ×{k}, and the head–wire **gap ×{gap}** on top (1 mm gap = {gapcm} cm); \
         the head is drawn 1 cm thick. Side profile: x ×{px}, z magnified {pz}× relative to \
         x, displacements ×{pk}. Force against position: x as in the profile, 1 N = {fx} \
         units. Plots are true values.\n\n\
         **Force plot:** raw (translucent) and filtered force per pantograph, Fm and Fm ± 3σ \
         drawn over the analysis window only (where they are computed), 0 N over the run, \
         red ▼ at 0 N = start of a contact loss.\n\n\
         **Events:** one row per contact loss: `P1 loss 3.2 ms at 316.40 m, span 6, D52 \
         +0.30 m, in window` (D = nearest dropper, signed distance). WARN = inside the \
         analysis window, INFO = outside. Click a row's time to jump there; the extra \
         columns hold the exact numbers.\n",
        cx = fmt_k(CLOSEUP_X_SCALE),
        gap = fmt_k(GAP_SCALE),
        gapcm = fmt_k(GAP_SCALE * 0.1),
        px = fmt_k(PROFILE_X_SCALE),
        pz = fmt_k(PROFILE_Z_SCALE / PROFILE_X_SCALE),
        pk = fmt_k(PROFILE_DISP_SCALE),
        fx = fmt_k(FORCE_X_SCALE_PER_N),
    );
    let text = if s.stitched() {
        format!(
            "{text}\n\n**Stitch wires (Y-lines):** violet, at the supports, hung from the \
             messenger at their ends and moved with the other wires (displacement ×{k}); the \
             droppers near a support hang from its stitch wire."
        )
    } else {
        text
    };
    if !s.sectioned() {
        return text;
    }
    format!(
        "{text}\n\n**Tension sections:** each section's contact wire and messenger is drawn \
         over its own length, so an overlap shows both (contact wires orange / pale yellow, \
         messengers blue / pale blue, alternating by section); in 3-D they are drawn \
         {y:.1} m either side of the track axis (a real overlap has them about 0.2 m apart; \
         the model holds them in one vertical plane). Droppers hang from their own section's \
         wires. The force plot adds each section's contact-wire share (`section k`, raw); \
         the raw force is their sum.",
        y = SECTION_Y_M
    )
}
