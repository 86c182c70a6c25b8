"""A capture bundle written straight from docs/bundle_format.md, independent of
lumiere's own code: the end-to-end tests use it to check that lumiere reads
bundles that other tools write. Includes a minimal PNG encoder (zlib + CRC)."""
import json
import os
import struct
import zlib


def write_png(path, width, height, rows, bits=8, channels=3):
    """rows: list of lists of integer codes (width * channels per row)."""
    colour_type = {1: 0, 3: 2, 4: 6}[channels]
    fmt = ">%d%s" % (width * channels, "B" if bits == 8 else "H")
    raw = b"".join(b"\x00" + struct.pack(fmt, *row) for row in rows)

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, bits, colour_type, 0, 0, 0)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


# A 2 m room: floor, back wall, a lamp in the ceiling, a box; one tag on the back wall.
SCENE_OBJ = """# written by tests/e2e/specbundle.py, not by lumiere
mtllib scene.mtl
v 0 0 0
v 2 0 0
v 2 0 2
v 0 0 2
v 0 2 2
v 2 2 2
v 0.8 1.99 0.8
v 1.2 1.99 0.8
v 1.2 1.99 1.2
v 0.8 1.99 1.2
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 1 0
o floor
usemtl grey
f 1/1/1 4/4/1 3/3/1 2/2/1
o back wall
usemtl grey
f 4//1 3//1 6//1 5//1
o lamp
usemtl light
f -4 -3 -2 -1
g ignored group
o box
usemtl grey
v 0.5 0 0.5
v 0.9 0 0.5
v 0.9 0.4 0.5
v 0.5 0.4 0.5
f 11 14 13 12
"""

SCENE_MTL = """newmtl grey
Kd 0.5 0.5 0.5
newmtl light
Ke 10 9 8
"""


def write_bundle(root, width=64, height=48, frames=None, camera=True, tags=True):
    os.makedirs(os.path.join(root, "frames"), exist_ok=True)
    with open(os.path.join(root, "scene.obj"), "w") as f:
        f.write(SCENE_OBJ)
    with open(os.path.join(root, "scene.mtl"), "w") as f:
        f.write(SCENE_MTL)
    if tags:
        json.dump({"family": "tag36h11", "paper_albedo": {"white": 0.8, "black": 0.04},
                   "tags": [{"id": 7, "size": 0.2,
                             "corners": [[0.9, 0.9, 1.999], [1.1, 0.9, 1.999], [1.1, 1.1, 1.999], [0.9, 1.1, 1.999]]}]},
                  open(os.path.join(root, "tags.json"), "w"))
    if camera:
        json.dump({"width": width, "height": height, "fx": 50.0, "fy": 50.0,
                   "cx": (width - 1) / 2, "cy": (height - 1) / 2, "distortion": [0.01, 0, 0, 0, 0]},
                  open(os.path.join(root, "camera.json"), "w"))
    json.dump({"groups": {"structure": ["floor", "back wall"]}}, open(os.path.join(root, "groups.json"), "w"))
    rows8 = [[(x * 4 + y) % 256 for x in range(width) for _ in range(3)] for y in range(height)]
    rows16 = [[(x * 1000 + y) % 65536 for x in range(width) for _ in range(3)] for y in range(height)]
    write_png(os.path.join(root, "frames", "shot0.png"), width, height, rows8, bits=8)
    write_png(os.path.join(root, "frames", "shot1.png"), width, height, rows16, bits=16)
    if frames is None:
        frames = [{"file": "frames/shot0.png", "response": "srgb", "exposure_scale": 1.0, "shot": 0,
                   "exposure_time_s": 0.01, "analog_gain": 1.0, "device": "spec writer"},
                  {"file": "frames/shot1.png", "response": "gamma:2.2", "exposure_scale": None, "shot": 1}]
    json.dump({"bundle_version": 1, "frames": frames}, open(os.path.join(root, "frames.json"), "w"))
