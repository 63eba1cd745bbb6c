"""phong.Scene: loaded, built, pickled and written as a scene file that
`phong render` renders to the same bytes."""

import pickle

import numpy as np
import pytest

import phong
from conftest import shared_scenes


def made_scene(quad, sphere):
    vertices, faces, uvs = quad
    scene = phong.Scene(width=200, height=150, background=(0.1, 0.2, 0.3))
    texture = (np.indices((8, 8)).sum(axis=0) % 2 * 200 + 30).astype(np.uint8)
    texture = np.repeat(texture[..., None], 3, axis=-1)
    scene.add_mesh(vertices * 2, faces, uvs=uvs, texture=texture, specular=(0.2, 0.2, 0.2), shininess=20)
    sv, sf, sn = sphere
    transform = np.eye(4)
    transform[:3, 3] = (0.3, 0.2, 0.7)
    transform[:3, :3] *= 0.5
    scene.add_mesh(sv, sf[::2], normals=sn, colors=np.abs(sn), transform=transform, emissive=(0.05, 0, 0))
    scene.add_light(direction=(-0.4, -0.6, -1.0), diffuse=(0.9, 0.9, 0.8))
    scene.add_light(kind="point", position=(1.0, 1.0, 2.0), diffuse=(0.3, 0.3, 0.5), quadratic=0.1)
    scene.set_camera(eye=(0.6, 0.8, 4.0), target=(0, 0, 0), fov_y_deg=40)
    return scene


def test_saved_scene_renders_to_the_same_bytes(cli, tmp_path, quad, sphere):
    scene = made_scene(quad, sphere)
    frame = phong.render(scene)
    frame.save(tmp_path / "py.png")
    scene.save(tmp_path / "made.toml")
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "made-object0-diffuse.png",
        "made-object0.ply",
        "made-object1.ply",
        "made.toml",
        "py.png",
    ]
    cli("render", tmp_path / "made.toml", "-o", tmp_path / "cli.png")
    assert (tmp_path / "py.png").read_bytes() == (tmp_path / "cli.png").read_bytes()
    assert np.array_equal(phong.render(phong.Scene.load(str(tmp_path / "made.toml"))).color, frame.color)


def test_a_scene_pickles(quad, sphere):
    scene = made_scene(quad, sphere)
    again = pickle.loads(pickle.dumps(scene))
    assert len(again) == len(scene) == 2
    assert again.camera == scene.camera
    assert np.array_equal(phong.render(again).color, phong.render(scene).color)


@pytest.mark.parametrize("path", ["demo", *map(str, shared_scenes())])
def test_loaded_scenes_are_the_files(path):
    scene = phong.Scene.load(path)
    options = dict(width=160, height=90)
    assert np.array_equal(phong.render(scene, **options).color, phong.render(path, **options).color)
    again = pickle.loads(pickle.dumps(scene))
    assert np.array_equal(phong.render(again, **options).color, phong.render(path, **options).color)


def test_to_toml_names_the_files_it_needs(quad):
    vertices, faces, uvs = quad
    scene = phong.Scene()
    scene.add_mesh(vertices, faces)
    with pytest.raises(phong.Error, match="not from a file"):
        scene.to_toml()


def test_a_mesh_file_loads_as_render_frames_it(tmp_path, sphere):
    vertices, faces, _ = sphere
    path = tmp_path / "s.obj"
    with open(path, "w") as f:
        f.writelines(f"v {x} {y} {z}\n" for x, y, z in vertices * [3, 1, 1])
        f.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces)
    scene = phong.Scene.load(str(path))
    assert scene.camera is not None and len(scene) == 1
    assert np.array_equal(phong.render(scene).color, phong.render(str(path)).color)
    assert "s.obj" in scene.to_toml()


def test_camera_and_size_properties():
    scene = phong.Scene(width=64, height=48)
    scene.set_camera(eye=(0, 0, 5), target=(0, 0, 0), fov_y_deg=30)
    assert (scene.width, scene.height) == (64, 48)
    assert scene.camera["fov_y_deg"] == pytest.approx(30)
    scene.width = 100
    assert scene.width == 100
