//! The pantograph as a chain of lumped masses (head first), Eq. (2)–(5) of Zhou & Zhang:
//! stage i is joined to stage i+1 by (kᵢ, cᵢ); the last stage to the car body.
//!
//! Coordinates y are vertical displacements from a reference, the contact wire's height at
//! the supports. The chain carries the static contact force P₀ = F₀ + F_aero through every
//! spring but the last, whose free length puts it at rest with the chain where the run
//! starts: every stage at the head's initial height y_rest (the static wire height under the
//! head plus the contact's static compression P₀/k_c), so that the force really in force at
//! rest is P₀, wherever the pantograph starts. With a constant speed the constant forces then
//! cancel and the equations of motion read `M ÿ + C ẏ + K y = −(P − P₀)·e₁ + k_last·y_rest·e_n`;
//! the ground spring makes the mean contact force `P₀ − k_last·(ȳ_last − y_rest)` over a long
//! run.

use crate::case::{Case, Pantograph as PantographCase};
use crate::scheme::Coefficients;
use nalgebra::{DMatrix, DVector};

#[derive(Clone, Debug)]
pub struct Pantograph {
    pub name: String,
    pub stage_names: Vec<String>,
    pub mass: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    pub stiffness: DMatrix<f64>,
    /// Static contact force P₀ = F₀ + F_aero (N).
    pub static_contact_force_n: f64,
    pub static_force_n: f64,
    pub aerodynamic_force_n: f64,
    /// Distance behind the leading pantograph (m).
    pub offset_m: f64,
    pub ground_stiffness_n_per_m: f64,
}

impl Pantograph {
    pub fn new(case: &Case, p: &PantographCase) -> Self {
        let n = p.stages.len();
        let mut mass = DMatrix::zeros(n, n);
        let mut damping = DMatrix::zeros(n, n);
        let mut stiffness = DMatrix::zeros(n, n);
        for (i, s) in p.stages.iter().enumerate() {
            mass[(i, i)] = s.mass_kg;
            // spring/damper i between stage i and stage i+1 (or ground)
            for (mat, v) in [
                (&mut stiffness, s.stiffness_n_per_m),
                (&mut damping, s.damping_ns_per_m),
            ] {
                mat[(i, i)] += v;
                if i + 1 < n {
                    mat[(i + 1, i + 1)] += v;
                    mat[(i, i + 1)] -= v;
                    mat[(i + 1, i)] -= v;
                }
            }
        }
        let aero = case.aerodynamic_force_n(p);
        Pantograph {
            name: p.name.clone(),
            stage_names: p.stages.iter().map(|s| s.name.clone()).collect(),
            mass,
            damping,
            stiffness,
            static_contact_force_n: p.static_force_n + aero,
            static_force_n: p.static_force_n,
            aerodynamic_force_n: aero,
            offset_m: p.offset_m,
            ground_stiffness_n_per_m: p.stages[n - 1].stiffness_n_per_m,
        }
    }

    pub fn stages(&self) -> usize {
        self.mass.nrows()
    }

    /// Stiffness of the last (ground) spring (N/m).
    pub fn ground_stiffness(&self) -> f64 {
        self.ground_stiffness_n_per_m
    }

    /// Undamped natural frequencies of the free chain (no contact), ascending (Hz), from the
    /// generalised eigenproblem K φ = ω² M φ (M is diagonal: symmetric form M^-½ K M^-½).
    pub fn natural_frequencies_hz(&self) -> Vec<f64> {
        let n = self.stages();
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                a[(i, j)] = self.stiffness[(i, j)] / (self.mass[(i, i)] * self.mass[(j, j)]).sqrt();
            }
        }
        let mut w: Vec<f64> = a
            .symmetric_eigenvalues()
            .iter()
            .map(|&l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect();
        w.sort_by(|a, b| a.total_cmp(b));
        w
    }
}

/// The per-step state of one pantograph chain under the Newmark/HHT scheme of the catenary,
/// with its constant effective matrix `P_eff = a₀M + (1+α)a₁C + (1+α)K` inverted once.
///
/// A step is `predict` (y₀ = P_eff⁻¹(M p + C q + α K y + P₀ e₁): the chain's new position if
/// the contact force stayed P₀), then `correct` with the contact force P of the step:
/// `y₁ = y₀ − P·w`, w = P_eff⁻¹e₁ (the chain's response to a unit force on the head), and the
/// Newmark relations for velocity and acceleration.
#[derive(Clone, Debug)]
pub struct ChainState {
    n: usize,
    p_eff_inv: DMatrix<f64>,
    /// P_eff⁻¹ e₁.
    w: DVector<f64>,
    /// Displacements, velocities, accelerations of the stages (m, m/s, m/s²), stage 0 = head.
    pub y: DVector<f64>,
    /// Where the ground spring is at rest: the last stage's initial height (m).
    pub ground_rest_m: f64,
    /// Its force on the last stage there, k_last·y_rest (N): a constant force of the scheme.
    ground_rest_force_n: f64,
    pub yd: DVector<f64>,
    pub ydd: DVector<f64>,
    /// The predictor y₀ of the current step.
    pub y0: DVector<f64>,
    rhs: DVector<f64>,
    tmp: DVector<f64>,
}

impl ChainState {
    /// The chain at rest with every stage at `lift` (m), the ground spring at rest there and
    /// the contact carrying P₀: every stage's net force is zero (to round-off), so is its
    /// acceleration. Fails if P_eff cannot be inverted.
    pub fn at_rest(p: &Pantograph, c: &Coefficients, lift: f64) -> crate::Result<ChainState> {
        let m = p.stages();
        let p_eff =
            &p.mass * c.a0 + &p.damping * ((1.0 + c.alpha) * c.a1) + &p.stiffness * (1.0 + c.alpha);
        let p_eff_inv = p_eff.try_inverse().ok_or_else(|| {
            crate::Error::Run(format!(
                "pantograph {}: the effective matrix a0*M + (1+alpha)*a1*C + (1+alpha)*K of its chain is singular (check its masses, stiffnesses and the time step)",
                p.name
            ))
        })?;
        let w = p_eff_inv.column(0).into_owned();
        let y = DVector::from_element(m, lift);
        let ground_rest_force_n = p.ground_stiffness() * lift;
        // consistent initial acceleration: the contact carries P₀ and the ground spring is
        // at rest, so only the round-off of K·y − k_last·y_rest·e_n remains
        let mut net = -(&p.stiffness * &y);
        net[m - 1] += ground_rest_force_n;
        let ydd = net.component_div(&p.mass.diagonal());
        Ok(ChainState {
            n: m,
            p_eff_inv,
            w,
            y,
            ground_rest_m: lift,
            ground_rest_force_n,
            yd: DVector::zeros(m),
            ydd,
            y0: DVector::zeros(m),
            rhs: DVector::zeros(m),
            tmp: DVector::zeros(m),
        })
    }

    /// Number of stages.
    pub fn stages(&self) -> usize {
        self.n
    }

    /// The head's compliance w₁ = (P_eff⁻¹)₁₁ (m/N).
    pub fn head_compliance_m_per_n(&self) -> f64 {
        self.w[0]
    }

    /// y₀ = P_eff⁻¹(M p + C q + α K y + P₀ e₁ + k_last·y_rest·e_n); returns the head's y₀.
    pub fn predict(&mut self, p: &Pantograph, c: &Coefficients) -> f64 {
        for i in 0..self.n {
            let (pp, qp, _) = c.predictor(0.0, self.y[i], self.yd[i], self.ydd[i]);
            self.rhs[i] = p.mass[(i, i)] * pp;
            self.tmp[i] = qp;
        }
        self.rhs.gemv(1.0, &p.damping, &self.tmp, 1.0);
        self.rhs.gemv(c.alpha, &p.stiffness, &self.y, 1.0);
        self.rhs[0] += p.static_contact_force_n;
        self.rhs[self.n - 1] += self.ground_rest_force_n;
        self.y0.gemv(1.0, &self.p_eff_inv, &self.rhs, 0.0);
        self.y0[0]
    }

    /// y₁ = y₀ − P·w and the Newmark update, for the contact force P (N) of the step.
    pub fn correct(&mut self, force_n: f64, c: &Coefficients) {
        for i in 0..self.n {
            let y1 = self.y0[i] - force_n * self.w[i];
            let (v1, a1) = c.correct(y1, self.y[i], self.yd[i], self.ydd[i]);
            self.y[i] = y1;
            self.yd[i] = v1;
            self.ydd[i] = a1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ground_stiffness_is_the_last_spring() {
        let (case, _) = Case::load("zhou-zhang-2011").unwrap();
        let p = Pantograph::new(&case, &case.pantographs[0]);
        assert!((p.ground_stiffness() - 0.1).abs() < 1e-12);
        let (case, _) = Case::load("en50318").unwrap();
        let p = Pantograph::new(&case, &case.pantographs[0]);
        assert!((p.ground_stiffness() - 50.0).abs() < 1e-12);
    }
}
