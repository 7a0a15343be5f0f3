//! The catenary's mass-like damping, in the form the time stepper takes it (`dynamics::newmark`
//! splits the damping as `C = D + β_R·K`).

use crate::linalg::{Entry, Triplets};

/// Mass-like damping `D = S·(M − E)`: a scale per DOF and a diagonal of undamped mass.
#[derive(Clone, Debug, PartialEq)]
pub struct MassDamping {
    pub scale: Vec<f64>,
    pub undamped_mass: Vec<f64>,
}

impl MassDamping {
    /// No mass-proportional damping.
    pub fn none(n: usize) -> Self {
        Self::rayleigh(n, 0.0)
    }

    /// Rayleigh `D = α·M`.
    pub fn rayleigh(n: usize, alpha_per_s: f64) -> Self {
        MassDamping {
            scale: vec![alpha_per_s; n],
            undamped_mass: vec![0.0; n],
        }
    }

    /// D as triplets (to assemble K_eff). Requires that M couples only DOFs of equal scale.
    pub fn matrix(&self, mass: &Triplets) -> Triplets {
        let mut d = Triplets::new(mass.n);
        for e in &mass.entries {
            let (i, j) = (e.row as usize, e.col as usize);
            assert!(
                self.scale[i] == self.scale[j],
                "mass couples DOFs of different damping scale"
            );
            d.entries.push(Entry {
                val: self.scale[i] * e.val,
                ..*e
            });
        }
        for (i, &m) in self.undamped_mass.iter().enumerate() {
            d.add_sym(i, i, -self.scale[i] * m);
        }
        d
    }
}
