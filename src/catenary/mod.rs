//! The catenary: mesh, assembly of mass, damping and stiffness, and the static shape finding
//! that gives the contact wire its designed heights.
//!
//! Both wires share one mesh of nodes at `x = i·h`. The DOFs of one station are interleaved
//! (contact wire w, θ; messenger w, θ), which keeps the matrix banded (half-bandwidth 5) and the
//! Cholesky factor thin. Both wire ends are anchored (w = 0, θ free). Interior supports carry the
//! messenger on a spring (the cantilever) and the contact wire on a spring (the steady arm);
//! droppers are springs between the two wires at one station, tension only.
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
pub mod waves;

pub use damping::MassDamping;

use crate::Result;
use crate::case::{Case, GRAVITY};
use crate::linalg::Triplets;
use assembly::Mesh;
use element as fem;

/// DOF within a station: contact wire (w, θ), messenger (w, θ).
pub const CW_W: usize = 0;
pub const CW_T: usize = 1;
pub const MW_W: usize = 2;
pub const MW_T: usize = 3;
const FIXED: u32 = u32::MAX;

#[derive(Clone, Debug)]
pub struct Dropper {
    pub node: usize,
    pub x_m: f64,
    /// Free DOF of the contact-wire and messenger w at this station.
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
    /// Free DOF of the contact wire w (None at the anchored ends).
    pub cw_dof: Option<usize>,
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
    /// Full DOF (4 per station) → free DOF, or `u32::MAX` where fixed.
    dof_map: Vec<u32>,
    pub n_free: usize,
    /// Mass and stiffness `K` (all droppers taut), free DOFs, full symmetric triplets.
    /// Damping is `C = D + beta_s·K` with the mass-like `D = S·(M − E)`.
    pub mass: Triplets,
    pub damping: MassDamping,
    pub stiffness: Triplets,
    pub damping_beta_s: f64,
    pub droppers: Vec<Dropper>,
    pub supports: Vec<Support>,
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

    /// Free index of (node, local DOF), or None where fixed.
    pub fn dof(&self, node: usize, local: usize) -> Option<usize> {
        let d = self.dof_map[4 * node + local];
        (d != FIXED).then_some(d as usize)
    }

    /// Value of a free-DOF vector at (node, local DOF); 0 where fixed.
    pub fn value(&self, u: &[f64], node: usize, local: usize) -> f64 {
        self.dof(node, local).map_or(0.0, |d| u[d])
    }

    /// The contact-wire element under `x` and the Hermite interpolation there:
    /// w(x) = Σ n\[k\]·u\[dofs\[k\]\] (fixed DOFs are given weight 0).
    pub fn contact_interpolation(&self, x: f64) -> ([usize; 4], [f64; 4]) {
        let h = self.element_length_m;
        let ne = self.n_nodes() - 1;
        let e = ((x / h).floor() as isize).clamp(0, ne as isize - 1) as usize;
        let xi = ((x - e as f64 * h) / h).clamp(0.0, 1.0);
        let mut n = fem::hermite(xi, h);
        let locals = [(e, CW_W), (e, CW_T), (e + 1, CW_W), (e + 1, CW_T)];
        let mut dofs = [0usize; 4];
        for k in 0..4 {
            match self.dof(locals[k].0, locals[k].1) {
                Some(d) => dofs[k] = d,
                None => n[k] = 0.0,
            }
        }
        (dofs, n)
    }

    /// Static contact-wire displacement (from the reference) at `x`.
    pub fn static_contact_wire_at(&self, x: f64) -> f64 {
        let (d, n) = self.contact_interpolation(x);
        (0..4).map(|k| n[k] * self.static_u[d[k]]).sum()
    }

    /// Builds the line in `case` and finds its static state (the numerics are explained in
    /// `catenary/statics.rs`): mesh and DOFs, supports and droppers, assembly, shape finding, reactions,
    /// mass and damping. Memory and time are linear in the number of elements.
    pub fn build(case: &Case) -> Result<Catenary> {
        let mesh = Mesh::new(case)?;
        let mut supports = assembly::supports(&mesh);
        let (mut droppers, dropper_target) = assembly::droppers(case, &mesh)?;
        let asm = assembly::assemble(case, &mesh, &supports, &droppers)?;
        let state = statics::find_shape(
            case,
            &mesh,
            &asm,
            &mut droppers,
            &dropper_target,
            &mut supports,
        )?;
        assembly::anchor_reactions(case, &mesh, &state.u, &mut supports);

        let cw = &case.contact_wire;
        let mw = &case.messenger_wire;
        let total_lumped: f64 = state.lumped.iter().sum();
        let total_weight_n = GRAVITY
            * (case.line_length_m() * (cw.linear_density_kg_per_m + mw.linear_density_kg_per_m)
                + total_lumped);
        let (mass, damping, damping_beta_s) =
            assembly::mass_and_damping(case, &mesh, asm.wire_mass, &state.lumped);
        Ok(Catenary {
            element_length_m: mesh.h,
            n_free: mesh.n_free,
            node_x_m: mesh.node_x_m,
            dof_map: mesh.dof_map,
            mass,
            damping,
            stiffness: asm.stiffness,
            damping_beta_s,
            droppers,
            supports,
            static_u: state.u,
            contact_wire: WireSection::new(cw),
            messenger_wire: WireSection::new(mw),
            reference_height_m: case.line.contact_wire_height_m,
            encumbrance_m: case.line.encumbrance_m,
            total_weight_n,
        })
    }

    /// Static height above rail of the contact wire and the messenger at every node (m).
    pub fn static_heights(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.n_nodes();
        let cw = (0..n)
            .map(|i| self.reference_height_m + self.value(&self.static_u, i, CW_W))
            .collect();
        let mw = (0..n)
            .map(|i| {
                self.reference_height_m + self.encumbrance_m + self.value(&self.static_u, i, MW_W)
            })
            .collect();
        (cw, mw)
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
            .map(|s| s.messenger_reaction_n + s.contact_reaction_n)
            .sum()
    }
}
