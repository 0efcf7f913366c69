#!/usr/bin/python3
"""Generate scenes/ci_dock: a small dry dock for CI runs.

A dock about 30 x 12 x 6 m, open at x = 0: floor, harbor walls on both long sides and the far
end, a vessel (hull with tapered bow, transom stern, rounded bilge, deck and deckhouse) on keel
blocks, and one 20 ft container. World frame: metres, z up, the dock's long axis along +x.

Surfaces sit a quarter voxel off the 0.4 m map grid (floor top z = 0.1, wall faces y = +-5.9,
x = 29.9) so that no large flat surface lies exactly on a voxel boundary.

Standard library only; the same seed gives the same bytes (one seeded random.Random, fixed float
formatting, no dict or set order in the output). Usage:
    /usr/bin/python3 bench/tools/gen_ci_dock.py [--seed N] [--out scenes/ci_dock]
"""

import argparse
import math
import os
import random

FLOOR_TOP = 0.1
WALL_TOP = 6.1
INNER_Y = 5.9
INNER_X_END = 29.9
BLOCK_HEIGHT = 0.6
START = (2.5, 0.0, 2.5)
WORKSPACE_MIN = (1.0, -4.9, 1.1)
WORKSPACE_MAX = (28.9, 4.9, 5.1)
# Coverage is counted over the dock's inside: the floor's top layer of voxels and the walls'
# inner faces, which the workspace's margins leave out.
ASSESSMENT_MIN = (0.0, -6.0, 0.0)
ASSESSMENT_MAX = (30.0, 6.0, 6.1)


class Mesh:
    """Named objects of triangles; vertices are deduplicated after rounding to 0.1 mm."""

    def __init__(self):
        self.objects = []  # (name, [(a, b, c) of xyz tuples])

    def add(self, name, triangles):
        self.objects.append((name, triangles))

    def triangle_count(self):
        return sum(len(t) for _, t in self.objects)

    def write_obj(self, path, header):
        index = {}
        verts = []
        faces = []
        for name, tris in self.objects:
            obj_faces = []
            for tri in tris:
                ids = []
                for p in tri:
                    key = fmt3(p)
                    if key not in index:
                        index[key] = len(verts) + 1
                        verts.append(key)
                    ids.append(index[key])
                if len(set(ids)) == 3:  # rounding may collapse a sliver triangle
                    obj_faces.append(ids)
            faces.append((name, obj_faces))
        lines = ["# " + h for h in header]
        lines += ["v " + v for v in verts]
        for name, obj_faces in faces:
            lines.append("o " + name)
            lines += ["f %d %d %d" % tuple(f) for f in obj_faces]
        with open(path, "w", newline="\n") as f:
            f.write("\n".join(lines) + "\n")


def fmt(x):
    s = "%.4f" % x
    return "0.0000" if s == "-0.0000" else s


def fmt3(p):
    return " ".join(fmt(c) for c in p)


def box(lo, hi):
    """12 outward-facing triangles of an axis-aligned box."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    c = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
         (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    quads = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (1, 2, 6, 5), (3, 0, 4, 7)]
    tris = []
    for a, b, cc, d in quads:
        tris.append((c[a], c[b], c[cc]))
        tris.append((c[a], c[cc], c[d]))
    return tris


def rotate_z(tris, centre, angle):
    ca, sa = math.cos(angle), math.sin(angle)
    out = []
    for tri in tris:
        q = []
        for x, y, z in tri:
            dx, dy = x - centre[0], y - centre[1]
            q.append((centre[0] + ca * dx - sa * dy, centre[1] + sa * dx + ca * dy, z))
        out.append(tuple(q))
    return out


def smoothstep(e0, e1, x):
    t = min(1.0, max(0.0, (x - e0) / (e1 - e0)))
    return t * t * (3.0 - 2.0 * t)


# Hull plan and profile, as fractions s of the length from the stern:
#   width: (w, dw, ds) the half beam grows from w to w + dw over s in [0, ds] (the quarters);
#   bow: (s0, ds) it narrows to nothing from s0 to s0 + ds;
#   bow_keel: (s0, rise, ds) the keel rises by rise * depth from s0 to s0 + ds (the forefoot);
#   stern_keel: (ds, rise) and by rise * depth over the last ds at the stern (the run).
# Both values of a pair are given, not derived, so each generator's output stays bit for bit.
CI_HULL_SHAPE = {"width": (0.8, 0.2, 0.15), "bow": (0.6, 0.4), "bow_keel": (0.75, 0.6, 0.25),
                 "stern_keel": (0.1, 0.25)}


def hull(x_stern, length, beam, keel_z, deck_z, stations=64, half_segments=12, p=4.0,
         shape=CI_HULL_SHAPE):
    """A closed hull: superellipse sections (p sets the bilge radius), a transom, a deck.

    Returns the triangles and the half-beam function of s (fraction of the length from the stern).
    """
    depth = deck_z - keel_z
    w, dw, ws = shape["width"]
    bow_s, bow_len = shape["bow"]
    fore_s, fore_rise, fore_len = shape["bow_keel"]
    run_len, run_rise = shape["stern_keel"]

    def half_beam(s):
        stern = w + dw * smoothstep(0.0, ws, s)
        bow = 1.0 if s <= bow_s else max(0.0, 1.0 - ((s - bow_s) / bow_len) ** 2) ** 0.6
        return 0.5 * beam * stern * bow

    def keel(s):
        z = keel_z
        if s > fore_s:
            z += fore_rise * depth * ((s - fore_s) / fore_len) ** 2
        if s < run_len:
            z += run_rise * depth * ((run_len - s) / run_len) ** 2
        return z

    sections = []
    for i in range(stations + 1):
        s = i / stations
        x = x_stern + s * length
        b, zk = half_beam(s), keel(s)
        pts = []
        for j in range(-half_segments, half_segments + 1):
            phi = 0.5 * math.pi * abs(j) / half_segments
            y = math.copysign(b * math.sin(phi) ** (2.0 / p), j) if j else 0.0
            z = deck_z - (deck_z - zk) * math.cos(phi) ** (2.0 / p)
            pts.append((x, y, z))
        sections.append(pts)

    tris = []
    n = len(sections[0])
    for i in range(stations):
        a, b = sections[i], sections[i + 1]
        for j in range(n - 1):
            tris.append((a[j], b[j], b[j + 1]))
            tris.append((a[j], b[j + 1], a[j + 1]))
        # deck: from the starboard edge (j = 0) to the port edge (j = n-1)
        tris.append((a[0], a[n - 1], b[n - 1]))
        tris.append((a[0], b[n - 1], b[0]))
    stern = sections[0]
    centre = (stern[0][0], 0.0, 0.5 * (deck_z + keel(0.0)))
    for j in range(n - 1):
        tris.append((centre, stern[j], stern[j + 1]))
    tris.append((centre, stern[n - 1], stern[0]))
    # The strips above are wound with normals into the hull; turn every face outwards.
    return [(a, c, b) for a, b, c in tris], half_beam


def point_triangle_distance(p, tri):
    """Exact distance (Ericson, Real-Time Collision Detection 5.1.5)."""
    def sub(u, v):
        return (u[0] - v[0], u[1] - v[1], u[2] - v[2])

    def dot(u, v):
        return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]

    def add_scaled(u, v, t):
        return (u[0] + v[0] * t, u[1] + v[1] * t, u[2] + v[2] * t)

    a, b, c = tri
    ab, ac, ap = sub(b, a), sub(c, a), sub(p, a)
    d1, d2 = dot(ab, ap), dot(ac, ap)
    if d1 <= 0 and d2 <= 0:
        q = a
    else:
        bp = sub(p, b)
        d3, d4 = dot(ab, bp), dot(ac, bp)
        cp = sub(p, c)
        d5, d6 = dot(ab, cp), dot(ac, cp)
        vc = d1 * d4 - d3 * d2
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        if d3 >= 0 and d4 <= d3:
            q = b
        elif vc <= 0 and d1 >= 0 and d3 <= 0:
            q = add_scaled(a, ab, d1 / (d1 - d3))
        elif d6 >= 0 and d5 <= d6:
            q = c
        elif vb <= 0 and d2 >= 0 and d6 <= 0:
            q = add_scaled(a, ac, d2 / (d2 - d6))
        elif va <= 0 and (d4 - d3) >= 0 and (d5 - d6) >= 0:
            q = add_scaled(b, sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6)))
        else:
            denom = 1.0 / (va + vb + vc)
            q = add_scaled(add_scaled(a, ab, vb * denom), ac, vc * denom)
    d = sub(p, q)
    return math.sqrt(dot(d, d))


def check_closed(name, tris):
    """Every directed edge once and its reverse once: closed, consistently wound, outward."""
    edges = {}
    volume = 0.0
    for tri in tris:
        keys = [fmt3(p) for p in tri]
        if len(set(keys)) < 3:
            continue
        for k in range(3):
            e = (keys[k], keys[(k + 1) % 3])
            edges[e] = edges.get(e, 0) + 1
        a, b, c = tri
        volume += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                   a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0
    for (u, v), count in edges.items():
        if count != 1 or edges.get((v, u)) != 1:
            raise SystemExit("%s: not a closed, consistently wound surface at edge %s -> %s" %
                             (name, u, v))
    if volume <= 0:
        raise SystemExit("%s: faces point inwards (signed volume %.3f)" % (name, volume))


def build(seed):
    rng = random.Random(seed)

    def jitter(amount):
        return amount * (2.0 * rng.random() - 1.0)

    meshes = {}
    floor = Mesh()
    floor.add("floor", box((0.0, -6.5, -0.5), (30.5, 6.5, FLOOR_TOP)))
    meshes["floor"] = floor

    walls = Mesh()
    walls.add("wall_port", box((0.0, INNER_Y, FLOOR_TOP), (30.5, 6.5, WALL_TOP)))
    walls.add("wall_starboard", box((0.0, -6.5, FLOOR_TOP), (30.5, -INNER_Y, WALL_TOP)))
    walls.add("wall_end", box((INNER_X_END, -INNER_Y, FLOOR_TOP), (30.5, INNER_Y, WALL_TOP)))
    meshes["harbor_walls"] = walls

    keel_z = FLOOR_TOP + BLOCK_HEIGHT
    deck_z = keel_z + 2.6
    x_stern = 5.5 + jitter(0.2)
    length = 16.0 + jitter(0.3)
    beam = 4.4 + jitter(0.1)
    vessel = Mesh()
    vessel.add("hull", hull(x_stern, length, beam, keel_z, deck_z)[0])
    house_x = x_stern + 1.2 + jitter(0.2)
    vessel.add("deckhouse", box((house_x, -1.4, deck_z), (house_x + 3.2, 1.4, deck_z + 1.3)))
    meshes["vessel"] = vessel

    blocks = Mesh()
    for k in range(5):
        # keel blocks under the flat part of the keel (s in 0.15 .. 0.7)
        s = 0.15 + 0.55 * k / 4 + jitter(0.01)
        xc = x_stern + s * length
        blocks.add("keel_block_%d" % k,
                   box((xc - 0.4, -0.6, FLOOR_TOP), (xc + 0.4, 0.6, keel_z)))
    meshes["keel_blocks"] = blocks

    container = Mesh()
    cx, cy = 25.63 + jitter(0.15), -3.98 + jitter(0.1)
    lo = (cx - 3.029, cy - 1.219, FLOOR_TOP)
    hi = (cx + 3.029, cy + 1.219, FLOOR_TOP + 2.591)
    container.add("container", rotate_z(box(lo, hi), (cx, cy), math.radians(jitter(3.0))))
    meshes["container"] = container
    return meshes


SCENE_YAML = """\
# Generated by bench/tools/gen_ci_dock.py --seed {seed}; do not edit by hand.
name: ci_dock
classes: [Unknown, Sky, Floor, Vessel, Harbor wall]
pivot: Unknown
sky: Sky
workspace: {{min: [{wmin}], max: [{wmax}]}}
assessment: {{min: [{amin}], max: [{amax}]}}
start: {{position: [{start}], yaw_deg: 0}}
class_rules:
  - {{match: "hull|vessel|ship|deckhouse", class: Vessel}}
  - {{match: "wall", class: Harbor wall}}
objects:
  - {{name: floor, mesh: meshes/floor.obj, class: Floor}}
  - {{name: harbor_walls, mesh: meshes/harbor_walls.obj}}
  - {{name: vessel, mesh: meshes/vessel.obj}}
  - {{name: keel_blocks, mesh: meshes/keel_blocks.obj, class: Unknown, colour: [0.42, 0.30, 0.20]}}
  - {{name: container, mesh: meshes/container.obj, class: Unknown, colour: [0.15, 0.35, 0.65]}}
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    here = os.path.dirname(os.path.abspath(__file__))
    parser.add_argument("--out", default=os.path.join(here, "..", "..", "scenes", "ci_dock"))
    args = parser.parse_args()

    meshes = build(args.seed)
    all_tris = []
    for mesh_name, mesh in meshes.items():
        for obj_name, tris in mesh.objects:
            check_closed(mesh_name + "/" + obj_name, tris)
            all_tris += tris
    clearance = min(point_triangle_distance(START, t) for t in all_tris)
    if clearance < 2.0:
        raise SystemExit("start pose is only %.2f m from the scene; expected >= 2 m" % clearance)
    total = sum(m.triangle_count() for m in meshes.values())
    if total > 20000:
        raise SystemExit("%d triangles; expected at most 20000" % total)

    os.makedirs(os.path.join(args.out, "meshes"), exist_ok=True)
    header = ["ci_dock %s, generated by bench/tools/gen_ci_dock.py --seed %d" % ("%s", args.seed),
              "metres, z up"]
    for name, mesh in meshes.items():
        h = [header[0] % name, header[1]]
        mesh.write_obj(os.path.join(args.out, "meshes", name + ".obj"), h)
    text = SCENE_YAML.format(seed=args.seed, wmin=", ".join(fmt(v) for v in WORKSPACE_MIN),
                             wmax=", ".join(fmt(v) for v in WORKSPACE_MAX),
                             amin=", ".join(fmt(v) for v in ASSESSMENT_MIN),
                             amax=", ".join(fmt(v) for v in ASSESSMENT_MAX),
                             start=", ".join(fmt(v) for v in START))
    with open(os.path.join(args.out, "scene.yaml"), "w", newline="\n") as f:
        f.write(text)
    print("ci_dock: %d triangles, start clearance %.2f m, written to %s" %
          (total, clearance, os.path.normpath(args.out)))


if __name__ == "__main__":
    main()
