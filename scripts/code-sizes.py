#!/usr/bin/env python3
"""Sizes the redesign issues' bounds (issue 18: 500 and 120): lines of non-test code per file of
src/ (every line before the file's `#[cfg(test)]` module, comments and
blank lines included, as issue 13 counted them) and lines per fn (from
the `fn` line to its closing brace at the same indent).
Prints the files over --file-max and the fns over --fn-max; exits 1 if any."""
import argparse, pathlib, re, sys

ap = argparse.ArgumentParser()
ap.add_argument("src", nargs="?", default="src")
ap.add_argument("--file-max", type=int, default=500)
ap.add_argument("--fn-max", type=int, default=120)
a = ap.parse_args()

bad = 0
fn_re = re.compile(r"^(\s*)(pub(\([^)]*\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?fn\s+(\w+)")
for p in sorted(pathlib.Path(a.src).rglob("*.rs")):
    lines = p.read_text().splitlines()
    # Non-test code: stop at the first `#[cfg(test)]` at column 0.
    end = next((i for i, l in enumerate(lines) if l.startswith("#[cfg(test)]")), len(lines))
    if end > a.file_max:
        print(f"file {p}: {end} non-test lines")
        bad += 1
    for i, l in enumerate(lines[:end]):
        m = fn_re.match(l)
        if not m or l.rstrip().endswith(";"):
            continue
        ind = m.group(1)
        for j in range(i + 1, end):
            if lines[j].startswith(ind + "}") and not lines[j].startswith(ind + "} "):
                n = j - i + 1
                if n > a.fn_max:
                    print(f"fn {p}:{i+1} {m.group(7)}: {n} lines")
                    bad += 1
                break
sys.exit(1 if bad else 0)
