"""Type stubs of phong's extension module (re-exported by ``phong``)."""

from os import PathLike
from typing import Any, Literal, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
TERMS: list[str]
OUTPUTS: list[str]

Path = Union[str, "PathLike[str]"]
Colour = Union[str, Sequence[float]]
Source = Union[Path, "Scene", Any]
OutputName = Literal["color", "depth", "normal", "position", "object_id", "triangle_id", "mask"]

class Error(ValueError):
    """What phong refuses: a bad file, option or array, in one line that names it and what was expected."""

class Frame:
    """One rendered frame: the colour and the outputs asked for, as NumPy arrays.

    ``color`` is H×W×3 uint8 (×4 with ``transparent``); ``depth`` H×W float32,
    the distance along the view axis (+inf where nothing is drawn); ``normal``
    and ``position`` H×W×3 float32 in world space (0 where empty);
    ``object_id`` and ``triangle_id`` H×W int32 (−1 where empty); ``mask`` H×W
    bool. An output not asked for raises AttributeError.
    """

    @property
    def color(self) -> npt.NDArray[np.uint8]: ...
    @property
    def depth(self) -> npt.NDArray[np.float32]: ...
    @property
    def normal(self) -> npt.NDArray[np.float32]: ...
    @property
    def position(self) -> npt.NDArray[np.float32]: ...
    @property
    def object_id(self) -> npt.NDArray[np.int32]: ...
    @property
    def triangle_id(self) -> npt.NDArray[np.int32]: ...
    @property
    def mask(self) -> npt.NDArray[np.bool_]: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def outputs(self) -> list[str]:
        """The names of the outputs the frame holds."""
    def save(self, path: Path) -> None:
        """Writes the colour as ``phong render`` writes it (PNG, or JPEG for .jpg), atomically."""
    def _repr_png_(self) -> bytes: ...

class Scene:
    """A scene: meshes, lights and a camera, built from Python or loaded from a file.

    Without a camera it is framed as a mesh file alone is; without a light it
    has the framed scene's one. It pickles whole (meshes and textures
    included), and ``to_toml``/``save`` write a scene file that ``phong
    render`` renders to the same bytes.
    """

    def __init__(self, width: int = 1280, height: int = 720, background: Optional[Colour] = None) -> None: ...
    def add_mesh(
        self,
        vertices: npt.ArrayLike,
        faces: npt.ArrayLike,
        normals: Optional[npt.ArrayLike] = None,
        uvs: Optional[npt.ArrayLike] = None,
        colors: Optional[npt.ArrayLike] = None,
        texture: Optional[npt.ArrayLike] = None,
        diffuse: Optional[Sequence[float]] = None,
        specular: Optional[Sequence[float]] = None,
        ambient: Optional[Sequence[float]] = None,
        emissive: Optional[Sequence[float]] = None,
        shininess: Optional[float] = None,
        transform: Optional[npt.ArrayLike] = None,
    ) -> int:
        """Adds a mesh (vertices (N, 3), faces (M, 3)) with its material (m_d, m_s, m_a, m_e, sh); returns its object id."""
    def add_light(
        self,
        direction: Optional[Sequence[float]] = None,
        kind: Optional[Literal["directional", "point", "spot"]] = None,
        position: Optional[Sequence[float]] = None,
        diffuse: Optional[Sequence[float]] = None,
        specular: Optional[Sequence[float]] = None,
        ambient: Optional[Sequence[float]] = None,
        shadow: Optional[Literal["none", "hard", "pcf"]] = None,
        constant: Optional[float] = None,
        linear: Optional[float] = None,
        quadratic: Optional[float] = None,
        inner_deg: Optional[float] = None,
        outer_deg: Optional[float] = None,
        shadow_resolution: Optional[int] = None,
        shadow_bias: Optional[Sequence[float]] = None,
    ) -> int:
        """Adds a light (s_d, s_s, s_a); returns its index."""
    def set_camera(
        self,
        eye: Sequence[float],
        target: Sequence[float],
        up: Optional[Sequence[float]] = None,
        fov_y_deg: Optional[float] = None,
        near: Optional[float] = None,
        far: Optional[float] = None,
    ) -> None:
        """gluLookAt and gluPerspective's camera."""
    def set_camera_opencv(
        self,
        K: npt.ArrayLike,
        R: npt.ArrayLike,
        t: npt.ArrayLike,
        width: int,
        height: int,
        near: float = 0.1,
        far: float = 100.0,
    ) -> None:
        """A calibrated camera: K the 3×3 intrinsics, R and t world → camera (x right, y down, z forward)."""
    @staticmethod
    def load(path: Path) -> "Scene":
        """A scene file, or a mesh file as ``phong render`` frames it, or "demo"."""
    def to_toml(self) -> str:
        """The scene file ``phong render`` renders to this scene's image."""
    def save(self, path: Path) -> None:
        """Writes the scene file, and beside it the meshes and textures no file holds (PLY, PNG)."""
    width: int
    height: int
    background: Tuple[float, float, float]
    @property
    def camera(self) -> Optional[dict[str, Any]]: ...
    def __len__(self) -> int: ...

class Renderer:
    """Keeps meshes, textures and shadow maps across calls; safe from several threads at once."""

    def __init__(self) -> None: ...
    def render(self, source: Source, **options: Any) -> Frame:
        """As ``phong.render``, keeping what it read."""
    def clear(self) -> None:
        """Forgets the files read."""

def render(
    source: Source,
    *,
    width: Optional[int] = None,
    height: Optional[int] = None,
    size: Optional[Union[str, Tuple[int, int]]] = None,
    view: Optional[Literal["front", "back", "left", "right", "top", "bottom", "iso"]] = None,
    azimuth: Optional[float] = None,
    elevation: Optional[float] = None,
    up: Optional[str] = None,
    zoom: Optional[float] = None,
    fov: Optional[float] = None,
    background: Optional[Colour] = None,
    color: Optional[Colour] = None,
    light_dir: Optional[Union[str, Sequence[float]]] = None,
    transparent: bool = False,
    terms: Optional[Union[str, Sequence[str]]] = None,
    shading: Optional[Literal["phong", "gouraud", "flat"]] = None,
    samples: Optional[int] = None,
    filter: Optional[Literal["nearest", "bilinear", "trilinear"]] = None,
    shadow: Optional[Literal["none", "hard", "pcf"]] = None,
    ground: bool = False,
    threads: Optional[int] = None,
    backend: Literal["cpu", "gpu"] = "cpu",
    outputs: Sequence[OutputName] = ("color",),
    gltf_maps: bool = False,
    vertex_colors: Optional[bool] = None,
    limits: Optional[Mapping[str, Union[int, str]]] = None,
) -> Frame:
    """Renders a path (scene or mesh file), "demo", a Scene or a mesh object with the command line's options."""

def explain(source: Source, pixels: Sequence[Tuple[int, int]], **options: Any) -> list[dict[str, Any]]:
    """The fields of ``phong explain --json`` for each pixel (x, y)."""

def image(array: npt.ArrayLike) -> Frame:
    """Any output of a frame as a picture a notebook shows (depth, normals, ids, mask, colour)."""
