//! Design studies (issue 7, parts 1b and 2): the library's `study` module gives the same
//! summaries as separate runs, and `pantocat influence` gives central differences that match
//! independent runs, ranked by |Δσ|, and refuses bad arguments before any run.
//!
//! Cheap: 0.5 m elements, runs of 180 m with an explicit analysis window.

use crate::common;
use pantocat::case::Case;
use pantocat::dynamics::simulation::{self, Model, NoObserver};
use pantocat::report;
use pantocat::study::{Study, Variant};
use std::sync::atomic::AtomicBool;

/// The short-run overrides shared by the tests.
/// An influence run on en50318 (short) with `extra` arguments, its JSON parsed.
fn influence(name: &str, extra: &[&str]) -> serde_json::Value {
    let json = common::tmp_path(&format!("{name}.json"));
    let mut args = vec!["influence", "en50318", "-q"];
    args.extend_from_slice(&common::SHORT);
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--json", json.to_str().unwrap()]);
    let out = common::pantocat(&args);
    common::ok(name, &out);
    common::json_of(&json)
}

/// Mean contact force of one independent `pantocat run --json`.
fn run_mean(static_force_n: f64, speed: &str) -> f64 {
    let json = common::tmp_path(&format!("run-f0-{static_force_n}.json"));
    let set = format!("pantograph[0].static_force_n={static_force_n}");
    let mut args = vec!["run", "en50318", "-q", "--no-save", "--speed", speed];
    args.extend_from_slice(&common::SHORT);
    args.extend_from_slice(&["--set", &set, "--json", json.to_str().unwrap()]);
    let out = common::pantocat(&args);
    common::ok("run", &out);
    common::json_of(&json)["pantographs"][0]["contact_force"]["mean_n"]
        .as_f64()
        .expect("mean_n")
}

/// (a) The static force enters the mean contact force almost linearly: ΔFm per +10 % of F₀
/// is about 0.1 × F₀ (dFm/dF₀ ≈ 1, a little less: the wire's stiffness takes some), and it is
/// the central difference of two independent runs at ±10 %.
#[test]
fn influence_of_the_static_force_is_linear_and_matches_independent_runs() {
    let j = influence(
        "influence-f0",
        &["--param", "pantograph[0].static_force_n", "--speeds", "250"],
    );
    assert_eq!(j["case"], "en50318");
    assert_eq!(j["step"].as_f64(), Some(0.1));
    let r = &j["ranking"][0];
    assert_eq!(r["path"], "pantograph[0].static_force_n");
    assert_eq!(r["base"].as_f64(), Some(120.0));
    assert_eq!(r["unit"], "N");
    assert_eq!(r["rank"].as_u64(), Some(1));
    let d = r["per_speed"][0]["delta_per_step"]["mean_n"]
        .as_f64()
        .expect("delta mean_n");
    let expected = 0.1 * 120.0;
    println!("ΔFm per +10 % of F0: {d} N (0.1 F0 = {expected} N)");
    assert!(
        (0.9 * expected..=1.02 * expected).contains(&d),
        "ΔFm = {d} N, 0.1 F0 = {expected} N"
    );
    let independent = (run_mean(132.0, "250") - run_mean(108.0, "250")) / 2.0;
    println!("independent runs: {independent} N");
    assert!(
        common::rel(d, independent) < 0.02,
        "influence {d} N vs independent runs {independent} N"
    );
}

/// (b) The ranking is sorted by the largest |Δσ| over the speeds; every parameter has every
/// speed; the CSV has one row per parameter and speed.
#[test]
fn influence_ranking_is_sorted_by_the_std_change() {
    let csv = common::tmp_path("influence-rank.csv");
    let j = influence(
        "influence-rank",
        &[
            "--param",
            "pantograph[0].static_force_n",
            "--param",
            "pantograph[0].stages[0].stiffness_n_per_m",
            "--param",
            "contact_wire.tension_n",
            "--speeds",
            "250,300",
            "--csv",
            csv.to_str().unwrap(),
        ],
    );
    let speeds: Vec<f64> = j["speeds_kmh"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(speeds, [250.0, 300.0]);
    let ranking = j["ranking"].as_array().unwrap();
    assert_eq!(ranking.len(), 3);
    let mut keys = Vec::new();
    for (i, r) in ranking.iter().enumerate() {
        assert_eq!(r["rank"].as_u64(), Some(i as u64 + 1));
        let per = r["per_speed"].as_array().unwrap();
        assert_eq!(per.len(), 2);
        let mut key: f64 = 0.0;
        for (p, v) in per.iter().zip(&speeds) {
            assert_eq!(p["speed_kmh"].as_f64(), Some(*v));
            let d = &p["delta_per_step"];
            for f in [
                "mean_n",
                "std_n",
                "stat_min_n",
                "max_n",
                "uplift_max_mm",
                "loss_percent",
            ] {
                assert!(d[f].as_f64().is_some_and(f64::is_finite), "{f}: {d}");
            }
            key = key.max(d["std_n"].as_f64().unwrap().abs());
        }
        println!("{} {}: max |Δσ| {key}", r["rank"], r["path"]);
        keys.push(key);
    }
    assert!(keys.windows(2).all(|w| w[0] >= w[1]), "{keys:?}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("rank,path,base,unit,speed_kmh,mean_n,std_n")
    );
    assert_eq!(lines.count(), 3 * 2);
}

/// The short case as a library user builds it.
fn short_case() -> Case {
    common::builtin_with("en50318", |c| {
        c.line.element_length_m = 0.5;
        c.run.end_m = Some(180.0);
        c.run.analysis_window_m = Some([120.0, 180.0]);
    })
}

/// The summary as JSON, without the wall time (the only field that differs between runs).
fn comparable(s: &report::Summary) -> serde_json::Value {
    let mut v = serde_json::to_value(s).unwrap();
    v.as_object_mut().unwrap().remove("wall_time_s");
    v
}

/// (c) A library study of 3 variants × 2 speeds, in parallel, gives the summaries of 6
/// separate `simulation::run` calls on cases edited in code, bit for bit (apart from the wall
/// time): the TOML round trip of `Study::from_case` and the overrides lose nothing.
#[test]
fn a_study_gives_the_summaries_of_separate_runs_bit_for_bit() {
    let base = short_case();
    let mut study = Study::from_case(&base).unwrap();
    study.variants = vec![
        Variant::base(),
        Variant::number("pantograph[0].static_force_n", 132.0),
        Variant::number("contact_wire.tension_n", base.contact_wire.tension_n * 1.1),
    ];
    study.speeds_kmh = vec![250.0, 300.0];
    study.jobs = 2;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let outcomes = study
        .run(&AtomicBool::new(false), &|_| {
            done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
    assert_eq!(outcomes.len(), 6);
    assert_eq!(done.into_inner(), 6);
    let edits: [&dyn Fn(&mut Case); 3] = [
        &|_| {},
        &|c| c.pantographs[0].static_force_n = 132.0,
        &|c| c.contact_wire.tension_n *= 1.1,
    ];
    for (k, edit) in edits.iter().enumerate() {
        for (j, &v) in [250.0, 300.0].iter().enumerate() {
            let o = &outcomes[k * 2 + j];
            assert_eq!((o.variant, o.speed_kmh), (k, Some(v)));
            let mut c = base.clone();
            edit(&mut c);
            c.run.speed_kmh = v;
            c.validate().unwrap();
            let model = Model::build(&c).unwrap();
            let result = simulation::run(&model, &mut NoObserver);
            let alone = report::analyse(&model, &result).summary;
            let s = o.summary.as_ref().expect("the study's run");
            assert!(s.stopped_early.is_none());
            assert_eq!(comparable(s), comparable(&alone), "variant {k} at {v} km/h");
        }
    }
}

/// A failing variant is a result, not a crash: the others still give their summaries.
#[test]
fn a_failing_variant_is_a_result() {
    let mut study = Study::from_case(&short_case()).unwrap();
    study.variants = vec![Variant::base()];
    study.speeds_kmh = vec![250.0];
    study.jobs = 1;
    let mut runs = study.prepare().unwrap();
    let mut broken = runs[0].clone();
    // a compressed contact wire (not validated here): its model cannot be built or run
    broken.case.contact_wire.tension_n = -20000.0;
    runs.push(broken);
    let outcomes =
        pantocat::study::run_planned(&runs, 1, &AtomicBool::new(false), &|_| {}).unwrap();
    assert_eq!(outcomes.len(), 2);
    assert!(outcomes[0].summary.is_ok());
    match &outcomes[1].summary {
        Ok(s) => assert!(s.stopped_early.is_some(), "the broken run diverged"),
        Err(e) => println!("the broken run: {e}"),
    }
    // a stop before the start: every run is interrupted, none is run
    let outcomes = pantocat::study::run_planned(&runs, 1, &AtomicBool::new(true), &|_| {}).unwrap();
    assert!(
        outcomes
            .iter()
            .all(|o| matches!(o.summary, Err(pantocat::Error::Interrupted(_))))
    );
}

/// (d) Bad arguments exit 2 before any run, with a message naming them.
#[test]
fn influence_refuses_bad_arguments_with_exit_2() {
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["--param", "pantograph[0].nope_n"],
            &["pantograph[0].nope_n", "unknown"],
        ),
        (
            &["--param", "pantograph[0].name"],
            &["pantograph[0].name", "not a number"],
        ),
        (&["--param", "line.spans"], &["line.spans", "integer"]),
        (
            &["--param", "run.speed_kmh"],
            &["run.speed_kmh", "--speeds"],
        ),
        (&["--step", "0"], &["--step"]),
        (&["--step", "1"], &["--step"]),
        (&["--step", "-0.1"], &["--step"]),
        (&["--step", "nan"], &["--step"]),
        (&["--speeds", ""], &["--speeds", "empty"]),
        (&["--speeds", "250,abc"], &["--speeds", "abc"]),
        (&["--speeds", "250,1000"], &["speed"]),
        (&["--jobs", "100000"], &["--jobs"]),
        (
            &["--json", "/nonexistent-dir/x.json"],
            &["--json", "does not exist"],
        ),
        (
            &[
                "--param",
                "pantograph[0].static_force_n",
                "--set",
                "pantograph[0].static_force_n=100",
            ],
            &["--set"],
        ),
        (
            &[
                "--param",
                "pantograph[0].static_force_n",
                "--param",
                "pantograph[0].static_force_n",
            ],
            &["twice"],
        ),
    ];
    for (extra, names) in cases {
        let mut args = vec!["influence", "en50318", "-q"];
        args.extend_from_slice(&common::SHORT);
        args.extend_from_slice(extra);
        let out = common::pantocat(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        println!(
            "{extra:?}: exit {:?}: {}",
            out.status.code(),
            err.trim_end()
        );
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
        assert!(out.stdout.is_empty(), "{extra:?}: a run started");
        assert!(!err.contains("panicked"), "{extra:?}: {err}");
        assert!(!err.contains("running"), "{extra:?}: a run started: {err}");
        for n in *names {
            assert!(
                err.contains(n),
                "{extra:?}: stderr does not say `{n}`: {err}"
            );
        }
    }
}

/// SIGTERM (as Ctrl-C) stops an influence study with exit 130.
#[cfg(unix)]
#[test]
fn sigterm_stops_influence_with_130() {
    let mut child = common::Running::pantocat(&[
        "influence",
        "en50318",
        "-q",
        "--speeds",
        "250,300",
        "--jobs",
        "1",
    ]);
    child.wait_started();
    child.signal("TERM");
    let out = child.finish(std::time::Duration::from_secs(120));
    let err = String::from_utf8_lossy(&out.stderr);
    println!(
        "influence: exit {:?}: {}",
        out.status.code(),
        err.trim_end()
    );
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// Without `--param`: the paper's list for the case, every stage of pantograph 1 (stiffness,
/// damping, mass), the static force, both tensions and the dropper stiffness; a parameter
/// that is 0 in the case is skipped, with a note.
#[test]
fn influence_without_param_takes_the_papers_list_and_skips_zeros() {
    let json = common::tmp_path("influence-default.json");
    let mut args = vec!["influence", "en50318", "-q", "--speeds", "250"];
    args.extend_from_slice(&common::SHORT);
    args.extend_from_slice(&[
        "--set",
        "pantograph[0].stages[0].damping_ns_per_m=0",
        "--json",
        json.to_str().unwrap(),
    ]);
    let out = common::pantocat(&args);
    common::ok("default list", &out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("skipping pantograph[0].stages[0].damping_ns_per_m"),
        "{err}"
    );
    let j = common::json_of(&json);
    let mut paths: Vec<&str> = j["ranking"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["path"].as_str().unwrap())
        .collect();
    paths.sort();
    assert_eq!(
        paths,
        [
            "contact_wire.tension_n",
            "droppers.stiffness_n_per_m",
            "messenger_wire.tension_n",
            "pantograph[0].stages[0].mass_kg",
            "pantograph[0].stages[0].stiffness_n_per_m",
            "pantograph[0].stages[1].damping_ns_per_m",
            "pantograph[0].stages[1].mass_kg",
            "pantograph[0].stages[1].stiffness_n_per_m",
            "pantograph[0].static_force_n",
        ]
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("ranked by |Δσ|"), "{stdout}");
    assert_eq!(stdout.lines().count(), 2 + 9, "{stdout}");
}
