//! Plain data that leaves the simulation: per-step frames, wire snapshots, contact-loss
//! events and the uplift envelope. Nothing here knows about Rerun or files; the recorder
//! (through `crate::frames`) and the metrics consume these values.
//!
//! All quantities are SI, vertical ones positive upwards. Two datums are used, each named
//! where it applies:
//! - the *reference*: the contact wire's height at the supports (`LineGeometry::
//!   contact_wire_z_m` at a support), the datum of the pantograph stages;
//! - the *static state*: the wires' own static shape, the datum of wire displacements in
//!   snapshots and of `PantographState::wire_displacement_m`.
//!
//! On a presagged line the two differ by the static sag, which `PantographState::
//! static_contact_wire_m` gives under each head.

use crate::case::{MAX_PANTOGRAPHS, MAX_STAGES};

/// Static description of the line, built once from the model, for display.
#[derive(Clone, Debug)]
pub struct LineGeometry {
    /// Position along the track of every wire node (m); both wires share the mesh.
    pub node_x_m: Vec<f64>,
    /// Static height of the contact wire at every node (m above rail level).
    pub contact_wire_z_m: Vec<f64>,
    /// Static height of the messenger wire at every node (m above rail level).
    pub messenger_z_m: Vec<f64>,
    /// Position of every support (mast) along the track (m).
    pub support_x_m: Vec<f64>,
    /// Node index of every dropper (same index on both wires).
    pub dropper_node: Vec<usize>,
    /// Static height of every dropper's top: the messenger's, or the stitch wire's it hangs
    /// from (m above rail level); empty: the messenger's.
    pub dropper_top_z_m: Vec<f64>,
    /// Tension section of every dropper (the section of the wire it hangs from, whose
    /// contact wire it pulls); empty: section 0 (a line of one section).
    pub dropper_section: Vec<usize>,
    /// Every stitch wire's static shape (none on a simple catenary).
    pub stitch_wires: Vec<WireShape>,
    /// Tension section of every stitch wire (that of the messenger it hangs from); empty:
    /// section 0 (a line of one section).
    pub stitch_wire_section: Vec<usize>,
    /// Per dropper, the stitch wire it hangs from (index in `stitch_wires`), or None where it
    /// hangs from the messenger; empty: every dropper hangs from the messenger.
    pub dropper_stitch_wire: Vec<Option<usize>>,
    /// On a line of several tension sections, each section's contact wire and messenger
    /// over its own length (empty on a line of one section, whose wires are
    /// `contact_wire_z_m` and `messenger_z_m`). `contact_wire_z_m` and `messenger_z_m` are
    /// then the wires in running at each node.
    pub section_wires: Vec<SectionWire>,
    /// Static (preload) tension of every dropper (N).
    pub dropper_static_force_n: Vec<f64>,
    /// The analysis window [start, end] along the track (m).
    pub analysis_window_m: [f64; 2],
    /// Per pantograph: number of stages (stage 0 is the head).
    pub pantograph_stages: Vec<usize>,
    /// Per pantograph and stage: a display name ("head", "upper frame", ...).
    pub pantograph_stage_names: Vec<Vec<String>>,
}

/// One wire of a tension section: which, and its static shape.
#[derive(Clone, Debug, Default)]
pub struct SectionWire {
    /// The tension section (0 from the first anchor).
    pub section: usize,
    /// The contact wire (true) or the messenger.
    pub contact_wire: bool,
    pub shape: WireShape,
}

/// The static shape of a wire over part of the mesh.
#[derive(Clone, Debug, Default)]
pub struct WireShape {
    /// Its first node; it covers `first_node .. first_node + z_m.len()`.
    pub first_node: usize,
    /// Height at each of its nodes (m above rail level).
    pub z_m: Vec<f64>,
}

/// Where a position lies on the line, as an engineer names it: the span, the nearest dropper
/// and the distance to it. Supports are M1, M2, … and span j lies between Mj and Mj+1;
/// droppers are D1, D2, … along the line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinePlace {
    /// Span number from 1; 0 before the first or after the last support.
    pub span: usize,
    /// Nearest dropper's number from 1; 0 if the line has none.
    pub dropper: usize,
    /// x − x_dropper (m): where the position is from that dropper (0 without droppers).
    pub dropper_offset_m: f64,
}

impl LinePlace {
    /// The place of `x_m` between supports at `support_x_m` (increasing) with droppers at
    /// `dropper_x_m` (any order: the nearest is found, the first of equals).
    pub fn of(
        support_x_m: &[f64],
        dropper_x_m: impl IntoIterator<Item = f64>,
        x_m: f64,
    ) -> LinePlace {
        let i = support_x_m.partition_point(|&v| v <= x_m);
        let span = if i >= 1 && i < support_x_m.len() {
            i
        } else {
            0
        };
        let (dropper, dropper_offset_m) = dropper_x_m
            .into_iter()
            .map(|d| x_m - d)
            .enumerate()
            .fold(None, |best: Option<(usize, f64)>, (j, dx)| match best {
                Some((_, b)) if b.abs() <= dx.abs() => best,
                _ => Some((j, dx)),
            })
            .map_or((0, 0.0), |(j, dx)| (j + 1, dx));
        LinePlace {
            span,
            dropper,
            dropper_offset_m,
        }
    }
}

/// The state of one pantograph at one step.
///
/// Heights above rail, with z_ref the contact wire's height at the supports:
/// head = z_ref + `stage_displacement_m[0]`, contact wire under the head =
/// z_ref + `static_contact_wire_m` + `wire_displacement_m`. While in contact the head overlaps
/// the wire by the penalty penetration: head − wire = P/k_c (`contact_force_n` / the contact
/// stiffness), a fraction of a millimetre.
#[derive(Clone, Copy, Debug, Default)]
pub struct PantographState {
    /// Position of the contact point along the track (m).
    pub x_m: f64,
    /// Contact force, raw (N); zero while the head is separated.
    pub contact_force_n: f64,
    /// Contact-wire displacement under the head from its static shape (m).
    pub wire_displacement_m: f64,
    /// Displacement of every stage from the reference (the contact wire's height at the
    /// supports) (m), stage 0 = head; entries past the stage count are 0.
    pub stage_displacement_m: [f64; MAX_STAGES],
    /// Index of the support nearest to the head.
    pub nearest_support: usize,
    /// Contact-wire displacement (uplift) at that support from its static position (m).
    pub nearest_support_uplift_m: f64,
    /// Static contact-wire elevation under the head relative to the reference (the wire's
    /// height at the supports) (m): minus the static sag (presag and weight), ≤ 0 in a span.
    pub static_contact_wire_m: f64,
    /// Each contact wire's share of the contact force (N), by tension section: the wire in
    /// running under the head first, in an overlap the other's second (`section` is
    /// `u16::MAX` where there is none). On a line of one section: (0, the contact force).
    pub wire_shares: [WireShare; crate::catenary::MAX_WIRES_AT_HEAD],
}

/// The force one contact wire carries from one pantograph head.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WireShare {
    /// The wire's tension section (`u16::MAX`: no wire).
    pub section: u16,
    pub force_n: f64,
}

impl Default for WireShare {
    fn default() -> Self {
        WireShare {
            section: u16::MAX,
            force_n: 0.0,
        }
    }
}

/// One time step.
#[derive(Clone, Copy, Debug, Default)]
pub struct StepFrame {
    /// Step number, 0 = the static initial state.
    pub step: u64,
    /// Simulated time (s).
    pub time_s: f64,
    /// How many entries of `pantographs` are used.
    pub pantograph_count: usize,
    pub pantographs: [PantographState; MAX_PANTOGRAPHS],
}

/// The deformed shape of the whole line at one instant.
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    pub step: u64,
    pub time_s: f64,
    /// Contact-wire displacement at every node (m).
    pub contact_wire_m: Vec<f64>,
    /// Messenger-wire displacement at every node (m).
    pub messenger_m: Vec<f64>,
    /// Force in every dropper (N, tension positive, 0 when slack).
    pub dropper_force_n: Vec<f64>,
    /// Which droppers are slack.
    pub dropper_slack: Vec<bool>,
    /// On a line of several tension sections, the displacement of each wire of
    /// [`LineGeometry::section_wires`] at each of its nodes (m); empty otherwise.
    pub section_wires_m: Vec<Vec<f64>>,
    /// The displacement of each stitch wire of [`LineGeometry::stitch_wires`] at each of its
    /// nodes (m); empty on a simple catenary. Its end values are the messenger's there (the
    /// stitch wire is clamped to it: one w DOF).
    pub stitch_wires_m: Vec<Vec<f64>>,
}

/// One interval of contact loss (raw force ≤ 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLossEvent {
    pub pantograph: usize,
    pub start_s: f64,
    pub end_s: f64,
    pub start_m: f64,
    pub end_m: f64,
    /// The overlap (index, from 0 between the first two tension sections) the loss began
    /// in, if any.
    pub overlap: Option<usize>,
}

impl ContactLossEvent {
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
}

/// The largest and smallest displacement from the static shape over a run at every node (m),
/// contact wire and messenger (`Extremes::{contact_wire,messenger}_uplift_{max,min}_m`).
#[derive(Clone, Debug, Default)]
pub struct UpliftEnvelope {
    pub contact_wire_max_m: Vec<f64>,
    pub contact_wire_min_m: Vec<f64>,
    pub messenger_max_m: Vec<f64>,
    pub messenger_min_m: Vec<f64>,
}
