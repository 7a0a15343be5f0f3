//! What a recording says about itself, for the layouts made after it was written
//! (`pantocat serve --demo` / `--at-worst`): the case, the line's extent, the analysis window,
//! the heights, the display scale, and, once the run is over, its length and largest force.
//! Logged static at [`INFO_PATH`] as JSON (one `json` column), written at the start and again,
//! completed, when the run ends.

use serde::{Deserialize, Serialize};

/// Entity of the recording's own description.
pub const INFO_PATH: &str = "meta/recording";
/// Its one component.
pub(crate) const INFO_COMPONENT: &str = "json";

/// A recording's description (see the module documentation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecordingInfo {
    /// Case name and description, train speed (km/h).
    pub case: String,
    pub description: String,
    pub speed_kmh: f64,
    /// First and last node of the line (m along the track).
    pub line_m: [f64; 2],
    /// The analysis window (m).
    pub window_m: [f64; 2],
    /// Number of spans and their mean length (m).
    pub spans: usize,
    pub span_m: f64,
    /// Highest static contact-wire and messenger heights above rail (m).
    pub contact_wire_z_m: f64,
    pub messenger_z_m: f64,
    pub pantographs: usize,
    /// Vertical display scale of the deformation (`--exaggerate`).
    pub exaggerate: f64,
    /// Static contact force of pantograph 1 (N).
    pub static_force_n: f64,
    /// Filled in when the run ends.
    #[serde(default)]
    pub run: Option<RunEnd>,
}

/// What the layouts need of a finished run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunEnd {
    /// Last simulated time (s).
    pub end_s: f64,
    /// Largest raw contact force of any pantograph over the run (N).
    pub force_max_n: f64,
    /// Pantograph 1's first and last time in the analysis window (s), if it got there.
    pub window_s: Option<[f64; 2]>,
}

impl RecordingInfo {
    /// The span length used to size views: the mean span, or a tenth of the line.
    pub fn span_or_tenth_m(&self) -> f64 {
        if self.span_m > 0.0 {
            self.span_m
        } else {
            (self.line_m[1] - self.line_m[0]) / 10.0
        }
    }
}

/// The description of a recording of `scene` (no run end yet).
pub(super) fn info_of(scene: &super::scene::Scene, o: &super::RecordOptions) -> RecordingInfo {
    let g = &scene.g;
    let n = g.node_x_m.len();
    let spans = g.support_x_m.len().saturating_sub(1);
    let span_m = match (g.support_x_m.first(), g.support_x_m.last()) {
        (Some(a), Some(b)) if spans > 0 => (b - a) / spans as f64,
        _ => 0.0,
    };
    let top = |z: &[f64]| z.iter().copied().fold(f64::MIN, f64::max);
    RecordingInfo {
        case: o.about.case.clone(),
        description: o.about.description.clone(),
        speed_kmh: o.about.speed_kmh,
        line_m: [g.node_x_m[0], g.node_x_m[n - 1]],
        window_m: g.analysis_window_m,
        spans,
        span_m,
        contact_wire_z_m: top(&g.contact_wire_z_m),
        messenger_z_m: top(&g.messenger_z_m),
        pantographs: scene.pantograph_count(),
        exaggerate: scene.k,
        static_force_n: o.about.static_force_n,
        run: None,
    }
}

/// `info` as logged (static, at [`INFO_PATH`]: the last one logged is the one read back): its
/// JSON in one `json` column.
pub(super) fn values(info: &RecordingInfo) -> rerun::AnyValues {
    let json = serde_json::to_string(info).unwrap_or_default();
    rerun::AnyValues::default().with_component_from_data(
        INFO_COMPONENT,
        std::sync::Arc::new(rerun::external::arrow::array::StringArray::from(vec![json])),
    )
}
