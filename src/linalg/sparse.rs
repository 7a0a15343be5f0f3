//! One sparse LLᵀ factor (faer, simplicial, AMD ordering) reused for every solve with
//! explicit scratch memory: the general solver and the test oracle of the band factors.

use super::NotPositiveDefinite;
use dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::SparseColMat;
use faer::sparse::linalg::cholesky::{
    self, CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::{Conj, MatMut, Par, Side};

/// A sparse LLᵀ factor with its scratch memory; solves in place without allocating.
pub struct Factor {
    symbolic: SymbolicCholesky<u32>,
    values: Vec<f64>,
    scratch: MemBuffer,
    max_rhs: usize,
    n: usize,
}

impl Factor {
    /// Factorises the SPD matrix given by its upper triangle, for up to `max_rhs` columns.
    /// With `keep_order` the DOF order is kept (the catenary's interleaved order is already
    /// banded: no fill-reducing permutation is needed and the solve skips the gather/scatter);
    /// otherwise AMD orders it. faer needs the upper triangle with `Side::Upper` for a
    /// caller-given order.
    pub fn new(
        a: &SparseColMat<u32, f64>,
        max_rhs: usize,
        keep_order: bool,
    ) -> Result<Factor, NotPositiveDefinite> {
        let n = a.nrows();
        let symbolic = cholesky::factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Upper,
            if keep_order {
                SymmetricOrdering::Identity
            } else {
                SymmetricOrdering::Amd
            },
            CholeskySymbolicParams::default(),
        )
        .map_err(|_| NotPositiveDefinite)?;
        let mut values = vec![0.0; symbolic.len_val()];
        let req = symbolic
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(max_rhs, Par::Seq));
        let mut scratch = MemBuffer::new(req);
        symbolic
            .factorize_numeric_llt(
                &mut values,
                a.as_ref(),
                Side::Upper,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut scratch),
                Default::default(),
            )
            .map_err(|_| NotPositiveDefinite)?;
        Ok(Factor {
            symbolic,
            values,
            scratch,
            max_rhs,
            n,
        })
    }

    /// Non-zeros of L.
    pub fn factor_nnz(&self) -> usize {
        self.values.len()
    }

    /// Solves A·X = B in place; `b` holds `k ≤ max_rhs` columns of length n, column-major.
    pub fn solve_in_place(&mut self, b: &mut [f64], k: usize) {
        assert!(k <= self.max_rhs && b.len() == self.n * k);
        let rhs = MatMut::from_column_major_slice_mut(b, self.n, k);
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            rhs,
            Par::Seq,
            MemStack::new(&mut self.scratch),
        );
    }
}
