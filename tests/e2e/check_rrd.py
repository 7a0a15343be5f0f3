#!/usr/bin/env python3
"""Check a pantocat .rrd recording against the run's CSV and JSON outputs.

    python tests/e2e/check_rrd.py RUN.rrd [--csv RUN.csv] [--json RUN.json] [--nodes N]

Needs `pip install "rerun-sdk[catalog]==0.36.3"` (reads the file back through an in-process
Rerun server). Checks:
  * the expected entity paths and the timelines `sim_time` and `distance` exist, and there is
    no wall-clock `log_time` timeline in the recording;
  * `/plots/contact_force/raw` (pantograph 0) equals the CSV column `contact_force_raw_n`
    sample by sample, and its `sim_time` equals `time_s` (to the printed precision, ≥ 1 ns);
  * every deformed wire strip (world contact and messenger wire) has N points (`--nodes`, or
    the size of the undeformed wire when not given), and the undeformed strips too;
  * the contact-loss TextLog rows of pantograph 0 (`/events/contact_loss`, WARN) equal the
    JSON summary's `pantographs[0].contact_loss_events`: same count, `sim_time` = `start_s`,
    and `start_s`, `end_s`, `start_m`, `end_m` (stored as extra columns);
  * the filtered force covers the same number of samples as the raw force.

Exits non-zero with a message on the first class of mismatch; prints one OK line otherwise.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

REQUIRED_ENTITIES = [
    "/world",
    "/world/catenary/contact_wire",
    "/world/catenary/messenger_wire",
    "/world/catenary/droppers",
    "/world/catenary/undeformed/contact_wire",
    "/world/catenary/undeformed/messenger_wire",
    "/world/supports",
    "/world/pantograph/0/head",
    "/world/pantograph/0/contact_point",
    "/closeup/catenary/contact_wire",
    "/closeup/pantograph/0/head",
    "/plots/contact_force/raw",
    "/plots/contact_force/filtered",
    "/plots/head/displacement_mm",
    "/plots/uplift/nearest_support_mm",
    "/case",
    "/report",
]


class Mismatch(Exception):
    pass


def decimal_tolerance(text: str) -> float:
    """Half a unit in the last printed digit of a decimal number (0 for exact integers)."""
    t = text.strip().lower()
    exp = 0
    if "e" in t:
        t, e = t.split("e", 1)
        exp = int(e)
    decimals = len(t.split(".", 1)[1]) if "." in t else 0
    return 0.5 * 10.0 ** (exp - decimals)


def close(a: float, b_text: str, floor: float = 0.0) -> bool:
    b = float(b_text)
    tol = max(decimal_tolerance(b_text), floor) + 1e-12 * max(1.0, abs(b))
    return abs(a - b) <= tol


def first(v):
    """First element of a list-valued cell (component batches come back as lists)."""
    if isinstance(v, list):
        return v[0] if v else None
    return v


def table(ds, entity: str, index: str | None = "sim_time"):
    return ds.filter_contents([entity]).reader(index=index).to_arrow_table()


def time_ns(value) -> int:
    # pyarrow duration[ns] -> pandas Timedelta / datetime.timedelta
    if hasattr(value, "value"):
        return int(value.value)
    return round(value.total_seconds() * 1e9)


def check(args) -> str:
    import rerun as rr

    path = Path(args.rrd)
    if not path.is_file():
        raise Mismatch(f"{path}: no such file")
    summary = []
    with rr.server.Server(host="127.0.0.1", datasets={"run": [str(path)]}) as server:
        ds = server.client().get_dataset("run")
        schema = ds.schema()
        indexes = sorted(c.name for c in schema.index_columns())
        for tl in ("sim_time", "distance"):
            if tl not in indexes:
                raise Mismatch(f"timeline {tl!r} missing (timelines: {indexes})")
        if "log_time" in indexes:
            raise Mismatch("the recording has a wall-clock log_time timeline (not reproducible)")
        entities = sorted({str(c.entity_path) for c in schema.component_columns()})
        missing = [e for e in REQUIRED_ENTITIES if e not in entities]
        if missing:
            raise Mismatch(f"missing entities: {missing}")
        summary.append(f"{len(entities)} entities")

        # --- raw contact force vs CSV ------------------------------------------------------
        raw_col = "/plots/contact_force/raw:Scalars:scalars"
        t = table(ds, "/plots/contact_force/raw")
        rows = [r for r in t.select(["sim_time", raw_col]).to_pylist() if r[raw_col]]
        forces = [float(r[raw_col][0]) for r in rows]
        times = [time_ns(r["sim_time"]) for r in rows]
        if not forces:
            raise Mismatch("no raw contact-force samples")
        if any(not math.isfinite(f) for f in forces):
            raise Mismatch("non-finite raw contact force in the recording")
        if any(b <= a for a, b in zip(times, times[1:])):
            raise Mismatch("raw contact-force sim_time is not strictly increasing")
        if args.csv:
            with open(args.csv, newline="") as f:
                reader = csv.DictReader(f)
                for col in ("time_s", "contact_force_raw_n"):
                    if col not in (reader.fieldnames or []):
                        raise Mismatch(f"{args.csv}: no column {col!r} (has {reader.fieldnames})")
                csv_rows = list(reader)
            if len(csv_rows) != len(forces):
                raise Mismatch(
                    f"raw force: {len(forces)} samples in the recording, {len(csv_rows)} rows in {args.csv}"
                )
            for i, (row, fr, tr) in enumerate(zip(csv_rows, forces, times)):
                if not close(fr, row["contact_force_raw_n"]):
                    raise Mismatch(
                        f"raw force sample {i} (step {row.get('step', '?')}): recording {fr!r}, "
                        f"CSV {row['contact_force_raw_n']}"
                    )
                if not close(tr * 1e-9, row["time_s"], floor=1e-9):
                    raise Mismatch(
                        f"raw force sample {i}: sim_time {tr * 1e-9!r} s, CSV time_s {row['time_s']}"
                    )
            summary.append(f"{len(forces)} raw force samples = CSV")
        else:
            summary.append(f"{len(forces)} raw force samples")

        filt_col = "/plots/contact_force/filtered:Scalars:scalars"
        tf = table(ds, "/plots/contact_force/filtered")
        n_filtered = sum(1 for v in tf.column(filt_col).to_pylist() if v)
        if n_filtered != len(forces):
            raise Mismatch(f"filtered force has {n_filtered} samples, raw {len(forces)}")

        # --- wire strips ------------------------------------------------------------------
        st = ds.filter_contents(["/world/catenary/undeformed/**"]).reader(index=None).to_arrow_table()
        static_sizes = {}
        for wire in ("contact_wire", "messenger_wire"):
            col = f"/world/catenary/undeformed/{wire}:LineStrips3D:strips"
            strips = first(st.column(col).to_pylist())
            static_sizes[wire] = len(strips[0]) if strips else 0
        nodes = args.nodes if args.nodes is not None else static_sizes["contact_wire"]
        for wire, n in static_sizes.items():
            if n != nodes:
                raise Mismatch(f"undeformed {wire} has {n} points, expected {nodes}")
        n_snap = None
        for wire in ("contact_wire", "messenger_wire"):
            ent = f"/world/catenary/{wire}"
            col = f"{ent}:LineStrips3D:strips"
            cells = [v for v in table(ds, ent).column(col).to_pylist() if v]
            if not cells:
                raise Mismatch(f"{ent}: no snapshots")
            for i, strips in enumerate(cells):
                if len(strips) != 1 or len(strips[0]) != nodes:
                    sizes = [len(s) for s in strips]
                    raise Mismatch(f"{ent} snapshot {i}: strip sizes {sizes}, expected [{nodes}]")
            if n_snap is not None and n_snap != len(cells):
                raise Mismatch(f"{ent}: {len(cells)} snapshots, contact wire {n_snap}")
            n_snap = len(cells)
        summary.append(f"{n_snap} snapshots × {nodes} nodes")

        # --- contact-loss events --------------------------------------------------------------
        te = table(ds, "/events/contact_loss")
        ent = "/events/contact_loss"
        events = []
        if te.num_rows:
            names = te.column_names
            if f"{ent}:TextLog:text" not in names:
                raise Mismatch(f"{ent} has no TextLog rows")
            for r in te.to_pylist():
                if not r.get(f"{ent}:TextLog:text"):
                    continue
                if first(r.get(f"{ent}:pantograph")) not in (0, None):
                    continue
                level = first(r.get(f"{ent}:TextLog:level"))
                if level != "WARN":
                    raise Mismatch(f"contact-loss TextLog level {level!r}, expected WARN")
                events.append(
                    {
                        "sim_time_s": time_ns(r["sim_time"]) * 1e-9,
                        **{k: first(r.get(f"{ent}:{k}")) for k in ("start_s", "end_s", "start_m", "end_m")},
                    }
                )
        if args.json:
            doc = json.loads(Path(args.json).read_text(), parse_float=str)
            try:
                expected = doc["pantographs"][0]["contact_loss_events"]
            except (KeyError, IndexError, TypeError) as e:
                raise Mismatch(f"{args.json}: no pantographs[0].contact_loss_events ({e})")
            if len(expected) != len(events):
                raise Mismatch(
                    f"contact-loss events: {len(events)} in the recording, {len(expected)} in {args.json}"
                )
            events.sort(key=lambda e: e["sim_time_s"])
            expected = sorted(expected, key=lambda e: float(e["start_s"]))
            for i, (got, exp) in enumerate(zip(events, expected)):
                if not close(got["sim_time_s"], str(exp["start_s"]), floor=1e-9):
                    raise Mismatch(f"event {i}: sim_time {got['sim_time_s']!r} s, JSON start_s {exp['start_s']}")
                for k in ("start_s", "end_s", "start_m", "end_m"):
                    if got[k] is None:
                        raise Mismatch(f"event {i}: no {k} column in the recording")
                    if not close(float(got[k]), str(exp[k])):
                        raise Mismatch(f"event {i}: {k} = {got[k]!r} in the recording, {exp[k]} in JSON")
            summary.append(f"{len(events)} contact-loss events = JSON")
        else:
            summary.append(f"{len(events)} contact-loss events")
    return ", ".join(summary)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("rrd", help="the .rrd recording")
    p.add_argument("--csv", help="per-step CSV of the run (pantograph 0)")
    p.add_argument("--json", help="JSON summary of the run")
    p.add_argument("--nodes", type=int, help="number of wire nodes")
    args = p.parse_args()
    try:
        summary = check(args)
    except Mismatch as e:
        print(f"check_rrd: FAIL: {args.rrd}: {e}", file=sys.stderr)
        return 1
    print(f"check_rrd: OK: {args.rrd}: {summary}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
