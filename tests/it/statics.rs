//! Statics of the built-in catenaries: reactions balance the weight (recomputed here from the
//! case data), the contact wire sits at its design heights, droppers are in tension, and the
//! static state satisfies the equilibrium of wire elements assembled independently here; the
//! same for a line of spans of two lengths given as a `[[line.span]]` list.

use crate::common;

use pantocat::case::{Case, GRAVITY, Span};
use pantocat::catenary::element::beam_stiffness;
use pantocat::catenary::{CW_T, CW_W, Catenary, MW_T, MW_W};
use pantocat::dynamics::simulation::Model;

const CASES: [&str; 3] = ["en50318", "zhou-zhang-2011", "benchmark-55m"];

/// Weight of the line from the case data alone, with the dropper lengths from the static
/// heights (messenger minus contact wire at the dropper's station).
fn weight_from_case(case: &Case, model: &Model) -> f64 {
    let geo = model.geometry();
    let d = &case.droppers;
    let n_droppers = case.line.spans * case.line.dropper_positions_m.len();
    assert_eq!(geo.dropper_node.len(), n_droppers);
    let dropper_wire: f64 = geo
        .dropper_node
        .iter()
        .map(|&n| d.linear_density_kg_per_m * (geo.messenger_z_m[n] - geo.contact_wire_z_m[n]))
        .sum();
    let wires = case.line_length_m()
        * (case.contact_wire.linear_density_kg_per_m + case.messenger_wire.linear_density_kg_per_m);
    let clamps = n_droppers as f64 * (d.messenger_clamp_mass_kg + d.contact_clamp_mass_kg);
    let interior_supports = (case.line.spans - 1) as f64;
    let supports =
        interior_supports * (case.supports.steady_arm_mass_kg + case.supports.messenger_mass_kg);
    GRAVITY * (wires + clamps + dropper_wire + supports)
}

#[test]
fn gravity_constant_is_standard() {
    assert!((GRAVITY - 9.80665).abs() < 0.01, "g = {GRAVITY}");
}

#[test]
fn reactions_balance_the_weight() {
    for name in CASES {
        let case = common::builtin(name);
        let model = Model::build(&case).unwrap_or_else(|e| panic!("{name}: {e}"));
        let cat = &model.catenary;
        let reaction = cat.total_reaction_n();
        let weight = weight_from_case(&case, &model);
        println!(
            "{name}: reactions {reaction:.6} N, weight (model) {:.6} N, weight (case data) {weight:.6} N; residuals {:.2e}, {:.2e}",
            cat.total_weight_n,
            common::rel(reaction, cat.total_weight_n),
            common::rel(reaction, weight)
        );
        assert!(common::rel(reaction, cat.total_weight_n) < 1e-9, "{name}");
        assert!(
            common::rel(cat.total_weight_n, weight) < 1e-9,
            "{name}: the model's weight {} N differs from the case data's {weight} N",
            cat.total_weight_n
        );
        assert!(common::rel(reaction, weight) < 1e-9, "{name}");
    }
}

#[test]
fn contact_wire_at_design_heights_and_droppers_in_tension() {
    for name in CASES {
        let case = common::builtin(name);
        let model = Model::build(&case).unwrap_or_else(|e| panic!("{name}: {e}"));
        let cat = &model.catenary;
        let geo = model.geometry();
        let (cw, mw) = cat.static_heights();
        let h0 = case.line.contact_wire_height_m;
        let per_span = case.line.dropper_positions_m.len();
        let mut worst: f64 = 0.0;
        for (i, &node) in geo.dropper_node.iter().enumerate() {
            let j = i % per_span;
            let sag = case.line.presag_m.get(j).copied().unwrap_or(0.0);
            // the dropper's station is where the case puts it
            let x =
                (i / per_span) as f64 * case.line.span_length_m + case.line.dropper_positions_m[j];
            assert!((cat.node_x_m[node] - x).abs() < 1e-9, "{name}: dropper {i}");
            worst = worst.max((cw[node] - (h0 - sag)).abs());
        }
        // at the supports: contact wire at the reference height, messenger one encumbrance above
        for s in &cat.supports {
            worst = worst.max((cw[s.node] - h0).abs());
            worst = worst.max((mw[s.node] - h0 - case.line.encumbrance_m).abs());
        }
        let fmin = cat
            .droppers
            .iter()
            .map(|d| d.static_force_n)
            .fold(f64::INFINITY, f64::min);
        println!(
            "{name}: worst height error {:.3e} mm, smallest dropper force {fmin:.2} N",
            worst * 1e3
        );
        assert!(worst < 1e-3, "{name}: height error {worst} m");
        assert!(fmin > 0.0, "{name}: a dropper in compression ({fmin} N)");
    }
}

/// K_wire·u = f at every DOF of both wires, with K_wire assembled here from the element
/// matrices and f the weights (consistent line load, written out here), the dropper tensions
/// and the support reactions; at the anchors the residual is the anchor reaction.
#[test]
fn static_state_satisfies_nodal_equilibrium() {
    for name in CASES {
        nodal_equilibrium(name, &common::builtin(name));
    }
    nodal_equilibrium("two span lengths", &two_span_lengths());
}

fn nodal_equilibrium(name: &str, case: &Case) {
    {
        let cat = Catenary::build(case).unwrap_or_else(|e| panic!("{name}: {e}"));
        let nn = cat.n_nodes();
        let h = cat.element_length_m;
        let u = |node: usize, local: usize| cat.value(&cat.static_u, node, local);
        // residual r = K_wire u − f_ext, per (node, local)
        let mut r = vec![[0.0f64; 4]; nn];
        for (w, t, wire) in [
            (CW_W, CW_T, &case.contact_wire),
            (MW_W, MW_T, &case.messenger_wire),
        ] {
            let ke = beam_stiffness(wire.bending_stiffness_nm2, wire.tension_n, h);
            let q = -wire.linear_density_kg_per_m * GRAVITY;
            let fe = [
                q * h / 2.0,
                q * h * h / 12.0,
                q * h / 2.0,
                -q * h * h / 12.0,
            ];
            for e in 0..nn - 1 {
                let locs = [(e, w), (e, t), (e + 1, w), (e + 1, t)];
                let ue: Vec<f64> = locs.iter().map(|&(n, l)| u(n, l)).collect();
                for a in 0..4 {
                    let internal: f64 = (0..4).map(|b| ke[a][b] * ue[b]).sum();
                    r[locs[a].0][locs[a].1] += internal - fe[a];
                }
            }
        }
        let mut scale: f64 = 0.0;
        for d in &cat.droppers {
            let half = 0.5 * case.droppers.linear_density_kg_per_m * d.length_m;
            let wc = GRAVITY * (case.droppers.contact_clamp_mass_kg + half);
            let wm = GRAVITY * (case.droppers.messenger_clamp_mass_kg + half);
            // the dropper pulls the contact wire up and the messenger down
            r[d.node][CW_W] -= d.static_force_n - wc;
            r[d.node][MW_W] -= -d.static_force_n - wm;
            scale = scale.max(d.static_force_n);
            let len = cat.encumbrance_m + u(d.node, MW_W) - u(d.node, CW_W);
            assert!((len - d.length_m).abs() < 1e-9, "{name}: dropper length");
        }
        let last = cat.supports.len() - 1;
        for (i, s) in cat.supports.iter().enumerate() {
            if i == 0 || i == last {
                // anchors: the residual of the fixed w is the anchor's reaction
                assert!(s.cw_dof.is_none());
                for (local, reaction) in
                    [(CW_W, s.contact_reaction_n), (MW_W, s.messenger_reaction_n)]
                {
                    let err = (r[s.node][local] - reaction).abs();
                    assert!(err < 1e-6, "{name}: anchor at {} m: {err} N", s.x_m);
                    r[s.node][local] = 0.0;
                }
            } else {
                r[s.node][CW_W] -=
                    s.contact_reaction_n - GRAVITY * case.supports.steady_arm_mass_kg;
                r[s.node][MW_W] -=
                    s.messenger_reaction_n - GRAVITY * case.supports.messenger_mass_kg;
                scale = scale.max(s.messenger_reaction_n.abs());
            }
        }
        let worst = r.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        println!("{name}: largest nodal force residual {worst:.3e} N (forces up to {scale:.1} N)");
        assert!(worst < 1e-6, "{name}: residual {worst} N");
    }
}

/// A design sag that only a pushing dropper could hold: 0.3 m at midspan between two droppers
/// 6.5 m away at zero sag needs ≈ 2·T·0.3/6.5 ≈ 1.8 kN downwards, far more than the weight.
#[test]
fn impossible_presag_is_an_error() {
    let case = common::builtin_with("en50318", |c| {
        c.line.presag_m = vec![0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0];
    });
    match Catenary::build(&case) {
        Ok(cat) => panic!(
            "built with a dropper force of {:.1} N",
            cat.droppers
                .iter()
                .map(|d| d.static_force_n)
                .fold(f64::INFINITY, f64::min)
        ),
        Err(e) => {
            println!("expected error: {e}");
            assert!(e.to_string().contains("compression"), "{e}");
        }
    }
}

/// benchmark-55m with its spans alternately 55 m (its own droppers and presag) and 45 m
/// (seven droppers 6 m apart, a parabolic presag of 37 mm at mid-span), given as a list.
fn two_span_lengths() -> Case {
    let mut c = common::builtin("benchmark-55m");
    let long = Span {
        length_m: 55.0,
        dropper_positions_m: c.line.dropper_positions_m.clone(),
        presag_m: c.line.presag_m.clone(),
    };
    let positions: Vec<f64> = (0..7).map(|i| 4.5 + 6.0 * i as f64).collect();
    let presag = positions
        .iter()
        .map(|&x| {
            let xi = (x - 4.5) / 36.0;
            4.0 * 0.037 * xi * (1.0 - xi)
        })
        .collect();
    let short = Span {
        length_m: 45.0,
        dropper_positions_m: positions,
        presag_m: presag,
    };
    c.line.spans = 0;
    c.line.span_length_m = 0.0;
    c.line.dropper_positions_m.clear();
    c.line.presag_m.clear();
    c.line.span_list = (0..6)
        .map(|i| {
            if i % 2 == 0 {
                long.clone()
            } else {
                short.clone()
            }
        })
        .collect();
    c.run.end_m = None;
    c.run.analysis_window_m = None;
    c.validate()
        .unwrap_or_else(|e| panic!("two span lengths: {e}"));
    c
}

/// Spans of 55 and 45 m: supports where the span lengths put them, the contact wire at its
/// designed height under every dropper (each span's own presag) and at the support height at
/// every support, droppers in tension, and the reactions equal to the weight counted here
/// from the case data (wires over the summed span lengths, droppers from the static heights,
/// clamps, supports).
#[test]
fn spans_of_two_lengths_pass_the_statics_checks() {
    let case = two_span_lengths();
    let model = Model::build(&case).unwrap();
    let cat = &model.catenary;
    let (cw, mw) = cat.static_heights();
    let h0 = case.line.contact_wire_height_m;
    let mut start = 0.0;
    let mut i = 0;
    let mut worst: f64 = 0.0;
    for (s, span) in case.line.span_list.iter().enumerate() {
        assert!((cat.supports[s].x_m - start).abs() < 1e-9, "support {s}");
        for (j, &p) in span.dropper_positions_m.iter().enumerate() {
            let d = &cat.droppers[i];
            assert!(
                (d.x_m - (start + p)).abs() < 1e-9,
                "dropper {i} at {} m",
                d.x_m
            );
            worst = worst.max((cw[d.node] - (h0 - span.presag_m[j])).abs());
            assert!(d.static_force_n > 0.0, "dropper {i} pushes");
            i += 1;
        }
        start += span.length_m;
    }
    assert_eq!(i, cat.droppers.len());
    assert_eq!(cat.supports.len(), 7);
    assert!((cat.supports[6].x_m - 300.0).abs() < 1e-9);
    for s in &cat.supports {
        worst = worst.max((cw[s.node] - h0).abs());
        worst = worst.max((mw[s.node] - h0 - case.line.encumbrance_m).abs());
    }
    // the weight from the case data, independently of the model's own sum
    let d = &case.droppers;
    let geo = model.geometry();
    let dropper_wire: f64 = geo
        .dropper_node
        .iter()
        .map(|&n| d.linear_density_kg_per_m * (geo.messenger_z_m[n] - geo.contact_wire_z_m[n]))
        .sum();
    let wires = (3.0 * 55.0 + 3.0 * 45.0)
        * (case.contact_wire.linear_density_kg_per_m + case.messenger_wire.linear_density_kg_per_m);
    let clamps = (3 * 9 + 3 * 7) as f64 * (d.messenger_clamp_mass_kg + d.contact_clamp_mass_kg);
    let supports = 5.0 * (case.supports.steady_arm_mass_kg + case.supports.messenger_mass_kg);
    let weight = GRAVITY * (wires + clamps + dropper_wire + supports);
    let reaction = cat.total_reaction_n();
    println!(
        "two span lengths: worst height error {worst:.2e} m, reactions {reaction:.6} N, weight {weight:.6} N ({:.1e})",
        common::rel(reaction, weight)
    );
    assert!(worst < 1e-9, "height error {worst} m");
    assert!(
        common::rel(reaction, weight) < 1e-9,
        "{reaction} N vs {weight} N"
    );
    // the default run ends at the last support before the far anchor, the window is the
    // central two spans (supports 2 and 4)
    assert_eq!(case.run_range_m()[1], 255.0);
    assert_eq!(case.analysis_window_m(), [100.0, 200.0]);
}
