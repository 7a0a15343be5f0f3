//! The constraint solve and what the run reports from it: tension-only droppers (never in
//! compression, however many are slack at once), the common datum of head and wire, and the
//! catenary part of `--json` against the printed table.

use crate::common;

use pantocat::case::Case;
use pantocat::dynamics::simulation::{self, Model, Observer, RunResult};
use pantocat::frames::Snapshot;

/// Checks the tension-only law on every snapshot: a slack dropper carries 0 and its wires
/// would compress it as a linear spring (F₀ + k(w_m − w_c) ≤ 0); a taut one carries exactly
/// its linear force, which is ≥ 0. Keeps the worst violation (N) relative to the static force.
struct LawCheck {
    /// (node, stiffness, static force) of every dropper.
    droppers: Vec<(usize, f64, f64)>,
    worst: f64,
    snapshots: usize,
    slack_seen: usize,
}

impl Observer for LawCheck {
    fn snapshot_every(&self) -> Option<u64> {
        Some(5)
    }
    fn snapshot(&mut self, s: &Snapshot) {
        self.snapshots += 1;
        for (j, &(node, k, f0)) in self.droppers.iter().enumerate() {
            let linear = f0 + k * (s.messenger_m[node] - s.contact_wire_m[node]);
            let f = s.dropper_force_n[j];
            let violation = if s.dropper_slack[j] {
                self.slack_seen += 1;
                // carries nothing, and would indeed be compressed
                f.abs().max(linear)
            } else {
                // carries its linear force, in tension
                (f - linear).abs().max(-f)
            };
            self.worst = self.worst.max(violation / f0);
        }
    }
}

fn run_with_law_check(case: &Case) -> (Model, RunResult, LawCheck) {
    let model = Model::build(case).unwrap_or_else(|e| panic!("{}: {e}", case.name));
    let mut check = LawCheck {
        droppers: model
            .catenary
            .droppers
            .iter()
            .map(|d| (d.node, d.stiffness_n_per_m, d.static_force_n))
            .collect(),
        worst: 0.0,
        snapshots: 0,
        slack_seen: 0,
    };
    let result = simulation::run(&model, &mut check);
    assert!(result.end.is_completed(), "{}: {:?}", case.name, result.end);
    (model, result, check)
}

/// The smallest dropper force of the run relative to that dropper's static force.
fn min_relative_dropper_force(model: &Model, result: &RunResult) -> f64 {
    model
        .catenary
        .droppers
        .iter()
        .zip(&result.extremes.dropper_force_min_n)
        .map(|(d, &f)| f / d.static_force_n)
        .fold(f64::INFINITY, f64::min)
}

fn check_tension_only(name: &str, model: &Model, result: &RunResult, check: &LawCheck) {
    let slack = result
        .extremes
        .dropper_slack_steps
        .iter()
        .filter(|&&s| s > 0)
        .count();
    let min_rel = min_relative_dropper_force(model, result);
    let most_slack = result.extremes.dropper_slack_steps.iter().max().copied();
    println!(
        "{name}: {} droppers, {slack} went slack (most: {most_slack:?} steps); min dropper force / static = {min_rel:e}; worst law violation / static = {:e} over {} snapshots, {} slack dropper samples",
        model.catenary.droppers.len(),
        check.worst,
        check.snapshots,
        check.slack_seen
    );
    assert!(slack > 48, "{name}: the test needs many slack droppers");
    assert!(check.slack_seen > 0);
    assert!(min_rel >= -1e-9, "{name}: a dropper pushed: {min_rel:e}");
    assert!(
        check.worst <= 1e-9,
        "{name}: tension-only law violated by {:e} of the static force",
        check.worst
    );
}

/// A dropper every 0.25 m (239 per span): far more slack at once than the old cap of 48
/// active constraints, which let some of them push (−380 N reported).
#[test]
fn dense_droppers_never_push() {
    let case = common::builtin_with("en50318", |c| {
        c.line.dropper_positions_m = (1..240).map(|i| 0.25 * i as f64).collect();
        c.run.end_m = Some(200.0);
        c.run.analysis_window_m = Some([60.0, 180.0]);
    });
    let (model, result, check) = run_with_law_check(&case);
    check_tension_only("en50318, dropper every 0.25 m", &model, &result, &check);
}

/// Four pantographs of 300 N at 420 km/h, 30 m apart, lift long stretches of the line.
#[test]
fn four_heavy_pantographs_never_make_a_dropper_push() {
    let case = common::builtin_with("en50318", |c| {
        let p = c.pantographs[0].clone();
        c.pantographs = (0..4)
            .map(|i| {
                let mut q = p.clone();
                q.name = format!("pantograph {}", i + 1);
                q.static_force_n = 300.0;
                q.offset_m = 30.0 * i as f64;
                q
            })
            .collect();
        c.run.speed_kmh = 420.0;
        c.run.end_m = Some(400.0);
        c.run.analysis_window_m = Some([120.0, 300.0]);
    });
    let (model, result, check) = run_with_law_check(&case);
    check_tension_only("en50318, 4 x 300 N at 420 km/h", &model, &result, &check);
}

/// On the presagged benchmark line, head and wire share one datum: while in contact the head
/// overlaps the wire by the penalty penetration, head − wire = P/k_c, to round-off.
#[test]
fn head_and_wire_share_one_datum_on_a_presagged_line() {
    let case = common::builtin_with("benchmark-55m", |c| {
        let [start, _] = c.run_range_m();
        let end = start + c.max_offset_m() + 2.0 * c.line.span_length_m;
        c.run.end_m = Some(end);
        c.run.analysis_window_m = Some([start + c.max_offset_m(), end]);
    });
    assert!(
        case.line.presag_m.iter().any(|&s| s > 0.0),
        "the test needs a presagged line"
    );
    let (model, result) = common::run_case(&case);
    let kc = case.contact.stiffness_n_per_m;
    let h = &result.pantographs[0];
    let mut in_contact = 0;
    let mut worst: f64 = 0.0;
    let mut deepest_sag: f64 = 0.0;
    for i in 0..h.x_m.len() {
        deepest_sag = deepest_sag.min(model.catenary.static_contact_wire_at(h.x_m[i]));
        let p = h.contact_force_n[i];
        if p > 0.0 {
            in_contact += 1;
            worst = worst.max((h.head_m[i] - h.wire_m[i] - p / kc).abs());
        }
    }
    println!(
        "benchmark-55m: {in_contact} steps in contact, max |head − wire − P/k_c| = {worst:e} m; static contact wire down to {:.1} mm below the supports",
        -deepest_sag * 1e3
    );
    assert!(in_contact > 1000);
    assert!(
        deepest_sag < -0.02,
        "the datums differ by the sag here: {deepest_sag}"
    );
    assert!(worst < 1e-9, "head − wire − P/k_c = {worst:e} m");
}

/// `--json` carries the catenary part of the report, with the numbers the table prints, and
/// the table names the filter's real cut-off.
#[test]
fn json_carries_the_catenary_report() {
    let path = common::tmp_path("catenary.json");
    let out = common::pantocat(&[
        "run",
        "en50318",
        "--speed",
        "250",
        "--no-save",
        "-q",
        "--set",
        "run.filter_cutoff_hz=15",
        "--json",
        path.to_str().expect("utf-8 path"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8_lossy(&out.stdout).to_string();
    let text = std::fs::read_to_string(&path).expect("json written");
    let _ = std::fs::remove_file(&path);
    let j: serde_json::Value = serde_json::from_str(&text).expect("valid json");
    assert!(table.contains("contact force, 0-15 Hz filtered"), "{table}");
    assert!(!table.contains("0-20 Hz"));
    assert_eq!(j["filter_cutoff_hz"], 15.0);
    let c = &j["catenary"];
    let num = |v: &serde_json::Value| v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"));
    let fmin = num(&c["dropper_force_min_n"]);
    let fmax = num(&c["dropper_force_max_n"]);
    let slack = c["droppers_slack"].as_u64().expect("droppers_slack");
    assert!(fmin >= 0.0 && fmax > fmin);
    assert!(
        table.contains(&format!(
            "dynamic {fmin:.1}..{fmax:.1} N; {slack} droppers went slack"
        )),
        "{table}"
    );
    let supports = c["uplift_at_supports"]
        .as_array()
        .expect("uplift_at_supports");
    assert!(!supports.is_empty());
    for s in supports {
        let line = format!(
            "uplift at support x = {:>7.1} m {:>10.2} mm",
            num(&s["x_m"]),
            num(&s["uplift_mm"])
        );
        assert!(table.contains(&line), "{line} not in\n{table}");
    }
    let spans = 10;
    for key in ["stress_max_mpa", "stress_range_mpa", "stress_static_mpa"] {
        for wire in ["contact_wire", "messenger"] {
            let v = c[key][wire]
                .as_array()
                .unwrap_or_else(|| panic!("{key}.{wire}"));
            assert_eq!(v.len(), spans, "{key}.{wire}");
        }
    }
    let (mx, rg, st) = (
        &c["stress_max_mpa"],
        &c["stress_range_mpa"],
        &c["stress_static_mpa"],
    );
    for i in 0..spans {
        let row = format!(
            "{:>3}: {:>7.2} / {:>7.2}   ({:.2} / {:.2})   {:>7.2} / {:>7.2}",
            i + 1,
            num(&mx["contact_wire"][i]),
            num(&mx["messenger"][i]),
            num(&st["contact_wire"][i]),
            num(&st["messenger"][i]),
            num(&rg["contact_wire"][i]),
            num(&rg["messenger"][i])
        );
        assert!(table.contains(&row), "{row} not in\n{table}");
        for wire in ["contact_wire", "messenger"] {
            let (m, s, r) = (num(&mx[wire][i]), num(&st[wire][i]), num(&rg[wire][i]));
            let lo = num(&c["stress_min_mpa"][wire][i]);
            assert!(m >= s && lo <= s && r >= 0.0 && r <= m - lo + 1e-9);
        }
    }
}
