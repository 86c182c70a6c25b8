"""Scene files as real exporters write them: every OBJ of Debian's
assimp-testmodels (the test models of the assimp library, installed by
scripts/setup) read by `lumiere info FILE`, against what assimp itself makes of
the same file (`assimp export ... -tri` to PLY: its triangles of non-zero area,
their area and bounds; assimp-utils)."""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

from harness import expect, main, run, validate_gltf

ASSIMP_OBJ = "/usr/share/assimp/models/OBJ"


def need_assimp():
    """Exit 77 (skipped) without the assimp tools and models, except under CI,
    where scripts/setup installs them and their absence is a failure."""
    if shutil.which("assimp") and os.path.isdir(ASSIMP_OBJ):
        return
    expect(not os.environ.get("CI"), "assimp-utils and assimp-testmodels missing (scripts/setup installs them)")
    print("skipped: assimp-utils or assimp-testmodels not installed (scripts/setup)")
    sys.exit(77)


def assimp_triangles(path, tmp):
    """(count, area, min, max) of the triangles of non-zero area assimp reads
    from `path`, or None where assimp cannot read it."""
    out = os.path.join(tmp, "assimp.ply")
    p = subprocess.run(["assimp", "export", path, out, "-fply", "-tri"], capture_output=True, text=True)
    if p.returncode != 0 or not os.path.exists(out):
        return None
    head, body = open(out, "rb").read().split(b"end_header\n", 1)
    header = head.decode().splitlines()
    count_of = {l.split()[1]: int(l.split()[2]) for l in header if l.startswith("element")}
    lines = body.decode().splitlines()
    vertices = [[float(x) for x in lines[i].split()[:3]] for i in range(count_of.get("vertex", 0))]
    count, area = 0, 0.0
    lo, hi = [math.inf] * 3, [-math.inf] * 3
    for line in lines[len(vertices):len(vertices) + count_of.get("face", 0)]:
        ids = [int(x) for x in line.split()]
        if ids[0] != 3:
            continue  # lines and points: no surface
        a, b, c = (vertices[i] for i in ids[1:4])
        u = [b[k] - a[k] for k in range(3)]
        w = [c[k] - a[k] for k in range(3)]
        cross = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]]
        triangle_area = 0.5 * math.sqrt(sum(x * x for x in cross))
        if triangle_area > 0:
            count += 1
            area += triangle_area
            for v in (a, b, c):
                lo = [min(lo[k], v[k]) for k in range(3)]
                hi = [max(hi[k], v[k]) for k in range(3)]
    return count, area, lo, hi


def as_utf8(path, tmp):
    """The file's text as UTF-8 where it is UTF-16 (assimp 5.2 cannot read
    those), else the file itself."""
    data = open(path, "rb").read()
    if not data.startswith((b"\xff\xfe", b"\xfe\xff")):
        return path
    copy = os.path.join(tmp, os.path.basename(path))
    open(copy, "w", encoding="utf-8").write(data.decode("utf-16"))
    for mtl in os.listdir(os.path.dirname(path)):
        if mtl.endswith(".mtl"):
            shutil.copy(os.path.join(os.path.dirname(path), mtl), tmp)
    return copy


def malformed_number_line(path):
    """The first line whose `v`, `vt` or `vn` numbers Python's float() refuses, or None."""
    text = open(path, "rb").read()
    text = text.decode("utf-16") if text.startswith((b"\xff\xfe", b"\xfe\xff")) else text.decode("utf-8", "replace")
    for number, line in enumerate(text.splitlines(), 1):
        words = line.split("#")[0].split()
        if words[:1] in (["v"], ["vt"], ["vn"]):
            for w in words[1:]:
                try:
                    float(w)
                except ValueError:
                    return number
    return None


def case_assimp_obj_set(lumiere, source):
    """Each OBJ with faces loads with assimp's triangle count, area and bounds;
    each without faces, or with a malformed number, is a clear error."""
    need_assimp()
    files = sorted(f for f in os.listdir(ASSIMP_OBJ) if f.endswith(".obj"))
    expect(len(files) >= 20, "the assimp OBJ set has %d files" % len(files))
    read = refused = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name in files:
            path = os.path.join(ASSIMP_OBJ, name)
            p = run(lumiere, "info", path, "--json")
            bad_line = malformed_number_line(path)
            if bad_line:
                expect(p.returncode == 2, name + ": a malformed number read without an error")
                expect("line %d: expected a number" % bad_line in p.stderr, name + ": " + p.stderr)
                refused += 1
                continue
            truth = assimp_triangles(as_utf8(path, tmp), tmp)
            if truth is None:  # assimp reads no mesh either (point_cloud.obj)
                expect(p.returncode == 2 and name in p.stderr, name + ": " + p.stderr)
                refused += 1
                continue
            count, area, lo, hi = truth
            if count == 0:
                expect(p.returncode == 2 and "no object with a face" in p.stderr, name + ": " + p.stderr)
                refused += 1
                continue
            expect(p.returncode == 0, name + ": " + p.stderr)
            scene = json.loads(p.stdout)["scene"]
            # As read, before coplanar faces merge. The area and bounds do not
            # change but for the near-planar merge's flattening, at most 1 mm
            # (kNearPlanarDistance, docs/bundle_format.md): a smooth-shaded model
            # (WusonOBJ.obj) moves its bounds by up to 0.05 mm.
            expect(scene["triangles_read"] == count,
                   "%s: %d triangles, assimp %d" % (name, scene["triangles_read"], count))
            # assimp's PLY has 6 to 7 significant digits
            expect(abs(scene["area_m2"] - area) <= 1e-4 * area,
                   "%s: area %r, assimp %r" % (name, scene["area_m2"], area))
            size = max(hi[k] - lo[k] for k in range(3))
            for ours, theirs in ((scene["bounds_min"], lo), (scene["bounds_max"], hi)):
                expect(all(abs(ours[k] - theirs[k]) <= 1e-5 * size + 1e-3 for k in range(3)),
                       "%s: bounds %r, assimp %r" % (name, ours, theirs))
            read += 1
    print("assimp OBJ set: %d read as assimp reads them, %d refused with a clear error" % (read, refused))
    expect(read >= 15, "only %d files read" % read)


def case_utf16_and_unnamed_groups_warn(lumiere, source):
    """A UTF-16 file and 3ds Max's bare `g` load, each with its warning."""
    need_assimp()
    p = run(lumiere, "info", os.path.join(ASSIMP_OBJ, "box_UTF16BE.obj"))
    expect(p.returncode == 0, p.stderr)
    expect("read as UTF-16BE text" in p.stderr, p.stderr)
    p = run(lumiere, "info", os.path.join(ASSIMP_OBJ, "empty_mat.obj"), "--json")
    expect(p.returncode == 0, p.stderr)
    expect("line 233: 'usemtl' with no name" in p.stderr, p.stderr)


def materials_of(folder):
    return json.load(open(os.path.join(folder, "materials.json")))["objects"]


def largest_difference(a, b):
    """The largest difference of rd, rs and alpha between two materials.json objects tables."""
    worst = 0.0
    for name, m in a.items():
        for key in ("rd", "rs", "alpha", "alpha_x", "alpha_y"):
            if key in m and key in b[name]:
                x = m[key] if isinstance(m[key], list) else [m[key]]
                y = b[name][key] if isinstance(b[name][key], list) else [b[name][key]]
                worst = max(worst, max(abs(p - q) for p, q in zip(x, y)))
    return worst


def case_gltf_glb_and_ply_twins(lumiere, source):
    """A bundle whose scene is lumiere's own glTF export of its scene.obj recovers the same
    materials (within 0.005) on the same rungs; the same glTF as GLB (assimp's converter) reads
    as the same scene; as PLY, as one object of the same area and bounds."""
    need_assimp()
    with tempfile.TemporaryDirectory() as tmp:
        bundle = os.path.join(source, "fixtures/room_diffuse/bundle")
        p = run(lumiere, "recover", bundle, "--out", os.path.join(tmp, "obj"), "--quiet")
        expect(p.returncode == 0, p.stderr)
        p = run(lumiere, "export", os.path.join(tmp, "obj"), "--out", os.path.join(tmp, "scene.gltf"))
        expect(p.returncode == 0, p.stderr)
        own_glb = os.path.join(tmp, "own.glb")
        p = run(lumiere, "export", os.path.join(tmp, "obj"), "--format", "glb", "--out", own_glb)
        expect(p.returncode == 0, p.stderr)
        validate_gltf(os.path.join(tmp, "scene.gltf"), own_glb)
        twin = os.path.join(tmp, "twin")
        shutil.copytree(bundle, twin)
        os.remove(os.path.join(twin, "scene.obj"))
        os.remove(os.path.join(twin, "scene.mtl"))
        shutil.copy(os.path.join(tmp, "scene.gltf"), twin)
        p = run(lumiere, "recover", twin, "--out", os.path.join(tmp, "gltf"), "--quiet")
        expect(p.returncode == 0, p.stderr)
        a, b = materials_of(os.path.join(tmp, "obj")), materials_of(os.path.join(tmp, "gltf"))
        expect(sorted(a) == sorted(b) and all(a[n]["model"] == b[n]["model"] for n in a), (a, b))
        worst = largest_difference(a, b)
        print(f"glTF twin: largest material difference {worst:.2e}")
        expect(worst <= 0.005, worst)

        def info(path):
            p = run(lumiere, "info", path, "--json")
            expect(p.returncode == 0, p.stderr)
            return json.loads(p.stdout)["scene"]

        obj = info(os.path.join(bundle, "scene.obj"))
        gltf = info(os.path.join(twin, "scene.gltf"))
        names = lambda s: [(o["name"], round(o["area_m2"], 5), o["emits"]) for o in s["objects"]]
        expect(names(gltf) == names(obj), (names(gltf), names(obj)))
        expect(all(abs(x - y) < 1e-5 for k in ("bounds_min", "bounds_max") for x, y in zip(gltf[k], obj[k])), gltf)
        glb = os.path.join(tmp, "scene.glb")
        p = subprocess.run(["assimp", "export", os.path.join(twin, "scene.gltf"), glb, "-fglb2"],
                           capture_output=True, text=True)
        expect(p.returncode == 0, p.stdout + p.stderr)
        expect(names(info(glb)) == names(obj), names(info(glb)))
        expect(names(info(own_glb)) == names(obj), names(info(own_glb)))  # lumiere's own .glb
        ply = os.path.join(tmp, "scene.ply")
        p = subprocess.run(["assimp", "export", os.path.join(bundle, "scene.obj"), ply, "-fply"],
                           capture_output=True, text=True)
        expect(p.returncode == 0, p.stdout + p.stderr)
        one = info(ply)
        expect([o["name"] for o in one["objects"]] == ["scene"], one["objects"])
        expect(abs(one["area_m2"] - obj["area_m2"]) < 1e-4 * obj["area_m2"], (one["area_m2"], obj["area_m2"]))


def cut_and_jitter(obj_in, obj_out, n, jitter, seed=1):
    """Rewrites OBJ_IN's quads as n x n grids of cells, two triangles each, their inner vertices
    moved up to JITTER metres along the quad's normal (a scan's noise; the outline as written);
    other faces as fans. Returns the number of triangles written."""
    import random
    rand = random.Random(seed)
    positions, out, count, triangles = [], [], 0, 0
    for line in open(obj_in):
        if line.startswith("v "):
            positions.append([float(x) for x in line.split()[1:4]])
    for line in open(obj_in):
        if line.startswith("v "):
            continue
        if not line.startswith("f "):
            out.append(line.rstrip("\n"))
            continue
        corners = [positions[int(t.split("/")[0]) - 1] for t in line.split()[1:]]
        if len(corners) != 4:
            fan = [(corners[0], corners[k], corners[k + 1]) for k in range(1, len(corners) - 1)]
            for tri in fan:
                out.extend("v %.7f %.7f %.7f" % tuple(p) for p in tri)
                out.append("f %d %d %d" % (count + 1, count + 2, count + 3))
                count, triangles = count + 3, triangles + 1
            continue
        a, b, c, d = corners
        e1, e2 = [b[k] - a[k] for k in range(3)], [d[k] - a[k] for k in range(3)]
        normal = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
        length = math.sqrt(sum(x * x for x in normal))
        index = {}
        for i in range(n + 1):
            for j in range(n + 1):
                s, t = i / n, j / n
                p = [(1 - s) * (1 - t) * a[k] + s * (1 - t) * b[k] + s * t * c[k] + (1 - s) * t * d[k] for k in range(3)]
                if 0 < i < n and 0 < j < n:
                    move = rand.uniform(-jitter, jitter)
                    p = [p[k] + move * normal[k] / length for k in range(3)]
                out.append("v %.7f %.7f %.7f" % tuple(p))
                count += 1
                index[i, j] = count
        for i in range(n):
            for j in range(n):
                out.append("f %d %d %d" % (index[i, j], index[i + 1, j], index[i + 1, j + 1]))
                out.append("f %d %d %d" % (index[i, j], index[i + 1, j + 1], index[i, j + 1]))
                triangles += 2
    open(obj_out, "w").write("\n".join(out) + "\n")
    return triangles


def case_scanned_walls_recover_as_written(lumiere, source):
    """room_diffuse with every quad cut into 8 x 8 cells whose inner vertices lie up to 0.5 mm off
    their plane (a scan's noise, which no exact merge undoes): read back as the walls it was cut
    from (near-planar merge, 1 mm), it recovers the materials of the model as written within the
    tessellation goal's 0.005, on the same rungs (it took 93 s at 6 x 6 before; 2.3 s after)."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = os.path.join(source, "fixtures/room_diffuse/bundle")
        scan = os.path.join(tmp, "scan")
        shutil.copytree(bundle, scan)
        triangles = cut_and_jitter(os.path.join(bundle, "scene.obj"), os.path.join(scan, "scene.obj"), 8, 0.0005)
        p = run(lumiere, "info", scan, "--json")
        expect(p.returncode == 0, p.stderr)
        scene = json.loads(p.stdout)["scene"]
        print(f"{triangles} triangles written, {scene['triangles_read']} read, {scene['triangles']} after merging")
        expect(scene["triangles_read"] == triangles and scene["triangles"] < 100, scene)
        for name, folder in (("written", bundle), ("scanned", scan)):
            p = run(lumiere, "recover", folder, "--out", os.path.join(tmp, name), "--quiet")
            expect(p.returncode == 0, p.stderr)
        a, b = materials_of(os.path.join(tmp, "written")), materials_of(os.path.join(tmp, "scanned"))
        expect(all(a[n]["model"] == b[n]["model"] for n in a), (a, b))
        worst = largest_difference(a, b)
        print(f"largest material difference {worst:.2e}")
        expect(worst <= 0.005, worst)


def case_one_scene_file_per_bundle(lumiere, source):
    """Two scene files in a bundle, or a glTF buffer outside it, are errors naming the file."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = os.path.join(tmp, "b")
        shutil.copytree(os.path.join(source, "fixtures/room_diffuse/bundle"), bundle)
        open(os.path.join(bundle, "scene.ply"), "w").write("ply\n")
        p = run(lumiere, "info", bundle)
        expect(p.returncode == 2 and "scene.obj" in p.stderr and "one scene file" in p.stderr, p.stderr)
        os.remove(os.path.join(bundle, "scene.ply"))
        os.remove(os.path.join(bundle, "scene.obj"))
        json.dump({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4, "uri": "../../etc/passwd"}]},
                  open(os.path.join(bundle, "scene.gltf"), "w"))
        p = run(lumiere, "info", bundle)
        expect(p.returncode == 2 and "buffers[0].uri" in p.stderr and "leaves the bundle folder" in p.stderr,
               p.stderr)


if __name__ == "__main__":
    sys.exit(main(globals()))
