"""Measures, with Cycles, how Blender's light units map to radiometric ones: the numbers behind
the add-on's conversions (radiosity_bake/convert.py), printed as one JSON line after "RESULT ":

    blender -b --factory-startup --python tools/blender/measure_lights.py

Each case lights a white Lambertian floor (Diffuse BSDF, ρ = 0.8, nothing else in the scene, a
black world) and renders, with an orthographic camera looking straight down at a 2 cm patch
under the light, a linear EXR. The pixels' mean radiance is compared with ρ·E/π, E being the
irradiance that the add-on's conversion of the same light predicts (closed forms: I·cosθ/d² for
point and spot lights, S·cosθ for the sun, L·π·F for an area light or an emissive polygon, F its
view factor from the patch). A ratio of 1 means the conversion is Cycles' own.
"""

import json
import math
import os
import sys
import tempfile

import bpy


def _convert():
    """The add-on's convert.py, loaded alone (the add-on's package needs numpy and bpy's UI)."""
    import importlib.util

    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "radiosity_bake", "convert.py")
    spec = importlib.util.spec_from_file_location("radiosity_bake_convert", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


convert = _convert()
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene_helpers import lamp  # noqa: E402

RHO = 0.8
SAMPLES = int(os.environ.get("MEASURE_SAMPLES", "256"))


def reset():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = SAMPLES
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.max_bounces = 0
    scene.cycles.light_sampling_threshold = 0.0
    scene.render.resolution_x = scene.render.resolution_y = 8
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    return scene


def floor(scene):
    """A 200 m white Lambertian floor at z = 0 facing +z, and a camera over its centre."""
    mesh = bpy.data.meshes.new("floor")
    s = 100.0
    mesh.from_pydata([(-s, -s, 0), (s, -s, 0), (s, s, 0), (-s, s, 0)], [], [(0, 1, 2, 3)])
    obj = bpy.data.objects.new("floor", mesh)
    scene.collection.objects.link(obj)
    mat = bpy.data.materials.new("white")
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    nodes.clear()
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (RHO, RHO, RHO, 1)
    diffuse.inputs["Roughness"].default_value = 0.0
    out = nodes.new("ShaderNodeOutputMaterial")
    mat.node_tree.links.new(diffuse.outputs[0], out.inputs["Surface"])
    mesh.materials.append(mat)
    camera(scene, 0.5, 0.02)


def camera(scene, height, width, looking_up=False):
    cam = bpy.data.cameras.new("cam")
    cam.type = "ORTHO"
    cam.ortho_scale = width
    cam.clip_start = 0.001
    obj = bpy.data.objects.new("cam", cam)
    obj.location = (0, 0, height)
    if looking_up:
        obj.rotation_euler = (math.pi, 0, 0)
    scene.collection.objects.link(obj)
    scene.camera = obj


def emissive_square(scene, size, height, shader):
    """A square facing down (−z) at `height`, emitting radiance 1 through `shader`."""
    mesh = bpy.data.meshes.new("lamp")
    h = size / 2
    # Clockwise seen from above: the normal points down, at the floor.
    mesh.from_pydata([(-h, -h, height), (-h, h, height), (h, h, height), (h, -h, height)], [], [(0, 1, 2, 3)])
    obj = bpy.data.objects.new("lamp", mesh)
    scene.collection.objects.link(obj)
    mat = bpy.data.materials.new("lamp")
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    if shader == "emission":
        nodes.clear()
        node = nodes.new("ShaderNodeEmission")
        node.inputs["Color"].default_value = (1, 1, 1, 1)
        node.inputs["Strength"].default_value = 1.0
        out = nodes.new("ShaderNodeOutputMaterial")
        mat.node_tree.links.new(node.outputs[0], out.inputs["Surface"])
    else:
        bsdf = nodes["Principled BSDF"]
        bsdf.inputs["Base Color"].default_value = (0, 0, 0, 1)
        bsdf.inputs["Specular"].default_value = 0.0
        bsdf.inputs["Emission"].default_value = (1, 1, 1, 1)
        bsdf.inputs["Emission Strength"].default_value = 1.0
    mesh.materials.append(mat)
    return obj


def render(scene):
    path = os.path.join(tempfile.mkdtemp(), "m.exr")
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(path)
    px = list(image.pixels)
    n = len(px) // 4
    return sum(px[4 * i] for i in range(n)) / n


def rect_view_factor(a, b, h):
    """View factor from a point to a parallel a × b rectangle centred above it at height h."""

    def corner(x, y):
        X, Y = x / h, y / h
        return (X / math.sqrt(1 + X * X) * math.atan(Y / math.sqrt(1 + X * X))
                + Y / math.sqrt(1 + Y * Y) * math.atan(X / math.sqrt(1 + Y * Y))) / (2 * math.pi)

    return 4 * corner(a / 2, b / 2)


def disk_view_factor(r, h):
    return r * r / (r * r + h * h)


def ellipse_view_factor(a, b, h, n=400):
    """View factor from a point to a parallel ellipse of semi-axes a, b centred above it at
    height h: (1/π)∫ h²/ρ⁴ dA by the midpoint rule in elliptic polar coordinates."""
    total = 0.0
    for i in range(n):
        r = (i + 0.5) / n
        for j in range(n):
            phi = 2 * math.pi * (j + 0.5) / n
            x, y = a * r * math.cos(phi), b * r * math.sin(phi)
            total += h * h / (x * x + y * y + h * h) ** 2 * a * b * r
    return total * (1.0 / n) * (2 * math.pi / n) / math.pi


def cycles_spot(theta, spot_size, blend):
    """Cycles 3.4's spot attenuation (kernel/light/spot.h): cos θ inside the cone, times a
    smoothstep over the blend band of the cosine."""
    c, cos_outer = math.cos(theta), math.cos(spot_size / 2)
    if c <= cos_outer:
        return 0.0
    smooth = (1 - cos_outer) * blend
    t = c - cos_outer
    if smooth > 0 and t < smooth:
        x = t / smooth
        return c * x * x * (3 - 2 * x)
    return c


def main():
    results = {}

    def record(name, measured, predicted_e):
        predicted = RHO * predicted_e / math.pi
        results[name] = {"measured": measured, "predicted": predicted, "ratio": measured / predicted}

    d = 2.0
    scene = reset()
    floor(scene)
    lamp("POINT", (0, 0, d), energy=100.0, shadow_soft_size=0.0)
    intensity = convert.point_intensity(100.0)
    record("point", render(scene), intensity / d**2)

    # Tilted: the floor's centre is at 30 degrees off the lamp's vertical.
    scene = reset()
    floor(scene)
    x = d * math.tan(math.radians(30))
    lamp("POINT", (x, 0, d), energy=100.0, shadow_soft_size=0.0)
    r2 = x * x + d * d
    record("point_30deg", render(scene), intensity * (d / math.sqrt(r2)) / r2)

    scene = reset()
    floor(scene)
    lamp("SPOT", (0, 0, d), energy=100.0, shadow_soft_size=0.0,
         spot_size=math.radians(60), spot_blend=0.0)
    record("spot_axis", render(scene), convert.spot_intensity(100.0) / d**2)

    scene = reset()
    floor(scene)
    lamp("SPOT", (0, 0, d), energy=100.0, shadow_soft_size=0.0,
         spot_size=math.radians(60), spot_blend=0.5)
    record("spot_axis_blend", render(scene), convert.spot_intensity(100.0) / d**2)

    # Off the axis (the patch 20 degrees off it): inside the cone, and in its blend.
    for blend, theta in ((0.0, 20.0), (0.5, 22.0), (0.5, 26.0)):
        scene = reset()
        floor(scene)
        x = d * math.tan(math.radians(theta))
        lamp("SPOT", (x, 0, d), energy=100.0, shadow_soft_size=0.0,
             spot_size=math.radians(60), spot_blend=blend)
        r2 = x * x + d * d
        inner, outer = convert.spot_angles(math.radians(60), blend)
        falloff = convert.spot_falloff(math.radians(theta), inner, outer)
        name = f"spot_{theta:g}deg_blend{blend:g}"
        e = convert.spot_intensity(100.0) * (d / math.sqrt(r2)) / r2
        record(name, render(scene), e * falloff)
        # Cycles' own spot profile, for comparison: cos θ times a smoothstep in the cosine.
        results[name]["cycles_model_ratio"] = results[name]["measured"] / (
            RHO * e * cycles_spot(math.radians(theta), math.radians(60), blend) / math.pi)

    scene = reset()
    floor(scene)
    lamp("SUN", (0, 0, d), rotation=(math.radians(30), 0, 0), energy=3.0, angle=0.0)
    record("sun_30deg", render(scene), convert.sun_irradiance(3.0) * math.cos(math.radians(30)))

    for shape, sx, sy in (("SQUARE", 0.5, 0.5), ("RECTANGLE", 0.8, 0.3), ("DISK", 0.5, 0.5), ("ELLIPSE", 0.8, 0.3)):
        scene = reset()
        floor(scene)
        lamp("AREA", (0, 0, 1.0), energy=100.0, shape=shape, size=sx, size_y=sy)
        radiance = convert.area_radiance(100.0, convert.area_light_area(shape, sx, sy))
        if shape in ("SQUARE", "RECTANGLE"):
            f = rect_view_factor(sx, sy if shape == "RECTANGLE" else sx, 1.0)
        elif shape == "DISK":
            f = disk_view_factor(sx / 2, 1.0)
        else:
            f = ellipse_view_factor(sx / 2, sy / 2, 1.0)
        record("area_" + shape.lower(), render(scene), radiance * math.pi * f)

    for shader in ("emission", "principled"):
        scene = reset()
        floor(scene)
        emissive_square(scene, 0.5, 1.0, shader)
        record("mesh_" + shader, render(scene), 1.0 * math.pi * rect_view_factor(0.5, 0.5, 1.0))

    # Seen directly: the camera under an emissive square of strength 1 reads its radiance.
    scene = reset()
    emissive_square(scene, 0.5, 1.0, "emission")
    camera(scene, 0.5, 0.02, looking_up=True)
    results["mesh_emission_seen"] = {"measured": render(scene), "predicted": 1.0}
    results["mesh_emission_seen"]["ratio"] = results["mesh_emission_seen"]["measured"]

    print("RESULT " + json.dumps({"samples": SAMPLES, "rho": RHO, "cases": results}))


main()
