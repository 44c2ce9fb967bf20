#!/usr/bin/env python3
"""Generates the V-Skye 3D models used by the Rerun logger (pure standard library).

    python3 assets/make_model.py        # writes assets/vskye.glb and assets/rotor.glb

Both models are in the aircraft's body axes, FRD (x toward the nose, y toward
the right wing tip, z toward the belly), metres. The logger embeds the files
with `include_bytes!`, so re-run this script and rebuild after a change.

vskye.glb (origin at the centre of gravity):
  - the triangular flying wing: span 1.2 m, root chord 0.5 m, apex (nose)
    0.225 m ahead of the CG, straight trailing edge 0.275 m behind it; a
    symmetric section about 3 cm thick at the root (at most 12 % of the local
    chord toward the tips); top (z < 0) and belly (z > 0) in two shades so the
    two sides are told apart;
  - the two rotor pods on the trailing edge at y = +-0.35 m;
  - navigation lights: red on the left tip, green on the right tip.

rotor.glb (origin at the hub, body (-0.275, +-0.35, 0); rotor axes = body axes
rotated about y by the tilt angle, so the rotor axis is +x):
  - the motor bell and a two-blade 8 in (0.2 m) propeller behind the hub, in
    the plane x = PROP_X.
"""

import json
import math
import os
import struct

SPAN = 1.2
ROOT_CHORD = 0.5
X_APEX = 0.225  # apex ahead of the CG
X_TE = X_APEX - ROOT_CHORD  # trailing edge, -0.275
T_ROOT = 0.03  # section thickness at the root
Y_ROTOR = 0.35
PROP_X = -0.045  # propeller plane, rotor axes (behind the hub)
PROP_R = 0.1


def naca_half_thickness(s):
    """NACA 00xx half-thickness for unit thickness at chord fraction s."""
    return 5 * (0.2969 * math.sqrt(s) - 0.1260 * s - 0.3516 * s**2 + 0.2843 * s**3 - 0.1036 * s**4)


class Mesh:
    def __init__(self):
        self.prims = []  # (positions, normals, indices, material)

    def add(self, pos, idx, material, normals=None):
        if normals is None:
            normals = vertex_normals(pos, idx)
        self.prims.append((pos, normals, idx, material))


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a):
    n = math.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2)
    return (a[0] / n, a[1] / n, a[2] / n) if n > 1e-12 else (0.0, 0.0, -1.0)


def vertex_normals(pos, idx):
    acc = [[0.0, 0.0, 0.0] for _ in pos]
    for i in range(0, len(idx), 3):
        a, b, c = idx[i], idx[i + 1], idx[i + 2]
        n = cross(sub(pos[b], pos[a]), sub(pos[c], pos[a]))
        for k in (a, b, c):
            for j in range(3):
                acc[k][j] += n[j]
    return [norm(tuple(v)) for v in acc]


def wing(mesh):
    """Upper and lower surfaces on a (span x chord) grid, cosine chord spacing."""
    ns, nc = 29, 17
    ys = [-SPAN / 2 + SPAN * j / (ns - 1) for j in range(ns)]
    ss = [0.5 * (1 - math.cos(math.pi * i / (nc - 1))) for i in range(nc)]
    for side in (-1.0, 1.0):  # -1: top (z < 0), +1: belly
        pos = []
        for y in ys:
            chord = max(ROOT_CHORD * (1 - abs(y) / (SPAN / 2)), 1e-4)
            t = min(T_ROOT, 0.12 * chord)
            x_le = X_TE + chord
            for s in ss:
                z = side * t * naca_half_thickness(s)
                pos.append((x_le - s * chord, y, z))
        idx = []
        for j in range(ns - 1):
            for i in range(nc - 1):
                a = j * nc + i
                b = a + 1
                c = a + nc
                d = c + 1
                # Winding so that normals point away from the mid-plane.
                if side < 0:
                    idx += [a, c, b, b, c, d]
                else:
                    idx += [a, b, c, b, d, c]
        mesh.add(pos, idx, "top" if side < 0 else "belly")
    # Trailing-edge strip closing the blunt trailing edge of the NACA section.
    pos, idx = [], []
    for j, y in enumerate(ys):
        chord = max(ROOT_CHORD * (1 - abs(y) / (SPAN / 2)), 1e-4)
        t = min(T_ROOT, 0.12 * chord)
        h = t * naca_half_thickness(1.0)
        pos += [(X_TE, y, -h), (X_TE, y, h)]
    for j in range(ns - 1):
        a = 2 * j
        idx += [a, a + 2, a + 1, a + 1, a + 2, a + 3]
    mesh.add(pos, idx, "belly")


def solid_of_revolution(axis_x, profile, y0, z0, n=20, x_axis=True):
    """Surface of revolution about a line parallel to x through (y0, z0).

    profile: list of (x, r) from front to back.
    """
    pos, idx = [], []
    for x, r in profile:
        for k in range(n):
            a = 2 * math.pi * k / n
            pos.append((x, y0 + r * math.cos(a), z0 + r * math.sin(a)))
    for i in range(len(profile) - 1):
        for k in range(n):
            a = i * n + k
            b = i * n + (k + 1) % n
            c = a + n
            d = b + n
            idx += [a, b, c, b, d, c]
    # Caps.
    for i, sign in ((0, 1), (len(profile) - 1, -1)):
        x, r = profile[i]
        if r <= 1e-6:
            continue
        centre = len(pos)
        pos.append((x, y0, z0))
        for k in range(n):
            a = i * n + k
            b = i * n + (k + 1) % n
            idx += [centre, b, a] if sign > 0 else [centre, a, b]
    return pos, idx


def pods(mesh):
    # Nacelle from mid-chord of the local section back to the hub, slightly below the wing.
    profile = [(-0.17, 0.0), (-0.18, 0.010), (-0.20, 0.016), (-0.24, 0.017), (-0.262, 0.015), (-0.268, 0.0)]
    for y in (-Y_ROTOR, Y_ROTOR):
        pos, idx = solid_of_revolution(0, profile, y, 0.0)
        mesh.add(pos, idx, "pod")


def nav_lights(mesh):
    for y, mat in ((-SPAN / 2 + 0.012, "nav_red"), (SPAN / 2 - 0.012, "nav_green")):
        x = X_TE + 0.008
        profile = [(x + 0.012, 0.0), (x + 0.006, 0.006), (x - 0.006, 0.006), (x - 0.008, 0.0)]
        pos, idx = solid_of_revolution(0, profile, y, 0.0, n=12)
        mesh.add(pos, idx, mat)


def rotor(mesh):
    # Motor bell along the rotor axis, from the hub back to the propeller.
    profile = [(0.008, 0.0), (0.006, 0.012), (-0.03, 0.014), (-0.04, 0.010), (-0.05, 0.004), (-0.052, 0.0)]
    pos, idx = solid_of_revolution(0, profile, 0.0, 0.0, n=24)
    mesh.add(pos, idx, "motor")
    # Two blades in the propeller plane (x = PROP_X): tapered, slightly twisted slabs.
    for sign in (1.0, -1.0):
        pos, idx = [], []
        nseg = 10
        for i in range(nseg + 1):
            r = 0.012 + (PROP_R - 0.012) * i / nseg
            w = 0.012 * (1 - 0.55 * i / nseg) + 0.004
            twist = math.radians(25 - 15 * i / nseg)
            dx, dz = -math.sin(twist) * w / 2, math.cos(twist) * w / 2
            y = sign * r
            th = 0.002
            pos += [
                (PROP_X + dx - th, y, dz),
                (PROP_X - dx - th, y, -dz),
                (PROP_X + dx + th, y, dz),
                (PROP_X - dx + th, y, -dz),
            ]
        for i in range(nseg):
            a = 4 * i
            n = a + 4
            for q in ((0, 1), (2, 3)):
                p0, p1 = a + q[0], a + q[1]
                idx += [p0, n + q[0], p1, p1, n + q[0], n + q[1]]
            idx += [a, a + 2, n, a + 2, n + 2, n]
            idx += [a + 1, n + 1, a + 3, a + 3, n + 1, n + 3]
        mesh.add(pos, idx, "prop")


MATERIALS = {
    "top": (0.62, 0.70, 0.82, 1.0),
    "belly": (0.93, 0.93, 0.90, 1.0),
    "pod": (0.25, 0.26, 0.28, 1.0),
    "nav_red": (0.95, 0.10, 0.10, 1.0),
    "nav_green": (0.10, 0.85, 0.20, 1.0),
    "motor": (0.18, 0.18, 0.20, 1.0),
    "prop": (0.08, 0.08, 0.08, 1.0),
}


def write_glb(mesh, path, name):
    bin_data = bytearray()
    accessors, views, prims = [], [], []
    mat_names = sorted({p[3] for p in mesh.prims})
    for pos, nrm, idx, mat in mesh.prims:
        # positions
        off = len(bin_data)
        for p in pos:
            bin_data += struct.pack("<3f", *p)
        views.append({"buffer": 0, "byteOffset": off, "byteLength": len(bin_data) - off, "target": 34962})
        mins = [min(p[k] for p in pos) for k in range(3)]
        maxs = [max(p[k] for p in pos) for k in range(3)]
        accessors.append(
            {"bufferView": len(views) - 1, "componentType": 5126, "count": len(pos), "type": "VEC3", "min": mins, "max": maxs}
        )
        pos_acc = len(accessors) - 1
        off = len(bin_data)
        for n in nrm:
            bin_data += struct.pack("<3f", *n)
        views.append({"buffer": 0, "byteOffset": off, "byteLength": len(bin_data) - off, "target": 34962})
        accessors.append({"bufferView": len(views) - 1, "componentType": 5126, "count": len(nrm), "type": "VEC3"})
        nrm_acc = len(accessors) - 1
        off = len(bin_data)
        small = len(pos) < 65536
        for i in idx:
            bin_data += struct.pack("<H" if small else "<I", i)
        views.append({"buffer": 0, "byteOffset": off, "byteLength": len(bin_data) - off, "target": 34963})
        accessors.append(
            {"bufferView": len(views) - 1, "componentType": 5123 if small else 5125, "count": len(idx), "type": "SCALAR"}
        )
        prims.append(
            {
                "attributes": {"POSITION": pos_acc, "NORMAL": nrm_acc},
                "indices": len(accessors) - 1,
                "material": mat_names.index(mat),
            }
        )
        while len(bin_data) % 4:
            bin_data += b"\0"
    gltf = {
        "asset": {"version": "2.0", "generator": "vskye-viz assets/make_model.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": name}],
        "meshes": [{"name": name, "primitives": prims}],
        "materials": [
            {
                "name": m,
                "pbrMetallicRoughness": {"baseColorFactor": list(MATERIALS[m]), "metallicFactor": 0.0, "roughnessFactor": 0.7},
                "doubleSided": True,
            }
            for m in mat_names
        ],
        "buffers": [{"byteLength": len(bin_data)}],
        "bufferViews": views,
        "accessors": accessors,
    }
    js = json.dumps(gltf, separators=(",", ":")).encode()
    while len(js) % 4:
        js += b" "
    total = 12 + 8 + len(js) + 8 + len(bin_data)
    with open(path, "wb") as f:
        f.write(struct.pack("<4sII", b"glTF", 2, total))
        f.write(struct.pack("<I4s", len(js), b"JSON"))
        f.write(js)
        f.write(struct.pack("<I4s", len(bin_data), b"BIN\0"))
        f.write(bin_data)
    print(f"wrote {path}: {total} bytes, {sum(len(p[2]) // 3 for p in mesh.prims)} triangles")


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    m = Mesh()
    wing(m)
    pods(m)
    nav_lights(m)
    write_glb(m, os.path.join(here, "vskye.glb"), "V-Skye")
    r = Mesh()
    rotor(r)
    write_glb(r, os.path.join(here, "rotor.glb"), "rotor")


if __name__ == "__main__":
    main()
