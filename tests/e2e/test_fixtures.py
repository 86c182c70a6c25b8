#!/usr/bin/env python3
"""Checks of the fixtures themselves (fixtures/README.md), independent of
lumiere's registration: every rendered tag lands where its tags.json corners
project with the true camera (truth.json).

usage: test_fixtures.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import json
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import expect, main  # noqa: E402


def project(truth, point):
    R, t, K = truth["cam_from_world"]["R"], truth["cam_from_world"]["t"], truth["camera"]
    p = [sum(R[i][k] * point[k] for k in range(3)) + t[i] for i in range(3)]
    return K["fx"] * p[0] / p[2] + K["cx"], K["fy"] * p[1] / p[2] + K["cy"]


def fixtures_with_tags(source):
    root = os.path.join(source, "fixtures")
    for name in sorted(os.listdir(root)):
        bundle = os.path.join(root, name, "bundle")
        if os.path.exists(os.path.join(bundle, "tags.json")) and os.path.exists(os.path.join(root, name, "truth.json")):
            yield name, bundle, json.load(open(os.path.join(root, name, "truth.json")))


# Tags seen more obliquely than this (the angle between the tag's normal and
# the ray to its centre) need not be detected: libapriltag found a 30-70 px
# tag at 74 degrees and lost one at 78 on room_grazing; 70 keeps a margin.
MAX_REQUIRED_ANGLE_DEG = 70


def viewing_angle(truth, tag):
    corners = tag["corners"]
    centre = [sum(c[i] for c in corners) / 4 for i in range(3)]
    a = [corners[1][i] - corners[0][i] for i in range(3)]
    b = [corners[3][i] - corners[0][i] for i in range(3)]
    n = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    ray = [truth["camera_centre_world"][i] - centre[i] for i in range(3)]
    cos = abs(sum(n[i] * ray[i] for i in range(3))) / (math.hypot(*n) * math.hypot(*ray))
    return math.degrees(math.acos(min(1.0, cos)))


def case_tags_land_on_their_true_projections(lumiere, source):
    """Detected at full resolution: each tag's corner RMS within 0.3 px of the
    projection of its declared corners; every tag found, except one that the
    fixture covers on purpose (truth.json covered_tags) or sees at a grazing
    angle."""
    checked = 0
    for name, bundle, truth in fixtures_with_tags(source):
        frames = json.load(open(os.path.join(bundle, "frames.json")))["frames"]
        ldr = [f["file"] for f in frames if not f["file"].endswith(".exr")]
        p = subprocess.run([lumiere, "detect", "--json", "--decimate", "1", os.path.join(bundle, ldr[0])],
                           capture_output=True, text=True, timeout=120)
        expect(p.returncode == 0, p.stderr)
        found = {d["id"]: d for d in json.loads(p.stdout)["detections"]}
        tags = json.load(open(os.path.join(bundle, "tags.json")))["tags"]
        for tag in tags:
            if tag["id"] not in found:
                angle = viewing_angle(truth, tag)
                excused = tag["id"] in truth.get("covered_tags", []) or angle > MAX_REQUIRED_ANGLE_DEG
                print(f"{name}: tag {tag['id']} not detected (seen at {angle:.0f} degrees"
                      f"{', covered' if tag['id'] in truth.get('covered_tags', []) else ''})")
                expect(excused, f"{name}: tag {tag['id']} not detected")
                continue
            errors = [math.dist(c, project(truth, w)) for c, w in zip(found[tag["id"]]["corners"], tag["corners"])]
            rms = math.sqrt(sum(e * e for e in errors) / 4)
            print(f"{name}: tag {tag['id']} RMS {rms:.3f} px, worst corner {max(errors):.3f} px")
            expect(rms <= 0.3, f"{name}: tag {tag['id']} is {rms:.3f} px (RMS) from its true projection")
            checked += 1
    expect(checked > 0, "no fixture with tags")


def aprilgrid_corners(grid, tag_id):
    """Kalibr's layout (calib/intrinsics.h): tag k at column k % cols, row k // cols from the
    bottom-left, corners p[0..3] bottom-left, bottom-right, top-right, top-left, y up."""
    size, pitch = grid["tag_size_m"], (1 + grid["spacing"]) * grid["tag_size_m"]
    x0, y0 = (tag_id % grid["tags"][0]) * pitch, (tag_id // grid["tags"][0]) * pitch
    return [[x0, y0, 0], [x0 + size, y0, 0], [x0 + size, y0 + size, 0], [x0, y0 + size, 0]]


def project_distorted(camera, cam_from_board, point):
    """OpenCV's model with k1, k2 (the fixture's distortion; p1 = p2 = k3 = 0)."""
    R, t = cam_from_board["R"], cam_from_board["t"]
    p = [sum(R[i][k] * point[k] for k in range(3)) + t[i] for i in range(3)]
    x, y = p[0] / p[2], p[1] / p[2]
    k1, k2 = camera["distortion"][:2]
    r2 = x * x + y * y
    f = 1 + k1 * r2 + k2 * r2 * r2
    return camera["fx"] * x * f + camera["cx"], camera["fy"] * y * f + camera["cy"]


def case_aprilgrid_tags_land_on_their_true_projections(lumiere, source):
    """fixtures/calibration/aprilgrid: each detected tag's corner RMS within 0.3 px of the
    distorted projection of its Kalibr-layout corners through the true camera and pose (the
    rooms' check, with the lens distortion); at least 24 of the 36 tags in every view (Kalibr's
    minimum is 4: the views are meant to be full). Measured: 430 tags, the worst 0.27 px."""
    root = os.path.join(source, "fixtures", "calibration", "aprilgrid")
    truth = json.load(open(os.path.join(root, "truth.json")))
    grid, camera = truth["aprilgrid"], truth["camera"]
    worst, tags = 0.0, 0
    for view in truth["views"]:
        p = subprocess.run([lumiere, "detect", "--json", "--decimate", "1", os.path.join(root, view["file"])],
                           capture_output=True, text=True, timeout=120)
        expect(p.returncode == 0, p.stderr)
        found = json.loads(p.stdout)["detections"]
        expect(len(found) >= 24, f"{view['file']}: {len(found)} tags")
        for d in found:
            expect(d["id"] < grid["tags"][0] * grid["tags"][1], f"{view['file']}: stray tag {d['id']}")
            errors = [math.dist(c, project_distorted(camera, view["cam_from_board"], w))
                      for c, w in zip(d["corners"], aprilgrid_corners(grid, d["id"]))]
            rms = math.sqrt(sum(e * e for e in errors) / 4)
            tags += 1
            worst = max(worst, rms)
            expect(rms <= 0.3, f"{view['file']}: tag {d['id']} is {rms:.3f} px (RMS) from its true projection")
        print(f"aprilgrid {view['file']}: {len(found)} tags")
    print(f"aprilgrid: {tags} tags, the worst {worst:.3f} px (RMS) from its true projection")


def case_ladder_truth_as_promised(lumiere, source):
    """room_ladder (fixtures/README.md): each ladder object well seen, the
    front wall seen only through the mirror, the lamp's highlight where it
    was placed and not on panel_hidden, the poster's texture beside the
    bundle (never inside it) and texels of at least 4 px."""
    root = os.path.join(source, "fixtures", "room_ladder")
    truth = json.load(open(os.path.join(root, "truth.json")))
    direct, through = truth["pixels_direct"], truth["pixels_through_mirror"]
    for name in ("mirror", "mirror_tinted", "varnish", "panel", "panel_hidden", "brushed", "poster"):
        print(f"room_ladder: {name} {direct.get(name, 0)} px directly")
        expect(direct.get(name, 0) >= 2000, f"room_ladder: {name} has {direct.get(name, 0)} px")
    expect("wall_front" in truth["seen_only_through_mirror"], truth["seen_only_through_mirror"])
    seen = truth["pixels_through_each_mirror"]["mirror"].get("wall_front", 0)
    print(f"room_ladder: wall_front {seen} px through the mirror, {through.get('wall_front', 0)} through both")
    expect(seen >= 3000, f"room_ladder: wall_front {seen} px through the mirror")
    expected = {"varnish": True, "panel": True, "brushed": True, "panel_hidden": False}
    for name, visible in expected.items():
        expect(truth["highlight_visible"][name] == visible, f"room_ladder: {name} highlight_visible")
    poster = truth["materials"]["poster"]
    expect(min(poster["texel_px_min"]) >= 4, poster["texel_px_min"])
    rows = json.load(open(os.path.join(root, poster["map"])))["rd"]
    expect(len(rows) == poster["texels"][1] and all(len(r) == poster["texels"][0] for r in rows), "poster map size")
    mean = [sum(t[c] for r in rows for t in r) / (len(rows) * len(rows[0])) for c in range(3)]
    expect(max(abs(mean[c] - poster["rd"][c]) for c in range(3)) < 1e-9, "poster mean rd")
    inside = [f for _, _, files in os.walk(os.path.join(root, "bundle")) for f in files if "rd" in f]
    expect(not inside, f"truth inside the bundle: {inside}")
    for name, m in truth["materials"].items():
        if "rs" in m:
            expect(max(m["rd"][c] + m["rs"][c] for c in range(3)) <= 1, f"{name}: rd + rs > 1")


if __name__ == "__main__":
    sys.exit(main(globals()))
