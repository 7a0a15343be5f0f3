//! Sparse linear algebra for the catenary: symmetric assembly from triplets, one sparse
//! Cholesky factor (faer, simplicial, AMD ordering) reused for every solve with explicit
//! scratch memory (no allocation per solve), and a CSR mat-vec fused over two value arrays.

use dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    self, CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMat, Triplet};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::{Conj, MatMut, Par, Side};

/// A matrix entry (row, column, value) in the free-DOF numbering.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry {
    pub row: u32,
    pub col: u32,
    pub val: f64,
}

/// Triplets of a symmetric matrix; duplicates are summed when it is built.
#[derive(Clone, Debug, Default)]
pub struct Triplets {
    pub n: usize,
    pub entries: Vec<Entry>,
}

impl Triplets {
    pub fn new(n: usize) -> Self {
        Triplets {
            n,
            entries: Vec::new(),
        }
    }

    /// Adds `v` at (i, j) and, off the diagonal, at (j, i).
    pub fn add_sym(&mut self, i: usize, j: usize, v: f64) {
        if v == 0.0 {
            return;
        }
        self.entries.push(Entry {
            row: i as u32,
            col: j as u32,
            val: v,
        });
        if i != j {
            self.entries.push(Entry {
                row: j as u32,
                col: i as u32,
                val: v,
            });
        }
    }

    /// y = A·x (reference product, for checks and statics; not used in the time loop).
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for e in &self.entries {
            y[e.row as usize] += e.val * x[e.col as usize];
        }
    }
}

/// Combination Σ cᵢ·Aᵢ of symmetric matrices as the upper triangle in CSC, for faer.
pub fn combine_upper(parts: &[(f64, &Triplets)]) -> SparseColMat<u32, f64> {
    let n = parts[0].1.n;
    let mut t = Vec::new();
    for (c, a) in parts {
        for e in &a.entries {
            if e.row <= e.col {
                t.push(Triplet::new(e.row, e.col, c * e.val));
            }
        }
    }
    SparseColMat::try_new_from_triplets(n, n, &t).expect("valid triplets")
}

/// Error from the factorisation: the matrix is not positive definite.
#[derive(Debug, Clone)]
pub struct NotPositiveDefinite;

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
    pub fn new(a: &SparseColMat<u32, f64>, max_rhs: usize) -> Result<Factor, NotPositiveDefinite> {
        let n = a.nrows();
        let symbolic = cholesky::factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Upper,
            SymmetricOrdering::Amd,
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

    pub fn n(&self) -> usize {
        self.n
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

/// Compressed sparse rows of a symmetric pattern with two value arrays (e.g. mass and
/// mass-like damping), so that `y = A·p + B·q` reads the indices once.
pub struct Csr2 {
    row_ptr: Vec<u32>,
    col: Vec<u32>,
    /// Interleaved values (a, b) per entry.
    val: Vec<[f64; 2]>,
}

impl Csr2 {
    /// Builds the union pattern of `a` and `b` (full symmetric triplets), summing duplicates.
    pub fn new(a: &Triplets, b: &Triplets) -> Csr2 {
        let n = a.n;
        let mut rows: Vec<Vec<(u32, [f64; 2])>> = vec![Vec::new(); n];
        for e in &a.entries {
            rows[e.row as usize].push((e.col, [e.val, 0.0]));
        }
        for e in &b.entries {
            rows[e.row as usize].push((e.col, [0.0, e.val]));
        }
        let mut row_ptr = Vec::with_capacity(n + 1);
        let mut col = Vec::new();
        let mut val: Vec<[f64; 2]> = Vec::new();
        row_ptr.push(0);
        for r in rows.iter_mut() {
            r.sort_by_key(|(c, _)| *c);
            let mut last: Option<u32> = None;
            for &(c, v) in r.iter() {
                if last == Some(c) {
                    let x = val.last_mut().expect("entry");
                    x[0] += v[0];
                    x[1] += v[1];
                } else {
                    col.push(c);
                    val.push(v);
                    last = Some(c);
                }
            }
            row_ptr.push(col.len() as u32);
        }
        Csr2 { row_ptr, col, val }
    }

    pub fn nnz(&self) -> usize {
        self.col.len()
    }

    /// y = A·p + B·q.
    pub fn mul2(&self, p: &[f64], q: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate() {
            let (s, e) = (self.row_ptr[i] as usize, self.row_ptr[i + 1] as usize);
            let mut acc = 0.0;
            for k in s..e {
                let j = self.col[k] as usize;
                let [a, b] = self.val[k];
                acc += a * p[j] + b * q[j];
            }
            *yi = acc;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_solves_a_tridiagonal_system_with_two_columns() {
        let n = 50;
        let mut t = Triplets::new(n);
        for i in 0..n {
            t.add_sym(i, i, 4.0);
            if i + 1 < n {
                t.add_sym(i, i + 1, -1.0);
            }
        }
        let a = combine_upper(&[(1.0, &t)]);
        let mut f = Factor::new(&a, 2).unwrap();
        let x: Vec<f64> = (0..2 * n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b = vec![0.0; 2 * n];
        t.mul(&x[..n], &mut b[..n]);
        t.mul(&x[n..], &mut b[n..]);
        f.solve_in_place(&mut b, 2);
        for i in 0..2 * n {
            assert!((b[i] - x[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn csr2_product_matches_triplets() {
        let n = 6;
        let mut a = Triplets::new(n);
        let mut b = Triplets::new(n);
        for i in 0..n {
            a.add_sym(i, i, 2.0 + i as f64);
            b.add_sym(i, (i + 2) % n, 0.5);
        }
        let c = Csr2::new(&a, &b);
        let p: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let q: Vec<f64> = (0..n).map(|i| 1.0 - i as f64).collect();
        let mut y = vec![0.0; n];
        c.mul2(&p, &q, &mut y);
        let mut ya = vec![0.0; n];
        let mut yb = vec![0.0; n];
        a.mul(&p, &mut ya);
        b.mul(&q, &mut yb);
        for i in 0..n {
            assert!((y[i] - ya[i] - yb[i]).abs() < 1e-14);
        }
    }
}
