#!/usr/bin/env python3
"""radiosity's benchsuite: time to a given per-vertex accuracy on the Cornell box, for our bake,
Blender Cycles' vertex-colour bake and Mitsuba 3's per-vertex path-traced estimates, measured
side by side in one run; plus our scale series. See benchsuite/README.md.

    nice -n 10 python3 benchsuite/bench.py --quick        # about 20 minutes on 2 cores
    nice -n 10 python3 benchsuite/bench.py                # full: more sizes, samples, seeds

Stages (each writes results/<mode>/<stage>.json and is skipped when that file exists, so a run
can be resumed; --redo STAGE forces one): ours, points, reference, accuracy, mitsuba, cycles,
scale, summary.
"""

import argparse
import csv
import json
import os
import re
import subprocess
import sys
import time

import numpy as np

import common
from common import reference, read_ply, classify_vertices, rel_error, summarize, key_positions, dump, load

ROOT = common.ROOT
SCENE = os.path.join(ROOT, "scenes", "cornell_box.json")
METHODS = ["hemicube", "raycast", "analytic"]
QUALITIES = ["draft", "default", "high"]

# --elements giving about 2,500, 10,000 and 40,000 bake vertices on the Cornell box (vertices
# are about 0.86 x elements before refinement).
SIZES = {"2.5k": 2900, "10k": 11600, "40k": 46500}


def mode_config(quick):
    if quick:
        return {"sizes": ["2.5k", "10k", "40k"], "budget": 120.0, "ref_points": 800, "ref_spp": 16384,
                "mitsuba_spp": [4, 16, 64, 256, 1024], "cycles_samples": [16, 64, 256], "cycles_seeds": [1, 2],
                "scale": [1000, 10000, 100000, 1000000], "scale_limit": 60.0}
    return {"sizes": ["2.5k", "10k", "40k"], "budget": 180.0, "ref_points": 1500, "ref_spp": 65536,
            "mitsuba_spp": [4, 16, 64, 256, 1024, 4096], "cycles_samples": [16, 64, 256, 1024],
            "cycles_seeds": [1, 2], "scale": [1000, 10000, 100000, 1000000], "scale_limit": 600.0}


def run_timed(cmd, timeout):
    """Runs cmd under /usr/bin/time -v: (returncode, wall seconds, max RSS bytes, stderr)."""
    t = time.time()
    try:
        p = subprocess.run(["/usr/bin/time", "-v"] + cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, time.time() - t, None, "timeout"
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr)
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", p.stderr)
    w = 0.0
    for part in wall.group(1).split(":"):
        w = 60 * w + float(part)
    return p.returncode, w, int(rss.group(1)) * 1024 if rss else None, p.stderr


def bake_cmd(binary, out, elements, method, quality, extra=()):
    return [binary, "bake", SCENE, "-o", out + ".ply", "--report", out + ".json", "--elements", str(elements),
            "--form-factors", method, "--quality", quality, "--threads", "2", "--quiet", *extra]


# ---------------------------------------------------------------------------------------------


def stage_ours(cfg, work, binary):
    rows = []
    for size in cfg["sizes"]:
        for method in METHODS:
            prev = None
            for quality in QUALITIES:
                name = f"{size}_{method}_{quality}"
                out = os.path.join(work, "ours", name)
                os.makedirs(os.path.dirname(out), exist_ok=True)
                # Predict from the same method and quality one size down (cost grows about as n^2),
                # or from the preset below at this size (draft -> default about 2x).
                smaller = [r for r in rows if r["method"] == method and r["quality"] == quality and r["seconds_wall"]]
                guess = None
                if smaller:
                    r = smaller[-1]
                    guess = r["seconds_wall"] * (SIZES[size] / SIZES[r["size"]]) ** 2
                elif prev is not None and prev["seconds_wall"]:
                    guess = prev["seconds_wall"] * 2
                if guess is not None and guess > cfg["budget"]:
                    print(f"ours {name}: skipped (predicted {guess:.0f} s > {cfg['budget']:.0f} s)", flush=True)
                    rows.append({"size": size, "method": method, "quality": quality, "elements_arg": SIZES[size],
                                 "skipped": f"predicted {guess:.0f} s", "seconds_wall": None})
                    prev = rows[-1]
                    continue
                side = out + ".time.json"
                if os.path.exists(side):  # measured by an earlier, interrupted run
                    (wall, rss), rc, err = load(side)[:2], 0, ""
                else:
                    rc, wall, rss, err = run_timed(bake_cmd(binary, out, SIZES[size], method, quality), cfg["budget"] * 1.3)
                    if rc == 0:
                        dump(side, [wall, rss, os.getloadavg()[0]])
                if rc != 0:
                    print(f"ours {name}: failed ({err[-300:]})", flush=True)
                    rows.append({"size": size, "method": method, "quality": quality, "elements_arg": SIZES[size],
                                 "skipped": "timeout" if rc is None else f"exit {rc}", "seconds_wall": None})
                    prev = rows[-1]
                    continue
                rep = load(out + ".json")["solver"]
                pos, _, _, tris = read_ply(out + ".ply")
                row = {"size": size, "method": method, "quality": quality, "elements_arg": SIZES[size],
                       "seconds_solve": rep["seconds"], "seconds_wall": wall, "max_rss_bytes": rss,
                       "shots": rep["shots"], "unshot_fraction": rep["unshot_fraction"], "n_patches": rep["n_patches"],
                       "n_elements": rep["n_elements"], "n_vertices": len(pos), "n_triangles": len(tris),
                       "rays": rep["rays"], "ply": out + ".ply", "load_average": load(side)[2]}
                rows.append(row)
                prev = row
                print(f"ours {name}: {wall:.2f} s wall, {rep['seconds']:.2f} s solve, {rss / 2**20:.0f} MiB, "
                      f"{len(pos)} vertices, {rep['n_elements']} elements, {rep['shots']} shots", flush=True)
    return {"runs": rows}


def base_bake(ours, size):
    for r in ours["runs"]:
        if r["size"] == size and r.get("ply"):
            return r["ply"]
    return None


def stage_points(cfg, ours, scene):
    """Per size: the usable vertices of the first bake at that size and a seeded sample of them."""
    out = {}
    tol = 1e-3 * scene["diagonal"]
    for size in cfg["sizes"]:
        ply = base_bake(ours, size)
        if ply is None:
            continue
        pos, nrm, _, _ = read_ply(ply)
        owner, ok, polys = classify_vertices(scene, pos, nrm, tol)
        # Only vertices every bake of this size has (refinement adds different ones per method).
        common_keys = None
        for r in ours["runs"]:
            if r["size"] == size and r.get("ply"):
                ks = set(key_positions(read_ply(r["ply"])[0], 1.0))
                common_keys = ks if common_keys is None else common_keys & ks
        ok &= np.array([k in common_keys for k in key_positions(pos, 1.0)])
        idx = np.where(ok)[0]
        rng = np.random.default_rng(12345)
        pick = np.sort(rng.choice(idx, size=min(cfg["ref_points"], len(idx)), replace=False))
        out[size] = {"ply": ply, "n_vertices": len(pos), "n_usable": int(len(idx)), "n_unassigned": int((owner < 0).sum()),
                     "index": pick.tolist(), "position": pos[pick].tolist(),
                     "normal": (nrm[pick] / np.linalg.norm(nrm[pick], axis=1)[:, None]).tolist(),
                     "object": [polys[owner[i]]["object"] for i in pick]}
        print(f"points {size}: {len(pos)} vertices, {len(idx)} usable, {len(pick)} sampled, "
              f"{(owner < 0).sum()} not on any polygon", flush=True)
    return {"crease_tolerance": tol, "points": out}


class Mitsuba:
    """Mitsuba 3 and one of our scenes, built by reference.py, with the per-point estimator."""

    def __init__(self, threads, scene_path=SCENE):
        import mitsuba as mi
        import drjit as dr
        mi.set_variant("llvm_ad_rgb")
        dr.set_thread_count(threads)
        self.mi, self.dr = mi, dr
        self.scene = reference.load_scene(scene_path)
        self.tmp = os.path.join("/tmp", f"benchsuite-mitsuba-{os.getpid()}")
        os.makedirs(self.tmp, exist_ok=True)
        t = time.time()
        self.mscene = reference.build_mitsuba(self.scene, self.tmp, 16, 16)
        self.integrator = mi.load_dict({"type": "path", "max_depth": -1})
        self.load_seconds = time.time() - t
        self.eps = 2e-5 * self.scene["diagonal"]
        first = next(iter(self.scene["objects"].values()))[0]["triangles"][0]
        n = np.cross(first[1] - first[0], first[2] - first[0])
        self.estimate(first.mean(0)[None], (n / np.linalg.norm(n))[None], 64, 0)  # compile once

    def estimate(self, pos, nrm, spp, seed, max_rays=1 << 21):
        """Mean radiance over spp paths per point and its standard error (n,3) each."""
        s1 = np.zeros((len(pos), 3))
        s2 = np.zeros((len(pos), 3))
        per = max(1, max_rays // spp)
        b = 0
        for c in range(0, len(pos), per):
            P, N = pos[c:c + per], nrm[c:c + per]
            # Many paths per point: split spp when one point's paths alone exceed the batch.
            reps = max(1, spp // max_rays)
            k = spp // reps
            for r in range(reps):
                L, _ = reference.trace_back(self.mscene, self.integrator, np.repeat(P, k, 0), np.repeat(N, k, 0),
                                            self.eps, seed * 7919 + b)
                b += 1
                L = L.reshape(len(P), k, 3)
                s1[c:c + per] += L.sum(1)
                s2[c:c + per] += (L * L).sum(1)
        mean = s1 / spp
        se = np.sqrt(np.maximum(s2 / spp - mean**2, 0) / max(spp - 1, 1))
        return mean, se


def lazy_mitsuba(scene_path):
    """A getter that builds the Mitsuba scene on its first call only (stages that find their
    results stored never need it)."""
    made = []

    def get():
        if not made:
            made.append(Mitsuba(2, scene_path))
        return made[0]

    return get


def stage_reference(cfg, pts, mits):
    out = {}
    for size, p in pts["points"].items():
        t = time.time()
        mean, se = mits.estimate(np.array(p["position"]), np.array(p["normal"]), cfg["ref_spp"], seed=1000 + len(out))
        dt = time.time() - t
        lit = np.linalg.norm(mean, axis=1) > 0
        rel_se = np.linalg.norm(se[lit], axis=1) / np.linalg.norm(mean[lit], axis=1)
        out[size] = {"n_dark": int((~lit).sum()), "radiance": mean.tolist(), "standard_error": se.tolist(), "spp": cfg["ref_spp"], "seconds": dt,
                     "relative_se_median": float(np.median(rel_se)), "relative_se_p90": float(np.percentile(rel_se, 90))}
        print(f"reference {size}: {len(mean)} points x {cfg['ref_spp']} paths in {dt:.1f} s, relative standard error "
              f"median {np.median(rel_se) * 100:.3f}% p90 {np.percentile(rel_se, 90) * 100:.3f}%", flush=True)
    return out


def values_at(ply, p):
    """A bake's radiance at the sampled points of its size, matched by position."""
    pos, _, rad, _ = read_ply(ply)
    keys = {k: i for i, k in enumerate(key_positions(pos, 1.0))}
    want = key_positions(np.array(p["position"]), 1.0)
    idx = np.array([keys.get(k, -1) for k in want])
    return rad[np.maximum(idx, 0)], idx >= 0


def stage_accuracy(ours, pts, ref):
    rows = []
    for r in ours["runs"]:
        if not r.get("ply") or r["size"] not in ref:
            continue
        vals, found = values_at(r["ply"], pts["points"][r["size"]])
        refv = np.array(ref[r["size"]]["radiance"])
        err = rel_error(vals[found], refv[found])
        # RMS can be dominated by a few vertices next to a contact shadow; the median and p90 are
        # the headline numbers.
        rows.append({**{k: v for k, v in r.items() if k != "ply"}, **summarize(err), "n_missing": int((~found).sum())})
        print(f"accuracy {r['size']} {r['method']} {r['quality']}: median {rows[-1]['median'] * 100:.2f}% "
              f"p90 {rows[-1]['p90'] * 100:.2f}% rms {rows[-1]['rms'] * 100:.2f}%", flush=True)
    return {"runs": rows}


def stage_mitsuba(cfg, ours, pts, ref, mits, size="10k"):
    """Mitsuba's per-vertex estimate for every vertex of the bake at `size`, timed, with its
    error measured at the sampled points."""
    ply = pts["points"][size]["ply"]
    pos, nrm, _, _ = read_ply(ply)
    p = pts["points"][size]
    refv = np.array(ref[size]["radiance"])
    rows = []
    for spp in cfg["mitsuba_spp"]:
        t = time.time()
        mean, _ = mits.estimate(pos, nrm, spp, seed=50 + spp)
        dt = time.time() - t
        err = rel_error(mean[np.array(p["index"])], refv)
        rows.append({"spp": spp, "seconds": dt, "n_vertices": len(pos), **summarize(err)})
        print(f"mitsuba {size} {spp} spp: {dt:.2f} s for {len(pos)} vertices, median {rows[-1]['median'] * 100:.2f}% "
              f"p90 {rows[-1]['p90'] * 100:.2f}%", flush=True)
    return {"size": size, "load_seconds": mits.load_seconds, "mitsuba": mits.mi.__version__,
            "drjit": mits.dr.__version__, "variant": "llvm_ad_rgb", "runs": rows}


def blender_input(ply, scene, path, scale=1e-3):
    """blender_bake.py's input: our bake's mesh (scaled by `scale`, mm to m for the Cornell
    box), each triangle's material from the polygon its vertices lie on, and the point lights
    (intensity times scale^2, so the irradiance stays the same)."""
    pos, nrm, _, tris = read_ply(ply)

    def key(m):
        return tuple(map(float, m["reflectance"])), tuple(map(float, m["emission"]))

    index = {}
    for p in common.scene_polygons(scene):
        index.setdefault(key(p["material"]), len(index))
    if len(index) == 1:  # one material (zdm2's are all the default grey): no polygon lookup needed
        face_material = [0] * len(tris)
    else:
        owner, _, polys = classify_vertices(scene, pos, nrm, 1e-3 * scene["diagonal"])
        if (owner < 0).any():
            # A vertex on no polygon (should not happen): give it its triangle's other corners' polygon.
            print(f"warning: {(owner < 0).sum()} vertices not on a polygon", flush=True)
        if (np.max(owner[tris], axis=1) < 0).any():
            raise ValueError("a triangle has no vertex on a scene polygon: its material is unknown")
        face_material = [index[key(polys[k]["material"])] for k in np.max(owner[tris], axis=1)]
    lights = []
    for light in scene["lights"]:
        if light["type"] != "point":
            raise ValueError(f"blender_bake.py has no {light['type']} lights")
        lights.append({"position": [c * scale for c in light["position"]],
                       "intensity": [i * scale**2 for i in light["intensity"]]})
    dump(path, {"positions": (pos * scale).reshape(-1).tolist(), "triangles": tris.reshape(-1).tolist(),
                "face_material": face_material,
                "materials": [{"reflectance": list(r), "emission": list(e)} for r, e in index], "lights": lights})


def stage_cycles(cfg, pts, ref, scene, work, size="10k"):
    ply = pts["points"][size]["ply"]
    src = os.path.join(work, "cycles_in.json")
    dst = os.path.join(work, "cycles_out.json")
    blender_input(ply, scene, src)
    cmd = ["blender", "-b", "--factory-startup", "--python", os.path.join(ROOT, "benchsuite", "blender_bake.py"), "--",
           src, dst, "--samples", ",".join(map(str, cfg["cycles_samples"])),
           "--seeds", ",".join(map(str, cfg["cycles_seeds"])), "--threads", "2"]
    rc, wall, rss, err = run_timed(cmd, 3600)
    out = load(dst)
    p = pts["points"][size]
    idx = np.array(p["index"])
    refv = np.array(ref[size]["radiance"])
    rows = []
    for r in out["runs"]:
        rad = np.array(r["radiance"]).reshape(-1, 3)[idx]
        err_ = rel_error(rad, refv)
        rows.append({"samples": r["samples"], "seed": r["seed"], "seconds": r["seconds"], "result": r["result"],
                     **summarize(err_)})
        print(f"cycles {size} {r['samples']} spp seed {r['seed']}: {r['seconds']:.1f} s, median {rows[-1]['median'] * 100:.2f}% "
              f"p90 {rows[-1]['p90'] * 100:.2f}%", flush=True)
    return {"size": size, "blender": out["blender"], "process_seconds": wall, "max_rss_bytes": rss, "runs": rows}


def stage_scale(cfg, work, binary):
    rows = []
    for n in cfg["scale"]:
        out = os.path.join(work, "scale", str(n))
        os.makedirs(os.path.dirname(out), exist_ok=True)
        # Past the time limit the run stops early and writes its solution: the time to 1e-3 is then
        # extrapolated from the shot rate (the shots needed grow about in proportion to patches).
        limit = cfg["scale_limit"]
        extra = ["--time-limit", str(limit)]
        if n >= 1000000:
            if cfg.get("converge_1m"):
                limit = 7200.0
                extra = ["--time-limit", str(limit)]
            else:
                extra = ["--max-shots", "3"]
        rc, wall, rss, err = run_timed(bake_cmd(binary, out, n, "hemicube", "default", extra), limit * 3 + 600)
        if rc != 0:
            rows.append({"elements_arg": n, "skipped": "timeout" if rc is None else f"exit {rc}: {err[-200:]}"})
            print(f"scale {n}: failed {rows[-1]['skipped']}", flush=True)
            continue
        rep = load(out + ".json")["solver"]
        row = {"elements_arg": n, "n_elements": rep["n_elements"], "n_patches": rep["n_patches"], "shots": rep["shots"],
               "unshot_fraction": rep["unshot_fraction"], "seconds_solve": rep["seconds"], "seconds_wall": wall,
               "max_rss_bytes": rss, "bytes_per_element": rss / rep["n_elements"],
               "converged": rep["unshot_fraction"] <= 1e-3}
        rows.append(row)
        print(f"scale {n}: {rep['n_elements']} elements, {rep['shots']} shots, unshot {rep['unshot_fraction']:.2e}, "
              f"{rep['seconds']:.1f} s solve, {wall:.1f} s wall, {rss / 2**20:.0f} MiB, "
              f"{rss / rep['n_elements']:.0f} B/element", flush=True)
        for f in (out + ".ply",):
            if os.path.exists(f):
                os.remove(f)
    return {"runs": rows}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer reference paths, samples and a shorter scale series")
    ap.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "radiosity"))
    ap.add_argument("--work", default="/tmp/benchsuite-work", help="bakes and large intermediate files")
    ap.add_argument("--converge-1m", action="store_true",
                    help="run the scale series' 1M bake to convergence (about 40 minutes here) instead of 3 shots")
    ap.add_argument("--redo", default="", help="comma list of stages to recompute")
    ap.add_argument("--only", default="", help="comma list of stages to run (others must exist or are skipped)")
    args = ap.parse_args()
    cfg = mode_config(args.quick)
    cfg["converge_1m"] = args.converge_1m
    mode = "quick" if args.quick else "full"
    res = os.path.join(ROOT, "benchsuite", "results", mode)
    binary, only, stage = common.suite_setup(args, res, "")
    scene = reference.load_scene(SCENE)
    m = lazy_mitsuba(SCENE)

    ours = stage("ours", lambda: stage_ours(cfg, args.work, binary))
    pts = stage("points", lambda: stage_points(cfg, ours, scene)) if ours else None
    ref = stage("reference", lambda: stage_reference(cfg, pts, m())) if pts else None
    acc = stage("accuracy", lambda: stage_accuracy(ours, pts, ref)) if ref else None
    mit = stage("mitsuba", lambda: stage_mitsuba(cfg, ours, pts, ref, m())) if ref else None
    cyc = stage("cycles", lambda: stage_cycles(cfg, pts, ref, scene, args.work)) if ref else None
    scl = stage("scale", lambda: stage_scale(cfg, args.work, binary))
    if only and "summary" not in only:
        sys.stdout.flush()
        os._exit(0)
    import summary
    summary.write(res, mode, cfg, acc, mit, cyc, scl, ref)
    sys.stdout.flush()
    os._exit(0)  # Dr.Jit's thread pool can hang interpreter shutdown


if __name__ == "__main__":
    main()
