#!/usr/bin/env python3
"""The zdm2 game level (benchsuite/scenes/zdm2: 70,754 triangles, three point lights) in the
benchsuite beside the Cornell box: time to a 5% and 2% median per-vertex error for our bake,
Mitsuba 3's per-vertex path tracing and Blender Cycles' vertex bake, all at the vertices of our
default bake. See benchsuite/README.md.

    nice -n 10 python3 benchsuite/zdm2.py --quick      # about 20 minutes on 2 cores

Stages (each writes results/<mode>/zdm2_<stage>.json and is skipped when that file exists;
--redo STAGE forces one): ours, points, reference, accuracy, mitsuba, cycles, then
zdm2_summary.md and zdm2_ratios.json. The pieces are bench.py's and common.py's.
"""

import argparse
import os
import sys
import time

import numpy as np

import bench
import common
import summary
from common import reference, read_ply, classify_vertices, rel_error, summarize, key_positions, dump, load

SCENE = os.path.join(common.ROOT, "benchsuite", "scenes", "zdm2", "zdm2.json")
QUALITIES = ["draft", "default", "high"]
BASE = "default"  # the bake whose vertices every tool computes
TARGETS = [0.05, 0.02]


def mode_config(quick):
    if quick:
        return {"budget": 240.0, "ref_candidates": 1000, "ref_points": 800, "ref_spp": 1 << 18,
                "mitsuba_spp": [1, 4, 16, 64, 256, 1024], "cycles_samples": [1, 4, 16, 64], "cycles_seeds": [1, 2]}
    return {"budget": 600.0, "ref_candidates": 1200, "ref_points": 1000, "ref_spp": 1 << 20,
            "mitsuba_spp": [1, 4, 16, 64, 256, 1024, 4096], "cycles_samples": [1, 4, 16, 64, 256], "cycles_seeds": [1, 2]}


def stage_ours(cfg, work, binary):
    """Our bake at each preset, the whole process timed; a preset predicted (twice the one below)
    to take over the budget is skipped."""
    rows = []
    for quality in QUALITIES:
        out = os.path.join(work, "ours", quality)
        os.makedirs(os.path.dirname(out), exist_ok=True)
        done = [r for r in rows if r.get("seconds_wall")]
        if done and 2 * done[-1]["seconds_wall"] > cfg["budget"]:
            rows.append({"quality": quality, "skipped": f"predicted {2 * done[-1]['seconds_wall']:.0f} s"})
            print(f"ours {quality}: skipped ({rows[-1]['skipped']})", flush=True)
            continue
        cmd = [binary, "bake", SCENE, "-o", out + ".ply", "--report", out + ".json", "--quality", quality,
               "--threads", "2", "--quiet"]
        rc, wall, rss, err = bench.run_timed(cmd, cfg["budget"] * 1.5)
        if rc != 0:
            rows.append({"quality": quality, "skipped": "timeout" if rc is None else f"exit {rc}: {err[-300:]}"})
            print(f"ours {quality}: failed ({rows[-1]['skipped']})", flush=True)
            continue
        rep = load(out + ".json")["solver"]
        pos, _, _, tris = read_ply(out + ".ply")
        rows.append({"size": "zdm2", "method": "hemicube", "quality": quality, "seconds_solve": rep["seconds"],
                     "seconds_wall": wall, "max_rss_bytes": rss, "shots": rep["shots"],
                     "unshot_fraction": rep["unshot_fraction"], "n_patches": rep["n_patches"],
                     "n_elements": rep["n_elements"], "n_vertices": len(pos), "n_triangles": len(tris),
                     "ply": out + ".ply", "load_average": os.getloadavg()[0]})
        print(f"ours {quality}: {wall:.1f} s wall, {rep['seconds']:.1f} s solve, {rss / 2**20:.0f} MiB, {len(pos)} vertices, "
              f"{rep['n_elements']} elements, {rep['n_patches']} patches, {rep['shots']} shots", flush=True)
    return {"runs": rows}


def base_ply(ours):
    return next(r["ply"] for r in ours["runs"] if r.get("quality") == BASE and r.get("ply"))


def stage_points(cfg, ours, scene):
    """Candidates: the default bake's vertices that every bake has, inside their polygon away
    from creases and other surfaces, not on an emitter (common.classify_vertices), in a seeded
    order; the reference keeps the first lit ones."""
    ply = base_ply(ours)
    pos, nrm, _, _ = read_ply(ply)
    t = time.time()
    owner, ok, polys = classify_vertices(scene, pos, nrm, 1e-3 * scene["diagonal"])
    dt = time.time() - t
    shared = set(key_positions(pos, 1.0))
    for r in ours["runs"]:
        if r.get("ply") and r["ply"] != ply:
            shared &= set(key_positions(read_ply(r["ply"])[0], 1.0))
    ok &= np.array([k in shared for k in key_positions(pos, 1.0)])
    idx = np.where(ok)[0]
    rng = np.random.default_rng(12345)
    pick = rng.choice(idx, size=min(cfg["ref_candidates"], len(idx)), replace=False)
    print(f"points: {len(pos)} vertices, {len(idx)} usable ({dt:.1f} s to classify), {len(pick)} candidates, "
          f"{(owner < 0).sum()} on no polygon", flush=True)
    return {"ply": ply, "n_vertices": len(pos), "n_usable": int(len(idx)), "n_unassigned": int((owner < 0).sum()),
            "crease_tolerance": 1e-3 * scene["diagonal"], "index": pick.tolist(), "position": pos[pick].tolist(),
            "normal": (nrm[pick] / np.linalg.norm(nrm[pick], axis=1)[:, None]).tolist(),
            "object": [polys[owner[i]]["object"] for i in pick]}


def stage_reference(cfg, pts, mits):
    """Mitsuba at the candidates with many paths; the first ref_points lit ones are the points."""
    t = time.time()
    mean, se = mits.estimate(np.array(pts["position"]), np.array(pts["normal"]), cfg["ref_spp"], seed=1000)
    dt = time.time() - t
    lit = np.where(np.linalg.norm(mean, axis=1) > 0)[0][:cfg["ref_points"]]
    rel_se = np.linalg.norm(se[lit], axis=1) / np.linalg.norm(mean[lit], axis=1)
    out = {"spp": cfg["ref_spp"], "seconds": dt, "n_candidates": len(mean),
           "n_dark_candidates": int((np.linalg.norm(mean, axis=1) == 0).sum()), "keep": lit.tolist(),
           "index": [pts["index"][i] for i in lit], "object": [pts["object"][i] for i in lit],
           "radiance": mean[lit].tolist(), "standard_error": se[lit].tolist(),
           "relative_se_median": float(np.median(rel_se)), "relative_se_p90": float(np.percentile(rel_se, 90))}
    print(f"reference: {len(mean)} candidates x {cfg['ref_spp']} paths in {dt:.0f} s, {out['n_dark_candidates']} dark, "
          f"{len(lit)} kept; relative standard error median {out['relative_se_median'] * 100:.3f}% "
          f"p90 {out['relative_se_p90'] * 100:.3f}%", flush=True)
    return out


def at_points(ply, base_pos, index):
    """A bake's radiance at the points (vertices of the base bake), matched by position."""
    pos, _, rad, _ = read_ply(ply)
    keys = {k: i for i, k in enumerate(key_positions(pos, 1.0))}
    found = np.array([keys.get(k, -1) for k in key_positions(base_pos[index], 1.0)])
    if (found < 0).any():
        raise ValueError(f"{ply}: {(found < 0).sum()} points missing")
    return rad[found]


def by_object(err, objects, top=5):
    """The objects whose points add most to the summed error: points, median, p90 and share of
    the summed error."""
    names = np.array(objects)
    rows = []
    for name in sorted(set(objects)):
        e = err[names == name]
        rows.append({"object": name, "n": int(len(e)), "median": float(np.median(e)), "p90": float(np.percentile(e, 90)),
                     "share_of_summed_error": float(e.sum() / err.sum())})
    return sorted(rows, key=lambda r: -r["share_of_summed_error"])[:top]


RESOLVED = 0.02  # points whose reference relative standard error is below this


def ref_rse(ref):
    return np.linalg.norm(np.array(ref["standard_error"]), axis=1) / np.linalg.norm(np.array(ref["radiance"]), axis=1)


def with_resolved(err, ref):
    """summarize(err), plus the same over the points the reference resolves to RESOLVED."""
    good = ref_rse(ref) < RESOLVED
    return {**summarize(err), "resolved": summarize(err[good]) if good.any() else None}


def stage_accuracy(ours, pts, ref):
    base_pos = read_ply(pts["ply"])[0]
    idx = np.array(ref["index"])
    refv = np.array(ref["radiance"])
    rows = []
    for r in ours["runs"]:
        if not r.get("ply"):
            continue
        vals = at_points(r["ply"], base_pos, idx)
        err = rel_error(vals, refv)
        # By how well the reference resolves the point (its relative standard error): the dim
        # points, lit only along rare paths, are both the noisiest and where we are furthest off.
        rse = ref_rse(ref)
        bins = []
        for lo, hi in ((0, RESOLVED), (RESOLVED, 0.1), (0.1, 0.3), (0.3, np.inf)):
            m = (rse >= lo) & (rse < hi)
            if m.any():
                ratio = np.linalg.norm(vals[m], axis=1) / np.linalg.norm(refv[m], axis=1)
                bins.append({"reference_se_from": lo, "reference_se_to": None if hi == np.inf else hi, "n": int(m.sum()),
                             "median": float(np.median(err[m])), "median_ours_over_reference": float(np.median(ratio))})
        rows.append({**{k: v for k, v in r.items() if k != "ply"}, **with_resolved(err, ref),
                     "worst_objects": by_object(err, ref["object"]), "by_reference_se": bins})
        print(f"accuracy {r['quality']}: median {rows[-1]['median'] * 100:.2f}% p90 {rows[-1]['p90'] * 100:.2f}% "
              f"rms {rows[-1]['rms'] * 100:.1f}%; most error on "
              + ", ".join(f"{o['object']} ({o['n']} pts, median {o['median'] * 100:.0f}%)" for o in rows[-1]["worst_objects"]),
              flush=True)
    return {"runs": rows}


def stage_mitsuba(cfg, pts, ref, mits):
    """The same estimator at every vertex of the base bake, timed, error at the points."""
    pos, nrm, _, _ = read_ply(pts["ply"])
    nrm = nrm / np.linalg.norm(nrm, axis=1)[:, None]
    idx = np.array(ref["index"])
    refv = np.array(ref["radiance"])
    rows = []
    for spp in cfg["mitsuba_spp"]:
        t = time.time()
        mean, _ = mits.estimate(pos, nrm, spp, seed=50 + spp)
        dt = time.time() - t
        rows.append({"spp": spp, "seconds": dt, "n_vertices": len(pos), **with_resolved(rel_error(mean[idx], refv), ref)})
        print(f"mitsuba {spp} spp: {dt:.1f} s for {len(pos)} vertices, median {rows[-1]['median'] * 100:.2f}% "
              f"p90 {rows[-1]['p90'] * 100:.2f}%", flush=True)
    return {"size": "zdm2", "load_seconds": mits.load_seconds, "mitsuba": mits.mi.__version__,
            "drjit": mits.dr.__version__, "variant": "llvm_ad_rgb", "runs": rows}


def stage_cycles(cfg, pts, ref, scene, work):
    """Cycles' DIFFUSE vertex bake of the base bake's mesh with the scene's point lights."""
    src, dst = os.path.join(work, "cycles_in.json"), os.path.join(work, "cycles_out.json")
    bench.blender_input(pts["ply"], scene, src, scale=1.0)  # zdm2.json's units are metres already
    cmd = ["blender", "-b", "--factory-startup", "--python", os.path.join(common.ROOT, "benchsuite", "blender_bake.py"),
           "--", src, dst, "--samples", ",".join(map(str, cfg["cycles_samples"])),
           "--seeds", ",".join(map(str, cfg["cycles_seeds"])), "--threads", "2"]
    rc, wall, rss, err = bench.run_timed(cmd, 3600)
    if rc != 0:
        raise RuntimeError(f"blender failed: {err[-500:]}")
    out = load(dst)
    idx = np.array(ref["index"])
    refv = np.array(ref["radiance"])
    rows = []
    for r in out["runs"]:
        rad = np.array(r["radiance"]).reshape(-1, 3)[idx]
        rows.append({"samples": r["samples"], "seed": r["seed"], "seconds": r["seconds"], "result": r["result"],
                     **with_resolved(rel_error(rad, refv), ref)})
        print(f"cycles {r['samples']} spp seed {r['seed']}: {r['seconds']:.1f} s, median {rows[-1]['median'] * 100:.2f}% "
              f"p90 {rows[-1]['p90'] * 100:.2f}%", flush=True)
    return {"size": "zdm2", "blender": out["blender"], "process_seconds": wall, "max_rss_bytes": rss, "runs": rows}


def noise_limited(runs, med):
    """Whether a sweep's last three runs fall about as t^-1/2 (slope under -0.3), so that its
    own line can be extrapolated; where most vertices still see no light path its error sits
    near 100% and the line says nothing."""
    if len(runs) < 3:
        return False
    _, b = summary.fit_loglog([r["seconds"] for r in runs[-3:]], [med(r) for r in runs[-3:]])
    return b < -0.3


def from_reference_variance(ref, mit, target, subset):
    """Mitsuba's time to a median error `target` from the reference's own standard errors (the
    same estimator, ref["spp"] paths per point): the median of |z|*se_i over the points, z normal,
    scales as paths^-1/2; the time per path is the sweep's longest run's. Used where the sweep
    is still at 100% (most vertices saw no light path at all). A lower bound: on points lit
    along rare paths the measured standard error itself grows with the paths."""
    rse = ref_rse(ref)
    if subset == "resolved":
        rse = rse[rse < RESOLVED]
    z = np.abs(np.random.default_rng(7).standard_normal((200, len(rse))))
    m = float(np.mean(np.median(z * rse, axis=1)))
    paths = ref["spp"] * (m / target) ** 2
    last = max(mit["runs"], key=lambda r: r["spp"])
    return paths * last["seconds"] / last["spp"], paths


def write_summary(res, pts, ref, acc, mit, cyc):
    """zdm2_summary.md and zdm2_ratios.json, with summary.py's time-to-error rules."""
    pct, sec = summary.pct, summary.sec
    lines = ["<!-- made by benchsuite/zdm2.py; do not edit by hand -->", "",
             f"Points: {len(ref['index'])} lit vertices of the {BASE} bake ({pts['n_vertices']:,} vertices, "
             f"{pts['n_usable']:,} usable, {ref['n_dark_candidates']} of {ref['n_candidates']} candidates dark). "
             f"Reference: {ref['spp']:,} paths per point, relative standard error median "
             f"{pct(ref['relative_se_median'])}, p90 {pct(ref['relative_se_p90'])}, {ref['seconds']:.0f} s.", ""]
    if acc:
        lines += ["| quality | vertices | elements | patches | shots | solve | wall | max RSS | median | p90 | RMS |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for r in acc["runs"]:
            lines.append(f"| {r['quality']} | {r['n_vertices']:,} | {r['n_elements']:,} | {r['n_patches']:,} | {r['shots']:,} | "
                         f"{r['seconds_solve']:.1f} s | {r['seconds_wall']:.1f} s | {r['max_rss_bytes'] / 2**20:.0f} MiB | "
                         f"{pct(r['median'])} | {pct(r['p90'])} | {pct(r['rms'])} |")
        if acc["runs"][0].get("by_reference_se"):
            lines += ["", "Our error by how well the reference resolves the point (its relative standard error):", "",
                      "| quality | reference SE | points | median | median ours / reference |", "|---|---|---:|---:|---:|"]
            for r in acc["runs"]:
                for b in r["by_reference_se"]:
                    hi = "" if b["reference_se_to"] is None else f"{b['reference_se_to']:.0%}"
                    lines.append(f"| {r['quality']} | {b['reference_se_from']:.0%}–{hi} | {b['n']} | {pct(b['median'])} | "
                                 f"{b['median_ours_over_reference']:.2f} |")
        lines += ["", "Where our error is (objects adding most to the summed per-point error):", "",
                  "| quality | object | points | median | p90 | share of summed error |", "|---|---|---:|---:|---:|---:|"]
        for r in acc["runs"]:
            for o in r["worst_objects"]:
                lines.append(f"| {r['quality']} | {o['object']} | {o['n']} | {pct(o['median'])} | {pct(o['p90'])} | "
                             f"{o['share_of_summed_error'] * 100:.0f}% |")
        lines.append("")
    if mit:
        lines += [f"Mitsuba {mit['mitsuba']} ({mit['variant']}, 2 threads) at all {mit['runs'][0]['n_vertices']:,} vertices "
                  f"(time excludes the {mit['load_seconds']:.1f} s scene load and kernel compilation):", "",
                  "| paths per vertex | seconds | median | p90 | RMS |", "|---:|---:|---:|---:|---:|"]
        lines += [f"| {r['spp']:,} | {r['seconds']:.1f} | {pct(r['median'])} | {pct(r['p90'])} | {pct(r['rms'])} |"
                  for r in mit["runs"]] + [""]
    if cyc:
        lines += [f"Blender {cyc['blender']} Cycles (CPU, 2 threads) DIFFUSE vertex bake of the same mesh (time = the bake "
                  f"call; the whole Blender process took {cyc['process_seconds']:.0f} s, max RSS "
                  f"{cyc['max_rss_bytes'] / 2**20:.0f} MiB):", "",
                  "| samples | seed | seconds | median | p90 | RMS |", "|---:|---:|---:|---:|---:|---:|"]
        lines += [f"| {r['samples']:,} | {r['seed']} | {r['seconds']:.1f} | {pct(r['median'])} | {pct(r['p90'])} | "
                  f"{pct(r['rms'])} |" for r in cyc["runs"]] + [""]
    ratios = {}
    for subset in ("all", "resolved"):
        def med(r):
            return r["median"] if subset == "all" else r["resolved"]["median"]
        if subset == "resolved":
            if not acc or not acc["runs"][0].get("resolved"):
                break
            lines += ["", f"The same on the {acc['runs'][0]['resolved']['n']} points the reference resolves to a relative "
                      f"standard error under {RESOLVED:.0%} (mostly lit directly: not a uniform sample, and a reference "
                      "that good only there):", ""]
        else:
            lines += ["Time to a median per-vertex error (`~` extrapolated along the tool's own error–time power law; "
                      "ours is the fastest preset that reaches it, our wall time):", ""]
        lines += ["| median error | ours | (preset) | Mitsuba | Mitsuba / ours | Cycles | Cycles / ours |",
                  "|---:|---:|---|---:|---:|---:|---:|"]
        cyc_sub = None
        if cyc:
            by = {}
            for r in cyc["runs"]:
                by.setdefault(r["samples"], []).append(r)
            cyc_sub = [(np.mean([r["seconds"] for r in v]), np.mean([med(r) for r in v])) for _, v in sorted(by.items())
                       if all(subset == "all" or r.get("resolved") for r in v)]
        ratios[subset] = {}
        for e in TARGETS:
            ok = [r for r in acc["runs"] if med(r) <= e] if acc else []
            run = min(ok, key=lambda r: r["seconds_wall"]) if ok else None
            to = run["seconds_wall"] if run else None
            tm, xm = summary.time_to([r["seconds"] for r in mit["runs"]], [med(r) for r in mit["runs"]], e) if mit else (None, False)
            from_var = None
            if mit and (tm is None or (xm and not noise_limited(mit["runs"], med))):
                tm, from_var = from_reference_variance(ref, mit, e, subset)
                xm = True
            tc, xc = summary.time_to([c[0] for c in cyc_sub], [c[1] for c in cyc_sub], e) if cyc_sub else (None, False)
            if xc and not noise_limited([{"seconds": c[0], "median": c[1]} for c in cyc_sub], lambda r: r["median"]):
                tc = None  # still near 100%: no line to follow
            rm = tm / to if (to and tm) else None
            rc = tc / to if (to and tc) else None
            ratios[subset][str(e)] = {"ours": to, "ours_run": run and run["quality"], "mitsuba": tm,
                                      "mitsuba_extrapolated": bool(xm), "cycles": tc, "cycles_extrapolated": bool(xc),
                                      "mitsuba_over_ours": rm, "cycles_over_ours": rc,
                                      "mitsuba_from_reference_variance_paths": from_var}
            lines.append(f"| {pct(e)} | {sec(to)} | {run['quality'] if run else 'not reached'} | "
                         f"{sec(tm, xm) + (' (≥, from the reference’s variance)' if from_var else '')} | "
                         f"{'—' if rm is None else f'{rm:.1f}×'} | {sec(tc, xc)} | {'—' if rc is None else f'{rc:.1f}×'} |")
        if acc:
            best = min(acc["runs"], key=med)
            ratios[subset]["ours_best_median"] = {"quality": best["quality"], "median": med(best),
                                                  "seconds_wall": best["seconds_wall"]}
            lines += ["", f"Our lowest median: {pct(med(best))} ({best['quality']}, {best['seconds_wall']:.1f} s)."]
            if med(best) >= 1.0:
                lines.append("That is above the 100% that a bake of all zeros scores (most of the tools' low-sample "
                             "runs are just that on the dim vertices), so no time to it is given.")
                continue
            for name, ts, es in (("Mitsuba", [r["seconds"] for r in mit["runs"]] if mit else None,
                                  [med(r) for r in mit["runs"]] if mit else None),
                                 ("Cycles", [c[0] for c in cyc_sub] if cyc_sub else None,
                                  [c[1] for c in cyc_sub] if cyc_sub else None)):
                if not ts:
                    continue
                t, x = summary.time_to(ts, es, med(best))
                ratios[subset]["ours_best_median"][name.lower()] = t
                ratios[subset]["ours_best_median"][name.lower() + "_extrapolated"] = bool(x)
                lines.append(f"{name} reaches that median in {sec(t, x)}"
                             + (f" ({t / best['seconds_wall']:.1f}× our time)." if t else "."))
    lines.append("")
    with open(os.path.join(res, "zdm2_summary.md"), "w") as f:
        f.write("\n".join(lines))
    dump(os.path.join(res, "zdm2_ratios.json"), ratios)
    print("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer reference paths and sweep runs")
    ap.add_argument("--binary", default=os.path.join(common.ROOT, "target", "release", "radiosity"))
    ap.add_argument("--work", default="/tmp/benchsuite-work/zdm2", help="bakes and large intermediate files")
    ap.add_argument("--redo", default="", help="comma list of stages to recompute")
    ap.add_argument("--only", default="", help="comma list of stages to run (others must exist or are skipped)")
    args = ap.parse_args()
    cfg = mode_config(args.quick)
    res = os.path.join(common.ROOT, "benchsuite", "results", "quick" if args.quick else "full")
    binary, only, stage = common.suite_setup(args, res, "zdm2_")
    scene = reference.load_scene(SCENE)
    m = bench.lazy_mitsuba(SCENE)

    ours = stage("ours", lambda: stage_ours(cfg, args.work, binary))
    pts = stage("points", lambda: stage_points(cfg, ours, scene)) if ours else None
    ref = stage("reference", lambda: stage_reference(cfg, pts, m())) if pts else None
    acc = stage("accuracy", lambda: stage_accuracy(ours, pts, ref)) if ref else None
    mit = stage("mitsuba", lambda: stage_mitsuba(cfg, pts, ref, m())) if ref else None
    cyc = stage("cycles", lambda: stage_cycles(cfg, pts, ref, scene, args.work)) if ref else None
    if ref and (not only or "summary" in only):
        write_summary(res, pts, ref, acc, mit, cyc)
    sys.stdout.flush()
    os._exit(0)  # Dr.Jit's thread pool can hang interpreter shutdown


if __name__ == "__main__":
    main()
