#!/usr/bin/env python3
"""How much of the frame a mesh alone fills: `phong render MESH --transparent`
at each size, the box of the covered pixels (alpha > 0) over the image's
width and height. Usage: fill-fraction.py PHONG [--view V] MESH...  (needs Pillow)."""
import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image


def fill(phong, mesh, size, extra):
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "f.png"
        subprocess.run([phong, "render", mesh, "-o", str(out), "--size", size, "--transparent", *extra],
                       check=True, stderr=subprocess.DEVNULL)
        img = Image.open(out)
        box = img.getchannel("A").point(lambda a: 255 if a > 0 else 0).getbbox()
        w, h = img.size
        if box is None:
            return 0.0, 0.0
        return (box[2] - box[0]) / w, (box[3] - box[1]) / h


def main():
    args = sys.argv[1:]
    phong, extra = args.pop(0), []
    while args and args[0].startswith("--"):
        extra += [args.pop(0), args.pop(0)]
    print(f"{'mesh':<34} {'1280x720 w':>10} {'h':>6} {'fill':>6}   {'256x256 fill':>12}")
    for mesh in args:
        w, h = fill(phong, mesh, "1280x720", extra)
        sw, sh = fill(phong, mesh, "256x256", extra)
        print(f"{Path(mesh).name:<34} {w:>10.3f} {h:>6.3f} {max(w, h):>6.3f}   {max(sw, sh):>12.3f}")


if __name__ == "__main__":
    main()
