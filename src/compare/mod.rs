//! Comparing a simulated contact force with a measured one (a line test).
//!
//! 1. [`measured`]: the record is read and checked (position- or time-based, units).
//! 2. [`align`]: both raw forces are resampled onto one position grid `k·dx` (linear
//!    interpolation; `dx` the finer of the two records' median spacings, so neither is
//!    decimated), both are filtered with the same zero-phase 0–20 Hz Butterworth of
//!    [`crate::metrics`] (EN 50317; on the grid the sample rate is `v/dx`), and the
//!    position offset that best aligns them is found by FFT cross-correlation within
//!    ±max shift.
//! 3. Over the common window (the analysis window ∩ the measured record moved by the
//!    offset) both get the EN 50317 statistics of `run --json`, and the pair its correlation
//!    coefficient and RMS difference; [`spectrum`] gives the Welch spectra of both, beside
//!    the span- and dropper-passing frequencies `v/L_span` and `v/Δx_dropper`.
//!
//! Pure computation: slices in, numbers out; [`plot`] draws a comparison as SVG.

pub mod align;
pub mod measured;
#[cfg(feature = "plot")]
pub mod plot;
pub mod spectrum;

pub use measured::{Columns, ForceUnit, Measured, ReadOptions, XUnit};

use crate::metrics::{self, ForceStatistics};
use crate::quote::num;
use crate::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};

/// Order of the Butterworth low-pass, as in the run's report.
use crate::metrics::FILTER_ORDER;

/// Fewest grid points the grid may have per metre is bounded by this many points in all, so
/// a record sampled every micrometre cannot ask for an absurd grid.
const MAX_GRID_POINTS: f64 = 4e6;

/// The line the forces ran along: where spans and droppers are, for the spectra and plots.
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    /// Support positions (m).
    pub supports_m: Vec<f64>,
    /// Dropper positions (m).
    pub droppers_m: Vec<f64>,
    /// Span length (m); the mean span length of a line with spans of different lengths.
    pub span_length_m: f64,
    /// Mean distance between neighbouring droppers within a span (m).
    pub dropper_spacing_m: f64,
}

/// What to compare over, and how.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Train speed (m/s).
    pub speed_mps: f64,
    /// Low-pass cutoff (Hz), EN 50317: 20.
    pub cutoff_hz: f64,
    /// Window of the comparison in simulated positions (m).
    pub window_m: [f64; 2],
    /// Largest offset searched, either way (m).
    pub max_shift_m: f64,
}

/// A simulated force record: positions and raw force of the pantograph compared.
#[derive(Clone, Copy, Debug)]
pub struct Simulated<'a> {
    pub x_m: &'a [f64],
    pub force_n: &'a [f64],
}

/// Spectra of both records and the passing frequencies.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Spectra {
    pub frequency_hz: Vec<f64>,
    pub measured_n2_per_hz: Vec<f64>,
    pub simulated_n2_per_hz: Vec<f64>,
    /// `v / L_span` (Hz).
    pub span_passing_hz: f64,
    /// `v / Δx_dropper` (Hz).
    pub dropper_passing_hz: f64,
}

/// The result of a comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Grid step (m).
    pub dx_m: f64,
    /// The measured record's positions are this far ahead of the simulated ones (m):
    /// measured(x + offset) ≈ simulated(x).
    pub offset_m: f64,
    /// Common window in simulated positions (m).
    pub window_m: [f64; 2],
    /// Low-pass cutoff the forces were filtered with (Hz).
    pub cutoff_hz: f64,
    /// Pearson correlation of the two filtered forces over the window.
    pub correlation: f64,
    /// `√(mean (F_meas − F_sim)²)` of the filtered forces over the window (N).
    pub rms_difference_n: f64,
    pub measured: ForceStatistics,
    pub simulated: ForceStatistics,
    /// Grid positions over the window (simulated positions, m).
    pub x_m: Vec<f64>,
    /// Filtered measured force on the grid over the window, aligned (N).
    pub measured_filtered_n: Vec<f64>,
    /// Filtered simulated force on the grid over the window (N).
    pub simulated_filtered_n: Vec<f64>,
    pub spectra: Spectra,
}

/// Median spacing of a strictly increasing series.
pub(crate) fn median_spacing(x: &[f64]) -> f64 {
    let mut d: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    if d.is_empty() {
        return f64::NAN;
    }
    let mid = d.len() / 2;
    *d.select_nth_unstable_by(mid, f64::total_cmp).1
}

fn filtered(g: &align::OnGrid, fs: f64, cutoff: f64) -> Vec<f64> {
    if g.values.len() > 3 * 2 * FILTER_ORDER {
        metrics::lowpass_zero_phase(&g.values, fs, cutoff, FILTER_ORDER)
    } else {
        g.values.clone()
    }
}

/// How many lags are searched between two checks of the stop flag.
fn check_stop(stop: &AtomicBool, what: &str) -> Result<()> {
    if stop.load(Ordering::Relaxed) {
        Err(Error::Interrupted(format!(
            "while {what}: nothing is written"
        )))
    } else {
        Ok(())
    }
}

/// The checks of a comparison that need no simulated record, made before the run so that a
/// comparison that cannot succeed costs nothing: the window at least one span long, the
/// record sampled finely enough for the filter at this speed, and an offset within
/// ±max shift at which the record overlaps the window by one span.
pub fn check(meas: &Measured, span_length_m: f64, opts: &Options) -> Result<()> {
    let v = opts.speed_mps;
    let span = span_length_m;
    let [a, b] = opts.window_m;
    if b - a < span {
        return Err(Error::input(
            "--window",
            format!(
                "[{}, {}] m is {} m long: a comparison needs at least one span ({} m) to align and compare",
                num(a),
                num(b),
                num(b - a),
                num(span)
            ),
        ));
    }
    let dm = meas.median_spacing_m();
    // the record must resolve the filter's band: its own rate above 2.5 × the cutoff
    if opts.cutoff_hz >= 0.4 * v / dm {
        return Err(Error::input(
            "--measured",
            format!(
                "the record is sampled every {dm:.4} m: at {} km/h that is {:.1} Hz, too coarse for the 0–{} Hz filter (needs > {:.1} Hz, a spacing below {:.4} m)",
                num(v * 3.6),
                v / dm,
                num(opts.cutoff_hz),
                opts.cutoff_hz / 0.4,
                0.4 * v / opts.cutoff_hz
            ),
        ));
    }
    // the overlap of [a, b] with the record moved back by L is concave in L, largest where
    // the centres meet: the best L within ±max shift is that one, clamped
    let (m0, m1) = (meas.x_m[0], meas.x_m[meas.x_m.len() - 1]);
    let s = opts.max_shift_m;
    let l = ((m0 + m1 - a - b) / 2.0).clamp(-s, s);
    let overlap = b.min(m1 - l) - a.max(m0 - l);
    if overlap.is_nan() || overlap < span {
        return Err(Error::input(
            "--measured",
            format!(
                "the record ({:.1} to {:.1} m) does not overlap the window [{}, {}] m by one span ({} m) at any offset within ±{} m (at best {:.1} m, offset {:.1} m): move the window (--window) or allow a larger offset (--max-shift)",
                m0,
                m1,
                num(a),
                num(b),
                num(span),
                num(s),
                overlap.max(0.0),
                l
            ),
        ));
    }
    Ok(())
}

/// Compares a simulated and a measured record (see the module docs). The lags searched are
/// those within ±max shift at which the records overlap by one span (at most the two
/// records' lengths in grid steps, whatever the max shift); `stop` is checked between the
/// phases and during the lag search (an interrupted comparison is [`Error::Interrupted`]).
pub fn compare(
    sim: Simulated<'_>,
    meas: &Measured,
    line: &Line,
    opts: &Options,
    stop: &AtomicBool,
) -> Result<Comparison> {
    check(meas, line.span_length_m, opts)?;
    let v = opts.speed_mps;
    let span = line.span_length_m;
    let ds = median_spacing(sim.x_m);
    let dm = meas.median_spacing_m();
    let extent = (sim.x_m.last().unwrap_or(&0.0) - sim.x_m.first().unwrap_or(&0.0))
        .max(meas.x_m[meas.x_m.len() - 1] - meas.x_m[0]);
    let dx = ds.min(dm).max(extent / MAX_GRID_POINTS);
    if !(dx.is_finite() && dx > 0.0) {
        return Err(Error::Run("the simulated record has no samples".into()));
    }
    let fs = v / dx;
    check_stop(stop, "resampling")?;
    let sim_g = align::resample(sim.x_m, sim.force_n, dx);
    let meas_g = align::resample(&meas.x_m, &meas.force_n, dx);
    check_stop(stop, "filtering")?;
    let sim_f = filtered(&sim_g, fs, opts.cutoff_hz);
    let meas_f = filtered(&meas_g, fs, opts.cutoff_hz);

    let [a, b] = opts.window_m;
    let kw0 = ((a / dx - 1e-9).ceil() as i64).max(sim_g.k0);
    let kw1 = ((b / dx + 1e-9).floor() as i64).min(sim_g.k1());
    let min_overlap = (span / dx).floor() as usize;
    let no_overlap = || {
        Error::input(
            "--measured",
            format!(
                "the record ({:.1} to {:.1} m) does not overlap the simulated window [{}, {}] m by one span ({} m) with a force that varies, at any offset within ±{} m (--max-shift, --window)",
                meas.x_m[0],
                meas.x_m[meas.x_m.len() - 1],
                num(a),
                num(b),
                num(span),
                num(opts.max_shift_m)
            ),
        )
    };
    if kw1 - kw0 + 1 < min_overlap as i64 {
        return Err(no_overlap());
    }
    let s_w = &sim_f[(kw0 - sim_g.k0) as usize..=(kw1 - sim_g.k0) as usize];
    // in f64 first: a max shift of 1e308 m is as many steps as i64 holds, not a wrapped index
    let max_lag = (opts.max_shift_m / dx + 1e-9)
        .floor()
        .min(i64::MAX as f64 / 4.0) as i64;
    check_stop(stop, "aligning the records")?;
    let lag = align::best_lag(s_w, kw0, &meas_f, meas_g.k0, max_lag, min_overlap, &|| {
        stop.load(Ordering::Relaxed)
    });
    check_stop(stop, "aligning the records")?;
    let lag = lag.ok_or_else(no_overlap)?;
    let l = lag.steps;
    // common window, simulated grid indices
    let c0 = kw0.max(meas_g.k0 - l);
    let c1 = kw1.min(meas_g.k1() - l);
    let sf = align::cut(sim_g.k0, &sim_f, c0, c1).to_vec();
    let sr = align::cut(sim_g.k0, &sim_g.values, c0, c1).to_vec();
    let mf = align::cut(meas_g.k0, &meas_f, c0 + l, c1 + l).to_vec();
    let mr = align::cut(meas_g.k0, &meas_g.values, c0 + l, c1 + l).to_vec();
    let n = sf.len();
    let all = 0..n;
    let simulated = metrics::force_statistics(&sr, &sf, all.clone());
    let measured = metrics::force_statistics(&mr, &mf, all);
    let rms_difference_n = (mf
        .iter()
        .zip(&sf)
        .map(|(m, s)| (m - s).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt();
    let correlation = pearson(&mf, &sf);

    check_stop(stop, "computing the spectra")?;
    let segment = (n / 2).max(8);
    let f_max = 2.0 * opts.cutoff_hz;
    let ps = spectrum::welch(&sf, fs, segment).up_to(f_max);
    let pm = spectrum::welch(&mf, fs, segment).up_to(f_max);
    let spectra = Spectra {
        frequency_hz: ps.frequency_hz,
        measured_n2_per_hz: pm.density,
        simulated_n2_per_hz: ps.density,
        span_passing_hz: v / span,
        dropper_passing_hz: v / line.dropper_spacing_m,
    };
    Ok(Comparison {
        dx_m: dx,
        offset_m: l as f64 * dx,
        window_m: [c0 as f64 * dx, c1 as f64 * dx],
        cutoff_hz: opts.cutoff_hz,
        correlation,
        rms_difference_n,
        measured,
        simulated,
        x_m: (c0..=c1).map(|k| k as f64 * dx).collect(),
        measured_filtered_n: mf,
        simulated_filtered_n: sf,
        spectra,
    })
}

/// Pearson correlation coefficient of two equally long series.
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let (ma, _) = metrics::mean_std(a);
    let (mb, _) = metrics::mean_std(b);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// The CSV of a comparison: the aligned, filtered pair on the grid.
pub fn csv(c: &Comparison) -> String {
    use std::fmt::Write;
    let mut o = String::with_capacity(c.x_m.len() * 48);
    o.push_str("x_m,measured_filtered_n,simulated_filtered_n\n");
    for ((x, m), s) in c
        .x_m
        .iter()
        .zip(&c.measured_filtered_n)
        .zip(&c.simulated_filtered_n)
    {
        let _ = writeln!(o, "{x},{m},{s}");
    }
    o
}

/// One statistic of a [`ForceStatistics`].
type Stat = fn(&ForceStatistics) -> f64;

/// The side-by-side table printed by `pantocat compare`.
pub fn table(c: &Comparison) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "window {:.2} .. {:.2} m (simulated positions), grid step {:.4} m, {} points",
        c.window_m[0],
        c.window_m[1],
        c.dx_m,
        c.x_m.len()
    );
    let _ = writeln!(o, "{:<24}{:>12}{:>12}", "", "measured", "simulated");
    let rows: [(&str, Stat); 7] = [
        ("Fm (N)", |s| s.mean_n),
        ("σ (N)", |s| s.std_n),
        ("Fm + 3σ (N)", |s| s.stat_max_n),
        ("Fm − 3σ (N)", |s| s.stat_min_n),
        ("max (N)", |s| s.max_n),
        ("min (N)", |s| s.min_n),
        ("loss (%)", |s| s.loss_percent),
    ];
    for (name, f) in rows {
        let _ = writeln!(
            o,
            "{name:<24}{:>12.2}{:>12.2}",
            f(&c.measured),
            f(&c.simulated)
        );
    }
    let _ = writeln!(o, "offset (m)              {:>12.3}", c.offset_m);
    let _ = writeln!(o, "correlation             {:>12.4}", c.correlation);
    let _ = writeln!(o, "RMS difference (N)      {:>12.2}", c.rms_difference_n);
    let _ = writeln!(
        o,
        "span passing {:.2} Hz, dropper passing {:.2} Hz",
        c.spectra.span_passing_hz, c.spectra.dropper_passing_hz
    );
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record of `f(x)` every `dx` over `[a, b]`.
    fn record(a: f64, b: f64, dx: f64, f: impl Fn(f64) -> f64) -> Measured {
        let n = ((b - a) / dx).round() as usize;
        let x_m: Vec<f64> = (0..=n).map(|i| a + i as f64 * dx).collect();
        Measured {
            force_n: x_m.iter().map(|&x| f(x)).collect(),
            x_m,
            columns: ("x_m".into(), "force_n".into()),
            time_based: false,
        }
    }

    fn opts(window_m: [f64; 2], max_shift_m: f64) -> Options {
        Options {
            speed_mps: 300.0 / 3.6,
            cutoff_hz: 20.0,
            window_m,
            max_shift_m,
        }
    }

    fn wave(x: f64) -> f64 {
        120.0 + 30.0 * (x / 7.0).sin() + 10.0 * (x / 2.1).cos()
    }

    /// The pre-run checks against the overlap worked out by hand: a record on [300, 400] m and
    /// the window [100, 200] m overlap by one 60 m span once moved back by ≥ 160 m
    /// (overlap(L) = min(200, 400 − L) − max(100, 300 − L)).
    #[test]
    fn the_overlap_check_needs_a_shift_that_brings_one_span_in() {
        let m = record(300.0, 400.0, 0.05, wave);
        assert!(check(&m, 60.0, &opts([100.0, 200.0], 159.0)).is_err());
        assert!(check(&m, 60.0, &opts([100.0, 200.0], 160.5)).is_ok());
        assert!(check(&m, 60.0, &opts([100.0, 200.0], 1e308)).is_ok());
        // a window shorter than a span, and a record too coarse for 20 Hz at 300 km/h
        // (0.4·v/20 Hz = 1.667 m)
        let e = check(&m, 60.0, &opts([100.0, 150.0], 1e3)).unwrap_err();
        assert_eq!(e.field(), Some("--window"));
        let coarse = record(300.0, 400.0, 1.7, wave);
        let e = check(&coarse, 60.0, &opts([100.0, 200.0], 1e3)).unwrap_err();
        assert!(e.to_string().contains("too coarse"), "{e}");
        assert!(
            check(
                &record(300.0, 400.0, 1.6, wave),
                60.0,
                &opts([100.0, 200.0], 1e3)
            )
            .is_ok()
        );
    }

    /// A record identical to the simulation moved by 17.35 m is found at that offset with
    /// any max shift from just enough to 1e308; a stop asked for ends the comparison with
    /// [`Error::Interrupted`].
    #[test]
    fn any_max_shift_finds_the_offset_and_a_stop_interrupts() {
        let sim_x: Vec<f64> = (0..=12_000).map(|i| i as f64 * 0.05).collect();
        let sim_f: Vec<f64> = sim_x.iter().map(|&x| wave(x)).collect();
        let meas = record(17.35, 617.35, 0.05, |x| wave(x - 17.35));
        let line = Line {
            supports_m: vec![0.0, 60.0],
            droppers_m: vec![],
            span_length_m: 60.0,
            dropper_spacing_m: 6.0,
        };
        let sim = Simulated {
            x_m: &sim_x,
            force_n: &sim_f,
        };
        let go = AtomicBool::new(false);
        for shift in [20.0, 1e9, 4e17, 1e19, 1e308] {
            let c = compare(sim, &meas, &line, &opts([200.0, 400.0], shift), &go).unwrap();
            assert!(
                (c.offset_m - 17.35).abs() < 0.051,
                "max shift {shift}: {}",
                c.offset_m
            );
            assert!(c.correlation > 0.999, "{}", c.correlation);
        }
        let stop = AtomicBool::new(true);
        let e = compare(sim, &meas, &line, &opts([200.0, 400.0], 30.0), &stop).unwrap_err();
        assert!(matches!(e, Error::Interrupted(_)), "{e}");
    }
}
