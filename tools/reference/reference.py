#!/usr/bin/env python3
"""Independent reference numbers for radiosity's scenes, computed by Mitsuba 3's path tracer.

Reads one of our JSON scenes (and the OBJ/MTL files it references) with its own small parser,
builds the equivalent Mitsuba scene and writes, under --out:

  objects.json  per-object area-averaged radiosity B = pi*L (W m^-2 per channel) with its
                standard error: points are drawn uniformly by area on each object, and each
                traces one path for the radiance leaving the point along its normal (a ray that
                starts just off the surface and points back at it);
  points.json   outgoing radiance L at fixed surface points chosen away from shadow boundaries
                and polygon edges (position, normal, object, L and its standard error);
  image.exr     a linear render from the scene's camera (box filter), with its noise level
                estimated from two independent half-sample renders (in render.json).

Nothing here reads the radiosity crates' output: the reference stays independent.
`--furnace` runs the self-check instead: scenes/furnace.json must give B = pi*Le/(1-rho) = 2 pi
within three standard errors.

Conventions (docs/scene-format.md): right-handed, y up, counter-clockwise fronts, one-sided
surfaces (the back reflects and emits nothing but blocks light) -- Mitsuba's `diffuse` BSDF and
`area` emitter are one-sided in the same way and its mesh normals follow the same winding.
Emission is radiance Le (Mitsuba's `radiance`), point/spot intensity is W/sr (Mitsuba's
`intensity`), a spot's outer half-angle is Mitsuba's `cutoff_angle` and the inner one its
`beam_width` (falloff linear in angle between them), a directional light's irradiance is
Mitsuba's `irradiance`.
"""

import argparse
import json
import math
import os
import sys
import tempfile
import time

import numpy as np

# ---------------------------------------------------------------------------------------------
# Our scene format (docs/scene-format.md), parsed independently of the Rust loader.


def parse_mtl(path):
    """MTL file -> {name: {"reflectance": [..], "emission": [..]}} (Kd default 0.5, Ke 0)."""
    mats, cur = {}, None
    with open(path, encoding="utf-8-sig") as f:
        for line in f:
            tok = line.split()
            if not tok or tok[0].startswith("#"):
                continue
            if tok[0] == "newmtl":
                cur = line.strip()[len("newmtl"):].strip()
                mats[cur] = {"reflectance": [0.5] * 3, "emission": [0.0] * 3, "two_sided": False}
            elif cur is not None and tok[0] in ("Kd", "Ke"):
                vals = [float(x) for x in tok[1:4]]
                if len(vals) == 1:
                    vals = vals * 3
                mats[cur]["reflectance" if tok[0] == "Kd" else "emission"] = vals
            elif cur is not None and tok[0] == "map_Kd":
                mats[cur]["texture"] = parse_map(line.strip()[len("map_Kd"):], os.path.dirname(path))
    return mats


def parse_map(args, base):
    """A map statement's options and file -> {"file", "clamp", "scale", "offset"}: `-clamp on`,
    `-s u [v [w]]` and `-o u [v [w]]` (uv' = uv * s + o in OBJ's coordinates, v up); the file
    name is what follows the options."""
    tok = args.split()
    tex = {"clamp": False, "scale": [1.0, 1.0], "offset": [0.0, 0.0]}
    i = 0
    while i < len(tok) and tok[i].startswith("-"):
        opt = tok[i]
        i += 1
        if opt == "-clamp":
            tex["clamp"] = tok[i] == "on"
            i += 1
        elif opt in ("-s", "-o"):
            vals = []
            while i < len(tok) and len(vals) < 3:
                try:
                    vals.append(float(tok[i]))
                except ValueError:
                    break
                i += 1
            default = 1.0 if opt == "-s" else 0.0
            vals = (vals + [default, default])[:2]
            tex["scale" if opt == "-s" else "offset"] = vals
        else:
            raise ValueError(f"texture option {opt} is not supported by the reference script")
    tex["file"] = os.path.join(base, " ".join(tok[i:]))
    return tex


def parse_obj_uvs(path):
    """The texture coordinates of an OBJ file's faces, in parse_obj's order: per (object,
    material) group, per face an (n,2) array of (u, v) as the file writes them (v up), or None
    for a face without them."""
    stem = os.path.splitext(os.path.basename(path))[0]
    vts, groups, order = [], {}, []
    name, mtl, n_unnamed = None, None, 0
    with open(path, encoding="utf-8-sig") as f:
        for line in f:
            tok = line.split()
            if not tok or tok[0].startswith("#"):
                continue
            if tok[0] == "vt":
                vts.append([float(x) for x in (tok[1:3] + ["0"])[:2]])
            elif tok[0] in ("o", "g"):
                name = line.strip()[1:].strip() or None
            elif tok[0] == "usemtl":
                mtl = line.strip()[len("usemtl"):].strip()
            elif tok[0] == "f":
                if len(tok) < 4:
                    continue
                parts = [c.split("/") for c in tok[1:]]
                uv = None
                if all(len(c) > 1 and c[1] for c in parts):
                    idx = [int(c[1]) for c in parts]
                    uv = np.array([vts[i - 1 if i > 0 else len(vts) + i] for i in idx], dtype=np.float64)
                if name is None:
                    n_unnamed += 1
                    name = f"{stem}_{n_unnamed}"
                append_group(groups, order, (name, mtl), uv)
    return [groups[k] for k in order]


def append_group(groups, order, key, item):
    """Appends `item` to the group `key` of `groups`, recording new keys in `order`."""
    if key not in groups:
        groups[key] = []
        order.append(key)
    groups[key].append(item)


def texture_uvs(polys, uvs, mat):
    """Per triangle (fan from vertex 0, as `triangulate` gives it for planar convex polygons)
    the texture coordinates Mitsuba's bitmap reads: the map's `uv * s + o` in OBJ's
    coordinates, then v flipped (Mitsuba's bitmap, like glTF, has v = 0 at the image's top
    row). None unless the material is textured and every face has coordinates."""
    tex = mat.get("texture")
    if tex is None or any(uv is None for uv in uvs):
        return None
    out = []
    for p, uv in zip(polys, uvs):
        t = uv * np.array(tex["scale"]) + np.array(tex["offset"])
        t[:, 1] = 1.0 - t[:, 1]
        out += [[t[i] for i in tri] for tri in triangulate(p)]
    return np.array(out)


def texture_bitmap(tex, factor):
    """Mitsuba's `bitmap` texture of a map: the image decoded by Mitsuba from sRGB to linear,
    times the material's factor (Kd), filtered bilinearly, repeating unless `-clamp on`."""
    import mitsuba as mi

    bitmap = mi.Bitmap(tex["file"]).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32, srgb_gamma=False)
    linear = np.array(bitmap, dtype=np.float64) * np.array(factor, dtype=np.float64)
    return {"type": "bitmap", "bitmap": mi.Bitmap(linear.astype(np.float32)), "raw": True,
            "filter_type": "bilinear", "wrap_mode": "clamp" if tex["clamp"] else "repeat"}


def parse_obj(path):
    """OBJ file -> list of (object name, material name, [polygon as (n,3) array])."""
    stem = os.path.splitext(os.path.basename(path))[0]
    verts, groups, mats = [], {}, {}
    name, mtl, n_unnamed = None, None, 0
    order = []
    with open(path, encoding="utf-8-sig") as f:
        for line in f:
            tok = line.split()
            if not tok or tok[0].startswith("#"):
                continue
            if tok[0] == "v":
                xyz = [float(x) for x in tok[1:4]]
                if len(tok) == 5:
                    w = float(tok[4])
                    xyz = [c / w for c in xyz]
                verts.append(xyz)
            elif tok[0] == "mtllib":
                for lib in tok[1:]:
                    mats.update(parse_mtl(os.path.join(os.path.dirname(path), lib)))
            elif tok[0] in ("o", "g"):
                name = line.strip()[1:].strip() or None
            elif tok[0] == "usemtl":
                mtl = line.strip()[len("usemtl"):].strip()
            elif tok[0] == "f":
                idx = []
                for c in tok[1:]:
                    i = int(c.split("/")[0])
                    idx.append(i - 1 if i > 0 else len(verts) + i)
                if len(idx) < 3:
                    continue
                if name is None:
                    n_unnamed += 1
                    name = f"{stem}_{n_unnamed}"
                append_group(groups, order, (name, mtl), np.array([verts[i] for i in idx], dtype=np.float64))
    return [(k[0], k[1], groups[k]) for k in order], mats


def world_from_object(t):
    """Our transform: translate . rotate_z . rotate_y . rotate_x . scale (4x4)."""
    if not t:
        return np.eye(4)
    s = t.get("scale", 1.0)
    s = [s] * 3 if isinstance(s, (int, float)) else s
    rx, ry, rz = [math.radians(a) for a in t.get("rotate_deg", [0, 0, 0])]
    cx, sx, cy, sy, cz, sz = math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
    rot_x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    rot_y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rot_z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    m = np.eye(4)
    m[:3, :3] = rot_z @ rot_y @ rot_x @ np.diag(s)
    m[:3, 3] = t.get("translate", [0, 0, 0])
    return m


def triangulate(poly):
    """A planar convex polygon as a fan; a non-planar quad along its shorter diagonal (as our
    loader does); none for a polygon of zero area. Concave polygons are not supported here (the
    reference scenes have none)."""
    n = len(poly)
    normal = np.zeros(3)
    for k in range(n):  # Newell's normal
        a, b = poly[k], poly[(k + 1) % n]
        normal += np.cross(a, b)
    diameter = max(np.linalg.norm(a - b) for a in poly for b in poly)
    if not np.linalg.norm(normal) > 1e-12 * diameter**2:
        return []  # zero area: dropped, as our loader drops it
    normal /= np.linalg.norm(normal)
    planar = max(abs(np.dot(p - poly[0], normal)) for p in poly) <= 1e-4 * diameter
    if not planar:
        if n != 4:
            raise ValueError("non-planar polygon of more than four corners is not supported")
        if np.linalg.norm(poly[0] - poly[2]) <= np.linalg.norm(poly[1] - poly[3]):
            return [(0, 1, 2), (0, 2, 3)]
        return [(0, 1, 3), (1, 2, 3)]
    for k in range(n):
        a, b, c = poly[k], poly[(k + 1) % n], poly[(k + 2) % n]
        if np.dot(np.cross(b - a, c - b), normal) < -1e-9 * diameter**2:
            raise ValueError("concave polygon is not supported by the reference script")
    return [(0, k, k + 1) for k in range(1, n - 1)]


def load_scene(path):
    """Our JSON scene -> {"objects": [...], "lights": [...], "camera": {...}}. Each object has
    a name and a list of parts (material, triangles as (m,3,3) array, polygons)."""
    with open(path, encoding="utf-8-sig") as f:
        doc = json.load(f)
    base = os.path.dirname(path)
    top_mats = {}
    for k, m in doc.get("materials", {}).items():
        top_mats[k] = {
            "reflectance": m.get("reflectance", [0.5] * 3),
            "emission": m.get("emission", [0.0] * 3),
            "two_sided": m.get("two_sided", False),
        }
    objects = {}
    for k, o in enumerate(doc["objects"]):
        xf = world_from_object(o.get("transform"))
        mirror = np.linalg.det(xf[:3, :3]) < 0
        if "obj" in o:
            groups, mats = parse_obj(os.path.join(base, o["obj"]))
            for name, over in o.get("materials", {}).items():
                mats[name] = {**mats[name], **over}
            parts = [(n, mats.get(m, {"reflectance": [0.5] * 3, "emission": [0.0] * 3, "two_sided": False}), polys)
                     for n, m, polys in groups]
            group_uvs = parse_obj_uvs(os.path.join(base, o["obj"]))
        else:
            polys = [np.array(p, dtype=np.float64) for p in o["polygons"]]
            parts = [(o.get("name", f"object{k}"), top_mats[o["material"]], polys)]
            group_uvs = [[None] * len(polys)]
        for (name, mat, polys), uvs in zip(parts, group_uvs):
            out = []
            for p in polys:
                p = (np.c_[p, np.ones(len(p))] @ xf.T)[:, :3]
                if mirror:
                    p = p[::-1]
                out.append(p)
            if mirror:
                uvs = [None if uv is None else uv[::-1] for uv in uvs]
            tris = [(k, [p[i] for i in t]) for k, p in enumerate(out) for t in triangulate(p)]
            objects.setdefault(name, []).append({"material": mat, "polygons": out,
                                                 "triangles": np.array([t for _, t in tris]),
                                                 "tri_poly": np.array([k for k, _ in tris]),
                                                 "tri_uvs": texture_uvs(out, uvs, mat)})
    cam = doc.get("camera")
    if cam is None:
        raise ValueError("the reference needs an explicit camera in the scene")
    cam = {"position": cam["position"], "target": cam["target"], "up": cam.get("up", [0, 1, 0]),
           "fov_y_deg": cam.get("fov_y_deg", 45.0), "width": cam.get("width", 512),
           "height": cam.get("height", 512)}
    allv = np.concatenate([part["triangles"].reshape(-1, 3) for parts in objects.values() for part in parts])
    diag = float(np.linalg.norm(allv.max(0) - allv.min(0)))
    return {"objects": objects, "lights": doc.get("lights", []), "camera": cam, "diagonal": diag}


# ---------------------------------------------------------------------------------------------
# The equivalent Mitsuba scene.


def build_mitsuba(scene, tmpdir, width, height):
    import mitsuba as mi

    d = {"type": "scene", "integrator": {"type": "path", "max_depth": -1}}
    shape_object = []  # shape index in scene order -> object name
    n = 0
    for name, parts in scene["objects"].items():
        for part in parts:
            tris = part["triangles"].astype(np.float32)
            uvs = part.get("tri_uvs")
            mesh = mi.Mesh(f"{name}_{n}", len(tris) * 3, len(tris), has_vertex_normals=False,
                           has_vertex_texcoords=uvs is not None)
            params = mi.traverse(mesh)
            params["vertex_positions"] = mi.Float(tris.reshape(-1))
            params["faces"] = mi.UInt32(np.arange(len(tris) * 3, dtype=np.uint32))
            if uvs is not None:
                params["vertex_texcoords"] = mi.Float(uvs.astype(np.float32).reshape(-1))
            params.update()
            ply = os.path.join(tmpdir, f"shape{n}.ply")
            mesh.write_ply(ply)
            mat = part["material"]
            bsdf = {"type": "diffuse", "reflectance": {"type": "rgb", "value": list(map(float, mat["reflectance"]))}}
            if uvs is not None:
                bsdf["reflectance"] = texture_bitmap(mat["texture"], mat["reflectance"])
            if mat.get("two_sided"):
                bsdf = {"type": "twosided", "material": bsdf}
            shape = {"type": "ply", "filename": ply, "face_normals": True, "bsdf": bsdf}
            if max(mat["emission"]) > 0:
                if mat.get("two_sided"):
                    raise ValueError("two-sided emitters are not supported by the reference script")
                shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": list(map(float, mat["emission"]))}}
            d[f"shape{n:04d}"] = shape
            part["shape_key"] = f"shape{n:04d}"
            shape_object.append(name)
            n += 1
    for k, light in enumerate(scene["lights"]):
        t = light["type"]
        if t == "point":
            d[f"light{k}"] = {"type": "point", "position": light["position"],
                              "intensity": {"type": "rgb", "value": light["intensity"]}}
        elif t == "spot":
            pos = np.array(light["position"], dtype=float)
            axis = np.array(light["direction"], dtype=float)
            axis /= np.linalg.norm(axis)
            up = [0, 1, 0] if abs(axis[1]) < 0.9 else [1, 0, 0]
            d[f"light{k}"] = {"type": "spot",
                              "to_world": mi.ScalarTransform4f().look_at(origin=pos.tolist(), target=(pos + axis).tolist(), up=up),
                              "intensity": {"type": "rgb", "value": light["intensity"]},
                              "cutoff_angle": float(light["outer_angle_deg"]),
                              "beam_width": float(light.get("inner_angle_deg", 0.0))}
        elif t == "directional":
            d[f"light{k}"] = {"type": "directional", "direction": light["direction"],
                              "irradiance": {"type": "rgb", "value": light["irradiance"]}}
        elif t == "sky":
            d[f"light{k}"] = sky_emitter(light)
        else:
            raise ValueError(f"unknown light type {t}")
    cam = scene["camera"]
    d["sensor"] = {
        "type": "perspective",
        "fov": float(cam["fov_y_deg"]),
        "fov_axis": "y",
        "to_world": mi.ScalarTransform4f().look_at(origin=cam["position"], target=cam["target"], up=cam["up"]),
        "film": {"type": "hdrfilm", "width": width, "height": height, "rfilter": {"type": "box"},
                 "pixel_format": "rgb", "component_format": "float32"},
        "sampler": {"type": "independent"},
    }
    return mi.load_dict(d)


SKY_HEIGHT = 2048  # rows of the sky's latitude-longitude map (twice as many columns)


def sky_radiance(light, cos_zenith):
    """Our sky's radiance (n, 3) towards directions whose cosine from the zenith (+y) is
    `cos_zenith`: zero below the horizon; "uniform" is constant, "cie-overcast" is the CIE
    standard overcast sky L_z (1 + 2 cos theta) / 3 with `radiance` the zenith's L_z."""
    L = np.asarray(light["radiance"], dtype=np.float64)
    dist = light.get("distribution", "uniform")
    if dist == "uniform":
        shape = np.ones_like(cos_zenith)
    elif dist == "cie-overcast":
        shape = (1.0 + 2.0 * cos_zenith) / 3.0
    else:
        raise ValueError(f"unknown sky distribution {dist}")
    return np.where(cos_zenith[:, None] > 0, shape[:, None] * L[None, :], 0.0)


def sky_emitter(light):
    """Our sky as Mitsuba's `envmap`: a latitude-longitude map, its rows from the zenith (+y,
    Mitsuba's default up) to the nadir, black below the horizon. Rows are uniform in the polar
    angle, so with an even count the horizon falls on a row boundary."""
    import mitsuba as mi

    h = SKY_HEIGHT
    theta = (np.arange(h) + 0.5) * math.pi / h
    rows = sky_radiance(light, np.cos(theta))
    image = np.repeat(rows[:, None, :], 2 * h, axis=1).astype(np.float32)
    return {"type": "envmap", "bitmap": mi.Bitmap(image)}


# ---------------------------------------------------------------------------------------------
# Estimators.


def sample_object(parts, n, rng):
    """n points uniform by area on an object: positions, unit normals (float64) and the index of
    the polygon (in the object's parts, in order) each lies on."""
    tris = np.concatenate([p["triangles"] for p in parts])
    tri_poly = np.concatenate([p["tri_poly"] + sum(len(q["polygons"]) for q in parts[:k])
                               for k, p in enumerate(parts)])
    e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    cross = np.cross(e1, e2)
    area = 0.5 * np.linalg.norm(cross, axis=1)
    normals = cross / (2 * area[:, None])
    k = rng.choice(len(tris), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    pos = tris[k, 0] + u[:, None] * e1[k] + v[:, None] * e2[k]
    return pos, normals[k], tri_poly[k]


def trace_back(mscene, integrator, pos, nrm, eps, seed):
    """Radiance leaving each point along its normal: one path per point. Returns (n,3) and the
    fraction of rays whose first hit was not at the point (should be 0)."""
    import mitsuba as mi
    import drjit as dr

    o = pos + eps * nrm
    ray = mi.Ray3f(mi.Point3f(*[mi.Float(o[:, c].astype(np.float32)) for c in range(3)]),
                   mi.Vector3f(*[mi.Float(-nrm[:, c].astype(np.float32)) for c in range(3)]))
    si = mscene.ray_intersect(ray)
    miss = np.abs(np.array(si.t) - eps) > 0.5 * eps
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(seed, len(pos))
    L, _, _ = integrator.sample(mscene, sampler, mi.RayDifferential3f(ray))
    dr.eval(L)
    return np.array(L, dtype=np.float64).reshape(3, -1).T if np.array(L).shape[0] == 3 else np.array(L, dtype=np.float64), float(miss.mean())


def object_means(scene, mscene, integrator, n_per_object, batch, seed):
    rng = np.random.default_rng(seed)
    eps = 2e-5 * scene["diagonal"]
    out = {}
    for k, (name, parts) in enumerate(scene["objects"].items()):
        s1, s2, count, missed = np.zeros(3), np.zeros(3), 0, 0.0
        b = 0
        while count < n_per_object:
            m = min(batch, n_per_object - count)
            pos, nrm, _ = sample_object(parts, m, rng)
            L, miss = trace_back(mscene, integrator, pos, nrm, eps, seed * 1000003 + k * 1009 + b)
            B = math.pi * L
            s1 += B.sum(0)
            s2 += (B * B).sum(0)
            missed += miss * m
            count += m
            b += 1
        mean = s1 / count
        se = np.sqrt(np.maximum(s2 / count - mean**2, 0) / (count - 1))
        area = float(sum(0.5 * np.linalg.norm(np.cross(p["triangles"][:, 1] - p["triangles"][:, 0],
                                                         p["triangles"][:, 2] - p["triangles"][:, 0]), axis=1).sum()
                         for p in parts))
        out[name] = {"radiosity": mean.tolist(), "standard_error": se.tolist(), "samples": count,
                     "area": area, "missed_rays": missed / count}
        print(f"  {name:14s} B = {fmt(mean)}  se = {fmt(se / np.maximum(mean, 1e-30) * 100, '.3f')} %", flush=True)
    return out


def fmt(v, f=".4f"):
    return "(" + ", ".join(format(x, f) for x in v) + ")"


def distance_to_boundary(p, poly):
    """In-plane distance from p to the edges of a convex polygon."""
    best = np.inf
    for k in range(len(poly)):
        a, b = poly[k], poly[(k + 1) % len(poly)]
        t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0, 1)
        best = min(best, np.linalg.norm(p - (a + t * (b - a))))
    return best


def pick_points(scene, mscene, integrator, n_points, n_candidates, radius, spp_probe, seed, slope=0.05, tolerance=0.02,
                per_channel=False):
    """Candidates uniform on each object; keep those at least `radius` from their polygon's
    edges, not in the dark (radiance at least a tenth of the object's mean), and whose radiance
    (full path tracing, spp_probe paths per probe) at six points on a ring of that radius stays
    within `slope` of the centre's and whose opposite pairs average to within `tolerance` of it
    (each plus twice the noise of the difference), so that no shadow boundary or steep gradient
    is near; then take them round-robin over objects. The radiance tested is the sum of the
    channels, or with `per_channel` each channel on its own (a texture's colours may change
    where the sum does not)."""
    rng = np.random.default_rng(seed)
    eps = 2e-5 * scene["diagonal"]
    accepted = {}
    for k, (name, parts) in enumerate(scene["objects"].items()):
        polys = [p for part in parts for p in part["polygons"]]
        pos, nrm, poly = sample_object(parts, n_candidates, rng)
        inside = np.array([distance_to_boundary(p, polys[q]) >= radius for p, q in zip(pos, poly)])
        if not inside.any():
            continue
        pos, nrm = pos[inside], nrm[inside]
        # Ring of 6 around each candidate, in its tangent plane.
        t1 = np.cross(nrm, np.where(np.abs(nrm[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]]))
        t1 /= np.linalg.norm(t1, axis=1)[:, None]
        t2 = np.cross(nrm, t1)
        probes = [pos] + [pos + radius * (math.cos(a) * t1 + math.sin(a) * t2) for a in np.arange(6) * math.pi / 3]
        P = np.concatenate(probes)
        N = np.tile(nrm, (7, 1))
        signals = [lambda L, c=c: L[:, c] for c in range(3)] if per_channel else [lambda L: L.sum(-1)]
        lums = np.zeros((len(signals), len(P), 2))
        chunk = max(1, (1 << 22) // spp_probe)
        for c in range(0, len(P), chunk):
            Pr, Nr = np.repeat(P[c:c + chunk], spp_probe, 0), np.repeat(N[c:c + chunk], spp_probe, 0)
            L, _ = trace_back(mscene, integrator, Pr, Nr, eps, seed + 7919 * (k + 1) + c)
            for s_, signal in enumerate(signals):
                y = signal(L).reshape(-1, spp_probe)
                lums[s_, c:c + chunk, 0] = y.mean(1)
                lums[s_, c:c + chunk, 1] = y.std(1, ddof=1) / math.sqrt(spp_probe)
        good = np.where(np.all([smooth(lum.reshape(7, len(pos), 2), slope, tolerance) for lum in lums], axis=0))[0]
        # An emitter's radiance is mostly its own emission: two points of it are enough.
        cap = 2 if any(max(part["material"]["emission"]) > 0 for part in parts) else len(good)
        accepted[name] = [(pos[i], nrm[i]) for i in good[:cap]]
        print(f"  {name:14s} {len(good)} of {n_candidates} candidates smooth", flush=True)
    chosen = []
    names = [n for n in accepted if accepted[n]]
    i = 0
    while len(chosen) < n_points and any(accepted[n] for n in names):
        name = names[i % len(names)]
        if accepted[name]:
            p, nrm = accepted[name].pop(0)
            chosen.append((name, p, nrm))
        i += 1
    return chosen


def smooth(lum, slope, tolerance):
    """Which candidates pass pick_points' tests, from (7, n, 2) probe means and standard errors
    (the centre, then the ring)."""
    centre, ring = lum[0], lum[1:]
    # Slope: no ring point differs from the centre by more than `slope`; curvature: the mean
    # of each opposite pair is within `tolerance` of the centre (a linear ramp passes, a
    # shadow edge or a kink does not). Both less twice the noise of the difference.
    noise1 = np.sqrt(centre[None, :, 1] ** 2 + ring[:, :, 1] ** 2)
    dev1 = np.abs(ring[:, :, 0] - centre[None, :, 0]) - 2 * noise1
    pair = 0.5 * (ring[:3, :, 0] + ring[3:, :, 0])
    noise2 = np.sqrt(centre[None, :, 1] ** 2 + 0.25 * (ring[:3, :, 1] ** 2 + ring[3:, :, 1] ** 2))
    dev2 = np.abs(pair - centre[None, :, 0]) - 2 * noise2
    mean_lum = np.mean(centre[:, 0])
    return ((dev1.max(0) < slope * centre[:, 0]) & (dev2.max(0) < tolerance * centre[:, 0])
            & (centre[:, 0] > 0.1 * mean_lum))


def point_values(scene, mscene, integrator, chosen, spp, seed):
    eps = 2e-5 * scene["diagonal"]
    P = np.array([c[1] for c in chosen])
    N = np.array([c[2] for c in chosen])
    L, _ = trace_back(mscene, integrator, np.repeat(P, spp, 0), np.repeat(N, spp, 0), eps, seed)
    L = L.reshape(len(P), spp, 3)
    mean = L.mean(1)
    se = L.std(1, ddof=1) / math.sqrt(spp)
    return [{"object": c[0], "position": c[1].tolist(), "normal": c[2].tolist(),
             "radiance": mean[k].tolist(), "standard_error": se[k].tolist(), "samples": spp}
            for k, c in enumerate(chosen)]


def render(mscene, spp, seed):
    import mitsuba as mi

    return np.array(mi.render(mscene, spp=spp, seed=seed), dtype=np.float64)


# ---------------------------------------------------------------------------------------------


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", help="our JSON scene")
    ap.add_argument("--out", help="output folder (objects.json, points.json, image.exr, render.json)")
    ap.add_argument("--variant", default="llvm_ad_rgb", help="Mitsuba variant (scalar_rgb runs anywhere)")
    ap.add_argument("--threads", type=int, default=1, help="worker threads")
    ap.add_argument("--samples", type=int, default=1 << 20, help="paths per object for the means")
    ap.add_argument("--batch", type=int, default=1 << 18, help="paths per wavefront")
    ap.add_argument("--points", type=int, default=50, help="number of fixed surface points")
    ap.add_argument("--point-spp", type=int, default=1 << 20, help="paths per fixed point")
    ap.add_argument("--candidates", type=int, default=60, help="candidate points per object")
    ap.add_argument("--probe-spp", type=int, default=8192, help="paths per probe when choosing points")
    ap.add_argument("--ring", type=float, default=0.025, help="smoothness ring radius / scene diagonal")
    ap.add_argument("--per-channel", action="store_true",
                    help="points smooth in each channel, not only in their sum (textured scenes)")
    ap.add_argument("--size", type=int, default=256, help="image height in pixels (width keeps the aspect)")
    ap.add_argument("--image-spp", type=int, default=1024, help="paths per pixel (two halves)")
    ap.add_argument("--seed", type=int, default=1, help="base seed")
    ap.add_argument("--skip", default="", help="comma list of parts to skip: objects,points,image")
    ap.add_argument("--furnace", action="store_true", help="self-check: B = pi Le/(1-rho) everywhere")
    ap.add_argument("--max-depth", type=int, default=-1,
                    help="path segments from the probed point's ray on (-1: unbounded; 2: emission "
                         "and direct light only, to check one shot of the lights)")
    args = ap.parse_args()

    import mitsuba as mi
    import drjit as dr

    mi.set_variant(args.variant)
    if args.variant.startswith("scalar"):
        raise SystemExit("the wavefront estimators here need a vectorised variant (llvm_ad_rgb)")
    dr.set_thread_count(args.threads)
    scene = load_scene(args.scene)
    cam = scene["camera"]
    height = args.size
    width = max(1, round(args.size * cam["width"] / cam["height"]))
    start = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        mscene = build_mitsuba(scene, tmp, width, height)
        integrator = mi.load_dict({"type": "path", "max_depth": args.max_depth})
        depth = "-1 (unbounded)" if args.max_depth < 0 else str(args.max_depth)
        meta = {"mitsuba": mi.__version__, "drjit": dr.__version__, "variant": args.variant,
                "integrator": f"path, max_depth = {depth}, rr_depth = 5 (default)",
                "scene": os.path.relpath(args.scene), "seed": args.seed,
                "command": "python3 " + " ".join([os.path.relpath(sys.argv[0])] + sys.argv[1:])}
        if args.furnace:
            means = object_means(scene, mscene, integrator, args.samples, args.batch, args.seed)
            ok = True
            for name, r in means.items():
                for parts in scene["objects"][name]:
                    m = parts["material"]
                exact = [math.pi * e / (1 - r_) for e, r_ in zip(m["emission"], m["reflectance"])]
                for c in range(3):
                    z = (r["radiosity"][c] - exact[c]) / r["standard_error"][c]
                    print(f"  {name} channel {c}: {r['radiosity'][c]:.5f} vs exact {exact[c]:.5f}, "
                          f"{z:+.2f} standard errors")
                    ok &= abs(z) < 3
            print("furnace self-check", "passed" if ok else "FAILED")
            if args.out:
                os.makedirs(args.out, exist_ok=True)
                with open(os.path.join(args.out, "furnace.json"), "w") as f:
                    json.dump({**meta, "exact": exact, "objects": means, "passed": bool(ok)}, f, indent=1)
            finish(0 if ok else 1)
        os.makedirs(args.out, exist_ok=True)
        skip = set(filter(None, args.skip.split(",")))
        if "objects" not in skip:
            print("per-object radiosity", flush=True)
            t = time.time()
            means = object_means(scene, mscene, integrator, args.samples, args.batch, args.seed)
            with open(os.path.join(args.out, "objects.json"), "w") as f:
                json.dump({**meta, "quantity": "area-averaged radiosity B = pi L, W m^-2 per channel",
                           "paths_per_object": args.samples, "seconds": time.time() - t, "objects": means}, f, indent=1)
        if "points" not in skip:
            print("fixed points", flush=True)
            t = time.time()
            chosen = pick_points(scene, mscene, integrator, args.points, args.candidates,
                                 args.ring * scene["diagonal"], args.probe_spp, args.seed + 17,
                                 per_channel=args.per_channel)
            pts = point_values(scene, mscene, integrator, chosen, args.point_spp, args.seed + 29)
            with open(os.path.join(args.out, "points.json"), "w") as f:
                json.dump({**meta, "quantity": "outgoing radiance L along the normal, W sr^-1 m^-2 per channel",
                           "selection": f"candidates {args.candidates} per object, at least {args.ring} x diagonal "
                                        f"from polygon edges, radiance on a ring of that radius within 5% "
                                        f"of the centre and opposite pairs' means within 2% (each plus twice the noise), "
                                        f"radiance above a tenth of the object's mean "
                                        f"{'(each channel) ' if args.per_channel else ''}"
                                        f"({args.probe_spp} paths per probe)",
                           "paths_per_point": args.point_spp, "seconds": time.time() - t, "points": pts}, f, indent=1)
        if "image" not in skip:
            print("image", flush=True)
            t = time.time()
            half = args.image_spp // 2
            a = render(mscene, half, args.seed + 101)
            b = render(mscene, half, args.seed + 202)
            img = 0.5 * (a + b)
            # Noise of the average: the halves differ by twice its standard deviation (var(a-b) = 4 var(img)).
            noise = float(np.sqrt(np.mean((a - b) ** 2)) / 2 / np.sqrt(np.mean(img**2)))
            # Mitsuba 3.9's EXR writer deadlocks on a one-thread pool: give it two to write.
            dr.set_thread_count(max(2, args.threads))
            mi.util.write_bitmap(os.path.join(args.out, "image.exr"), img.astype(np.float32), write_async=False)
            with open(os.path.join(args.out, "render.json"), "w") as f:
                json.dump({**meta, "file": "image.exr", "width": width, "height": height,
                           "samples_per_pixel": 2 * half, "filter": "box",
                           "quantity": "linear outgoing radiance L, W sr^-1 m^-2",
                           "relative_rmse_noise": noise,
                           "noise_definition": "sqrt(mean((a-b)^2))/2 / sqrt(mean(img^2)) over pixels and channels, "
                                               "a and b independent half-sample renders, img their mean",
                           "seconds": time.time() - t}, f, indent=1)
            print(f"  {width}x{height}, {2 * half} spp, relative RMSE noise {noise:.4f}", flush=True)
    print(f"done in {time.time() - start:.1f} s")
    finish(0)


def finish(code):
    # Dr.Jit's LLVM thread pool can hang interpreter shutdown here: leave at once.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    main()
