"""Radiosity bake: diffuse global illumination of the scene by progressive-refinement radiosity
(the `radiosity` package), written on each mesh as a linear-radiance colour attribute.

Render properties ▸ Radiosity ▸ Bake radiosity, or Render ▸ Bake radiosity (F3 finds it);
from a script `bpy.ops.radiosity.bake(elements=10000, stop=0.001)`. How Blender's lights and
materials become radiometric units, and how well that agrees with Cycles: tools/blender/README.md.
"""

bl_info = {
    "name": "Radiosity bake",
    "author": "radiosity contributors",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties ▸ Render ▸ Radiosity; Render ▸ Bake radiosity",
    "description": "Bakes diffuse global illumination by radiosity into a colour attribute",
    "category": "Render",
}

if "operator" in locals():
    import importlib

    importlib.reload(convert)  # noqa: F821
    importlib.reload(extract)  # noqa: F821
    importlib.reload(onto)  # noqa: F821
    importlib.reload(operator)  # noqa: F821
else:
    from . import convert, extract, onto, operator  # noqa: F401


def register():
    operator.register()


def unregister():
    operator.unregister()
