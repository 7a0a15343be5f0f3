//! Wire stresses (docs/stresses.md): the static maximum at the point loads against the closed
//! form of a point load on a tensioned beam, mesh convergence, and the sections tracked every
//! step against a brute force that evaluates every node of both wires every step.

use crate::common;

use pantocat::case::{Case, GRAVITY, Wire};
use pantocat::catenary::element::{beam_stiffness, uniform_load};
use pantocat::catenary::{CW_W, Catenary, MW_W, WireRole};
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

/// The point load on a wire of a one-section line at every node of the static state (N,
/// upwards on the wire): `wire_point_loads` of the contact wire (`w = CW_W`) or the messenger.
fn nodal_point_loads(cat: &Catenary, w: usize) -> Vec<f64> {
    let index = cat
        .wires
        .iter()
        .position(|m| {
            m.role
                == if w == CW_W {
                    WireRole::ContactWire
                } else {
                    WireRole::Messenger
                }
        })
        .expect("the wire");
    assert_eq!(cat.wires[index].first_node, 0, "a wire over the whole line");
    wire_point_loads(cat, index)
}

/// Per span, the static maximum stress of a wire by the closed form at its point loads:
/// κ = −F/(2√(EI·T)) + ρg/T at a node with load F (a point load on a tensioned beam under its
/// weight), σ = T/A + σ_b·|κ|; the supports count in both spans they end. Returns (bending
/// part per span, the node of each).
fn closed_form_static(model: &Model, wire: &Wire, w: usize) -> Vec<(f64, usize)> {
    let cat = &model.catenary;
    let loads = nodal_point_loads(cat, w);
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
        for (name, wire, w, got) in [
            (
                "contact wire",
                &case.contact_wire,
                CW_W,
                &ex.contact_wire_stress_static_pa,
            ),
            (
                "messenger",
                &case.messenger_wire,
                MW_W,
                &ex.messenger_stress_static_pa,
            ),
        ] {
            let axial = wire.tension_n / wire.cross_section_m2;
            let cf = closed_form_static(&model, wire, w);
            let loads = nodal_point_loads(&model.catenary, w);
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

/// Per wire, per node of it, the point load the static state puts there (N, upwards on the
/// wire): (K_e·u_e − f_e) summed over the wire's two elements at the node, read on the wire's
/// own DOFs (a fixed DOF reads 0, a shared clamp DOF the value both wires share).
fn wire_point_loads(cat: &Catenary, index: usize) -> Vec<f64> {
    let mw = &cat.wires[index];
    let wire = &mw.wire;
    let h = cat.element_length_m;
    let k = beam_stiffness(wire.bending_stiffness_nm2, wire.tension_n, h);
    let f = uniform_load(-wire.linear_density_kg_per_m * GRAVITY, h);
    let value = |nd: usize, l: usize| mw.dof(nd, l).map_or(0.0, |d| cat.static_u[d]);
    let mut load = vec![0.0; mw.last_node + 1 - mw.first_node];
    for e in mw.first_node..mw.last_node {
        let ue = [(e, 0), (e, 1), (e + 1, 0), (e + 1, 1)].map(|(nd, l)| value(nd, l));
        for (row, node) in [(0, e), (2, e + 1)] {
            let internal: f64 = (0..4).map(|c| k[row][c] * ue[c]).sum();
            load[node - mw.first_node] += internal - f[row];
        }
    }
    load
}

/// Per span, the largest static bending stress of the wires of one kind (`role` matches) by
/// the closed form at every point load of each wire but its two ends (supports, the
/// overlap's arms, dropper clamps, a stitch wire's clamps on the messenger: every node
/// whose equilibrium needs more than 1 N from outside), as `closed_form_static`.
fn closed_form_static_of(cat: &Catenary, role: impl Fn(&WireRole) -> bool) -> Vec<f64> {
    let spans = cat.supports.len() - 1;
    let mut out = vec![f64::NEG_INFINITY; spans];
    for (index, mw) in cat.wires.iter().enumerate().filter(|(_, w)| role(&w.role)) {
        let wire = &mw.wire;
        let loads = wire_point_loads(cat, index);
        let sb = bending_per_curvature(wire);
        let ei_t = (wire.bending_stiffness_nm2 * wire.tension_n).sqrt();
        let sag = wire.linear_density_kg_per_m * GRAVITY / wire.tension_n;
        for j in mw.first_node + 1..mw.last_node {
            let f = loads[j - mw.first_node];
            let kappa = if f.abs() > 1.0 {
                -f / (2.0 * ei_t) + sag
            } else {
                sag
            };
            let sigma_b = sb * kappa.abs();
            for (o, pair) in out.iter_mut().zip(cat.supports.windows(2)) {
                if j >= pair[0].node && j <= pair[1].node {
                    *o = o.max(sigma_b);
                }
            }
        }
    }
    out
}

/// A kind of wire: its name, which mesh wires are of it, its per-span static figures.
type Family<'a> = (&'a str, &'a dyn Fn(&WireRole) -> bool, &'a Vec<f64>);

/// The static stress maximum per span of every wire of a stitched line (system25: contact
/// wire, messenger, stitch wires) and of a line of three tension sections (both wires of its
/// overlaps), against the closed form at each wire's point loads (the bending part). The
/// stitch wires' own figures exist only in the spans they reach; an overlap's span takes the
/// worse of its two wires.
///
/// The recovery is exact on an element given its end values, but the cubic elements' nodal
/// rotation at a kink is not, by an amount set by h/λ (λ = √(EI/T) the bending length): within
/// 1 % up to h = 3λ (every wire of en50318, the contact wires here), within 1.5 % up to 6λ, and
/// beyond that (system25's messenger, EI = 2 N·m², λ = 12 mm: 22λ at h = 0.25 m; its stitch
/// wire, λ = 23 mm) it must fall by a quarter or more at each halving of h, down to the 1.5 %
/// at 6λ.
#[test]
fn every_wire_static_stress_is_the_point_load_closed_form() {
    for (name, meshes) in [
        ("system25", &[0.25, 0.125, 0.0625][..]),
        ("three sections", &[0.25, 0.125][..]),
    ] {
        // per kind of wire, the worst error at each mesh
        let mut worst = [Vec::new(), Vec::new(), Vec::new()];
        for &h in meshes {
            let mut case = if name == "system25" {
                common::builtin("system25")
            } else {
                crate::overlap::three_sections()
            };
            case.line.element_length_m = h;
            let (model, ex) = static_extremes(&case);
            let cat = &model.catenary;
            let families: [Family; 3] = [
                (
                    "contact wire",
                    &|r| *r == WireRole::ContactWire,
                    &ex.contact_wire_stress_static_pa,
                ),
                (
                    "messenger",
                    &|r| *r == WireRole::Messenger,
                    &ex.messenger_stress_static_pa,
                ),
                (
                    "stitch wire",
                    &|r| matches!(r, WireRole::Stitch { .. }),
                    &ex.stitch_wire_stress_static_pa,
                ),
            ];
            for (f, (family, role, got)) in families.into_iter().enumerate() {
                let Some(mw) = cat.wires.iter().find(|w| role(&w.role)) else {
                    assert!(got.is_empty(), "{name}: no {family}, yet {got:?}");
                    continue;
                };
                let axial = mw.wire.tension_n / mw.wire.cross_section_m2;
                let lambda = (mw.wire.bending_stiffness_nm2 / mw.wire.tension_n).sqrt();
                let want = closed_form_static_of(cat, role);
                assert_eq!(got.len(), want.len(), "{name} {family}");
                let mut err_max = 0.0f64;
                for (s, (g, w)) in got.iter().zip(&want).enumerate() {
                    if !w.is_finite() {
                        assert!(!g.is_finite(), "{name} {family} span {}: {g}", s + 1);
                        continue;
                    }
                    let err = common::rel(g - axial, *w);
                    println!(
                        "{name}, h {h} m = {:.1} λ, {family}, span {}: static bending {:.3} MPa, closed form {:.3} MPa ({:+.3} %)",
                        h / lambda,
                        s + 1,
                        (g - axial) * 1e-6,
                        w * 1e-6,
                        100.0 * (g - axial - w) / w
                    );
                    err_max = err_max.max(err);
                }
                let bound = if h <= 3.0 * lambda {
                    0.01
                } else if h <= 6.0 * lambda {
                    0.015
                } else {
                    f64::INFINITY
                };
                assert!(
                    err_max < bound,
                    "{name}, h {h} = {:.1} λ, {family}: {:.3} % off",
                    h / lambda,
                    err_max * 100.0
                );
                worst[f].push((h / lambda, err_max));
            }
        }
        for (f, errs) in worst.iter().enumerate() {
            for pair in errs.windows(2) {
                let ((r0, e0), (_, e1)) = (pair[0], pair[1]);
                if r0 > 6.0 {
                    assert!(
                        e1 <= 0.75 * e0,
                        "{name}, wire kind {f}: {:.3} % at h = {r0:.1} λ, {:.3} % at half of it",
                        e0 * 100.0,
                        e1 * 100.0
                    );
                }
            }
            if let Some(&(r, _)) = errs.last() {
                assert!(
                    r <= 6.0,
                    "{name}, wire kind {f}: the finest mesh is {r:.1} λ"
                );
            }
        }
    }
}

/// The sections tracked every step (the load nodes of the whole line, the contact wire near
/// each head, the contact point, on every wire) find the per-span maxima, minima and ranges
/// that evaluating every node of every wire every step finds: a short en50318 run at 300
/// km/h, the stitched system25 at 250 km/h (stitch wires included), and a pantograph at 300
/// km/h through an overlap of three tension sections (both wires of the overlap).
#[test]
fn tracked_sections_match_every_node() {
    let en50318 = common::builtin_with("en50318", |c| {
        c.run.speed_kmh = 300.0;
        c.run.end_m = Some(300.0);
        c.run.analysis_window_m = Some([120.0, 240.0]);
    });
    let system25 = common::builtin_with("system25", |c| {
        c.run.end_m = Some(300.0);
        c.run.analysis_window_m = Some([120.0, 240.0]);
    });
    let mut overlap = crate::overlap::three_sections();
    overlap.run.speed_kmh = 300.0;
    overlap.run.start_m = Some(150.0);
    overlap.run.end_m = Some(480.0);
    for (name, case) in [
        ("en50318", en50318),
        ("system25", system25),
        ("three sections", overlap),
    ] {
        let model = Model::build(&case).expect("model");
        let tracked = simulation::run(&model, &mut simulation::NoObserver).extremes;
        let brute = simulation::run(&model, &mut EveryNode).extremes;
        for (what, t, b) in [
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
            (
                "stitch wire max",
                &tracked.stitch_wire_stress_max_pa,
                &brute.stitch_wire_stress_max_pa,
            ),
            (
                "stitch wire min",
                &tracked.stitch_wire_stress_min_pa,
                &brute.stitch_wire_stress_min_pa,
            ),
            (
                "stitch wire range",
                &tracked.stitch_wire_stress_range_pa,
                &brute.stitch_wire_stress_range_pa,
            ),
        ] {
            assert_eq!(t.len(), b.len(), "{name} {what}");
            for (s, (x, y)) in t.iter().zip(b).enumerate() {
                println!(
                    "{name}, {what}, span {}: tracked {:.4} MPa, every node {:.4} MPa",
                    s + 1,
                    x * 1e-6,
                    y * 1e-6
                );
                if x.is_finite() || y.is_finite() {
                    assert!(
                        (x - y).abs() <= 1e-3 * y.abs().max(1e6),
                        "{name}, {what}, span {}: tracked {x} vs every node {y}",
                        s + 1
                    );
                }
            }
        }
    }
}
