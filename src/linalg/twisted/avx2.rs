//! The AVX2 kernel of the twisted solve's two long stages (the chains forward and
//! backward) for 1–3 columns, written with intrinsics.
//!
//! The portable `forward_chains`/`backward_chains` build each row's factor vector
//! [a, b, a, b] from two scalars per entry and go through bounds checks: on the project's
//! Zen 3 the shuffles and checks, not the recurrence, set the pace (the loop ran at about
//! three times its critical path of one multiply and one subtraction per row pair). Here the
//! factor is stored once more, interleaved as the pairs the lanes need (`Pairs`), so a
//! coefficient vector is one `vbroadcastf128`, and the state is read and written through
//! pointers checked once per solve.
//!
//! The IEEE operations per entry are those of the portable stages, in the same order
//! (separate multiplies and adds, the far terms summed from 0 in decreasing k = B … 2,
//! then the right-hand side minus them, minus the nearest term): a column solved here
//! equals, bit for bit, the same column solved by [`TwistedLdlt::solve_rows`] (tested in
//! `linalg`).
//!
//! Why decreasing k: the newest value of the far sum (two rows back) then enters its last
//! addition, and every path from one result to the next is one multiply and at most two
//! additions per row (≈ 6 cycles per row pair on Zen 3). Summed in increasing k, the value
//! two rows back went through four additions and two subtractions before the next result:
//! 21 cycles per two rows, and the 2-column solve took 41 µs instead of ≈ 25.

use super::TwistedLdlt;
use std::arch::x86_64::*;

/// Half-bandwidth of the kernel.
const B: usize = 5;

/// Two f64 on a 16-byte boundary: the top-chain and bottom-chain entry of one factor term,
/// loaded as one `__m128d` (or broadcast to both halves of a `__m256d`).
#[derive(Clone, Copy, Default)]
#[repr(C, align(16))]
pub(super) struct Pair([f64; 2]);

/// The factor's chain rows as the pairs the lanes read, in the order the chains use them.
pub(super) struct Pairs {
    /// Forward row i (B ≤ i < p): terms k = 1 … B as `fwd[i·B + k − 1]` =
    /// (L_top[i][i−k], L_bottom[i][i−k]).
    fwd: Vec<Pair>,
    /// Backward pair j (top row i = p−1−j, bottom reversed row i' = nb−1−j): terms
    /// k = 1 … B, (L_top[i+k][i], L_bottom[i'+k][i']), then the pair (1/d_i, 1/d_i');
    /// `B + 1` pairs per row pair.
    bwd: Vec<Pair>,
}

impl Pairs {
    pub(super) fn empty() -> Pairs {
        Pairs {
            fwd: Vec::new(),
            bwd: Vec::new(),
        }
    }

    /// The interleaved copy of the first B terms of `t`'s chain rows: all of them when the
    /// half-bandwidth is B; for a wider factor with regions of width B (whose terms beyond B
    /// are zero), those of every row, which the kernel reads in those regions only; else
    /// empty.
    pub(super) fn of(t: &TwistedLdlt) -> Pairs {
        let narrow = |r: &[super::Region]| r.iter().any(|r| r.b == B);
        if t.b < B || (t.b > B && !(narrow(&t.fwd_regions) || narrow(&t.bwd_regions))) {
            return Pairs::empty();
        }
        let (p, nb, s) = (t.p, t.nb, t.b);
        let mut fwd = vec![Pair::default(); p * B];
        for i in 0..p {
            for k in 0..B {
                fwd[i * B + k] = Pair([t.lt[i * s + k], t.lb[i * s + k]]);
            }
        }
        let mut bwd = vec![Pair::default(); p * (B + 1)];
        for j in 0..p {
            let (i, ip) = (p - 1 - j, nb - 1 - j);
            for k in 1..=B {
                bwd[j * (B + 1) + k - 1] =
                    Pair([t.lt[(i + k) * s + k - 1], t.lb[(ip + k) * s + k - 1]]);
            }
            bwd[j * (B + 1) + B] = Pair([t.inv_dt[i], t.inv_db[ip]]);
        }
        Pairs { fwd, bwd }
    }

    pub(super) fn is_empty(&self) -> bool {
        self.fwd.is_empty()
    }
}

/// The forward chain steps `steps` (within B..p) of a factor with pairs, on this file's
/// kernel (a region of width B of a wider factor, whose terms beyond B are zero).
///
/// # Safety
/// The CPU supports AVX2; `t.pairs` is filled; x holds K columns of `t.n`.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn forward_steps<const K: usize>(
    t: &TwistedLdlt,
    x: &mut [f64],
    steps: std::ops::Range<usize>,
) {
    assert!(t.pairs.fwd.len() == t.p * B && x.len() == t.n * K);
    assert!(steps.start >= B && steps.end <= t.p);
    // SAFETY: checked above: the steps' rows and their windows lie in the chains' rows.
    unsafe { forward::<K>(t, x.as_mut_ptr(), steps) }
}

/// The backward pairs `steps` (within 0..p) as [`forward_steps`].
///
/// # Safety
/// As for [`forward_steps`].
#[target_feature(enable = "avx2")]
pub(super) unsafe fn backward_steps<const K: usize>(
    t: &TwistedLdlt,
    x: &mut [f64],
    steps: std::ops::Range<usize>,
) {
    assert!(t.pairs.bwd.len() == t.p * (B + 1) && x.len() == t.n * K);
    assert!(steps.end <= t.p && t.nb >= t.p);
    // SAFETY: checked above.
    unsafe { backward::<K>(t, x.as_mut_ptr(), steps) }
}

/// Solves `k` (1–3) column-major columns in place: the portable stages around the two
/// chain stages of this file.
///
/// # Safety
/// The CPU supports AVX2; `t` has half-bandwidth B (so `t.pairs` is filled).
#[target_feature(enable = "avx2")]
pub(super) unsafe fn solve_packed(t: &TwistedLdlt, x: &mut [f64], k: usize) {
    match k {
        1 => solve_k::<1>(t, x),
        2 => solve_k::<2>(t, x),
        3 => solve_k::<3>(t, x),
        _ => unreachable!("1 to 3 columns"),
    }
}

#[target_feature(enable = "avx2")]
fn solve_k<const K: usize>(t: &TwistedLdlt, x: &mut [f64]) {
    t.check_packed::<B, K>(x);
    assert!(t.pairs.fwd.len() == t.p * B && t.pairs.bwd.len() == t.p * (B + 1));
    t.forward_short_rows::<B, K>(x);
    // SAFETY: checked above: x holds K columns of n, the pairs cover the chain rows, and
    // the chains' rows B ≤ i < p and r = n−1−i (bottom) lie inside a column.
    unsafe { forward::<K>(t, x.as_mut_ptr(), B..t.p) };
    t.separator::<B, K>(x);
    // SAFETY: as above (backward rows: top i < p, bottom r ≥ n − nb).
    unsafe { backward::<K>(t, x.as_mut_ptr(), 0..t.p) };
    t.backward_last_rows::<B, K>(x);
}

/// The lanes of one chain step: columns 0 and 1 (if K ≥ 2) in a `__m256d`
/// [top₀, bottom₀, top₁, bottom₁], the odd column (K = 1 or 3) in a `__m128d` [top, bottom].
#[derive(Clone, Copy)]
struct Lanes {
    y: __m256d,
    x: __m128d,
}

/// Column whose chains are in the `__m128d` lanes.
const fn odd_column<const K: usize>() -> usize {
    K - 1
}

/// Loads row `i` (top) and `r` (bottom) of every column.
///
/// # Safety
/// `c·n + i` and `c·n + r` are inside the K columns at `x`.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn load<const K: usize>(x: *const f64, n: usize, i: usize, r: usize) -> Lanes {
    unsafe {
        let y = if K >= 2 {
            _mm256_set_pd(*x.add(n + r), *x.add(n + i), *x.add(r), *x.add(i))
        } else {
            _mm256_setzero_pd()
        };
        let o = odd_column::<K>() * n;
        let x = if K % 2 == 1 {
            _mm_set_pd(*x.add(o + r), *x.add(o + i))
        } else {
            _mm_setzero_pd()
        };
        Lanes { y, x }
    }
}

/// Stores row `i` (top) and `r` (bottom) of every column.
///
/// # Safety
/// As for [`load`].
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn store<const K: usize>(x: *mut f64, n: usize, i: usize, r: usize, v: Lanes) {
    unsafe {
        if K >= 2 {
            let lo = _mm256_castpd256_pd128(v.y);
            let hi = _mm256_extractf128_pd::<1>(v.y);
            _mm_storel_pd(x.add(i), lo);
            _mm_storeh_pd(x.add(r), lo);
            _mm_storel_pd(x.add(n + i), hi);
            _mm_storeh_pd(x.add(n + r), hi);
        }
        if K % 2 == 1 {
            let o = odd_column::<K>() * n;
            _mm_storel_pd(x.add(o + i), v.x);
            _mm_storeh_pd(x.add(o + r), v.x);
        }
    }
}

/// The B coefficient vectors of one row, from B consecutive pairs at `c`.
///
/// # Safety
/// `c` points to B readable pairs.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn coefficients(c: *const Pair) -> [Lanes; B] {
    // SAFETY: c..c + B are readable pairs (the caller's contract).
    unsafe {
        [
            coefficient(c),
            coefficient(c.add(1)),
            coefficient(c.add(2)),
            coefficient(c.add(3)),
            coefficient(c.add(4)),
        ]
    }
}

/// The coefficient pair `c` as lanes: [a, b, a, b] and [a, b].
///
/// # Safety
/// `c` points to a valid `Pair`.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn coefficient(c: *const Pair) -> Lanes {
    // SAFETY: Pair is 16 bytes on a 16-byte boundary, the layout of __m128d.
    let m = unsafe { &*(c as *const __m128d) };
    Lanes {
        y: _mm256_broadcast_pd(m),
        x: *m,
    }
}

/// One chain step of every lane: (v − Σ_{k=B..2} f_k·w_k) − f₁·w₁, the far sum from 0
/// in decreasing k (the portable order). `f` holds the B coefficient lanes, `w` the window
/// (w[k − 1]: k rows back).
#[inline]
#[target_feature(enable = "avx2")]
fn step<const K: usize>(v: Lanes, f: &[Lanes; B], w: &[Lanes; B]) -> Lanes {
    let mut far = Lanes {
        y: _mm256_setzero_pd(),
        x: _mm_setzero_pd(),
    };
    for k in (1..B).rev() {
        if K >= 2 {
            far.y = _mm256_add_pd(far.y, _mm256_mul_pd(f[k].y, w[k].y));
        }
        if K % 2 == 1 {
            far.x = _mm_add_pd(far.x, _mm_mul_pd(f[k].x, w[k].x));
        }
    }
    let mut out = v;
    if K >= 2 {
        out.y = _mm256_sub_pd(_mm256_sub_pd(v.y, far.y), _mm256_mul_pd(f[0].y, w[0].y));
    }
    if K % 2 == 1 {
        out.x = _mm_sub_pd(_mm_sub_pd(v.x, far.x), _mm_mul_pd(f[0].x, w[0].x));
    }
    out
}

/// Forward, both chains, rows i in `steps` (within B ≤ i < p: top) and n − 1 − i (bottom);
/// the window read from x at the first.
///
/// # Safety
/// `x` holds K columns of `t.n`; `t.pairs` is filled (see [`solve_k`]); `steps` within B..p.
#[target_feature(enable = "avx2")]
unsafe fn forward<const K: usize>(t: &TwistedLdlt, x: *mut f64, steps: std::ops::Range<usize>) {
    let n = t.n;
    let fwd = t.pairs.fwd.as_ptr();
    let i0 = steps.start;
    unsafe {
        let mut w = [load::<K>(x, n, 0, n - 1); B];
        for k in 1..=B {
            w[k - 1] = load::<K>(x, n, i0 - k, n - 1 - (i0 - k));
        }
        for i in steps {
            let r = n - 1 - i;
            let c = fwd.add(i * B);
            let f = coefficients(c);
            let v = step::<K>(load::<K>(x, n, i, r), &f, &w);
            store::<K>(x, n, i, r, v);
            w = [v, w[0], w[1], w[2], w[3]];
        }
    }
}

/// Backward, both chains from the separator outwards: pair j (in `steps`, within 0..p) has
/// top row p − 1 − j and bottom row nb − 1 − j (reversed index); each entry scaled by its
/// 1/d first; the window read from x at the first.
///
/// # Safety
/// As for [`forward`], `steps` within 0..p.
#[target_feature(enable = "avx2")]
unsafe fn backward<const K: usize>(t: &TwistedLdlt, x: *mut f64, steps: std::ops::Range<usize>) {
    let (n, p, nb) = (t.n, t.p, t.nb);
    let bwd = t.pairs.bwd.as_ptr();
    let r0 = n - nb;
    let j0 = steps.start;
    unsafe {
        let mut w = [load::<K>(x, n, p, r0 - 1); B];
        for k in 1..=B {
            w[k - 1] = load::<K>(x, n, p - 1 - j0 + k, r0 + j0 - k);
        }
        for j in steps {
            let (i, r) = (p - 1 - j, r0 + j);
            let c = bwd.add(j * (B + 1));
            let f = coefficients(c);
            let d = coefficient(c.add(B));
            let mut v = load::<K>(x, n, i, r);
            if K >= 2 {
                v.y = _mm256_mul_pd(v.y, d.y);
            }
            if K % 2 == 1 {
                v.x = _mm_mul_pd(v.x, d.x);
            }
            let v = step::<K>(v, &f, &w);
            store::<K>(x, n, i, r, v);
            w = [v, w[0], w[1], w[2], w[3]];
        }
    }
}
