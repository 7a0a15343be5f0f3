//! Stitched catenaries (`system25`): the statics of a line with stitch wires against
//! calculations made here from the case data: the weight (wires, stitch wires, droppers,
//! clamps, supports) against the reactions, the designed heights, which droppers hang from
//! the stitch wires, and each stitch wire against a tensioned string between its clamps
//! under the loads it carries (the closed form M(x)/T); the stitch wire's effect on the
//! elasticity; the validation of a stitch wire that does not fit.

use crate::common;

use pantocat::case::{Case, GRAVITY};
use pantocat::catenary::elasticity::{self, Stretch};
use pantocat::catenary::{Catenary, MESSENGER, WireRole};

fn stitch_wires(cat: &Catenary) -> Vec<usize> {
    (0..cat.wires.len())
        .filter(|&w| matches!(cat.wires[w].role, WireRole::Stitch { .. }))
        .collect()
}

/// Height of wire `w` at `node` above its reference (m): its w DOF's static value.
fn wire_u(cat: &Catenary, w: usize, node: usize) -> f64 {
    cat.wires[w].dof(node, 0).map_or(0.0, |d| cat.static_u[d])
}

/// The weight of the line from the case data: both wires over the line, one stitch wire of
/// `length_m` at every interior support, the droppers (their lengths from the static heights
/// of the wire each hangs from), their clamps and the supports' masses.
fn weight_from_case(case: &Case, cat: &Catenary) -> f64 {
    let st = case.stitch_wire.as_ref().unwrap();
    let interior = (case.line.spans - 1) as f64;
    let wires = case.line_length_m()
        * (case.contact_wire.linear_density_kg_per_m + case.messenger_wire.linear_density_kg_per_m)
        + interior * st.length_m * st.linear_density_kg_per_m;
    let d = &case.droppers;
    let n = cat.droppers.len() as f64;
    let dropper_wire: f64 = cat
        .droppers
        .iter()
        .map(|dr| {
            let upper = case.line.encumbrance_m + wire_u(cat, dr.hangs_from, dr.node);
            let lower = wire_u(cat, 0, dr.node);
            d.linear_density_kg_per_m * (upper - lower)
        })
        .sum();
    let clamps = n * (d.messenger_clamp_mass_kg + d.contact_clamp_mass_kg);
    let supports = interior * (case.supports.steady_arm_mass_kg + case.supports.messenger_mass_kg);
    GRAVITY * (wires + dropper_wire + clamps + supports)
}

/// With and without a dropper from each stitch wire at its support.
#[test]
fn a_stitched_line_balances_its_weight_and_keeps_its_design_heights() {
    for support_dropper in [false, true] {
        stitched_statics(support_dropper);
    }
}

fn stitched_statics(support_dropper: bool) {
    let case = common::builtin_with("system25", |c| {
        c.stitch_wire.as_mut().unwrap().support_dropper = support_dropper;
    });
    let cat = Catenary::build(&case).unwrap();
    let stitches = stitch_wires(&cat);
    assert_eq!(
        stitches.len(),
        case.line.spans - 1,
        "one stitch wire per interior support"
    );
    // the stitch wire numbered between the two wires keeps the band at 2·3 + 1
    assert_eq!(cat.half_bandwidth(), 7);
    let weight = weight_from_case(&case, &cat);
    let reaction = cat.total_reaction_n();
    println!(
        "system25 (support dropper {support_dropper}): reactions {reaction:.6} N, weight from the case {weight:.6} N"
    );
    assert!(
        common::rel(reaction, weight) < 1e-9,
        "{reaction} vs {weight}"
    );
    assert!(common::rel(cat.total_weight_n, weight) < 1e-9);

    // droppers within 9 m of an interior support hang from its stitch wire, the rest from
    // the messenger; 2 per side in this layout
    let half = 0.5 * case.stitch_wire.as_ref().unwrap().length_m;
    let interior: Vec<f64> = cat.supports[1..cat.supports.len() - 1]
        .iter()
        .map(|s| s.x_m)
        .collect();
    let mut from_stitch = 0;
    for d in &cat.droppers {
        let near = interior.iter().any(|&x| (d.x_m - x).abs() < half);
        assert_eq!(
            d.hangs_from != MESSENGER,
            near,
            "dropper at {} m hangs from wire {}",
            d.x_m,
            d.hangs_from
        );
        from_stitch += near as usize;
    }
    assert_eq!(from_stitch, (4 + support_dropper as usize) * interior.len());
    if support_dropper {
        // the support dropper holds the contact wire there: the steady arm carries nothing
        for s in &cat.supports[1..cat.supports.len() - 1] {
            assert!(
                s.contact_reaction_n.abs() < 1e-9,
                "{} N",
                s.contact_reaction_n
            );
        }
    }

    // contact wire at its design heights (no presag) under every dropper and at every
    // support; messenger one system height above it at the supports; droppers in tension
    // and at least 0.6 m long (System 25's shortest dropper)
    let (cw, mw) = cat.static_heights();
    let h0 = case.line.contact_wire_height_m;
    let mut worst: f64 = 0.0;
    for d in &cat.droppers {
        worst = worst.max((cw[d.node] - h0).abs());
        assert!(
            d.static_force_n > 0.0 && d.length_m >= 0.6,
            "dropper at {} m",
            d.x_m
        );
    }
    for s in &cat.supports {
        worst = worst.max((cw[s.node] - h0).abs());
        worst = worst.max((mw[s.node] - h0 - case.line.encumbrance_m).abs());
    }
    assert!(worst < 1e-6, "height error {worst} m");
}

/// Each stitch wire is a tensioned string between its clamps: below the chord joining its two
/// ends it sags by M(x)/T, M the simply supported moment of what hangs on it (the dropper
/// forces with the clamp and half the dropper mass, its own weight). Its EI (1.5 N m²)
/// rounds the kinks over √(EI/T) ≈ 2 cm, so the string holds to 0.5 % of the sag.
#[test]
fn a_stitch_wire_is_a_tensioned_string_between_its_clamps() {
    let case = common::builtin("system25");
    let cat = Catenary::build(&case).unwrap();
    let st = case.stitch_wire.as_ref().unwrap();
    let h = cat.element_length_m;
    let q = st.linear_density_kg_per_m * GRAVITY;
    let d = &case.droppers;
    for w in stitch_wires(&cat) {
        let wire = &cat.wires[w];
        let (a, b) = (wire.first_node, wire.last_node);
        let l = (b - a) as f64 * h;
        let (ua, ub) = (wire_u(&cat, w, a), wire_u(&cat, w, b));
        // ends shared with the messenger
        assert_eq!(wire.dof(a, 0), cat.wires[MESSENGER].dof(a, 0));
        let loads: Vec<(f64, f64)> = cat
            .droppers
            .iter()
            .filter(|dr| dr.hangs_from == w)
            .map(|dr| {
                let p = dr.static_force_n
                    + GRAVITY
                        * (d.messenger_clamp_mass_kg
                            + 0.5 * d.linear_density_kg_per_m * dr.length_m);
                ((dr.node - a) as f64 * h, p)
            })
            .collect();
        assert_eq!(loads.len(), 4, "two droppers on each side of the support");
        let mut worst: f64 = 0.0;
        let mut largest: f64 = 0.0;
        for node in a + 1..b {
            let x = (node - a) as f64 * h;
            let moment: f64 = loads
                .iter()
                .map(|&(xi, p)| p * x.min(xi) * (l - x.max(xi)) / l)
                .sum::<f64>()
                + q * x * (l - x) / 2.0;
            let chord = ua + (ub - ua) * x / l;
            let sag = chord - wire_u(&cat, w, node);
            worst = worst.max((sag - moment / st.tension_n).abs());
            largest = largest.max(moment / st.tension_n);
        }
        println!("stitch wire {w}: sag up to {largest:.4} m, string error {worst:.2e} m");
        assert!(
            largest > 0.05,
            "the stitch wire carries its droppers: {largest} m"
        );
        assert!(
            worst < 5e-3 * largest,
            "{worst} m against a sag of {largest} m"
        );
    }
}

/// What a stitch wire is for: the contact wire at the support becomes softer, so the
/// elasticity over the central span is more even (u smaller) than the same line without it.
#[test]
fn stitch_wires_even_out_the_elasticity() {
    let summary = |name: &str| {
        let cat = Catenary::build(&common::builtin(name)).unwrap();
        let p = elasticity::profile(&cat, Stretch::central(&cat), 0.5, "step", 120.0).unwrap();
        let support = p.summary.at_supports[0].elasticity_mm_per_n;
        (p.summary.uniformity, support)
    };
    let (u_st, e_st) = summary("system25");
    let (u_un, e_un) = summary("system25-unstitched");
    println!(
        "u stitched {u_st:.4}, unstitched {u_un:.4}; e at the support {e_st:.4} / {e_un:.4} mm/N"
    );
    assert!(
        e_st > 1.5 * e_un,
        "the support is softer with a stitch wire"
    );
    assert!(u_st < 0.5 * u_un, "u {u_st} against {u_un}");
}

/// The unstitched counterpart is the stitched case without its [stitch_wire] table: every
/// other line of the two files is the same (the header comment, name and description apart).
#[test]
fn the_unstitched_case_is_the_stitched_one_without_its_stitch_wire() {
    let read = |n: &str| {
        std::fs::read_to_string(format!(
            "{}/assets/cases/{n}.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap()
    };
    let body = |t: &str| -> Vec<String> {
        let mut out = Vec::new();
        let mut skip = false;
        for line in t.lines() {
            if line.starts_with('[') {
                skip = line == "[stitch_wire]";
            }
            if skip
                || line.starts_with('#')
                || line.starts_with("name =")
                || line.starts_with("description =")
            {
                continue;
            }
            out.push(line.to_string());
        }
        out
    };
    assert_eq!(body(&read("system25")), body(&read("system25-unstitched")));
}

#[test]
fn a_stitch_wire_that_does_not_fit_is_refused_naming_the_field() {
    let (case, _) = Case::load("system25").unwrap();
    for (edit, field, says) in [
        ("span", "stitch_wire.length_m", "too long for span"),
        (
            "clamp",
            "stitch_wire.length_m",
            "on the dropper at 53 m of span 1",
        ),
        ("support", "stitch_wire.supports[0]", "must be in 1..=9"),
        ("odd", "stitch_wire.length_m", "whole number"),
    ] {
        let mut c = case.clone();
        let st = c.stitch_wire.as_mut().unwrap();
        match edit {
            "span" => {
                // two 15 m halves meet in a 30 m span: nothing left between them
                st.length_m = 30.0;
                c.line.span_length_m = 30.0;
                c.line.dropper_positions_m = vec![10.0, 16.0, 20.0];
            }
            "clamp" => st.length_m = 14.0,
            "support" => st.supports = vec![10],
            _ => st.length_m = 18.1,
        }
        let e = c.validate().expect_err(edit).to_string();
        assert!(e.contains(field) && e.contains(says), "{edit}: {e}");
    }
}

/// A stitched run reports its stitch wires' stresses and their droppers' forces per span
/// (the report's JSON keys), consistent with the whole line's extremes: each span's stitch
/// wire stress is at least its axial stress T/A (from the case) and its maximum at least its
/// static figure; the per-span dropper forces' largest and smallest, over the spans and both
/// kinds of dropper, are the line's; a line without stitch wires has no such keys.
#[test]
fn a_stitched_run_reports_its_stitch_wires_per_span() {
    use pantocat::report;
    let case = common::builtin_with("system25", |c| {
        c.run.end_m = Some(360.0);
        c.run.analysis_window_m = Some([180.0, 300.0]);
    });
    let (model, result) = common::run_case(&case);
    let summary = report::analyse(&model, &result).summary;
    let c = &summary.catenary;
    let st = case.stitch_wire.as_ref().expect("stitch wire");
    let axial_mpa = st.tension_n / st.cross_section_m2 * 1e-6;
    let spans = case.line.spans;
    assert_eq!(c.stress_max_mpa.stitch_wire.len(), spans);
    for s in 0..spans {
        // every span of system25 has a stitch wire at one of its supports at least
        let max = c.stress_max_mpa.stitch_wire[s].expect("a stitch wire in every span");
        let stat = c.stress_static_mpa.stitch_wire[s].expect("static");
        let min = c.stress_min_mpa.stitch_wire[s].expect("min");
        let range = c.stress_range_mpa.stitch_wire[s].expect("range");
        assert!(
            stat > axial_mpa && max >= stat,
            "span {}: {stat} {max} (T/A {axial_mpa})",
            s + 1
        );
        assert!(
            (max + min - 2.0 * axial_mpa).abs() < 1e-9 * max,
            "span {}: fibres",
            s + 1
        );
        assert!(
            range > 0.0 && range <= 2.0 * (max - axial_mpa) + 1e-9,
            "span {}",
            s + 1
        );
        let at = c.stress_max_at_m.stitch_wire[s].expect("where");
        let (a, b) = (60.0 * s as f64, 60.0 * (s + 1) as f64);
        assert!(at >= a && at <= b, "span {}: at {at} m", s + 1);
    }
    let fold = |v: &[Option<f64>], pick: fn(f64, f64) -> f64| {
        v.iter().flatten().copied().reduce(pick).expect("values")
    };
    let (mx, mn) = (
        &c.dropper_force_max_per_span_n,
        &c.dropper_force_min_per_span_n,
    );
    assert_eq!(mx.stitch_wire.len(), spans);
    let hi = fold(&mx.messenger, f64::max).max(fold(&mx.stitch_wire, f64::max));
    let lo = fold(&mn.messenger, f64::min).min(fold(&mn.stitch_wire, f64::min));
    assert_eq!(hi, c.dropper_force_max_n);
    assert_eq!(lo, c.dropper_force_min_n);
    let json = serde_json::to_value(&summary).expect("json");
    assert!(json["catenary"]["stress_max_mpa"]["stitch_wire"].is_array());
    // the simple catenary: no stitch wire keys
    let plain = common::builtin_with("en50318", |c| {
        c.run.end_m = Some(200.0);
        c.run.analysis_window_m = Some([60.0, 180.0]);
    });
    let (model, result) = common::run_case(&plain);
    let json = serde_json::to_value(report::analyse(&model, &result).summary).expect("json");
    assert!(
        json["catenary"]["stress_max_mpa"]
            .get("stitch_wire")
            .is_none()
    );
    assert!(
        json["catenary"]["dropper_force_max_per_span_n"]
            .get("stitch_wire")
            .is_none()
    );
}
