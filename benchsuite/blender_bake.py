"""Cycles vertex-colour bake, run inside Blender:

    blender -b --factory-startup --python benchsuite/blender_bake.py -- IN.json OUT.json \
        --samples 16,64 --seeds 1,2 --threads 2

IN.json (written by bench.py): positions (flat, metres), triangles (flat vertex indices),
face_material (index per triangle), materials [{reflectance, emission}], and optionally lights
[{position, intensity}] (point lights, intensity in W/sr as in our scenes). The mesh is built
with exactly these vertices (no merging), so vertex k of the bake is vertex k of our PLY.

Per material: a Diffuse BSDF with our reflectance plus an Emission shader of colour Ke and
strength 1 (Cycles' emission strength is radiance for mesh emitters); back faces are black and
emit nothing, as our surfaces and Mitsuba's are one-sided. The world is black. A point light is
a POINT lamp of radius 0 (a true point; Blender 3.4 has no soft falloff to turn off) and power
4*pi*I: Cycles' point lamp of power P has radiant intensity P/(4*pi), which
cycles_point_light.py checks against the closed form rho*I/(pi*h^2) below it.

Bake: type DIFFUSE, pass filter DIRECT + INDIRECT + COLOR, target VERTEX_COLORS into a float
colour attribute on the point domain. That is the reflected radiance rho*E/pi, the same as our
L = B/pi on non-emitters. Denoising off (Debian's build has no OpenImageDenoise and writes
zeros with it on), adaptive sampling off, 64 bounces of every kind that matters, no clamping,
light threshold 0.

OUT.json: {"blender": version, "runs": [{"samples", "seed", "seconds", "radiance": flat}]}.
"""

import json
import math
import sys
import time

import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
src, dst = argv[0], argv[1]
opts = dict(zip(argv[2::2], argv[3::2]))
samples = [int(s) for s in opts.get("--samples", "16").split(",")]
seeds = [int(s) for s in opts.get("--seeds", "1").split(",")]
threads = int(opts.get("--threads", "2"))

with open(src) as f:
    data = json.load(f)

# An empty scene: factory startup has a cube, a lamp and a camera, and a grey world.
for ob in list(bpy.data.objects):
    bpy.data.objects.remove(ob, do_unlink=True)
scene = bpy.context.scene
world = bpy.data.worlds.new("black")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Color"].default_value = (0, 0, 0, 1)
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
scene.world = world

pos = data["positions"]
tri = data["triangles"]
n_v, n_t = len(pos) // 3, len(tri) // 3
mesh = bpy.data.meshes.new("bake")
mesh.vertices.add(n_v)
mesh.vertices.foreach_set("co", pos)
mesh.loops.add(3 * n_t)
mesh.loops.foreach_set("vertex_index", tri)
mesh.polygons.add(n_t)
mesh.polygons.foreach_set("loop_start", list(range(0, 3 * n_t, 3)))
mesh.polygons.foreach_set("loop_total", [3] * n_t)
mesh.polygons.foreach_set("material_index", data["face_material"])
mesh.update(calc_edges=True)
mesh.validate()
assert len(mesh.vertices) == n_v, "Blender changed the vertex count"

for k, m in enumerate(data["materials"]):
    mat = bpy.data.materials.new(f"m{k}")
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    diffuse = nt.nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*m["reflectance"], 1)
    diffuse.inputs["Roughness"].default_value = 0.0
    front = diffuse
    if max(m["emission"]) > 0:
        emit = nt.nodes.new("ShaderNodeEmission")
        emit.inputs["Color"].default_value = (*m["emission"], 1)
        emit.inputs["Strength"].default_value = 1.0
        add = nt.nodes.new("ShaderNodeAddShader")
        nt.links.new(diffuse.outputs[0], add.inputs[0])
        nt.links.new(emit.outputs[0], add.inputs[1])
        front = add
    back = nt.nodes.new("ShaderNodeBsdfDiffuse")
    back.inputs["Color"].default_value = (0, 0, 0, 1)
    geo = nt.nodes.new("ShaderNodeNewGeometry")
    mix = nt.nodes.new("ShaderNodeMixShader")
    nt.links.new(geo.outputs["Backfacing"], mix.inputs["Fac"])
    nt.links.new(front.outputs[0], mix.inputs[1])
    nt.links.new(back.outputs[0], mix.inputs[2])
    nt.links.new(mix.outputs[0], out.inputs["Surface"])
    mesh.materials.append(mat)

for k, light in enumerate(data.get("lights", [])):
    intensity = light["intensity"]
    peak = max(intensity)
    lamp = bpy.data.lights.new(f"point{k}", "POINT")
    lamp.energy = 4 * math.pi * peak
    lamp.color = [i / peak for i in intensity] if peak > 0 else [0, 0, 0]
    lamp.shadow_soft_size = 0.0
    if hasattr(lamp, "use_soft_falloff"):  # Blender 4.0 on
        lamp.use_soft_falloff = False
    lamp_ob = bpy.data.objects.new(f"point{k}", lamp)
    lamp_ob.location = light["position"]
    scene.collection.objects.link(lamp_ob)

ob = bpy.data.objects.new("bake", mesh)
scene.collection.objects.link(ob)
attr = mesh.color_attributes.new("radiance", "FLOAT_COLOR", "POINT")
mesh.color_attributes.active_color = attr
bpy.context.view_layer.objects.active = ob
ob.select_set(True)

scene.render.engine = "CYCLES"
c = scene.cycles
c.device = "CPU"
c.use_denoising = False
c.use_adaptive_sampling = False
c.max_bounces = 64
c.diffuse_bounces = 64
c.glossy_bounces = 0
c.transmission_bounces = 0
c.volume_bounces = 0
c.transparent_max_bounces = 0
c.sample_clamp_direct = 0.0
c.sample_clamp_indirect = 0.0
c.light_sampling_threshold = 0.0
c.caustics_reflective = False
c.caustics_refractive = False
scene.render.threads_mode = "FIXED"
scene.render.threads = threads
scene.render.bake.target = "VERTEX_COLORS"

runs = []
for spp in samples:
    for seed in seeds:
        c.samples = spp
        c.seed = seed
        t = time.time()
        r = bpy.ops.object.bake(type="DIFFUSE", pass_filter={"DIRECT", "INDIRECT", "COLOR"},
                                target="VERTEX_COLORS")
        dt = time.time() - t
        col = [0.0] * (4 * n_v)
        attr.data.foreach_get("color", col)
        rad = [x for k, x in enumerate(col) if k % 4 != 3]
        print(f"cycles bake {spp} spp seed {seed}: {dt:.2f} s, {r}", flush=True)
        runs.append({"samples": spp, "seed": seed, "seconds": dt, "result": sorted(r), "radiance": rad})
        with open(dst, "w") as f:
            json.dump({"blender": bpy.app.version_string, "runs": runs}, f)
