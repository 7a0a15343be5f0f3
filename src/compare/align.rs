//! Bringing two force records onto one position grid and finding the offset between them.
//!
//! Grid: the positions `k·dx` (k an integer), so two records resampled with the same `dx`
//! share their grid points wherever they overlap. Resampling is linear interpolation between
//! the two neighbouring samples, `f(x) = f₀ + (f₁ − f₀)(x − x₀)/(x₁ − x₀)`: exact for a
//! signal linear between samples, and a mild low-pass otherwise (never aliasing when the grid
//! is at least as fine as the record, which is how [`super::compare`] chooses `dx`).
//!
//! Offset: the lag `L` (grid steps) that maximises the Pearson correlation coefficient of the
//! simulated window `s[k]` with the measured `m[k + L]` over their overlap, among the lags
//! with `|L·dx| ≤ max shift` and an overlap of at least the given length. The sums
//! `Σ s·m` for every lag come from one FFT convolution (`realfft`); the per-lag means and
//! energies over the overlap from prefix sums, so the coefficient is exact at every lag.

use realfft::RealFftPlanner;

/// A record resampled on the grid `k·dx`, `k = k0 .. k0 + values.len()`.
#[derive(Clone, Debug, PartialEq)]
pub struct OnGrid {
    pub k0: i64,
    pub values: Vec<f64>,
}

/// The values at the grid points `ka ..= kb` (clamped) of a series starting at grid index
/// `k0`.
pub fn cut(k0: i64, values: &[f64], ka: i64, kb: i64) -> &[f64] {
    let n = values.len() as i64;
    let a = (ka - k0).clamp(0, n) as usize;
    let b = (kb - k0 + 1).clamp(0, n) as usize;
    &values[a..b.max(a)]
}

impl OnGrid {
    /// Last grid index.
    pub fn k1(&self) -> i64 {
        self.k0 + self.values.len() as i64 - 1
    }
}

/// Linear interpolation of `(x, f)` (x strictly increasing) at the grid points inside
/// `[x₀, xₙ]`.
pub fn resample(x: &[f64], f: &[f64], dx: f64) -> OnGrid {
    let n = x.len().min(f.len());
    if n < 2 {
        return OnGrid {
            k0: 0,
            values: Vec::new(),
        };
    }
    // a grid point within 1e-9 steps of an end counts as inside
    let k0 = (x[0] / dx - 1e-9).ceil() as i64;
    let k1 = (x[n - 1] / dx + 1e-9).floor() as i64;
    let mut values = Vec::with_capacity((k1 - k0 + 1).max(0) as usize);
    let mut j = 0;
    for k in k0..=k1 {
        let p = (k as f64 * dx).clamp(x[0], x[n - 1]);
        while j + 2 < n && x[j + 1] < p {
            j += 1;
        }
        let (x0, x1) = (x[j], x[j + 1]);
        let w = ((p - x0) / (x1 - x0)).clamp(0.0, 1.0);
        values.push(f[j] + (f[j + 1] - f[j]) * w);
    }
    OnGrid { k0, values }
}

/// The lag found and its correlation coefficient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lag {
    /// Grid steps: the measured sample at `k + steps` matches the simulated one at `k`.
    pub steps: i64,
    /// Pearson correlation coefficient over the overlap at that lag.
    pub correlation: f64,
}

fn prefix(v: &[f64], sq: bool) -> Vec<f64> {
    let mut p = Vec::with_capacity(v.len() + 1);
    p.push(0.0);
    let mut acc = 0.0;
    for &x in v {
        acc += if sq { x * x } else { x };
        p.push(acc);
    }
    p
}

/// `c[D + ns − 1] = Σᵢ s[i]·m[i + D]` for every `D` in `−(ns − 1) ..= nm − 1` (linear
/// cross-correlation, by FFT convolution of `m` with `s` reversed).
pub fn cross_correlation(s: &[f64], m: &[f64]) -> Vec<f64> {
    let (ns, nm) = (s.len(), m.len());
    if ns == 0 || nm == 0 {
        return Vec::new();
    }
    let n = (ns + nm - 1).next_power_of_two().max(2);
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(n);
    let inv = planner.plan_fft_inverse(n);
    let mut a = vec![0.0; n];
    let mut b = vec![0.0; n];
    a[..nm].copy_from_slice(m);
    for (i, &v) in s.iter().rev().enumerate() {
        b[i] = v;
    }
    let mut fa = fwd.make_output_vec();
    let mut fb = fwd.make_output_vec();
    // lengths match the plan, so these cannot fail
    let _ = fwd.process(&mut a, &mut fa);
    let _ = fwd.process(&mut b, &mut fb);
    for (x, y) in fa.iter_mut().zip(&fb) {
        *x *= *y;
    }
    let mut out = inv.make_output_vec();
    let _ = inv.process(&mut fa, &mut out);
    out.truncate(ns + nm - 1);
    for v in &mut out {
        *v /= n as f64;
    }
    out
}

/// How many lags are searched between two calls of the `stopped` callback of [`best_lag`].
const LAGS_PER_CHECK: i64 = 1 << 14;

/// The best lag of `m` (measured, first grid index `km0`) against `s` (simulated window,
/// first grid index `kw0`): see the module docs. `None` if no allowed lag has an overlap of
/// `min_overlap` points with non-zero variance, or if `stopped()` says to stop (it is asked
/// every `LAGS_PER_CHECK` lags).
///
/// Only the lags at which the two overlap by `min_overlap` points are visited: with
/// `d = kw0 + lag − km0`, the overlap is `min(ns, nm − d) − max(0, −d)`, which needs
/// `−(ns − min) ≤ d ≤ nm − min`; so the search takes at most `ns + nm` steps, whatever
/// `max_lag` (up to `i64::MAX / 4`) allows.
pub fn best_lag(
    s: &[f64],
    kw0: i64,
    m: &[f64],
    km0: i64,
    max_lag: i64,
    min_overlap: usize,
    stopped: &dyn Fn() -> bool,
) -> Option<Lag> {
    let (ns, nm) = (s.len() as i64, m.len() as i64);
    let min_n = min_overlap.max(2) as i64;
    if ns < min_n || nm < min_n {
        return None;
    }
    let max_lag = max_lag.clamp(0, i64::MAX / 4);
    let base = kw0.saturating_sub(km0);
    let lo = (-max_lag).max((min_n - ns).saturating_sub(base));
    let hi = max_lag.min((nm - min_n).saturating_sub(base));
    if lo > hi {
        return None;
    }
    let c = cross_correlation(s, m);
    let (ps, ps2, pm, pm2) = (
        prefix(s, false),
        prefix(s, true),
        prefix(m, false),
        prefix(m, true),
    );
    let mut best: Option<Lag> = None;
    for lag in lo..=hi {
        if (lag - lo) % LAGS_PER_CHECK == 0 && stopped() {
            return None;
        }
        // measured index j = i + d for simulated window index i
        let d = base + lag;
        let (i0, i1) = ((-d).max(0), ns.min(nm - d));
        if i1 - i0 < min_n {
            continue;
        }
        let n = (i1 - i0) as f64;
        let (a, b) = (i0 as usize, i1 as usize);
        let (ja, jb) = ((i0 + d) as usize, (i1 + d) as usize);
        let (ss, ss2) = (ps[b] - ps[a], ps2[b] - ps2[a]);
        let (sm, sm2) = (pm[jb] - pm[ja], pm2[jb] - pm2[ja]);
        let sxy = c[(d + ns - 1) as usize];
        let cov = sxy - ss * sm / n;
        let vs = ss2 - ss * ss / n;
        let vm = sm2 - sm * sm / n;
        if vs <= 0.0 || vm <= 0.0 {
            continue;
        }
        let r = cov / (vs * vm).sqrt();
        if best.is_none_or(|b| r > b.correlation) {
            best = Some(Lag {
                steps: lag,
                correlation: r,
            });
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resample_is_exact_for_linear_signals() {
        let x: Vec<f64> = (0..50)
            .map(|i| 0.05 + 0.3 * i as f64 + 0.05 * (i % 3) as f64)
            .collect();
        let f: Vec<f64> = x.iter().map(|x| 2.0 * x + 1.0).collect();
        let g = resample(&x, &f, 0.1);
        assert_eq!(g.k0, 1);
        for (i, v) in g.values.iter().enumerate() {
            let p = (g.k0 + i as i64) as f64 * 0.1;
            assert!((v - (2.0 * p + 1.0)).abs() < 1e-9, "{p}: {v}");
        }
        assert!(g.k1() as f64 * 0.1 <= x[49] + 1e-9);
    }

    #[test]
    fn fft_cross_correlation_equals_direct_sums() {
        let s: Vec<f64> = (0..37).map(|i| ((i * 7 % 11) as f64).sin()).collect();
        let m: Vec<f64> = (0..53).map(|i| ((i * 5 % 13) as f64).cos()).collect();
        let c = cross_correlation(&s, &m);
        for d in -36i64..=52 {
            let direct: f64 = (0..37i64)
                .filter(|i| (0..53).contains(&(i + d)))
                .map(|i| s[i as usize] * m[(i + d) as usize])
                .sum();
            assert!((c[(d + 36) as usize] - direct).abs() < 1e-9, "d {d}");
        }
    }

    #[test]
    fn finds_a_known_lag() {
        let sig = |k: i64| ((k as f64) * 0.37).sin() + 0.5 * ((k as f64) * 0.051).cos();
        // simulated window k = 100 .. 300; measured k = 40 .. 500 holds sig(k − 17)
        let s: Vec<f64> = (100..300).map(sig).collect();
        let m: Vec<f64> = (40..500).map(|k| sig(k - 17)).collect();
        let lag = best_lag(&s, 100, &m, 40, 40, 100, &|| false).unwrap();
        assert_eq!(lag.steps, 17);
        assert!((lag.correlation - 1.0).abs() < 1e-9);
        // outside the allowed shift: not found there
        assert_ne!(
            best_lag(&s, 100, &m, 40, 10, 100, &|| false).unwrap().steps,
            17
        );
    }

    /// A max lag of any size searches only where the records overlap: the lag found is the
    /// same as with a max lag just covering the overlap, and no index wraps.
    #[test]
    fn a_huge_max_lag_searches_only_the_overlap() {
        let sig = |k: i64| ((k as f64) * 0.37).sin() + 0.5 * ((k as f64) * 0.051).cos();
        let s: Vec<f64> = (100..300).map(sig).collect();
        let m: Vec<f64> = (40..500).map(|k| sig(k - 17)).collect();
        let calls = std::cell::Cell::new(0);
        let count = || {
            calls.set(calls.get() + 1);
            false
        };
        for max_lag in [1000, i64::MAX, i64::MAX / 4, 1 << 62] {
            let lag = best_lag(&s, 100, &m, 40, max_lag, 100, &count).unwrap();
            assert_eq!(lag.steps, 17, "max lag {max_lag}");
        }
        // the records far apart: no overlap at any lag, at once
        assert!(
            best_lag(
                &s,
                i64::MAX / 2,
                &m,
                -(i64::MAX / 2),
                i64::MAX,
                100,
                &|| false
            )
            .is_none()
        );
        assert!(best_lag(&s, 100, &m, 40, 1000, 100, &|| true).is_none());
    }
}
