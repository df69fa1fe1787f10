"""Writes furnished_room.obj: a closed room with furniture, every planar face its own object.

Units: metres; right-handed, y up; fronts wind counter-clockwise seen from the front. Run from
anywhere: python3 make_furnished_room.py (writes beside this file)."""

import math
import os

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
W, H, D = 4.0, 2.6, 3.0  # room extent along x, y, z
AXES = {"px": (0, 1), "mx": (0, -1), "py": (1, 1), "my": (1, -1), "pz": (2, 1), "mz": (2, -1)}


def oriented(corners, normal):
    """The four corners in counter-clockwise order seen from the side `normal` points to."""
    c = np.array(corners, dtype=float)
    centre = c.mean(0)
    n = np.array(normal, dtype=float)
    t1 = c[0] - centre
    t1 -= n * np.dot(t1, n)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    ang = [math.atan2(np.dot(p - centre, t2), np.dot(p - centre, t1)) for p in c]
    c = c[np.argsort(ang)]
    assert np.dot(np.cross(c[1] - c[0], c[2] - c[0]), n) > 0
    return c


def box_faces(lo, hi, faces, rot_y_deg=0.0, pivot=None):
    """Faces of the box [lo, hi] named in `faces` (px, mx, py, my, pz, mz: the outward normal
    before rotation), each turned by rot_y_deg about the vertical axis through `pivot`."""
    lo, hi = np.array(lo, float), np.array(hi, float)
    a = math.radians(rot_y_deg)
    rot = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    pivot = np.array(pivot if pivot is not None else (lo + hi) / 2, float)
    out = {}
    for f in faces:
        axis, sign = AXES[f]
        corners = []
        for i in (0, 1):
            for j in (0, 1):
                p = np.where(np.arange(3) == axis, hi[axis] if sign > 0 else lo[axis], 0.0)
                others = [k for k in range(3) if k != axis]
                p[others[0]] = (lo, hi)[i][others[0]]
                p[others[1]] = (lo, hi)[j][others[1]]
                corners.append(p)
        n = np.zeros(3)
        n[axis] = sign
        c = oriented(corners, n)
        out[f] = [rot @ (p - pivot) + pivot for p in c]
    return out


def box(objects, prefix, mat, lo, hi, faces, rot_y_deg=0.0):
    """Appends the faces of box_faces as objects named prefix_top, prefix_bottom, prefix_px …"""
    for f, p in box_faces(lo, hi, faces, rot_y_deg).items():
        objects.append((f"{prefix}_{ {'py': 'top', 'my': 'bottom'}.get(f, f) }", mat, [p]))


def table(objects, lo, hi, legs, leg_size):
    """Appends a table: a closed top slab [lo, hi] (all six faces) on legs of leg_size square at
    the (x, z) corners `legs`, whose tops touch the slab's underside and whose bottoms stand on
    y = 0 (no top or bottom faces on the legs)."""
    box(objects, "table_top", "table", lo, hi, AXES)
    for k, (x, z) in enumerate(legs, 1):
        box(objects, f"table_leg{k}", "table", (x, 0, z), (x + leg_size, lo[1], z + leg_size),
            ["px", "mx", "pz", "mz"])


def write_scene(folder, stem, notes, objects):
    """Writes folder/stem.obj: a header naming the scene's README and generator, the units and
    the `notes`, then each (name, material, polygons) as an OBJ object."""
    header = [f"# The {stem.replace('_', ' ')} (tests/data/{stem}/README.md), written by make_{stem}.py.",
              "# Units: metres. Right-handed, y up; faces wind counter-clockwise seen from their front."]
    header += [f"# {n}" for n in notes] + [f"mtllib {stem}.mtl"]
    write(os.path.join(folder, f"{stem}.obj"), header, objects)
    print(len(objects), "objects")


def write(path, header, objects):
    lines = list(header)
    nv = 0
    for name, mat, polys in objects:
        lines += ["", f"o {name}", f"usemtl {mat}"]
        for poly in polys:
            for p in poly:
                lines.append("v " + " ".join(f"{round(float(x), 6):.10g}" for x in p))
            lines.append("f " + " ".join(str(nv + k + 1) for k in range(len(poly))))
            nv += len(poly)
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def main():
    objects = []
    # The room: each face seen from inside (its front faces into the room).
    room = box_faces((0, 0, 0), (W, H, D), ["py", "my", "px", "mx", "pz", "mz"])
    inward = {"my": ("floor", "floor"), "py": ("ceiling", "ceiling"), "mx": ("wall_mx", "red_wall"),
              "px": ("wall_px", "blue_wall"), "mz": ("wall_mz", "white_wall"), "pz": ("wall_pz", "white_wall")}
    for f, (name, mat) in inward.items():
        objects.append((name, mat, [room[f][::-1]]))  # reversed: the front faces inwards
    # The ceiling lamp: 1.0 x 0.6, 1 mm below the ceiling, facing down.
    lamp = box_faces((1.5, H - 0.001, 1.2), (2.5, H - 0.001, 1.8), ["my"])
    objects.append(("light", "light", [lamp["my"]]))
    # box1: a chest against the back wall (z = 3): its back face is coplanar with the wall,
    # touching it exactly, so it has no back face (pz) and no bottom (my).
    box(objects, "box1", "box", (0.3, 0, 2.45), (1.1, 0.9, D), ["py", "px", "mx", "mz"])
    # box2: free standing, turned 20 degrees about y (its faces keep their unrotated names).
    box(objects, "box2", "box", (0.6, 0, 0.75), (1.2, 0.45, 1.25), ["py", "px", "mx", "pz", "mz"], 20.0)
    # box3: a tall cabinet in the corner of wall_px (x = 4) and wall_pz (z = 3), touching both.
    box(objects, "box3", "cabinet", (3.45, 0, 2.4), (W, 1.8, D), ["py", "mx", "mz"])
    # The table: a closed top slab on four legs that stand on the floor.
    table(objects, (1.5, 0.72, 1.3), (2.7, 0.76, 2.1), [(1.55, 1.35), (2.60, 1.35), (2.60, 2.00), (1.55, 2.00)], 0.05)
    write_scene(HERE, "furnished_room", ["Every planar face is its own object: box1_px is box1's side whose outward normal is +x;",
                                         "wall_mx is the wall at x = 0 (the -x side of the room), facing +x into the room."],
                objects)


if __name__ == "__main__":
    main()
