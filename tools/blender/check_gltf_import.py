"""Imports a .glb with Blender's own glTF importer and prints what it made, as one JSON line
after "RESULT ", for tests that check our files open in Blender as meant:

    blender -b --factory-startup --python tools/blender/check_gltf_import.py -- FILE.glb

Per mesh object: its UV maps, and per material the images its nodes read and the UV maps its
UV Map nodes name. Debian's Blender 3.4 runs its importer under Debian's numpy, which needs
`numpy.bool` set first; NUMPY_SITE names a site-packages folder to take numpy from if
Blender's Python lacks it.
"""

import json
import os
import sys

if os.environ.get("NUMPY_SITE"):
    sys.path.append(os.environ["NUMPY_SITE"])
import numpy  # noqa: E402

numpy.bool = bool
import bpy  # noqa: E402

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=sys.argv[-1])
objects = []
for o in bpy.context.scene.objects:
    if o.type != "MESH":
        continue
    materials = []
    for slot in o.material_slots:
        m = slot.material
        if m is None or m.node_tree is None:
            continue
        nodes = m.node_tree.nodes
        materials.append({
            "name": m.name,
            "images": [n.image.name for n in nodes if n.bl_idname == "ShaderNodeTexImage" and n.image],
            "uv_maps": [n.uv_map for n in nodes if n.bl_idname == "ShaderNodeUVMap"],
        })
    objects.append({
        "name": o.name,
        "uv_layers": [layer.name for layer in o.data.uv_layers],
        "materials": materials,
    })
print("RESULT " + json.dumps({"objects": objects, "images": [i.name for i in bpy.data.images]}))
