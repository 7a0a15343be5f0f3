//! Display layout: where the line, the supports and the pantographs are drawn (entity
//! geometry in the `world` and `closeup` views), the colours and the display scales.

use rerun::Color;

use crate::frames::{LineGeometry, MAX_PANTOGRAPHS, MAX_STAGES, PantographState, Snapshot};

use crate::{Error, Result};

/// Half width of the moving close-up around each pantograph (m).
pub const CLOSEUP_HALF_WIDTH_M: f64 = 30.0;
/// Horizontal scale of the close-up: x' = (x − x_head) × this (display only), so that the
/// local uplift reads well in a ±30 m window; z is drawn as in `world`.
pub const CLOSEUP_X_SCALE: f64 = 0.2;
/// Vertical distance between the drawn stages of a pantograph (m, display only).
pub const STAGE_OFFSET_M: f64 = 0.45;
/// Scale of the head–wire gap in the close-ups: a separation g (m) is drawn as `GAP_SCALE` × g
/// below the (already exaggerated) wire, so 1 mm shows as 50 cm; the wire itself is drawn
/// with the displacement scale K. Display only.
pub const GAP_SCALE: f64 = 500.0;
/// 2-D side profile of the whole line: x' = x × this (per m along the track).
pub const PROFILE_X_SCALE: f64 = 0.1;
/// 2-D side profile: z' = (z − [`PROFILE_Z0_M`]) × this, so heights are magnified
/// `PROFILE_Z_SCALE / PROFILE_X_SCALE` times relative to x (displacements also × K).
pub const PROFILE_Z_SCALE: f64 = 4.0;
/// Displacement scale of the side profile (its own, smaller than K: over 40× magnified
/// heights, K = 20 would lift the contact wire over the messenger).
pub const PROFILE_DISP_SCALE: f64 = 10.0;
/// Largest number of points per wire in the side profile (it is about 1 000 px wide; more
/// would only grow the file).
pub const PROFILE_MAX_POINTS: usize = 800;
/// Lowest height drawn in the side profile (m above rail).
pub const PROFILE_Z0_M: f64 = 4.0;
/// Force against position (2-D view `force_x`): x' = x × [`PROFILE_X_SCALE`] (the side
/// profile's x), y' = −F × this (per N; y points down in 2-D views). 300 N are then as tall as
/// 90 m are long: the analysis window and a span either side fill a plot three times as wide
/// as it is high (a 2-D view keeps its aspect ratio).
pub const FORCE_X_SCALE_PER_N: f64 = 0.03;

pub(super) const HEAD_HALF_SIZE: [f32; 3] = [0.15, 0.95, 0.04];
pub(super) const STAGE_HALF_SIZE: [f32; 3] = [0.25, 0.45, 0.05];
/// Thin (1 cm thick) so that the gap under the wire is what one sees.
pub(super) const CLOSEUP_HEAD_HALF_SIZE: [f32; 3] = [0.4, 0.95, 0.005];
pub(super) const CLOSEUP_STAGE_HALF_SIZE: [f32; 3] = [0.3, 0.45, 0.05];
pub(super) const MAST_Y_M: f64 = -2.5;
pub(super) const RAIL_HALF_GAUGE_M: f64 = 0.7175;

pub(super) const fn rgb(r: u8, g: u8, b: u8) -> Color {
    Color(rerun::datatypes::Rgba32::from_rgb(r, g, b))
}

pub(super) const COLOR_CONTACT: Color = rgb(255, 165, 40);
pub(super) const COLOR_MESSENGER: Color = rgb(110, 180, 255);
/// Stitch wires (Y-lines), per snapshot (`stitch.rs`): violet, apart from the contact wire's
/// orange and the messenger's blue they hang between.
pub(super) const COLOR_STITCH: Color = rgb(200, 140, 255);
/// On a line of several tension sections, the odd sections' contact wire and messenger (the
/// even ones' are [`COLOR_CONTACT`], [`COLOR_MESSENGER`]), so the two wires of an overlap
/// differ in the side profile too.
pub(super) const COLOR_CONTACT_ODD: Color = rgb(255, 225, 120);
pub(super) const COLOR_MESSENGER_ODD: Color = rgb(180, 225, 255);
/// Lateral position of a tension section's wires in the 3-D views (m): even sections at
/// −this, odd ones at +this. In an overlap the two sections' wires run side by side about
/// 0.2 m apart on a real line; the 2-D model puts them in one vertical plane, so the drawing
/// moves them apart by that much to keep them distinguishable (display only).
pub const SECTION_Y_M: f64 = 0.1;
pub(super) const COLOR_DROPPER: Color = rgb(170, 170, 190);
pub(super) const COLOR_SLACK: Color = rgb(255, 40, 40);
pub(super) const COLOR_LOSS: Color = rgb(255, 30, 30);
pub(super) const COLOR_IN_CONTACT: Color = rgb(60, 220, 90);
pub(super) const COLOR_STAGE: Color = rgb(150, 160, 175);
pub(super) const COLOR_WINDOW: Color = rgb(60, 200, 90);
pub(super) const COLOR_REFERENCE: Color = rgb(200, 200, 200);
pub(super) const COLOR_DROPPER_BAR: Color = rgb(150, 150, 220);
/// Filtered force, per pantograph: bright, drawn over the translucent raw force.
pub(super) const FILTERED_COLORS: [Color; MAX_PANTOGRAPHS] = [
    rgb(90, 230, 255),
    rgb(255, 230, 80),
    rgb(255, 120, 120),
    rgb(200, 255, 140),
];
pub(super) const PANTOGRAPH_COLORS: [Color; MAX_PANTOGRAPHS] = [
    rgb(60, 130, 255),
    rgb(230, 90, 200),
    rgb(80, 200, 200),
    rgb(230, 200, 60),
];
pub(super) const SERIES_COLORS: [Color; MAX_PANTOGRAPHS] = [
    rgb(255, 140, 30),
    rgb(60, 160, 255),
    rgb(90, 210, 90),
    rgb(220, 90, 220),
];

pub(super) struct Scene {
    pub(super) g: LineGeometry,
    pub(super) k: f64,
}

impl Scene {
    pub(super) fn new(g: LineGeometry, k: f64) -> Result<Scene> {
        let n = g.node_x_m.len();
        if n < 2 || g.contact_wire_z_m.len() != n || g.messenger_z_m.len() != n {
            return Err(Error::Record(format!(
                "line geometry: {} nodes, {} contact-wire and {} messenger heights (need ≥ 2, all equal)",
                n,
                g.contact_wire_z_m.len(),
                g.messenger_z_m.len()
            )));
        }
        if g.node_x_m.windows(2).any(|w| w[1] < w[0]) {
            return Err(Error::Record(
                "line geometry: node_x_m is not sorted".into(),
            ));
        }
        if let Some(&d) = g.dropper_node.iter().find(|&&d| d >= n) {
            return Err(Error::Record(format!(
                "line geometry: dropper node {d} out of range (nodes: {n})"
            )));
        }
        if let Some(&s) = g.pantograph_stages.iter().find(|&&s| s > MAX_STAGES) {
            return Err(Error::Record(format!(
                "line geometry: a pantograph with {s} stages (at most {MAX_STAGES})"
            )));
        }
        if !(k.is_finite() && k > 0.0) {
            return Err(Error::input(
                "--exaggerate",
                format!("{k} is not allowed: the display scale must be finite and > 0"),
            ));
        }
        Ok(Scene { g, k })
    }

    pub(super) fn pantograph_count(&self) -> usize {
        self.g.pantograph_stages.len().clamp(1, MAX_PANTOGRAPHS)
    }

    pub(super) fn interp(&self, z: &[f64], x: f64) -> f64 {
        let xs = &self.g.node_x_m;
        let i = xs.partition_point(|&v| v <= x);
        if i == 0 {
            return z[0];
        }
        if i >= xs.len() {
            return z[xs.len() - 1];
        }
        let (x0, x1) = (xs[i - 1], xs[i]);
        let s = if x1 > x0 { (x - x0) / (x1 - x0) } else { 0.0 };
        z[i - 1] + s * (z[i] - z[i - 1])
    }

    pub(super) fn zc(&self, x: f64) -> f64 {
        self.interp(&self.g.contact_wire_z_m, x)
    }

    pub(super) fn zm(&self, x: f64) -> f64 {
        self.interp(&self.g.messenger_z_m, x)
    }

    /// Node range within [x0, x1].
    pub(super) fn node_range(&self, x0: f64, x1: f64) -> std::ops::Range<usize> {
        let xs = &self.g.node_x_m;
        xs.partition_point(|&v| v < x0)..xs.partition_point(|&v| v <= x1)
    }

    pub(super) fn wire(
        &self,
        z: &[f64],
        disp: Option<&[f64]>,
        range: std::ops::Range<usize>,
        at: Place,
    ) -> Vec<[f32; 3]> {
        let xs = &self.g.node_x_m;
        range
            .map(|i| {
                let w = disp.and_then(|d| d.get(i)).copied().unwrap_or(0.0);
                [at.x(xs[i]), 0.0, (z[i] + self.k * w) as f32]
            })
            .collect()
    }

    /// Whether the line has several tension sections (each drawn wire by wire).
    pub(super) fn sectioned(&self) -> bool {
        !self.g.section_wires.is_empty()
    }

    /// Number of tension sections drawn wire by wire (0 on a line of one section).
    pub(super) fn section_count(&self) -> usize {
        self.g
            .section_wires
            .iter()
            .map(|w| w.section + 1)
            .max()
            .unwrap_or(0)
    }

    /// The stretch of line of each overlap (m): where section k's contact wire and section
    /// k + 1's both run, from the later one's first node to the earlier one's last (the
    /// overlap's first and last support, where the wires are anchored). Empty on a line of
    /// one section.
    pub(super) fn overlap_ranges_m(&self) -> Vec<[f64; 2]> {
        let xs = &self.g.node_x_m;
        let span = |section: usize| {
            let w = &self
                .g
                .section_wires
                .get(self.section_wire(section, true)?)?
                .shape;
            let last = (w.first_node + w.z_m.len()).checked_sub(1)?;
            Some([*xs.get(w.first_node)?, *xs.get(last)?])
        };
        (1..self.section_count())
            .filter_map(|k| Some([span(k)?[0], span(k - 1)?[1]]))
            .collect()
    }

    /// Lateral position of tension section `section`'s wires in 3-D ([`SECTION_Y_M`]).
    pub(super) fn section_y(section: usize) -> f64 {
        if section.is_multiple_of(2) {
            -SECTION_Y_M
        } else {
            SECTION_Y_M
        }
    }

    /// Colour of a section wire (contact wire or messenger, even or odd section).
    pub(super) fn section_color(section: usize, contact_wire: bool) -> Color {
        match (contact_wire, section.is_multiple_of(2)) {
            (true, true) => COLOR_CONTACT,
            (true, false) => COLOR_CONTACT_ODD,
            (false, true) => COLOR_MESSENGER,
            (false, false) => COLOR_MESSENGER_ODD,
        }
    }

    /// Index in [`LineGeometry::section_wires`] of a section's contact wire or messenger.
    fn section_wire(&self, section: usize, contact_wire: bool) -> Option<usize> {
        self.g
            .section_wires
            .iter()
            .position(|w| w.section == section && w.contact_wire == contact_wire)
    }

    /// Height of section wire `k` at `node` (m) plus K × its displacement in `snap`, if the
    /// wire reaches the node.
    fn section_z(&self, k: usize, node: usize, snap: Option<&Snapshot>, scale: f64) -> Option<f64> {
        let w = &self.g.section_wires[k].shape;
        let j = node.checked_sub(w.first_node)?;
        let z = *w.z_m.get(j)?;
        let d = snap
            .and_then(|s| s.section_wires_m.get(k))
            .and_then(|d| d.get(j))
            .copied()
            .unwrap_or(0.0);
        Some(z + scale * d)
    }

    /// Every section's contact wires (`contact_wire`) or messengers within the node range,
    /// one strip each at its section's lateral position, with its colour; a wire that does
    /// not reach into the range is left out.
    pub(super) fn section_strips(
        &self,
        contact_wire: bool,
        snap: Option<&Snapshot>,
        range: &std::ops::Range<usize>,
        at: Place,
    ) -> (Vec<Vec<[f32; 3]>>, Vec<Color>) {
        let xs = &self.g.node_x_m;
        let mut strips = Vec::new();
        let mut colors = Vec::new();
        for (k, w) in self.g.section_wires.iter().enumerate() {
            if w.contact_wire != contact_wire {
                continue;
            }
            let first = w.shape.first_node;
            let nodes = first.max(range.start)..(first + w.shape.z_m.len()).min(range.end);
            if nodes.len() < 2 {
                continue;
            }
            let y = Self::section_y(w.section) as f32;
            strips.push(
                nodes
                    .filter_map(|i| {
                        let z = self.section_z(k, i, snap, self.k)?;
                        Some([at.x(xs[i]), y, z as f32])
                    })
                    .collect(),
            );
            colors.push(Self::section_color(w.section, contact_wire));
        }
        (strips, colors)
    }

    /// The side profile of every section's contact wires (`contact_wire`) or messengers: at
    /// most `max_points` points each, displacements × `scale`, with their colours.
    pub(super) fn section_profile(
        &self,
        contact_wire: bool,
        snap: Option<&Snapshot>,
        scale: f64,
        max_points: usize,
    ) -> (Vec<Vec<[f32; 2]>>, Vec<Color>) {
        let xs = &self.g.node_x_m;
        let mut strips = Vec::new();
        let mut colors = Vec::new();
        for (k, w) in self.g.section_wires.iter().enumerate() {
            if w.contact_wire != contact_wire || w.shape.z_m.is_empty() {
                continue;
            }
            let (first, n) = (w.shape.first_node, w.shape.z_m.len());
            let stride = n.div_ceil(max_points.max(1)).max(1);
            strips.push(
                (0..n)
                    .step_by(stride)
                    .chain((!(n - 1).is_multiple_of(stride)).then_some(n - 1))
                    .filter_map(|j| {
                        let z = self.section_z(k, first + j, snap, scale)?;
                        Some(profile_xy(xs[first + j], z))
                    })
                    .collect(),
            );
            colors.push(Self::section_color(w.section, contact_wire));
        }
        (strips, colors)
    }

    /// A dropper's two ends on a line of several sections: (top z, bottom z, y), the top on
    /// the wire it hangs from (a stitch wire, or its section's messenger), the bottom on its
    /// own section's contact wire ([`LineGeometry::dropper_section`]); both with
    /// displacements × `scale`.
    pub(super) fn section_dropper(
        &self,
        j: usize,
        snap: Option<&Snapshot>,
        scale: f64,
    ) -> Option<(f64, f64, f64)> {
        let g = &self.g;
        let node = *g.dropper_node.get(j)?;
        let section = g.dropper_section.get(j).copied().unwrap_or(0);
        let cw = self.section_wire(section, true)?;
        let mw = self.section_wire(section, false)?;
        let bottom = self.section_z(cw, node, snap, scale)?;
        let top = match self.stitch_dropper_top(j, snap, scale) {
            Some(top) => top,
            None => {
                let m0 = self.section_z(mw, node, None, 0.0)?;
                let m = self.section_z(mw, node, snap, scale)?;
                g.dropper_top_z_m.get(j).copied().unwrap_or(m0) + (m - m0)
            }
        };
        Some((top, bottom, Self::section_y(section)))
    }

    /// Dropper strips (messenger end, contact-wire end) within the node range.
    pub(super) fn droppers(
        &self,
        snap: Option<&Snapshot>,
        range: &std::ops::Range<usize>,
        at: Place,
    ) -> (Vec<[[f32; 3]; 2]>, Vec<Color>) {
        let g = &self.g;
        let mut strips = Vec::new();
        let mut colors = Vec::new();
        for (j, &i) in g.dropper_node.iter().enumerate() {
            if !range.contains(&i) {
                continue;
            }
            if self.sectioned() {
                let x = at.x(g.node_x_m[i]);
                let slack = snap.and_then(|s| s.dropper_slack.get(j).copied());
                if let Some((top, bottom, y)) = self.section_dropper(j, snap, self.k) {
                    let y = y as f32;
                    strips.push([[x, y, top as f32], [x, y, bottom as f32]]);
                    colors.push(if slack == Some(true) {
                        COLOR_SLACK
                    } else {
                        COLOR_DROPPER
                    });
                }
                continue;
            }
            let (wc, slack) = match snap {
                Some(s) => (
                    s.contact_wire_m.get(i).copied().unwrap_or(0.0),
                    s.dropper_slack.get(j).copied().unwrap_or(false),
                ),
                None => (0.0, false),
            };
            let x = at.x(g.node_x_m[i]);
            // the top on the wire it hangs from: a stitch wire or the messenger
            let top = self.dropper_top(j, snap, self.k);
            strips.push([
                [x, 0.0, top as f32],
                [x, 0.0, (g.contact_wire_z_m[i] + self.k * wc) as f32],
            ]);
            colors.push(if slack { COLOR_SLACK } else { COLOR_DROPPER });
        }
        (strips, colors)
    }

    /// Mast and cantilever of a support at x.
    pub(super) fn support(&self, xs: f64, at: Place) -> Vec<[f32; 3]> {
        let (zc, zm) = (self.zc(xs), self.zm(xs));
        let top = zm.max(zc) + 0.6;
        let x = at.x(xs);
        let y = MAST_Y_M as f32;
        vec![
            [x, y, 0.0],
            [x, y, top as f32],
            [x, 0.0, zm as f32],
            [x, 0.0, zc as f32],
            [x, y, (zc - 0.3) as f32],
        ]
    }

    /// Display geometry of one pantograph: head centre, lower-stage centres, frame polyline,
    /// contact point.
    pub(super) fn pantograph(&self, i: usize, p: &PantographState, at: Place) -> PantographPose {
        self.pantograph_drawn(i, p, at, None)
    }

    /// Head–wire separation under pantograph `p` (m, ≥ 0; 0 while in contact): the wire's
    /// displacement from its static shape minus the head's, both in one datum.
    pub(super) fn gap_m(p: &PantographState) -> f64 {
        (p.wire_displacement_m - (p.stage_displacement_m[0] - p.static_contact_wire_m)).max(0.0)
    }

    /// Close-up drawing: the thin head's top sits [`GAP_SCALE`] × gap below the contact
    /// point on the (K-exaggerated) wire, so a separation of 1 mm is a 50 cm gap.
    pub(super) fn closeup_pantograph(
        &self,
        i: usize,
        p: &PantographState,
        at: Place,
    ) -> PantographPose {
        self.pantograph_drawn(i, p, at, Some(GAP_SCALE))
    }

    fn pantograph_drawn(
        &self,
        i: usize,
        p: &PantographState,
        at: Place,
        gap_scale: Option<f64>,
    ) -> PantographPose {
        let stages = self
            .g
            .pantograph_stages
            .get(i)
            .copied()
            .unwrap_or(1)
            .clamp(1, p.stage_displacement_m.len());
        let z0 = self.zc(p.x_m);
        let k = self.k;
        let x = at.x(p.x_m);
        // Stage displacements are elevations from the reference (the wire's height at the
        // supports); the drawing's baseline z0 is the static wire under the head, so each stage
        // is drawn by its displacement from that static height (one datum with the wire).
        let rel = |j: usize| p.stage_displacement_m[j] - p.static_contact_wire_m;
        let (head_top, half) = match gap_scale {
            None => (
                z0 + k * rel(0).min(p.wire_displacement_m),
                HEAD_HALF_SIZE[2],
            ),
            Some(g) => (
                z0 + k * p.wire_displacement_m - g * Self::gap_m(p),
                CLOSEUP_HEAD_HALF_SIZE[2],
            ),
        };
        let head = [x, 0.0, (head_top - half as f64) as f32];
        // Lower stages zig-zag along x like the knees of a pantograph arm.
        let mut lower = [[0.0f32; 3]; MAX_STAGES - 1];
        for j in 1..stages {
            let z = z0 - STAGE_OFFSET_M * j as f64 + k * rel(j);
            let off = if j % 2 == 1 { 0.35 } else { -0.35 };
            lower[j - 1] = [x + off, 0.0, z as f32];
        }
        let roof = z0 - STAGE_OFFSET_M * stages as f64 - 0.1;
        // The frame: roof, the lower stages from the bottom up, the head's underside.
        let mut frame = [[0.0f32; 3]; MAX_STAGES + 1];
        frame[0] = [x - 0.9, 0.0, roof as f32];
        for (f, l) in frame[1..stages]
            .iter_mut()
            .zip(lower[..stages - 1].iter().rev())
        {
            *f = *l;
        }
        frame[stages] = [x, 0.0, head[2] - half];
        let contact = [x, 0.0, (z0 + k * p.wire_displacement_m) as f32];
        PantographPose {
            head,
            stages,
            lower,
            frame,
            contact,
            in_contact: p.contact_force_n > 0.0,
        }
    }
}

/// Where geometry is drawn: x' = (x − dx) × sx.
#[derive(Clone, Copy)]
pub(super) struct Place {
    pub(super) dx: f64,
    pub(super) sx: f64,
}

pub(super) const WORLD: Place = Place { dx: 0.0, sx: 1.0 };

impl Place {
    pub(super) fn closeup(x_head: f64) -> Place {
        Place {
            dx: x_head,
            sx: CLOSEUP_X_SCALE,
        }
    }

    pub(super) fn x(self, x: f64) -> f32 {
        ((x - self.dx) * self.sx) as f32
    }
}

/// One pantograph drawn at one step: fixed-size arrays (no allocation a step), the first
/// `stages - 1` lower stages and `stages + 1` frame points in use.
pub(super) struct PantographPose {
    pub(super) head: [f32; 3],
    /// Stages drawn (1..=[`MAX_STAGES`]): the head and `stages - 1` lower ones.
    stages: usize,
    lower: [[f32; 3]; MAX_STAGES - 1],
    frame: [[f32; 3]; MAX_STAGES + 1],
    pub(super) contact: [f32; 3],
    pub(super) in_contact: bool,
}

impl PantographPose {
    /// The lower stages' centres, top down.
    pub(super) fn lower(&self) -> &[[f32; 3]] {
        &self.lower[..self.stages - 1]
    }

    /// The frame strip: roof, the lower stages from the bottom up, the head's underside.
    pub(super) fn frame(&self) -> &[[f32; 3]] {
        &self.frame[..self.stages + 1]
    }
}

pub(super) fn ns(t_s: f64) -> i64 {
    (t_s * 1e9).round() as i64
}

pub(super) fn mm(x_m: f64) -> i64 {
    (x_m * 1e3).round() as i64
}

pub(super) fn fmt_k(k: f64) -> String {
    let s = format!("{k:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// Pantographs are numbered from 1 everywhere (report, CSV, JSON, viewer): index 0 is "P1".
pub(super) fn pan_label(i: usize) -> String {
    format!("P{}", i + 1)
}

/// Entity-path segment of pantograph index `i` (0-based): `p1`, `p2`, ...
pub(super) fn pan_path(i: usize) -> String {
    format!("p{}", i + 1)
}

impl Scene {
    /// Node nearest to every support (for the uplift at each support).
    pub(super) fn support_nodes(&self) -> Vec<usize> {
        let xs = &self.g.node_x_m;
        self.g
            .support_x_m
            .iter()
            .map(|&x| {
                let i = xs.partition_point(|&v| v < x).min(xs.len() - 1);
                if i > 0 && (xs[i - 1] - x).abs() < (xs[i] - x).abs() {
                    i - 1
                } else {
                    i
                }
            })
            .collect()
    }

    /// Whether x lies in the analysis window (the report's test: start inside [a, b]).
    pub(super) fn in_window(&self, x: f64) -> bool {
        let [a, b] = self.g.analysis_window_m;
        x >= a && x <= b
    }
}

/// 2-D side profile coordinates of (x, z): x' = x × PROFILE_X_SCALE, y' = −(z − z0) × scale
/// (the 2-D view's y points down).
pub(super) fn profile_xy(x: f64, z: f64) -> [f32; 2] {
    [
        (x * PROFILE_X_SCALE) as f32,
        (-(z - PROFILE_Z0_M) * PROFILE_Z_SCALE) as f32,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::tests::geometry;

    #[test]
    fn heights_follow_the_wire() {
        let s = Scene::new(geometry(), 10.0).unwrap();
        assert!((s.zc(7.25) - 5.3).abs() < 1e-12);
        let mut p = PantographState {
            x_m: 10.0,
            wire_displacement_m: 0.05,
            ..Default::default()
        };
        p.stage_displacement_m[0] = 0.06; // penetrating: the head sits under the wire
        let pose = s.pantograph(0, &p, WORLD);
        let top = pose.head[2] + HEAD_HALF_SIZE[2];
        assert!((top - (5.3 + 10.0 * 0.05) as f32).abs() < 1e-5);
        p.stage_displacement_m[0] = 0.0; // separated: a gap of K × 5 cm
        let pose = s.pantograph(0, &p, WORLD);
        let top = pose.head[2] + HEAD_HALF_SIZE[2];
        assert!((top - 5.3).abs() < 1e-5);
        assert_eq!(pose.lower().len(), 2);
        assert_eq!(pose.frame().len(), 4);
        assert_eq!(
            pose.frame()[1],
            pose.lower()[1],
            "the frame climbs from the lowest stage"
        );
        let near = Place::closeup(10.0);
        assert_eq!(near.x(10.0), 0.0);
        assert!((near.x(40.0) - (30.0 * CLOSEUP_X_SCALE) as f32).abs() < 1e-6);
    }

    /// On a presagged line the head (an elevation from the support height) rides on the wire
    /// (static sag + displacement): drawn under the wire, not K × the sag below it.
    #[test]
    fn the_head_rides_on_a_presagged_wire() {
        let s = Scene::new(geometry(), 20.0).unwrap();
        let sag = -0.055;
        let mut p = PantographState {
            x_m: 10.0,
            wire_displacement_m: 0.01,
            static_contact_wire_m: sag,
            contact_force_n: 100.0,
            ..Default::default()
        };
        p.stage_displacement_m[0] = sag + 0.01 + 100.0 / 50_000.0; // in contact: P/k_c above
        let pose = s.pantograph(0, &p, WORLD);
        let top = pose.head[2] + HEAD_HALF_SIZE[2];
        let wire = s.zc(10.0) + 20.0 * 0.01;
        assert!(
            (top as f64 - wire).abs() < 1e-4,
            "head top {top}, wire {wire}"
        );
    }

    /// In the close-up the gap is drawn GAP_SCALE times: 1 mm of separation puts the head's
    /// top GAP_SCALE mm below the contact point on the (K-exaggerated) wire; in contact the
    /// head touches the wire.
    #[test]
    fn closeup_gap_is_magnified_by_its_own_factor() {
        let s = Scene::new(geometry(), 20.0).unwrap();
        let mut p = PantographState {
            x_m: 10.0,
            wire_displacement_m: 0.02,
            static_contact_wire_m: -0.01,
            ..Default::default()
        };
        p.stage_displacement_m[0] = -0.01 + 0.02 - 0.001; // 1 mm below the wire
        assert!((Scene::gap_m(&p) - 0.001).abs() < 1e-12);
        let pose = s.closeup_pantograph(0, &p, Place::closeup(10.0));
        let top = (pose.head[2] + CLOSEUP_HEAD_HALF_SIZE[2]) as f64;
        assert!(((pose.contact[2] as f64 - top) - GAP_SCALE * 0.001).abs() < 1e-5);
        assert!((pose.contact[2] as f64 - (s.zc(10.0) + 20.0 * 0.02)).abs() < 1e-5);
        p.stage_displacement_m[0] = -0.01 + 0.02 + 0.0002; // penetrating: in contact
        p.contact_force_n = 100.0;
        let pose = s.closeup_pantograph(0, &p, Place::closeup(10.0));
        let top = pose.head[2] + CLOSEUP_HEAD_HALF_SIZE[2];
        assert!((pose.contact[2] - top).abs() < 1e-5);
        assert!(pose.in_contact);
    }
}
