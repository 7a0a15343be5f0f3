//! The twisted band LDLᵀ: both halves eliminated towards a middle separator.

use super::NotPositiveDefinite;
use super::band::{BandLdlt, band_ldlt_rows, lower_band};
use faer::sparse::SparseColMat;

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

impl TwistedLdlt {
    /// Widest block [`TwistedLdlt::solve_rows`] takes.
    pub const MAX_ROW_WIDTH: usize = 16;

    /// Solves A·X = B in place for `w` columns stored **row-major** (`x[i·w + c]`: row i of
    /// column c), so that each row operation is one vector operation over the columns (the
    /// lanes of a lock-step batch). Every column gets exactly the arithmetic of
    /// [`TwistedLdlt::solve_in_place`] (the half-bandwidth-5 kernel), so a column solved here
    /// equals, bit for bit, the same column solved alone. Returns false (x untouched) for
    /// another half-bandwidth or `w` beyond [`TwistedLdlt::MAX_ROW_WIDTH`].
    pub fn solve_rows(&self, x: &mut [f64], w: usize) -> bool {
        assert!(x.len() == self.n * w);
        macro_rules! widths {
            ($($k:literal)*) => {
                match w {
                    $($k => self.solve_rows_w::<5, $k>(x),)*
                    _ => return false,
                }
            };
        }
        if self.b != 5 {
            return false;
        }
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked above).
            return unsafe { self.solve_rows_avx2(x, w) };
        }
        widths!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);
        true
    }

    /// The same dispatch compiled for AVX2 (the same IEEE operations in the same order).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn solve_rows_avx2(&self, x: &mut [f64], w: usize) -> bool {
        macro_rules! widths {
            ($($k:literal)*) => {
                match w {
                    $($k => self.solve_rows_w::<5, $k>(x),)*
                    _ => return false,
                }
            };
        }
        widths!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);
        true
    }

    /// Row-major kernel: the formulas of `solve_bk`, each row a `[f64; W]`.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn solve_rows_w<const B: usize, const W: usize>(&self, x: &mut [f64]) {
        let (n, p, nb) = (self.n, self.p, self.nb);
        assert!(self.b == B && p > B && nb > B);
        assert!(self.lt.len() == (p + B) * B && self.lb.len() == (nb + B) * B);
        let (rows, tail) = x.as_chunks_mut::<W>();
        assert!(tail.is_empty() && rows.len() == n);
        let (lt, lb) = (&self.lt[..], &self.lb[..]);
        // forward, first B rows of each side (short rows)
        for i in 1..B {
            let mut s = rows[i];
            let mut sb = rows[n - 1 - i];
            for k in 1..=i {
                let (l, m) = (lt[i * B + k - 1], lb[i * B + k - 1]);
                let (a, b) = (rows[i - k], rows[n - 1 - (i - k)]);
                for c in 0..W {
                    s[c] -= l * a[c];
                    sb[c] -= m * b[c];
                }
            }
            rows[i] = s;
            rows[n - 1 - i] = sb;
        }
        // forward, both chains
        let common = p.min(nb);
        for i in B..common {
            let rt = &lt[i * B..i * B + B];
            let rb = &lb[i * B..i * B + B];
            let r = n - 1 - i;
            let (mut ft, mut fb) = ([0.0; W], [0.0; W]);
            for k in 2..=B {
                let (a, b) = (rows[i - k], rows[r + k]);
                for c in 0..W {
                    ft[c] += rt[k - 1] * a[c];
                    fb[c] += rb[k - 1] * b[c];
                }
            }
            let (mut xt, prev_t) = (rows[i], rows[i - 1]);
            let (mut xb, prev_b) = (rows[r], rows[r + 1]);
            for c in 0..W {
                xt[c] = (xt[c] - ft[c]) - rt[0] * prev_t[c];
                xb[c] = (xb[c] - fb[c]) - rb[0] * prev_b[c];
            }
            rows[i] = xt;
            rows[r] = xb;
        }
        for i in common..p {
            let mut s = rows[i];
            for k in 1..=B {
                let (l, a) = (lt[i * B + k - 1], rows[i - k]);
                for c in 0..W {
                    s[c] -= l * a[c];
                }
            }
            rows[i] = s;
        }
        for i in common..nb {
            let r = n - 1 - i;
            let mut s = rows[r];
            for k in 1..=B {
                let (l, a) = (lb[i * B + k - 1], rows[r + k]);
                for c in 0..W {
                    s[c] -= l * a[c];
                }
            }
            rows[r] = s;
        }
        // separator and the diagonal
        let b = B;
        for s in p..p + b {
            let mut v = rows[s];
            for k in 1..=b {
                let (l, a) = (lt[s * b + k - 1], rows[s - k]);
                for c in 0..W {
                    v[c] -= l * a[c];
                }
            }
            let ip = n - 1 - s;
            for k in 1..=b {
                if ip - k < nb {
                    let (l, a) = (lb[ip * b + k - 1], rows[n - 1 - (ip - k)]);
                    for c in 0..W {
                        v[c] -= l * a[c];
                    }
                }
            }
            rows[s] = v;
        }
        for (row, d) in rows[..p + b].iter_mut().zip(&self.inv_dt) {
            for v in row.iter_mut() {
                *v *= d;
            }
        }
        for (ip, d) in self.inv_db.iter().enumerate() {
            for v in rows[n - 1 - ip].iter_mut() {
                *v *= d;
            }
        }
        for s in (p..p + b).rev() {
            let mut v = rows[s];
            for j in s + 1..p + b {
                let (l, a) = (lt[j * b + (j - s) - 1], rows[j]);
                for c in 0..W {
                    v[c] -= l * a[c];
                }
            }
            rows[s] = v;
        }
        // backward, both chains (from the separator outwards)
        let mut i = p;
        let mut ip = nb;
        while i > 0 || ip > 0 {
            if i > 0 {
                i -= 1;
                let mut far = [0.0; W];
                for k in 2..=B {
                    let (l, a) = (lt[(i + k) * B + k - 1], rows[i + k]);
                    for c in 0..W {
                        far[c] += l * a[c];
                    }
                }
                let (mut v, next, l1) = (rows[i], rows[i + 1], lt[(i + 1) * B]);
                for c in 0..W {
                    v[c] = (v[c] - far[c]) - l1 * next[c];
                }
                rows[i] = v;
            }
            if ip > 0 {
                ip -= 1;
                let r = n - 1 - ip;
                let mut far = [0.0; W];
                for k in 2..=B {
                    let (l, a) = (lb[(ip + k) * B + k - 1], rows[r - k]);
                    for c in 0..W {
                        far[c] += l * a[c];
                    }
                }
                let (mut v, next, l1) = (rows[r], rows[r - 1], lb[(ip + 1) * B]);
                for c in 0..W {
                    v[c] = (v[c] - far[c]) - l1 * next[c];
                }
                rows[r] = v;
            }
        }
    }
}
