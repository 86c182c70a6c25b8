#!/usr/bin/env python3
"""The standing adversarial suite (docs/reliability.md): one case per class of
hostile or broken input, each checking the documented exit code and that the
message names the file and the line or field. Every case builds its input
from the diffuse room's bundle (or from nothing), runs in seconds, and fails
if lumiere crashes (a signal), hangs (its timeout), writes outside --out or
touches its input. `LUMIERE_ADVERSARIAL_SAMPLE=1` runs the cases marked
SAMPLE only (the CI runs them again on the ASan + UBSan build).

usage: test_adversarial.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import copy_bundle, edit_json, expect, main  # noqa: E402
from specbundle import write_bundle, write_png  # noqa: E402
from test_export import ladder_dir  # noqa: E402


def room(source, tmp):
    """A scratch copy of the diffuse room's bundle, EXR frame alone (the PNG dropped)."""
    bundle = copy_bundle(os.path.join(source, "fixtures/room_diffuse"), tmp)
    edit_json(os.path.join(bundle, "frames.json"), lambda d: d.update(frames=d["frames"][:1]))
    os.remove(os.path.join(bundle, "frames/frame0.png"))
    return bundle


def room_with_frame(source, tmp, *oiiotool_ops):
    """room(), its EXR frame edited by oiiotool OPS (exit 77, skipped, without oiiotool)."""
    oiiotool = shutil.which("oiiotool")
    if not oiiotool:
        sys.exit(77)
    bundle = room(source, tmp)
    frame = os.path.join(bundle, "frames/frame0.exr")
    subprocess.run([oiiotool, frame, *oiiotool_ops, "-o", frame], check=True)
    return bundle


def lumiere_run(lumiere, *args, timeout=120):
    """Runs lumiere; a signal (a crash) fails the case at once."""
    p = subprocess.run([lumiere, *args], capture_output=True, text=True, timeout=timeout)
    expect(p.returncode >= 0, f"killed by signal {-p.returncode}: {' '.join(args)}\n{p.stderr[-3000:]}")
    return p


def refused(p, *needles, code=2):
    """Exit `code` with one 'error:' line holding every needle."""
    expect(p.returncode == code, (p.returncode, p.stderr[-3000:]))
    expect("error:" in p.stderr and all(n in p.stderr for n in needles), (needles, p.stderr[-3000:]))


def catches(pid, sig):
    """Whether process PID has a handler for SIG (its /proc status' SigCgt mask): before lumiere
    installs its handlers, a signal would kill it (or, ignored as in a background job, be lost)."""
    try:
        for line in open(f"/proc/{pid}/status"):
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) >> (sig - 1) & 1)
    except OSError:
        pass
    return False


def interrupt(lumiere, args, after, sig=signal.SIGINT, ready=None, timeout=120):
    """Starts lumiere ARGS, sends SIG `after` seconds in (or once ready() is
    true), and never before lumiere catches it (a slow start, under a
    sanitizer on a loaded machine); returns (exit code, stderr, seconds from
    the signal to the exit)."""
    p = subprocess.Popen([lumiere, *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    start = time.monotonic()
    while time.monotonic() - start < after or (ready and not ready()) or not catches(p.pid, sig):
        if p.poll() is not None:
            expect(False, ("ended before the signal", p.returncode, p.stderr.read()[-2000:]))
        expect(time.monotonic() - start < timeout, "never ready")
        time.sleep(0.02)
    p.send_signal(sig)
    sent = time.monotonic()
    _, err = p.communicate(timeout=30)
    return p.returncode, err, time.monotonic() - sent


def append_grid(obj, name, n, z=0.3, bumps=0.0):
    """Appends an object of 2 n^2 triangles (a 0.5 m square in the plane z) to OBJ; BUMPS (metres)
    moves its vertices off the plane, like a scan's noise, so that no two triangles merge."""
    base = sum(1 for line in open(obj) if line.startswith("v "))
    with open(obj, "a") as f:
        f.write(f"\no {name}\n")
        f.writelines(f"v {1 + 0.5 * i / n:.6f} {1 + 0.5 * j / n:.6f} {z + bumps * ((i * 7919 + j * 104729) % 11) / 11:.7f}\n"
                     for i in range(n + 1) for j in range(n + 1))
        for i in range(n):
            for j in range(n):
                a = base + 1 + i * (n + 1) + j
                f.write(f"f {a} {a + n + 1} {a + 1}\nf {a + 1} {a + n + 1} {a + n + 2}\n")


def append_polygon(obj, name, n, star):
    """Appends one polygon of N vertices (a disc, or a star when STAR) to OBJ."""
    base = sum(1 for line in open(obj) if line.startswith("v "))
    with open(obj, "a") as f:
        f.write(f"\no {name}\n")
        for k in range(n):
            r = 0.3 * (0.6 if star and k % 2 else 1.0)
            f.write(f"v {1.5 + r * math.cos(2 * math.pi * k / n):.7f} 0.01 {1.5 + r * math.sin(2 * math.pi * k / n):.7f}\n")
        f.write("f " + " ".join(str(base + 1 + k) for k in range(n)) + "\n")


def diffuse_materials(bundle, tmp):
    """A materials.json for BUNDLE: every object diffuse grey, the emitters as scene.mtl says."""
    objects, emitting, material = {}, {}, None
    for line in open(os.path.join(bundle, "scene.mtl")):
        words = line.split()
        if words[:1] == ["newmtl"]:
            material = words[1]
        elif words[:1] == ["Ke"]:
            emitting[material] = [float(v) for v in words[1:4]]
    name = None
    for line in open(os.path.join(bundle, "scene.obj")):
        words = line.split()
        if words[:1] == ["o"]:
            name = words[1]
            objects[name] = {"model": "diffuse", "rd": [0.5, 0.5, 0.5]}
        elif words[:1] == ["usemtl"] and words[1] in emitting:
            objects[name] = {"model": "emitter", "Ke": emitting[words[1]]}
    path = os.path.join(tmp, "materials.json")
    json.dump({"objects": objects}, open(path, "w"))
    return path


# ---- crashes: physical ranges, pixel values, image sizes ---------------------------------------

def case_emission_out_of_range(lumiere, source):
    """SAMPLE. Ke 1e100 (a crash inside Ceres' covariance once): refused at its MTL line."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = room(source, tmp)
        mtl = os.path.join(bundle, "scene.mtl")
        text = open(mtl).read().replace("Ke 20 19 17", "Ke 1e100 1e100 1e100")
        open(mtl, "w").write(text)
        line = text.splitlines().index("Ke 1e100 1e100 1e100") + 1
        for command in (["info", bundle], ["recover", bundle, "--out", os.path.join(tmp, "out")]):
            refused(lumiere_run(lumiere, *command), f"scene.mtl: line {line}", "emission out of range")
        expect(not os.path.exists(os.path.join(tmp, "out")), "an output")


def case_exposure_out_of_range(lumiere, source):
    """SAMPLE. exposure_scale 1e-300 (every pixel infinite once), and one that puts the lamp at a
    pixel value of 2e-6: refused at the field."""
    for scale, needle in ((1e-300, "expected an exposure scale in"), (1e-7, "the brightest emitter")):
        with tempfile.TemporaryDirectory() as tmp:
            bundle = room(source, tmp)
            edit_json(os.path.join(bundle, "frames.json"), lambda d: d["frames"][0].update(exposure_scale=scale))
            refused(lumiere_run(lumiere, "info", bundle), "frames.json", "frames[0].exposure_scale", needle)


def case_non_finite_pixels(lumiere, source):
    """SAMPLE. An EXR frame with a block of NaN and of infinities: recovered without them, counted."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = room_with_frame(source, tmp, "--fill:color=nan,nan,nan", "100x100+500+300",
                                 "--fill:color=inf,-inf,inf", "60x60+400+380")
        p = lumiere_run(lumiere, "recover", bundle, "--out", os.path.join(tmp, "out"), "--json")
        expect(p.returncode == 0, p.stderr[-3000:])
        expect("13600 pixels are not finite" in p.stderr, p.stderr[-3000:])
        json.loads(p.stdout)  # whole


def case_negative_pixels(lumiere, source):
    """SAMPLE. Half the frame at -1 (the JSON writer crashed once; the report's histogram indexed
    below its start): those pixels left out and counted, every output whole."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = room_with_frame(source, tmp, "--fill:color=-1,-1,-1", "320x480+320+0")
        frame = os.path.join(bundle, "frames/frame0.exr")
        p = lumiere_run(lumiere, "recover", bundle, "--out", os.path.join(tmp, "out"), "--json")
        expect(p.returncode == 0, p.stderr[-3000:])
        expect("153600 pixels are negative beyond the noise" in p.stderr, p.stderr[-3000:])
        expect(json.loads(p.stdout)["objects"], "no objects")
        # Noise about black (a noisy dark frame) is kept: nothing counted.
        subprocess.run([shutil.which("oiiotool"), os.path.join(source, "fixtures/room_diffuse/bundle/frames/frame0.exr"),
                        "--noise:type=gaussian:mean=0:stddev=0.05", "-o", frame], check=True)
        p = lumiere_run(lumiere, "recover", bundle, "--out", os.path.join(tmp, "out2"))
        expect(p.returncode in (0, 1) and "negative beyond" not in p.stderr, p.stderr[-3000:])


def case_tiny_images(lumiere, source):
    """Frames of 4 x 4 and 1 x 1000 pixels (libapriltag's quad detection crashed once): every
    command that detects tags fails with a message, never a signal."""
    for width, height in ((4, 4), (1, 1000)):
        with tempfile.TemporaryDirectory() as tmp:
            bundle = os.path.join(tmp, "b")
            write_bundle(bundle, width=width, height=height, camera=False)
            for command in (["detect", os.path.join(bundle, "frames/shot0.png")],
                            ["register", bundle, "--out", os.path.join(tmp, "r")],
                            ["recover", bundle, "--out", os.path.join(tmp, "o")],
                            ["calibrate", "--bundles", bundle, "--out", os.path.join(tmp, "c.json")]):
                p = lumiere_run(lumiere, *command)
                expect(p.returncode in (0, 1, 2) and "Assertion" not in p.stderr, (command, p.stderr[-2000:]))
                expect(p.returncode == 0 or "error:" in p.stderr, (command, p.stderr[-2000:]))


def case_calibrate_on_tiny_images(lumiere, source):
    """2 x 2 images for a 9 x 6 chessboard: a note per view, not OpenCV's assertion."""
    with tempfile.TemporaryDirectory() as tmp:
        image = os.path.join(tmp, "tiny.png")
        write_png(image, 2, 2, [[0] * 6, [255] * 6])
        p = lumiere_run(lumiere, "calibrate", image, image, image, "--chessboard", "9x6", "--square", "0.02",
                        "--out", os.path.join(tmp, "c.json"))
        expect(p.returncode == 1 and "OpenCV" not in p.stderr and "too small for a 9x6 chessboard" in p.stderr,
               p.stderr)


# ---- hangs and blow-ups: special files, sizes, memory ------------------------------------------

def case_fifo_frame(lumiere, source):
    """SAMPLE. A frame that is a FIFO (info, recover and capture blocked for ever once)."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = room(source, tmp)
        frame = os.path.join(bundle, "frames/frame0.exr")
        os.remove(frame)
        os.mkfifo(frame)
        for command in (["info", bundle], ["recover", bundle, "--out", os.path.join(tmp, "o")],
                        ["capture", "--source", "replay:" + bundle, "--out", os.path.join(tmp, "c")]):
            refused(lumiere_run(lumiere, *command, timeout=30), "frame0.exr", "FIFO")


def case_many_triangles(lumiere, source):
    """SAMPLE. An object of 10^5 triangles off one plane, its slopes up to 40 degrees (bad_alloc
    after 8.7 s once; refused later, each triangle at least one element): its small faces are
    clustered into a few hundred elements, so it renders (about 6 s); hierarchical radiosity (whose
    roots are the triangles) is refused before any link. (case_element_limit refuses a mesh over
    the memory allowed.)"""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = room(source, tmp)
        append_grid(os.path.join(bundle, "scene.obj"), "dense", 224, bumps=0.002)
        materials = diffuse_materials(bundle, tmp)
        start = time.monotonic()
        p = lumiere_run(lumiere, "render", bundle, "--materials", materials, "--out", os.path.join(tmp, "r.exr"),
                        "--json", "--quiet", timeout=120)
        expect(p.returncode == 0, p.stderr[-2000:])
        elements = json.loads(p.stdout)["elements"]
        print(f"rendered with {elements} elements in {time.monotonic() - start:.1f} s")
        expect(elements < 2000, elements)  # the room alone has 1017
        p = lumiere_run(lumiere, "render", bundle, "--materials", materials, "--out",
                        os.path.join(tmp, "h.exr"), "--method", "hierarchical", timeout=60)
        refused(p, "size limit", "roots", "--max-memory")  # before any link


def case_huge_polygons(lumiere, source):
    """One polygon of 10^5 vertices (52 s, quadratic, once): a convex one loads in linear time; a
    non-convex one over 4096 vertices is refused at its line."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = room(source, tmp)
        obj = os.path.join(bundle, "scene.obj")
        plain = open(obj).read()
        append_polygon(obj, "disc", 100000, star=False)
        start = time.monotonic()
        p = lumiere_run(lumiere, "info", bundle, timeout=60)
        expect(p.returncode == 0, p.stderr[-2000:])
        print(f"10^5-vertex disc: {time.monotonic() - start:.2f} s")
        open(obj, "w").write(plain)
        append_polygon(obj, "star", 5000, star=True)
        line = sum(1 for _ in open(obj))
        refused(lumiere_run(lumiere, "info", bundle), f"scene.obj: line {line}", "non-convex polygon of 5000")


def case_element_limit(lumiere, source):
    """--element-size 0.005 (bad_alloc at 4 GB once): refused before meshing, naming the limit."""
    with tempfile.TemporaryDirectory() as tmp:
        p = lumiere_run(lumiere, "recover", os.path.join(source, "fixtures/room_diffuse/bundle"), "--out",
                        os.path.join(tmp, "o"), "--element-size", "0.005")
        refused(p, "size limit", "32768 elements", "--max-memory")
        p = lumiere_run(lumiere, "recover", os.path.join(source, "fixtures/room_diffuse/bundle"), "--out",
                        os.path.join(tmp, "o"), "--element-size", "0.05", "--max-memory", "0.01")
        refused(p, "size limit", "0.01 GiB")
        expect(not os.path.exists(os.path.join(tmp, "o")), "an output")


def case_hierarchical_memory_limit(lumiere, source):
    """SAMPLE. render --method hierarchical --epsilon 1e-6 (memory without bound, signals ignored,
    once): stops at --max-memory with a size-limit error; SIGINT and SIGTERM stop it within 1 s."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = os.path.join(source, "fixtures/room_diffuse/bundle")
        materials = diffuse_materials(bundle, tmp)
        image = os.path.join(tmp, "h.exr")
        args = ["render", bundle, "--materials", materials, "--out", image, "--method", "hierarchical",
                "--epsilon", "1e-6"]
        refused(lumiere_run(lumiere, *args, "--max-memory", "0.02", timeout=120), "size limit", "--epsilon")
        for sig, code in ((signal.SIGINT, 130), (signal.SIGTERM, 143)):
            returncode, err, seconds = interrupt(lumiere, args, after=1.5, sig=sig)
            expect(returncode == code and "interrupted" in err, (sig, returncode, err[-2000:]))
            expect(seconds < 1.0, f"stopped {seconds:.2f} s after the signal")
            expect(not os.path.exists(image), "an image")


# ---- interruption at every stage --------------------------------------------------------------

def case_interrupted_while_loading(lumiere, source):
    """SIGINT while a 7x10^5-triangle OBJ loads (no progress there; info takes some 3 s): exit 130
    within 1 s (the watchdog)."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = room(source, tmp)
        append_grid(os.path.join(bundle, "scene.obj"), "dense", 600)
        returncode, err, seconds = interrupt(lumiere, ["info", bundle], after=0.3)
        expect(returncode == 130 and "interrupted" in err, (returncode, err[-2000:]))
        expect(seconds < 1.2, f"stopped {seconds:.2f} s after the signal")


def case_interrupted_register_and_export(lumiere, source):
    """SAMPLE. SIGINT during register and during export --format maps (both exited 0 once): 130,
    nothing written."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = os.path.join(source, "fixtures/room_ladder/bundle")
        out = os.path.join(tmp, "r")
        returncode, err, _ = interrupt(lumiere, ["register", bundle, "--out", out], after=0.3)
        expect(returncode == 130 and not os.path.exists(out), (returncode, err))
        folder, _ = ladder_dir(source, tmp)
        maps = os.path.join(tmp, "maps")
        # Interrupted before its commit, however fast the export: the signal arrives on the
        # first progress-free moment, and the commit asks for it.
        returncode, err, _ = interrupt(lumiere, ["export", folder, "--format", "maps", "--out", maps,
                                                 "--map-size", "4096"], after=0.3)
        expect(returncode == 130 and not os.path.exists(maps), (returncode, err))
        expect(not [n for n in os.listdir(tmp) if ".partial" in n], os.listdir(tmp))


def case_capture_then_recover_interrupted(lumiere, source):
    """SIGINT during the recover of `capture --then recover` (it said "no output written" once,
    though the bundle was): the message says what is whole."""
    with tempfile.TemporaryDirectory() as tmp:
        fixture = os.path.join(source, "fixtures/room_diffuse/bundle")
        out = os.path.join(tmp, "captured")
        returncode, err, _ = interrupt(
            lumiere, ["capture", "--source", "replay:" + fixture, "--scene", fixture, "--out", out,
                      "--then", "recover"], after=0.0, ready=lambda: os.path.exists(os.path.join(out, "frames.json")))
        expect(returncode == 130 and "the captured bundle" in err and "recover wrote nothing" in err,
               (returncode, err[-2000:]))
        expect(os.path.exists(os.path.join(out, "frames.json")) and not os.path.exists(os.path.join(out, "out")),
               os.listdir(out))


# ---- outputs: staging left by dead runs -------------------------------------------------------

def case_dead_runs_staging_is_removed(lumiere, source):
    """A staging folder whose lock no process holds (a SIGKILLed run): removed by the next run
    beside it, with a note naming it."""
    with tempfile.TemporaryDirectory() as tmp:
        stale = os.path.join(tmp, ".r.partial-999999")
        os.makedirs(os.path.join(stale, "junk"))
        open(stale + ".lock", "w").close()
        p = lumiere_run(lumiere, "register", os.path.join(source, "fixtures/room_diffuse/bundle"), "--out",
                        os.path.join(tmp, "r"))
        expect(p.returncode == 0, p.stderr)
        expect("note: removed" in p.stderr and ".r.partial-999999" in p.stderr, p.stderr)
        expect(sorted(os.listdir(tmp)) == ["r"], os.listdir(tmp))


# ---- flags and messages -----------------------------------------------------------------------

def case_option_ranges_are_usage_errors(lumiere, source):
    """SAMPLE. Values the options' own checks refuse (--far-factor 0.5 exited 1 once): exit 2, named."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = os.path.join(source, "fixtures/room_diffuse/bundle")
        out = os.path.join(tmp, "x.exr")
        for args, needle in ((["--far-factor", "0.5"], "far-pair factor"), (["--max-memory", "0"], "--max-memory"),
                             (["--epsilon", "0"], "--epsilon")):
            p = lumiere_run(lumiere, "render", bundle, "--materials", os.path.join(tmp, "none.json"), "--out", out,
                            *args)
            expect(p.returncode == 2 and needle in p.stderr, (args, p.returncode, p.stderr))
        expect(not os.listdir(tmp), os.listdir(tmp))


def case_messages_name_the_place(lumiere, source):
    """SAMPLE. A number too large in tags.json (no line once), a missing map in export (no field),
    a 10 MB token (echoed whole), a NUL in a path (cut the message), a vertex at 1e30 (a
    "degenerate polygon" once)."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = room(source, tmp)
        tags = os.path.join(bundle, "tags.json")
        text = open(tags).read()
        open(tags, "w").write(text.replace('"size": 0.2', '"size": 1e999', 1))
        p = lumiere_run(lumiere, "info", bundle)
        refused(p, "tags.json: line", "number overflow")
        open(tags, "w").write(text)

        obj = os.path.join(bundle, "scene.obj")
        plain = open(obj).read()
        open(obj, "w").write(plain + "\nv " + "9" * 10_000_000 + " 0 0\n")
        p = lumiere_run(lumiere, "info", bundle)
        refused(p, "scene.obj: line", "bytes in all")
        expect(len(p.stderr) < 10_000, len(p.stderr))
        open(obj, "w").write(plain.replace("v 0.000000 0.000000 0.000000", "v 1e30 0.000000 0.000000", 1))
        refused(lumiere_run(lumiere, "info", bundle), "scene.obj: line 5", "from the origin")
        open(obj, "w").write(plain)

        edit_json(os.path.join(bundle, "frames.json"), lambda d: d["frames"][0].update(file="frames/a\u0000b.exr"))
        p = lumiere_run(lumiere, "info", bundle)
        refused(p, "frames[0].file", "a\\x00b.exr")

        folder, _ = ladder_dir(source, tmp)
        os.remove(os.path.join(folder, "maps/wall_back_rd.png"))
        p = lumiere_run(lumiere, "export", folder, "--format", "gltf", "--out", os.path.join(tmp, "x.gltf"))
        refused(p, "materials.json", "wall_back.map", "not found")


if __name__ == "__main__":
    if os.environ.get("LUMIERE_ADVERSARIAL_SAMPLE") == "1" and len(sys.argv) > 3 and sys.argv[3] == "list":
        module = sys.modules[__name__]
        print(";".join(n[5:] for n in dir(module) if n.startswith("case_")
                       and (getattr(module, n).__doc__ or "").startswith("SAMPLE")))
        sys.exit(0)
    sys.exit(main(globals()))
