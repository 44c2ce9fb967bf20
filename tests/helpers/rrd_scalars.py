#!/usr/bin/env python3
"""Prints the rows of one plot (a `Scalars` entity) of a recording as JSON,
read back with the real Rerun reader.

    python3 tests/helpers/rrd_scalars.py FILE.rrd ENTITY

(ENTITY as written or without its escapes: `/flights/a=b/...`.)

Used by tests/rrd.rs; needs `pip install rerun-sdk==0.36.3`. Exit status 3:
the reader is not installed. The output: [[t_ns, [value, ...]], ...] sorted
by time, an empty list for a row that breaks the line; for a text
document (`TextDocument`), [[t_ns or null when static, text], ...]; for
3D boxes (`Boxes3D`, the fault marker), [[t_ns, [label, ...]], ...], an
empty list where they are cleared.
"""

import json
import sys
import warnings

warnings.simplefilter("ignore")


def main():
    try:
        import pyarrow as pa
        import rerun.experimental as rrx
    except ImportError as e:
        print(json.dumps({"error": f"rerun-sdk not installed: {e}"}))
        sys.exit(3)
    path, entity = sys.argv[1], sys.argv[2]
    rows = []
    for c in rrx.RrdReader(path).store().stream().to_chunks():
        # Compared without the escapes of special characters (`\=`).
        if c.entity_path.replace("\\", "") != entity.replace("\\", ""):
            continue
        rb = c.to_record_batch()
        if "TextDocument:text" in rb.column_names:
            t = rb.column("sim_time").cast(pa.int64()).to_pylist() if "sim_time" in rb.column_names else None
            for k, v in enumerate(rb.column("TextDocument:text").to_pylist()):
                rows.append([t[k] if t else None, (v or [""])[0]])
            continue
        if not c.is_static and "Boxes3D:half_sizes" in rb.column_names:
            # A marker box: its labels ([] when cleared).
            t = rb.column("sim_time").cast(pa.int64()).to_pylist()
            labels = rb.column("Boxes3D:labels").to_pylist() if "Boxes3D:labels" in rb.column_names else None
            for k in range(rb.num_rows):
                rows.append([t[k], (labels[k] if labels else None) or []])
            continue
        if c.is_static or "Scalars:scalars" not in rb.column_names:
            continue
        t = rb.column("sim_time").cast(pa.int64()).to_pylist()
        for k, v in enumerate(rb.column("Scalars:scalars").to_pylist()):
            rows.append([t[k], [x if x == x else None for x in (v or [])]])
    rows.sort(key=lambda r: -1 if r[0] is None else r[0])
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
