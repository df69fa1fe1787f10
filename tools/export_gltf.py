"""Exports an OBJ/MTL scene to glTF 2.0 with Blender's own importer and exporter, for tests that
compare our glTF reading with our OBJ reading of the same surfaces.

    blender -b --factory-startup --python tools/export_gltf.py -- IN.obj OUT.glb

OUT's extension picks the form: .glb (binary), .gltf (one JSON file, buffers as data URIs).
The OBJ is read as y up (Blender turns it z up), and the glTF exporter turns it back y up: the
nodes carry that rotation, as Blender's glTF files do. Materials are written one-sided
(backface culling on), as OBJ faces are; MTL Ke comes through as emissiveFactor times
KHR_materials_emissive_strength. Blender 3.4's exporter needs numpy, which its Python may lack:
NUMPY_SITE names a site-packages folder of the same Python version that has it.
"""

import os
import sys

sys.path.append(
    os.environ.get("NUMPY_SITE", "/root/.pyenv/versions/3.11.7/lib/python3.11/site-packages")
)
import numpy  # noqa: E402
import numpy.ma  # noqa: E402,F401  (before the alias below, which numpy.ma trips on)

numpy.bool = bool  # Blender 3.4's exporter still spells numpy's bool this way.

import bpy  # noqa: E402


def main():
    source, target = sys.argv[sys.argv.index("--") + 1 :]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.obj_import(filepath=source, forward_axis="NEGATIVE_Z", up_axis="Y")
    for material in bpy.data.materials:
        material.use_backface_culling = True
    form = "GLB" if target.endswith(".glb") else "GLTF_EMBEDDED"
    bpy.ops.export_scene.gltf(
        filepath=target,
        export_format=form,
        export_yup=True,
        export_cameras=False,
        export_lights=False,
    )


main()
