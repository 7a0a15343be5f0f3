//! The twisted band LDLᵀ: both halves eliminated towards a middle separator.

use super::NotPositiveDefinite;
use super::band::{BandLdlt, band_ldlt_rows, lower_band};
use faer::sparse::SparseColMat;

#[cfg(target_arch = "x86_64")]
mod avx2;
mod local;
mod rows;

/// "Twisted" LDLᵀ of a symmetric positive-definite band matrix: the rows above a separator
/// of `b` rows in the middle are eliminated downwards, the rows below it upwards, and the
/// separator last. In that order the two halves never couple, so the forward and backward
/// substitutions run as two independent recurrences side by side, and the latency-bound solve
/// takes about half as long as the one-sided band solve. Same results to round-off.
///
/// Two kernels run the recurrences for half-bandwidth b = 5, 7, 9 and 11 (b = 2·wires + 1
/// with 2 to 5 wires at a station: contact wire and messenger, a stitch wire, the second
/// section's pair in an overlap),
/// both in one fixed order of IEEE operations per entry (so they agree bit for bit, see the
/// tests in `linalg`); any other b takes the reference path (`solve_one`):
/// - `solve_packed` (1–3 columns, column-major: a single run's x₀ and contact columns) packs
///   the top and bottom chains of every column into the lanes of one vector and keeps the last
///   b results of each lane in registers, so a row pair is one vector recurrence (for b = 5
///   with hand-written AVX2 intrinsics, `avx2`; for 7, 9, 11 the generic code compiled for
///   AVX2 when the CPU has it);
/// - `solve_rows` (row-major, up to 16 columns: a lock-step batch) makes each row operation a
///   vector operation over the columns.
///
/// In both the diagonal D⁻¹ is applied to each entry just before its backward step instead of
/// in a pass of its own (the same multiplication, in the same place of the order).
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
    /// The forward chain steps B..p in runs of the narrowest kernel their factor rows need
    /// (`Region`), and the backward steps 0..p likewise by the factor's columns.
    fwd_regions: Vec<Region>,
    bwd_regions: Vec<Region>,
    /// The chain rows interleaved for the AVX2 kernel of half-bandwidth 5 (a factor of
    /// b = 5, or the regions of width 5 of a wider one: the first 5 terms of every row).
    #[cfg(target_arch = "x86_64")]
    pairs: avx2::Pairs,
}

/// A run of chain steps whose factor entries beyond `b` terms (of the factor's
/// half-bandwidth) are exactly zero in both chains: the kernel of half-bandwidth `b` runs
/// them, on the factor's storage of stride b.
///
/// On a line of several tension sections the stations carry 4 DOFs (half-bandwidth 5) on
/// the simple stretches and 8 (9) in the overlaps, and L has no fill beyond the matrix's own
/// profile: most rows of the b = 9 factor hold at most 5 non-zero terms. A row's far sum is
/// taken from +0 in decreasing k, so its dropped terms are the first ones, each (±0)·w = ±0
/// for a finite w, and +0 + (±0) = +0: the sum, and the result, keep their bits. (With a
/// non-finite w the entry w's own row is non-finite in both solves.)
#[derive(Clone, Debug, PartialEq)]
struct Region {
    steps: std::ops::Range<usize>,
    b: usize,
}

/// How `solve_packed` runs the chains.
#[derive(Clone, Copy, PartialEq)]
enum Chains {
    /// Every step at the factor's half-bandwidth (the path the regions are checked against).
    Uniform,
    /// By regions, all on the generic kernel.
    Regions,
    /// By regions, those of width 5 on the hand-written AVX2 kernel (the CPU has AVX2).
    RegionsAvx2,
}

/// Shortest run of steps a `Region` has: shorter runs are gathered into one of the widest
/// width among them (reloading the window costs a few loads per region).
const MIN_REGION: usize = 32;

/// The half-bandwidths with packed kernels.
const KERNEL_WIDTHS: [usize; 4] = [5, 7, 9, 11];

/// The runs of `steps` by the kernel width they need: `need(step)` is the largest k whose
/// term is non-zero in either chain at that step, made the smallest kernel width ≥ it and
/// ≤ `b`; runs shorter than `MIN_REGION` are gathered with their short neighbours at the
/// widest of them. Width `b` for every step when `b` has no packed kernel.
fn regions(b: usize, steps: std::ops::Range<usize>, need: impl Fn(usize) -> usize) -> Vec<Region> {
    let width = |w: usize| {
        KERNEL_WIDTHS
            .into_iter()
            .find(|&k| k >= w && k <= b)
            .unwrap_or(b)
    };
    let mut runs: Vec<Region> = Vec::new();
    for t in steps {
        let w = if KERNEL_WIDTHS.contains(&b) {
            width(need(t))
        } else {
            b
        };
        match runs.last_mut() {
            Some(r) if r.b == w => r.steps.end = t + 1,
            _ => runs.push(Region {
                steps: t..t + 1,
                b: w,
            }),
        }
    }
    let mut merged: Vec<Region> = Vec::new();
    let mut open = false; // whether the last region gathers short runs
    for r in runs {
        let short = r.steps.len() < MIN_REGION;
        match merged.last_mut() {
            Some(last) if short && open => {
                last.steps.end = r.steps.end;
                last.b = last.b.max(r.b);
                open = last.steps.len() < MIN_REGION;
            }
            _ => {
                open = short;
                merged.push(r);
            }
        }
    }
    // neighbours of one width joined again
    let mut out: Vec<Region> = Vec::new();
    for r in merged {
        match out.last_mut() {
            Some(last) if last.b == r.b => last.steps.end = r.steps.end,
            _ => out.push(r),
        }
    }
    out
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
        // the widest non-zero term of a factor row (forward) and column (backward)
        let row_width = |l: &[f64], i: usize| (1..=b).rev().find(|&k| l[i * b + k - 1] != 0.0);
        let col_width =
            |l: &[f64], i: usize| (1..=b).rev().find(|&k| l[(i + k) * b + k - 1] != 0.0);
        let fwd_regions = regions(b, b..p, |i| {
            row_width(&lt, i).max(row_width(&lb, i)).unwrap_or(0)
        });
        let bwd_regions = regions(b, 0..p, |j| {
            let (i, ip) = (p - 1 - j, nb - 1 - j);
            col_width(&lt, i).max(col_width(&lb, ip)).unwrap_or(0)
        });
        #[allow(unused_mut)]
        let mut f = TwistedLdlt {
            n,
            b,
            p,
            nb,
            lt,
            inv_dt: dt.iter().map(|d| 1.0 / d).collect(),
            lb,
            inv_db: db.iter().map(|d| 1.0 / d).collect(),
            fwd_regions,
            bwd_regions,
            #[cfg(target_arch = "x86_64")]
            pairs: avx2::Pairs::empty(),
        };
        #[cfg(target_arch = "x86_64")]
        {
            f.pairs = avx2::Pairs::of(&f);
        }
        Ok(f)
    }

    /// Non-zeros of the factor (band storage).
    pub fn factor_nnz(&self) -> usize {
        self.lt.len() + self.lb.len() + self.n
    }

    /// Solves A·X = B in place; `x` holds `k` columns of length n, column-major.
    pub fn solve_in_place(&self, x: &mut [f64], k: usize) {
        assert!(x.len() == self.n * k);
        match (self.b, k) {
            (5, 1..=3) => {
                #[cfg(target_arch = "x86_64")]
                if std::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports AVX2 (checked above) and b = 5.
                    return unsafe { avx2::solve_packed(self, x, k) };
                }
                self.solve_packed_portable(x, k)
            }
            // a stitched line (three wires at a station), an overlap of two sections (four:
            // 2·4 + 1 = 9), a stitched overlap (11): the same packed kernel, generic in B
            (7, 1..=3) => self.solve_packed_wide::<7>(x, k),
            (9, 1..=3) => self.solve_packed_wide::<9>(x, k),
            (11, 1..=3) => self.solve_packed_wide::<11>(x, k),
            _ => self.solve_in_place_reference(x, k),
        }
    }

    /// The reference path, one column at a time in the plain order of the formulas, any
    /// half-bandwidth and any number of columns: what `solve_in_place` falls back to, and
    /// the independent calculation the packed kernels are checked (and timed) against.
    pub fn solve_in_place_reference(&self, x: &mut [f64], k: usize) {
        assert!(x.len() == self.n * k);
        for c in 0..k {
            self.solve_one(&mut x[c * self.n..(c + 1) * self.n]);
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

    /// K columns (column-major), half-bandwidth B, with the top and bottom recurrences of
    /// every column packed as the L = 2K lanes of one vector: lane 2c is the top chain of
    /// column c (rows 0, 1, … down), lane 2c + 1 its bottom chain (rows n−1, n−2, … up).
    /// The B previous results of every lane stay in registers (a sliding window), so a row
    /// pair costs one vector recurrence of 2B − 1 multiplies and adds plus the loads of the
    /// factor row and of the right-hand side, instead of 2K scalar recurrences that reload
    /// their neighbours. The critical path is one multiply and one subtraction per row pair.
    ///
    /// Every entry gets the IEEE operations of the reference order (separate multiplies and
    /// adds, no fused multiply–add; the far terms summed from 0 in decreasing k = B … 2,
    /// then the right-hand side minus them, minus the nearest term), which is also the order
    /// of [`TwistedLdlt::solve_rows`] and of the AVX2 kernel (`avx2`): a column solved here
    /// equals it bit for bit.
    ///
    /// Stages: the short first rows of both chains, the chains forward, the separator (and
    /// the bottom chain's extra row), the chains backward, the bottom chain's last rows. The
    /// chain stages are the long ones; the AVX2 kernel replaces just those two.
    ///
    /// The chains run by regions of the kernel width their factor rows need (`Region`:
    /// the same bits), or at B throughout when `uniform` (the path the regions are checked
    /// against).
    #[inline(always)]
    fn solve_packed<const B: usize, const K: usize, const L: usize>(
        &self,
        x: &mut [f64],
        chains: Chains,
    ) {
        self.check_packed::<B, K>(x);
        let (all_fwd, all_bwd) = self.uniform_regions();
        let (fwd, bwd) = if chains == Chains::Uniform {
            (&all_fwd[..], &all_bwd[..])
        } else {
            (&self.fwd_regions[..], &self.bwd_regions[..])
        };
        let avx5 = chains == Chains::RegionsAvx2;
        self.forward_short_rows::<B, K>(x);
        self.forward_chains::<B, K, L>(x, fwd, avx5);
        self.separator::<B, K>(x);
        self.backward_chains::<B, K, L>(x, bwd, avx5);
        self.backward_last_rows::<B, K>(x);
    }

    /// One region of the factor's width over all forward and all backward steps.
    #[inline(always)]
    fn uniform_regions(&self) -> ([Region; 1], [Region; 1]) {
        let (b, p) = (self.b, self.p);
        ([Region { steps: b..p, b }], [Region { steps: 0..p, b }])
    }

    /// The regions' widths and lengths, forward then backward (for tests and benchmarks):
    /// (first step, steps, width).
    pub fn chain_regions(&self) -> [Vec<(usize, usize, usize)>; 2] {
        let list = |r: &[Region]| {
            r.iter()
                .map(|r| (r.steps.start, r.steps.len(), r.b))
                .collect()
        };
        [list(&self.fwd_regions), list(&self.bwd_regions)]
    }

    /// The shape the packed stages rely on (so their unchecked accesses stay in bounds).
    #[inline(always)]
    fn check_packed<const B: usize, const K: usize>(&self, x: &[f64]) {
        let (n, p, nb) = (self.n, self.p, self.nb);
        assert!(x.len() == n * K && self.b == B && p > B && nb >= p && nb <= p + 1);
        assert!(self.lt.len() == (p + B) * B && self.lb.len() == (nb + B) * B);
    }

    /// Forward, the first B rows of each side (short rows).
    #[inline(always)]
    fn forward_short_rows<const B: usize, const K: usize>(&self, x: &mut [f64]) {
        let (n, lt, lb) = (self.n, &self.lt[..], &self.lb[..]);
        for c in 0..K {
            let col = &mut x[c * n..(c + 1) * n];
            for i in 1..B {
                let mut s = col[i];
                let mut sb = col[n - 1 - i];
                for k in 1..=i {
                    s -= lt[i * B + k - 1] * col[i - k];
                    sb -= lb[i * B + k - 1] * col[n - 1 - (i - k)];
                }
                col[i] = s;
                col[n - 1 - i] = sb;
            }
        }
    }

    /// Forward, both chains: top row i and bottom row n − 1 − i, for i = B … p − 1, each
    /// region by the kernel of its width.
    #[inline(always)]
    fn forward_chains<const B: usize, const K: usize, const L: usize>(
        &self,
        x: &mut [f64],
        regions: &[Region],
        avx5: bool,
    ) {
        for r in regions {
            match r.b {
                #[cfg(target_arch = "x86_64")]
                5 if avx5 => {
                    // SAFETY: `avx5` is set only where the CPU has AVX2 and `pairs` holds the
                    // first 5 terms of every chain row (`avx2::Pairs::of`); the steps lie in
                    // the chains' rows and x holds K columns (checked by `check_packed`).
                    unsafe { avx2::forward_steps::<K>(self, x, r.steps.clone()) }
                }
                w if w == B => self.forward_chains_w::<B, B, K, L>(x, r.steps.clone()),
                5 => self.forward_chains_w::<5, B, K, L>(x, r.steps.clone()),
                7 => self.forward_chains_w::<7, B, K, L>(x, r.steps.clone()),
                9 => self.forward_chains_w::<9, B, K, L>(x, r.steps.clone()),
                w => unreachable!("no region of width {w} in a factor of {B}"),
            }
        }
    }

    /// The forward chain steps `steps` (within B..p) with the terms k ≤ W of every row
    /// (the factor's stride is its own half-bandwidth S = b ≥ W, a constant so that the
    /// row's entries are found as before the regions); the window of the W last results is
    /// read from x at the start.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn forward_chains_w<const W: usize, const S: usize, const K: usize, const L: usize>(
        &self,
        x: &mut [f64],
        steps: std::ops::Range<usize>,
    ) {
        let (n, p, sb) = (self.n, self.p, S);
        assert!(L == 2 * K && self.b == S && W <= sb && steps.start >= sb && steps.end <= p);
        assert!(x.len() == n * K && self.lt.len() >= p * sb && self.lb.len() >= p * sb);
        let (lt, lb) = (&self.lt[..], &self.lb[..]);
        let xp = x.as_mut_ptr();
        // the window: win[k − 1] holds every lane's value k rows back along its chain
        let i0 = steps.start;
        let mut win = [[0.0f64; L]; W];
        for k in 1..=W {
            for c in 0..K {
                win[k - 1][2 * c] = x[c * n + i0 - k];
                win[k - 1][2 * c + 1] = x[c * n + n - 1 - (i0 - k)];
            }
        }
        for i in steps {
            let r = n - 1 - i;
            let (rt, rb) = (&lt[i * sb..i * sb + W], &lb[i * sb..i * sb + W]);
            // term k's factor entry in every lane: top chain's in even, bottom chain's in odd
            let f = |k: usize| -> [f64; L] {
                let (a, b) = (rt[k - 1], rb[k - 1]);
                std::array::from_fn(|l| if l % 2 == 0 { a } else { b })
            };
            let mut far = [0.0f64; L];
            for k in (2..=W).rev() {
                let fk = f(k);
                for l in 0..L {
                    far[l] += fk[l] * win[k - 1][l];
                }
            }
            let f1 = f(1);
            let mut v = [0.0f64; L];
            // SAFETY: c < K and i, r < n, so c·n + i and c·n + r < n·K = x.len().
            unsafe {
                for c in 0..K {
                    v[2 * c] = *xp.add(c * n + i);
                    v[2 * c + 1] = *xp.add(c * n + r);
                }
            }
            for l in 0..L {
                v[l] = (v[l] - far[l]) - f1[l] * win[0][l];
            }
            // SAFETY: as above.
            unsafe {
                for c in 0..K {
                    *xp.add(c * n + i) = v[2 * c];
                    *xp.add(c * n + r) = v[2 * c + 1];
                }
            }
            for k in (1..W).rev() {
                win[k] = win[k - 1];
            }
            win[0] = v;
        }
    }

    /// The bottom chain's extra forward row (nb = p + 1 when n − B is odd), the separator
    /// rows forward, the diagonal of the separator and its backward rows: short, on the
    /// reference formulas.
    #[inline(always)]
    fn separator<const B: usize, const K: usize>(&self, x: &mut [f64]) {
        let (n, p, nb) = (self.n, self.p, self.nb);
        let (lt, lb) = (&self.lt[..], &self.lb[..]);
        for c in 0..K {
            let col = &mut x[c * n..(c + 1) * n];
            for i in p..nb {
                let r = n - 1 - i;
                let mut s = col[r];
                for k in 1..=B {
                    s -= lb[i * B + k - 1] * col[r + k];
                }
                col[r] = s;
            }
        }
        let b = B;
        for c in 0..K {
            let x = &mut x[c * n..(c + 1) * n];
            for s in p..p + b {
                for k in 1..=b {
                    x[s] -= lt[s * b + k - 1] * x[s - k];
                }
                let ip = n - 1 - s;
                for k in 1..=b {
                    if ip - k < nb {
                        x[s] -= lb[ip * b + k - 1] * x[n - 1 - (ip - k)];
                    }
                }
            }
            // the diagonal of the separator rows here, that of the chain rows as the backward
            // sweep reaches them (each entry is scaled before its backward step, as in the
            // reference order, without a pass of its own)
            for (xi, d) in x[p..p + b].iter_mut().zip(&self.inv_dt[p..p + b]) {
                *xi *= d;
            }
            for s in (p..p + b).rev() {
                for j in s + 1..p + b {
                    x[s] -= lt[j * b + (j - s) - 1] * x[j];
                }
            }
        }
    }

    /// Backward, both chains from the separator outwards: pair j has top row p − 1 − j and
    /// bottom row nb − 1 − j (reversed index), the pairs of the reference order; each
    /// region by the kernel of its width.
    #[inline(always)]
    fn backward_chains<const B: usize, const K: usize, const L: usize>(
        &self,
        x: &mut [f64],
        regions: &[Region],
        avx5: bool,
    ) {
        for r in regions {
            match r.b {
                #[cfg(target_arch = "x86_64")]
                5 if avx5 => {
                    // SAFETY: `avx5` is set only where the CPU has AVX2 and `pairs` holds the
                    // first 5 terms of every chain row (`avx2::Pairs::of`); the steps lie in
                    // the chains' rows and x holds K columns (checked by `check_packed`).
                    unsafe { avx2::backward_steps::<K>(self, x, r.steps.clone()) }
                }
                w if w == B => self.backward_chains_w::<B, B, K, L>(x, r.steps.clone()),
                5 => self.backward_chains_w::<5, B, K, L>(x, r.steps.clone()),
                7 => self.backward_chains_w::<7, B, K, L>(x, r.steps.clone()),
                9 => self.backward_chains_w::<9, B, K, L>(x, r.steps.clone()),
                w => unreachable!("no region of width {w} in a factor of {B}"),
            }
        }
    }

    /// The backward pairs `steps` (within 0..p) with the terms k ≤ W of every column (the
    /// factor's stride is b ≥ W); the window is read from x at the start.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn backward_chains_w<const W: usize, const S: usize, const K: usize, const L: usize>(
        &self,
        x: &mut [f64],
        steps: std::ops::Range<usize>,
    ) {
        let (n, p, nb, sb) = (self.n, self.p, self.nb, S);
        assert!(L == 2 * K && self.b == S && W <= sb && steps.end <= p && nb >= p);
        assert!(x.len() == n * K && self.lt.len() >= (p + sb) * sb);
        assert!(self.lb.len() >= (nb + sb) * sb);
        let (lt, lb) = (&self.lt[..], &self.lb[..]);
        let xp = x.as_mut_ptr();
        let (inv_dt, inv_db) = (&self.inv_dt[..p], &self.inv_db[..nb]);
        let r0 = n - nb;
        let j0 = steps.start;
        let mut win = [[0.0f64; L]; W];
        for k in 1..=W {
            for c in 0..K {
                win[k - 1][2 * c] = x[c * n + p - 1 - j0 + k];
                win[k - 1][2 * c + 1] = x[c * n + r0 + j0 - k];
            }
        }
        for j in steps {
            let i = p - 1 - j;
            let ip = nb - 1 - j;
            let r = n - 1 - ip;
            let f = |k: usize| -> [f64; L] {
                let (a, b) = (lt[(i + k) * sb + k - 1], lb[(ip + k) * sb + k - 1]);
                std::array::from_fn(|l| if l % 2 == 0 { a } else { b })
            };
            let mut far = [0.0f64; L];
            for k in (2..=W).rev() {
                let fk = f(k);
                for l in 0..L {
                    far[l] += fk[l] * win[k - 1][l];
                }
            }
            let f1 = f(1);
            let (dt, db) = (inv_dt[i], inv_db[ip]);
            let mut v = [0.0f64; L];
            // SAFETY: c < K and i, r < n, so c·n + i and c·n + r < n·K = x.len().
            unsafe {
                for c in 0..K {
                    v[2 * c] = *xp.add(c * n + i) * dt;
                    v[2 * c + 1] = *xp.add(c * n + r) * db;
                }
            }
            for l in 0..L {
                v[l] = (v[l] - far[l]) - f1[l] * win[0][l];
            }
            // SAFETY: as above.
            unsafe {
                for c in 0..K {
                    *xp.add(c * n + i) = v[2 * c];
                    *xp.add(c * n + r) = v[2 * c + 1];
                }
            }
            for k in (1..W).rev() {
                win[k] = win[k - 1];
            }
            win[0] = v;
        }
    }

    /// The bottom chain's last backward rows (reversed index nb − p − 1 down to 0).
    #[inline(always)]
    fn backward_last_rows<const B: usize, const K: usize>(&self, x: &mut [f64]) {
        let (n, p, nb, lb) = (self.n, self.p, self.nb, &self.lb[..]);
        let inv_db = &self.inv_db[..nb];
        for c in 0..K {
            let col = &mut x[c * n..(c + 1) * n];
            for ip in (0..nb - p).rev() {
                let r = n - 1 - ip;
                let mut far = 0.0;
                for k in (2..=B).rev() {
                    far += lb[(ip + k) * B + k - 1] * col[r - k];
                }
                col[r] = (col[r] * inv_db[ip] - far) - lb[(ip + 1) * B] * col[r - 1];
            }
        }
    }

    /// The portable packed kernel (1–3 columns, half-bandwidth 5, 7, 9 or 11), whatever the
    /// CPU: the oracle of the AVX2 kernels in the tests.
    pub fn solve_in_place_portable(&self, x: &mut [f64], k: usize) {
        assert!((1..=3).contains(&k) && x.len() == self.n * k);
        match self.b {
            5 => self.solve_packed_portable(x, k),
            7 => self.solve_packed_portable_b::<7>(x, k),
            9 => self.solve_packed_portable_b::<9>(x, k),
            11 => self.solve_packed_portable_b::<11>(x, k),
            b => panic!("no packed kernel of half-bandwidth {b}"),
        }
    }

    /// The packed kernel of a wide band (B = 7, 9, 11): the generic code compiled for AVX2
    /// where the CPU has it (chosen at run time), else portable. Only the instruction
    /// selection differs (no FMA is enabled, so no multiply and add are fused): the IEEE
    /// operations and their order are the same, and so are the results, bit for bit.
    #[inline(always)]
    fn solve_packed_wide<const B: usize>(&self, x: &mut [f64], k: usize) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked above).
            return unsafe { self.solve_packed_avx2_b::<B>(x, k) };
        }
        self.solve_packed_portable_b::<B>(x, k)
    }

    /// [`TwistedLdlt::solve_packed_portable_b`] compiled for AVX2, the regions of width 5
    /// on the hand-written AVX2 kernel (the same IEEE operations in the same order).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn solve_packed_avx2_b<const B: usize>(&self, x: &mut [f64], k: usize) {
        // the regions of width 5 on the hand-written kernel when its pairs were made
        let chains = if self.pairs.is_empty() {
            Chains::Regions
        } else {
            Chains::RegionsAvx2
        };
        self.solve_packed_k::<B>(x, k, chains)
    }

    #[inline(always)]
    fn solve_packed_portable(&self, x: &mut [f64], k: usize) {
        self.solve_packed_portable_b::<5>(x, k)
    }

    /// The portable packed kernel of half-bandwidth `B`, 1–3 columns.
    #[inline(always)]
    fn solve_packed_portable_b<const B: usize>(&self, x: &mut [f64], k: usize) {
        self.solve_packed_k::<B>(x, k, Chains::Regions)
    }

    /// `solve_packed` for 1–3 columns, by regions or (`uniform`) at B throughout.
    #[inline(always)]
    fn solve_packed_k<const B: usize>(&self, x: &mut [f64], k: usize, chains: Chains) {
        match k {
            1 => self.solve_packed::<B, 1, 2>(x, chains),
            2 => self.solve_packed::<B, 2, 4>(x, chains),
            3 => self.solve_packed::<B, 3, 6>(x, chains),
            _ => unreachable!("1 to 3 columns"),
        }
    }

    /// The packed kernel without regions: every chain step at the factor's half-bandwidth
    /// (the generic code, compiled for AVX2 where the CPU has it; 1–3 columns, b = 5, 7, 9
    /// or 11). The path before the regions, which
    /// they must match bit for bit.
    pub fn solve_in_place_uniform(&self, x: &mut [f64], k: usize) {
        assert!((1..=3).contains(&k) && x.len() == self.n * k);
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked above).
            return unsafe { self.solve_uniform_avx2(x, k) };
        }
        self.solve_uniform_portable(x, k)
    }

    /// [`TwistedLdlt::solve_uniform_portable`] compiled for AVX2 (as the wide bands' path
    /// before the regions was).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn solve_uniform_avx2(&self, x: &mut [f64], k: usize) {
        self.solve_uniform_portable(x, k)
    }

    #[inline(always)]
    fn solve_uniform_portable(&self, x: &mut [f64], k: usize) {
        match self.b {
            5 => self.solve_packed_k::<5>(x, k, Chains::Uniform),
            7 => self.solve_packed_k::<7>(x, k, Chains::Uniform),
            9 => self.solve_packed_k::<9>(x, k, Chains::Uniform),
            11 => self.solve_packed_k::<11>(x, k, Chains::Uniform),
            b => panic!("no packed kernel of half-bandwidth {b}"),
        }
    }
}
