//! The constraint stage of a step: contact forces P_p ≥ 0 and slack-dropper corrections
//! λ_d ≥ 0, a small linear complementarity problem solved by an active-set iteration on the
//! catenary's fixed factor (a Schur complement).
//!
//! For the active set, with x₀ the catenary's free displacement and z_b = K_eff⁻¹s_b the
//! influence column of constraint b:
//! - contact p: `P/k_c + w₁P + Σ N_pᵀz_b λ_b = gap_p` (w₁: the head's own compliance, gap_p the
//!   head–wire overlap of the predictors);
//! - dropper d (its linear force F₀ + k_d(w_m − w_c) would be compressive):
//!   `λ/k_d − Σ s_dᵀz_b λ_b = s_dᵀx₀ − F₀/k_d` with s_d = e_c − e_m, so that λ cancels exactly
//!   the compression the linear spring would carry: a slack dropper carries no force.
//!
//! Starting from the previous step's active set, the iteration drops constraints with a
//! non-positive multiplier and adds violated inactive ones until nothing changes. Every
//! constraint can be active (the set holds all droppers and pantographs, allocated before the
//! loop): no cap changes the physics. An iteration that does not settle is reported to the
//! caller, which stops the run as a failure.
//!
//! Dropper columns K_eff⁻¹(e_c − e_m) are computed the first time a dropper goes slack and kept
//! in slots (`ColumnCache`); the slots grow, rarely, when more droppers are slack at once than
//! ever before in the run, so the step loop does not allocate once the run has settled.

use crate::catenary::Catenary;
use crate::dynamics::newmark::{Load4, Stepper};

/// What the constraint solve reads of a step's prediction: the catenary's free displacement
/// x₀ at a DOF, the influence column z_p of each contact point, and the factor (to compute a
/// dropper's column). A single run's [`Stepper`] is one; a lane of a lock-step batch
/// (`batch`) another, whose x₀ is one column of a block shared with other lanes.
pub trait Predictor {
    /// x₀ at DOF `dof`.
    fn x_at(&self, dof: usize) -> f64;
    /// Entry `dof` of the influence column z_i = K_eff⁻¹N_i of contact point i.
    fn contact_at(&self, i: usize, dof: usize) -> f64;
    /// K_eff⁻¹·s into `out` (one column, the same arithmetic in every implementation).
    fn solve_load(&mut self, load: &Load4, out: &mut [f64]);
}

impl Predictor for Stepper {
    #[inline]
    fn x_at(&self, dof: usize) -> f64 {
        self.x0_at(dof)
    }
    #[inline]
    fn contact_at(&self, i: usize, dof: usize) -> f64 {
        self.column(i)[dof]
    }
    fn solve_load(&mut self, load: &Load4, out: &mut [f64]) {
        Stepper::solve_load(self, load, out)
    }
}

/// The terms of u₁ = x₀ + Σ λ_b z_b of one solve: (λ, contact index), (λ, dropper cache slot).
pub type Terms<'a> = (&'a [(f64, usize)], &'a [(f64, usize)]);

/// Largest number of active-set iterations in one step before the step is a failure.
pub const MAX_ITERATIONS: usize = 50;
/// Dropper columns kept before the cache first grows (each is one vector of the catenary).
const INITIAL_SLOTS: usize = 96;

/// The contact point of one pantograph head on one contact wire at the current step, as the
/// constraint solve sees it. In an overlap a head has two, one per wire: both push the same
/// head, so each one's force moves the other's gap by the head's compliance (the coupling
/// `w₁` between two contacts of one head in the system of the module doc).
#[derive(Clone, Copy, Debug, Default)]
pub struct ContactPoint {
    /// Hermite vector N_p of the contact-wire element under the head.
    pub load: Load4,
    /// Whether the head is over this wire (between its anchors).
    pub on_line: bool,
    /// The pantograph whose head this is (index in the run).
    pub head: usize,
    /// The contact wire (index in `Catenary::wires`; `usize::MAX`: none).
    pub wire: usize,
    /// Contact force (N): the previous step's until the solve replaces it.
    pub force_n: f64,
    /// Head–wire overlap of the predictors (m): y₀ − w_static − N·x₀.
    pub gap_m: f64,
    /// The head's compliance w₁ = (P_eff⁻¹)₁₁ (m/N).
    pub head_compliance_m_per_n: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Contact(usize),
    Dropper(usize),
}

/// One constraint of the active set.
#[derive(Clone, Copy, Debug)]
struct Constraint {
    kind: Kind,
    lambda: f64,
    /// Cache slot of a dropper's column.
    slot: usize,
}

impl Constraint {
    fn new(kind: Kind) -> Self {
        Constraint {
            kind,
            lambda: 0.0,
            slot: 0,
        }
    }
}

/// The constraint solve did not settle within `MAX_ITERATIONS`.
#[derive(Clone, Copy, Debug)]
pub struct NotSettled {
    /// Constraints active at the last iteration.
    pub active: usize,
}

/// The working memory of the constraint solve, allocated once.
pub struct ActiveSet {
    active: Vec<Constraint>,
    /// Dense m×m system, row-major with row stride `stride` (grown when m exceeds it).
    g: Vec<f64>,
    stride: usize,
    rhs: Vec<f64>,
    dropper_loads: Vec<Load4>,
    /// Slack correction λ of every dropper at the last step (0 when taut).
    dropper_lambda: Vec<f64>,
    contact_terms: Vec<(f64, usize)>,
    dropper_terms: Vec<(f64, usize)>,
    /// Iterations of the last solve.
    pub iterations: usize,
}

impl ActiveSet {
    pub fn new(cat: &Catenary, pantographs: usize) -> Self {
        let nd = cat.droppers.len();
        let capacity = nd + pantographs;
        let stride = capacity.clamp(1, 64);
        ActiveSet {
            active: Vec::with_capacity(capacity),
            g: vec![0.0; stride * stride],
            stride,
            rhs: vec![0.0; capacity],
            dropper_loads: cat
                .droppers
                .iter()
                .map(|d| Load4 {
                    dofs: [d.cw_dof, d.mw_dof, 0, 0],
                    vals: [1.0, -1.0, 0.0, 0.0],
                })
                .collect(),
            dropper_lambda: vec![0.0; nd],
            contact_terms: Vec::with_capacity(pantographs),
            dropper_terms: Vec::with_capacity(nd),
            iterations: 0,
        }
    }

    /// Slack corrections λ of every dropper at the last step (> 0: slack).
    pub fn dropper_lambda(&self) -> &[f64] {
        &self.dropper_lambda
    }

    /// Constraints active after the last solve.
    pub fn active_count(&self) -> usize {
        self.active.len()
    }

    /// Solves for the constraint forces of this step. On return, `contacts[p].force_n` holds
    /// the contact force and the dropper corrections are stored; `apply` adds them to the
    /// catenary. `step` marks cached columns used; `cache` holds the dropper columns (it can
    /// be shared by the lanes of a batch: a column depends on the factor only).
    pub fn solve<P: Predictor>(
        &mut self,
        step: u64,
        cat: &Catenary,
        contact_stiffness_n_per_m: f64,
        stepper: &mut P,
        cache: &mut ColumnCache,
        contacts: &mut [ContactPoint],
    ) -> Result<(), NotSettled> {
        let kc = contact_stiffness_n_per_m;
        // start from the previous step's active set
        self.active.clear();
        for (i, p) in contacts.iter().enumerate() {
            if p.on_line && (p.force_n > 0.0 || p.gap_m > 0.0) {
                self.active.push(Constraint::new(Kind::Contact(i)));
            }
        }
        for (j, &prev) in self.dropper_lambda.iter().enumerate() {
            if prev > 0.0 {
                self.active.push(Constraint::new(Kind::Dropper(j)));
            }
        }
        let mut iterations = 0;
        let settled = loop {
            iterations += 1;
            // columns for the dropper constraints (computed the first time, kept in the cache)
            for a in self.active.iter_mut() {
                if let Kind::Dropper(j) = a.kind {
                    a.slot = cache.ensure(j, step, stepper, &self.dropper_loads[j]);
                }
            }
            self.assemble_and_solve(cat, kc, stepper, cache, contacts);
            // check: drop non-positive multipliers; add violated inactive constraints
            let before = self.active.len();
            self.active.retain(|a| a.lambda > 0.0);
            let mut changed = self.active.len() != before;
            for (i, p) in contacts.iter().enumerate() {
                if !p.on_line || self.active.iter().any(|a| a.kind == Kind::Contact(i)) {
                    continue;
                }
                // gap at the trial state
                let mut gap = p.gap_m;
                for a in &self.active {
                    gap -= a.lambda * column_dot(a, stepper, cache, &p.load);
                    if let Kind::Contact(j) = a.kind
                        && contacts[j].head == p.head
                    {
                        // the other wire's force lowers the same head
                        gap -= a.lambda * p.head_compliance_m_per_n;
                    }
                }
                if gap > 0.0 {
                    self.active.push(Constraint::new(Kind::Contact(i)));
                    changed = true;
                }
            }
            for (j, d) in cat.droppers.iter().enumerate() {
                if self.active.iter().any(|a| a.kind == Kind::Dropper(j)) {
                    continue;
                }
                let wc = self.value_at(d.cw_dof, stepper, cache);
                let wm = self.value_at(d.mw_dof, stepper, cache);
                if d.force_at_n(wm, wc) < 0.0 {
                    self.active.push(Constraint::new(Kind::Dropper(j)));
                    changed = true;
                }
            }
            if !changed {
                break true;
            }
            if iterations >= MAX_ITERATIONS {
                break false;
            }
        };
        self.iterations = iterations;
        for p in contacts.iter_mut() {
            p.force_n = 0.0;
        }
        self.dropper_lambda.iter_mut().for_each(|v| *v = 0.0);
        for a in &self.active {
            match a.kind {
                Kind::Contact(i) => contacts[i].force_n = a.lambda,
                Kind::Dropper(j) => self.dropper_lambda[j] = a.lambda,
            }
        }
        if settled {
            Ok(())
        } else {
            Err(NotSettled {
                active: self.active.len(),
            })
        }
    }

    /// u₁ = x₀ + Σ λ_b z_b and the Newmark update of the catenary.
    pub fn apply(&mut self, stepper: &mut Stepper, cache: &ColumnCache) {
        self.prepare_terms();
        stepper.update_with_store(&self.contact_terms, &self.dropper_terms, cache.store());
    }

    /// The terms of u₁ = x₀ + Σ λ_b z_b after `solve`, (λ, contact index) and (λ, cache
    /// slot) in the order they are added, as [`ActiveSet::terms`] gives them.
    pub fn prepare_terms(&mut self) {
        self.contact_terms.clear();
        self.dropper_terms.clear();
        for a in &self.active {
            match a.kind {
                Kind::Contact(i) => self.contact_terms.push((a.lambda, i)),
                Kind::Dropper(_) => self.dropper_terms.push((a.lambda, a.slot)),
            }
        }
    }

    /// The terms made by the last [`ActiveSet::prepare_terms`].
    pub fn terms(&self) -> Terms<'_> {
        (&self.contact_terms, &self.dropper_terms)
    }

    /// The value of DOF `dof` at the trial state x₀ + Σ λ_b z_b.
    fn value_at<P: Predictor>(&self, dof: usize, stepper: &P, cache: &ColumnCache) -> f64 {
        let mut v = stepper.x_at(dof);
        for a in &self.active {
            v += a.lambda * column_at(a, stepper, cache, dof);
        }
        v
    }

    /// Assembles the m×m system of the active set and stores its solution in the multipliers.
    fn assemble_and_solve<P: Predictor>(
        &mut self,
        cat: &Catenary,
        kc: f64,
        stepper: &P,
        cache: &ColumnCache,
        contacts: &[ContactPoint],
    ) {
        let m = self.active.len();
        if m > self.stride {
            // a larger active set than ever before in this run: grow (rare)
            self.stride = (2 * self.stride).max(m).min(self.rhs.len());
            self.g = vec![0.0; self.stride * self.stride];
        }
        let s = self.stride;
        for r in 0..m {
            let (s_r, is_contact_r) = match self.active[r].kind {
                Kind::Contact(i) => (contacts[i].load, true),
                Kind::Dropper(j) => (self.dropper_loads[j], false),
            };
            for c in 0..m {
                let sz = column_dot(&self.active[c], stepper, cache, &s_r);
                self.g[r * s + c] = if is_contact_r { sz } else { -sz };
            }
            if let Kind::Contact(i) = self.active[r].kind {
                // two wires under one head: each force also moves the head (w₁)
                for c in (0..m).filter(|&c| c != r) {
                    if let Kind::Contact(j) = self.active[c].kind
                        && contacts[j].head == contacts[i].head
                    {
                        self.g[r * s + c] += contacts[i].head_compliance_m_per_n;
                    }
                }
            }
            match self.active[r].kind {
                Kind::Contact(i) => {
                    let p = &contacts[i];
                    self.g[r * s + r] += 1.0 / kc + p.head_compliance_m_per_n;
                    self.rhs[r] = p.gap_m;
                }
                Kind::Dropper(j) => {
                    let d = &cat.droppers[j];
                    self.g[r * s + r] += 1.0 / d.stiffness_n_per_m;
                    self.rhs[r] =
                        s_r.dot_at(|i| stepper.x_at(i)) - d.static_force_n / d.stiffness_n_per_m;
                }
            }
        }
        solve_dense(&mut self.g, s, &mut self.rhs, m);
        for (a, &l) in self.active.iter_mut().zip(&self.rhs) {
            a.lambda = l;
        }
    }
}

/// Entry `dof` of constraint a's influence column.
#[inline]
fn column_at<P: Predictor>(a: &Constraint, stepper: &P, cache: &ColumnCache, dof: usize) -> f64 {
    match a.kind {
        Kind::Contact(i) => stepper.contact_at(i, dof),
        Kind::Dropper(_) => cache.get(a.slot)[dof],
    }
}

/// sᵀz of a sparse vector s and constraint a's influence column z (the arithmetic of
/// `Load4::dot`).
#[inline]
fn column_dot<P: Predictor>(a: &Constraint, stepper: &P, cache: &ColumnCache, s: &Load4) -> f64 {
    match a.kind {
        Kind::Contact(i) => s.dot_at(|d| stepper.contact_at(i, d)),
        Kind::Dropper(_) => s.dot(cache.get(a.slot)),
    }
}

/// Influence columns K_eff⁻¹(e_c − e_m) of slack droppers, one slot each. A dropper's column is
/// computed the first time it goes slack and kept; when every slot is taken, the least recently
/// used one not needed at this step is reused (its dropper is far behind the pantograph by
/// then), and when all are needed at this step a slot is added. Recomputing gives the same
/// column bit for bit, so runs stay deterministic whatever the number of slots.
pub struct ColumnCache {
    n: usize,
    data: Vec<f64>,
    slot_of: Vec<Option<usize>>,
    owner: Vec<Option<usize>>,
    last_used: Vec<u64>,
}

impl ColumnCache {
    pub(crate) fn new(n: usize, droppers: usize, slots: usize) -> Self {
        ColumnCache {
            n,
            data: vec![0.0; n * slots],
            slot_of: vec![None; droppers],
            owner: vec![None; slots],
            last_used: vec![0; slots],
        }
    }

    /// A cache for the droppers of `cat`, vectors of n DOFs, with the initial slots.
    pub(crate) fn for_catenary(cat: &Catenary, n: usize) -> Self {
        let nd = cat.droppers.len();
        Self::new(n, nd, nd.min(INITIAL_SLOTS))
    }

    /// The slot holding dropper j's column, computing it if needed; marks it used at `step`.
    pub(crate) fn ensure<P: Predictor>(
        &mut self,
        j: usize,
        step: u64,
        stepper: &mut P,
        load: &Load4,
    ) -> usize {
        if let Some(s) = self.slot_of[j] {
            self.last_used[s] = step;
            return s;
        }
        let free = (0..self.owner.len())
            .filter(|&s| self.owner[s].is_none() || self.last_used[s] < step)
            .min_by_key(|&s| (self.owner[s].is_some(), self.last_used[s]));
        let s = match free {
            Some(s) => s,
            None => {
                // every slot holds a column needed at this step: add one (rare)
                self.data.resize(self.data.len() + self.n, 0.0);
                self.owner.push(None);
                self.last_used.push(0);
                self.owner.len() - 1
            }
        };
        if let Some(old) = self.owner[s] {
            self.slot_of[old] = None;
        }
        stepper.solve_load(load, &mut self.data[s * self.n..(s + 1) * self.n]);
        self.owner[s] = Some(j);
        self.slot_of[j] = Some(s);
        self.last_used[s] = step;
        s
    }

    pub(crate) fn get(&self, slot: usize) -> &[f64] {
        &self.data[slot * self.n..(slot + 1) * self.n]
    }

    /// All slots, slot s at `s·n..(s+1)·n`.
    pub(crate) fn store(&self) -> &[f64] {
        &self.data
    }

    #[cfg(test)]
    pub(crate) fn slots(&self) -> usize {
        self.owner.len()
    }
}

/// Gaussian elimination with partial pivoting on the leading m×m block of `a` (row-major,
/// row stride `s`); solution in `b`.
fn solve_dense(a: &mut [f64], s: usize, b: &mut [f64], m: usize) {
    for k in 0..m {
        let mut piv = k;
        for r in k + 1..m {
            if a[r * s + k].abs() > a[piv * s + k].abs() {
                piv = r;
            }
        }
        if piv != k {
            for c in 0..m {
                a.swap(k * s + c, piv * s + c);
            }
            b.swap(k, piv);
        }
        let d = a[k * s + k];
        for r in k + 1..m {
            let f = a[r * s + k] / d;
            if f != 0.0 {
                for c in k..m {
                    a[r * s + c] -= f * a[k * s + c];
                }
                b[r] -= f * b[k];
            }
        }
    }
    for k in (0..m).rev() {
        let mut v = b[k];
        for c in k + 1..m {
            v -= a[k * s + c] * b[c];
        }
        b[k] = v / a[k * s + k];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::newmark::{Coefficients, MassDamping};
    use crate::linalg::Triplets;

    fn stepper(n: usize) -> (Stepper, Triplets) {
        let mut k = Triplets::new(n);
        for i in 0..n {
            k.add_sym(i, i, 3.0 + i as f64);
            if i + 1 < n {
                k.add_sym(i, i + 1, -1.0);
            }
        }
        let m = Triplets::new(n);
        let c = Coefficients::new(1e-3, 0.0, 0.25, 0.5);
        let s = Stepper::new(&m, &MassDamping::none(n), 0.0, &k, c, 0).unwrap();
        (s, k)
    }

    fn loads() -> Vec<Load4> {
        (0..3)
            .map(|j| Load4 {
                dofs: [2 * j, 2 * j + 1, 0, 0],
                vals: [1.0, -1.0, 0.0, 0.0],
            })
            .collect()
    }

    /// With fewer slots than droppers, the least recently used column is reused, and a
    /// recomputed column equals the first one bit for bit.
    #[test]
    fn column_cache_evicts_the_least_recently_used_and_recomputes_exactly() {
        let n = 6;
        let (mut stepper, k) = stepper(n);
        let loads = loads();
        let mut cache = ColumnCache::new(n, 3, 2);
        let s0 = cache.ensure(0, 1, &mut stepper, &loads[0]);
        let first: Vec<f64> = cache.get(s0).to_vec();
        let s1 = cache.ensure(1, 2, &mut stepper, &loads[1]);
        assert_ne!(s0, s1);
        // dropper 2 takes the slot of dropper 0, the least recently used
        let s2 = cache.ensure(2, 3, &mut stepper, &loads[2]);
        assert_eq!(s2, s0);
        assert_eq!(cache.slot_of[0], None);
        // dropper 0 again: it takes dropper 1's slot and gets the same column
        let s0b = cache.ensure(0, 4, &mut stepper, &loads[0]);
        assert_eq!(s0b, s1);
        let again = cache.get(s0b);
        assert!(
            first
                .iter()
                .zip(again)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        // and it solves K_eff z = e_0 − e_1 (K_eff = K here: no mass)
        let mut r = vec![0.0; n];
        k.mul(again, &mut r);
        let want = [1.0, -1.0, 0.0, 0.0, 0.0, 0.0];
        for i in 0..n {
            assert!((r[i] - want[i]).abs() < 1e-12);
        }
    }

    /// When every slot holds a column needed at this step, the cache grows instead of failing.
    #[test]
    fn column_cache_grows_when_all_slots_are_needed_at_once() {
        let n = 6;
        let (mut stepper, _) = stepper(n);
        let loads = loads();
        let mut cache = ColumnCache::new(n, 3, 1);
        let s: Vec<usize> = (0..3)
            .map(|j| cache.ensure(j, 7, &mut stepper, &loads[j]))
            .collect();
        assert_eq!(cache.slots(), 3);
        assert!(s[0] != s[1] && s[1] != s[2] && s[0] != s[2]);
    }

    /// The strided dense solve against a known system.
    #[test]
    fn dense_solve_with_stride_and_pivoting() {
        // [[0, 2, 1], [1, 1, 0], [2, 0, 3]] x = b with x = (1, 2, 3)
        let s = 5;
        let mut a = vec![f64::NAN; s * s];
        let rows = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [2.0, 0.0, 3.0]];
        for r in 0..3 {
            for c in 0..3 {
                a[r * s + c] = rows[r][c];
            }
        }
        let mut b = vec![7.0, 3.0, 11.0, f64::NAN];
        solve_dense(&mut a, s, &mut b, 3);
        for (x, want) in b.iter().zip([1.0, 2.0, 3.0]) {
            assert!((x - want).abs() < 1e-12, "{x} vs {want}");
        }
    }
}
