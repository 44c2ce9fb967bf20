#!/usr/bin/env python3
"""Screenshot of a flight in a headless Rerun viewer (rerun-sdk==0.36.3).

    python3 tests/helpers/screenshot.py OUT.png [--port 9877] [--wait 12] [--size 1600x1000] -- vskye-viz ARGS...

Starts a headless viewer, runs the command with `--connect rerun+http://127.0.0.1:PORT/proxy`
appended, waits until it has finished and the viewer's start-up notices have faded,
then saves a screenshot of the whole viewer. Needs a Vulkan driver (on Debian/Ubuntu:
`apt-get install -y mesa-vulkan-drivers libvulkan1`).
"""

import argparse
import os
import subprocess
import sys
import time

os.environ.setdefault("WGPU_BACKEND", "vulkan")

import rerun.experimental as rrx  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--port", type=int, default=9877)
    ap.add_argument("--wait", type=float, default=12.0, help="seconds after the flight before the screenshot")
    ap.add_argument("--size", default="1600x1000")
    ap.add_argument(
        "--view-2d",
        metavar="ORIGIN",
        help="after the flight, show only a 2D view of ORIGIN (e.g. /plots/transition, the corridor)",
    )
    argv = sys.argv[1:]
    if "--" not in argv:
        sys.exit("give the vskye-viz command after --")
    cut = argv.index("--")
    a = ap.parse_args(argv[:cut])
    cmd = argv[cut + 1 :]
    if not cmd:
        sys.exit("give the vskye-viz command after --")
    url = f"rerun+http://127.0.0.1:{a.port}/proxy"
    w, h = a.size.split("x")
    # The headless viewer takes its window size from the command line of `rerun`.
    # The viewer binary itself (the `rerun` on PATH is a launcher that runs it
    # as a child), so that stopping it at the end stops the viewer.
    import rerun_cli

    exe = os.path.join(os.path.dirname(rerun_cli.__file__), "rerun")
    if not os.path.exists(exe):
        exe = "rerun"
    viewer = subprocess.Popen(
        [exe, "--headless", "--window-size", a.size, "--port", str(a.port), "--hide-welcome-screen"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        client = None
        for _ in range(100):
            try:
                client = rrx.ViewerClient.connect(url)
                break
            except Exception:
                time.sleep(0.2)
        time.sleep(2.0)
        start = time.time()
        saved = os.path.abspath(a.out) + ".rrd"
        extra = ["--save", saved] if a.view_2d else []
        subprocess.run(cmd + ["--connect", url] + extra, check=True)
        time.sleep(max(0.0, a.wait - (time.time() - start)) + 2.0)
        if a.view_2d:
            import rerun as rr
            import rerun.blueprint as rrb

            # The flight's own recording id, so that the viewer stays on it.
            rid = rrx.RrdReader(saved).recordings()[0].recording_id
            os.remove(saved)
            rec = rr.RecordingStream("vskye-viz", recording_id=rid)
            rec.connect_grpc(url)
            rec.send_blueprint(
                rrb.Blueprint(
                    rrb.Spatial2DView(
                        origin=a.view_2d,
                        contents="$origin/**",
                        visual_bounds=rrb.VisualBounds2D(x_range=[-14, 186], y_range=[-95, 100]),
                    ),
                    collapse_panels=True,
                ),
                make_active=True,
            )
            rec.flush()
            time.sleep(5.0)
        client = client or rrx.ViewerClient.connect(url)
        client.save_screenshot(os.path.abspath(a.out))
        for _ in range(50):
            if os.path.exists(a.out) and os.path.getsize(a.out) > 0:
                break
            time.sleep(0.2)
        print(f"wrote {a.out} ({w}x{h})")
    finally:
        viewer.terminate()
        try:
            viewer.wait(10)
        except subprocess.TimeoutExpired:
            viewer.kill()


if __name__ == "__main__":
    main()
