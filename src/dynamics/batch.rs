//! Lock-step batches: K variants that differ only in their pantographs, run side by side on
//! one catenary, one static state and one factor of K_eff.
//!
//! Pantograph parameters (stage masses, stiffnesses, dampings, the static force, the
//! aerodynamic terms) change neither K_eff, nor the contact points' positions, nor the
//! catenary's initial state; only the catenary's state vectors and the pantograph chains
//! differ. A batch keeps each lane's u, v, a as one column of a row-major block (`x[i·K + l]`:
//! DOF i of lane l), so that per step
//! - the predictor pass and the mass product M·p̄ run once over the block (one pass over the
//!   diagonals for all lanes, each row a vector operation over the lanes);
//! - ONE multi-column solve on the shared factor gives every lane's free response x₀; the
//!   contact columns z_p = K_eff⁻¹N_p are the same for every lane (same positions), so they
//!   are made once, apart, from their elements' nodal columns (`node_columns`);
//! - each lane solves its own constraints (contacts, slack droppers: `contact`), on the shared
//!   z_p and the shared cache of dropper columns K_eff⁻¹(e_c − e_m) (they depend on the factor
//!   only);
//! - one pass adds each lane's constraint terms and makes the Newmark update of all lanes;
//! - each lane's monitor reads its column of the row-major state in place (no copy), except
//!   the wire stresses near the heads, updated for all lanes in one pass over the rows.
//!
//! The row loops walk the block with a stride the compiler is not told is K: told, it
//! vectorised them across rows (each vector gathered from K-strided scalars) instead of over
//! the lanes of a row, which made the batch slower than separate runs.
//!
//! The lane loops of a row read the state into local arrays and write the results back whole:
//! with the block's stores interleaved with the state's loads the compiler could not prove
//! them apart and left the lanes scalar (the update pass took 38 % of the batch's time).
//!
//! Every entry of every lane gets the arithmetic of a single run in the same order (the
//! row-major kernels `TwistedLdlt::solve_rows` and `Dia::mul_rows` are written that way), so
//! a lane's results equal those of its own [`simulation::run`](super::simulation::run), to the
//! bit on the twisted band factor. A lane that fails (diverges, its constraint solve does
//! not settle) stops there as its own run would, and the others go on.

// The lane loops index several arrays of one row by the lane: clearer than zips of four.
#![allow(clippy::needless_range_loop)]

use crate::case::Case;
use crate::case::MAX_PANTOGRAPHS;
use crate::catenary::{Catenary, MAX_WIRES_AT_HEAD};
use crate::dynamics::contact::{ColumnCache, Predictor, Terms};
use crate::dynamics::newmark::{Load4, Solver, Stepper, flush_denormals, held_in};
use crate::dynamics::node_columns::NodeColumns;
use crate::dynamics::simulation::{Lane, Model, RunEnd, RunResult, StepStatus, stepper_for};
use crate::dynamics::stresses::Stresses;
use crate::linalg::TwistedLdlt;
use crate::pantograph::Pantograph;
use crate::{Error, Result};

/// Most lanes in one batch (the lanes' loops are compiled for 1 to 12 lanes; the row-major
/// solve would take 16).
pub const MAX_LANES: usize = TwistedLdlt::MAX_ROW_WIDTH - MAX_PANTOGRAPHS;

/// Whether two cases differ at most in pantograph-only fields (stage masses, stiffnesses,
/// dampings and names, static force, aerodynamic terms, pantograph names): then they can
/// run in one batch. Everything else (line, wires, droppers, mesh, integration, speed, run
/// range, contact stiffness, the number of pantographs and their offsets) must be equal.
pub fn lockstep_compatible(a: &Case, b: &Case) -> bool {
    if a.pantographs.len() != b.pantographs.len()
        || a.pantographs
            .iter()
            .zip(&b.pantographs)
            .any(|(p, q)| p.offset_m.to_bits() != q.offset_m.to_bits())
    {
        return false;
    }
    let mut b2 = b.clone();
    b2.pantographs.clone_from(&a.pantographs);
    b2 == *a
}

/// The state of K lanes, row-major, the block of the multi-column solve and the shared
/// contact columns.
struct LaneBlock {
    n: usize,
    /// Lanes.
    k: usize,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    pbar: Vec<f64>,
    /// The predictor shift s = r/c_K of every entry (row-major like u): stored by the
    /// predictor pass, added where x₀ is read (`LaneView`) and in `update` (recomputing it
    /// there, 17 operations an entry, made the batch ≈ 15 % slower than storing it).
    s: Vec<f64>,
    /// n × k, row-major: after the solve, K_eff⁻¹(M p̄ + …) of each lane (x₀ − s).
    x: Vec<f64>,
    /// The contact columns z_p = K_eff⁻¹N_p, one after the other (n each), the same for
    /// every lane: made apart from the lanes' block (`node_columns`), so that the block's
    /// rows are exactly the lanes (8 lanes: two AVX2 vectors a row, where a ninth column cost
    /// a third more solve).
    z: Vec<f64>,
    /// Per contact column, the rows that may be non-zero (the rest are +0).
    z_rows: Vec<(usize, usize)>,
    /// The nodal columns the contact columns are made of (as a single run's).
    node_columns: Vec<NodeColumns>,
    /// Rows with undamped lumped mass (S·E ≠ 0), ascending: those whose mass product has
    /// remainder entries (finished after them), and the others.
    se_rows_rest: Vec<usize>,
    se_rows: Vec<usize>,
    /// The dropper terms of a step as passes over all lanes (see `plan_dropper_passes`).
    dropper_passes: Vec<(usize, [f64; MAX_LANES])>,
    scratch: Vec<f64>,
}

impl LaneBlock {
    fn new(st: &Stepper, k: usize, contacts: usize) -> Self {
        let n = st.n();
        let mut rest_row = vec![false; n];
        for i in st.mass.rest_rows() {
            rest_row[i] = true;
        }
        let (se_rows_rest, se_rows) = st.se_rows.iter().partition(|&&i| rest_row[i]);
        LaneBlock {
            n,
            k,
            u: vec![0.0; n * k],
            v: vec![0.0; n * k],
            a: vec![0.0; n * k],
            pbar: vec![0.0; n * k],
            s: vec![0.0; n * k],
            x: vec![0.0; n * k],
            z: vec![0.0; n * contacts],
            z_rows: vec![(0, n); contacts],
            node_columns: NodeColumns::sets_for(&st.factor, contacts, n),
            se_rows_rest,
            se_rows,
            dropper_passes: Vec::new(),
            scratch: vec![0.0; n],
        }
    }
}

/// The prediction one lane sees: its x₀ (column l of the block plus its shift) and the
/// shared contact columns.
struct LaneView<'a> {
    b: &'a LaneBlock,
    lane: usize,
    factor: &'a mut Solver,
}

impl Predictor for LaneView<'_> {
    #[inline]
    fn x_at(&self, dof: usize) -> f64 {
        let b = self.b;
        let e = dof * b.k + self.lane;
        b.x[e] + b.s[e]
    }
    #[inline]
    fn contact_at(&self, i: usize, dof: usize) -> f64 {
        self.b.z[i * self.b.n + dof]
    }
    fn solve_load(&mut self, load: &Load4, out: &mut [f64]) {
        // the arithmetic of Stepper::solve_load
        self.factor.solve_load(load, out)
    }
}

avx2_or_portable! {
    /// Stage 1 for all lanes: predictor pass, mass product, contact columns, one solve.
    fn predict(st: &mut Stepper, b: &mut LaneBlock, loads: &[Load4]) => predict_portable
}

/// Calls `$f::<K>($args)` for the batch's lane count K (a constant, so that the loops over
/// the lanes of a row are fixed-length vector operations).
macro_rules! by_lanes {
    ($k:expr, $f:ident($($arg:expr),*)) => {
        match $k {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            8 => $f::<8>($($arg),*),
            9 => $f::<9>($($arg),*),
            10 => $f::<10>($($arg),*),
            11 => $f::<11>($($arg),*),
            12 => $f::<12>($($arg),*),
            k => panic!("{k} lanes: a batch has 1 to {MAX_LANES}"),
        }
    };
}

#[inline(always)]
fn predict_portable(st: &mut Stepper, b: &mut LaneBlock, loads: &[Load4]) {
    by_lanes!(b.k, predict_k(st, b, loads))
}

#[inline(always)]
fn update_portable(st: &Stepper, b: &mut LaneBlock, terms: &[Terms], store: &[f64]) {
    by_lanes!(b.k, update_k(st, b, terms, store))
}

/// The first K entries of a row of the solve block, as an array.
#[inline(always)]
fn lanes_of<const K: usize>(row: &mut [f64]) -> &mut [f64; K] {
    (&mut row[..K]).try_into().expect("a row holds the lanes")
}

/// The arithmetic of `Stepper::predict`, entry by entry, over the lanes of each row, in one
/// pass over row blocks: p̄ of a block, then the mass product of the rows whose neighbours
/// are done (a lag of the largest diagonal offset) and their −S·E·q̄ term (q̄ recomputed);
/// rows with remainder entries are finished after them. The shift s is stored for
/// `LaneView` and `update`.
#[inline(always)]
fn predict_k<const K: usize>(st: &mut Stepper, b: &mut LaneBlock, loads: &[Load4]) {
    const BLOCK: usize = 256;
    let (n, k) = (b.n, K);
    assert!(b.k == K);
    assert!(loads.len() == b.z_rows.len());
    let pred = st.shifted_predictor();
    let lag = st.mass.max_offset();
    // the −S·E·q̄ term of the rows of `se_rows` in `rows` (q̄ recomputed; the rows with
    // S·E = 0 skip the exact no-op x − 0·q̄); rows with remainder entries are finished
    // after those entries
    let finish = |x: &mut [f64],
                  u: &[f64],
                  v: &[f64],
                  a: &[f64],
                  rows: std::ops::Range<usize>,
                  se_rows: &[usize]| {
        let from = se_rows.partition_point(|&i| i < rows.start);
        for &i in se_rows[from..].iter().take_while(|&&i| i < rows.end) {
            let se = st.scale_undamped[i];
            let x = lanes_of::<K>(&mut x[i * k..(i + 1) * k]);
            for l in 0..K {
                let e = i * K + l;
                x[l] -= se * pred.qbar(u[e], v[e], a[e]);
            }
        }
    };
    let mut done = 0;
    let mut lo = 0;
    while lo < n {
        let hi = (lo + BLOCK).min(n);
        // rows of a stride the compiler does not know (see `update_k`), each through local
        // copies: the lane loop is then one vector operation (stores into the block cannot
        // alias the loads of the state)
        let stride = std::hint::black_box(k);
        for (((((u, v), a), pb), sh), &sc) in b.u[lo * k..hi * k]
            .chunks_exact(stride)
            .zip(b.v[lo * k..hi * k].chunks_exact(stride))
            .zip(b.a[lo * k..hi * k].chunks_exact(stride))
            .zip(b.pbar[lo * k..hi * k].chunks_exact_mut(stride))
            .zip(b.s[lo * k..hi * k].chunks_exact_mut(stride))
            .zip(&st.scale[lo..hi])
        {
            // (x[..K], not x: a whole-chunk conversion would tell the compiler stride = K)
            let row = |x: &[f64]| -> [f64; K] { x[..K].try_into().expect("a row holds the lanes") };
            let (u, v, a) = (row(u), row(v), row(a));
            let (pb, sh) = (lanes_of::<K>(pb), lanes_of::<K>(sh));
            let (mut out, mut shift) = ([0.0; K], [0.0; K]);
            for l in 0..K {
                (out[l], shift[l]) = pred.pbar_and_shift(u[l], v[l], a[l], sc);
            }
            *pb = out;
            *sh = shift;
        }
        let upto = if hi == n { n } else { hi.saturating_sub(lag) };
        if upto > done {
            st.mass
                .mul_rows_diagonals_k::<K>(b.pbar.as_chunks::<K>().0, &mut b.x, k, done..upto);
            finish(&mut b.x, &b.u, &b.v, &b.a, done..upto, &b.se_rows);
            done = upto;
        }
        lo = hi;
    }
    st.mass.mul_rows_rest(&b.pbar, k, &mut b.x, k, k);
    for &i in &b.se_rows_rest {
        finish(&mut b.x, &b.u, &b.v, &b.a, i..i + 1, &b.se_rows_rest);
    }
    st.factor.solve_rows(&mut b.x, k, &mut b.scratch);
    contact_columns(&mut st.factor, b, loads);
}

/// The shared contact columns z_p = K_eff⁻¹N_p, each in its own n entries, as a single run
/// makes them: from nodal columns (`node_columns`) on the twisted band factor, by a direct
/// solve of each on the others (the bits of the single run's multi-column solve).
fn contact_columns(factor: &mut Solver, b: &mut LaneBlock, loads: &[Load4]) {
    let n = b.n;
    for (j, ((col, held), l)) in
        b.z.chunks_exact_mut(n)
            .zip(b.z_rows.iter_mut())
            .zip(loads)
            .enumerate()
    {
        *held = match b.node_columns.get_mut(j) {
            Some(nodes) => nodes.column(factor, l, col, *held),
            None => factor.solve_load_column(col, *held, l),
        };
    }
}

avx2_or_portable! {
    /// Stage 4 for all lanes: each lane's constraint terms added to its x₀, then the Newmark
    /// update of every lane (the arithmetic of `Stepper::update_with_store`), in row blocks.
    fn update(st: &Stepper, b: &mut LaneBlock, terms: &[Terms], store: &[f64]) => update_portable
}

#[inline(always)]
fn update_k<const K: usize>(st: &Stepper, b: &mut LaneBlock, terms: &[Terms], store: &[f64]) {
    const BLOCK: usize = 256;
    let (n, k) = (b.n, K);
    assert!(b.k == K);
    assert!(terms.len() == k);
    let contacts = b.z_rows.len();
    // the rows of x walked with a stride the compiler does not know: with the constant K it
    // vectorised these loops across rows (stride-K gathers and shuffles, the update twice as
    // slow) instead of over the lanes of each row
    let stride = std::hint::black_box(k);
    let c = st.coeffs;
    let mut lambdas = [[0.0; MAX_LANES]; MAX_PANTOGRAPHS * crate::catenary::MAX_WIRES_AT_HEAD];
    let sorted = terms
        .iter()
        .all(|(contact, _)| contact.windows(2).all(|p| p[0].1 < p[1].1));
    for (l, (contact, _)) in terms.iter().enumerate() {
        for &(lambda, i) in contact.iter() {
            lambdas[i][l] = lambda;
        }
    }
    plan_dropper_passes(terms, &mut b.dropper_passes);
    let passes = &b.dropper_passes;
    let mut lo = 0;
    while lo < n {
        let hi = (lo + BLOCK).min(n);
        let x = &mut b.x[lo * k..hi * k];
        // x₀ = solved + s
        for (row, sh) in x
            .chunks_exact_mut(stride)
            .zip(b.s[lo * k..hi * k].as_chunks::<K>().0)
        {
            let x = lanes_of::<K>(row);
            let sh = *sh;
            let mut out = *x;
            for l in 0..K {
                out[l] += sh[l];
            }
            *x = out;
        }
        // + Σ λ z, in the order of each lane's active set: the contact columns for all lanes
        // at once when every lane lists its contacts in index order (λ = 0 for a lane
        // without that contact: x + 0·z = x), else lane by lane
        // (each column over the rows it holds: z is +0 outside them, where x + λ·(+0) = x,
        // as in a single run's update)
        if sorted {
            for (i, lam) in lambdas[..contacts].iter().enumerate() {
                let lam: [f64; K] = lam[..K].try_into().expect("lanes");
                let (za, zb) = held_in(b.z_rows[i], lo, hi);
                let x = &mut x[(za - lo) * k..(zb - lo) * k];
                for (row, &z) in x.chunks_exact_mut(stride).zip(&b.z[i * n + za..i * n + zb]) {
                    let x = lanes_of::<K>(row);
                    let mut out = *x;
                    for l in 0..K {
                        out[l] += lam[l] * z;
                    }
                    *x = out;
                }
            }
        } else {
            for (l, (contact, _)) in terms.iter().enumerate() {
                for &(lambda, i) in contact.iter() {
                    let (za, zb) = held_in(b.z_rows[i], lo, hi);
                    let x = &mut x[(za - lo) * k..(zb - lo) * k];
                    for (row, &z) in x.chunks_exact_mut(stride).zip(&b.z[i * n + za..i * n + zb]) {
                        row[l] += lambda * z;
                    }
                }
            }
        }
        // then the dropper columns, pass by pass, every lane at once
        for (s, lam) in passes.iter() {
            let lam: [f64; K] = lam[..K].try_into().expect("lanes");
            let z = &store[s * n + lo..s * n + hi];
            for (row, &z) in x.chunks_exact_mut(stride).zip(z) {
                let x = lanes_of::<K>(row);
                let mut out = *x;
                for l in 0..K {
                    out[l] += lam[l] * z;
                }
                *x = out;
            }
        }
        // the Newmark update of every lane
        for (((row, u), v), a) in x
            .chunks_exact_mut(stride)
            .zip(b.u[lo * k..hi * k].as_chunks_mut::<K>().0)
            .zip(b.v[lo * k..hi * k].as_chunks_mut::<K>().0)
            .zip(b.a[lo * k..hi * k].as_chunks_mut::<K>().0)
        {
            let row = *lanes_of::<K>(row);
            let (u0, v0, a0) = (*u, *v, *a);
            let (mut v2, mut a2) = ([0.0; K], [0.0; K]);
            for l in 0..K {
                (v2[l], a2[l]) = c.correct(row[l], u0[l], v0[l], a0[l]);
            }
            *u = row;
            *v = v2;
            *a = a2;
        }
        lo = hi;
    }
}

/// The lanes' dropper terms as passes `(column slot, λ of each lane)` that add λ_l·z to
/// every lane l at once: pass r of a lane is its r-th term, so each lane's terms keep the
/// order of its own active set (the order of a single run's update); the lanes whose r-th
/// term is another column, or that have none, get λ = 0 there (x + 0·z = x). Lanes that
/// slacken the same droppers in the same order (the usual case: the pantographs pass them in
/// turn) share every pass, so the columns cost one pass each instead of one per lane.
fn plan_dropper_passes(terms: &[Terms], passes: &mut Vec<(usize, [f64; MAX_LANES])>) {
    passes.clear();
    let rounds = terms.iter().map(|(_, d)| d.len()).max().unwrap_or(0);
    for r in 0..rounds {
        let first = passes.len();
        for (l, (_, dropper)) in terms.iter().enumerate() {
            let Some(&(lambda, slot)) = dropper.get(r) else {
                continue;
            };
            let at = match passes[first..].iter().position(|p| p.0 == slot) {
                Some(j) => first + j,
                None => {
                    passes.push((slot, [0.0; MAX_LANES]));
                    passes.len() - 1
                }
            };
            passes[at].1[l] = lambda;
        }
    }
}

/// One pass of the wire stresses for all lanes: `u`, `a` the row-major state, the heads
/// (shared by the lanes) and each lane's contact forces (`forces[l][i][s]`: lane l, head i,
/// the wire of slot s).
struct StressPass<'a> {
    cat: &'a Catenary,
    u: &'a [f64],
    a: &'a [f64],
    heads: &'a [(f64, bool)],
    forces: &'a [[[f64; MAX_WIRES_AT_HEAD]; MAX_PANTOGRAPHS]],
}

avx2_or_portable! {
    fn stresses_pass(k: usize, pass: &StressPass, lanes: &mut Stresses) => stresses_pass_portable
}

#[inline(always)]
fn stresses_pass_portable(k: usize, pass: &StressPass, lanes: &mut Stresses) {
    by_lanes!(k, stresses_pass_k(pass, lanes))
}

#[inline(always)]
fn stresses_pass_k<const K: usize>(pass: &StressPass, lanes: &mut Stresses) {
    let rows = pass.u.as_chunks::<K>().0;
    let acc = pass.a.as_chunks::<K>().0;
    let forces = pass.forces;
    lanes.update::<K>(pass.cat, rows, acc, pass.heads, |i| {
        std::array::from_fn(|s| std::array::from_fn(|l| forces[l][i][s]))
    })
}

/// K pantograph-only variants of one model, stepped together.
pub struct Batch<'m> {
    lanes: Vec<Lane<'m>>,
    /// Why each lane stopped (None: still running).
    failed: Vec<Option<String>>,
    stepper: Stepper,
    cache: ColumnCache,
    block: LaneBlock,
    /// The lanes' wire-stress extremes, updated for all lanes at once.
    stresses: Stresses,
    step: u64,
    steps: u64,
}

impl<'m> Batch<'m> {
    /// A batch on the model's catenary and factor, one lane per pantograph set (each made
    /// for a case [`lockstep_compatible`] with the model's, e.g. by
    /// [`Model::pantographs_of`]). 1 to [`MAX_LANES`] lanes.
    pub fn new(model: &'m Model, lanes: &'m [Vec<Pantograph>]) -> Result<Batch<'m>> {
        let k = lanes.len();
        if k == 0 || k > MAX_LANES {
            return Err(Error::Run(format!(
                "a lock-step batch has 1 to {MAX_LANES} lanes, not {k}"
            )));
        }
        let contacts = model.contact_points();
        if lanes.iter().any(|p| {
            p.len() != model.pantographs.len()
                || p.iter()
                    .zip(&model.pantographs)
                    .any(|(a, b)| a.offset_m != b.offset_m)
        }) {
            return Err(Error::Run(
                "the lanes of a lock-step batch have the model's pantograph count and offsets"
                    .into(),
            ));
        }
        let stepper = stepper_for(model, contacts)?;
        let n = stepper.n();
        let cache = ColumnCache::for_catenary(&model.catenary, n);
        let block = LaneBlock::new(&stepper, k, contacts);
        let mut ls = Vec::with_capacity(k);
        for p in lanes {
            let mut lane = Lane::new(model, p)?;
            // step 0: the initial state (u = 0)
            lane.record(0.0, |d| block.u[d * k]);
            ls.push(lane);
        }
        let each: Vec<_> = ls.iter().map(|l| &l.monitor_state().stresses).collect();
        let stresses = Stresses::interleave(&each);
        Ok(Batch {
            steps: ls[0].steps(),
            stresses,
            lanes: ls,
            failed: vec![None; k],
            stepper,
            cache,
            block,
            step: 0,
        })
    }

    pub fn lanes(&self) -> usize {
        self.lanes.len()
    }

    pub fn is_finished(&self) -> bool {
        self.step >= self.steps || self.failed.iter().all(Option::is_some)
    }

    /// Advances every running lane by one step; a lane that fails stops (see `failed`).
    pub fn step(&mut self) {
        self.step += 1;
        let t = self.lanes[0].time_of(self.step);
        for lane in self.lanes.iter_mut() {
            lane.positions(t);
        }
        predict(&mut self.stepper, &mut self.block, &self.lanes[0].loads);
        let b = &self.block;
        let mut solved = [Ok(()); MAX_LANES];
        for (l, lane) in self.lanes.iter_mut().enumerate() {
            if self.failed[l].is_some() {
                continue;
            }
            lane.step = self.step;
            let mut view = LaneView {
                b,
                lane: l,
                factor: &mut self.stepper.factor,
            };
            lane.predict_pantographs(|d| view.x_at(d));
            solved[l] = lane.solve_constraints(&mut view, &mut self.cache);
            lane.constraints.prepare_terms();
        }
        let mut terms: [Terms; MAX_LANES] = [(&[], &[]); MAX_LANES];
        for (l, lane) in self.lanes.iter().enumerate() {
            if self.failed[l].is_none() {
                terms[l] = lane.constraints.terms();
            }
        }
        let k = self.lanes.len();
        update(
            &self.stepper,
            &mut self.block,
            &terms[..k],
            self.cache.store(),
        );
        let u = &self.block.u;
        for (l, lane) in self.lanes.iter_mut().enumerate() {
            if self.failed[l].is_some() {
                continue;
            }
            lane.correct_chains();
            // lane l's new displacement: column l of the row-major state
            lane.monitor_except_stresses(t, |d| u[d * k + l]);
        }
        // the stresses of every lane (a lane stopped earlier gets them too, unread)
        let model = self.lanes[0].model;
        let heads = self.lanes[0].heads();
        let n_heads = model.pantographs.len();
        let mut forces = [[[0.0; MAX_WIRES_AT_HEAD]; MAX_PANTOGRAPHS]; MAX_LANES];
        for (f, lane) in forces.iter_mut().zip(&self.lanes) {
            for (i, x) in f.iter_mut().take(n_heads).enumerate() {
                *x = lane.contact_forces_by_wire_n(i);
            }
        }
        let pass = StressPass {
            cat: &model.catenary,
            u,
            a: &self.block.a,
            heads: &heads[..n_heads],
            forces: &forces[..k],
        };
        stresses_pass(k, &pass, &mut self.stresses);
        for (l, lane) in self.lanes.iter_mut().enumerate() {
            if self.failed[l].is_some() {
                continue;
            }
            if let StepStatus::Failed(why) = lane.status(t, solved[l]) {
                self.failed[l] = Some(why);
                self.stresses
                    .give_back(l, &mut lane.monitor_state_mut().stresses);
            }
        }
    }

    /// Each lane's result, in lane order; `stopped` (an interruption) applies to the lanes
    /// still running.
    pub fn into_results(self, stopped: Option<String>, wall_time_s: f64) -> Vec<RunResult> {
        let nnz = self.stepper.factor_nnz();
        let stresses = self.stresses;
        self.lanes
            .into_iter()
            .zip(self.failed)
            .enumerate()
            .map(|(l, (mut lane, failed))| {
                if failed.is_none() {
                    stresses.give_back(l, &mut lane.monitor_state_mut().stresses);
                }
                lane.close_events();
                let end = match (failed, &stopped) {
                    (Some(why), _) => RunEnd::Diverged(why),
                    (None, Some(why)) => RunEnd::Stopped(why.clone()),
                    (None, None) => RunEnd::Completed,
                };
                lane.into_result(end, wall_time_s, nnz)
            })
            .collect()
    }
}

/// Runs the lanes (pantograph sets of variants [`lockstep_compatible`] with the model's case)
/// in lock-step to the end; `stop` is polled every step (true: interrupted). Each result is
/// the one [`simulation::run`](super::simulation::run) gives for that lane's model; its wall
/// time is the batch's.
pub fn run_lockstep(
    model: &Model,
    lanes: &[Vec<Pantograph>],
    stop: &dyn Fn() -> bool,
) -> Result<Vec<RunResult>> {
    let _ftz = flush_denormals();
    let started = std::time::Instant::now();
    let mut batch = Batch::new(model, lanes)?;
    let mut stopped = None;
    while !batch.is_finished() {
        if stop() {
            let done = batch.step;
            stopped = Some(format!(
                "interrupted at t = {:.4} s (step {done} of {})",
                batch.lanes[0].time_of(done),
                batch.steps
            ));
            break;
        }
        batch.step();
    }
    Ok(batch.into_results(stopped, started.elapsed().as_secs_f64()))
}
