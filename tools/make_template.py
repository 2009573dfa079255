#!/usr/bin/env python3
"""Places Farkas's landmarks on the embedded default face and marks its inner surfaces,
the data that makes it the template every face is registered to.

    python3 tools/make_template.py assets/default_face.obj assets/default_face.template.json

Needs numpy (the ray casting is vectorised); run once, the output is committed.

What it writes (JSON):

- `interior_vertices`: runs `[first, count]` of the vertices (in the OBJ file's order)
  on the face's inner surfaces (the eye sockets behind the lids, the mouth cavity behind the lips, the deep
  nostrils). A vertex is inner when fewer than a quarter of 24 rays in the 70° cone
  around its normal leave the mesh. A scan has eyeballs, closed lids or holes there, so
  the registration gives these vertices no data term: they follow the lids and lips.
- `landmarks`: each Farkas landmark's position in mm, a point of the outer surface
  (Visage finds its triangle when it loads the template). The template is
  mirror-symmetric (x → −x), so each right landmark is its left one mirrored.

How each landmark was placed (mm; x to the face's left, y up, z forward; the default
face stands in its natural head position, the face toward +z):

- Midline, on the mid-sagittal section's front envelope: g the most prominent point
  (largest z) between 740 and 775; n the deepest (smallest z) between g and 715; prn
  the most prominent between 670 and 710; sn the corner of the columella and the upper
  lip, the point deepest behind the chord from ls to prn; c' the point between sn and
  prn farthest below the chord from one to the other (the columella-lobule break); ls
  the upper lip's most prominent point; sto halfway across the lip slit (the template's
  lips part by 0.7 mm), on the upper lip's edge; li the lower vermilion line, halfway
  from the lower lip's most prominent point down to where the profile falls fastest
  into the mentolabial fold; sm the deepest point below the lip; pg the chin's most prominent point; gn where the
  chin's outline faces 45° forward-down; me where it first faces within 15° of straight
  down. Extremes are refined by a parabola through the section's three nearest points;
  the section runs through the outer triangles only (no vertex inner).
- en and ex: the ends of the palpebral fissure, where the upper and lower lid margins
  meet. Medially the lids close into a wedge (the lacrimal lake) that ends 3.4 mm medial
  of the socket's opening; en is its tip, (16.9, 727.2, 138.8). Laterally the margins
  meet at the opening's apex, (44.0, 728.7, 135.5). Fissure length 27.1 mm, en-en 33.8,
  ex-ex 88.0 (Farkas, adults: 28-30, 31-33, 87-91).
- ch: the lateral end of the lip slit, (25.2, 660.8, 141.6); mouth width 50.4 mm
  (Farkas 51.8).
- al: the alar wing's most lateral point, where its normal faces sideways,
  (17.3, 689.6, 149.4); ac: the most lateral point of the alar base's curved line, in
  the alar-facial groove, (17.6, 689.0, 146.9).
- zy: the most lateral point over the zygomatic arch, 10 mm below the eyes and in front
  of the ear, (69.05, 718.7, 88.3); go: the mandibular angle's most lateral point,
  (43.3, 629.9, 41.7); t: the notch above the tragus at the front of the concha,
  (71.5, 713.0, 58.5).

Pictures of them: `screenshots/template-landmarks.png` (made by `visage screenshot`).
"""

import json
import re
import sys
from pathlib import Path

import numpy as np

UNIT_MM = 100.0  # the default face is in decimetres


def load(path):
    positions, triangles = [], []
    for line in open(path):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            positions.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            triangles.append([int(t.split("/")[0]) - 1 for t in parts[1:4]])
    return np.array(positions) * UNIT_MM, np.array(triangles)


def vertex_normals(v, f):
    n = np.zeros_like(v)
    face = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    for k in range(3):
        np.add.at(n, f[:, k], face)
    return n / np.linalg.norm(n, axis=1)[:, None]


def escaping_share(v, f, n, rays=24, cone_deg=70.0):
    """The share of `rays` rays in a cone around each vertex normal that leave the mesh
    (Möller-Trumbore against every triangle, vectorised in blocks)."""
    a, e1, e2 = v[f[:, 0]], v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
    cos_min = np.cos(np.radians(cone_deg))

    def cone(normal):
        t = np.cross(normal, [0.0, 1.0, 0.0])
        if np.linalg.norm(t) < 1e-3:
            t = np.cross(normal, [1.0, 0.0, 0.0])
        t /= np.linalg.norm(t)
        b = np.cross(normal, t)
        out = []
        for k in range(rays):
            ct = cos_min + (1 - cos_min) * (k + 0.5) / rays
            st = np.sqrt(1 - ct * ct)
            phi = 2.399963 * k  # the golden angle: an even spread
            out.append(ct * normal + st * (np.cos(phi) * t + np.sin(phi) * b))
        return np.array(out)

    def blocked(origins, dirs):
        hit = np.zeros(len(origins), bool)
        for s in range(0, len(f), 2048):
            aa, b1, b2 = a[s : s + 2048], e1[s : s + 2048], e2[s : s + 2048]
            p = np.cross(dirs[:, None, :], b2[None])
            det = np.einsum("kmj,mj->km", p, b1)
            ok = np.abs(det) > 1e-9
            inv = np.where(ok, 1 / np.where(ok, det, 1), 0)
            tv = origins[:, None, :] - aa[None]
            u = np.einsum("kmj,kmj->km", tv, p) * inv
            q = np.cross(tv, b1[None])
            w = np.einsum("kj,kmj->km", dirs, q) * inv
            t = np.einsum("kmj,mj->km", q, b2) * inv
            hit |= (ok & (u >= 0) & (w >= 0) & (u + w <= 1) & (t > 0.05)).any(1)
        return hit

    share = np.zeros(len(v))
    block = 64
    for s in range(0, len(v), block):
        idx = np.arange(s, min(s + block, len(v)))
        dirs = np.concatenate([cone(n[i]) for i in idx])
        origins = np.repeat(v[idx] + n[idx] * 0.05, rays, axis=0)
        share[idx] = 1 - blocked(origins, dirs).reshape(len(idx), rays).mean(1)
    return share


def closest_on_triangle(p, a, b, c):
    """Ericson's closest point of triangle abc to p, with its barycentric weights."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = ab @ ap, ac @ ap
    if d1 <= 0 and d2 <= 0:
        return a, (1.0, 0.0, 0.0)
    bp = p - b
    d3, d4 = ab @ bp, ac @ bp
    if d3 >= 0 and d4 <= d3:
        return b, (0.0, 1.0, 0.0)
    vc = d1 * d4 - d3 * d2
    if vc <= 0 and d1 >= 0 and d3 <= 0:
        t = d1 / (d1 - d3)
        return a + t * ab, (1 - t, t, 0.0)
    cp = p - c
    d5, d6 = ab @ cp, ac @ cp
    if d6 >= 0 and d5 <= d6:
        return c, (0.0, 0.0, 1.0)
    vb = d5 * d2 - d1 * d6
    if vb <= 0 and d2 >= 0 and d6 <= 0:
        t = d2 / (d2 - d6)
        return a + t * ac, (1 - t, 0.0, t)
    va = d3 * d6 - d5 * d4
    if va <= 0 and (d4 - d3) >= 0 and (d5 - d6) >= 0:
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return b + t * (c - b), (0.0, 1 - t, t)
    denom = 1 / (va + vb + vc)
    v, w = vb * denom, vc * denom
    return a + ab * v + ac * w, (1 - v - w, v, w)


def on_surface(v, f, interior, p):
    """The surface point nearest p among the outer triangles: (triangle, weights, point)."""
    best = None
    centroid = v[f].mean(1)
    near = np.argsort(np.linalg.norm(centroid - p, axis=1))[:200]
    for t in near:
        if interior[f[t]].all():
            continue
        q, w = closest_on_triangle(p, *v[f[t]])
        d = np.linalg.norm(q - p)
        if best is None or d < best[0]:
            best = (d, int(t), w, q)
    return best[1], best[2], best[3]


def midline_section(v, f, interior):
    """The mid-sagittal section's points (y, z) on the face's front (z > 100), through
    the triangles of the outer surface."""
    pts = []
    for t in f:
        if interior[t].any():
            continue
        for k in range(3):
            a, b = v[t[k]], v[t[(k + 1) % 3]]
            if abs(a[0]) < 1e-6:
                pts.append((a[1], a[2]))
            elif (a[0] < 0) != (b[0] < 0) and abs(b[0]) > 1e-6:
                c = a + (b - a) * (a[0] / (a[0] - b[0]))
                pts.append((c[1], c[2]))
    pts = np.unique(np.round(np.array(pts), 5), axis=0)
    pts = pts[pts[:, 1] > 100]
    return np.array(sorted(pts, key=lambda p: p[0]))


def extreme(section, lo, hi, largest):
    """The section's extreme z for y in [lo, hi], refined by a parabola through it and
    its neighbours."""
    idx = np.where((section[:, 0] >= lo) & (section[:, 0] <= hi))[0]
    i = idx[np.argmax(section[idx, 1]) if largest else np.argmin(section[idx, 1])]
    if 0 < i < len(section) - 1:
        (y0, z0), (y1, z1), (y2, z2) = section[i - 1], section[i], section[i + 1]
        coef = np.polyfit([y0, y1, y2], [z0, z1, z2], 2)
        if coef[0] != 0:
            y = -coef[1] / (2 * coef[0])
            if min(y0, y2) <= y <= max(y0, y2):
                return y, np.polyval(coef, y)
    return section[i]


def deepest_behind_chord(section, a, b):
    """The section point between heights a and b farthest behind the chord a-b."""
    (ya, za), (yb, zb) = a, b
    idx = np.where((section[:, 0] > min(ya, yb)) & (section[:, 0] < max(ya, yb)))[0]
    chord = za + (section[idx, 0] - ya) / (yb - ya) * (zb - za)
    return section[idx[np.argmax(chord - section[idx, 1])]]


def lower_vermilion_line(section, lip, sm):
    """The lower vermilion line on the profile: halfway down from the lower lip's most
    prominent point to where the profile falls fastest into the mentolabial fold (the
    inflection between the lip's bulge and the fold)."""
    part = section[(section[:, 0] < lip[0]) & (section[:, 0] > sm[0])]
    part = part[np.argsort(-part[:, 0])]
    points = np.vstack([lip, part])
    slopes = [(z0 - z1) / max(y0 - y1, 1e-6) for (y0, z0), (y1, z1) in zip(points[:-1], points[1:])]
    k = int(np.argmax(slopes))
    inflection_y = 0.5 * (points[k, 0] + points[k + 1, 0])
    y = 0.5 * (lip[0] + inflection_y)
    return np.array([y, np.interp(y, section[:, 0], section[:, 1])])


def outline_facing(section, pg, angle_deg):
    """The first point going down the chin's outline from the pogonion whose outward
    normal lies angle_deg below the forward direction. Below pg the outline runs down
    and back, so it is followed by decreasing z (its underside is nearly level)."""
    chin = section[(section[:, 0] <= pg[0]) & (section[:, 1] > pg[1] - 25)]
    chin = chin[np.argsort(-chin[:, 1])]
    for (y0, z0), (y1, z1) in zip(chin[:-1], chin[1:]):
        # The outline's tangent tilts from vertical as much as its normal from forward.
        down = np.degrees(np.arctan2(z0 - z1, y0 - y1))
        if down >= angle_deg:
            return np.array([0.5 * (y0 + y1), 0.5 * (z0 + z1)])
    return chin[-1]


def main():
    obj = Path(sys.argv[1] if len(sys.argv) > 1 else "assets/default_face.obj")
    out = Path(sys.argv[2] if len(sys.argv) > 2 else "assets/default_face.template.json")
    v, f = load(obj)
    n = vertex_normals(v, f)
    share = escaping_share(v, f, n)
    # The rays' cones are not mirror images of each other: average each vertex with its
    # mirror partner (the face is symmetric to the last bit), so both sides agree.
    order = np.lexsort((v[:, 2], v[:, 1], v[:, 0]))
    mirrored = np.lexsort((v[:, 2], v[:, 1], -v[:, 0]))
    partner = np.empty(len(v), int)
    partner[mirrored] = order
    share = 0.5 * (share + share[partner])
    interior = share < 0.25

    s = midline_section(v, f, interior)
    g = extreme(s, 740, 775, True)
    prn = extreme(s, 670, 710, True)
    nasion = extreme(s, 715, g[0], False)
    ls = extreme(s, 662, 676, True)
    sn = deepest_behind_chord(s, ls, prn)
    c_prime = deepest_behind_chord(s, sn, prn)
    # The lip slit: the upper lip's lowest front point and the lower lip's highest.
    upper_edge = s[(s[:, 0] > 659) & (s[:, 0] < 662)]
    upper_edge = upper_edge[np.argmax(upper_edge[:, 1])]
    lower_lip = extreme(s, 648, 659, True)
    sm = extreme(s, 638, lower_lip[0] - 3, False)
    li = lower_vermilion_line(s, lower_lip, sm)
    pg = extreme(s, 625, sm[0] - 2, True)
    gn = outline_facing(s, pg, 45)
    me = outline_facing(s, pg, 75)

    midline = {
        "g": g,
        "n": nasion,
        "prn": prn,
        "c'": c_prime,
        "sn": sn,
        "ls": ls,
        "sto": upper_edge,
        "li": li,
        "sm": sm,
        "pg": pg,
        "gn": gn,
        "me": me,
    }
    left = {
        "en": (16.9, 727.2, 138.8),
        "ex": (44.0, 728.7, 135.5),
        "al": (17.3, 689.6, 149.4),
        "ac": (17.6, 689.0, 146.9),
        "ch": (25.2, 660.8, 141.6),
        "zy": (69.05, 718.7, 88.3),
        "go": (43.3, 629.9, 41.7),
        "t": (71.5, 713.0, 58.5),
    }
    targets = {k: np.array([0.0, y, z]) for k, (y, z) in midline.items()}
    for k, p in left.items():
        targets[f"{k}_l"] = np.array(p)
        targets[f"{k}_r"] = np.array([-p[0], p[1], p[2]])

    landmarks = []
    for label, p in targets.items():
        t, w, q = on_surface(v, f, interior, p)
        landmarks.append({"label": label, "position_mm": [round(float(x), 3) for x in q]})
        print(f"{label:5} {np.round(q, 2)}  {np.linalg.norm(q - p):.2f} mm from the target")

    runs, start = [], None
    for i, inner in enumerate(list(interior) + [False]):
        if inner and start is None:
            start = i
        elif not inner and start is not None:
            runs.append([start, i - start])
            start = None
    doc = {
        "version": 1,
        "about": "Farkas landmarks and inner surfaces of the default face; see tools/make_template.py",
        "interior_vertices": runs,
        "landmarks": landmarks,
    }
    text = json.dumps(doc, indent=1)
    # One line per run and per landmark.
    text = re.sub(r"\[\s+(-?[\d.]+),\s+(-?[\d.]+)\s+\]", r"[\1, \2]", text)
    text = re.sub(r"\[\s+(-?[\d.]+),\s+(-?[\d.]+),\s+(-?[\d.]+)\s+\]", r"[\1, \2, \3]", text)
    text = re.sub(r"\{\s+(\"label\": \"[^\"]+\"),\s+(\"position_mm\": \[[^\]]+\])\s+\}", r"{\1, \2}", text)
    out.write_text(text + "\n")
    print(f"{out}: {len(landmarks)} landmarks, {int(interior.sum())} inner vertices")


if __name__ == "__main__":
    main()
