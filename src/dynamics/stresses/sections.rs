//! How a section's curvature is read off the state: a wire's node by node
//! ([`WireSections`], the mean of its two elements' end curvatures, with the fixed DOFs
//! taken out), and both wires at once where the layout allows ([`Stations`]).

use super::WireStress;
use crate::case::{GRAVITY, Wire};
use crate::catenary::bending::{Bending, Coefficients, MovingKink};
use crate::catenary::{CW_W, Catenary};

/// Marks a fixed DOF (none to read).
pub(crate) const FIXED_DOF: u32 = u32::MAX;

/// How a node's curvature is read off the state: κ = κ_static + cu·u + ca·a over the six
/// DOFs (w, θ of the node before, the node, the node after; a fixed DOF has weight 0 and
/// reads DOF 0), the mean of its elements' end curvatures.
#[derive(Clone, Copy, Debug)]
pub(super) struct NodeSection {
    pub(super) dofs: [u32; 6],
    /// Index into `WireSections::weights`.
    pub(super) weights: u32,
    pub(super) kappa_static: f64,
}

/// One wire's sections and how to read them.
#[derive(Clone)]
pub(super) struct WireSections {
    pub(super) stress: WireStress,
    pub(super) bending: Bending,
    /// Every node's section.
    pub(super) nodes: Vec<NodeSection>,
    /// The distinct (cu, ca) of the nodes (interior nodes share one).
    pub(super) weights: Vec<([f64; 6], [f64; 6])>,
    /// Per element, the (w, θ) DOFs of both its nodes on the wire in running over it, and
    /// their static values (an element's end values for the contact point's section).
    pub(super) element_dofs: Vec<[(u32, f64); 4]>,
    /// The weight −ρg (N/m).
    pub(super) weight_n_per_m: f64,
    /// The end curvature of an element as a map of its end values, before the fixed DOFs
    /// are taken out: at s = h (a node's element before it) and s = 0 (after it).
    pub(super) ends: [Coefficients; 2],
    /// The kink of a contact force moving at the run's speed, and its decay over one
    /// element, e^{−h/λ_v}.
    pub(super) kink: MovingKink,
    pub(super) kink_decay: f64,
}

impl WireSections {
    /// The running pair's wire `w` (CW_W: contact wire, MW_W: messenger; `t` its θ) over
    /// the whole line: each node read on the wire in running there.
    pub(super) fn new(cat: &Catenary, wire: &Wire, w: usize, t: usize, speed_mps: f64) -> Self {
        debug_assert_eq!(t, w + 1);
        // the wire's index within its section's pair (contact wire 0, messenger 1): each
        // node's section is read on the wire in running there, the same wire for all the
        // nodes of its stencil (in an overlap, where the running wire changes, a stencil
        // never mixes two sections' wires)
        let offset = w / 2;
        let last = cat.n_nodes() - 1;
        Self::build(
            cat,
            wire,
            (0, last),
            |j| cat.running_wire_at_node(j) + offset,
            |e| cat.running_wire(e) + offset,
            speed_mps,
        )
    }

    /// One wire of the mesh (index `index` in [`Catenary::wires`]) over its own nodes, node
    /// `j` of the line at `nodes[j − first_node]`: its ends are the wire's ends (an anchor,
    /// or a stitch wire's clamp), where a node has one element.
    pub(super) fn on_wire(cat: &Catenary, index: usize, speed_mps: f64) -> Self {
        let mw = &cat.wires[index];
        Self::build(
            cat,
            &mw.wire,
            (mw.first_node, mw.last_node),
            |_| index,
            |_| index,
            speed_mps,
        )
    }

    /// The sections of nodes `first..=last`, node j read on wire `node_wire(j)` and element
    /// e on `element_wire(e)` (indices in [`Catenary::wires`]).
    fn build(
        cat: &Catenary,
        wire: &Wire,
        (first, last): (usize, usize),
        node_wire: impl Fn(usize) -> usize,
        element_wire: impl Fn(usize) -> usize,
        speed_mps: f64,
    ) -> Self {
        let h = cat.element_length_m;
        let bending = Bending::new(
            wire.bending_stiffness_nm2,
            wire.tension_n,
            wire.linear_density_kg_per_m,
            h,
        );
        let weight_n_per_m = -wire.linear_density_kg_per_m * GRAVITY;
        let lookup = |wire: usize, nd: usize, k: usize| match cat.wires[wire].dof(nd, k) {
            Some(d) => (d as u32, cat.static_u[d]),
            None => (FIXED_DOF, 0.0),
        };
        let element_dofs: Vec<[(u32, f64); 4]> = (first..last)
            .map(|e| {
                let wire = element_wire(e);
                std::array::from_fn(|k| lookup(wire, e + k / 2, k % 2))
            })
            .collect();
        // end curvature of the element before (at s = h) and after (at s = 0)
        let (before, after) = (bending.coefficients(h), bending.coefficients(0.0));
        let mut weights: Vec<([f64; 6], [f64; 6])> = Vec::new();
        let mut nodes = Vec::with_capacity(last + 1 - first);
        for j in first..=last {
            let sides = [(j > first, &before, 0usize), (j < last, &after, 2usize)];
            let share = if j > first && j < last { 0.5 } else { 1.0 };
            let (mut cu, mut ca, mut cq) = ([0.0; 6], [0.0; 6], 0.0);
            for (present, c, at) in sides {
                if present {
                    for k in 0..4 {
                        cu[at + k] += share * c.cu[k];
                        ca[at + k] += share * c.ca[k];
                    }
                    cq += share * c.cq;
                }
            }
            let mut dofs = [0u32; 6];
            let mut kappa_static = cq * weight_n_per_m;
            let wire = node_wire(j);
            for k in 0..6 {
                let nd = (j + k / 2)
                    .checked_sub(1)
                    .filter(|&n| n >= first && n <= last);
                let (d, st) = nd.map_or((FIXED_DOF, 0.0), |n| lookup(wire, n, k % 2));
                if d == FIXED_DOF {
                    cu[k] = 0.0;
                    ca[k] = 0.0;
                } else {
                    dofs[k] = d;
                    kappa_static += cu[k] * st;
                }
            }
            let at = match weights.iter().position(|x| *x == (cu, ca)) {
                Some(i) => i,
                None => {
                    weights.push((cu, ca));
                    weights.len() - 1
                }
            };
            nodes.push(NodeSection {
                dofs,
                weights: at as u32,
                kappa_static,
            });
        }
        WireSections {
            stress: WireStress::of(wire),
            kink: MovingKink::new(&bending, speed_mps),
            kink_decay: (-h / MovingKink::new(&bending, speed_mps).lambda_m).exp(),
            bending,
            nodes,
            weights,
            element_dofs,
            weight_n_per_m,
            ends: [before, after],
        }
    }

    /// The curvature of node `j` for K lanes (`u`, `a`: the rows of the dynamic
    /// displacement and acceleration, a DOF's value in each lane), without the kinks of the
    /// contact forces near it.
    #[inline(always)]
    pub(super) fn node_kappa<const K: usize>(
        &self,
        j: usize,
        u: &[[f64; K]],
        a: &[[f64; K]],
    ) -> [f64; K] {
        let nd = &self.nodes[j];
        let (cu, ca) = &self.weights[nd.weights as usize];
        let mut k = [nd.kappa_static; K];
        for i in 0..6 {
            let x = u[nd.dofs[i] as usize];
            for l in 0..K {
                k[l] += cu[i] * x[l];
            }
        }
        for i in 0..6 {
            let x = a[nd.dofs[i] as usize];
            for l in 0..K {
                k[l] += ca[i] * x[l];
            }
        }
        k
    }

    /// The end values (static + dynamic) and accelerations of element `e` for K lanes.
    #[inline(always)]
    pub(super) fn element_values<const K: usize>(
        &self,
        e: usize,
        u: &[[f64; K]],
        a: &[[f64; K]],
    ) -> ([[f64; K]; 4], [[f64; K]; 4]) {
        let mut ue = [[0.0; K]; 4];
        let mut ae = [[0.0; K]; 4];
        for k in 0..4 {
            let (d, st) = self.element_dofs[e][k];
            if d != FIXED_DOF {
                let (x, y) = (u[d as usize], a[d as usize]);
                for l in 0..K {
                    ue[k][l] = st + x[l];
                    ae[k][l] = y[l];
                }
            }
        }
        (ue, ae)
    }

    /// What an element's end curvature (`end`) makes of a kink with the values `g0`, `g1`
    /// (G, G', G'', G''') at its two ends: the part of it the recovery would see.
    pub(super) fn kink_recovered(&self, end: &Coefficients, g0: &[f64; 4], g1: &[f64; 4]) -> f64 {
        let v2 = self.kink.speed_mps * self.kink.speed_mps;
        let (u, a) = ([g0[0], g0[1], g1[0], g1[1]], [g0[2], g0[3], g1[2], g1[3]]);
        (0..4)
            .map(|k| end.cu[k] * u[k] + end.ca[k] * v2 * a[k])
            .sum()
    }

    /// The share of element `e`'s end curvature in node `j`'s section (see `new`).
    pub(super) fn share(&self, j: usize) -> f64 {
        if j > 0 && j + 1 < self.nodes.len() {
            0.5
        } else {
            1.0
        }
    }
}

/// Both wires' curvature at the nodes whose node before and node after hold all four DOFs
/// (every node but the two next to each anchor): their twelve DOFs are consecutive (three
/// nodes of contact wire w, θ, messenger w, θ), so a node's two curvatures are four running
/// sums over them, one per DOF of a node, with weights the same at every such node.
#[derive(Clone, Debug)]
pub(super) struct Stations {
    /// Per node, its node before's first DOF, or `FIXED_DOF` where the layout differs (the
    /// wire-by-wire sections serve those).
    pub(super) first_dof: Vec<u32>,
    /// The weights of u and a: node before, node, node after × (contact wire w, θ,
    /// messenger w, θ).
    pub(super) cu: [[f64; 4]; 3],
    pub(super) ca: [[f64; 4]; 3],
}

impl Stations {
    /// The nodes of `cat` where the two wires' sections take the same interior weights.
    pub(super) fn new(cat: &Catenary, wires: &[WireSections; 2]) -> Self {
        let n = cat.n_nodes();
        let interior = |w: &WireSections| w.nodes.get(n / 2).map_or(0, |s| s.weights);
        let (ic, im) = (interior(&wires[0]), interior(&wires[1]));
        let first_dof = (0..n)
            .map(|j| {
                let Some(d0) = j.checked_sub(1).and_then(|p| cat.dof(p, CW_W)) else {
                    return FIXED_DOF;
                };
                let consecutive = (0..3).all(|p| {
                    (0..4).all(|q| cat.dof(j - 1 + p, q).is_some_and(|d| d == d0 + 4 * p + q))
                });
                let same = wires[0].nodes[j].weights == ic && wires[1].nodes[j].weights == im;
                if consecutive && same && j + 1 < n {
                    d0 as u32
                } else {
                    FIXED_DOF
                }
            })
            .collect();
        let (wc, wm) = (
            &wires[0].weights[ic as usize],
            &wires[1].weights[im as usize],
        );
        let pick = |c: &[f64; 6], m: &[f64; 6]| {
            std::array::from_fn(|p| [c[2 * p], c[2 * p + 1], m[2 * p], m[2 * p + 1]])
        };
        Stations {
            first_dof,
            cu: pick(&wc.0, &wm.0),
            ca: pick(&wc.1, &wm.1),
        }
    }

    /// The two wires' curvature at a node for K lanes, from the rows of u and a starting at
    /// its node before's first DOF and the node's static curvatures.
    #[inline(always)]
    pub(super) fn kappa<const K: usize>(
        &self,
        u: &[[f64; K]],
        a: &[[f64; K]],
        kappa_static: [f64; 2],
    ) -> [[f64; K]; 2] {
        let (u, a) = (&u[..12], &a[..12]);
        let mut v = [[0.0; K]; 4];
        for p in 0..3 {
            for q in 0..4 {
                for l in 0..K {
                    v[q][l] += self.cu[p][q] * u[4 * p + q][l];
                }
            }
        }
        for p in 0..3 {
            for q in 0..4 {
                for l in 0..K {
                    v[q][l] += self.ca[p][q] * a[4 * p + q][l];
                }
            }
        }
        let mut out = [[0.0; K]; 2];
        for l in 0..K {
            out[0][l] = kappa_static[0] + (v[0][l] + v[1][l]);
            out[1][l] = kappa_static[1] + (v[2][l] + v[3][l]);
        }
        out
    }
}
