//! Contact-wire irregularity (`[irregularity]`): the same seed gives the same line, the
//! profile's RMS and band are the ones asked for (checked by FFT), the static shape meets the
//! deviated heights at the droppers, a zero-RMS irregularity is the regular line bit for bit,
//! and on en50318 at 300 km/h the force departs from the regular one as the RMS grows while
//! Fm stays.

use crate::common;
use pantocat::case::{Case, Irregularity};
use pantocat::catenary::irregularity::{Profile, dropper_errors};
use pantocat::report;
use pantocat::simulation::Model;

/// en50318 at 300 km/h with an irregularity over 2–50 m (not validated).
fn irregular(rms_m: f64, dropper_rms_m: f64, seed: u64) -> Case {
    let mut c = common::builtin("en50318");
    c.run.speed_kmh = 300.0;
    c.irregularity = Some(Irregularity {
        seed,
        rms_m,
        wavelength_min_m: 2.0,
        wavelength_max_m: 50.0,
        profile_m: Vec::new(),
        dropper_length_rms_m: dropper_rms_m,
    });
    c
}

#[test]
fn same_seed_same_line_other_seed_another() {
    let a = Model::build(&irregular(0.002, 0.001, 11)).unwrap();
    let b = Model::build(&irregular(0.002, 0.001, 11)).unwrap();
    let c = Model::build(&irregular(0.002, 0.001, 12)).unwrap();
    assert_eq!(a.catenary.static_u, b.catenary.static_u);
    assert_ne!(a.catenary.static_u, c.catenary.static_u);
}

#[test]
fn profile_rms_and_band_by_fft() {
    let case = irregular(0.003, 0.0, 5);
    let l = case.line_length_m();
    let p = Profile::of(case.irregularity.as_ref().unwrap(), l);
    let n = 8192;
    let mut x: Vec<f64> = (0..n).map(|i| p.at(i as f64 * l / n as f64)).collect();
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let mut spec = fft.make_output_vec();
    fft.process(&mut x, &mut spec).unwrap();
    // bin j is the wavelength L/j; one-sided power 2|X_j|²/n² per bin (j > 0)
    let power = |j: usize| 2.0 * spec[j].norm_sqr() / (n * n) as f64;
    let (lo, hi) = ((l / 50.0).ceil() as usize, (l / 2.0).floor() as usize);
    let inside: f64 = (lo..=hi).map(power).sum();
    let outside: f64 = (1..spec.len())
        .filter(|j| !(lo..=hi).contains(j))
        .map(power)
        .sum::<f64>()
        + spec[0].norm_sqr() / (n * n) as f64;
    assert!(
        (inside.sqrt() / 0.003 - 1.0).abs() < 1e-9,
        "RMS in the band {}",
        inside.sqrt()
    );
    assert!(outside < 1e-12 * inside, "power outside the band {outside}");
    // flat over the band: every bin holds the same power
    let each = inside / (hi - lo + 1) as f64;
    assert!((lo..=hi).all(|j| (power(j) / each - 1.0).abs() < 1e-6));
}

#[test]
fn static_shape_meets_the_deviated_heights() {
    let case = irregular(0.002, 0.001, 3);
    let ir = case.irregularity.clone().unwrap();
    let model = Model::build(&case).unwrap();
    let cat = &model.catenary;
    let profile = Profile::of(&ir, case.line_length_m());
    let errors = dropper_errors(&ir, cat.droppers.len());
    let per_span = case.line.dropper_positions_m.len();
    let mut worst: f64 = 0.0;
    let mut moved: f64 = 0.0;
    for (i, d) in cat.droppers.iter().enumerate() {
        let presag = case.line.presag_m.get(i % per_span).copied().unwrap_or(0.0);
        let want = -presag + profile.at(d.x_m) - errors[i];
        worst = worst.max((cat.static_u[d.cw_dof] - want).abs());
        moved = moved.max((profile.at(d.x_m) - errors[i]).abs());
    }
    assert!(moved > 1e-3, "the irregularity moved no target: {moved}");
    assert!(worst < 1e-9, "static height off the target by {worst} m");
}

#[test]
fn zero_rms_is_the_regular_line_bit_for_bit() {
    let regular = common::builtin_with("en50318", |c| c.run.speed_kmh = 300.0);
    let zero = irregular(0.0, 0.0, 99);
    let (ma, ra) = common::run_case(&regular);
    let (mb, rb) = common::run_case(&zero);
    assert_eq!(ma.catenary.static_u, mb.catenary.static_u);
    assert_eq!(
        ra.pantographs[0].contact_force_n,
        rb.pantographs[0].contact_force_n
    );
}

/// On en50318 at 300 km/h, over 2–50 m: the mean force stays the regular line's within 1 %,
/// and the force departs further from the regular line's the larger the RMS (the RMS of the
/// difference of the filtered forces grows monotonically). σ itself is printed: over these
/// levels it does not grow (see the README).
#[test]
fn the_force_departs_with_the_rms_and_the_mean_stays() {
    let regular = common::builtin_with("en50318", |c| c.run.speed_kmh = 300.0);
    let (m0, r0) = common::run_case(&regular);
    let a0 = report::analyse(&m0, &r0);
    let base = a0.summary.pantographs[0].contact_force;
    let x = &r0.pantographs[0].x_m;
    let [wa, wb] = regular.analysis_window_m();
    let idx = common::window(x, wa, wb);
    let mut departures = Vec::new();
    for rms in [0.0005, 0.001, 0.002] {
        let (model, result) = common::run_case(&irregular(rms, 0.0, 1));
        let a = report::analyse(&model, &result);
        let cf = a.summary.pantographs[0].contact_force;
        let d = (idx
            .iter()
            .map(|&i| (a.filtered_force_n[0][i] - a0.filtered_force_n[0][i]).powi(2))
            .sum::<f64>()
            / idx.len() as f64)
            .sqrt();
        eprintln!(
            "rms {:.1} mm: Fm {:.2} N, sigma {:.2} N (regular {:.2}), min {:.2} N, loss {:.3} %, RMS departure {:.2} N",
            rms * 1e3,
            cf.mean_n,
            cf.std_n,
            base.std_n,
            cf.min_n,
            cf.loss_percent,
            d
        );
        assert!(
            common::rel(cf.mean_n, base.mean_n) < 0.01,
            "rms {rms}: Fm {} vs regular {}",
            cf.mean_n,
            base.mean_n
        );
        departures.push(d);
    }
    assert!(
        departures[0] > 0.0 && departures.windows(2).all(|w| w[1] > w[0]),
        "the departure from the regular force does not grow with the RMS: {departures:?}"
    );
}

#[test]
fn bad_irregularity_is_refused() {
    let mut c = irregular(0.1, 0.0, 1);
    let e = c.validate().unwrap_err();
    assert_eq!(e.field(), Some("irregularity.rms_m"));
    c.irregularity.as_mut().unwrap().rms_m = 0.001;
    c.irregularity.as_mut().unwrap().wavelength_min_m = 60.0;
    c.irregularity.as_mut().unwrap().wavelength_max_m = 59.0;
    assert_eq!(
        c.validate().unwrap_err().field(),
        Some("irregularity.wavelength_max_m")
    );
    c.irregularity.as_mut().unwrap().wavelength_max_m = 1e9;
    assert_eq!(
        c.validate().unwrap_err().field(),
        Some("irregularity.wavelength_max_m")
    );
}
