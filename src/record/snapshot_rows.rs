//! The wire snapshots not sent yet, row by row (`snapshot.rs` fills them): kept as rows and
//! sent as columns every [`SNAPSHOT_BLOCK`] snapshots (and when the run ends), one chunk per
//! entity and block instead of one logged row each, which spares the recording stream's
//! batcher most of its work.

use rerun::{BarChart, Color, LineStrips2D, LineStrips3D, RecordingStream, Scalars, TimeColumn};

use super::columns::time_columns;
use super::flat_strips::FlatStrips;
use super::scene::pan_path;

/// Snapshots buffered before they are sent.
pub const SNAPSHOT_BLOCK: usize = 16;

/// Rows of strips of one entity: every row's strips (flat), counted, and their colours /
/// labels.
#[derive(Default)]
pub(super) struct Strips<const D: usize> {
    strips: FlatStrips<D>,
    per_row: Vec<usize>,
    pub(super) colors: Vec<Color>,
    pub(super) labels: Vec<String>,
}

impl<const D: usize> Strips<D> {
    pub(super) fn push<S: IntoIterator<Item = [f32; D]>>(
        &mut self,
        strips: impl IntoIterator<Item = S>,
    ) {
        let before = self.strips.len();
        for s in strips {
            self.strips.push(s);
        }
        self.per_row.push(self.strips.len() - before);
    }
}

impl Strips<3> {
    fn send(
        self,
        rec: &RecordingStream,
        path: &str,
        t: [TimeColumn; 2],
    ) -> rerun::RecordingStreamResult<()> {
        if self.per_row.is_empty() {
            return Ok(());
        }
        let mut a = LineStrips3D::update_fields();
        a.strips = Some(self.strips.into_batch(LineStrips3D::descriptor_strips())?);
        if !self.colors.is_empty() {
            a = a.with_colors(self.colors);
        }
        if !self.labels.is_empty() {
            a = a.with_labels(self.labels);
        }
        rec.send_columns(path, t, a.columns(self.per_row)?)
    }
}

impl Strips<2> {
    fn send(
        self,
        rec: &RecordingStream,
        path: &str,
        t: [TimeColumn; 2],
    ) -> rerun::RecordingStreamResult<()> {
        if self.per_row.is_empty() {
            return Ok(());
        }
        let mut a = LineStrips2D::update_fields();
        a.strips = Some(self.strips.into_batch(LineStrips2D::descriptor_strips())?);
        if !self.colors.is_empty() {
            a = a.with_colors(self.colors);
        }
        rec.send_columns(path, t, a.columns(self.per_row)?)
    }
}

/// The close-up of one pantograph, row by row.
#[derive(Default)]
pub(super) struct Closeup {
    pub(super) contact_wire: Strips<3>,
    pub(super) messenger: Strips<3>,
    /// Only on a stitched line (no rows otherwise).
    pub(super) stitch_wires: Strips<3>,
    pub(super) droppers: Strips<3>,
    pub(super) undeformed: Strips<3>,
    pub(super) supports: Strips<3>,
    /// The rows' times (a close-up has a row only while its pantograph has a step).
    pub(super) times: Vec<i64>,
    pub(super) dists: Vec<i64>,
}

/// The snapshots not sent yet.
#[derive(Default)]
pub(super) struct SnapshotRows {
    pub(super) times: Vec<i64>,
    pub(super) dists: Vec<i64>,
    pub(super) contact_wire: Strips<3>,
    pub(super) messenger: Strips<3>,
    /// Only on a stitched line (no rows otherwise), as `profile_stitch_wires`.
    pub(super) stitch_wires: Strips<3>,
    pub(super) droppers: Strips<3>,
    pub(super) profile_contact_wire: Strips<2>,
    pub(super) profile_messenger: Strips<2>,
    pub(super) profile_stitch_wires: Strips<2>,
    pub(super) profile_droppers: Strips<2>,
    pub(super) dropper_forces: Vec<Vec<f64>>,
    /// Per support, its uplift at every snapshot (mm).
    pub(super) uplift_mm: Vec<Vec<f64>>,
    pub(super) closeups: Vec<Closeup>,
}

impl SnapshotRows {
    pub(super) fn len(&self) -> usize {
        self.times.len()
    }

    pub(super) fn send(self, rec: &RecordingStream) -> rerun::RecordingStreamResult<()> {
        let t = || time_columns(&self.times, &self.dists);
        self.contact_wire
            .send(rec, "world/catenary/contact_wire", t())?;
        self.messenger
            .send(rec, "world/catenary/messenger_wire", t())?;
        self.stitch_wires
            .send(rec, "world/catenary/stitch_wires", t())?;
        self.droppers.send(rec, "world/catenary/droppers", t())?;
        self.profile_contact_wire
            .send(rec, "profile/catenary/contact_wire", t())?;
        self.profile_messenger
            .send(rec, "profile/catenary/messenger_wire", t())?;
        self.profile_stitch_wires
            .send(rec, "profile/catenary/stitch_wires", t())?;
        self.profile_droppers
            .send(rec, "profile/catenary/droppers", t())?;
        let rows = self.times.len();
        rec.send_columns(
            "plots/droppers/force_n",
            t(),
            BarChart::update_fields()
                .with_many_values(self.dropper_forces.into_iter().map(|v| {
                    rerun::datatypes::TensorData::new(
                        vec![v.len() as u64],
                        rerun::datatypes::TensorBuffer::F64(v.into()),
                    )
                }))
                .columns(std::iter::repeat_n(1, rows))?,
        )?;
        for (j, u) in self.uplift_mm.into_iter().enumerate() {
            rec.send_columns(
                format!("plots/uplift/m{}_mm", j + 1),
                t(),
                Scalars::new(u).columns(std::iter::repeat_n(1, rows))?,
            )?;
        }
        for (i, c) in self.closeups.into_iter().enumerate() {
            let base = format!("closeup/{}", pan_path(i));
            let t = || time_columns(&c.times, &c.dists);
            c.contact_wire
                .send(rec, &format!("{base}/catenary/contact_wire"), t())?;
            c.messenger
                .send(rec, &format!("{base}/catenary/messenger_wire"), t())?;
            c.stitch_wires
                .send(rec, &format!("{base}/catenary/stitch_wires"), t())?;
            c.droppers
                .send(rec, &format!("{base}/catenary/droppers"), t())?;
            c.undeformed
                .send(rec, &format!("{base}/catenary/undeformed"), t())?;
            c.supports.send(rec, &format!("{base}/supports"), t())?;
        }
        Ok(())
    }
}
