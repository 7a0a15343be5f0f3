//! Makes a SYNTHETIC "measured" contact-force record for `pantocat compare`, the way the test
//! `tests/it/compare.rs` makes its own: no line test is behind it.
//!
//! ```text
//! cargo run --release --example synthetic_measurement -- OUT.csv
//! ```
//!
//! en50318 at 300 km/h is run at dt = 1 ms (the compare runs the case at its 0.5 ms); its raw
//! contact force is moved 7.3 m along the track (measured(x + 7.3) = simulated(x)), resampled
//! every 0.07 m by linear interpolation and given normal noise of σ = 5 N (seeded), and
//! written as `x_m,force_n` with a comment line saying all this.

use pantocat::case::Case;
use pantocat::simulation::{self, Model, NoObserver};
use std::fmt::Write as _;

const SHIFT_M: f64 = 7.3;
const SPACING_M: f64 = 0.07;
const NOISE_N: f64 = 5.0;

/// Deterministic normal noise (LCG + Box–Muller), as the test's.
fn noise(n: usize, seed: u64) -> Vec<f64> {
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

fn interp(x: &[f64], f: &[f64], p: f64) -> f64 {
    let j = x.partition_point(|&v| v < p).clamp(1, x.len() - 1);
    let w = (p - x[j - 1]) / (x[j] - x[j - 1]);
    f[j - 1] + (f[j] - f[j - 1]) * w
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .ok_or("usage: synthetic_measurement OUT.csv")?;
    let (mut case, _) = Case::load("en50318")?;
    case.run.speed_kmh = 300.0;
    case.integration.dt_s = 1e-3;
    let model = Model::build(&case)?;
    let result = simulation::run(&model, &mut NoObserver);
    if let Some(m) = result.stopped_early {
        return Err(m.into());
    }
    let p = &result.pantographs[0];
    let (x, f) = (&p.x_m, &p.contact_force_n);
    let first = x[0] + SHIFT_M;
    let n = ((x[x.len() - 1] + SHIFT_M - first) / SPACING_M).floor() as usize;
    let e = noise(n, 42);
    let mut s = String::from(
        "# SYNTHETIC record, not a measurement: pantocat en50318 at 300 km/h (dt 1 ms), moved 7.3 m, every 0.07 m, 5 N noise\nx_m,force_n\n",
    );
    for (j, z) in e.iter().enumerate() {
        let xm = first + j as f64 * SPACING_M;
        let _ = writeln!(s, "{xm},{}", interp(x, f, xm - SHIFT_M) + NOISE_N * z);
    }
    std::fs::write(&out, s)?;
    eprintln!("{n} samples written to {out}");
    Ok(())
}
