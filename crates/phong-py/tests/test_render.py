"""phong.render gives the command line's image: every shared scene, made
files, the demo, and each option against its flag."""

import numpy as np
import pytest

import phong
from conftest import read_png, shared_scenes


def write_obj(path, vertices, faces):
    with open(path, "w") as f:
        for v in vertices:
            f.write(f"v {v[0]:.6f} {v[1]:.6f} {v[2]:.6f}\n")
        for a, b, c in faces:
            f.write(f"f {a + 1} {b + 1} {c + 1}\n")
    return path


def flags(options):
    """The command line's flags for render's keyword options."""
    out = []
    for name, value in options.items():
        flag = "--" + name.replace("_", "-")
        if value is True:
            out.append(flag)
        elif isinstance(value, (list, tuple)):
            out += [flag, ",".join(map(str, value))]
        else:
            out += [flag, str(value)]
    return out


def same_as_cli(cli, tmp_path, source, **options):
    """Python's frame, saved and as an array, against `phong render`'s file."""
    frame = phong.render(source, **options)
    frame.save(tmp_path / "py.png")
    cli("render", source, "-o", tmp_path / "cli.png", *flags(options))
    assert (tmp_path / "py.png").read_bytes() == (tmp_path / "cli.png").read_bytes()
    assert np.array_equal(frame.color, read_png(tmp_path / "cli.png"))
    return frame


@pytest.mark.parametrize("scene", shared_scenes(), ids=lambda p: p.parent.name + "/" + p.name)
def test_every_shared_scene_is_the_clis(cli, tmp_path, scene):
    same_as_cli(cli, tmp_path, str(scene))


def test_a_shared_scene_exists_or_is_said():
    if not shared_scenes():
        pytest.skip("no ../shared/assets beside the checkout: the made scenes below stand in")


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"width": 320, "height": 200},
        {"view": "iso", "width": 256, "height": 256},
        {"azimuth": 30, "elevation": 20, "width": 256, "height": 160},
        {"up": "+z", "zoom": 1.5, "fov": 30, "width": 200, "height": 200},
        {"background": "#204060", "color": "0.8,0.2,0.2", "width": 200, "height": 150},
        {"light_dir": (0.5, -1, -0.25), "width": 200, "height": 150},
        {"transparent": True, "width": 200, "height": 150},
        {"terms": ("diffuse", "specular"), "width": 200, "height": 150},
        {"shading": "gouraud", "width": 200, "height": 150},
        {"shading": "flat", "width": 200, "height": 150},
        {"samples": 4, "width": 200, "height": 150},
        {"filter": "nearest", "width": 200, "height": 150},
        {"shadow": "pcf", "ground": True, "width": 240, "height": 160},
        {"threads": 1, "width": 200, "height": 150},
    ],
    ids=lambda o: ",".join(o) or "defaults",
)
@pytest.mark.parametrize("source", ["demo", "mesh"])
def test_each_option_gives_the_flags_bytes(cli, tmp_path, sphere, options, source):
    if source == "mesh":
        vertices, faces, _ = sphere
        source = str(write_obj(tmp_path / "sphere.obj", vertices * [2.0, 1.0, 0.5], faces[::3]))
    same_as_cli(cli, tmp_path, source, **options)


def test_a_scene_file_made_here(cli, tmp_path, quad):
    vertices, faces, uvs = quad
    scene = phong.Scene(width=160, height=120)
    scene.add_mesh(vertices, faces, uvs=uvs, texture=np.arange(4 * 4 * 3, dtype=np.uint8).reshape(4, 4, 3) * 5)
    scene.add_light(direction=(0.3, -0.5, -1.0))
    scene.set_camera(eye=(0.5, 0.3, 3.0), target=(0, 0, 0))
    scene.save(tmp_path / "made.toml")
    frame = same_as_cli(cli, tmp_path, str(tmp_path / "made.toml"))
    assert np.array_equal(frame.color, phong.render(scene).color)


def test_a_trimesh_input(tmp_path, cli):
    trimesh = pytest.importorskip("trimesh")
    box = trimesh.creation.box(extents=(2.0, 1.0, 0.5))
    frame = phong.render(box, width=200, height=160, azimuth=30, elevation=25)
    assert frame.color.shape == (160, 200, 3)
    # the same mesh as a file, framed the same way, is the same image
    box.export(tmp_path / "box.ply")
    via_file = phong.render(str(tmp_path / "box.ply"), width=200, height=160, azimuth=30, elevation=25)
    assert np.array_equal(frame.color, via_file.color)
    # vertex colours are used where present
    box.visual.vertex_colors = np.tile([255, 0, 0, 255], (len(box.vertices), 1)).astype(np.uint8)
    red = phong.render(box, width=200, height=160, azimuth=30, elevation=25, outputs=("color", "mask"))
    lit = red.color[red.mask].astype(int)
    assert (lit[:, 0] >= lit[:, 1]).all() and lit[:, 0].mean() > 2 * lit[:, 1].mean()


def test_colour_is_never_nan_and_rgba_with_transparent():
    frame = phong.render("demo", width=64, height=48, transparent=True, outputs=("color", "mask"))
    assert frame.color.shape == (48, 64, 4) and frame.color.dtype == np.uint8
    assert np.array_equal(frame.color[..., 3] == 255, frame.mask)


def test_repr_png_is_the_saved_file(tmp_path):
    frame = phong.render("demo", width=64, height=48)
    frame.save(tmp_path / "a.png")
    assert frame._repr_png_() == (tmp_path / "a.png").read_bytes()
