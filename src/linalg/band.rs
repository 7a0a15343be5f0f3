//! Band LDLᵀ of a symmetric positive-definite matrix in the catenary's interleaved DOF order
//! (half-bandwidth ≈ 5), left-looking by rows; the lower-band builder and the row kernel are
//! shared with the twisted factor.

use super::NotPositiveDefinite;
use faer::sparse::SparseColMat;

/// The lower band of a symmetric matrix given by its upper triangle (CSC), dense by rows:
/// `band[r·(b+1) + k] = A[r][r−k]` for k = 0..=b.
pub(super) fn lower_band(a: &SparseColMat<u32, f64>, b: usize) -> Vec<f64> {
    let n = a.nrows();
    let mut band = vec![0.0; n * (b + 1)];
    for j in 0..n {
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            let (r, c) = if (i as usize) <= j {
                (j, i as usize)
            } else {
                (i as usize, j)
            };
            band[r * (b + 1) + (r - c)] += v;
        }
    }
    band
}

/// Left-looking band LDLᵀ of the rows 0..rows of a symmetric matrix with half-bandwidth `b`,
/// `a(i, j)` giving A[i][j] for j ≤ i in the band:
/// L[i][j] = (A[i][j] − Σ_{k<j} L[i][k] d_k L[j][k]) / d_j, d_i = A[i][i] − Σ_{k<i} L[i][k]² d_k.
/// Only the first `cols` rows are eliminated (L[i][j] for j < cols, pivots d_i for i < cols);
/// rows past `cols` get just their coupling to them. Returns L row-major
/// (`l[i·b + k−1] = L[i][i−k]`) and d.
pub(super) fn band_ldlt_rows(
    rows: usize,
    cols: usize,
    b: usize,
    a: impl Fn(usize, usize) -> f64,
) -> Result<(Vec<f64>, Vec<f64>), NotPositiveDefinite> {
    let mut l = vec![0.0; rows * b];
    let mut d = vec![0.0; cols];
    for i in 0..rows {
        let lo = i.saturating_sub(b);
        for j in lo..i.min(cols) {
            let mut s = a(i, j);
            for k in lo.max(j.saturating_sub(b))..j {
                s -= l[i * b + (i - k - 1)] * d[k] * l[j * b + (j - k - 1)];
            }
            l[i * b + (i - j - 1)] = s / d[j];
        }
        if i < cols {
            let mut s = a(i, i);
            for k in lo..i {
                let lik = l[i * b + (i - k - 1)];
                s -= lik * lik * d[k];
            }
            if s.is_nan() || s <= 0.0 || s.is_infinite() {
                return Err(NotPositiveDefinite);
            }
            d[i] = s;
        }
    }
    Ok((l, d))
}

/// LDLᵀ factor of a symmetric positive-definite band matrix (half-bandwidth `b`), in the
/// matrix's own order. The catenary's interleaved DOFs give b = 5, so L has 5 sub-diagonals:
/// the factor is as thin as faer's AMD one, and the solve is a plain recurrence over
/// contiguous memory without a permutation. The update of row i subtracts its far terms
/// first and the term of row i−1 last, so the loop-carried dependency is one multiply-add.
pub struct BandLdlt {
    n: usize,
    b: usize,
    /// Row-major band: `l[i*b + (k-1)] = L[i][i-k]`, k = 1..=b (0 outside the matrix).
    l: Vec<f64>,
    /// 1/d_i.
    inv_d: Vec<f64>,
}

impl BandLdlt {
    /// Half-bandwidth of a symmetric matrix given by (any triangle of) its triplets.
    pub fn bandwidth(a: &SparseColMat<u32, f64>) -> usize {
        let mut b = 0;
        for j in 0..a.ncols() {
            for &i in a.row_idx_of_col_raw(j) {
                b = b.max((j as i64 - i as i64).unsigned_abs() as usize);
            }
        }
        b
    }

    /// Factorises the matrix given by its upper triangle (CSC).
    pub fn new(a: &SparseColMat<u32, f64>) -> Result<BandLdlt, NotPositiveDefinite> {
        let n = a.nrows();
        let b = Self::bandwidth(a).max(1);
        let band = lower_band(a, b);
        let (l, d) = band_ldlt_rows(n, n, b, |i, j| band[i * (b + 1) + (i - j)])?;
        Ok(BandLdlt {
            n,
            b,
            l,
            inv_d: d.iter().map(|x| 1.0 / x).collect(),
        })
    }

    pub fn bandwidth_of_factor(&self) -> usize {
        self.b
    }

    /// Non-zeros of L (band storage).
    pub fn factor_nnz(&self) -> usize {
        self.n * self.b + self.n
    }

    /// Solves A·X = B in place; `x` holds `k` columns of length n, column-major. The columns
    /// advance together row by row, so their independent recurrences overlap in the pipeline.
    pub fn solve_in_place(&self, x: &mut [f64], k: usize) {
        assert!(x.len() == self.n * k);
        match (self.b, k) {
            (5, 1) => self.solve_bk::<5, 1>(x),
            (5, 2) => self.solve_bk::<5, 2>(x),
            (5, 3) => self.solve_bk::<5, 3>(x),
            (5, 4) => self.solve_bk::<5, 4>(x),
            (5, 5) => self.solve_bk::<5, 5>(x),
            _ => self.solve_general(x, k),
        }
    }

    fn solve_bk<const B: usize, const K: usize>(&self, x: &mut [f64]) {
        let n = self.n;
        if n <= 2 * B {
            return self.solve_general(x, K);
        }
        assert!(x.len() == n * K && self.l.len() == n * B && self.inv_d.len() == n);
        let l = self.l.as_ptr();
        let xp = x.as_mut_ptr();
        // SAFETY: every index below is < n·B into `l` and < n·K into `x` (asserted lengths):
        // rows i ∈ [0, n), band offsets kk ∈ [1, B] with i − kk ≥ 0 (forward) or
        // i + kk < n (backward).
        unsafe {
            for i in 1..B {
                for c in 0..K {
                    let col = xp.add(c * n);
                    let mut s = *col.add(i);
                    for kk in 1..=i {
                        s -= *l.add(i * B + kk - 1) * *col.add(i - kk);
                    }
                    *col.add(i) = s;
                }
            }
            for i in B..n {
                let row = l.add(i * B);
                for c in 0..K {
                    let col = xp.add(c * n);
                    let mut far = 0.0;
                    for kk in 2..=B {
                        far += *row.add(kk - 1) * *col.add(i - kk);
                    }
                    *col.add(i) = (*col.add(i) - far) - *row * *col.add(i - 1);
                }
            }
            for c in 0..K {
                let col = xp.add(c * n);
                for i in 0..n {
                    *col.add(i) *= *self.inv_d.as_ptr().add(i);
                }
            }
            for i in (n - B..n - 1).rev() {
                for c in 0..K {
                    let col = xp.add(c * n);
                    let mut s = *col.add(i);
                    for kk in 1..n - i {
                        s -= *l.add((i + kk) * B + kk - 1) * *col.add(i + kk);
                    }
                    *col.add(i) = s;
                }
            }
            for i in (0..n - B).rev() {
                for c in 0..K {
                    let col = xp.add(c * n);
                    let mut far = 0.0;
                    for kk in 2..=B {
                        far += *l.add((i + kk) * B + kk - 1) * *col.add(i + kk);
                    }
                    *col.add(i) = (*col.add(i) - far) - *l.add((i + 1) * B) * *col.add(i + 1);
                }
            }
        }
    }

    fn solve_general(&self, x: &mut [f64], k: usize) {
        let (n, b) = (self.n, self.b);
        for c in 0..k {
            let x = &mut x[c * n..(c + 1) * n];
            for i in 0..n {
                let mut s = x[i];
                for kk in 1..=b.min(i) {
                    s -= self.l[i * b + kk - 1] * x[i - kk];
                }
                x[i] = s;
            }
            for (xi, id) in x.iter_mut().zip(&self.inv_d) {
                *xi *= id;
            }
            for i in (0..n).rev() {
                let mut s = x[i];
                for kk in 1..=b {
                    if i + kk < n {
                        s -= self.l[(i + kk) * b + kk - 1] * x[i + kk];
                    }
                }
                x[i] = s;
            }
        }
    }
}
