//! The time loop: pantographs moving at constant speed along the static catenary, coupled by
//! penalty contact; droppers that go slack; outputs per step.
//!
//! A [`Simulation`] is the working memory of one run, built once from a [`Model`] (every
//! buffer is allocated in [`Simulation::new`]); [`Simulation::step`] advances one time step in
//! named stages (see `newmark` for the scheme):
//! 1. **predict**: a solve on the fixed factor gives the catenary's free displacement x₀, and
//!    the influence column z_p = K_eff⁻¹N_p of every contact point (N_p: Hermite vector) is
//!    made of its element's nodal columns (`node_columns`);
//! 2. **pantograph predict**: each pantograph's own predictor y₀ and its compliance
//!    w = P_eff⁻¹e₁ (constant);
//! 3. **constraint solve**: the contact forces P_p ≥ 0 and slack-dropper corrections ≥ 0 solve a
//!    small linear complementarity problem by an active-set iteration (`contact`);
//! 4. **correct**: u₁ = x₀ + Σ λ_b z_b, y₁ = y₀ − P·w, Newmark update;
//! 5. **monitor**: histories, extremes (uplift, dropper forces, stresses), contact-loss events
//!    and the divergence check (`monitor`).
//!
//! [`run`] is the driver: it steps to the end and tells an [`Observer`] what happens.
//!
//! The constraint forces act at t_{n+1} (not α-weighted in HHT): the same force enters the
//! pantograph and the wire, so the momentum exchanged between them is exact.

use crate::case::{MAX_PANTOGRAPHS, MAX_STAGES};
use crate::catenary::{CW_W, MAX_WIRES_AT_HEAD, MW_W};
use crate::dynamics::contact::{
    ActiveSet, ColumnCache, ContactPoint, MAX_ITERATIONS, NotSettled, Predictor,
};
use crate::dynamics::loss::LossDetector;
pub use crate::dynamics::monitor::Extremes;
use crate::dynamics::monitor::{Monitor, RUNAWAY_M, dropper_force_n, runaway};
use crate::dynamics::newmark::{Coefficients, Load4, Stepper, flush_denormals};
use crate::dynamics::output::{ContactLossEvent, PantographState, Snapshot, StepFrame, WireShare};
use crate::pantograph::{ChainState, Pantograph};
use crate::{Error, Result};

mod model;
mod result;
pub use model::Model;
pub use result::{PantographHistory, RunEnd, RunResult};

/// Receives what the simulation produces while it runs. Every method has a no-op default.
pub trait Observer {
    fn step(&mut self, _frame: &StepFrame) {}
    /// Steps between wire snapshots, or None for no snapshots.
    fn snapshot_every(&self) -> Option<u64> {
        None
    }
    fn snapshot(&mut self, _snapshot: &Snapshot) {}
    fn contact_loss(&mut self, _event: &ContactLossEvent) {}
    /// Whether the run tracks the uplift envelope of both wires at every node
    /// (`Extremes::{contact_wire,messenger}_uplift_{max,min}_m`): one max/min pass over the
    /// state vector a step, 4–5 % of en50318's step (sampled, docs/performance.md).
    fn uplift_envelope(&self) -> bool {
        false
    }
    /// Whether the run evaluates the wire stresses at every node of both wires every step
    /// (the brute force the tracked sections are checked against; about 10 % of a step).
    fn stresses_at_every_node(&self) -> bool {
        false
    }
    /// Polled every step; true stops the run early (Ctrl-C).
    fn should_stop(&self) -> bool {
        false
    }
}

/// An observer that ignores everything.
pub struct NoObserver;
impl Observer for NoObserver {}

/// One pantograph in the run: its chain state, where it is, and its contact-loss detector.
struct PantographRun {
    /// Index into `Model::pantographs`.
    index: usize,
    chain: ChainState,
    /// Position of the contact point at t = 0 (m).
    x0_m: f64,
    loss: LossDetector,
    /// Position of the contact point at the current step (m).
    x_m: f64,
}

/// How a step ended.
#[derive(Clone, Debug, PartialEq)]
pub enum StepStatus {
    /// The step is done and the state is sound.
    Ok,
    /// The run diverged or the constraint solve did not settle; the message says where and
    /// what to try. The step's outputs were recorded, but the run cannot go on.
    Failed(String),
}

/// The working memory of one run, built once from a model; `step()` advances one time step.
pub struct Simulation<'m> {
    lane: Lane<'m>,
    stepper: Stepper,
    cache: ColumnCache,
}

/// Everything of a run but the catenary's state vectors and factor: the pantographs, the
/// constraint solve, the monitor and the histories. A single run has one, a lock-step batch
/// (`batch`) one per variant, all on one shared factor.
pub(crate) struct Lane<'m> {
    pub(crate) model: &'m Model,
    /// The pantographs of this lane (the model's, or a pantograph-only variant's).
    pantographs: &'m [Pantograph],
    pub(crate) coeffs: Coefficients,
    speed_mps: f64,
    line_length_m: f64,
    contact_stiffness_n_per_m: f64,
    pans: Vec<PantographRun>,
    /// Contact points, `wires_at_head` per pantograph (pantograph p's at `p·k .. (p+1)·k`),
    /// the wire in running under the head first.
    contacts: Vec<ContactPoint>,
    wires_at_head: usize,
    /// The stretch of each overlap (m), for the contact-loss events.
    overlaps_m: Vec<[f64; 2]>,
    pub(crate) loads: Vec<Load4>,
    pub(crate) constraints: ActiveSet,
    monitor: Monitor,
    hist: Vec<PantographHistory>,
    time_s: Vec<f64>,
    frame: StepFrame,
    snapshot: Snapshot,
    events: Vec<ContactLossEvent>,
    pub(crate) step: u64,
    steps: u64,
}

/// The catenary's effective matrix of a model, factorised, with room for `columns` load
/// columns per step.
pub(crate) fn stepper_for(model: &Model, columns: usize) -> Result<Stepper> {
    let cat = &model.catenary;
    let case = &model.case;
    Stepper::with_solver(
        &cat.mass,
        &cat.damping,
        cat.damping_beta_s,
        &cat.stiffness,
        Coefficients::from_case(&case.integration),
        columns,
        case.integration.linear_solver,
    )
    .map_err(|_| {
        Error::Run(
            "the catenary's effective matrix K_eff = a0*M + c_D*D + c_K*K is not positive definite: check the wire tensions, masses, damping and integration.dt_s".into(),
        )
    })
}

/// Refuses pantograph sets a run cannot carry (a model not made by `Model::build`).
fn check_pantographs(pantographs: &[Pantograph]) -> Result<()> {
    if pantographs.is_empty()
        || pantographs.len() > MAX_PANTOGRAPHS
        || pantographs
            .iter()
            .any(|p| p.stages() == 0 || p.stages() > MAX_STAGES)
    {
        return Err(Error::Run(format!(
            "a run carries 1 to {MAX_PANTOGRAPHS} pantographs of 1 to {MAX_STAGES} stages (build the model with Model::build)"
        )));
    }
    Ok(())
}

impl<'m> Lane<'m> {
    /// Every pantograph at rest on the static wire with its static force; all buffers.
    pub(crate) fn new(model: &'m Model, pantographs: &'m [Pantograph]) -> Result<Lane<'m>> {
        check_pantographs(pantographs)?;
        let case = &model.case;
        let cat = &model.catenary;
        let coeffs = Coefficients::from_case(&case.integration);
        let n_pan = pantographs.len();
        let kc = case.contact.stiffness_n_per_m;
        let [start, _end] = case.run_range_m();
        let line_length_m = case.line_length_m();
        let lead0 = start + case.max_offset_m();
        let wires_at_head = cat.wires_at_head();
        let mut pans = Vec::with_capacity(n_pan);
        let mut contacts = Vec::with_capacity(n_pan * wires_at_head);
        for (index, p) in pantographs.iter().enumerate() {
            let x0 = lead0 - p.offset_m;
            let lift = cat.static_contact_wire_at(x0) + p.static_contact_force_n / kc;
            let chain = ChainState::at_rest(p, &coeffs, lift)?;
            let x = x0.clamp(0.0, line_length_m);
            // the static force on the wire in running (in an overlap, the other wire's
            // share settles in the first steps)
            for (k, &w) in cat.contact_wires_at(x)[..wires_at_head].iter().enumerate() {
                let (dofs, vals) = cat.contact_interpolation_on(w, x);
                contacts.push(ContactPoint {
                    load: Load4 { dofs, vals },
                    on_line: k == 0 || w != usize::MAX,
                    head: index,
                    wire: w,
                    force_n: if k == 0 {
                        p.static_contact_force_n
                    } else {
                        0.0
                    },
                    gap_m: 0.0,
                    head_compliance_m_per_n: chain.head_compliance_m_per_n(),
                });
            }
            pans.push(PantographRun {
                index,
                chain,
                x0_m: x0,
                loss: LossDetector::new(index),
                x_m: x0,
            });
        }
        let steps = model.steps();
        let cap = steps as usize + 1;
        let hist = (0..n_pan)
            .map(|_| PantographHistory {
                x_m: Vec::with_capacity(cap),
                contact_force_n: Vec::with_capacity(cap),
                head_m: Vec::with_capacity(cap),
                last_stage_m: Vec::with_capacity(cap),
                wire_m: Vec::with_capacity(cap),
            })
            .collect();
        let nn = cat.n_nodes();
        let nd = cat.droppers.len();
        Ok(Lane {
            model,
            pantographs,
            coeffs,
            speed_mps: case.speed_mps(),
            line_length_m,
            contact_stiffness_n_per_m: kc,
            pans,
            contacts,
            wires_at_head,
            overlaps_m: case.overlap_ranges_m(),
            loads: Vec::with_capacity(n_pan * wires_at_head),
            constraints: ActiveSet::new(cat, n_pan * wires_at_head),
            monitor: Monitor::new(case, cat, n_pan),
            hist,
            time_s: Vec::with_capacity(cap),
            frame: StepFrame {
                step: 0,
                time_s: 0.0,
                pantograph_count: n_pan,
                ..Default::default()
            },
            snapshot: Snapshot {
                step: 0,
                time_s: 0.0,
                contact_wire_m: vec![0.0; nn],
                messenger_m: vec![0.0; nn],
                dropper_force_n: vec![0.0; nd],
                dropper_slack: vec![false; nd],
                section_wires_m: if cat.sections() > 1 {
                    // one value per node of each section wire (the order of
                    // `section_wire_shapes`: the stitch wires left out)
                    cat.wires
                        .iter()
                        .filter(|w| !matches!(w.role, crate::catenary::WireRole::Stitch { .. }))
                        .map(|w| vec![0.0; w.last_node - w.first_node + 1])
                        .collect()
                } else {
                    Vec::new()
                },
                // one value per node of each stitch wire (the order of `stitch_wire_shapes`)
                stitch_wires_m: cat
                    .wires
                    .iter()
                    .filter(|w| matches!(w.role, crate::catenary::WireRole::Stitch { .. }))
                    .map(|w| vec![0.0; w.last_node - w.first_node + 1])
                    .collect(),
            },
            events: Vec::new(),
            step: 0,
            steps,
        })
    }

    pub(crate) fn steps(&self) -> u64 {
        self.steps
    }

    pub(crate) fn time_of(&self, step: u64) -> f64 {
        step as f64 * self.coeffs.dt
    }

    /// Stage 1, the lane's part: contact points and their Hermite vectors at time t (`loads`).
    pub(crate) fn positions(&mut self, t: f64) {
        let cat = &self.model.catenary;
        self.loads.clear();
        let k = self.wires_at_head;
        for (p, cs) in self.pans.iter_mut().zip(self.contacts.chunks_exact_mut(k)) {
            p.x_m = p.x0_m + self.speed_mps * t;
            let on_line = p.x_m > 0.0 && p.x_m < self.line_length_m;
            let x = p.x_m.clamp(0.0, self.line_length_m);
            let wires = cat.contact_wires_at(x);
            for (c, &w) in cs.iter_mut().zip(&wires) {
                c.on_line = on_line && w != usize::MAX;
                c.wire = w;
                let (dofs, vals) = cat.contact_interpolation_on(w, x);
                c.load = Load4 { dofs, vals };
                self.loads.push(c.load);
            }
        }
    }

    /// Stage 2: each pantograph's predictor y₀ and the head–wire overlap it leaves, for the
    /// catenary predictor x₀ given by its entries.
    pub(crate) fn predict_pantographs(&mut self, x0: impl Fn(usize) -> f64) {
        let cat = &self.model.catenary;
        let k = self.wires_at_head;
        for (p, cs) in self.pans.iter_mut().zip(self.contacts.chunks_exact_mut(k)) {
            let pan = &self.pantographs[p.index];
            let head0 = p.chain.predict(pan, &self.coeffs);
            let x = p.x_m.clamp(0.0, self.line_length_m);
            for c in cs.iter_mut() {
                c.gap_m = if c.wire == usize::MAX {
                    0.0
                } else {
                    head0 - cat.static_contact_wire_on(c.wire, x) - c.load.dot_at(&x0)
                };
            }
        }
    }

    /// Stage 3: the constraint forces (contacts and slack droppers) by the active set.
    pub(crate) fn solve_constraints<P: Predictor>(
        &mut self,
        predictor: &mut P,
        cache: &mut ColumnCache,
    ) -> std::result::Result<(), NotSettled> {
        self.constraints.solve(
            self.step,
            &self.model.catenary,
            self.contact_stiffness_n_per_m,
            predictor,
            cache,
            &mut self.contacts,
        )
    }

    /// Stage 4, the pantographs' part: the contact forces applied to the chains.
    pub(crate) fn correct_chains(&mut self) {
        let k = self.wires_at_head;
        for (p, cs) in self.pans.iter_mut().zip(self.contacts.chunks_exact(k)) {
            p.chain.correct(head_force_n(cs), &self.coeffs);
        }
    }

    /// Stage 5 of a single run: histories and frame, extremes, wire stresses, contact-loss
    /// events, for the new catenary state `u` and its acceleration `a`.
    pub(crate) fn monitor(&mut self, t: f64, u: &[f64], a: &[f64]) {
        let cat = &self.model.catenary;
        let heads = self.heads();
        let mut forces = [[0.0; MAX_WIRES_AT_HEAD]; MAX_PANTOGRAPHS];
        for (i, f) in forces.iter_mut().enumerate().take(self.pans.len()) {
            *f = self.contact_forces_by_wire_n(i);
        }
        self.monitor
            .stresses(cat, u, a, &heads[..self.pans.len()], |i| forces[i]);
        self.monitor_except_stresses(t, |d| u[d]);
    }

    /// Each head's contact point (m) and whether it is over the line, this step.
    pub(crate) fn heads(&self) -> [(f64, bool); MAX_PANTOGRAPHS] {
        let mut out = [(0.0, false); MAX_PANTOGRAPHS];
        let k = self.wires_at_head;
        for (o, (p, cs)) in out
            .iter_mut()
            .zip(self.pans.iter().zip(self.contacts.chunks_exact(k)))
        {
            *o = (p.x_m, cs[0].on_line);
        }
        out
    }

    /// Head i's contact force of this step on each wire it can touch (N), by slot (the wire
    /// in running first, as [`Catenary::contact_wires_at`]; 0 on a slot with no wire).
    pub(crate) fn contact_forces_by_wire_n(&self, i: usize) -> [f64; MAX_WIRES_AT_HEAD] {
        let k = self.wires_at_head;
        let mut out = [0.0; MAX_WIRES_AT_HEAD];
        for (o, c) in out.iter_mut().zip(&self.contacts[i * k..(i + 1) * k]) {
            *o = c.force_n;
        }
        out
    }

    /// Head i's contact force of this step (N): the sum over the wires it touches.
    pub(crate) fn contact_force_n(&self, i: usize) -> f64 {
        let k = self.wires_at_head;
        head_force_n(&self.contacts[i * k..(i + 1) * k])
    }

    /// The monitor stage without the wire stresses (a lock-step batch updates those for all
    /// its lanes at once: `Stresses::update` over the lanes).
    pub(crate) fn monitor_except_stresses(&mut self, t: f64, u: impl Fn(usize) -> f64 + Copy) {
        self.record(t, u);
        let cat = &self.model.catenary;
        self.monitor.catenary(
            cat,
            u,
            self.constraints.dropper_lambda(),
            self.pans.iter().map(|p| p.x_m),
        );
        let k = self.wires_at_head;
        for (p, cs) in self.pans.iter_mut().zip(self.contacts.chunks_exact(k)) {
            // a loss is when no wire touches the head
            if let Some(ev) = p.loss.push(t, p.x_m, head_force_n(cs)) {
                self.events.push(in_overlap(ev, &self.overlaps_m));
            }
        }
    }

    pub(crate) fn monitor_state(&self) -> &Monitor {
        &self.monitor
    }

    pub(crate) fn monitor_state_mut(&mut self) -> &mut Monitor {
        &mut self.monitor
    }

    /// How the step at time t ended, after the monitor stage.
    pub(crate) fn status(&self, t: f64, solved: std::result::Result<(), NotSettled>) -> StepStatus {
        if let Some((i, x)) = self.diverged() {
            return StepStatus::Failed(format!(
                "the run diverged at t = {t:.4} s, x = {x:.2} m (pantograph {}: {}): the head or the wire left the range of ±{RUNAWAY_M} m or became NaN; try a smaller integration.dt_s or more damping",
                i + 1,
                self.pantographs[self.pans[i].index].name
            ));
        }
        if let Err(e) = solved {
            return StepStatus::Failed(format!(
                "the contact and slack-dropper solve did not settle in {MAX_ITERATIONS} active-set iterations at t = {t:.4} s, x = {:.2} m ({} constraints active); the result would not be a valid tension-only state: try a smaller integration.dt_s",
                self.pans[0].x_m, e.active
            ));
        }
        StepStatus::Ok
    }

    /// The pantograph that ran away, if any, and where.
    fn diverged(&self) -> Option<(usize, f64)> {
        let mut bad = None;
        for (i, p) in self.pans.iter().enumerate() {
            let wire = self.hist[i].wire_m.last().copied().unwrap_or(f64::NAN);
            if runaway(self.contact_force_n(i), wire, p.chain.y.as_slice()) {
                bad = Some((i, p.x_m));
            }
        }
        bad
    }

    /// Appends the state of this step to the histories and fills the frame.
    pub(crate) fn record(&mut self, t: f64, u: impl Fn(usize) -> f64 + Copy) {
        let cat = &self.model.catenary;
        self.time_s.push(t);
        self.frame.step = self.step;
        self.frame.time_s = t;
        let k = self.wires_at_head;
        for (i, (p, cs)) in self
            .pans
            .iter()
            .zip(self.contacts.chunks_exact(k))
            .enumerate()
        {
            // the wire in running under the head (the first contact point's)
            let c = &cs[0];
            let force_n = head_force_n(cs);
            let x = p.x_m;
            let wire = c.load.dot_at(u);
            let static_wire = cat.static_contact_wire_on(c.wire, x.clamp(0.0, self.line_length_m));
            let y = &p.chain.y;
            let n = p.chain.stages();
            let h = &mut self.hist[i];
            h.x_m.push(x);
            h.contact_force_n.push(force_n);
            h.head_m.push(y[0]);
            h.last_stage_m.push(y[n - 1]);
            h.wire_m.push(static_wire + wire);
            let mut st = PantographState {
                x_m: x,
                contact_force_n: force_n,
                wire_displacement_m: wire,
                static_contact_wire_m: static_wire,
                ..Default::default()
            };
            for (share, c) in st.wire_shares.iter_mut().zip(cs) {
                if c.wire != usize::MAX {
                    *share = WireShare {
                        section: cat.wires[c.wire].section as u16,
                        force_n: c.force_n,
                    };
                }
            }
            for s in 0..n.min(MAX_STAGES) {
                st.stage_displacement_m[s] = y[s];
            }
            let si = cat.nearest_support(x);
            st.nearest_support = si;
            st.nearest_support_uplift_m = cat.supports[si].cw_dof.map_or(0.0, u);
            self.frame.pantographs[i] = st;
        }
    }

    /// The deformed shape of the line and the dropper forces for the state `u`.
    fn snapshot(&mut self, u: &[f64]) -> &Snapshot {
        let cat = &self.model.catenary;
        let lambda = self.constraints.dropper_lambda();
        let t = self.time_of(self.step);
        let snap = &mut self.snapshot;
        snap.step = self.step;
        snap.time_s = t;
        for i in 0..cat.n_nodes() {
            snap.contact_wire_m[i] = cat.value(u, i, CW_W);
            snap.messenger_m[i] = cat.value(u, i, MW_W);
        }
        for (j, d) in cat.droppers.iter().enumerate() {
            snap.dropper_force_n[j] = dropper_force_n(d, u, lambda[j]);
            snap.dropper_slack[j] = lambda[j] > 0.0;
        }
        // the sections' wires, in the order of `section_wire_shapes` (wire by wire, the
        // stitch wires left out)
        let section_wires = cat
            .wires
            .iter()
            .filter(|w| !matches!(w.role, crate::catenary::WireRole::Stitch { .. }));
        for (out, w) in snap.section_wires_m.iter_mut().zip(section_wires) {
            for (v, node) in out.iter_mut().zip(w.first_node..=w.last_node) {
                *v = w.dof(node, 0).map_or(0.0, |d| u[d]);
            }
        }
        // the stitch wires, in the order of `stitch_wire_shapes`; their ends read the
        // messenger's w (the DOF they share)
        let stitch_wires = cat
            .wires
            .iter()
            .filter(|w| matches!(w.role, crate::catenary::WireRole::Stitch { .. }));
        for (out, w) in snap.stitch_wires_m.iter_mut().zip(stitch_wires) {
            for (v, node) in out.iter_mut().zip(w.first_node..=w.last_node) {
                *v = w.dof(node, 0).map_or(0.0, |d| u[d]);
            }
        }
        &self.snapshot
    }

    /// Closes the contact-loss intervals still open; returns how many events that added.
    pub(crate) fn close_events(&mut self) -> usize {
        let before = self.events.len();
        for p in self.pans.iter_mut() {
            if let Some(ev) = p.loss.finish() {
                self.events.push(in_overlap(ev, &self.overlaps_m));
            }
        }
        self.events.len() - before
    }

    /// The histories and extremes of the run so far.
    pub(crate) fn into_result(self, end: RunEnd, wall_time_s: f64, factor_nnz: usize) -> RunResult {
        RunResult {
            time_s: self.time_s,
            pantographs: self.hist,
            extremes: self.monitor.finish(&self.model.catenary),
            events: self.events,
            end,
            steps_planned: self.steps,
            steps_done: self.step,
            wall_time_s,
            factor_nnz,
        }
    }
}

impl<'m> Simulation<'m> {
    /// Factorises the catenary's effective matrix, puts every pantograph at rest on the static
    /// wire with its static force, and allocates every buffer of the run.
    pub fn new(model: &'m Model) -> Result<Simulation<'m>> {
        check_pantographs(&model.pantographs)?;
        let stepper = stepper_for(model, model.contact_points())?;
        let cache = ColumnCache::for_catenary(&model.catenary, stepper.n());
        let mut lane = Lane::new(model, &model.pantographs)?;
        // step 0: the initial state
        let u = &stepper.u;
        lane.record(0.0, |d| u[d]);
        Ok(Simulation {
            lane,
            stepper,
            cache,
        })
    }

    /// Steps planned for the run.
    pub fn steps(&self) -> u64 {
        self.lane.steps
    }

    /// The last step done (0 = the initial state).
    pub fn current_step(&self) -> u64 {
        self.lane.step
    }

    /// Whether every planned step is done.
    pub fn is_finished(&self) -> bool {
        self.lane.step >= self.lane.steps
    }

    /// Simulated time of step `step` (s).
    pub fn time_of(&self, step: u64) -> f64 {
        self.lane.time_of(step)
    }

    /// The frame of the last step.
    pub fn frame(&self) -> &StepFrame {
        &self.lane.frame
    }

    /// Every contact-loss event closed so far.
    pub fn events(&self) -> &[ContactLossEvent] {
        &self.lane.events
    }

    /// Advances one time step through the stages of the module doc. Subnormal numbers are
    /// flushed to zero during the step (the far field of the implicit solution decays into
    /// them, 2–4× slower on x86-64; see [`flush_denormals`]), and the thread's
    /// previous mode is restored when it returns: a step called by hand is as fast as in
    /// [`run`].
    pub fn step(&mut self) -> StepStatus {
        let _ftz = flush_denormals();
        let lane = &mut self.lane;
        lane.step += 1;
        let t = lane.time_of(lane.step);
        // 1. predict
        lane.positions(t);
        self.stepper.predict(&lane.loads);
        // 2. pantograph predict
        let stepper = &self.stepper;
        lane.predict_pantographs(|d| stepper.x0_at(d));
        // 3. constraint solve
        let solved = lane.solve_constraints(&mut self.stepper, &mut self.cache);
        // 4. correct
        lane.constraints.apply(&mut self.stepper, &self.cache);
        lane.correct_chains();
        // 5. monitor
        lane.monitor(t, &self.stepper.u, &self.stepper.a);
        lane.status(t, solved)
    }

    /// The catenary's displacement from its static state at the last step, by free DOF (m
    /// for a w, rad for a θ; `MeshWire::dof` maps a wire's node to it).
    pub fn displacement_m(&self) -> &[f64] {
        &self.stepper.u
    }

    /// The deformed shape of the line and the dropper forces at the last step.
    pub fn snapshot(&mut self) -> &Snapshot {
        self.lane.snapshot(&self.stepper.u)
    }

    /// Closes the contact-loss intervals still open; returns how many events that added.
    pub fn close_events(&mut self) -> usize {
        self.lane.close_events()
    }

    /// The histories and extremes of the run so far; `end` says how it ended
    /// ([`RunEnd::Completed`] for a run stepped to its end).
    pub fn into_result(self, end: RunEnd, wall_time_s: f64) -> RunResult {
        let nnz = self.stepper.factor_nnz();
        self.lane.into_result(end, wall_time_s, nnz)
    }
}

/// A head's contact force: the sum of its contact points' (one per wire it touches).
#[inline]
fn head_force_n(contacts: &[ContactPoint]) -> f64 {
    match contacts {
        [c] => c.force_n,
        _ => contacts.iter().map(|c| c.force_n).sum(),
    }
}

/// The event, with the overlap it began in (if any).
fn in_overlap(mut ev: ContactLossEvent, overlaps_m: &[[f64; 2]]) -> ContactLossEvent {
    ev.overlap = crate::case::overlap_index(overlaps_m, ev.start_m);
    ev
}

/// Runs the case. `observer` sees frames, snapshots and contact-loss events as they happen.
/// A run that cannot start (a matrix that cannot be factorised) returns at once, ended as
/// [`RunEnd::Diverged`] with the reason; [`try_run`] returns it as an error.
pub fn run(model: &Model, observer: &mut dyn Observer) -> RunResult {
    match try_run(model, observer) {
        Ok(r) => r,
        Err(e) => failed_start(model, &e),
    }
}

/// The result [`run`] gives for a run that cannot start.
pub fn failed_start(model: &Model, e: &Error) -> RunResult {
    RunResult {
        time_s: Vec::new(),
        pantographs: vec![PantographHistory::default(); model.pantographs.len()],
        extremes: Extremes::default(),
        events: Vec::new(),
        end: RunEnd::Diverged(e.to_string()),
        steps_planned: model.steps(),
        steps_done: 0,
        wall_time_s: 0.0,
        factor_nnz: 0,
    }
}

/// As [`run`], with a run that cannot start returned as an error. A run that diverges or is
/// interrupted still returns Ok: its result says so and holds what was computed.
pub fn try_run(model: &Model, observer: &mut dyn Observer) -> Result<RunResult> {
    let _ftz = flush_denormals();
    let started = std::time::Instant::now();
    let mut sim = Simulation::new(model)?;
    if observer.uplift_envelope() {
        sim.lane.monitor.track_uplift_envelope(&model.catenary);
    }
    if observer.stresses_at_every_node() {
        sim.lane.monitor.stresses_at_every_node();
    }
    let steps = sim.steps();
    observer.step(sim.frame());
    let snap_every = observer.snapshot_every();
    if let Some(k) = snap_every {
        let snap = sim.snapshot();
        if k > 0 {
            observer.snapshot(snap);
        }
    }
    let mut end = RunEnd::Completed;
    while !sim.is_finished() {
        if observer.should_stop() {
            let done = sim.current_step();
            end = RunEnd::Stopped(format!(
                "interrupted at t = {:.4} s (step {done} of {steps})",
                sim.time_of(done)
            ));
            break;
        }
        let events_before = sim.events().len();
        let status = sim.step();
        observer.step(sim.frame());
        for ev in &sim.events()[events_before..] {
            observer.contact_loss(ev);
        }
        if let Some(k) = snap_every
            && k > 0
            && sim.current_step() % k == 0
        {
            observer.snapshot(sim.snapshot());
        }
        if let StepStatus::Failed(why) = status {
            end = RunEnd::Diverged(why);
            break;
        }
    }
    let added = sim.close_events();
    let n = sim.events().len();
    for ev in &sim.events()[n - added..] {
        observer.contact_loss(ev);
    }
    Ok(sim.into_result(end, started.elapsed().as_secs_f64()))
}

#[cfg(test)]
mod tests;
