//! The row-major twisted solve of a lock-step batch: up to 16 columns stored row by row,
//! each row operation one vector operation over the columns, with the arithmetic of the
//! packed kernel of one column (so every column has the bits of its solve alone).

use super::TwistedLdlt;

impl TwistedLdlt {
    /// Widest block [`TwistedLdlt::solve_rows`] takes.
    pub const MAX_ROW_WIDTH: usize = 16;

    /// Solves A·X = B in place for `w` columns stored **row-major** (`x[i·w + c]`: row i of
    /// column c), so that each row operation is one vector operation over the columns (the
    /// lanes of a lock-step batch). Every column gets exactly the arithmetic of
    /// [`TwistedLdlt::solve_in_place`] (the packed kernel of half-bandwidth 5, 7, 9 or 11), so
    /// a column solved here equals, bit for bit, the same column solved alone. Returns false
    /// (x untouched) for another half-bandwidth or `w` beyond [`TwistedLdlt::MAX_ROW_WIDTH`].
    pub fn solve_rows(&self, x: &mut [f64], w: usize) -> bool {
        assert!(x.len() == self.n * w);
        macro_rules! widths {
            ($b:literal: $($k:literal)*) => {
                match w {
                    $($k => self.solve_rows_w::<$b, $k>(x),)*
                    _ => return false,
                }
            };
        }
        match self.b {
            5 => {
                #[cfg(target_arch = "x86_64")]
                if std::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports AVX2 (checked above).
                    return unsafe { self.solve_rows_avx2(x, w) };
                }
                widths!(5: 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
            }
            7 => widths!(7: 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16),
            9 => widths!(9: 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16),
            11 => widths!(11: 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16),
            _ => return false,
        }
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

    /// Row-major kernel: the formulas of `solve_packed`, each row a `[f64; W]`.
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
            for k in (2..=B).rev() {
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
        // the diagonal: separator rows here, chain rows in the backward sweep (as in
        // `solve_packed`: each entry scaled just before its backward step)
        for (row, d) in rows[p..p + b].iter_mut().zip(&self.inv_dt[p..p + b]) {
            for v in row.iter_mut() {
                *v *= d;
            }
        }
        let (inv_dt, inv_db) = (&self.inv_dt[..p], &self.inv_db[..nb]);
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
                for k in (2..=B).rev() {
                    let (l, a) = (lt[(i + k) * B + k - 1], rows[i + k]);
                    for c in 0..W {
                        far[c] += l * a[c];
                    }
                }
                let (mut v, next, l1) = (rows[i], rows[i + 1], lt[(i + 1) * B]);
                let d = inv_dt[i];
                for c in 0..W {
                    v[c] = (v[c] * d - far[c]) - l1 * next[c];
                }
                rows[i] = v;
            }
            if ip > 0 {
                ip -= 1;
                let r = n - 1 - ip;
                let mut far = [0.0; W];
                for k in (2..=B).rev() {
                    let (l, a) = (lb[(ip + k) * B + k - 1], rows[r - k]);
                    for c in 0..W {
                        far[c] += l * a[c];
                    }
                }
                let (mut v, next, l1) = (rows[r], rows[r - 1], lb[(ip + 1) * B]);
                let d = inv_db[ip];
                for c in 0..W {
                    v[c] = (v[c] * d - far[c]) - l1 * next[c];
                }
                rows[r] = v;
            }
        }
    }
}
