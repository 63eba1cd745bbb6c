"""phong: the Phong lighting model of a textbook chapter, rendered on the CPU.

No GPU, no OpenGL, no display: ``phong.render(source, **options)`` draws a
scene file, any mesh file (OBJ, glTF, STL, PLY), the built-in ``"demo"``, a
``phong.Scene`` or a mesh object such as a ``trimesh.Trimesh``, and returns
a ``phong.Frame`` of NumPy arrays: the colour, and the depth, normals,
positions and ids of each pixel's fragment where ``outputs`` asks for them.
The image is the ``phong`` command line's, byte for byte, on every machine.

    >>> import phong
    >>> frame = phong.render("demo", width=640, height=360)
    >>> frame.color.shape
    (360, 640, 3)

See docs/PYTHON.md for the whole API.
"""

from ._phong import (
    OUTPUTS,
    TERMS,
    Error,
    Frame,
    Renderer,
    Scene,
    __version__,
    explain,
    image,
    render,
)

__all__ = [
    "Error",
    "Frame",
    "OUTPUTS",
    "Renderer",
    "Scene",
    "TERMS",
    "__version__",
    "explain",
    "image",
    "render",
]
