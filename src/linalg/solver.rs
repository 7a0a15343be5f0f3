//! The fixed factor of an effective stiffness that the time steppers (`dynamics::newmark`
//! and the nodal column cache beside it) solve with, and the sparse loads they solve for.

use crate::linalg::{BandLdlt, Factor, TwistedLdlt};

/// A sparse vector on at most 4 DOFs (a Hermite contact vector, or e_i − e_j).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Load4 {
    pub dofs: [usize; 4],
    pub vals: [f64; 4],
}

impl Load4 {
    pub fn dot(&self, x: &[f64]) -> f64 {
        (0..4).map(|k| self.vals[k] * x[self.dofs[k]]).sum()
    }

    /// The same product with the vector given by its entries (same arithmetic as `dot`).
    #[inline]
    pub fn dot_at(&self, x: impl Fn(usize) -> f64) -> f64 {
        (0..4).map(|k| self.vals[k] * x(self.dofs[k])).sum()
    }
}

/// The fixed factor of K_eff.
pub(crate) enum Solver {
    Twisted(TwistedLdlt),
    Band(BandLdlt),
    Sparse(Box<Factor>),
}

/// Clears rows `held` of a load column (+0 everywhere else) and places the load's entries;
/// the load's first and last row.
pub(crate) fn place_load(col: &mut [f64], held: (usize, usize), load: &Load4) -> (usize, usize) {
    col[held.0..held.1].iter_mut().for_each(|v| *v = 0.0);
    for m in 0..4 {
        col[load.dofs[m]] += load.vals[m];
    }
    let first = load.dofs.iter().copied().min().unwrap_or(0);
    let last = load.dofs.iter().copied().max().unwrap_or(0);
    (first, last)
}

impl Solver {
    pub(crate) fn solve_in_place(&mut self, b: &mut [f64], k: usize) {
        match self {
            Solver::Twisted(f) => f.solve_in_place(b, k),
            Solver::Band(f) => f.solve_in_place(b, k),
            Solver::Sparse(f) => f.solve_in_place(b, k),
        }
    }

    /// Solves `w` columns stored row-major (`x[i·w + c]`) with the arithmetic of a
    /// 1-column-at-a-time solve of the same factor; `scratch` (n entries) for the factors
    /// without a row-major kernel.
    pub(crate) fn solve_rows(&mut self, x: &mut [f64], w: usize, scratch: &mut [f64]) {
        if let Solver::Twisted(f) = self
            && f.solve_rows(x, w)
        {
            return;
        }
        let n = scratch.len();
        for c in 0..w {
            for (i, v) in scratch.iter_mut().enumerate() {
                *v = x[i * w + c];
            }
            self.solve_in_place(scratch, 1);
            for (i, v) in scratch.iter().enumerate() {
                x[i * w + c] = *v;
            }
        }
        debug_assert!(x.len() == n * w);
    }

    /// The column K_eff⁻¹·s of one load into `col` (n entries), which held non-zeros only in
    /// `held` and is left holding them only in the returned rows: on the twisted band
    /// factor over its non-zero rows only (`TwistedLdlt::solve_local`, bit for bit the full
    /// solve), in full where that cannot take it (a load near the separator or the ends) and
    /// on the other factors.
    pub(crate) fn solve_load_column(
        &mut self,
        col: &mut [f64],
        held: (usize, usize),
        load: &Load4,
    ) -> (usize, usize) {
        let (first, last) = place_load(col, held, load);
        let local = match self {
            Solver::Twisted(f) => f.solve_local(col, first, last),
            _ => None,
        };
        local.unwrap_or_else(|| {
            // partly solved, or another factor: start again from the load, in full
            self.solve_load(load, col);
            (0, col.len())
        })
    }

    /// K_eff⁻¹·s of one load into `out` (all n entries), by a full solve.
    pub(crate) fn solve_load(&mut self, load: &Load4, out: &mut [f64]) {
        place_load(out, (0, out.len()), load);
        self.solve_in_place(out, 1);
    }

    pub(crate) fn factor_nnz(&self) -> usize {
        match self {
            Solver::Twisted(f) => f.factor_nnz(),
            Solver::Band(f) => f.factor_nnz(),
            Solver::Sparse(f) => f.factor_nnz(),
        }
    }
}
