#!/usr/bin/env python3
"""Flies missions in light / moderate / severe Dryden turbulence against calm
and prints the turbulence tables of docs/atmosphere.md (markdown rows).

    python3 scripts/turbulence-table.py [BINARY] [--seeds N]

BINARY defaults to target/debug/vskye-viz. Each flight is a copy of the
mission with `seed = N` and `[wind] turbulence = "LEVEL"` added (mean air
calm, no gusts), flown with `--fast --report`; figures are the median
(range) over seeds 1..N (calm: one flight, it has no random process).
"""
import collections
import json
import os
import statistics
import subprocess
import sys
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LEVELS = ["calm", "light", "moderate", "severe"]


def fly(binary, tmp, mission, level, seed):
    src = f"seed = {seed}\n" + open(os.path.join(REPO, "missions", mission + ".toml")).read()
    if level != "calm":
        src += f'\n[wind]\nturbulence = "{level}"\n'
    path = os.path.join(tmp, f"{mission}-{level}-{seed}.toml")
    open(path, "w").write(src)
    report = path[:-5] + ".json"
    subprocess.run([binary, path, "--fast", "--quiet", "--report", report], capture_output=True)
    r = json.load(open(report))

    def ise(kind, name):
        for ph in r["phases"]:
            if ph["kind"] == kind:
                for v in ph["variables"]:
                    if v["name"] == name:
                        return v["ise"]
        return None

    tr = r["transitions"]
    vtol = "setpoints" if mission == "vtol-steps" else "vtol"
    return {
        "outcome": r["outcome"],
        "alt_lost": tr[0]["altitude_loss_m"] if tr and tr[0]["completed_s"] is not None else None,
        "wp": sum(1 for w in r["waypoints"] if w["reached_s"] is not None),
        "touchdown": max(r["touchdowns"]) if r["touchdowns"] else None,
        "x": ise(vtol, "x"),
        "y": ise(vtol, "y"),
        "alt": ise(vtol, "altitude"),
        "fw_alt": ise("fixed_wing", "altitude"),
    }


def fmt(vals, p=2):
    v = [x for x in vals if x is not None]
    if not v:
        return "—"
    g = lambda x: f"{x:,.{p}f}".replace(",", " ")
    if min(v) == max(v):
        return g(v[0])
    return f"{g(statistics.median(v))} ({g(min(v))}–{g(max(v))})"


def outcome(runs):
    c = collections.Counter(r["outcome"] for r in runs)
    return ", ".join(f"{n} {o}" if len(runs) > 1 else o for o, n in c.items())


def main():
    args = sys.argv[1:]
    seeds = 5
    if "--seeds" in args:
        i = args.index("--seeds")
        seeds = int(args[i + 1])
        del args[i : i + 2]
    binary = args[0] if args else os.path.join(REPO, "target", "debug", "vskye-viz")
    with tempfile.TemporaryDirectory() as tmp:
        for mission in ["paper", "vtol-steps", "fixed-wing-circuit"]:
            print(f"\n{mission}")
            for level in LEVELS:
                runs = [fly(binary, tmp, mission, level, s) for s in ([1] if level == "calm" else range(1, seeds + 1))]
                col = lambda k, p=2: fmt([r[k] for r in runs], p)
                if mission == "paper":
                    cells = [col("alt_lost"), f'{col("x", 1)} / {col("y", 1)}', col("alt", 3), col("fw_alt", 0), col("wp", 0)]
                elif mission == "vtol-steps":
                    cells = [col("x", 1), col("y", 1), col("alt")]
                else:
                    cells = [col("alt_lost"), col("fw_alt", 0), col("touchdown")]
                print("| " + " | ".join([level, outcome(runs)] + cells) + " |", flush=True)


if __name__ == "__main__":
    main()
