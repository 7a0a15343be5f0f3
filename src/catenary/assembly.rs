//! Assembly of the catenary: the mesh and its DOF numbering, where supports and droppers sit,
//! the wire element matrices summed into the stiffness `K` and the wire mass, the springs of
//! supports and droppers, the constant lumped masses, and the mass-like damping.
//!
//! Everything here is linear in the number of elements: matrices are kept as triplets.

use super::{Dropper, FIXED, MeshWire, Support, WireEnds, WireRole, contact_wire_of};
use crate::case::{Case, Damping, GRAVITY, SectionGeometry, Wire};
use crate::catenary::MassDamping;
use crate::catenary::element::{self as fem, Mat4};
use crate::linalg::Triplets;
use crate::{Error, Result};

/// Nodes at `x = i·h` shared by every wire; each wire is a beam over a node range with two
/// DOFs (w, θ) per node, numbered station by station and, within a station, wire by wire in
/// the order of [`Mesh::wires`] (see [`number_dofs`]).
pub(super) struct Mesh {
    pub h: f64,
    /// Node of every support, the anchors included (`spans + 1`, from node 0).
    pub support_nodes: Vec<usize>,
    pub n_el: usize,
    pub node_x_m: Vec<f64>,
    /// The wires: each tension section's contact wire and messenger (section k's at `2k`,
    /// `2k + 1`; a simple catenary's over the whole line), then the stitch wires.
    pub wires: Vec<MeshWire>,
    pub n_free: usize,
    /// The tension sections (one on a line without overlaps).
    pub sections: Vec<SectionGeometry>,
    /// Section in running over each element (see [`super::Catenary::running_section`]).
    pub running_section: Vec<u16>,
}

impl Mesh {
    pub fn new(case: &Case) -> Result<Mesh> {
        let l = &case.line;
        let h = l.element_length_m;
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::Statics(format!(
                "line.element_length_m = {h} m: the mesh needs a finite, positive element length"
            )));
        }
        let span_elements = case.span_elements();
        let fewest = span_elements.iter().copied().min().unwrap_or(0);
        if span_elements.is_empty() || fewest < 2 {
            return Err(Error::Statics(format!(
                "{} span(s), the shortest of {fewest} elements: the mesh needs at least one span of at least two elements (line.spans, the span lengths / line.element_length_m)",
                span_elements.len()
            )));
        }
        let mut support_nodes = Vec::with_capacity(span_elements.len() + 1);
        support_nodes.push(0usize);
        let mut n_el = Some(0usize);
        for &e in &span_elements {
            n_el = n_el.and_then(|n| n.checked_add(e));
            support_nodes.push(n_el.unwrap_or(0));
        }
        let n_nodes = n_el.and_then(|n| n.checked_add(1));
        let too_many = || {
            Error::Statics(format!(
                "{} spans: too many DOFs to number (line.spans, line.element_length_m)",
                span_elements.len()
            ))
        };
        let (n_el, n_nodes) = match (n_el, n_nodes) {
            (Some(e), Some(n)) if n.checked_mul(4).is_some_and(|d| d < FIXED as usize) => (e, n),
            _ => return Err(too_many()),
        };
        let node_x_m: Vec<f64> = (0..n_nodes).map(|i| i as f64 * h).collect();
        let sections = case.sections();
        if sections
            .iter()
            .any(|s| s.last_support >= support_nodes.len() || s.first_support >= s.last_support)
        {
            return Err(Error::Statics(
                "the tension sections do not fit the line's spans (line.tension_section)".into(),
            ));
        }
        let mut wires = Vec::with_capacity(2 * sections.len());
        for (k, sec) in sections.iter().enumerate() {
            let (a, b) = (
                support_nodes[sec.first_support],
                support_nodes[sec.last_support],
            );
            let rise = [
                sec.raise_at(sec.first_support),
                sec.raise_at(sec.last_support),
            ];
            let mut wire = |role: WireRole, wire: &Wire| {
                wires.push(MeshWire {
                    role,
                    section: k,
                    first_node: a,
                    last_node: b,
                    ends: WireEnds::Anchored,
                    reference_rise_m: rise,
                    wire: wire.clone(),
                    dofs: Vec::new(),
                })
            };
            wire(WireRole::ContactWire, &case.contact_wire);
            wire(WireRole::Messenger, &case.messenger_wire);
        }
        let stitch = super::stitch::stitch_wires(case, &sections, &support_nodes, &wires, h)?;
        wires.extend(stitch);
        let n_free = number_dofs(&mut wires, n_nodes).ok_or_else(too_many)?;
        let running_section = running_sections(&sections, &support_nodes, n_el);
        Ok(Mesh {
            h,
            support_nodes,
            n_el,
            node_x_m,
            wires,
            n_free,
            sections,
            running_section,
        })
    }

    /// Free index of (node, local DOF) of the first section's contact wire or messenger
    /// (`CW_W` …), or None where fixed.
    #[cfg(test)]
    pub fn dof(&self, node: usize, local: usize) -> Option<usize> {
        self.wires[local / 2].dof(node, local % 2)
    }

    /// Free DOFs of section `k`'s contact wire and messenger `w` at an interior node.
    fn interior(&self, k: usize, node: usize) -> Result<(usize, usize)> {
        let c = contact_wire_of(k);
        match (self.wires[c].dof(node, 0), self.wires[c + 1].dof(node, 0)) {
            (Some(c), Some(m)) => Ok((c, m)),
            _ => Err(Error::Statics(format!(
                "node {node} at x = {} m is an anchor, not an interior station",
                self.node_x_m[node]
            ))),
        }
    }

    /// Designed raise of section `k`'s contact wire above working height at `node`, from
    /// the raises at its span's supports (linear between them; m).
    pub fn design_raise(&self, k: usize, node: usize) -> f64 {
        let sec = &self.sections[k];
        let s = self
            .support_nodes
            .partition_point(|&n| n <= node)
            .saturating_sub(1)
            .min(self.support_nodes.len().saturating_sub(2));
        let (a, b) = (self.support_nodes[s], self.support_nodes[s + 1]);
        let (ra, rb) = (sec.raise_at(s), sec.raise_at(s + 1));
        if ra == rb {
            return ra;
        }
        ra + (rb - ra) * (node - a.min(node)) as f64 / (b - a).max(1) as f64
    }
}

/// The section in running over each element: where two sections' wires run (an overlap), the
/// lower by design at the element's middle; where both are at working height, the one whose
/// nearer anchor is farther (the outgoing wire up to the overlap's middle, then the incoming).
fn running_sections(
    sections: &[SectionGeometry],
    support_nodes: &[usize],
    n_el: usize,
) -> Vec<u16> {
    let mut out = vec![0u16; n_el];
    for (k, w) in sections.windows(2).enumerate() {
        let (a, b) = (
            support_nodes[w[1].first_support],
            support_nodes[w[0].last_support],
        );
        for (e, out_e) in out.iter_mut().enumerate().take(b.min(n_el)).skip(a) {
            // the raise of each wire at the element's middle (in half elements)
            let raise = |g: &SectionGeometry| {
                let s = support_nodes.partition_point(|&n| n <= e).saturating_sub(1);
                let (na, nb) = (support_nodes[s], support_nodes[s + 1]);
                let t = (2 * (e - na) + 1) as f64 / (2 * (nb - na)) as f64;
                g.raise_at(s) + (g.raise_at(s + 1) - g.raise_at(s)) * t
            };
            let (ro, ri) = (raise(&w[0]), raise(&w[1]));
            // twice the distance of the element's middle to each wire's nearer anchor
            let mid = 2 * e + 1;
            let (to_out_anchor, to_in_anchor) = (2 * b - mid, mid - 2 * a);
            let incoming = ri < ro || (ri == ro && to_in_anchor > to_out_anchor);
            *out_e = (k + usize::from(incoming)) as u16;
        }
        for v in out.iter_mut().take(n_el).skip(b) {
            *v = (k + 1) as u16;
        }
    }
    out
}

/// Numbers the DOFs station by station and, at each station, wire by wire (w before θ) in
/// a fixed order: contact wires, then stitch wires, then messengers, each group in the order
/// of `wires`. A wire's w at an anchored end is fixed; at a clamped end it is the DOF of the
/// wire it is clamped to (filled in a second pass). A simple catenary (contact wire,
/// messenger) so gets (cw w, θ; mw w, θ) per station, half-bandwidth 5; each further wire at
/// the busiest station widens the band by 2 (a stitch wire between the two keeps its clamp,
/// the messenger's w, within that band). Returns the number of free DOFs (None: more than a
/// `u32` numbers).
fn number_dofs(wires: &mut [MeshWire], n_nodes: usize) -> Option<usize> {
    for w in wires.iter_mut() {
        w.dofs = vec![[FIXED; 2]; w.last_node - w.first_node + 1];
    }
    let rank = |r: WireRole| match r {
        WireRole::ContactWire => 0,
        WireRole::Stitch { .. } => 1,
        WireRole::Messenger => 2,
    };
    let mut order: Vec<usize> = (0..wires.len()).collect();
    order.sort_by_key(|&i| rank(wires[i].role));
    let mut next = 0u32;
    let mut take = || {
        next = next.checked_add(1)?;
        Some(next - 1)
    };
    for node in 0..n_nodes {
        for &i in &order {
            let w = &mut wires[i];
            if !w.covers(node) {
                continue;
            }
            let end = node == w.first_node || node == w.last_node;
            let k = node - w.first_node;
            // an end's w stays FIXED (anchored) or is filled below (clamped)
            if !end {
                w.dofs[k][0] = take()?;
            }
            w.dofs[k][1] = take()?;
        }
    }
    for i in 0..wires.len() {
        let WireEnds::ClampedTo(other) = wires[i].ends else {
            continue;
        };
        for node in [wires[i].first_node, wires[i].last_node] {
            let to = wires.get(other)?;
            let d = to.dofs.get(node.checked_sub(to.first_node)?)?[0];
            if d == FIXED || other == i {
                return None;
            }
            let k = node - wires[i].first_node;
            wires[i].dofs[k][0] = d;
        }
    }
    (next < FIXED).then_some(next as usize)
}

/// Supports at the span ends (the first and last are the anchors): the cantilever holds the
/// messenger and the steady arm the contact wire at the support's node; reactions filled later.
/// Returns the supports of the line (the wire in running at each) and, at the supports of an
/// overlap, the other section's holds (a steady arm and cantilever, or its anchor).
pub(super) fn supports(mesh: &Mesh) -> (Vec<Support>, Vec<Support>) {
    let mut line = Vec::with_capacity(mesh.support_nodes.len());
    let mut others = Vec::new();
    for (index, &node) in mesh.support_nodes.iter().enumerate() {
        let e = node.min(mesh.n_el.saturating_sub(1));
        let running = mesh.running_section[e] as usize;
        let hold = |k: usize| {
            let (c, m) = (contact_wire_of(k), contact_wire_of(k) + 1);
            let rise = mesh.wires[c].reference_at(node);
            Support {
                node,
                x_m: mesh.node_x_m[node],
                index,
                held_at_m: mesh.sections[k].raise_at(index) - rise,
                contact_wire: c,
                messenger: m,
                cw_dof: mesh.wires[c].dof(node, 0),
                mw_dof: mesh.wires[m].dof(node, 0),
                messenger_reaction_n: 0.0,
                contact_reaction_n: 0.0,
            }
        };
        let held: Vec<usize> = (0..mesh.sections.len())
            .filter(|&k| mesh.sections[k].holds(index))
            .collect();
        // at the line's last node the element before decides; the section holding it
        let first = if held.contains(&running) {
            running
        } else {
            held.first().copied().unwrap_or(0)
        };
        line.push(hold(first));
        others.extend(held.into_iter().filter(|&k| k != first).map(hold));
    }
    (line, others)
}

/// The field holding a span's dropper positions, for a message.
fn dropper_field(case: &Case, span: usize) -> String {
    if case.spans_listed() {
        format!("line.span[{span}].dropper_positions_m")
    } else {
        "line.dropper_positions_m".into()
    }
}

/// Droppers in every span at the nearest node to each case position, and the target
/// displacement of the contact wire under each (minus its presag). A dropper must hang
/// between two free stations strictly inside its span, one to a node.
pub(super) fn droppers(case: &Case, mesh: &Mesh) -> Result<(Vec<Dropper>, Vec<f64>)> {
    let l = &case.line;
    let h = mesh.h;
    let layout = case.span_layout();
    let n: usize = layout.iter().map(|s| s.dropper_positions_m.len()).sum();
    let mut droppers = Vec::with_capacity(n);
    let mut targets = Vec::with_capacity(n);
    for (s, span) in layout.iter().enumerate() {
        let first = mesh.support_nodes[s];
        let per_span = mesh.support_nodes[s + 1] - first;
        let positions = &span.dropper_positions_m;
        let mut local_nodes = Vec::with_capacity(positions.len());
        for (j, &d) in positions.iter().enumerate() {
            let r = (d / h).round();
            if !(r >= 1.0 && r <= (per_span - 1) as f64) {
                return Err(Error::Statics(format!(
                    "{}[{j}] = {d} m is not allowed: a dropper must lie inside its span ({} m), at least one element ({h} m) from either support, so that it hangs between two free wire stations",
                    dropper_field(case, s),
                    span.length_m
                )));
            }
            local_nodes.push((r as usize, j));
        }
        let mut sorted = local_nodes.clone();
        sorted.sort_unstable();
        for w in sorted.windows(2) {
            if w[0].0 == w[1].0 {
                let (a, b) = (w[0].1.min(w[1].1), w[0].1.max(w[1].1));
                return Err(Error::Statics(format!(
                    "{f}[{a}] = {} m and [{b}] = {} m fall on the same mesh node (elements of {h} m): one station cannot hang from two droppers",
                    positions[a],
                    positions[b],
                    f = dropper_field(case, s)
                )));
            }
        }
        // every section running over the span has its droppers (two in an overlap)
        for (k, sec) in mesh.sections.iter().enumerate() {
            if !(sec.first_support <= s && s < sec.last_support) {
                continue;
            }
            // presag where the wire is at working height at both supports (in running)
            let level = sec.raise_at(s) == 0.0 && sec.raise_at(s + 1) == 0.0;
            let cw = &mesh.wires[contact_wire_of(k)];
            for &(r, j) in &local_nodes {
                let node = first + r;
                let (cw_dof, mw_dof) = mesh.interior(k, node)?;
                droppers.push(Dropper {
                    node,
                    x_m: mesh.node_x_m[node],
                    hangs_from: contact_wire_of(k) + 1,
                    cw_dof,
                    mw_dof,
                    stiffness_n_per_m: case.droppers.stiffness_n_per_m,
                    static_force_n: 0.0,
                    length_m: l.encumbrance_m,
                });
                let presag = if level {
                    span.presag_m.get(j).copied().unwrap_or(0.0)
                } else {
                    0.0
                };
                let design = mesh.design_raise(k, node) - cw.reference_at(node);
                let mut target = -presag;
                if design != 0.0 {
                    target += design;
                }
                targets.push(target);
            }
        }
    }
    if mesh.sections.len() > 1 {
        // in the order of their nodes (an overlap's two sections, section by section)
        let mut all: Vec<(Dropper, f64)> = droppers.drain(..).zip(targets.drain(..)).collect();
        all.sort_by_key(|(d, _)| d.node);
        for (d, t) in all {
            droppers.push(d);
            targets.push(t);
        }
    }
    // a real line's irregularity moves the targets (none: as designed, bit for bit)
    let xs: Vec<f64> = droppers.iter().map(|d| d.x_m).collect();
    if let Some(dz) = super::irregularity::target_changes(case, &xs) {
        for (t, d) in targets.iter_mut().zip(dz) {
            *t += d;
        }
    }
    if mesh.wires.len() > 2 * mesh.sections.len() {
        hang_from_stitch_wires(case, mesh, &mut droppers, &mut targets)?;
    }
    Ok((droppers, targets))
}

/// The droppers within a stitch wire's length hang from it; a support dropper (if the case
/// has them) hangs from it at its support, holding the contact wire at the support's height.
/// The droppers stay in the order of their nodes.
fn hang_from_stitch_wires(
    case: &Case,
    mesh: &Mesh,
    droppers: &mut Vec<Dropper>,
    targets: &mut Vec<f64>,
) -> Result<()> {
    for d in droppers.iter_mut() {
        if let Some(w) = super::stitch::stitch_over(&mesh.wires, d.node, d.hangs_from) {
            d.hangs_from = w;
            d.mw_dof = mesh.wires[w].dof(d.node, 0).ok_or_else(|| {
                Error::Statics(format!("the stitch wire has no DOF at x = {} m", d.x_m))
            })?;
        }
    }
    if !case.stitch_wire.as_ref().is_some_and(|s| s.support_dropper) {
        return Ok(());
    }
    let mut all: Vec<(Dropper, f64)> = droppers.drain(..).zip(targets.drain(..)).collect();
    for (w, wire) in mesh.wires.iter().enumerate() {
        let WireRole::Stitch { support } = wire.role else {
            continue;
        };
        let node = mesh.support_nodes[support];
        let (cw_dof, _) = mesh.interior(wire.section, node)?;
        let mw_dof = wire.dof(node, 0).ok_or_else(|| {
            Error::Statics(format!(
                "the stitch wire at support {support} has no DOF there"
            ))
        })?;
        let dropper = Dropper {
            node,
            x_m: mesh.node_x_m[node],
            hangs_from: w,
            cw_dof,
            mw_dof,
            stiffness_n_per_m: case.droppers.stiffness_n_per_m,
            static_force_n: 0.0,
            length_m: case.line.encumbrance_m,
        };
        // at the support's designed height, as the steady arm would hold it
        let cw = &mesh.wires[contact_wire_of(wire.section)];
        let design = mesh.design_raise(wire.section, node) - cw.reference_at(node);
        all.push((dropper, design));
    }
    all.sort_by_key(|(d, _)| d.node);
    for (d, t) in all {
        droppers.push(d);
        targets.push(t);
    }
    Ok(())
}

/// Element matrices of one wire: stiffness, mass, consistent weight load.
pub(super) struct WireElement {
    pub stiffness: Mat4,
    pub mass: Mat4,
    pub load: [f64; 4],
}

/// The element matrices of every wire of `mesh` (one per wire, elements of length `h`).
pub(super) fn wire_elements(mesh: &Mesh) -> Vec<WireElement> {
    let h = mesh.h;
    mesh.wires
        .iter()
        .map(|mw| {
            let wire = &mw.wire;
            WireElement {
                stiffness: fem::beam_stiffness(wire.bending_stiffness_nm2, wire.tension_n, h),
                mass: fem::beam_mass(wire.linear_density_kg_per_m, h),
                load: fem::uniform_load(-wire.linear_density_kg_per_m * GRAVITY, h),
            }
        })
        .collect()
}

/// The assembled linear model before shape finding.
pub(super) struct Assembly {
    /// `K`: wires, support springs and all droppers taut (full symmetric triplets).
    pub stiffness: Triplets,
    /// Consistent mass of both wires.
    pub wire_mass: Triplets,
    /// Consistent weight load of both wires.
    pub wire_load: Vec<f64>,
    /// Clamp and support masses (kg), constant; the droppers' own masses come with statics.
    pub lumped_fixed: Vec<f64>,
}

pub(super) fn assemble<'a>(
    case: &Case,
    mesh: &Mesh,
    supports: impl Iterator<Item = &'a Support>,
    droppers: &[Dropper],
) -> Result<Assembly> {
    let n = mesh.n_free;
    let mut stiffness = Triplets::new(n);
    // One mass per wire, joined below: the entry order (and so every sum) is that of the
    // element loop, element by element (wire by wire within one) for K.
    let mut wire_mass: Vec<Triplets> = mesh.wires.iter().map(|_| Triplets::new(n)).collect();
    let mut wire_load = vec![0.0; n];
    let elements = wire_elements(mesh);
    for e in 0..mesh.n_el {
        for ((wire, el), mass) in mesh.wires.iter().zip(&elements).zip(wire_mass.iter_mut()) {
            if !wire.covers_element(e) {
                continue;
            }
            let dofs = wire.element_dofs(e);
            for a in 0..4 {
                let Some(da) = dofs[a] else { continue };
                wire_load[da] += el.load[a];
                for (b, db) in dofs.iter().enumerate() {
                    let Some(db) = *db else { continue };
                    if db >= da {
                        stiffness.add_sym(da, db, el.stiffness[a][b]);
                        mass.add_sym(da, db, el.mass[a][b]);
                    }
                }
            }
        }
    }
    let sup = &case.supports;
    let mut lumped_fixed = vec![0.0; n];
    for s in supports.filter(|s| s.cw_dof.is_some()) {
        let (Some(c), Some(m)) = (s.cw_dof, s.mw_dof) else {
            return Err(Error::Statics(format!(
                "the support at x = {} m holds an anchored wire end",
                s.x_m
            )));
        };
        stiffness.add_sym(c, c, sup.steady_arm_stiffness_n_per_m);
        stiffness.add_sym(m, m, sup.messenger_stiffness_n_per_m);
        lumped_fixed[c] += sup.steady_arm_mass_kg;
        lumped_fixed[m] += sup.messenger_mass_kg;
    }
    for d in droppers {
        let k = d.stiffness_n_per_m;
        stiffness.add_sym(d.cw_dof, d.cw_dof, k);
        stiffness.add_sym(d.mw_dof, d.mw_dof, k);
        stiffness.add_sym(d.cw_dof, d.mw_dof, -k);
        lumped_fixed[d.cw_dof] += case.droppers.contact_clamp_mass_kg;
        lumped_fixed[d.mw_dof] += case.droppers.messenger_clamp_mass_kg;
    }
    let mut parts = wire_mass.into_iter();
    let mut wire_mass = parts.next().unwrap_or_else(|| Triplets::new(n));
    for more in parts {
        wire_mass.entries.extend_from_slice(&more.entries);
    }
    Ok(Assembly {
        stiffness,
        wire_mass,
        wire_load,
        lumped_fixed,
    })
}

/// Reactions at the anchors: the end force of each anchored wire's first and last element
/// from the element equilibrium (residual of the unconstrained element equations), added to
/// the reaction of its role (contact wire or messenger) at the anchor's node.
pub(super) fn anchor_reactions<'a>(
    mesh: &Mesh,
    u: &[f64],
    supports: impl Iterator<Item = &'a mut Support>,
) {
    let elements = wire_elements(mesh);
    for s in supports.filter(|s| s.cw_dof.is_none()) {
        for (i, (wire, el)) in mesh.wires.iter().zip(&elements).enumerate() {
            if wire.ends != WireEnds::Anchored || (i != s.contact_wire && i != s.messenger) {
                continue;
            }
            let (e, a) = if s.node == wire.first_node {
                (wire.first_node, 0)
            } else if s.node == wire.last_node {
                (wire.last_node - 1, 2)
            } else {
                continue;
            };
            let dofs = wire.element_dofs(e);
            let internal: f64 = (0..4)
                .map(|b| el.stiffness[a][b] * dofs[b].map_or(0.0, |d| u[d]))
                .sum();
            let reaction = internal - el.load[a];
            match wire.role {
                WireRole::ContactWire => s.contact_reaction_n += reaction,
                _ => s.messenger_reaction_n += reaction,
            }
        }
    }
}

/// Mass (wires consistent + `lumped` on the diagonal), the mass-like damping `D` and the
/// stiffness-proportional coefficient β of `C = D + β·K`.
pub(super) fn mass_and_damping(
    case: &Case,
    mesh: &Mesh,
    wire_mass: Triplets,
    lumped: &[f64],
) -> (Triplets, MassDamping, f64) {
    let n = mesh.n_free;
    let mut mass = wire_mass;
    for (i, &m) in lumped.iter().enumerate() {
        mass.add_sym(i, i, m);
    }
    let (damping, beta_s) = match case.damping {
        Damping::Rayleigh {
            alpha_per_s,
            beta_s,
        } => (MassDamping::rayleigh(n, alpha_per_s), beta_s),
        Damping::Distributed {
            coefficient_ns_per_m2,
            beta_s,
        } => {
            // c (N s/m²) on a wire of ρ (kg/m) is (c/ρ)·M_wire; lumped masses undamped. A
            // clamped wire end shares its DOF with the wire it is clamped to, whose ρ holds.
            let mut scale = vec![0.0; n];
            for wire in &mesh.wires {
                let rho = wire.wire.linear_density_kg_per_m;
                for node in wire.first_node..=wire.last_node {
                    for k in 0..2 {
                        if let Some(d) = wire.own_dof(node, k) {
                            scale[d] = coefficient_ns_per_m2 / rho;
                        }
                    }
                }
            }
            (
                MassDamping {
                    scale,
                    undamped_mass: lumped.to_vec(),
                },
                beta_s,
            )
        }
    };
    (mass, damping, beta_s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catenary::{CW_W, MESSENGER, MW_W};

    fn wire(role: WireRole, first: usize, last: usize, ends: WireEnds) -> MeshWire {
        let (case, _) = Case::load("en50318").unwrap();
        MeshWire {
            role,
            section: 0,
            first_node: first,
            last_node: last,
            ends,
            reference_rise_m: [0.0; 2],
            wire: case.messenger_wire,
            dofs: Vec::new(),
        }
    }

    /// The simple catenary keeps the interleaved numbering (cw w, θ; mw w, θ per station,
    /// both w fixed at the anchors), so its band and every result stay as they were.
    #[test]
    fn a_simple_catenary_is_numbered_station_by_station() {
        let (case, _) = Case::load("en50318").unwrap();
        let mesh = Mesh::new(&case).unwrap();
        let n = mesh.node_x_m.len();
        assert_eq!(mesh.n_free, 4 * n - 4);
        for node in 1..n - 1 {
            for local in 0..4 {
                assert_eq!(mesh.dof(node, local), Some(4 * node - 2 + local));
            }
        }
        assert_eq!(mesh.dof(0, CW_W), None);
        assert_eq!(mesh.dof(0, 1), Some(0));
        assert_eq!(mesh.dof(n - 1, MW_W), None);
    }

    /// A wire clamped at both ends to the messenger: its end w is the messenger's DOF, its
    /// own DOFs are numbered after the messenger's at each station, and the widest coupling
    /// of one element is 2·3 + 1 = 7 at a station with three wires.
    #[test]
    fn a_clamped_wire_shares_its_end_dofs_and_widens_the_band_by_two() {
        let mut wires = vec![
            wire(WireRole::ContactWire, 0, 10, WireEnds::Anchored),
            wire(WireRole::Messenger, 0, 10, WireEnds::Anchored),
            wire(
                WireRole::Stitch { support: 1 },
                3,
                7,
                WireEnds::ClampedTo(MESSENGER),
            ),
        ];
        let n = number_dofs(&mut wires, 11).unwrap();
        // 11 stations × 4 − 4 fixed, plus the stitch wire's 5 θ and 3 interior w
        assert_eq!(n, 44 - 4 + 5 + 3);
        assert_eq!(wires[2].dof(3, 0), wires[1].dof(3, 0));
        assert_eq!(wires[2].dof(7, 0), wires[1].dof(7, 0));
        assert_eq!(wires[2].own_dof(3, 0), None);
        assert!(wires[2].own_dof(4, 0).is_some());
        let mut band = 0;
        for w in &wires {
            for e in w.first_node..w.last_node {
                let d: Vec<usize> = w.element_dofs(e).iter().flatten().copied().collect();
                band = band.max(d.iter().max().unwrap() - d.iter().min().unwrap());
            }
        }
        assert_eq!(band, 7);
        // stations 0 … 3 hold 2 + 4 + 4 + 5 DOFs; at 4: cw w, θ, stitch w, θ, then mw w
        assert_eq!(wires[1].dof(4, 0), Some(15 + 4));
        // every free DOF numbered exactly once
        let mut seen = vec![0; n];
        for w in &wires {
            for node in w.first_node..=w.last_node {
                for k in 0..2 {
                    if let Some(d) = w.own_dof(node, k) {
                        seen[d] += 1;
                    }
                }
            }
        }
        assert!(seen.iter().all(|&c| c == 1), "{seen:?}");
    }
}
