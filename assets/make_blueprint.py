#!/usr/bin/env python3
"""Generate assets/pantocat.rbl, the viewer layout for pantocat recordings.

    python assets/make_blueprint.py [OUT.rbl]      # default: assets/pantocat.rbl
    rerun run.rrd assets/pantocat.rbl               # open a run with it

Needs `pip install rerun-sdk==0.36.3` (the same version as the Rust crate). The layout is the
one `src/record.rs` embeds in every recording, plus what the Rust SDK 0.36 cannot set:
  * the 3D line view follows pantograph 0's head (`tracking_entity`), seen from beside and
    above the track, a few spans wide;
  * the close-up (x' = (x − x_head) × 0.2, see CLOSEUP_X_SCALE) is seen from the side;
  * the time panel starts playing on `sim_time`.
The application id must equal the Rust one ("pantocat"), or the viewer ignores the file.
"""

import sys
from pathlib import Path

import rerun.blueprint as rrb

APPLICATION_ID = "pantocat"


def blueprint() -> rrb.Blueprint:
    world = rrb.Spatial3DView(
        name="Line (vertical displacement exaggerated, see Case)",
        origin="/world",
        eye_controls=rrb.EyeControls3D(
            kind=rrb.Eye3DKind.Orbital,
            # relative to the tracked head: behind it, beside and above the track
            position=[-75.0, -60.0, 22.0],
            look_target=[0.0, 0.0, 5.3],
            eye_up=[0.0, 0.0, 1.0],
            tracking_entity="/world/pantograph/0/head",
        ),
    )
    closeup = rrb.Spatial3DView(
        name="Close-up ±30 m around pantograph 0 (x − x_head compressed 5×)",
        origin="/closeup",
        eye_controls=rrb.EyeControls3D(
            kind=rrb.Eye3DKind.Orbital,
            # the close-up spans x' = ±6 (±30 m × 0.2) and z ≈ 4.3–7 m: seen from the side
            position=[0.0, -7.0, 5.6],
            look_target=[0.0, 0.0, 5.3],
            eye_up=[0.0, 0.0, 1.0],
        ),
        line_grid=False,
    )
    force = rrb.TimeSeriesView(name="Contact force (N)", origin="/plots/contact_force")
    head = rrb.TimeSeriesView(name="Head displacement (mm)", origin="/plots/head")
    uplift = rrb.TimeSeriesView(name="Uplift at the nearest support (mm)", origin="/plots/uplift")
    events = rrb.TextLogView(name="Events", origin="/events")
    report = rrb.TextDocumentView(name="Report", origin="/report")
    case = rrb.TextDocumentView(name="Case", origin="/case")
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(world, closeup, row_shares=[1.0, 1.0]),
            rrb.Vertical(
                force,
                rrb.Tabs(head, uplift),
                rrb.Tabs(events, report, case),
                row_shares=[1.4, 1.0, 1.0],
            ),
            column_shares=[1.5, 1.0],
        ),
        rrb.TimePanel(timeline="sim_time", play_state="playing", state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        auto_views=False,
    )


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_name("pantocat.rbl")
    blueprint().save(APPLICATION_ID, str(out))
    print(f"wrote {out} ({out.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
