//! Column batches on the recording's two timelines: the time columns of a block of rows and
//! a block of one scalar per row (sent as one chunk with `send_columns`).

use rerun::{RecordingStream, Scalars};

use super::{TIMELINE_DISTANCE, TIMELINE_SIM_TIME};

pub(super) fn time_columns(times_ns: &[i64], dists_mm: &[i64]) -> [rerun::TimeColumn; 2] {
    [
        rerun::TimeColumn::new_duration_nanos(TIMELINE_SIM_TIME, times_ns.iter().copied()),
        rerun::TimeColumn::new_sequence(TIMELINE_DISTANCE, dists_mm.iter().copied()),
    ]
}

/// One chunk of one scalar per row, on both timelines.
pub(super) fn send_scalar_columns(
    rec: &RecordingStream,
    path: &str,
    times_ns: &[i64],
    dists_mm: &[i64],
    values: Vec<f64>,
) -> rerun::RecordingStreamResult<()> {
    let rows = times_ns.len();
    debug_assert_eq!(values.len(), rows);
    let columns = Scalars::new(values).columns(std::iter::repeat_n(1, rows))?;
    rec.send_columns(path, time_columns(times_ns, dists_mm), columns)
}
