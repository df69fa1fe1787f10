"""The Cornell box as exporters write it (32 triangles) against the 16-quad file, at the 10k-vertex
size of the benchsuite: whole-process wall time in alternating pairs, and the per-vertex error
against Mitsuba at the same sampled vertices (issue 19's target: 1% median in at most 0.5 s wall,
for the triangulated file too).

    cargo build --release -p radiosity-cli
    nice -n 10 python3 benchsuite/triangles.py [--pairs 3] [--out benchsuite/results/quick/triangles.json]

Both files mesh into the same elements (the triangles are merged into their quads), so their
bakes have the same vertices; the points are sampled as bench.py samples them, from the
quads' draft bake, and the reference is bench.py's Mitsuba estimator (800 points, 16,384 paths).
Besides the scenes' stop (1e-3 of the emitted power unshot) it bakes the draft preset stopped
earlier, as a user after 1% would (`--stop`): the unshot rest is the ambient term's estimate.
"""

import argparse
import os
import shutil
import tempfile

import numpy as np

import bench
from common import ROOT, read_ply, rel_error, summarize, dump

SCENES = {"16 quads": os.path.join(ROOT, "scenes", "cornell_box.json"),
          "32 triangles": os.path.join(ROOT, "scenes", "cornell_box_triangles.json")}
# (preset, stop): the scenes' own stop (1e-3), and earlier stops that a user after 1% would pick.
CONFIGS = [("draft", 1e-3), ("default", 1e-3), ("draft", 3e-3), ("draft", 5e-3), ("draft", 1e-2)]


def bake(binary, scene, out, config):
    quality, stop = config
    cmd = [binary, "bake", scene, "-o", out + ".ply", "--report", out + ".json", "--elements",
           str(bench.SIZES["10k"]), "--form-factors", "hemicube", "--quality", quality, "--stop", str(stop),
           "--threads", "2", "--quiet"]
    rc, wall, rss, err = bench.run_timed(cmd, 120)
    if rc != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {err[-300:]}")
    return wall, rss


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "radiosity"))
    ap.add_argument("--pairs", type=int, default=3, help="alternating timed runs per file and preset")
    ap.add_argument("--out", default=os.path.join(ROOT, "benchsuite", "results", "quick", "triangles.json"))
    args = ap.parse_args()
    work = tempfile.mkdtemp(prefix="benchsuite-triangles-")
    binary = os.path.join(work, "radiosity")
    shutil.copy(args.binary, binary)  # others may rebuild target/ while we measure
    name = lambda f, c: os.path.join(work, f"{f.replace(' ', '_')}_{c[0]}_{c[1]}")
    walls = {(f, c): [] for f in SCENES for c in CONFIGS}
    for c in CONFIGS:
        for k in range(args.pairs):
            for f, scene in SCENES.items():
                wall, _ = bake(binary, scene, name(f, c), c)
                walls[(f, c)].append(wall)
    # The points: bench.py's sampling, over the vertices all four bakes share.
    runs = [{"size": "10k", "ply": name(f, c) + ".ply"} for f in SCENES for c in CONFIGS]
    cfg = {"sizes": ["10k"], "ref_points": 800, "ref_spp": 16384}
    scene = bench.reference.load_scene(SCENES["16 quads"])
    pts = bench.stage_points(cfg, {"runs": runs}, scene)
    mits = bench.Mitsuba(2)
    ref = bench.stage_reference(cfg, pts, mits)
    refv = np.array(ref["10k"]["radiance"])
    rows = []
    for c in CONFIGS:
        for f in SCENES:
            ply = name(f, c) + ".ply"
            vals, found = bench.values_at(ply, pts["points"]["10k"])
            err = summarize(rel_error(vals[found], refv[found]))
            rep = bench.load(ply[:-4] + ".json")["solver"]
            rows.append({"file": f, "quality": c[0], "stop": c[1], "walls": walls[(f, c)],
                         "n_vertices": len(read_ply(ply)[0]),
                         "n_elements": rep["n_elements"], "shots": rep["shots"], "n_missing": int((~found).sum()),
                         **err})
    dump(args.out, {"reference_se_median": ref["10k"]["relative_se_median"], "rows": rows})
    print("| file | preset | stop | vertices | elements | shots | wall (each run) | median | p90 |")
    print("|---|---|---:|---:|---:|---:|---|---:|---:|")
    for r in rows:
        w = " / ".join(f"{x:.2f}" for x in r["walls"])
        print(f"| {r['file']} | {r['quality']} | {r['stop']:g} | {r['n_vertices']:,} | {r['n_elements']:,} | "
              f"{r['shots']:,} | {w} s | "
              f"{r['median'] * 100:.2f}% | {r['p90'] * 100:.2f}% |")
    print(f"reference standard error: median {ref['10k']['relative_se_median'] * 100:.2f}%")
    shutil.rmtree(work)
    os._exit(0)  # Dr.Jit's thread pool can hang interpreter shutdown


if __name__ == "__main__":
    main()
