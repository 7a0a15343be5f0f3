//! The command line: bad inputs give exit code 2 with a message naming the field and the value
//! (never a panic); a good run writes the JSON and CSV the issue specifies.

use crate::common;

use std::path::Path;

/// One broken copy of en50318.toml: the text edit, extra arguments, and what stderr must name.
struct Bad {
    what: &'static str,
    from: &'static str,
    to: &'static str,
    args: &'static [&'static str],
    /// Arguments for `show` instead of `args` (None: same as `args`, if `show` accepts them).
    show_args: Option<&'static [&'static str]>,
    field: &'static str,
    value: &'static str,
}

const BAD: &[Bad] = &[
    Bad {
        what: "malformed TOML",
        from: "spans = 10 ",
        to: "spans = = 10 ",
        args: &[],
        show_args: None,
        field: "spans",
        value: "line 9",
    },
    Bad {
        what: "missing field",
        from: "tension_n = 20000.0",
        to: "",
        args: &[],
        show_args: None,
        field: "tension_n",
        value: "[contact_wire]",
    },
    Bad {
        what: "unknown field",
        from: "encumbrance_m = 1.2 ",
        to: "encumbrance_m = 1.2\nfoo_bar = 3 ",
        args: &[],
        show_args: None,
        field: "foo_bar",
        value: "unknown field",
    },
    Bad {
        what: "zero mass",
        from: "mass_kg = 7.2 ",
        to: "mass_kg = 0.0 ",
        args: &[],
        show_args: None,
        field: "pantograph[0].stages[0].mass_kg",
        value: "0",
    },
    Bad {
        what: "negative tension",
        from: "tension_n = 20000.0",
        to: "tension_n = -1.0",
        args: &[],
        show_args: None,
        field: "contact_wire.tension_n",
        value: "-1",
    },
    Bad {
        what: "zero dropper stiffness",
        from: "stiffness_n_per_m = 100000.0 ",
        to: "stiffness_n_per_m = 0.0 ",
        args: &[],
        show_args: None,
        field: "droppers.stiffness_n_per_m",
        value: "0",
    },
    Bad {
        what: "dropper outside its span",
        from: "49.5, 55.0]",
        to: "49.5, 65.0]",
        args: &[],
        show_args: None,
        field: "line.dropper_positions_m[8]",
        value: "65",
    },
    Bad {
        what: "element length not fitting the span",
        from: "element_length_m = 0.25 ",
        to: "element_length_m = 0.7 ",
        args: &[],
        show_args: None,
        field: "line.element_length_m",
        value: "0.7",
    },
    Bad {
        what: "speed above the wave speed",
        from: "",
        to: "",
        args: &["--speed", "450"],
        show_args: Some(&["--set", "run.speed_kmh=450"]),
        field: "run.speed_kmh",
        value: "450",
    },
    Bad {
        what: "dt too coarse for the contact",
        from: "",
        to: "",
        args: &["--set", "integration.dt_s=0.01"],
        show_args: None,
        field: "integration.dt_s",
        value: "0.01",
    },
];

/// Whether `v` occurs in `s` as a whole number or word (not inside a longer number).
fn contains_token(s: &str, v: &str) -> bool {
    s.match_indices(v).any(|(i, _)| {
        let before = s[..i].chars().next_back();
        let mut after = s[i + v.len()..].chars();
        let continues = match after.next() {
            Some(c) if c.is_ascii_digit() => true,
            // "0.5" continues "0", a full stop at the end of a sentence does not
            Some('.') => after.next().is_some_and(|c| c.is_ascii_digit()),
            _ => false,
        };
        !before.is_some_and(|c| c.is_ascii_digit() || c == '.') && !continues
    })
}

#[test]
fn token_matching() {
    assert!(contains_token("`x`: 0 is not allowed", "0"));
    assert!(contains_token("is 0.", "0"));
    assert!(!contains_token("is 0.25 m", "0"));
    assert!(!contains_token("is 10 m", "0"));
    assert!(!contains_token("is 650 m", "65"));
}

fn check_failure(what: &str, out: &std::process::Output, field: &str, value: &str) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    println!(
        "{what}: exit {:?}: {}",
        out.status.code(),
        stderr.trim_end()
    );
    assert_eq!(out.status.code(), Some(2), "{what}: {stderr}");
    assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    assert!(
        stderr.contains(field),
        "{what}: stderr does not name `{field}`: {stderr}"
    );
    // the value, outside the field's own name (whose indices could contain it)
    let rest = stderr.replace(field, "");
    assert!(
        contains_token(&rest, value),
        "{what}: stderr does not show `{value}`: {stderr}"
    );
    stderr
}

#[test]
fn bad_inputs_exit_2_naming_field_and_value() {
    let text = common::en50318_text();
    for (i, bad) in BAD.iter().enumerate() {
        let edited = if bad.from.is_empty() {
            text.clone()
        } else {
            assert_eq!(
                text.matches(bad.from).count(),
                1,
                "{}: `{}` must occur once in en50318.toml",
                bad.what,
                bad.from
            );
            text.replacen(bad.from, bad.to, 1)
        };
        let path = common::tmp_path(&format!("bad-{i}.toml"));
        std::fs::write(&path, &edited).expect("write the case");
        let file = path.to_str().expect("utf-8 path");
        let mut args = vec!["run", file, "--no-save", "-q"];
        args.extend_from_slice(bad.args);
        let out = common::pantocat(&args);
        check_failure(bad.what, &out, bad.field, bad.value);
        assert!(
            out.stdout.is_empty(),
            "{}: nothing on stdout for a rejected case",
            bad.what
        );
        let mut args = vec!["show", file];
        args.extend_from_slice(bad.show_args.unwrap_or(bad.args));
        let out = common::pantocat(&args);
        check_failure(&format!("{} (show)", bad.what), &out, bad.field, bad.value);
        let _ = std::fs::remove_file(&path);
    }
}

#[test]
fn speed_limit_is_the_wave_speed() {
    // √(T/ρ) for 20 kN on 1.35 kg/m, in km/h
    let c_kmh = (20_000.0f64 / 1.35).sqrt() * 3.6;
    assert!((c_kmh - 438.2).abs() < 0.05);
    let just_below = format!("{:.1}", c_kmh - 1.0);
    let at = format!("{:.3}", c_kmh + 0.001);
    let out = common::pantocat(&["run", "en50318", "--speed", &at, "--no-save", "-q"]);
    let stderr = check_failure("at the wave speed", &out, "run.speed_kmh", &at);
    assert!(stderr.contains(&format!("{c_kmh:.1}")), "{stderr}");
    // just below it the case is accepted (shown, not run)
    let out = common::pantocat(&[
        "show",
        "en50318",
        "--set",
        &format!("run.speed_kmh={just_below}"),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn cases_lists_the_builtins() {
    let out = common::pantocat(&["cases"]);
    assert_eq!(out.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let names: Vec<&str> = stdout
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(
        names,
        [
            "en50318",
            "zhou-zhang-2011",
            "benchmark-55m",
            "cn-simple-irregular",
            "system25",
            "system25-unstitched",
            "en50318-overlaps",
            "system25-overlaps",
        ],
        "{stdout}"
    );
    for name in names {
        let out = common::pantocat(&["show", name]);
        assert_eq!(out.status.code(), Some(0), "show {name}");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains(&format!("case {name}")), "{text}");
    }
}

fn field<'a>(v: &'a serde_json::Value, path: &str) -> &'a serde_json::Value {
    let mut cur = v;
    for part in path.split('.') {
        cur = match part.split_once('[') {
            Some((k, i)) => &cur[k][i.trim_end_matches(']').parse::<usize>().expect("index")],
            None => &cur[part],
        };
        assert!(!cur.is_null(), "JSON has no `{path}` (at `{part}`)");
    }
    cur
}

fn num(v: &serde_json::Value, path: &str) -> f64 {
    field(v, path)
        .as_f64()
        .unwrap_or_else(|| panic!("`{path}` is not a number: {}", field(v, path)))
}

#[test]
fn good_run_writes_json_and_csv() {
    let json_path = common::tmp_path("run.json");
    let csv_path = common::tmp_path("run.csv");
    let out = common::pantocat(&[
        "run",
        "en50318",
        "--set",
        "run.end_m=120",
        "--set",
        "run.analysis_window_m=[60.0, 120.0]",
        "--no-save",
        "-q",
        "--json",
        json_path.to_str().unwrap(),
        "--csv",
        csv_path.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("panicked"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).expect("JSON written"))
            .expect("valid JSON");

    // closed-form run parameters: 120 m at 300 km/h in steps of 0.5 ms
    let v = 300.0 / 3.6;
    let dt = 0.5e-3;
    assert_eq!(field(&json, "case").as_str(), Some("en50318"));
    assert_eq!(num(&json, "speed_kmh"), 300.0);
    assert_eq!(num(&json, "dt_s"), dt);
    let steps = num(&json, "steps");
    assert_eq!(steps, (120.0 / (v * dt) - 1e-9).ceil());
    assert!((num(&json, "simulated_time_s") - steps * dt).abs() < 1e-9);
    assert!(num(&json, "wall_time_s") > 0.0);
    // 2401 stations × 4 DOFs, minus w of both wires at the two anchors, plus 2 pantograph stages
    assert_eq!(num(&json, "dofs"), (2401 * 4 - 4 + 2) as f64);
    let win = field(&json, "analysis_window_m").as_array().expect("array");
    assert_eq!(win.len(), 2);
    assert_eq!(
        (win[0].as_f64(), win[1].as_f64()),
        (Some(60.0), Some(120.0))
    );
    let p = "pantographs[0]";
    for k in [
        "mean_n",
        "std_n",
        "stat_max_n",
        "stat_min_n",
        "max_n",
        "min_n",
        "loss_percent",
    ] {
        assert!(
            num(&json, &format!("{p}.contact_force.{k}")).is_finite(),
            "{k}"
        );
    }
    assert!(num(&json, &format!("{p}.uplift_max_mm")).is_finite());
    let events = field(&json, &format!("{p}.contact_loss_events"))
        .as_array()
        .expect("array");
    for e in events {
        let (s, en) = (num(e, "start_s"), num(e, "end_s"));
        let (sm, em) = (num(e, "start_m"), num(e, "end_m"));
        assert!(s <= en && sm <= em, "{e}");
        assert!(
            (sm - v * s).abs() < 1e-6 && (em - v * en).abs() < 1e-6,
            "{e}"
        );
    }

    // CSV: the header, one row per step (plus the initial state), x = v·t
    let csv = std::fs::read_to_string(&csv_path).expect("CSV written");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some(
            "step,time_s,x_m,contact_force_raw_n,contact_force_filtered_n,head_displacement_m,wire_displacement_m"
        )
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            let r: Vec<f64> = l.split(',').map(|x| x.parse().expect("number")).collect();
            assert_eq!(r.len(), 7, "{l}");
            r
        })
        .collect();
    assert_eq!(rows.len() as f64, steps + 1.0);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], i as f64);
        assert!((r[1] - i as f64 * dt).abs() < 1e-9, "row {i}");
        assert!((r[2] - v * r[1]).abs() < 1e-6, "row {i}");
    }
    // the JSON statistics are the EN 50317 ones of the CSV's filtered force over the window
    let w: Vec<usize> = (0..rows.len())
        .filter(|&i| rows[i][2] >= 60.0 && rows[i][2] <= 120.0)
        .collect();
    let filtered: Vec<f64> = rows.iter().map(|r| r[4]).collect();
    let mean = common::mean_at(&filtered, &w);
    let std = common::std_at(&filtered, &w);
    let cf = format!("{p}.contact_force");
    assert!(common::rel(num(&json, &format!("{cf}.mean_n")), mean) < 1e-9);
    assert!(common::rel(num(&json, &format!("{cf}.std_n")), std) < 1e-9);
    assert!(common::rel(num(&json, &format!("{cf}.stat_max_n")), mean + 3.0 * std) < 1e-9);
    assert!(common::rel(num(&json, &format!("{cf}.stat_min_n")), mean - 3.0 * std) < 1e-9);
    let max = w
        .iter()
        .map(|&i| filtered[i])
        .fold(f64::NEG_INFINITY, f64::max);
    let min = w.iter().map(|&i| filtered[i]).fold(f64::INFINITY, f64::min);
    assert_eq!(num(&json, &format!("{cf}.max_n")), max);
    assert_eq!(num(&json, &format!("{cf}.min_n")), min);
    let lost = w.iter().filter(|&&i| rows[i][3] <= 0.0).count();
    assert!(
        (num(&json, &format!("{cf}.loss_percent")) - 100.0 * lost as f64 / w.len() as f64).abs()
            < 1e-9
    );
    println!(
        "short run: {steps} steps, Fm {mean:.2} N, σ {std:.2} N over 60-120 m, {} loss events",
        events.len()
    );
    for p in [&json_path, &csv_path] {
        let _ = std::fs::remove_file(p);
        assert!(!Path::new(&format!("{}.partial", p.display())).exists());
    }
}

/// A runaway run (an absurd aerodynamic uplift of 200 kN lifts the wire metres) stops with a
/// message naming time and position, exit 1, and still writes what it computed.
#[test]
fn diverging_run_stops_with_time_and_position_and_keeps_results() {
    let json = common::tmp_path("diverged.json");
    let csv = common::tmp_path("diverged.csv");
    let out = common::pantocat(&[
        "run",
        "en50318",
        "--set",
        "pantograph[0].aerodynamic={stage=1,a=0,b=0,c=200000}",
        "--no-save",
        "-q",
        "--json",
        json.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("diverged at t ="), "{err}");
    assert!(err.contains(", x ="), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(
        summary["stopped_early"]
            .as_str()
            .unwrap()
            .contains("diverged")
    );
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert_eq!(rows as u64, 1 + 1 + summary["steps"].as_u64().unwrap());
}

/// A parameter-influence sweep: one row per value of the varied case field; the mean contact
/// force follows the static uplift (mean = F₀ − k_g·ȳ, a few newtons below F₀ here).
#[test]
fn sweep_over_a_parameter_writes_one_row_per_value() {
    let csv = common::tmp_path("sweep.csv");
    let out = common::pantocat(&[
        "sweep",
        "en50318",
        "--param",
        "pantograph[0].static_force_n",
        "--values",
        "100,140",
        "--speed",
        "250",
        "--set",
        "run.end_m=180",
        "--set",
        "run.analysis_window_m=[120,180]",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("pantograph[0].static_force_n,mean_n,std_n")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 2);
    for r in &rows {
        let (f0, mean) = (r[0], r[1]);
        assert!(mean < f0 && mean > 0.95 * f0, "F0 {f0} N: mean {mean} N");
    }
}
