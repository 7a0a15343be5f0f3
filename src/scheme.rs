//! The constants of the implicit time-integration scheme (Newmark-β, HHT-α) for one time step:
//! what the catenary's stepper (`dynamics::newmark`, whose module docs give the equations) and
//! the pantograph's chain (`pantograph`) both integrate with. A leaf: it knows only the case's
//! integration settings.

use crate::case::{Integration, Scheme};

/// Newmark/HHT constants for one time step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    pub dt: f64,
    pub alpha: f64,
    pub beta: f64,
    pub gamma: f64,
    pub a0: f64,
    pub a1: f64,
    pub a2: f64,
    pub a3: f64,
    pub a4: f64,
    pub a5: f64,
}

impl Coefficients {
    pub fn new(dt: f64, alpha: f64, beta: f64, gamma: f64) -> Self {
        Coefficients {
            dt,
            alpha,
            beta,
            gamma,
            a0: 1.0 / (beta * dt * dt),
            a1: gamma / (beta * dt),
            a2: 1.0 / (beta * dt),
            a3: 1.0 / (2.0 * beta) - 1.0,
            a4: gamma / beta - 1.0,
            a5: dt * (gamma / (2.0 * beta) - 1.0),
        }
    }

    pub fn from_case(it: &Integration) -> Self {
        match it.scheme {
            Scheme::Newmark => Self::new(it.dt_s, 0.0, it.newmark_beta, it.newmark_gamma),
            Scheme::Hht => {
                let a = it.hht_alpha;
                Self::new(it.dt_s, a, 0.25 * (1.0 - a) * (1.0 - a), 0.5 - a)
            }
        }
    }

    /// Weights of M, D and K in K_eff for a stiffness-proportional damping β_R.
    pub fn effective_weights(&self, beta_r: f64) -> (f64, f64, f64) {
        let c_d = (1.0 + self.alpha) * self.a1;
        let c_k = (1.0 + self.alpha) * (1.0 + self.a1 * beta_r);
        (self.a0, c_d, c_k)
    }

    /// Predictor vectors `p`, `q`, `r` of one DOF (see `dynamics::newmark`'s module docs).
    #[inline(always)]
    pub fn predictor(&self, beta_r: f64, u: f64, v: f64, a: f64) -> (f64, f64, f64) {
        let p = self.a0 * u + self.a2 * v + self.a3 * a;
        let q = (1.0 + self.alpha) * (self.a1 * u + self.a4 * v + self.a5 * a) + self.alpha * v;
        let r = beta_r * q + self.alpha * u;
        (p, q, r)
    }

    /// New acceleration and velocity from the new displacement (Newmark relations).
    #[inline(always)]
    pub fn correct(&self, u_new: f64, u: f64, v: f64, a: f64) -> (f64, f64) {
        let a_new = self.a0 * (u_new - u) - self.a2 * v - self.a3 * a;
        let v_new = v + self.dt * ((1.0 - self.gamma) * a + self.gamma * a_new);
        (v_new, a_new)
    }
}
