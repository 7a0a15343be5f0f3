//! The monitor stage of a step: extremes over the run (support uplift, dropper forces, wire
//! stresses) and the divergence check. Nothing here changes the state.

use crate::catenary::{CW_T, CW_W, Catenary, Dropper, MW_T, MW_W};
use crate::fem;

/// A wire or pantograph displacement beyond this is taken as divergence (m).
pub const RUNAWAY_M: f64 = 3.0;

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

/// Force in a dropper (N): 0 while slack (its correction λ > 0 cancels the compression the
/// linear spring would carry), else the linear spring force.
pub fn dropper_force_n(d: &Dropper, u: &[f64], slack_lambda: f64) -> f64 {
    if slack_lambda > 0.0 {
        0.0
    } else {
        d.linear_force_n(u)
    }
}

/// The extremes of a run and what is needed to update them each step.
pub struct Monitor {
    pub extremes: Extremes,
    per_span: usize,
    spans: usize,
    /// Elements either side of a head whose stress is checked every step.
    stress_reach: usize,
}

impl Monitor {
    /// Extremes at the static state (the run's initial state).
    pub fn new(cat: &Catenary, spans: usize, per_span: usize) -> Self {
        let nd = cat.droppers.len();
        let mut ex = Extremes {
            support_uplift_max_m: vec![0.0; cat.supports.len()],
            dropper_force_max_n: cat.droppers.iter().map(|d| d.static_force_n).collect(),
            dropper_force_min_n: cat.droppers.iter().map(|d| d.static_force_n).collect(),
            dropper_slack_steps: vec![0; nd],
            contact_wire_stress_max_pa: vec![0.0; spans],
            messenger_stress_max_pa: vec![0.0; spans],
            contact_wire_stress_static_pa: vec![0.0; spans],
            messenger_stress_static_pa: vec![0.0; spans],
        };
        let zero = vec![0.0; cat.n_free];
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
        Monitor {
            extremes: ex,
            per_span,
            spans,
            stress_reach: per_span,
        }
    }

    /// Support uplift and dropper forces at the new state `u` (dynamic displacement).
    pub fn catenary(&mut self, cat: &Catenary, u: &[f64], dropper_lambda: &[f64]) {
        let ex = &mut self.extremes;
        for (s, sup) in cat.supports.iter().enumerate() {
            if let Some(d) = sup.cw_dof {
                ex.support_uplift_max_m[s] = ex.support_uplift_max_m[s].max(u[d]);
            }
        }
        for (j, d) in cat.droppers.iter().enumerate() {
            let slack_lambda = dropper_lambda[j];
            if slack_lambda > 0.0 {
                ex.dropper_slack_steps[j] += 1;
            }
            let f = dropper_force_n(d, u, slack_lambda);
            ex.dropper_force_max_n[j] = ex.dropper_force_max_n[j].max(f);
            ex.dropper_force_min_n[j] = ex.dropper_force_min_n[j].min(f);
        }
    }

    /// Wire stresses within a span either side of a head at `x_m`.
    pub fn stresses_near(&mut self, cat: &Catenary, u: &[f64], x_m: f64) {
        let e = (x_m / cat.element_length_m).floor() as isize;
        let reach = self.stress_reach as isize;
        let lo = (e - reach).max(0) as usize;
        let hi = ((e + reach).max(0) as usize).min(self.per_span * self.spans);
        if lo < hi {
            track_stress(
                cat,
                &cat.static_u,
                u,
                lo,
                hi,
                self.per_span,
                &mut self.extremes,
                false,
            );
        }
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
            CW_T,
            &cat.contact_wire,
            if static_only {
                &mut ex.contact_wire_stress_static_pa
            } else {
                &mut ex.contact_wire_stress_max_pa
            },
        ),
        (
            MW_W,
            MW_T,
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
