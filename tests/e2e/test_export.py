#!/usr/bin/env python3
"""End-to-end tests of `lumiere export`: the glTF's structure, the OBJ + MTL,
JSON and maps exports (always), checked against the mappings of
docs/export.md on a hand-made materials.json with every model of the ladder,
and the import by Blender's own glTF importer (exit 77, skipped, without
blender).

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
from harness import expect, main, oiio_pixels  # noqa: E402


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
    """glTF's dielectric F0 from KHR_materials_specular at ior 1.5."""
    s = material["extensions"]["KHR_materials_specular"]
    return [min(0.04 * c, 1) * s["specularFactor"] for c in s["specularColorFactor"]]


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
        g = json.load(open(path))
        expect(g["asset"]["version"] == "2.0", g["asset"])
        expect([m["name"] for m in g["materials"]] == list(materials) or
               sorted(m["name"] for m in g["materials"]) == sorted(materials), g["materials"])
        expect(len(g["meshes"]) == len(materials) == len(g["nodes"]), len(g["meshes"]))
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
        g = json.load(open(path))
        buffer = check_buffers(g)
        by_name = {m["name"]: m for m in g["materials"]}
        expect(sorted(by_name) == sorted(objects), sorted(by_name))
        pbr = {n: m["pbrMetallicRoughness"] for n, m in by_name.items()}
        # A mirror: a smooth metal whose F0 (baseColor) is rs.
        mirror = pbr["ceiling"]
        expect(close(mirror["baseColorFactor"][:3], objects["ceiling"]["rs"]) and mirror["metallicFactor"] == 1 and
               mirror["roughnessFactor"] == 0 and "extensions" not in by_name["ceiling"], by_name["ceiling"])
        # Dielectrics with a specular lobe: baseColor rd, F0 = rs, roughness sqrt(alpha) (0 for a mirror lobe).
        for name, roughness in (("wall_left", 0.0), ("wall_right", 0.3), ("wall_front", 0.2)):
            m = objects[name]
            expect(close(pbr[name]["baseColorFactor"][:3], m["rd"]) and pbr[name]["metallicFactor"] == 0, pbr[name])
            expect(close(pbr[name]["roughnessFactor"], roughness), (name, pbr[name]))
            expect(close(gltf_f0(by_name[name]), m["rs"]), (name, by_name[name]["extensions"]))
            expect(close(by_name[name]["extensions"]["KHR_materials_specular"]["specularFactor"], max(m["rs"])), name)
        # Anisotropic: alpha_t = mix(r^2, 1, s^2) along the tangent = alpha_x = 0.16, alpha_b = r^2 = 0.04.
        aniso = by_name["wall_front"]["extensions"]["KHR_materials_anisotropy"]
        r2 = pbr["wall_front"]["roughnessFactor"] ** 2
        expect(close(r2 + (1 - r2) * aniso["anisotropyStrength"] ** 2, 0.16) and close(r2, 0.04), aniso)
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
        expect(used == {"KHR_materials_specular", "KHR_materials_anisotropy", "KHR_materials_emissive_strength"}, used)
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
    """Kd = rd, Ks = rs, Ns = 2 / alpha^2 - 2, illum 3 for mirrors, Ke, map_Kd with texture coordinates."""
    with tempfile.TemporaryDirectory() as tmp:
        out, objects = ladder_dir(source, tmp)
        os.makedirs(os.path.join(tmp, "export"))
        path = os.path.join(tmp, "export", "room.obj")
        export(lumiere, out, "obj", path)
        mtl = parse_mtl(open(os.path.join(tmp, "export", "room.mtl")).read())
        expect(sorted(mtl) == sorted(n + "_lumiere" for n in objects), sorted(mtl))
        get = {n: mtl[n + "_lumiere"] for n in objects}
        for name, m in objects.items():
            if "rd" in m:
                expect(close(get[name]["Kd"], m["rd"]), (name, get[name]))
            expect(close(get[name]["Ks"], m.get("rs", [0, 0, 0])), (name, get[name]))
        expect(get["ceiling"]["illum"] == [3] and get["ceiling"]["Ns"] == [1000], get["ceiling"])
        expect(get["wall_left"]["illum"] == [3], get["wall_left"])
        expect(close(get["wall_right"]["Ns"][0], 2 / 0.09 ** 2 - 2, 1e-3) and get["wall_right"]["illum"] == [2],
               get["wall_right"])
        expect(close(get["wall_front"]["Ns"][0], 2 / (0.16 * 0.04) - 2, 1e-3), get["wall_front"])  # alpha^2 = ax ay
        expect(get["floor"]["illum"] == [1] and "Ns" not in get["floor"], get["floor"])
        expect(close(get["lamp"]["Ke"], objects["lamp"]["Ke"]), get["lamp"])
        texture = get["wall_back"]["map_Kd"]
        expect(os.path.isfile(os.path.join(tmp, "export", texture)), texture)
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
        expect(j["wall_right"]["gltf"]["roughnessFactor"] == 0.3 or close(j["wall_right"]["gltf"]["roughnessFactor"], 0.3),
               j["wall_right"])
        expect(j["ceiling"]["gltf"]["metallicFactor"] == 1, j["ceiling"])
        expect(close(j["wall_front"]["gltf"]["KHR_materials_anisotropy"]["anisotropyStrength"], ((0.16 - 0.04) / 0.96) ** 0.5),
               j["wall_front"])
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


def blender_import(blender, path, tmp):
    """Imports the glTF with Blender's own importer: {material: {base, metallic, roughness}}, mesh count."""
    script = os.path.join(tmp, "check.py")
    with open(script, "w") as f:
        f.write(f"""
import json, sys
import numpy
if not hasattr(numpy, "bool"):
    numpy.bool = bool  # Debian's Blender 3.4 glTF importer predates numpy 1.24, which removed numpy.bool
import bpy
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath={path!r})
found = {{}}
for m in bpy.data.materials:
    node = m.node_tree.nodes.get("Principled BSDF") if m.use_nodes else None
    if node:
        found[m.name] = {{"base": list(node.inputs["Base Color"].default_value)[:3],
                         "metallic": node.inputs["Metallic"].default_value,
                         "roughness": node.inputs["Roughness"].default_value,
                         "textured": node.inputs["Base Color"].is_linked}}
print("LUMIERE_RESULT " + json.dumps({{"materials": found, "meshes": len(bpy.data.meshes)}}))
""")
    # Blender embeds its own Python: keep this interpreter's settings out of it.
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "PYENV"))}
    env["PATH"] = ":".join(d for d in env.get("PATH", "").split(":") if ".pyenv" not in d)
    p = subprocess.run([blender, "-b", "--factory-startup", "-P", script], capture_output=True, text=True,
                       timeout=300, env=env)
    lines = [l for l in p.stdout.splitlines() if l.startswith("LUMIERE_RESULT ")]
    expect(lines, p.stdout[-2000:] + p.stderr[-2000:])
    return json.loads(lines[0][len("LUMIERE_RESULT "):])


def case_blender_imports_the_gltf(lumiere, source):
    blender = shutil.which("blender")
    if not blender:
        print("skipped: blender is not installed (apt-get install blender)")
        sys.exit(77)
    with tempfile.TemporaryDirectory() as tmp:
        out, materials = recovered(lumiere, source, tmp)
        path = os.path.join(tmp, "room.gltf")
        export(lumiere, out, "gltf", path)
        result = blender_import(blender, path, tmp)
        print(f"blender imported {len(result['materials'])} materials, {result['meshes']} meshes (recovered room)")
        expect(len(result["materials"]) == len(materials) and result["meshes"] == len(materials), result)
        for name, m in materials.items():
            if "rd" in m and m["model"] == "diffuse":
                expect(close(result["materials"][name]["base"], m["rd"], 1e-5), (name, result["materials"][name]))
        # Every rung of the ladder (hand-made materials.json): one material each, the factors as mapped.
        ladder, objects = ladder_dir(source, tmp)
        path = os.path.join(tmp, "ladder.gltf")
        export(lumiere, ladder, "gltf", path)
        g = {m["name"]: m["pbrMetallicRoughness"] for m in json.load(open(path))["materials"]}
        result = blender_import(blender, path, tmp)
        print(f"blender imported {len(result['materials'])} materials, {result['meshes']} meshes (ladder models)")
        expect(sorted(result["materials"]) == sorted(objects) and result["meshes"] == len(objects), result)
        for name, m in result["materials"].items():
            expect(close(m["metallic"], g[name]["metallicFactor"], 1e-5) and
                   close(m["roughness"], g[name]["roughnessFactor"], 1e-5), (name, m, g[name]))
            expect(m["textured"] == ("baseColorTexture" in g[name]), (name, m))
            if not m["textured"]:
                expect(close(m["base"], g[name]["baseColorFactor"][:3], 1e-5), (name, m, g[name]))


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
                expect(close(pbr["roughnessFactor"], m["alpha"] ** 0.5 if "alpha" in m else 0), (name, gm))
        print("models exported:", sorted(models))
        expect(models & {"specular", "diffuse_specular", "isotropic"}, models)
        blender = shutil.which("blender")
        if blender:
            result = blender_import(blender, path, tmp)
            print(f"blender imported {len(result['materials'])} materials, {result['meshes']} meshes (room_ladder)")
            expect(len(result["materials"]) == len(objects) and result["meshes"] == len(objects), result)


if __name__ == "__main__":
    sys.exit(main(globals()))
