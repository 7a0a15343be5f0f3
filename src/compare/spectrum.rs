//! Power spectral density by Welch's method.
//!
//! The record is cut into segments of `n` samples overlapping by half, each with its mean
//! removed and a Hann window `w[i] = sin²(π i / n)` applied; the one-sided density
//! `P(f_k) = c·|X_k|² / (fs·Σw²)` (`c = 2` except at 0 and fs/2) is averaged over the
//! segments, so `Σ P·Δf` is the variance of the record (Parseval), in N²/Hz for a force.

use realfft::RealFftPlanner;

/// A one-sided power spectral density.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Psd {
    /// Frequencies (Hz), `k·fs/n`.
    pub frequency_hz: Vec<f64>,
    /// Density at each frequency (unit² / Hz).
    pub density: Vec<f64>,
}

/// Welch PSD of `x` sampled at `fs` Hz with segments of `segment` samples (at least 8, at
/// most the record). Empty for a record shorter than 8 samples.
pub fn welch(x: &[f64], fs: f64, segment: usize) -> Psd {
    let n = segment.min(x.len());
    if n < 8 {
        return Psd {
            frequency_hz: Vec::new(),
            density: Vec::new(),
        };
    }
    let step = (n / 2).max(1);
    let w: Vec<f64> = (0..n)
        .map(|i| (std::f64::consts::PI * i as f64 / n as f64).sin().powi(2))
        .collect();
    let w2: f64 = w.iter().map(|v| v * v).sum();
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let mut buf = fft.make_input_vec();
    let mut spec = fft.make_output_vec();
    let mut acc = vec![0.0; spec.len()];
    let mut count = 0usize;
    let mut start = 0;
    while start + n <= x.len() {
        let seg = &x[start..start + n];
        let mean = seg.iter().sum::<f64>() / n as f64;
        for ((b, &v), &wi) in buf.iter_mut().zip(seg).zip(&w) {
            *b = (v - mean) * wi;
        }
        // the buffers have the plan's lengths, so this cannot fail
        let _ = fft.process(&mut buf, &mut spec);
        for (a, c) in acc.iter_mut().zip(&spec) {
            *a += c.norm_sqr();
        }
        count += 1;
        start += step;
    }
    let last = acc.len() - 1;
    let density = acc
        .iter()
        .enumerate()
        .map(|(k, a)| {
            let one_sided = if k == 0 || (k == last && n.is_multiple_of(2)) {
                1.0
            } else {
                2.0
            };
            one_sided * a / (count as f64 * fs * w2)
        })
        .collect();
    Psd {
        frequency_hz: (0..acc.len()).map(|k| k as f64 * fs / n as f64).collect(),
        density,
    }
}

impl Psd {
    /// Keeps the frequencies up to `f_max` (Hz).
    pub fn up_to(mut self, f_max: f64) -> Psd {
        let keep = self.frequency_hz.partition_point(|&f| f <= f_max);
        self.frequency_hz.truncate(keep);
        self.density.truncate(keep);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn sine_peaks_at_its_frequency_and_keeps_its_power() {
        let (fs, f0, a) = (200.0, 12.5, 3.0);
        let x: Vec<f64> = (0..4000)
            .map(|i| 7.0 + a * (2.0 * PI * f0 * i as f64 / fs).sin())
            .collect();
        let p = welch(&x, fs, 512);
        let df = p.frequency_hz[1];
        let (k, _) = p
            .density
            .iter()
            .enumerate()
            .fold((0, 0.0), |b, (k, &v)| if v > b.1 { (k, v) } else { b });
        assert!((p.frequency_hz[k] - f0).abs() <= df);
        // Parseval: Σ P Δf = a²/2 (the mean is removed)
        let power: f64 = p.density.iter().sum::<f64>() * df;
        assert!((power / (a * a / 2.0) - 1.0).abs() < 0.02, "{power}");
    }
}
