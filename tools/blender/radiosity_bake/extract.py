"""Reads a Blender scene (evaluated: modifiers applied, world space) into a radiosity scene.

Blender is right-handed with z up; radiosity is right-handed with y up: every point and
direction goes through `convert.to_y_up`, a rotation, so windings and fronts are kept.
"""

import math

import numpy as np

from . import convert

DEFAULT_GREY = (0.8, 0.8, 0.8)

#: Blender's rotation of z-up world coordinates into ours, as a matrix: (x, y, z) → (x, z, −y).
Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def world_points(matrix_world, local):
    """(n, 3) local coordinates → (n, 3) float64 world coordinates in our y-up frame."""
    m = np.array(matrix_world, dtype=np.float64)
    world = local @ m[:3, :3].T + m[:3, 3]
    return world @ Y_UP.T


def world_direction(matrix_world, local=(0.0, 0.0, -1.0)):
    """A local direction (a lamp's −z by default) in our frame, normalised."""
    m = np.array(matrix_world, dtype=np.float64)
    d = Y_UP @ (m[:3, :3] @ np.asarray(local, dtype=np.float64))
    n = np.linalg.norm(d)
    return tuple(float(c) for c in (d / n if n > 0 else d))


def _rgb(values):
    return tuple(float(c) for c in values)


def is_mirrored(matrix_world):
    """Whether the object's transform turns space inside out (a negative scale): its faces
    then wind the other way in world space while Blender keeps their fronts outward."""
    m = np.array(matrix_world, dtype=np.float64)
    return np.linalg.det(m[:3, :3]) < 0


def is_visible(obj, view_layer):
    """An object the render would show: visible in the view layer and not hidden from it."""
    return not obj.hide_render and obj.visible_get(view_layer=view_layer)


def _surface_shader(material):
    """The shader node feeding the active Material Output's Surface, or None."""
    tree = material.node_tree
    if not material.use_nodes or tree is None:
        return None
    outputs = [n for n in tree.nodes if n.bl_idname == "ShaderNodeOutputMaterial"]
    active = [n for n in outputs if n.is_active_output] or outputs
    for out in active:
        socket = out.inputs.get("Surface")
        if socket is not None and socket.is_linked:
            return socket.links[0].from_node
    return None


def _colour(node, name, warnings, material, what):
    socket = node.inputs.get(name)
    if socket is None:
        return (0.0, 0.0, 0.0)
    if socket.is_linked:
        warnings.append(f"material '{material.name}': {what} is linked to a node (a texture?); "
                        "its default value is used")
    return tuple(float(c) for c in socket.default_value[:3])


def _value(node, name, warnings, material, what):
    socket = node.inputs.get(name)
    if socket is None:
        return 0.0
    if socket.is_linked:
        warnings.append(f"material '{material.name}': {what} is linked to a node; its default value is used")
    return float(socket.default_value)


def _srgb_decode(c):
    """sRGB-encoded values in [0, 1] to linear (IEC 61966-2-1)."""
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def base_colour_texture(material, warnings):
    """The image a Principled BSDF's Base Color reads directly through an Image Texture node
    (its UV map the mesh's active render one), as an (h, w, 3) float32 array of linear
    values, row 0 at the top; None if there is none or it cannot be read (with a warning)."""
    node = _surface_shader(material) if material is not None else None
    if node is None or node.bl_idname != "ShaderNodeBsdfPrincipled":
        return None
    socket = node.inputs.get("Base Color")
    if socket is None or not socket.is_linked:
        return None
    source = socket.links[0].from_node
    if source.bl_idname != "ShaderNodeTexImage" or source.image is None:
        return None
    if source.inputs["Vector"].is_linked:
        warnings.append(f"material '{material.name}': its image's coordinates come from a node; "
                        "the active UV map is used")
    image = source.image
    width, height = image.size
    if width == 0 or height == 0 or image.channels < 3:
        warnings.append(f"material '{material.name}': image '{image.name}' has no colour pixels; "
                        "its Base Color's default value is used")
        return None
    pixels = np.empty(width * height * image.channels, dtype=np.float32)
    image.pixels.foreach_get(pixels)
    rgb = pixels.reshape(height, width, image.channels)[::-1, :, :3]
    # 8-bit images hold their colour space's encoded values; float ones are linear.
    if not image.is_float and image.colorspace_settings.name == "sRGB":
        rgb = _srgb_decode(rgb.astype(np.float64))
    return np.ascontiguousarray(np.clip(rgb, 0.0, None), dtype=np.float32)


def material_values(material, warnings):
    """(reflectance, emission radiance) of a Blender material: a Principled BSDF's Base Color
    and Emission × Emission Strength, an Emission shader's Color × Strength (reflecting
    nothing), a Diffuse BSDF's Color; anything else its viewport colour, with a warning."""
    if material is None:
        return DEFAULT_GREY, (0.0, 0.0, 0.0)
    node = _surface_shader(material)
    kind = node.bl_idname if node is not None else None
    if kind == "ShaderNodeBsdfPrincipled":
        socket = node.inputs.get("Base Color")
        textured = socket is not None and socket.is_linked and \
            socket.links[0].from_node.bl_idname == "ShaderNodeTexImage"
        # A Base Color read from an image (SceneReader.material takes it) reflects its texels.
        base = (1.0, 1.0, 1.0) if textured else _colour(node, "Base Color", warnings, material, "Base Color")
        # Blender 4 renamed the input "Emission Color".
        name = "Emission Color" if node.inputs.get("Emission Color") is not None else "Emission"
        emission = _colour(node, name, warnings, material, "Emission")
        strength = _value(node, "Emission Strength", warnings, material, "Emission Strength")
        return base, tuple(c * strength for c in emission)
    if kind == "ShaderNodeEmission":
        colour = _colour(node, "Color", warnings, material, "Color")
        strength = _value(node, "Strength", warnings, material, "Strength")
        return (0.0, 0.0, 0.0), tuple(c * strength for c in colour)
    if kind == "ShaderNodeBsdfDiffuse":
        return _colour(node, "Color", warnings, material, "Color"), (0.0, 0.0, 0.0)
    if node is not None:
        warnings.append(f"material '{material.name}': shader '{node.name}' ({kind}) is not read; "
                        "its viewport colour is used as reflectance")
    return tuple(float(c) for c in material.diffuse_color[:3]), (0.0, 0.0, 0.0)


class SceneReader:
    """Collects materials, meshes and lights into a `radiosity.SceneBuilder`, remembering what
    it could not read as warnings."""

    def __init__(self, radiosity, name):
        self.builder = radiosity.SceneBuilder(name)
        self.warnings = []
        self.materials = {}
        self.textured = set()
        self.objects = []

    def material(self, material):
        key = material.name if material is not None else None
        if key not in self.materials:
            reflectance, emission = material_values(material, self.warnings)
            clamped = convert.clamp_reflectance(reflectance)
            if material is not None and any(abs(a - b) > 1e-6 for a, b in zip(clamped, reflectance)):
                self.warnings.append(f"material '{material.name}': reflectance {reflectance} clamped "
                                     f"to {clamped} (ours must be in [0, 1))")
            emission = tuple(max(0.0, c) for c in emission)
            name = material.name if material is not None else "default grey"
            texture = base_colour_texture(material, self.warnings)
            self.materials[key] = self.builder.material(name, clamped, emission, False,
                                                        reflectance_texture=texture)
            if texture is not None:
                self.textured.add(self.materials[key])
        return self.materials[key]

    def mesh_object(self, obj, depsgraph):
        """Adds an evaluated mesh object; returns the polygon count added."""
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        try:
            n_vertices, n_loops, n_polys = len(mesh.vertices), len(mesh.loops), len(mesh.polygons)
            if n_polys == 0:
                return 0
            co = np.empty(3 * n_vertices, dtype=np.float32)
            mesh.vertices.foreach_get("co", co)
            vertices = world_points(evaluated.matrix_world, co.reshape(-1, 3).astype(np.float64))
            loop_vertex = np.empty(n_loops, dtype=np.int64)
            mesh.loops.foreach_get("vertex_index", loop_vertex)
            starts = np.empty(n_polys, dtype=np.int64)
            totals = np.empty(n_polys, dtype=np.int64)
            slots = np.empty(n_polys, dtype=np.int64)
            mesh.polygons.foreach_get("loop_start", starts)
            mesh.polygons.foreach_get("loop_total", totals)
            mesh.polygons.foreach_get("material_index", slots)
            mirrored = is_mirrored(evaluated.matrix_world)
            slot_ids = [self.material(s.material) for s in evaluated.material_slots] or [self.material(None)]
            ids = np.array(slot_ids, dtype=np.int64)[np.clip(slots, 0, len(slot_ids) - 1)]
            uv_layer = mesh.uv_layers.active
            for layer in mesh.uv_layers:
                if layer.active_render:
                    uv_layer = layer
            if uv_layer is not None and self.textured.intersection(ids.tolist()):
                # A texture reads the active render UV map, which lives on face corners: one
                # vertex per corner (the scene keeps each polygon's own corners anyway), v
                # turned to glTF's convention (down from the image's top row).
                uv = np.empty(2 * n_loops, dtype=np.float32)
                uv_layer.data.foreach_get("uv", uv)
                uv = uv.reshape(-1, 2).astype(np.float64)
                uv[:, 1] = 1.0 - uv[:, 1]
                faces = [list(range(s, s + t)) for s, t in zip(starts, totals)]
                if mirrored:
                    faces = [f[::-1] for f in faces]
                self.builder.mesh(obj.name, vertices[loop_vertex].astype(np.float32), faces, ids, uvs=uv)
                self.objects.append(obj.name)
                return n_polys
            if np.all(totals == totals[0]):
                faces = loop_vertex.reshape(n_polys, int(totals[0]))
                if mirrored:
                    faces = faces[:, ::-1]
                faces = np.ascontiguousarray(faces)
            else:
                faces = [loop_vertex[s:s + t].tolist() for s, t in zip(starts, totals)]
                if mirrored:
                    faces = [f[::-1] for f in faces]
            self.builder.mesh(obj.name, vertices.astype(np.float32), faces, ids)
            self.objects.append(obj.name)
            return n_polys
        finally:
            evaluated.to_mesh_clear()

    def light(self, obj):
        """Adds a point, spot, sun or area light (its colour × energy)."""
        lamp = obj.data
        m = obj.matrix_world
        colour = np.array(lamp.color[:3], dtype=np.float64) * float(lamp.energy)
        position = tuple(float(c) for c in world_points(m, np.zeros((1, 3)))[0])
        direction = world_direction(m)
        if lamp.type == "POINT":
            if lamp.shadow_soft_size > 0:
                self.warnings.append(f"light '{obj.name}': radius {lamp.shadow_soft_size:g} is "
                                     "treated as a point")
            self.builder.point_light(obj.name, position, _rgb(convert.point_intensity(colour)))
        elif lamp.type == "SPOT":
            inner, outer = convert.spot_angles(lamp.spot_size, lamp.spot_blend)
            self.builder.spot_light(obj.name, position, direction, _rgb(convert.spot_intensity(colour)),
                                    inner, outer)
        elif lamp.type == "SUN":
            self.builder.directional_light(obj.name, direction, _rgb(convert.sun_irradiance(colour)))
        elif lamp.type == "AREA":
            self.area_light(obj, colour)
        else:
            self.warnings.append(f"light '{obj.name}': type {lamp.type} is not read")

    def area_light(self, obj, colour):
        """An area light as a one-sided emissive polygon facing the lamp's −z, its radiance
        from its watts over its area in the world (the object's scale included)."""
        lamp = obj.data
        outline = np.array(convert.area_light_outline(lamp.shape, lamp.size, lamp.size_y), dtype=np.float64)
        points = world_points(obj.matrix_world, outline)
        if is_mirrored(obj.matrix_world):
            points = points[::-1]
        area = 0.5 * np.linalg.norm(np.sum(np.cross(points, np.roll(points, -1, axis=0)), axis=0))
        if not area > 0:
            self.warnings.append(f"light '{obj.name}': area light of zero size skipped")
            return
        radiance = _rgb(convert.area_radiance(colour, area))
        material = self.builder.material(f"{obj.name} (area light)", (0.0, 0.0, 0.0), radiance, False)
        self.builder.polygon(obj.name, points.astype(np.float32), material)
        self.objects.append(obj.name)

    def camera(self, scene):
        cam = scene.camera
        if cam is None or cam.type != "CAMERA" or cam.data.type != "PERSP":
            return
        m = cam.matrix_world
        position = tuple(float(c) for c in world_points(m, np.zeros((1, 3)))[0])
        forward = world_direction(m)
        up = world_direction(m, (0.0, 1.0, 0.0))
        r = scene.render
        width = max(1, int(r.resolution_x * r.resolution_percentage / 100))
        height = max(1, int(r.resolution_y * r.resolution_percentage / 100))
        fit = cam.data.sensor_fit
        horizontal = fit == "HORIZONTAL" or (fit == "AUTO" and width >= height)
        half = math.tan(cam.data.angle / 2.0)
        fov_y = 2.0 * math.atan(half * height / width) if horizontal else 2.0 * math.atan(half)
        target = tuple(p + f for p, f in zip(position, forward))
        self.builder.camera(position, target, up, math.degrees(fov_y), width, height)


def read_scene(radiosity, context):
    """The scene's visible mesh objects and lights as a `radiosity.Scene`; returns (scene,
    names of the mesh objects added, warnings)."""
    scene = context.scene
    view_layer = context.view_layer
    depsgraph = context.evaluated_depsgraph_get()
    reader = SceneReader(radiosity, scene.name)
    meshes = []
    for obj in scene.objects:
        if not is_visible(obj, view_layer):
            continue
        if obj.type == "MESH":
            if reader.mesh_object(obj, depsgraph):
                meshes.append(obj)
        elif obj.type == "LIGHT":
            reader.light(obj)
    world = scene.world
    if world is not None and world.use_nodes:
        background = world.node_tree.nodes.get("Background")
        if background is not None:
            strength = background.inputs["Strength"].default_value
            colour = background.inputs["Color"].default_value
            if strength * max(colour[:3]) > 0:
                reader.warnings.append("the world's background light is not read")
    reader.camera(scene)
    return reader.builder.build(), meshes, reader.warnings
