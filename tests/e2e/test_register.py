#!/usr/bin/env python3
"""End-to-end tests of `lumiere register` on the Blender-rendered fixtures,
against their ground truth (fixtures/NAME/truth.json, which lumiere never
reads). Goals from issue 4: RMS <= 0.3 px, camera centre within 1 cm,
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
    expect(files == ["index.png", "mask.png", "overlay.png", "registration.json"], files)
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
    fixture = os.path.join(source, "fixtures/room_diffuse")
    truth = json.load(open(os.path.join(fixture, "truth.json")))
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture, tmp)

        def move(tags):  # declared 5 cm from where the photo shows it: as if moved after measuring
            t = tags["tags"][2]
            t["corners"] = [[c[0], c[1] + 0.05, c[2]] for c in t["corners"]]
        moved = edit_json(os.path.join(bundle, "tags.json"), move)["tags"][2]
        code, r, err, _ = register(lumiere, bundle)
        expect(code == 0, err)
        by_id = {t["id"]: t for t in r["tags"]}
        expect(not by_id[moved["id"]]["used"] and "moved" in by_id[moved["id"]]["why"], by_id[moved["id"]])
        expect(sum(t["used"] for t in r["tags"]) == len(r["tags"]) - 1, r["tags"])
        d, angle = pose_errors(r["cam_from_world"], truth["cam_from_world"])
        print(f"without the moved tag: rms {r['rms_px']:.3f} px, centre error {d * 1000:.1f} mm, rotation {angle:.3f} deg")
        # Three tags left (two on one wall): the pose is less constrained than
        # with four; measured 23 mm and 0.40 degree. Bounds: 3 cm, 0.5 degree.
        expect(r["rms_px"] <= 0.3 and d <= 0.03 and angle <= 0.5, (r["rms_px"], d, angle))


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
        # Issue 4 expects about 1-2 cm and 0.2-0.35 degree from four tags.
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
