#!/usr/bin/env python3
"""zdm2 as published (wound clockwise from its playable space) with --orientation auto, beside
the hand-reversed copy in benchsuite/scenes/zdm2 (as given, and with auto): per-object
radiosity differences, the escaped fraction of each bake and what the orientation pass turned.
The published winding is made here by reversing every face of the committed copy back (the
copy is exactly the published file reversed, see scenes/zdm2/README.md).

    python3 benchsuite/orientation.py [--elements N] [--quality draft|default|high]

Prints a table; the bakes and reports go to target/orientation/.
"""

import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ZDM2 = os.path.join(ROOT, "benchsuite", "scenes", "zdm2")


def luminance(rgb):
    return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]


def published_copy(work):
    """Writes the published winding of zdm2 (every face of the committed copy reversed) and a
    JSON scene for it into `work`; returns the JSON's path."""
    obj = os.path.join(work, "zdm2_published.obj")
    with open(os.path.join(ZDM2, "zdm2.obj"), encoding="utf-8") as f, open(obj, "w", encoding="utf-8") as out:
        for line in f:
            if line.startswith("f "):
                out.write("f " + " ".join(reversed(line.split()[1:])) + "\n")
            else:
                out.write(line)
    with open(os.path.join(ZDM2, "zdm2.mtl"), encoding="utf-8") as f:
        mtl = f.read()
    with open(os.path.join(work, "zdm2.mtl"), "w", encoding="utf-8") as out:
        out.write(mtl)
    with open(os.path.join(ZDM2, "zdm2.json"), encoding="utf-8") as f:
        scene = json.load(f)
    scene["objects"][0]["obj"] = "zdm2_published.obj"
    path = os.path.join(work, "zdm2_published.json")
    with open(path, "w", encoding="utf-8") as out:
        json.dump(scene, out)
    return path


def bake(binary, scene, orientation, name, work, flags):
    report = os.path.join(work, name + ".json")
    subprocess.run([binary, "bake", scene, "-o", os.path.join(work, name + ".ply"), "--orientation",
                    orientation, "--report", report, "--quiet"] + flags, check=True)
    with open(report, encoding="utf-8") as f:
        return json.load(f)


def compare(a, b):
    """Objects whose luminance differs by more than 1%, the largest relative difference, and
    the area-weighted mean absolute difference over the area-weighted mean."""
    total = sum(luminance(y["radiosity"]) * y["area"] for y in b["objects"])
    diff = sum(abs(luminance(x["radiosity"]) - luminance(y["radiosity"])) * y["area"]
               for x, y in zip(a["objects"], b["objects"]))
    rel = [(abs(luminance(x["radiosity"]) - luminance(y["radiosity"])) / max(luminance(y["radiosity"]), 1e-12), x["name"])
           for x, y in zip(a["objects"], b["objects"])]
    beyond = sum(1 for r, _ in rel if r > 0.01)
    return beyond, max(rel), diff / total


def escaped(report):
    s = report["solver"]
    return luminance(s["escaped_power"]) / luminance(s["emitted_power"])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--elements", type=int, help="--elements for every bake (default: the scene's mesh)")
    parser.add_argument("--quality", default="default")
    parser.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "radiosity"))
    args = parser.parse_args()
    work = os.path.join(ROOT, "target", "orientation")
    os.makedirs(work, exist_ok=True)
    flags = ["--quality", args.quality, "--threads", "2"]
    if args.elements:
        flags += ["--elements", str(args.elements)]
    published = published_copy(work)
    committed = os.path.join(ZDM2, "zdm2.json")
    runs = {
        "published, auto": bake(args.binary, published, "auto", "published_auto", work, flags),
        "hand-reversed, as-given": bake(args.binary, committed, "as-given", "hand_as_given", work, flags),
        "hand-reversed, auto": bake(args.binary, committed, "auto", "hand_auto", work, flags),
        "published, as-given": bake(args.binary, published, "as-given", "published_as_given", work, flags),
    }
    print("| bake | escaped | faces turned | direct light on backs | orientation pass |")
    print("| --- | --- | --- | --- | --- |")
    for name, r in runs.items():
        o = r.get("orientation", {})
        print(f"| {name} | {100 * escaped(r):.1f}% | {o.get('faces_flipped', 0)} | "
              f"{100 * o['back_light_fraction']:.1f}% | {o.get('rays', 0)} rays, {1e3 * o.get('seconds', 0):.0f} ms |"
              if o else f"| {name} | {100 * escaped(r):.1f}% | 0 | | |")
    base = runs["published, auto"]
    print()
    print("| published, auto against | objects beyond 1% | largest relative difference | area-weighted difference |")
    print("| --- | --- | --- | --- |")
    for name in ["hand-reversed, as-given", "hand-reversed, auto"]:
        beyond, (worst, which), weighted = compare(base, runs[name])
        print(f"| {name} | {beyond} of {len(base['objects'])} | {100 * worst:.1f}% ({which}) | {100 * weighted:.2f}% |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
