"""The outputs beside the colour: depth, position, normal, ids and mask,
against the analytic sphere, against `explain`, and through an OpenCV
camera."""

import numpy as np
import pytest

import phong

ALL = ("color", "depth", "normal", "position", "object_id", "triangle_id", "mask")


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
def test_the_analytic_sphere(sphere, shading):
    vertices, faces, normals = sphere
    centre = np.array([0.25, -0.1, 0.0])
    scene = phong.Scene(width=320, height=240)
    scene.add_mesh(vertices + centre, faces, normals=normals)
    scene.set_camera(eye=(0.25, -0.1, 4.0), target=(0.25, -0.1, 0.0))
    frame = phong.render(scene, outputs=ALL, shading=shading)

    mask = frame.mask
    assert mask.sum() > 15_000
    assert np.array_equal(mask, np.isfinite(frame.depth))
    assert np.array_equal(mask, frame.object_id == 0)
    assert (frame.object_id[~mask] == -1).all() and (frame.triangle_id[~mask] == -1).all()
    assert (frame.normal[~mask] == 0).all() and (frame.position[~mask] == 0).all()
    assert ((frame.triangle_id[mask] >= 0) & (frame.triangle_id[mask] < len(faces))).all()

    p = frame.position[mask].astype(np.float64)
    r = np.linalg.norm(p - centre, axis=1)
    assert np.abs(r - 1.0).max() < 2e-3
    # the camera looks down −z from z = 4: depth is 4 − z
    depth = frame.depth[mask].astype(np.float64)
    assert np.abs(depth - (4.0 - p[:, 2])).max() < 1e-4 * depth.max()
    if shading != "flat":
        n = frame.normal[mask].astype(np.float64)
        assert np.abs(n - (p - centre) / r[:, None]).max() < 5e-3


def test_ids_and_colour_are_explains():
    options = dict(width=96, height=64)
    frame = phong.render("demo", outputs=ALL, **options)
    pixels = [(x, y) for y in range(0, 64, 5) for x in range(0, 96, 5)]
    fields = phong.explain("demo", pixels=pixels, **options)
    assert len(fields) == len(pixels)
    drawn = 0
    for (x, y), f in zip(pixels, fields):
        assert (f["x"], f["y"]) == (x, y)
        assert list(frame.color[y, x]) == f["rgb8"]
        if f["background"]:
            assert frame.object_id[y, x] == -1 and frame.triangle_id[y, x] == -1
        else:
            drawn += 1
            assert (frame.object_id[y, x], frame.triangle_id[y, x]) == (f["object"], f["triangle"])
            assert np.allclose(frame.position[y, x], f["position"], atol=1e-6)
            assert np.allclose(frame.normal[y, x], f["normal"], atol=1e-6)
            assert frame.depth[y, x] > 0
    assert drawn > 20


def test_explain_is_the_clis_json(cli):
    import json

    pixels = [(10, 10), (48, 32), (70, 20)]
    ours = phong.explain("demo", pixels=pixels, width=96, height=64)
    args = [a for x, y in pixels for a in ("--pixel", f"{x},{y}")]
    theirs = json.loads(cli("explain", "demo", "--json", "--width", 96, "--height", 64, *args).stdout)
    assert ours == theirs


def test_an_opencv_camera(sphere):
    vertices, faces, normals = sphere
    scene = phong.Scene(width=400, height=300)
    scene.add_mesh(vertices * [1.0, 0.6, 0.8], faces)
    width, height = 400, 300
    K = np.array([[520.0, 0.0, 180.0], [0.0, 470.0, 160.0], [0.0, 0.0, 1.0]])
    # a camera 4 units away, turned about y and x: world → camera
    a, b = np.radians(25), np.radians(-15)
    Ry = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    Rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    R = Rx @ Ry
    t = np.array([0.1, -0.05, 4.0])
    scene.set_camera_opencv(K, R, t, width, height)
    frame = phong.render(scene, outputs=("position", "mask", "depth"))
    world = vertices * [1.0, 0.6, 0.8]
    cam = world @ R.T + t
    uv = cam @ K.T
    uv = uv[:, :2] / uv[:, 2:]
    # every drawn pixel's position projects back into that pixel
    ys, xs = np.nonzero(frame.mask)
    seen = frame.position[ys, xs].astype(np.float64) @ R.T + t
    back = seen @ K.T
    back = back[:, :2] / back[:, 2:]
    assert np.abs(back - np.stack([xs + 0.5, ys + 0.5], axis=1)).max() < 0.51
    assert np.allclose(frame.depth[ys, xs], seen[:, 2], rtol=1e-4)
    # and each vertex the camera sees head-on lands on a pixel whose position is it
    facing = np.einsum("ij,ij->i", normals / [1.0, 0.6, 0.8] / np.linalg.norm(normals / [1.0, 0.6, 0.8], axis=1, keepdims=True) @ R.T, -cam / np.linalg.norm(cam, axis=1, keepdims=True))
    checked = 0
    for (u, v), p, z, f in zip(uv, world, cam[:, 2], facing):
        x, y = int(np.floor(u)), int(np.floor(v))
        if f < 0.5 or not (0 <= x < width and 0 <= y < height) or not frame.mask[y, x]:
            continue
        if abs(frame.depth[y, x] - z) > 0.02:
            continue  # hidden behind another part of the mesh
        footprint = 2.0 * z / 470.0 / f
        assert np.linalg.norm(frame.position[y, x] - p) < footprint, (u, v)
        checked += 1
    assert checked > 500


def test_outputs_not_asked_for_are_not_there():
    frame = phong.render("demo", width=32, height=24)
    assert frame.outputs == ["color"]
    with pytest.raises(AttributeError):
        frame.depth
    depth_only = phong.render("demo", width=32, height=24, outputs=("depth",))
    assert depth_only.depth.shape == (24, 32) and depth_only.depth.dtype == np.float32


def test_multisampling_keeps_the_centre_fragment():
    one = phong.render("demo", width=96, height=64, outputs=("color", "triangle_id", "depth"))
    four = phong.render("demo", width=96, height=64, samples=4, outputs=("color", "triangle_id", "depth"))
    assert np.array_equal(one.triangle_id, four.triangle_id)
    assert np.array_equal(one.depth, four.depth)
    assert not np.array_equal(one.color, four.color)


def test_image_shows_each_output():
    frame = phong.render("demo", width=64, height=48, outputs=ALL)
    for name in ALL:
        shown = phong.image(getattr(frame, name))
        assert shown.color.shape[:2] == (48, 64)
        assert shown._repr_png_().startswith(b"\x89PNG")
