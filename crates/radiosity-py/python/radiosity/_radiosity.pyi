"""Typed interface of the compiled module; `radiosity` re-exports every name here."""

from __future__ import annotations

import os
from typing import Callable, Literal, Sequence, TypedDict, final, type_check_only

import numpy as np
import numpy.typing as npt

__version__: str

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

_Path = str | os.PathLike[str]
_Vec3 = tuple[float, float, float] | Sequence[float] | npt.ArrayLike
_StopReason = Literal["converged", "max-shots", "time-limit", "cancelled", "nothing-to-shoot"]

class RadiosityError(Exception):
    """A stage of the pipeline failed; the message is the library's (file, line, value)."""

class RadiosityWarning(UserWarning):
    """Odd but valid input the library accepted (a texture it could not read, faces of zero
    area, ...): issued by `load` and `SceneBuilder.build`, once per message."""

class SceneError(RadiosityError):
    """The scene is bad input: a file that cannot be read or parsed, or a value out of range."""

def load(path: _Path) -> Scene:
    """Loads a scene: a .json scene, an .obj file (with its .mtl) or a glTF 2.0 file."""

def relight(
    baked: _Path,
    out: _Path,
    scales: dict[str, float | tuple[float, float, float]],
    report: _Path | None = None,
    exposure: float | Literal["auto", "baked"] | None = None,
) -> dict[str, object]:
    """Relights a layered bake (.glb or .ply written by `bake` with two or more light groups)
    into `out` without solving again, as `radiosity relight` does: each group's layer times its
    scale (groups not named keep 1); returns the report, `{"objects": [...], "relight": {...}}`."""

@final
class Scene:
    """A checked scene, as loaded or built; reusable by any number of sessions."""

    @staticmethod
    def load(path: _Path) -> Scene: ...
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
        """Per material: name, reflectance, emission (radiance, W·sr⁻¹·m⁻²), two_sided, group."""
    @property
    def groups(self) -> list[str]:
        """The light groups a solve keeps as layers, in layer order (empty for fewer than two)."""
    @property
    def lights(self) -> list[dict[str, object]]:
        """Per light: name, kind ("point", "spot", "directional", "sky"), its parameters and
        group (None: its own, under its name)."""
    @property
    def camera(self) -> dict[str, object]:
        """position, target, up, fov_y (degrees), width, height."""

@final
class SceneBuilder:
    """Builds a scene in code, through the same checks as the file loaders."""

    def __new__(cls, name: str = "scene") -> SceneBuilder: ...
    def material(
        self,
        name: str,
        reflectance: _Vec3 | None = None,
        emission: _Vec3 | None = None,
        two_sided: bool = False,
        reflectance_texture: _Path | npt.ArrayLike | None = None,
        emission_texture: _Path | npt.ArrayLike | None = None,
        group: str | None = None,
    ) -> int:
        """Adds a material; returns its index. Reflectance defaults to 0.5 grey (to just below
        1 with a texture), emission (radiance Le, W·sr⁻¹·m⁻²) to none. A texture (an image
        file's path, or an (h, w, 3 or 4) array: uint8 sRGB-encoded, float linear; row 0 at the
        top) multiplies its factor, read through the mesh's uvs."""
    def mesh(
        self,
        object: str,
        vertices: npt.ArrayLike,
        faces: npt.ArrayLike | Sequence[Sequence[int]],
        materials: int | npt.ArrayLike | None = None,
        normals: npt.ArrayLike | None = None,
        uvs: npt.ArrayLike | None = None,
    ) -> None:
        """Adds polygons to `object`: vertices (n, 3); faces (m, k) indices or a list of
        index lists (polygons of any size, counter-clockwise seen from the front); one material
        for all or one per face (m,); optional per-vertex normals (n, 3) and uvs (n, 2, glTF's
        convention, v down)."""
    def polygon(self, object: str, vertices: npt.ArrayLike, material: int = 0) -> None: ...
    def point_light(self, name: str, position: _Vec3, intensity: _Vec3, group: str | None = None) -> None:
        """Radiant intensity I, W·sr⁻¹ per channel."""
    def spot_light(
        self,
        name: str,
        position: _Vec3,
        direction: _Vec3,
        intensity: _Vec3,
        inner_angle: float,
        outer_angle: float,
        group: str | None = None,
    ) -> None:
        """Half-angles in degrees; intensity on the axis, W·sr⁻¹."""
    def directional_light(self, name: str, direction: _Vec3, irradiance: _Vec3, group: str | None = None) -> None:
        """direction of travel; irradiance E on a surface facing it, W·m⁻²."""
    def sky(
        self,
        name: str,
        radiance: _Vec3,
        distribution: Literal["uniform", "cie-overcast"] = "uniform",
        group: str | None = None,
    ) -> None: ...
    def camera(
        self,
        position: _Vec3,
        target: _Vec3,
        up: _Vec3 | None = None,
        fov_y: float = 45.0,
        width: int = 512,
        height: int = 512,
    ) -> None: ...
    def build(self) -> Scene:
        """Checks the whole and returns the scene; the builder is spent."""

@final
class Step:
    """One shot, as the progress callback sees it."""

    shots: int
    unshot_fraction: float
    elapsed: float
    rays: int

@final
class BakedObject:
    """One scene object's display mesh with the solution at its vertices (arrays owned by
    numpy, not copied again)."""

    name: str
    vertices: np.ndarray  # (n, 3) float32, world space
    normals: np.ndarray  # (n, 3) float32
    triangles: np.ndarray  # (m, 3) uint32, counter-clockwise from the front
    radiance: np.ndarray  # (n, 3) float32, outgoing radiance L = B/π, linear
    radiosity: np.ndarray  # (n, 3) float32, B = π·L, W·m⁻²
    radiance_groups: dict[str, np.ndarray]  # group → (n, 3) float32 share of radiance

@type_check_only
class _Elements(TypedDict):
    object: np.ndarray  # (e,) uint32 scene object index
    area: np.ndarray  # (e,) float64
    centroid: np.ndarray  # (e, 3) float32
    normal: np.ndarray  # (e, 3) float32
    reflectance: np.ndarray  # (e, 3) float32
    radiosity: np.ndarray  # (e, 3) float64
    radiance: np.ndarray  # (e, 3) float64

@final
class Transfer:
    """The solution carried onto a mesh of the caller's (see Session.onto)."""

    values: np.ndarray  # (n, 3) float32, the quantity asked for
    radiance: np.ndarray  # (n, 3) float32
    relative_rms: float
    coverage: float

@final
class Session:
    """A scene being solved. Settings default to the scene's own."""

    def __new__(
        cls,
        scene: Scene | _Path,
        *,
        method: Literal["hemicube", "raycast", "analytic"] | None = None,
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
        groups: Literal["auto", "lights", "all"] | None = None,
    ) -> Session:
        """`groups`: how emitters form light groups, kept as layers when two or more:
        "lights" (each light its own or its "group", the emissive materials one), "all"
        (one group, no layers) or "auto" ("lights" if any light or material names a group,
        else "all"); default the scene's."""
    def solve(self, progress: Callable[[Step], bool | None] | None = None) -> _StopReason:
        """Shoots until a stop criterion holds, the callable returns False, or Ctrl-C (then
        KeyboardInterrupt is raised; the solution so far stays valid). The GIL is released
        while shooting; the callable runs on the calling thread, once per shot, and cannot use
        the session (it is busy). `max_shots` and `time_limit` count each call afresh."""
    def step(self) -> Step | None:
        """One shot; None when the unshot fraction is already below `stop` or nothing is left
        to shoot (`max_shots` and `time_limit` bound `solve` calls, not steps)."""
    @property
    def scene(self) -> Scene:
        """The scene as given to the session (before orientation and meshing)."""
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
    def elements(self) -> _Elements: ...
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
        path: _Path,
        *,
        onto: Literal["elements", "input"] = "elements",
        colours: Literal["auto", "radiance", "light"] = "auto",
        exposure: float | None = None,
        ascii: bool = False,
        lightmap: int | None = None,
        lightmap_texel: float | None = None,
        lightmap_png: bool = False,
        lightmap_material: Literal["unlit", "moz"] = "unlit",
    ) -> list[str]:
        """Writes the bake as `radiosity bake` does (the keywords are its flags); returns the
        files written."""
    def render(
        self,
        path: _Path | None = None,
        *,
        width: int | None = None,
        height: int | None = None,
        camera_position: _Vec3 | None = None,
        camera_target: _Vec3 | None = None,
        camera_up: _Vec3 | None = None,
        fov_y: float | None = None,
        shading: Literal["constant", "flat", "gouraud", "wireframe"] = "gouraud",
        supersampling: int = 4,
        specular: bool = False,
        exposure: float | None = None,
        tonemap: Literal["clamp", "reinhard", "aces"] = "clamp",
    ) -> np.ndarray:
        """Renders from the scene's camera (as `radiosity render`); writes `path` (.exr or
        .png) if given; returns the linear radiance image (height, width, 3) float32."""
