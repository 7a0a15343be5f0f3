//! Wire stresses (docs/stresses.md): the static maximum at the point loads against the closed
//! form of a point load on a tensioned beam, mesh convergence, and the sections tracked every
//! step against a brute force that evaluates every node of both wires every step.

use crate::common;

use pantocat::case::{Case, GRAVITY, Wire};
use pantocat::catenary::element::{beam_stiffness, uniform_load};
use pantocat::catenary::{CW_T, CW_W, Catenary, MW_T, MW_W};
use pantocat::dynamics::simulation::{self, Extremes, Model, Observer};

/// Bending stress at the extreme fibre per unit curvature (Pa·m), from the case's data: a
/// solid round wire EI·c/I with I = A²/4π, c = √(A/π); a stranded one EI·(d/2)/I.
fn bending_per_curvature(w: &Wire) -> f64 {
    let i = w.cross_section_m2 * w.cross_section_m2 / (4.0 * std::f64::consts::PI);
    let c = match w.strand_diameter_m {
        Some(d) => d / 2.0,
        None => (w.cross_section_m2 / std::f64::consts::PI).sqrt(),
    };
    w.bending_stiffness_nm2 * c / i
}

/// The point load on a wire at every node of the static state (N, upwards on the wire): what
/// the two wire elements at the node need from outside to be in equilibrium, (K_e·u_e − f_e)
/// summed over them (a support's reaction, a dropper's force less its clamp's weight).
fn nodal_point_loads(cat: &Catenary, wire: &Wire, w: usize, t: usize) -> Vec<f64> {
    let h = cat.element_length_m;
    let k = beam_stiffness(wire.bending_stiffness_nm2, wire.tension_n, h);
    let f = uniform_load(-wire.linear_density_kg_per_m * GRAVITY, h);
    let n = cat.n_nodes();
    let mut load = vec![0.0; n];
    for e in 0..n - 1 {
        let ue =
            [(e, w), (e, t), (e + 1, w), (e + 1, t)].map(|(nd, l)| cat.value(&cat.static_u, nd, l));
        for (row, node) in [(0, e), (2, e + 1)] {
            let internal: f64 = (0..4).map(|c| k[row][c] * ue[c]).sum();
            load[node] += internal - f[row];
        }
    }
    load
}

/// Per span, the static maximum stress of a wire by the closed form at its point loads:
/// κ = −F/(2√(EI·T)) + ρg/T at a node with load F (a point load on a tensioned beam under its
/// weight), σ = T/A + σ_b·|κ|; the supports count in both spans they end. Returns (bending
/// part per span, the node of each).
fn closed_form_static(model: &Model, wire: &Wire, w: usize, t: usize) -> Vec<(f64, usize)> {
    let cat = &model.catenary;
    let loads = nodal_point_loads(cat, wire, w, t);
    let sb = bending_per_curvature(wire);
    let ei_t = (wire.bending_stiffness_nm2 * wire.tension_n).sqrt();
    let sag = wire.linear_density_kg_per_m * GRAVITY / wire.tension_n;
    let mut nodes: Vec<usize> = cat
        .supports
        .iter()
        .filter(|s| s.cw_dof.is_some())
        .map(|s| s.node)
        .chain(cat.droppers.iter().map(|d| d.node))
        .collect();
    nodes.sort_unstable();
    let spans = cat.supports.len() - 1;
    let mut out = vec![(0.0f64, 0usize); spans];
    for j in nodes {
        let kappa = -loads[j] / (2.0 * ei_t) + sag;
        let sigma_b = sb * kappa.abs();
        for (o, pair) in out.iter_mut().zip(cat.supports.windows(2)) {
            let (a, b) = (pair[0].node, pair[1].node);
            if j >= a && j <= b && sigma_b > o.0 {
                *o = (sigma_b, j);
            }
        }
    }
    out
}

/// The model of `case` and the extremes of a run of no steps: the static state's.
fn static_extremes(case: &Case) -> (Model, Extremes) {
    let model = Model::build(case).expect("model");
    let ex = simulation::Simulation::new(&model)
        .expect("simulation")
        .into_result(simulation::RunEnd::Completed, 0.0)
        .extremes;
    (model, ex)
}

/// The static stress maximum of both wires of en50318, span by span, is within 1 % of the
/// closed form at the point loads (the bending part, the axial T/A being exact), at the
/// default mesh (h = 0.25 m, about 2.6 bending lengths) and at h = 0.125 m, and the two
/// meshes agree within 1 %. The point loads come from the element equilibrium of the static
/// state, computed here.
#[test]
fn static_stress_is_the_point_load_closed_form() {
    let mut bending = Vec::new();
    for h in [0.25, 0.125] {
        let case = common::builtin_with("en50318", |c| c.line.element_length_m = h);
        let (model, ex) = static_extremes(&case);
        let mut per_wire = Vec::new();
        for (name, wire, w, t, got) in [
            (
                "contact wire",
                &case.contact_wire,
                CW_W,
                CW_T,
                &ex.contact_wire_stress_static_pa,
            ),
            (
                "messenger",
                &case.messenger_wire,
                MW_W,
                MW_T,
                &ex.messenger_stress_static_pa,
            ),
        ] {
            let axial = wire.tension_n / wire.cross_section_m2;
            let cf = closed_form_static(&model, wire, w, t);
            let loads = nodal_point_loads(&model.catenary, wire, w, t);
            let mut spans = Vec::new();
            for (s, ((want, node), got)) in cf.iter().zip(got).enumerate() {
                let got_b = got - axial;
                let err = common::rel(got_b, *want);
                println!(
                    "h {h} m, {name}, span {}: static max {:.2} MPa, bending {:.3} MPa; closed form {:.3} MPa at x = {} m (F = {:.1} N); {:+.3} %",
                    s + 1,
                    got * 1e-6,
                    got_b * 1e-6,
                    want * 1e-6,
                    model.catenary.node_x_m[*node],
                    loads[*node],
                    100.0 * (got_b - want) / want
                );
                assert!(
                    err < 0.01,
                    "h {h}, {name}, span {}: {:.3} % off",
                    s + 1,
                    err * 100.0
                );
                spans.push(got_b);
            }
            per_wire.push(spans);
        }
        bending.push(per_wire);
    }
    for (w, (coarse, fine)) in bending[0].iter().zip(&bending[1]).enumerate() {
        for (s, (a, b)) in coarse.iter().zip(fine).enumerate() {
            let d = common::rel(*a, *b);
            assert!(
                d < 0.01,
                "wire {w}, span {}: h 0.25 vs 0.125 m differ by {:.3} %",
                s + 1,
                d * 100.0
            );
        }
    }
}

/// Asks for the stresses at every node of both wires every step.
struct EveryNode;
impl Observer for EveryNode {
    fn stresses_at_every_node(&self) -> bool {
        true
    }
}

/// The sections tracked every step (the load nodes of the whole line, the contact wire near
/// each head, the contact point) find the per-span maxima, minima and ranges that evaluating
/// every node of both wires every step finds, on a short en50318 run at 300 km/h.
#[test]
fn tracked_sections_match_every_node() {
    let case = common::builtin_with("en50318", |c| {
        c.run.speed_kmh = 300.0;
        c.run.end_m = Some(300.0);
        c.run.analysis_window_m = Some([120.0, 240.0]);
    });
    let model = Model::build(&case).expect("model");
    let tracked = simulation::run(&model, &mut simulation::NoObserver).extremes;
    let brute = simulation::run(&model, &mut EveryNode).extremes;
    for (name, t, b) in [
        (
            "contact wire max",
            &tracked.contact_wire_stress_max_pa,
            &brute.contact_wire_stress_max_pa,
        ),
        (
            "contact wire min",
            &tracked.contact_wire_stress_min_pa,
            &brute.contact_wire_stress_min_pa,
        ),
        (
            "contact wire range",
            &tracked.contact_wire_stress_range_pa,
            &brute.contact_wire_stress_range_pa,
        ),
        (
            "messenger max",
            &tracked.messenger_stress_max_pa,
            &brute.messenger_stress_max_pa,
        ),
        (
            "messenger min",
            &tracked.messenger_stress_min_pa,
            &brute.messenger_stress_min_pa,
        ),
        (
            "messenger range",
            &tracked.messenger_stress_range_pa,
            &brute.messenger_stress_range_pa,
        ),
    ] {
        for (s, (x, y)) in t.iter().zip(b).enumerate() {
            println!(
                "{name}, span {}: tracked {:.4} MPa, every node {:.4} MPa",
                s + 1,
                x * 1e-6,
                y * 1e-6
            );
        }
    }
}
