//! The stitch wires of a real run (`system25`) in the snapshots and the recording: each
//! stitch wire's snapshot is the state's displacement at its own DOFs, its ends move with the
//! messenger it is clamped to (one shared w), and every snapshot draws the moved stitch wires
//! in 3-D, in the side profile and in the close-up, with the droppers that hang from them.

use std::collections::BTreeMap;

use rerun::external::arrow::array::{Array as _, AsArray as _};
use rerun::external::arrow::datatypes::Float32Type;

use super::tests::{options, temp_path};
use super::tests_sections::{chunks, component, strips_per_row};
use super::*;
use crate::case::Case;
use crate::catenary::{WireEnds, WireRole};
use crate::dynamics::simulation::{Model, Simulation};
use crate::frames::{FinishedRun, Frame, Snapshot};

const STEPS: u64 = 400;
const SNAPSHOT_EVERY: u64 = 40;

/// Every row of an entity's strips with its `sim_time` (ns): row → strip → point.
fn strip_rows<const D: usize>(
    all: &BTreeMap<String, Vec<rerun::log::Chunk>>,
    entity: &str,
) -> Vec<(i64, Vec<Vec<[f32; D]>>)> {
    let mut out = Vec::new();
    for c in all
        .get(entity)
        .unwrap_or_else(|| panic!("no entity {entity}"))
    {
        let Some(l) = component(c, "strips") else {
            continue;
        };
        assert!(!c.is_static(), "{entity}: strips logged static");
        let times = c
            .timelines()
            .iter()
            .find(|(name, _)| name.as_str() == TIMELINE_SIM_TIME)
            .map(|(_, t)| t.times_raw().to_vec())
            .unwrap_or_else(|| panic!("{entity}: no {TIMELINE_SIM_TIME}"));
        for (r, &t) in times.iter().enumerate() {
            if l.is_null(r) {
                continue;
            }
            let row = l.value(r);
            let strips = row.as_list::<i32>();
            let decoded = (0..strips.len())
                .map(|s| {
                    let pts = strips.value(s);
                    let pts = pts.as_fixed_size_list();
                    let v = pts.values().as_primitive::<Float32Type>().values();
                    v.chunks_exact(D)
                        .map(|p| std::array::from_fn(|i| p[i]))
                        .collect()
                })
                .collect();
            out.push((t, decoded));
        }
    }
    out.sort_by_key(|(t, _)| *t);
    out
}

/// Runs `system25` for [`STEPS`] steps, a snapshot every [`SNAPSHOT_EVERY`]; checks every
/// snapshot's stitch wires against the state (from the catenary, DOF by DOF) and sends the
/// run to a recorder. Returns the snapshots.
fn run_system25(tx: &crossbeam_channel::Sender<Frame>, model: &Model) -> Vec<Snapshot> {
    let cat = &model.catenary;
    let g = model.geometry();
    let stitch: Vec<usize> = (0..cat.wires.len())
        .filter(|&w| matches!(cat.wires[w].role, WireRole::Stitch { .. }))
        .collect();
    assert!(
        stitch.len() >= 9,
        "system25 has a stitch wire at every support"
    );
    assert_eq!(g.stitch_wires.len(), stitch.len());
    let mut sim = Simulation::new(model).unwrap();
    let mut snaps = Vec::new();
    let mut largest = 0.0f64;
    let mut time_s = Vec::new();
    for step in 0..=STEPS {
        if step > 0 {
            sim.step();
        }
        time_s.push(sim.time_of(step));
        tx.send(Frame::Step(*sim.frame())).unwrap();
        if step % SNAPSHOT_EVERY != 0 {
            continue;
        }
        let u = sim.displacement_m().to_vec();
        let s = sim.snapshot().clone();
        assert_eq!(s.stitch_wires_m.len(), stitch.len());
        for (k, &w) in stitch.iter().enumerate() {
            let wire = &cat.wires[w];
            let shape = &g.stitch_wires[k];
            assert_eq!(shape.first_node, wire.first_node);
            let nodes = wire.first_node..=wire.last_node;
            assert_eq!(s.stitch_wires_m[k].len(), nodes.clone().count());
            for (j, node) in nodes.enumerate() {
                let d = wire.dof(node, 0).map_or(0.0, |d| u[d]);
                let expected = cat.wire_height(w, node) + d;
                let got = shape.z_m[j] + s.stitch_wires_m[k][j];
                assert!(
                    (got - expected).abs() <= 1e-12,
                    "step {step}, stitch wire {k}, node {node}: {got} vs {expected}"
                );
                largest = largest.max(d.abs());
            }
            // clamped to the messenger at both ends: the same w DOF, so the same height
            let WireEnds::ClampedTo(m) = wire.ends else {
                panic!("stitch wire {k} is not clamped to a messenger");
            };
            for (j, node) in [(0, wire.first_node), (shape.z_m.len() - 1, wire.last_node)] {
                assert!(wire.dof(node, 0).is_some());
                assert_eq!(wire.dof(node, 0), cat.wires[m].dof(node, 0));
                assert_eq!(s.stitch_wires_m[k][j], s.messenger_m[node], "step {step}");
                assert_eq!(
                    shape.z_m[j] + s.stitch_wires_m[k][j],
                    g.messenger_z_m[node] + s.messenger_m[node],
                    "step {step}, stitch wire {k}, end node {node}"
                );
            }
        }
        tx.send(Frame::Snapshot(s.clone())).unwrap();
        snaps.push(s);
    }
    // the stitch wires near the pantograph have moved (else the checks above prove little)
    assert!(
        largest > 1e-4,
        "largest stitch-wire displacement {largest} m"
    );
    tx.send(Frame::Finished(Box::new(FinishedRun {
        report_text: "report".into(),
        filtered_force_n: vec![vec![100.0; time_s.len()]],
        time_s,
        stopped_early: None,
        summary: None,
        envelope: None,
    })))
    .unwrap();
    snaps
}

/// On `system25` the snapshots carry the stitch wires (the state at their DOFs, their ends on
/// the messenger), and the recording draws them moved at every snapshot: in 3-D (z = the
/// static height plus K × the displacement, the ends on the drawn messenger), in the side
/// profile and in the close-up; the droppers that hang from a stitch wire are drawn from the
/// moved stitch wire.
#[test]
fn system25_records_its_stitch_wires_moving() {
    let (mut case, _) = Case::load("system25").unwrap();
    // start 8 m before the support at 120 m: the head runs under its stitch wire (111–129 m)
    case.run.start_m = Some(112.0);
    case.run.end_m = Some(300.0);
    case.run.analysis_window_m = Some([180.0, 240.0]);
    case.validate().unwrap();
    let model = Model::build(&case).unwrap();
    let g = model.geometry();
    let path = temp_path("stitch.rrd");
    let opts = options(Sink::Save(path.clone()));
    let k = opts.exaggerate;
    let rec = Recorder::start(g.clone(), opts).unwrap();
    let snaps = run_system25(&rec.sender(), &model);
    rec.finish().unwrap();
    let all = chunks(&path);
    let n = snaps.len();
    let ns = g.stitch_wires.len();

    let world = strip_rows::<3>(&all, "/world/catenary/stitch_wires");
    assert_eq!(world.len(), n);
    assert!(world.iter().filter(|(t, _)| *t > 0).count() == n - 1);
    let messenger = strip_rows::<3>(&all, "/world/catenary/messenger_wire");
    let droppers = strip_rows::<3>(&all, "/world/catenary/droppers");
    let mut moved = 0.0f32;
    for (r, (s, (t, strips))) in snaps.iter().zip(&world).enumerate() {
        assert_eq!(*t, scene::ns(s.time_s));
        assert_eq!(strips.len(), ns);
        for (kw, (strip, shape)) in strips.iter().zip(&g.stitch_wires).enumerate() {
            assert_eq!(strip.len(), shape.z_m.len());
            for (j, p) in strip.iter().enumerate() {
                let z = (shape.z_m[j] + k * s.stitch_wires_m[kw][j]) as f32;
                assert_eq!(p[2], z, "snapshot {r}, stitch wire {kw}, point {j}");
                assert_eq!(p[0], g.node_x_m[shape.first_node + j] as f32);
                moved = moved.max((p[2] - world[0].1[kw][j][2]).abs());
            }
            // the drawn ends lie on the drawn messenger
            let m = &messenger[r].1[0];
            let last = shape.first_node + shape.z_m.len() - 1;
            assert_eq!(strip[0], m[shape.first_node]);
            assert_eq!(*strip.last().unwrap(), m[last]);
        }
        // every dropper that hangs from a stitch wire has its top on the moved stitch wire
        let mut hung = 0;
        for (j, st) in g.dropper_stitch_wire.iter().enumerate() {
            let Some(kw) = *st else { continue };
            let at = g.dropper_node[j] - g.stitch_wires[kw].first_node;
            assert_eq!(
                droppers[r].1[j][0],
                world[r].1[kw][at],
                "snapshot {r}, D{}",
                j + 1
            );
            hung += 1;
        }
        assert_eq!(hung, 4 * (g.support_x_m.len() - 2), "two per half Y-line");
    }
    assert!(
        moved > 1e-3,
        "the drawn stitch wires moved {moved} m at most"
    );
    // the stitch droppers are those the catenary hangs from its stitch wires
    let hangs: Vec<bool> = model
        .catenary
        .droppers
        .iter()
        .map(|d| {
            matches!(
                model.catenary.wires[d.hangs_from].role,
                WireRole::Stitch { .. }
            )
        })
        .collect();
    let drawn: Vec<bool> = g.dropper_stitch_wire.iter().map(Option::is_some).collect();
    assert_eq!(hangs, drawn);

    let profile = strip_rows::<2>(&all, "/profile/catenary/stitch_wires");
    assert_eq!(profile.len(), n);
    assert!(profile.iter().all(|(_, strips)| strips.len() == ns));
    assert!(
        profile[n - 1].1 != profile[0].1,
        "the side profile's stitch wires move"
    );
    let close = strips_per_row(&all, "/closeup/p1/catenary/stitch_wires");
    assert_eq!(close.len(), n);
    assert!(close.iter().all(|&c| (1..=ns).contains(&c)), "{close:?}");
    // the static scene keeps the undeformed stitch wires, faint
    assert_eq!(
        strips_per_row(&all, "/world/catenary/undeformed/stitch_wires"),
        [ns]
    );
}
