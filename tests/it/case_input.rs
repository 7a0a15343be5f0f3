//! Case input: every numeric bound at its edges (just inside passes, just outside fails naming
//! the field and the value), droppers on interior nodes, the analysis window inside the run,
//! the step limit, `--set` editing the document (repairing a broken file, errors named by
//! argument, no stale provenance in `show`), and case files that are not files.

use crate::common;
use pantocat::case::{self, Loaded};

fn load(name: &str, sets: &[&str]) -> pantocat::Result<Loaded> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    case::load(name, None, &sets)
}

#[track_caller]
fn ok(name: &str, sets: &[&str]) {
    if let Err(e) = load(name, sets) {
        panic!("{name} {sets:?} must pass: {e}");
    }
}

/// Fails naming `field` (exactly) and showing `value` in the message.
#[track_caller]
fn bad(name: &str, sets: &[&str], field: &str, value: &str) -> String {
    match load(name, sets) {
        Ok(_) => panic!("{name} {sets:?} must fail"),
        Err(e) => {
            let text = e.to_string();
            assert_eq!(e.exit_code(), 2, "{text}");
            assert_eq!(e.field(), Some(field), "{sets:?}: {text}");
            assert!(text.contains(value), "{sets:?}: `{value}` not in: {text}");
            text
        }
    }
}

/// (case, field, extra overrides, values that pass, values that fail with their printed form)
type Edge = (
    &'static str,
    &'static str,
    &'static [&'static str],
    &'static [&'static str],
    &'static [(&'static str, &'static str)],
);

const EDGES: &[Edge] = &[
    (
        "en50318",
        "line.span_length_m",
        &[],
        &["150.0"],
        &[("150.5", "150.5"), ("4.5", "4.5"), ("1e308", "1e308")],
    ),
    (
        "en50318",
        "line.encumbrance_m",
        &[],
        &["0.2", "5.0"],
        &[("0.19", "0.19"), ("5.01", "5.01")],
    ),
    (
        "en50318",
        "line.contact_wire_height_m",
        &[],
        &["2.0", "10.0"],
        &[("1.99", "1.99"), ("10.01", "10.01")],
    ),
    (
        "en50318",
        "line.element_length_m",
        &["integration.dt_s=1e-4"],
        &["0.01"],
        &[("0.009", "0.009"), ("-0.25", "-0.25")],
    ),
    (
        "en50318",
        "contact_wire.linear_density_kg_per_m",
        &["contact_wire.cross_section_m2=1e-3", "run.speed_kmh=200"],
        &["5.0"],
        &[("5.01", "5.01"), ("1e308", "1e308")],
    ),
    (
        "en50318",
        "contact_wire.linear_density_kg_per_m",
        &["contact_wire.cross_section_m2=1e-5"],
        &["0.1"],
        &[("0.099", "0.099"), ("nan", "NaN")],
    ),
    (
        "en50318",
        "messenger_wire.bending_stiffness_nm2",
        &[],
        &["5000.0"],
        &[("5000.1", "5000.1"), ("0.0", "0")],
    ),
    (
        "en50318",
        "contact_wire.tension_n",
        &[],
        &["100000.0"],
        &[("100001.0", "100001"), ("inf", "inf")],
    ),
    (
        "en50318",
        "contact_wire.tension_n",
        &["run.speed_kmh=50"],
        &["1000.0"],
        &[("999.0", "999")],
    ),
    (
        "en50318",
        "messenger_wire.cross_section_m2",
        &[
            "messenger_wire.linear_density_kg_per_m=5",
            "messenger_wire.strand_diameter_m=3e-3",
        ],
        &["1e-3"],
        &[("1.01e-3", "0.00101")],
    ),
    (
        "en50318",
        "contact_wire.cross_section_m2",
        &["contact_wire.linear_density_kg_per_m=0.1"],
        &["1e-5"],
        &[("9.9e-6", "9.9e-6"), ("150e-6", "1.5e-4")],
    ),
    (
        "en50318",
        "messenger_wire.strand_diameter_m",
        &[],
        &["4.6e-3", "1e-4"],
        &[("4.7e-3", "0.0047"), ("9e-5", "9e-5")],
    ),
    (
        "en50318",
        "droppers.stiffness_n_per_m",
        &[],
        &["1e8", "100.0"],
        &[("1.01e8", "1.01e8"), ("99.0", "99")],
    ),
    (
        "en50318",
        "droppers.linear_density_kg_per_m",
        &[],
        &["1.0", "0.0"],
        &[("1.01", "1.01"), ("-0.01", "-0.01")],
    ),
    (
        "en50318",
        "droppers.contact_clamp_mass_kg",
        &[],
        &["5.0"],
        &[("5.01", "5.01"), ("1e308", "1e308")],
    ),
    (
        "en50318",
        "droppers.messenger_clamp_mass_kg",
        &[],
        &["0.0"],
        &[("-0.001", "-0.001")],
    ),
    (
        "en50318",
        "supports.messenger_stiffness_n_per_m",
        &[],
        &["1e9", "100.0"],
        &[("1.01e9", "1.01e9"), ("99.0", "99")],
    ),
    (
        "en50318",
        "supports.messenger_mass_kg",
        &[],
        &["100.0"],
        &[("100.5", "100.5")],
    ),
    (
        "en50318",
        "supports.steady_arm_stiffness_n_per_m",
        &[],
        &["1e8", "1.0"],
        &[("1.01e8", "1.01e8"), ("0.99", "0.99")],
    ),
    (
        "en50318",
        "supports.steady_arm_mass_kg",
        &[],
        &["50.0"],
        &[("50.5", "50.5")],
    ),
    (
        "en50318",
        "damping.alpha_per_s",
        &[],
        &["100.0", "0.0"],
        &[("100.5", "100.5"), ("1e308", "1e308"), ("-1e-9", "-1e-9")],
    ),
    (
        "en50318",
        "damping.beta_s",
        &[],
        &["0.01"],
        &[("0.0101", "0.0101")],
    ),
    (
        "zhou-zhang-2011",
        "damping.coefficient_ns_per_m2",
        &[],
        &["100.0"],
        &[("100.5", "100.5")],
    ),
    (
        "en50318",
        "pantograph[0].offset_m",
        &[],
        &["100.0"],
        &[("1000.5", "1000.5"), ("-1.0", "-1")],
    ),
    (
        "en50318",
        "pantograph[0].static_force_n",
        &[],
        &["1000.0"],
        &[("1000.5", "1000.5"), ("0.0", "0")],
    ),
    (
        "en50318",
        "pantograph[0].stages[0].mass_kg",
        &[],
        &["200.0"],
        &[("200.5", "200.5"), ("1e308", "1e308")],
    ),
    (
        "en50318",
        "pantograph[0].stages[0].stiffness_n_per_m",
        &[],
        &["1e6"],
        &[("1.01e6", "1.01e6"), ("0.0", "0")],
    ),
    (
        "en50318",
        "pantograph[0].stages[1].stiffness_n_per_m",
        &[],
        &["0.0"],
        &[("-0.1", "-0.1")],
    ),
    (
        "en50318",
        "pantograph[0].stages[1].damping_ns_per_m",
        &[],
        &["1e4"],
        &[("1.01e4", "10100")],
    ),
    (
        "en50318",
        "contact.stiffness_n_per_m",
        &["integration.dt_s=2e-4"],
        &["1e7", "1000.0"],
        &[("1.01e7", "1.01e7"), ("999.0", "999")],
    ),
    (
        "en50318",
        "integration.dt_s",
        &["run.max_steps=100000000"],
        &["1e-7"],
        &[
            ("9.9e-8", "9.9e-8"),
            ("0.0101", "0.0101"),
            ("1e-300", "1e-300"),
        ],
    ),
    (
        "en50318",
        "integration.newmark_gamma",
        &[],
        &["0.5"],
        &[("0.49", "0.49"), ("1.01", "1.01")],
    ),
    (
        "en50318",
        "integration.hht_alpha",
        &["integration.scheme=\"hht\""],
        &["-0.3333", "0.0"],
        &[("0.01", "0.01"), ("-0.34", "-0.34")],
    ),
    (
        "en50318",
        "run.speed_kmh",
        &[],
        &["1.0"],
        &[("0.999", "0.999"), ("1e-300", "1e-300"), ("438.3", "438.3")],
    ),
    (
        "en50318",
        "run.filter_cutoff_hz",
        &[],
        &["1.0", "499.0"],
        &[("0.99", "0.99"), ("500.0", "500")],
    ),
];

#[test]
fn every_bound_at_its_edges() {
    for (name, field, extra, good, worse) in EDGES {
        for v in *good {
            let set = format!("{field}={v}");
            let mut sets: Vec<&str> = extra.to_vec();
            sets.push(&set);
            ok(name, &sets);
        }
        for (v, shown) in *worse {
            let set = format!("{field}={v}");
            let mut sets: Vec<&str> = extra.to_vec();
            sets.push(&set);
            let msg = bad(name, &sets, field, shown);
            assert!(msg.contains("not allowed"), "{msg}");
            assert!(msg.contains(&format!("[from `--set {set}`]")), "{msg}");
        }
    }
}

#[test]
fn the_builtin_cases_pass() {
    for (name, _) in case::BUILTIN {
        ok(name, &[]);
    }
}

#[test]
fn wire_density_must_be_a_metal_s() {
    // 0.1 kg/m on 150 mm² would be a material of 667 kg/m³: the section is blamed
    let msg = bad(
        "en50318",
        &["contact_wire.linear_density_kg_per_m=0.1"],
        "contact_wire.cross_section_m2",
        "667",
    );
    assert!(msg.contains("kg/m³"), "{msg}");
}

#[test]
fn aerodynamic_uplift_is_bounded_and_finite() {
    ok("zhou-zhang-2011", &["pantograph[0].aerodynamic.c=9e5"]);
    bad(
        "zhou-zhang-2011",
        &["pantograph[0].aerodynamic.c=1e6"],
        "pantograph[0].aerodynamic",
        "1e6",
    );
    bad(
        "zhou-zhang-2011",
        &["pantograph[0].aerodynamic.a=nan"],
        "pantograph[0].aerodynamic.a",
        "NaN",
    );
}

#[test]
fn droppers_sit_one_element_inside_the_span() {
    ok("en50318", &["line.dropper_positions_m=[0.25]"]);
    ok("en50318", &["line.dropper_positions_m=[59.75]"]);
    for (v, shown) in [("1e-9", "1e-9"), ("59.9999999", "59.9999999"), ("0.0", "0")] {
        let msg = bad(
            "en50318",
            &[&format!("line.dropper_positions_m=[{v}]")],
            "line.dropper_positions_m[0]",
            shown,
        );
        assert!(
            msg.contains("one element") || msg.contains("between 0 and"),
            "{msg}"
        );
    }
    // two droppers on one node
    bad(
        "en50318",
        &["line.dropper_positions_m=[5.0, 5.0000001]"],
        "line.dropper_positions_m[1]",
        "5.0000001",
    );
    // `show` does not call it valid
    let out = common::pantocat(&[
        "show",
        "en50318",
        "--set",
        "line.dropper_positions_m=[1e-9]",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("line.dropper_positions_m[0]"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn the_analysis_window_lies_where_the_pantographs_run() {
    // en50318 runs to the last support, 540 m
    let msg = bad(
        "en50318",
        &["run.analysis_window_m=[560.0, 600.0]"],
        "run.analysis_window_m",
        "[560, 600]",
    );
    assert!(msg.contains("[0, 540]"), "{msg}");
    ok("en50318", &["run.analysis_window_m=[480.0, 540.0]"]);
    bad(
        "en50318",
        &["run.analysis_window_m=[480.0, 540.5]"],
        "run.analysis_window_m",
        "540.5",
    );
    // a run that ends before the default window: the end is blamed
    bad("en50318", &["run.end_m=0.01"], "run.end_m", "0.01");
    ok(
        "en50318",
        &["run.end_m=120", "run.analysis_window_m=[60.0, 120.0]"],
    );
    // a trailing pantograph 100 m behind covers only up to 440 m
    bad(
        "en50318",
        &[
            "pantograph[0].offset_m=100.0",
            "run.analysis_window_m=[300.0, 480.0]",
        ],
        "run.analysis_window_m",
        "[300, 480]",
    );
    // three elements are an error, not silently cut to two
    let e = load("en50318", &["run.analysis_window_m=[1.0, 2.0, 3.0]"]).unwrap_err();
    assert_eq!(
        e.field(),
        Some("--set run.analysis_window_m=[1.0, 2.0, 3.0]"),
        "{e}"
    );
    assert!(e.to_string().contains("3 elements"), "{e}");
    let file = common::tmp_path("window3.toml");
    std::fs::write(
        &file,
        common::en50318_text().replace(
            "filter_cutoff_hz = 20.0",
            "filter_cutoff_hz = 20.0\nanalysis_window_m = [240.0, 300.0, 360.0]",
        ),
    )
    .unwrap();
    let e = case::load(file.to_str().unwrap(), None, &[]).unwrap_err();
    assert!(e.to_string().contains("3 elements"), "{e}");
    let _ = std::fs::remove_file(&file);
    // enough samples for the filter: 300 km/h × 0.5 ms = 4.17 cm a step
    let msg = bad(
        "en50318",
        &["run.analysis_window_m=[240.0, 240.52]"],
        "run.analysis_window_m",
        "13 samples",
    );
    assert!(msg.contains("25"), "{msg}");
    ok("en50318", &["run.analysis_window_m=[240.0, 242.0]"]);
}

#[test]
fn the_step_count_is_bounded_before_anything_is_allocated() {
    // en50318 at 300 km/h: 540 m in steps of 300/3.6 × 0.5e-3 m = 12960 steps
    let l = load("en50318", &[]).unwrap();
    assert_eq!(l.case.steps(), 12960);
    let model = pantocat::dynamics::simulation::Model::build(&l.case).unwrap();
    assert_eq!(model.steps(), l.case.steps());
    ok("en50318", &["run.max_steps=12960"]);
    bad(
        "en50318",
        &["run.max_steps=12959"],
        "run.max_steps",
        "takes 12960 steps",
    );
    bad("en50318", &["run.max_steps=0"], "run.max_steps", "0");
    // a fine step: 3.24e7 steps, the step is blamed
    let msg = bad(
        "en50318",
        &["integration.dt_s=2e-7"],
        "integration.dt_s",
        "2e-7",
    );
    assert!(msg.contains("more than run.max_steps = 10000000"), "{msg}");
    ok(
        "en50318",
        &["integration.dt_s=2e-7", "run.max_steps=40000000"],
    );
    // the command line fails at once, exit 2
    let out = common::pantocat(&["run", "en50318", "-q", "--no-save", "--speed", "0.001"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--speed (run.speed_kmh)") && err.contains("0.001"),
        "{err}"
    );
}

fn broken_file(name: &str, from: &str, to: &str) -> std::path::PathBuf {
    let text = common::en50318_text();
    assert_eq!(text.matches(from).count(), 1, "{from}");
    let path = common::tmp_path(name);
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    path
}

#[test]
fn set_and_speed_can_repair_a_broken_file() {
    let neg = broken_file(
        "neg-tension.toml",
        "tension_n = 20000.0",
        "tension_n = -1.0",
    );
    let p = neg.to_str().unwrap();
    let e = case::load(p, None, &[]).unwrap_err();
    assert_eq!(e.field(), Some("contact_wire.tension_n"));
    let l = case::load(p, None, &["contact_wire.tension_n=20000".to_string()]).unwrap();
    assert_eq!(l.case.contact_wire.tension_n, 20000.0);
    let missing = broken_file("missing-tension.toml", "tension_n = 20000.0", "");
    let l = case::load(
        missing.to_str().unwrap(),
        None,
        &["contact_wire.tension_n=20000.0".to_string()],
    )
    .unwrap();
    assert_eq!(l.case.contact_wire.tension_n, 20000.0);
    let fast = broken_file("too-fast.toml", "speed_kmh = 300.0", "speed_kmh = 900.0");
    assert!(case::load(fast.to_str().unwrap(), None, &[]).is_err());
    let l = case::load(fast.to_str().unwrap(), Some(250.0), &[]).unwrap();
    assert_eq!(l.case.run.speed_kmh, 250.0);
    for f in [neg, missing, fast] {
        let _ = std::fs::remove_file(f);
    }
}

#[test]
fn a_bad_set_is_reported_by_its_argument() {
    for (arg, what) in [
        ("line.spans=abc", "invalid type"),
        ("line.spans=2.5", "invalid type"),
        ("line.nonsense=1", "unknown field"),
        ("pantograph[2].static_force_n=100", "no `pantograph[2]`"),
        (
            "line.dropper_positions_m[20]=5",
            "no `dropper_positions_m[20]`",
        ),
        ("contact_wire.tension_n.x=1", "is a value"),
        ("integration.dt_s", "expected PATH=VALUE"),
        ("a..b=1", "not a field name"),
    ] {
        let out = common::pantocat(&["run", "en50318", "-q", "--no-save", "--set", arg]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{arg}: {err}");
        assert!(err.contains(&format!("`--set {arg}`")), "{arg}: {err}");
        assert!(err.contains(what), "{arg}: {err}");
        // not a line of a regenerated document
        assert!(!err.contains(" | "), "{arg}: {err}");
        assert!(!err.contains("panicked"), "{arg}: {err}");
    }
}

/// The line of `show` for `key` after the header `[table]`.
fn shown_line<'a>(text: &'a str, table: &str, key: &str) -> &'a str {
    let header = format!("[{table}]");
    let after = &text[text
        .find(&header)
        .unwrap_or_else(|| panic!("{header}: {text}"))..];
    after
        .lines()
        .find(|l| l.trim_start().starts_with(&format!("{key} ")))
        .unwrap_or_else(|| panic!("{key} after {header}: {text}"))
}

#[test]
fn show_does_not_keep_a_replaced_values_provenance() {
    let out = common::pantocat(&[
        "show",
        "en50318",
        "--set",
        "pantograph[0].stages[0].mass_kg=8.0",
        "--set",
        "damping.alpha_per_s=0.02",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let head = shown_line(&text, "pantograph[0].stages[0]", "mass_kg");
    assert!(
        head.contains("8") && head.contains("set on the command line"),
        "{head}"
    );
    assert!(!head.contains("[S2]"), "{head}");
    let alpha = shown_line(&text, "damping", "alpha_per_s");
    assert!(
        alpha.contains("set on the command line") && !alpha.contains("[S2]"),
        "{alpha}"
    );
    // the others keep theirs
    let frame = shown_line(&text, "pantograph[0].stages[1]", "mass_kg");
    assert!(frame.contains("[S2]"), "{frame}");
    // the library gives the same
    let l = load("en50318", &["pantograph[0].stages[0].mass_kg=8.0"]).unwrap();
    assert_eq!(
        l.provenance["pantograph[0].stages[0].mass_kg"],
        "set on the command line"
    );
    assert!(l.describe().contains("set on the command line"));
    assert!(l.original.contains("mass_kg = 7.2"));
    assert!(
        l.resolved
            .contains("mass_kg = 8.0 # set on the command line")
    );
}

#[test]
fn a_case_path_must_be_a_small_regular_file() {
    let out = common::pantocat(&["run", "/dev/zero", "-q", "--no-save"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("/dev/zero") && err.contains("not a regular file"),
        "{err}"
    );
    let e = case::load(".", None, &[]).unwrap_err();
    assert!(e.to_string().contains("not a regular file"), "{e}");
    let big = common::tmp_path("big.toml");
    let mut text = common::en50318_text();
    while text.len() as u64 <= case::MAX_CASE_FILE_BYTES {
        text.push_str("# padding padding padding padding padding padding padding padding\n");
    }
    std::fs::write(&big, &text).unwrap();
    let e = case::load(big.to_str().unwrap(), None, &[]).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("at most"), "{e}");
    assert!(e.to_string().contains(big.to_str().unwrap()), "{e}");
    let _ = std::fs::remove_file(&big);
    let e = case::load("no-such-case", None, &[]).unwrap_err();
    assert!(e.to_string().contains("neither a built-in case"), "{e}");
}

/// en50318's text with its regular spans replaced by a `[[line.span]]` list of
/// `(length, dropper positions)` (no presag, as en50318), written to a scratch file.
fn listed_en50318(name: &str, spans: &[(f64, Vec<f64>)]) -> std::path::PathBuf {
    let mut text: String = common::en50318_text()
        .lines()
        .filter(|l| {
            ![
                "spans =",
                "span_length_m =",
                "dropper_positions_m =",
                "presag_m =",
            ]
            .iter()
            .any(|k| l.starts_with(k))
        })
        .map(|l| format!("{l}\n"))
        .collect();
    for (length, droppers) in spans {
        let d: Vec<String> = droppers.iter().map(|v| format!("{v:?}")).collect();
        text.push_str(&format!(
            "\n[[line.span]]\nlength_m = {length:?}\ndropper_positions_m = [{}]\n",
            d.join(", ")
        ));
    }
    let path = common::tmp_path(name);
    std::fs::write(&path, text).unwrap();
    path
}

const EN_DROPPERS: [f64; 9] = [5.0, 10.5, 17.0, 23.5, 30.0, 36.5, 43.0, 49.5, 55.0];

/// The listed form is checked span by span: each message names the span's own field.
#[test]
fn listed_spans_are_checked_span_by_span() {
    let spans = vec![
        (60.0, EN_DROPPERS.to_vec()),
        (48.0, vec![4.5, 14.25, 24.0, 33.75, 43.5]),
        (60.0, EN_DROPPERS.to_vec()),
    ];
    let path = listed_en50318("listed-3.toml", &spans);
    let p = path.to_str().unwrap();
    let l = load(p, &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(l.case.span_count(), 3);
    assert_eq!(l.case.support_positions_m(), vec![0.0, 60.0, 108.0, 168.0]);
    assert_eq!(l.case.line_length_m(), 168.0);
    ok(p, &["line.span[1].dropper_positions_m[0]=0.25"]);
    ok(p, &["line.span[1].dropper_positions_m[4]=47.75"]);
    bad(
        p,
        &["line.span[1].length_m=4.5"],
        "line.span[1].length_m",
        "4.5",
    );
    bad(
        p,
        &["line.span[2].length_m=151"],
        "line.span[2].length_m",
        "151",
    );
    for (v, shown) in [("0.0", "0"), ("48.0", "48"), ("60", "60"), ("-1", "-1")] {
        let msg = bad(
            p,
            &[&format!("line.span[1].dropper_positions_m[4]={v}")],
            "line.span[1].dropper_positions_m[4]",
            shown,
        );
        assert!(
            msg.contains("between 0 and 48") || msg.contains("increase"),
            "{msg}"
        );
    }
    let msg = bad(
        p,
        &["line.span[2].dropper_positions_m[1]=4.0"],
        "line.span[2].dropper_positions_m[1]",
        "4",
    );
    assert!(msg.contains("increase"), "{msg}");
    bad(
        p,
        &["line.span[0].dropper_positions_m[3]=23.6"],
        "line.span[0].dropper_positions_m[3]",
        "23.6",
    );
    bad(
        p,
        &["line.span[0].dropper_positions_m=[]"],
        "line.span[0].dropper_positions_m",
        "empty",
    );
    let msg = bad(
        p,
        &["line.span[1].length_m=48.1"],
        "line.element_length_m",
        "48.1",
    );
    assert!(msg.contains("span 2"), "{msg}");
    bad(
        p,
        &["line.span[1].presag_m=[0.01]"],
        "line.span[1].presag_m",
        "1 values",
    );
    bad(
        p,
        &["line.span[1].presag_m=[0, 0.01, 0.9, 0.01, 0]"],
        "line.span[1].presag_m[2]",
        "0.9",
    );
    for (set, field) in [
        ("line.spans=3", "line.spans"),
        ("line.span_length_m=60", "line.span_length_m"),
        ("line.dropper_positions_m=[5.0]", "line.dropper_positions_m"),
    ] {
        let msg = bad(p, &[set], field, "[[line.span]]");
        assert!(msg.contains("not both"), "{msg}");
    }
    // the regular form without its spans says how to give them
    bad("en50318", &["line.spans=0"], "line.spans", "0");
    // and `show` refuses like `run`, exit 2 naming the field
    let out = common::pantocat(&["show", p, "--set", "line.span[1].length_m=4.5"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("line.span[1].length_m"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let _ = std::fs::remove_file(path);
}

/// A list that repeats the regular span is the regular line: the same static state, the same
/// force history and the same summary, bit for bit (en50318 at 300 km/h).
#[test]
fn a_list_of_equal_spans_is_the_regular_line_bit_for_bit() {
    let path = listed_en50318("listed-10.toml", &vec![(60.0, EN_DROPPERS.to_vec()); 10]);
    let listed = case::load(path.to_str().unwrap(), Some(300.0), &[])
        .unwrap()
        .case;
    let regular = case::load("en50318", Some(300.0), &[]).unwrap().case;
    assert!(listed.spans_listed() && !regular.spans_listed());
    assert_eq!(listed.support_positions_m(), regular.support_positions_m());
    assert_eq!(listed.analysis_window_m(), regular.analysis_window_m());
    assert_eq!(listed.run_range_m(), regular.run_range_m());
    let (ma, ra) = common::run_case(&regular);
    let (mb, rb) = common::run_case(&listed);
    assert_eq!(ma.catenary.static_u, mb.catenary.static_u);
    for (a, b) in ra.pantographs.iter().zip(&rb.pantographs) {
        assert_eq!(a.x_m, b.x_m);
        assert_eq!(a.contact_force_n, b.contact_force_n);
    }
    let mut sa = pantocat::report::analyse(&ma, &ra).summary;
    let mut sb = pantocat::report::analyse(&mb, &rb).summary;
    // everything but the wall time
    sa.wall_time_s = 0.0;
    sb.wall_time_s = 0.0;
    assert_eq!(
        serde_json::to_string(&sa).unwrap(),
        serde_json::to_string(&sb).unwrap()
    );
    let _ = std::fs::remove_file(path);
}
