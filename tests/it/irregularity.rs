//! Contact-wire irregularity (`[irregularity]`): the same seed gives the same line, the
//! profile's RMS and band are the ones asked for (checked by FFT), the static shape meets the
//! deviated heights at the droppers, a zero-RMS irregularity is the regular line bit for bit,
//! on en50318 at 300 km/h the force is linear in the profile (a profile and its mirror image
//! average to the regular force), so the pair's mean σ² grows with the RMS while Fm stays;
//! a profile read from a file is the inline profile of its points.

use crate::common;
use pantocat::case::{Case, Irregularity};
use pantocat::catenary::irregularity::{Profile, dropper_errors};
use pantocat::dynamics::simulation::Model;
use pantocat::report;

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
        profile_file: None,
        profile_file_points: Vec::new(),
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

/// A profile given as points on every node of the line: `sign · dz(x)` of the random profile
/// of `rms_m` and `seed` (the same heights at the droppers, for sign = 1, as the random one).
fn as_points(case: &Case, model: &Model, sign: f64) -> Case {
    let ir = case.irregularity.clone().unwrap();
    let profile = Profile::of(&ir, case.line_length_m());
    let mut c = case.clone();
    c.irregularity = Some(Irregularity {
        rms_m: 0.0,
        profile_m: model
            .catenary
            .node_x_m
            .iter()
            .map(|&x| [x, sign * profile.at(x)])
            .collect(),
        ..ir
    });
    c
}

/// The model is linear in the profile where nothing switches: no dropper goes slack and the
/// contact holds (en50318 at 150 km/h with F₀ = 60 N, statistics over spans 3–4, checked
/// here). The static shape is linear in the targets and the matrices do not depend on them
/// (but for the droppers' own masses, a few grams), so with F₁ the response to the profile:
/// - the forces on a profile and on its mirror image (−dz) average to the regular line's,
///   F₊ + F₋ = 2F₀ (up to the droppers' mass change);
/// - σ₊² = σ₀² + 2 cov(F₀, F₁) + var(F₁): the cross term changes sign with the mirror, so the
///   pair's mean σ² is σ₀² + var(F₁), above σ₀², growing as the RMS² (F₁ doubles with it).
///
/// σ of one profile alone need not grow: its cross term may be negative.
#[test]
fn where_nothing_slackens_sigma_squared_of_a_profile_and_its_mirror_grows_as_rms_squared() {
    let linear = |c: &mut Case| {
        c.run.speed_kmh = 150.0;
        c.pantographs[0].static_force_n = 60.0;
        c.run.end_m = Some(300.0);
        c.run.analysis_window_m = Some([120.0, 240.0]);
    };
    let regular = common::builtin_with("en50318", linear);
    let (m0, r0) = common::run_case(&regular);
    let a0 = report::analyse(&m0, &r0);
    let base = a0.summary.pantographs[0].contact_force;
    assert_eq!(
        a0.summary.catenary.droppers_slack, 0,
        "the regular line is not linear"
    );
    let x = &r0.pantographs[0].x_m;
    let [wa, wb] = regular.analysis_window_m();
    let idx = common::window(x, wa, wb);
    let f0 = &a0.filtered_force_n[0];
    let rms_of = |f: &dyn Fn(usize) -> f64| {
        let m = idx.iter().map(|&i| f(i)).sum::<f64>() / idx.len() as f64;
        (idx.iter().map(|&i| (f(i) - m).powi(2)).sum::<f64>() / idx.len() as f64).sqrt()
    };
    let mut pair_sigma2 = Vec::new();
    let mut departures = Vec::new();
    for rms in [0.0005, 0.001] {
        // seed 2: no dropper goes slack on it or on its mirror image up to 1 mm (seed 1 has
        // one slack dropper next to a support at 1 mm, seed 2's mirror one at 2 mm)
        let mut case = irregular(rms, 0.0, 2);
        linear(&mut case);
        let (model, result) = common::run_case(&case);
        let a = report::analyse(&model, &result);
        let (mm, rm) = common::run_case(&as_points(&case, &model, -1.0));
        let am = report::analyse(&mm, &rm);
        let (cf, cm) = (
            a.summary.pantographs[0].contact_force,
            am.summary.pantographs[0].contact_force,
        );
        let (fp, fm) = (&a.filtered_force_n[0], &am.filtered_force_n[0]);
        let departure = rms_of(&|i| fp[i] - f0[i]);
        let nonlinear = rms_of(&|i| fp[i] + fm[i] - 2.0 * f0[i]);
        let pair = 0.5 * (cf.std_n.powi(2) + cm.std_n.powi(2));
        eprintln!(
            "150 km/h, F0 60 N, rms {:.1} mm: sigma {:.3} / mirrored {:.3} N (regular {:.3}), pair sqrt(mean sigma^2) {:.3} N, departure {:.3} N, F+ + F- - 2F0 {:.2e} N RMS",
            rms * 1e3,
            cf.std_n,
            cm.std_n,
            base.std_n,
            pair.sqrt(),
            departure,
            nonlinear
        );
        for s in [&a.summary, &am.summary] {
            assert_eq!(
                s.catenary.droppers_slack, 0,
                "rms {rms}: a dropper slackened"
            );
            assert!(
                s.pantographs[0].contact_force.min_n > 0.0,
                "rms {rms}: contact lost"
            );
            assert!(s.pantographs[0].contact_loss_events.is_empty(), "rms {rms}");
        }
        assert!(
            nonlinear < 0.01 * departure,
            "rms {rms}: F+ + F- departs from 2 F0 by {nonlinear} N (the departure is {departure} N)"
        );
        let predicted = base.std_n.powi(2) + departure.powi(2);
        assert!(
            (pair - predicted).abs() < 0.02 * departure.powi(2),
            "rms {rms}: pair mean sigma^2 {pair} vs sigma0^2 + departure^2 {predicted}"
        );
        pair_sigma2.push(pair);
        departures.push(departure);
    }
    assert!(
        pair_sigma2[0] > base.std_n.powi(2) && pair_sigma2[1] > pair_sigma2[0],
        "the pair's mean sigma^2 does not grow with the RMS: {pair_sigma2:?} (regular {})",
        base.std_n.powi(2)
    );
    let ratio = departures[1] / departures[0];
    assert!((ratio - 2.0).abs() < 0.01, "departures {departures:?}");
}

/// On en50318 at 300 km/h over 2–50 m (seed 1): the mean force stays the regular line's
/// within 1 %, and the force departs further from the regular line's the larger the RMS.
/// σ itself is printed, not asserted: at this speed droppers go slack (81 of them on the
/// regular line) and the line is not linear, and σ falls below the regular line's for most
/// seeds at these levels (measured over 8 seeds, see the README).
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
            "rms {:.1} mm: Fm {:.2} N, sigma {:.2} N (regular {:.2}), min {:.2} N, loss {:.3} %, RMS departure {:.2} N, slack droppers {}",
            rms * 1e3,
            cf.mean_n,
            cf.std_n,
            base.std_n,
            cf.min_n,
            cf.loss_percent,
            d,
            a.summary.catenary.droppers_slack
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

/// en50318 at 300 km/h with `[irregularity] profile_file = "{file}"`, written beside the
/// profile in the scratch directory; the path of the case file.
fn case_with_profile_file(tag: &str, csv: &str) -> std::path::PathBuf {
    let dir = common::tmp_path(&format!("profile-{tag}"));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("survey.csv"), csv).unwrap();
    let text = common::en50318_text() + "\n[irregularity]\nprofile_file = \"survey.csv\"\n";
    let path = dir.join("line.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// A profile read from a file (relative to the case file, not to the current directory)
/// is the inline profile of the same points: the same static state bit for bit, and the
/// contact wire at `dz(x)` under every dropper, interpolated here from the file's points.
#[test]
fn a_profile_file_is_the_inline_profile_of_its_points() {
    // a survey every 2.5 m: two sines of 3 and 1.5 mm, 0 at the anchors
    let points: Vec<[f64; 2]> = (0..=240)
        .map(|i| {
            let x = 2.5 * i as f64;
            let dz = 0.0015 * (std::f64::consts::TAU * x / 40.0).sin()
                + 0.0008 * (std::f64::consts::TAU * x / 13.0).cos();
            [x, dz]
        })
        .collect();
    let mut csv = String::from("# survey of a line\nx_m,dz_m,note\n");
    for [x, dz] in &points {
        csv.push_str(&format!("{x:?},{dz:?},ok\n"));
    }
    let path = case_with_profile_file("good", &csv);
    let from_file = pantocat::case::load(path.to_str().unwrap(), None, &[])
        .unwrap_or_else(|e| panic!("{e}"))
        .case;
    let ir = from_file.irregularity.as_ref().unwrap();
    assert_eq!(ir.profile_file_points, points);
    let mut inline = from_file.clone();
    {
        let ir = inline.irregularity.as_mut().unwrap();
        ir.profile_file = None;
        ir.profile_file_points.clear();
        ir.profile_m = points.clone();
    }
    inline.validate().unwrap();
    let a = Model::build(&from_file).unwrap();
    let b = Model::build(&inline).unwrap();
    assert_eq!(a.catenary.static_u, b.catenary.static_u);
    let mut worst: f64 = 0.0;
    for d in &a.catenary.droppers {
        let k = points.partition_point(|p| p[0] <= d.x_m) - 1;
        let ([x0, z0], [x1, z1]) = (points[k], points[k + 1]);
        let dz = z0 + (z1 - z0) * (d.x_m - x0) / (x1 - x0);
        worst = worst.max((a.catenary.static_u[d.cw_dof] - dz).abs());
    }
    assert!(
        worst < 1e-9,
        "static height off the file's profile by {worst} m"
    );
}

/// Bad profile files: exit 2 from the command line, the message naming the file, the line
/// and the column (or the missing file), never a panic.
#[test]
fn bad_profile_files_name_line_and_column() {
    for (tag, csv, want) in [
        (
            "text",
            "x_m,dz_m\n0,0\n2.5,abc\n",
            "line 3, column 2 (dz_m)",
        ),
        (
            "order",
            "x_m,dz_m\n0,0\n5,0\n5,0.001\n",
            "line 4, column 1 (x_m)",
        ),
        ("header", "x,height\n0,0\n5,0\n", "line 1"),
        ("mm", "x_m,dz_m\n0,0\n5,3\n", "line 3, column 2 (dz_m)"),
        ("nan", "x_m,dz_m\n0,0\n5,nan\n", "line 3, column 2 (dz_m)"),
        ("short", "x_m,dz_m\n0,0\n", "two points"),
    ] {
        let path = case_with_profile_file(tag, csv);
        let out = common::pantocat(&["show", path.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{tag}: {err}");
        assert!(
            err.contains("survey.csv") && err.contains(want),
            "{tag}: {err}"
        );
        assert!(!err.contains("panicked"), "{tag}: {err}");
    }
    // a missing file, and a file together with inline points
    let path = case_with_profile_file("missing", "x_m,dz_m\n0,0\n5,0\n");
    std::fs::remove_file(path.parent().unwrap().join("survey.csv")).unwrap();
    let e = pantocat::case::load(path.to_str().unwrap(), None, &[]).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("survey.csv"), "{e}");
    let path = case_with_profile_file("both", "x_m,dz_m\n0,0\n5,0\n");
    let e = pantocat::case::load(
        path.to_str().unwrap(),
        None,
        &["irregularity.profile_m=[[0.0, 0.0], [5.0, 0.001]]".to_string()],
    )
    .unwrap_err();
    assert_eq!(e.field(), Some("irregularity.profile_file"), "{e}");
    let e = pantocat::case::load(
        path.to_str().unwrap(),
        None,
        &["irregularity.rms_m=0.001".to_string()],
    )
    .unwrap_err();
    assert_eq!(e.field(), Some("irregularity.profile_file"), "{e}");
}
