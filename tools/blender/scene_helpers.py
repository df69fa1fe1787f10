"""Small helpers that the Blender test and measurement scripts share (run inside Blender)."""

import bpy


def lamp(kind, location, rotation=(0.0, 0.0, 0.0), collection=None, **attrs):
    """A light object of `kind` (POINT, SPOT, SUN, AREA) with the light attributes `attrs`,
    linked to `collection` (the scene's by default)."""
    data = bpy.data.lights.new(kind.lower(), kind)
    for k, v in attrs.items():
        setattr(data, k, v)
    obj = bpy.data.objects.new(kind.lower(), data)
    obj.location = location
    obj.rotation_euler = rotation
    (collection or bpy.context.scene.collection).objects.link(obj)
    return obj
