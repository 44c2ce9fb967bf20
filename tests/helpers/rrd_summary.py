#!/usr/bin/env python3
"""Reads a recording back with the real Rerun reader and prints a JSON summary.

    python3 tests/helpers/rrd_summary.py FILE.rrd

Used by tests/rrd.rs; needs `pip install rerun-sdk==0.36.3`. Exit status 3:
the reader is not installed (the tests then skip).

The summary:
  complete     the file has its footer: `RrdReader.store()` (which reads the
               footer's manifest) works. A file cut short has no footer.
  error        why it is not complete
  recordings   [{application_id, recording_id}]; blueprints: how many
  entities     {path: {rows, static_rows, components}}
  pose         /world/aircraft rows sorted by time: [[t_ns, x, y, z], ...]
  altitude     /plots/vtol/altitude instance 0 (h): [[t_ns, h], ...]
  events       /events text log: [[t_ns, level, text], ...]
  modes        /modes/flight_mode: [[t_ns, mode], ...]
  plot_rows    /plots/vtol/*, /plots/fixed_wing/* and /plots/estimate/*: [[t_ns, number of values], ...]
  corridor     static /plots/transition/* entities: {path: {positions, strips}}
               and `trim_points`: the positions of /plots/transition/trim/points
  flown        /plots/transition/flown/*: {path: [[t_ns, segments], ...]}
  wind_plot    /plots/aero/wind instances 0-2 (total N, E, D): [[t_ns, n, e, d], ...]
  wind_arrow   /world/wind arrows: [[t_ns, vx, vy, vz, ox, oy, oz], ...]
  mission_text /mission text document (static)
"""

import json
import sys
import warnings

# A file without its footer makes the reader warn; the summary reports it.
warnings.simplefilter("ignore")


def main():
    path = sys.argv[1]
    try:
        import pyarrow as pa
        import rerun
        import rerun.experimental as rrx
    except ImportError as e:
        print(json.dumps({"error": f"rerun-sdk not installed: {e}"}))
        sys.exit(3)

    out = {"rerun_version": rerun.__version__, "complete": False, "error": None}
    try:
        reader = rrx.RrdReader(path)
        out["recordings"] = [
            {"application_id": s.application_id, "recording_id": s.recording_id} for s in reader.recordings()
        ]
        out["blueprints"] = len(reader.blueprints())
    except Exception as e:  # noqa: BLE001 - report whatever the reader says
        out["error"] = f"{type(e).__name__}: {e}"
        print(json.dumps(out))
        return
    try:
        chunks = reader.store().stream().to_chunks()
        out["complete"] = True
    except Exception as e:  # noqa: BLE001
        out["error"] = f"{type(e).__name__}: {e}"
        try:
            chunks = reader.stream().to_chunks()
        except Exception as e2:  # noqa: BLE001
            out["error"] += f"; scan: {type(e2).__name__}: {e2}"
            chunks = []

    def times(rb):
        return rb.column("sim_time").cast(pa.int64()).to_pylist()

    entities = {}
    pose, altitude, events, modes = [], [], [], []
    plot_rows, corridor, flown = {}, {}, {}
    wind_plot, wind_arrow, mission_text = [], [], None
    for c in chunks:
        e = entities.setdefault(c.entity_path, {"rows": 0, "static_rows": 0, "components": set()})
        rb = c.to_record_batch()
        if c.is_static:
            e["static_rows"] += c.num_rows
        else:
            e["rows"] += c.num_rows
        for name in rb.column_names:
            if not name.startswith("rerun.") and name != "sim_time":
                e["components"].add(name)
        path = c.entity_path
        if c.is_static:
            if path.startswith("/plots/transition/"):
                d = corridor.setdefault(path, {"positions": 0, "strips": 0})
                if "Points2D:positions" in rb.column_names:
                    pos = rb.column("Points2D:positions").to_pylist()[-1] or []
                    d["positions"] = len(pos)
                    if path == "/plots/transition/trim/points":
                        corridor["trim_points"] = pos
                if "LineStrips2D:strips" in rb.column_names:
                    d["strips"] = len(rb.column("LineStrips2D:strips").to_pylist()[-1] or [])
            if c.entity_path == "/mission" and "TextDocument:text" in rb.column_names:
                mission_text = rb.column("TextDocument:text").to_pylist()[-1][0]
            continue
        if path.startswith(("/plots/vtol/", "/plots/fixed_wing/", "/plots/estimate/")):
            if "Scalars:scalars" in rb.column_names:
                rows = plot_rows.setdefault(path, [])
                for t, v in zip(times(rb), rb.column("Scalars:scalars").to_pylist()):
                    rows.append([t, len(v or [])])
        if path.startswith("/plots/transition/flown/") and "LineStrips2D:strips" in rb.column_names:
            rows = flown.setdefault(path, [])
            for t, v in zip(times(rb), rb.column("LineStrips2D:strips").to_pylist()):
                rows.append([t, len(v or [])])
        if c.entity_path == "/world/aircraft" and "Transform3D:translation" in rb.column_names:
            for t, tr in zip(times(rb), rb.column("Transform3D:translation").to_pylist()):
                if tr:
                    pose.append([t, *tr[0]])
        elif c.entity_path == "/plots/vtol/altitude":
            for t, v in zip(times(rb), rb.column("Scalars:scalars").to_pylist()):
                if v:
                    altitude.append([t, v[0]])
        elif c.entity_path == "/plots/aero/wind":
            for t, v in zip(times(rb), rb.column("Scalars:scalars").to_pylist()):
                if v:
                    wind_plot.append([t, *v[:3]])
        elif c.entity_path == "/world/wind" and "Arrows3D:vectors" in rb.column_names:
            vec = rb.column("Arrows3D:vectors").to_pylist()
            org = rb.column("Arrows3D:origins").to_pylist()
            for t, v, o in zip(times(rb), vec, org):
                if v and o:
                    wind_arrow.append([t, *v[0], *o[0]])
        elif c.entity_path == "/events" and "TextLog:text" in rb.column_names:
            levels = rb.column("TextLog:level").to_pylist() if "TextLog:level" in rb.column_names else None
            for i, (t, txt) in enumerate(zip(times(rb), rb.column("TextLog:text").to_pylist())):
                lvl = levels[i][0] if levels and levels[i] else None
                events.append([t, lvl, txt[0] if txt else None])
        elif c.entity_path == "/modes/flight_mode" and "StateChange:state" in rb.column_names:
            for t, st in zip(times(rb), rb.column("StateChange:state").to_pylist()):
                modes.append([t, st[0] if st else None])
    for e in entities.values():
        e["components"] = sorted(e["components"])
    out["entities"] = entities
    out["pose"] = sorted(pose)
    out["altitude"] = sorted(altitude)
    out["events"] = sorted(events, key=lambda e: e[0])
    out["modes"] = sorted(modes)
    out["plot_rows"] = {k: sorted(v) for k, v in plot_rows.items()}
    out["corridor"] = corridor
    out["flown"] = {k: sorted(v) for k, v in flown.items()}
    out["wind_plot"] = sorted(wind_plot)
    out["wind_arrow"] = sorted(wind_arrow)
    out["mission_text"] = mission_text
    print(json.dumps(out))


if __name__ == "__main__":
    main()
