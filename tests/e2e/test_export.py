#!/usr/bin/env python3
"""End-to-end tests of `lumiere export`: the glTF's structure, the OBJ + MTL,
JSON and maps exports, checked against the mappings of docs/export.md on a
hand-made materials.json with every model of the ladder; every glTF through
the Khronos validator (tests/js). The real clients (Blender, three.js) are in
test_clients.py.

usage: test_export.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import base64
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import expect, main, oiio_pixels, validate_gltf as validate  # noqa: E402


LAMBERTIAN_ROUGHNESS = 0.4  # export/export_material.h, kLambertianRoughness
GGX_ALPHA_PER_WARD = 0.925  # export/export_material.h, kGgxAlphaPerWard
LEGACY_MAX_F0 = 0.08  # Blender's legacy OBJ importer clamps Specular to 1 (F0 = 0.08 Specular)


def recovered(lumiere, source, tmp):
    out = os.path.join(tmp, "out")
    p = subprocess.run([lumiere, "recover", os.path.join(source, "fixtures/room_diffuse/bundle"), "--out", out, "--quiet"],
                       capture_output=True, text=True, timeout=600)
    expect(p.returncode == 0, p.stderr)
    return out, json.load(open(os.path.join(out, "materials.json")))["objects"]


def export(lumiere, out, fmt, path, *extra):
    p = subprocess.run([lumiere, "export", out, "--format", fmt, "--out", path, *extra], capture_output=True, text=True,
                       timeout=120)
    expect(p.returncode == 0, p.stderr)


def write_png(path, width, height, rgb):
    """An 8-bit RGB PNG of the codes `rgb` (rows top first, each a list of (r, g, b))."""
    raw = b"".join(b"\0" + bytes(c for px in row for c in px) for row in rgb)
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


MAP_CODES = [[(255, 0, 0), (0, 255, 0)], [(0, 0, 255), (51, 102, 153)]]  # 2 x 2, top row first

# Every model of the ladder on room_diffuse's objects (docs/bundle_format.md's fields).
LADDER = {
    "floor": {"model": "diffuse", "rd": [0.42, 0.33, 0.24], "error": 0.01, "reliable": True, "pixels": 4000},
    "ceiling": {"model": "specular", "rd": [0, 0, 0], "rs": [0.9, 0.8, 0.7]},
    "wall_left": {"model": "diffuse_specular", "rd": [0.3, 0.2, 0.1], "rs": [0.2, 0.1, 0.05]},
    "wall_right": {"model": "isotropic", "rd": [0.5, 0.5, 0.4], "rs": [0.1, 0.1, 0.1], "alpha": 0.09,
                   "rs_stderr": [0.01, 0.01, 0.01], "alpha_stderr": 0.004},
    "wall_front": {"model": "anisotropic", "rd": [0.2, 0.2, 0.2], "rs": [0.3, 0.25, 0.2], "alpha_x": 0.16,
                   "alpha_y": 0.04, "direction": [1, 0, 0]},
    "wall_back": {"model": "textured", "rd": [0.4, 0.4, 0.4], "map": "maps/wall_back_rd.png"},
    "lamp": {"model": "emitter", "Ke": [18, 17, 15]},
    "red_cube": {"model": "diffuse", "rd": [0.6, 0.1, 0.1]},
    "grey_box": {"model": "unobserved"},
}


def ladder_dir(source, tmp, change=None):
    """A recover-like folder holding LADDER as materials.json (edited by change) and the texture."""
    out = os.path.join(tmp, "ladder")
    os.makedirs(os.path.join(out, "maps"))
    write_png(os.path.join(out, "maps/wall_back_rd.png"), 2, 2, MAP_CODES)
    objects = json.loads(json.dumps(LADDER))
    if change:
        change(objects)
    with open(os.path.join(out, "materials.json"), "w") as f:
        json.dump({"lumiere": {"version": "test", "bundle": os.path.join(source, "fixtures/room_diffuse/bundle")},
                   "objects": objects}, f)
    return out, objects


def close(a, b, tol=1e-6):
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(close(x, y, tol) for x, y in zip(a, b))
    return abs(a - b) <= tol


def gltf_f0(material):
    """glTF's dielectric F0 from KHR_materials_specular and KHR_materials_ior (default ior 1.5)."""
    extensions = material["extensions"]
    s = extensions["KHR_materials_specular"]
    ior = extensions.get("KHR_materials_ior", {}).get("ior", 1.5)
    return [min(((ior - 1) / (ior + 1)) ** 2 * c, 1) * s.get("specularFactor", 1) for c in s["specularColorFactor"]]


def check_buffers(g):
    """Every accessor inside its buffer view, views inside the buffer; positions inside their bounds."""
    buffer = base64.b64decode(g["buffers"][0]["uri"].split(",", 1)[1])
    expect(len(buffer) == g["buffers"][0]["byteLength"], "buffer length")
    sizes = {"VEC2": 2, "VEC3": 3, "VEC4": 4}
    for accessor in g["accessors"]:
        view = g["bufferViews"][accessor["bufferView"]]
        n = sizes[accessor["type"]]
        expect(view["byteLength"] == accessor["count"] * 4 * n and view["byteOffset"] + view["byteLength"] <= len(buffer),
               view)
        expect(view["byteOffset"] % 4 == 0, view)
        if "min" in accessor:  # positions: every vertex inside the declared bounds
            floats = struct.unpack_from("<%df" % (accessor["count"] * 3), buffer, view["byteOffset"])
            for i, v in enumerate(floats):
                expect(accessor["min"][i % 3] - 1e-6 <= v <= accessor["max"][i % 3] + 1e-6, (i, v))
    return buffer


def floats(g, buffer, index):
    accessor = g["accessors"][index]
    view = g["bufferViews"][accessor["bufferView"]]
    n = {"VEC2": 2, "VEC3": 3, "VEC4": 4}[accessor["type"]]
    flat = struct.unpack_from("<%df" % (accessor["count"] * n), buffer, view["byteOffset"])
    return [flat[i:i + n] for i in range(0, len(flat), n)]


def srgb(v):
    return 12.92 * v if v <= 0.0031308 else 1.055 * v ** (1 / 2.4) - 0.055


def case_gltf_structure(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        out, materials = recovered(lumiere, source, tmp)
        path = os.path.join(tmp, "room.gltf")
        export(lumiere, out, "gltf", path)
        validate(path)
        g = json.load(open(path))
        expect(g["asset"]["version"] == "2.0", g["asset"])
        expect([m["name"] for m in g["materials"]] == list(materials) or
               sorted(m["name"] for m in g["materials"]) == sorted(materials), g["materials"])
        # A node per mesh, and the registered camera's.
        expect(len(g["meshes"]) == len(materials) == len(g["nodes"]) - 1 and "camera" in g["nodes"][-1],
               len(g["meshes"]))
        buffer = base64.b64decode(g["buffers"][0]["uri"].split(",", 1)[1])
        expect(len(buffer) == g["buffers"][0]["byteLength"], "buffer length")
        for accessor in g["accessors"]:
            view = g["bufferViews"][accessor["bufferView"]]
            expect(view["byteLength"] == accessor["count"] * 12 and view["byteOffset"] + view["byteLength"] <= len(buffer), view)
            if "min" in accessor:  # positions: every vertex inside the declared bounds
                floats = struct.unpack_from("<%df" % (accessor["count"] * 3), buffer, view["byteOffset"])
                for i, v in enumerate(floats):
                    expect(accessor["min"][i % 3] - 1e-6 <= v <= accessor["max"][i % 3] + 1e-6, (i, v))
        by_name = {m["name"]: m for m in g["materials"]}
        for name, m in materials.items():
            gm = by_name[name]
            expect(gm["extras"]["lumiere_model"] == m["model"], gm)
            if "rd" in m and m["model"] == "diffuse":
                expect(gm["pbrMetallicRoughness"]["baseColorFactor"][:3] == m["rd"], (name, gm))
            if m["model"] == "emitter":
                strength = gm.get("extensions", {}).get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1)
                expect(abs(gm["emissiveFactor"][0] * strength - m["Ke"][0]) < 1e-9, gm)
        # OBJ + MTL
        obj = os.path.join(tmp, "room.obj")
        export(lumiere, out, "obj", obj)
        mtl = open(os.path.join(tmp, "room.mtl")).read()
        expect(mtl.count("newmtl") == len(materials) and "Kd" in mtl, mtl[:200])
        p = subprocess.run([lumiere, "info", "--json", os.path.join(source, "fixtures/room_diffuse/bundle")],
                           capture_output=True, text=True)
        expect(p.returncode == 0, p.stderr)


def case_gltf_ladder_models(lumiere, source):
    """Each rung's glTF material follows docs/export.md's mapping; extensions declared; tangents and UVs."""
    with tempfile.TemporaryDirectory() as tmp:
        out, objects = ladder_dir(source, tmp)
        path = os.path.join(tmp, "ladder.gltf")
        export(lumiere, out, "gltf", path)
        validate(path)
        g = json.load(open(path))
        buffer = check_buffers(g)
        by_name = {m["name"]: m for m in g["materials"]}
        expect(sorted(by_name) == sorted(objects), sorted(by_name))
        pbr = {n: m["pbrMetallicRoughness"] for n, m in by_name.items()}
        expect("cameras" not in g, "a camera without registration.json")
        # A mirror: a smooth metal whose F0 (baseColor) is rs.
        mirror = pbr["ceiling"]
        expect(close(mirror["baseColorFactor"][:3], objects["ceiling"]["rs"]) and mirror["metallicFactor"] == 1 and
               mirror["roughnessFactor"] == 0 and "extensions" not in by_name["ceiling"], by_name["ceiling"])
        # Dielectrics with a specular lobe: baseColor rd, F0 = rs through KHR_materials_ior (specularFactor 1,
        # specularColorFactor 1 in its largest channel), roughness sqrt(0.925 alpha) (0 for a mirror lobe).
        for name, alpha in (("wall_left", 0.0), ("wall_right", 0.09), ("wall_front", 0.04)):
            m = objects[name]
            expect(close(pbr[name]["baseColorFactor"][:3], m["rd"]) and pbr[name]["metallicFactor"] == 0, pbr[name])
            expect(close(pbr[name]["roughnessFactor"], (GGX_ALPHA_PER_WARD * alpha) ** 0.5), (name, pbr[name]))
            expect(close(gltf_f0(by_name[name]), m["rs"]), (name, by_name[name]["extensions"]))
            specular = by_name[name]["extensions"]["KHR_materials_specular"]
            expect(specular["specularFactor"] == 1 and close(max(specular["specularColorFactor"]), 1), (name, specular))
        # Lambertian surfaces: no specular layer (factor 0), roughness 0.4 (docs/export.md).
        for name in ("floor", "wall_back", "red_cube", "grey_box"):
            specular = by_name[name]["extensions"]["KHR_materials_specular"]
            expect(specular["specularFactor"] == 0 and close(pbr[name]["roughnessFactor"], LAMBERTIAN_ROUGHNESS) and
                   "KHR_materials_ior" not in by_name[name]["extensions"], (name, by_name[name]))
        # Anisotropic: alpha_t = mix(r^2, 1, s^2) along the tangent = 0.925 alpha_x, alpha_b = r^2 = 0.925 alpha_y.
        aniso = by_name["wall_front"]["extensions"]["KHR_materials_anisotropy"]
        r2 = pbr["wall_front"]["roughnessFactor"] ** 2
        expect(close(r2 + (1 - r2) * aniso["anisotropyStrength"] ** 2, GGX_ALPHA_PER_WARD * 0.16) and
               close(r2, GGX_ALPHA_PER_WARD * 0.04), aniso)
        names = [n["name"] for n in g["nodes"]]
        mesh = g["meshes"][g["nodes"][names.index("wall_front")]["mesh"]]
        attributes = mesh["primitives"][0]["attributes"]
        expect("TANGENT" in attributes, attributes)
        tangents, normals = floats(g, buffer, attributes["TANGENT"]), floats(g, buffer, attributes["NORMAL"])
        for t, n in zip(tangents, normals):  # unit, in the plane, along direction x (the rougher axis), w = 1
            expect(close(t[:3], (1, 0, 0), 1e-6) and t[3] == 1 and abs(sum(a * b for a, b in zip(t, n))) < 1e-6, (t, n))
        for name in objects:
            if name != "wall_front":
                other = g["meshes"][g["nodes"][names.index(name)]["mesh"]]["primitives"][0]["attributes"]
                expect("TANGENT" not in other, (name, other))
        # Textured: a PNG texture, UVs in [0, 1] on the quad, factor 1.
        tex = pbr["wall_back"]
        expect(tex["baseColorFactor"] == [1, 1, 1, 1] and "baseColorTexture" in tex, tex)
        image = g["images"][g["textures"][tex["baseColorTexture"]["index"]]["source"]]
        expect(base64.b64decode(image["uri"].split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n", image["uri"][:40])
        uv_mesh = g["meshes"][g["nodes"][names.index("wall_back")]["mesh"]]["primitives"][0]["attributes"]
        uvs = floats(g, buffer, uv_mesh["TEXCOORD_0"])
        expect(sorted(set(uvs)) == [(0, 0), (0, 1), (1, 0), (1, 1)] and len(uvs) == 6, uvs)
        # Emitter as before; extensionsUsed exactly the extensions the materials use.
        lamp = by_name["lamp"]
        strength = lamp["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"]
        expect(close([c * strength for c in lamp["emissiveFactor"]], objects["lamp"]["Ke"]), lamp)
        used = set()
        for m in g["materials"]:
            used |= set(m.get("extensions", {}))
        expect(used == {"KHR_materials_specular", "KHR_materials_ior", "KHR_materials_anisotropy",
                        "KHR_materials_emissive_strength"}, used)
        expect(sorted(g["extensionsUsed"]) == sorted(used) and "extensionsRequired" not in g, g.get("extensionsUsed"))
        expect(by_name["wall_right"]["extras"]["lumiere_model"] == "isotropic", by_name["wall_right"]["extras"])


def parse_mtl(text):
    materials, current = {}, None
    for line in text.splitlines():
        words = line.split()
        if not words or words[0].startswith("#"):
            continue
        if words[0] == "newmtl":
            current = materials.setdefault(words[1], {})
        else:
            current[words[0]] = [float(w) for w in words[1:]] if words[0] != "map_Kd" else words[1]
    return materials


def case_obj_mtl_ladder(lumiere, source):
    """docs/export.md's MTL table (written for Blender's importers): Kd, Ka (metallic), Ks = rs / 0.08, Ns from
    the roughness, Pr, Pm, illum; Ke; map_Kd a PNG copied beside the OBJ with its EXR, unseen texels filled."""
    with tempfile.TemporaryDirectory() as tmp:
        out, objects = ladder_dir(source, tmp)
        os.makedirs(os.path.join(tmp, "export"))
        path = os.path.join(tmp, "export", "room.obj")
        p = subprocess.run([lumiere, "export", out, "--format", "obj", "--out", path, "--json"], capture_output=True,
                           text=True, timeout=120)
        expect(p.returncode == 0, p.stderr)
        report = json.loads(p.stdout)
        mtl = parse_mtl(open(os.path.join(tmp, "export", "room.mtl")).read())
        expect(sorted(mtl) == sorted(n + "_lumiere" for n in objects), sorted(mtl))
        get = {n: mtl[n + "_lumiere"] for n in objects}
        ns = lambda r: 1000 * (1 - r) ** 2  # Blender: roughness = 1 - sqrt(Ns / 1000)
        for name, m in objects.items():
            g = get[name]
            if m["model"] == "specular":  # a metal: base colour rs, Ka 1 (Blender's metallic), smooth
                expect(close(g["Kd"], m["rs"]) and g["Ka"] == [1, 1, 1] and g["Ns"] == [1000] and g["illum"] == [3] and
                       g["Pm"] == [1] and g["Pr"] == [0], (name, g))
                continue
            if "rd" in m:
                expect(close(g["Kd"], m["rd"]), (name, g))
            expect(g["Ka"] == [0, 0, 0] and g["Pm"] == [0], (name, g))
            if "rs" in m:  # a dielectric with a lobe: Blender's Specular = mean(Ks) gives F0 = mean(rs)
                expect(close(g["Ks"], [c / 0.08 for c in m["rs"]], 1e-6) and g["illum"] == [2], (name, g))
            else:
                expect("Ks" not in g and g["illum"] == [1], (name, g))
            expect(close(g["Ns"][0], ns(g["Pr"][0]), 1e-3), (name, g))
        expect(close(get["wall_right"]["Pr"][0], (GGX_ALPHA_PER_WARD * 0.09) ** 0.5, 1e-6), get["wall_right"])
        expect(close(get["wall_front"]["Pr"][0], (GGX_ALPHA_PER_WARD * (0.16 * 0.04) ** 0.5) ** 0.5, 1e-6),
               get["wall_front"])  # MTL has no anisotropy: the geometric mean alpha
        expect(get["wall_left"]["Pr"] == [0], get["wall_left"])
        expect(close(get["floor"]["Pr"][0], LAMBERTIAN_ROUGHNESS, 1e-6), get["floor"])
        expect(close(get["lamp"]["Ke"], objects["lamp"]["Ke"]), get["lamp"])
        # The texture: an 8-bit sRGB PNG beside the OBJ (and the map's EXR), named in the export's JSON.
        texture = get["wall_back"]["map_Kd"]
        expect(texture == "room_wall_back_rd.png" and os.path.isfile(os.path.join(tmp, "export", texture)), texture)
        expect(os.path.isfile(os.path.join(tmp, "export", "room_wall_back_rd.exr")), os.listdir(os.path.join(tmp, "export")))
        expect(report["maps"]["wall_back"] == {"png": "room_wall_back_rd.png", "exr": "room_wall_back_rd.exr",
                                               "unseen_texels_filled": 0}, report["maps"])
        expect(sorted(os.path.basename(w) for w in report["written"]) ==
               ["room.mtl", "room.obj", "room_wall_back_rd.exr", "room_wall_back_rd.png"], report["written"])
        expect(all("map_Kd" not in v for n, v in get.items() if n != "wall_back"), get)
        obj = open(path).read().splitlines()
        start = obj.index("o wall_back")
        faces = [l for l in obj[start:] if l.startswith("f ")][:1]
        expect(faces and all("/" in w for w in faces[0].split()[1:]), faces)
        vts = [l for l in obj if l.startswith("vt ")]
        expect(len(vts) == 4, vts)


def case_outputs_make_their_folder(lumiere, source):
    """Every format makes the folder its --out names; an error names the path given, not a
    temporary file."""
    with tempfile.TemporaryDirectory() as tmp:
        out, _ = ladder_dir(source, tmp)
        for fmt, name in (("gltf", "x.gltf"), ("obj", "x.obj"), ("json", "x.json"), ("maps", "maps")):
            path = os.path.join(tmp, "new", fmt, name)
            export(lumiere, out, fmt, path)
            expect(os.path.exists(path), f"{fmt}: {path} not written")
        expect(os.path.exists(os.path.join(tmp, "new", "obj", "x.mtl")), "no MTL beside the OBJ")
        blocked = os.path.join(tmp, "a_file")
        open(blocked, "w").close()
        p = subprocess.run([lumiere, "export", out, "--format", "gltf", "--out", os.path.join(blocked, "x.gltf")],
                           capture_output=True, text=True, timeout=120)
        expect(p.returncode != 0 and blocked in p.stderr and ".tmp." not in p.stderr, (p.returncode, p.stderr))


def case_json_export(lumiere, source):
    """One entry per object: its model, its parameters as given, and the glTF / MTL mappings."""
    with tempfile.TemporaryDirectory() as tmp:
        out, objects = ladder_dir(source, tmp)
        path = os.path.join(tmp, "materials_export.json")
        export(lumiere, out, "json", path)
        j = json.load(open(path))["objects"]
        expect(sorted(j) == sorted(objects), sorted(j))
        for name, m in objects.items():
            e = j[name]
            expect(e["model"] == m["model"], (name, e))
            for key in ("rd", "rs", "alpha", "alpha_x", "alpha_y", "direction", "Ke", "map"):
                if key in m and not (key == "rd" and m["model"] == "emitter"):
                    expect(e[key] == m[key] if not isinstance(m[key], list) else close(e[key], m[key]), (name, key, e))
            expect("gltf" in e and "mtl" in e, e)
        expect(close(j["wall_right"]["gltf"]["roughnessFactor"], (GGX_ALPHA_PER_WARD * 0.09) ** 0.5), j["wall_right"])
        expect(j["ceiling"]["gltf"]["metallicFactor"] == 1, j["ceiling"])
        a, big = GGX_ALPHA_PER_WARD * 0.04, GGX_ALPHA_PER_WARD * 0.16
        expect(close(j["wall_front"]["gltf"]["KHR_materials_anisotropy"]["anisotropyStrength"], ((big - a) / (1 - a)) ** 0.5),
               j["wall_front"])
        expect(close(gltf_f0({"extensions": j["wall_right"]["gltf"]}), objects["wall_right"]["rs"]), j["wall_right"])
        expect(j["floor"]["pixels"] == 4000 and j["floor"]["reliable"] is True, j["floor"])
        p = subprocess.run([lumiere, "export", "--help"], capture_output=True, text=True)
        expect("json" in p.stdout and "maps" in p.stdout, p.stdout)


def case_maps_export(lumiere, source):
    """maps/: EXR + PNG per parameter per object, constant maps of the given size, the texture for textured."""
    with tempfile.TemporaryDirectory() as tmp:
        out, objects = ladder_dir(source, tmp)
        folder = os.path.join(tmp, "maps_out")
        export(lumiere, out, "maps", folder)
        index = json.load(open(os.path.join(folder, "maps.json")))["objects"]
        expected = {"floor": ["rd"], "ceiling": ["rd", "rs"], "wall_left": ["rd", "rs"], "wall_right": ["rd", "rs", "alpha"],
                    "wall_front": ["rd", "rs", "alpha_x", "alpha_y"], "wall_back": ["rd"], "red_cube": ["rd"]}
        expect(sorted(index) == sorted(expected), sorted(index))
        for name, params in expected.items():
            expect(sorted(index[name]["files"]) == sorted(params), (name, index[name]))
            for p in params:
                for ext, magic in ((".exr", b"\x76\x2f\x31\x01"), (".png", b"\x89PNG")):
                    f = os.path.join(folder, f"{name}_{p}{ext}")
                    expect(os.path.isfile(f) and open(f, "rb").read(4) == magic, f)
        expect(not [f for f in os.listdir(tmp) if ".partial" in f], os.listdir(tmp))
        pixels = oiio_pixels(os.path.join(folder, "wall_right_rd.exr"))
        if pixels is None:
            print("oiiotool not installed: map values not checked")
            return
        expect(len(pixels) == 16 and all(close(px, (0.5, 0.5, 0.4), 1e-6) for px in pixels), pixels[:2])
        png = oiio_pixels(os.path.join(folder, "wall_right_rd.png"))
        expect(len(png) == 16 and all(close(px[:3], [srgb(v) for v in (0.5, 0.5, 0.4)], 0.6 / 255) for px in png), png[:2])
        alpha = oiio_pixels(os.path.join(folder, "wall_right_alpha.png"))
        expect(all(close(px[0], 0.09, 0.6 / 255) for px in alpha), alpha[:2])  # linear grey, no curve
        rs = oiio_pixels(os.path.join(folder, "ceiling_rs.exr"))
        expect(all(close(px, (0.9, 0.8, 0.7), 1e-6) for px in rs), rs[:2])
        texture = oiio_pixels(os.path.join(folder, "wall_back_rd.exr"))
        want = [tuple(c / 255 for c in px) for row in MAP_CODES for px in row]
        expect(len(texture) == 4 and all(close(a, b, 1e-6) for a, b in zip(texture, want)), (texture, want))
        export(lumiere, out, "maps", folder, "--map-size", "2")  # replaces the folder as a whole
        expect(len(oiio_pixels(os.path.join(folder, "floor_rd.exr"))) == 4, "map size")


def case_edge_inputs_export_cleanly(lumiere, source):
    """What an adversarial review found: an rs so small its ior rounds to 1 (a valid glTF, no specular layer), an
    emitter under 1 (emissiveFactor = Ke, not brighter), `--out x.mtl` for the OBJ (refused), a map that cannot
    be read (nothing written, not even the folder), a `map` on a model that has none (ignored)."""
    with tempfile.TemporaryDirectory() as tmp:
        def tiny(objects):
            objects["wall_left"]["rs"] = [1e-40] * 3
            objects["lamp"]["Ke"] = [0.5, 0.25, 0.1]
            objects["ceiling"]["map"] = "maps/wall_back_rd.png"  # a mirror: no rd map
        out, _ = ladder_dir(source, tmp, tiny)
        for fmt in ("gltf", "glb"):
            path = os.path.join(tmp, "x." + fmt)
            export(lumiere, out, fmt, path)
            validate(path)
        g = {m["name"]: m for m in json.load(open(os.path.join(tmp, "x.gltf")))["materials"]}
        expect(g["wall_left"]["extensions"]["KHR_materials_specular"]["specularFactor"] == 0, g["wall_left"])
        expect(close(g["lamp"]["emissiveFactor"], [0.5, 0.25, 0.1]) and
               "KHR_materials_emissive_strength" not in g["lamp"].get("extensions", {}), g["lamp"])
        expect("baseColorTexture" not in g["ceiling"]["pbrMetallicRoughness"], g["ceiling"])
        p = subprocess.run([lumiere, "export", out, "--format", "obj", "--out", os.path.join(tmp, "o", "x.mtl")],
                           capture_output=True, text=True, timeout=120)
        expect(p.returncode == 2 and "x.mtl" in p.stderr and not os.path.exists(os.path.join(tmp, "o")), p.stderr)
        open(os.path.join(out, "maps", "wall_back_rd.png"), "w").write("not a PNG")
        for fmt, name in (("obj", "x.obj"), ("gltf", "x.gltf")):
            folder = os.path.join(tmp, "bad_" + fmt)
            p = subprocess.run([lumiere, "export", out, "--format", fmt, "--out", os.path.join(folder, name)],
                               capture_output=True, text=True, timeout=120)
            expect(p.returncode != 0 and "wall_back_rd.png" in p.stderr and not os.path.exists(folder),
                   (fmt, p.returncode, p.stderr, os.path.exists(folder)))


def exr_metadata(path):
    """An EXR's lumiere:* header attributes, through oiiotool."""
    tool = shutil.which("oiiotool")
    expect(tool, "oiiotool is not installed (scripts/setup installs openimageio-tools)")
    p = subprocess.run([tool, "--info", "-v", path], capture_output=True, text=True)
    expect(p.returncode == 0, p.stderr)
    found = {}
    for line in p.stdout.splitlines():
        key, _, value = line.strip().partition(": ")
        if key.startswith("lumiere:"):
            found[key] = value.strip('"')
    return found


def case_exr_outputs_say_what_they_hold(lumiere, source):
    """Every EXR lumiere writes names lumiere's version, what its pixels are and their units (radiance or
    reflectance), and the radiance images the frame and shot they came from."""
    with tempfile.TemporaryDirectory() as tmp:
        out, _ = recovered(lumiere, source, tmp)
        version = subprocess.run([lumiere, "--version"], capture_output=True, text=True).stdout.split()[1]
        for name in ("synthetic.exr", "difference.exr"):
            m = exr_metadata(os.path.join(out, name))
            expect(m.get("lumiere:version") == version and "radiance" in m.get("lumiere:units", "") and
                   m.get("lumiere:frame", "").startswith("frames/") and m.get("lumiere:shot") == "0" and
                   "lumiere:exposure_scale" in m and m.get("lumiere:quantity"), (name, m))
        ladder, _ = ladder_dir(source, tmp)
        export(lumiere, ladder, "maps", os.path.join(tmp, "maps"))
        export(lumiere, ladder, "obj", os.path.join(tmp, "obj", "room.obj"))
        for path, what in ((os.path.join(tmp, "maps", "wall_back_rd.exr"), "diffuse reflectance"),
                           (os.path.join(tmp, "maps", "wall_right_alpha.exr"), "alpha"),
                           (os.path.join(tmp, "obj", "room_wall_back_rd.exr"), "diffuse reflectance")):
            m = exr_metadata(path)
            expect(m.get("lumiere:version") == version and what in m.get("lumiere:quantity", "") and
                   m.get("lumiere:units"), (path, m))
        print("EXR metadata:", exr_metadata(os.path.join(out, "synthetic.exr")))


def case_bad_materials_are_named(lumiere, source):
    """Bad input stops with an error naming materials.json and the field."""
    def drop_alpha(o):
        del o["wall_right"]["alpha"]

    def bad_rs(o):
        o["ceiling"]["rs"] = [1.5, 0.8, 0.7]

    def bad_model(o):
        o["floor"]["model"] = "glossy"

    def no_direction(o):
        del o["wall_front"]["direction"]

    for change, field in ((drop_alpha, "wall_right.alpha"), (bad_rs, "ceiling.rs[0]"), (bad_model, "floor.model"),
                          (no_direction, "wall_front.direction")):
        with tempfile.TemporaryDirectory() as tmp:
            out, _ = ladder_dir(source, tmp, change)
            p = subprocess.run([lumiere, "export", out, "--format", "gltf", "--out", os.path.join(tmp, "x.gltf")],
                               capture_output=True, text=True, timeout=120)
            expect(p.returncode != 0 and "materials.json" in p.stderr and field in p.stderr, (field, p.stderr))
            expect(not os.path.exists(os.path.join(tmp, "x.gltf")), "partial output")


def case_recovered_ladder_exports(lumiere, source):
    """room_ladder's recovery (mirrors, diffuse + specular, isotropic Ward) exports with every object mapped."""
    bundle = os.path.join(source, "fixtures/room_ladder/bundle")
    if not os.path.isfile(os.path.join(bundle, "scene.obj")):
        print("skipped: fixtures/room_ladder/bundle is not there (being regenerated?)")
        sys.exit(77)
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        p = subprocess.run([lumiere, "recover", bundle, "--out", out, "--quiet"], capture_output=True, text=True,
                           timeout=600)
        expect(p.returncode == 0, p.stderr)
        objects = json.load(open(os.path.join(out, "materials.json")))["objects"]
        path = os.path.join(tmp, "ladder.gltf")
        export(lumiere, out, "gltf", path)
        g = json.load(open(path))
        check_buffers(g)
        by_name = {m["name"]: m for m in g["materials"]}
        expect(sorted(by_name) == sorted(objects), sorted(by_name))
        models = set()
        for name, m in objects.items():
            gm, models = by_name[name], models | {m["model"]}
            pbr = gm["pbrMetallicRoughness"]
            expect(gm["extras"]["lumiere_model"] == m["model"], gm)
            if m["model"] == "specular":
                expect(pbr["metallicFactor"] == 1 and close(pbr["baseColorFactor"][:3], m["rs"]), (name, gm))
            elif m["model"] in ("diffuse_specular", "isotropic"):
                expect(close(gltf_f0(gm), m["rs"]) and close(pbr["baseColorFactor"][:3], m["rd"]), (name, gm))
                expect(close(pbr["roughnessFactor"], (GGX_ALPHA_PER_WARD * m["alpha"]) ** 0.5 if "alpha" in m else 0), (name, gm))
        print("models exported:", sorted(models))
        expect(models & {"specular", "diffuse_specular", "isotropic"}, models)
        validate(path)


if __name__ == "__main__":
    sys.exit(main(globals()))
