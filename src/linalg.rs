//! Sparse linear algebra for the catenary: symmetric assembly from triplets, one sparse
//! Cholesky factor (faer, simplicial, AMD ordering) reused for every solve with explicit
//! scratch memory (no allocation per solve), and a CSR mat-vec fused over two value arrays.

use dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    self, CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMat, Triplet};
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

/// The lower band of a symmetric matrix given by its upper triangle (CSC), dense by rows:
/// `band[r·(b+1) + k] = A[r][r−k]` for k = 0..=b.
fn lower_band(a: &SparseColMat<u32, f64>, b: usize) -> Vec<f64> {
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
fn band_ldlt_rows(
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

/// "Twisted" LDLᵀ of a symmetric positive-definite band matrix: the rows above a separator
/// of `b` rows in the middle are eliminated downwards, the rows below it upwards, and the
/// separator last. In that order the two halves never couple, so the forward and backward
/// substitutions run as two independent recurrences side by side, and the latency-bound solve
/// takes about half as long as the one-sided band solve. Same results to round-off.
///
/// Elimination order: top rows 0..p (natural), bottom rows n−1 down to p+b, then the
/// separator p..p+b. `lt` holds the rows of top and separator (natural order, row-major
/// band: `lt[i·b + k−1] = L[i][i−k]`); `lb` the bottom and the separator in reversed order
/// (`lb[i'·b + k−1] = L[i'][i'−k]` with natural row n−1−i'); for separator rows only their
/// entries towards bottom rows are kept there.
pub struct TwistedLdlt {
    n: usize,
    b: usize,
    /// Top rows; the separator is rows p..p+b.
    p: usize,
    /// Bottom rows.
    nb: usize,
    lt: Vec<f64>,
    inv_dt: Vec<f64>,
    lb: Vec<f64>,
    inv_db: Vec<f64>,
}

impl TwistedLdlt {
    /// Factorises the matrix given by its upper triangle (CSC). Needs n ≥ 4b + 4.
    pub fn new(a: &SparseColMat<u32, f64>) -> Result<TwistedLdlt, NotPositiveDefinite> {
        let n = a.nrows();
        let b = BandLdlt::bandwidth(a).max(1);
        if n < 4 * b + 4 {
            return Err(NotPositiveDefinite);
        }
        let band = lower_band(a, b);
        let at = |r: usize, c: usize| -> f64 {
            let (r, c) = if r >= c { (r, c) } else { (c, r) };
            if r - c > b {
                0.0
            } else {
                band[r * (b + 1) + (r - c)]
            }
        };
        let p = (n - b) / 2;
        let nb = n - p - b;
        // Bottom in reversed order (rows i' = 0..nb), then the separator rows' entries
        // towards the bottom (i' = nb..nb+b).
        let nat = |ip: usize| n - 1 - ip;
        let (lb, db) = band_ldlt_rows(nb + b, nb, b, |i, j| at(nat(i), nat(j)))?;
        // The bottom's Schur complement on the separator: C[s1][s2] = Σ_k L[s1][k] d_k L[s2][k].
        let sep_row = |s: usize| nat(s); // reversed index of natural separator row s
        let contribution = |s1: usize, s2: usize| -> f64 {
            let (i1, i2) = (sep_row(s1), sep_row(s2));
            let lo = i1.saturating_sub(b).max(i2.saturating_sub(b));
            (lo..nb)
                .map(|k| {
                    let l1 = if i1 - k <= b {
                        lb[i1 * b + (i1 - k - 1)]
                    } else {
                        0.0
                    };
                    let l2 = if i2 - k <= b {
                        lb[i2 * b + (i2 - k - 1)]
                    } else {
                        0.0
                    };
                    l1 * db[k] * l2
                })
                .sum()
        };
        // Top and separator in natural order, the separator block reduced by the bottom.
        let (lt, dt) = band_ldlt_rows(p + b, p + b, b, |i, j| {
            if i >= p && j >= p {
                at(i, j) - contribution(i, j)
            } else {
                at(i, j)
            }
        })?;
        Ok(TwistedLdlt {
            n,
            b,
            p,
            nb,
            lt,
            inv_dt: dt.iter().map(|d| 1.0 / d).collect(),
            lb,
            inv_db: db.iter().map(|d| 1.0 / d).collect(),
        })
    }

    /// Non-zeros of the factor (band storage).
    pub fn factor_nnz(&self) -> usize {
        self.lt.len() + self.lb.len() + self.n
    }

    /// Solves A·X = B in place; `x` holds `k` columns of length n, column-major.
    pub fn solve_in_place(&self, x: &mut [f64], k: usize) {
        assert!(x.len() == self.n * k);
        match (self.b, k) {
            (5, 1) => self.solve_bk::<5, 1>(x),
            (5, 2) => self.solve_bk::<5, 2>(x),
            (5, 3) => self.solve_bk::<5, 3>(x),
            _ => {
                for c in 0..k {
                    self.solve_one(&mut x[c * self.n..(c + 1) * self.n]);
                }
            }
        }
    }

    /// One column, any bandwidth (the reference path).
    fn solve_one(&self, x: &mut [f64]) {
        let (n, b, p, nb) = (self.n, self.b, self.p, self.nb);
        let nat = |ip: usize| n - 1 - ip;
        // forward: top (natural) and bottom (reversed)
        for i in 0..p {
            for k in 1..=b.min(i) {
                x[i] -= self.lt[i * b + k - 1] * x[i - k];
            }
        }
        for ip in 0..nb {
            for k in 1..=b.min(ip) {
                x[nat(ip)] -= self.lb[ip * b + k - 1] * x[nat(ip - k)];
            }
        }
        // separator: its top/separator terms, then its bottom terms
        for s in p..p + b {
            for k in 1..=b {
                x[s] -= self.lt[s * b + k - 1] * x[s - k];
            }
            let ip = nat(s);
            for k in 1..=b {
                if ip - k < nb {
                    x[s] -= self.lb[ip * b + k - 1] * x[nat(ip - k)];
                }
            }
        }
        for (xi, d) in x[..p + b].iter_mut().zip(&self.inv_dt) {
            *xi *= d;
        }
        for (ip, d) in self.inv_db.iter().enumerate() {
            x[nat(ip)] *= d;
        }
        // backward: separator, then top (up) and bottom (down)
        for s in (p..p + b).rev() {
            for j in s + 1..p + b {
                x[s] -= self.lt[j * b + (j - s) - 1] * x[j];
            }
        }
        for i in (0..p).rev() {
            for k in 1..=b {
                x[i] -= self.lt[(i + k) * b + k - 1] * x[i + k];
            }
        }
        for ip in (0..nb).rev() {
            for k in 1..=b {
                x[nat(ip)] -= self.lb[(ip + k) * b + k - 1] * x[nat(ip + k)];
            }
        }
    }

    /// K columns, half-bandwidth B: the top and bottom recurrences interleaved row by row.
    fn solve_bk<const B: usize, const K: usize>(&self, x: &mut [f64]) {
        let (n, p, nb) = (self.n, self.p, self.nb);
        assert!(x.len() == n * K && self.b == B && p > B && nb > B);
        assert!(self.lt.len() == (p + B) * B && self.lb.len() == (nb + B) * B);
        let lt = self.lt.as_ptr();
        let lb = self.lb.as_ptr();
        let xp = x.as_mut_ptr();
        // SAFETY: indices stay inside the asserted lengths: top rows i < p+B of lt, bottom
        // rows i' < nb+B of lb (k ≤ B, with i − k ≥ 0 in the forward loops and i + k < p+B or
        // i' + k < nb+B in the backward ones), and natural rows < n of each column of x.
        unsafe {
            // forward, first B rows of each side (short rows)
            for i in 1..B {
                for c in 0..K {
                    let col = xp.add(c * n);
                    let mut s = *col.add(i);
                    let mut sb = *col.add(n - 1 - i);
                    for k in 1..=i {
                        s -= *lt.add(i * B + k - 1) * *col.add(i - k);
                        sb -= *lb.add(i * B + k - 1) * *col.add(n - 1 - (i - k));
                    }
                    *col.add(i) = s;
                    *col.add(n - 1 - i) = sb;
                }
            }
            // forward, both chains
            let common = p.min(nb);
            for i in B..common {
                let rt = lt.add(i * B);
                let rb = lb.add(i * B);
                for c in 0..K {
                    let col = xp.add(c * n);
                    let (mut ft, mut fb) = (0.0, 0.0);
                    for k in 2..=B {
                        ft += *rt.add(k - 1) * *col.add(i - k);
                        fb += *rb.add(k - 1) * *col.add(n - 1 - i + k);
                    }
                    *col.add(i) = (*col.add(i) - ft) - *rt * *col.add(i - 1);
                    let r = n - 1 - i;
                    *col.add(r) = (*col.add(r) - fb) - *rb * *col.add(r + 1);
                }
            }
            for i in common..p {
                let rt = lt.add(i * B);
                for c in 0..K {
                    let col = xp.add(c * n);
                    let mut s = *col.add(i);
                    for k in 1..=B {
                        s -= *rt.add(k - 1) * *col.add(i - k);
                    }
                    *col.add(i) = s;
                }
            }
            for i in common..nb {
                let rb = lb.add(i * B);
                for c in 0..K {
                    let col = xp.add(c * n);
                    let r = n - 1 - i;
                    let mut s = *col.add(r);
                    for k in 1..=B {
                        s -= *rb.add(k - 1) * *col.add(r + k);
                    }
                    *col.add(r) = s;
                }
            }
        }
        // separator and the diagonal: short, on the reference formulas
        let (b, p, nb) = (B, self.p, self.nb);
        for c in 0..K {
            let x = &mut x[c * n..(c + 1) * n];
            for s in p..p + b {
                for k in 1..=b {
                    x[s] -= self.lt[s * b + k - 1] * x[s - k];
                }
                let ip = n - 1 - s;
                for k in 1..=b {
                    if ip - k < nb {
                        x[s] -= self.lb[ip * b + k - 1] * x[n - 1 - (ip - k)];
                    }
                }
            }
            for (xi, d) in x[..p + b].iter_mut().zip(&self.inv_dt) {
                *xi *= d;
            }
            for (ip, d) in self.inv_db.iter().enumerate() {
                x[n - 1 - ip] *= d;
            }
            for s in (p..p + b).rev() {
                for j in s + 1..p + b {
                    x[s] -= self.lt[j * b + (j - s) - 1] * x[j];
                }
            }
        }
        // backward, both chains (from the separator outwards)
        // SAFETY: as above.
        unsafe {
            let mut i = p;
            let mut ip = nb;
            while i > 0 || ip > 0 {
                if i > 0 {
                    i -= 1;
                    for c in 0..K {
                        let col = xp.add(c * n);
                        let mut far = 0.0;
                        for k in 2..=B {
                            far += *lt.add((i + k) * B + k - 1) * *col.add(i + k);
                        }
                        *col.add(i) = (*col.add(i) - far) - *lt.add((i + 1) * B) * *col.add(i + 1);
                    }
                }
                if ip > 0 {
                    ip -= 1;
                    let r = n - 1 - ip;
                    for c in 0..K {
                        let col = xp.add(c * n);
                        let mut far = 0.0;
                        for k in 2..=B {
                            far += *lb.add((ip + k) * B + k - 1) * *col.add(r - k);
                        }
                        *col.add(r) = (*col.add(r) - far) - *lb.add((ip + 1) * B) * *col.add(r - 1);
                    }
                }
            }
        }
    }
}

/// A symmetric sparse matrix stored by its upper diagonals (DIA), so that `y = A·x` streams
/// through contiguous arrays and vectorises. The catenary's interleaved DOF order puts the
/// mass matrix on 5 upper diagonals; entries on rarely used diagonals (near the anchored ends,
/// where fixed DOFs shift the numbering) are kept as a short list instead.
pub struct Dia {
    n: usize,
    /// Offsets ≥ 0 of the stored upper diagonals.
    offsets: Vec<usize>,
    /// Per diagonal d: `diag[d][i] = A[i][i + offsets[d]]` for i < n − offset.
    diag: Vec<Vec<f64>>,
    /// Upper entries (i < j) not on a stored diagonal.
    rest: Vec<(u32, u32, f64)>,
}

impl Dia {
    /// Builds from full symmetric triplets (duplicates summed).
    pub fn new(a: &Triplets) -> Dia {
        use std::collections::BTreeMap;
        let n = a.n;
        let mut count: BTreeMap<usize, usize> = BTreeMap::new();
        for e in a.entries.iter().filter(|e| e.col >= e.row) {
            *count.entry((e.col - e.row) as usize).or_insert(0) += 1;
        }
        let offsets: Vec<usize> = count
            .iter()
            .filter(|(o, c)| **o == 0 || **c >= n / 16)
            .map(|(o, _)| *o)
            .collect();
        let mut diag: Vec<Vec<f64>> = offsets.iter().map(|o| vec![0.0; n - o]).collect();
        let mut rest: BTreeMap<(u32, u32), f64> = BTreeMap::new();
        for e in a.entries.iter().filter(|e| e.col >= e.row) {
            let off = (e.col - e.row) as usize;
            match offsets.binary_search(&off) {
                Ok(d) => diag[d][e.row as usize] += e.val,
                Err(_) => *rest.entry((e.row, e.col)).or_insert(0.0) += e.val,
            }
        }
        Dia {
            n,
            offsets,
            diag,
            rest: rest.into_iter().map(|((i, j), v)| (i, j, v)).collect(),
        }
    }

    /// Stored diagonals and remainder entries.
    pub fn shape(&self) -> (usize, usize) {
        (self.offsets.len(), self.rest.len())
    }

    /// y = A·x.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked above).
            return unsafe { self.mul_avx2(x, y) };
        }
        self.mul_portable(x, y)
    }

    /// The same loops compiled for AVX2 (same IEEE operations in the same order, so the
    /// result is bit-identical to the portable path).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn mul_avx2(&self, x: &[f64], y: &mut [f64]) {
        self.mul_portable(x, y)
    }

    #[inline(always)]
    fn mul_portable(&self, x: &[f64], y: &mut [f64]) {
        let n = self.n;
        assert!(x.len() == n && y.len() == n);
        y.iter_mut().for_each(|v| *v = 0.0);
        // Blocks of rows, so that the block of y stays in L1 while every diagonal passes.
        const BLOCK: usize = 512;
        let mut lo = 0;
        while lo < n {
            let hi = (lo + BLOCK).min(n);
            for (d, &off) in self.offsets.iter().enumerate() {
                let a = &self.diag[d];
                let m = n - off;
                // upper part: y[i] += a[i]·x[i+off], rows i < m
                let (u0, u1) = (lo, hi.min(m));
                if u0 < u1 {
                    for ((y, a), x) in y[u0..u1]
                        .iter_mut()
                        .zip(&a[u0..u1])
                        .zip(&x[u0 + off..u1 + off])
                    {
                        *y += a * x;
                    }
                }
                // lower (mirrored) part: y[i] += a[i−off]·x[i−off], rows i ≥ off
                if off > 0 {
                    let (l0, l1) = (lo.max(off), hi);
                    if l0 < l1 {
                        for ((y, a), x) in y[l0..l1]
                            .iter_mut()
                            .zip(&a[l0 - off..l1 - off])
                            .zip(&x[l0 - off..l1 - off])
                        {
                            *y += a * x;
                        }
                    }
                }
            }
            lo = hi;
        }
        for &(i, j, a) in &self.rest {
            y[i as usize] += a * x[j as usize];
            y[j as usize] += a * x[i as usize];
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
        let mut f = Factor::new(&a, 2, true).unwrap();
        let x: Vec<f64> = (0..2 * n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b = vec![0.0; 2 * n];
        t.mul(&x[..n], &mut b[..n]);
        t.mul(&x[n..], &mut b[n..]);
        f.solve_in_place(&mut b, 2);
        for i in 0..2 * n {
            assert!((b[i] - x[i]).abs() < 1e-12);
        }
    }

    /// A banded SPD matrix shaped like the catenary's (interleaved two-wire stencil,
    /// half-bandwidth 5, diagonally dominant).
    fn catenary_like(n: usize) -> Triplets {
        let mut t = Triplets::new(n);
        for i in 0..n {
            t.add_sym(i, i, 10.0 + (i % 7) as f64);
            for (off, v) in [(1, -1.5), (2, 0.7), (4, -2.0), (5, 0.3)] {
                if i + off < n {
                    t.add_sym(i, i + off, v * (1.0 + 0.01 * (i % 3) as f64));
                }
            }
        }
        t
    }

    /// The band factor against faer's sparse Cholesky on a catenary-like matrix.
    #[test]
    fn band_ldlt_matches_faer() {
        let n = 403;
        let t = catenary_like(n);
        let a = combine_upper(&[(1.0, &t)]);
        let band = BandLdlt::new(&a).unwrap();
        assert_eq!(band.bandwidth_of_factor(), 5);
        let mut f = Factor::new(&a, 3, false).unwrap();
        let b: Vec<f64> = (0..3 * n)
            .map(|i| ((i * 7919) % 113) as f64 - 50.0)
            .collect();
        let mut x1 = b.clone();
        let mut x2 = b.clone();
        band.solve_in_place(&mut x1, 3);
        f.solve_in_place(&mut x2, 3);
        for i in 0..3 * n {
            assert!((x1[i] - x2[i]).abs() < 1e-10 * (1.0 + x2[i].abs()), "{i}");
        }
        let mut r = vec![0.0; n];
        t.mul(&x1[..n], &mut r);
        for i in 0..n {
            assert!((r[i] - b[i]).abs() < 1e-9);
        }
    }

    /// The twisted factor against the one-sided band factor, for several sizes (odd and even
    /// halves) and 1–4 right-hand sides (the last through the reference path).
    #[test]
    fn twisted_ldlt_matches_band_ldlt() {
        for n in [44, 57, 403, 1000] {
            let t = catenary_like(n);
            let a = combine_upper(&[(1.0, &t)]);
            let band = BandLdlt::new(&a).unwrap();
            let tw = TwistedLdlt::new(&a).unwrap();
            for k in 1..=4 {
                let b: Vec<f64> = (0..k * n)
                    .map(|i| ((i * 7919) % 113) as f64 - 50.0)
                    .collect();
                let mut x1 = b.clone();
                let mut x2 = b.clone();
                band.solve_in_place(&mut x1, k);
                tw.solve_in_place(&mut x2, k);
                for i in 0..k * n {
                    assert!(
                        (x1[i] - x2[i]).abs() < 1e-10 * (1.0 + x1[i].abs()),
                        "n {n} k {k} row {i}: {} vs {}",
                        x1[i],
                        x2[i]
                    );
                }
            }
        }
    }

    #[test]
    fn dia_product_matches_triplets() {
        let n = 40;
        let mut a = Triplets::new(n);
        for i in 0..n {
            a.add_sym(i, i, 2.0 + i as f64);
            if i + 3 < n {
                a.add_sym(i, i + 3, 0.5 + 0.1 * i as f64);
            }
        }
        // a rare far entry goes to the remainder list
        a.add_sym(1, 30, 0.25);
        let d = Dia::new(&a);
        assert_eq!(d.shape(), (2, 1));
        let x: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut y = vec![0.0; n];
        d.mul(&x, &mut y);
        let mut yt = vec![0.0; n];
        a.mul(&x, &mut yt);
        for i in 0..n {
            assert!((y[i] - yt[i]).abs() < 1e-13);
        }
    }
}
