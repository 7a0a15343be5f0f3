//! The twisted solve of a column whose right-hand side is a few neighbouring entries (a
//! contact point's Hermite load), over only the rows where its solution is not zero.
//!
//! K_eff = K + a₀M + … is dominated by the mass term at the time steps used
//! (a₀ = 1/(βΔt²) ≈ 1.6·10⁷ s⁻² at Δt = 0.5 ms), so K_eff⁻¹N decays fast along the line:
//! on en50318 a contact column has ≈ 900 non-zero rows either side of its load, of 9 600,
//! and with flush-to-zero on, the rest are exactly +0. The full solve still walks every
//! row. Here the forward sweep runs from the load until B consecutive results are exactly
//! zero (from then on every result of the full solve is +0: zero right-hand side, zero
//! window), and the backward sweep from there back past the load until B zeros again.
//!
//! Every entry computed gets the IEEE operations of the full solve in the same order (the
//! chain formulas of `forward_chains`/`backward_chains`, far sum in decreasing k), and every
//! entry left out is the +0 the full solve computes there, so the column equals the full
//! solve's bit for bit (tested in `linalg`). The sweeps must stay inside the chains' main
//! rows (away from both ends' short rows and the middle separator); when they would not,
//! the solve gives up and the caller solves the column in full.

use super::TwistedLdlt;

/// One chain of the factor of half-bandwidth `B` (5: a simple catenary; 7: a stitched one;
/// 9, 11: an overlap of two sections, unstitched and stitched),
/// indexed along it: the top chain in natural row order, the bottom chain (`BOTTOM`) in
/// reversed order (`row = n − 1 − t`).
struct Chain<'a, const B: usize, const BOTTOM: bool> {
    l: &'a [f64],
    inv_d: &'a [f64],
    n: usize,
}

impl<const B: usize, const BOTTOM: bool> Chain<'_, B, BOTTOM> {
    #[inline(always)]
    fn row(&self, t: usize) -> usize {
        if BOTTOM { self.n - 1 - t } else { t }
    }

    /// The sweeps along the chain for a load on chain rows t0..=t1 (see
    /// [`TwistedLdlt::solve_local`]); `p` bounds the main rows. The window of the B last
    /// results is kept in registers (reading them back from `x` put a store-to-load
    /// forwarding delay on every row's critical path).
    #[inline(always)]
    fn solve(&self, x: &mut [f64], t0: usize, t1: usize, p: usize) -> Option<(usize, usize)> {
        let l = self.l;
        assert!(t0 >= B && l.len() >= (p + B) * B && self.inv_d.len() >= p && x.len() == self.n);
        // forward from t0: y_t = (b_t − Σ_{k=B..2} L[t][t−k]·y_{t−k}) − L[t][t−1]·y_{t−1}
        let mut w = [0.0f64; B]; // w[k − 1] = y_{t−k}
        for k in 1..=B {
            w[k - 1] = x[self.row(t0 - k)];
        }
        let mut t = t0;
        let mut zeros = 0;
        let end = loop {
            if t >= p {
                return None;
            }
            let c = &l[t * B..t * B + B];
            let mut far = 0.0;
            for k in (2..=B).rev() {
                far += c[k - 1] * w[k - 1];
            }
            let v = (x[self.row(t)] - far) - c[0] * w[0];
            x[self.row(t)] = v;
            w = std::array::from_fn(|k| if k == 0 { v } else { w[k - 1] });
            zeros = if v == 0.0 { zeros + 1 } else { 0 };
            if t >= t1 && zeros >= B {
                break t;
            }
            t += 1;
        };
        // backward from `end` down (the entries above it are the full solve's +0):
        // x_t = (y_t/d_t − Σ_{k=B..2} L[t+k][t]·x_{t+k}) − L[t+1][t]·x_{t+1}
        for k in 1..=B {
            w[k - 1] = x[self.row(end + k)];
        }
        let mut t = end;
        let mut zeros = 0;
        let start = loop {
            let mut far = 0.0;
            for k in (2..=B).rev() {
                far += l[(t + k) * B + k - 1] * w[k - 1];
            }
            let v = (x[self.row(t)] * self.inv_d[t] - far) - l[(t + 1) * B] * w[0];
            x[self.row(t)] = v;
            w = std::array::from_fn(|k| if k == 0 { v } else { w[k - 1] });
            zeros = if v == 0.0 { zeros + 1 } else { 0 };
            if (t < t0 && zeros >= B) || t == 0 {
                break t;
            }
            t -= 1;
        };
        let (a, b) = (self.row(start), self.row(end));
        Some((a.min(b), a.max(b) + 1))
    }
}

impl TwistedLdlt {
    /// Solves K_eff·z = b in place for one column `x` (length n) that is +0 outside rows
    /// `first..=last` (its load), touching only the rows where z is not zero. Returns the
    /// rows written (`lo..hi`; every other entry of z is the +0 already there), or None when
    /// the sweeps would leave the chains' main rows: `x` is then partly solved, and the
    /// caller re-places the load and solves it in full.
    pub fn solve_local(&self, x: &mut [f64], first: usize, last: usize) -> Option<(usize, usize)> {
        match self.b {
            5 => self.solve_local_b::<5>(x, first, last),
            7 => self.solve_local_b::<7>(x, first, last),
            9 => self.solve_local_b::<9>(x, first, last),
            11 => self.solve_local_b::<11>(x, first, last),
            _ => None,
        }
    }

    #[inline(always)]
    fn solve_local_b<const B: usize>(
        &self,
        x: &mut [f64],
        first: usize,
        last: usize,
    ) -> Option<(usize, usize)> {
        let (n, p, nb) = (self.n, self.p, self.nb);
        if x.len() != n || first > last || last >= n || nb < p {
            return None;
        }
        if last < p && first >= B {
            let chain = Chain::<B, false> {
                l: &self.lt,
                inv_d: &self.inv_dt,
                n,
            };
            chain.solve(x, first, last, p)
        } else if first >= p + B && n - 1 - last >= B {
            let chain = Chain::<B, true> {
                l: &self.lb,
                inv_d: &self.inv_db,
                n,
            };
            chain.solve(x, n - 1 - last, n - 1 - first, p)
        } else {
            None
        }
    }
}
