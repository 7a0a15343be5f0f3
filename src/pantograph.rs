//! The pantograph as a chain of lumped masses (head first), Eq. (2)–(5) of Zhou & Zhang:
//! stage i is joined to stage i+1 by (kᵢ, cᵢ); the last stage to the car body.
//!
//! Coordinates y are vertical displacements from a reference in which the head is at the
//! contact-wire support height and the chain carries the static contact force
//! P₀ = F₀ + F_aero through every spring but the last (whose free length puts it at rest there).
//! With a constant speed the constant forces then cancel and the equations of motion read
//! `M ÿ + C ẏ + K y = −(P − P₀)·e₁`; the ground spring makes the mean contact force
//! `P₀ − k_last·ȳ_last` over a long run.

use crate::case::{Case, Pantograph as PantographCase};
use nalgebra::DMatrix;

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
        w.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
        w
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
