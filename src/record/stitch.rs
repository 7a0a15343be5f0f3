//! The stitch wires (Y-lines) in the drawing: one strip per stitch wire over its own nodes, at
//! its section's lateral position, moved by every snapshot (`Snapshot::stitch_wires_m`) as the
//! contact wire and the messenger are; and the top of a dropper that hangs from one.

use crate::frames::Snapshot;

use super::scene::{Place, Scene, profile_xy};

impl Scene {
    /// Whether the line has stitch wires.
    pub(super) fn stitched(&self) -> bool {
        !self.g.stitch_wires.is_empty()
    }

    /// Lateral position of stitch wire `k` in 3-D (m): its section's on a line of several
    /// sections, 0 on a line of one.
    pub(super) fn stitch_y(&self, k: usize) -> f64 {
        if self.sectioned() {
            Self::section_y(self.g.stitch_wire_section.get(k).copied().unwrap_or(0))
        } else {
            0.0
        }
    }

    /// Height of stitch wire `k` at `node` (m) plus `scale` × its displacement in `snap`, if
    /// the wire reaches the node.
    pub(super) fn stitch_z(
        &self,
        k: usize,
        node: usize,
        snap: Option<&Snapshot>,
        scale: f64,
    ) -> Option<f64> {
        let w = self.g.stitch_wires.get(k)?;
        let j = node.checked_sub(w.first_node)?;
        let z = *w.z_m.get(j)?;
        let d = snap
            .and_then(|s| s.stitch_wires_m.get(k))
            .and_then(|d| d.get(j))
            .copied()
            .unwrap_or(0.0);
        Some(z + scale * d)
    }

    /// The nodes of stitch wire `k` within `range` (and the mesh).
    fn stitch_nodes(&self, k: usize, range: &std::ops::Range<usize>) -> std::ops::Range<usize> {
        let w = &self.g.stitch_wires[k];
        let end = (w.first_node + w.z_m.len())
            .min(range.end)
            .min(self.g.node_x_m.len());
        w.first_node.max(range.start)..end
    }

    /// Every stitch wire within the node range, one strip each (displacements × K), at its
    /// section's lateral position; a wire that reaches fewer than two nodes of the range is
    /// left out.
    pub(super) fn stitch_strips(
        &self,
        snap: Option<&Snapshot>,
        range: &std::ops::Range<usize>,
        at: Place,
    ) -> Vec<Vec<[f32; 3]>> {
        let xs = &self.g.node_x_m;
        (0..self.g.stitch_wires.len())
            .filter_map(|k| {
                let nodes = self.stitch_nodes(k, range);
                if nodes.len() < 2 {
                    return None;
                }
                let y = self.stitch_y(k) as f32;
                Some(
                    nodes
                        .filter_map(|i| {
                            let z = self.stitch_z(k, i, snap, self.k)?;
                            Some([at.x(xs[i]), y, z as f32])
                        })
                        .collect(),
                )
            })
            .collect()
    }

    /// The side profile of every stitch wire, displacements × `scale`: every `stride`-th of
    /// its nodes and its last (the profile thins the wires to what its width shows).
    pub(super) fn stitch_profile(
        &self,
        snap: Option<&Snapshot>,
        scale: f64,
        stride: usize,
    ) -> Vec<Vec<[f32; 2]>> {
        let xs = &self.g.node_x_m;
        let stride = stride.max(1);
        (0..self.g.stitch_wires.len())
            .filter_map(|k| {
                let nodes = self.stitch_nodes(k, &(0..xs.len()));
                let (first, n) = (nodes.start, nodes.len());
                if n < 2 {
                    return None;
                }
                Some(
                    (0..n)
                        .step_by(stride)
                        .chain((!(n - 1).is_multiple_of(stride)).then_some(n - 1))
                        .filter_map(|j| {
                            let z = self.stitch_z(k, first + j, snap, scale)?;
                            Some(profile_xy(xs[first + j], z))
                        })
                        .collect(),
                )
            })
            .collect()
    }

    /// The top of dropper `j` on the stitch wire it hangs from (m, displacements × `scale`),
    /// or None if it hangs from the messenger (`LineGeometry::dropper_stitch_wire`).
    pub(super) fn stitch_dropper_top(
        &self,
        j: usize,
        snap: Option<&Snapshot>,
        scale: f64,
    ) -> Option<f64> {
        let k = self.g.dropper_stitch_wire.get(j).copied().flatten()?;
        self.stitch_z(k, *self.g.dropper_node.get(j)?, snap, scale)
    }

    /// The top of dropper `j` on a line of one section (m, displacements × `scale`): on its
    /// stitch wire if it hangs from one, otherwise on the messenger (its static top moved as
    /// the messenger there).
    pub(super) fn dropper_top(&self, j: usize, snap: Option<&Snapshot>, scale: f64) -> f64 {
        if let Some(z) = self.stitch_dropper_top(j, snap, scale) {
            return z;
        }
        let g = &self.g;
        let i = g.dropper_node[j];
        let wm = snap
            .and_then(|s| s.messenger_m.get(i))
            .copied()
            .unwrap_or(0.0);
        g.dropper_top_z_m
            .get(j)
            .copied()
            .unwrap_or(g.messenger_z_m[i])
            + scale * wm
    }
}
