"""Headless test of the Blender add-on, inside Blender:

    blender -b --factory-startup --python-exit-code 1 --python tools/blender/test_addon.py -- \
        --zip radiosity_bake.zip [--elements 4000] [--stop 0.001]

1. Builds the Cornell box in Blender (scenes/cornell_box.obj turned to z up, cornell_box.mtl's
   Kd as Principled Base Color, the lamp's Ke as Emission colour × Emission Strength), installs
   and enables the add-on from the zip, runs `bpy.ops.radiosity.bake()`, and checks that each
   ORIGINAL mesh has the FLOAT_COLOR corner attribute with one value per loop and that its
   area-weighted mean (the linear field's mean over the mesh's triangles) is within 1% per
   channel of the package's own solution of scenes/cornell_box.json (same elements and stop).
2. Lights a white floor by a point light, a tilted sun, a spot and a square area light, one at
   a time, and checks the baked radiance at the floor's centre against the closed form ρ·E/π
   (E = I·cosθ/d² with I = P/4π for the point and, on its axis, the spot; E = S·cosθ for the
   sun; E = Le·π·F with Le = P/(4·A) and F the square's view factor; the same square as a
   mesh with an Emission shader of strength s, Le = s) within 1%.
3. Bakes a scene where nothing emits: the package's error must reach Blender's report.
Prints "PASS ..." or "FAIL ..." per check and exits non-zero on any failure. NUMPY_SITE names a
site-packages folder to take numpy from if Blender's Python lacks it.
"""

import argparse
import math
import os
import sys

if os.environ.get("NUMPY_SITE"):
    sys.path.append(os.environ["NUMPY_SITE"])
import bpy  # noqa: E402
import numpy as np  # noqa: E402



def _sibling(name):
    """A script beside this one, loaded by path: putting this folder on sys.path would make
    `import radiosity_bake` find the add-on's source here instead of the installed zip."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, os.path.join(os.path.dirname(os.path.abspath(__file__)), name + ".py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


lamp = _sibling("scene_helpers").lamp

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FAILURES = []


def check(ok, message):
    print(("PASS " if ok else "FAIL ") + message, flush=True)
    if not ok:
        FAILURES.append(message)


def records(path):
    """The lines of an OBJ or MTL file split into words, without blanks and comments."""
    with open(path) as f:
        for line in f:
            parts = line.split()
            if parts and not parts[0].startswith("#"):
                yield parts


def read_obj(path):
    """{object: (vertices, faces, material)} from the OBJ (one material per object)."""
    vertices, objects, current = [], {}, None
    for parts in records(path):
        if parts[0] == "o":
            current = objects.setdefault(parts[1], {"faces": [], "material": None})
        elif parts[0] == "usemtl":
            current["material"] = parts[1]
        elif parts[0] == "v":
            vertices.append(tuple(float(c) for c in parts[1:4]))
        elif parts[0] == "f":
            current["faces"].append([int(p.split("/")[0]) - 1 for p in parts[1:]])
    out = {}
    for name, o in objects.items():
        used = sorted({i for face in o["faces"] for i in face})
        index = {v: k for k, v in enumerate(used)}
        out[name] = ([vertices[i] for i in used], [[index[i] for i in face] for face in o["faces"]], o["material"])
    return out


def read_mtl(path):
    """{material: {"Kd": rgb, "Ke": rgb}}."""
    materials, current = {}, None
    for parts in records(path):
        if parts[0] == "newmtl":
            current = materials.setdefault(parts[1], {"Kd": (0.8, 0.8, 0.8), "Ke": (0.0, 0.0, 0.0)})
        elif parts[0] in ("Kd", "Ke"):
            current[parts[0]] = tuple(float(c) for c in parts[1:4])
    return materials


def reset():
    """An empty scene; factory settings disable add-ons, so the installed one is enabled again."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.preferences.addon_enable(module="radiosity_bake")


def principled(name, base, emission=(0.0, 0.0, 0.0)):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*base, 1.0)
    strength = max(emission)
    if strength > 0:
        bsdf.inputs["Emission"].default_value = (*(c / strength for c in emission), 1.0)
        bsdf.inputs["Emission Strength"].default_value = strength
    return mat


def mesh_object(name, vertices, faces, material):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(vertices, [], faces)
    mesh.materials.append(material)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def z_up(v):
    """Our y-up (x, y, z) in Blender's z-up frame: (x, −z, y)."""
    return (v[0], -v[2], v[1])


def attribute_values(obj, name):
    """(loops (l, 3) of the attribute, or None with a failed check)."""
    mesh = obj.data
    attr = mesh.color_attributes.get(name)
    check(attr is not None, f"{obj.name}: colour attribute '{name}' on the original mesh '{mesh.name}'")
    if attr is None:
        return None
    check(attr.data_type == "FLOAT_COLOR" and attr.domain == "CORNER",
          f"{obj.name}: attribute is FLOAT_COLOR on CORNER ({attr.data_type}, {attr.domain})")
    check(len(attr.data) == len(mesh.loops), f"{obj.name}: one value per loop ({len(attr.data)} for {len(mesh.loops)})")
    rgba = np.empty(4 * len(attr.data), dtype=np.float32)
    attr.data.foreach_get("color", rgba)
    return rgba.reshape(-1, 4)[:, :3].astype(np.float64)


def area_mean(obj, loops):
    """Mean of the linear field over the mesh's triangles: per triangle the mean of its corner
    values, weighted by its area."""
    mesh = obj.data
    mesh.calc_loop_triangles()
    tri = np.empty(3 * len(mesh.loop_triangles), dtype=np.int64)
    mesh.loop_triangles.foreach_get("loops", tri)
    tri = tri.reshape(-1, 3)
    loop_vertex = np.empty(len(mesh.loops), dtype=np.int64)
    mesh.loops.foreach_get("vertex_index", loop_vertex)
    co = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    p = co.reshape(-1, 3).astype(np.float64)[loop_vertex[tri]]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    return (area[:, None] * loops[tri].mean(axis=1)).sum(axis=0) / area.sum()


def cornell(radiosity, args):
    reset()
    mtl = read_mtl(os.path.join(ROOT, "scenes", "cornell_box.mtl"))
    materials = {name: principled(name, m["Kd"], m["Ke"]) for name, m in mtl.items()}
    objects = {}
    for name, (vertices, faces, material) in read_obj(os.path.join(ROOT, "scenes", "cornell_box.obj")).items():
        objects[name] = mesh_object(name, [z_up(v) for v in vertices], faces, materials[material])
    result = bpy.ops.radiosity.bake(elements=args.elements, stop=args.stop, method="hemicube", attribute="radiosity")
    check(result == {"FINISHED"}, f"cornell: bake returned {result}")

    session = radiosity.Session(radiosity.load(os.path.join(ROOT, "scenes", "cornell_box.json")),
                                elements=args.elements, stop=args.stop, method="hemicube")
    session.solve()
    reference = {o["name"]: np.array(o["radiance"], dtype=np.float64) for o in session.report()["objects"]}
    for name, obj in objects.items():
        loops = attribute_values(obj, "radiosity")
        if loops is None:
            continue
        mean = area_mean(obj, loops)
        ref = reference.get(name)
        if ref is None:
            check(False, f"{name}: not in the package's solution of cornell_box.json")
            continue
        error = np.abs(mean - ref) / ref
        check(bool(np.all(error <= 0.01)),
              f"cornell {name}: area mean {np.round(mean, 5).tolist()} vs package {np.round(ref, 5).tolist()} "
              f"(relative {np.round(error, 5).tolist()}, bound 0.01)")


CUBE = [(x, y, z) for x in (-0.1, 0.1) for y in (-0.1, 0.1) for z in (-0.1, 0.1)]
CUBE_FACES = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]


def floor_grid(rho, n=20, size=1.0):
    """A size × size floor at z = 0 facing +z, n × n quads, with a vertex at its centre."""
    h = size / 2
    vertices = [(-h + size * i / n, -h + size * j / n, 0.0) for j in range(n + 1) for i in range(n + 1)]
    faces = [[j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i]
             for j in range(n) for i in range(n)]
    obj = mesh_object("floor", vertices, faces, principled("grey", (rho, rho, rho)))
    centre = (n // 2) * (n + 1) + n // 2
    return obj, centre


def centre_value(obj, centre, loops):
    loop_vertex = np.empty(len(obj.data.loops), dtype=np.int64)
    obj.data.loops.foreach_get("vertex_index", loop_vertex)
    return loops[loop_vertex == centre].mean(axis=0)


def emission_panel(location, size, strength):
    """A size × size square facing down at `location` whose material is an Emission shader
    (white × strength), not a Principled BSDF."""
    h = size / 2
    # Clockwise seen from above: its normal, by the right-hand rule, points down.
    vertices = [(-h, -h, 0.0), (-h, h, 0.0), (h, h, 0.0), (h, -h, 0.0)]
    mat = bpy.data.materials.new("emission")
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    nodes.clear()
    node = nodes.new("ShaderNodeEmission")
    node.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    node.inputs["Strength"].default_value = strength
    out = nodes.new("ShaderNodeOutputMaterial")
    mat.node_tree.links.new(node.outputs[0], out.inputs["Surface"])
    obj = mesh_object("panel", vertices, [[0, 1, 2, 3]], mat)
    obj.location = location


def lamp_over_floor(kind, expected_e, args, cube=False, method="hemicube", **attrs):
    rho = 0.5
    reset()
    floor, centre = floor_grid(rho)
    location = attrs.pop("location")
    rotation = attrs.pop("rotation", (0.0, 0.0, 0.0))
    if kind == "EMISSION":
        emission_panel(location, **attrs)
    else:
        lamp(kind, location, rotation, **attrs)
    if cube:
        # Below the floor, behind its one-sided front: a cube whose modifier changes its
        # topology is solved but gets no attribute.
        cube = mesh_object("subdivided", CUBE, CUBE_FACES, principled("cube", (rho, rho, rho)))
        cube.location = (0.0, 0.0, -1.0)
        cube.modifiers.new("subdivision", "SUBSURF")
    result = bpy.ops.radiosity.bake(elements=args.floor_elements, stop=args.stop, method=method)
    check(result == {"FINISHED"}, f"{kind.lower()}: bake returned {result}")
    if cube:
        check("radiosity" not in cube.data.color_attributes,
              f"{kind.lower()}: nothing written on the object whose modifier changes its topology")
    loops = attribute_values(floor, "radiosity")
    if loops is None:
        return
    value = centre_value(floor, centre, loops)
    expected = rho * expected_e / math.pi
    error = float(np.max(np.abs(value - expected)) / expected)
    check(error <= 0.01, f"{kind.lower()} over a floor: centre radiance {np.round(value, 6).tolist()} vs "
                         f"ρE/π = {expected:.6f} (relative {error:.5f}, bound 0.01)")


def textured_floor(args):
    """A floor whose Principled Base Color reads an Image Texture (64 × 1 texels, sRGB: red on
    the left half, green on the right) through its UV map, under a sun of strength 2 straight
    down (E = 2): a corner a quarter of the way in from each side reads 0.999·ρ·E/π, ρ the
    texel decoded (the factor just below 1 is the library's), within 1%."""
    reset()
    n = 20
    obj, _ = floor_grid(0.5, n=n)
    mesh = obj.data
    uv = mesh.uv_layers.new(name="UVMap")
    for loop in mesh.loops:
        co = mesh.vertices[loop.vertex_index].co
        uv.data[loop.index].uv = (co.x + 0.5, co.y + 0.5)
    image = bpy.data.images.new("halves", 64, 1)
    red, green = (200, 30, 30), (30, 160, 40)
    pixels = [c / 255.0 for i in range(64) for c in (*(red if i < 32 else green), 255)]
    image.pixels = pixels
    mat = mesh.materials[0]
    tree = mat.node_tree
    texture = tree.nodes.new("ShaderNodeTexImage")
    texture.image = image
    tree.links.new(texture.outputs["Color"], tree.nodes["Principled BSDF"].inputs["Base Color"])
    lamp("SUN", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), energy=2.0)
    result = bpy.ops.radiosity.bake(elements=args.floor_elements, stop=args.stop, method="hemicube")
    check(result == {"FINISHED"}, f"textured floor: bake returned {result}")
    loops = attribute_values(obj, "radiosity")
    if loops is None:
        return
    loop_vertex = np.empty(len(mesh.loops), dtype=np.int64)
    mesh.loops.foreach_get("vertex_index", loop_vertex)
    decode = lambda c: c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4
    for i, texel in ((n // 4, red), (3 * n // 4, green)):
        vertex = (n // 2) * (n + 1) + i
        value = loops[loop_vertex == vertex].mean(axis=0)
        expected = np.array([0.999 * decode(c / 255.0) * 2.0 / math.pi for c in texel])
        error = float(np.max(np.abs(value - expected) / expected))
        check(error <= 0.01, f"textured floor at x = {i / n - 0.5:+.2f}: {np.round(value, 5).tolist()} vs "
                             f"0.999·ρE/π = {np.round(expected, 5).tolist()} (relative {error:.4f}, bound 0.01)")


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="test_addon.py")
    parser.add_argument("--zip", required=True, help="the add-on zip from build_addon.py")
    parser.add_argument("--elements", type=int, default=4000)
    parser.add_argument("--floor-elements", type=int, default=2000)
    parser.add_argument("--stop", type=float, default=0.001)
    args = parser.parse_args(argv)

    bpy.ops.preferences.addon_install(filepath=os.path.abspath(args.zip), overwrite=True)
    bpy.ops.preferences.addon_enable(module="radiosity_bake")
    import radiosity_bake.loader

    radiosity = radiosity_bake.loader.import_radiosity()
    print(f"radiosity {radiosity.__version__} from {os.path.dirname(radiosity.__file__)}", flush=True)

    cornell(radiosity, args)
    # 100 W point light 1 m over the centre: I = 100/4π W/sr, E = I/d².
    lamp_over_floor("POINT", 100.0 / (4 * math.pi), args, cube=True, location=(0.0, 0.0, 1.0), energy=100.0,
                    shadow_soft_size=0.0)
    # Sun of strength 3 tilted 30 degrees: E = 3·cos 30°.
    lamp_over_floor("SUN", 3.0 * math.cos(math.radians(30)), args, method="raycast", location=(0.0, 0.0, 1.0),
                    rotation=(math.radians(30), 0.0, 0.0), energy=3.0)

    # Spot of 100 W pointing down from 1 m: on its axis as bright as the point light.
    lamp_over_floor("SPOT", 100.0 / (4 * math.pi), args, location=(0.0, 0.0, 1.0), energy=100.0,
                    shadow_soft_size=0.0, spot_size=math.radians(60), spot_blend=0.3)
    # Square area light of 100 W, 0.5 m wide, 1 m over the centre facing down: Le = P/(4A),
    # E = Le·π·F with F the view factor of the square from the centre.
    side, height = 0.5, 1.0
    x = side / 2 / height
    f = 4 * (2 * x / math.sqrt(1 + x * x) * math.atan(x / math.sqrt(1 + x * x))) / (2 * math.pi)
    lamp_over_floor("AREA", 100.0 / (4 * side * side) * math.pi * f, args, method="analytic",
                    location=(0.0, 0.0, height), energy=100.0, shape="SQUARE", size=side)

    textured_floor(args)

    # A scene with nothing that emits: the package's error in Blender's report, no traceback.
    reset()
    floor_grid(0.5)
    try:
        result = bpy.ops.radiosity.bake()
        check(False, f"nothing emits: bake returned {result} without an error")
    except RuntimeError as e:
        message = str(e)
        check(message.startswith("Error: radiosity: ") and "Traceback" not in message,
              f"nothing emits: the package's error reported ({message.strip()})")

    registered = hasattr(bpy.types, "RADIOSITY_OT_bake") and "radiosity_bake" in bpy.types.Scene.bl_rna.properties
    bpy.ops.preferences.addon_disable(module="radiosity_bake")
    check(registered and not hasattr(bpy.types, "RADIOSITY_OT_bake")
          and "radiosity_bake" not in bpy.types.Scene.bl_rna.properties,
          "disabling the add-on unregisters the operator and the scene's settings")

    # The same square as an emissive mesh (Emission shader, strength 2): Le = 2, E = Le·π·F.
    lamp_over_floor("EMISSION", 2.0 * math.pi * f, args, method="analytic", location=(0.0, 0.0, height),
                    size=side, strength=2.0)

    if FAILURES:
        print(f"FAILED {len(FAILURES)} checks", flush=True)
        sys.exit(1)
    print("ALL PASSED", flush=True)


if __name__ == "__main__":
    main()
