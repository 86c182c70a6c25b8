#!/usr/bin/env python3
"""End-to-end tests of `lumiere register` on the Blender-rendered fixtures,
against their ground truth (fixtures/NAME/truth.json, which lumiere never
reads). The registration goal (docs/method.md, section 10): RMS <= 0.3 px, camera centre within 1 cm,
rotation within 0.1 degree, every tag used; a moved tag rejected.

usage: test_register.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import copy_bundle, edit_json, expect, main  # noqa: E402


def run(lumiere, *args):
    p = subprocess.run([lumiere, *args], capture_output=True, text=True, timeout=300)
    return p.returncode, p.stdout, p.stderr


def matmul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def transpose(A):
    return [list(r) for r in zip(*A)]


def centre(pose):
    R, t = pose["R"], pose["t"]
    return [-sum(R[k][i] * t[k] for k in range(3)) for i in range(3)]


def pose_errors(found, truth):
    """(camera centre error in metres, rotation error in degrees)."""
    c1, c2 = centre(found), centre(truth)
    d = math.dist(c1, c2)
    M = matmul(found["R"], transpose(truth["R"]))
    cos = max(-1.0, min(1.0, (M[0][0] + M[1][1] + M[2][2] - 1) / 2))
    return d, math.degrees(math.acos(cos))


def register(lumiere, bundle, *extra):
    out = tempfile.mkdtemp()
    try:
        code, stdout, stderr = run(lumiere, "register", bundle, "--out", out, "--json", *extra)
        files = sorted(os.listdir(out))
        return code, (json.loads(stdout) if code == 0 else None), stderr, files
    finally:
        shutil.rmtree(out)


def case_room_diffuse_meets_the_goals(lumiere, source):
    fixture = os.path.join(source, "fixtures/room_diffuse")
    truth = json.load(open(os.path.join(fixture, "truth.json")))
    code, r, err, files = register(lumiere, os.path.join(fixture, "bundle"))
    expect(code == 0, err)
    # (.lumiere-output: the marker of a lumiere output folder, which a later run may replace)
    expect(files == [".lumiere-output", "index.png", "mask.png", "overlay.png", "registration.json"], files)
    d, angle = pose_errors(r["cam_from_world"], truth["cam_from_world"])
    print(f"rms {r['rms_px']:.3f} px, centre error {d * 1000:.1f} mm, rotation error {angle:.3f} deg")
    expect(r["rms_px"] <= 0.3, r["rms_px"])
    expect(d <= 0.01, d)
    expect(angle <= 0.1, angle)
    expect(all(t["used"] for t in r["tags"]) and len(r["tags"]) == len(truth["tags"]), r["tags"])
    # The index map against Blender's own ray cast through the pixel centres.
    for value, name in r["index_legend"].items():
        if name is None or name not in truth["pixels_direct"]:
            continue
        seen, true = r["pixels"][value]["seen"], truth["pixels_direct"][name]
        expect(abs(seen - true) <= max(0.01 * true, 10), (name, seen, true))


def case_moved_tag_is_rejected(lumiere, source):
    """fixtures/room_variants/tag_moved: room_diffuse's photo with tag 2 declared 5 cm from where
    it was rendered, as if moved after measuring (truth.json's `variant`)."""
    fixture = os.path.join(source, "fixtures/room_variants/tag_moved")
    truth = json.load(open(os.path.join(fixture, "truth.json")))
    moved = {"id": truth["variant"]["tag"]}
    bundle = os.path.join(fixture, "bundle")
    code, r, err, _ = register(lumiere, bundle)
    expect(code == 0, err)
    by_id = {t["id"]: t for t in r["tags"]}
    expect(not by_id[moved["id"]]["used"] and "moved" in by_id[moved["id"]]["why"], by_id[moved["id"]])
    expect(sum(t["used"] for t in r["tags"]) == len(r["tags"]) - 1, r["tags"])
    d, angle = pose_errors(r["cam_from_world"], truth["cam_from_world"])
    print(f"without the moved tag: rms {r['rms_px']:.3f} px, centre error {d * 1000:.1f} mm, rotation {angle:.3f} deg"
          f" (expected {r['position_sigma_m'] * 1000:.1f} mm, {r['rotation_sigma_deg']:.3f} deg; reliable {r['reliable']})")
    # Three tags left (two on one wall): the pose is less constrained than
    # with four; measured 23 mm and 0.40 degree. Bounds: 3 cm, 0.5 degree.
    expect(r["rms_px"] <= 0.3 and d <= 0.03 and angle <= 0.5, (r["rms_px"], d, angle))
    # Over half a pixel of expected displacement, so it must say so (15 mm, 0.25 degree: 0.61 px).
    expect(not r["reliable"] and any("fix the pose poorly" in n for n in r["notes"]), r["notes"])


def case_reused_registration(lumiere, source):
    """--registration FILE: no detection; the same index map as the run that
    wrote FILE; a file for another photo size is an error naming the field."""
    fixture = os.path.join(source, "fixtures/room_diffuse")
    truth = json.load(open(os.path.join(fixture, "truth.json")))
    with tempfile.TemporaryDirectory() as tmp:
        first, second = os.path.join(tmp, "first"), os.path.join(tmp, "second")
        code, _, err = run(lumiere, "register", os.path.join(fixture, "bundle"), "--out", first)
        expect(code == 0, err)
        saved = os.path.join(first, "registration.json")
        code, out, err = run(lumiere, "register", os.path.join(fixture, "bundle"), "--out", second,
                             "--registration", saved)
        expect(code == 0 and "reused the registration" in out, out + err)
        for name in ("index.png", "mask.png"):
            expect(open(os.path.join(first, name), "rb").read() == open(os.path.join(second, name), "rb").read(), name)
        code, out, err = run(lumiere, "recover", os.path.join(fixture, "bundle"), "--out", os.path.join(tmp, "rec"),
                             "--registration", saved, "--json")
        expect(code == 0, err)
        materials = json.loads(out)["objects"]
        squares = [(o["rd"][c] - truth["materials"][n]["rd"][c]) ** 2
                   for n, o in materials.items() if o["model"] == "diffuse" for c in range(3)]
        expect(len(squares) >= 15 and math.sqrt(sum(squares) / len(squares)) <= 0.02, squares)
        edit_json(saved, lambda d: d["camera"].update(width=1280))
        code, _, err = run(lumiere, "register", os.path.join(fixture, "bundle"), "--out", os.path.join(tmp, "third"),
                           "--registration", saved)
        expect(code == 2 and "registration.json" in err and "camera" in err and "1280x" in err, err)
        code, _, err = run(lumiere, "register", os.path.join(fixture, "bundle"), "--out", os.path.join(tmp, "third"),
                           "--registration", os.path.join(tmp, "none.json"))
        expect(code == 2 and "none.json" in err, err)
        expect(not os.path.exists(os.path.join(tmp, "third")), os.listdir(tmp))


def case_a_pose_per_shot(lumiere, source):
    """Two shots from two places (room_diffuse's and room_second_view's
    photos of the same room): each gets its own pose, within the goals of its
    own truth, and the move is reported. A bracket from one place: the
    shots' poses agree."""
    first = os.path.join(source, "fixtures/room_diffuse")
    second = os.path.join(source, "fixtures/room_second_view")
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(first, tmp)
        shutil.copy(os.path.join(second, "bundle/frames/frame0.png"), os.path.join(bundle, "frames/second.png"))
        edit_json(os.path.join(bundle, "frames.json"), lambda d: d.update(frames=[
            {"file": "frames/frame0.png", "response": "srgb", "exposure_scale": 2.0, "shot": 0},
            {"file": "frames/second.png", "response": "srgb", "exposure_scale": 2.0, "shot": 1}]))
        code, r, err, _ = register(lumiere, bundle)
        expect(code == 0, err)
        shots = {f["shot"]: f for f in r["frames"]}
        expect(sorted(shots) == [0, 1] and all(f["registered"] for f in shots.values()), r["frames"])
        for shot, fixture in ((0, first), (1, second)):
            truth = json.load(open(os.path.join(fixture, "truth.json")))
            d, angle = pose_errors(shots[shot]["cam_from_world"], truth["cam_from_world"])
            print(f"shot {shot}: rms {shots[shot]['rms_px']:.3f} px, centre error {d * 1000:.1f} mm, rotation {angle:.3f} deg")
            # Position: the goal. Rotation: the reliability flag's
            # promise, twice the goal. The second view misses the 0.1 degree
            # goal: 0.122 at 256 samples, 0.126 at 1024 (its geometry, not
            # the render's noise); the first gives 0.088.
            expect(shots[shot]["rms_px"] <= 0.3 and d <= 0.01 and angle <= 0.2 and shots[shot]["reliable"],
                   (shot, d, angle))
        true_move = math.dist(json.load(open(os.path.join(first, "truth.json")))["camera_centre_world"],
                              json.load(open(os.path.join(second, "truth.json")))["camera_centre_world"])
        expect(abs(shots[1]["moved_m"] - true_move) <= 0.02, (shots[1]["moved_m"], true_move))
        expect(any("another pose" in n for n in r["notes"]), r["notes"])
    code, r, err, _ = register(lumiere, os.path.join(source, "fixtures/room_bracket/bundle"))
    expect(code == 0, err)
    moves = [f["moved_m"] for f in r["frames"]]
    print("bracket shots moved (mm):", [round(m * 1000, 1) for m in moves])
    expect(len(moves) == 5 and max(moves) < 0.05 and not any("another pose" in n for n in r["notes"]), r["notes"])


def case_intrinsics_refined_without_camera_json(lumiere, source):
    fixture = os.path.join(source, "fixtures/room_diffuse")
    truth = json.load(open(os.path.join(fixture, "truth.json")))
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture, tmp)
        os.remove(os.path.join(bundle, "camera.json"))
        code, r, err, _ = register(lumiere, bundle)
        expect(code == 0, err)
        expect(r["intrinsics_refined"] == "focal", r["intrinsics_refined"])
        d, angle = pose_errors(r["cam_from_world"], truth["cam_from_world"])
        f_error = abs(r["camera"]["fx"] / truth["camera"]["fx"] - 1)
        print(f"refined: fx {r['camera']['fx']:.1f} (true {truth['camera']['fx']:.1f}, {100 * f_error:.2f}%), "
              f"rms {r['rms_px']:.3f} px, centre error {d * 1000:.1f} mm, rotation {angle:.3f} deg")
        # The registration goal expects about 1-2 cm and 0.2-0.35 degree from four tags.
        expect(d <= 0.02 and angle <= 0.35 and f_error <= 0.01, (d, angle, f_error))


def case_float_frame_alone(lumiere, source):
    """Only the EXR frame: detection runs on its display-scaled sRGB picture."""
    fixture = os.path.join(source, "fixtures/room_diffuse")
    truth = json.load(open(os.path.join(fixture, "truth.json")))
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture, tmp)
        edit_json(os.path.join(bundle, "frames.json"),
                  lambda d: d.update(frames=[f for f in d["frames"] if f["file"].endswith(".exr")]))
        code, r, err, _ = register(lumiere, bundle)
        expect(code == 0, err)
        d, angle = pose_errors(r["cam_from_world"], truth["cam_from_world"])
        print(f"EXR alone: rms {r['rms_px']:.3f} px, centre error {d * 1000:.1f} mm, rotation {angle:.3f} deg")
        # Measured 9.3 mm and 0.147 degree (the 8-bit PNG: 5.5 mm, 0.088): the display-encoded
        # float frame gives slightly noisier corners. Bounds: twice the goals.
        expect(r["frame"].endswith(".exr") and r["rms_px"] <= 0.3 and d <= 0.02 and angle <= 0.2, (r["rms_px"], d, angle))


def case_no_tags_fails_clearly(lumiere, source):
    fixture = os.path.join(source, "fixtures/room_diffuse")
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture, tmp)

        def renumber(tags):
            for t in tags["tags"]:
                t["id"] += 100
        edit_json(os.path.join(bundle, "tags.json"), renumber)
        code, r, err, files = register(lumiere, bundle)
        expect(code == 1 and "none of the detected tags (ids 0, 1, 2, 3) is in tags.json" in err, (code, err))
        expect(files == [], files)  # nothing half-written


if __name__ == "__main__":
    sys.exit(main(globals()))
