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

use crate::case::{Case, Damping, GRAVITY};
use crate::fem;
use crate::integrator::MassDamping;
use crate::linalg::{Factor, Triplets, combine_upper};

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

/// Static shape finding failed (e.g. a dropper would be in compression).
#[derive(Debug, Clone)]
pub struct StaticsError(pub String);

impl std::fmt::Display for StaticsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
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
    /// w(x) = Σ n[k]·u[dofs[k]] (fixed DOFs are given weight 0).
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

    /// Builds and solves the static state of the line in `case`.
    pub fn build(case: &Case) -> Result<Catenary, StaticsError> {
        let l = &case.line;
        let h = l.element_length_m;
        let per_span = case.elements_per_span();
        let n_el = per_span * l.spans;
        let n_nodes = n_el + 1;
        let node_x_m: Vec<f64> = (0..n_nodes).map(|i| i as f64 * h).collect();

        // DOF map: w fixed at both anchored ends.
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
        let n_free = next as usize;
        let map = |node: usize, local: usize| -> Option<usize> {
            let d = dof_map[4 * node + local];
            (d != FIXED).then_some(d as usize)
        };

        // Supports at span ends; dropper stations inside spans.
        let mut supports = Vec::new();
        for s in 0..=l.spans {
            let node = s * per_span;
            supports.push(Support {
                node,
                x_m: node_x_m[node],
                cw_dof: map(node, CW_W),
                messenger_reaction_n: 0.0,
                contact_reaction_n: 0.0,
            });
        }
        let presag = |j: usize| l.presag_m.get(j).copied().unwrap_or(0.0);
        let mut droppers = Vec::new();
        let mut dropper_target = Vec::new();
        for s in 0..l.spans {
            for (j, &d) in l.dropper_positions_m.iter().enumerate() {
                let node = s * per_span + (d / h).round() as usize;
                droppers.push(Dropper {
                    node,
                    x_m: node_x_m[node],
                    cw_dof: map(node, CW_W).expect("dropper inside a span"),
                    mw_dof: map(node, MW_W).expect("dropper inside a span"),
                    stiffness_n_per_m: case.droppers.stiffness_n_per_m,
                    static_force_n: 0.0,
                    length_m: l.encumbrance_m,
                });
                dropper_target.push(-presag(j));
            }
        }

        // Wire matrices (do not depend on the droppers' lengths).
        let cw = &case.contact_wire;
        let mw = &case.messenger_wire;
        let mut mass_wire_cw = Triplets::new(n_free);
        let mut mass_wire_mw = Triplets::new(n_free);
        let mut stiffness = Triplets::new(n_free);
        let mut f_wires = vec![0.0; n_free];
        let kc = fem::beam_stiffness(cw.bending_stiffness_nm2, cw.tension_n, h);
        let km = fem::beam_stiffness(mw.bending_stiffness_nm2, mw.tension_n, h);
        let mc = fem::beam_mass(cw.linear_density_kg_per_m, h);
        let mm = fem::beam_mass(mw.linear_density_kg_per_m, h);
        let qc = fem::uniform_load(-cw.linear_density_kg_per_m * GRAVITY, h);
        let qm = fem::uniform_load(-mw.linear_density_kg_per_m * GRAVITY, h);
        for e in 0..n_el {
            for (w, t, ke, me, qe, mt) in [
                (CW_W, CW_T, &kc, &mc, &qc, &mut mass_wire_cw),
                (MW_W, MW_T, &km, &mm, &qm, &mut mass_wire_mw),
            ] {
                let dofs = [map(e, w), map(e, t), map(e + 1, w), map(e + 1, t)];
                for a in 0..4 {
                    let Some(da) = dofs[a] else { continue };
                    f_wires[da] += qe[a];
                    for b in 0..4 {
                        let Some(db) = dofs[b] else { continue };
                        if db >= da {
                            stiffness.add_sym(da, db, ke[a][b]);
                            mt.add_sym(da, db, me[a][b]);
                        }
                    }
                }
            }
        }
        // Support springs and the constant lumped masses.
        let sup = &case.supports;
        let mut lumped_fixed = vec![0.0; n_free];
        for s in supports.iter().filter(|s| s.cw_dof.is_some()) {
            let c = map(s.node, CW_W).expect("interior");
            let m = map(s.node, MW_W).expect("interior");
            stiffness.add_sym(c, c, sup.steady_arm_stiffness_n_per_m);
            stiffness.add_sym(m, m, sup.messenger_stiffness_n_per_m);
            lumped_fixed[c] += sup.steady_arm_mass_kg;
            lumped_fixed[m] += sup.messenger_mass_kg;
        }
        for d in &droppers {
            let k = d.stiffness_n_per_m;
            stiffness.add_sym(d.cw_dof, d.cw_dof, k);
            stiffness.add_sym(d.mw_dof, d.mw_dof, k);
            stiffness.add_sym(d.cw_dof, d.mw_dof, -k);
            lumped_fixed[d.cw_dof] += case.droppers.contact_clamp_mass_kg;
            lumped_fixed[d.mw_dof] += case.droppers.messenger_clamp_mass_kg;
        }
        let mut static_factor = Factor::new(&combine_upper(&[(1.0, &stiffness)]), 1, true)
            .map_err(|_| StaticsError("the static stiffness matrix is singular".into()))?;

        // Unknown preloads π: dropper shortenings s (F = k(s + w_m − w_c)), messenger-support
        // and steady-arm offsets p (F = k(p − w)). Targets: contact wire at the droppers at its
        // design height, both wires at their support heights. Linear: u = K⁻¹(f_g + B·π).
        let interior: Vec<&Support> = supports.iter().filter(|s| s.cw_dof.is_some()).collect();
        let mut patterns: Vec<Vec<(usize, f64)>> = Vec::new();
        let mut targets: Vec<(usize, f64)> = Vec::new();
        for (d, &t) in droppers.iter().zip(&dropper_target) {
            let k = d.stiffness_n_per_m;
            patterns.push(vec![(d.cw_dof, k), (d.mw_dof, -k)]);
            targets.push((d.cw_dof, t));
        }
        for s in &interior {
            let m = map(s.node, MW_W).expect("interior");
            let c = map(s.node, CW_W).expect("interior");
            patterns.push(vec![(m, sup.messenger_stiffness_n_per_m)]);
            targets.push((m, 0.0));
            patterns.push(vec![(c, sup.steady_arm_stiffness_n_per_m)]);
            targets.push((c, 0.0));
        }
        let np = patterns.len();
        // Influence columns K⁻¹·bⱼ do not depend on the dropper masses: compute them once.
        let mut influence = vec![0.0; n_free * np];
        for (j, p) in patterns.iter().enumerate() {
            let col = &mut influence[j * n_free..(j + 1) * n_free];
            for &(d, v) in p {
                col[d] += v;
            }
            static_factor.solve_in_place(col, 1);
        }
        let mut a = nalgebra::DMatrix::<f64>::zeros(np, np);
        for (i, &(dof, _)) in targets.iter().enumerate() {
            for j in 0..np {
                a[(i, j)] = influence[j * n_free + dof];
            }
        }
        let a_lu = a.lu();

        // Fixed point on the dropper masses (they depend on the lengths the statics give).
        let mut u = vec![0.0; n_free];
        let mut preload = vec![0.0; np];
        let mut lumped = lumped_fixed.clone();
        let mut f = vec![0.0; n_free];
        for _iteration in 0..20 {
            lumped.copy_from_slice(&lumped_fixed);
            for d in &droppers {
                let half = 0.5 * case.droppers.linear_density_kg_per_m * d.length_m;
                lumped[d.cw_dof] += half;
                lumped[d.mw_dof] += half;
            }
            for i in 0..n_free {
                f[i] = f_wires[i] - lumped[i] * GRAVITY;
            }
            let mut ug = f.clone();
            static_factor.solve_in_place(&mut ug, 1);
            let rhs =
                nalgebra::DVector::from_iterator(np, targets.iter().map(|&(dof, t)| t - ug[dof]));
            let sol = a_lu
                .solve(&rhs)
                .ok_or_else(|| StaticsError("the shape-finding system is singular".into()))?;
            preload.copy_from_slice(sol.as_slice());
            u.copy_from_slice(&ug);
            for j in 0..np {
                let col = &influence[j * n_free..(j + 1) * n_free];
                for i in 0..n_free {
                    u[i] += preload[j] * col[i];
                }
            }
            let mut change: f64 = 0.0;
            for d in droppers.iter_mut() {
                let len = l.encumbrance_m + u[d.mw_dof] - u[d.cw_dof];
                change = change.max((len - d.length_m).abs());
                d.length_m = len;
            }
            if change < 1e-12 {
                break;
            }
        }
        for (j, d) in droppers.iter_mut().enumerate() {
            d.static_force_n = d.stiffness_n_per_m * (preload[j] + u[d.mw_dof] - u[d.cw_dof]);
            if d.static_force_n <= 0.0 || d.length_m <= 0.0 {
                return Err(StaticsError(format!(
                    "the dropper at x = {:.2} m would be in compression (static force {:.1} N, length {:.3} m): the designed contact-wire heights (line.presag_m) cannot be held by droppers",
                    d.x_m, d.static_force_n, d.length_m
                )));
            }
        }
        // Reactions: support springs, and at the anchors the wire end forces from the element
        // equilibrium (residual of the unconstrained element equations).
        let nd = droppers.len();
        for (i, s) in supports.iter_mut().enumerate() {
            if s.cw_dof.is_some() {
                let k = (i - 1) * 2;
                let m = map(s.node, MW_W).expect("interior");
                let c = map(s.node, CW_W).expect("interior");
                s.messenger_reaction_n = sup.messenger_stiffness_n_per_m * (preload[nd + k] - u[m]);
                s.contact_reaction_n =
                    sup.steady_arm_stiffness_n_per_m * (preload[nd + k + 1] - u[c]);
            } else {
                let e = if s.node == 0 { 0 } else { n_el - 1 };
                let a = if s.node == 0 { 0 } else { 2 };
                for (w, t, ke, qe, out) in [
                    (CW_W, CW_T, &kc, &qc, &mut s.contact_reaction_n),
                    (MW_W, MW_T, &km, &qm, &mut s.messenger_reaction_n),
                ] {
                    let dofs = [map(e, w), map(e, t), map(e + 1, w), map(e + 1, t)];
                    let ue: Vec<f64> = dofs.iter().map(|d| d.map_or(0.0, |d| u[d])).collect();
                    let internal: f64 = (0..4).map(|b| ke[a][b] * ue[b]).sum();
                    *out = internal - qe[a];
                }
            }
        }
        let total_lumped: f64 = lumped.iter().sum();
        let total_weight_n = GRAVITY
            * (case.line_length_m() * (cw.linear_density_kg_per_m + mw.linear_density_kg_per_m)
                + total_lumped);

        // Mass (wires consistent + lumped) and mass-like damping.
        let mut mass = Triplets::new(n_free);
        mass.entries.extend_from_slice(&mass_wire_cw.entries);
        mass.entries.extend_from_slice(&mass_wire_mw.entries);
        for (i, &m) in lumped.iter().enumerate() {
            mass.add_sym(i, i, m);
        }
        let (damping, damping_beta_s) = match case.damping {
            Damping::Rayleigh {
                alpha_per_s,
                beta_s,
            } => (MassDamping::rayleigh(n_free, alpha_per_s), beta_s),
            Damping::Distributed {
                coefficient_ns_per_m2,
                beta_s,
            } => {
                // c (N s/m²) on a wire of ρ (kg/m) is (c/ρ)·M_wire; lumped masses undamped.
                let mut scale = vec![0.0; n_free];
                for node in 0..n_nodes {
                    for (local, rho) in [
                        (CW_W, cw.linear_density_kg_per_m),
                        (CW_T, cw.linear_density_kg_per_m),
                        (MW_W, mw.linear_density_kg_per_m),
                        (MW_T, mw.linear_density_kg_per_m),
                    ] {
                        if let Some(d) = map(node, local) {
                            scale[d] = coefficient_ns_per_m2 / rho;
                        }
                    }
                }
                (
                    MassDamping {
                        scale,
                        undamped_mass: lumped.clone(),
                    },
                    beta_s,
                )
            }
        };

        Ok(Catenary {
            element_length_m: h,
            node_x_m,
            dof_map,
            n_free,
            mass,
            damping,
            stiffness,
            damping_beta_s,
            droppers,
            supports,
            static_u: u,
            contact_wire: WireSection::new(cw),
            messenger_wire: WireSection::new(mw),
            reference_height_m: l.contact_wire_height_m,
            encumbrance_m: l.encumbrance_m,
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

    /// Sum of all static support and anchor reactions (N), to balance the total weight.
    pub fn total_reaction_n(&self) -> f64 {
        self.supports
            .iter()
            .map(|s| s.messenger_reaction_n + s.contact_reaction_n)
            .sum()
    }
}
