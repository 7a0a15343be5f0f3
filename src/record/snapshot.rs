//! Wire snapshots: the deformed wires and droppers of the whole line (3-D and side profile),
//! the close-up around every pantograph, the dropper forces and the uplift at every support,
//! kept as rows (`snapshot_rows.rs`) and sent as columns every [`SNAPSHOT_BLOCK`] snapshots.

use std::sync::Arc;

use crate::frames::{MAX_PANTOGRAPHS, Snapshot};

use super::logger::Logger;
use super::scene::*;
use super::snapshot_rows::{Closeup, SNAPSHOT_BLOCK};

impl Logger {
    pub(super) fn snapshot(&mut self, s: &Snapshot) {
        self.outcome.snapshots += 1;
        let scene = Arc::clone(&self.scene);
        let g = &scene.g;
        let t = ns(s.time_s);
        let d = self
            .last_step
            .map(|f| mm(f.pantographs[0].x_m))
            .or(self.outcome.last_distance_mm)
            .unwrap_or(0);
        let all = 0..g.node_x_m.len();
        let pk = PROFILE_DISP_SCALE;
        // The profile is ~1 000 px wide: at most PROFILE_MAX_POINTS points per wire.
        let n = g.node_x_m.len();
        let stride = n.div_ceil(PROFILE_MAX_POINTS).max(1);
        let prof = |z: &[f64], w: &[f64]| -> Vec<[f32; 2]> {
            (0..n)
                .step_by(stride)
                .chain((!(n - 1).is_multiple_of(stride)).then_some(n - 1))
                .map(|i| profile_xy(g.node_x_m[i], z[i] + pk * w.get(i).copied().unwrap_or(0.0)))
                .collect()
        };
        let rows = &mut self.snapshot_rows;
        rows.times.push(t);
        rows.dists.push(d);
        if scene.sectioned() {
            for (contact, strips) in [(true, &mut rows.contact_wire), (false, &mut rows.messenger)]
            {
                let (w, c) = scene.section_strips(contact, Some(s), &all, WORLD);
                strips.push(w);
                strips.colors.extend(c);
            }
            for (contact, strips) in [
                (true, &mut rows.profile_contact_wire),
                (false, &mut rows.profile_messenger),
            ] {
                let (w, c) = scene.section_profile(contact, Some(s), pk, PROFILE_MAX_POINTS);
                strips.push(w);
                strips.colors.extend(c);
            }
            rows.profile_droppers
                .push((0..g.dropper_node.len()).filter_map(|j| {
                    let (top, bottom, _) = scene.section_dropper(j, Some(s), pk)?;
                    let x = g.node_x_m[g.dropper_node[j]];
                    Some([profile_xy(x, top), profile_xy(x, bottom)])
                }));
            rows.profile_droppers.colors.extend(
                (0..g.dropper_node.len())
                    .filter(|&j| scene.section_dropper(j, None, 0.0).is_some())
                    .map(|j| match s.dropper_slack.get(j) {
                        Some(true) => COLOR_SLACK,
                        _ => COLOR_DROPPER,
                    }),
            );
            let (strips, colors) = scene.droppers(Some(s), &all, WORLD);
            rows.droppers.push(strips);
            rows.droppers.colors.extend(colors);
        } else {
            rows.contact_wire.push([scene.wire(
                &g.contact_wire_z_m,
                Some(&s.contact_wire_m),
                all.clone(),
                WORLD,
            )]);
            rows.messenger.push([scene.wire(
                &g.messenger_z_m,
                Some(&s.messenger_m),
                all.clone(),
                WORLD,
            )]);
            let (strips, colors) = scene.droppers(Some(s), &all, WORLD);
            rows.droppers.push(strips);
            rows.droppers.colors.extend(colors);
            rows.profile_contact_wire
                .push([prof(&g.contact_wire_z_m, &s.contact_wire_m)]);
            rows.profile_messenger
                .push([prof(&g.messenger_z_m, &s.messenger_m)]);
            rows.profile_droppers
                .push(g.dropper_node.iter().enumerate().map(|(j, &n)| {
                    let wc = s.contact_wire_m.get(n).copied().unwrap_or(0.0);
                    [
                        profile_xy(g.node_x_m[n], scene.dropper_top(j, Some(s), pk)),
                        profile_xy(g.node_x_m[n], g.contact_wire_z_m[n] + pk * wc),
                    ]
                }));
            rows.profile_droppers.colors.extend(
                s.dropper_slack
                    .iter()
                    .map(|&slack| if slack { COLOR_SLACK } else { COLOR_DROPPER }),
            );
        }
        if scene.stitched() {
            rows.stitch_wires
                .push(scene.stitch_strips(Some(s), &all, WORLD));
            rows.profile_stitch_wires
                .push(scene.stitch_profile(Some(s), pk, stride));
        }
        // Dropper forces (slack = 0 N), now as bars and kept for the map at the end.
        rows.dropper_forces.push(s.dropper_force_n.clone());
        // Uplift at every support (mm), one series each.
        let supports = self.support_nodes.len();
        rows.uplift_mm.resize_with(supports, Vec::new);
        for (j, &node) in self.support_nodes.iter().enumerate() {
            rows.uplift_mm[j].push(s.contact_wire_m.get(node).copied().unwrap_or(0.0) * 1e3);
        }
        self.dropper_rows.push(s.dropper_force_n.clone());
        self.dropper_times.push(t);
        self.dropper_slack.push(s.dropper_slack.clone());

        // One close-up per pantograph, in coordinates relative to its contact point.
        if let Some(step) = self.last_step {
            let count = step
                .pantograph_count
                .clamp(1, MAX_PANTOGRAPHS)
                .min(self.pans_len());
            for i in 0..count {
                self.closeup_snapshot(s, i, step.pantographs[i].x_m, (t, d));
            }
        }
        if self.snapshot_rows.len() >= SNAPSHOT_BLOCK {
            self.flush_snapshots();
        }
    }

    /// The wires, droppers and supports within ±[`CLOSEUP_HALF_WIDTH_M`] of pantograph `i`.
    fn closeup_snapshot(&mut self, s: &Snapshot, i: usize, xh: f64, (t, d): (i64, i64)) {
        let scene = Arc::clone(&self.scene);
        let g = &scene.g;
        let h = CLOSEUP_HALF_WIDTH_M;
        let range = scene.node_range(xh - h, xh + h);
        let near = Place::closeup(xh);
        let rows = &mut self.snapshot_rows.closeups;
        rows.resize_with(rows.len().max(i + 1), Closeup::default);
        let c = &mut rows[i];
        c.times.push(t);
        c.dists.push(d);
        if scene.sectioned() {
            for (contact, strips) in [(true, &mut c.contact_wire), (false, &mut c.messenger)] {
                let (w, colors) = scene.section_strips(contact, Some(s), &range, near);
                strips.push(w);
                strips.colors.extend(colors);
            }
            let (strips, colors) = scene.droppers(Some(s), &range, near);
            c.droppers.push(strips);
            c.droppers.colors.extend(colors);
            let mut undeformed = scene.section_strips(true, None, &range, near).0;
            undeformed.extend(scene.section_strips(false, None, &range, near).0);
            undeformed.extend(scene.stitch_strips(None, &range, near));
            c.undeformed.push(undeformed);
        } else {
            c.contact_wire.push([scene.wire(
                &g.contact_wire_z_m,
                Some(&s.contact_wire_m),
                range.clone(),
                near,
            )]);
            c.messenger.push([scene.wire(
                &g.messenger_z_m,
                Some(&s.messenger_m),
                range.clone(),
                near,
            )]);
            let (strips, colors) = scene.droppers(Some(s), &range, near);
            c.droppers.push(strips);
            c.droppers.colors.extend(colors);
            let mut undeformed = vec![
                scene.wire(&g.contact_wire_z_m, None, range.clone(), near),
                scene.wire(&g.messenger_z_m, None, range.clone(), near),
            ];
            undeformed.extend(scene.stitch_strips(None, &range, near));
            c.undeformed.push(undeformed);
        }
        if scene.stitched() {
            c.stitch_wires
                .push(scene.stitch_strips(Some(s), &range, near));
        }
        let supports: Vec<(usize, f64)> = g
            .support_x_m
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, x)| (x - xh).abs() <= h)
            .collect();
        c.supports
            .push(supports.iter().map(|&(_, x)| scene.support(x, near)));
        c.supports
            .labels
            .extend(supports.iter().map(|&(j, _)| format!("M{}", j + 1)));
    }
}
