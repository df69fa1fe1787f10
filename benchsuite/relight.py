"""Time `radiosity relight` on a bake of about a million vertices (issue 25: under a second on
2 cores). The bake is the lamp room (two lights, so two light groups) at ~1M elements with a
few shots only: convergence does not matter for relight's speed, only the vertex count does.

    cargo build --release -p radiosity-cli
    python3 benchsuite/relight.py [--elements 1000000] [--threads 2] [--repeat 5]

`--synthetic` instead writes a layered .glb of `--vertices` vertices in the layers format
directly (numpy), for machines or branches where the bake does not write layers yet.
Prints the bake's vertex count and the best and median wall times of the relight.
"""

import argparse
import json
import os
import pathlib
import statistics
import struct
import subprocess
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def synthetic_glb(path: pathlib.Path, vertices: int, groups: int) -> None:
    """A .glb with one primitive of `vertices` points: POSITION, COLOR_0, _RADIANCE and one
    _RADIANCE_G<k> per group, as `bake` lays them out."""
    import numpy as np

    rng = np.random.default_rng(1)
    layers = [rng.random((vertices, 3), dtype=np.float32) for _ in range(groups)]
    total = np.sum(layers, axis=0, dtype=np.float32)
    positions = rng.random((vertices, 3), dtype=np.float32)
    blobs = [positions, np.clip(total * 0.5, 0, 1).astype(np.float32), total, *layers]
    names = ["POSITION", "COLOR_0", "_RADIANCE", *[f"_RADIANCE_G{k}" for k in range(groups)]]
    views, accessors, offset = [], [], 0
    for blob in blobs:
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": blob.nbytes, "target": 34962})
        accessors.append({"bufferView": len(views) - 1, "componentType": 5126, "count": vertices, "type": "VEC3"})
        offset += blob.nbytes
    accessors[0]["min"] = positions.min(axis=0).tolist()
    accessors[0]["max"] = positions.max(axis=0).tolist()
    document = {
        "asset": {"version": "2.0", "generator": "benchsuite/relight.py"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {n: k for k, n in enumerate(names)}, "mode": 0}]}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": offset}],
        "extras": {"radiosity": {
            "exposure_scale": 0.5,
            "groups": [{"name": f"g{k}", "key": f"G{k}"} for k in range(groups)],
            "objects": [],
        }},
    }
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    with open(path, "wb") as f:
        f.write(b"glTF" + struct.pack("<II", 2, 28 + len(text) + offset))
        f.write(struct.pack("<I", len(text)) + b"JSON" + text)
        f.write(struct.pack("<I", offset) + b"BIN\0")
        for blob in blobs:
            f.write(blob.tobytes())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cli", default=str(ROOT / "target/release/radiosity"))
    parser.add_argument("--elements", type=int, default=1_000_000)
    parser.add_argument("--max-shots", type=int, default=20)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--synthetic", action="store_true")
    parser.add_argument("--vertices", type=int, default=1_000_000)
    parser.add_argument("--groups", type=int, default=2)
    parser.add_argument("--dir", default=None, help="where the bake is kept (default: a temporary folder)")
    args = parser.parse_args()
    work = pathlib.Path(args.dir or tempfile.mkdtemp(prefix="radiosity-relight-"))
    work.mkdir(parents=True, exist_ok=True)
    baked = work / ("synthetic.glb" if args.synthetic else f"lamp_room_{args.elements}.glb")
    if not baked.exists():
        started = time.perf_counter()
        if args.synthetic:
            synthetic_glb(baked, args.vertices, args.groups)
        else:
            subprocess.run([args.cli, "bake", ROOT / "scenes/lamp_room.json", "-o", baked,
                            "--elements", str(args.elements), "--max-shots", str(args.max_shots),
                            "--threads", str(args.threads), "--groups", "lights", "--quiet"], check=True)
        print(f"made {baked} in {time.perf_counter() - started:.1f} s")
    document = read_document(baked)
    groups = [g["name"] for g in document["extras"]["radiosity"].get("groups", [])]
    if len(groups) < 2:
        raise SystemExit(f"{baked} has no light groups: this bake writes no layers (try --synthetic)")
    vertices = sum(document["accessors"][p["attributes"]["_RADIANCE"]]["count"]
                   for m in document["meshes"] for p in m["primitives"] if "_RADIANCE" in p["attributes"])
    out = work / "relit.glb"
    command = [args.cli, "relight", baked, "-o", out, "--set", f"{groups[0]}=0.5",
               "--set", f"{groups[1]}=1,0.8,0.6"]
    env = dict(os.environ, RAYON_NUM_THREADS=str(args.threads))
    times = []
    for _ in range(args.repeat):
        started = time.perf_counter()
        subprocess.run(command, check=True, env=env, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - started)
    print(f"{vertices} vertices, {len(groups)} groups, {baked.stat().st_size / 1e6:.0f} MB, "
          f"{args.threads} threads: relight best {min(times):.3f} s, median {statistics.median(times):.3f} s")
    print("command:", " ".join(map(str, command)))


def read_document(path: pathlib.Path) -> dict:
    with open(path, "rb") as f:
        head = f.read(20)
        length = struct.unpack("<I", head[12:16])[0]
        return json.loads(f.read(length))


if __name__ == "__main__":
    main()
