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
