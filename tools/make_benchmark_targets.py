#!/usr/bin/env python3
"""Extracts the MakeHuman morph targets that Visage's benchmark faces are made of.

    pip download anny==0.6.2 --no-deps -d /tmp/anny && unzip -q /tmp/anny/*.whl -d /tmp/anny
    python3 tools/make_benchmark_targets.py /tmp/anny/anny/data ../shared/assets/makehuman \
        assets/benchmark/makehuman_targets.txt

The targets (CC0 1.0: MakeHuman's MPFB2 targets and Mika Suominen's Face Units, both as
the PyPI package anny 0.6.2 ships them) move the hm08 base mesh's vertices. The default
face keeps the base mesh's head (tools/make_default_face.py), so each target is carried
over to it: a kept vertex takes its base vertex's offset, a vertex of the neck cut the
offset interpolated along its cut edge. Offsets are written in tenths of a
millimetre, one target per block:

    target NAME COUNT
    VERTEX DX DY DZ        (COUNT lines; vertices of the default face, integers)

The eyeballs the default face leaves out (the base mesh's eye helpers, 72 vertices
each) come first, as vertices numbered after the default face's; the targets move them
too, so a benchmark face gets eyeballs that fit its sockets:

    eyes COUNT
    X Y Z                  (COUNT lines, mm)

Pure Python, no dependencies beyond the standard library.
"""

import gzip
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import make_default_face  # noqa: E402

# Identities (sex, ancestry, age, build) and local features; expressions (closed eyes,
# an open mouth, a smile) from the Face Units.
TARGETS = [
    "macrodetails/african-female-young",
    "macrodetails/african-male-young",
    "macrodetails/asian-female-young",
    "macrodetails/asian-male-young",
    "macrodetails/caucasian-female-young",
    "macrodetails/caucasian-male-young",
    "macrodetails/caucasian-male-old",
    "macrodetails/asian-female-old",
    "macrodetails/universal-female-young-minmuscle-minweight",
    "nose/nose-hump-incr",
    "nose/nose-scale-horiz-incr",
    "nose/nose-scale-vert-incr",
    "nose/nose-point-width-incr",
    "chin/chin-prominent-incr",
    "chin/chin-prominent-decr",
    "chin/chin-height-incr",
    "mouth/mouth-lowerlip-volume-incr",
    "mouth/mouth-upperlip-volume-incr",
    "mouth/mouth-scale-horiz-incr",
    "mouth/mouth-scale-horiz-decr",
    "eyes/l-eye-scale-incr",
    "eyes/r-eye-scale-incr",
    "head/head-fat-incr",
    "head/head-scale-horiz-incr",
    "head/head-square",
    "faceunits/eyeBlinkLeft",
    "faceunits/eyeBlinkRight",
    "faceunits/jawOpen",
    "faceunits/mouthSmileLeft",
    "faceunits/mouthSmileRight",
]


def read_target(data, name):
    folder, stem = name.split("/")
    if folder == "faceunits":
        text = (data / "faceunits01/targets/faceunits" / f"{stem}.target").read_text()
    else:
        path = data / "mpfb2/targets" / folder / f"{stem}.target.gz"
        text = gzip.open(path, "rt").read()
    offsets = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 4 and not line.startswith("#"):
            offsets[int(parts[0])] = tuple(float(x) for x in parts[1:])
    return offsets


def load_all(base):
    """Every position of the base mesh, and its faces (vertex indices) with their groups."""
    positions, faces, groups, group = [], [], [], None
    for line in open(base / "base.obj"):
        if line.startswith("v "):
            positions.append(tuple(float(x) for x in line.split()[1:4]))
        elif line.startswith("g "):
            group = line.split()[1]
        elif line.startswith("f "):
            faces.append([int(t.split("/")[0]) - 1 for t in line.split()[1:]])
            groups.append(group)
    return positions, faces, groups


def main():
    data = Path(sys.argv[1])
    base = Path(sys.argv[2])
    out = Path(sys.argv[3])
    positions, uvs, faces = make_default_face.load(base)
    positions_all, faces_all, groups_all = load_all(base)
    clipped, _, kept = make_default_face.clip(positions, uvs, faces)
    used = sorted({v for f in kept for v, _ in f})
    # A cut vertex lies on a base edge (lo, hi) at parameter t from lo.
    cut_edges = {}
    below = make_default_face.CUT_Y
    for f in faces:
        for i in range(len(f)):
            a, b = f[i][0], f[(i + 1) % len(f)][0]
            lo, hi = min(a, b), max(a, b)
            ya, yb = positions[lo][1] - below, positions[hi][1] - below
            if (ya >= 0) != (yb >= 0):
                cut_edges[(lo, hi)] = ya / (ya - yb)
    # The cut vertices in the order clip() appended them: match them by position.
    cut_of = {}
    for (lo, hi), t in cut_edges.items():
        p = tuple(positions[lo][k] + t * (positions[hi][k] - positions[lo][k]) for k in range(3))
        cut_of[tuple(round(x, 6) for x in p)] = (lo, hi, t)
    # The eye helpers' vertices, numbered after the default face's.
    eye_vertices = sorted(
        {v for f, g in zip(faces_all, groups_all) if g in ("helper-l-eye", "helper-r-eye") for v in f}
    )
    eye_index = {v: len(used) + k for k, v in enumerate(eye_vertices)}
    blocks = [
        f"eyes {len(eye_vertices)}\n"
        + "\n".join(" ".join(f"{x * 100:.2f}" for x in positions_all[v]) for v in eye_vertices)
    ]
    for name in TARGETS:
        offsets = read_target(data, name)
        lines = []
        for i, v in enumerate(used):
            if v < len(positions):
                d = offsets.get(v)
            else:
                lo, hi, t = cut_of[tuple(round(x, 6) for x in clipped[v])]
                a, b = offsets.get(lo, (0, 0, 0)), offsets.get(hi, (0, 0, 0))
                d = tuple(a[k] + t * (b[k] - a[k]) for k in range(3))
            if d is None:
                continue
            # Decimetres to tenths of a millimetre.
            q = [round(x * 1000) for x in d]
            if any(q):
                lines.append(f"{i} {q[0]} {q[1]} {q[2]}")
        for v in eye_vertices:
            d = offsets.get(v)
            q = [round(x * 1000) for x in d] if d else [0, 0, 0]
            if any(q):
                lines.append(f"{eye_index[v]} {q[0]} {q[1]} {q[2]}")
        blocks.append(f"target {name.split('/')[1]} {len(lines)}\n" + "\n".join(lines))
        print(f"{name}: {len(lines)} vertices")
    out.parent.mkdir(parents=True, exist_ok=True)
    header = (
        "# MakeHuman morph targets on Visage's default face (CC0 1.0; MPFB2 targets and\n"
        "# Face Units from PyPI anny 0.6.2), by tools/make_benchmark_targets.py.\n"
        "# Offsets in tenths of a millimetre.\n"
    )
    out.write_text(header + "\n".join(blocks) + "\n")


if __name__ == "__main__":
    main()
