#!/usr/bin/env python3
"""Reads the layout (blueprint) stores of a recording back with the real Rerun
reader and prints them as JSON.

    python3 tests/helpers/rrd_blueprint.py FILE.rrd

Used by tests/rrd.rs; needs `pip install rerun-sdk==0.36.3`. Exit status 3:
the reader is not installed (the tests then skip).

The output: [{"recording_id": ..., "entities": {path: {component: [value, ...]}}}]
with one entry per blueprint store, every row's value of every component in
the order of the blueprint timeline (e.g. `/view/<id>` ->
`ViewBlueprint:space_origin`, `/view/<id>/EyeControls3D` ->
`EyeControls3D:tracking_entity`, `/container/<id>` ->
`ContainerBlueprint:active_tab`).
"""

import json
import sys
import warnings

warnings.simplefilter("ignore")


def main():
    try:
        import rerun.experimental as rrx
    except ImportError as e:
        print(json.dumps({"error": f"rerun-sdk not installed: {e}"}))
        sys.exit(3)
    reader = rrx.RrdReader(sys.argv[1])
    out = []
    for store in reader.blueprints():
        rows = {}
        for c in reader.stream(store=store).to_chunks():
            rb = c.to_record_batch()
            t = rb.column("blueprint").cast("int64").to_pylist() if "blueprint" in rb.column_names else None
            ent = rows.setdefault(c.entity_path, {})
            for name in rb.column_names:
                if name.startswith("rerun.") or name in ("blueprint", "log_time"):
                    continue
                for k, v in enumerate(rb.column(name).to_pylist()):
                    ent.setdefault(name, []).append(((t[k] if t else -1), v))
        entities = {
            path: {name: [v for _, v in sorted(vals, key=lambda x: x[0])] for name, vals in comps.items()}
            for path, comps in rows.items()
        }
        out.append({"recording_id": store.recording_id, "entities": entities})
    print(json.dumps(out, default=str))


if __name__ == "__main__":
    main()
