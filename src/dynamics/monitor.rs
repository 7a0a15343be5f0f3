//! The monitor stage of a step: extremes over the run (support uplift, also per pantograph
//! as it passes, the uplift envelope of both wires, dropper forces, wire stresses:
//! `stresses`) and the divergence check. Nothing here changes the state.

use crate::case::Case;
use crate::catenary::{CW_W, Catenary, Dropper, MAX_WIRES_AT_HEAD, MW_W, WireRole};
use crate::dynamics::stresses::Stresses;
pub use crate::dynamics::stresses::WireStress;

/// A wire or pantograph displacement beyond this is taken as divergence (m).
pub const RUNAWAY_M: f64 = 3.0;

/// Extremes tracked over the run.
#[derive(Clone, Debug, Default)]
pub struct Extremes {
    /// Largest contact-wire uplift at every support (m); at an overlap's support, of either
    /// steady arm (each section's contact wire held there).
    pub support_uplift_max_m: Vec<f64>,
    /// Per pantograph, the largest contact-wire uplift at every support while that
    /// pantograph passes it (the support is the one nearest to its contact point; m).
    pub passing_uplift_max_m: Vec<Vec<f64>>,
    /// The uplift envelope along the line: largest and smallest displacement from the static
    /// shape over the run at every node (m, upwards positive; 0 at fixed nodes), contact wire
    /// and messenger (where two sections' wires run, the larger and the smaller of the two),
    /// checked every step; empty unless asked for
    /// ([`Monitor::track_uplift_envelope`], `Observer::uplift_envelope`); a single run takes
    /// it as one contiguous max/min pass over the state vector per step.
    pub contact_wire_uplift_max_m: Vec<f64>,
    pub contact_wire_uplift_min_m: Vec<f64>,
    pub messenger_uplift_max_m: Vec<f64>,
    pub messenger_uplift_min_m: Vec<f64>,
    /// Largest and smallest force in every dropper (N).
    pub dropper_force_max_n: Vec<f64>,
    pub dropper_force_min_n: Vec<f64>,
    /// Steps during which each dropper was slack.
    pub dropper_slack_steps: Vec<u64>,
    /// Wire stresses per span (axial + bending at the extreme fibre; docs/stresses.md):
    /// the largest over the run at any tracked section (Pa), where it was (m), the smallest
    /// (the other fibre), the largest range max − min of one section over the run and where
    /// it was, and the largest in the static state. Contact wire, then messenger, then the
    /// stitch wires (empty on a line without them; −∞ and NaN in a span none reaches). On a
    /// line of several tension sections a span's figure is the worst of its wires of that
    /// kind (both wires of an overlap).
    pub contact_wire_stress_max_pa: Vec<f64>,
    pub messenger_stress_max_pa: Vec<f64>,
    pub contact_wire_stress_max_at_m: Vec<f64>,
    pub messenger_stress_max_at_m: Vec<f64>,
    pub contact_wire_stress_min_pa: Vec<f64>,
    pub messenger_stress_min_pa: Vec<f64>,
    pub contact_wire_stress_range_pa: Vec<f64>,
    pub messenger_stress_range_pa: Vec<f64>,
    pub contact_wire_stress_range_at_m: Vec<f64>,
    pub messenger_stress_range_at_m: Vec<f64>,
    pub contact_wire_stress_static_pa: Vec<f64>,
    pub messenger_stress_static_pa: Vec<f64>,
    pub stitch_wire_stress_max_pa: Vec<f64>,
    pub stitch_wire_stress_max_at_m: Vec<f64>,
    pub stitch_wire_stress_min_pa: Vec<f64>,
    pub stitch_wire_stress_range_pa: Vec<f64>,
    pub stitch_wire_stress_range_at_m: Vec<f64>,
    pub stitch_wire_stress_static_pa: Vec<f64>,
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
    /// The wire stresses (one lane).
    pub(crate) stresses: Stresses,
    /// (node, free vertical DOF) of every node not fixed: contact wire, messenger; the
    /// envelope is mapped from DOFs to nodes through them when the run ends.
    vertical_dofs: [Vec<(usize, usize)>; 2],
    /// The uplift envelope per free DOF of the catenary (largest, smallest displacement over
    /// the run; every DOF, rotations included, so that a single run's update is one
    /// contiguous pass that vectorises); empty unless tracked.
    envelope: DofEnvelope,
    /// At the supports of an overlap, (support, the free w of the contact wire the other
    /// section's steady arm holds): its uplift counts in the support's.
    second_arms: Vec<(usize, usize)>,
    /// Per support, the index of its entry in `second_arms`, if it has one.
    second_arm_of: Vec<Option<usize>>,
}

/// The largest and smallest value over the run of every entry of a state vector.
#[derive(Default)]
struct DofEnvelope {
    max: Vec<f64>,
    min: Vec<f64>,
    /// Whether this step's state is already in (a single run's, as one slice, in
    /// [`Monitor::stresses`]); reset by [`Monitor::catenary`].
    taken: bool,
}

impl DofEnvelope {
    /// Takes the state `u` (one value per DOF, contiguous). Every entry goes through the same
    /// `f64::max`/`f64::min` on the same values as in [`DofEnvelope::take_entries`], so the
    /// envelope is the same to the bit.
    fn take_slice(&mut self, u: &[f64]) {
        if self.max.is_empty() {
            return;
        }
        envelope_pass(&mut self.max, &mut self.min, u);
        self.taken = true;
    }

    /// Takes the state given by its entries (a lane of a lock-step batch), unless this step's
    /// is already in.
    fn take_entries(&mut self, u: impl Fn(usize) -> f64) {
        if !std::mem::take(&mut self.taken) {
            for (d, (mx, mn)) in self.max.iter_mut().zip(self.min.iter_mut()).enumerate() {
                let v = u(d);
                *mx = mx.max(v);
                *mn = mn.min(v);
            }
        }
    }
}

avx2_or_portable! {
    /// `max[d] = max(max[d], u[d])`, `min[d] = min(min[d], u[d])` over the whole vector in
    /// one pass (vectorised: `f64::max` is `maxnum`).
    fn envelope_pass(max: &mut [f64], min: &mut [f64], u: &[f64]) {
        for ((mx, mn), &v) in max.iter_mut().zip(min.iter_mut()).zip(u) {
            *mx = mx.max(v);
            *mn = mn.min(v);
        }
    }
}

impl Monitor {
    /// Extremes at the static state (the run's initial state), for `pantographs` heads.
    pub fn new(case: &Case, cat: &Catenary, pantographs: usize) -> Self {
        let nd = cat.droppers.len();
        let second_arms: Vec<(usize, usize)> = cat
            .overlap_arms
            .iter()
            .filter_map(|a| a.cw_dof.map(|d| (a.index, d)))
            .collect();
        let mut second_arm_of = vec![None; cat.supports.len()];
        for (i, &(s, _)) in second_arms.iter().enumerate() {
            second_arm_of[s] = Some(i);
        }
        Monitor {
            second_arms,
            second_arm_of,
            extremes: Extremes {
                support_uplift_max_m: vec![0.0; cat.supports.len()],
                passing_uplift_max_m: vec![vec![0.0; cat.supports.len()]; pantographs],
                dropper_force_max_n: cat.droppers.iter().map(|d| d.static_force_n).collect(),
                dropper_force_min_n: cat.droppers.iter().map(|d| d.static_force_n).collect(),
                dropper_slack_steps: vec![0; nd],
                ..Default::default()
            },
            stresses: Stresses::new(case, cat),
            vertical_dofs: [Vec::new(), Vec::new()],
            envelope: DofEnvelope::default(),
        }
    }

    /// Tracks the uplift envelope from now on (from the static state, 0 everywhere).
    pub fn track_uplift_envelope(&mut self, cat: &Catenary) {
        let nodes = cat.n_nodes();
        // every node's vertical DOF on the wires in running, then (a line of several
        // sections) on the other section's wires where two run: a node's envelope is the
        // larger (smaller) of its wires'
        let vertical = |w: usize, role: WireRole| {
            let mut pairs: Vec<(usize, usize)> = (0..nodes)
                .filter_map(|i| cat.dof(i, w).map(|d| (i, d)))
                .collect();
            for mw in cat.wires.iter().filter(|m| m.role == role) {
                for i in mw.first_node..=mw.last_node {
                    if let Some(d) = mw.dof(i, 0)
                        && cat.dof(i, w) != Some(d)
                    {
                        pairs.push((i, d));
                    }
                }
            }
            pairs
        };
        self.vertical_dofs = [
            vertical(CW_W, WireRole::ContactWire),
            vertical(MW_W, WireRole::Messenger),
        ];
        self.envelope = DofEnvelope {
            max: vec![0.0; cat.n_free],
            min: vec![0.0; cat.n_free],
            taken: false,
        };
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

    /// Evaluates the stress of every node of both wires every step from now on: the brute
    /// force that the tracked sections are tested against (about 10 % of a step).
    pub fn stresses_at_every_node(&mut self) {
        self.stresses.every_node();
    }

    /// Support uplift (also per pantograph, at the support nearest to each contact point
    /// `heads_x_m`), the uplift envelope (unless [`Monitor::stresses`] took this state as a
    /// slice) and dropper forces at the new state `u` (dynamic displacement, given by its
    /// entries: a lane of a lock-step batch reads one column of a row-major block).
    pub fn catenary(
        &mut self,
        cat: &Catenary,
        u: impl Fn(usize) -> f64 + Copy,
        dropper_lambda: &[f64],
        heads_x_m: impl Iterator<Item = f64>,
    ) {
        let ex = &mut self.extremes;
        for (s, sup) in cat.supports.iter().enumerate() {
            if let Some(d) = sup.cw_dof {
                ex.support_uplift_max_m[s] = ex.support_uplift_max_m[s].max(u(d));
            }
        }
        // an overlap's support: the other section's steady arm too
        for &(s, d) in &self.second_arms {
            ex.support_uplift_max_m[s] = ex.support_uplift_max_m[s].max(u(d));
        }
        for (passing, x) in ex.passing_uplift_max_m.iter_mut().zip(heads_x_m) {
            let s = cat.nearest_support(x);
            if let Some(d) = cat.supports[s].cw_dof {
                passing[s] = passing[s].max(u(d));
            }
            if let Some(i) = self.second_arm_of[s] {
                passing[s] = passing[s].max(u(self.second_arms[i].1));
            }
        }
        self.envelope.take_entries(u);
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

    /// The wire stresses of the new state: `u` and `a` the dynamic displacement and the
    /// acceleration, `heads` each contact point (m) and whether it is over the line,
    /// `force_n` each head's contact force on each wire it can touch (by slot, the wire in
    /// running first: [`Catenary::contact_wires_at`]; 0 on a slot with no wire). A single run's state is one slice here, so the
    /// uplift envelope (when tracked) takes it too, in one contiguous pass; the
    /// [`Monitor::catenary`] that follows does not take it again.
    pub fn stresses(
        &mut self,
        cat: &Catenary,
        u: &[f64],
        a: &[f64],
        heads: &[(f64, bool)],
        force_n: impl Fn(usize) -> [f64; MAX_WIRES_AT_HEAD],
    ) {
        self.envelope.take_slice(u);
        let (u, a) = (u.as_chunks::<1>().0, a.as_chunks::<1>().0);
        self.stresses
            .update::<1>(cat, u, a, heads, |i| force_n(i).map(|f| [f]));
    }

    /// The extremes of the run, with the wire stresses per span.
    pub fn finish(mut self, cat: &Catenary) -> Extremes {
        let [c, m, s] = self.stresses.per_span(cat);
        let ex = &mut self.extremes;
        let env = &self.envelope;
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
                // from 0: the envelope holds the static state (0) too
                max[i] = max[i].max(env.max[d]);
                min[i] = min[i].min(env.min[d]);
            }
        }
        ex.contact_wire_stress_max_pa = c.max_pa;
        ex.contact_wire_stress_max_at_m = c.max_at_m;
        ex.contact_wire_stress_min_pa = c.min_pa;
        ex.contact_wire_stress_range_pa = c.range_pa;
        ex.contact_wire_stress_range_at_m = c.range_at_m;
        ex.contact_wire_stress_static_pa = c.static_pa;
        ex.messenger_stress_max_pa = m.max_pa;
        ex.messenger_stress_max_at_m = m.max_at_m;
        ex.messenger_stress_min_pa = m.min_pa;
        ex.messenger_stress_range_pa = m.range_pa;
        ex.messenger_stress_range_at_m = m.range_at_m;
        ex.messenger_stress_static_pa = m.static_pa;
        ex.stitch_wire_stress_max_pa = s.max_pa;
        ex.stitch_wire_stress_max_at_m = s.max_at_m;
        ex.stitch_wire_stress_min_pa = s.min_pa;
        ex.stitch_wire_stress_range_pa = s.range_pa;
        ex.stitch_wire_stress_range_at_m = s.range_at_m;
        ex.stitch_wire_stress_static_pa = s.static_pa;
        self.extremes
    }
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
    use super::DofEnvelope;
    use crate::case::Case;
    use crate::dynamics::output::Snapshot;
    use crate::dynamics::simulation::{Model, Observer, try_run};

    /// The envelope per node of both wires, the plain way: every step's snapshot (the
    /// displacement of every node, 0 at fixed ones), node by node.
    struct EveryStep {
        max: [Vec<f64>; 2],
        min: [Vec<f64>; 2],
        snapshots: u64,
    }

    impl Observer for EveryStep {
        fn snapshot_every(&self) -> Option<u64> {
            Some(1)
        }
        fn snapshot(&mut self, s: &Snapshot) {
            self.snapshots += 1;
            for (w, v) in [&s.contact_wire_m, &s.messenger_m].into_iter().enumerate() {
                for (i, &x) in v.iter().enumerate() {
                    self.max[w][i] = self.max[w][i].max(x);
                    self.min[w][i] = self.min[w][i].min(x);
                }
            }
        }
        fn uplift_envelope(&self) -> bool {
            true
        }
    }

    /// Over a whole run, the envelope taken per DOF in one pass and mapped to nodes at the
    /// end is the node-by-node envelope of every step's snapshot, bit for bit, and not a
    /// trivial one.
    #[test]
    fn envelope_per_dof_is_the_per_node_envelope_of_every_step() {
        let (case, _) = Case::load("benchmark-55m").expect("case");
        let model = Model::build(&case).expect("model");
        let nodes = model.catenary.n_nodes();
        let mut obs = EveryStep {
            max: [vec![0.0; nodes], vec![0.0; nodes]],
            min: [vec![0.0; nodes], vec![0.0; nodes]],
            snapshots: 0,
        };
        let r = try_run(&model, &mut obs).expect("run");
        assert!(r.end.is_completed());
        assert_eq!(obs.snapshots, r.steps_done + 1);
        let ex = &r.extremes;
        for (w, (max, min)) in [
            (&ex.contact_wire_uplift_max_m, &ex.contact_wire_uplift_min_m),
            (&ex.messenger_uplift_max_m, &ex.messenger_uplift_min_m),
        ]
        .into_iter()
        .enumerate()
        {
            assert_eq!(max.len(), nodes);
            assert_eq!(min.len(), nodes);
            for i in 0..nodes {
                assert_eq!(
                    max[i].to_bits(),
                    obs.max[w][i].to_bits(),
                    "wire {w}, node {i}"
                );
                assert_eq!(
                    min[i].to_bits(),
                    obs.min[w][i].to_bits(),
                    "wire {w}, node {i}"
                );
            }
            let top = max.iter().fold(0.0f64, |a, &b| a.max(b));
            let bottom = min.iter().fold(0.0f64, |a, &b| a.min(b));
            // both wires lifted by more than a millimetre; the contact wire also below its
            // static shape somewhere (it swings back behind the head)
            assert!(top > 1e-3, "wire {w}: largest uplift {top} m");
            assert!(w == 1 || bottom < 0.0, "wire {w}: smallest {bottom} m");
        }
    }

    /// The slice pass and the entry-by-entry update give the same bits on any sequence,
    /// signed zeros and NaN included (a NaN entry leaves the envelope as it was).
    #[test]
    fn slice_pass_and_entries_agree() {
        let n = 37;
        let fresh = || DofEnvelope {
            max: vec![0.0; n],
            min: vec![0.0; n],
            taken: false,
        };
        let (mut by_slice, mut by_entry) = (fresh(), fresh());
        let mut x = 0.123_f64;
        for step in 0..200 {
            let u: Vec<f64> = (0..n)
                .map(|d| {
                    x = (x * 3.7 + 0.31).fract();
                    match (step + d) % 23 {
                        0 => -0.0,
                        1 => f64::NAN,
                        _ => (x - 0.5) * 1e-2,
                    }
                })
                .collect();
            by_slice.take_slice(&u);
            by_entry.take_entries(|d| u[d]);
            // the slice's step is not taken again
            let before = by_slice.max.clone();
            by_slice.take_entries(|_| 1.0);
            assert_eq!(before, by_slice.max);
        }
        for d in 0..n {
            assert_eq!(by_slice.max[d].to_bits(), by_entry.max[d].to_bits(), "{d}");
            assert_eq!(by_slice.min[d].to_bits(), by_entry.min[d].to_bits(), "{d}");
            assert!(!by_slice.max[d].is_nan() && by_slice.max[d] > 0.0);
        }
    }
}
