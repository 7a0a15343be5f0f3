//! The SYNTHETIC "measured" record of the compare tests, shared with
//! `examples/synthetic_measurement.rs` (which includes this file): a simulated contact force
//! moved along the track by a known offset, resampled at another spacing by linear
//! interpolation, with seeded normal noise. No line test is behind it.

/// Known offset of the record (m): measured(x + SHIFT) = simulated(x).
pub const SHIFT_M: f64 = 7.3;
/// Spacing of the record (m), unlike the run's v·dt.
pub const SPACING_M: f64 = 0.07;
/// Standard deviation of the added noise (N).
pub const NOISE_N: f64 = 5.0;
/// Seed of the noise.
pub const SEED: u64 = 42;

/// Deterministic normal noise: a 64-bit LCG (Knuth's MMIX constants) through Box–Muller.
pub fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    let mut u = || {
        s = s
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (a, b) = (u(), u());
            (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
        })
        .collect()
}

/// Linear interpolation of f(x) at p (x increasing; clamped to the end intervals).
pub fn interp(x: &[f64], f: &[f64], p: f64) -> f64 {
    let j = x.partition_point(|&v| v < p).clamp(1, x.len() - 1);
    let w = (p - x[j - 1]) / (x[j] - x[j - 1]);
    f[j - 1] + (f[j] - f[j - 1]) * w
}

/// The record made from a simulated force f(x): positions every [`SPACING_M`] from
/// x₀ + [`SHIFT_M`] over the shifted run, force f(x − SHIFT) + [`NOISE_N`]·ε.
pub fn record(x: &[f64], f: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let first = x[0] + SHIFT_M;
    let last = x[x.len() - 1] + SHIFT_M;
    let n = ((last - first) / SPACING_M).floor() as usize;
    let e = noise(n, SEED);
    let xm: Vec<f64> = (0..n).map(|j| first + j as f64 * SPACING_M).collect();
    let fm = xm
        .iter()
        .zip(&e)
        .map(|(&p, &z)| interp(x, f, p - SHIFT_M) + NOISE_N * z)
        .collect();
    (xm, fm)
}
