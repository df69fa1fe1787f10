"""Shared pieces of the benchsuite: PLY reading, the vertex filter and the error measure.

Scene parsing and the Mitsuba scene come from tools/reference/reference.py (imported, not
copied), so the suite's reference is the same independent one the tests use.
"""

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools", "reference"))
import reference  # noqa: E402  (tools/reference/reference.py)


def read_ply(path):
    """Our PLY bake (binary little endian or ascii) -> positions (n,3), normals (n,3),
    radiance (n,3) (linear L = B/pi, the radiance_r/g/b properties) and triangles (m,3)."""
    with open(path, "rb") as f:
        header = b""
        while not header.endswith(b"end_header\n"):
            line = f.readline()
            if not line:
                raise ValueError(f"{path}: no end_header")
            header += line
        text = header.decode("ascii")
        n_v = int(text.split("element vertex ")[1].split()[0])
        n_f = int(text.split("element face ")[1].split()[0])
        body = f.read()
    if "binary_little_endian" in text:
        vt = np.dtype([("p", "<f4", 3), ("n", "<f4", 3), ("c", "u1", 3), ("l", "<f4", 3)])
        v = np.frombuffer(body, dtype=vt, count=n_v)
        ft = np.dtype([("k", "u1"), ("i", "<i4", 3)])
        fa = np.frombuffer(body, dtype=ft, count=n_f, offset=n_v * vt.itemsize)
        if not (fa["k"] == 3).all():
            raise ValueError(f"{path}: non-triangle faces")
        return (v["p"].astype(np.float64), v["n"].astype(np.float64), v["l"].astype(np.float64),
                fa["i"].astype(np.int64))
    rows = body.decode("ascii").split("\n")
    vv = np.array([r.split() for r in rows[:n_v]], dtype=np.float64)
    ff = np.array([r.split()[1:4] for r in rows[n_v:n_v + n_f]], dtype=np.int64)
    return vv[:, 0:3], vv[:, 3:6], vv[:, 9:12], ff


def _cross(u, v):
    """u x v of two 3-vectors (np.cross's overhead is most of the time on 70k small polygons)."""
    return np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]])


def scene_polygons(scene):
    """Flat list of the scene's polygons: dicts with object, material, corners (k,3), unit
    normal, and whether the material emits. Polygons of zero area (zdm2 has some) are left out,
    as reference.py's triangulate and our loader drop them."""
    out = []
    for name, parts in scene["objects"].items():
        for part in parts:
            for poly in part["polygons"]:
                n = np.zeros(3)
                for k in range(len(poly)):
                    n += _cross(poly[k], poly[(k + 1) % len(poly)])
                diameter = max(np.linalg.norm(a - b) for a in poly for b in poly)
                if not np.linalg.norm(n) > 1e-12 * diameter**2:
                    continue
                n /= np.linalg.norm(n)
                out.append({"object": name, "material": part["material"], "corners": poly, "normal": n,
                            "emits": max(part["material"]["emission"]) > 0})
    return out


def _segment_distance(p, a, b):
    ab = b - a
    t = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def polygon_distance(p, poly, scale):
    """3-D distance from points p (n,3) to a planar convex polygon, and the in-plane distance
    to its edges (for points inside it)."""
    c, n = poly["corners"], poly["normal"]
    h = (p - c[0]) @ n
    q = p - h[:, None] * n
    inside = np.ones(len(p), dtype=bool)
    edge = np.full(len(p), np.inf)
    for k in range(len(c)):
        a, b = c[k], c[(k + 1) % len(c)]
        # Points on an edge count as inside (f32 positions stray off it, and the red wall is 0.8 mm non-planar).
        inside &= ((q - a) @ _cross(n, b - a)) >= -1e-3 * scale * np.linalg.norm(b - a)  # (b-a)x(q-a).n
        edge = np.minimum(edge, _segment_distance(q, a, b))
    dist = np.where(inside, np.abs(h), np.sqrt(h**2 + edge**2))
    return dist, edge, inside


def classify_vertices(scene, pos, nrm, crease_tol):
    """For each vertex: the polygon it lies on (-1 if none found), and whether it is usable for
    the accuracy measure: inside its polygon at least `crease_tol` from the polygon's edges and
    at least `crease_tol` from every other polygon (so no vertex of a crease, of a contact line
    such as a block standing on the floor, or hidden under the light), and not on an emitter.
    Each polygon looks only at the vertices in its bounding box grown by what either test can
    reach (so a 70k-triangle level takes about 40 s, with the same answer)."""
    polys = scene_polygons(scene)
    diag = scene["diagonal"]
    n = len(pos)
    owner = np.full(n, -1)
    best = np.full(n, np.inf)
    reach = 4e-3 * diag + crease_tol  # on: 3e-3 off the plane, 1e-3 past an edge; near: crease_tol
    # Vertices binned on a grid in x and z, cells of 1/50 of the diagonal.
    cell = diag / 50
    lo_all = pos.min(0)
    ij = np.floor((pos[:, [0, 2]] - lo_all[[0, 2]]) / cell).astype(np.int64)
    rows, width = ij.max(0) + 1
    key = ij[:, 0] * width + ij[:, 1]
    order = np.argsort(key, kind="stable")
    starts = np.searchsorted(key[order], np.arange(rows * width + 1))
    near = []
    for k, poly in enumerate(polys):
        lo, hi = poly["corners"].min(0) - reach, poly["corners"].max(0) + reach
        (i0, j0), (i1, j1) = [np.clip(np.floor((v[[0, 2]] - lo_all[[0, 2]]) / cell).astype(np.int64), 0, None)
                              for v in (lo, hi)]
        i1, j1 = min(i1, rows - 1), min(j1, width - 1)
        cand = np.concatenate([order[starts[i * width + j0]:starts[i * width + j1 + 1]] for i in range(i0, i1 + 1)]
                              or [np.zeros(0, np.int64)])
        cand = cand[np.all((pos[cand] >= lo) & (pos[cand] <= hi), axis=1)]
        d, edge, inside = polygon_distance(pos[cand], poly, diag)
        near.append((cand, d, edge))
        facing = (nrm[cand] @ poly["normal"]) > 0.99
        on = facing & inside & (d < 3e-3 * diag) & (d < best[cand])  # the red wall is 0.8 mm non-planar
        owner[cand[on]] = k
        best[cand[on]] = d[on]
    ok = owner >= 0
    for k, (cand, d, edge) in enumerate(near):
        mine = owner[cand] == k
        ok[cand[(mine & (edge < crease_tol)) | (~mine & (d < crease_tol))]] = False
    emits = np.array([p["emits"] for p in polys])
    ok &= ~emits[np.maximum(owner, 0)]
    return owner, ok, polys


def rel_error(values, ref):
    """Per-point relative error |L - L_ref| / |L_ref| (Euclidean norm over RGB), over the points
    the reference sees any light at (vertices of the floor inside a block's footprint are dark:
    closed off, they are dropped)."""
    lit = np.linalg.norm(ref, axis=1) > 0
    return np.linalg.norm(values[lit] - ref[lit], axis=1) / np.linalg.norm(ref[lit], axis=1)


def summarize(err):
    return {"rms": float(np.sqrt(np.mean(err**2))), "p90": float(np.percentile(err, 90)),
            "median": float(np.median(err)), "max": float(err.max()), "n": int(len(err))}


def key_positions(pos, scale):
    """Hashable keys for matching the same vertex across bakes (positions rounded to 1e-6 of
    the scene diagonal)."""
    q = np.round(pos / (1e-6 * scale)).astype(np.int64)
    return [tuple(r) for r in q]


def dump(path, obj):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(obj, f, indent=1)


def load(path):
    with open(path) as f:
        return json.load(f)


__all__ = ["reference", "read_ply", "classify_vertices", "rel_error", "summarize", "key_positions",
           "dump", "load", "math"]


def suite_setup(args, res, prefix=""):
    """A suite run's binary and stages, from its `--binary`, `--work`, `--redo` and `--only`:
    the binary is copied into the work folder once (others may rebuild target/ while we
    measure), and `stage(name, fn)` returns `res/<prefix><name>.json` if it exists and `name`
    is not redone, None if `--only` leaves `name` out, else runs `fn`, stores what it returns
    (with the time it took) and returns it, so an interrupted run resumes."""
    os.makedirs(args.work, exist_ok=True)
    os.makedirs(res, exist_ok=True)
    binary = os.path.join(args.work, "radiosity")
    if not os.path.exists(binary):
        shutil.copy(args.binary, binary)
    redo = set(filter(None, args.redo.split(",")))
    only = set(filter(None, args.only.split(",")))

    def stage(name, fn):
        path = os.path.join(res, prefix + name + ".json")
        if os.path.exists(path) and name not in redo:
            return load(path)
        if only and name not in only:
            return None
        t = time.time()
        out = fn()
        out["stage_seconds"] = time.time() - t
        dump(path, out)
        return out

    return binary, only, stage


def cycles_bake(data, samples):
    """One Cycles vertex bake (blender_bake.py, seed 1, 2 threads) of `data` (its input format):
    the radiance per vertex, (n, 3), and blender_bake.py's whole output."""
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = os.path.join(tmp, "in.json"), os.path.join(tmp, "out.json")
        dump(src, data)
        subprocess.run(["blender", "-b", "--factory-startup", "--python",
                        os.path.join(ROOT, "benchsuite", "blender_bake.py"), "--", src, dst,
                        "--samples", str(samples), "--seeds", "1", "--threads", "2"],
                       check=True, capture_output=True)
        out = load(dst)
    return np.array(out["runs"][0]["radiance"]).reshape(-1, 3), out
