//! Tests of the recording of a line of several tension sections: one strip per section wire
//! in every wire entity, droppers on their own section's wires, the wires' shares of the
//! force, and the overlap named in the loss events; a line of one section records none of it.

use std::collections::BTreeMap;

use rerun::external::arrow::array::{Array as _, ListArray};
use rerun::external::re_log_types::{LogMsg, StoreKind};

use super::tests::{geometry, options, temp_path};
use super::*;
use crate::frames::{
    ContactLossEvent, FinishedRun, Frame, LineGeometry, MAX_STAGES, PantographState, SectionWire,
    Snapshot, StepFrame, WireShape, WireShare,
};

/// The 3-span test line (0–60 m, 0.5 m nodes) as two tension sections: section 1 (index 0)
/// over 0–40 m, section 2 over 20–60 m, one overlap of a span over 20–40 m; each wire of
/// the overlap rises 0.5 m towards its anchor. Droppers D1–D4 belong to section 1, D5–D9 to
/// section 2.
fn two_sections() -> LineGeometry {
    let mut g = geometry();
    let shape = |first: usize, last: usize, z: &dyn Fn(f64) -> f64| WireShape {
        first_node: first,
        z_m: (first..=last).map(|i| z(g.node_x_m[i])).collect(),
    };
    let rise = |x: f64, from: f64, to: f64| 0.5 * ((x - from) / (to - from)).clamp(0.0, 1.0);
    let cw0 = shape(0, 80, &|x| 5.3 + rise(x, 30.0, 40.0));
    let cw1 = shape(40, 120, &|x| 5.3 + rise(x, 30.0, 20.0));
    let mw0 = shape(0, 80, &|x| 6.5 + rise(x, 30.0, 40.0));
    let mw1 = shape(40, 120, &|x| 6.5 + rise(x, 30.0, 20.0));
    g.section_wires = [
        (0, true, cw0),
        (0, false, mw0),
        (1, true, cw1),
        (1, false, mw1),
    ]
    .into_iter()
    .map(|(section, contact_wire, shape)| SectionWire {
        section,
        contact_wire,
        shape,
    })
    .collect();
    g.dropper_section = vec![0, 0, 0, 0, 1, 1, 1, 1, 1];
    g
}

/// Sends a run of one pantograph from 5 m at 10 m/s, 1 ms steps: in the overlap (20–40 m)
/// the force is shared 60/40 by sections 1 and 2, elsewhere the wire under the head carries
/// it all; one loss at 30 m (in the overlap, `overlap` given when the line has sections).
fn send_run(tx: &crossbeam_channel::Sender<Frame>, g: &LineGeometry, steps: u64) {
    let n = g.node_x_m.len();
    let sectioned = !g.section_wires.is_empty();
    let loss = 2500..2505;
    for step in 0..steps {
        let t = step as f64 * 1e-3;
        let x = 5.0 + 10.0 * t;
        let force = if loss.contains(&step) { 0.0 } else { 100.0 };
        let none = WireShare::default();
        let wire_shares = if !sectioned {
            [
                WireShare {
                    section: 0,
                    force_n: force,
                },
                none,
            ]
        } else if (20.0..=40.0).contains(&x) {
            [
                WireShare {
                    section: 0,
                    force_n: 0.6 * force,
                },
                WireShare {
                    section: 1,
                    force_n: 0.4 * force,
                },
            ]
        } else {
            let section = u16::from(x > 40.0);
            [
                WireShare {
                    section,
                    force_n: force,
                },
                none,
            ]
        };
        let mut f = StepFrame {
            step,
            time_s: t,
            pantograph_count: 1,
            ..Default::default()
        };
        let mut d = [0.0; MAX_STAGES];
        d[..3].copy_from_slice(&[0.03, 0.02, 0.01]);
        f.pantographs[0] = PantographState {
            x_m: x,
            contact_force_n: force,
            wire_displacement_m: 0.03,
            stage_displacement_m: d,
            wire_shares,
            ..Default::default()
        };
        tx.send(Frame::Step(f)).unwrap();
        if step % 100 == 0 {
            tx.send(Frame::Snapshot(Snapshot {
                step,
                time_s: t,
                contact_wire_m: vec![0.01; n],
                messenger_m: vec![0.005; n],
                dropper_force_n: vec![50.0; 9],
                dropper_slack: vec![false; 9],
                section_wires_m: g
                    .section_wires
                    .iter()
                    .map(|w| vec![0.01; w.shape.z_m.len()])
                    .collect(),
                stitch_wires_m: Vec::new(),
            }))
            .unwrap();
        }
        if step == loss.end {
            let (t0, t1) = (loss.start as f64 * 1e-3, loss.end as f64 * 1e-3);
            tx.send(Frame::ContactLoss(ContactLossEvent {
                pantograph: 0,
                start_s: t0,
                end_s: t1,
                start_m: 5.0 + 10.0 * t0,
                end_m: 5.0 + 10.0 * t1,
                overlap: sectioned.then_some(0),
            }))
            .unwrap();
        }
    }
    tx.send(Frame::Finished(Box::new(FinishedRun {
        report_text: "report".into(),
        filtered_force_n: vec![vec![100.0; steps as usize]],
        time_s: (0..steps).map(|s| s as f64 * 1e-3).collect(),
        stopped_early: None,
        summary: None,
        envelope: None,
    })))
    .unwrap();
}

/// What a recording holds, entity by entity: its chunks.
pub(super) fn chunks(path: &std::path::Path) -> BTreeMap<String, Vec<rerun::log::Chunk>> {
    let file = RrdFile::load(path, "").unwrap();
    let mut out: BTreeMap<String, Vec<rerun::log::Chunk>> = BTreeMap::new();
    for m in &file.messages {
        if let LogMsg::ArrowMsg(s, a) = m
            && s.kind() == StoreKind::Recording
        {
            let c = rerun::log::Chunk::from_arrow_msg(a).unwrap();
            out.entry(c.entity_path().to_string()).or_default().push(c);
        }
    }
    out
}

/// A component of a chunk by the end of its name (`strips`, `scalars`, `text`).
pub(super) fn component<'a>(c: &'a rerun::log::Chunk, name: &str) -> Option<&'a ListArray> {
    c.components()
        .0
        .values()
        .find(|col| col.descriptor.component.as_str().ends_with(name))
        .map(|col| &col.list_array)
}

/// The number of strips in every row of an entity's `strips` (rows without any left out).
pub(super) fn strips_per_row(
    all: &BTreeMap<String, Vec<rerun::log::Chunk>>,
    entity: &str,
) -> Vec<usize> {
    all.get(entity)
        .unwrap_or_else(|| panic!("no entity {entity}"))
        .iter()
        .filter_map(|c| component(c, "strips"))
        .flat_map(|l| {
            (0..l.len())
                .filter(|&r| !l.is_null(r))
                .map(|r| l.value(r).len())
        })
        .collect()
}

/// Every scalar of an entity, in file order.
fn scalars(all: &BTreeMap<String, Vec<rerun::log::Chunk>>, entity: &str) -> Vec<f64> {
    use rerun::external::arrow::array::Float64Array;
    all.get(entity)
        .unwrap_or_else(|| panic!("no entity {entity}"))
        .iter()
        .filter_map(|c| component(c, "scalars"))
        .flat_map(|l| {
            (0..l.len())
                .filter(|&r| !l.is_null(r))
                .map(|r| {
                    let v = l.value(r);
                    v.as_any().downcast_ref::<Float64Array>().unwrap().value(0)
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

fn record(g: LineGeometry, name: &str, steps: u64) -> BTreeMap<String, Vec<rerun::log::Chunk>> {
    let path = temp_path(name);
    let rec = Recorder::start(g.clone(), options(Sink::Save(path.clone()))).unwrap();
    send_run(&rec.sender(), &g, steps);
    rec.finish().unwrap();
    chunks(&path)
}

/// On a line of two sections every wire entity holds one strip per section wire (counted
/// from the geometry: 2 contact wires, 2 messengers), in the static scene, every snapshot,
/// the side profile and the close-up; every dropper is drawn; the shares are logged per
/// section where its wire is under the head and add up to the raw force; the loss event
/// names the overlap and its stretch (20–40 m, derived from the wires).
#[test]
fn a_line_of_two_sections_draws_every_section_wire_and_the_shares() {
    let g = two_sections();
    let per_role = |cw: bool| {
        g.section_wires
            .iter()
            .filter(|w| w.contact_wire == cw)
            .count()
    };
    let (ncw, nmw) = (per_role(true), per_role(false));
    assert_eq!((ncw, nmw), (2, 2));
    let steps = 5000; // 5 → 55 m
    let all = record(g.clone(), "sections.rrd", steps);
    let snapshots = (steps / 100) as usize;
    assert_eq!(
        strips_per_row(&all, "/world/catenary/undeformed/contact_wire"),
        [ncw]
    );
    assert_eq!(
        strips_per_row(&all, "/world/catenary/undeformed/messenger_wire"),
        [nmw]
    );
    assert_eq!(
        strips_per_row(&all, "/profile/catenary/undeformed"),
        [ncw + nmw]
    );
    assert_eq!(
        strips_per_row(&all, "/world/catenary/undeformed/droppers"),
        [g.dropper_node.len()]
    );
    for (entity, n) in [
        ("/world/catenary/contact_wire", ncw),
        ("/world/catenary/messenger_wire", nmw),
        ("/profile/catenary/contact_wire", ncw),
        ("/profile/catenary/messenger_wire", nmw),
        ("/world/catenary/droppers", g.dropper_node.len()),
        ("/profile/catenary/droppers", g.dropper_node.len()),
    ] {
        assert_eq!(strips_per_row(&all, entity), vec![n; snapshots], "{entity}");
    }
    // the close-up (±30 m around the head) always reaches at least one section's wire,
    // both while the head is in the overlap
    let close = strips_per_row(&all, "/closeup/p1/catenary/contact_wire");
    assert_eq!(close.len(), snapshots);
    assert!(close.iter().all(|&n| (1..=ncw).contains(&n)), "{close:?}");
    assert!(close.contains(&ncw));

    // the shares: section 1 from 5 m to 40 m, section 2 from 20 m on
    let raw = scalars(&all, "/plots/contact_force/p1/raw_n");
    let s1 = scalars(&all, "/plots/contact_force/p1/section1_n");
    let s2 = scalars(&all, "/plots/contact_force/p1/section2_n");
    assert_eq!(raw.len(), steps as usize);
    let x = |k: usize| 5.0 + 10.0 * (k as f64 * 1e-3);
    let in_s1 = (0..steps as usize).filter(|&k| x(k) <= 40.0).count();
    let in_s2 = (0..steps as usize).filter(|&k| x(k) >= 20.0).count();
    assert_eq!((s1.len(), s2.len()), (in_s1, in_s2));
    let overlap_from = steps as usize - in_s2;
    let sum: f64 = s1[overlap_from..].iter().zip(&s2).map(|(a, b)| a + b).sum();
    let raw_sum: f64 = raw[overlap_from..in_s1].iter().sum();
    assert!((sum - raw_sum).abs() < 1e-6, "{sum} vs {raw_sum}");
    assert!(!all.contains_key("/plots/contact_force/p1/section3_n"));

    let text = first_loss_text(&all);
    assert!(text.ends_with(", in overlap 1 (20–40 m)"), "{text}");
}

/// The text of the first contact-loss event row of a recording.
fn first_loss_text(all: &BTreeMap<String, Vec<rerun::log::Chunk>>) -> String {
    all["/events/contact_loss"]
        .iter()
        .find_map(|c| {
            let l = component(c, "text")?;
            let v = l.value(0);
            let s = v
                .as_any()
                .downcast_ref::<rerun::external::arrow::array::StringArray>()?;
            Some(s.value(0).to_owned())
        })
        .expect("a loss event")
}

/// A line of one section records no section entity and one strip per wire, as before.
#[test]
fn a_line_of_one_section_records_no_section_entity() {
    let g = geometry();
    let all = record(g, "one-section.rrd", 3000);
    assert!(
        all.keys().all(|e| !e.contains("section")),
        "{:?}",
        all.keys()
            .filter(|e| e.contains("section"))
            .collect::<Vec<_>>()
    );
    for entity in [
        "/world/catenary/undeformed/contact_wire",
        "/world/catenary/undeformed/messenger_wire",
    ] {
        assert_eq!(strips_per_row(&all, entity), [1], "{entity}");
    }
    assert_eq!(strips_per_row(&all, "/profile/catenary/undeformed"), [2]);
    assert!(
        strips_per_row(&all, "/world/catenary/contact_wire")
            .iter()
            .all(|&n| n == 1)
    );
    let text = first_loss_text(&all);
    assert!(!text.contains("overlap"), "{text}");
}
