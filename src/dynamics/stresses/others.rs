//! The wires the running pair does not read: every stitch wire, and on a line of several
//! tension sections the stretch of each section's contact wire and messenger that is out of
//! running (from the middle of an overlap to the wire's anchor). Each is read on its own
//! nodes ([`WireSections::on_wire`]) at the same kind of sections as the running pair: its
//! nodes that carry a point load (dropper clamps, supports and the overlap's arms, a stitch
//! wire's clamps) and, on a contact wire the head touches, the nodes near the head and the
//! contact point, with the kink of the force this wire carries (its share of the head's).

use super::sections::WireSections;
use super::{ContactSection, HeadTerms, WINDOW, contact_kappa};
use crate::catenary::{Catenary, MAX_WIRES_AT_HEAD, WireRole};

/// Which of the report's wires a mesh wire counts as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Family {
    ContactWire,
    Messenger,
    Stitch,
}

/// One wire out of running (all of it, or the stretches of it): its sections and extremes,
/// lane-interleaved (`[i·K + l]`, i the node's index on the wire).
#[derive(Clone)]
pub(super) struct OtherWire {
    pub(super) family: Family,
    /// Index in [`Catenary::wires`].
    pub(super) index: usize,
    pub(super) first_node: usize,
    pub(super) sections: WireSections,
    /// Per node of the wire, whether it is read here (out of running).
    pub(super) out_of_running: Vec<bool>,
    /// The nodes read every step (line numbering, ascending): the point loads out of
    /// running, or every node out of running in the every-node mode.
    pub(super) load_nodes: Vec<u32>,
    pub(super) every: Vec<u32>,
    pub(super) kappa_max: Vec<f64>,
    pub(super) kappa_min: Vec<f64>,
    /// The contact point's section on this wire (contact wires only; no spans else).
    pub(super) contact: ContactSection,
}

impl OtherWire {
    /// Every wire of `cat` with nodes out of running, one lane; `load_nodes` the line's
    /// point-load nodes (ascending), `speed_mps` the run's (for the contact force's kink).
    pub(super) fn all(
        cat: &Catenary,
        load_nodes: &[u32],
        spans: usize,
        speed_mps: f64,
    ) -> Vec<OtherWire> {
        let mut out = Vec::new();
        for (index, mw) in cat.wires.iter().enumerate() {
            let (family, running) = match mw.role {
                WireRole::ContactWire => (Family::ContactWire, Some(0)),
                WireRole::Messenger => (Family::Messenger, Some(1)),
                WireRole::Stitch { .. } => (Family::Stitch, None),
            };
            let out_of_running: Vec<bool> = (mw.first_node..=mw.last_node)
                .map(|j| running.is_none_or(|o| cat.running_wire_at_node(j) + o != index))
                .collect();
            if !out_of_running.iter().any(|&b| b) {
                continue;
            }
            let every: Vec<u32> = (mw.first_node..=mw.last_node)
                .filter(|&j| out_of_running[j - mw.first_node])
                .map(|j| j as u32)
                .collect();
            let load: Vec<u32> = every
                .iter()
                .copied()
                .filter(|j| load_nodes.binary_search(j).is_ok())
                .collect();
            let contact = family == Family::ContactWire;
            let sections = WireSections::on_wire(cat, index, if contact { speed_mps } else { 0.0 });
            let kappa: Vec<f64> = sections.nodes.iter().map(|n| n.kappa_static).collect();
            out.push(OtherWire {
                family,
                index,
                first_node: mw.first_node,
                sections,
                out_of_running,
                load_nodes: load,
                every,
                kappa_min: kappa.clone(),
                kappa_max: kappa,
                contact: ContactSection::new(if contact { spans } else { 0 }),
            });
        }
        out
    }

    /// One step for K lanes: the point loads (or every node), the nodes near each head the
    /// wire is touched by, and its contact points. `forces[h][s]`: head h's force on the
    /// wire of its slot s (`heads[h].wires[s]`).
    #[inline(always)]
    pub(super) fn update<const K: usize>(
        &mut self,
        u: &[[f64; K]],
        a: &[[f64; K]],
        heads: &[HeadTerms],
        forces: &[[[f64; K]; MAX_WIRES_AT_HEAD]],
        every_node: bool,
    ) {
        let nodes = if every_node {
            std::mem::take(&mut self.every)
        } else {
            std::mem::take(&mut self.load_nodes)
        };
        for &j in &nodes {
            self.fold_node::<K>(j as usize, u, a, heads, forces);
        }
        if every_node {
            self.every = nodes;
        } else {
            self.load_nodes = nodes;
        }
        if self.family != Family::ContactWire {
            return;
        }
        for (h, hd) in heads.iter().enumerate() {
            let Some(slot) = hd.slot_of(self.index) else {
                continue;
            };
            if !every_node {
                let last = self.first_node + self.out_of_running.len();
                for j in hd.lo.max(self.first_node)..(hd.lo + WINDOW).min(last) {
                    if self.out_of_running[j - self.first_node] {
                        self.fold_node::<K>(j, u, a, heads, forces);
                    }
                }
            }
            // the contact point, where the head touches this wire out of running (slot 0
            // is the wire in running, whose contact point the running pair reads)
            if slot > 0 {
                self.fold_contact::<K>(h, u, a, heads, forces);
            }
        }
    }

    /// Node `j` (line numbering): its curvature, with the kinks of the forces on this wire
    /// near it, into its extremes.
    #[inline(always)]
    fn fold_node<const K: usize>(
        &mut self,
        j: usize,
        u: &[[f64; K]],
        a: &[[f64; K]],
        heads: &[HeadTerms],
        forces: &[[[f64; K]; MAX_WIRES_AT_HEAD]],
    ) {
        let i = j - self.first_node;
        let mut kap = self.sections.node_kappa::<K>(i, u, a);
        if self.family == Family::ContactWire {
            for (hd, p) in heads.iter().zip(forces) {
                if !hd.on_line || j < hd.lo || j >= hd.lo + WINDOW {
                    continue;
                }
                let Some(s) = hd.slot_of(self.index) else {
                    continue;
                };
                // the window's terms are those of the wire in running: the line's contact
                // wires are alike and share the mesh (they would differ only at this wire's
                // own ends, its anchors, raised out of the head's reach: no force there)
                let g = hd.at_node[j - hd.lo];
                for l in 0..K {
                    kap[l] += g * p[s][l];
                }
            }
        }
        for (l, &kl) in kap.iter().enumerate() {
            let m = &mut self.kappa_max[i * K + l];
            *m = m.max(kl);
            let n = &mut self.kappa_min[i * K + l];
            *n = n.min(kl);
        }
    }

    /// Head `h`'s contact point on this wire, into its span's extremes.
    #[inline(always)]
    fn fold_contact<const K: usize>(
        &mut self,
        h: usize,
        u: &[[f64; K]],
        a: &[[f64; K]],
        heads: &[HeadTerms],
        forces: &[[[f64; K]; MAX_WIRES_AT_HEAD]],
    ) {
        let hd = &heads[h];
        let Some(e) = hd
            .element
            .checked_sub(self.first_node)
            .filter(|&e| e < self.sections.element_dofs.len())
        else {
            return;
        };
        let kap = contact_kappa::<K>(hd, &self.sections, e, self.index, (u, a), heads, forces);
        self.contact.fold::<K>(hd.span, hd.x_m, &kap);
    }
}
