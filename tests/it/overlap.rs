//! Lines of several tension sections joined by overlaps: the statics against calculations
//! made here from the case data (the weight of every section's wires, droppers, clamps and
//! supports against the reactions; every wire at its designed height at its supports, its
//! anchors and its droppers), the DOF band of four wires at a station, and a pantograph
//! passing an overlap slowly: the head's force is the sum of the two wires' shares, equal to
//! the static force (a quasi-static pantograph is in equilibrium), split about evenly where
//! the two wires are alike, and only the wire in running carries it outside the overlap.

use crate::common;

use pantocat::case::{Case, GRAVITY, Overlap, TensionSection};
use pantocat::catenary::{Catenary, WireRole, contact_wire_of};
use pantocat::dynamics::simulation::{self, Model, Observer};
use pantocat::frames::StepFrame;

const OUT: [f64; 4] = [0.0, 0.0, 0.0, 0.5];
const INC: [f64; 4] = [0.5, 0.0, 0.0, 0.0];

/// The EN 50318 wires in three sections of 6 spans of 60 m, 3-span overlaps (12 spans),
/// with a presag in every span so that the designed heights are not flat.
pub(crate) fn three_sections() -> Case {
    common::builtin_with("en50318", |c| {
        c.line.spans = 12;
        c.line.presag_m = vec![0.0, 0.01, 0.02, 0.03, 0.035, 0.03, 0.02, 0.01, 0.0];
        c.line.tension_sections = vec![TensionSection { spans: 7 }; 3];
        let o = Overlap {
            spans: 3,
            outgoing_raise_m: OUT.to_vec(),
            incoming_raise_m: INC.to_vec(),
        };
        c.line.overlaps = vec![o.clone(), o];
        c.line.spans = c.sections_span_count();
        c.run.analysis_window_m = None;
    })
}

fn wire_u(cat: &Catenary, w: usize, node: usize) -> f64 {
    cat.wires[w].dof(node, 0).map_or(0.0, |d| cat.static_u[d])
}

#[test]
fn an_overlap_line_balances_its_weight_and_keeps_every_wire_at_its_design_heights() {
    let case = three_sections();
    assert_eq!(case.span_count(), 15);
    let cat = Catenary::build(&case).unwrap();
    let sections = case.sections();
    assert_eq!(cat.sections(), 3);
    let x = case.support_positions_m();
    let h = case.line.element_length_m;
    let node = |xm: f64| (xm / h).round() as usize;
    // the weight from the case data
    let rho =
        case.contact_wire.linear_density_kg_per_m + case.messenger_wire.linear_density_kg_per_m;
    let section_length: f64 = sections
        .iter()
        .map(|s| x[s.last_support] - x[s.first_support])
        .sum();
    let d = &case.droppers;
    let per_span = case.line.dropper_positions_m.len();
    // every span has one set of droppers per section over it: an overlap span two
    let dropper_sets: usize = sections
        .iter()
        .map(|s| s.last_support - s.first_support)
        .sum();
    assert_eq!(cat.droppers.len(), per_span * dropper_sets);
    let dropper_wire: f64 = cat
        .droppers
        .iter()
        .map(|dr| {
            let cw = contact_wire_of(cat.wires[dr.hangs_from].section);
            let len = case.line.encumbrance_m + wire_u(&cat, dr.hangs_from, dr.node)
                - wire_u(&cat, cw, dr.node);
            d.linear_density_kg_per_m * len
        })
        .sum();
    let clamps = cat.droppers.len() as f64 * (d.messenger_clamp_mass_kg + d.contact_clamp_mass_kg);
    // a steady arm and a cantilever at every support a section holds but its anchors
    let arms: usize = sections
        .iter()
        .map(|s| s.last_support - s.first_support - 1)
        .sum();
    let sup = &case.supports;
    let weight = GRAVITY
        * (section_length * rho
            + dropper_wire
            + clamps
            + arms as f64 * (sup.steady_arm_mass_kg + sup.messenger_mass_kg));
    let reactions = cat.total_reaction_n();
    assert!(
        ((reactions - weight) / weight).abs() < 1e-9,
        "reactions {reactions} N against the weight {weight} N"
    );
    assert_eq!(cat.supports.len() + cat.overlap_arms.len(), arms + 2 * 3);

    // designed heights: supports and anchors at working height + raise, both wires
    let z0 = case.line.contact_wire_height_m;
    let mut worst = 0.0f64;
    for (k, s) in sections.iter().enumerate() {
        let (c, m) = (contact_wire_of(k), contact_wire_of(k) + 1);
        for (j, &xj) in x
            .iter()
            .enumerate()
            .take(s.last_support + 1)
            .skip(s.first_support)
        {
            let raise = s.raise_at(j);
            let n = node(xj);
            worst = worst.max((cat.wire_height(c, n) - (z0 + raise)).abs());
            let mw = z0 + case.line.encumbrance_m + raise;
            worst = worst.max((cat.wire_height(m, n) - mw).abs());
        }
    }
    // droppers: the raise between the span's supports, less the presag where the wire is
    // at working height at both
    for dr in &cat.droppers {
        let k = cat.wires[dr.hangs_from].section;
        let s = &sections[k];
        let span = x.partition_point(|&v| v <= dr.x_m) - 1;
        let t = (dr.x_m - x[span]) / (x[span + 1] - x[span]);
        let (ra, rb) = (s.raise_at(span), s.raise_at(span + 1));
        let j = case
            .line
            .dropper_positions_m
            .iter()
            .position(|&p| (x[span] + p - dr.x_m).abs() < 1e-9)
            .unwrap();
        let presag = if ra == 0.0 && rb == 0.0 {
            case.line.presag_m[j]
        } else {
            0.0
        };
        let want = z0 + ra + (rb - ra) * t - presag;
        worst = worst.max((cat.wire_height(contact_wire_of(k), dr.node) - want).abs());
    }
    assert!(worst < 1e-6, "design heights missed by {worst:e} m");
    // the anchored ends are fixed at their raised heights
    for (k, w) in cat.wires.iter().enumerate() {
        if w.role == WireRole::ContactWire {
            let s = &sections[w.section];
            for (n, j) in [
                (w.first_node, s.first_support),
                (w.last_node, s.last_support),
            ] {
                assert_eq!(w.dof(n, 0), None, "wire {k} anchored at node {n}");
                assert!((cat.wire_height(k, n) - (z0 + s.raise_at(j))).abs() < 1e-12);
            }
        }
    }
}

/// Four wires at a station of an overlap (two contact wires, two messengers): the stiffness
/// couples DOFs 2·4 + 1 = 9 apart; a simple catenary stays at 5.
#[test]
fn an_overlap_widens_the_band_to_nine() {
    let cat = Catenary::build(&three_sections()).unwrap();
    assert_eq!(cat.half_bandwidth(), 9);
    let simple = Catenary::build(&common::builtin("en50318")).unwrap();
    assert_eq!(simple.half_bandwidth(), 5);
}

/// One frame: position, contact force and the two wires' shares (section, N).
type ShareRow = (f64, f64, [(u16, f64); 2]);

/// The frames of a run.
#[derive(Default)]
struct Shares {
    rows: Vec<ShareRow>,
}

impl Observer for Shares {
    fn step(&mut self, frame: &StepFrame) {
        let p = &frame.pantographs[0];
        let s = p.wire_shares;
        self.rows.push((
            p.x_m,
            p.contact_force_n,
            [(s[0].section, s[0].force_n), (s[1].section, s[1].force_n)],
        ));
    }
}

/// A pantograph at 20 km/h through the first overlap (supports 4 to 7, 240–420 m; both
/// wires at working height over its middle span, 300–360 m).
#[test]
fn a_slow_pantograph_shares_its_force_between_the_two_wires_of_an_overlap() {
    let mut case = three_sections();
    case.run.speed_kmh = 20.0;
    case.run.start_m = Some(200.0);
    case.run.end_m = Some(400.0);
    case.integration.dt_s = 0.002;
    case.run.analysis_window_m = Some([250.0, 390.0]);
    case.validate().unwrap();
    assert_eq!(case.overlap_ranges_m()[0], [240.0, 420.0]);
    let model = Model::build(&case).unwrap();
    let mut obs = Shares::default();
    let result = simulation::run(&model, &mut obs);
    assert!(result.end.is_completed(), "{:?}", result.end);
    assert!(
        result.events.is_empty(),
        "no loss at 20 km/h: {:?}",
        result.events
    );
    let f0 = case.pantographs[0].static_force_n;
    let mut sum_error = 0.0f64;
    let mut both = Vec::new();
    for &(x, f, [(s0, f0_share), (s1, f1_share)]) in &obs.rows {
        let second = if s1 == u16::MAX { 0.0 } else { f1_share };
        sum_error = sum_error.max((f - (f0_share + second)).abs());
        if x < 240.0 {
            // one wire under the head: section 0's, carrying all
            assert_eq!((s0, s1), (0, u16::MAX), "x = {x}");
        }
        if (310.0..=350.0).contains(&x) {
            both.push(f);
        }
    }
    assert!(
        sum_error < 1e-9,
        "shares sum to the force within {sum_error:e} N"
    );
    let mean = both.iter().sum::<f64>() / both.len() as f64;
    assert!(
        (mean - f0).abs() < 0.02 * f0,
        "quasi-static mean force {mean} N against the static force {f0} N"
    );
    // about the middle of the middle span (330 m) the two wires are alike by symmetry
    let at_mid: Vec<(f64, f64)> = obs
        .rows
        .iter()
        .filter(|(x, ..)| (*x - 330.0).abs() < 2.0)
        .map(|&(_, _, [(_, a), (_, b)])| (a, b))
        .collect();
    let (a, b) = at_mid
        .iter()
        .fold((0.0, 0.0), |(sa, sb), &(a, b)| (sa + a, sb + b));
    assert!(
        a > 0.0 && b > 0.0,
        "both wires carry force at mid-overlap: {a} / {b}"
    );
    assert!(
        ((a - b) / (a + b)).abs() < 0.1,
        "shares at mid-overlap {a} / {b}: alike wires share about evenly"
    );
}

/// A lock-step batch through an overlap (two contact points per head, both heads' columns
/// shared by the lanes): each lane gives its own separate run's force, to round-off.
#[test]
fn lanes_through_an_overlap_equal_separate_runs() {
    let mut base = three_sections();
    base.run.speed_kmh = 300.0;
    base.run.start_m = Some(200.0);
    base.run.end_m = Some(440.0);
    base.run.analysis_window_m = Some([240.0, 420.0]);
    base.validate().unwrap();
    let mut other = base.clone();
    other.pantographs[0].static_force_n = 160.0;
    other.pantographs[0].stages[0].damping_ns_per_m += 20.0;
    let model = Model::build(&base).unwrap();
    let lanes = vec![
        Model::pantographs_of(&base).unwrap(),
        Model::pantographs_of(&other).unwrap(),
    ];
    let results =
        pantocat::dynamics::batch::run_lockstep(&model, &lanes, &|| false).expect("batch");
    for (c, lane) in [&base, &other].into_iter().zip(&results) {
        let m = Model::build(c).unwrap();
        let alone = simulation::run(&m, &mut simulation::NoObserver);
        assert!(alone.end.is_completed());
        let (a, b) = (
            &alone.pantographs[0].contact_force_n,
            &lane.pantographs[0].contact_force_n,
        );
        assert_eq!(a.len(), b.len());
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 1e-9 * scale, "lane against its run: {worst:e} N");
        // the lane carried force (it did not lose contact from the start)
        assert!(a.iter().any(|&f| f > 0.0));
    }
}

/// Every step's snapshot: the largest displacement at each support node of the contact wire
/// in running there and of the other section's (at an overlap's supports).
struct SupportUplift {
    geometry: pantocat::dynamics::output::LineGeometry,
    /// Per support: its node and the section whose contact wire its first steady arm holds.
    supports: Vec<(usize, usize)>,
    running_max_m: Vec<f64>,
    other_max_m: Vec<f64>,
    /// Per node, the largest and smallest displacement of any contact wire there.
    envelope_m: Vec<[f64; 2]>,
}

impl Observer for SupportUplift {
    fn snapshot_every(&self) -> Option<u64> {
        Some(1)
    }
    fn uplift_envelope(&self) -> bool {
        true
    }
    fn snapshot(&mut self, s: &pantocat::dynamics::output::Snapshot) {
        for (w, values) in self.geometry.section_wires.iter().zip(&s.section_wires_m) {
            if !w.contact_wire {
                continue;
            }
            let first = w.shape.first_node;
            for (i, &v) in values.iter().enumerate() {
                let e = &mut self.envelope_m[first + i];
                *e = [e[0].max(v), e[1].min(v)];
            }
            for (k, &(node, section)) in self.supports.iter().enumerate() {
                if let Some(&v) = node.checked_sub(first).and_then(|i| values.get(i)) {
                    let m = if w.section == section {
                        &mut self.running_max_m[k]
                    } else {
                        &mut self.other_max_m[k]
                    };
                    *m = m.max(v);
                }
            }
        }
    }
}

/// At the supports of an overlap the support uplift is the larger of its two steady arms'
/// (the wire of either section the head lifts there): equal, support by support, to the
/// larger of the two contact wires' largest displacement at the support's node in every
/// step's snapshot, on en50318-overlaps at 300 km/h through its first overlap (1020–1200 m),
/// where at the two supports with both wires at working height the second arm's wire is lifted
/// too, and at one of them more than the first's; and the uplift envelope is, node by node,
/// the larger and the smaller of the wires there.
#[test]
fn an_overlap_support_lifts_with_either_steady_arm() {
    let mut case = common::builtin("en50318-overlaps");
    case.run.speed_kmh = 300.0;
    case.run.end_m = Some(1260.0);
    case.run.analysis_window_m = Some([1020.0, 1200.0]);
    let model = Model::build(&case).unwrap();
    let cat = &model.catenary;
    let section_of = |w: usize| cat.wires[w].section;
    let supports: Vec<(usize, usize)> = cat
        .supports
        .iter()
        .map(|s| (s.node, section_of(s.contact_wire)))
        .collect();
    let n = supports.len();
    let mut obs = SupportUplift {
        geometry: model.geometry(),
        supports,
        running_max_m: vec![0.0; n],
        other_max_m: vec![0.0; n],
        envelope_m: vec![[0.0; 2]; cat.n_nodes()],
    };
    let result = simulation::run(&model, &mut obs);
    assert!(result.end.is_completed(), "{:?}", result.end);
    let got = &result.extremes.support_uplift_max_m;
    let (mut two_arms, mut second_higher) = (0, 0);
    for (s, sup) in cat.supports.iter().enumerate() {
        if sup.cw_dof.is_none() {
            continue;
        }
        let second = cat
            .overlap_arms
            .iter()
            .any(|a| a.index == s && a.cw_dof.is_some());
        let want = if second {
            obs.running_max_m[s].max(obs.other_max_m[s])
        } else {
            obs.running_max_m[s]
        };
        assert_eq!(got[s], want, "support {s} at {} m", sup.x_m);
        if second && (1020.0..=1200.0).contains(&sup.x_m) {
            two_arms += 1;
            second_higher += usize::from(obs.other_max_m[s] > obs.running_max_m[s]);
            println!(
                "support {s} ({} m): uplift {:.3} mm; first arm {:.3} mm, second {:.3} mm",
                sup.x_m,
                1e3 * got[s],
                1e3 * obs.running_max_m[s],
                1e3 * obs.other_max_m[s]
            );
            assert!(
                obs.other_max_m[s] > 0.2 * obs.running_max_m[s],
                "support {s}: the second arm's wire is lifted too"
            );
        }
    }
    assert_eq!(
        two_arms, 2,
        "the overlap's two supports with both wires at working height"
    );
    assert!(
        second_higher > 0,
        "no support where the second arm's wire is lifted more"
    );
    // the uplift envelope: at every node, the larger and smaller of the wires there
    let ex = &result.extremes;
    for (i, e) in obs.envelope_m.iter().enumerate() {
        assert_eq!(
            [
                ex.contact_wire_uplift_max_m[i],
                ex.contact_wire_uplift_min_m[i]
            ],
            *e,
            "node {i} at {} m",
            cat.node_x_m[i]
        );
    }
}
