"""Typed interface of the compiled module; `radiosity` re-exports every name here."""

from __future__ import annotations

import os
from typing import Callable, Literal, Sequence, TypedDict

import numpy as np
import numpy.typing as npt

__version__: str

Path = str | os.PathLike[str]
Vec3 = tuple[float, float, float] | Sequence[float] | npt.ArrayLike
StopReason = Literal["converged", "max-shots", "time-limit", "cancelled", "nothing-to-shoot"]

class RadiosityError(Exception):
    """A stage of the pipeline failed; the message is the library's (file, line, value)."""

class SceneError(RadiosityError):
    """The scene is bad input: a file that cannot be read or parsed, or a value out of range."""

def load(path: Path) -> Scene:
    """Loads a scene: a .json scene, an .obj file (with its .mtl) or a glTF 2.0 file."""

class Scene:
    """A checked scene, as loaded or built; reusable by any number of sessions."""

    @staticmethod
    def load(path: Path) -> Scene: ...
    @property
    def source(self) -> str:
        """The file it was loaded from, or the builder's name."""
    @property
    def warnings(self) -> list[str]:
        """What the loader accepted with a warning (odd but valid input)."""
    @property
    def object_names(self) -> list[str]: ...
    @property
    def n_polygons(self) -> int: ...
    @property
    def materials(self) -> list[dict[str, object]]:
        """Per material: name, reflectance, emission (radiance, W·sr⁻¹·m⁻²), two_sided."""
    @property
    def lights(self) -> list[dict[str, object]]:
        """Per light: name, kind ("point", "spot", "directional", "sky") and its parameters."""
    @property
    def camera(self) -> dict[str, object]:
        """position, target, up, fov_y (degrees), width, height."""

class SceneBuilder:
    """Builds a scene in code, through the same checks as the file loaders."""

    def __init__(self, name: str = "scene") -> None: ...
    def material(
        self,
        name: str,
        reflectance: Vec3 = (0.5, 0.5, 0.5),
        emission: Vec3 = (0.0, 0.0, 0.0),
        two_sided: bool = False,
    ) -> int:
        """Adds a material; returns its index. Emission is radiance Le, W·sr⁻¹·m⁻²."""
    def mesh(
        self,
        object: str,
        vertices: npt.ArrayLike,
        faces: npt.ArrayLike | Sequence[Sequence[int]],
        materials: int | npt.ArrayLike = 0,
        normals: npt.ArrayLike | None = None,
        uvs: npt.ArrayLike | None = None,
    ) -> None:
        """Adds polygons to `object`: vertices (n, 3); faces (m, k) indices or a list of
        index lists (polygons of any size, counter-clockwise seen from the front); one material
        for all or one per face (m,); optional per-vertex normals (n, 3) and uvs (n, 2, glTF's
        convention, v down)."""
    def polygon(self, object: str, vertices: npt.ArrayLike, material: int = 0) -> None: ...
    def point_light(self, name: str, position: Vec3, intensity: Vec3) -> None:
        """Radiant intensity I, W·sr⁻¹ per channel."""
    def spot_light(
        self,
        name: str,
        position: Vec3,
        direction: Vec3,
        intensity: Vec3,
        inner_angle: float,
        outer_angle: float,
    ) -> None:
        """Half-angles in degrees; intensity on the axis, W·sr⁻¹."""
    def directional_light(self, name: str, direction: Vec3, irradiance: Vec3) -> None:
        """direction of travel; irradiance E on a surface facing it, W·m⁻²."""
    def sky(self, name: str, radiance: Vec3, distribution: Literal["uniform", "cie-overcast"] = "uniform") -> None: ...
    def camera(
        self,
        position: Vec3,
        target: Vec3,
        up: Vec3 = (0.0, 1.0, 0.0),
        fov_y: float = 40.0,
        width: int = 512,
        height: int = 512,
    ) -> None: ...
    def build(self) -> Scene:
        """Checks the whole and returns the scene; the builder is spent."""

class Step:
    """One shot, as the progress callback sees it."""

    shots: int
    unshot_fraction: float
    elapsed: float
    rays: int

class BakedObject:
    """One scene object's display mesh with the solution at its vertices (arrays owned by
    numpy, not copied again)."""

    name: str
    vertices: np.ndarray  # (n, 3) float32, world space
    normals: np.ndarray  # (n, 3) float32
    triangles: np.ndarray  # (m, 3) uint32, counter-clockwise from the front
    radiance: np.ndarray  # (n, 3) float32, outgoing radiance L = B/π, linear
    radiosity: np.ndarray  # (n, 3) float64, B, W·m⁻²

class Elements(TypedDict):
    object: np.ndarray  # (e,) uint32 scene object index
    area: np.ndarray  # (e,) float64
    centroid: np.ndarray  # (e, 3) float32
    normal: np.ndarray  # (e, 3) float32
    reflectance: np.ndarray  # (e, 3) float32
    radiosity: np.ndarray  # (e, 3) float64
    radiance: np.ndarray  # (e, 3) float64

class Transfer:
    """The solution carried onto a mesh of the caller's (see Session.onto)."""

    values: np.ndarray  # (n, 3) float32, the quantity asked for
    radiance: np.ndarray  # (n, 3) float32
    relative_rms: float
    coverage: float

class Session:
    """A scene being solved. Settings default to the scene's own."""

    def __init__(
        self,
        scene: Scene | Path,
        *,
        method: Literal["hemicube", "ray-cast", "analytic"] | None = None,
        quality: Literal["draft", "default", "high"] | None = None,
        elements: int | None = None,
        patch_size: float | None = None,
        element_size: float | None = None,
        stop: float | None = None,
        max_shots: int | None = None,
        time_limit: float | None = None,
        seed: int | None = None,
        orientation: Literal["auto", "as-given", "two-sided"] | None = None,
        threads: int | None = None,
    ) -> None: ...
    def solve(self, progress: Callable[[Step], bool | None] | None = None) -> StopReason:
        """Shoots until a stop criterion holds, the callable returns False, or Ctrl-C (then
        KeyboardInterrupt is raised; the solution so far stays valid). The GIL is released."""
    def step(self) -> Step | None:
        """One shot; None when there was nothing to shoot or the stop already holds."""
    @property
    def shots(self) -> int: ...
    @property
    def unshot_fraction(self) -> float: ...
    @property
    def n_elements(self) -> int: ...
    @property
    def n_patches(self) -> int: ...
    def report(self) -> dict[str, object]:
        """The CLI's --report JSON, as a dict."""
    def objects(self) -> list[BakedObject]: ...
    def elements(self) -> Elements: ...
    def onto(
        self,
        object: str | int,
        vertices: npt.ArrayLike,
        triangles: npt.ArrayLike,
        quantity: Literal["radiance", "light"] = "radiance",
    ) -> Transfer:
        """The solution on a mesh of the caller's lying on scene object `object`: each vertex
        the area-weighted (hat function) mean over its triangles, as `bake --onto input`."""
    def bake(
        self,
        path: Path,
        *,
        onto: Literal["elements", "input"] = "elements",
        colours: Literal["auto", "radiance", "light"] = "auto",
        exposure: float | None = None,
        ascii: bool = False,
        lightmap: int | None = None,
        lightmap_texel: float | None = None,
        lightmap_png: bool = False,
    ) -> list[str]:
        """Writes the bake as `radiosity bake` does; returns the files written."""
    def render(
        self,
        path: Path | None = None,
        *,
        width: int | None = None,
        height: int | None = None,
        camera_position: Vec3 | None = None,
        camera_target: Vec3 | None = None,
        camera_up: Vec3 | None = None,
        fov_y: float | None = None,
        shading: Literal["flat", "gouraud"] = "gouraud",
        supersampling: int = 4,
        specular: bool = False,
        exposure: float | None = None,
        tonemap: str = "clamp",
    ) -> np.ndarray:
        """Renders from the scene's camera (as `radiosity render`); writes `path` (.exr or
        .png) if given; returns the linear radiance image (height, width, 3) float32."""
