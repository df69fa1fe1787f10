#!/usr/bin/env python3
"""Checks that the Cycles bake measures the quantity we compare: in scenes/furnace.json (a closed
box, reflectance 0.5, emitted radiance 1) the outgoing radiance is L = Le/(1-rho) = 2, and the
DIFFUSE bake (direct + indirect + colour) must give the reflected part rho*L = 1, which is what
our L = B/pi is on a surface that does not emit. Run with the same settings as the benchmark:

    python3 benchsuite/cycles_furnace.py [--samples 256]

Writes results/cycles_furnace.json.
"""

import argparse
import os

import numpy as np

import common

ap = argparse.ArgumentParser()
ap.add_argument("--samples", type=int, default=256)
args = ap.parse_args()

scene = common.reference.load_scene(os.path.join(common.ROOT, "scenes", "furnace.json"))
tris, mats = [], []
names = list(scene["objects"])
for k, (name, parts) in enumerate(scene["objects"].items()):
    for part in parts:
        # Subdivide each triangle 4x so there are interior vertices too.
        for a, b, c in part["triangles"]:
            ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
            for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)):
                tris.append(t)
                mats.append(k)
material = [scene["objects"][n][0]["material"] for n in names]
tris = np.array(tris)
rad, out = common.cycles_bake({"positions": tris.reshape(-1).tolist(), "triangles": list(range(3 * len(tris))),
                              "face_material": mats,
                              "materials": [{"reflectance": list(map(float, m["reflectance"])),
                                              "emission": list(map(float, m["emission"]))} for m in material]},
                              args.samples)
rho, le = material[0]["reflectance"][0], material[0]["emission"][0]
expected = rho * le / (1 - rho)
mean, se = rad.mean(0), rad.std(0, ddof=1) / np.sqrt(len(rad))
res = {"blender": out["blender"], "samples": args.samples, "vertices": len(rad), "expected_reflected_radiance": expected,
       "mean": mean.tolist(), "standard_error_of_mean": se.tolist(), "min": rad.min(0).tolist(), "max": rad.max(0).tolist(),
       "seconds": out["runs"][0]["seconds"]}
print(res)
common.dump(os.path.join(common.ROOT, "benchsuite", "results", "cycles_furnace.json"), res)
