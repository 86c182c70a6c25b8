#!/usr/bin/env python3
"""End-to-end tests of `lumiere calibrate`. The real-data check of the calibration goal:
OpenCV's own photos of a real camera (left01.jpg ... left14.jpg, no left10,
from Debian's opencv-doc) must calibrate to within 1% of OpenCV's focal
length (fx = fy = 535.9) and 3 px of its principal point (342.3, 235.6), as
given by left_intrinsics.yml beside them. Then the bad inputs.

usage: test_calibrate.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import glob
import json
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import copy_bundle, expect, main, run  # noqa: E402

OPENCV_DATA = "/usr/share/doc/opencv-doc/examples/data"
# OpenCV's result (left_intrinsics.yml: 13 views, CALIB_FIX_ASPECT_RATIO).
OPENCV_F, OPENCV_CX, OPENCV_CY = 535.9157, 342.2832, 235.5708
SKIP = 77


def opencv_photos():
    photos = sorted(glob.glob(os.path.join(OPENCV_DATA, "left[0-9][0-9].jpg")))
    if len(photos) < 13:
        print(f"skipped: OpenCV's sample photos are not in {OPENCV_DATA} (apt-get install opencv-doc; "
              "scripts/setup installs it)")
        sys.exit(SKIP)
    return photos


def calibrate(lumiere, *args):
    """Runs calibrate with --json into a scratch camera.json; (process, summary, camera.json or None)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "camera.json")
        p = run(lumiere, "calibrate", *args, "--out", out, "--json")
        camera = json.load(open(out)) if os.path.exists(out) else None
        expect(p.returncode != 0 or camera is not None, "exit 0 without camera.json")
        expect(p.returncode == 0 or camera is None, "camera.json written by a failed run")
        expect(os.listdir(tmp) in ([], ["camera.json"]), os.listdir(tmp))  # no temporary left behind
        summary = json.loads(p.stdout) if p.returncode == 0 else None
        return p, summary, camera


def case_opencv_photos_meet_the_goals(lumiere, source):
    photos = opencv_photos()
    p, s, camera = calibrate(lumiere, "--chessboard", "9x6", "--square", "0.025", *photos)
    expect(p.returncode == 0, p.stderr)
    c = s["camera"]
    for view in s["views"]:
        print(f"  {os.path.basename(view['file'])}: {view['corners']} corners, RMS {view.get('rms_px', float('nan')):.3f} px")
    print(f"fx {c['fx']:.2f} fy {c['fy']:.2f} cx {c['cx']:.2f} cy {c['cy']:.2f} RMS {s['rms_px']:.3f} px; "
          f"vs OpenCV: fx {100 * (c['fx'] / OPENCV_F - 1):+.2f}%, fy {100 * (c['fy'] / OPENCV_F - 1):+.2f}%, "
          f"cx {c['cx'] - OPENCV_CX:+.2f} px, cy {c['cy'] - OPENCV_CY:+.2f} px; k {c['distortion']}")
    expect(all(v["used"] and v["corners"] == 54 and v["rms_px"] < 2 for v in s["views"]), s["views"])
    expect(s["used_views"] == len(photos), s["used_views"])
    # The calibration goal: 1% in focal length, 3 px in principal point.
    expect(abs(c["fx"] / OPENCV_F - 1) <= 0.01 and abs(c["fy"] / OPENCV_F - 1) <= 0.01, (c["fx"], c["fy"]))
    expect(abs(c["cx"] - OPENCV_CX) <= 3 and abs(c["cy"] - OPENCV_CY) <= 3, (c["cx"], c["cy"]))
    # OpenCV's own sample reports 0.39 px over these views.
    expect(s["rms_px"] <= 0.5, s["rms_px"])
    # camera.json in the spec's form (docs/bundle_format.md), the same camera.
    expect((camera["width"], camera["height"]) == (640, 480), camera)
    expect(len(camera["distortion"]) == 5, camera["distortion"])
    expect(all(camera[k] == c[k] for k in ("fx", "fy", "cx", "cy")), camera)
    # ... which lumiere's own bundle reader takes (its extra `calibration` field ignored).
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(os.path.join(source, "fixtures/room_diffuse"), tmp)
        with open(os.path.join(bundle, "camera.json"), "w") as f:
            json.dump(camera, f)
        info = run(lumiere, "info", bundle, "--json")
        expect(info.returncode == 0, info.stderr)
        expect(f"{c['fx']:.2f}" in run(lumiere, "info", bundle).stdout, "camera.json not read back")


def case_opencv_photos_one_focal(lumiere, source):
    """OpenCV's sample ran with CALIB_FIX_ASPECT_RATIO: so does --fix-aspect-ratio."""
    photos = opencv_photos()
    p, s, _ = calibrate(lumiere, "--chessboard", "9x6", "--square", "0.025", "--fix-aspect-ratio", *photos)
    expect(p.returncode == 0, p.stderr)
    c = s["camera"]
    print(f"fx = fy {c['fx']:.2f} ({100 * (c['fx'] / OPENCV_F - 1):+.2f}%), cx {c['cx']:.2f} "
          f"({c['cx'] - OPENCV_CX:+.2f}), cy {c['cy']:.2f} ({c['cy'] - OPENCV_CY:+.2f}), RMS {s['rms_px']:.3f} px")
    expect(c["fx"] == c["fy"], (c["fx"], c["fy"]))
    expect(abs(c["fx"] / OPENCV_F - 1) <= 0.01, c["fx"])
    expect(abs(c["cx"] - OPENCV_CX) <= 3 and abs(c["cy"] - OPENCV_CY) <= 3, (c["cx"], c["cy"]))


def blender_target_recovers_the_truth(lumiere, source, target, args, max_rms, k1_tolerance, k2_tolerance):
    """fixtures/calibration/TARGET: 12 Cycles renders through a known camera with k1, k2
    (render_calibration.py), calibrated with all five distortion terms free and with k3 fixed."""
    fixture = os.path.join(source, "fixtures/calibration", target)
    truth = json.load(open(os.path.join(fixture, "truth.json")))["camera"]
    photos = sorted(glob.glob(os.path.join(fixture, "view*.png")))
    expect(len(photos) == 12, photos)
    for extra in ([], ["--fix-k3"]):
        p, s, _ = calibrate(lumiere, *args, *extra, *photos)
        expect(p.returncode == 0, p.stderr)
        c = s["camera"]
        print(f"{target}, {' '.join(extra) or 'all free'}: fx {c['fx']:.2f} fy {c['fy']:.2f} cx {c['cx']:.2f} "
              f"cy {c['cy']:.2f} k1 {c['distortion'][0]:.4f} k2 {c['distortion'][1]:.4f} RMS {s['rms_px']:.3f} px")
        expect(s["used_views"] == 12 and s["rms_px"] < max_rms, s)
        for k in ("fx", "fy"):
            expect(abs(c[k] / truth[k] - 1) <= 0.002, (k, c[k], truth[k]))
        for k in ("cx", "cy"):
            expect(abs(c[k] - truth[k]) <= 0.3, (k, c[k], truth[k]))
        if extra:
            expect(abs(c["distortion"][0] - truth["distortion"][0]) <= k1_tolerance, c["distortion"])
            expect(abs(c["distortion"][1] - truth["distortion"][1]) <= k2_tolerance, c["distortion"])


def case_blender_chessboard_recovers_the_truth(lumiere, source):
    """Measured: fx 559.87, fy 559.93 (truth 560), cx 319.52, cy 239.50 (319.5, 239.5), RMS
    0.049 px; with --fix-k3 k1 -0.1793 (-0.18), k2 0.038 (0.05). Bounds: 0.2% and 0.3 px (about
    the standard deviations x 1.5 and OpenCV's 0.25-0.4 px), k1 within 0.005, k2 within 0.03
    (k2 trades off against the others)."""
    blender_target_recovers_the_truth(lumiere, source, "chessboard", ["--chessboard", "9x6", "--square", "0.025"],
                                      max_rms=0.1, k1_tolerance=0.005, k2_tolerance=0.03)


def case_blender_aprilgrid_recovers_the_truth(lumiere, source):
    """Kalibr's 6x6 aprilgrid layout (88 mm tags, spacing 0.3). Measured: fx 559.60, fy 559.63,
    cx 319.72, cy 239.52, RMS 0.136 px over 1720 corners; with --fix-k3 k1 -0.1852, k2 0.061.
    The AprilTag corners (straight-edge fits, bent by the distortion near the image's edges)
    are about 3 times as noisy as the chessboard's saddle points (RMS 0.14 vs 0.05 px): the
    same focal and principal-point bounds, RMS under 0.3 px (registration's goal) and the
    distortion bounds 3 times the chessboard's."""
    blender_target_recovers_the_truth(lumiere, source, "aprilgrid",
                                      ["--aprilgrid", "6x6", "--tag-size", "0.088", "--spacing", "0.3"],
                                      max_rms=0.3, k1_tolerance=0.015, k2_tolerance=0.09)


def case_bad_chessboard_syntax_is_exit_2(lumiere, source):
    image = os.path.join(source, "fixtures/room_diffuse/bundle/frames/frame0.png")
    p, _, camera = calibrate(lumiere, "--chessboard", "9by6", "--square", "0.025", image, image, image)
    expect(p.returncode == 2 and "--chessboard" in p.stderr and "'9by6'" in p.stderr, (p.returncode, p.stderr))
    p, _, _ = calibrate(lumiere, "--chessboard", "9x6", image)  # no --square
    expect(p.returncode == 2 and "--square" in p.stderr, (p.returncode, p.stderr))
    p, _, _ = calibrate(lumiere, image)  # no target
    expect(p.returncode == 2 and "--chessboard" in p.stderr and "--aprilgrid" in p.stderr, (p.returncode, p.stderr))
    p, _, _ = calibrate(lumiere, "--aprilgrid", "6x6", "--tag-size", "0.088", image)  # no --spacing
    expect(p.returncode == 2 and "--spacing" in p.stderr, (p.returncode, p.stderr))


def case_missing_image_is_exit_2_naming_it(lumiere, source):
    image = os.path.join(source, "fixtures/room_diffuse/bundle/frames/frame0.png")
    missing = os.path.join(source, "fixtures/no_such_photo.jpg")
    p, _, _ = calibrate(lumiere, "--chessboard", "9x6", "--square", "0.025", image, missing, image)
    expect(p.returncode == 2 and missing in p.stderr, (p.returncode, p.stderr))


def case_too_few_views_is_exit_1(lumiere, source):
    # The room photo shows no chessboard: every view is dropped, saying why.
    image = os.path.join(source, "fixtures/room_diffuse/bundle/frames/frame0.png")
    p, _, _ = calibrate(lumiere, "--chessboard", "9x6", "--square", "0.025", image, image, image)
    expect(p.returncode == 1 and "too few usable views (0), need >= 3" in p.stderr, (p.returncode, p.stderr))
    expect(p.stderr.count("found 0 of 54 corners, need >= 54") == 3, p.stderr)
    expect(image in p.stderr, p.stderr)


def case_one_bundle_is_too_few_views(lumiere, source):
    # The room fixture's four tags make one usable view (16 corners); three are needed.
    bundle = os.path.join(source, "fixtures/room_diffuse/bundle")
    p, _, _ = calibrate(lumiere, "--bundles", bundle)
    expect(p.returncode == 1 and "too few usable views (1), need >= 3" in p.stderr, (p.returncode, p.stderr))


def case_opencv_photo_set_two_is_too_few(lumiere, source):
    photos = opencv_photos()[:2]
    p, _, _ = calibrate(lumiere, "--chessboard", "9x6", "--square", "0.025", *photos)
    expect(p.returncode == 1 and "too few usable views (2), need >= 3" in p.stderr, (p.returncode, p.stderr))


if __name__ == "__main__":
    sys.exit(main(globals()))
