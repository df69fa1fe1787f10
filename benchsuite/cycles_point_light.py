#!/usr/bin/env python3
"""Checks blender_bake.py's point lights against a closed form: one point light of intensity I
(W/sr, as in our scenes) at height h above a plane of reflectance rho, nothing else, a black
world. At a point of the plane at distance d from the light the reflected radiance is
rho * I * h / (pi * d^3) (rho*I/(pi*h^2) directly below), with no indirect light and no noise
(a point light's direct light at a vertex is exact). That pins down how our intensity becomes
Blender's lamp power (4*pi*I at radius 0), which is easy to get wrong:

    python3 benchsuite/cycles_point_light.py [--samples 16]

Writes results/cycles_point_light.json.
"""

import argparse
import os

import numpy as np

import common

ap = argparse.ArgumentParser()
ap.add_argument("--samples", type=int, default=16)
args = ap.parse_args()

rho, h, intensity = 0.5, 2.0, [1.0, 2.0, 3.0]
# A 21 x 21 grid over [-4, 4]^2 in the plane y = 0, fronts up (+y), a vertex under the light.
g = np.linspace(-4.0, 4.0, 21)
pos = np.array([[x, 0.0, z] for z in g for x in g])
tris = []
for j in range(20):
    for i in range(20):
        a, b, c, d = j * 21 + i, j * 21 + i + 1, (j + 1) * 21 + i, (j + 1) * 21 + i + 1
        tris += [(a, c, b), (b, c, d)]  # counter-clockwise seen from +y
rad, out = common.cycles_bake({"positions": pos.reshape(-1).tolist(), "triangles": np.array(tris).reshape(-1).tolist(),
                              "face_material": [0] * len(tris),
                              "materials": [{"reflectance": [rho] * 3, "emission": [0.0] * 3}],
                              "lights": [{"position": [0.0, h, 0.0], "intensity": intensity}]}, args.samples)
d = np.linalg.norm(pos - [0.0, h, 0.0], axis=1)
expected = rho * np.array(intensity)[None, :] * h / (np.pi * d[:, None] ** 3)
ratio = rad / expected
below = int(np.argmin(d))
res = {"blender": out["blender"], "samples": args.samples, "reflectance": rho, "height": h, "intensity": intensity,
       "lamp": "POINT, radius 0, power 4*pi*I", "vertices": len(rad),
       "expected_below": expected[below].tolist(), "measured_below": rad[below].tolist(),
       "ratio_below": ratio[below].tolist(), "ratio_mean": float(ratio.mean()),
       "ratio_min": float(ratio.min()), "ratio_max": float(ratio.max()), "seconds": out["runs"][0]["seconds"]}
print(res)
common.dump(os.path.join(common.ROOT, "benchsuite", "results", "cycles_point_light.json"), res)
