#!/usr/bin/env python3
"""Registration on the degraded variants of the diffuse room
(fixtures/room_degraded: noise, JPEG, blur, under- and over-exposure, made
from its Cycles render by fixtures/tools/degrade.cpp), on the occluded-tag
and grazing-tag renders. What must hold everywhere: a registration flagged
reliable is within twice the goals (1 cm, 0.1 degree), and anything else
is an unreliable flag or a clear error, never a silently wrong pose. Where
each degradation breaks, as measured, is in docs/registration.md; the cases
below pin both sides of those points.

usage: test_stability.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import json
import math
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import expect, main, run  # noqa: E402
from test_register import pose_errors  # noqa: E402

# Registration's goals (issue 4) and the reliability flag's promise: twice them.
GOAL_M, GOAL_DEG = 0.01, 0.1


def register(lumiere, fixture):
    with tempfile.TemporaryDirectory() as tmp:
        p = run(lumiere, "register", os.path.join(fixture, "bundle"), "--out", os.path.join(tmp, "out"), "--json")
    truth = json.load(open(os.path.join(fixture, "truth.json")))
    if p.returncode != 0:
        return p.returncode, p.stderr, None
    r = json.loads(p.stdout)
    d, angle = pose_errors(r["cam_from_world"], truth["cam_from_world"])
    used = sum(t["used"] for t in r["tags"])
    print(f"{os.path.basename(fixture)}: {used} tag(s), rms {r['rms_px']:.3f} px, error {d * 1000:.1f} mm "
          f"{angle:.3f} deg, expected {r['position_sigma_m'] * 1000:.1f} mm {r['rotation_sigma_deg']:.3f} deg, "
          f"reliable {r['reliable']}")
    return 0, r, (d, angle)


def check(lumiere, fixture, want_reliable):
    """Registers FIXTURE; a reliable pose is within twice the goals; returns
    whether it was reliable (None: a clear error)."""
    code, r, errors = register(lumiere, fixture)
    if code != 0:
        expect(code == 1 and "error:" in r, (fixture, code, r))
        print(f"{os.path.basename(fixture)}: exit {code}: {r.strip()}")
        reliable = None
    else:
        reliable = r["reliable"]
        d, angle = errors
        if reliable:
            expect(d <= 2 * GOAL_M and angle <= 2 * GOAL_DEG, (fixture, "reliable but wrong", d, angle))
        else:
            expect(any("unreliable" in n for n in r["notes"]), r["notes"])
    expect(reliable == want_reliable, (fixture, "reliable", reliable, "expected", want_reliable))


def degraded(source, name):
    return os.path.join(source, "fixtures/room_degraded", name)


def case_noise(lumiere, source):
    for name in ("noise_2", "noise_5", "noise_10", "noise_20"):
        check(lumiere, degraded(source, name), True)


def case_jpeg(lumiere, source):
    for name in ("jpeg_90", "jpeg_50", "jpeg_20"):
        check(lumiere, degraded(source, name), True)
    check(lumiere, degraded(source, "jpeg_5"), False)


def case_blur(lumiere, source):
    """Corners from the linear-light pass (docs/registration.md): blur 0.7 px is registered
    within the goals (measured 2.3 mm, 0.038 degree); at 1.5 px two tags are left and the pose
    is flagged unreliable; at 3 and 6 px one tag or none: exit 1."""
    check(lumiere, degraded(source, "blur_0.7"), True)
    check(lumiere, degraded(source, "blur_1.5"), False)
    for name in ("blur_3", "blur_6"):
        check(lumiere, degraded(source, name), None)


def case_exposure(lumiere, source):
    for name in ("under_3", "under_5", "over_1"):
        check(lumiere, degraded(source, name), True)
    check(lumiere, degraded(source, "over_2"), False)


def case_occluded_tag(lumiere, source):
    """Tag 1 half behind a post: not detected, listed as such; the other
    three fix the pose within the goals. Two tags on one wall predict the
    third poorly, which must not get it rejected as moved."""
    fixture = os.path.join(source, "fixtures/room_occluded")
    code, r, (d, angle) = register(lumiere, fixture)
    expect(code == 0, r)
    by_id = {t["id"]: t for t in r["tags"]}
    expect(not by_id[1]["used"] and "not detected" in by_id[1]["why"], by_id[1])
    expect(all(by_id[i]["used"] for i in (0, 2, 3)), r["tags"])
    expect(r["reliable"] and d <= GOAL_M and angle <= 2 * GOAL_DEG, (d, angle))


def case_grazing_tags(lumiere, source):
    """Four tags on one wall seen at 53-78 degrees from their normals: the
    most oblique is lost (listed as not detected), the other three fix the
    pose; the result must be reliable and within the goals, or flagged."""
    fixture = os.path.join(source, "fixtures/room_grazing")
    code, r, (d, angle) = register(lumiere, fixture)
    expect(code == 0, r)
    missing = [t["id"] for t in r["tags"] if not t["used"]]
    expect(all("not detected" in t["why"] for t in r["tags"] if not t["used"]), r["tags"])
    expect(r["reliable"] and d <= GOAL_M and angle <= GOAL_DEG, (missing, d, angle))


def case_recovery_follows_the_registration(lumiere, source):
    """A photo whose pose the tags fix poorly (blur 1.5 px: two tags left, 40 mm expected
    error) gives materials all flagged unreliable, saying why; one they cannot fix
    (blur 3 px: one tag) stops recovery with exit 1 and writes nothing."""
    with tempfile.TemporaryDirectory() as tmp:
        p = run(lumiere, "recover", os.path.join(degraded(source, "blur_1.5"), "bundle"), "--out",
                os.path.join(tmp, "a"), "--json")
        expect(p.returncode == 0, p.stderr)
        measured = [o for o in json.loads(p.stdout)["objects"].values() if o["model"] == "diffuse"]
        expect(len(measured) >= 5 and all(not o["reliable"] and "registration is unreliable" in o["why"]
                                          for o in measured), measured)
        p = run(lumiere, "recover", os.path.join(degraded(source, "blur_3"), "bundle"), "--out",
                os.path.join(tmp, "b"))
        expect(p.returncode == 1 and "cannot fix the pose" in p.stderr, p.stderr)
        expect(sorted(os.listdir(tmp)) == ["a"], os.listdir(tmp))


def case_blurred_paper_is_left_out(lumiere, source):
    """Blur 0.7 px: the pose is good, but the tags' paper cells mix black and white. The blur
    measured at the tags' edges (calib/edge_blur.h; 0.62 px here, 0.03-0.06 on the clean
    renders) widens the paper's margin by 3 sigma, so no blurred pixel is taken for the paper.
    Measured: rd RMS 0.0165 over 6 objects, reliable (0.027 when the paper was used as is)."""
    fixture = degraded(source, "blur_0.7")
    truth = json.load(open(os.path.join(fixture, "truth.json")))["materials"]
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        p = run(lumiere, "recover", os.path.join(fixture, "bundle"), "--out", out, "--json")
        expect(p.returncode == 0, p.stderr)
        registration = json.load(open(os.path.join(out, "registration.json")))
        blur = registration["edge_blur"]["sigma_px"]
        print(f"edge blur {blur:.3f} px")
        expect(0.5 <= blur <= 0.9, blur)
        squares = []
        for name, o in json.loads(p.stdout)["objects"].items():
            if o["model"] == "diffuse":
                expect(o["reliable"], (name, o))
                squares += [(o["rd"][c] - truth[name]["rd"][c]) ** 2 for c in range(3)]
        rms = math.sqrt(sum(squares) / len(squares))
        print(f"RMS rd error over {len(squares) // 3} objects: {rms:.4f}")
        expect(len(squares) >= 15 and rms <= 0.02, rms)


if __name__ == "__main__":
    sys.exit(main(globals()))
