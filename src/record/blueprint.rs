//! The default blueprint (viewer layout) embedded in every recording.
//!
//! Left: the line in 3-D, the 2-D side profile of the whole line and one close-up per
//! pantograph; right: the force plot, the force against position, other plots in tabs, and
//! events / legend / report / case in tabs. Playback at [`PLAYBACK_SPEED`] of real time.
//!
//! The demo layout (`run --demo`, [`demo_blueprint`]) is the same with a time selection the
//! playback loops over, sent when the run ends (see `Logger::demo`).

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    BarChartView, Blueprint, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel,
    Spatial2DView, Spatial3DView, Tabs, TensorView, TextDocumentView, TextLogView, TimePanel,
    TimeSeriesView, Vertical,
};

use super::TIMELINE_SIM_TIME;
use super::scene::{
    CLOSEUP_HALF_WIDTH_M, CLOSEUP_X_SCALE, GAP_SCALE, PROFILE_DISP_SCALE, PROFILE_X_SCALE,
    PROFILE_Z_SCALE, fmt_k, pan_label, pan_path,
};

/// Playback speed of the shipped layouts (fraction of real time): a 6 s run plays in 30 s.
pub const PLAYBACK_SPEED: f64 = 0.2;
/// The demo's loop around the worst contact loss in the window: from this long before its
/// start to [`DEMO_AFTER_S`] after its end (simulated s; 1 s plays in 5 s at 0.2×).
pub const DEMO_BEFORE_S: f64 = 0.25;
pub const DEMO_AFTER_S: f64 = 0.75;

pub(super) fn closeup_name(i: usize, k: &str) -> String {
    format!(
        "Close-up {} ±{CLOSEUP_HALF_WIDTH_M:.0} m (x ×{}, displacement ×{k}, gap ×{})",
        pan_label(i),
        fmt_k(CLOSEUP_X_SCALE),
        fmt_k(GAP_SCALE)
    )
}

/// The layout every recording carries.
pub(super) fn blueprint(k: f64, pantographs: usize) -> Blueprint {
    layout(
        k,
        pantographs,
        TimePanel::new()
            .with_timeline(TIMELINE_SIM_TIME)
            .with_playback_speed(PLAYBACK_SPEED)
            .with_state(PanelState::Collapsed),
    )
}

/// The demo layout: playing at [`PLAYBACK_SPEED`], looping over `[t0, t1]` (simulated time,
/// ns) on `sim_time`; the time panel is expanded so that the loop is seen.
pub(super) fn demo_blueprint(k: f64, pantographs: usize, (t0, t1): (i64, i64)) -> Blueprint {
    use rerun::blueprint::components::{LoopMode, PlayState};
    layout(
        k,
        pantographs,
        TimePanel::new()
            .with_timeline(TIMELINE_SIM_TIME)
            .with_playback_speed(PLAYBACK_SPEED)
            .with_play_state(PlayState::Playing)
            .with_loop_mode(LoopMode::Selection)
            .with_time_selection(
                rerun::time::TimeInt::new_temporal(t0)..=rerun::time::TimeInt::new_temporal(t1),
            )
            .with_state(PanelState::Collapsed),
    )
}

fn layout(k: f64, pantographs: usize, time_panel: TimePanel) -> Blueprint {
    let k = fmt_k(k);
    let world = Spatial3DView::new(format!("Line 3-D (displacement ×{k})")).with_origin("/world");
    let profile = Spatial2DView::new(format!(
        "Side profile (x ×{}, z ×{} relative to x, displacement ×{})",
        fmt_k(PROFILE_X_SCALE),
        fmt_k(PROFILE_Z_SCALE / PROFILE_X_SCALE),
        fmt_k(PROFILE_DISP_SCALE)
    ))
    .with_origin("/profile");
    let closeups: Vec<ContainerLike> = (0..pantographs.max(1))
        .map(|i| {
            Spatial3DView::new(closeup_name(i, &k))
                .with_origin(format!("/closeup/{}", pan_path(i)))
                .into()
        })
        .collect();
    let force = TimeSeriesView::new("Contact force (N)").with_origin("/plots/contact_force");
    let force_x =
        Spatial2DView::new("Force against position (filtered, N vs m)").with_origin("/force_x");
    let envelope =
        Spatial2DView::new("Uplift envelope along the line (max/min over the run, mm vs m)")
            .with_origin("/uplift_envelope");
    let head = TimeSeriesView::new("Head displacement (mm)").with_origin("/plots/head");
    let uplift = TimeSeriesView::new("Uplift at each support (mm)").with_origin("/plots/uplift");
    let droppers = BarChartView::new("Dropper forces now (N, D1…)").with_origin("/plots/droppers");
    let map = TensorView::new("Dropper force map (dropper × snapshot, N)").with_origin("/droppers");
    let stress = BarChartView::new("Max stress per span (MPa)").with_origin("/plots/stress");
    let events = TextLogView::new("Events").with_origin("/events");
    let legend = TextDocumentView::new("Legend").with_origin("/legend");
    let report = TextDocumentView::new("Report").with_origin("/report");
    let case = TextDocumentView::new("Case").with_origin("/case");
    let mut left: Vec<ContainerLike> = vec![world.into(), profile.into()];
    left.push(if closeups.len() == 1 {
        closeups.into_iter().next().expect("one close-up")
    } else {
        Horizontal::new(closeups).into()
    });
    Blueprint::new(
        Horizontal::new([
            Vertical::new(left).with_row_shares([1.0, 0.8, 1.2]).into(),
            Vertical::new([
                force.into(),
                Tabs::new([
                    force_x.into(),
                    envelope.into(),
                    head.into(),
                    uplift.into(),
                    droppers.into(),
                    map.into(),
                    stress.into(),
                ])
                .into(),
                Tabs::new([events.into(), legend.into(), report.into(), case.into()]).into(),
            ])
            .with_row_shares([1.3, 1.0, 1.0])
            .into(),
        ])
        .with_column_shares([1.4, 1.0]),
    )
    .with_auto_views(false)
    .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
    .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
    .with_time_panel(time_panel)
}
