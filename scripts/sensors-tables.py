#!/usr/bin/env python3
"""Regenerates the "Flying on sensors" tables of docs/sensors.md.

Flies missions/paper-sensors.toml on the true state and on estimates for
seeds 1-3 (and seed 1 with the paper's filter), through the built binary
with --report, and prints the three Markdown tables.

    cargo build && python3 scripts/sensors-tables.py [path/to/vskye-viz]

With --turbulent first, the table of "Flying on sensors in turbulence"
instead: missions/paper-sensors-turbulent.toml, light and moderate, seeds
1-5, on the synthetic angle of attack and (the outcome before it) with
`[estimator.flow] synthetic_alpha = false`.

    python3 scripts/sensors-tables.py --turbulent [path/to/vskye-viz]
"""
import json
import math
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MISSION = os.path.join(ROOT, "missions", "paper-sensors.toml")
MODES = ["takeoff", "vtol", "transition", "fixed_wing", "back_transition", "landing"]
MODE_NAMES = {
    "takeoff": "take-off",
    "vtol": "VTOL",
    "transition": "transition",
    "fixed_wing": "fixed wing",
    "back_transition": "back-transition",
    "landing": "landing",
}


def fly(binary, seed, sensors=True, attitude=None):
    text = open(MISSION).read()
    text = re.sub(r"(?m)^seed\s*=.*$", f"seed = {seed}", text)
    if not sensors:
        text = re.sub(r"(?m)^enabled\s*=\s*true", "enabled = false", text, count=1)
    if attitude:
        text = re.sub(r'(?m)^attitude\s*=\s*"\w+"', f'attitude = "{attitude}"', text, count=1)
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "m.toml")
        open(path, "w").write(text)
        report = os.path.join(d, "r.json")
        subprocess.run([binary, path, "--fast", "--report", report],
                       check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return json.load(open(report))


def phase(r, kind):
    return next(p for p in r["phases"] if p["kind"] == kind)


def var(p, name):
    return next(v for v in p["variables"] if v["name"] == name)


def transition(r, back):
    t = [t for t in r["transitions"] if (t["strategy"] == "back_transition") == back]
    return t[0] if t else None


def row(r):
    fw = phase(r, "fixed_wing")
    tr, bt = transition(r, False), transition(r, True)
    alt = var(fw, "altitude")
    turns = [w["turn_s"] for w in r["waypoints"] if w.get("turn_s")]
    return {
        "outcome": f"{r['outcome']}, {r['sim_time_s']:.1f} s",
        "tr": (tr["altitude_loss_m"], tr["duration_s"], tr["lateral_deviation_m"]),
        "airspeed": var(fw, "airspeed")["max_abs_error"],
        "alt_rms": math.sqrt(alt["ise"] / (fw["end_s"] - fw["start_s"])),
        "turns": (min(turns), max(turns)) if turns else None,
        "bt": (bt["altitude_loss_m"], bt["duration_s"]) if bt else None,
        "touchdown": r["touchdowns"][0] if r["touchdowns"] else None,
        "hops": len(r["touchdowns"]) - 1,
        "land_x": var(phase(r, "land"), "x")["max_abs_error"],
    }


def fly_turbulent(binary, seed, level, synthetic):
    text = open(os.path.join(ROOT, "missions", "paper-sensors-turbulent.toml")).read()
    text = re.sub(r"(?m)^seed\s*=.*$", f"seed = {seed}", text)
    text = re.sub(r'(?m)^turbulence\s*=\s*"\w+"', f'turbulence = "{level}"', text, count=1)
    flag = "true" if synthetic else "false"
    text = text.replace("[estimator]\n", f"[estimator]\nflow.synthetic_alpha = {flag}\n", 1)
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "m.toml")
        open(path, "w").write(text)
        report = os.path.join(d, "r.json")
        subprocess.run([binary, path, "--report", report, "-q"],
                       check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return json.load(open(report))


def outcome(r):
    words = {"completed": "completed", "crashed": "crashed", "timed_out": "timed out"}
    return f"{words.get(r['outcome'], r['outcome'])} at {r['sim_time_s']:.0f} s"


def fw_alpha(r):
    e = next((x for x in r.get("estimation") or [] if x["mode"] == "fixed_wing"), None)
    if not e or e.get("alpha_rms_deg") is None:
        return "—"
    return f"{e['alpha_rms_deg']:.2f}° / {e['alpha_max_deg']:.1f}°"


def turbulent(binary):
    print("| air | seed | outcome | transition: height lost, duration | first fixed-wing phase flown "
          "| back-transition: height lost | touchdown | fixed-wing α error (RMS / worst) "
          "| on the ground-velocity α (before): outcome, α error |")
    print("|---|---|---|---|---|---|---|---|---|")
    for level in ("light", "moderate"):
        for seed in range(1, 6):
            r = fly_turbulent(binary, seed, level, True)
            old = fly_turbulent(binary, seed, level, False)
            tr = transition(r, False)
            bt = transition(r, True)
            fw = next((p for p in r["phases"] if p["kind"] == "fixed_wing"), None)
            cells = [
                level, str(seed), outcome(r),
                f"{tr['altitude_loss_m']:.2f} m, {tr['duration_s']:.2f} s" if tr and tr["duration_s"] else "—",
                f"{fw['end_s'] - fw['start_s']:.0f} s" if fw else "—",
                f"{bt['altitude_loss_m']:.2f} m" if bt else "—",
                f"{r['touchdowns'][0]:.2f} m/s" if r["touchdowns"] else "—",
                fw_alpha(r),
                f"{outcome(old)}, {fw_alpha(old)}",
            ]
            print("| " + " | ".join(cells) + " |", flush=True)


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--turbulent":
        del sys.argv[1]
        binary = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
            ROOT, "target", "debug", "vskye-viz")
        turbulent(binary)
        return
    binary = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        ROOT, "target", "debug", "vskye-viz")
    truth = row(fly(binary, 1, sensors=False))
    reports = [fly(binary, s) for s in (1, 2, 3)]
    est = [row(r) for r in reports]
    paper = fly(binary, 1, attitude="paper")

    print("| filter | take-off | VTOL legs | transition | result |")
    print("|---|---|---|---|---|")
    for name, r in (("`aided`", reports[0]), ("`paper`", paper)):
        e = {x["mode"]: x for x in r["estimation"]}
        cells = [f"{e[m]['attitude_rms_deg']:.1f}° / {e[m]['attitude_max_deg']:.1f}°"
                 if m in e else "—" for m in ("takeoff", "vtol", "transition")]
        print(f"| {name} | " + " | ".join(cells) + f" | {r['outcome']}, {r['sim_time_s']:.1f} s |")
    print()

    def seeds(f):
        return " / ".join(f(e) for e in est)

    print("| | true state | on estimates, seeds 1 / 2 / 3 |")
    print("|---|---|---|")
    print(f"| outcome | {truth['outcome']} | {seeds(lambda e: e['outcome'])} |")
    print(f"| touchdowns (1 = no hop) | {truth['hops'] + 1} | {seeds(lambda e: str(e['hops'] + 1))} |")
    print(f"| transition: altitude lost, duration | {truth['tr'][0]:.2f} m, {truth['tr'][1]:.2f} s | "
          f"{seeds(lambda e: format(e['tr'][0], '.2f'))} m, "
          f"{seeds(lambda e: format(e['tr'][1], '.2f'))} s |")
    print(f"| transition: lateral deviation | {truth['tr'][2]:.2f} m | "
          f"{seeds(lambda e: format(e['tr'][2], '.2f'))} m |")
    print(f"| circuit: airspeed max error | {truth['airspeed']:.2f} m/s | "
          f"{seeds(lambda e: format(e['airspeed'], '.2f'))} m/s |")
    print(f"| circuit: true altitude RMS error (√(ISE/T)) | {truth['alt_rms']:.2f} m | "
          f"{seeds(lambda e: format(e['alt_rms'], '.2f'))} m |")
    if truth["turns"] and all(e["turns"] for e in est):
        lo = min(e["turns"][0] for e in est)
        hi = max(e["turns"][1] for e in est)
        print(f"| circuit: turns onto each leg | {truth['turns'][0]:.1f}-{truth['turns'][1]:.1f} s | "
              f"{lo:.1f}-{hi:.1f} s |")
    if truth["bt"] and all(e["bt"] for e in est):
        print(f"| back-transition: altitude lost, duration | {truth['bt'][0]:.2f} m, {truth['bt'][1]:.2f} s | "
              f"{seeds(lambda e: format(e['bt'][0], '.2f'))} m, {seeds(lambda e: format(e['bt'][1], '.2f'))} s |")
    print(f"| landing: touchdown speed; largest true x error from the reference while descending | "
          f"{truth['touchdown']:.2f} m/s; {truth['land_x']:.2f} m | "
          f"{seeds(lambda e: format(e['touchdown'], '.2f'))} m/s; {seeds(lambda e: format(e['land_x'], '.1f'))} m |")
    print()

    print("| mode | steps | attitude ° | horizontal m | altitude m | velocity m/s | airspeed m/s (valid) | α ° |")
    print("|---|---|---|---|---|---|---|---|")
    for x in reports[0]["estimation"]:
        if x["mode"] not in MODES:
            continue
        air = ("—" if x["airspeed_rms_m_s"] is None
               else f"{x['airspeed_rms_m_s']:.3f} / {x['airspeed_max_m_s']:.2f}")
        alpha = ("—" if x.get("alpha_rms_deg") is None
                 else f"{x['alpha_rms_deg']:.2f} / {x['alpha_max_deg']:.2f}")
        print(f"| {MODE_NAMES[x['mode']]} | {x['steps']} | "
              f"{x['attitude_rms_deg']:.2f} / {x['attitude_max_deg']:.2f} | "
              f"{x['horizontal_rms_m']:.2f} / {x['horizontal_max_m']:.2f} | "
              f"{x['altitude_rms_m']:.2f} / {x['altitude_max_m']:.2f} | "
              f"{x['velocity_rms_m_s']:.2f} / {x['velocity_max_m_s']:.2f} | "
              f"{air} ({100 * x['airspeed_valid_fraction']:.0f} %) | {alpha} |")


if __name__ == "__main__":
    main()
