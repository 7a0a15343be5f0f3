//! Post-processing of a run's contact-force time series per EN 50317 / EN 50318.
//!
//! Everything here is pure: slices in, numbers out. The standards evaluate the contact
//! force low-pass filtered to 0–20 Hz (zero phase, so peaks are not shifted along the
//! track) over an analysis window of the line, and report the mean `Fm`, the standard
//! deviation `σ`, the statistical extremes `Fm ± 3σ`, the actual extremes of the filtered
//! force and the share of contact loss (raw force ≤ 0).

use std::f64::consts::PI;
use std::ops::Range;

pub use crate::case::FILTER_ORDER;
pub use crate::dynamics::loss::LossDetector;
use crate::dynamics::output::ContactLossEvent;

// ---------------------------------------------------------------------------------------
// Zero-phase Butterworth low-pass
// ---------------------------------------------------------------------------------------

/// One second-order section in direct form II transposed, `a0` normalised to 1:
/// `H(z) = (b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Clone, Copy, Debug)]
struct Section {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
}

impl Section {
    /// Gain of the section at DC (z = 1), from the stored coefficients, so the steady state
    /// below is the exact fixed point of the recursion as it is evaluated.
    fn dc_gain(&self) -> f64 {
        (self.b0 + self.b1 + self.b2) / (1.0 + self.a1 + self.a2)
    }

    /// State `(z1, z2)` of the section after an infinitely long constant unit input
    /// (the `lfilter_zi` of the section).
    fn unit_steady_state(&self) -> (f64, f64) {
        let g = self.dc_gain();
        (
            self.b1 + self.b2 - (self.a1 + self.a2) * g,
            self.b2 - self.a2 * g,
        )
    }

    /// Filters `data` in place starting from state `(z1, z2)`.
    fn run(&self, data: &mut [f64], mut z1: f64, mut z2: f64) {
        for v in data.iter_mut() {
            let x = *v;
            let y = self.b0 * x + z1;
            z1 = self.b1 * x - self.a1 * y + z2;
            z2 = self.b2 * x - self.a2 * y;
            *v = y;
        }
    }
}

/// Digital Butterworth low-pass of even `order` as `order / 2` second-order sections.
///
/// The analog prototype with cutoff 1 rad/s factorises into sections
/// `1 / (s² + 2 sin θₖ s + 1)`, `θₖ = π (2k + 1) / (2·order)`, `k = 0 .. order/2`.
/// The bilinear transform with prewarping, `s = (1 − z⁻¹) / (K (1 + z⁻¹))`,
/// `K = tan(π fc / fs)`, maps the analog cutoff exactly onto `fc` and gives per section
///
/// `H(z) = K² (1 + z⁻¹)² / [(1 + aK + K²) + 2(K² − 1) z⁻¹ + (1 − aK + K²) z⁻²]`, `a = 2 sin θₖ`.
///
/// Sections (instead of one transfer function of degree `order`) keep the poles accurate
/// when `fc ≪ fs` (e.g. 20 Hz at 20 kHz, where all poles crowd near z = 1).
fn butterworth_sections(order: usize, sample_rate_hz: f64, cutoff_hz: f64) -> Vec<Section> {
    assert!(
        (2..=8).contains(&order) && order.is_multiple_of(2),
        "Butterworth order must be even and in 2..=8, got {order}"
    );
    assert!(
        sample_rate_hz.is_finite() && sample_rate_hz > 0.0,
        "sample rate must be positive, got {sample_rate_hz}"
    );
    assert!(
        cutoff_hz > 0.0 && cutoff_hz < 0.5 * sample_rate_hz,
        "cutoff {cutoff_hz} Hz must lie in (0, fs/2 = {} Hz)",
        0.5 * sample_rate_hz
    );
    let k = (PI * cutoff_hz / sample_rate_hz).tan();
    let k2 = k * k;
    (0..order / 2)
        .map(|i| {
            let theta = PI * (2 * i + 1) as f64 / (2 * order) as f64;
            let a = 2.0 * theta.sin();
            let a0 = 1.0 + a * k + k2;
            let g = k2 / a0;
            Section {
                b0: g,
                b1: 2.0 * g,
                b2: g,
                a1: 2.0 * (k2 - 1.0) / a0,
                a2: (1.0 - a * k + k2) / a0,
            }
        })
        .collect()
}

/// Runs the cascade over `data` in place, every section starting from the steady state
/// that a constant input equal to `data[0]` would have produced.
fn run_cascade(sections: &[Section], data: &mut [f64]) {
    let Some(&first) = data.first() else { return };
    // Level of the constant at the input of the current section.
    let mut level = first;
    for s in sections {
        let (z1, z2) = s.unit_steady_state();
        s.run(data, z1 * level, z2 * level);
        level *= s.dc_gain();
    }
}

/// Relative size to which the start-up transient of each pass must have decayed before
/// the real data begin (see [`pad_len`]).
const PAD_TRANSIENT_DECAY: f64 = 1e-6;

/// Padding length used by [`lowpass_zero_phase`]: long enough for the start-up transient of
/// each pass (the padded signal is only approximately constant at its start, e.g. a ramp)
/// to decay by [`PAD_TRANSIENT_DECAY`] before the real data: the slowest mode decays as
/// `rᴸ` with `r = max √a2` the largest pole radius, so `L = ⌈ln(decay) / ln r⌉`
/// (≈ 0.57 s for order 4 at fc = 20 Hz, at any fs). At least scipy's `3·(order + 1)`,
/// at most `n − 1`.
fn pad_len(n: usize, sections: &[Section]) -> usize {
    // Butterworth sections always have a complex-conjugate pole pair of radius √a2.
    let r = sections.iter().map(|s| s.a2.sqrt()).fold(0.0, f64::max);
    let settle = if r > 0.0 && r < 1.0 {
        (PAD_TRANSIENT_DECAY.ln() / r.ln()).ceil() as usize
    } else {
        0
    };
    settle
        .max(3 * (2 * sections.len() + 1))
        .min(n.saturating_sub(1))
}

/// Zero-phase Butterworth low-pass (the "0–20 Hz" filter of EN 50317 / EN 50318).
///
/// Design: the analog Butterworth prototype `|Hₐ(jΩ)|² = 1 / (1 + Ω^(2·order))` is mapped by
/// the bilinear transform with frequency prewarping, `Ω = tan(π f / fs) / tan(π fc / fs)`,
/// and realised as `order / 2` cascaded second-order sections (stable and accurate also
/// for fc = 20 Hz at fs = 20 kHz).
///
/// Application (filtfilt): the signal is extended at both ends by odd-symmetric reflection
/// (`2·x₀ − x_i`, so value and slope are continuous), run forward through the cascade,
/// reversed, run again and reversed back. Each pass starts from the steady state of a
/// constant input equal to its first sample (scipy's `sosfilt_zi`), so a constant passes
/// unchanged with no edge transient. The two passes cancel the phase and square the
/// magnitude: the response is
///
/// `|H(f)|² = 1 / (1 + (tan(π f / fs) / tan(π fc / fs))^(2·order))`,
///
/// real and non-negative, equal to 1/2 (−6 dB) at `f = fc`.
///
/// The padding is long enough for each pass's start-up transient to decay by 10⁻⁶ before
/// the real data (about `13.8 / (2π fc sin(π / (2·order)))` seconds, e.g. 0.57 s for
/// order 4 at 20 Hz; far longer than scipy's `3·(order + 1)` samples, which leave
/// visible edge transients when fc ≪ fs), at most `n − 1` samples. What remains at the
/// ends is only the effect of the reflection itself (curvature flips sign at the edge).
///
/// # Panics
/// If `order` is not even in `2..=8`, or `cutoff_hz` is not in `(0, sample_rate_hz / 2)`.
pub fn lowpass_zero_phase(
    signal: &[f64],
    sample_rate_hz: f64,
    cutoff_hz: f64,
    order: usize,
) -> Vec<f64> {
    let sections = butterworth_sections(order, sample_rate_hz, cutoff_hz);
    let n = signal.len();
    if n == 0 {
        return Vec::new();
    }
    let pad = pad_len(n, &sections);
    let (first, last) = (signal[0], signal[n - 1]);
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((1..=pad).rev().map(|i| 2.0 * first - signal[i]));
    ext.extend_from_slice(signal);
    ext.extend((1..=pad).map(|i| 2.0 * last - signal[n - 1 - i]));

    run_cascade(&sections, &mut ext);
    ext.reverse();
    run_cascade(&sections, &mut ext);
    ext.reverse();

    ext.truncate(pad + n);
    ext.drain(..pad);
    ext
}

// ---------------------------------------------------------------------------------------
// Statistics
// ---------------------------------------------------------------------------------------

/// The EN 50317 contact-force statistics over the analysis window.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ForceStatistics {
    /// Mean of the filtered force `Fm` (N).
    pub mean_n: f64,
    /// Standard deviation of the filtered force `σ` (N), population (divide by N).
    pub std_n: f64,
    /// Statistical maximum `Fm + 3σ` (N).
    pub stat_max_n: f64,
    /// Statistical minimum `Fm − 3σ` (N).
    pub stat_min_n: f64,
    /// Actual maximum of the filtered force (N).
    pub max_n: f64,
    /// Actual minimum of the filtered force (N).
    pub min_n: f64,
    /// Share of samples with raw force ≤ 0, in percent (time share at a fixed step).
    pub loss_percent: f64,
    /// Number of samples in the window.
    pub samples: usize,
}

/// Mean and population standard deviation (divide by N), two-pass for accuracy.
/// `(NaN, NaN)` for an empty slice.
pub fn mean_std(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Largest absolute value; 0 for an empty slice (NaN entries are ignored).
pub fn max_abs(values: &[f64]) -> f64 {
    values.iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Statistics over the samples with index in `window` (clamped to the shorter series).
///
/// Mean, σ (population), `Fm ± 3σ`, max and min are taken from `filtered`;
/// `loss_percent = 100 · #{raw ≤ 0} / N` from `raw`. An empty window gives `samples = 0`
/// and NaN for every value.
pub fn force_statistics(raw: &[f64], filtered: &[f64], window: Range<usize>) -> ForceStatistics {
    let end = window.end.min(raw.len()).min(filtered.len());
    let start = window.start.min(end);
    let f = &filtered[start..end];
    let r = &raw[start..end];
    let samples = f.len();
    if samples == 0 {
        return ForceStatistics {
            mean_n: f64::NAN,
            std_n: f64::NAN,
            stat_max_n: f64::NAN,
            stat_min_n: f64::NAN,
            max_n: f64::NAN,
            min_n: f64::NAN,
            loss_percent: f64::NAN,
            samples: 0,
        };
    }
    let (mean, std) = mean_std(f);
    let lost = r.iter().filter(|&&v| v <= 0.0).count();
    ForceStatistics {
        mean_n: mean,
        std_n: std,
        stat_max_n: mean + 3.0 * std,
        stat_min_n: mean - 3.0 * std,
        max_n: f.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        min_n: f.iter().copied().fold(f64::INFINITY, f64::min),
        loss_percent: 100.0 * lost as f64 / samples as f64,
        samples,
    }
}

/// Index range of the samples whose position lies in `[a, b]` (both ends inclusive);
/// `x_m` must be monotonically increasing. Empty (at the insertion point of `a`) when no
/// sample lies inside or `a > b`.
pub fn window_indices(x_m: &[f64], a: f64, b: f64) -> Range<usize> {
    let start = x_m.partition_point(|&x| x < a);
    let end = x_m.partition_point(|&x| x <= b).max(start);
    start..end
}

// ---------------------------------------------------------------------------------------
// Contact loss
// ---------------------------------------------------------------------------------------

/// Contact-loss intervals: maximal runs of consecutive samples with `raw ≤ 0`.
///
/// An interval starts at the first sample with `raw ≤ 0` and ends at the first following
/// sample with `raw > 0`, or at the last sample if the series ends in loss (then a
/// one-sample loss at the very end has zero duration). Same result as feeding the series
/// to a [`LossDetector`].
pub fn contact_loss_events(
    pantograph: usize,
    time_s: &[f64],
    x_m: &[f64],
    raw: &[f64],
) -> Vec<ContactLossEvent> {
    let n = time_s.len().min(x_m.len()).min(raw.len());
    let mut detector = LossDetector::new(pantograph);
    let mut events: Vec<ContactLossEvent> = (0..n)
        .filter_map(|i| detector.push(time_s[i], x_m[i], raw[i]))
        .collect();
    events.extend(detector.finish());
    events
}

// ---------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;

    /// The analytic zero-phase (filtfilt) magnitude: |H|² of the prewarped Butterworth.
    fn filtfilt_gain(f: f64, fs: f64, fc: f64, order: usize) -> f64 {
        let r = (PI * f / fs).tan() / (PI * fc / fs).tan();
        1.0 / (1.0 + r.powi(2 * order as i32))
    }

    fn sine(n: usize, fs: f64, f: f64, amp: f64) -> Vec<f64> {
        (0..n)
            .map(|i| amp * (2.0 * PI * f * i as f64 / fs).sin())
            .collect()
    }

    /// Least-squares fit of `c·sin + s·cos` at frequency `f` over `range`:
    /// returns (amplitude, phase relative to sin).
    fn fit_sine(y: &[f64], fs: f64, f: f64, range: Range<usize>) -> (f64, f64) {
        let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in range {
            let w = 2.0 * PI * f * i as f64 / fs;
            let (s, c) = w.sin_cos();
            ss += s * s;
            sc += s * c;
            cc += c * c;
            ys += y[i] * s;
            yc += y[i] * c;
        }
        let det = ss * cc - sc * sc;
        let a = (ys * cc - yc * sc) / det;
        let b = (yc * ss - ys * sc) / det;
        (a.hypot(b), b.atan2(a))
    }

    /// Cheap deterministic pseudo-random numbers in [-1, 1).
    fn lcg(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
            })
            .collect()
    }

    #[test]
    fn design_matches_prewarped_butterworth_and_is_stable() {
        for &fs in &[2000.0, 5000.0, 20000.0] {
            for order in [2, 4, 6, 8] {
                let fc = 20.0;
                let sections = butterworth_sections(order, fs, fc);
                assert_eq!(sections.len(), order / 2);
                for s in &sections {
                    // Stability triangle: both poles strictly inside the unit circle.
                    assert!(s.a2.abs() < 1.0 && s.a1.abs() < 1.0 + s.a2, "{s:?}");
                }
                for &f in &[0.0, 1.0, 10.0, 19.0, 20.0, 21.0, 30.0, 40.0, 100.0] {
                    let w = 2.0 * PI * f / fs;
                    // |H(e^{jw})|² of the cascade, evaluated from the coefficients.
                    let mut mag2 = 1.0;
                    for s in &sections {
                        let num = [
                            s.b0 + s.b1 * w.cos() + s.b2 * (2.0 * w).cos(),
                            -s.b1 * w.sin() - s.b2 * (2.0 * w).sin(),
                        ];
                        let den = [
                            1.0 + s.a1 * w.cos() + s.a2 * (2.0 * w).cos(),
                            -s.a1 * w.sin() - s.a2 * (2.0 * w).sin(),
                        ];
                        mag2 *= (num[0] * num[0] + num[1] * num[1])
                            / (den[0] * den[0] + den[1] * den[1]);
                    }
                    let want = filtfilt_gain(f, fs, fc, order);
                    assert!(
                        (mag2 - want).abs() <= 1e-8 * want,
                        "fs {fs} order {order} f {f}: |H|² {mag2} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn constant_passes_exactly_including_ends() {
        for &fs in &[2000.0, 20000.0] {
            for order in [2, 4, 8] {
                for &n in &[1usize, 2, 7, 100, 50_000] {
                    let c = 123.456;
                    let y = lowpass_zero_phase(&vec![c; n], fs, 20.0, order);
                    assert_eq!(y.len(), n);
                    for (i, v) in y.iter().enumerate() {
                        assert!(
                            (v - c).abs() <= 1e-9 * c,
                            "fs {fs} order {order} n {n} i {i}: {v}"
                        );
                    }
                }
            }
        }
        assert!(lowpass_zero_phase(&[], 2000.0, 20.0, 4).is_empty());
    }

    #[test]
    fn linear_ramp_passes_including_ends() {
        // The zero-phase response is real and even with H(0) = 1, so H'(0) = 0 and a ramp
        // passes unchanged; the odd reflection continues a ramp exactly, so only the
        // start-up transient of each pass could disturb the ends (it must have decayed).
        for &fs in &[2000.0, 20000.0] {
            for order in [2, 4, 8] {
                let n = (3.0 * fs) as usize;
                let x: Vec<f64> = (0..n).map(|i| 100.0 + 50.0 * i as f64 / fs).collect();
                let y = lowpass_zero_phase(&x, fs, 20.0, order);
                let err = (0..n).map(|i| (y[i] - x[i]).abs()).fold(0.0, f64::max);
                assert!(err < 1e-5 * 50.0, "fs {fs} order {order}: max error {err}");
            }
        }
    }

    #[test]
    fn slow_sine_keeps_amplitude_and_phase() {
        let (fs, f, amp) = (2000.0, 2.0, 80.0);
        let n = 10 * 2000; // 10 s, 20 periods
        let x = sine(n, fs, f, amp);
        let y = lowpass_zero_phase(&x, fs, 20.0, 4);
        // Middle part: 2 s .. 8 s (integer number of periods).
        let mid = 4000..16000;
        let max_err = mid.clone().map(|i| (y[i] - x[i]).abs()).fold(0.0, f64::max);
        assert!(max_err < 1e-3 * amp, "max error {max_err}");
        let (a, phase) = fit_sine(&y, fs, f, mid);
        assert!((a / amp - 1.0).abs() < 1e-3, "amplitude ratio {}", a / amp);
        assert!(phase.abs() < 1e-4, "phase {phase}");
    }

    #[test]
    fn gain_equals_analytic_filtfilt_magnitude() {
        let fc = 20.0;
        // 20 Hz gives exactly 1/2 (-6 dB); 40 Hz tests the stop-band slope.
        for &fs in &[2000.0, 20000.0] {
            for order in [2, 4, 8] {
                for &f in &[20.0, 40.0] {
                    let n = (4.0 * fs) as usize; // 4 s
                    let x = sine(n, fs, f, 1.0);
                    let y = lowpass_zero_phase(&x, fs, fc, order);
                    let mid = n / 4..3 * n / 4; // 2 s: whole periods of 20 and 40 Hz
                    let (a, phase) = fit_sine(&y, fs, f, mid);
                    let want = filtfilt_gain(f, fs, fc, order);
                    if order == 4 && f == 20.0 {
                        assert!((want - 0.5).abs() < 1e-12);
                    }
                    assert!(
                        (a / want - 1.0).abs() < 0.01,
                        "fs {fs} order {order} f {f}: gain {a} vs {want}"
                    );
                    assert!(
                        phase.abs() < 1e-3,
                        "fs {fs} order {order} f {f}: phase {phase}"
                    );
                }
            }
        }
    }

    #[test]
    fn noise_stays_bounded_at_high_sample_rate() {
        // fc/fs = 1e-3 with order 8: a single high-order polynomial would be ill-conditioned.
        let x = lcg(200_000, 7);
        let y = lowpass_zero_phase(&x, 20000.0, 20.0, 8);
        assert!(y.iter().all(|v| v.is_finite()));
        // White noise of variance 1/3 through a 20 Hz band out of 10 kHz: the output
        // variance is about (1/3)·(fc/(fs/2)) ≈ 7e-4, far below the input variance.
        let (_, std) = mean_std(&y);
        assert!(std < 0.05, "std {std}");
        assert!(max_abs(&y) < 0.5);
    }

    #[test]
    fn statistics_of_offset_sine() {
        // 100 samples per period, 10 periods: the discrete mean and σ are exact.
        let (offset, amp) = (150.0, 40.0);
        let n = 1000;
        let f: Vec<f64> = (0..n)
            .map(|i| offset + amp * (2.0 * PI * i as f64 / 100.0).sin())
            .collect();
        let s = force_statistics(&f, &f, 0..n);
        let sigma = amp / 2f64.sqrt();
        assert_eq!(s.samples, n);
        assert!((s.mean_n - offset).abs() < 1e-6);
        assert!((s.std_n - sigma).abs() < 1e-6);
        assert!((s.stat_max_n - (offset + 3.0 * sigma)).abs() < 1e-6);
        assert!((s.stat_min_n - (offset - 3.0 * sigma)).abs() < 1e-6);
        assert!((s.max_n - (offset + amp)).abs() < 1e-6);
        assert!((s.min_n - (offset - amp)).abs() < 1e-6);
        assert_eq!(s.loss_percent, 0.0);
    }

    #[test]
    fn statistics_window_and_loss_percent() {
        // Outside the window: huge values that would show up in every statistic.
        let mut filtered = vec![1e6; 30];
        let mut raw = vec![-1.0; 30];
        // Window 10..20: filtered alternates 90, 110 (mean 100, σ 10);
        // raw has 3 non-positive samples (one exactly 0) out of 10.
        for i in 10..20 {
            filtered[i] = if i % 2 == 0 { 90.0 } else { 110.0 };
            raw[i] = 50.0;
        }
        raw[11] = 0.0;
        raw[15] = -3.0;
        raw[19] = -1e-9;
        let s = force_statistics(&raw, &filtered, 10..20);
        assert_eq!(s.samples, 10);
        assert!((s.mean_n - 100.0).abs() < 1e-12);
        assert!((s.std_n - 10.0).abs() < 1e-12);
        assert_eq!((s.max_n, s.min_n), (110.0, 90.0));
        assert!((s.loss_percent - 30.0).abs() < 1e-12);
        // Window past the end is clamped; empty window gives NaN.
        assert_eq!(force_statistics(&raw, &filtered, 25..99).samples, 5);
        assert!((force_statistics(&raw, &filtered, 25..99).loss_percent - 100.0).abs() < 1e-12);
        let e = force_statistics(&raw, &filtered, 40..50);
        assert_eq!(e.samples, 0);
        assert!(e.mean_n.is_nan() && e.loss_percent.is_nan());
    }

    #[test]
    fn window_indices_are_inclusive() {
        let x: Vec<f64> = (0..11).map(|i| i as f64 * 0.5).collect(); // 0, 0.5, ..., 5
        assert_eq!(window_indices(&x, 1.0, 2.0), 2..5);
        assert_eq!(window_indices(&x, 0.9, 2.1), 2..5);
        assert_eq!(window_indices(&x, -10.0, 10.0), 0..11);
        assert_eq!(window_indices(&x, 6.0, 7.0), 11..11);
        assert_eq!(window_indices(&x, -2.0, -1.0), 0..0);
        assert!(window_indices(&x, 3.0, 2.0).is_empty());
        assert!(window_indices(&x, 1.1, 1.4).is_empty());
    }

    /// t = 0.1·i, x = 2·i; loss at samples 2..=4 and 8..=9 (end of the series).
    fn hand_made() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let raw = vec![10.0, 5.0, 0.0, -2.0, 0.0, 3.0, 8.0, 1.0, -1.0, -4.0];
        let t = (0..raw.len()).map(|i| 0.1 * i as f64).collect();
        let x = (0..raw.len()).map(|i| 2.0 * i as f64).collect();
        (t, x, raw)
    }

    fn event(start: usize, end: usize) -> ContactLossEvent {
        ContactLossEvent {
            pantograph: 1,
            start_s: 0.1 * start as f64,
            end_s: 0.1 * end as f64,
            start_m: 2.0 * start as f64,
            end_m: 2.0 * end as f64,
            overlap: None,
        }
    }

    #[test]
    fn contact_loss_events_on_hand_made_series() {
        let (t, x, raw) = hand_made();
        let ev = contact_loss_events(1, &t, &x, &raw);
        assert_eq!(ev, vec![event(2, 5), event(8, 9)]);
        assert!((ev[0].duration_s() - 0.3).abs() < 1e-12);
        // Series starting in loss; single-sample loss at the very end has zero length.
        let raw2 = [-1.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 0.0];
        assert_eq!(
            contact_loss_events(1, &t, &x, &raw2),
            vec![event(0, 1), event(9, 9)]
        );
        assert!(contact_loss_events(1, &t, &x, &[1.0; 10]).is_empty());
    }

    #[test]
    fn loss_detector_gives_identical_events() {
        let (t, x, raw) = hand_made();
        let mut d = LossDetector::new(1);
        let mut ev: Vec<_> = (0..raw.len())
            .filter_map(|i| d.push(t[i], x[i], raw[i]))
            .collect();
        assert_eq!(ev, vec![event(2, 5)]); // the first interval closes at sample 5
        ev.extend(d.finish());
        assert_eq!(ev, vec![event(2, 5), event(8, 9)]);
        assert_eq!(d.finish(), None);

        // Random series with many intervals: same events either way.
        let n = 5000;
        let raw: Vec<f64> = lcg(n, 3).iter().map(|v| v + 0.3).collect();
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let x: Vec<f64> = (0..n).map(|i| i as f64 * 0.08).collect();
        let batch = contact_loss_events(0, &t, &x, &raw);
        let mut d = LossDetector::new(0);
        let mut inc: Vec<_> = (0..n).filter_map(|i| d.push(t[i], x[i], raw[i])).collect();
        inc.extend(d.finish());
        let expected_runs = (0..n)
            .filter(|&i| raw[i] <= 0.0 && (i == 0 || raw[i - 1] > 0.0))
            .count();
        assert!(expected_runs > 100);
        assert_eq!(batch.len(), expected_runs);
        assert_eq!(inc, batch);
    }

    #[test]
    fn max_abs_and_mean_std() {
        assert_eq!(max_abs(&[1.0, -7.5, 3.0]), 7.5);
        assert_eq!(max_abs(&[]), 0.0);
        let (m, s) = mean_std(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!((m, s), (5.0, 2.0));
        let (m, s) = mean_std(&[]);
        assert!(m.is_nan() && s.is_nan());
    }
}
