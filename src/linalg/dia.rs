//! The mass product by diagonals (DIA), with an AVX2 build of its loops.

use super::Triplets;

/// A symmetric sparse matrix stored by its upper diagonals (DIA), so that `y = A·x` streams
/// through contiguous arrays and vectorises. The catenary's interleaved DOF order puts the
/// mass matrix on 5 upper diagonals; entries on rarely used diagonals (near the anchored ends,
/// where fixed DOFs shift the numbering) are kept as a short list instead.
///
/// The rows are split into runs (`Segment`s), each with the diagonals that have a non-zero
/// term in its rows: on a line of several tension sections the overlaps' stations carry 8
/// DOFs and 3 more diagonals (offsets 7 to 9), which are zero on the simple stretches between
/// them, so a simple stretch walks the 5 diagonals a simple catenary walks.
///
/// Leaving a diagonal out of a row drops terms a·x with a = ±0, the only change: with x
/// finite each is ±0, and a row's sum, started at +0 and never −0 (a sum of IEEE additions
/// from +0 is −0 only if every term is −0, and +0 + −0 = +0), is unchanged by adding ±0.
/// So the product has the bits of the one over every stored diagonal whenever x is finite
/// (a non-finite x is a run that has already run away, which the monitor stops: then both
/// products hold non-finite entries, as each row's own mass term a₀·xᵢ is kept).
pub struct Dia {
    n: usize,
    /// Offsets ≥ 0 of the stored upper diagonals.
    offsets: Vec<usize>,
    /// Per diagonal d: `diag[d][i] = A[i][i + offsets[d]]` for i < n − offset.
    diag: Vec<Vec<f64>>,
    /// Upper entries (i < j) not on a stored diagonal.
    rest: Vec<(u32, u32, f64)>,
    /// The rows 0..n in runs, in order, each with its diagonals.
    segments: Vec<Segment>,
}

/// A run of rows and the stored diagonals (indices into `offsets`, increasing) that have a
/// non-zero term, upper or mirrored, in at least one of its rows.
#[derive(Clone, Debug, PartialEq)]
struct Segment {
    rows: std::ops::Range<usize>,
    diags: Vec<usize>,
}

/// Shortest run of rows a `Segment` has (shorter runs of one set of diagonals are merged
/// with a neighbour, taking the union of their diagonals), so that the per-run overhead
/// stays small against its rows.
const MIN_SEGMENT: usize = 64;

/// Interior rows summed together in registers by `Dia::mul` (eight: two AVX2 vectors of
/// accumulators).
const INTERIOR_GROUP: usize = 8;

/// Most diagonals a segment's interior rows are summed in registers with (more take the
/// diagonal-by-diagonal loop: the same sums).
const MAX_GROUPED: usize = 10;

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
        let segments = segments(n, &offsets, &diag);
        Dia {
            n,
            offsets,
            diag,
            rest: rest.into_iter().map(|((i, j), v)| (i, j, v)).collect(),
            segments,
        }
    }

    /// The same matrix with every stored diagonal over every row (one segment): the
    /// product before the segments, which the tests compare with bit for bit.
    #[cfg(test)]
    fn unsegmented(mut self) -> Dia {
        let diags = (0..self.offsets.len()).collect();
        self.segments = vec![Segment {
            rows: 0..self.n,
            diags,
        }];
        self
    }

    /// The runs of rows and their diagonals' offsets (for tests and benchmarks).
    pub fn segments(&self) -> Vec<(std::ops::Range<usize>, Vec<usize>)> {
        self.segments
            .iter()
            .map(|s| {
                let offs = s.diags.iter().map(|&d| self.offsets[d]).collect();
                (s.rows.clone(), offs)
            })
            .collect()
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

    /// Every entry of y gets, in this order: 0, then for each diagonal d of its segment (in
    /// offset order) its upper term a_d[i]·x[i+o] (if i < n − o) and its mirrored term
    /// a_d[i−o]·x[i−o] (if o > 0 and i ≥ o); then the remainder entries. Rows far enough from
    /// both ends to have every term of their segment's diagonals (`interior`) are summed in
    /// registers, eight rows at a time (one store per row instead of a load and store per
    /// diagonal); the rows near the ends run diagonal by diagonal. Both give the same IEEE
    /// operations in the same order.
    #[inline(always)]
    fn mul_portable(&self, x: &[f64], y: &mut [f64]) {
        let n = self.n;
        assert!(x.len() == n && y.len() == n);
        for seg in &self.segments {
            self.mul_segment(x, y, seg);
        }
        for &(i, j, a) in &self.rest {
            y[i as usize] += a * x[j as usize];
            y[j as usize] += a * x[i as usize];
        }
    }

    /// The diagonals' terms of one segment's rows.
    #[inline(always)]
    fn mul_segment(&self, x: &[f64], y: &mut [f64], seg: &Segment) {
        let (diags, rows) = (&seg.diags[..], seg.rows.clone());
        let far = self.far(diags);
        // interior rows: far ≤ i < n − far, a whole number of groups
        let (lo, hi) = (
            rows.start.max(far),
            rows.end.min(self.n.saturating_sub(far)),
        );
        let groups = hi.saturating_sub(lo) / INTERIOR_GROUP;
        if groups == 0 || !(1..=MAX_GROUPED).contains(&diags.len()) {
            self.mul_diagonals_by_diagonal(x, y, rows, diags);
        } else {
            let mid = lo + groups * INTERIOR_GROUP;
            self.mul_diagonals_by_diagonal(x, y, rows.start..lo, diags);
            self.mul_diagonals_interior(x, y, lo..mid, diags);
            self.mul_diagonals_by_diagonal(x, y, mid..rows.end, diags);
        }
    }

    /// Largest offset among the diagonals `diags` (indices, increasing).
    #[inline(always)]
    fn far(&self, diags: &[usize]) -> usize {
        diags.last().map_or(0, |&d| self.offsets[d])
    }

    /// The segments' parts within `rows`: each a range of rows and its diagonals.
    #[inline(always)]
    fn segments_in(
        &self,
        rows: std::ops::Range<usize>,
    ) -> impl Iterator<Item = (std::ops::Range<usize>, &[usize])> + '_ {
        let from = self.segments.partition_point(|s| s.rows.end <= rows.start);
        self.segments[from..]
            .iter()
            .take_while(move |s| s.rows.start < rows.end)
            .map(move |s| {
                let r = s.rows.start.max(rows.start)..s.rows.end.min(rows.end);
                (r, &s.diags[..])
            })
    }

    /// The terms of the diagonals `diags` in the rows `rows`, diagonal by diagonal (any
    /// rows).
    #[inline(always)]
    fn mul_diagonals_by_diagonal(
        &self,
        x: &[f64],
        y: &mut [f64],
        rows: std::ops::Range<usize>,
        diags: &[usize],
    ) {
        let n = self.n;
        y[rows.clone()].iter_mut().for_each(|v| *v = 0.0);
        // Blocks of rows, so that the block of y stays in L1 while every diagonal passes.
        const BLOCK: usize = 512;
        let mut lo = rows.start;
        while lo < rows.end {
            let hi = (lo + BLOCK).min(rows.end);
            for &d in diags {
                let (a, off) = (&self.diag[d], self.offsets[d]);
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

    /// The terms of interior rows (every term of `diags` present: their largest offset
    /// ≤ i < n − it), `G` rows per group summed in registers; the number of diagonals is a
    /// constant (`D`: a simple catenary's 5, an overlap's 8), so the loop over them unrolls.
    #[inline(always)]
    fn mul_diagonals_interior(
        &self,
        x: &[f64],
        y: &mut [f64],
        rows: std::ops::Range<usize>,
        diags: &[usize],
    ) {
        macro_rules! by_count {
            ($($d:literal)*) => {
                match diags.len() {
                    $($d => self.interior_d::<$d>(x, y, rows, diags),)*
                    _ => self.mul_diagonals_by_diagonal(x, y, rows, diags),
                }
            };
        }
        by_count!(1 2 3 4 5 6 7 8 9 10)
    }

    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn interior_d<const D: usize>(
        &self,
        x: &[f64],
        y: &mut [f64],
        rows: std::ops::Range<usize>,
        diags: &[usize],
    ) {
        const G: usize = INTERIOR_GROUP;
        let (lo, hi) = (rows.start, rows.end);
        let far = self.far(diags);
        assert!(diags.len() == D && lo >= far && hi + far <= self.n);
        assert!((hi - lo) % G == 0);
        let offsets: [usize; D] = std::array::from_fn(|d| self.offsets[diags[d]]);
        let diag: [&[f64]; D] = std::array::from_fn(|d| &self.diag[diags[d]][..]);
        // per diagonal, the slices of its upper and mirrored terms over `rows`
        let up_a: [&[f64]; D] = std::array::from_fn(|d| &diag[d][lo..hi]);
        let up_x: [&[f64]; D] = std::array::from_fn(|d| &x[lo + offsets[d]..hi + offsets[d]]);
        let dn_a: [&[f64]; D] = std::array::from_fn(|d| &diag[d][lo - offsets[d]..hi - offsets[d]]);
        let dn_x: [&[f64]; D] = std::array::from_fn(|d| &x[lo - offsets[d]..hi - offsets[d]]);
        let mirrored: [bool; D] = std::array::from_fn(|d| offsets[d] > 0);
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
        for (rows, diags) in self.segments_in(rows) {
            for i in rows {
                let yr = &mut y[i * ys..i * ys + k];
                yr.iter_mut().for_each(|v| *v = 0.0);
                for &d in diags {
                    let (a, off) = (&self.diag[d], self.offsets[d]);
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
        for (rows, diags) in self.segments_in(rows) {
            self.mul_rows_segment_k::<K>(x, y, ys, rows, diags);
        }
    }

    /// `mul_rows_diagonals_k` over rows of one segment, whose diagonals are `diags`.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn mul_rows_segment_k<const K: usize>(
        &self,
        x: &[[f64; K]],
        y: &mut [f64],
        ys: usize,
        rows: std::ops::Range<usize>,
        diags: &[usize],
    ) {
        let n = self.n;
        // Interior rows (every diagonal reaches both ways) R at a time: the sums of one
        // row are a chain of dependent adds, so R rows side by side keep the adders busy.
        // Each row still adds its terms in the order of the one-row loop below.
        const R: usize = 4;
        let far = self.far(diags);
        let (lo, hi) = (rows.start.max(far), rows.end.min(n.saturating_sub(far)));
        // the whole run of interior groups at once for 3 to 8 diagonals (a simple
        // catenary's 5, an overlap's 8); other counts take the one-row loop, the same sums
        let grouped = (3..=8).contains(&diags.len());
        let mut i = rows.start;
        while i < rows.end {
            if grouped && i >= lo && i + R <= hi {
                let end = i + (hi - i) / R * R;
                match diags.len() {
                    8 => self.interior_rows_d::<8, K>(x, y, ys, i..end, diags),
                    7 => self.interior_rows_d::<7, K>(x, y, ys, i..end, diags),
                    6 => self.interior_rows_d::<6, K>(x, y, ys, i..end, diags),
                    5 => self.interior_rows_d::<5, K>(x, y, ys, i..end, diags),
                    4 => self.interior_rows_d::<4, K>(x, y, ys, i..end, diags),
                    _ => self.interior_rows_d::<3, K>(x, y, ys, i..end, diags),
                }
                i = end;
                continue;
            }
            let mut acc = [0.0; K];
            for &d in diags {
                let (a, off) = (&self.diag[d], self.offsets[d]);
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
    /// groups, every diagonal reaching both ways), with the `D` diagonals `diags`: each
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
        diags: &[usize],
    ) {
        const R: usize = 4;
        let far = self.far(diags);
        assert!(diags.len() == D && rows.start >= far && rows.end + far <= self.n);
        assert!((rows.end - rows.start).is_multiple_of(R) && y.len() >= rows.end * ys && K <= ys);
        let offsets: [usize; D] = std::array::from_fn(|d| self.offsets[diags[d]]);
        let diag: [&[f64]; D] = std::array::from_fn(|d| &self.diag[diags[d]][..]);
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

/// The rows 0..n in runs of one set of diagonals: row i takes diagonal d (offset o) when
/// a_d[i] ≠ 0 (i < n − o) or a_d[i − o] ≠ 0 (i ≥ o > 0); the main diagonal always. Runs
/// shorter than `MIN_SEGMENT` are gathered with their short neighbours into one segment
/// of their diagonals' union (a term of a diagonal kept where it is zero is the product
/// over every diagonal's own term: nothing changes but the work).
fn segments(n: usize, offsets: &[usize], diag: &[Vec<f64>]) -> Vec<Segment> {
    if n == 0 {
        return Vec::new();
    }
    if offsets.len() > 64 {
        let diags = (0..offsets.len()).collect();
        return vec![Segment { rows: 0..n, diags }];
    }
    let mask_of = |i: usize| -> u64 {
        let mut m = 0u64;
        for (d, &o) in offsets.iter().enumerate() {
            let up = i + o < n && diag[d][i] != 0.0;
            let down = o > 0 && i >= o && diag[d][i - o] != 0.0;
            if o == 0 || up || down {
                m |= 1 << d;
            }
        }
        m
    };
    // runs of rows with one mask
    let mut runs: Vec<(usize, usize, u64)> = Vec::new();
    for i in 0..n {
        let m = mask_of(i);
        match runs.last_mut() {
            Some(r) if r.2 == m => r.1 = i + 1,
            _ => runs.push((i, i + 1, m)),
        }
    }
    // consecutive short runs gathered until they reach MIN_SEGMENT rows
    let mut merged: Vec<(usize, usize, u64)> = Vec::new();
    let mut open = false; // whether the last merged run is a gathering of short runs
    for r in runs {
        let short = r.1 - r.0 < MIN_SEGMENT;
        match merged.last_mut() {
            Some(last) if short && open => {
                last.1 = r.1;
                last.2 |= r.2;
                open = last.1 - last.0 < MIN_SEGMENT;
            }
            _ => {
                merged.push(r);
                open = short;
            }
        }
    }
    merged
        .into_iter()
        .map(|(a, b, m)| Segment {
            rows: a..b,
            diags: (0..offsets.len()).filter(|d| m & (1 << d) != 0).collect(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mass-like matrix shaped like a line of three tension sections: stations of 4 DOFs
    /// (a beam element couples offsets 1, 3, 4, 5) except in rows `wide` (an overlap's
    /// stations of 8 DOFs: offsets 1, 7, 8, 9), plus a few far entries for the remainder
    /// list; entries that vary from row to row, all of one sign per diagonal.
    fn overlap_like(n: usize, wide: std::ops::Range<usize>) -> Triplets {
        let mut t = Triplets::new(n);
        for i in 0..n {
            t.add_sym(i, i, 3.0 + (i % 5) as f64 * 0.25);
            let offs: &[usize] = if wide.contains(&i) {
                &[1, 7, 8, 9]
            } else {
                &[1, 3, 4, 5]
            };
            for &o in offs {
                if i + o < n {
                    t.add_sym(i, i + o, 0.1 * o as f64 + 0.01 * (i % 11) as f64);
                }
            }
        }
        t.add_sym(2, 40, 0.125);
        t.add_sym(n / 2, n / 2 + 23, -0.25);
        t
    }

    fn test_vector(n: usize, seed: f64) -> Vec<f64> {
        (0..n).map(|i| (i as f64 * seed).sin() + 0.1).collect()
    }

    /// On a matrix banded 9 in a middle stretch and 5 elsewhere: the simple stretches
    /// walk only their 5 diagonals (the wide ones are left out there), the product equals
    /// the plain triplet product to round-off, and it has the bits of the product over
    /// every diagonal everywhere, single and row-major (1 and 3 lanes, either layout).
    /// Fails if a segment drops a non-zero term, or reorders a row's sum.
    #[test]
    fn segments_keep_the_bits_of_the_product_over_every_diagonal() {
        for (n, wide) in [
            (1000, 300..420),
            (2000, 0..150),
            (2003, 1800..2003),
            (97, 40..60),
        ] {
            let t = overlap_like(n, wide.clone());
            let d = Dia::new(&t);
            let segs = d.segments();
            assert_eq!(segs.first().map(|s| s.0.start), Some(0), "n {n}");
            assert_eq!(segs.last().map(|s| s.0.end), Some(n), "n {n}");
            assert!(
                segs.windows(2).all(|w| w[0].0.end == w[1].0.start),
                "n {n}: contiguous"
            );
            if n >= 1000 {
                // a row far from the wide stretch sits in a segment of the 5 diagonals
                let far_row = if wide.start > n / 2 { 10 } else { n - 10 };
                let s = segs.iter().find(|s| s.0.contains(&far_row)).unwrap();
                assert_eq!(s.1, vec![0, 1, 3, 4, 5], "n {n}: simple stretch");
                let mid = (wide.start + wide.end) / 2;
                let s = segs.iter().find(|s| s.0.contains(&mid)).unwrap();
                assert!(s.1.contains(&9) && !s.1.contains(&3), "n {n}: {:?}", s.1);
            }
            let all = Dia::new(&t).unsegmented();
            let x = test_vector(n, 0.37);
            let (mut y, mut y_all, mut y_t) = (vec![f64::NAN; n], vec![f64::NAN; n], vec![0.0; n]);
            d.mul(&x, &mut y);
            all.mul(&x, &mut y_all);
            t.mul(&x, &mut y_t);
            for i in 0..n {
                assert_eq!(y[i].to_bits(), y_all[i].to_bits(), "n {n} row {i}");
                assert!(
                    (y[i] - y_t[i]).abs() < 1e-12 * (1.0 + y_t[i].abs()),
                    "n {n} row {i}"
                );
            }
            // row-major, 3 lanes of stride 4, and the fixed-lane kernel of the batches
            let (k, s) = (3, 4);
            let xr: Vec<f64> = test_vector(n * s, 0.11);
            let mut yr = vec![f64::NAN; n * s];
            d.mul_rows(&xr, s, &mut yr, s, k);
            let xk: Vec<[f64; 3]> = (0..n)
                .map(|i| [xr[i * s], xr[i * s + 1], xr[i * s + 2]])
                .collect();
            let mut yk = vec![f64::NAN; n * s];
            d.mul_rows_diagonals_k::<3>(&xk, &mut yk, s, 0..n / 3);
            d.mul_rows_diagonals_k::<3>(&xk, &mut yk, s, n / 3..n);
            d.mul_rows_rest(&xr, s, &mut yk, s, k);
            for l in 0..k {
                let xl: Vec<f64> = (0..n).map(|i| xr[i * s + l]).collect();
                let mut yl = vec![0.0; n];
                all.mul(&xl, &mut yl);
                for i in 0..n {
                    assert_eq!(
                        yr[i * s + l].to_bits(),
                        yl[i].to_bits(),
                        "rows n {n} l {l} i {i}"
                    );
                    assert_eq!(
                        yk[i * s + l].to_bits(),
                        yl[i].to_bits(),
                        "k n {n} l {l} i {i}"
                    );
                }
            }
        }
    }

    /// A matrix on one set of diagonals everywhere (a simple catenary's) is one segment.
    #[test]
    fn a_uniform_band_is_one_segment() {
        let n = 500;
        let t = overlap_like(n, 0..0);
        let d = Dia::new(&t);
        assert_eq!(d.segments(), vec![(0..n, vec![0, 1, 3, 4, 5])]);
    }
}
