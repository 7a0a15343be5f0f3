//! The wire stresses of a run: the curvature of every wire at the sections where it peaks,
//! every step, and its extremes (docs/stresses.md defines what is reported). The contact
//! wire and messenger in running are read here over the whole line; the wires out of running
//! (stitch wires, an overlap's second wires) in `others`, at the same kinds of section.
//!
//! The curvature at a section is recovered from the element's exact solution
//! ([`crate::catenary::bending`]), a dot product with the end values and the nodal
//! accelerations. The sections tracked every step are
//! - every node that carries a point load, on the whole line: the interior supports
//!   (messenger support, steady arm) and the dropper clamps, both wires: where the static
//!   stress peaks, and where the waves that run ahead of a pantograph and behind it move the
//!   forces;
//! - the contact wire's nodes within [`HEAD_WINDOW_NODES`] of each head, where the contact
//!   force's kink passes (on each contact wire the head touches, the kink of its own share of
//!   the head's force);
//! - the contact point itself (a section that moves with the head: its maximum and minimum
//!   count, not its range, which is a quantity of one place).
//!
//! A node's curvature is the mean of the two elements' end curvatures (the exact solution's
//! curvature is continuous there; each side is an estimate of it). The stress at the
//! extreme fibre is T/A ± σ_b·κ: the maximum over the run is T/A + σ_b·max(κ_max, −κ_min),
//! the minimum its mirror (the other fibre), the range at a section σ_b·(κ_max − κ_min), the
//! stress range of one fibre at one place (the fatigue quantity).
//!
//! The every-node mode (`Stresses::every_node`) evaluates every node of both wires every
//! step: the brute force the tracked sections are tested against.
//!
//! Cost (`examples/bench.rs`, en50318 at 300 km/h, non-incremental release build, 2026-12-24):
//! the tracked sections take 1.17 µs a step, 2.4 % of the 48.2 µs step, against 18.5 µs for
//! every node; what they give is docs/stresses.md's per-span figures of the whole line, the
//! same as every node's (`tests/it/stresses.rs`).

use crate::case::MAX_PANTOGRAPHS;
use crate::case::{Case, Wire};
use crate::catenary::bending::Coefficients;
use crate::catenary::{CW_T, CW_W, Catenary, MAX_WIRES_AT_HEAD, MW_T, MW_W, WireRole};

/// Contact-wire nodes either side of a head's element tracked every step (the node pairs
/// of `HEAD_WINDOW_NODES` elements): the contact force's kink decays as e^{−x/λ_v}, λ_v ≈
/// 0.14 m at 300 km/h, so it has fallen to 1/1000 within four elements of 0.25 m.
pub const HEAD_WINDOW_NODES: usize = 4;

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

    /// The larger extreme-fibre stress for a curvature κ: T/A + σ_b/κ·|κ| (Pa).
    pub fn at(&self, kappa: f64) -> f64 {
        self.axial_pa + self.bending_pa_per_curvature * kappa.abs()
    }
}

use others::{Family, OtherWire};
pub(crate) use sections::FIXED_DOF;
use sections::{Stations, WireSections};

mod others;
mod sections;
#[cfg(test)]
mod tests;

/// Where a head is and what its unit force's kink adds to the curvature of the sections near
/// it: the contact wire's nodes `lo..lo + WINDOW` and the contact points of every head.
#[derive(Clone, Copy, Debug)]
struct HeadTerms {
    /// Whether the head is over the line (a head off it has no terms).
    on_line: bool,
    element: usize,
    x_m: f64,
    span: usize,
    /// The contact wires the head can touch, by slot (the wire in running first;
    /// `usize::MAX`: none), as [`Catenary::contact_wires_at`].
    wires: [usize; MAX_WIRES_AT_HEAD],
    /// First node of the window and the curvature a unit force adds at each of its nodes,
    /// and the slot of the wire the running pair reads at each (`NO_SLOT`: one the head does
    /// not touch).
    lo: usize,
    at_node: [f64; WINDOW],
    at_slot: [u8; WINDOW],
    /// The curvature at this head's contact point per newton of each head's force, and
    /// the recovery's coefficients there.
    at_contact: [f64; MAX_PANTOGRAPHS],
    contact: Coefficients,
}

/// Nodes in a head's window.
const WINDOW: usize = 2 * HEAD_WINDOW_NODES;

/// A window node whose wire the head does not touch.
const NO_SLOT: u8 = u8::MAX;

impl HeadTerms {
    /// The slot of contact wire `wire` under this head, if the head is on the line and the
    /// wire is one it can touch.
    #[inline(always)]
    fn slot_of(&self, wire: usize) -> Option<usize> {
        if !self.on_line {
            return None;
        }
        self.wires.iter().position(|&w| w == wire)
    }

    /// A head off the line: no terms.
    const OFF: HeadTerms = HeadTerms {
        on_line: false,
        element: 0,
        x_m: 0.0,
        span: 0,
        wires: [usize::MAX; MAX_WIRES_AT_HEAD],
        lo: 0,
        at_node: [0.0; WINDOW],
        at_slot: [NO_SLOT; WINDOW],
        at_contact: [0.0; MAX_PANTOGRAPHS],
        contact: Coefficients {
            cu: [0.0; 4],
            ca: [0.0; 4],
            cq: 0.0,
        },
    };
}

/// The stress extremes of K lanes on one line, lane-interleaved (`[i·K + l]`).
pub(crate) struct Stresses {
    k: usize,
    /// Contact wire, messenger.
    wires: [WireSections; 2],
    /// Both wires at once at the nodes that allow it.
    stations: Stations,
    /// Per node, both wires' static curvature.
    static_kappa: Vec<[f64; 2]>,
    /// Nodes with a point load (interior supports, dropper clamps), ascending.
    load_nodes: Vec<u32>,
    /// Per wire, per node: the largest and smallest curvature so far.
    kappa_max: [Vec<f64>; 2],
    kappa_min: [Vec<f64>; 2],
    /// The contact point's section on the wire in running.
    contact: ContactSection,
    /// Span(s) of each node: a support node is the end of one span and the start of the next.
    node_spans: Vec<(u16, u16)>,
    spans: usize,
    /// The wires out of running: stitch wires, and each section's wires beyond the middle of
    /// its overlaps (none on a simple catenary of one section).
    others: Vec<OtherWire>,
    /// Every node of both wires every step (the brute force).
    every_node: bool,
    /// The heads of the current step (scratch).
    heads: Vec<HeadTerms>,
}

/// The per-span stresses of one lane (Pa; positions in m), what `Extremes` reports.
#[derive(Clone, Debug, Default)]
pub struct SpanStresses {
    pub max_pa: Vec<f64>,
    pub min_pa: Vec<f64>,
    pub range_pa: Vec<f64>,
    pub static_pa: Vec<f64>,
    pub max_at_m: Vec<f64>,
    pub range_at_m: Vec<f64>,
}

impl Stresses {
    /// One lane at the static state.
    pub(crate) fn new(case: &Case, cat: &Catenary) -> Self {
        let wires = [
            WireSections::new(cat, &case.contact_wire, CW_W, CW_T, case.speed_mps()),
            // no contact force on the messenger: its kink is never used
            WireSections::new(cat, &case.messenger_wire, MW_W, MW_T, 0.0),
        ];
        let spans = cat.supports.len().saturating_sub(1).max(1);
        let n_nodes = cat.n_nodes();
        let last_element = n_nodes.saturating_sub(2);
        let node_spans = (0..n_nodes)
            .map(|j| {
                let after = cat.span_of_element(j.min(last_element)) as u16;
                let before = if j > 0 {
                    cat.span_of_element(j - 1) as u16
                } else {
                    after
                };
                (before, after)
            })
            .collect();
        let kappa = |w: &WireSections| w.nodes.iter().map(|n| n.kappa_static).collect::<Vec<_>>();
        let kappa_max = [kappa(&wires[0]), kappa(&wires[1])];
        let static_kappa = (0..n_nodes)
            .map(|j| [kappa_max[0][j], kappa_max[1][j]])
            .collect();
        let mut load_nodes: Vec<u32> = cat
            .supports
            .iter()
            .filter(|s| s.cw_dof.is_some())
            .map(|s| s.node as u32)
            .chain(cat.droppers.iter().map(|d| d.node as u32))
            // a stitch wire's clamps: its ends, a point load on it and on the messenger
            .chain(
                cat.wires
                    .iter()
                    .filter(|w| matches!(w.role, WireRole::Stitch { .. }))
                    .flat_map(|w| [w.first_node as u32, w.last_node as u32]),
            )
            .collect();
        load_nodes.sort_unstable();
        load_nodes.dedup();
        let others = OtherWire::all(cat, &load_nodes, spans, case.speed_mps());
        Stresses {
            others,
            k: 1,
            stations: Stations::new(cat, &wires),
            static_kappa,
            load_nodes,
            kappa_min: kappa_max.clone(),
            kappa_max,
            contact: ContactSection::new(spans),
            wires,
            node_spans,
            spans,
            every_node: false,
            heads: Vec::with_capacity(MAX_PANTOGRAPHS),
        }
    }

    /// Evaluates every node of both wires every step from now on (the brute force).
    pub(crate) fn every_node(&mut self) {
        self.every_node = true;
    }

    /// The extremes of the lanes of `each` (one lane each, on one line), lane-interleaved.
    pub(crate) fn interleave(each: &[&Stresses]) -> Self {
        let k = each.len();
        let first = each[0];
        let weave = |pick: &dyn Fn(&Stresses) -> &Vec<f64>| weave(each.iter().map(|s| pick(s)));
        let weave_contact = |pick: &dyn Fn(&Stresses) -> &ContactSection| ContactSection {
            max: weave(&|s| &pick(s).max),
            min: weave(&|s| &pick(s).min),
            max_at_m: weave(&|s| &pick(s).max_at_m),
            min_at_m: weave(&|s| &pick(s).min_at_m),
        };
        Stresses {
            k,
            wires: [first.wires[0].clone(), first.wires[1].clone()],
            stations: first.stations.clone(),
            static_kappa: first.static_kappa.clone(),
            load_nodes: first.load_nodes.clone(),
            kappa_max: [weave(&|s| &s.kappa_max[0]), weave(&|s| &s.kappa_max[1])],
            kappa_min: [weave(&|s| &s.kappa_min[0]), weave(&|s| &s.kappa_min[1])],
            contact: weave_contact(&|s| &s.contact),
            node_spans: first.node_spans.clone(),
            spans: first.spans,
            others: (0..first.others.len())
                .map(|o| {
                    let mut w = first.others[o].clone();
                    w.kappa_max = weave(&|s| &s.others[o].kappa_max);
                    w.kappa_min = weave(&|s| &s.others[o].kappa_min);
                    w.contact = weave_contact(&|s| &s.others[o].contact);
                    w
                })
                .collect(),
            every_node: first.every_node,
            heads: Vec::with_capacity(MAX_PANTOGRAPHS),
        }
    }

    /// Gives lane `lane`'s extremes back to `one` (a one-lane tracker of the same line).
    pub(crate) fn give_back(&self, lane: usize, one: &mut Stresses) {
        let k = self.k;
        let take = |from: &[f64], to: &mut [f64]| {
            for (i, t) in to.iter_mut().enumerate() {
                *t = from[i * k + lane];
            }
        };
        for w in 0..2 {
            take(&self.kappa_max[w], &mut one.kappa_max[w]);
            take(&self.kappa_min[w], &mut one.kappa_min[w]);
        }
        let take_contact = |from: &ContactSection, to: &mut ContactSection| {
            take(&from.max, &mut to.max);
            take(&from.min, &mut to.min);
            take(&from.max_at_m, &mut to.max_at_m);
            take(&from.min_at_m, &mut to.min_at_m);
        };
        take_contact(&self.contact, &mut one.contact);
        for (from, to) in self.others.iter().zip(&mut one.others) {
            take(&from.kappa_max, &mut to.kappa_max);
            take(&from.kappa_min, &mut to.kappa_min);
            take_contact(&from.contact, &mut to.contact);
        }
    }

    /// One step for K lanes: `u`, `a` give a DOF's dynamic displacement and acceleration in
    /// each lane, `heads` the heads on the line (at `x_m`) and `force` head i's contact force
    /// on each contact wire it can touch in each lane, by slot (the wire in running first, as
    /// [`Catenary::contact_wires_at`]; a line of one section has slot 0 only).
    #[inline(always)]
    pub(crate) fn update<const K: usize>(
        &mut self,
        cat: &Catenary,
        u: &[[f64; K]],
        a: &[[f64; K]],
        heads: &[(f64, bool)],
        force: impl Fn(usize) -> [[f64; K]; MAX_WIRES_AT_HEAD],
    ) {
        assert!(self.k == K);
        self.place_heads(cat, heads);
        let forces: [[[f64; K]; MAX_WIRES_AT_HEAD]; MAX_PANTOGRAPHS] = std::array::from_fn(|i| {
            if i < self.heads.len() {
                force(i)
            } else {
                [[0.0; K]; MAX_WIRES_AT_HEAD]
            }
        });
        let forces = &forces[..self.heads.len()];
        let n_nodes = self.stations.first_dof.len();
        if self.every_node {
            for j in 0..n_nodes {
                self.fold_node::<K>(j, u, a, forces);
            }
        } else {
            for i in 0..self.load_nodes.len() {
                self.fold_node::<K>(self.load_nodes[i] as usize, u, a, forces);
            }
            for h in 0..self.heads.len() {
                let hd = &self.heads[h];
                if !hd.on_line {
                    continue;
                }
                for j in hd.lo..(hd.lo + WINDOW).min(n_nodes) {
                    self.fold_node::<K>(j, u, a, forces);
                }
            }
        }
        for h in 0..self.heads.len() {
            self.fold_contact::<K>(h, u, a, forces);
        }
        for o in &mut self.others {
            o.update::<K>(u, a, &self.heads, forces, self.every_node);
        }
    }

    /// Each head's element and the curvature terms of its unit force (contact wire): the
    /// kink of the moving load taken out of the end values and accelerations of the
    /// sections near it before their recovery, and its own curvature added (see
    /// `catenary::bending::MovingKink`), as a curvature per newton of each section.
    fn place_heads(&mut self, cat: &Catenary, heads: &[(f64, bool)]) {
        let wire = &self.wires[0];
        let h = wire.bending.h;
        let x = &cat.node_x_m;
        let last = wire.nodes.len() - 1;
        self.heads.clear();
        // the kink at each head's element's two nodes
        let mut own = [[[0.0; 4]; 2]; MAX_PANTOGRAPHS];
        for &(x_m, on_line) in heads {
            if !on_line {
                // kept in order (the forces are indexed by head), with no terms
                self.heads.push(HeadTerms::OFF);
                continue;
            }
            let e = ((x_m / h).floor() as isize).clamp(0, last as isize - 1) as usize;
            let s = (x_m - e as f64 * h).clamp(0.0, h);
            let lo = (e + 1)
                .saturating_sub(HEAD_WINDOW_NODES)
                .min(last + 1 - WINDOW.min(last + 1));
            // the kink at the window's nodes and one beyond either side: its decay
            // e^{−|r|/λ_v} from the element's two nodes outwards, a factor e^{−h/λ_v} a node
            let mut g = [[0.0; 4]; WINDOW + 2];
            let lam = wire.kink.lambda_m;
            let (left, right) = ((-(x_m - x[e]) / lam).exp(), (-(x[e + 1] - x_m) / lam).exp());
            for (i, gi) in g.iter_mut().enumerate() {
                if let Some(j) = (lo + i).checked_sub(1).filter(|&j| j <= last) {
                    let decay = if j <= e {
                        left * wire.kink_decay.powi((e - j) as i32)
                    } else {
                        right * wire.kink_decay.powi((j - e - 1) as i32)
                    };
                    *gi = wire.kink.with_decay(x[j] - x_m, decay);
                }
            }
            let mut at_node = [0.0; WINDOW];
            for (i, t) in at_node.iter_mut().enumerate() {
                let j = lo + i;
                if j > last {
                    break;
                }
                // g[i] is node j − 1, g[i + 1] node j, g[i + 2] node j + 1
                let share = wire.share(j);
                let mut taken = 0.0;
                if j > 0 {
                    taken += share * wire.kink_recovered(&wire.ends[0], &g[i], &g[i + 1]);
                }
                if j < last {
                    taken += share * wire.kink_recovered(&wire.ends[1], &g[i + 1], &g[i + 2]);
                }
                *t = g[i + 1][2] - taken;
            }
            // the slot of the wire in running at each window node (a one-section line: 0)
            let wires = cat.contact_wires_at(x_m);
            let mut at_slot = [NO_SLOT; WINDOW];
            for (i, slot) in at_slot
                .iter_mut()
                .enumerate()
                .take((last + 1).saturating_sub(lo))
            {
                let running = cat.running_wire_at_node(lo + i);
                if let Some(k) = wires.iter().position(|&w| w == running) {
                    *slot = k as u8;
                }
            }
            self.heads.push(HeadTerms {
                on_line: true,
                element: e,
                x_m,
                span: cat.span_of_element(e).min(self.spans - 1),
                wires,
                lo,
                at_node,
                at_slot,
                at_contact: [0.0; MAX_PANTOGRAPHS],
                contact: wire.bending.coefficients(s),
            });
            // the kink at the element's two nodes (g[e − lo + 1], g[e − lo + 2])
            own[self.heads.len() - 1] = [g[e + 1 - lo], g[e + 2 - lo]];
        }
        // every head's kink at every contact point (its own from its window's values, and
        // another's in reach)
        for (hi, own_hi) in own.iter().enumerate().take(self.heads.len()) {
            let hd = self.heads[hi];
            if !hd.on_line {
                continue;
            }
            let c = hd.contact;
            let x0 = x[hd.element];
            for o in 0..self.heads.len() {
                let other = self.heads[o];
                if !other.on_line || (other.x_m - hd.x_m).abs() > HEAD_WINDOW_NODES as f64 * h {
                    continue;
                }
                let (gu, ga, under) = if o == hi {
                    let (g0, g1) = (&own_hi[0], &own_hi[1]);
                    let v2 = wire.kink.speed_mps * wire.kink.speed_mps;
                    (
                        [g0[0], g0[1], g1[0], g1[1]],
                        [v2 * g0[2], v2 * g0[3], v2 * g1[2], v2 * g1[3]],
                        wire.kink.with_decay(0.0, 1.0)[2],
                    )
                } else {
                    let (gu, ga) = wire.kink.on_element(x0, h, other.x_m);
                    (gu, ga, wire.kink.at(hd.x_m - other.x_m)[2])
                };
                let mut taken = 0.0;
                for k in 0..4 {
                    taken += c.cu[k] * gu[k] + c.ca[k] * ga[k];
                }
                self.heads[hi].at_contact[o] = under - taken;
            }
        }
    }

    /// Node j, both wires: their curvature (the contact wire's with the kinks of the
    /// contact forces near it) folded into their extremes.
    #[inline(always)]
    fn fold_node<const K: usize>(
        &mut self,
        j: usize,
        u: &[[f64; K]],
        a: &[[f64; K]],
        forces: &[[[f64; K]; MAX_WIRES_AT_HEAD]],
    ) {
        let [mut kc, km] = match self.stations.first_dof[j] {
            FIXED_DOF => [
                self.wires[0].node_kappa::<K>(j, u, a),
                self.wires[1].node_kappa::<K>(j, u, a),
            ],
            d => self
                .stations
                .kappa::<K>(&u[d as usize..], &a[d as usize..], self.static_kappa[j]),
        };
        for (hd, p) in self.heads.iter().zip(forces) {
            if !hd.on_line || j < hd.lo || j >= hd.lo + WINDOW {
                continue;
            }
            let (g, slot) = (hd.at_node[j - hd.lo], hd.at_slot[j - hd.lo]);
            if slot == NO_SLOT {
                continue;
            }
            let p = &p[slot as usize];
            for l in 0..K {
                kc[l] += g * p[l];
            }
        }
        for (w, kap) in [kc, km].iter().enumerate() {
            let mx: &mut [f64; K] = (&mut self.kappa_max[w][j * K..j * K + K])
                .try_into()
                .expect("lanes");
            for l in 0..K {
                mx[l] = mx[l].max(kap[l]);
            }
            let mn: &mut [f64; K] = (&mut self.kappa_min[w][j * K..j * K + K])
                .try_into()
                .expect("lanes");
            for l in 0..K {
                mn[l] = mn[l].min(kap[l]);
            }
        }
    }

    /// The contact point of head `h`: its curvature (the element's recovery at the contact
    /// point, with the kinks of every head in reach) into its span's extremes.
    #[inline(always)]
    fn fold_contact<const K: usize>(
        &mut self,
        h: usize,
        u: &[[f64; K]],
        a: &[[f64; K]],
        forces: &[[[f64; K]; MAX_WIRES_AT_HEAD]],
    ) {
        let hd = &self.heads[h];
        if !hd.on_line {
            return;
        }
        // every head's force on the wire in running under this head
        let kap = contact_kappa::<K>(
            hd,
            &self.wires[0],
            hd.element,
            hd.wires[0],
            (u, a),
            &self.heads,
            forces,
        );
        self.contact.fold::<K>(hd.span, hd.x_m, &kap);
    }

    /// The per-span stresses of a one-lane tracker: contact wire, messenger, stitch wire
    /// (its vectors empty on a line without one; −∞ and NaN in a span it does not reach).
    /// Where a span has several wires of one kind (an overlap's two contact wires and two
    /// messengers) its figures are the worst of them: the largest maximum and range, the
    /// smallest minimum.
    pub(crate) fn per_span(&self, cat: &Catenary) -> [SpanStresses; 3] {
        assert!(self.k == 1);
        let x = &cat.node_x_m;
        let n = self.spans;
        let empty = || SpanStresses {
            max_pa: vec![f64::NEG_INFINITY; n],
            min_pa: vec![f64::INFINITY; n],
            range_pa: vec![0.0; n],
            static_pa: vec![f64::NEG_INFINITY; n],
            max_at_m: vec![f64::NAN; n],
            range_at_m: vec![f64::NAN; n],
        };
        let mut out = [empty(), empty(), empty()];
        // node j's extremes into the spans it belongs to
        let node_spans = &self.node_spans;
        let fold_node = |out: &mut SpanStresses, st: WireStress, j: usize, k: [f64; 3]| {
            let [kmax, kmin, kstatic] = k;
            let peak = st.at(kmax.max(-kmin));
            let range = st.bending_pa_per_curvature * (kmax - kmin);
            let stat = st.at(kstatic);
            let (before, after) = node_spans[j];
            for s in [before, after]
                .into_iter()
                .take(if after != before { 2 } else { 1 })
            {
                let s = s as usize;
                if peak > out.max_pa[s] {
                    out.max_pa[s] = peak;
                    out.max_at_m[s] = x[j];
                }
                out.min_pa[s] = out.min_pa[s].min(2.0 * st.axial_pa - peak);
                if range > out.range_pa[s] {
                    out.range_pa[s] = range;
                    out.range_at_m[s] = x[j];
                }
                out.static_pa[s] = out.static_pa[s].max(stat);
            }
        };
        // a contact point's extremes per span (no range: it does not stay at one place)
        let fold_contact = |out: &mut SpanStresses, st: WireStress, c: &ContactSection| {
            for s in 0..n {
                let (kmax, kmin) = (c.max[s], c.min[s]);
                if kmax.is_finite() {
                    let at = if kmax >= -kmin {
                        c.max_at_m[s]
                    } else {
                        c.min_at_m[s]
                    };
                    let peak = st.at(kmax.max(-kmin));
                    if peak > out.max_pa[s] {
                        out.max_pa[s] = peak;
                        out.max_at_m[s] = at;
                    }
                    out.min_pa[s] = out.min_pa[s].min(2.0 * st.axial_pa - peak);
                }
            }
        };
        for (w, out_w) in out.iter_mut().enumerate().take(2) {
            let wire = &self.wires[w];
            for j in 0..node_spans.len() {
                let k = [
                    self.kappa_max[w][j],
                    self.kappa_min[w][j],
                    wire.nodes[j].kappa_static,
                ];
                fold_node(out_w, wire.stress, j, k);
            }
        }
        fold_contact(&mut out[0], self.wires[0].stress, &self.contact);
        for o in &self.others {
            let f = match o.family {
                Family::ContactWire => 0,
                Family::Messenger => 1,
                Family::Stitch => 2,
            };
            let st = o.sections.stress;
            for &j in &o.every {
                let i = j as usize - o.first_node;
                let k = [
                    o.kappa_max[i],
                    o.kappa_min[i],
                    o.sections.nodes[i].kappa_static,
                ];
                fold_node(&mut out[f], st, j as usize, k);
            }
            if o.family == Family::ContactWire {
                fold_contact(&mut out[0], st, &o.contact);
            }
        }
        if !self.others.iter().any(|o| o.family == Family::Stitch) {
            out[2] = SpanStresses::default();
        }
        out
    }
}

/// Values per item of K one-lane vectors of equal length, lane-interleaved (`[i·K + l]`).
fn weave<'a>(each: impl ExactSizeIterator<Item = &'a Vec<f64>> + Clone) -> Vec<f64> {
    let k = each.len();
    let n = each.clone().next().map_or(0, |v| v.len());
    let mut v = vec![0.0; n * k];
    for (l, s) in each.enumerate() {
        for (i, &x) in s.iter().enumerate() {
            v[i * k + l] = x;
        }
    }
    v
}

/// The contact point's section on one contact wire, per span: its largest and smallest
/// curvature so far and where the head was then (m), lane-interleaved (`[span·K + l]`).
#[derive(Clone, Debug)]
struct ContactSection {
    max: Vec<f64>,
    min: Vec<f64>,
    max_at_m: Vec<f64>,
    min_at_m: Vec<f64>,
}

impl ContactSection {
    /// One lane over `spans` spans, before any step (empty for no spans).
    fn new(spans: usize) -> Self {
        ContactSection {
            max: vec![f64::NEG_INFINITY; spans],
            min: vec![f64::INFINITY; spans],
            max_at_m: vec![f64::NAN; spans],
            min_at_m: vec![f64::NAN; spans],
        }
    }

    /// The K lanes' curvature `kap` with the head at `x_m` in span `span`.
    #[inline(always)]
    fn fold<const K: usize>(&mut self, span: usize, x_m: f64, kap: &[f64; K]) {
        for (l, &kl) in kap.iter().enumerate() {
            let i = span * K + l;
            if kl > self.max[i] {
                self.max[i] = kl;
                self.max_at_m[i] = x_m;
            }
            if kl < self.min[i] {
                self.min[i] = kl;
                self.min_at_m[i] = x_m;
            }
        }
    }
}

/// The curvature at head `hd`'s contact point for K lanes on contact wire `wire`, read by
/// `sections` (whose element `e` is the head's): the element's recovery at the contact point
/// (end values and accelerations `ua`) with the kinks of every head's force on that wire in
/// reach (`forces[h][s]`: head h's on the wire of its slot s). The line's contact wires share
/// one type, so `HeadTerms::at_contact` holds on each of them.
#[inline(always)]
fn contact_kappa<const K: usize>(
    hd: &HeadTerms,
    sections: &WireSections,
    e: usize,
    wire: usize,
    (u, a): (&[[f64; K]], &[[f64; K]]),
    heads: &[HeadTerms],
    forces: &[[[f64; K]; MAX_WIRES_AT_HEAD]],
) -> [f64; K] {
    let c = hd.contact;
    let (ue, ae) = sections.element_values::<K>(e, u, a);
    let mut kap = [c.cq * sections.weight_n_per_m; K];
    for (k, uk) in ue.iter().enumerate() {
        for (kl, ul) in kap.iter_mut().zip(uk) {
            *kl += c.cu[k] * ul;
        }
    }
    for (k, ak) in ae.iter().enumerate() {
        for (kl, al) in kap.iter_mut().zip(ak) {
            *kl += c.ca[k] * al;
        }
    }
    for ((g, other), p) in hd.at_contact.iter().zip(heads).zip(forces) {
        let Some(slot) = other.slot_of(wire) else {
            continue;
        };
        for (kl, pl) in kap.iter_mut().zip(&p[slot]) {
            *kl += g * pl;
        }
    }
    kap
}
