#!/usr/bin/env python3
"""End-to-end tests of `lumiere export`: the glTF's structure (always) and
its import by Blender's own glTF importer (exit 77, skipped, without blender).

usage: test_export.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import base64
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import expect, main  # noqa: E402


def recovered(lumiere, source, tmp):
    out = os.path.join(tmp, "out")
    p = subprocess.run([lumiere, "recover", os.path.join(source, "fixtures/room_diffuse/bundle"), "--out", out, "--quiet"],
                       capture_output=True, text=True, timeout=600)
    expect(p.returncode == 0, p.stderr)
    return out, json.load(open(os.path.join(out, "materials.json")))["objects"]


def export(lumiere, out, fmt, path):
    p = subprocess.run([lumiere, "export", out, "--format", fmt, "--out", path], capture_output=True, text=True, timeout=120)
    expect(p.returncode == 0, p.stderr)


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
            if "rd" in m:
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


def case_blender_imports_the_gltf(lumiere, source):
    blender = shutil.which("blender")
    if not blender:
        print("skipped: blender is not installed (apt-get install blender)")
        sys.exit(77)
    with tempfile.TemporaryDirectory() as tmp:
        out, materials = recovered(lumiere, source, tmp)
        path = os.path.join(tmp, "room.gltf")
        export(lumiere, out, "gltf", path)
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
        found[m.name] = list(node.inputs["Base Color"].default_value)[:3]
print("LUMIERE_RESULT " + json.dumps({{"materials": found, "meshes": len(bpy.data.meshes)}}))
""")
        # Blender embeds its own Python: keep this interpreter's settings out of it.
        env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "PYENV"))}
        env["PATH"] = ":".join(d for d in env.get("PATH", "").split(":") if ".pyenv" not in d)
        p = subprocess.run([blender, "-b", "--factory-startup", "-P", script], capture_output=True, text=True,
                           timeout=300, env=env)
        lines = [l for l in p.stdout.splitlines() if l.startswith("LUMIERE_RESULT ")]
        expect(lines, p.stdout[-2000:] + p.stderr[-2000:])
        result = json.loads(lines[0][len("LUMIERE_RESULT "):])
        print(f"blender imported {len(result['materials'])} materials, {result['meshes']} meshes")
        expect(len(result["materials"]) == len(materials) and result["meshes"] == len(materials), result)
        for name, m in materials.items():
            if "rd" in m:
                expect(all(abs(a - b) < 1e-5 for a, b in zip(result["materials"][name], m["rd"])), (name, result["materials"][name]))


if __name__ == "__main__":
    sys.exit(main(globals()))
