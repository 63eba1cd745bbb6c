#!/usr/bin/env python3
"""Writes the bad-input corpus (crates/phong-cli/tests/corpus/) and the fuzz
seed corpus (fuzz/seeds/<target>/). The files are committed; this script is
how they were made, and makes them again (standard library only; the small
JPEG seed needs Pillow and is skipped without it).

Each corpus file gets a line in corpus/expected.tsv: the file, then a piece
of the one-line error that `phong render FILE` must print.
"""
import base64, io, json, os, struct, sys, zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CORPUS = os.path.join(ROOT, "crates/phong-cli/tests/corpus")
SEEDS = os.path.join(ROOT, "fuzz/seeds")
expected = []


def put(name, data, expect, args=""):
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(CORPUS, name), "wb") as f:
        f.write(data)
    if expect is not None:
        expected.append((name, expect, args))


def seed(target, name, data):
    os.makedirs(os.path.join(SEEDS, target), exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(SEEDS, target, name), "wb") as f:
        f.write(data)


# ---- valid building blocks -------------------------------------------------
CUBE_V = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
CUBE_F = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
          (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
CUBE_OBJ = "".join(f"v {x} {y} {z}\n" for x, y, z in CUBE_V) + \
    "vt 0 0\nvt 1 0\nvt 1 1\n" + "".join(f"f {a+1}/1 {b+1}/2 {c+1}/3\n" for a, b, c in CUBE_F)


def stl_binary(tris, count=None):
    out = b"phong corpus".ljust(80, b" ") + struct.pack("<I", len(tris) if count is None else count)
    for t in tris:
        out += struct.pack("<3f", 0, 0, 0)
        for i in t:
            out += struct.pack("<3f", *CUBE_V[i])
        out += b"\0\0"
    return out


def stl_ascii(tris):
    s = "solid cube\n"
    for t in tris:
        s += "facet normal 0 0 0\nouter loop\n" + "".join("vertex %g %g %g\n" % CUBE_V[i] for i in t) + "endloop\nendfacet\n"
    return s + "endsolid cube\n"


def ply_ascii(nv=None, nf=None, faces=CUBE_F, extra=""):
    h = "ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n" % (
        len(CUBE_V) if nv is None else nv)
    h += "element face %d\nproperty list uchar int vertex_indices\n%send_header\n" % (len(faces) if nf is None else nf, extra)
    return h + "".join("%g %g %g\n" % v for v in CUBE_V) + "".join("3 %d %d %d\n" % f for f in faces)


def ply_binary():
    h = ("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
         "element face %d\nproperty list uchar int vertex_indices\nend_header\n") % (len(CUBE_V), len(CUBE_F))
    body = b"".join(struct.pack("<3f", *v) for v in CUBE_V) + b"".join(struct.pack("<B3i", 3, *f) for f in CUBE_F)
    return h.encode() + body


def png(w, h, rows=None, crc_ok=True):
    def chunk(kind, data):
        crc = zlib.crc32(kind + data) & 0xFFFFFFFF
        if not crc_ok and kind == b"IDAT":
            crc ^= 1
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)
    if rows is None:
        rows = b"".join(b"\0" + bytes([(x * 40) % 256, (y * 60) % 256, 128] * 1)[:3] * 1 for y in range(h) for x in range(1))
        rows = b"".join(b"\0" + b"".join(bytes([(x * 60) % 256, (y * 60) % 256, 200]) for x in range(w)) for y in range(h))
    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


def png_bomb(w, h):
    """A PNG that declares w × h and carries a little zlib data: the decoder
    would allocate w·h·3 bytes before finding out."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    comp = zlib.compressobj(9)
    data = comp.compress(b"\0" * (1 << 20)) + comp.flush()
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", data) + chunk(b"IEND", b"")


def gltf_doc(bin_len, extra=None, uri=None):
    """A one-cube glTF: positions (8 × 12 B), normals, texcoords, u16 indices."""
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3,
                                    "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 0.8, 0.6, 1]}}],
        "buffers": [{"byteLength": bin_len} if uri is None else {"byteLength": bin_len, "uri": uri}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 96},
            {"buffer": 0, "byteOffset": 96, "byteLength": 96},
            {"buffer": 0, "byteOffset": 192, "byteLength": 64},
            {"buffer": 0, "byteOffset": 256, "byteLength": 72},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3", "min": [-1, -1, -1], "max": [1, 1, 1]},
            {"bufferView": 1, "componentType": 5126, "count": 8, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 8, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 36, "type": "SCALAR"},
        ],
    }
    if extra:
        extra(doc)
    return doc


def gltf_bin():
    pos = b"".join(struct.pack("<3f", *v) for v in CUBE_V)
    nrm = b"".join(struct.pack("<3f", *[c / 3 ** 0.5 for c in v]) for v in CUBE_V)
    uv = b"".join(struct.pack("<2f", (i & 1), (i >> 1) & 1) for i in range(8))
    idx = b"".join(struct.pack("<3H", *f) for f in CUBE_F)
    return pos + nrm + uv + idx


def glb(doc, binary):
    j = json.dumps(doc).encode()
    j += b" " * (-len(j) % 4)
    binary += b"\0" * (-len(binary) % 4)
    body = struct.pack("<II", len(j), 0x4E4F534A) + j + struct.pack("<II", len(binary), 0x004E4942) + binary
    return struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body


def with_texture(image_bytes):
    """A GLB whose base colour texture is `image_bytes`, stored in the BIN chunk."""
    b = gltf_bin()
    off = len(b)

    def extra(doc):
        doc["bufferViews"].append({"buffer": 0, "byteOffset": off, "byteLength": len(image_bytes)})
        doc["images"] = [{"bufferView": 4, "mimeType": "image/png"}]
        doc["textures"] = [{"source": 0}]
        doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    return glb(gltf_doc(off + len(image_bytes), extra), b + image_bytes)


def data_uri(b):
    return "data:application/octet-stream;base64," + base64.b64encode(b).decode()


LIGHT = '[[light]]\ndirection = [0, 0, 1]\n'


def main():
    os.makedirs(CORPUS, exist_ok=True)
    for f in os.listdir(CORPUS):
        os.remove(os.path.join(CORPUS, f))
    good_png = png(4, 4)
    # valid files the hostile scenes refer to (not cases themselves)
    put("cube.obj", CUBE_OBJ, None)
    put("texture.png", good_png, None)

    # ---- OBJ
    put("obj-empty.obj", "", "no triangles")
    put("obj-garbage.obj", bytes((i * 37 + 11) % 256 for i in range(600)), "")
    put("obj-comments-only.obj", "# nothing here\n\n# still nothing\n", "no triangles")
    put("obj-bad-number.obj", "v 0 0 0\nv 1 abc 0\nv 0 1 0\nf 1 2 3\n", ":2:")
    put("obj-index-out-of-range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", ":4:")
    put("obj-index-zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", ":4:")
    put("obj-negative-beyond.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -7\n", ":4:")
    put("obj-huge-index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n", ":4:")
    put("obj-texcoord-out-of-range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/5 3/1\n", ":5:")
    put("obj-normal-out-of-range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//4\n", ":5:")
    put("obj-not-utf8.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\xff\xfe\xfd f 1 2 3\n", "")
    put("obj-short-vertex.obj", "v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", ":1:")
    put("obj-nul-bytes.obj", b"\0" * 4096, "")

    # ---- STL
    tris = CUBE_F
    put("stl-empty.stl", b"", "STL")
    put("stl-header-only.stl", b"x" * 80, "STL")
    put("stl-truncated-binary.stl", stl_binary(tris)[:84 + 50 * 5 + 20], "truncated")
    put("stl-count-huge.stl", stl_binary(tris[:1], count=0xFFFFFFFF), "4294967295 triangles")
    put("stl-zero-triangles.stl", stl_binary([], count=0), "no triangles")
    put("stl-ascii-short-vertex.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 1 2\nvertex 0 0 0\nvertex 1 1 1\nendloop\nendfacet\nendsolid x\n", "STL")
    put("stl-ascii-truncated.stl", stl_ascii(tris)[:300], "STL")
    put("stl-ascii-bad-number.stl", stl_ascii(tris[:1]).replace("vertex -1 -1 -1", "vertex -1 x -1"), "STL")

    # ---- PLY
    put("ply-not-ply.ply", "this is not a ply file\n", "PLY")
    put("ply-header-only.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n", "PLY")
    put("ply-bad-format.ply", ply_ascii().replace("format ascii", "format xml"), "PLY")
    put("ply-huge-vertex-count.ply", ply_ascii(nv=4000000000), "4000000000")
    put("ply-huge-face-count.ply", ply_ascii(nf=3000000000), "3000000000")
    put("ply-binary-truncated.ply", ply_binary()[:-30], "PLY")
    put("ply-no-face.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n", "no `face` element")
    put("ply-index-out-of-range.ply", ply_ascii(faces=CUBE_F[:-1] + [(1, 2, 80)]), "vertex index 80 is out of range")
    put("ply-negative-index.ply", ply_ascii(faces=CUBE_F[:-1] + [(1, -2, 3)]), "vertex index -2 is out of range")
    put("ply-missing-x.ply", ply_ascii().replace("property float x\n", "property float w\n"), "`x`")
    put("ply-too-few-values.ply", ply_ascii()[:-40], "PLY")

    # ---- glTF / GLB
    good = glb(gltf_doc(len(gltf_bin())), gltf_bin())
    put("glb-truncated.glb", good[:100], "glTF")
    put("glb-bad-magic.glb", b"glTX" + good[4:], "glTF")
    put("glb-length-lies.glb", good[:8] + struct.pack("<I", 1 << 30) + good[12:], "glTF")
    put("gltf-bad-json.gltf", '{ "asset": { "version": "2.0" }, "scenes": [ ', "glTF")
    put("gltf-json-deep.gltf", "[" * 100000 + "]" * 100000, "glTF")
    put("gltf-buffer-missing-file.gltf", json.dumps(gltf_doc(328, uri="missing.bin")), "missing.bin")
    put("gltf-buffer-absolute-missing.gltf", json.dumps(gltf_doc(328, uri="file:///nonexistent/phong/cube.bin")), "cube.bin")
    put("gltf-buffer-too-short.gltf", json.dumps(gltf_doc(1000, uri=data_uri(gltf_bin()))), "buffer 0")
    put("gltf-bad-base64.gltf", json.dumps(gltf_doc(328, uri="data:application/octet-stream;base64,@@@@not base64")), "base64")
    put("gltf-bad-percent-uri.gltf", json.dumps(gltf_doc(328, uri="%FF%FE.bin")), "buffer 0")

    def view_outside(doc):
        doc["bufferViews"][0]["byteOffset"] = 5000
    put("gltf-view-outside-buffer.gltf", json.dumps(gltf_doc(328, view_outside, uri=data_uri(gltf_bin()))), "buffer view 0")

    def accessor_outside(doc):
        doc["accessors"][0]["count"] = 100
    put("gltf-accessor-outside-view.gltf", json.dumps(gltf_doc(328, accessor_outside, uri=data_uri(gltf_bin()))), "accessor 0")

    def accessor_huge(doc):
        doc["accessors"][3]["count"] = 4000000000
    put("gltf-accessor-huge-count.gltf", json.dumps(gltf_doc(328, accessor_huge, uri=data_uri(gltf_bin()))), "accessor 3")

    bad_idx = bytearray(gltf_bin())
    struct.pack_into("<H", bad_idx, 256 + 10, 999)
    put("gltf-index-out-of-range.gltf", json.dumps(gltf_doc(328, uri=data_uri(bytes(bad_idx)))), "index 999 is out of range")

    def cycle(doc):
        doc["nodes"] = [{"mesh": 0, "children": [1]}, {"children": [0]}]
    put("gltf-node-cycle.gltf", json.dumps(gltf_doc(328, cycle, uri=data_uri(gltf_bin()))), "glTF")

    def chain(doc):
        n = 5000
        doc["nodes"] = [{"children": [i + 1]} for i in range(n - 1)] + [{"mesh": 0}]
    put("gltf-node-chain-deep.gltf", json.dumps(gltf_doc(328, chain, uri=data_uri(gltf_bin()))), "deep")

    def no_meshes(doc):
        doc["nodes"] = [{}]
    put("gltf-no-meshes.gltf", json.dumps(gltf_doc(328, no_meshes, uri=data_uri(gltf_bin()))), "no triangles")

    def bad_accessor_ref(doc):
        doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 42
    put("gltf-accessor-index-invalid.gltf", json.dumps(gltf_doc(328, bad_accessor_ref, uri=data_uri(gltf_bin()))), "glTF")

    def many_buffers(doc):
        doc["buffers"] = doc["buffers"] + [{"byteLength": 4, "uri": "data:application/octet-stream;base64,AAAAAA=="}] * 2000
    put("gltf-too-many-buffers.gltf", json.dumps(gltf_doc(328, many_buffers, uri=data_uri(gltf_bin()))), "buffers",
        "--limit gltf-items=1000")

    put("glb-texture-bomb.glb", with_texture(png_bomb(100000, 100000)), "100000×100000")
    put("glb-texture-garbage.glb", with_texture(b"\x89PNG\r\n\x1a\n" + b"garbage" * 20), "image 0")

    # ---- textures, reached from scenes
    def scene_with_texture(name, tex, expect):
        put(name, tex, None)
        put(name + ".toml", f'[[object]]\nmesh = "cube.obj"\ndiffuse_texture = "{name}"\n' + LIGHT, expect)
    scene_with_texture("png-bomb.png", png_bomb(100000, 100000), "100000×100000")
    scene_with_texture("png-bomb-under-size.png", png_bomb(16000, 16000), "pixels")
    scene_with_texture("png-too-wide.png", png_bomb(17000, 1), "17000×1")
    scene_with_texture("png-zero-size.png", png(0, 0, rows=b""), "texture header")
    scene_with_texture("png-truncated.png", good_png[:40], "texture header")
    scene_with_texture("png-bad-crc.png", png(4, 4, crc_ok=False), "texture")
    scene_with_texture("png-garbage.png", bytes((i * 91 + 7) % 256 for i in range(300)), "texture")
    scene_with_texture("not-an-image.png", "just text, not an image\n", "texture")
    put("texture-missing.toml", '[[object]]\nmesh = "cube.obj"\ndiffuse_texture = "no-such-texture.png"\n' + LIGHT, "no-such-texture.png")

    # ---- scene files
    obj = '[[object]]\nmesh = "cube.obj"\n[[light]]\ndirection = [0, 0, 1]\n'
    put("scene-bad-toml.toml", "[output\nwidth = 3\n", ":1:")
    put("scene-wrong-type.toml", '[output]\nwidth = "big"\n' + obj, "width")
    put("scene-unknown-key.toml", "[output]\ncolour = 1\n" + obj, "colour")
    put("scene-unknown-table.toml", "[lights]\nx = 1\n" + obj, "lights")
    put("scene-negative-size.toml", "[output]\nwidth = -5\n" + obj, "width")
    put("scene-absurd-size.toml", "[output]\nwidth = 100000\nheight = 100000\n" + obj, "width")
    put("scene-pixel-budget.toml", "[output]\nwidth = 16384\nheight = 16384\n" + obj, "pixels")
    put("scene-nan-eye.toml", "[camera]\neye = [nan, 0, 5]\n" + obj, "eye")
    put("scene-inf-scale.toml", LIGHT + '[[object]]\nmesh = "cube.obj"\n[object.transform]\nscale = [inf, 1, 1]\n', "scale")
    put("scene-eye-is-target.toml", "[camera]\neye = [0, 0, 0]\ntarget = [0, 0, 0]\n" + obj, "target")
    put("scene-zero-light.toml", obj + "[[light]]\ndirection = [0, 0, 0]\n", "direction")
    put("scene-unknown-light.toml", obj + '[[light]]\nkind = "laser"\ndirection = [0, 0, 1]\n', "laser")
    put("scene-missing-mesh.toml", '[[object]]\nmesh = "nope.obj"\n' + LIGHT, "nope.obj")
    put("scene-dotdot-missing.toml", '[[object]]\nmesh = "../no-such-folder/x.obj"\n' + LIGHT, "x.obj")
    put("scene-absolute-missing.toml", '[[object]]\nmesh = "/nonexistent/phong/abs.obj"\n' + LIGHT, "abs.obj")
    put("scene-not-utf8.toml", b"[output]\nwidth = 10\n# \xff\xfe\n" + obj.encode(), "UTF-8")
    put("scene-deep-array.toml", "x = " + "[" * 50000 + "]" * 50000 + "\n" + obj, ":1:")
    put("scene-no-objects.toml", "[output]\nwidth = 10\n", "object")
    put("scene-mesh-is-folder.toml", '[[object]]\nmesh = "."\n' + LIGHT, "")
    put("scene-near-zero.toml", "[camera]\nnear = 0\n" + obj, "near")
    put("scene-fov-180.toml", "[camera]\nfov_y_deg = 180\n" + obj, "fov_y_deg")
    put("mesh-unknown-extension.xyz", "v 0 0 0\n", "unknown mesh format")
    # valid files over a lowered limit: what a huge scene or glTF JSON gets
    put("scene-over-text-limit.toml", obj, "bytes of text in the scene file", "--limit text-bytes=40")
    put("gltf-over-text-limit.gltf", json.dumps(gltf_doc(328, uri=data_uri(gltf_bin()))), "bytes of glTF JSON",
        "--limit text-bytes=100")

    with open(os.path.join(CORPUS, "expected.tsv"), "w") as f:
        f.write("# file\tpiece of the one-line error (empty: any one-line error)\textra arguments\n")
        for name, e, args in expected:
            f.write(f"{name}\t{e}\t{args}\n")

    # ---- fuzz seeds: small valid files
    seed("obj", "cube.obj", CUBE_OBJ)
    seed("obj", "normals.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\nf 1/1/1 2/1/1 3/1/1\n")
    seed("stl", "cube-binary.stl", stl_binary(CUBE_F))
    seed("stl", "cube-ascii.stl", stl_ascii(CUBE_F))
    seed("ply", "cube-ascii.ply", ply_ascii())
    seed("ply", "cube-binary.ply", ply_binary())
    seed("gltf", "cube.glb", good)
    seed("gltf", "cube-textured.glb", with_texture(good_png))
    seed("gltf", "cube.gltf", json.dumps(gltf_doc(328, uri=data_uri(gltf_bin()))))
    seed("texture", "rgb.png", good_png)
    try:
        from PIL import Image
        buf = io.BytesIO()
        Image.new("RGB", (8, 8), (200, 100, 50)).save(buf, "JPEG")
        seed("texture", "rgb.jpg", buf.getvalue())
    except ImportError:
        print("no Pillow: the JPEG seed is left as it is", file=sys.stderr)
    seed("scene", "full.toml", open(os.path.join(ROOT, "fuzz/scene-seed.toml")).read()
         if os.path.exists(os.path.join(ROOT, "fuzz/scene-seed.toml")) else obj)
    seed("scene", "minimal.toml", obj)
    seed("render", "zeros", b"\0" * 200)
    seed("render", "ramp", bytes(range(256)) * 2)
    print(f"{len(expected)} corpus cases in {CORPUS}")


main()
