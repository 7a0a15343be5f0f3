//! The monitor stage of a step: extremes over the run (support uplift, the uplift envelope of
//! both wires, dropper forces, wire stresses) and the divergence check. Nothing here changes
//! the state.

use crate::case::{Case, Wire};
use crate::catenary::{CW_T, CW_W, Catenary, Dropper, MW_T, MW_W};
use crate::fem;

/// A wire or pantograph displacement beyond this is taken as divergence (m).
pub const RUNAWAY_M: f64 = 3.0;

/// Extremes tracked over the run.
#[derive(Clone, Debug, Default)]
pub struct Extremes {
    /// Largest contact-wire uplift at every support (m).
    pub support_uplift_max_m: Vec<f64>,
    /// The uplift envelope along the line: largest and smallest displacement from the static
    /// shape over the run at every node (m, upwards positive; 0 at fixed nodes), contact wire
    /// and messenger, checked every step; empty unless asked for
    /// ([`Monitor::track_uplift_envelope`], `Observer::uplift_envelope`): it costs about 5 % of
    /// a step.
    pub contact_wire_uplift_max_m: Vec<f64>,
    pub contact_wire_uplift_min_m: Vec<f64>,
    pub messenger_uplift_max_m: Vec<f64>,
    pub messenger_uplift_min_m: Vec<f64>,
    /// Largest and smallest force in every dropper (N).
    pub dropper_force_max_n: Vec<f64>,
    pub dropper_force_min_n: Vec<f64>,
    /// Steps during which each dropper was slack.
    pub dropper_slack_steps: Vec<u64>,
    /// Largest stress (axial + bending, extreme fibre) per span: contact wire, messenger (Pa).
    pub contact_wire_stress_max_pa: Vec<f64>,
    pub messenger_stress_max_pa: Vec<f64>,
    /// Smallest stress per span over the run (Pa).
    pub contact_wire_stress_min_pa: Vec<f64>,
    pub messenger_stress_min_pa: Vec<f64>,
    /// Largest stress range max − min over the run at one element, per span (Pa): the
    /// fatigue quantity (a range at one place, not the spread over the span).
    pub contact_wire_stress_range_pa: Vec<f64>,
    pub messenger_stress_range_pa: Vec<f64>,
    /// The largest stress per span in the static state alone (Pa).
    pub contact_wire_stress_static_pa: Vec<f64>,
    pub messenger_stress_static_pa: Vec<f64>,
}

/// Axial and bending stress of one wire.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WireStress {
    /// T/A (Pa).
    pub axial_pa: f64,
    /// Bending stress at the extreme fibre per unit curvature (Pa·m), see [`WireStress::of`].
    pub bending_pa_per_curvature: f64,
}

impl WireStress {
    /// Stresses of a wire from its tension, cross-section A, bending stiffness EI and strands.
    ///
    /// The extreme-fibre bending stress is E·κ·c with c the distance of the fibre from the axis
    /// the fibre bends about:
    /// - solid round wire (`strand_diameter_m = None`): one bar of diameter D, I = A²/4π,
    ///   c = D/2 = √(A/π), so σ_b = EI·κ·c/I;
    /// - stranded wire with strands of diameter d: the strands slip over one another and each
    ///   bends about its own axis, so c = d/2 and σ_b = E·κ·d/2. E is the material's modulus.
    ///   The case's EI is the cable's effective bending stiffness used by the dynamics, close
    ///   to that of the solid bar of the same area (EN 50318 messenger: 131.7 N·m², against
    ///   E·A²/4π = 126 N·m² for bronze at 110 GPa); its strands alone would give n·E·πd⁴/64,
    ///   about 6 N·m². So E is taken from the solid equivalent, E = EI/(A²/4π), and
    ///   σ_b = EI·κ·d/(2·A²/4π) = 2π·EI·κ·d/A²: the solid bar's stress scaled by d/D.
    ///   (With the strands' own EI = n·E·πd⁴/64 and A = n·πd²/4 the same E·κ·d/2 reads
    ///   8·EI·κ/(A·d); used with the case's effective EI that form would give E ≈ 2 TPa for the
    ///   EN 50318 messenger, so it is not used.)
    pub fn of(w: &Wire) -> Self {
        let a = w.cross_section_m2;
        let i = a * a / (4.0 * std::f64::consts::PI);
        let bending = match w.strand_diameter_m {
            Some(d) => w.bending_stiffness_nm2 * (d / 2.0) / i,
            None => {
                let c = (a / std::f64::consts::PI).sqrt();
                w.bending_stiffness_nm2 * c / i
            }
        };
        WireStress {
            axial_pa: w.tension_n / a,
            bending_pa_per_curvature: bending,
        }
    }

    /// [`WireStress::element_pa_with`] for K lanes (`ue[k][l]`: end value k of lane l), the
    /// same operations per lane: each curvature a sum from −0 over k = 0..4 (the fold of
    /// `Iterator::sum`).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub fn element_pa_lanes<const K: usize>(&self, ue: &[[f64; K]; 4], c: &Curvature) -> [f64; K] {
        let (b0, b1) = (&c.start, &c.end);
        let (mut k0, mut k1) = ([-0.0; K], [-0.0; K]);
        for k in 0..4 {
            for l in 0..K {
                k0[l] += b0[k] * ue[k][l];
                k1[l] += b1[k] * ue[k][l];
            }
        }
        let mut s = [0.0; K];
        for l in 0..K {
            s[l] = self.axial_pa + self.bending_pa_per_curvature * k0[l].abs().max(k1[l].abs());
        }
        s
    }

    /// The larger stress at the two ends of a beam element of length h with end values
    /// (w₀, θ₀, w₁, θ₁): T/A + σ_b/κ·|κ|, κ from the Hermite curvature.
    pub fn element_pa(&self, ue: &[f64; 4], h: f64) -> f64 {
        self.element_pa_with(ue, &Curvature::of(h))
    }

    /// As `element_pa`, with the curvature vectors of the element length given (computed
    /// once per run instead of once per element: the same values, the same result).
    #[inline]
    pub fn element_pa_with(&self, ue: &[f64; 4], c: &Curvature) -> f64 {
        let (b0, b1) = (&c.start, &c.end);
        let k0: f64 = (0..4).map(|k| b0[k] * ue[k]).sum();
        let k1: f64 = (0..4).map(|k| b1[k] * ue[k]).sum();
        self.axial_pa + self.bending_pa_per_curvature * k0.abs().max(k1.abs())
    }
}

/// Hermite curvature vectors at both ends of an element of length h: κ = b·(w₀, θ₀, w₁, θ₁).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Curvature {
    pub start: [f64; 4],
    pub end: [f64; 4],
}

impl Curvature {
    pub fn of(h: f64) -> Self {
        Curvature {
            start: fem::hermite_curvature(0.0, h),
            end: fem::hermite_curvature(1.0, h),
        }
    }
}

avx2_or_portable! {
    /// Folds the stresses of consecutive elements into their extremes: element j has the
    /// node values (w[j], t[j]) and (w[j+1], t[j+1]) at its ends. The arithmetic of
    /// [`WireStress::element_pa_with`], element by element, in a loop over contiguous arrays
    /// (vectorised over the elements).
    fn element_extremes(
        section: &WireStress,
        c: &Curvature,
        w: &[f64],
        t: &[f64],
        max: &mut [f64],
        min: &mut [f64],
    ) {
        let m = max.len();
        assert!(min.len() == m && w.len() == m + 1 && t.len() == m + 1);
        for (((((w0, w1), t0), t1), mx), mn) in w
            .iter()
            .zip(&w[1..])
            .zip(t)
            .zip(&t[1..])
            .zip(max.iter_mut())
            .zip(min.iter_mut())
        {
            let s = section.element_pa_with(&[*w0, *t0, *w1, *t1], c);
            *mx = mx.max(s);
            *mn = mn.min(s);
        }
    }
}

/// Stress of every element of one wire: static, and extremes over the run.
struct WireTrack {
    /// Per node, its (w, θ) DOF of this wire (`FIXED_NODE_DOF`: fixed) and static value.
    nodes: Vec<[(u32, f64); 2]>,
    section: WireStress,
    static_pa: Vec<f64>,
    max_pa: Vec<f64>,
    min_pa: Vec<f64>,
}

impl WireTrack {
    /// The largest (`max`) or smallest stress of every element so far.
    fn extreme(&self, max: bool) -> &[f64] {
        if max { &self.max_pa } else { &self.min_pa }
    }
}

/// Force in a dropper (N): 0 while slack (its correction λ > 0 cancels the compression the
/// linear spring would carry), else the linear spring force.
pub fn dropper_force_n(d: &Dropper, u: &[f64], slack_lambda: f64) -> f64 {
    dropper_force_at(d, |i| u[i], slack_lambda)
}

/// As [`dropper_force_n`], with the displacement given by its entries (the same arithmetic).
#[inline]
fn dropper_force_at(d: &Dropper, u: impl Fn(usize) -> f64, slack_lambda: f64) -> f64 {
    if slack_lambda > 0.0 {
        0.0
    } else {
        d.force_at_n(u(d.mw_dof), u(d.cw_dof))
    }
}

/// The extremes of a run and what is needed to update them each step.
pub struct Monitor {
    extremes: Extremes,
    /// Contact wire, messenger.
    wires: [WireTrack; 2],
    /// Span (0-based) of each contact-wire element.
    span_of_element: Vec<usize>,
    spans: usize,
    /// Elements either side of a head whose stress is checked every step.
    stress_reach: usize,
    /// Scratch of `stresses_near`: the (w, θ) values of the nodes it reads.
    node_w: Vec<f64>,
    node_t: Vec<f64>,
    curvature: Curvature,
    /// (node, free vertical DOF) of every node not fixed: contact wire, messenger.
    vertical_dofs: [Vec<(usize, usize)>; 2],
}

impl Monitor {
    /// Extremes at the static state (the run's initial state).
    pub fn new(case: &Case, cat: &Catenary) -> Self {
        let spans = cat.supports.len().saturating_sub(1);
        let elements = cat.n_nodes().saturating_sub(1);
        // the longest span's elements (a regular line's elements per span)
        let per_span = cat
            .supports
            .windows(2)
            .map(|w| w[1].node - w[0].node)
            .max()
            .unwrap_or(0);
        let nd = cat.droppers.len();
        let track = |w: usize, t: usize, wire: &Wire| {
            let section = WireStress::of(wire);
            let static_pa: Vec<f64> = (0..elements)
                .map(|e| {
                    section.element_pa(
                        &element_values(cat, &cat.static_u, e, w, t),
                        cat.element_length_m,
                    )
                })
                .collect();
            let nodes = (0..cat.n_nodes())
                .map(|nd| {
                    [w, t].map(|local| match cat.dof(nd, local) {
                        Some(d) => (d as u32, cat.static_u[d]),
                        None => (FIXED_NODE_DOF, 0.0),
                    })
                })
                .collect();
            WireTrack {
                nodes,
                section,
                max_pa: static_pa.clone(),
                min_pa: static_pa.clone(),
                static_pa,
            }
        };
        Monitor {
            extremes: Extremes {
                support_uplift_max_m: vec![0.0; cat.supports.len()],
                dropper_force_max_n: cat.droppers.iter().map(|d| d.static_force_n).collect(),
                dropper_force_min_n: cat.droppers.iter().map(|d| d.static_force_n).collect(),
                dropper_slack_steps: vec![0; nd],
                ..Default::default()
            },
            vertical_dofs: [Vec::new(), Vec::new()],
            wires: [
                track(CW_W, CW_T, &case.contact_wire),
                track(MW_W, MW_T, &case.messenger_wire),
            ],
            span_of_element: (0..elements).map(|e| cat.span_of_element(e)).collect(),
            spans,
            stress_reach: per_span,
            node_w: vec![0.0; 2 * per_span + 2],
            node_t: vec![0.0; 2 * per_span + 2],
            curvature: Curvature::of(cat.element_length_m),
        }
    }

    /// Tracks the uplift envelope from now on (from the static state, 0 everywhere).
    pub fn track_uplift_envelope(&mut self, cat: &Catenary) {
        let nodes = cat.n_nodes();
        let vertical = |w: usize| {
            (0..nodes)
                .filter_map(|i| cat.dof(i, w).map(|d| (i, d)))
                .collect::<Vec<_>>()
        };
        self.vertical_dofs = [vertical(CW_W), vertical(MW_W)];
        let ex = &mut self.extremes;
        for v in [
            &mut ex.contact_wire_uplift_max_m,
            &mut ex.contact_wire_uplift_min_m,
            &mut ex.messenger_uplift_max_m,
            &mut ex.messenger_uplift_min_m,
        ] {
            *v = vec![0.0; nodes];
        }
    }

    /// Support uplift, the uplift envelope and dropper forces at the new state `u` (dynamic
    /// displacement, given by its entries: a lane of a lock-step batch reads one column of a
    /// row-major block).
    pub fn catenary(
        &mut self,
        cat: &Catenary,
        u: impl Fn(usize) -> f64 + Copy,
        dropper_lambda: &[f64],
    ) {
        let ex = &mut self.extremes;
        for (s, sup) in cat.supports.iter().enumerate() {
            if let Some(d) = sup.cw_dof {
                ex.support_uplift_max_m[s] = ex.support_uplift_max_m[s].max(u(d));
            }
        }
        let [cw, mw] = &self.vertical_dofs;
        for (dofs, max, min) in [
            (
                cw,
                &mut ex.contact_wire_uplift_max_m,
                &mut ex.contact_wire_uplift_min_m,
            ),
            (
                mw,
                &mut ex.messenger_uplift_max_m,
                &mut ex.messenger_uplift_min_m,
            ),
        ] {
            for &(i, d) in dofs {
                max[i] = max[i].max(u(d));
                min[i] = min[i].min(u(d));
            }
        }
        for (j, d) in cat.droppers.iter().enumerate() {
            let slack_lambda = dropper_lambda[j];
            if slack_lambda > 0.0 {
                ex.dropper_slack_steps[j] += 1;
            }
            let f = dropper_force_at(d, u, slack_lambda);
            ex.dropper_force_max_n[j] = ex.dropper_force_max_n[j].max(f);
            ex.dropper_force_min_n[j] = ex.dropper_force_min_n[j].min(f);
        }
    }

    /// Wire stresses within a span either side of a head at `x_m`, for the dynamic
    /// displacement `u` (added to the static state).
    ///
    /// The values of `element_values` (static + dynamic, 0 at fixed DOFs) are gathered node
    /// by node first (each node's pair read once, for the elements either side), then the
    /// elements' stresses and extremes are one loop over contiguous arrays that the compiler
    /// vectorises (`element_extremes`; one element after another, gathering through the DOF
    /// numbers as it went, the loop was scalar and took ≈ 8 % of a single run).
    pub fn stresses_near(&mut self, cat: &Catenary, u: impl Fn(usize) -> f64 + Copy, x_m: f64) {
        let (node_w, node_t) = (&mut self.node_w, &mut self.node_t);
        for wt in self.wires.iter_mut() {
            let Some((lo, hi)) = stress_window(cat, self.stress_reach, x_m, wt.static_pa.len())
            else {
                continue;
            };
            let nodes = &wt.nodes[lo..=hi];
            let (w, t) = (&mut node_w[..nodes.len()], &mut node_t[..nodes.len()]);
            for ((node, w), t) in nodes.iter().zip(w.iter_mut()).zip(t.iter_mut()) {
                [*w, *t] = node.map(|(d, st)| {
                    if d == FIXED_NODE_DOF {
                        0.0
                    } else {
                        st + u(d as usize)
                    }
                });
            }
            let (max, min) = (&mut wt.max_pa[lo..hi], &mut wt.min_pa[lo..hi]);
            element_extremes(&wt.section, &self.curvature, w, t, max, min);
        }
    }

    /// The extremes of the run, with the per-element stresses gathered per span.
    pub fn finish(mut self) -> Extremes {
        let spans = self.spans;
        let span_of = &self.span_of_element;
        let gather = |wt: &WireTrack| {
            let mut max = vec![f64::NEG_INFINITY; spans];
            let mut min = vec![f64::INFINITY; spans];
            let mut range = vec![0.0f64; spans];
            let mut stat = vec![f64::NEG_INFINITY; spans];
            for (e, &span) in span_of.iter().enumerate().take(wt.static_pa.len()) {
                let s = span.min(spans - 1);
                max[s] = max[s].max(wt.max_pa[e]);
                min[s] = min[s].min(wt.min_pa[e]);
                range[s] = range[s].max(wt.max_pa[e] - wt.min_pa[e]);
                stat[s] = stat[s].max(wt.static_pa[e]);
            }
            (max, min, range, stat)
        };
        let ex = &mut self.extremes;
        if spans > 0 {
            let (max, min, range, stat) = gather(&self.wires[0]);
            ex.contact_wire_stress_max_pa = max;
            ex.contact_wire_stress_min_pa = min;
            ex.contact_wire_stress_range_pa = range;
            ex.contact_wire_stress_static_pa = stat;
            let (max, min, range, stat) = gather(&self.wires[1]);
            ex.messenger_stress_max_pa = max;
            ex.messenger_stress_min_pa = min;
            ex.messenger_stress_range_pa = range;
            ex.messenger_stress_static_pa = stat;
        }
        self.extremes
    }
}

/// The wire-stress extremes of the K lanes of a lock-step batch, lane-interleaved
/// (`max_pa[w][e·K + l]`: element e of wire w, lane l), so that one pass over the elements
/// near the heads updates every lane with vector operations over the lanes (the lanes share
/// the catenary and the heads' positions; each lane's monitor reading its strided column
/// alone took 11 % of a batch step). Taken from the lanes' monitors at the start, given back
/// to each when it stops.
pub(crate) struct LaneStresses {
    k: usize,
    max_pa: [Vec<f64>; 2],
    min_pa: [Vec<f64>; 2],
}

impl LaneStresses {
    /// The lanes' extremes so far (one monitor per lane, all on one catenary).
    pub(crate) fn new<'m>(monitors: &[&'m Monitor]) -> Self {
        let k = monitors.len();
        let gather = |w: usize, max: bool| {
            let pick = |m: &'m Monitor| m.wires[w].extreme(max);
            let elements = monitors.first().map_or(0, |m| pick(m).len());
            let mut v = vec![0.0; elements * k];
            for (l, m) in monitors.iter().enumerate() {
                for (e, &x) in pick(m).iter().enumerate() {
                    v[e * k + l] = x;
                }
            }
            v
        };
        LaneStresses {
            k,
            max_pa: [gather(0, true), gather(1, true)],
            min_pa: [gather(0, false), gather(1, false)],
        }
    }

    /// Gives lane `lane`'s extremes back to its monitor.
    pub(crate) fn give_back(&self, lane: usize, m: &mut Monitor) {
        let k = self.k;
        for (w, wt) in m.wires.iter_mut().enumerate() {
            for (e, (mx, mn)) in wt.max_pa.iter_mut().zip(wt.min_pa.iter_mut()).enumerate() {
                *mx = self.max_pa[w][e * k + lane];
                *mn = self.min_pa[w][e * k + lane];
            }
        }
    }
}

impl Monitor {
    /// [`Monitor::stresses_near`] for every lane of a batch at once: `u` holds the lanes'
    /// dynamic displacements row-major (`u[dof][l]`); the same arithmetic per lane, in the
    /// same order, so each lane's extremes are those of its own run. `self` is any lane's
    /// monitor (only its wires' layout and sections are read).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn lane_stresses_near<const K: usize>(
        &self,
        lanes: &mut LaneStresses,
        cat: &Catenary,
        u: &[[f64; K]],
        x_m: f64,
    ) {
        assert!(lanes.k == K);
        for (w, wt) in self.wires.iter().enumerate() {
            let Some((lo, hi)) = stress_window(cat, self.stress_reach, x_m, wt.static_pa.len())
            else {
                continue;
            };
            let nodes = &wt.nodes;
            let value = |nd: usize| -> [[f64; K]; 2] {
                nodes[nd].map(|(d, st)| {
                    if d == FIXED_NODE_DOF {
                        [0.0; K]
                    } else {
                        let row = u[d as usize];
                        let mut out = [0.0; K];
                        for l in 0..K {
                            out[l] = st + row[l];
                        }
                        out
                    }
                })
            };
            let (max_pa, min_pa) = (&mut lanes.max_pa[w], &mut lanes.min_pa[w]);
            let mut left = value(lo);
            for el in lo..hi {
                let right = value(el + 1);
                let s = wt
                    .section
                    .element_pa_lanes(&[left[0], left[1], right[0], right[1]], &self.curvature);
                let mx: &mut [f64; K] =
                    (&mut max_pa[el * K..el * K + K]).try_into().expect("lanes");
                let mut m = *mx;
                for l in 0..K {
                    m[l] = m[l].max(s[l]);
                }
                *mx = m;
                let mn: &mut [f64; K] =
                    (&mut min_pa[el * K..el * K + K]).try_into().expect("lanes");
                let mut m = *mn;
                for l in 0..K {
                    m[l] = m[l].min(s[l]);
                }
                *mn = m;
                left = right;
            }
        }
    }
}

/// The elements `lo..hi` (of `elements`) within `reach` elements either side of the one under
/// a head at `x_m`; None when none is.
fn stress_window(
    cat: &Catenary,
    reach: usize,
    x_m: f64,
    elements: usize,
) -> Option<(usize, usize)> {
    let e = (x_m / cat.element_length_m).floor() as isize;
    let reach = reach as isize;
    let lo = (e - reach).max(0) as usize;
    let hi = ((e + reach).max(0) as usize).min(elements);
    (lo < hi).then_some((lo, hi))
}

/// Marks a fixed DOF in `WireTrack::nodes`.
const FIXED_NODE_DOF: u32 = u32::MAX;

/// Static end values (w₀, θ₀, w₁, θ₁) of element `e` of one wire (local DOFs `w`, `t`); 0 at
/// fixed DOFs. (A step adds the dynamic displacement node by node in `stresses_near`.)
fn element_values(cat: &Catenary, u_static: &[f64], e: usize, w: usize, t: usize) -> [f64; 4] {
    let locals = [(e, w), (e, t), (e + 1, w), (e + 1, t)];
    let mut ue = [0.0; 4];
    for k in 0..4 {
        if let Some(d) = cat.dof(locals[k].0, locals[k].1) {
            ue[k] = u_static[d];
        }
    }
    ue
}

/// Whether a pantograph's state has run away: a NaN or a displacement beyond ±`RUNAWAY_M`.
pub fn runaway(force_n: f64, wire_m: f64, stages_m: &[f64]) -> bool {
    !force_n.is_finite()
        || !wire_m.is_finite()
        || stages_m
            .iter()
            .any(|v| !v.is_finite() || v.abs() > RUNAWAY_M)
        || wire_m.abs() > RUNAWAY_M
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wire(ei: f64, a: f64, strand: Option<f64>) -> Wire {
        Wire {
            linear_density_kg_per_m: 1.0,
            bending_stiffness_nm2: ei,
            tension_n: 16_000.0,
            cross_section_m2: a,
            strand_diameter_m: strand,
        }
    }

    /// Nodal values of w(x) = κx²/2 on an element [x₀, x₀+h]: the cubic Hermite element holds
    /// a quadratic exactly, so its curvature is κ at both ends.
    fn uniform_curvature(kappa: f64, x0: f64, h: f64) -> [f64; 4] {
        let x1 = x0 + h;
        [
            kappa * x0 * x0 / 2.0,
            kappa * x0,
            kappa * x1 * x1 / 2.0,
            kappa * x1,
        ]
    }

    /// A stranded wire whose effective EI is the solid bar's (E·A²/4π): its strands of 2.8 mm
    /// bend each on its own, σ_b = E·κ·d/2, the solid bar's E·κ·D/2 scaled by d/D.
    #[test]
    fn stranded_wire_bends_as_its_strands() {
        let (d, e, a) = (2.8e-3, 110e9, 120e-6);
        let pi = std::f64::consts::PI;
        let ei = e * a * a / (4.0 * pi);
        let s = WireStress::of(&wire(ei, a, Some(d)));
        let solid = WireStress::of(&wire(ei, a, None));
        assert!((s.axial_pa - 16_000.0 / a).abs() < 1e-6 * s.axial_pa);
        let kappa = 2e-3;
        let sigma = s.element_pa(&uniform_curvature(kappa, 3.0, 0.25), 0.25) - s.axial_pa;
        let want = e * kappa * d / 2.0;
        assert!((sigma - want).abs() < 1e-6 * want, "{sigma} vs {want}");
        let big_d = 2.0 * (a / pi).sqrt();
        let ratio = s.bending_pa_per_curvature / solid.bending_pa_per_curvature;
        assert!((ratio - d / big_d).abs() < 1e-12, "{ratio}");
    }

    /// The lanes' stresses updated at once (`lane_stresses_near`) and given back are, bit for
    /// bit, what each lane's own `stresses_near` gives, over steps at several head positions
    /// (the ends included) with displacements of both signs and a few exact zeros.
    #[test]
    fn lane_stresses_are_each_lanes_own() {
        const K: usize = 3;
        let (case, _) = Case::load("en50318").expect("case");
        let model = crate::simulation::Model::build(&case).expect("model");
        let cat = &model.catenary;
        let n = cat.n_free;
        let mut alone: Vec<Monitor> = (0..K).map(|_| Monitor::new(&case, cat)).collect();
        let mut lanes = LaneStresses::new(&alone.iter().collect::<Vec<_>>());
        let mut seed: u64 = 12345;
        let mut u = vec![0.0; n * K];
        let line = case.line_length_m();
        for x_m in [0.0, 0.3 * line, 0.3 * line + 7.0, 0.71 * line, line] {
            for v in u.iter_mut() {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let r = (seed >> 11) as f64 / (1u64 << 53) as f64;
                *v = if r < 0.02 { 0.0 } else { 0.2 * (r - 0.5) };
            }
            for (l, m) in alone.iter_mut().enumerate() {
                m.stresses_near(cat, |d| u[d * K + l], x_m);
            }
            let (rows, _) = u.as_chunks::<K>();
            alone[0].lane_stresses_near::<K>(&mut lanes, cat, rows, x_m);
        }
        for (l, m) in alone.into_iter().enumerate() {
            let mut given = Monitor::new(&case, cat);
            lanes.give_back(l, &mut given);
            let (a, b) = (m.finish(), given.finish());
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for (x, y) in [
                (&a.contact_wire_stress_max_pa, &b.contact_wire_stress_max_pa),
                (&a.contact_wire_stress_min_pa, &b.contact_wire_stress_min_pa),
                (&a.messenger_stress_max_pa, &b.messenger_stress_max_pa),
                (&a.messenger_stress_min_pa, &b.messenger_stress_min_pa),
            ] {
                assert!(!x.is_empty());
                assert_eq!(bits(x), bits(y), "lane {l}");
            }
            assert!(
                a.contact_wire_stress_max_pa
                    .iter()
                    .zip(&a.contact_wire_stress_static_pa)
                    .any(|(mx, st)| mx > st),
                "the displacements moved some stress"
            );
        }
    }

    /// `stresses_near` (node values gathered, then the vectorised element loop) leaves in
    /// each element within a span of the head exactly the larger of its static stress and
    /// the stress `element_pa` gives for its end values (static + dynamic, element by
    /// element), and every other element at its static stress.
    #[test]
    fn stresses_near_are_the_elements_own() {
        let (case, _) = Case::load("en50318").expect("case");
        let model = crate::simulation::Model::build(&case).expect("model");
        let cat = &model.catenary;
        let mut seed: u64 = 777;
        let u: Vec<f64> = (0..cat.n_free)
            .map(|_| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                0.1 * ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
            })
            .collect();
        let total: Vec<f64> = cat.static_u.iter().zip(&u).map(|(s, v)| s + v).collect();
        let h = cat.element_length_m;
        let line = case.line_length_m();
        for x_m in [0.0, 0.37 * line, line] {
            let mut m = Monitor::new(&case, cat);
            m.stresses_near(cat, |d| u[d], x_m);
            let reach = m.stress_reach as isize;
            let e0 = (x_m / h).floor() as isize;
            let (w, t) = ([CW_W, MW_W], [CW_T, MW_T]);
            let sections = [
                WireStress::of(&case.contact_wire),
                WireStress::of(&case.messenger_wire),
            ];
            let (mut moved, mut kept) = (0, 0);
            for (k, wt) in m.wires.iter().enumerate() {
                for e in 0..wt.static_pa.len() {
                    let st = wt.static_pa[e];
                    let near = (e as isize) >= e0 - reach && (e as isize) < e0 + reach;
                    let (want_max, want_min) = if near {
                        let s =
                            sections[k].element_pa(&element_values(cat, &total, e, w[k], t[k]), h);
                        moved += usize::from(s != st);
                        (st.max(s), st.min(s))
                    } else {
                        kept += 1;
                        (st, st)
                    };
                    assert_eq!(
                        wt.max_pa[e].to_bits(),
                        want_max.to_bits(),
                        "wire {k}, element {e}"
                    );
                    assert_eq!(
                        wt.min_pa[e].to_bits(),
                        want_min.to_bits(),
                        "wire {k}, element {e}"
                    );
                }
            }
            assert!(
                moved > 400 && kept > 0,
                "x = {x_m}: {moved} moved, {kept} kept"
            );
        }
    }

    /// A solid round bar of diameter D: σ_b = E·κ·D/2, for either sign of κ.
    #[test]
    fn solid_wire_is_a_round_bar() {
        let (dd, e): (f64, f64) = (12e-3, 120e9);
        let pi = std::f64::consts::PI;
        let ei = e * pi * dd.powi(4) / 64.0;
        let a = pi * dd * dd / 4.0;
        let s = WireStress::of(&wire(ei, a, None));
        for kappa in [1.5e-3, -1.5e-3] {
            let sigma = s.element_pa(&uniform_curvature(kappa, -0.4, 0.5), 0.5) - s.axial_pa;
            let want = e * kappa.abs() * dd / 2.0;
            assert!((sigma - want).abs() < 1e-6 * want, "{sigma} vs {want}");
        }
    }
}
