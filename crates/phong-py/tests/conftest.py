"""Fixtures: the `phong` command line to compare with, the shared assets
when they are beside the checkout, and small meshes made here."""

import os
import pathlib
import shutil
import subprocess
import zlib

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def _cli():
    """The `phong` binary: $PHONG_BIN, the workspace's release build, or PATH."""
    for candidate in (os.environ.get("PHONG_BIN"), ROOT / "target" / "release" / "phong", shutil.which("phong")):
        if candidate and pathlib.Path(candidate).is_file():
            return str(candidate)
    return None


@pytest.fixture(scope="session")
def cli():
    """Runs `phong ARGS…`; fails (not skips) where $PHONG_REQUIRE_CLI is set and there is no binary."""
    binary = _cli()
    if binary is None:
        if os.environ.get("PHONG_REQUIRE_CLI"):
            pytest.fail("no phong binary (set PHONG_BIN or build target/release/phong)")
        pytest.skip("no phong binary to compare with (cargo build --release)")

    def run(*args, cwd=None):
        done = subprocess.run([binary, *map(str, args)], capture_output=True, text=True, cwd=cwd)
        if done.returncode != 0:
            raise AssertionError(f"phong {' '.join(map(str, args))}: {done.stderr.strip()}")
        return done

    return run


def shared_scenes():
    """The shared assets' scene files, where ../shared is beside the checkout."""
    assets = ROOT.parent / "shared" / "assets"
    return sorted(assets.glob("*/*.toml")) if assets.is_dir() else []


def read_png(path):
    """The pixels of an 8-bit, non-interlaced RGB or RGBA PNG as (H, W, C)
    uint8: a decoder of its own, so that the comparison does not go through
    phong (nor need an imaging package)."""
    data = pathlib.Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path}: not a PNG"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length = int.from_bytes(data[pos : pos + 4], "big")
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]
        if kind == b"IHDR":
            header = body
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height = int.from_bytes(header[0:4], "big"), int.from_bytes(header[4:8], "big")
    depth, colour, interlace = header[8], header[9], header[12]
    assert depth == 8 and colour in (2, 6) and interlace == 0, f"{path}: not 8-bit RGB(A)"
    channels = 3 if colour == 2 else 4
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(height, 1 + width * channels)
    stride = width * channels
    rows, previous = [], [0] * stride
    for y in range(height):
        kind, line = raw[y, 0], raw[y, 1:]
        if kind == 0:
            row = line.tolist()
        elif kind == 1:
            row = (np.cumsum(line.reshape(width, channels), axis=0, dtype=np.int64) & 255).ravel().tolist()
        elif kind == 2:
            row = ((line.astype(np.int64) + previous) & 255).tolist()
        else:
            line, row = line.tolist(), [0] * stride
            for x in range(stride):
                left = row[x - channels] if x >= channels else 0
                up = previous[x]
                if kind == 3:
                    guess = (left + up) >> 1
                else:
                    corner = previous[x - channels] if x >= channels else 0
                    p = left + up - corner
                    pa, pb, pc = abs(p - left), abs(p - up), abs(p - corner)
                    guess = left if pa <= pb and pa <= pc else (up if pb <= pc else corner)
                row[x] = (line[x] + guess) & 255
        rows.append(row)
        previous = row
    out = np.asarray(rows, dtype=np.uint8)
    return out.astype(np.uint8).reshape(height, width, channels)


def uv_sphere(rings=128, segments=256, radius=1.0, centre=(0.0, 0.0, 0.0)):
    """A finely tessellated sphere: vertices on it exactly, normals (p − c)/r."""
    theta = np.linspace(0.0, np.pi, rings + 1)
    phi = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    n = np.stack([np.sin(t) * np.cos(p), np.cos(t), -np.sin(t) * np.sin(p)], axis=-1).reshape(-1, 3)
    vertices = np.asarray(centre) + radius * n
    faces = []
    w = segments + 1
    for i in range(rings):
        for j in range(segments):
            a, b, c, d = i * w + j, i * w + j + 1, (i + 1) * w + j, (i + 1) * w + j + 1
            faces.append((a, c, b))
            faces.append((b, c, d))
    return vertices, np.asarray(faces, dtype=np.int64), n


@pytest.fixture(scope="session")
def sphere():
    return uv_sphere()


@pytest.fixture
def quad():
    """Two triangles facing +z, with uvs."""
    vertices = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=np.float64)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    uvs = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.float64)
    return vertices, faces, uvs
