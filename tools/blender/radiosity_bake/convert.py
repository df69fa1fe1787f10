"""Blender's light units and frame to radiosity's (pure functions, no bpy).

Our units: radiant intensity I (W·sr⁻¹) for point and spot lights, irradiance E (W·m⁻²) for
directional lights, emitted radiance Le (W·sr⁻¹·m⁻²) for surfaces. Each conversion below was
measured with Cycles (tools/blender/measure_lights.py; the figures are in tools/blender/README.md).
"""

import math

#: Blender's point and spot "watts" P give the radiant intensity I = P / (4π) W·sr⁻¹ (a spot
#: does not concentrate its power into its cone: on its axis it is as bright as a point light
#: of the same watts).
POINT_WATTS_PER_INTENSITY = 4.0 * math.pi

#: An area light of P "watts" over area A emits the radiance Le = P / (4·A), not the
#: radiometric P / (π·A): its radiant power is π/4 of its watts.
AREA_WATTS_PER_RADIANCE_AREA = 4.0


def to_y_up(v):
    """A point or direction of Blender's right-handed z-up world in our right-handed y-up
    one: (x, y, z) → (x, z, −y)."""
    return (v[0], v[2], -v[1])


def point_intensity(watts):
    """A point light's radiant intensity, W·sr⁻¹, from Blender's watts."""
    return watts / POINT_WATTS_PER_INTENSITY


def spot_intensity(watts):
    """A spot light's radiant intensity on its axis, W·sr⁻¹, from Blender's watts."""
    return watts / POINT_WATTS_PER_INTENSITY


def sun_irradiance(strength):
    """A sun's irradiance on a surface facing it, W·m⁻²: Blender's strength is that already."""
    return strength


def spot_angles(spot_size, spot_blend):
    """(inner, outer) half-angles in degrees from Blender's spot_size (the full cone angle,
    radians) and spot_blend: Cycles fades between cos(outer) and cos(outer) + blend·(1 −
    cos(outer)) (a smoothstep in the cosine), which our linear ramp in angle spans between
    the same two angles."""
    outer = spot_size / 2.0
    cos_outer = math.cos(outer)
    cos_inner = min(1.0, cos_outer + max(0.0, min(1.0, spot_blend)) * (1.0 - cos_outer))
    inner = math.acos(cos_inner)
    return math.degrees(inner), math.degrees(outer)


def spot_falloff(theta, inner_deg, outer_deg):
    """Our spot's falloff at `theta` radians off its axis: 1 within the inner half-angle, 0
    beyond the outer, linear in angle between."""
    inner, outer = math.radians(inner_deg), math.radians(outer_deg)
    if theta <= inner:
        return 1.0
    if theta >= outer:
        return 0.0
    return (outer - theta) / (outer - inner)


def area_light_area(shape, size, size_y):
    """The emitting area of an area light of Blender's `shape` with sides (or diameters)
    `size` and `size_y` (the latter for RECTANGLE and ELLIPSE only), before scaling."""
    if shape == "SQUARE":
        return size * size
    if shape == "RECTANGLE":
        return size * size_y
    if shape == "DISK":
        return math.pi * size * size / 4.0
    if shape == "ELLIPSE":
        return math.pi * size * size_y / 4.0
    raise ValueError(f"unknown area light shape {shape!r}")


def area_radiance(watts, area):
    """An area light's emitted radiance, W·sr⁻¹·m⁻², from Blender's watts and its area."""
    return watts / (AREA_WATTS_PER_RADIANCE_AREA * area)


def area_light_outline(shape, size, size_y, segments=32):
    """The outline of an area light in its own frame (z = 0), counter-clockwise seen from −z,
    the side it lights: a square or rectangle of four corners, a disk or ellipse as a regular
    polygon of `segments` corners whose area is the ellipse's (so the radiance times area, the
    power, is kept)."""
    if shape in ("SQUARE", "RECTANGLE"):
        hx = size / 2.0
        hy = (size_y if shape == "RECTANGLE" else size) / 2.0
        return [(-hx, -hy, 0.0), (-hx, hy, 0.0), (hx, hy, 0.0), (hx, -hy, 0.0)]
    if shape in ("DISK", "ELLIPSE"):
        ax = size / 2.0
        ay = (size_y if shape == "ELLIPSE" else size) / 2.0
        # A regular n-gon inscribed in the unit circle has area (n/2)·sin(2π/n); scale its
        # radius so that it covers π.
        scale = math.sqrt(math.pi / (segments / 2.0 * math.sin(2.0 * math.pi / segments)))
        points = []
        for i in range(segments):
            phi = -2.0 * math.pi * i / segments
            points.append((ax * scale * math.cos(phi), ay * scale * math.sin(phi), 0.0))
        return points
    raise ValueError(f"unknown area light shape {shape!r}")


def clamp_reflectance(rgb, limit=0.999):
    """Reflectance per channel in [0, limit]: ours must stay below 1."""
    return tuple(max(0.0, min(limit, float(c))) for c in rgb[:3])
