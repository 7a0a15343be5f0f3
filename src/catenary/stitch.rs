//! Stitch wires (Y-lines): a short wire at a support, centred on it, whose two ends are
//! clamped to the messenger; the droppers within its length hang from it instead of the
//! messenger, and (where the design has one) a dropper at the support hangs from it too.
//!
//! The clamp is one shared DOF: the stitch wire's w at each end *is* the messenger's w at
//! that station (θ free, a pinned joint). A stiff spring would do the same only
//! approximately and would put a stiffness many orders above the wires' into the factor;
//! the shared DOF is exact, adds nothing to the conditioning, and keeps the band at
//! 2·3 + 1 = 7 with the stitch wire numbered between the contact wire and the messenger.

use super::{MeshWire, WireEnds, WireRole, contact_wire_of};
use crate::case::{Case, SectionGeometry};
use crate::{Error, Result};

/// The stitch wires of `case` on a mesh with supports at `support_nodes` and elements of
/// `h`, one per stitched support, in the order of the supports; each is clamped to the
/// messenger of the section holding its support (of `wires`, the sections' wires), whose
/// reference it shares.
pub(super) fn stitch_wires(
    case: &Case,
    sections: &[SectionGeometry],
    support_nodes: &[usize],
    wires: &[MeshWire],
    h: f64,
) -> Result<Vec<MeshWire>> {
    let Some(st) = &case.stitch_wire else {
        return Ok(Vec::new());
    };
    let half = (0.5 * st.length_m / h).round() as usize;
    let last_node = support_nodes.last().copied().unwrap_or(0);
    case.stitched_supports()
        .into_iter()
        .map(|s| {
            let node = *support_nodes.get(s).filter(|&&n| n > 0 && n < last_node).ok_or_else(|| {
                Error::Statics(format!("stitch_wire.supports: support {s} is not an interior support"))
            })?;
            let (first, last) = (node.saturating_sub(half), node + half);
            if half == 0 || first == 0 || last >= last_node {
                return Err(Error::Statics(format!(
                    "stitch_wire.length_m = {} m: the stitch wire at support {s} must have its clamps on interior nodes",
                    st.length_m
                )));
            }
            let section = sections.iter().position(|g| g.holds(s)).unwrap_or(0);
            let messenger = contact_wire_of(section) + 1;
            let m = &wires[messenger];
            Ok(MeshWire {
                role: WireRole::Stitch { support: s },
                section,
                first_node: first,
                last_node: last,
                ends: WireEnds::ClampedTo(messenger),
                reference_rise_m: [m.reference_at(first), m.reference_at(last)],
                wire: st.wire(),
                dofs: Vec::new(),
            })
        })
        .collect()
}

/// The stitch wire (index in `wires`) clamped to `messenger` whose length holds `node`
/// strictly inside.
pub(super) fn stitch_over(wires: &[MeshWire], node: usize, messenger: usize) -> Option<usize> {
    wires.iter().position(|w| {
        matches!(w.role, WireRole::Stitch { .. })
            && w.ends == WireEnds::ClampedTo(messenger)
            && node > w.first_node
            && node < w.last_node
    })
}

/// A stitch wire hangs below the messenger between its clamps (both start from the same
/// reference height); one that rises above it would cross it.
pub(super) fn check_below_messenger(wires: &[MeshWire], node_x_m: &[f64], u: &[f64]) -> Result<()> {
    for w in wires
        .iter()
        .filter(|w| matches!(w.role, WireRole::Stitch { .. }))
    {
        let inside = w.first_node + 1..w.last_node;
        for (node, &x) in node_x_m
            .iter()
            .enumerate()
            .take(inside.end)
            .skip(inside.start)
        {
            let WireEnds::ClampedTo(messenger) = w.ends else {
                continue;
            };
            let (Some(s), Some(m)) = (w.dof(node, 0), wires[messenger].dof(node, 0)) else {
                continue;
            };
            if u[s] > u[m] {
                return Err(Error::Statics(format!(
                    "the stitch wire (stitch_wire.tension_n, stitch_wire.length_m) would rise {:.3} m above the messenger at x = {} m: the wires would cross; a stitch wire hangs below the messenger (lower its tension or shorten it)",
                    u[s] - u[m],
                    x
                )));
            }
        }
    }
    Ok(())
}
