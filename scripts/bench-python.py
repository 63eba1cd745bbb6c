#!/usr/bin/env python3
"""phong from Python against `phong bench` and against pyrender on Mesa's
llvmpipe: N views of a model at W×H, each read into NumPy.

    scripts/bench-python.py [MODEL] [--views 100] [--size 512] [--rounds 2] [--no-pyrender]

Run it with the Python that has phong installed (pip install ./crates/phong-py).
MODEL defaults to the shared Stanford bunny (../shared/assets). pyrender
0.1.45 is installed by the script into a venv of its own (--venv, default
$TMPDIR/phong-bench-pyrender) and draws through EGL on Mesa (llvmpipe where
there is no GPU: PYOPENGL_PLATFORM=egl, EGL_PLATFORM=surfaceless).

Each round times, in turn: phong.Renderer().render(...) per view (colour;
then colour and depth, as pyrender returns both), `phong bench` at the same
size, and pyrender's OffscreenRenderer.render per view. It prints the median
and mean per frame, the set-up (reading the model and the first frame), and
the ratios. Figures go in docs/PERFORMANCE.md with the CPU.
"""

import argparse
import json
import os
import pathlib
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_MODEL = ROOT.parent / "shared" / "assets" / "StanfordBunny" / "stanford-bunny.obj"

PYRENDER_CHILD = r"""
import json, math, sys, time
t0 = time.perf_counter()
import numpy as np, trimesh, pyrender
t_import = time.perf_counter() - t0
model, views, width, height, camera = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), json.loads(sys.argv[5])
t0 = time.perf_counter()
mesh = trimesh.load(model, force="mesh")
renderer = pyrender.OffscreenRenderer(width, height)
scene = pyrender.Scene(bg_color=[0.1, 0.1, 0.1, 1.0], ambient_light=[0.2, 0.2, 0.2])
scene.add(pyrender.Mesh.from_trimesh(mesh, material=pyrender.MetallicRoughnessMaterial(baseColorFactor=[0.8, 0.8, 0.8, 1.0])))
eye, target, up = (np.array(camera[k], dtype=float) for k in ("eye", "target", "up"))
cam = scene.add(pyrender.PerspectiveCamera(yfov=math.radians(camera["fov_y_deg"]), znear=camera["near"], zfar=camera["far"]))
light = scene.add(pyrender.DirectionalLight(intensity=3.0))

def pose(i):
    a = 2 * math.pi * i / views
    u = up / np.linalg.norm(up)
    d = eye - target
    d = d * math.cos(a) + np.cross(u, d) * math.sin(a) + u * np.dot(u, d) * (1 - math.cos(a))
    z = d / np.linalg.norm(d)
    x = np.cross(u, z); x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4); m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, target + d
    return m

scene.set_pose(cam, pose(0)); scene.set_pose(light, pose(0))
color, depth = renderer.render(scene)
t_setup = time.perf_counter() - t0
import OpenGL.GL as gl
times = []
for i in range(views):
    scene.set_pose(cam, pose(i)); scene.set_pose(light, pose(i))
    t = time.perf_counter()
    color, depth = renderer.render(scene)
    times.append(time.perf_counter() - t)
    assert color.shape == (height, width, 3) and depth.shape == (height, width)
print(json.dumps({"times": times, "setup": t_setup, "import": t_import, "gl": gl.glGetString(gl.GL_RENDERER).decode()}))
"""


def cpu_name():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return f"{line.split(':', 1)[1].strip()} × {os.cpu_count()} threads"
    except OSError:
        pass
    return platform.processor() or platform.machine()


def phong_views(phong, model, views, size, outputs):
    t0 = time.perf_counter()
    renderer = phong.Renderer()
    first = renderer.render(model, width=size, height=size, outputs=outputs)
    setup = time.perf_counter() - t0
    assert first.color.shape[:2] == (size, size)
    times = []
    for i in range(views):
        t = time.perf_counter()
        frame = renderer.render(model, width=size, height=size, azimuth=360.0 * i / views, outputs=outputs)
        arrays = [getattr(frame, o) for o in outputs]
        times.append(time.perf_counter() - t)
        assert all(a.shape[:2] == (size, size) for a in arrays)
    return times, setup


def phong_bench(binary, model, views, size):
    out = subprocess.run(
        [binary, "bench", model, "--width", str(size), "--height", str(size), "--frames", str(views)],
        capture_output=True, text=True, check=True,
    ).stdout
    m = re.search(r"median=([0-9.]+)", out)
    return float(m.group(1)) / 1000.0


def pyrender_venv(path):
    python = path / "bin" / "python"
    if not python.exists():
        print(f"bench-python: installing pyrender 0.1.45 into {path} …", file=sys.stderr)
        subprocess.run([sys.executable, "-m", "venv", str(path)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", "pyrender==0.1.45"], check=True)
    return python


def pyrender_views(python, model, views, size, camera):
    env = dict(os.environ, PYOPENGL_PLATFORM="egl", EGL_PLATFORM="surfaceless")
    t0 = time.perf_counter()
    out = subprocess.run(
        [str(python), "-c", PYRENDER_CHILD, model, str(views), str(size), str(size), json.dumps(camera)],
        capture_output=True, text=True, env=env,
    )
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        raise RuntimeError(f"pyrender failed: {out.stderr.strip()[-2000:]}")
    result = json.loads(out.stdout.strip().splitlines()[-1])
    result["process"] = wall
    return result


def row(name, times):
    return f"{name:44} median {1e3 * statistics.median(times):8.2f} ms   mean {1e3 * statistics.mean(times):8.2f} ms"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model", nargs="?", default=str(DEFAULT_MODEL))
    parser.add_argument("--views", type=int, default=100)
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--phong-bin", default=os.environ.get("PHONG_BIN", str(ROOT / "target" / "release" / "phong")))
    parser.add_argument("--venv", default=str(pathlib.Path(tempfile.gettempdir()) / "phong-bench-pyrender"))
    parser.add_argument("--no-pyrender", action="store_true")
    args = parser.parse_args()

    import phong

    if not pathlib.Path(args.model).exists():
        sys.exit(f"bench-python: {args.model}: no such model (give a mesh file)")
    camera = phong.Scene.load(args.model).camera
    print(f"bench-python: {args.model}, {args.views} views at {args.size}×{args.size}, {cpu_name()}")
    python = None if args.no_pyrender else pyrender_venv(pathlib.Path(args.venv))
    have_cli = shutil.which(args.phong_bin) or pathlib.Path(args.phong_bin).is_file()
    for r in range(args.rounds):
        print(f"round {r + 1}")
        colour, setup = phong_views(phong, args.model, args.views, args.size, ("color",))
        both, _ = phong_views(phong, args.model, args.views, args.size, ("color", "depth"))
        print(row("phong.Renderer.render (colour)", colour) + f"   set-up {1e3 * setup:.0f} ms")
        print(row("phong.Renderer.render (colour, depth)", both))
        if have_cli:
            bench = phong_bench(args.phong_bin, args.model, args.views, args.size)
            print(f"{'phong bench (same size, frames in Rust)':44} median {1e3 * bench:8.2f} ms"
                  f"   Python/bench {statistics.median(colour) / bench:.3f}")
        if python:
            pr = pyrender_views(python, args.model, args.views, args.size, camera)
            print(row(f"pyrender 0.1.45 ({pr['gl']}, EGL)", pr["times"])
                  + f"   set-up {1e3 * pr['setup']:.0f} ms (+ import {1e3 * pr['import']:.0f} ms)")
            print(f"{'':44} pyrender/phong per frame {statistics.median(pr['times']) / statistics.median(both):.2f}×"
                  f" (colour and depth both), set-up {pr['setup'] / setup:.2f}×")


if __name__ == "__main__":
    main()
