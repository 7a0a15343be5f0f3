//! EN 50318:2002 validation of the reference model (reference notes §1) at 250 and 300 km/h,
//! through the library and through `pantocat validate`.

use crate::common;

use pantocat::report::{self, EN50318_RANGES};

/// A range (lo, hi).
type Range = (f64, f64);

/// Table III as given in the reference notes §1: (quantity, unit, 250 km/h, 300 km/h).
const TABLE: [(&str, &str, Range, Range); 8] = [
    ("mean contact force", "N", (110.0, 120.0), (110.0, 120.0)),
    ("standard deviation", "N", (26.0, 31.0), (32.0, 40.0)),
    ("statistical maximum", "N", (190.0, 210.0), (210.0, 230.0)),
    ("statistical minimum", "N", (20.0, 40.0), (-5.0, 20.0)),
    ("actual maximum", "N", (175.0, 210.0), (190.0, 225.0)),
    ("actual minimum", "N", (50.0, 75.0), (30.0, 55.0)),
    (
        "maximum uplift at support",
        "mm",
        (48.0, 55.0),
        (55.0, 65.0),
    ),
    ("contact loss", "%", (0.0, 0.0), (0.0, 0.0)),
];

#[test]
fn ranges_in_the_code_are_the_published_table() {
    for (r, (name, unit, at_250, at_300)) in EN50318_RANGES.iter().zip(TABLE) {
        assert!(
            r.name.starts_with(name),
            "order or name: `{}` vs `{name}`",
            r.name
        );
        assert_eq!(r.unit, unit, "{name}");
        assert_eq!(r.at_250, at_250, "{name} at 250 km/h");
        assert_eq!(r.at_300, at_300, "{name} at 300 km/h");
    }
}

fn check_speed(speed: f64) {
    let case = common::builtin_with("en50318", |c| c.run.speed_kmh = speed);
    let (model, result) = common::run_case(&case);
    let summary = report::analyse(&model, &result).summary;
    let rows = report::en50318_check(&summary).expect("250 or 300 km/h");
    assert_eq!(rows.len(), 8);
    println!("en50318 at {speed} km/h (EN 50318:2002 ranges)");
    for (name, unit, x, lo, hi, ok) in &rows {
        println!(
            "  {:<32}{x:>9.2}  [{lo}, {hi}]  {}",
            format!("{name} ({unit})"),
            if *ok { "ok" } else { "OUTSIDE" }
        );
    }
    // restate the check from the table itself, independently of en50318_check
    let values = report::en50318_values(&summary);
    for (i, (name, _, at_250, at_300)) in TABLE.iter().enumerate() {
        let (lo, hi) = if speed == 250.0 { *at_250 } else { *at_300 };
        assert!(
            values[i] >= lo && values[i] <= hi,
            "{name} at {speed} km/h: {} outside [{lo}, {hi}]",
            values[i]
        );
    }
    let outside: Vec<_> = rows.iter().filter(|r| !r.5).map(|r| r.0).collect();
    assert!(outside.is_empty(), "outside at {speed} km/h: {outside:?}");
}

#[test]
fn en50318_at_250_kmh_inside_every_range() {
    check_speed(250.0);
}

#[test]
fn en50318_at_300_kmh_inside_every_range() {
    check_speed(300.0);
}

#[test]
fn cli_validate_exits_zero() {
    let out = common::pantocat(&["validate"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stdout}");
    assert_eq!(
        out.status.code(),
        Some(0),
        "stdout:\n{stdout}\nstderr:\n{stderr}"
    );
    assert!(stdout.contains("16 of 16"), "{stdout}");
    assert!(!stdout.contains("OUTSIDE"), "{stdout}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
