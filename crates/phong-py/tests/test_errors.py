"""Every bad input raises phong.Error (a ValueError) naming the problem:
never a crash, never a panic reaching Python."""

import numpy as np
import pytest

import phong

V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float64)
F = np.array([[0, 1, 2]])


def add(**kw):
    scene = phong.Scene()
    arguments = dict(vertices=V, faces=F)
    arguments.update(kw)
    return scene.add_mesh(**arguments)


@pytest.mark.parametrize(
    "kw, words",
    [
        (dict(vertices=np.zeros((3, 2))), "vertices"),
        (dict(vertices=np.zeros((0, 3)), faces=np.zeros((0, 3), dtype=int)), "no vertices"),
        (dict(faces=np.array([[0, 1]])), "faces"),
        (dict(faces=np.array([[0, 1, 3]])), "3"),
        (dict(faces=np.array([[0, -1, 2]])), "-1"),
        (dict(vertices=np.array([[0, 0, 0], [np.nan, 0, 0], [0, 1, 0]])), "NaN"),
        (dict(vertices=np.array([[0, 0, 0], [np.inf, 0, 0], [0, 1, 0]])), "inf"),
        (dict(normals=np.zeros((2, 3))), "normals"),
        (dict(uvs=np.zeros((4, 2))), "uvs"),
        (dict(colors=np.zeros((3, 5))), "colors"),
        (dict(faces=np.array([[0.0, 1.5, 2.0]])), "faces"),
        (dict(vertices=np.array([["a", "b", "c"]] * 3)), "vertices"),
        (dict(transform=np.eye(3)), "transform"),
        (dict(diffuse=(1, 2)), "diffuse"),
        (dict(shininess=-1), "shininess"),
        (dict(texture=np.zeros((2, 2, 7), dtype=np.uint8)), "texture"),
    ],
    ids=lambda x: x if isinstance(x, str) else ",".join(x),
)
def test_bad_meshes_are_named(kw, words):
    with pytest.raises(phong.Error, match=f"(?i){words}") as caught:
        add(**kw)
    assert "\n" not in str(caught.value)


def test_lossless_conversions_are_made():
    scene = phong.Scene()
    assert scene.add_mesh(V.astype(np.float32), F.astype(np.uint16)) == 0
    assert scene.add_mesh(V.tolist(), F.tolist()) == 1
    assert scene.add_mesh(np.asfortranarray(np.tile(V, (1, 1))), F.astype(np.int64)) == 2


@pytest.mark.parametrize(
    "options, words",
    [
        (dict(width=0), "width"),
        (dict(width=10**6, height=10**6), "limit|pixels|large"),
        (dict(view="sideways"), "sideways"),
        (dict(terms=["diffuse", "sparkle"]), "sparkle"),
        (dict(shading="toon"), "toon"),
        (dict(samples=3), "samples"),
        (dict(background="#12"), "background|colou?r"),
        (dict(light_dir=(0, 0, 0)), "light"),
        (dict(outputs=("colour",)), "colour"),
        (dict(bogus=1), "bogus"),
        (dict(zoom=float("nan")), "zoom"),
        (dict(threads=0), "threads"),
    ],
    ids=lambda x: x if isinstance(x, str) else ",".join(x),
)
def test_bad_options_are_named(options, words):
    with pytest.raises(phong.Error, match=f"(?i){words}"):
        phong.render("demo", **options)


def test_bad_files_are_named(tmp_path):
    with pytest.raises(phong.Error, match="missing.obj"):
        phong.render(str(tmp_path / "missing.obj"))
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(phong.Error, match="bad.obj"):
        phong.render(str(bad))
    scene = tmp_path / "bad.toml"
    scene.write_text("[camera]\neye = [0, 0]\n")
    with pytest.raises(phong.Error, match="bad.toml"):
        phong.render(str(scene))
    with pytest.raises(phong.Error, match="bad.toml"):
        phong.Scene.load(str(scene))


def test_bad_sources_and_cameras():
    with pytest.raises(phong.Error, match="source"):
        phong.render(42)
    scene = phong.Scene()
    scene.add_mesh(V, F)
    with pytest.raises(phong.Error, match="K"):
        scene.set_camera_opencv(np.eye(2), np.eye(3), np.zeros(3), 64, 48)
    with pytest.raises(phong.Error, match="R"):
        scene.set_camera_opencv(np.eye(3) * [500, 500, 1], np.ones((3, 3)), np.zeros(3), 64, 48)
    with pytest.raises(phong.Error, match="eye"):
        scene.set_camera(eye=(0, 0, 0), target=(0, 0, 0))
    with pytest.raises(phong.Error, match="kind"):
        scene.add_light(kind="laser")
    with pytest.raises(phong.Error, match="explain|pixel"):
        phong.explain("demo", pixels=[(10**6, 0)])


def test_the_error_is_a_value_error():
    assert issubclass(phong.Error, ValueError)
