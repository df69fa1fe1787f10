"""Diffuse global illumination by progressive-refinement radiosity.

Load a scene (``radiosity.load``) or build one from numpy arrays (``radiosity.SceneBuilder``),
solve it in a ``radiosity.Session``, and read the light back as numpy arrays, as the report
``radiosity bake --report`` writes, or as the bakes and images the command line writes.

Units: emission is radiance Le (W·sr⁻¹·m⁻²); results are outgoing radiance L = B/π and
radiosity B (W·m⁻²), linear RGB. Right-handed, y up; fronts wind counter-clockwise.
"""

from ._radiosity import (
    BakedObject,
    RadiosityError,
    RadiosityWarning,
    Scene,
    SceneBuilder,
    SceneError,
    Session,
    Step,
    Transfer,
    __version__,
    load,
    relight,
)

__all__ = [
    "BakedObject",
    "RadiosityError",
    "RadiosityWarning",
    "Scene",
    "SceneBuilder",
    "SceneError",
    "Session",
    "Step",
    "Transfer",
    "__version__",
    "load",
    "relight",
]
