#!/usr/bin/env python3
"""phong explain against phong render on every shared scene: for a grid of
pixels, `rgb8` (and the explanation's own `computed_rgb8`) must equal the
rendered PNG's pixel, and the reported vectors and terms must satisfy the
chapter's formulas. Needs Pillow (the oracle's venv has it):

    ~/.cache/phong-oracle/venv/bin/python scripts/explain-check.py [STEP] [EXTRA phong ARGS...]
"""
import json, math, os, subprocess, sys, tempfile, glob
from PIL import Image

here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
phong = os.path.join(here, "target", "release", "phong")
shared = os.environ.get("SHARED", os.path.join(here, "..", "shared"))
step = int(sys.argv[1]) if len(sys.argv) > 1 else 37
extra = sys.argv[2:]

def close(a, b, tol):
    return all(abs(x - y) <= tol * max(1.0, abs(y)) for x, y in zip(a, b))

def dot(a, b):
    return sum(x * y for x, y in zip(a, b))

bad = 0
total = 0
for scene in sorted(glob.glob(os.path.join(shared, "assets", "*", "*.toml"))):
    with tempfile.TemporaryDirectory() as tmp:
        png = os.path.join(tmp, "out.png")
        subprocess.run([phong, "render", scene, "-o", png, "--width", "640", "--height", "360", *extra], check=True)
        img = Image.open(png).convert("RGB")
        pixels = [(x, y) for y in range(0, 360, step) for x in range(0, 640, step)]
        args = [phong, "explain", scene, "--json", "--width", "640", "--height", "360", *extra]
        for x, y in pixels:
            args += ["--pixel", f"{x},{y}"]
        out = json.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout)
        covered = 0
        for e in out:
            total += 1
            want = list(img.getpixel((e["x"], e["y"])))
            problems = []
            if e["rgb8"] != want:
                problems.append(f"rgb8 {e['rgb8']} != png {want}")
            if not e["background"]:
                covered += 1
                if e["samples"] == 1 and e["computed_rgb8"] != want:
                    problems.append(f"computed {e['computed_rgb8']} != png {want}")
                n, v = e["normal"], e["view"]
                s = list(e["emissive"])
                for l in e["lights"]:
                    if abs(dot(n, l["l"]) - l["n_dot_l"]) > 1e-5:
                        problems.append("n·l")
                    if l["specular_model"] == "phong":
                        r = [2 * ni * l["n_dot_l"] - li for ni, li in zip(n, l["l"])]
                        if not close(l["r"], r, 1e-5):
                            problems.append("r")
                        if abs(dot(r, v) - l["r_dot_v"]) > 1e-5:
                            problems.append("r·v")
                    s = [a + b + c + d for a, b, c, d in zip(s, l["diffuse"], l["specular"], l["ambient"])]
                if e["gouraud_vertices"] is None and not close(e["sum"], s, 1e-5):
                    problems.append(f"sum {e['sum']} != {s}")
            if problems:
                bad += 1
                print(f"{os.path.basename(scene)} ({e['x']}, {e['y']}): " + "; ".join(problems))
        print(f"{os.path.basename(scene)}: {len(out)} pixels, {covered} covered")
print(f"{total - bad} passed, {bad} failed")
sys.exit(1 if bad else 0)
