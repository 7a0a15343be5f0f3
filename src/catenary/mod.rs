//! The catenary: mesh, assembly of mass, damping and stiffness, and the static shape finding
//! that gives the contact wire its designed heights.
//!
//! Every wire is a beam over a range of one common mesh of nodes at `x = i·h` ([`MeshWire`]:
//! its role, its nodes, its own tension, density, bending stiffness and section). The DOFs are
//! numbered station by station and, at a station, wire by wire in a fixed order (w, θ each),
//! which keeps the matrix banded with half-bandwidth `2·(wires at the busiest station) + 1`
//! and the Cholesky factor thin: a simple catenary (contact wire w, θ; messenger w, θ) has
//! half-bandwidth 5. The contact wire and the messenger are anchored at their ends (w = 0,
//! θ free). Interior supports carry the messenger on a spring (the cantilever) and the contact
//! wire on a spring (the steady arm); droppers are springs between the contact wire and the
//! wire they hang from at one station, tension only.
//!
//! Displacements are measured from a reference state in which both wires are straight: the
//! contact wire at the support height, the messenger one encumbrance above it.
//!
//! Files: this one holds the model's types and [`Catenary::build`], which runs the stages;
//! `assembly.rs` the mesh, the placement of supports and droppers, the matrices and loads;
//! `statics.rs` the shape finding (its numerics are explained there); [`element`] the beam
//! element matrices; [`elasticity`] the static uplift per newton along the line; [`waves`]
//! the wave-propagation design figures.

mod assembly;
pub mod bending;
mod damping;
pub mod elasticity;
pub mod element;
pub mod irregularity;
mod statics;
mod stitch;
pub mod waves;

pub use damping::MassDamping;

use crate::Result;
use crate::case::{Case, GRAVITY};
use crate::linalg::Triplets;
use assembly::Mesh;
use element as fem;

/// DOF of the contact wire and the messenger at a node, for [`Catenary::dof`]: contact wire
/// (w, θ), messenger (w, θ). In a simple catenary these are also the DOFs' order within a
/// station.
pub const CW_W: usize = 0;
pub const CW_T: usize = 1;
pub const MW_W: usize = 2;
pub const MW_T: usize = 3;
const FIXED: u32 = u32::MAX;

/// Index in [`Catenary::wires`] of the contact wire and the messenger (of the first tension
/// section: section k's are `2k` and `2k + 1`, [`contact_wire_of`]).
pub const CONTACT_WIRE: usize = 0;
pub const MESSENGER: usize = 1;

/// Index in [`Catenary::wires`] of tension section `section`'s contact wire (its messenger
/// is the next).
pub const fn contact_wire_of(section: usize) -> usize {
    2 * section
}

/// Most contact wires the pantograph head can touch at once: two, in an overlap (validation
/// keeps three sections from sharing a span).
pub const MAX_WIRES_AT_HEAD: usize = 2;

/// What a wire of the mesh is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WireRole {
    ContactWire,
    Messenger,
    /// A stitch wire (Y-line) at the support of index `support` in [`Catenary::supports`].
    Stitch {
        support: usize,
    },
}

/// How a wire's two ends are held.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WireEnds {
    /// w = 0 (θ free): the wire is anchored there.
    Anchored,
    /// w is the w of the wire of that index at the same node (one shared DOF; θ free).
    ClampedTo(usize),
}

/// One wire of the mesh: a beam over the nodes `first_node ..= last_node`.
#[derive(Clone, Debug)]
pub struct MeshWire {
    pub role: WireRole,
    /// The tension section the wire belongs to (0: a line of one section).
    pub section: usize,
    pub first_node: usize,
    pub last_node: usize,
    pub ends: WireEnds,
    /// Height of the wire's reference line above its base (the contact wire's support
    /// height, or one encumbrance above it for the others) at its first and last node (m):
    /// displacements are measured from the straight line between them. A wire anchored
    /// above working height (at an overlap) has a raised reference; a straight reference
    /// adds nothing to the tensioned beam's equations (its slope is constant and its ends
    /// fixed), so only the design targets move.
    pub reference_rise_m: [f64; 2],
    /// Tension, density, bending stiffness and section.
    pub wire: crate::case::Wire,
    /// Per node of the range, the free (w, θ) DOFs, or `FIXED`.
    dofs: Vec<[u32; 2]>,
}

impl MeshWire {
    pub fn covers(&self, node: usize) -> bool {
        (self.first_node..=self.last_node).contains(&node)
    }

    /// Whether element `e` (nodes e, e + 1) is one of the wire's.
    pub fn covers_element(&self, e: usize) -> bool {
        e >= self.first_node && e < self.last_node
    }

    /// Free DOF of w (`k = 0`) or θ (`k = 1`) at `node`, or None where fixed or off the wire.
    pub fn dof(&self, node: usize, k: usize) -> Option<usize> {
        let d = *node
            .checked_sub(self.first_node)
            .and_then(|i| self.dofs.get(i))?
            .get(k)?;
        (d != FIXED).then_some(d as usize)
    }

    /// The DOF if it is the wire's own: not fixed, and not a clamped end's w (shared).
    pub fn own_dof(&self, node: usize, k: usize) -> Option<usize> {
        let end = node == self.first_node || node == self.last_node;
        match self.ends {
            WireEnds::ClampedTo(_) if end && k == 0 => None,
            _ => self.dof(node, k),
        }
    }

    /// DOFs (w, θ at e; w, θ at e + 1) of element `e`.
    pub fn element_dofs(&self, e: usize) -> [Option<usize>; 4] {
        [
            self.dof(e, 0),
            self.dof(e, 1),
            self.dof(e + 1, 0),
            self.dof(e + 1, 1),
        ]
    }

    /// Length of the wire (m) on elements of `h`.
    pub fn length_m(&self, h: f64) -> f64 {
        (self.last_node - self.first_node) as f64 * h
    }

    /// Height of the reference line above the wire's base at `node` (m).
    pub fn reference_at(&self, node: usize) -> f64 {
        let [a, b] = self.reference_rise_m;
        if a == b {
            return a;
        }
        let span = (self.last_node - self.first_node).max(1) as f64;
        a + (b - a) * (node as f64 - self.first_node as f64) / span
    }

    /// The same at a position `x` (m) on elements of `h`.
    pub fn reference_at_x(&self, x: f64, h: f64) -> f64 {
        let [a, b] = self.reference_rise_m;
        if a == b {
            return a;
        }
        let x0 = self.first_node as f64 * h;
        let len = self.length_m(h).max(h);
        a + (b - a) * ((x - x0) / len).clamp(0.0, 1.0)
    }
}

#[derive(Clone, Debug)]
pub struct Dropper {
    pub node: usize,
    pub x_m: f64,
    /// The wire it hangs from (index in [`Catenary::wires`]): the messenger or a stitch wire.
    pub hangs_from: usize,
    /// Free DOF of the contact-wire w and of the w of the wire it hangs from (`mw_dof`: the
    /// messenger's or a stitch wire's) at this station.
    pub cw_dof: usize,
    pub mw_dof: usize,
    pub stiffness_n_per_m: f64,
    /// Static tension (N), > 0.
    pub static_force_n: f64,
    /// Static length (m).
    pub length_m: f64,
}

impl Dropper {
    /// Force of the dropper as a linear spring (N, tension positive; negative = it would push)
    /// for messenger and contact-wire displacements `wm`, `wc` from the static state.
    pub fn force_at_n(&self, wm: f64, wc: f64) -> f64 {
        self.static_force_n + self.stiffness_n_per_m * (wm - wc)
    }

    /// The same for a displacement vector of free DOFs.
    pub fn linear_force_n(&self, u: &[f64]) -> f64 {
        self.force_at_n(u[self.mw_dof], u[self.cw_dof])
    }
}

#[derive(Clone, Debug)]
pub struct Support {
    pub node: usize,
    pub x_m: f64,
    /// The support's index on the line (0 at the first anchor).
    pub index: usize,
    /// Designed displacement of both held wires from their reference (m): their raise above
    /// working height less the reference's (0 outside overlaps).
    pub held_at_m: f64,
    /// The wire the steady arm holds and the one the cantilever holds (indices in
    /// [`Catenary::wires`]).
    pub contact_wire: usize,
    pub messenger: usize,
    /// Free DOF of the contact wire's and the messenger's w (None at the anchored ends).
    pub cw_dof: Option<usize>,
    pub mw_dof: Option<usize>,
    /// Static reaction of the messenger support and the steady arm (N, upwards); at the
    /// anchors the reactions of the anchored wire ends.
    pub messenger_reaction_n: f64,
    pub contact_reaction_n: f64,
}

/// Properties of one wire for the stresses.
#[derive(Clone, Copy, Debug)]
pub struct WireSection {
    pub tension_n: f64,
    pub area_m2: f64,
    /// Bending stress per unit curvature at the extreme fibre (Pa·m): EI·c/I for a round section
    /// of the given area (I = A²/4π, c = √(A/π)).
    pub bending_stress_per_curvature: f64,
}

impl WireSection {
    fn new(w: &crate::case::Wire) -> Self {
        let a = w.cross_section_m2;
        let i = a * a / (4.0 * std::f64::consts::PI);
        let c = (a / std::f64::consts::PI).sqrt();
        WireSection {
            tension_n: w.tension_n,
            area_m2: a,
            bending_stress_per_curvature: w.bending_stiffness_nm2 * c / i,
        }
    }

    pub fn axial_stress_pa(&self) -> f64 {
        self.tension_n / self.area_m2
    }
}

/// The assembled catenary with its static state.
pub struct Catenary {
    pub element_length_m: f64,
    pub node_x_m: Vec<f64>,
    /// The wires, each with its DOFs: [`CONTACT_WIRE`] and [`MESSENGER`] first.
    pub wires: Vec<MeshWire>,
    pub n_free: usize,
    /// Mass and stiffness `K` (all droppers taut), free DOFs, full symmetric triplets.
    /// Damping is `C = D + beta_s·K` with the mass-like `D = S·(M − E)`.
    pub mass: Triplets,
    pub damping: MassDamping,
    pub stiffness: Triplets,
    pub damping_beta_s: f64,
    pub droppers: Vec<Dropper>,
    /// One per support of the line, the anchors included, holding the contact wire in running
    /// there (and its messenger).
    pub supports: Vec<Support>,
    /// At the supports of an overlap, the other section's hold: its steady arm and
    /// cantilever, or its anchor (`cw_dof` None) at the overlap's first or last support.
    pub overlap_arms: Vec<Support>,
    /// Tension section whose contact wire is in running over each element: the lower one
    /// where two run (the wire the pantograph follows), and where both are at working height
    /// the one whose nearer anchor is farther away (each wire up to the overlap's middle).
    pub running_section: Vec<u16>,
    /// Static displacement from the reference at every free DOF.
    pub static_u: Vec<f64>,
    pub contact_wire: WireSection,
    pub messenger_wire: WireSection,
    pub reference_height_m: f64,
    pub encumbrance_m: f64,
    /// Total weight of the line (N), for the statics check.
    pub total_weight_n: f64,
}

impl Catenary {
    pub fn n_nodes(&self) -> usize {
        self.node_x_m.len()
    }

    /// Free index of (node, local DOF) of the contact wire or messenger (`CW_W` …) in running
    /// at the node, or None where fixed. A node's wires are those in running over the element
    /// after it (before it at the last node).
    pub fn dof(&self, node: usize, local: usize) -> Option<usize> {
        self.wires[self.running_wire_at_node(node) + local / 2].dof(node, local % 2)
    }

    /// The contact wire (index in `wires`) in running over element `e`.
    pub fn running_wire(&self, e: usize) -> usize {
        let s = self
            .running_section
            .get(e)
            .or(self.running_section.last())
            .copied()
            .unwrap_or(0);
        contact_wire_of(s as usize)
    }

    /// The contact wire in running at `node` (that of the element after it).
    pub fn running_wire_at_node(&self, node: usize) -> usize {
        self.running_wire(node.min(self.n_nodes().saturating_sub(2)))
    }

    /// Number of tension sections.
    pub fn sections(&self) -> usize {
        self.wires
            .iter()
            .filter(|w| w.role == WireRole::ContactWire)
            .count()
    }

    /// Most contact wires the head can touch at once: 1 on a line of one section, else
    /// [`MAX_WIRES_AT_HEAD`].
    pub fn wires_at_head(&self) -> usize {
        if self.sections() > 1 {
            MAX_WIRES_AT_HEAD
        } else {
            1
        }
    }

    /// The element under `x` (clamped to the line) and ξ ∈ [0, 1] on it.
    fn element_at(&self, x: f64) -> (usize, f64) {
        let h = self.element_length_m;
        let ne = self.n_nodes() - 1;
        let e = ((x / h).floor() as isize).clamp(0, ne as isize - 1) as usize;
        (e, ((x - e as f64 * h) / h).clamp(0.0, 1.0))
    }

    /// The contact wires (indices in `wires`) over the element under `x`, in running first;
    /// `usize::MAX` fills the rest.
    pub fn contact_wires_at(&self, x: f64) -> [usize; MAX_WIRES_AT_HEAD] {
        let (e, _) = self.element_at(x);
        let running = self.running_wire(e);
        let mut out = [usize::MAX; MAX_WIRES_AT_HEAD];
        out[0] = running;
        let mut k = 1;
        for (i, w) in self.wires.iter().enumerate() {
            if k < MAX_WIRES_AT_HEAD
                && i != running
                && w.role == WireRole::ContactWire
                && w.covers_element(e)
            {
                out[k] = i;
                k += 1;
            }
        }
        out
    }

    /// The Hermite interpolation of contact wire `w` under `x` (as
    /// [`Catenary::contact_interpolation`]); all weights 0 where `w` does not run there.
    pub fn contact_interpolation_on(&self, w: usize, x: f64) -> ([usize; 4], [f64; 4]) {
        let (e, xi) = self.element_at(x);
        let Some(wire) = self.wires.get(w).filter(|wire| wire.covers_element(e)) else {
            return ([0; 4], [0.0; 4]);
        };
        let mut n = fem::hermite(xi, self.element_length_m);
        let mut dofs = [0usize; 4];
        for (k, d) in wire.element_dofs(e).into_iter().enumerate() {
            match d {
                Some(d) => dofs[k] = d,
                None => n[k] = 0.0,
            }
        }
        (dofs, n)
    }

    /// Static height of contact wire `w` at `x` above the reference contact-wire height (m):
    /// its reference line plus its static displacement.
    pub fn static_contact_wire_on(&self, w: usize, x: f64) -> f64 {
        let (d, n) = self.contact_interpolation_on(w, x);
        let rise = self.wires[w].reference_at_x(x, self.element_length_m);
        rise + (0..4).map(|k| n[k] * self.static_u[d[k]]).sum::<f64>()
    }

    /// Half-bandwidth of the stiffness in this DOF numbering: the largest distance between
    /// two DOFs of one element of one wire, or of a dropper or clamp.
    pub fn half_bandwidth(&self) -> usize {
        self.stiffness
            .entries
            .iter()
            .map(|e| e.row.abs_diff(e.col) as usize)
            .max()
            .unwrap_or(0)
    }

    /// Value of a free-DOF vector at (node, local DOF); 0 where fixed.
    pub fn value(&self, u: &[f64], node: usize, local: usize) -> f64 {
        self.dof(node, local).map_or(0.0, |d| u[d])
    }

    /// The contact-wire element under `x` and the Hermite interpolation there:
    /// w(x) = Σ n\[k\]·u\[dofs\[k\]\] (fixed DOFs are given weight 0).
    /// The wire is the one in running there.
    pub fn contact_interpolation(&self, x: f64) -> ([usize; 4], [f64; 4]) {
        let (e, _) = self.element_at(x);
        self.contact_interpolation_on(self.running_wire(e), x)
    }

    /// Static height of the contact wire in running at `x`, above the reference contact-wire
    /// height (m): its static displacement, plus its reference's rise in an overlap.
    pub fn static_contact_wire_at(&self, x: f64) -> f64 {
        let (e, _) = self.element_at(x);
        self.static_contact_wire_on(self.running_wire(e), x)
    }

    /// Builds the line in `case` and finds its static state (the numerics are explained in
    /// `catenary/statics.rs`): mesh and DOFs, supports and droppers, assembly, shape finding, reactions,
    /// mass and damping. Memory and time are linear in the number of elements.
    pub fn build(case: &Case) -> Result<Catenary> {
        let mesh = Mesh::new(case)?;
        let (mut supports, mut overlap_arms) = assembly::supports(&mesh);
        let (mut droppers, dropper_target) = assembly::droppers(case, &mesh)?;
        let asm = assembly::assemble(case, &mesh, supports.iter().chain(&overlap_arms), &droppers)?;
        let state = statics::find_shape(
            case,
            &mesh,
            &asm,
            &mut droppers,
            &dropper_target,
            &mut supports,
            &mut overlap_arms,
        )?;
        assembly::anchor_reactions(
            &mesh,
            &state.u,
            supports.iter_mut().chain(overlap_arms.iter_mut()),
        );

        let cw = &case.contact_wire;
        let mw = &case.messenger_wire;
        let total_lumped: f64 = state.lumped.iter().sum();
        let weight_of = |stitch: bool| -> f64 {
            mesh.wires
                .iter()
                .filter(|w| matches!(w.role, WireRole::Stitch { .. }) == stitch)
                .map(|w| w.wire.linear_density_kg_per_m * w.length_m(mesh.h))
                .sum()
        };
        // the stitch wires' own weight (none on a simple catenary)
        let stitch_weight = weight_of(true);
        let sections_weight = if mesh.sections.len() > 1 {
            weight_of(false)
        } else {
            case.line_length_m() * (cw.linear_density_kg_per_m + mw.linear_density_kg_per_m)
        };
        let total_weight_n = GRAVITY * (sections_weight + stitch_weight + total_lumped);
        stitch::check_below_messenger(&mesh.wires, &mesh.node_x_m, &state.u)?;
        let (mass, damping, damping_beta_s) =
            assembly::mass_and_damping(case, &mesh, asm.wire_mass, &state.lumped);
        Ok(Catenary {
            element_length_m: mesh.h,
            n_free: mesh.n_free,
            node_x_m: mesh.node_x_m,
            wires: mesh.wires,
            mass,
            damping,
            stiffness: asm.stiffness,
            damping_beta_s,
            droppers,
            supports,
            overlap_arms,
            running_section: mesh.running_section,
            static_u: state.u,
            contact_wire: WireSection::new(cw),
            messenger_wire: WireSection::new(mw),
            reference_height_m: case.line.contact_wire_height_m,
            encumbrance_m: case.line.encumbrance_m,
            total_weight_n,
        })
    }

    /// Static height above rail of the contact wire and the messenger in running at every
    /// node (m).
    pub fn static_heights(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.n_nodes();
        let cw = (0..n)
            .map(|i| self.wire_height(self.running_wire_at_node(i), i))
            .collect();
        let mw = (0..n)
            .map(|i| self.wire_height(self.running_wire_at_node(i) + 1, i))
            .collect();
        (cw, mw)
    }

    /// Static height above rail of wire `w` at `node` (m): each wire's reference is the
    /// contact wire's support height, or one encumbrance above it for the others.
    pub fn wire_height(&self, w: usize, node: usize) -> f64 {
        let wire = &self.wires[w];
        let base = match wire.role {
            WireRole::ContactWire => self.reference_height_m,
            _ => self.reference_height_m + self.encumbrance_m,
        };
        base + wire.reference_at(node) + wire.dof(node, 0).map_or(0.0, |d| self.static_u[d])
    }

    /// The static shape of every contact wire and messenger: (wire index, first node, height
    /// at each of its nodes, m), section by section.
    pub fn section_wire_shapes(&self) -> Vec<(usize, usize, Vec<f64>)> {
        (0..self.wires.len())
            .filter(|&w| !matches!(self.wires[w].role, WireRole::Stitch { .. }))
            .map(|w| {
                let (a, b) = (self.wires[w].first_node, self.wires[w].last_node);
                (w, a, (a..=b).map(|i| self.wire_height(w, i)).collect())
            })
            .collect()
    }

    /// Static height of every dropper's top, on the wire it hangs from (m).
    pub fn dropper_top_heights(&self) -> Vec<f64> {
        self.droppers
            .iter()
            .map(|d| self.wire_height(d.hangs_from, d.node))
            .collect()
    }

    /// The static shape of every stitch wire: its first node and its height at each of its
    /// nodes (m).
    pub fn stitch_wire_shapes(&self) -> Vec<(usize, Vec<f64>)> {
        (0..self.wires.len())
            .filter(|&w| matches!(self.wires[w].role, WireRole::Stitch { .. }))
            .map(|w| {
                let (a, b) = (self.wires[w].first_node, self.wires[w].last_node);
                (a, (a..=b).map(|i| self.wire_height(w, i)).collect())
            })
            .collect()
    }

    /// Index of the support nearest to `x` (the later one at a midpoint).
    pub fn nearest_support(&self, x: f64) -> usize {
        let s = &self.supports;
        let i = s.partition_point(|p| p.x_m <= x);
        if i == 0 {
            0
        } else if i == s.len() {
            s.len() - 1
        } else if x - s[i - 1].x_m < s[i].x_m - x {
            i - 1
        } else {
            i
        }
    }

    /// Span of each element: the support before it (`0 ..= spans − 1`).
    pub fn span_of_element(&self, e: usize) -> usize {
        let s = &self.supports;
        s.partition_point(|p| p.node <= e)
            .clamp(1, s.len().max(2) - 1)
            - 1
    }

    /// Sum of all static support and anchor reactions (N), to balance the total weight.
    pub fn total_reaction_n(&self) -> f64 {
        self.supports
            .iter()
            .chain(&self.overlap_arms)
            .map(|s| s.messenger_reaction_n + s.contact_reaction_n)
            .sum()
    }
}
