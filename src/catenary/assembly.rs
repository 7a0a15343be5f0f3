//! Assembly of the catenary: the mesh and its DOF numbering, where supports and droppers sit,
//! the wire element matrices summed into the stiffness `K` and the wire mass, the springs of
//! supports and droppers, the constant lumped masses, and the mass-like damping.
//!
//! Everything here is linear in the number of elements: matrices are kept as triplets.

use super::{CW_T, CW_W, Dropper, FIXED, MW_T, MW_W, Support};
use crate::case::{Case, Damping, GRAVITY, Wire};
use crate::catenary::MassDamping;
use crate::catenary::element::{self as fem, Mat4};
use crate::linalg::Triplets;
use crate::{Error, Result};

/// Nodes at `x = i·h` shared by both wires, four DOFs per node (see `CW_W` …), `w` fixed at
/// both anchored ends.
pub(super) struct Mesh {
    pub h: f64,
    /// Node of every support, the anchors included (`spans + 1`, from node 0).
    pub support_nodes: Vec<usize>,
    pub n_el: usize,
    pub node_x_m: Vec<f64>,
    /// Full DOF (4 per node) → free DOF, or `FIXED`.
    pub dof_map: Vec<u32>,
    pub n_free: usize,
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
        let (n_el, n_nodes) = match (n_el, n_nodes) {
            (Some(e), Some(n)) if n.checked_mul(4).is_some_and(|d| d < FIXED as usize) => (e, n),
            _ => {
                return Err(Error::Statics(format!(
                    "{} spans: too many DOFs to number (line.spans, line.element_length_m)",
                    span_elements.len()
                )));
            }
        };
        let node_x_m: Vec<f64> = (0..n_nodes).map(|i| i as f64 * h).collect();
        let mut dof_map = vec![0u32; 4 * n_nodes];
        let mut next = 0u32;
        for node in 0..n_nodes {
            for local in 0..4 {
                let fixed = (node == 0 || node == n_el) && (local == CW_W || local == MW_W);
                if fixed {
                    dof_map[4 * node + local] = FIXED;
                } else {
                    dof_map[4 * node + local] = next;
                    next += 1;
                }
            }
        }
        Ok(Mesh {
            h,
            support_nodes,
            n_el,
            node_x_m,
            dof_map,
            n_free: next as usize,
        })
    }

    pub fn n_nodes(&self) -> usize {
        self.node_x_m.len()
    }

    /// Free index of (node, local DOF), or None where fixed.
    pub fn dof(&self, node: usize, local: usize) -> Option<usize> {
        let d = self.dof_map[4 * node + local];
        (d != FIXED).then_some(d as usize)
    }

    /// Free DOFs of the contact wire and messenger `w` at an interior node.
    fn interior(&self, node: usize) -> Result<(usize, usize)> {
        match (self.dof(node, CW_W), self.dof(node, MW_W)) {
            (Some(c), Some(m)) => Ok((c, m)),
            _ => Err(Error::Statics(format!(
                "node {node} at x = {} m is an anchor, not an interior station",
                self.node_x_m[node]
            ))),
        }
    }
}

/// Supports at the span ends (the first and last are the anchors); reactions filled later.
pub(super) fn supports(mesh: &Mesh) -> Vec<Support> {
    mesh.support_nodes
        .iter()
        .map(|&node| Support {
            node,
            x_m: mesh.node_x_m[node],
            cw_dof: mesh.dof(node, CW_W),
            messenger_reaction_n: 0.0,
            contact_reaction_n: 0.0,
        })
        .collect()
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
        for &(r, j) in &local_nodes {
            let node = first + r;
            let (cw_dof, mw_dof) = mesh.interior(node)?;
            droppers.push(Dropper {
                node,
                x_m: mesh.node_x_m[node],
                cw_dof,
                mw_dof,
                stiffness_n_per_m: case.droppers.stiffness_n_per_m,
                static_force_n: 0.0,
                length_m: l.encumbrance_m,
            });
            targets.push(-span.presag_m.get(j).copied().unwrap_or(0.0));
        }
    }
    // a real line's irregularity moves the targets (none: as designed, bit for bit)
    let xs: Vec<f64> = droppers.iter().map(|d| d.x_m).collect();
    if let Some(dz) = super::irregularity::target_changes(case, &xs) {
        for (t, d) in targets.iter_mut().zip(dz) {
            *t += d;
        }
    }
    Ok((droppers, targets))
}

/// Element matrices of one wire: local DOFs (w, θ), stiffness, mass, consistent weight load.
pub(super) struct WireElement {
    pub w: usize,
    pub t: usize,
    pub stiffness: Mat4,
    pub mass: Mat4,
    pub load: [f64; 4],
}

/// The contact wire's and the messenger's element matrices for elements of length `h`.
pub(super) fn wire_elements(case: &Case, h: f64) -> [WireElement; 2] {
    let element = |w: usize, t: usize, wire: &Wire| WireElement {
        w,
        t,
        stiffness: fem::beam_stiffness(wire.bending_stiffness_nm2, wire.tension_n, h),
        mass: fem::beam_mass(wire.linear_density_kg_per_m, h),
        load: fem::uniform_load(-wire.linear_density_kg_per_m * GRAVITY, h),
    };
    [
        element(CW_W, CW_T, &case.contact_wire),
        element(MW_W, MW_T, &case.messenger_wire),
    ]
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

pub(super) fn assemble(
    case: &Case,
    mesh: &Mesh,
    supports: &[Support],
    droppers: &[Dropper],
) -> Result<Assembly> {
    let n = mesh.n_free;
    let mut stiffness = Triplets::new(n);
    // One mass per wire, joined below: the entry order (and so every sum) is that of the
    // element loop, element by element for K.
    let mut wire_mass = [Triplets::new(n), Triplets::new(n)];
    let mut wire_load = vec![0.0; n];
    let elements = wire_elements(case, mesh.h);
    for e in 0..mesh.n_el {
        for (el, mass) in elements.iter().zip(wire_mass.iter_mut()) {
            let dofs = [
                mesh.dof(e, el.w),
                mesh.dof(e, el.t),
                mesh.dof(e + 1, el.w),
                mesh.dof(e + 1, el.t),
            ];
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
    for s in supports.iter().filter(|s| s.cw_dof.is_some()) {
        let (c, m) = mesh.interior(s.node)?;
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
    let [mut wire_mass, mass_mw] = wire_mass;
    wire_mass.entries.extend_from_slice(&mass_mw.entries);
    Ok(Assembly {
        stiffness,
        wire_mass,
        wire_load,
        lumped_fixed,
    })
}

/// Reactions at the two anchors: the end forces of the first and last element of each wire
/// from the element equilibrium (residual of the unconstrained element equations).
pub(super) fn anchor_reactions(case: &Case, mesh: &Mesh, u: &[f64], supports: &mut [Support]) {
    let elements = wire_elements(case, mesh.h);
    for s in supports.iter_mut().filter(|s| s.cw_dof.is_none()) {
        let (e, a) = if s.node == 0 {
            (0, 0)
        } else {
            (mesh.n_el - 1, 2)
        };
        for el in &elements {
            let dofs = [
                mesh.dof(e, el.w),
                mesh.dof(e, el.t),
                mesh.dof(e + 1, el.w),
                mesh.dof(e + 1, el.t),
            ];
            let internal: f64 = (0..4)
                .map(|b| el.stiffness[a][b] * dofs[b].map_or(0.0, |d| u[d]))
                .sum();
            let reaction = internal - el.load[a];
            if el.w == CW_W {
                s.contact_reaction_n = reaction;
            } else {
                s.messenger_reaction_n = reaction;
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
            // c (N s/m²) on a wire of ρ (kg/m) is (c/ρ)·M_wire; lumped masses undamped.
            let rho_c = case.contact_wire.linear_density_kg_per_m;
            let rho_m = case.messenger_wire.linear_density_kg_per_m;
            let mut scale = vec![0.0; n];
            for node in 0..mesh.n_nodes() {
                for (local, rho) in [(CW_W, rho_c), (CW_T, rho_c), (MW_W, rho_m), (MW_T, rho_m)] {
                    if let Some(d) = mesh.dof(node, local) {
                        scale[d] = coefficient_ns_per_m2 / rho;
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
