//! The time loop: pantographs moving at constant speed along the static catenary, coupled by
//! penalty contact; droppers that go slack; outputs per step.
//!
//! Each step (see `integrator` for the scheme):
//! 1. one multi-column solve on the fixed factor gives the catenary's free displacement x₀ and
//!    the influence column z_p = K_eff⁻¹N_p of every contact point (N_p: Hermite vector);
//! 2. each pantograph's own predictor y₀ and its compliance w = P_eff⁻¹e₁ (constant);
//! 3. the constraint forces λ (contact forces P_p ≥ 0 and slack-dropper corrections ≥ 0) solve
//!    a small linear complementarity problem by an active-set iteration: for the active set,
//!    `P/k_c + w₁P + Σ Nᵀz_b λ_b = gap` (contact) and `λ/k_d − Σ sᵀz_b λ_b = sᵀx₀ − F₀/k_d`
//!    (a dropper whose linear force F₀ + k_d(w_m − w_c) would be compressive);
//! 4. u₁ = x₀ + Σ λ_b z_b, y₁ = y₀ − P·w, Newmark update.
//!
//! Dropper columns K_eff⁻¹(e_c − e_m) are computed the first time a dropper goes slack and kept
//! in a fixed set of slots allocated before the loop (`ColumnCache`), so nothing allocates per
//! step and memory does not grow with the number of droppers.
//!
//! The constraint forces act at t_{n+1} (not α-weighted in HHT): the same force enters the
//! pantograph and the wire, so the momentum exchanged between them is exact.

use crate::case::Case;
use crate::catenary::{CW_W, Catenary, MW_W};
use crate::fem;
use crate::frames::{
    ContactLossEvent, LineGeometry, MAX_PANTOGRAPHS, MAX_STAGES, PantographState, Snapshot,
    StepFrame,
};
use crate::integrator::{Coefficients, Load4, Stepper, flush_denormals};
use crate::metrics::LossDetector;
use crate::pantograph::Pantograph;
use nalgebra::{DMatrix, DVector};

/// Largest number of simultaneously active constraints (contacts + slack droppers).
const MAX_ACTIVE: usize = 48;
/// A wire or pantograph displacement beyond this is taken as divergence (m).
const RUNAWAY_M: f64 = 3.0;

/// The model of one case: catenary (with its static state) and pantographs.
pub struct Model {
    pub case: Case,
    pub catenary: Catenary,
    pub pantographs: Vec<Pantograph>,
}

impl Model {
    pub fn build(case: &Case) -> crate::Result<Model> {
        let catenary = Catenary::build(case)?;
        let pantographs = case
            .pantographs
            .iter()
            .map(|p| Pantograph::new(case, p))
            .collect();
        Ok(Model {
            case: case.clone(),
            catenary,
            pantographs,
        })
    }

    /// Catenary DOFs plus pantograph DOFs.
    pub fn dofs(&self) -> usize {
        self.catenary.n_free + self.pantographs.iter().map(|p| p.stages()).sum::<usize>()
    }

    /// Elements: beams of both wires, droppers, support springs (messenger and steady arm).
    pub fn element_count(&self) -> usize {
        let beams = 2 * (self.catenary.n_nodes() - 1);
        let interior_supports = self.catenary.supports.len().saturating_sub(2);
        beams + self.catenary.droppers.len() + 2 * interior_supports
    }

    /// Number of steps of the run.
    pub fn steps(&self) -> u64 {
        let [start, end] = self.case.run_range_m();
        let lead0 = start + self.case.max_offset_m();
        let dx = self.case.speed_mps() * self.case.integration.dt_s;
        ((end - lead0) / dx - 1e-9).ceil().max(1.0) as u64
    }

    /// Static geometry for display.
    pub fn geometry(&self) -> LineGeometry {
        let c = &self.catenary;
        let (cw, mw) = c.static_heights();
        LineGeometry {
            node_x_m: c.node_x_m.clone(),
            contact_wire_z_m: cw,
            messenger_z_m: mw,
            support_x_m: c.supports.iter().map(|s| s.x_m).collect(),
            dropper_node: c.droppers.iter().map(|d| d.node).collect(),
            dropper_static_force_n: c.droppers.iter().map(|d| d.static_force_n).collect(),
            analysis_window_m: self.case.analysis_window_m(),
            pantograph_stages: self.pantographs.iter().map(|p| p.stages()).collect(),
            pantograph_stage_names: self
                .pantographs
                .iter()
                .map(|p| p.stage_names.clone())
                .collect(),
        }
    }
}

/// Receives what the simulation produces while it runs. Every method has a no-op default.
pub trait Observer {
    fn step(&mut self, _frame: &StepFrame) {}
    /// Steps between wire snapshots, or None for no snapshots.
    fn snapshot_every(&self) -> Option<u64> {
        None
    }
    fn snapshot(&mut self, _snapshot: &Snapshot) {}
    fn contact_loss(&mut self, _event: &ContactLossEvent) {}
    /// Polled every step; true stops the run early (Ctrl-C).
    fn should_stop(&self) -> bool {
        false
    }
}

/// An observer that ignores everything.
pub struct NoObserver;
impl Observer for NoObserver {}

/// Per-pantograph time series, one entry per step (step 0 = initial state).
#[derive(Clone, Debug, Default)]
pub struct PantographHistory {
    pub x_m: Vec<f64>,
    pub contact_force_n: Vec<f64>,
    /// Head displacement from the reference height (the contact wire at the supports) (m).
    pub head_m: Vec<f64>,
    /// Displacement of the last stage (m), for the force balance.
    pub last_stage_m: Vec<f64>,
    /// Contact-wire displacement under the head, from its static shape (m).
    pub wire_m: Vec<f64>,
}

/// Extremes tracked over the run.
#[derive(Clone, Debug, Default)]
pub struct Extremes {
    /// Largest contact-wire uplift at every support (m).
    pub support_uplift_max_m: Vec<f64>,
    /// Largest and smallest force in every dropper (N).
    pub dropper_force_max_n: Vec<f64>,
    pub dropper_force_min_n: Vec<f64>,
    /// Steps during which each dropper was slack.
    pub dropper_slack_steps: Vec<u64>,
    /// Largest stress (axial + bending, extreme fibre) per span: contact wire, messenger (Pa).
    pub contact_wire_stress_max_pa: Vec<f64>,
    pub messenger_stress_max_pa: Vec<f64>,
    /// The same from the static state alone (Pa).
    pub contact_wire_stress_static_pa: Vec<f64>,
    pub messenger_stress_static_pa: Vec<f64>,
}

/// What a run returns.
#[derive(Clone, Debug)]
pub struct RunResult {
    pub time_s: Vec<f64>,
    pub pantographs: Vec<PantographHistory>,
    pub extremes: Extremes,
    pub events: Vec<ContactLossEvent>,
    /// Some(reason) if the run stopped before its end (divergence, interruption).
    pub stopped_early: Option<String>,
    pub diverged: bool,
    pub steps_planned: u64,
    pub steps_done: u64,
    pub wall_time_s: f64,
    pub factor_nnz: usize,
}

impl RunResult {
    pub fn simulated_time_s(&self) -> f64 {
        self.time_s.last().copied().unwrap_or(0.0)
    }
}

struct PantographRun {
    pan: Pantograph,
    x0_m: f64,
    n: usize,
    p_eff_inv: DMatrix<f64>,
    /// P_eff⁻¹ e₁.
    w: DVector<f64>,
    y: DVector<f64>,
    yd: DVector<f64>,
    ydd: DVector<f64>,
    y0: DVector<f64>,
    rhs: DVector<f64>,
    tmp: DVector<f64>,
    force_n: f64,
    on_line: bool,
    load: Load4,
    gap_m: f64,
    loss: LossDetector,
    /// Position of the contact point at the current step (m).
    x_m: f64,
}

/// One constraint in the active-set solve.
#[derive(Clone, Copy, Debug, Default)]
struct Constraint {
    /// Pantograph index, or dropper index + MAX_PANTOGRAPHS.
    id: usize,
    lambda: f64,
    /// Cache slot of a dropper's column.
    slot: usize,
}

/// Runs the case. `observer` sees frames, snapshots and contact-loss events as they happen.
pub fn run(model: &Model, observer: &mut dyn Observer) -> RunResult {
    flush_denormals();
    let started = std::time::Instant::now();
    let case = &model.case;
    let cat = &model.catenary;
    let coeffs = Coefficients::from_case(&case.integration);
    let dt = coeffs.dt;
    let speed = case.speed_mps();
    let n_pan = model.pantographs.len();
    let kc = case.contact.stiffness_n_per_m;
    let mut stepper = Stepper::with_solver(
        &cat.mass,
        &cat.damping,
        cat.damping_beta_s,
        &cat.stiffness,
        coeffs,
        n_pan,
        case.integration.linear_solver,
    )
    .expect("K_eff of a tensioned, supported catenary is positive definite");
    let n = stepper.n();

    // Pantographs: effective matrices, initial state resting on the static wire with P₀.
    let [start, _end] = case.run_range_m();
    let line_len = case.line_length_m();
    let lead0 = start + case.max_offset_m();
    let mut pans: Vec<PantographRun> = model
        .pantographs
        .iter()
        .enumerate()
        .map(|(index, p)| {
            let m = p.stages();
            let c = &coeffs;
            let p_eff = &p.mass * c.a0
                + &p.damping * ((1.0 + c.alpha) * c.a1)
                + &p.stiffness * (1.0 + c.alpha);
            let p_eff_inv = p_eff
                .try_inverse()
                .expect("the pantograph's effective matrix is positive definite");
            let w = p_eff_inv.column(0).into_owned();
            let x0 = lead0 - p.offset_m;
            let lift = cat.static_contact_wire_at(x0) + p.static_contact_force_n / kc;
            let y = DVector::from_element(m, lift);
            // consistent initial acceleration: the contact carries P₀, so only K·y remains
            let ydd = -(&p.stiffness * &y).component_div(&p.mass.diagonal());
            PantographRun {
                pan: p.clone(),
                x0_m: x0,
                n: m,
                p_eff_inv,
                w,
                y,
                yd: DVector::zeros(m),
                ydd,
                y0: DVector::zeros(m),
                rhs: DVector::zeros(m),
                tmp: DVector::zeros(m),
                force_n: p.static_contact_force_n,
                on_line: true,
                load: {
                    let (dofs, vals) = cat.contact_interpolation(x0.clamp(0.0, line_len));
                    Load4 { dofs, vals }
                },
                gap_m: 0.0,
                loss: LossDetector::new(index),
                x_m: x0,
            }
        })
        .collect();

    let steps = model.steps();
    let cap = steps as usize + 1;
    let mut hist: Vec<PantographHistory> = (0..n_pan)
        .map(|_| PantographHistory {
            x_m: Vec::with_capacity(cap),
            contact_force_n: Vec::with_capacity(cap),
            head_m: Vec::with_capacity(cap),
            last_stage_m: Vec::with_capacity(cap),
            wire_m: Vec::with_capacity(cap),
        })
        .collect();
    let mut time_s = Vec::with_capacity(cap);

    // Droppers: cached influence columns, allocated once.
    let nd = cat.droppers.len();
    let dropper_loads: Vec<Load4> = cat
        .droppers
        .iter()
        .map(|d| Load4 {
            dofs: [d.cw_dof, d.mw_dof, 0, 0],
            vals: [1.0, -1.0, 0.0, 0.0],
        })
        .collect();
    let mut dropper_cols = ColumnCache::new(n, nd, nd.min(2 * MAX_ACTIVE));
    let mut dropper_lambda_prev = vec![0.0; nd];

    // Extremes.
    let n_sup = cat.supports.len();
    let spans = case.line.spans;
    let per_span = case.elements_per_span();
    let mut ex = Extremes {
        support_uplift_max_m: vec![0.0; n_sup],
        dropper_force_max_n: cat.droppers.iter().map(|d| d.static_force_n).collect(),
        dropper_force_min_n: cat.droppers.iter().map(|d| d.static_force_n).collect(),
        dropper_slack_steps: vec![0; nd],
        contact_wire_stress_max_pa: vec![0.0; spans],
        messenger_stress_max_pa: vec![0.0; spans],
        contact_wire_stress_static_pa: vec![0.0; spans],
        messenger_stress_static_pa: vec![0.0; spans],
    };
    let zero = vec![0.0; n];
    track_stress(
        cat,
        &cat.static_u,
        &zero,
        0,
        per_span * spans,
        per_span,
        &mut ex,
        true,
    );
    ex.contact_wire_stress_max_pa
        .copy_from_slice(&ex.contact_wire_stress_static_pa);
    ex.messenger_stress_max_pa
        .copy_from_slice(&ex.messenger_stress_static_pa);
    let stress_reach = per_span; // elements either side of a head checked every step

    // Snapshot buffer (reused).
    let snap_every = observer.snapshot_every();
    let nn = cat.n_nodes();
    let mut snap = Snapshot {
        step: 0,
        time_s: 0.0,
        contact_wire_m: vec![0.0; nn],
        messenger_m: vec![0.0; nn],
        dropper_force_n: vec![0.0; nd],
        dropper_slack: vec![false; nd],
    };

    let mut loads = [Load4::default(); MAX_PANTOGRAPHS];
    let mut active: [Constraint; MAX_ACTIVE] = [Constraint::default(); MAX_ACTIVE];
    let mut g = [[0.0f64; MAX_ACTIVE]; MAX_ACTIVE];
    let mut rhs = [0.0f64; MAX_ACTIVE];
    let mut events = Vec::new();
    let mut stopped_early = None;
    let mut diverged = false;

    // step 0: the initial state
    let mut frame = StepFrame {
        step: 0,
        time_s: 0.0,
        pantograph_count: n_pan,
        ..Default::default()
    };
    record_step(
        cat,
        &stepper.u,
        &mut pans,
        &mut hist,
        &mut frame,
        &mut time_s,
        0.0,
    );
    observer.step(&frame);
    if let Some(k) = snap_every {
        fill_snapshot(cat, &stepper.u, &dropper_lambda_prev, &mut snap, 0, 0.0);
        if k > 0 {
            observer.snapshot(&snap);
        }
    }

    let mut steps_done = 0;
    for step in 1..=steps {
        if observer.should_stop() {
            stopped_early = Some(format!(
                "interrupted at t = {:.4} s (step {} of {steps})",
                (step - 1) as f64 * dt,
                step - 1
            ));
            break;
        }
        let t = step as f64 * dt;
        // 1. contact vectors and the catenary predictor
        let mut n_loads = 0;
        for p in pans.iter_mut() {
            p.x_m = p.x0_m + speed * t;
            p.on_line = p.x_m > 0.0 && p.x_m < line_len;
            let (dofs, nv) = cat.contact_interpolation(p.x_m.clamp(0.0, line_len));
            p.load = Load4 { dofs, vals: nv };
            loads[n_loads] = p.load;
            n_loads += 1;
        }
        stepper.predict(&loads[..n_loads]);
        // 2. pantograph predictors: y₀ = P_eff⁻¹(M p + C q + α K y + P₀ e₁)
        for p in pans.iter_mut() {
            let c = &coeffs;
            for i in 0..p.n {
                let (pp, qp, _) = c.predictor(0.0, p.y[i], p.yd[i], p.ydd[i]);
                p.rhs[i] = p.pan.mass[(i, i)] * pp;
                p.tmp[i] = qp;
            }
            p.rhs.gemv(1.0, &p.pan.damping, &p.tmp, 1.0);
            p.rhs.gemv(c.alpha, &p.pan.stiffness, &p.y, 1.0);
            p.rhs[0] += p.pan.static_contact_force_n;
            p.y0.gemv(1.0, &p.p_eff_inv, &p.rhs, 0.0);
            p.gap_m = p.y0[0]
                - cat.static_contact_wire_at(p.x_m.clamp(0.0, line_len))
                - p.load.dot(stepper.x());
        }
        // 3. active set: start from the previous step's
        let mut m = 0;
        for (i, p) in pans.iter().enumerate() {
            if p.on_line && (p.force_n > 0.0 || p.gap_m > 0.0) {
                active[m] = Constraint {
                    id: i,
                    lambda: 0.0,
                    slot: 0,
                };
                m += 1;
            }
        }
        for (j, &prev) in dropper_lambda_prev.iter().enumerate() {
            if prev > 0.0 && m < MAX_ACTIVE {
                active[m] = Constraint {
                    id: MAX_PANTOGRAPHS + j,
                    lambda: 0.0,
                    slot: 0,
                };
                m += 1;
            }
        }
        let mut iterations = 0;
        loop {
            iterations += 1;
            // columns for the dropper constraints (computed the first time, kept in the cache)
            for a in active.iter_mut().take(m) {
                if a.id >= MAX_PANTOGRAPHS {
                    let j = a.id - MAX_PANTOGRAPHS;
                    a.slot = dropper_cols.ensure(j, step, &mut stepper, &dropper_loads[j]);
                }
            }
            // assemble and solve the m×m system
            for r in 0..m {
                let (s_r, is_contact_r) = constraint_vector(&active[r], &pans, &dropper_loads);
                for c in 0..m {
                    let z = column(&active[c], &stepper, &dropper_cols);
                    let sz = s_r.dot(z);
                    g[r][c] = if is_contact_r { sz } else { -sz };
                }
                if is_contact_r {
                    let p = &pans[active[r].id];
                    g[r][r] += 1.0 / kc + p.w[0];
                    rhs[r] = p.gap_m;
                } else {
                    let j = active[r].id - MAX_PANTOGRAPHS;
                    let d = &cat.droppers[j];
                    g[r][r] += 1.0 / d.stiffness_n_per_m;
                    rhs[r] = s_r.dot(stepper.x()) - d.static_force_n / d.stiffness_n_per_m;
                }
            }
            solve_dense(&mut g, &mut rhs, m);
            for r in 0..m {
                active[r].lambda = rhs[r];
            }
            // check: drop non-positive multipliers; add violated inactive constraints
            let mut changed = false;
            let mut k = 0;
            for r in 0..m {
                if active[r].lambda > 0.0 {
                    active[k] = active[r];
                    k += 1;
                } else {
                    changed = true;
                }
            }
            m = k;
            let value_at = |dof: usize, active: &[Constraint], stepper: &Stepper| -> f64 {
                let mut v = stepper.x()[dof];
                for a in active {
                    v += a.lambda * column(a, stepper, &dropper_cols)[dof];
                }
                v
            };
            for (i, p) in pans.iter().enumerate() {
                if !p.on_line || active[..m].iter().any(|a| a.id == i) {
                    continue;
                }
                // gap at the trial state
                let mut gap = p.gap_m;
                for a in &active[..m] {
                    let z = column(a, &stepper, &dropper_cols);
                    gap -= a.lambda * p.load.dot(z);
                }
                if gap > 0.0 && m < MAX_ACTIVE {
                    active[m] = Constraint {
                        id: i,
                        lambda: 0.0,
                        slot: 0,
                    };
                    m += 1;
                    changed = true;
                }
            }
            for (j, d) in cat.droppers.iter().enumerate() {
                let id = MAX_PANTOGRAPHS + j;
                if active[..m].iter().any(|a| a.id == id) {
                    continue;
                }
                let wc = value_at(d.cw_dof, &active[..m], &stepper);
                let wm = value_at(d.mw_dof, &active[..m], &stepper);
                let force = d.force_at_n(wm, wc);
                if force < 0.0 && m < MAX_ACTIVE {
                    active[m] = Constraint {
                        id,
                        lambda: 0.0,
                        slot: 0,
                    };
                    m += 1;
                    changed = true;
                }
            }
            if !changed || iterations >= 50 {
                break;
            }
        }
        // 4. apply the constraint forces and update
        for p in pans.iter_mut() {
            p.force_n = 0.0;
        }
        dropper_lambda_prev.iter_mut().for_each(|v| *v = 0.0);
        let mut contact_terms = [(0.0, 0usize); MAX_PANTOGRAPHS];
        let mut dropper_terms: [(f64, &[f64]); MAX_ACTIVE] = [(0.0, &[]); MAX_ACTIVE];
        let (mut nc, mut ndt) = (0, 0);
        for a in &active[..m] {
            if a.id < MAX_PANTOGRAPHS {
                pans[a.id].force_n = a.lambda;
                contact_terms[nc] = (a.lambda, a.id);
                nc += 1;
            } else {
                dropper_lambda_prev[a.id - MAX_PANTOGRAPHS] = a.lambda;
                dropper_terms[ndt] = (a.lambda, dropper_cols.get(a.slot));
                ndt += 1;
            }
        }
        stepper.update_with(&contact_terms[..nc], &dropper_terms[..ndt]);
        for p in pans.iter_mut() {
            let c = &coeffs;
            // y₁ = y₀ − P·w
            for i in 0..p.n {
                let y1 = p.y0[i] - p.force_n * p.w[i];
                let (v1, a1) = c.correct(y1, p.y[i], p.yd[i], p.ydd[i]);
                p.y[i] = y1;
                p.yd[i] = v1;
                p.ydd[i] = a1;
            }
        }
        frame.step = step;
        frame.time_s = t;
        record_step(
            cat,
            &stepper.u,
            &mut pans,
            &mut hist,
            &mut frame,
            &mut time_s,
            t,
        );
        steps_done = step;

        // extremes
        for (s, sup) in cat.supports.iter().enumerate() {
            if let Some(d) = sup.cw_dof {
                ex.support_uplift_max_m[s] = ex.support_uplift_max_m[s].max(stepper.u[d]);
            }
        }
        for (j, d) in cat.droppers.iter().enumerate() {
            let slack_lambda = dropper_lambda_prev[j];
            if slack_lambda > 0.0 {
                ex.dropper_slack_steps[j] += 1;
            }
            let f = dropper_force_n(d, &stepper.u, slack_lambda);
            ex.dropper_force_max_n[j] = ex.dropper_force_max_n[j].max(f);
            ex.dropper_force_min_n[j] = ex.dropper_force_min_n[j].min(f);
        }
        for p in pans.iter() {
            let e = (p.x_m / cat.element_length_m).floor() as isize;
            let lo = (e - stress_reach as isize).max(0) as usize;
            let hi = ((e + stress_reach as isize).max(0) as usize).min(per_span * spans);
            if lo < hi {
                track_stress(
                    cat,
                    &cat.static_u,
                    &stepper.u,
                    lo,
                    hi,
                    per_span,
                    &mut ex,
                    false,
                );
            }
        }

        observer.step(&frame);
        for p in pans.iter_mut() {
            if let Some(ev) = p.loss.push(t, p.x_m, p.force_n) {
                observer.contact_loss(&ev);
                events.push(ev);
            }
        }
        if let Some(k) = snap_every
            && k > 0
            && step % k == 0
        {
            fill_snapshot(cat, &stepper.u, &dropper_lambda_prev, &mut snap, step, t);
            observer.snapshot(&snap);
        }

        // divergence
        let mut bad = None;
        for (i, p) in pans.iter().enumerate() {
            let h = &hist[i];
            let wire = *h.wire_m.last().expect("recorded");
            if !p.force_n.is_finite()
                || !wire.is_finite()
                || p.y.iter().any(|v| !v.is_finite() || v.abs() > RUNAWAY_M)
                || wire.abs() > RUNAWAY_M
            {
                bad = Some((i, p.x_m));
            }
        }
        if bad.is_none() && iterations >= 50 {
            bad = Some((0, pans[0].x_m));
        }
        if let Some((i, x)) = bad {
            diverged = true;
            stopped_early = Some(format!(
                "the run diverged at t = {t:.4} s, x = {x:.2} m (pantograph {}: {}): the head or the wire left the range of ±{RUNAWAY_M} m or became NaN, or the contact iteration did not settle; try a smaller integration.dt_s or more damping",
                i + 1,
                pans[i].pan.name
            ));
            break;
        }
    }
    for p in pans.iter_mut() {
        if let Some(ev) = p.loss.finish() {
            observer.contact_loss(&ev);
            events.push(ev);
        }
    }
    RunResult {
        time_s,
        pantographs: hist,
        extremes: ex,
        events,
        stopped_early,
        diverged,
        steps_planned: steps,
        steps_done,
        wall_time_s: started.elapsed().as_secs_f64(),
        factor_nnz: stepper.factor_nnz(),
    }
}

fn constraint_vector(a: &Constraint, pans: &[PantographRun], dl: &[Load4]) -> (Load4, bool) {
    if a.id < MAX_PANTOGRAPHS {
        (pans[a.id].load, true)
    } else {
        (dl[a.id - MAX_PANTOGRAPHS], false)
    }
}

fn column<'a>(a: &Constraint, stepper: &'a Stepper, cache: &'a ColumnCache) -> &'a [f64] {
    if a.id < MAX_PANTOGRAPHS {
        stepper.column(a.id)
    } else {
        cache.get(a.slot)
    }
}

/// Influence columns K_eff⁻¹(e_c − e_m) of slack droppers in a fixed number of slots, all
/// allocated before the time loop. A dropper's column is computed the first time it goes slack
/// and kept; when the slots are full, the least recently used one is reused (its dropper is far
/// behind the pantograph by then). Recomputing gives the same column, so runs stay
/// deterministic. The slots outnumber the constraints that can be active at once.
struct ColumnCache {
    n: usize,
    data: Vec<f64>,
    slot_of: Vec<Option<usize>>,
    owner: Vec<Option<usize>>,
    last_used: Vec<u64>,
}

impl ColumnCache {
    fn new(n: usize, droppers: usize, slots: usize) -> Self {
        ColumnCache {
            n,
            data: vec![0.0; n * slots],
            slot_of: vec![None; droppers],
            owner: vec![None; slots],
            last_used: vec![0; slots],
        }
    }

    /// The slot holding dropper j's column, computing it if needed; marks it used at `step`.
    fn ensure(&mut self, j: usize, step: u64, stepper: &mut Stepper, load: &Load4) -> usize {
        if let Some(s) = self.slot_of[j] {
            self.last_used[s] = step;
            return s;
        }
        let s = (0..self.owner.len())
            .filter(|&s| self.owner[s].is_none() || self.last_used[s] < step)
            .min_by_key(|&s| (self.owner[s].is_some(), self.last_used[s]))
            .expect("more slots than active constraints");
        if let Some(old) = self.owner[s] {
            self.slot_of[old] = None;
        }
        stepper.solve_load(load, &mut self.data[s * self.n..(s + 1) * self.n]);
        self.owner[s] = Some(j);
        self.slot_of[j] = Some(s);
        self.last_used[s] = step;
        s
    }

    fn get(&self, slot: usize) -> &[f64] {
        &self.data[slot * self.n..(slot + 1) * self.n]
    }
}

/// Gaussian elimination with partial pivoting on the leading m×m block; solution in `b`.
#[allow(clippy::needless_range_loop)]
fn solve_dense(a: &mut [[f64; MAX_ACTIVE]; MAX_ACTIVE], b: &mut [f64; MAX_ACTIVE], m: usize) {
    for k in 0..m {
        let mut piv = k;
        for r in k + 1..m {
            if a[r][k].abs() > a[piv][k].abs() {
                piv = r;
            }
        }
        a.swap(k, piv);
        b.swap(k, piv);
        let d = a[k][k];
        for r in k + 1..m {
            let f = a[r][k] / d;
            if f != 0.0 {
                for c in k..m {
                    a[r][c] -= f * a[k][c];
                }
                b[r] -= f * b[k];
            }
        }
    }
    for k in (0..m).rev() {
        let mut s = b[k];
        for c in k + 1..m {
            s -= a[k][c] * b[c];
        }
        b[k] = s / a[k][k];
    }
}

#[allow(clippy::too_many_arguments)]
fn record_step(
    cat: &Catenary,
    u: &[f64],
    pans: &mut [PantographRun],
    hist: &mut [PantographHistory],
    frame: &mut StepFrame,
    time_s: &mut Vec<f64>,
    t: f64,
) {
    time_s.push(t);
    for (i, p) in pans.iter().enumerate() {
        let x = p.x_m;
        let wire = p.load.dot(u);
        let h = &mut hist[i];
        h.x_m.push(x);
        h.contact_force_n.push(p.force_n);
        h.head_m.push(p.y[0]);
        h.last_stage_m.push(p.y[p.n - 1]);
        h.wire_m.push(wire);
        let mut st = PantographState {
            x_m: x,
            contact_force_n: p.force_n,
            wire_displacement_m: wire,
            ..Default::default()
        };
        for s in 0..p.n.min(MAX_STAGES) {
            st.stage_displacement_m[s] = p.y[s];
        }
        let span = cat.supports[1].x_m - cat.supports[0].x_m;
        let si = ((x / span).round() as usize).min(cat.supports.len() - 1);
        st.nearest_support = si;
        st.nearest_support_uplift_m = cat.supports[si].cw_dof.map_or(0.0, |d| u[d]);
        frame.pantographs[i] = st;
    }
}

/// Force in a dropper (N): 0 while slack (its correction λ > 0 cancels the compression the
/// linear spring would carry), else the linear spring force.
fn dropper_force_n(d: &crate::catenary::Dropper, u: &[f64], slack_lambda: f64) -> f64 {
    if slack_lambda > 0.0 {
        0.0
    } else {
        d.linear_force_n(u)
    }
}

fn fill_snapshot(
    cat: &Catenary,
    u: &[f64],
    slack_lambda: &[f64],
    snap: &mut Snapshot,
    step: u64,
    t: f64,
) {
    snap.step = step;
    snap.time_s = t;
    for i in 0..cat.n_nodes() {
        snap.contact_wire_m[i] = cat.value(u, i, CW_W);
        snap.messenger_m[i] = cat.value(u, i, MW_W);
    }
    for (j, d) in cat.droppers.iter().enumerate() {
        snap.dropper_force_n[j] = dropper_force_n(d, u, slack_lambda[j]);
        snap.dropper_slack[j] = slack_lambda[j] > 0.0;
    }
}

/// Stress at the element ends in [lo, hi): T/A + E·c·|κ| with κ from the Hermite curvature of
/// static + dynamic displacement; the maximum per span goes into `ex`.
#[allow(clippy::too_many_arguments)]
fn track_stress(
    cat: &Catenary,
    u_static: &[f64],
    du: &[f64],
    lo: usize,
    hi: usize,
    per_span: usize,
    ex: &mut Extremes,
    static_only: bool,
) {
    let h = cat.element_length_m;
    let b0 = fem::hermite_curvature(0.0, h);
    let b1 = fem::hermite_curvature(1.0, h);
    for (w, t, sec, out) in [
        (
            CW_W,
            crate::catenary::CW_T,
            &cat.contact_wire,
            if static_only {
                &mut ex.contact_wire_stress_static_pa
            } else {
                &mut ex.contact_wire_stress_max_pa
            },
        ),
        (
            MW_W,
            crate::catenary::MW_T,
            &cat.messenger_wire,
            if static_only {
                &mut ex.messenger_stress_static_pa
            } else {
                &mut ex.messenger_stress_max_pa
            },
        ),
    ] {
        let axial = sec.axial_stress_pa();
        let kb = sec.bending_stress_per_curvature;
        for e in lo..hi {
            let locals = [(e, w), (e, t), (e + 1, w), (e + 1, t)];
            let mut ue = [0.0; 4];
            for k in 0..4 {
                if let Some(d) = cat.dof(locals[k].0, locals[k].1) {
                    ue[k] = u_static[d] + du[d];
                }
            }
            let k0: f64 = (0..4).map(|k| b0[k] * ue[k]).sum();
            let k1: f64 = (0..4).map(|k| b1[k] * ue[k]).sum();
            let s = axial + kb * k0.abs().max(k1.abs());
            let span = (e / per_span).min(out.len() - 1);
            if s > out[span] {
                out[span] = s;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::MassDamping;
    use crate::linalg::Triplets;

    /// With fewer slots than droppers, the least recently used column is reused, and a
    /// recomputed column equals the first one bit for bit.
    #[test]
    fn column_cache_evicts_the_least_recently_used_and_recomputes_exactly() {
        let n = 6;
        let mut k = Triplets::new(n);
        for i in 0..n {
            k.add_sym(i, i, 3.0 + i as f64);
            if i + 1 < n {
                k.add_sym(i, i + 1, -1.0);
            }
        }
        let m = Triplets::new(n);
        let c = Coefficients::new(1e-3, 0.0, 0.25, 0.5);
        let mut stepper = Stepper::new(&m, &MassDamping::none(n), 0.0, &k, c, 0).unwrap();
        let loads: Vec<Load4> = (0..3)
            .map(|j| Load4 {
                dofs: [2 * j, 2 * j + 1, 0, 0],
                vals: [1.0, -1.0, 0.0, 0.0],
            })
            .collect();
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
}
