//! Property: no case makes the library panic. A built-in case is mutated (one or two numeric
//! values replaced by 0, a negative, a tiny, a huge, NaN, ±inf or a random value over 24
//! decades), then parsed, built and run briefly inside `catch_unwind`: each step may return an
//! error, none may panic.
//!
//! The run is kept cheap (the case is first cut to a 12 m run), and a mutated case whose
//! model would be large (many elements) or whose run would be long (many steps) is built or
//! run only up to that point: this test is about panics; the corpus covers sizes and limits.

use pantocat::case::{self, Case};
use pantocat::dynamics::simulation::{self, Model, NoObserver};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError};

/// Elements per wire above which the model is not built here.
const MAX_ELEMENTS: f64 = 5_000.0;
/// Steps above which the run is not made here.
const MAX_STEPS: f64 = 3_000.0;

/// The dotted paths of every numeric leaf (integer or float) of a TOML value.
fn numeric_paths(v: &toml::Value, path: &str, out: &mut Vec<String>) {
    match v {
        toml::Value::Integer(_) | toml::Value::Float(_) => out.push(path.to_string()),
        toml::Value::Table(t) => {
            for (k, x) in t {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                numeric_paths(x, &p, out);
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                numeric_paths(x, &format!("{path}[{i}]"), out);
            }
        }
        _ => {}
    }
}

fn get_mut<'a>(root: &'a mut toml::Value, path: &str) -> Option<&'a mut toml::Value> {
    let mut cur = root;
    for part in path.split('.') {
        let (key, indices) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        cur = cur.as_table_mut()?.get_mut(key)?;
        for ix in indices.split('[').filter(|s| !s.is_empty()) {
            let k: usize = ix.trim_end_matches(']').parse().ok()?;
            cur = cur.as_array_mut()?.get_mut(k)?;
        }
    }
    Some(cur)
}

/// The replacement values: the edges and a wide log range of both signs.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e308),
        Just(-1e308),
        Just(f64::MIN_POSITIVE),
        Just(1e-300),
        Just(f64::MAX),
        (-300.0f64..-30.0).prop_map(|e| 10f64.powf(e)),
        (30.0f64..308.0).prop_map(|e| 10f64.powf(e)),
        (-12.0f64..12.0).prop_map(|e| 10f64.powf(e)),
        (-12.0f64..12.0).prop_map(|e| -(10f64.powf(e))),
        (-10.0f64..10.0),
    ]
}

/// Puts `x` at `path`, keeping integers integers where the value allows it (so that the
/// integer fields are exercised beyond their type check too).
fn replace(root: &mut toml::Value, path: &str, x: f64) {
    if let Some(slot) = get_mut(root, path) {
        *slot = match slot {
            toml::Value::Integer(_) if x.is_finite() && x.abs() < 9e15 => {
                toml::Value::Integer(x.round() as i64)
            }
            _ => toml::Value::Float(x),
        };
    }
}

/// Parses, builds and briefly runs `text`; Err only for a panic.
fn exercise(text: &str) -> Result<&'static str, String> {
    std::panic::catch_unwind(|| {
        let Ok(case) = Case::from_toml(text) else {
            return "refused by validation";
        };
        let elements =
            case.line.spans as f64 * case.line.span_length_m / case.line.element_length_m;
        if elements.is_nan() || elements > MAX_ELEMENTS {
            return "valid, too large to build here";
        }
        let Ok(model) = Model::build(&case) else {
            return "refused by the statics";
        };
        let [start, end] = case.run_range_m();
        let steps =
            (end - start - case.max_offset_m()) / (case.speed_mps() * case.integration.dt_s);
        if steps.is_nan() || steps > MAX_STEPS {
            return "built, too long to run here";
        }
        let _ = simulation::run(&model, &mut NoObserver);
        "ran"
    })
    .map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "a panic".into())
    })
}

proptest! {
    #![proptest_config(Config { cases: 64, failure_persistence: None, ..Config::default() })]

    #[test]
    fn mutated_builtin_cases_never_panic(
        which in 0..case::BUILTIN.len(),
        picks in proptest::collection::vec((any::<proptest::sample::Index>(), value()), 1..=2),
    ) {
        let (name, text) = case::BUILTIN[which];
        let mut doc: toml::Value = toml::from_str(text).expect("built-in cases parse");
        // a short run first, so that the mutation may still undo it
        let run = doc.get_mut("run").and_then(|r| r.as_table_mut()).expect("[run]");
        run.insert("end_m".into(), toml::Value::Float(12.0));
        run.insert(
            "analysis_window_m".into(),
            toml::Value::Array(vec![toml::Value::Float(2.0), toml::Value::Float(12.0)]),
        );
        let mut paths = Vec::new();
        numeric_paths(&doc, "", &mut paths);
        let mut changes = Vec::new();
        for (ix, x) in &picks {
            let p = ix.get(&paths).clone();
            replace(&mut doc, &p, *x);
            changes.push(format!("{p} = {x:e}"));
        }
        let mutated = toml::to_string(&doc).expect("serialise the mutated case");
        match exercise(&mutated) {
            Ok(_) => Ok(()),
            Err(msg) => Err(TestCaseError::fail(format!(
                "{name} with {} panicked: {msg}",
                changes.join(", ")
            ))),
        }?;
    }
}

/// The mutations reach every numeric field, including those in arrays of tables.
#[test]
fn every_numeric_field_is_a_candidate() {
    let doc: toml::Value = toml::from_str(case::builtin_text("zhou-zhang-2011").unwrap()).unwrap();
    let mut paths = Vec::new();
    numeric_paths(&doc, "", &mut paths);
    for p in [
        "line.spans",
        "line.dropper_positions_m[4]",
        "pantograph[0].stages[2].mass_kg",
        "pantograph[0].aerodynamic.stage",
        "damping.coefficient_ns_per_m2",
        "messenger_wire.strand_diameter_m",
        "integration.dt_s",
    ] {
        assert!(paths.iter().any(|x| x == p), "{p} not among {paths:?}");
    }
    let mut doc = doc;
    replace(&mut doc, "pantograph[0].stages[2].mass_kg", f64::NAN);
    assert!(
        doc["pantograph"][0]["stages"][2]["mass_kg"]
            .as_float()
            .unwrap()
            .is_nan()
    );
    replace(&mut doc, "line.spans", 7.4);
    assert_eq!(doc["line"]["spans"].as_integer(), Some(7));
}
