#!/usr/bin/env python3
"""Top-level module import graph of src/ from `crate::` paths in non-test code; prints any cycle.

Why: issue 13 asks for no import cycle between the top-level modules of src/.
Test modules (`#[cfg(test)] mod ... { ... }` to the end of the file) are ignored.
"""
import os
import re
import sys

SRC = sys.argv[1] if len(sys.argv) > 1 else "src"


def top_module(path):
    rel = os.path.relpath(path, SRC)
    head = rel.split(os.sep)[0]
    return head[:-3] if head.endswith(".rs") else head


def non_test(text):
    m = re.search(r"^\s*#\[cfg\(test\)\]\s*\n\s*(pub(\(\w+\))? )?mod \w+ \{", text, re.M)
    return text[: m.start()] if m else text


def crate_refs(text):
    """Top-level names reached by `crate::name` or `use crate::{a, b::c}`."""
    text = re.sub(r"//[^\n]*", "", text)
    refs = set(re.findall(r"crate::(\w+)", text))
    for group in re.findall(r"crate::\{([^;]*)\}", text, re.S):
        depth, name, names = 0, "", []
        for ch in group:
            if ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
            elif ch == "," and depth == 0:
                names.append(name)
                name = ""
                continue
            if depth == 0:
                name += ch
        names.append(name)
        for n in names:
            n = n.strip().split("::")[0].strip()
            if re.fullmatch(r"\w+", n):
                refs.add(n)
    return refs


graph = {}
for root, _, files in os.walk(SRC):
    for f in files:
        if not f.endswith(".rs"):
            continue
        p = os.path.join(root, f)
        mod = top_module(p)
        if mod in ("lib", "main"):
            continue
        with open(p) as fh:
            refs = crate_refs(non_test(fh.read()))
        graph.setdefault(mod, set()).update(r for r in refs if r != mod)

# Tarjan's strongly connected components
index, low, stack, on, sccs, counter = {}, {}, [], set(), [], [0]


def visit(v):
    index[v] = low[v] = counter[0]
    counter[0] += 1
    stack.append(v)
    on.add(v)
    for w in sorted(graph.get(v, ())):
        if w not in graph:
            continue
        if w not in index:
            visit(w)
            low[v] = min(low[v], low[w])
        elif w in on:
            low[v] = min(low[v], index[w])
    if low[v] == index[v]:
        comp = []
        while True:
            w = stack.pop()
            on.discard(w)
            comp.append(w)
            if w == v:
                break
        if len(comp) > 1:
            sccs.append(sorted(comp))


sys.setrecursionlimit(10000)
for v in sorted(graph):
    if v not in index:
        visit(v)
print(f"{len(graph)} top-level modules")
if not sccs:
    print("no import cycle")
for comp in sccs:
    print("cycle:", " <-> ".join(comp))
    for a in comp:
        print(f"  {a} -> {', '.join(sorted(graph[a] & set(comp)))}")
sys.exit(1 if sccs else 0)
