//! The default blueprint (viewer layout) embedded in every recording.

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, BlueprintPanel, Horizontal, SelectionPanel, Spatial3DView, Tabs, TextDocumentView,
    TextLogView, TimePanel, TimeSeriesView, Vertical,
};

use super::TIMELINE_SIM_TIME;
use super::scene::{CLOSEUP_HALF_WIDTH_M, CLOSEUP_X_SCALE, fmt_k};

pub(super) fn blueprint(k: f64) -> Blueprint {
    let k = fmt_k(k);
    let world =
        Spatial3DView::new(format!("Line (vertical displacement ×{k})")).with_origin("/world");
    let closeup = Spatial3DView::new(format!(
        "Close-up ±{CLOSEUP_HALF_WIDTH_M:.0} m around pantograph 0 (x − x_head scaled ×{}, displacement ×{k})",
        fmt_k(CLOSEUP_X_SCALE)
    ))
    .with_origin("/closeup");
    let force = TimeSeriesView::new("Contact force (N)").with_origin("/plots/contact_force");
    let head = TimeSeriesView::new("Head displacement (mm)").with_origin("/plots/head");
    let uplift =
        TimeSeriesView::new("Uplift at the nearest support (mm)").with_origin("/plots/uplift");
    let events = TextLogView::new("Events").with_origin("/events");
    let report = TextDocumentView::new("Report").with_origin("/report");
    let case = TextDocumentView::new("Case").with_origin("/case");
    Blueprint::new(
        Horizontal::new([
            Vertical::new([world.into(), closeup.into()])
                .with_row_shares([1.0, 1.0])
                .into(),
            Vertical::new([
                force.into(),
                Tabs::new([head.into(), uplift.into()]).into(),
                Tabs::new([events.into(), report.into(), case.into()]).into(),
            ])
            .with_row_shares([1.4, 1.0, 1.0])
            .into(),
        ])
        .with_column_shares([1.5, 1.0]),
    )
    .with_auto_views(false)
    .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
    .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
    .with_time_panel(
        TimePanel::new()
            .with_timeline(TIMELINE_SIM_TIME)
            .with_state(PanelState::Collapsed),
    )
}
