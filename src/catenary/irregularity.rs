//! Contact-wire irregularity: the height deviation `dz(x)` of a real line from its design,
//! and the dropper-length errors, both seeded.
//!
//! The random profile is a sum of cosines at every wavelength `L/j` (L the line length,
//! j = 1, 2, …) inside the band `[λmin, λmax]`, all of one amplitude and with random phases:
//!
//! `dz(x) = a Σⱼ cos(2π j x / L + φⱼ)`, `a = rms·√(2/N)` for the N wavelengths of the band,
//!
//! so its spectrum is flat over the band and zero outside, and its RMS over the line is `rms`
//! exactly (each cosine has mean square a²/2 over whole periods; they are orthogonal). The
//! phases come from a SplitMix64 generator of the seed; the dropper errors are normal,
//! `e = rms_e·n` (Box–Muller from a second stream of the same seed).
//!
//! A dropper too long by `e` lets the contact wire hang `e` lower at its station: the
//! shape finding's target there is `−presag + dz(x) − e` (an assumption: the dropper keeps
//! its designed station and the wire takes the rest of the equilibrium).

use crate::case::{Case, Irregularity, band_indices};

/// SplitMix64: a small, well-mixed generator, enough for phases and errors (not crypto).
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1).
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

/// The height deviation of a line (upwards positive, m) as a function of position.
#[derive(Clone, Debug, PartialEq)]
pub enum Profile {
    /// `a Σ cos(2π j x / L + φⱼ)` over `j = first ..`.
    Random {
        length_m: f64,
        first: u64,
        amplitude_m: f64,
        phases: Vec<f64>,
    },
    /// Given points, linearly interpolated, 0 outside.
    Points(Vec<[f64; 2]>),
    None,
}

impl Profile {
    /// The profile of a case's irregularity over its line.
    pub fn of(ir: &Irregularity, length_m: f64) -> Profile {
        if !ir.profile_m.is_empty() {
            return Profile::Points(ir.profile_m.clone());
        }
        if !ir.profile_file_points.is_empty() {
            return Profile::Points(ir.profile_file_points.clone());
        }
        let (lo, hi) = band_indices(length_m, ir.wavelength_min_m, ir.wavelength_max_m);
        if ir.rms_m == 0.0 || lo > hi {
            return Profile::None;
        }
        let n = hi - lo + 1;
        let mut rng = SplitMix(ir.seed);
        let phases = (0..n)
            .map(|_| std::f64::consts::TAU * rng.uniform())
            .collect();
        Profile::Random {
            length_m,
            first: lo,
            amplitude_m: ir.rms_m * (2.0 / n as f64).sqrt(),
            phases,
        }
    }

    /// `dz(x)` (m).
    pub fn at(&self, x: f64) -> f64 {
        match self {
            Profile::Random {
                length_m,
                first,
                amplitude_m,
                phases,
            } => {
                let w = std::f64::consts::TAU * x / length_m;
                amplitude_m
                    * phases
                        .iter()
                        .enumerate()
                        .map(|(i, p)| ((first + i as u64) as f64 * w + p).cos())
                        .sum::<f64>()
            }
            Profile::Points(p) => {
                let j = p.partition_point(|q| q[0] < x);
                if j == 0 || j == p.len() {
                    // outside, or exactly on the last point
                    return p.last().filter(|q| q[0] == x).map(|q| q[1]).unwrap_or(0.0);
                }
                let ([x0, z0], [x1, z1]) = (p[j - 1], p[j]);
                z0 + (z1 - z0) * (x - x0) / (x1 - x0)
            }
            Profile::None => 0.0,
        }
    }
}

/// The dropper-length errors `e` (m), one per dropper in order, normal with the case's RMS
/// (a stream of the seed separate from the phases').
pub fn dropper_errors(ir: &Irregularity, count: usize) -> Vec<f64> {
    if ir.dropper_length_rms_m == 0.0 {
        return vec![0.0; count];
    }
    let mut rng = SplitMix(ir.seed ^ 0xD1B5_4A32_D192_ED03);
    (0..count)
        .map(|_| ir.dropper_length_rms_m * rng.normal())
        .collect()
}

/// The change of the shape finding's target at each dropper (at `x_m`, m): `dz(x) − e`;
/// `None` for a case without irregularity, or one of zero RMS (the targets stay bit for bit
/// as designed).
pub fn target_changes(case: &Case, x_m: &[f64]) -> Option<Vec<f64>> {
    let ir = case.irregularity.as_ref()?;
    let profile = Profile::of(ir, case.line_length_m());
    let errors = dropper_errors(ir, x_m.len());
    let dz: Vec<f64> = x_m
        .iter()
        .zip(&errors)
        .map(|(&x, e)| profile.at(x) - e)
        .collect();
    dz.iter().any(|&d| d != 0.0).then_some(dz)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ir(seed: u64, rms: f64) -> Irregularity {
        Irregularity {
            seed,
            rms_m: rms,
            wavelength_min_m: 2.0,
            wavelength_max_m: 50.0,
            profile_m: Vec::new(),
            profile_file: None,
            profile_file_points: Vec::new(),
            dropper_length_rms_m: 0.0,
        }
    }

    #[test]
    fn same_seed_same_profile_and_rms_exact() {
        let l = 600.0;
        let a = Profile::of(&ir(7, 0.004), l);
        let b = Profile::of(&ir(7, 0.004), l);
        let c = Profile::of(&ir(8, 0.004), l);
        assert_eq!(a, b);
        assert_ne!(a, c);
        let n = 8192;
        let ms = (0..n)
            .map(|i| a.at(i as f64 * l / n as f64).powi(2))
            .sum::<f64>()
            / n as f64;
        assert!((ms.sqrt() - 0.004).abs() < 1e-12, "{}", ms.sqrt());
    }

    #[test]
    fn band_and_points() {
        assert_eq!(band_indices(600.0, 2.0, 50.0), (12, 300));
        let p = Profile::Points(vec![[0.0, 0.0], [10.0, 0.01], [20.0, 0.0]]);
        assert!((p.at(5.0) - 0.005).abs() < 1e-15);
        assert_eq!(p.at(20.0), 0.0);
        assert_eq!(p.at(-1.0), 0.0);
        assert_eq!(p.at(25.0), 0.0);
        let e = dropper_errors(
            &Irregularity {
                dropper_length_rms_m: 0.002,
                ..ir(3, 0.0)
            },
            20_000,
        );
        let rms = (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt();
        assert!((rms / 0.002 - 1.0).abs() < 0.03, "{rms}");
    }
}
