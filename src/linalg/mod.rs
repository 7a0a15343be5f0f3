//! Sparse linear algebra for the catenary, one concern per file: symmetric assembly from
//! triplets (here); faer's sparse Cholesky with its scratch memory (`sparse`); the band LDLᵀ
//! in the interleaved DOF order (`band`) and its twisted variant that runs two recurrences side
//! by side (`twisted`); the mass product by diagonals (`dia`); the fixed factor the time
//! steppers solve with and the loads they solve for (`solver`); the flush-to-zero guard the
//! kernels run under (`ftz`). Every factor is computed once and solves in place without
//! allocating.

mod band;
mod dia;
mod ftz;
mod solver;
mod sparse;
mod twisted;

pub use ftz::{FlushDenormals, flush_denormals};
pub use solver::Load4;
pub(crate) use solver::{Solver, place_load};

pub use band::BandLdlt;
pub use dia::Dia;
pub use sparse::Factor;
pub use twisted::TwistedLdlt;

use faer::sparse::{SparseColMat, Triplet};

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

#[cfg(test)]
pub(crate) mod tests {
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
    pub(crate) fn catenary_like(n: usize) -> Triplets {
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

    /// The twisted factor of `catenary_like(n)` made mass-dominated, as K_eff is at a run's
    /// time step (its columns decay fast along the line).
    pub(crate) fn mass_dominated_twisted(n: usize) -> TwistedLdlt {
        let mut t = catenary_like(n);
        for i in 0..n {
            t.add_sym(i, i, 2000.0);
        }
        TwistedLdlt::new(&combine_upper(&[(1.0, &t)])).unwrap()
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

    /// A load's column solved over its non-zero rows only equals the full solve bit for
    /// bit (flush-to-zero on, as in a run), everywhere; it gives up near the separator and
    /// the ends, where the full solve's other formulas apply.
    #[test]
    fn local_column_solve_is_bitwise_the_full_solve() {
        std::thread::spawn(|| {
            let _ftz = crate::linalg::flush_denormals();
            let n = 4001;
            let tw = mass_dominated_twisted(n);
            let mut solved = 0;
            for first in [
                0, 3, 5, 6, 40, 700, 1500, 1900, 1990, 2000, 2010, 2100, 3300, 3990, 3996,
            ] {
                let dofs = [first, first + 1, first + 3, first + 4];
                let mut full = vec![0.0; n];
                for (m, &d) in dofs.iter().enumerate() {
                    full[d] += [0.3, -0.02, 0.7, 0.05][m];
                }
                let mut local = full.clone();
                tw.solve_in_place(&mut full, 1);
                // the separator is rows 1998..2003; a column decays to +0 within ≈ 460 rows
                let far_inside = first >= 5 && first + 4 <= n - 6;
                let far_from_middle = first + 4 + 500 < 1998 || first > 2003 + 500;
                let Some((lo, hi)) = tw.solve_local(&mut local, first, first + 4) else {
                    assert!(
                        !(far_inside && far_from_middle),
                        "load at {first} not solved"
                    );
                    continue;
                };
                assert!(far_inside, "load at {first} needs the short rows");
                solved += 1;
                assert!(
                    lo <= first && hi > first + 4 && hi - lo < n / 2,
                    "{first}: {lo}..{hi}"
                );
                for i in 0..n {
                    assert_eq!(
                        full[i].to_bits(),
                        local[i].to_bits(),
                        "load at {first}, row {i}"
                    );
                }
            }
            // the loop asserted those far from the separator and the ends; count them again
            // so that a loop that skipped everything fails too
            assert!(
                solved >= 6,
                "{solved} loads solved locally (5, 6, 40, 700, 3300, 3990 must be)"
            );
            // next to the separator (rows near n/2) and the ends: the full solve is needed
            let mut x = vec![0.0; n];
            x[1999] = 1.0;
            assert!(tw.solve_local(&mut x, 1999, 1999).is_none());
            let mut x = vec![0.0; n];
            x[2] = 1.0;
            assert!(tw.solve_local(&mut x, 2, 2).is_none());
        })
        .join()
        .unwrap();
    }

    /// The single-vector product (interior rows summed in registers, the ends diagonal by
    /// diagonal) gives the bits of the row-major product of the batch (which sums every row
    /// in the same order), and matches the triplets to round-off; n around the group size
    /// and the end zones.
    #[test]
    fn dia_product_is_bitwise_the_row_major_product() {
        for n in [9, 12, 13, 14, 15, 16, 57, 403, 404] {
            let mut a = catenary_like(n);
            if n > 30 {
                a.add_sym(2, 29, 0.125);
            }
            let d = Dia::new(&a);
            let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() + 0.1).collect();
            let mut y = vec![f64::NAN; n];
            d.mul(&x, &mut y);
            let mut yr = vec![f64::NAN; n];
            d.mul_rows(&x, 1, &mut yr, 1, 1);
            let mut yt = vec![0.0; n];
            a.mul(&x, &mut yt);
            for i in 0..n {
                assert_eq!(y[i].to_bits(), yr[i].to_bits(), "n {n} row {i}");
                assert!((y[i] - yt[i]).abs() < 1e-12, "n {n} row {i}");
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

    /// The row-major multi-column solve gives every column exactly the bits of the same
    /// column solved alone (the lanes of a lock-step batch rely on it), for 1–16 columns,
    /// and so does the packed column-major solve of 2 and 3 columns (a single run's block).
    #[test]
    fn twisted_row_major_solve_is_bitwise_the_single_column_solve() {
        for n in [57, 58, 403, 404, 9601, 9602] {
            let a = combine_upper(&[(1.0, &catenary_like(n))]);
            let tw = TwistedLdlt::new(&a).unwrap();
            for w in [1, 2, 5, 9, 16] {
                let cols: Vec<Vec<f64>> = (0..w)
                    .map(|c| {
                        (0..n)
                            .map(|i| (((i + 31 * c) * 7919) % 113) as f64 - 50.0)
                            .collect()
                    })
                    .collect();
                let rows = assert_rows_are_single_columns(&tw, &cols, &format!("n {n}"));
                // the packed column-major kernels of 1 to 3 columns (the AVX2 one where the
                // CPU has it, and the portable one): the same bits again
                for k in [1, 2, 3].into_iter().filter(|&k| k <= w) {
                    let mut block: Vec<f64> = cols[..k].concat();
                    let mut portable = block.clone();
                    tw.solve_in_place(&mut block, k);
                    tw.solve_in_place_portable(&mut portable, k);
                    for c in 0..k {
                        for i in 0..n {
                            let want = rows[i * w + c].to_bits();
                            let at = c * n + i;
                            assert_eq!(want, block[at].to_bits(), "n {n} k {k} c {c} i {i}");
                            assert_eq!(want, portable[at].to_bits(), "portable, n {n} k {k}");
                        }
                    }
                }
            }
            assert!(
                !tw.solve_rows(&mut vec![0.0; n * 17], 17),
                "beyond the widest block"
            );
        }
    }

    /// A random symmetric band matrix of half-bandwidth `b` (a line with b = 2·wires + 1), made
    /// positive definite by diagonal dominance: the band's entries drawn from [−1, 1] (the
    /// outermost at least 0.1 in magnitude, so that the bandwidth is b), each diagonal entry
    /// its row's sum of magnitudes plus 1 to 2, plus `mass` (which makes it K_eff-like: its
    /// columns then decay fast along the line).
    fn random_band(n: usize, b: usize, mass: f64, seed: u64) -> Triplets {
        let mut next = uniform(seed);
        let mut t = Triplets::new(n);
        let mut row_sum = vec![0.0; n];
        for i in 0..n {
            for k in (1..=b).filter(|k| i + k < n) {
                let mut v = next();
                if k == b && v.abs() < 0.1 {
                    v = if v < 0.0 { -0.1 } else { 0.1 };
                }
                t.add_sym(i, i + k, v);
                row_sum[i] += v.abs();
                row_sum[i + k] += v.abs();
            }
        }
        for (i, s) in row_sum.iter().enumerate() {
            t.add_sym(i, i, s + 1.5 + 0.5 * next() + mass);
        }
        t
    }

    /// Uniform numbers in [−1, 1) from a seed (xorshift64*): reproducible test data.
    fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        move || {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            let u = (s.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
            2.0 * u - 1.0
        }
    }

    /// Solves `cols` row-major in one block and checks that every column has exactly the
    /// bits of the same column solved alone by `solve_in_place`; returns the block.
    fn assert_rows_are_single_columns(tw: &TwistedLdlt, cols: &[Vec<f64>], what: &str) -> Vec<f64> {
        let (n, w) = (cols[0].len(), cols.len());
        let mut rows = vec![0.0; n * w];
        for (c, col) in cols.iter().enumerate() {
            for i in 0..n {
                rows[i * w + c] = col[i];
            }
        }
        assert!(
            tw.solve_rows(&mut rows, w),
            "{what}: w {w} has a row-major kernel"
        );
        for (c, col) in cols.iter().enumerate() {
            let mut alone = col.clone();
            tw.solve_in_place(&mut alone, 1);
            for i in 0..n {
                assert_eq!(
                    rows[i * w + c].to_bits(),
                    alone[i].to_bits(),
                    "{what}: w {w} c {c} i {i}"
                );
            }
        }
        rows
    }

    /// 1–3 columns of a wide band solved by `solve_in_place` (the packed kernel): equal to
    /// the reference path column by column and to the one-sided band factor (an independent
    /// factorisation) to round-off, A·x = rhs to round-off, and the portable kernel's bits
    /// (so the AVX2 build of the generic code changed no operation).
    fn assert_packed_solves(t: &Triplets, tw: &TwistedLdlt, band: &BandLdlt, what: &str) {
        let n = t.n;
        let mut next = uniform(n as u64 + 17);
        let rhs: Vec<f64> = (0..3 * n).map(|_| next()).collect();
        for k in 1..=3 {
            let solve = |f: &dyn Fn(&mut [f64])| {
                let mut x = rhs[..k * n].to_vec();
                f(&mut x);
                x
            };
            let x = solve(&|x| tw.solve_in_place(x, k));
            let reference = solve(&|x| tw.solve_in_place_reference(x, k));
            let one_sided = solve(&|x| band.solve_in_place(x, k));
            let portable = solve(&|x| tw.solve_in_place_portable(x, k));
            let mut r = vec![0.0; n];
            for c in 0..k {
                let col = c * n..(c + 1) * n;
                let scale = reference[col.clone()]
                    .iter()
                    .fold(0.0f64, |m, v| m.max(v.abs()));
                for i in col.clone() {
                    let at = format!("{what} k {k} c {c} row {}", i - c * n);
                    assert!(
                        (x[i] - reference[i]).abs() <= 1e-12 * scale,
                        "reference, {at}"
                    );
                    assert!(
                        (x[i] - one_sided[i]).abs() <= 1e-12 * scale,
                        "one-sided, {at}"
                    );
                    assert_eq!(x[i].to_bits(), portable[i].to_bits(), "portable, {at}");
                }
                t.mul(&x[col.clone()], &mut r);
                for (i, (ri, bi)) in r.iter().zip(&rhs[col]).enumerate() {
                    assert!(
                        (ri - bi).abs() <= 1e-12,
                        "residual, {what} k {k} c {c} row {i}"
                    );
                }
            }
        }
    }

    /// Half-bandwidths 7, 9 and 11 (a stitched line, an overlap of two sections, a stitched
    /// overlap) take the packed kernels: for the smallest n the factor takes (only short
    /// rows and the separator around a few chain rows), odd and even n (the bottom chain's
    /// extra row) and n = 2001, 2002, on random SPD band matrices, the 1–3-column solve
    /// agrees with the reference path, the one-sided factor, A·x = rhs and the portable
    /// kernel; the row-major solve of 1–16 columns gives every column the single-column
    /// solve's bits; the local column solve gives the full solve's bits.
    #[test]
    fn twisted_kernels_of_wide_bands_agree() {
        std::thread::spawn(|| {
            let _ftz = crate::linalg::flush_denormals();
            for b in [7, 9, 11] {
                for n in [4 * b + 4, 4 * b + 5, 2001, 2002] {
                    let what = format!("b {b} n {n}");
                    let t = random_band(n, b, 0.0, (1000 * b + n) as u64);
                    let a = combine_upper(&[(1.0, &t)]);
                    let band = BandLdlt::new(&a).unwrap();
                    assert_eq!(band.bandwidth_of_factor(), b, "{what}");
                    let tw = TwistedLdlt::new(&a).unwrap();
                    assert_packed_solves(&t, &tw, &band, &what);
                    let mut next = uniform(n as u64);
                    for w in 1..=TwistedLdlt::MAX_ROW_WIDTH {
                        let cols: Vec<Vec<f64>> =
                            (0..w).map(|_| (0..n).map(|_| next()).collect()).collect();
                        assert_rows_are_single_columns(&tw, &cols, &what);
                    }
                }
                assert_local_solves(b);
            }
        })
        .join()
        .unwrap();
    }

    /// The local solve of a load (at rows first, first + 1, first + b − 1, first + b, as a
    /// Hermite load on both ends of an element) far from the ends and the separator gives
    /// the full solve's bits, over fewer than half the rows.
    fn assert_local_solves(b: usize) {
        let n = 4001;
        let t = random_band(n, b, 2000.0, b as u64);
        let tw = TwistedLdlt::new(&combine_upper(&[(1.0, &t)])).unwrap();
        for first in [40, 700, 3300, 3950] {
            let mut full = vec![0.0; n];
            for (m, d) in [first, first + 1, first + b - 1, first + b]
                .into_iter()
                .enumerate()
            {
                full[d] += [0.3, -0.02, 0.7, 0.05][m];
            }
            let mut local = full.clone();
            tw.solve_in_place(&mut full, 1);
            let (lo, hi) = tw
                .solve_local(&mut local, first, first + b)
                .unwrap_or_else(|| panic!("b {b}: load at {first} solved locally"));
            assert!(lo <= first && hi > first + b && hi - lo < n / 2, "b {b}");
            for i in 0..n {
                assert_eq!(
                    full[i].to_bits(),
                    local[i].to_bits(),
                    "b {b}: load at {first}, row {i}"
                );
            }
        }
    }

    /// A random SPD matrix whose half-bandwidth is 9 in the rows `wide` and 5 elsewhere (a
    /// line of tension sections: an overlap's stations of 8 DOFs among simple ones of 4):
    /// row i's entries towards its lower neighbours reach k ≤ 9 in `wide`, k ≤ 5 elsewhere;
    /// diagonally dominant plus `mass`.
    fn random_profile_band(
        n: usize,
        wide: &[std::ops::Range<usize>],
        mass: f64,
        seed: u64,
    ) -> Triplets {
        let mut next = uniform(seed);
        let mut t = Triplets::new(n);
        let mut row_sum = vec![0.0; n];
        for i in 0..n {
            let b = if wide.iter().any(|w| w.contains(&i)) {
                9
            } else {
                5
            };
            for k in (1..=b).filter(|&k| k <= i) {
                let mut v = next();
                if k == b && v.abs() < 0.1 {
                    v = if v < 0.0 { -0.1 } else { 0.1 };
                }
                t.add_sym(i, i - k, v);
                row_sum[i] += v.abs();
                row_sum[i - k] += v.abs();
            }
        }
        for (i, s) in row_sum.iter().enumerate() {
            t.add_sym(i, i, s + 1.5 + 0.5 * next() + mass);
        }
        t
    }

    /// The solve by regions of bandwidth, on random SPD matrices banded 9 on two stretches
    /// (one on each chain, not mirrored, so the steps' widths are the union of both chains')
    /// and 5 elsewhere: the regions are found (width 5 on most steps, 9 over the wide rows),
    /// and the 1–3-column solve gives the bits of the uniform b = 9 path (the same
    /// operations but the (±0)·w terms) and of the portable kernel, agrees with the reference
    /// path and the one-sided factor and solves A·x = rhs to round-off; the row-major solve
    /// and the local column solve give the single solve's bits. Fails if a region runs a
    /// width that drops a non-zero term, or a region boundary reloads the wrong window.
    #[test]
    fn twisted_regions_of_bandwidth_keep_the_bits() {
        std::thread::spawn(|| {
            let _ftz = crate::linalg::flush_denormals();
            for n in [2001, 2002, 4001] {
                let wide = [n / 5..n / 5 + n / 12, 3 * n / 4..3 * n / 4 + n / 20];
                let what = format!("profile n {n}");
                let t = random_profile_band(n, &wide, 0.0, n as u64 + 5);
                let a = combine_upper(&[(1.0, &t)]);
                let band = BandLdlt::new(&a).unwrap();
                assert_eq!(band.bandwidth_of_factor(), 9, "{what}");
                let tw = TwistedLdlt::new(&a).unwrap();
                for (side, regions) in tw.chain_regions().iter().enumerate() {
                    let steps = |w: usize| -> usize {
                        regions.iter().filter(|r| r.2 == w).map(|r| r.1).sum()
                    };
                    let all: usize = regions.iter().map(|r| r.1).sum();
                    assert!(steps(5) > all / 2, "{what} side {side}: {regions:?}");
                    assert!(
                        steps(9) >= n / 12 && steps(9) < all / 2,
                        "{what}: {regions:?}"
                    );
                }
                assert_packed_solves(&t, &tw, &band, &what);
                let mut next = uniform(n as u64 + 3);
                for k in 1..=3 {
                    let rhs: Vec<f64> = (0..k * n).map(|_| next()).collect();
                    let (mut x, mut xu) = (rhs.clone(), rhs.clone());
                    tw.solve_in_place(&mut x, k);
                    tw.solve_in_place_uniform(&mut xu, k);
                    for i in 0..k * n {
                        assert_eq!(x[i].to_bits(), xu[i].to_bits(), "{what} k {k} entry {i}");
                    }
                }
                for w in [1, 2, 3, 8, 16] {
                    let cols: Vec<Vec<f64>> =
                        (0..w).map(|_| (0..n).map(|_| next()).collect()).collect();
                    assert_rows_are_single_columns(&tw, &cols, &what);
                }
            }
            // the local solve of loads in both kinds of region, K_eff-like
            let n = 4001;
            let wide = [700..1000, 2900..3200];
            let t = random_profile_band(n, &wide, 2000.0, 9);
            let tw = TwistedLdlt::new(&combine_upper(&[(1.0, &t)])).unwrap();
            for first in [40, 400, 850, 1500, 2500, 3050, 3950] {
                let mut full = vec![0.0; n];
                for (m, d) in [first, first + 1, first + 8, first + 9]
                    .into_iter()
                    .enumerate()
                {
                    full[d] += [0.3, -0.02, 0.7, 0.05][m];
                }
                let mut local = full.clone();
                tw.solve_in_place(&mut full, 1);
                let (lo, hi) = tw
                    .solve_local(&mut local, first, first + 9)
                    .unwrap_or_else(|| panic!("load at {first} solved locally"));
                assert!(lo <= first && hi > first + 9 && hi - lo < n / 2);
                for i in 0..n {
                    assert_eq!(
                        full[i].to_bits(),
                        local[i].to_bits(),
                        "load at {first}, row {i}"
                    );
                }
            }
        })
        .join()
        .unwrap();
    }

    /// The row-major mass product equals the single product bit for bit, remainder list too.
    #[test]
    fn dia_row_major_product_is_bitwise_the_single_product() {
        let n = 40;
        let mut a = Triplets::new(n);
        for i in 0..n {
            a.add_sym(i, i, 2.0 + i as f64);
            if i + 3 < n {
                a.add_sym(i, i + 3, 0.5 + 0.1 * i as f64);
            }
        }
        a.add_sym(1, 30, 0.25);
        let d = Dia::new(&a);
        let (k, xs, ys) = (3, 3, 5);
        let x: Vec<f64> = (0..n * xs).map(|i| (i as f64 * 0.7).sin()).collect();
        let mut y = vec![7.0; n * ys];
        d.mul_rows(&x, xs, &mut y, ys, k);
        for l in 0..k {
            let xl: Vec<f64> = (0..n).map(|i| x[i * xs + l]).collect();
            let mut yl = vec![0.0; n];
            d.mul(&xl, &mut yl);
            for i in 0..n {
                assert_eq!(y[i * ys + l].to_bits(), yl[i].to_bits(), "lane {l} row {i}");
            }
        }
        assert!(
            (0..n).all(|i| y[i * ys + 3] == 7.0 && y[i * ys + 4] == 7.0),
            "other columns untouched"
        );
    }
}
