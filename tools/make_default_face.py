#!/usr/bin/env python3
"""Derives Visage's embedded default face from the CC0 MakeHuman hm08 base mesh.

    python3 tools/make_default_face.py ../shared/assets/makehuman assets/default_face.obj

Keeps the head and neck of the `body` group (so no eyeballs, teeth, tongue, eyelashes or
helper geometry; the body's eye sockets are closed surfaces, so no hole is left), cuts
it with a plane below the neck (new vertices on the cut edges, so the border is one
clean planar loop, not a jagged vertex selection), and triangulates the quads. The output keeps
MakeHuman's unit, decimetres. Pure Python, no dependencies.
"""

import json
import math
import sys
from pathlib import Path

CUT_Y = 6.15  # decimetres: below the chin, across the lower neck


def load(base):
    positions, uvs, faces, group = [], [], [], None
    for line in open(base / "base.obj"):
        if line.startswith("v "):
            positions.append(tuple(float(x) for x in line.split()[1:4]))
        elif line.startswith("vt "):
            uvs.append(tuple(float(x) for x in line.split()[1:3]))
        elif line.startswith("g "):
            group = line.split()[1]
        elif line.startswith("f ") and group == "body":
            corners = []
            for token in line.split()[1:]:
                parts = token.split("/")
                corners.append((int(parts[0]) - 1, int(parts[1]) - 1))
            faces.append(corners)
    return positions, uvs, faces


def clip(positions, uvs, faces):
    """Keeps the part of every face above the cut plane, sharing edge intersections."""
    out_pos = list(positions)
    out_uv = list(uvs)
    cut_vertex, cut_uv = {}, {}

    def above(v):
        return positions[v][1] - CUT_Y

    def intersect(a, b):
        (va, ta), (vb, tb) = a, b
        key = (min(va, vb), max(va, vb))
        # Always measured from the lower index, so both faces of an edge agree.
        lo, hi = key
        t = above(lo) / (above(lo) - above(hi))
        if key not in cut_vertex:
            pa, pb = positions[lo], positions[hi]
            out_pos.append(tuple(pa[i] + t * (pb[i] - pa[i]) for i in range(3)))
            cut_vertex[key] = len(out_pos) - 1
        uv_key = (key, ta, tb) if va == lo else (key, tb, ta)
        if uv_key not in cut_uv:
            ua, ub = (uvs[ta], uvs[tb]) if va == lo else (uvs[tb], uvs[ta])
            out_uv.append(tuple(ua[i] + t * (ub[i] - ua[i]) for i in range(2)))
            cut_uv[uv_key] = len(out_uv) - 1
        return (cut_vertex[key], cut_uv[uv_key])

    kept = []
    for face in faces:
        inside = [above(v) >= 0 for v, _ in face]
        if all(inside):
            kept.append(face)
            continue
        if not any(inside):
            continue
        polygon = []
        for i, corner in enumerate(face):
            nxt = face[(i + 1) % len(face)]
            if inside[i]:
                polygon.append(corner)
            if inside[i] != inside[(i + 1) % len(face)]:
                polygon.append(intersect(corner, nxt))
        if len(polygon) >= 3:
            kept.append(polygon)
    return out_pos, out_uv, kept


def boundary_loops(faces):
    """Directed boundary edges chained into loops of (vertex, uv) corners; used to
    check that the cut leaves exactly one border."""
    count = {}
    for face in faces:
        for i, (v, _) in enumerate(face):
            w = face[(i + 1) % len(face)][0]
            count[(v, w)] = count.get((v, w), 0) + 1
    nxt = {}
    for face in faces:
        for i, corner in enumerate(face):
            w = face[(i + 1) % len(face)]
            if (w[0], corner[0]) not in count:
                nxt[corner[0]] = (w[0], corner[1])
    loops, seen = [], set()
    for start in nxt:
        if start in seen:
            continue
        loop, v = [], start
        while v not in seen and v in nxt:
            seen.add(v)
            loop.append((v, nxt[v][1]))
            v = nxt[v][0]
        loops.append(loop)
    return loops


def write(path, positions, uvs, faces):
    used = sorted({v for f in faces for v, _ in f})
    used_uv = sorted({t for f in faces for _, t in f})
    vmap = {v: i + 1 for i, v in enumerate(used)}
    tmap = {t: i + 1 for i, t in enumerate(used_uv)}
    triangles = 0
    with open(path, "w") as out:
        out.write("# Visage default face: derived from the MakeHuman hm08 base mesh (CC0 1.0,\n")
        out.write("# Data Collection AB, Joel Palmius, Jonas Hauquier; via PyPI package anny 0.6.2)\n")
        out.write("# by tools/make_default_face.py. Units: decimetres. +Y up, the face looks toward +Z.\n")
        out.write("o default_face\n")
        for v in used:
            out.write("v %.6f %.6f %.6f\n" % positions[v])
        for t in used_uv:
            out.write("vt %.6f %.6f\n" % uvs[t])
        for face in faces:
            for i in range(1, len(face) - 1):
                tri = (face[0], face[i], face[i + 1])
                out.write("f " + " ".join("%d/%d" % (vmap[v], tmap[t]) for v, t in tri) + "\n")
                triangles += 1
    return len(used), triangles


def main():
    base = Path(sys.argv[1] if len(sys.argv) > 1 else "../shared/assets/makehuman")
    target = Path(sys.argv[2] if len(sys.argv) > 2 else "assets/default_face.obj")
    positions, uvs, faces = load(base)
    positions, uvs, faces = clip(positions, uvs, faces)
    loops = boundary_loops(faces)
    if len(loops) != 1:
        sys.exit(f"expected one border (the neck cut), found {len(loops)}")
    vertices, triangles = write(target, positions, uvs, faces)
    print(f"{target}: {vertices} vertices, {triangles} triangles")


if __name__ == "__main__":
    main()
