//! The mass product by diagonals (DIA), with an AVX2 build of its loops.

use super::Triplets;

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

/// Interior rows summed together in registers by `Dia::mul` (eight: two AVX2 vectors of
/// accumulators).
const INTERIOR_GROUP: usize = 8;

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

    /// Every entry of y gets, in this order: 0, then for each stored diagonal d (in offset
    /// order) its upper term a_d[i]·x[i+o] (if i < n − o) and its mirrored term
    /// a_d[i−o]·x[i−o] (if o > 0 and i ≥ o); then the remainder entries. Rows far enough from
    /// both ends to have every term (`interior`) are summed in registers, eight rows at a time
    /// (one store per row instead of a load and store per diagonal); the rows near the ends
    /// run diagonal by diagonal. Both give the same IEEE operations in the same order.
    #[inline(always)]
    fn mul_portable(&self, x: &[f64], y: &mut [f64]) {
        let n = self.n;
        assert!(x.len() == n && y.len() == n);
        let max_off = self.max_offset();
        // interior rows: max_off ≤ i < n − max_off, a whole number of groups
        let groups = n.saturating_sub(2 * max_off) / INTERIOR_GROUP;
        if groups == 0 {
            self.mul_diagonals_by_diagonal(x, y, 0..n);
        } else {
            let (lo, hi) = (max_off, max_off + groups * INTERIOR_GROUP);
            self.mul_diagonals_by_diagonal(x, y, 0..lo);
            self.mul_diagonals_interior(x, y, lo..hi);
            self.mul_diagonals_by_diagonal(x, y, hi..n);
        }
        for &(i, j, a) in &self.rest {
            y[i as usize] += a * x[j as usize];
            y[j as usize] += a * x[i as usize];
        }
    }

    /// The diagonals' terms of the rows in `rows`, diagonal by diagonal (any rows).
    #[inline(always)]
    fn mul_diagonals_by_diagonal(&self, x: &[f64], y: &mut [f64], rows: std::ops::Range<usize>) {
        let n = self.n;
        y[rows.clone()].iter_mut().for_each(|v| *v = 0.0);
        // Blocks of rows, so that the block of y stays in L1 while every diagonal passes.
        const BLOCK: usize = 512;
        let mut lo = rows.start;
        while lo < rows.end {
            let hi = (lo + BLOCK).min(rows.end);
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
    }

    /// The diagonals' terms of interior rows (every term present: max offset ≤ i and
    /// i < n − max offset), `G` rows per group summed in registers; the number of stored
    /// diagonals is a constant (`D`, the catenary's 5), so the loop over them unrolls.
    #[inline(always)]
    fn mul_diagonals_interior(&self, x: &[f64], y: &mut [f64], rows: std::ops::Range<usize>) {
        match self.offsets.len() {
            5 => self.interior_d::<5>(x, y, rows),
            4 => self.interior_d::<4>(x, y, rows),
            3 => self.interior_d::<3>(x, y, rows),
            _ => self.mul_diagonals_by_diagonal(x, y, rows),
        }
    }

    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn interior_d<const D: usize>(&self, x: &[f64], y: &mut [f64], rows: std::ops::Range<usize>) {
        const G: usize = INTERIOR_GROUP;
        let (lo, hi) = (rows.start, rows.end);
        let max_off = self.max_offset();
        assert!(self.offsets.len() == D && lo >= max_off && hi + max_off <= self.n);
        assert!((hi - lo) % G == 0);
        // per diagonal, the slices of its upper and mirrored terms over `rows`
        let up_a: [&[f64]; D] = std::array::from_fn(|d| &self.diag[d][lo..hi]);
        let up_x: [&[f64]; D] =
            std::array::from_fn(|d| &x[lo + self.offsets[d]..hi + self.offsets[d]]);
        let dn_a: [&[f64]; D] =
            std::array::from_fn(|d| &self.diag[d][lo - self.offsets[d]..hi - self.offsets[d]]);
        let dn_x: [&[f64]; D] =
            std::array::from_fn(|d| &x[lo - self.offsets[d]..hi - self.offsets[d]]);
        let mirrored: [bool; D] = std::array::from_fn(|d| self.offsets[d] > 0);
        for (g, out) in y[lo..hi].as_chunks_mut::<G>().0.iter_mut().enumerate() {
            let at = g * G;
            let mut acc = [0.0f64; G];
            for d in 0..D {
                let (a, xv) = (&up_a[d][at..at + G], &up_x[d][at..at + G]);
                for l in 0..G {
                    acc[l] += a[l] * xv[l];
                }
                if mirrored[d] {
                    let (a, xv) = (&dn_a[d][at..at + G], &dn_x[d][at..at + G]);
                    for l in 0..G {
                        acc[l] += a[l] * xv[l];
                    }
                }
            }
            *out = acc;
        }
    }

    /// Largest stored diagonal offset.
    pub fn max_offset(&self) -> usize {
        self.offsets.last().copied().unwrap_or(0)
    }

    /// Rows touched by the remainder list (both ends of each entry).
    pub fn rest_rows(&self) -> impl Iterator<Item = usize> + '_ {
        self.rest
            .iter()
            .flat_map(|&(i, j, _)| [i as usize, j as usize])
    }

    /// y = A·x for `k` vectors stored row-major: entry i of vector l at `x[i·xs + l]` and
    /// `y[i·ys + l]` (strides ≥ k; the other entries of a y row are left alone). Each entry
    /// gets the arithmetic of [`Dia::mul`] in the same order, so every vector's product equals,
    /// bit for bit, its product alone; one pass over the diagonals serves all vectors.
    pub fn mul_rows(&self, x: &[f64], xs: usize, y: &mut [f64], ys: usize, k: usize) {
        self.mul_rows_diagonals(x, xs, y, ys, k, 0..self.n);
        self.mul_rows_rest(x, xs, y, ys, k);
    }

    /// The stored diagonals' part of `mul_rows` for the rows in `rows` (they are set, not
    /// added to); it reads x at rows up to `max_offset` either side of them.
    #[inline(always)]
    pub fn mul_rows_diagonals(
        &self,
        x: &[f64],
        xs: usize,
        y: &mut [f64],
        ys: usize,
        k: usize,
        rows: std::ops::Range<usize>,
    ) {
        let n = self.n;
        assert!(k <= xs && k <= ys && x.len() >= n * xs && y.len() >= n * ys && rows.end <= n);
        for i in rows {
            let yr = &mut y[i * ys..i * ys + k];
            yr.iter_mut().for_each(|v| *v = 0.0);
            for (d, &off) in self.offsets.iter().enumerate() {
                let a = &self.diag[d];
                if i < n - off {
                    let ai = a[i];
                    let j = i + off;
                    for (y, x) in yr.iter_mut().zip(&x[j * xs..j * xs + k]) {
                        *y += ai * x;
                    }
                }
                if off > 0 && i >= off {
                    let j = i - off;
                    let aj = a[j];
                    for (y, x) in yr.iter_mut().zip(&x[j * xs..j * xs + k]) {
                        *y += aj * x;
                    }
                }
            }
        }
    }

    /// As `mul_rows_diagonals` for x of K lanes per row (`x[i]` = row i) into the first K
    /// entries of rows of y of stride `ys`: fixed-length rows, so each row operation is a
    /// vector operation. The same arithmetic, in the same order.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub fn mul_rows_diagonals_k<const K: usize>(
        &self,
        x: &[[f64; K]],
        y: &mut [f64],
        ys: usize,
        rows: std::ops::Range<usize>,
    ) {
        let n = self.n;
        assert!(K <= ys && x.len() == n && y.len() >= n * ys && rows.end <= n);
        // Interior rows (every diagonal reaches both ways) R at a time: the sums of one
        // row are a chain of dependent adds, so R rows side by side keep the adders busy.
        // Each row still adds its terms in the order of the one-row loop below.
        const R: usize = 4;
        let far = self.max_offset();
        let (lo, hi) = (rows.start.max(far), rows.end.min(n.saturating_sub(far)));
        let mut i = rows.start;
        while i < rows.end {
            // the whole run of interior groups at once (for 3 to 5 stored diagonals, the
            // catenary's 5; other matrices take the one-row loop below, the same sums)
            let grouped = (3..=5).contains(&self.offsets.len());
            if grouped && i >= lo && i + R <= hi {
                let end = i + (hi - i) / R * R;
                match self.offsets.len() {
                    5 => self.interior_rows_d::<5, K>(x, y, ys, i..end),
                    4 => self.interior_rows_d::<4, K>(x, y, ys, i..end),
                    _ => self.interior_rows_d::<3, K>(x, y, ys, i..end),
                }
                i = end;
                continue;
            }
            let mut acc = [0.0; K];
            for (d, &off) in self.offsets.iter().enumerate() {
                let a = &self.diag[d];
                if i < n - off {
                    let (ai, xr) = (a[i], &x[i + off]);
                    for l in 0..K {
                        acc[l] += ai * xr[l];
                    }
                }
                if off > 0 && i >= off {
                    let (aj, xr) = (a[i - off], &x[i - off]);
                    for l in 0..K {
                        acc[l] += aj * xr[l];
                    }
                }
            }
            y[i * ys..i * ys + K].copy_from_slice(&acc);
            i += 1;
        }
    }

    /// Interior rows of `mul_rows_diagonals_k` in groups of 4 (`rows` a whole number of
    /// groups, every diagonal reaching both ways), with `D` stored diagonals: each
    /// diagonal's four slices are taken once per group (one bounds check each, not one per
    /// term), in the order of the one-row loop.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn interior_rows_d<const D: usize, const K: usize>(
        &self,
        x: &[[f64; K]],
        y: &mut [f64],
        ys: usize,
        rows: std::ops::Range<usize>,
    ) {
        const R: usize = 4;
        let far = self.max_offset();
        assert!(self.offsets.len() == D && rows.start >= far && rows.end + far <= self.n);
        assert!((rows.end - rows.start).is_multiple_of(R) && y.len() >= rows.end * ys && K <= ys);
        let offsets: [usize; D] = std::array::from_fn(|d| self.offsets[d]);
        let diag: [&[f64]; D] = std::array::from_fn(|d| &self.diag[d][..]);
        for i in rows.step_by(R) {
            let mut acc = [[0.0; K]; R];
            for d in 0..D {
                let off = offsets[d];
                let (a_up, x_up): (&[f64; R], &[[f64; K]; R]) = (
                    diag[d][i..i + R].try_into().expect("interior"),
                    x[i + off..i + off + R].try_into().expect("interior"),
                );
                for r in 0..R {
                    for l in 0..K {
                        acc[r][l] += a_up[r] * x_up[r][l];
                    }
                }
                if off > 0 {
                    let (a_dn, x_dn): (&[f64; R], &[[f64; K]; R]) = (
                        diag[d][i - off..i - off + R].try_into().expect("interior"),
                        x[i - off..i - off + R].try_into().expect("interior"),
                    );
                    for r in 0..R {
                        for l in 0..K {
                            acc[r][l] += a_dn[r] * x_dn[r][l];
                        }
                    }
                }
            }
            for r in 0..R {
                y[(i + r) * ys..(i + r) * ys + K].copy_from_slice(&acc[r]);
            }
        }
    }

    /// The remainder list's part of `mul_rows` (added, after the diagonals of every row).
    pub fn mul_rows_rest(&self, x: &[f64], xs: usize, y: &mut [f64], ys: usize, k: usize) {
        for &(i, j, a) in &self.rest {
            let (i, j) = (i as usize, j as usize);
            for l in 0..k {
                y[i * ys + l] += a * x[j * xs + l];
                y[j * ys + l] += a * x[i * xs + l];
            }
        }
    }
}
