//! Shape finding on long lines and on dropper layouts it cannot hold: a 100-span line builds
//! and its static state has the closed-form properties (contact wire at the design height
//! under every dropper, both wires at the support height at every support, reactions equal
//! to the weight counted from the case data, droppers in tension); misplaced droppers are a
//! `Statics` error, never a panic.

use crate::common;

use pantocat::Error;
use pantocat::case::{Case, GRAVITY};
use pantocat::catenary::{CW_W, Catenary, MW_W};

/// The weight of the line from the case data, the droppers' lengths taken from the static
/// heights of both wires at their stations.
fn weight_from_case(case: &Case, cat: &Catenary) -> f64 {
    let d = &case.droppers;
    let dropper_wire: f64 = cat
        .droppers
        .iter()
        .map(|dr| {
            let len = cat.encumbrance_m + cat.value(&cat.static_u, dr.node, MW_W)
                - cat.value(&cat.static_u, dr.node, CW_W);
            d.linear_density_kg_per_m * len
        })
        .sum();
    let n_droppers = cat.droppers.len() as f64;
    let wires = case.line_length_m()
        * (case.contact_wire.linear_density_kg_per_m + case.messenger_wire.linear_density_kg_per_m);
    let clamps = n_droppers * (d.messenger_clamp_mass_kg + d.contact_clamp_mass_kg);
    let supports = (case.line.spans - 1) as f64
        * (case.supports.steady_arm_mass_kg + case.supports.messenger_mass_kg);
    GRAVITY * (wires + clamps + dropper_wire + supports)
}

fn check_statics(name: &str, case: &Case, cat: &Catenary) {
    let per_span = case.line.dropper_positions_m.len();
    assert_eq!(cat.droppers.len(), case.line.spans * per_span, "{name}");
    let mut worst: f64 = 0.0;
    for (i, d) in cat.droppers.iter().enumerate() {
        let j = i % per_span;
        let sag = case.line.presag_m.get(j).copied().unwrap_or(0.0);
        let x = (i / per_span) as f64 * case.line.span_length_m + case.line.dropper_positions_m[j];
        assert!(
            (d.x_m - x).abs() < 1e-9,
            "{name}: dropper {i} at {} m",
            d.x_m
        );
        worst = worst.max((cat.value(&cat.static_u, d.node, CW_W) + sag).abs());
        assert!(d.static_force_n > 0.0, "{name}: dropper {i} pushes");
    }
    for s in &cat.supports {
        worst = worst.max(cat.value(&cat.static_u, s.node, CW_W).abs());
        worst = worst.max(cat.value(&cat.static_u, s.node, MW_W).abs());
    }
    let weight = weight_from_case(case, cat);
    let reaction = cat.total_reaction_n();
    println!(
        "{name}: {} spans, {} DOFs: worst target error {worst:.2e} m, reactions {reaction:.3} N, weight {weight:.3} N",
        case.line.spans, cat.n_free
    );
    assert!(worst < 1e-9, "{name}: a target missed by {worst} m");
    assert!(common::rel(reaction, weight) < 1e-9, "{name}");
    assert!(common::rel(cat.total_weight_n, weight) < 1e-9, "{name}");
}

#[test]
fn a_hundred_span_line_builds_with_its_static_properties() {
    for name in ["en50318", "benchmark-55m"] {
        let mut case = common::builtin(name);
        case.line.spans = 100;
        case.run.end_m = None;
        case.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        let cat = Catenary::build(&case).unwrap_or_else(|e| panic!("{name}: {e}"));
        check_statics(name, &case, &cat);
    }
}

#[test]
fn short_lines_hold_their_static_properties() {
    for name in ["en50318", "zhou-zhang-2011", "benchmark-55m"] {
        for spans in [1, 2, 3] {
            let mut case = common::builtin(name);
            case.line.spans = spans;
            case.run.end_m = None;
            let cat = Catenary::build(&case).unwrap_or_else(|e| panic!("{name}: {e}"));
            check_statics(name, &case, &cat);
        }
    }
}

/// Droppers on a support or an anchor, outside the span, or two on one node: an error that
/// names the field, not a panic (the case is built without validation on purpose).
#[test]
fn misplaced_droppers_are_statics_errors() {
    let span = common::builtin("en50318").line.span_length_m;
    let layouts: [(&str, Vec<f64>); 6] = [
        ("on the first support", vec![1e-9, 10.0]),
        ("on the next support", vec![10.0, span - 1e-7]),
        ("beyond the span", vec![10.0, span + 5.0]),
        ("negative", vec![-3.0, 10.0]),
        ("not a number", vec![f64::NAN, 10.0]),
        ("two on one node", vec![10.0, 10.01]),
    ];
    for (what, positions) in layouts {
        let mut case = common::builtin("en50318");
        case.line.presag_m = vec![0.0; positions.len()];
        case.line.dropper_positions_m = positions;
        match Catenary::build(&case) {
            Ok(_) => panic!("{what}: built"),
            Err(e @ Error::Statics(_)) => {
                println!("{what}: {e}");
                assert!(
                    e.to_string().contains("line.dropper_positions_m"),
                    "{what}: {e}"
                );
                assert_eq!(e.exit_code(), 2);
            }
            Err(e) => panic!("{what}: not a statics error: {e:?}"),
        }
    }
}
