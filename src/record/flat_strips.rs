//! Line strips kept flat: every point of every strip in one buffer, with each strip's length,
//! serialised straight into the Arrow list Rerun stores as `LineStrips2D/3D:strips`
//! (`List<FixedSizeList<f32, D>>`). No vector per strip while a block of rows is buffered,
//! and none of the re-collection of Rerun's generic serialiser (which flattens the strips
//! twice, growing its buffers as it goes): the coordinates become the Arrow buffer as they are.

use std::sync::Arc;

use rerun::external::arrow::array::{Array as _, FixedSizeListArray, Float32Array, ListArray};
use rerun::external::arrow::buffer::OffsetBuffer;
use rerun::external::arrow::datatypes::{DataType, Field};
use rerun::{ComponentDescriptor, SerializationResult, SerializedComponentBatch};

/// Strips of `D`-dimensional points (2 or 3), flat.
#[derive(Default)]
pub(super) struct FlatStrips<const D: usize> {
    /// x, y(, z) of every point, strip after strip.
    coords: Vec<f32>,
    /// Points in each strip.
    lengths: Vec<usize>,
}

impl<const D: usize> FlatStrips<D> {
    /// Appends one strip.
    pub(super) fn push(&mut self, strip: impl IntoIterator<Item = [f32; D]>) {
        let before = self.coords.len();
        for p in strip {
            self.coords.extend_from_slice(&p);
        }
        self.lengths.push((self.coords.len() - before) / D);
    }

    /// No strips, with room for as many points and strips as `self` holds (the next block
    /// of rows grows no buffer).
    pub(super) fn empty_like(&self) -> Self {
        FlatStrips {
            coords: Vec::with_capacity(self.coords.len()),
            lengths: Vec::with_capacity(self.lengths.len()),
        }
    }

    /// Number of strips.
    pub(super) fn len(&self) -> usize {
        self.lengths.len()
    }

    /// The strips as the component batch `descriptor` names (Rerun's `strips` component of
    /// `LineStrips2D` for D = 2, `LineStrips3D` for D = 3).
    pub(super) fn into_batch(
        self,
        descriptor: ComponentDescriptor,
    ) -> SerializationResult<SerializedComponentBatch> {
        let values = Float32Array::from(self.coords);
        let points = FixedSizeListArray::try_new(
            Arc::new(Field::new("item", DataType::Float32, false)),
            D as i32,
            Arc::new(values),
            None,
        )?;
        let list = ListArray::try_new(
            Arc::new(Field::new("item", points.data_type().clone(), false)),
            OffsetBuffer::from_lengths(self.lengths),
            Arc::new(points),
            None,
        )?;
        Ok(SerializedComponentBatch::new(Arc::new(list), descriptor))
    }
}

#[cfg(test)]
mod tests {
    use super::FlatStrips;
    use rerun::external::arrow::array::Array as _;
    use rerun::{LineStrips2D, LineStrips3D};

    fn strips<const D: usize>() -> Vec<Vec<[f32; D]>> {
        let mut x = 0.37f32;
        let mut next = || {
            x = (x * 7.3 + 0.11).fract();
            x * 100.0 - 50.0
        };
        [3usize, 0, 1, 4, 2401, 2]
            .iter()
            .map(|&n| (0..n).map(|_| std::array::from_fn(|_| next())).collect())
            .collect()
    }

    /// The flat strips serialise to exactly the Arrow data of Rerun's own serialiser
    /// (`with_strips` of the same strips: data type, offsets, values), in 2-D and 3-D,
    /// an empty strip included.
    #[test]
    fn flat_strips_are_what_rerun_serialises() {
        let s3 = strips::<3>();
        let mut flat = FlatStrips::<3>::default();
        for s in &s3 {
            flat.push(s.iter().copied());
        }
        assert_eq!(flat.len(), s3.len());
        let ours = flat
            .into_batch(LineStrips3D::descriptor_strips())
            .expect("3-D");
        let theirs = LineStrips3D::update_fields()
            .with_strips(s3)
            .strips
            .expect("3-D strips");
        assert_eq!(ours.descriptor, theirs.descriptor);
        assert_eq!(ours.array.data_type(), theirs.array.data_type());
        assert_eq!(ours.array.to_data(), theirs.array.to_data());

        let s2 = strips::<2>();
        let mut flat = FlatStrips::<2>::default();
        for s in &s2 {
            flat.push(s.iter().copied());
        }
        let ours = flat
            .into_batch(LineStrips2D::descriptor_strips())
            .expect("2-D");
        let theirs = LineStrips2D::update_fields()
            .with_strips(s2)
            .strips
            .expect("2-D strips");
        assert_eq!(ours.descriptor, theirs.descriptor);
        assert_eq!(ours.array.to_data(), theirs.array.to_data());
    }
}
