"""Tables, ratios and the error-against-time plot from a benchsuite run's stage files."""

import json
import math
import os

import numpy as np

import common

TARGETS = [0.05, 0.02, 0.01]


def fit_loglog(ts, es):
    """log e = a + b log t by least squares; (a, b)."""
    x, y = np.log(ts), np.log(es)
    b, a = np.polyfit(x, y, 1)
    return a, b


def time_to(ts, es, target):
    """Time to reach a median error `target` along a sweep: interpolated between the two runs
    around it, or extrapolated along the fitted power law (marked)."""
    ts, es = np.asarray(ts, float), np.asarray(es, float)
    order = np.argsort(ts)
    ts, es = ts[order], es[order]
    for k in range(len(ts) - 1):
        if es[k] >= target >= es[k + 1]:
            f = (math.log(target) - math.log(es[k])) / (math.log(es[k + 1]) - math.log(es[k]))
            return math.exp(math.log(ts[k]) + f * (math.log(ts[k + 1]) - math.log(ts[k]))), False
    if es[0] <= target:
        return float(ts[0]), es[0] < target  # reached at the first run: an upper bound
    # Extrapolate from the last three runs (noise-limited, slope about -1/2).
    a, b = fit_loglog(ts[-3:], es[-3:])
    if b >= 0:
        return None, True
    return math.exp((math.log(target) - a) / b), True


def ours_time_to(runs, size, target, key="median"):
    ok = [r for r in runs if r["size"] == size and r[key] <= target]
    if not ok:
        return None, None
    best = min(ok, key=lambda r: r["seconds_wall"])
    return best["seconds_wall"], best


def pct(x):
    return "—" if x is None else f"{100 * x:.2f}%"


def sec(x, approx=False):
    if x is None:
        return "—"
    s = f"{x:.3g} s" if x < 100 else f"{x:.0f} s"
    return ("~" if approx else "") + s


def write(res, mode, cfg, acc, mit, cyc, scl, ref):
    lines = [f"<!-- made by benchsuite/bench.py ({mode} mode); do not edit by hand -->", ""]
    if ref:
        lines += ["Reference (Mitsuba 3, at the sampled vertices):", "",
                  "| size | points | paths per point | relative standard error, median / p90 | seconds |",
                  "|---|---:|---:|---:|---:|"]
        ref = {k: v for k, v in ref.items() if k != "stage_seconds"}
        for size, r in ref.items():
            if not isinstance(r, dict):
                continue
            lines.append(f"| {size} | {len(r['radiance'])} | {r['spp']:,} | {pct(r['relative_se_median'])} / "
                         f"{pct(r['relative_se_p90'])} | {r['seconds']:.0f} |")
        lines.append("")
    if acc:
        lines += ["Our bake (wall = whole process under /usr/bin/time -v, solve = the report's `seconds`; "
                  "error = |L − L_ref|/|L_ref| per vertex):", "",
                  "| vertices | method | quality | elements | patches | shots | solve | wall | max RSS | median | p90 | RMS |",
                  "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for r in acc["runs"]:
            lines.append(f"| {r['n_vertices']:,} | {r['method']} | {r['quality']} | {r['n_elements']:,} | {r['n_patches']:,} | "
                         f"{r['shots']:,} | {r['seconds_solve']:.2f} s | {r['seconds_wall']:.2f} s | "
                         f"{r['max_rss_bytes'] / 2**20:.0f} MiB | {pct(r['median'])} | {pct(r['p90'])} | {pct(r['rms'])} |")
        lines.append("")
    skipped = []
    ours_all = common.load(os.path.join(res, "ours.json")) if os.path.exists(os.path.join(res, "ours.json")) else None
    if ours_all:
        skipped = [r for r in ours_all["runs"] if r.get("skipped")]
        if skipped:
            lines += ["Skipped: " + "; ".join(f"{r['size']} {r['method']} {r['quality']} ({r['skipped']})" for r in skipped), ""]
    if mit:
        lines += [f"Mitsuba {mit['mitsuba']} ({mit['variant']}, 2 threads): per-vertex estimate at all "
                  f"{mit['runs'][0]['n_vertices']:,} vertices of the {mit['size']} bake (time excludes the "
                  f"{mit['load_seconds']:.1f} s scene load and kernel compilation):", "",
                  "| paths per vertex | seconds | median | p90 | RMS |", "|---:|---:|---:|---:|---:|"]
        for r in mit["runs"]:
            lines.append(f"| {r['spp']:,} | {r['seconds']:.2f} | {pct(r['median'])} | {pct(r['p90'])} | {pct(r['rms'])} |")
        lines.append("")
    cyc_mean = None
    if cyc:
        lines += [f"Blender {cyc['blender']} Cycles (CPU, 2 threads), DIFFUSE bake to a float point-domain colour "
                  f"attribute at the {cyc['size']} bake's vertices (time = the bake call; the whole Blender process took "
                  f"{cyc['process_seconds']:.0f} s, max RSS {cyc['max_rss_bytes'] / 2**20:.0f} MiB):", "",
                  "| samples | seed | seconds | median | p90 | RMS |", "|---:|---:|---:|---:|---:|---:|"]
        for r in cyc["runs"]:
            lines.append(f"| {r['samples']:,} | {r['seed']} | {r['seconds']:.1f} | {pct(r['median'])} | {pct(r['p90'])} | {pct(r['rms'])} |")
        lines.append("")
        by = {}
        for r in cyc["runs"]:
            by.setdefault(r["samples"], []).append(r)
        cyc_mean = [(s, np.mean([r["seconds"] for r in v]), np.mean([r["median"] for r in v]),
                     np.mean([r["p90"] for r in v])) for s, v in sorted(by.items())]
    ratios = {}
    if acc and (mit or cyc):
        size = (mit or cyc)["size"]
        lines += [f"Time to a median per-vertex error at {size} vertices, and the other tools' time over ours "
                  "(`~` extrapolated along the tool's own error–time power law; ours is the fastest method and "
                  "preset that reaches it):", "",
                  "| median error | ours | (run) | Mitsuba | Mitsuba / ours | Cycles | Cycles / ours |",
                  "|---:|---:|---|---:|---:|---:|---:|"]
        for e in TARGETS:
            to, run = ours_time_to(acc["runs"], size, e)
            tm, xm = time_to([r["seconds"] for r in mit["runs"]], [r["median"] for r in mit["runs"]], e) if mit else (None, False)
            tc, xc = time_to([c[1] for c in cyc_mean], [c[2] for c in cyc_mean], e) if cyc_mean else (None, False)
            rm = tm / to if (to and tm) else None
            rc = tc / to if (to and tc) else None
            ratios[str(e)] = {"ours": to, "ours_run": run and f"{run['method']} {run['quality']}", "mitsuba": tm,
                              "mitsuba_extrapolated": xm, "cycles": tc, "cycles_extrapolated": xc}
            lines.append(f"| {pct(e)} | {sec(to)} | {run and run['method'] + ' ' + run['quality'] or 'not reached'} | "
                         f"{sec(tm, xm)} | {'—' if rm is None else f'{rm:.1f}×'} | {sec(tc, xc)} | "
                         f"{'—' if rc is None else f'{rc:.0f}×'} |")
        lines.append("")
    if scl:
        lines += ["Scale series (hemicube, default quality, 2 threads, stop 1e-3; wall and max RSS from /usr/bin/time -v):", "",
                  "| elements | patches | shots | unshot | solve | wall | max RSS | bytes/element |",
                  "|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for r in scl["runs"]:
            if r.get("skipped"):
                lines.append(f"| {r['elements_arg']:,} | | | skipped: {r['skipped']} | | | | |")
                continue
            lines.append(f"| {r['n_elements']:,} | {r['n_patches']:,} | {r['shots']:,} | {r['unshot_fraction']:.1e} | "
                         f"{r['seconds_solve']:.2f} s | {r['seconds_wall']:.2f} s | {r['max_rss_bytes'] / 2**20:.0f} MiB | "
                         f"{r['bytes_per_element']:.0f} |")
        conv = [r for r in scl["runs"] if r.get("converged")]
        if len(conv) >= 2:
            b, _ = np.polyfit(np.log([r["n_elements"] for r in conv]), np.log([r["seconds_solve"] for r in conv]), 1)
            lines += ["", f"Solve time grows as n^{b:.2f} over the converged runs."]
        lines.append("")
    with open(os.path.join(res, "summary.md"), "w") as f:
        f.write("\n".join(lines))
    common.dump(os.path.join(res, "ratios.json"), ratios)
    print("\n".join(lines))
    if acc and (mit or cyc):
        plot(res, mode, acc, mit, cyc_mean, (mit or cyc)["size"])


def plot(res, mode, acc, mit, cyc_mean, size):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.8), dpi=110)
    ours = [r for r in acc["runs"] if r["size"] == size]
    marks = {"hemicube": "o", "raycast": "s", "analytic": "^"}
    for m, mk in marks.items():
        rs = sorted([r for r in ours if r["method"] == m], key=lambda r: r["seconds_wall"])
        if rs:
            ax.plot([r["seconds_wall"] for r in rs], [r["median"] for r in rs], mk + "-", color="C0", alpha=0.9,
                    label=f"radiosity {m} (draft→high)")
            ax.plot([r["seconds_wall"] for r in rs], [r["p90"] for r in rs], mk, color="C0", alpha=0.35, mfc="none")
    if mit:
        ax.plot([r["seconds"] for r in mit["runs"]], [r["median"] for r in mit["runs"]], "D-", color="C1",
                label="Mitsuba 3 per-vertex path tracing")
        ax.plot([r["seconds"] for r in mit["runs"]], [r["p90"] for r in mit["runs"]], "D--", color="C1", alpha=0.35)
    if cyc_mean:
        ax.plot([c[1] for c in cyc_mean], [c[2] for c in cyc_mean], "v-", color="C3", label="Blender Cycles vertex bake")
        ax.plot([c[1] for c in cyc_mean], [c[3] for c in cyc_mean], "v--", color="C3", alpha=0.35)
    for e in TARGETS:
        ax.axhline(e, color="grey", lw=0.5, ls=":")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time on 2 cores (s)")
    ax.set_ylabel("per-vertex relative error vs Mitsuba reference")
    ax.set_title(f"Cornell box, {size} vertices: median (solid), p90 (faint)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    fig.tight_layout()
    name = "performance.png" if mode == "full" else "performance-quick.png"
    out = os.path.join(common.ROOT, "docs", "images", name)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    fig.savefig(out)
    print(f"wrote {out}")
