"""Writes the solution onto each object's own mesh as a colour attribute, one value per loop.

The values come from `Session.onto` (each vertex the hat-function-weighted mean of the solution
over its triangles, as `radiosity bake --onto input`): corners that share a vertex and a split
normal (smooth shading) share a value; a sharp edge or a flat face keeps its own corners.
"""

import numpy as np

from .extract import is_mirrored, world_points


def corner_mesh(mesh, matrix_world):
    """(positions (c, 3) float32 in our frame, triangles (t, 3) of corner indices, corner of
    each loop (l,)) for an evaluated mesh."""
    n_loops = len(mesh.loops)
    loop_vertex = np.empty(n_loops, dtype=np.int64)
    mesh.loops.foreach_get("vertex_index", loop_vertex)
    if hasattr(mesh, "calc_normals_split"):
        mesh.calc_normals_split()
    normals = np.empty(3 * n_loops, dtype=np.float32)
    mesh.loops.foreach_get("normal", normals)
    quantised = np.round(normals.reshape(-1, 3) * 1e4).astype(np.int64)
    keys = np.column_stack([loop_vertex, quantised])
    unique, loop_corner = np.unique(keys, axis=0, return_inverse=True)
    loop_corner = loop_corner.reshape(-1)
    co = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    world = world_points(matrix_world, co.reshape(-1, 3).astype(np.float64))
    positions = world[unique[:, 0]].astype(np.float32)
    mesh.calc_loop_triangles()
    tri_loops = np.empty(3 * len(mesh.loop_triangles), dtype=np.int64)
    mesh.loop_triangles.foreach_get("loops", tri_loops)
    triangles = loop_corner[tri_loops.reshape(-1, 3)]
    if is_mirrored(matrix_world):
        triangles = triangles[:, ::-1]
    return positions, np.ascontiguousarray(triangles, dtype=np.uint32), loop_corner


def write_attribute(mesh, name, loop_values):
    """Sets the FLOAT_COLOR corner attribute `name` of `mesh` (made, or remade if it has
    another type or domain) to `loop_values` (l, 3), alpha 1."""
    attr = mesh.color_attributes.get(name)
    if attr is not None and (attr.data_type != "FLOAT_COLOR" or attr.domain != "CORNER"):
        mesh.color_attributes.remove(attr)
        attr = None
    if attr is None:
        attr = mesh.color_attributes.new(name, "FLOAT_COLOR", "CORNER")
    rgba = np.ones((len(loop_values), 4), dtype=np.float32)
    rgba[:, :3] = loop_values
    attr.data.foreach_set("color", rgba.reshape(-1))
    mesh.update()


def prepare_object(obj, depsgraph):
    """The corners of `obj`'s evaluated mesh, as solved: (positions, triangles, loop corners),
    or a warning string when its loops do not match the original's (modifiers that change the
    topology)."""
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        if len(mesh.loops) != len(obj.data.loops):
            return (f"object '{obj.name}': its modifiers change the topology ({len(obj.data.loops)} "
                    f"loops, {len(mesh.loops)} evaluated): nothing written")
        return corner_mesh(mesh, evaluated.matrix_world)
    finally:
        evaluated.to_mesh_clear()


def write_object(session, obj, prepared, name):
    """Carries the solution onto `obj`'s own mesh through the corners `prepare_object` made
    when the scene was read; returns (relative_rms, coverage), or a warning string when the
    mesh no longer has those loops."""
    positions, triangles, loop_corner = prepared
    if len(obj.data.loops) != len(loop_corner):
        return f"object '{obj.name}': its mesh changed while solving: nothing written"
    transfer = session.onto(obj.name, positions, triangles)
    values = np.asarray(transfer.values, dtype=np.float32)
    write_attribute(obj.data, name, values[loop_corner])
    return transfer.relative_rms, transfer.coverage
