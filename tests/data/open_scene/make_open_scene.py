"""Writes open_scene.obj: a ground square with a table, a box and a pillar under one point light,
no walls or roof, every planar face its own object (the box helpers are the furnished room's).

Units: metres; right-handed, y up; fronts wind counter-clockwise seen from the front. Run from
anywhere: python3 make_open_scene.py (writes beside this file)."""

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "furnished_room"))
from make_furnished_room import box, box_faces, table, write_scene  # noqa: E402


def main():
    objects = []
    # The ground, 10 x 10 around the origin, as a 3 x 3 grid whose centre cell (the table's
    # footprint) is its own object, ground_under_table: it lies wholly in the table's shadow.
    xs, zs = (-5.0, -0.6, 0.6, 5.0), (-5.0, -0.4, 0.4, 5.0)
    ground = []
    for i in range(3):
        for j in range(3):
            face = box_faces((xs[i], 0, zs[j]), (xs[i + 1], 0, zs[j + 1]), ["py"])["py"]
            if (i, j) == (1, 1):
                objects.append(("ground_under_table", "ground", [face]))
            else:
                ground.append(face)
    objects.insert(0, ("ground", "ground", ground))
    # The table under the lamp: a closed top slab (its underside at y = 0.7) on four legs that
    # stand on the ground and touch the slab.
    table(objects, (-0.6, 0.7, -0.4), (0.6, 0.75, 0.4), [(-0.55, -0.35), (0.49, -0.35), (0.49, 0.29), (-0.55, 0.29)], 0.06)
    # box1: a 1 m cube on the ground (no bottom face).
    box(objects, "box1", "box", (1.5, 0, -2.0), (2.5, 1.0, -1.0), ["py", "px", "mx", "pz", "mz"])
    # pillar: 0.4 x 3.2 x 0.4, its top 0.2 above the lamp, so the top sees only the open sky
    # and receives no light at all (its radiosity is exactly 0).
    box(objects, "pillar", "pillar", (-2.2, 0, 0.8), (-1.8, 3.2, 1.2), ["py", "px", "mx", "pz", "mz"])
    write_scene(HERE, "open_scene", ["Every planar face is its own object (the ground is eight coplanar cells around",
                                     "ground_under_table): box1_px is box1's side whose outward normal is +x."],
                objects)


if __name__ == "__main__":
    main()
