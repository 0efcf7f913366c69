#!/usr/bin/python3
"""Generate scenes/shipyard: the paper's dry dock, 145 x 30 x 8 m, from a seed.

The basin (inner faces x = 0.1 .. 144.9, y = +-14.9, floor top z = 0.1, wall top z = 8.1) has a
dock gate at x = 0 and a head wall at the far end, both Harbor wall, and long side walls with an
altar step at the bottom, ladders on the faces and bollards along the quay edge. In it stands a
vessel on keel blocks (hull with tapered bow and stern, rounded bilge, deck, hatch covers,
deckhouse and funnel), and around it containers, drums, boxes and puddles; a tower crane stands on
the port quay with its jib over the basin. World frame: metres, z up, the dock's long axis +x.

What the seed changes: the vessel's length (100-125 m), beam (16-22 m), depth, bilge shape and
position; the crane's position, height, jib length and slew angle; the number, size and place of
containers, clutter and puddles; every object's colour (jittered around its class colour).

Surfaces sit a quarter voxel off the 0.4 m map grid, like scenes/ci_dock. Standard library only;
the same seed gives the same bytes (one seeded random.Random, fixed float formatting, no dict or
set order in the output). Usage:
    /usr/bin/python3 bench/tools/gen_shipyard.py [--seed N] [--out scenes/shipyard]
"""

import argparse
import math
import os
import random
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gen_ci_dock import box, check_closed, hull, point_triangle_distance, rotate_z  # noqa

FLOOR_TOP = 0.1
WALL_TOP = 8.1
INNER_Y = 14.9          # upper face of the long walls
STEP_Y = 14.4           # face of the altar step at their foot
STEP_TOP = 2.1
INNER_X0 = 0.1          # dock gate face
INNER_X1 = 144.9        # head wall face
HEAD_STEP_X = 143.9     # face of the head wall's lower step
QUAY_Y = 22.0           # outer edge of the quays (the crane stands on the port one)
BLOCK_TOP = 1.5         # keel blocks: floor to keel
MARGIN = 1.5            # workspace distance from the walls
MIN_CORRIDOR = 3.0      # hull side to step face
START = (5.0, 0.0, 4.0)


class Mesh:
    """Named objects of triangles; vertices deduplicated after rounding to 1 mm."""

    def __init__(self):
        self.objects = []

    def add(self, name, triangles):
        self.objects.append((name, triangles))

    def triangle_count(self):
        return sum(len(t) for _, t in self.objects)

    def write_obj(self, path, header):
        index, verts, lines_f = {}, [], []
        written = 0
        for name, tris in self.objects:
            lines_f.append("o " + name)
            for tri in tris:
                ids = []
                for p in tri:
                    key = fmt3(p)
                    if key not in index:
                        index[key] = len(verts) + 1
                        verts.append(key)
                    ids.append(index[key])
                if len(set(ids)) == 3:  # rounding may collapse a sliver triangle
                    lines_f.append("f %d %d %d" % tuple(ids))
                    written += 1
        lines = ["# " + h for h in header] + ["v " + v for v in verts] + lines_f
        with open(path, "w", newline="\n") as f:
            f.write("\n".join(lines) + "\n")
        return written


def fmt(x, digits=3):
    s = "%.*f" % (digits, x)
    return s[1:] if s.startswith("-") and float(s) == 0.0 else s


def fmt3(p):
    return " ".join(fmt(c) for c in p)


def cylinder(cx, cy, z0, z1, r, n=24):
    """A closed vertical cylinder, outward faces."""
    ring = [(cx + r * math.cos(2 * math.pi * k / n), cy + r * math.sin(2 * math.pi * k / n))
            for k in range(n)]
    tris = []
    for k in range(n):
        (xa, ya), (xb, yb) = ring[k], ring[(k + 1) % n]
        a0, b0, a1, b1 = (xa, ya, z0), (xb, yb, z0), (xa, ya, z1), (xb, yb, z1)
        tris += [(a0, b0, b1), (a0, b1, a1), ((cx, cy, z1), a1, b1), ((cx, cy, z0), b0, a0)]
    return tris


# A finer, fuller hull than the CI dock's (see gen_ci_dock.hull for the keys).
SHIPYARD_HULL_SHAPE = {"width": (0.78, 0.22, 0.18), "bow": (0.62, 0.38),
                       "bow_keel": (0.8, 0.55, 0.2), "stern_keel": (0.12, 0.35)}


def build(seed):
    rng = random.Random(seed)

    def uniform(lo, hi):
        return lo + (hi - lo) * rng.random()

    meshes, params = {}, {}

    # --- basin ---------------------------------------------------------------------------------
    floor = Mesh()
    floor.add("floor", box((-3.0, -QUAY_Y, -1.0), (148.0, QUAY_Y, FLOOR_TOP)))
    meshes["floor"] = floor

    walls = Mesh()
    for side, sgn in (("port", 1.0), ("starboard", -1.0)):
        lo_y, hi_y = sorted((sgn * INNER_Y, sgn * QUAY_Y))
        walls.add("wall_%s" % side, box((-3.0, lo_y, FLOOR_TOP), (148.0, hi_y, WALL_TOP)))
        lo_y, hi_y = sorted((sgn * STEP_Y, sgn * (INNER_Y + 0.01)))
        walls.add("wall_%s_step" % side, box((INNER_X0, lo_y, FLOOR_TOP),
                                             (INNER_X1, hi_y, STEP_TOP)))
        # ladders: two rails and rungs standing 0.2 m off the upper face
        face = sgn * INNER_Y
        for k in range(9):
            x = 8.0 + 16.0 * k + uniform(-1.5, 1.5)
            y_in, y_out = sorted((face - sgn * 0.22, face))
            for dx in (-0.25, 0.25):
                walls.add("wall_%s_ladder_%d_rail" % (side, k),
                          box((x + dx - 0.03, y_in, STEP_TOP), (x + dx + 0.03, y_out, WALL_TOP)))
            z = STEP_TOP + 0.3
            r = 0
            while z < WALL_TOP - 0.2:
                walls.add("wall_%s_ladder_%d_rung_%d" % (side, k, r),
                          box((x - 0.22, y_in + 0.07, z), (x + 0.22, y_in + 0.12, z + 0.04)))
                z += 0.3
                r += 1
        # bollards on the quay edge
        for k in range(18):
            x = 4.0 + 8.0 * k
            y = sgn * (INNER_Y + 0.9)
            walls.add("wall_%s_bollard_%d" % (side, k), cylinder(x, y, WALL_TOP, WALL_TOP + 0.5,
                                                                0.22, 20))
            walls.add("wall_%s_bollard_%d_head" % (side, k),
                      cylinder(x, y, WALL_TOP + 0.5, WALL_TOP + 0.62, 0.32, 20))
    walls.add("wall_gate", box((-3.0, -INNER_Y, FLOOR_TOP), (INNER_X0, INNER_Y, WALL_TOP)))
    walls.add("wall_head", box((INNER_X1, -INNER_Y, FLOOR_TOP), (148.0, INNER_Y, WALL_TOP)))
    walls.add("wall_head_step", box((HEAD_STEP_X, -STEP_Y, FLOOR_TOP),
                                    (INNER_X1 + 0.01, STEP_Y, STEP_TOP)))
    meshes["harbor_walls"] = walls

    # --- vessel --------------------------------------------------------------------------------
    length = round(uniform(100.0, 125.0), 2)
    beam = round(uniform(16.0, 22.0), 2)
    depth = round(uniform(5.0, 6.4), 2)
    bilge_p = uniform(3.0, 6.0)
    keel_z = BLOCK_TOP
    deck_z = keel_z + depth
    room = INNER_X1 - INNER_X0 - length
    x_stern = INNER_X0 + 12.0 + (room - 20.0) * uniform(0.2, 0.6)
    y_ship = uniform(-0.3, 0.3)
    hull_tris, half_beam = hull(x_stern, length, beam, keel_z, deck_z, stations=360,
                                half_segments=28, p=bilge_p, shape=SHIPYARD_HULL_SHAPE)
    hull_tris = [tuple((x, y + y_ship, z) for x, y, z in t) for t in hull_tris]
    vessel = Mesh()
    vessel.add("hull", hull_tris)
    # deckhouse aft: three tiers, a funnel; hatch covers along the cargo deck
    house_x = x_stern + 0.06 * length
    house_w = 0.35 * beam
    tiers = [(15.0, house_w, 3.0), (12.0, house_w - 1.5, 2.8), (9.0, house_w - 0.5, 2.6)]
    z = deck_z
    for k, (lx, hw, hz) in enumerate(tiers):
        vessel.add("deckhouse_%d" % k, box((house_x, y_ship - hw, z),
                                           (house_x + lx, y_ship + hw, z + hz)))
        z += hz
    vessel.add("deckhouse_funnel", box((house_x + 1.5, y_ship - 1.4, z),
                                       (house_x + 5.0, y_ship + 1.4, z + 3.5)))
    hatch_x = house_x + 18.0
    hatch_len = uniform(9.0, 13.0)
    k = 0
    while hatch_x + hatch_len < x_stern + 0.78 * length:
        vessel.add("hull_hatch_%d" % k, box((hatch_x, y_ship - 0.3 * beam, deck_z),
                                            (hatch_x + hatch_len, y_ship + 0.3 * beam,
                                             deck_z + 0.6)))
        hatch_x += hatch_len + 1.5
        k += 1
    vessel.add("hull_mast", box((x_stern + 0.85 * length, y_ship - 0.3, deck_z),
                                (x_stern + 0.85 * length + 0.6, y_ship + 0.3, deck_z + 7.0)))
    meshes["vessel"] = vessel

    blocks = Mesh()
    k = 0
    x = x_stern + 0.14 * length
    while x < x_stern + 0.78 * length:
        blocks.add("keel_block_%d" % k, box((x - 0.6, y_ship - 0.9, FLOOR_TOP),
                                            (x + 0.6, y_ship + 0.9, BLOCK_TOP)))
        x += 6.0
        k += 1
    meshes["keel_blocks"] = blocks

    # --- crane on the port quay ----------------------------------------------------------------
    crane = Mesh()
    cx, cy = uniform(30.0, 115.0), INNER_Y + 4.0
    height = uniform(32.0, 40.0)
    half = 1.2
    for i, (dx, dy) in enumerate(((-1, -1), (1, -1), (1, 1), (-1, 1))):
        crane.add("crane_leg_%d" % i, box((cx + dx * half - 0.2, cy + dy * half - 0.2, WALL_TOP),
                                          (cx + dx * half + 0.2, cy + dy * half + 0.2, height)))
    z = WALL_TOP + 3.0
    level = 0
    while z < height - 1.0:
        for i, (lo, hi) in enumerate((((-half, -half), (half, -half + 0.15)),
                                      ((-half, half - 0.15), (half, half)),
                                      ((-half, -half), (-half + 0.15, half)),
                                      ((half - 0.15, -half), (half, half)))):
            crane.add("crane_brace_%d_%d" % (level, i),
                      box((cx + lo[0], cy + lo[1], z), (cx + hi[0], cy + hi[1], z + 0.15)))
        z += 3.0
        level += 1
    crane.add("crane_slew", cylinder(cx, cy, height, height + 1.0, 1.8, 32))
    slew = math.radians(-90.0 + uniform(-35.0, 35.0))  # jib over the basin (towards -y)
    jib_len = uniform(28.0, 40.0)
    jz = height + 1.0
    parts = [("crane_jib", (0.0, -0.6, jz), (jib_len, 0.6, jz + 1.4)),
             ("crane_counter_jib", (-12.0, -0.8, jz), (0.0, 0.8, jz + 1.0)),
             ("crane_counterweight", (-11.0, -1.2, jz - 2.0), (-8.0, 1.2, jz)),
             ("crane_cab", (0.5, -2.2, jz - 2.4), (2.5, -0.6, jz)),
             ("crane_apex", (-0.5, -0.5, jz), (0.5, 0.5, jz + 6.0))]
    trolley = uniform(0.5, 0.9) * jib_len
    parts.append(("crane_hook_cable", (trolley - 0.04, -0.04, jz - 12.0), (trolley + 0.04, 0.04, jz)))
    parts.append(("crane_hook_block", (trolley - 0.4, -0.4, jz - 13.2), (trolley + 0.4, 0.4, jz - 12.0)))
    for name, lo, hi in parts:
        tris = box((cx + lo[0], cy + lo[1], lo[2]), (cx + hi[0], cy + hi[1], hi[2]))
        crane.add(name, rotate_z(tris, (cx, cy), slew))
    meshes["crane"] = crane
    params["crane_low"] = jz - 13.2

    # --- containers, clutter, puddles on the floor ---------------------------------------------
    x_bow = x_stern + length
    free = []  # (x0, x1) stretches of floor clear of the hull at both ends
    free.append((INNER_X0 + 9.0, x_stern - 1.0))  # stern gap, start pose kept clear
    free.append((x_bow + 1.0, HEAD_STEP_X - 0.5))
    containers = []
    n_containers = 1 + int(rng.random() * 3)
    for k in range(n_containers):
        lx = 6.058 if rng.random() < 0.6 else 12.192
        lo_x, hi_x = free[k % 2]
        if hi_x - lo_x < 3.5:
            lo_x, hi_x = free[(k + 1) % 2]
        along = hi_x - lo_x >= lx + 1.0
        sx, sy = (lx, 2.438) if along else (2.438, lx)
        x0 = lo_x + (hi_x - lo_x - sx) * rng.random()
        y_side = 1.0 if k % 2 == 0 else -1.0
        y0 = y_side * (STEP_Y - 1.0 - rng.random() * 3.0) - (sy if y_side > 0 else 0.0)
        c = ((x0 + 0.5 * sx, y0 + 0.5 * sy))
        tris = box((x0, y0, FLOOR_TOP), (x0 + sx, y0 + sy, FLOOR_TOP + 2.591))
        mesh = Mesh()
        mesh.add("container_%d" % k, rotate_z(tris, c, math.radians(uniform(-4.0, 4.0))))
        containers.append("container_%d" % k)
        meshes["container_%d" % k] = mesh

    clutter = Mesh()
    for k in range(24):
        lo_x, hi_x = free[k % 2]
        x = uniform(lo_x + 0.5, max(lo_x + 0.6, hi_x - 0.5))
        y = uniform(-STEP_Y + 0.8, STEP_Y - 0.8)
        if k % 3 == 0:
            w, d, h = uniform(0.6, 1.4), uniform(0.6, 1.4), uniform(0.4, 1.0)
            clutter.add("clutter_box_%d" % k, rotate_z(
                box((x - w / 2, y - d / 2, FLOOR_TOP), (x + w / 2, y + d / 2, FLOOR_TOP + h)),
                (x, y), rng.random() * math.pi))
        else:
            clutter.add("clutter_drum_%d" % k, cylinder(x, y, FLOOR_TOP, FLOOR_TOP + 0.88,
                                                        0.29, 28))
    meshes["clutter"] = clutter

    puddles = Mesh()
    for k in range(6 + int(rng.random() * 5)):
        px, py = uniform(2.0, 143.0), uniform(-13.5, 13.5)
        if abs(py - y_ship) < 1.5:
            py = y_ship + math.copysign(2.5, py - y_ship)
        r0 = uniform(0.6, 2.2)
        n = 14
        ring = []
        for j in range(n):
            a = 2 * math.pi * j / n
            r = r0 * uniform(0.7, 1.15)
            ring.append((px + 1.6 * r * math.cos(a), py + r * math.sin(a)))
        z0, z1 = FLOOR_TOP, FLOOR_TOP + 0.012
        tris = []
        for j in range(n):
            (xa, ya), (xb, yb) = ring[j], ring[(j + 1) % n]
            a0, b0, a1, b1 = (xa, ya, z0), (xb, yb, z0), (xa, ya, z1), (xb, yb, z1)
            tris += [(a0, b0, b1), (a0, b1, a1), ((px, py, z1), a1, b1), ((px, py, z0), b0, a0)]
        puddles.add("puddle_%d" % k, tris)
    meshes["puddles"] = puddles

    params.update(length=length, beam=beam, depth=depth, deck_z=deck_z, x_stern=x_stern,
                  y_ship=y_ship, half_beam_max=max(half_beam(i / 100) for i in range(101)),
                  containers=containers, crane=(cx, cy, height, jib_len))
    return meshes, params, rng


BASE_COLOURS = [  # scene object, class, base colour (linear RGB)
    ("floor", "Floor", (0.45, 0.42, 0.38)),
    ("puddles", "Floor", (0.16, 0.22, 0.26)),
    ("harbor_walls", "Harbor wall", (0.62, 0.60, 0.55)),
    ("vessel", "Vessel", (0.70, 0.22, 0.16)),
    ("keel_blocks", "Unknown", (0.42, 0.30, 0.20)),
    ("crane", "Unknown", (0.95, 0.75, 0.10)),
    ("clutter", "Unknown", (0.30, 0.45, 0.30)),
]
CONTAINER_COLOURS = [(0.15, 0.35, 0.65), (0.70, 0.35, 0.12), (0.20, 0.50, 0.30)]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    here = os.path.dirname(os.path.abspath(__file__))
    parser.add_argument("--out", default=os.path.join(here, "..", "..", "scenes", "shipyard"))
    args = parser.parse_args()

    meshes, p, rng = build(args.seed)
    for mesh_name, mesh in meshes.items():
        for obj_name, tris in mesh.objects:
            check_closed(mesh_name + "/" + obj_name, tris)

    corridor = STEP_Y - (p["half_beam_max"] + abs(p["y_ship"]))
    if corridor < MIN_CORRIDOR:
        raise SystemExit("hull to wall corridor %.2f m; expected >= %.1f m" % (corridor,
                                                                             MIN_CORRIDOR))
    # The UAV must be able to cross over the deck (hatch covers 0.6 m high, planner radius 0.6 m).
    ws_top = max(WALL_TOP - 0.4, p["deck_z"] + 2.8)
    ws_min = (INNER_X0 + MARGIN, -(STEP_Y - MARGIN), FLOOR_TOP + 1.0)
    ws_max = (HEAD_STEP_X - MARGIN, STEP_Y - MARGIN, ws_top)
    if p["crane_low"] < ws_top + 3.0:
        raise SystemExit("crane hook at z %.1f reaches into the workspace" % p["crane_low"])
    assess_min = (INNER_X0 - 0.1, -(INNER_Y + 0.1), 0.0)
    assess_max = (INNER_X1 + 0.1, INNER_Y + 0.1, max(WALL_TOP, p["deck_z"] + 0.7))

    # Only triangles that start within 6 m in x can be closer than 6 m.
    clearance = min(point_triangle_distance(START, t) for mesh in meshes.values()
                    for _, tris in mesh.objects for t in tris
                    if min(v[0] for v in t) < START[0] + 6.0)
    if clearance < 3.0:
        raise SystemExit("start pose is only %.2f m from the scene; expected >= 3 m" % clearance)

    os.makedirs(os.path.join(args.out, "meshes"), exist_ok=True)
    total = 0
    for name, mesh in meshes.items():
        header = ["shipyard %s, generated by bench/tools/gen_shipyard.py --seed %d" %
                  (name, args.seed), "metres, z up"]
        total += mesh.write_obj(os.path.join(args.out, "meshes", name + ".obj"), header)
    if not 20000 <= total <= 200000:
        raise SystemExit("%d triangles; expected 20000 .. 200000" % total)

    def jitter(c):
        return ", ".join("%.3f" % min(1.0, max(0.0, v + 0.06 * (2.0 * rng.random() - 1.0)))
                         for v in c)

    def vec(v):
        return ", ".join(fmt(x) for x in v)

    lines = [
        "# Generated by bench/tools/gen_shipyard.py --seed %d; do not edit by hand." % args.seed,
        "# vessel %.2f x %.2f m, depth %.2f m, deck at z %.2f; crane at x %.1f, %.1f m high" %
        (p["length"], p["beam"], p["depth"], p["deck_z"], p["crane"][0], p["crane"][2]),
        "name: shipyard",
        "classes: [Unknown, Sky, Floor, Vessel, Harbor wall]",
        "pivot: Unknown",
        "sky: Sky",
        "workspace: {min: [%s], max: [%s]}" % (vec(ws_min), vec(ws_max)),
        "assessment: {min: [%s], max: [%s]}" % (vec(assess_min), vec(assess_max)),
        "start: {position: [%s], yaw_deg: 0}" % vec(START),
        "objects:",
    ]
    for name, cls, colour in BASE_COLOURS:
        lines.append("  - {name: %s, mesh: meshes/%s.obj, class: %s, colour: [%s]}" %
                     (name, name, cls, jitter(colour)))
    for k, name in enumerate(p["containers"]):
        lines.append("  - {name: %s, mesh: meshes/%s.obj, class: Unknown, colour: [%s]}" %
                     (name, name, jitter(CONTAINER_COLOURS[k % 3])))
    with open(os.path.join(args.out, "scene.yaml"), "w", newline="\n") as f:
        f.write("\n".join(lines) + "\n")
    print("shipyard seed %d: %d triangles, vessel %.1f x %.1f m, corridor %.2f m, "
          "start clearance %.2f m, written to %s" %
          (args.seed, total, p["length"], p["beam"], corridor, clearance,
           os.path.normpath(args.out)))


if __name__ == "__main__":
    main()
