#!/usr/bin/env python3
"""End-to-end tests of `lumiere recover` on the Blender-rendered fixtures,
against their ground truth (truth.json, which lumiere never reads).

usage: test_recover.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import json
import math
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import copy_bundle, edit_json, expect, main, oiio_pixels  # noqa: E402


def recover(lumiere, bundle, out, *extra):
    p = subprocess.run([lumiere, "recover", bundle, "--out", out, "--quiet", *extra],
                       capture_output=True, text=True, timeout=600)
    return p.returncode, p.stderr


def recover_fixture(lumiere, source, name, tmp):
    """Recovers fixtures/NAME/bundle into TMP/out: (its truth.json, the materials.json written)."""
    fixture = os.path.join(source, "fixtures", name)
    out = os.path.join(tmp, "out")
    code, err = recover(lumiere, os.path.join(fixture, "bundle"), out)
    expect(code == 0, err)
    return json.load(open(os.path.join(fixture, "truth.json"))), json.load(open(os.path.join(out, "materials.json")))


def case_room_diffuse_reflectances(lumiere, source):
    """The rd goal: diffuse rd RMS error <= 0.02 on the observed objects."""
    fixture = os.path.join(source, "fixtures/room_diffuse")
    truth = json.load(open(os.path.join(fixture, "truth.json")))["materials"]
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        code, err = recover(lumiere, os.path.join(fixture, "bundle"), out)
        expect(code == 0, err)
        files = set(os.listdir(out))
        for f in ("materials.json", "synthetic.exr", "difference.exr", "index.png", "registration.json", "report.html"):
            expect(f in files, f"{f} missing from {sorted(files)}")
        m = json.load(open(os.path.join(out, "materials.json")))
        objects = m["objects"]
        expect(set(objects) == set(truth), sorted(objects))
        squares = []
        for name, o in objects.items():
            if truth[name]["type"] == "emitter":
                expect(o["model"] == "emitter", (name, o))
                continue
            if o["model"] == "unobserved":
                expect(o["pixels"] < 64 and not o["reliable"], (name, o))
                continue
            expect(o["model"] == "diffuse" and o["reliable"], (name, o))
            expect(o["rungs"][0]["model"] == "diffuse" and o["error"] < 0.05, (name, o))
            errors = [o["rd"][c] - truth[name]["rd"][c] for c in range(3)]
            squares += [e * e for e in errors]
            print(f"{name}: rd {o['rd']} (true {truth[name]['rd']}), error {o['error']:.4f}")
        rms = math.sqrt(sum(squares) / len(squares))
        print(f"RMS rd error over {len(squares) // 3} observed diffuse objects: {rms:.4f}")
        expect(len(squares) >= 15, "too few observed objects")
        expect(rms <= 0.02, rms)


def case_ladder_room(lumiere, source):
    """The ladder goal on room_ladder (Cycles: mirrors, diffuse + mirror, Ward
    panels with and without a visible highlight, an anisotropic plate, a
    textured poster): each object on its rung with the goals' tolerances
    (mirror rs within 0.05, Ward alpha within 25%; the tinted mirror shows only
    a wall that only the other mirror shows), diffuse objects never
    higher, the glossy panel whose highlight cannot show left diffuse with the
    reason, the wall seen only in the mirror observed there, and the poster
    textured with its per-texel rd."""
    with tempfile.TemporaryDirectory() as tmp:
        truth, found = recover_fixture(lumiere, source, "room_ladder", tmp)
        materials, objects = truth["materials"], found["objects"]
        fixture, out = os.path.join(source, "fixtures/room_ladder"), os.path.join(tmp, "out")
        for name, o in sorted(objects.items()):
            print(f"{name}: {o['model']} rd {o.get('rd')} rs {o.get('rs')} alpha {o.get('alpha')} "
                  f"error {o.get('error')} (true {materials[name]})"[:400])
        for name, t in materials.items():
            o = objects[name]
            if t["type"] == "diffuse" and o["pixels"] >= 64:
                expect(o["model"] == "diffuse", (name, o))
        mirror = objects["mirror"]
        expect(mirror["model"] == "specular" and mirror["reliable"], mirror)
        expect(max(abs(mirror["rs"][c] - materials["mirror"]["rs"][c]) for c in range(3)) <= 0.05, mirror)
        tinted = objects["mirror_tinted"]
        expect(tinted["model"] == "specular" and tinted["reliable"], tinted)
        expect(max(abs(tinted["rs"][c] - materials["mirror_tinted"]["rs"][c]) for c in range(3)) <= 0.05, tinted)
        varnish = objects["varnish"]
        expect(varnish["model"] == "diffuse_specular", varnish)
        expect(max(abs(varnish["rs"][c] - materials["varnish"]["rs"][c]) for c in range(3)) <= 0.05, varnish)
        panel = objects["panel"]
        expect(panel["model"] == "isotropic" and panel["reliable"], panel)
        expect(abs(panel["alpha"] / materials["panel"]["alpha"] - 1) <= 0.25, panel)
        expect(max(abs(panel["rs"][c] - materials["panel"]["rs"][c]) for c in range(3)) <= 0.05, panel)
        hidden = objects["panel_hidden"]
        expect(hidden["model"] == "diffuse" and not hidden["highlight_visible"], hidden)
        # highlight_visible for every object, the glossy ones too (it was false for all that climbed).
        for name, visible in truth["highlight_visible"].items():
            expect(objects[name]["highlight_visible"] == visible, (name, visible, objects[name]["highlight_visible"]))
        expect("could not be tested" in hidden.get("higher_rungs", ""), hidden)
        brushed = objects["brushed"]  # its parameters: case_anisotropic_rung
        expect(brushed["model"] == "anisotropic" and brushed["reliable"], brushed)
        for name in truth["seen_only_through_mirror"]:
            seen = objects[name]
            expect(seen["model"] == "diffuse" and seen.get("pixels_through_mirror", 0) >= 64, (name, seen))
            expect(max(abs(seen["rd"][c] - materials[name]["rd"][c]) for c in range(3)) <= 0.05, (name, seen))
            # Its uncertainty through the mirrors' fits (0.007 for 0.008 off): within the goal, so reliable.
            expect(0 < seen["through_mirror_rd_error"] <= 0.02 and seen["reliable"], (name, seen))
        # The textured rung: per-texel rd RMS <= 0.04 (the ladder goal), the map read
        # at the centre of each of the truth's texels (both maps' first row is
        # the top; the truth's texels are several pixels wide, so the map's
        # texel there lies inside one of them).
        poster = objects["poster"]
        expect(poster["model"] == "textured" and poster["reliable"], poster)
        expect(os.path.exists(os.path.join(out, poster["map_png"])), poster)
        pixels = oiio_pixels(os.path.join(out, poster["map"]))
        expect(pixels is not None, "oiiotool (openimageio-tools) is needed to read the map")
        width, height = poster["texels"]
        expect(len(pixels) == width * height, (len(pixels), width, height))
        true_map = json.load(open(os.path.join(fixture, materials["poster"]["map"])))
        tw, th = true_map["texels"]
        squares = []
        for row in range(th):
            for col in range(tw):
                x = min(width - 1, int((col + 0.5) / tw * width))
                y = min(height - 1, int((row + 0.5) / th * height))
                got = pixels[y * width + x]
                expect(all(v == v for v in got), ("texel not seen", col, row))
                squares += [(got[c] - true_map["rd"][row][col][c]) ** 2 for c in range(3)]
        rms = math.sqrt(sum(squares) / len(squares))
        print(f"poster: {width}x{height} texels, per-texel rd RMS {rms:.4f} over the truth's {tw}x{th}")
        expect(rms <= 0.04, rms)


def case_anisotropic_rung(lumiere, source):
    """The anisotropic rung on room_ladder's brushed plate, at the default
    settings (the ladder goal: every observed object on its rung). The isotropic rung
    leaves 0.100 there; its own threshold (docs/ladder.md, "Thresholds": the
    lamp's lobe is most of the plate's light, and the highlight's slope is not
    noise) is 0.048, so the ladder climbs on. Checked: the rung, the direction
    within the ladder goal's 5 degrees, alpha_x and alpha_y within 25% (measured 0.0500
    and 0.2115 for 0.05 and 0.2, since the fixture's lamp is sampled by next-event
    estimation only: Blender 3.4 draws anisotropic Beckmann samples from an
    isotropic lobe, fixtures/README.md), the direction search's error-vs-angle
    curve with one clear minimum, and no object other than the poster textured."""
    fixture = os.path.join(source, "fixtures/room_ladder")
    truth = json.load(open(os.path.join(fixture, "truth.json")))["materials"]["brushed"]
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        code, err = recover(lumiere, os.path.join(fixture, "bundle"), out)
        expect(code == 0, err)
        objects = json.load(open(os.path.join(out, "materials.json")))["objects"]
        # The textured rung must not take a reflection for a texture.
        materials = json.load(open(os.path.join(fixture, "truth.json")))["materials"]
        for name, t in materials.items():
            if t["type"] != "textured":
                expect(objects[name]["model"] != "textured", (name, objects[name]))
        b = objects["brushed"]
        print({k: v for k, v in b.items() if k not in ("angle_curve", "rungs")})
        expect(b["model"] == "anisotropic" and b["reliable"], b)
        angle = angle_between(b["direction"], truth["direction"])
        print(f"direction {angle:.2f} degrees from the truth; alpha_x {b['alpha_x']} (true {truth['alpha_x']}), "
              f"alpha_y {b['alpha_y']} (true {truth['alpha_y']})")
        expect(angle <= 5, angle)
        expect(abs(b["alpha_x"] / truth["alpha_x"] - 1) <= 0.25, b)
        expect(abs(b["alpha_y"] / truth["alpha_y"] - 1) <= 0.25, b)
        curve = [e for _, e in b["angle_curve"]]
        low = curve.index(min(curve))
        expect(all(curve[i] >= curve[i + 1] - 1e-6 for i in range(low)) and
               all(curve[i] <= curve[i + 1] + 1e-6 for i in range(low, len(curve) - 1)), curve)
        expect(max(curve) > 2 * min(curve), curve)


def case_interrupted_run_leaves_nothing(lumiere, source):
    """SIGTERM and SIGKILL mid-run: no output folder, no staging folder; a rerun succeeds."""
    fixture = os.path.join(source, "fixtures/room_diffuse")
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        for sig in (signal.SIGTERM, signal.SIGKILL):
            p = subprocess.Popen([lumiere, "recover", os.path.join(fixture, "bundle"), "--out", out, "--quiet",
                                  "--element-size", "0.1"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            time.sleep(1.5)  # inside the form factors at this element size
            p.send_signal(sig)
            p.wait(timeout=120)
            expect(p.returncode != 0, f"finished before the signal ({sig})")
            leftovers = sorted(os.listdir(tmp))
            if sig == signal.SIGTERM:
                expect(leftovers == [], f"left behind after SIGTERM: {leftovers}")
            else:
                # A killed process cannot clean up: only its hidden staging folder may remain, never `out`.
                expect("out" not in leftovers and all(n.startswith(".out.partial-") for n in leftovers), leftovers)
        code, err = recover(lumiere, os.path.join(fixture, "bundle"), out)
        expect(code == 0 and os.path.exists(os.path.join(out, "materials.json")), err)
        # The killed run's staging folder was a dead run's: the rerun removed it.
        expect(sorted(os.listdir(tmp)) == ["out"], f"left after the rerun: {sorted(os.listdir(tmp))}")


def case_never_replaces_its_input(lumiere, source):
    """--out the bundle, a folder above it, or a folder that is not lumiere's: refused (exit 2) before
    any work, every file still there; a trailing slash is accepted."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = os.path.join(tmp, "room", "bundle")
        shutil.copytree(os.path.join(source, "fixtures/room_diffuse/bundle"), bundle)
        before = sorted(os.path.relpath(os.path.join(d, f), tmp) for d, _, fs in os.walk(tmp) for f in fs)
        photos = os.path.join(tmp, "photos")
        os.makedirs(photos)
        open(os.path.join(photos, "holiday.jpg"), "w").write("x")
        for out, says in ((bundle, "is the input"), (bundle + "/", "is the input"),
                          (os.path.dirname(bundle), "holds the input"), (tmp, "holds the input"),
                          (photos, "not an earlier lumiere output")):
            start = time.monotonic()
            code, err = recover(lumiere, bundle, out)
            expect(code == 2 and says in err, f"--out {out}: exit {code}: {err}")
            expect(time.monotonic() - start < 5, f"--out {out}: refused only after the work")
        after = sorted(os.path.relpath(os.path.join(d, f), tmp) for d, _, fs in os.walk(tmp) for f in fs)
        expect(after == sorted(before + ["photos/holiday.jpg"]), "an input changed")


def rd_rms(objects, truth, label):
    squares = []
    for name, o in objects.items():
        if o["model"] == "diffuse":
            errors = [o["rd"][c] - truth[name]["rd"][c] for c in range(3)]
            squares += [e * e for e in errors]
            print(f"{label} {name}: rd {o['rd']} (true {truth[name]['rd']})")
    return math.sqrt(sum(squares) / len(squares)), len(squares) // 3


def case_eight_bit_photo_with_unknown_exposure(lumiere, source):
    """The rd goal: rd RMS <= 0.02 from one 8-bit photo of unknown exposure,
    the tags' paper as the photometric reference (fixtures/room_variants/unknown_exposure:
    room_diffuse's PNG with exposure_scale null)."""
    fixture = os.path.join(source, "fixtures/room_variants/unknown_exposure")
    truth = json.load(open(os.path.join(fixture, "truth.json")))
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        code, err = recover(lumiere, os.path.join(fixture, "bundle"), out)
        expect(code == 0, err)
        m = json.load(open(os.path.join(out, "materials.json")))
        scale = m["lumiere"]["photometric_scale"]
        true_scale = truth["variant"]["exposure_scale"]
        print(f"scale {scale['exposure_scale']:.4f} (true {true_scale}), tags agree within "
              f"{100 * scale['largest_tag_deviation']:.1f}%")
        expect(scale["source"].startswith("the tags' paper"), scale)
        expect(abs(scale["exposure_scale"] / true_scale - 1) < 0.05, scale)
        rms, count = rd_rms(m["objects"], truth["materials"], "8-bit")
        print(f"RMS rd error over {count} objects: {rms:.4f}")
        expect(count >= 5 and rms <= 0.02, rms)


def variant_materials(lumiere, fixture, tmp):
    """Recovers FIXTURE/bundle into TMP/out; its materials.json (the variants' and room_large's)."""
    out = os.path.join(tmp, "out")
    code, err = recover(lumiere, os.path.join(fixture, "bundle"), out)
    expect(code == 0, err)
    return json.load(open(os.path.join(out, "materials.json")))


def expect_ke(emitter, true_ke, bound, how):
    """The emitter's recovered Ke within `bound` (relative) of the truth per channel, its `why`
    saying `how` it was found."""
    print(f"Ke {emitter['Ke']} (true {true_ke}): {emitter.get('why', '')}")
    expect(emitter["model"] == "emitter" and how in emitter.get("why", ""), emitter)
    expect(all(abs(emitter["Ke"][c] / true_ke[c] - 1) <= bound for c in range(3)), emitter["Ke"])


def expect_rd_goal(materials, truth, label, count):
    rms, n = rd_rms(materials["objects"], truth["materials"], label)
    print(f"RMS rd error over {n} objects: {rms:.4f}")
    expect(n == count and rms <= 0.02, (n, rms))


def case_emitter_of_unknown_radiance(lumiere, source):
    """fixtures/room_variants/unknown_ke: the Cornell box's EXR with its light declared
    `Ke -1 -1 -1`. Its radiance is the mean of its unsaturated pixels (measured 17.14, 12.10,
    4.03 for true 17, 12, 4: its own reflection of the room, 0.78 x irradiance / pi, is in
    those pixels too), then the reflectances as with Ke known (RMS 0.0079). Bounds: Ke within
    2% (the light's reflected share, about 0.8%, and its pixel noise), rd the goal."""
    fixture = os.path.join(source, "fixtures/room_variants/unknown_ke")
    truth = json.load(open(os.path.join(fixture, "truth.json")))
    with tempfile.TemporaryDirectory() as tmp:
        m = variant_materials(lumiere, fixture, tmp)
        expect_ke(m["objects"][truth["variant"]["object"]], truth["variant"]["Ke"], 0.02, "estimated")
        expect_rd_goal(m, truth, "unknown Ke", 7)


def case_unseen_emitter_of_unknown_radiance(lumiere, source):
    """fixtures/room_variants/unknown_ke_unseen: room_diffuse's PNG (exposure known) with the
    lamp, which the camera does not see, declared `Ke -1 -1 -1`. Its Ke is a free parameter
    scaled each pass so that the tags' paper matches the photo. Measured: Ke 20.50, 19.81,
    17.67 for 20, 19, 17 (2.5-4.3% high: with the paper spent on Ke, the unobserved walls keep
    the observed mean, and Ke makes up the light the forward model then misses, 2.9% at the
    paper on this room: docs/ladder.md), rd RMS 0.0098. Bounds: Ke within 6% (twice that
    shortfall), rd the goal. With the exposure unknown as well, the paper cannot fix both:
    exit 1 naming the lamp, nothing written."""
    fixture = os.path.join(source, "fixtures/room_variants/unknown_ke_unseen")
    truth = json.load(open(os.path.join(fixture, "truth.json")))
    with tempfile.TemporaryDirectory() as tmp:
        m = variant_materials(lumiere, fixture, tmp)
        expect_ke(m["objects"][truth["variant"]["object"]], truth["variant"]["Ke"], 0.06, "fitted so that the tags' paper")
        expect_rd_goal(m, truth, "unseen Ke", 6)

        bundle = copy_bundle(fixture, tmp)
        edit_json(os.path.join(bundle, "frames.json"),
                  lambda d: d.update(frames=[dict(f, exposure_scale=None) for f in d["frames"]]))
        code, err = recover(lumiere, bundle, os.path.join(tmp, "unknown"))
        expect(code == 1 and "lamp" in err and "Ke" in err and "exposure_scale" in err, (code, err))
        expect(not os.path.exists(os.path.join(tmp, "unknown")), "output written")


def case_model_with_a_wall_three_centimetres_off(lumiere, source):
    """fixtures/room_variants/wall_off: room_diffuse's PNG (exposure known) with the back wall
    declared 3 cm further away than it is. The tags keep their places, so the registration is
    unchanged; the index map is off along the back wall's edges, and the forward model puts the
    wall 3 cm too far from the light. Measured: RMS rd error 0.0103 over 6 objects (0.0035 with
    the true model), the back wall +0.016 and the ceiling -0.021 worst: within the goal, every
    object reliable. Bound: the goal (0.02)."""
    fixture = os.path.join(source, "fixtures/room_variants/wall_off")
    truth = json.load(open(os.path.join(fixture, "truth.json")))
    with tempfile.TemporaryDirectory() as tmp:
        expect_rd_goal(variant_materials(lumiere, fixture, tmp), truth, "wall off", 6)


def case_cornell_box_reflectances(lumiere, source):
    """The measured Cornell box seen by its original camera (known pose, no tags)."""
    fixture = os.path.join(source, "fixtures/cornell")
    truth = json.load(open(os.path.join(fixture, "truth.json")))["materials"]
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        code, err = recover(lumiere, os.path.join(fixture, "bundle"), out)
        expect(code == 0, err)
        m = json.load(open(os.path.join(out, "materials.json")))
        expect(m["objects"]["light"]["model"] == "emitter", m["objects"]["light"])
        rms, count = rd_rms(m["objects"], truth, "cornell")
        print(f"RMS rd error over {count} objects: {rms:.4f}")
        expect(count == 7 and rms <= 0.02, (count, rms))


def case_unknown_exposure_without_paper_fails_clearly(lumiere, source):
    fixture = os.path.join(source, "fixtures/room_diffuse")
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture, tmp)
        edit_json(os.path.join(bundle, "frames.json"),
                  lambda d: d.update(frames=[dict(f, exposure_scale=None) for f in d["frames"]]))
        edit_json(os.path.join(bundle, "tags.json"), lambda d: d.pop("paper_albedo"))
        code, err = recover(lumiere, bundle, os.path.join(tmp, "out"))
        expect(code == 1 and "exposure_scale" in err and "paper_albedo" in err, (code, err))
        expect(not os.path.exists(os.path.join(tmp, "out")), "output written")


def case_unknown_exposure_from_a_visible_emitter(lumiere, source):
    """No exposure_scale and no tags: the Cornell box's light (Ke known, seen
    unsaturated in the EXR) fixes the scale; in the 8-bit PNG it is clipped,
    and the error says so."""
    fixture = os.path.join(source, "fixtures/cornell")
    truth = json.load(open(os.path.join(fixture, "truth.json")))["materials"]
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture, tmp)
        edit_json(os.path.join(bundle, "frames.json"),
                  lambda d: d.update(frames=[dict(f, exposure_scale=None) for f in d["frames"]
                                             if f["file"].endswith(".exr")]))
        out = os.path.join(tmp, "out")
        code, err = recover(lumiere, bundle, out)
        expect(code == 0, err)
        m = json.load(open(os.path.join(out, "materials.json")))
        scale = m["lumiere"]["photometric_scale"]
        print("photometric scale:", scale)
        # The true scale is 1 (the render's); the light's own reflection, taken
        # at the default 0.5 for its true 0.78, biases it by about 1%.
        expect("emitter" in scale["source"] and "light" in scale["source"] and abs(scale["exposure_scale"] - 1) <= 0.02,
               scale)
        rms, count = rd_rms(m["objects"], truth, "cornell, emitter scale")
        expect(count == 7 and rms <= 0.02, (count, rms))
        edit_json(os.path.join(bundle, "frames.json"),
                  lambda d: d.update(frames=[{"file": "frames/frame0.png", "response": "srgb", "exposure_scale": None,
                                              "shot": 0}]))
        code, err = recover(lumiere, bundle, os.path.join(tmp, "png"))
        expect(code == 1 and "light" in err and "saturated" in err, (code, err))
        expect(not os.path.exists(os.path.join(tmp, "png")), "output written")


def angle_between(a, b):
    """Degrees between two axes (a direction and its opposite are the same axis)."""
    dot = abs(sum(x * y for x, y in zip(a, b)))
    cross = math.sqrt(sum((a[(i + 1) % 3] * b[(i + 2) % 3] - a[(i + 2) % 3] * b[(i + 1) % 3]) ** 2 for i in range(3)))
    return math.degrees(math.atan2(cross, dot))


def case_clipped_highlights(lumiere, source):
    """The clipped-highlight goal: where a highlight is clipped in every frame, Ward alpha within 50% and the
    anisotropy direction within 10 degrees, from the unclipped tails; clipped pixels never
    fitted. room_ladder's Cycles EXR times 0.25 as the only frame, an 8-bit sRGB PNG (exposure
    0.5 declared): the lamp's highlight clips the core of both plates (the panel keeps 6,702 of
    its 9,827 pixels, the brushed plate 1,724 of 5,992). Measured: panel alpha 0.103 (0.1),
    brushed alpha_x 0.048, alpha_y 0.212 (0.05, 0.2), direction under 0.1 degree. At twice the
    exposure (0.5 of the EXR) the brushed plate keeps 203 pixels: it may not reach its rung, but
    then it is flagged; and the varnish, whose reflection of the lamp is clipped, is explained by
    diffuse on the pixels left, but is saturated on some 1,450 where diffuse predicts less than the
    clipped value: if it stays diffuse it is flagged for that."""
    fixture = os.path.join(source, "fixtures/room_ladder")
    truth = json.load(open(os.path.join(fixture, "truth.json")))["materials"]
    unclipped = {"panel": 9827, "brushed": 5992}  # usable pixels of the EXR frame (docs/ladder.md)
    with tempfile.TemporaryDirectory() as tmp:
        results = {}
        for factor in (0.25, 0.5):
            bundle = os.path.join(tmp, f"x{factor}")
            shutil.copytree(os.path.join(fixture, "bundle"), bundle)
            frames = os.path.join(bundle, "frames")
            p = subprocess.run(["oiiotool", os.path.join(frames, "frame0.exr"), "--mulc", f"{factor},{factor},{factor},1",
                                "--colorconvert", "linear", "sRGB", "-d", "uint8", "-o", os.path.join(frames, "frame0.png")],
                               capture_output=True, text=True)
            expect(p.returncode == 0, "oiiotool (openimageio-tools) is needed: " + p.stderr)
            os.remove(os.path.join(frames, "frame0.exr"))
            edit_json(os.path.join(bundle, "frames.json"), lambda d: d.update(
                frames=[dict(f, exposure_scale=f["exposure_scale"] * factor) for f in d["frames"]
                        if f["file"].endswith(".png")]))
            out = os.path.join(tmp, f"out{factor}")
            code, err = recover(lumiere, bundle, out)
            expect(code == 0, err)
            results[factor] = json.load(open(os.path.join(out, "materials.json")))["objects"]
            for name in ("panel", "brushed"):
                o = results[factor][name]
                print(f"x{factor} {name}: {o['model']} on {o['pixels']} pixels, alpha {o.get('alpha')}, "
                      f"alpha_x {o.get('alpha_x')}, alpha_y {o.get('alpha_y')}, reliable {o['reliable']} {o.get('why', '')}")
        objects = results[0.25]
        panel, brushed = objects["panel"], objects["brushed"]
        for name, o in (("panel", panel), ("brushed", brushed)):
            expect(o["pixels"] < 0.9 * unclipped[name], (name, o["pixels"]))  # the highlight clips: not fitted
        expect(panel["model"] == "isotropic" and panel["reliable"], panel)
        expect(abs(panel["alpha"] / truth["panel"]["alpha"] - 1) <= 0.5, panel)
        expect(brushed["model"] == "anisotropic" and brushed["reliable"], brushed)
        for axis in ("alpha_x", "alpha_y"):
            expect(abs(brushed[axis] / truth["brushed"][axis] - 1) <= 0.5, (axis, brushed))
        angle = angle_between(brushed["direction"], truth["brushed"]["direction"])
        print(f"x0.25 brushed direction {angle:.3f} degrees from the truth")
        expect(angle <= 10, angle)
        brushed = results[0.5]["brushed"]
        on_rung = brushed["model"] == "anisotropic" and abs(brushed["alpha_y"] / truth["brushed"]["alpha_y"] - 1) <= 0.5
        expect(on_rung or not brushed["reliable"], brushed)  # never silently wrong
        varnish = results[0.5]["varnish"]
        print(f"x0.5 varnish: {varnish['model']}, clipped above diffuse on {varnish.get('clipped_above_diffuse_pixels')} "
              f"pixels, reliable {varnish['reliable']}")
        if varnish["model"] == "diffuse":
            expect(not varnish["reliable"] and "clipped highlight" in varnish["why"], varnish)
        # At x0.25 no object left on the diffuse rung is saturated above its prediction.
        expect(all("clipped_above_diffuse_pixels" not in o for o in results[0.25].values() if o["model"] == "diffuse"),
               results[0.25])


def recover_at_budgets(lumiere, bundle, tmp, budgets):
    """materials.json of `recover --budget B` on BUNDLE for each B (each must succeed)."""
    runs = {}
    for budget in budgets:
        out = os.path.join(tmp, budget)
        code, err = recover(lumiere, bundle, out, "--budget", budget)
        expect(code == 0, err)
        runs[budget] = json.load(open(os.path.join(out, "materials.json")))
    return runs


def case_budget_trades_accuracy_for_time(lumiere, source):
    """`--budget`: a budget no setting can meet gets the coarsest plan (and
    says so), a generous one recover's defaults; the coarse plan still
    recovers room_diffuse within the rd goal, every object still
    diffuse (docs/budget.md). --budget and --element-size
    together are refused."""
    fixture = os.path.join(source, "fixtures/room_diffuse")
    truth = json.load(open(os.path.join(fixture, "truth.json")))["materials"]
    bundle = os.path.join(fixture, "bundle")
    with tempfile.TemporaryDirectory() as tmp:
        plans = {}
        for budget, m in recover_at_budgets(lumiere, bundle, tmp, ("0.2", "1000")).items():
            plans[budget] = m["lumiere"]["budget"]
            rms, count = rd_rms(m["objects"], truth, "budget " + budget)
            print(f"budget {budget} s: {plans[budget]}; rd RMS {rms:.4f} over {count} objects")
            expect(count == 6 and rms <= 0.02, (count, rms))
            expect(m["lumiere"]["options"]["element_size_m"] == plans[budget]["element_size_m"], m["lumiere"]["options"])
        tight, generous = plans["0.2"], plans["1000"]
        expect(not tight["fits"] and generous["fits"], plans)
        expect(tight["element_size_m"] > 1.9 * generous["element_size_m"], plans)
        expect(tight["elements"] < generous["elements"] / 3, plans)
        expect(tight["emitter_samples"] < generous["emitter_samples"] == 4, plans)
        expect(generous["max_iterations"] == 20 and generous["climb_pixels"] == 0, generous)
        code, err = recover(lumiere, bundle, os.path.join(tmp, "none"))
        expect(code == 0, err)
        expect(json.load(open(os.path.join(tmp, "none", "materials.json")))["lumiere"]["budget"] is None, "budget")
        code, err = recover(lumiere, bundle, os.path.join(tmp, "both"), "--budget", "5", "--element-size", "0.3")
        expect(code != 0 and "excludes" in err, err)
        expect(not os.path.exists(os.path.join(tmp, "both")), "output written")


def case_budget_on_the_ladder_room(lumiere, source):
    """`--budget` on a glossy room (room_ladder): the ladder plans its glossy
    samples for what the first diffuse recovery leaves (core/inverse/ladder.h). A
    budget nothing can meet gets the fewest samples with `fits: false`; the
    climbs and rounds it leaves out are named, and every object whose climb
    was cut says so (`reliable: false`, the time budget as the reason); the
    observed diffuse objects still come out diffuse within the rd goal.
    A generous budget gets the default samples, leaves nothing out and puts
    every object on its rung. No timing is asserted (the bench measures it)."""
    fixture = os.path.join(source, "fixtures/room_ladder")
    truth = json.load(open(os.path.join(fixture, "truth.json")))["materials"]
    bundle = os.path.join(fixture, "bundle")
    with tempfile.TemporaryDirectory() as tmp:
        runs = recover_at_budgets(lumiere, bundle, tmp, ("0.5", "1000"))
        for budget, m in runs.items():
            ladder = m["lumiere"]["budget"]["ladder"]
            print(f"budget {budget} s: ladder {ladder}")
            objects = m["objects"]
            squares = []
            for name, t in truth.items():
                o = objects[name]
                print(f"  {name}: {o['model']} reliable {o['reliable']} {o.get('why', '')}"[:300])
                if t["type"] == "diffuse" and o["pixels"] >= 64:
                    expect(o["model"] == "diffuse", (budget, name, o["model"]))
                    squares += [(o["rd"][c] - t["rd"][c]) ** 2 for c in range(3)]
            rms = math.sqrt(sum(squares) / len(squares))
            print(f"  diffuse rd RMS {rms:.4f} over {len(squares) // 3} objects")
            expect(rms <= 0.02, (budget, rms))
            cut = [n for n, o in objects.items() if "time budget" in o.get("why", "")]
            expect(all(not objects[n]["reliable"] for n in cut), cut)
            # An object is cut exactly when a round was skipped.
            expect(bool(cut) == any(s.startswith("round") for s in ladder["skipped"]), (cut, ladder))
        tight = runs["0.5"]["lumiere"]["budget"]["ladder"]
        generous = runs["1000"]["lumiere"]["budget"]["ladder"]
        expect(not tight["fits"] and tight["glossy_samples"] == 1 and tight["skipped"], tight)
        expect(generous["fits"] and generous["glossy_samples"] == 6 and not generous["skipped"], generous)
        expect(generous["predicted_s"] <= generous["available_s"], generous)
        objects = runs["1000"]["objects"]
        for name, model in (("mirror", "specular"), ("mirror_tinted", "specular"), ("varnish", "diffuse_specular"),
                            ("panel", "isotropic"), ("brushed", "anisotropic"), ("poster", "textured")):
            expect(objects[name]["model"] == model and objects[name]["reliable"], (name, objects[name]))


def case_peak_memory_of_a_1280x960_photo(lumiere, source):
    """The memory goal: the peak resident set of `recover` on fixtures/room_large
    (room_diffuse at 1280 x 960) under 300 MiB, and the recovery as good as
    at 640 x 480 (docs/ladder.md, "Memory"). This process's only child is
    the command, so RUSAGE_CHILDREN's maximum is its own."""
    fixture = os.path.join(source, "fixtures/room_large")
    truth = json.load(open(os.path.join(fixture, "truth.json")))["materials"]
    with tempfile.TemporaryDirectory() as tmp:
        m = variant_materials(lumiere, fixture, tmp)
        peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024  # KiB on Linux
        rms, count = rd_rms(m["objects"], truth, "1280x960")
        print(f"peak resident set {peak_mib:.1f} MiB; rd RMS {rms:.4f} over {count} objects")
        expect(peak_mib < 300, peak_mib)
        expect(count == 6 and rms <= 0.02, (count, rms))


def case_two_lamps(lumiere, source):
    """fixtures/room_two_lamps (Cycles): room_diffuse with a second, bluish lamp behind the camera
    (never in view): the rd goal, RMS <= 0.02 over the observed objects (measured 0.0033)."""
    with tempfile.TemporaryDirectory() as tmp:
        truth, found = recover_fixture(lumiere, source, "room_two_lamps", tmp)
        for name in ("lamp", "lamp_back"):
            expect(found["objects"][name]["model"] == "emitter", found["objects"][name])
        expect_rd_goal(found, truth, "room_two_lamps", 6)


def case_curved_room(lumiere, source):
    """fixtures/room_curved (Cycles): a glossy sphere (isotropic Ward alpha 0.08, 1,152 flat faces)
    and a diffuse cylinder written with their corners' exact normals (vn), rendered smooth-shaded
    with those normals. The ladder's goals as on room_ladder: the diffuse objects diffuse, their rd
    RMS <= 0.02 (the cylinder's too); the sphere isotropic, alpha within 25%, rs within 0.05, rd
    within 0.02. The same OBJ without its vn (flat faces, which is not what was rendered): the
    sphere's fit misses by more than twice as much (measured 0.133 against 0.040), so the fit
    follows the shading normals."""
    fixture = os.path.join(source, "fixtures/room_curved")
    with tempfile.TemporaryDirectory() as tmp:
        truth, found = recover_fixture(lumiere, source, "room_curved", tmp)
        materials, objects = truth["materials"], found["objects"]
        for name, t in materials.items():
            if t["type"] == "diffuse" and objects[name]["pixels"] >= 64:
                expect(objects[name]["model"] == "diffuse", (name, objects[name]))
        expect_rd_goal(found, truth, "room_curved", 5)
        ball, true_ball = objects["ball"], materials["ball"]
        print(f"ball: {ball['model']} rd {ball['rd']} rs {ball['rs']} alpha {ball['alpha']} error {ball['error']}")
        expect(ball["model"] == "isotropic", ball)
        expect(abs(ball["alpha"] / true_ball["alpha"] - 1) <= 0.25, ball)
        expect(max(abs(ball["rs"][c] - true_ball["rs"][c]) for c in range(3)) <= 0.05, ball)
        expect(max(abs(ball["rd"][c] - true_ball["rd"][c]) for c in range(3)) <= 0.02, ball)
        flat = os.path.join(tmp, "flat")
        shutil.copytree(os.path.join(fixture, "bundle"), flat)
        obj = os.path.join(flat, "scene.obj")
        lines = [line for line in open(obj) if not line.startswith("vn ")]
        open(obj, "w").writelines(re.sub(r"//\d+", "", line) for line in lines)
        code, err = recover(lumiere, flat, os.path.join(tmp, "flat_out"))
        expect(code == 0, err)
        flat_ball = json.load(open(os.path.join(tmp, "flat_out", "materials.json")))["objects"]["ball"]
        print(f"ball without vn: {flat_ball['model']} rs {flat_ball.get('rs')} alpha {flat_ball.get('alpha')} "
              f"error {flat_ball['error']}")
        expect(flat_ball["error"] > 2 * ball["error"], (flat_ball["error"], ball["error"]))



def diffuse_left_diffuse(materials, objects):
    """The (name, recovered object) of every truly diffuse object recovered diffuse."""
    return [(name, objects[name]) for name, t in materials.items()
            if t["type"] == "diffuse" and objects.get(name, {}).get("model") == "diffuse"]


def case_glossy_objects_left_diffuse_are_flagged(lumiere, source):
    """fixtures/random/tuning/random_001 (Cycles, one of the family's tuning rooms): three
    reflecting objects that pass for diffuse, each flagged by one of docs/ladder.md's checks,
    and no diffuse object flagged by them. sphere_0 (isotropic, its highlight in view but
    clipped): `clipped_highlight_pixels`; anisotropic_2 (its highlight cannot show, rd measured
    0.19 over the truth's with the room it reflects): `mirror_term_rd_shift` over 0.12, about that
    error; mirror_tinted_1 (a tinted mirror passing for diffuse, rd 0.37 off): the lamp through a
    rough lobe, `lobe_rd_shift` over 0.02, and the room through a lobe, over 0.06, which makes it
    climb after the rounds to the imperfect mirror (rs 0.29, 0.35, 0.58 for 0.80, 0.55, 0.69),
    unreliable as that climb's rungs are."""
    with tempfile.TemporaryDirectory() as tmp:
        truth, found = recover_fixture(lumiere, source, "random/tuning/random_001", tmp)
        materials, objects = truth["materials"], found["objects"]

        def rd_off(name):
            return max(abs(objects[name]["rd"][c] - materials[name]["rd"][c]) for c in range(3))

        sphere = objects["sphere_0"]
        expect(materials["sphere_0"]["type"] == "isotropic" and truth["highlight_visible"]["sphere_0"], truth)
        expect(sphere["model"] == "diffuse" and not sphere["reliable"], sphere)
        expect(sphere.get("clipped_highlight_pixels", 0) >= 1 and "clipped highlight" in sphere["why"], sphere)
        brushed = objects["anisotropic_2"]
        expect(brushed["model"] == "diffuse" and not brushed["reliable"], brushed)
        print(f"anisotropic_2: rd off by {rd_off('anisotropic_2'):.3f}, "
              f"mirror_term_rd_shift {brushed.get('mirror_term_rd_shift')}")
        expect(rd_off("anisotropic_2") > 0.1, brushed)
        expect(brushed.get("mirror_term_rd_shift", 0) > 0.12 and "room's reflection" in brushed["why"], brushed)
        expect(abs(brushed["mirror_term_rd_shift"] / rd_off("anisotropic_2") - 1) < 0.25, brushed)
        mirror = objects["mirror_tinted_1"]
        expect(materials["mirror_tinted_1"]["type"] == "specular", materials["mirror_tinted_1"])
        expect(mirror.get("lobe_rd_shift", 0) > 0.02 and mirror.get("room_lobe_rd_shift", 0) > 0.06, mirror)
        expect(mirror["model"] == "specular" and not mirror["reliable"], mirror)
        expect("climbed to after the rounds" in mirror["why"], mirror)
        diffuse = diffuse_left_diffuse(materials, objects)
        expect(len(diffuse) >= 5, diffuse)
        for name, o in diffuse:
            expect("clipped_highlight_pixels" not in o, (name, o))
            expect(o.get("lobe_rd_shift", 0) <= 0.02 and o.get("mirror_term_rd_shift", 0) <= 0.12, (name, o))


def case_glossy_object_reflecting_the_room_is_flagged(lumiere, source):
    """fixtures/random/tuning/random_318 (Cycles): isotropic_2 (Ward, rs 0.30, alpha 0.10), whose
    highlight cannot show from the camera, is left diffuse with rd high by the room it reflects
    (measured 0.156 over the truth's). The lobe check with the room's light through the lobe
    (docs/ladder.md, "The room through a lobe") finds a lobe (alpha 0.05) that puts rd 0.163
    away: unreliable, the shift within a quarter of the error. No diffuse object of the room is
    flagged by it."""
    with tempfile.TemporaryDirectory() as tmp:
        truth, found = recover_fixture(lumiere, source, "random/tuning/random_318", tmp)
        materials, objects = truth["materials"], found["objects"]
        glossy = objects["isotropic_2"]
        off = max(abs(glossy["rd"][c] - materials["isotropic_2"]["rd"][c]) for c in range(3))
        print(f"isotropic_2: rd off by {off:.3f}, room_lobe_rd_shift {glossy.get('room_lobe_rd_shift')}, "
              f"alpha {glossy.get('room_lobe_alpha')}")
        expect(materials["isotropic_2"]["type"] == "isotropic" and not truth["highlight_visible"]["isotropic_2"],
               truth)
        expect(glossy["model"] == "diffuse" and not glossy["reliable"], glossy)
        expect(off > 0.1, glossy)
        expect(glossy.get("room_lobe_rd_shift", 0) > 0.06 and "room's light through a Ward lobe" in glossy["why"],
               glossy)
        expect(abs(glossy["room_lobe_rd_shift"] / off - 1) < 0.25, glossy)
        diffuse = diffuse_left_diffuse(materials, objects)
        expect(len(diffuse) >= 5, diffuse)
        for name, o in diffuse:
            expect("room's light through a Ward lobe" not in o.get("why", ""), (name, o))


def case_objects_the_room_lobe_finds_climb_after_the_rounds(lumiere, source):
    """fixtures/random/tuning/random_215 (Cycles): sphere_4 (isotropic Ward, alpha 0.161, its
    highlight in view) and mirror_tinted_2 (rs 0.60, 0.63, 0.62) pass as diffuse within their
    thresholds; the lobe check with the room's light through the lobe finds both, and they climb
    after the rounds (docs/ladder.md, "Climbing what the room through a lobe found"). Measured:
    the sphere isotropic with alpha 0.167 and rd within 0.03, the mirror an imperfect mirror with
    rs 0.050 off; both unreliable, as that climb's rungs are."""
    with tempfile.TemporaryDirectory() as tmp:
        truth, found = recover_fixture(lumiere, source, "random/tuning/random_215", tmp)
        materials, objects = truth["materials"], found["objects"]
        sphere, mirror = objects["sphere_4"], objects["mirror_tinted_2"]
        print(f"sphere_4: {sphere['model']} alpha {sphere.get('alpha')} rd {sphere['rd']}; "
              f"mirror_tinted_2: {mirror['model']} rs {mirror.get('rs')}")
        expect(materials["sphere_4"]["type"] == "isotropic" and truth["highlight_visible"]["sphere_4"], truth)
        expect(sphere["model"] == "isotropic" and not sphere["reliable"], sphere)
        expect("climbed to after the rounds" in sphere["why"], sphere)
        expect(abs(sphere["alpha"] / materials["sphere_4"]["alpha"] - 1) <= 0.25, sphere)
        expect(max(abs(sphere["rd"][c] - materials["sphere_4"]["rd"][c]) for c in range(3)) <= 0.05, sphere)
        expect(materials["mirror_tinted_2"]["type"] == "specular", materials["mirror_tinted_2"])
        expect(mirror["model"] == "specular" and not mirror["reliable"], mirror)
        expect(max(abs(mirror["rs"][c] - materials["mirror_tinted_2"]["rs"][c]) for c in range(3)) <= 0.08, mirror)


def case_clipped_tag_paper_leaves_the_scale_right(lumiere, source):
    """Two of the family's tuning rooms, exposure unknown, whose tags' white paper is clipped but
    for a few pixels: random_004 (PNG; 10 white pixels left, each mixed with a black cell) and
    random_112 (JPEG; the white pixels left read 250-254, clipped but for the coding's error).
    Those pixels set the scale at 0.70 and 0.46 for the render's 2.0, every rd 1.5 x the truth's
    (docs/stability.md, "The tags' paper partly clipped" and "Clipped JPEG blocks"). With a
    tag's white cells left out where any is clipped, and a JPEG's near-ceiling pixels in clipped
    blocks counted as clipped, the black cells set it: within 5% of the truth (measured 2.07,
    1.97), the tags within 5% of each other (1.9%, 1.3%), the diffuse objects' median rd error
    at most 0.03 (0.027, 0.024)."""
    for room in ("random_004", "random_112"):
        with tempfile.TemporaryDirectory() as tmp:
            truth, found = recover_fixture(lumiere, source, "random/tuning/" + room, tmp)
            frames = json.load(open(os.path.join(source, "fixtures/random/tuning", room, "bundle/frames.json")))
            expect(frames["frames"][0]["exposure_scale"] is None, frames)
            scale = found["lumiere"]["photometric_scale"]
            true_scale = truth["render"]["exposure_scale"]
            errors = sorted(max(abs(o["rd"][c] - t["rd"][c]) for c in range(3))
                            for name, t in truth["materials"].items()
                            for o in [found["objects"].get(name, {})]
                            if t["type"] == "diffuse" and o.get("model") == "diffuse")
            median = errors[len(errors) // 2] if errors else 1.0
            print(f"{room}: scale {scale['exposure_scale']:.3f} (truth {true_scale}), tags "
                  f"{scale['largest_tag_deviation']:.3f} apart, diffuse rd error median {median:.3f} "
                  f"over {len(errors)}")
            expect(abs(scale["exposure_scale"] / true_scale - 1) <= 0.05, (room, scale))
            expect(scale["largest_tag_deviation"] <= 0.05, (room, scale))
            expect(len(errors) >= 5 and median <= 0.03, (room, errors))


if __name__ == "__main__":
    sys.exit(main(globals()))
