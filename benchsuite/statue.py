"""Many tiny polygons (issue 19's "scanned statue"): the Cornell box with a sphere of 81,920
triangles (an icosphere subdivided six times, radius 100 mm, standing on the floor beside the
short block), baked with shooter clusters and without, to show what a scene of facets far
smaller than a patch costs against the box alone.

    cargo build --release -p radiosity-cli
    python3 benchsuite/statue.py [--subdivisions 6] [--limit 300]

Prints, per run, elements, patches, shots, rays, unshot fraction, the solve's and the whole
process's time and max RSS. The unclustered run stops at `--limit` seconds of shooting.
"""

import argparse
import json
import math
import os
import re
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "radiosity")


def icosphere(subdivisions):
    """Unit icosphere: vertices and counter-clockwise (outward) triangles."""
    t = (1 + 5**0.5) / 2
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
             (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    verts = [tuple(c / math.sqrt(sum(x * x for x in v)) for c in v) for v in verts]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
             (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
             (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(subdivisions):
        cache, out = {}, []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = [(verts[a][i] + verts[b][i]) / 2 for i in range(3)]
                n = math.sqrt(sum(x * x for x in m))
                verts.append(tuple(x / n for x in m))
                cache[key] = len(verts) - 1
            return cache[key]

        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            out += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = out
    return verts, faces


def write_scene(work, subdivisions, clusters):
    obj = os.path.join(work, "statue.obj")
    n_faces = 20 * 4**subdivisions
    if not os.path.exists(obj):
        with open(os.path.join(ROOT, "scenes", "cornell_box.obj")) as f:
            box = f.read().rstrip() + "\n"
        n_box = sum(1 for line in box.splitlines() if line.startswith("v "))
        verts, faces = icosphere(subdivisions)
        centre, radius = (150.0, 100.5, 400.0), 100.0
        lines = [box.replace("mtllib cornell_box.mtl", "mtllib " + os.path.join(ROOT, "scenes", "cornell_box.mtl")),
                 "o statue", "usemtl white"]
        lines += ["v %.6f %.6f %.6f" % tuple(centre[i] + radius * v[i] for i in range(3)) for v in verts]
        lines += ["f %d %d %d" % (a + 1 + n_box, b + 1 + n_box, c + 1 + n_box) for a, b, c in faces]
        with open(obj, "w") as f:
            f.write("\n".join(lines) + "\n")
    with open(os.path.join(ROOT, "scenes", "cornell_box.json")) as f:
        spec = json.load(f)
    spec.pop("$schema", None)
    spec["objects"] = [{"obj": obj}]
    spec["solver"]["clusters"] = clusters
    path = os.path.join(work, f"statue_{'clusters' if clusters else 'patches'}.json")
    with open(path, "w") as f:
        json.dump(spec, f)
    return path, n_faces


def bake(scene, work, *args):
    report = os.path.join(work, "report.json")
    cmd = ["/usr/bin/time", "-f", "TIME %e %M", BIN, "bake", scene, "-o", os.path.join(work, "out.ply"),
           "--quiet", "--threads", "2", "--report", report, *args]
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    wall, rss = re.search(r"TIME ([0-9.]+) ([0-9]+)", done.stderr).groups()
    with open(report) as f:
        solver = json.load(f)["solver"]
    return float(wall), int(rss) / 1024, solver


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--subdivisions", type=int, default=6)
    ap.add_argument("--limit", type=float, default=300.0, help="seconds of shooting for the unclustered run")
    args = ap.parse_args()
    if not os.path.exists(BIN):
        raise SystemExit(f"{BIN} is missing: cargo build --release -p radiosity-cli")
    print("| run | polygons | elements | patches | shots | rays | unshot | solve | wall | max RSS |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as work:
        box = os.path.join(ROOT, "scenes", "cornell_box.json")
        with open(os.path.join(ROOT, "scenes", "cornell_box.obj")) as f:
            n_box = sum(1 for line in f if line.startswith("f "))
        runs = [("Cornell box alone", box, n_box, [])]
        for clusters in (True, False):
            scene, n = write_scene(work, args.subdivisions, clusters)
            extra = [] if clusters else ["--time-limit", str(args.limit)]
            runs.append((f"with the statue, {'clusters' if clusters else 'patch by patch'}", scene, n + n_box, extra))
        for label, scene, n_tris, extra in runs:
            wall, rss, s = bake(scene, work, *extra)
            print(f"| {label} | {n_tris:,} | {s['n_elements']:,} | {s['n_patches']:,} | {s['shots']:,} | "
                  f"{s['rays'] / 1e6:.1f}M | {s['unshot_fraction']:.1e} | {s['seconds']:.1f} s | {wall:.1f} s | "
                  f"{rss:.0f} MiB |", flush=True)


if __name__ == "__main__":
    main()
