"""Scale figures of issue 19, measured in one run: the Cornell box as 16 quads and as 32
triangles (alternating pairs), the Cornell box at 100k and 1M elements, and the zdm2 game level
(benchsuite/scenes/zdm2) at default settings and with shooter clusters off. Each run is the whole `radiosity
bake` process (load, mesh, solve, write) under `/usr/bin/time`; the solve time is the report's.

    cargo build --release -p radiosity-cli
    python3 benchsuite/big_scenes.py [--quick] [--out benchsuite/results/big_scenes.json]

--quick skips the 1M-element run (about 2 minutes). Prints a Markdown table; docs/performance.md
quotes it. The Cornell rows also give the largest per-object deviation from the Mitsuba 3
reference in tests/data/reference/cornell_box (the same reference the tests use).
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "radiosity")
REFERENCE = os.path.join(ROOT, "tests", "data", "reference", "cornell_box", "objects.json")


def bake(scene, *args, work):
    """One bake: wall seconds, max RSS (MiB) and the report's solver figures."""
    report = os.path.join(work, "report.json")
    out = os.path.join(work, "out.ply")
    cmd = ["/usr/bin/time", "-f", "TIME %e %M", BIN, "bake", scene, "-o", out,
           "--quiet", "--threads", "2", "--report", report, *args]
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
    wall, rss = re.search(r"TIME ([0-9.]+) ([0-9]+)", done.stderr).groups()
    with open(report) as f:
        rep = json.load(f)
    return {"wall_s": float(wall), "rss_mib": int(rss) / 1024, "report": rep}


def worst_against_mitsuba(rep):
    with open(REFERENCE) as f:
        ref = json.load(f)["objects"]
    worst, name = 0.0, ""
    for o in rep["objects"]:
        r = ref[o["name"]]["radiosity"]
        e = max(abs(a / b - 1.0) for a, b in zip(o["radiosity"], r))
        if e > worst:
            worst, name = e, o["name"]
    return worst, name


def row(label, run, cornell):
    s = run["report"]["solver"]
    cells = [label, f"{s['n_elements']:,}", f"{s['n_patches']:,}", f"{s['shots']:,}",
             f"{s['seconds']:.2f} s", f"{run['wall_s']:.2f} s", f"{run['rss_mib']:.0f} MiB",
             f"{s['unshot_fraction']:.2e}"]
    if cornell:
        worst, name = worst_against_mitsuba(run["report"])
        cells.append(f"{worst * 100:.2f}% ({name})")
    else:
        cells.append("")
    return "| " + " | ".join(cells) + " |"


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", default=os.path.join(ROOT, "benchsuite", "results", "big_scenes.json"))
    args = parser.parse_args()
    if not os.path.exists(BIN):
        sys.exit(f"{BIN} is missing: cargo build --release -p radiosity-cli")
    zdm2 = os.path.join(ROOT, "benchsuite", "scenes", "zdm2", "zdm2.json")
    results, lines = {}, []
    with tempfile.TemporaryDirectory() as work:
        unclustered = os.path.join(work, "zdm2_no_clusters.json")
        with open(zdm2) as f:
            spec = json.load(f)
        spec["objects"][0]["obj"] = os.path.join(os.path.dirname(zdm2), spec["objects"][0]["obj"])
        spec["solver"] = {"clusters": False}
        with open(unclustered, "w") as f:
            json.dump(spec, f)
        runs = []
        for k in range(3):
            runs.append((f"Cornell box, 16 quads (pair {k + 1})", "scenes/cornell_box.json", [], True))
            runs.append((f"Cornell box, 32 triangles (pair {k + 1})", "scenes/cornell_box_triangles.json", [], True))
        runs.append(("Cornell box, 100k elements", "scenes/cornell_box.json", ["--elements", "100000"], True))
        if not args.quick:
            runs.append(("Cornell box, 1M elements", "scenes/cornell_box.json", ["--elements", "1000000"], True))
        runs.append(("zdm2 (reversed winding), default", zdm2, [], False))
        runs.append(("zdm2 (reversed winding), clusters off", unclustered, [], False))
        for label, scene, extra, cornell in runs:
            run = bake(scene, *extra, work=work)
            print(row(label, run, cornell), flush=True)
            lines.append(row(label, run, cornell))
            results[label] = {"wall_s": run["wall_s"], "rss_mib": run["rss_mib"],
                              "solver": {k: v for k, v in run["report"]["solver"].items()
                                         if not isinstance(v, (list, dict))}}
    c100 = results["Cornell box, 100k elements"]["solver"]["seconds"]
    if "Cornell box, 1M elements" in results:
        c1m = results["Cornell box, 1M elements"]["solver"]["seconds"]
        n100 = results["Cornell box, 100k elements"]["solver"]["n_elements"]
        n1m = results["Cornell box, 1M elements"]["solver"]["n_elements"]
        exponent = math.log(c1m / c100) / math.log(n1m / n100)
        results["growth_exponent_100k_1m"] = exponent
        print(f"solve time grows as n^{exponent:.2f} from 100k to 1M elements")
    header = ("| run | elements | patches | shots | solve | wall | max RSS | unshot | worst object vs Mitsuba |\n"
              "|---|---:|---:|---:|---:|---:|---:|---:|---|")
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(results, f, indent=1)
    print(header)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
