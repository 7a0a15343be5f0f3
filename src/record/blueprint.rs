//! The viewer layouts, made from each recording's own line ([`RecordingInfo`]) with
//! `layout.rs`, so every camera and range is aimed at that case (no `.rbl` needed).
//!
//! * [`line_layout`], in every run recording: the line in 3-D (its camera square on the
//!   analysis window), the side profile and one close-up per pantograph on the left; the
//!   contact force, the other plots (tabs) and events / legend / report / case (tabs) on the
//!   right; paused at the start, 0.2× real time when played.
//! * [`demo_layout`] (`run --demo`, `serve --demo`): a title and caption, the view from a
//!   camera riding with pantograph 1, a side close-up of the head and the contact force,
//!   looping slowly around the worst contact loss.
//! * the line layout looping around the worst loss (`serve --at-worst`): [`Focus`].
//! * [`optimise_layout`], [`compare_layout`]: the recordings of those commands.

use rerun::external::re_sdk_types::blueprint::components::Corner2D;

use super::demo_scene::{CAMERA_HEIGHT_PX, CAMERA_WIDTH_PX, demo_camera_path};
use super::info::RecordingInfo;
use super::layout::{Container, Item, Layout, Playback, View};
use super::rrd_file::LossRow;
use super::scene::{
    CLOSEUP_HALF_WIDTH_M, CLOSEUP_X_SCALE, FORCE_X_SCALE_PER_N, GAP_SCALE, PROFILE_DISP_SCALE,
    PROFILE_X_SCALE, PROFILE_Z_SCALE, fmt_k, ns, pan_label, pan_path,
};
use crate::report::EventSummary;

/// Playback speed of the engineering layout (fraction of real time): a 6 s run plays in 30 s.
pub const PLAYBACK_SPEED: f64 = 0.2;
/// Playback speed of the demo: 1 s of the run plays in 10 s.
pub const DEMO_PLAYBACK_SPEED: f64 = 0.1;
/// `serve --at-worst`'s loop around the worst loss: from this long before its start to
/// [`AT_WORST_AFTER_S`] after its end (simulated s; 1 s plays in 5 s at 0.2×).
pub const AT_WORST_BEFORE_S: f64 = 0.25;
pub const AT_WORST_AFTER_S: f64 = 0.75;
/// The demo's loop around the worst loss: from this long before it to [`DEMO_AFTER_S`] after
/// it (simulated s; the loss, and the wave it leaves, in about 6 s at 0.1×).
pub const DEMO_BEFORE_S: f64 = 0.2;
pub const DEMO_AFTER_S: f64 = 0.4;

pub(super) fn closeup_name(i: usize, k: &str) -> String {
    format!(
        "Close-up {} ±{CLOSEUP_HALF_WIDTH_M:.0} m (x ×{}, displacement ×{k}, gap ×{})",
        pan_label(i),
        fmt_k(CLOSEUP_X_SCALE),
        fmt_k(GAP_SCALE)
    )
}

/// Where a layout's time goes: the loop (simulated ns) and the loss it is around.
#[derive(Clone, Debug, PartialEq)]
pub struct Focus {
    pub loop_ns: (i64, i64),
    /// The loss (its pantograph from 0, and the event), if there is one.
    pub loss: Option<LossRow>,
}

/// The worst contact loss: the longest in the analysis window, else the longest of the run
/// (the first of equals).
pub fn worst_loss(losses: &[LossRow]) -> Option<&LossRow> {
    let longest = |only_window: bool| {
        losses
            .iter()
            .filter(|(_, e)| e.in_window || !only_window)
            .fold(None, |best: Option<&LossRow>, l| match best {
                Some(b) if b.1.duration_s >= l.1.duration_s => Some(b),
                _ => Some(l),
            })
    };
    longest(true).or_else(|| longest(false))
}

/// The loop around the worst loss, `before` and `after` it (s), within the run; without a
/// loss, pantograph 1's time in the window, else the whole run.
pub fn focus(info: &RecordingInfo, losses: &[LossRow], before: f64, after: f64) -> Focus {
    let end = info.run.as_ref().map_or(f64::INFINITY, |r| r.end_s);
    let loss = worst_loss(losses).cloned();
    let (a, b) = match (&loss, info.run.as_ref().and_then(|r| r.window_s)) {
        (Some((_, e)), _) => ((e.start_s - before).max(0.0), (e.end_s + after).min(end)),
        (None, Some([w0, w1])) => (w0, w1),
        (None, None) => (0.0, if end.is_finite() { end } else { 0.0 }),
    };
    Focus {
        loop_ns: (ns(a), ns(b.max(a))),
        loss,
    }
}

/// The 3-D line view's camera: square on the middle of the analysis window, far enough to
/// see the window's spans (55 m beside the track for en50318's 120 m), a little above the
/// contact wire.
pub fn line_eye(info: &RecordingInfo) -> ([f64; 3], [f64; 3]) {
    let [a, b] = info.window_m;
    let c = 0.5 * (a + b);
    let d = (0.46 * (b - a)).max(0.8 * info.span_or_tenth_m()).max(20.0);
    let z = info.contact_wire_z_m;
    ([c, -d, z + 2.2], [c, 0.0, z - 0.1])
}

fn closeup_view(info: &RecordingInfo, i: usize) -> View {
    let z = info.contact_wire_z_m;
    // x' = ±6 (±30 m × 0.2), z ≈ 4.5–7 m: from the side, level with the wire
    View::spatial3d(
        closeup_name(i, &fmt_k(info.exaggerate)),
        format!("/closeup/{}", pan_path(i)),
    )
    .eye([0.0, -10.0, z + 0.3], [0.0, 0.0, z + 0.2])
    .no_grid()
}

/// The force against position, aimed at the analysis window and a span either side.
fn force_x_view(info: &RecordingInfo) -> View {
    let [a, b] = info.window_m;
    let s = info.span_or_tenth_m();
    let [x0, x1] = info.line_m;
    let (l, r) = ((a - s).max(x0 - 5.0), (b + s).min(x1 + 5.0));
    let top = info
        .run
        .as_ref()
        .map_or(300.0, |r| (r.force_max_n / 100.0).ceil() * 100.0)
        .max(200.0);
    View::spatial2d("Force against position (filtered, N vs m)", "/force_x").bounds(
        [l * PROFILE_X_SCALE - 3.0, r * PROFILE_X_SCALE + 5.5],
        [
            -(top + 40.0) * FORCE_X_SCALE_PER_N,
            60.0 * FORCE_X_SCALE_PER_N,
        ],
    )
}

/// The engineering layout (module documentation).
pub fn line_layout(info: &RecordingInfo, salt: u64, playback: Playback) -> Layout {
    let k = fmt_k(info.exaggerate);
    let (eye, target) = line_eye(info);
    let world = View::spatial3d(
        format!(
            "Line 3-D (displacement ×{k}; camera on {:.0} m)",
            0.5 * (info.window_m[0] + info.window_m[1])
        ),
        "/world",
    )
    .contents(&[
        "+ /world/**",
        "- /world/scenery/**",
        "- /world/trains/**/camera/**",
    ])
    .eye(eye, target)
    .no_grid();
    let profile = View::spatial2d(
        format!(
            "Side profile (x ×{}, z ×{} relative to x, displacement ×{})",
            fmt_k(PROFILE_X_SCALE),
            fmt_k(PROFILE_Z_SCALE / PROFILE_X_SCALE),
            fmt_k(PROFILE_DISP_SCALE)
        ),
        "/profile",
    );
    let closeups: Vec<Item> = (0..info.pantographs.max(1))
        .map(|i| closeup_view(info, i).into())
        .collect();
    let near: Item = if closeups.len() == 1 {
        closeups.into_iter().next().expect("one close-up")
    } else {
        Container::horizontal(closeups).into()
    };
    let force = View::time_series(
        "Contact force (N): raw faint, filtered bright, Fm and Fm ± 3σ over the window grey, ▼ loss",
        "/plots/contact_force",
    )
    .legend(None);
    let envelope = View::spatial2d(
        "Uplift envelope along the line (max/min over the run, mm vs m)",
        "/uplift_envelope",
    );
    let head =
        View::time_series("Head displacement (mm)", "/plots/head").legend(Some(Corner2D::RightTop));
    let uplift = View::time_series("Uplift at each support (mm)", "/plots/uplift")
        .legend(Some(Corner2D::RightTop));
    let droppers = View::bar_chart("Dropper forces now (N, D1…)", "/plots/droppers");
    let map = View::spatial2d(
        "Dropper force map (dropper × time, N; red = slack)",
        "/droppers",
    )
    .contents(&["+ /droppers/**", "- /droppers/force_map_n"]);
    let stress = View::bar_chart(
        "Max stress per span (MPa; x = span, contact wire orange, messenger blue, stitch wire violet)",
        "/plots/stress",
    );
    let docs: Vec<Item> = vec![
        View::text_log("Events", "/events").into(),
        View::text_document("Legend", "/legend").into(),
        View::text_document("Report", "/report").into(),
        View::text_document("Case", "/case").into(),
    ];
    Layout {
        name: "line",
        salt,
        root: Container::horizontal(vec![
            Container::vertical(vec![world.into(), profile.into(), near])
                .shares(&[1.0, 0.8, 1.2])
                .into(),
            Container::vertical(vec![
                force.into(),
                Container::tabs(vec![
                    force_x_view(info).into(),
                    envelope.into(),
                    head.into(),
                    uplift.into(),
                    droppers.into(),
                    map.into(),
                    stress.into(),
                ])
                .into(),
                Container::tabs(docs).into(),
            ])
            .shares(&[1.3, 1.0, 1.0])
            .into(),
        ])
        .shares(&[1.4, 1.0]),
        playback,
    }
}

/// The engineering layout paused, at [`PLAYBACK_SPEED`].
pub fn line_layout_paused(info: &RecordingInfo, salt: u64) -> Layout {
    line_layout(info, salt, Playback::at(PLAYBACK_SPEED))
}

/// The engineering layout looping around `focus` (`serve --at-worst`).
pub fn at_worst_layout(info: &RecordingInfo, salt: u64, focus: &Focus) -> Layout {
    let mut layout = line_layout(
        info,
        salt,
        Playback {
            playing: true,
            loop_ns: Some(focus.loop_ns),
            expanded: true,
            ..Playback::at(PLAYBACK_SPEED)
        },
    );
    layout.name = "at-worst";
    layout
}

/// The demo's caption (markdown): what the line is, the speed, what a contact loss is and
/// where the worst one is.
pub fn demo_caption(info: &RecordingInfo, loss: Option<&EventSummary>) -> String {
    let k = fmt_k(info.exaggerate);
    let line = format!(
        "A train runs at **{:.0} km/h** under {:.0} m of overhead line ({} spans of {:.0} m \
         between masts; case `{}`). On its roof the **pantograph** presses a carbon strip up \
         against the **contact wire** (orange) with {:.0} N, to collect the current.",
        info.speed_kmh,
        info.line_m[1] - info.line_m[0],
        info.spans,
        info.span_m,
        info.case,
        info.static_force_n
    );
    let what = match loss {
        Some(e) => format!(
            "At this speed the wire waves up ahead of the pantograph, and at **{:.0} m** \
             (span {}) the strip **leaves the wire for {:.1} ms** (red): a *contact loss*. On a \
             real line that is an electric arc, which wears the wire and the strip.",
            e.start_m,
            e.span,
            e.duration_s * 1e3
        ),
        None => {
            "The strip stays on the wire all along the measured spans: no contact loss.".to_owned()
        }
    };
    let title = match loss {
        Some(e) => format!(
            "# {} at {:.0} km/h: the pantograph loses the wire for {:.1} ms",
            info.case,
            info.speed_kmh,
            e.duration_s * 1e3
        ),
        None => format!(
            "# {} at {:.0} km/h: the pantograph stays on the wire",
            info.case, info.speed_kmh
        ),
    };
    format!(
        "{title}\n\n{line} {what}\n\nThe wire's movement is drawn **{k}× larger** than it is \
         (the white bar beside the pantograph is 10 cm of real uplift); time runs {} times \
         slower than real. Left: the view from a camera riding with the train. Right: the head seen \
         from the side (its gap to the wire magnified {}×) and the contact force (0 N: no \
         contact).\n",
        fmt_k(1.0 / DEMO_PLAYBACK_SPEED),
        fmt_k(GAP_SCALE)
    )
}

/// The demo layout (module documentation).
pub fn demo_layout(info: &RecordingInfo, salt: u64, focus: &Focus) -> Layout {
    let (t0, t1) = focus.loop_ns;
    let pad = ns(0.15);
    let camera = View::spatial2d(
        format!(
            "Riding with the pantograph (wire movement ×{})",
            fmt_k(info.exaggerate)
        ),
        demo_camera_path(0),
    )
    .contents(&[
        "+ /world/**",
        "- /world/pantograph/**",
        "- /world/supports",
        "- /world/track",
        "- /world/analysis_window",
        "- /world/catenary/undeformed/**",
        "- /world/events/contact_loss",
    ])
    .bounds(
        [0.0, f64::from(CAMERA_WIDTH_PX)],
        [0.0, f64::from(CAMERA_HEIGHT_PX)],
    )
    .background([150, 190, 225]);
    let closeup = closeup_view(info, 0);
    let p = pan_path(0);
    let force = View::time_series("Contact force on the wire (N)", "/plots/contact_force")
        .contents(&[
            &format!("+ /plots/contact_force/{p}/raw_n"),
            &format!("+ /plots/contact_force/{p}/filtered_n"),
            &format!("+ /plots/contact_force/{p}/losses"),
            "+ /plots/contact_force/zero_n",
        ])
        .legend(Some(Corner2D::RightTop))
        .time_range(((t0 - pad).max(0), t1 + pad));
    Layout {
        name: "demo",
        salt,
        root: Container::vertical(vec![
            View::text_document("What you see", "/demo/caption").into(),
            Container::horizontal(vec![
                camera.into(),
                Container::vertical(vec![closeup.into(), force.into()]).into(),
            ])
            .shares(&[1.7, 1.0])
            .into(),
        ])
        .shares(&[0.36, 1.0]),
        playback: Playback {
            playing: true,
            loop_ns: Some(focus.loop_ns),
            expanded: false,
            ..Playback::at(DEMO_PLAYBACK_SPEED)
        },
    }
}

/// The layout of `optimise --save`: the objective per evaluation with the best so far, the
/// baseline and best forces of each speed on one plot, the parameters as a table.
pub fn optimise_layout(speeds: &[String], salt: u64) -> Layout {
    let forces: Vec<Item> = speeds
        .iter()
        .map(|v| {
            View::time_series(
                format!("Filtered contact force at {v} km/h: baseline and best (N vs mm)"),
                format!("/force/{v}_kmh"),
            )
            .legend(Some(Corner2D::RightTop))
            .into()
        })
        .collect();
    Layout {
        name: "optimise",
        salt,
        root: Container::horizontal(vec![
            Container::vertical(vec![
                View::time_series(
                    "Objective per evaluation (dots; grey: infeasible) and the best so far",
                    "/history",
                )
                .legend(Some(Corner2D::RightTop))
                .into(),
                View::text_document("Parameters and result", "/summary").into(),
            ])
            .shares(&[1.2, 1.0])
            .into(),
            Container::vertical(forces).into(),
        ])
        .shares(&[1.0, 1.2]),
        playback: Playback {
            timeline: "evaluation",
            ..Playback::at(1.0)
        },
    }
}

/// The layout of `compare --save`: measured and simulated force on the position grid, their
/// spectra, and the comparison's numbers (offset, correlation, statistics).
pub fn compare_layout(salt: u64) -> Layout {
    Layout {
        name: "compare",
        salt,
        root: Container::horizontal(vec![
            Container::vertical(vec![
                View::time_series(
                    "Filtered contact force, measured and simulated, aligned (N vs mm of simulated position)",
                    "/compare/force",
                )
                .legend(Some(Corner2D::RightTop))
                .into(),
                View::spatial2d(
                    "Spectra (power density vs frequency, log scale; span and dropper passing marked)",
                    "/compare/spectra",
                )
                .into(),
            ])
            .shares(&[1.0, 1.0])
            .into(),
            View::text_document("Comparison", "/compare/summary").into(),
        ])
        .shares(&[1.6, 1.0]),
        playback: Playback {
            timeline: super::TIMELINE_DISTANCE,
            ..Playback::at(1.0)
        },
    }
}
