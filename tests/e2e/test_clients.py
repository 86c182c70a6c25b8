#!/usr/bin/env python3
"""lumiere's exports read by real clients: Blender 3.4's own importers (glTF, both OBJ importers) and a
Cycles render from the exported camera against the photo (blender_check.py), and three.js in Debian's
Chromium (tests/js/view.*). scripts/setup installs blender, nodejs and the npm packages: no skip.

usage: test_clients.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import base64
import json
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import expect, main, oiio_pixels, validate_gltf as validate  # noqa: E402
from test_export import (GGX_ALPHA_PER_WARD, LAMBERTIAN_ROUGHNESS, LEGACY_MAX_F0, close, export,  # noqa: E402
                         ladder_dir)


def blender_env():
    """Blender embeds its own Python: keep this interpreter's settings out of it."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "PYENV"))}
    env["PATH"] = ":".join(d for d in env.get("PATH", "").split(":") if ".pyenv" not in d)
    return env


def blender_reads(path, fmt, tmp, **config):
    """What Blender's own importer (gltf, obj: wm.obj_import, obj_legacy: import_scene.obj) makes of an export:
    tests/e2e/blender_check.py's result."""
    blender = shutil.which("blender")
    expect(blender, "blender is not installed (scripts/setup installs it)")
    config_path = os.path.join(tmp, f"blender_{fmt}.json")
    with open(config_path, "w") as f:
        json.dump({"format": fmt, "path": path, **config}, f)
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "blender_check.py")
    p = subprocess.run([blender, "-b", "--factory-startup", "-P", script, "--", config_path], capture_output=True,
                       text=True, timeout=600, env=blender_env())
    lines = [l for l in p.stdout.splitlines() if l.startswith("LUMIERE_RESULT ")]
    expect(lines, p.stdout[-3000:] + p.stderr[-2000:])
    return json.loads(lines[0][len("LUMIERE_RESULT "):])


def case_blender_reads_every_model(lumiere, source):
    """Every model of the ladder (the hand-made materials.json) as glTF, .glb and OBJ, read by Blender's own
    importers (glTF; wm.obj_import and the legacy import_scene.obj): each Principled BSDF as expected_principled
    says, the floor's normal +Z; the .gltf and .glb pass the Khronos validator."""
    with tempfile.TemporaryDirectory() as tmp:
        ladder, objects = ladder_dir(source, tmp)
        paths = {"gltf": os.path.join(tmp, "ladder.gltf"), "glb": os.path.join(tmp, "ladder.glb"),
                 "obj": os.path.join(tmp, "obj", "ladder.obj")}
        for fmt, path in paths.items():
            export(lumiere, ladder, fmt, path)
        validate(paths["gltf"], paths["glb"])
        for fmt, path in (("gltf", paths["gltf"]), ("gltf", paths["glb"]), ("obj", paths["obj"]),
                          ("obj_legacy", paths["obj"])):
            result = blender_reads(path, fmt, tmp)
            suffix = "" if fmt == "gltf" else "_lumiere"
            expect(sorted(result["materials"]) == sorted(n + suffix for n in objects) and
                   result["meshes"] == len(objects), (sorted(result["materials"]), result["meshes"]))
            for name, m in objects.items():
                check_principled(name, result["materials"][name + suffix], m, fmt)
            expect(close(result["floor_normal"], [0, 0, 1], 1e-3), result["floor_normal"])
            print(f"blender ({fmt}, {os.path.basename(path)}): {len(objects)} materials as expected, floor +Z")


def luminance(c):
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]




def expected_principled(m, fmt):
    """What materials.json's entry m should become in a Principled BSDF: base colour, metallic, roughness, F0
    (Blender's 0.08 Specular for a dielectric, as luminance: one number cannot hold a colour)."""
    model = m["model"]
    rd = m.get("rd") or [0.5] * 3
    if model == "specular":
        return {"base": m["rs"], "metallic": 1, "roughness": 0, "f0": None}
    rs = m.get("rs") if model in ("diffuse_specular", "isotropic", "anisotropic") else None
    if model == "isotropic":
        roughness = (GGX_ALPHA_PER_WARD * m["alpha"]) ** 0.5
    elif model == "anisotropic":  # glTF: the base roughness of KHR_materials_anisotropy; MTL: the geometric mean
        a = min(m["alpha_x"], m["alpha_y"]) if fmt == "gltf" else (m["alpha_x"] * m["alpha_y"]) ** 0.5
        roughness = (GGX_ALPHA_PER_WARD * a) ** 0.5
    else:  # a Lambertian surface's: Blender's Burley diffuse is closest to Lambertian there (docs/export.md)
        roughness = 0 if model == "diffuse_specular" else LAMBERTIAN_ROUGHNESS
    f0 = luminance(rs) if rs else 0
    return {"base": rd, "metallic": 0, "roughness": roughness, "f0": min(f0, LEGACY_MAX_F0) if fmt == "obj_legacy" else f0}


def check_principled(name, got, m, fmt):
    want = expected_principled(m, fmt)
    if m["model"] == "textured":
        expect(got["textured"], (name, got))
    else:
        expect(close(got["base"], want["base"], 0.02), (name, "base colour", got, want))
    expect(close(got["metallic"], want["metallic"], 0.02), (name, "metallic", got, want))
    expect(close(got["roughness"], want["roughness"], 0.02), (name, "roughness", got, want))
    if want["f0"] is not None:
        expect(close(0.08 * got["specular"], want["f0"], 0.02), (name, "F0", got, want))
    if m["model"] == "emitter":
        emitted = [c * got["emission_strength"] for c in got["emission"]]
        expect(close(emitted, m["Ke"], 0.02 * max(m["Ke"])), (name, "emission", got, m["Ke"]))


def check_render(result, what, looser):
    """Per object, the Cycles render's mean colour from the exported camera within 10% of the photo's (relative
    to the photo's colour's length), or within looser[name] = (bound, why). Returns the worst error and the
    objects over their bound."""
    worst, failed = 0, []
    for name, r in sorted(result["render"].items()):
        if r["blocks"] < 20:
            continue
        p = r["photo"]
        error = sum((a - b) ** 2 for a, b in zip(r["render"], p)) ** 0.5 / max(1e-9, sum(b * b for b in p) ** 0.5)
        bound = looser.get(name, (0.10, ""))[0]
        print(f"  {what} {name:14s} {r['blocks']:5d} blocks: photo {p[0]:.4f} {p[1]:.4f} {p[2]:.4f}  "
              f"render {r['render'][0]:.4f} {r['render'][1]:.4f} {r['render'][2]:.4f}  {100 * error:5.1f}%"
              + (f" (bound {100 * bound:.0f}%: {looser[name][1]})" if name in looser else ""))
        if name not in looser:
            worst = max(worst, error)
        if error > bound:
            failed.append(name)
    return worst, failed


TRUTH_MODELS = {"diffuse": "diffuse", "emitter": "emitter", "specular": "specular",
                "diffuse_specular": "diffuse_specular", "isotropic": "isotropic", "anisotropic": "anisotropic",
                "textured": "textured"}


def truth_folder(fixture, out, tmp):
    """A copy of the recover folder `out` whose materials.json holds the fixture's true materials (truth.json;
    the poster keeps its recovered map): what the exports must reproduce in a renderer, whatever recovery got."""
    truth = json.load(open(os.path.join(fixture, "truth.json")))["materials"]
    folder = os.path.join(tmp, "truth")
    shutil.copytree(out, folder)
    doc = json.load(open(os.path.join(folder, "materials.json")))
    for name, t in truth.items():
        m = {"model": TRUTH_MODELS[t["type"]]}
        for key in ("rd", "rs", "alpha", "alpha_x", "alpha_y", "direction", "Ke"):
            if key in t:
                m[key] = t[key]
        if m["model"] == "textured":
            m["map"] = doc["objects"][name]["map"]
        doc["objects"][name] = m
    with open(os.path.join(folder, "materials.json"), "w") as f:
        json.dump(doc, f)
    return folder, doc


def blender_check(lumiere, source, tmp, out, what, looser, fixture="room_ladder"):
    """Exports the recover-like folder `out` as glTF and OBJ; Blender's importers must read every material as
    its materials.json says, the floor +Z, the glTF's camera; a Cycles render from that camera per object
    within 10% of the photo (check_render; looser: {format: {object: (bound, why)}})."""
    bundle = os.path.join(source, "fixtures", fixture, "bundle")
    doc = json.load(open(os.path.join(out, "materials.json")))
    objects, registration = doc["objects"], json.load(open(os.path.join(out, "registration.json")))
    gltf, obj = os.path.join(tmp, what + ".gltf"), os.path.join(tmp, what, "ladder.obj")
    export(lumiere, out, "gltf", gltf)
    export(lumiere, out, "obj", obj)
    validate(gltf)
    frame = json.load(open(os.path.join(bundle, "frames.json")))["frames"][0]
    render = {"scale": 4, "samples": 64, "photo": os.path.join(bundle, frame["file"]),
              "photo_scale": doc["lumiere"]["photometric_scale"]["exposure_scale"],
              "index": os.path.join(out, "index.png"), "legend": registration["index_legend"]}
    cam = registration["camera"]
    R = registration["cam_from_world"]["R"]
    world_from_camera = [[R[j][i] * (1 if j == 0 else -1) for j in range(3)] for i in range(3)]
    camera = {"location": registration["camera_centre_world"], "rotation": world_from_camera,
              "angle_y": 2 * math.atan(cam["height"] / (2 * cam["fy"]))}
    failed = []
    for fmt, path in (("gltf", gltf), ("obj", obj), ("obj_legacy", obj)):
        with_render = fmt != "obj_legacy"
        result = blender_reads(path, fmt, tmp, camera=camera,
                               **({"render": {**render, "out": os.path.join(tmp, f"{what}_{fmt}.exr")}}
                                  if with_render else {}))
        suffix = "" if fmt == "gltf" else "_lumiere"
        expect(sorted(result["materials"]) == sorted(n + suffix for n in objects), sorted(result["materials"]))
        for name, m in objects.items():
            check_principled(name, result["materials"][name + suffix], m, fmt)
        expect(close(result["floor_normal"], [0, 0, 1], 1e-3), result["floor_normal"])
        if fmt == "gltf":
            expect(len(result["cameras"]) == 1, result["cameras"])
            expect(close(result["cameras"][0]["location"], registration["camera_centre_world"], 1e-4) and
                   close(result["cameras"][0]["angle_y"], camera["angle_y"], 1e-5), result["cameras"])
        print(f"blender ({what}, {fmt}): {len(result['materials'])} materials as materials.json says, floor +Z" +
              (", the camera imported" if fmt == "gltf" else ""))
        if with_render:
            worst, over = check_render(result, f"{what} {fmt}", looser.get(fmt, {}))
            failed += [f"{fmt} {name}" for name in over]
            print(f"blender ({what}, {fmt}): Cycles render within {100 * worst:.1f}% of the photo per object "
                  f"(but {sorted(looser.get(fmt, {}))}), over the bound: {over}")
    expect(not failed, (what, "renders over their bound", failed))


def recover_fixture(lumiere, fixture, tmp):
    """FIXTURE/bundle recovered into tmp/out; its path."""
    out = os.path.join(tmp, "out")
    p = subprocess.run([lumiere, "recover", os.path.join(fixture, "bundle"), "--out", out, "--quiet"],
                       capture_output=True, text=True, timeout=600)
    expect(p.returncode == 0, p.stderr)
    return out


def case_blender_renders_the_diffuse_room(lumiere, source):
    """room_diffuse's true materials through the glTF and OBJ exports, rendered by Cycles from the exported
    camera: each object within 10% of the photo (blender_check)."""
    fixture = os.path.join(source, "fixtures/room_diffuse")
    with tempfile.TemporaryDirectory() as tmp:
        truth, _ = truth_folder(fixture, recover_fixture(lumiere, fixture, tmp), tmp)
        blender_check(lumiere, source, tmp, truth, "truth", {}, "room_diffuse")


# Where Blender's GGX cannot be Ward's lobe (docs/export.md, "What is lost"): looser bounds, each with its why.
_GGX_PEAK = (0.20, "GGX's lobe is not Ward's: the lamp's highlight spreads into GGX's long tails")
_GGX_TAILS = (0.30, "GGX's tails catch the lamp 84 degrees from the mirror direction, where Ward's lobe is 0")
LOBE_SHAPE = {
    "gltf": {"panel": _GGX_PEAK, "panel_hidden": _GGX_TAILS,
             "brushed": (float("inf"), "not compared: Blender 3.4 reads no KHR_materials_anisotropy, so it renders "
                                       "the isotropic lobe of the smoother axis")},
    "obj": {"panel": _GGX_PEAK, "panel_hidden": _GGX_TAILS,
            "brushed": (0.30, "MTL has no anisotropy: the isotropic lobe of the geometric mean alpha")},
}


def case_blender_reads_the_ladder(lumiere, source):
    """room_ladder (every rung), recovered and with its true materials, exported as glTF and OBJ and read by
    Blender's own importers (blender_check)."""
    fixture = os.path.join(source, "fixtures/room_ladder")
    with tempfile.TemporaryDirectory() as tmp:
        out = recover_fixture(lumiere, fixture, tmp)
        truth, _ = truth_folder(fixture, out, tmp)
        blender_check(lumiere, source, tmp, truth, "truth", LOBE_SHAPE)
        blender_check(lumiere, source, tmp, out, "recovered", LOBE_SHAPE)


def serve_folder(routes):
    """A loopback HTTP server in a thread: routes maps a URL prefix to a folder or a file. Returns (server, url)."""
    import functools
    import http.server
    import threading

    class Handler(http.server.SimpleHTTPRequestHandler):
        def translate_path(self, path):
            path = path.split("?", 1)[0]
            for prefix, target in routes.items():
                if path == prefix or (path.startswith(prefix) and prefix.endswith("/")):
                    rest = path[len(prefix):]
                    return os.path.join(target, rest) if rest else target
            return "/nonexistent"

        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Handler, directory="/"))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}"


def index_codes(path):
    """A 16-bit grey PNG's codes (lumiere's index map), rows top first, through oiiotool."""
    pixels = oiio_pixels(path)
    expect(pixels is not None, "oiiotool is not installed (scripts/setup installs openimageio-tools)")
    return [int(round(p[0] * 65535)) for p in pixels]


def case_three_js_reads_the_gltf(lumiere, source):
    """three.js (npm three, its own GLTFLoader) in Debian's Chromium reads room_ladder's glTF: every material as
    docs/export.md maps it (F0 in three.js's own terms, KHR_materials_anisotropy, emission), the floor's normal
    +Y, the camera's field of view, and an id pass rendered from the glTF's camera agrees with lumiere's index map pixel for pixel. (No
    photo comparison: three.js has no global illumination, and the room is lit mostly by interreflection.)"""
    from cdp import Browser
    fixture = os.path.join(source, "fixtures/room_ladder")
    js = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "js")
    with tempfile.TemporaryDirectory() as tmp:
        out = recover_fixture(lumiere, fixture, tmp)
        objects = json.load(open(os.path.join(out, "materials.json")))["objects"]
        registration = json.load(open(os.path.join(out, "registration.json")))
        cam = registration["camera"]
        path = os.path.join(tmp, "room.gltf")
        export(lumiere, out, "gltf", path)
        server, url = serve_folder({"/view.html": os.path.join(js, "view.html"), "/view.mjs": os.path.join(js, "view.mjs"),
                                    "/three/": os.path.join(js, "node_modules", "three") + "/", "/room.gltf": path})
        browser = Browser(os.path.join(tmp, "profile"), extra_args=("--use-angle=swiftshader", "--enable-unsafe-swiftshader"))
        try:
            browser.navigate(f"{url}/view.html?model=room.gltf&width={cam['width']}&height={cam['height']}")
            browser.wait_for("window.lumiereResult || window.lumiereError", timeout=120, what="three.js's load")
            error = browser.evaluate("window.lumiereError || null")
            expect(error is None, error)
            result = browser.evaluate("window.lumiereResult")
        finally:
            browser.close()
            server.shutdown()
        print(f"three.js r{result['three']}: {len(result['materials'])} materials, {len(result['meshes'])} meshes")
        expect(sorted(result["materials"]) == sorted(objects), sorted(result["materials"]))
        for name, m in objects.items():
            got, want = result["materials"][name], expected_principled(m, "gltf")
            expect(got["type"] == "MeshPhysicalMaterial" or m["model"] == "specular", (name, got))
            if m["model"] != "textured":
                expect(close(got["color"], want["base"], 1e-5), (name, got, want))
            expect(got["textured"] == (m["model"] == "textured"), (name, got))
            expect(close(got["metalness"], want["metallic"], 1e-6) and close(got["roughness"], want["roughness"], 1e-6),
                   (name, got, want))
            if got["specularColor"] is not None and m["model"] != "specular":  # three.js's dielectric F0
                f0 = [min(((got["ior"] - 1) / (got["ior"] + 1)) ** 2 * c, 1) * got["specularIntensity"]
                      for c in got["specularColor"]]
                expect(close(f0, m.get("rs", [0, 0, 0]) if "rs" in m and m["model"] != "textured" else [0, 0, 0], 1e-5),
                       (name, f0, m))
            if m["model"] == "anisotropic":
                expect(got["anisotropy"] and got["anisotropy"] > 0, (name, got))
            if m["model"] == "emitter":
                expect(close([c * got["emissiveIntensity"] for c in got["emissive"]], m["Ke"], 1e-4), (name, got))
        expect(close(result["normals"]["floor"], [0, 1, 0], 1e-5), result["normals"]["floor"])  # glTF's +Y up
        fov = 2 * math.degrees(math.atan(cam["height"] / (2 * cam["fy"])))
        expect(close(result["camera"]["fov"], fov, 1e-6) and
               close(result["camera"]["aspect"], cam["width"] * cam["fy"] / (cam["height"] * cam["fx"]), 1e-9),
               result["camera"])
        expect(close(result["camera"]["position"], registration["camera_centre_world"][:1] +
                     [registration["camera_centre_world"][2], -registration["camera_centre_world"][1]], 1e-5),
               result["camera"])  # glTF's +Y up: (x, y, z) -> (x, z, -y)
        ids = struct.unpack("<%dH" % (cam["width"] * cam["height"]), base64.b64decode(result["ids"]))
        legend = {int(k): v for k, v in registration["index_legend"].items()}
        mesh_of = {i + 1: name for i, name in enumerate(result["meshes"])}
        codes = index_codes(os.path.join(out, "index.png"))
        expect(len(codes) == len(ids), (len(codes), len(ids)))
        compared = agree = 0
        for code, id_ in zip(codes, ids):
            name = legend.get(code)
            if code == 0 or name is None or name.startswith("tag:"):
                continue  # nothing, or a tag's paper (not in the glTF: three.js sees the wall behind it)
            compared += 1
            agree += mesh_of.get(id_) == name
        print(f"three.js's id pass from the glTF camera: {agree} of {compared} pixels on lumiere's object "
              f"({100 * agree / compared:.2f}%)")
        expect(agree >= 0.995 * compared, (agree, compared))


if __name__ == "__main__":
    sys.exit(main(globals()))
