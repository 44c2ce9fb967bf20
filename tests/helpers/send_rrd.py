#!/usr/bin/env python3
"""Streams a saved recording (with its layout) to a running viewer.

    python3 tests/helpers/send_rrd.py FILE.rrd --connect rerun+http://127.0.0.1:PORT/proxy

For tests/helpers/screenshot.py, which appends `--connect URL` to the
command it runs: a recording only saved (`vskye-viz sweep --save`) is
screenshot as `screenshot.py OUT.png -- python3 tests/helpers/send_rrd.py FILE.rrd`.
Needs `pip install rerun-sdk==0.36.3`.
"""

import sys

import rerun as rr


def main():
    argv = sys.argv[1:]
    if "--connect" not in argv or argv.index("--connect") + 1 >= len(argv):
        sys.exit("usage: send_rrd.py FILE.rrd --connect URL")
    url = argv[argv.index("--connect") + 1]
    path = argv[0]
    rr.init("vskye-viz")
    rr.connect_grpc(url)
    rr.log_file_from_path(path)
    # Disconnecting flushes what was sent.
    rr.disconnect()


if __name__ == "__main__":
    main()
