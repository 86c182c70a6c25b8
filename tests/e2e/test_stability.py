#!/usr/bin/env python3
"""Registration on the degraded variants of the diffuse room
(fixtures/room_degraded: noise, JPEG, blur, under- and over-exposure, made
from its Cycles render by fixtures/tools/degrade.cpp), on the occluded-tag
and grazing-tag renders. What must hold everywhere: a registration flagged
reliable is within twice the goals (1 cm, 0.1 degree), and anything else
is an unreliable flag or a clear error, never a silently wrong pose. Where
each degradation breaks, as measured, is in docs/registration.md; the cases
below pin both sides of those points.

Recovery on spoiled photos (the recovery_* cases): below the break points
measured by bench/stability_maps.py (docs/stability.md) every observed
diffuse object is reliable and the rd RMS meets the rd goal (0.02);
beyond them they are flagged unreliable with the reason.

usage: test_stability.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import edit_json, expect, main, run  # noqa: E402
from test_register import pose_errors  # noqa: E402

# The registration goal and the reliability flag's promise: twice them.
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
    Measured: rd RMS 0.0165 over 6 objects (0.027 when the paper was used as is). With no paper
    seen, the unobserved objects' light is checked instead: the ceiling (0.0277, silently wrong
    before) is flagged, and with it three objects under the goal (0.015-0.019, predicted
    0.036-0.049: the check's prior is pessimistic here; docs/stability.md)."""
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
        m = json.loads(p.stdout)
        expect(not m["lumiere"]["paper_check"]["measured"], m["lumiere"]["paper_check"])
        squares = []
        for name, o in m["objects"].items():
            if o["model"] == "diffuse":
                e = [(o["rd"][c] - truth[name]["rd"][c]) ** 2 for c in range(3)]
                squares += e
                print(f"  {name}: rd error {math.sqrt(sum(e) / 3):.4f}, predicted {o.get('unobserved_rd_error')}, reliable {o['reliable']}")
                if math.sqrt(sum(e) / 3) > GOAL_RD:  # never silently wrong
                    expect(not o["reliable"] and "light of the unobserved objects" in o["why"], (name, o))
        rms = math.sqrt(sum(squares) / len(squares))
        print(f"RMS rd error over {len(squares) // 3} objects: {rms:.4f}")
        expect(len(squares) >= 15 and rms <= 0.02, rms)


# The rd goal for a diffuse rd (RMS over the observed diffuse objects).
GOAL_RD = 0.02


def recover_rd(lumiere, bundle, tmp, *extra):
    """recover --json on BUNDLE; (rd RMS over the observed diffuse objects against
    room_diffuse's truth, those objects' materials.json entries, the paper check)."""
    p = run(lumiere, "recover", bundle, "--out", os.path.join(tmp, "out"), "--json", "--quiet", *extra)
    expect(p.returncode == 0, p.stderr)
    m = json.loads(p.stdout)
    truth = json.load(open(os.path.join(os.path.dirname(__file__), "../../fixtures/room_diffuse/truth.json")))
    squares, measured = [], []
    for name, o in m["objects"].items():
        if truth["materials"][name]["type"] == "diffuse" and o["model"] == "diffuse":
            squares += [(o["rd"][c] - truth["materials"][name]["rd"][c]) ** 2 for c in range(3)]
            measured.append(o)
    expect(len(measured) >= 5, m["objects"])
    rms = math.sqrt(sum(squares) / len(squares))
    check = m["lumiere"]["paper_check"]
    print(f"{' '.join(extra) or os.path.basename(os.path.dirname(bundle))}: rd RMS {rms:.4f}, reliable "
          f"{sum(o['reliable'] for o in measured)} of {len(measured)}, paper ratio {check['ratio']}, "
          f"paper rd error {check['rd_error']}")
    return rms, measured, check


def expect_reliable_within_goal(rms, measured):
    expect(all(o["reliable"] for o in measured), [o.get("why") for o in measured])
    expect(rms <= GOAL_RD, rms)


def expect_flagged_by_the_paper(measured, check):
    expect(check["measured"] and not check["passed"], check)
    expect(all(not o["reliable"] and "tags' paper of known albedo comes out wrong" in o["why"] for o in measured),
           [o.get("why") for o in measured])


def png_bundle(source, tmp, name, **frame):
    """A copy of room_diffuse's bundle with only its 8-bit sRGB PNG frame, `frame` changed in it."""
    bundle = os.path.join(tmp, name)
    shutil.copytree(os.path.join(source, "fixtures/room_diffuse/bundle"), bundle)
    edit_json(os.path.join(bundle, "frames.json"), lambda d: d.update(
        frames=[dict(f, **frame) for f in d["frames"] if f["file"].endswith(".png")]))
    return bundle


def recover_objects(lumiere, bundle, tmp, *extra):
    """recover --json on BUNDLE: materials.json, and per observed diffuse object of
    room_diffuse's truth (name, materials.json entry, its rd RMS error)."""
    p = run(lumiere, "recover", bundle, "--out", os.path.join(tmp, "out"), "--json", "--quiet", *extra)
    expect(p.returncode == 0, p.stderr)
    m = json.loads(p.stdout)
    truth = json.load(open(os.path.join(os.path.dirname(__file__), "../../fixtures/room_diffuse/truth.json")))
    objects = []
    for name, o in m["objects"].items():
        if truth["materials"][name]["type"] == "diffuse" and o["model"] == "diffuse":
            e = math.sqrt(sum((o["rd"][c] - truth["materials"][name]["rd"][c]) ** 2 for c in range(3)) / 3)
            objects.append((name, o, e))
            print(f"  {name}: rd error {e:.4f}, reliable {o['reliable']}"
                  f"{'' if o['reliable'] else ': ' + o['why'][:120]}")
    expect(len(objects) >= 5, m["objects"])
    return m, objects


def expect_never_silently_wrong(objects, reason):
    """Every object over the goal is flagged, and with `reason` among its reasons."""
    for name, o, e in objects:
        if e > GOAL_RD:
            expect(not o["reliable"] and reason in o["why"], (name, e, o.get("why")))


def noisy_png_bundle(source, tmp, codes):
    """room_diffuse's PNG bundle with Gaussian noise of `codes` on the sRGB codes (seed 7),
    made from its EXR as bench/stability_maps.py makes the levels beyond the fixtures'."""
    bundle = png_bundle(source, tmp, f"noise_{codes}")
    frames = os.path.join(bundle, "frames")
    p = subprocess.run(["oiiotool", os.path.join(frames, "frame0.exr"), "--colorconvert", "linear", "sRGB",
                        f"--noise:type=gaussian:mean=0:stddev={codes / 255:.5f}:seed=7", "-d", "uint8",
                        "-o", os.path.join(frames, "frame0.png")], capture_output=True, text=True)
    expect(p.returncode == 0, p.stderr)
    return bundle


def case_recovery_noise(lumiere, source):
    """20 codes of noise (the worst fixture): every object within the goal (rd RMS 0.0076
    measured), and reliable but where the noise check's prediction is over it (the ceiling,
    lit only indirectly: predicted 0.036, measured 0.0055; docs/stability.md). 30 codes
    (rd RMS 0.0132; 0.034 before a tag's white paper was left out where more than a tenth of it
    clips, as the noise makes it clip on two of the four tags: docs/stability.md): every object
    within the goal, the noise check flagging some. 40 codes (rd RMS 0.037): every object over the
    goal is flagged, the noise named."""
    with tempfile.TemporaryDirectory() as tmp:
        _, objects = recover_objects(lumiere, os.path.join(degraded(source, "noise_20"), "bundle"), tmp)
        expect(all(e <= GOAL_RD for _, _, e in objects), objects)
        expect(sum(o["reliable"] for _, o, _ in objects) >= len(objects) - 1, objects)
        expect(all(o["reliable"] or "the photo's noise" in o["why"] for _, o, _ in objects), objects)
        _, objects = recover_objects(lumiere, noisy_png_bundle(source, tmp, 30), tmp)
        print("30 codes: rd RMS %.4f" % math.sqrt(sum(e * e for _, _, e in objects) / len(objects)))
        expect(all(e <= GOAL_RD for _, _, e in objects), objects)
        expect_never_silently_wrong(objects, "the photo's noise")
        m, objects = recover_objects(lumiere, noisy_png_bundle(source, tmp, 40), tmp)
        print("40 codes: rd RMS %.4f" % math.sqrt(sum(e * e for _, _, e in objects) / len(objects)))
        expect(sum(e > GOAL_RD for _, _, e in objects) >= 3, objects)  # beyond the break, or it tests nothing
        expect_never_silently_wrong(objects, "the photo's noise")
        expect(35 <= m["lumiere"]["radiometric_check"]["noise_codes"] <= 45, m["lumiere"]["radiometric_check"])


def case_recovery_wrong_response(lumiere, source):
    """The sRGB PNG declared sRGB: reliable and within the goal. Declared gamma 2.0 (rd RMS
    0.023 measured, silently wrong before the chain check): every object over the goal is
    flagged by what the tags' paper shows beyond the noise. Gamma 1.6 (rd RMS 0.078) is
    flagged by the paper check itself."""
    with tempfile.TemporaryDirectory() as tmp:
        rms, measured, _ = recover_rd(lumiere, png_bundle(source, tmp, "srgb"), tmp)
        expect_reliable_within_goal(rms, measured)
        _, objects = recover_objects(lumiere, png_bundle(source, tmp, "g20", response="gamma:2.0"), tmp)
        expect(any(e > GOAL_RD for _, _, e in objects), objects)
        expect_never_silently_wrong(objects, "the tags' paper shows the photo's values off linear")
        rms, measured, check = recover_rd(lumiere, png_bundle(source, tmp, "g16", response="gamma:1.6"), tmp)
        expect(rms > GOAL_RD, rms)  # the case is beyond the break point, or it tests nothing
        expect_flagged_by_the_paper(measured, check)


CODING = "the JPEG's quantisation"


def case_recovery_jpeg(lumiere, source):
    """JPEG: the blocks an edge crosses are dropped (their pixels hold the coding's error).
    Quality 50: every object within the goal (rd RMS 0.0107 measured), and reliable but where
    the coding's bound, from the file's own tables, is over the goal (the ceiling: 0.014 off,
    bound 0.039). Quality 20 (0.028 before, silently wrong): every object over the goal is
    flagged by that bound. Every object's bound is at least its error."""
    with tempfile.TemporaryDirectory() as tmp:
        m, objects = recover_objects(lumiere, os.path.join(degraded(source, "jpeg_50"), "bundle"), tmp)
        expect(m["lumiere"]["radiometry"]["jpeg_block_pixels_dropped"] > 0, m["lumiere"]["radiometry"])
        expect(m["lumiere"]["radiometry"]["jpeg_dc_steps"] == [16, 17, 17], m["lumiere"]["radiometry"])
        expect(all(e <= GOAL_RD for _, _, e in objects), objects)
        expect(all(o["reliable"] or CODING in o["why"] for _, o, _ in objects), objects)
        expect(sum(o["reliable"] for _, o, _ in objects) >= 4, objects)
        for quality in ("jpeg_50", "jpeg_20"):
            _, objects = recover_objects(lumiere, os.path.join(degraded(source, quality), "bundle"), tmp)
            expect(all(o["radiometric_check"]["coding_rd_error"] >= e for _, o, e in objects), objects)
        expect(any(e > GOAL_RD for _, _, e in objects), objects)
        expect_never_silently_wrong(objects, CODING)


def turned(cam_from_world, pixels, fx):
    """cam_from_world turned about the camera's own y axis so that the model
    lands `pixels` off sideways on the photo (its centre kept)."""
    a = math.atan(pixels / fx)
    ry = [[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]]
    R, t = cam_from_world["R"], cam_from_world["t"]
    return {"R": [[sum(ry[i][k] * R[k][j] for k in range(3)) for j in range(3)] for i in range(3)],
            "t": [sum(ry[i][k] * t[k] for k in range(3)) for i in range(3)]}


def case_recovery_misregistration(lumiere, source):
    """A pose that looks reliable but is off: 0.5 px stays within the goal; 2 px (rd RMS
    0.096 measured) is flagged by the tags' paper, whose black and white cells mix; 5 px,
    where the paper is no longer measured (0.095, silently wrong before), by the model's
    edges against the photo's (core/checks/edge_alignment.h), which it places 5 px off."""
    fixture = os.path.join(source, "fixtures/room_diffuse")
    truth = json.load(open(os.path.join(fixture, "truth.json")))
    camera = json.load(open(os.path.join(fixture, "bundle/camera.json")))
    tags = json.load(open(os.path.join(fixture, "bundle/tags.json")))["tags"]
    with tempfile.TemporaryDirectory() as tmp:
        bundle = png_bundle(source, tmp, "png")
        for pixels in (0.5, 2, 5):
            registration = os.path.join(tmp, f"registration_{pixels}.json")
            with open(registration, "w") as f:
                json.dump({"cam_from_world": turned(truth["cam_from_world"], pixels, camera["fx"]), "camera": camera,
                           "reliable": True, "rms_px": 0.1, "tags": [{"id": t["id"], "used": True} for t in tags]}, f)
            if pixels == 5:
                m, objects = recover_objects(lumiere, bundle, tmp, "--registration", registration)
                edges = m["lumiere"]["edge_alignment"]
                expect(edges["measured"] and not edges["passed"] and abs(abs(edges["dx_px"]) - 5) < 0.5, edges)
                expect(any(e > GOAL_RD for _, _, e in objects), objects)
                expect(all(not o["reliable"] and "the photo's edges lie" in o["why"] for _, o, _ in objects), objects)
                continue
            rms, measured, check = recover_rd(lumiere, bundle, tmp, "--registration", registration)
            if pixels == 2:
                expect(rms > GOAL_RD, rms)
                expect_flagged_by_the_paper(measured, check)
            else:
                expect_reliable_within_goal(rms, measured)


def case_recovery_without_paper(lumiere, source):
    """room_diffuse's PNG and camera scaled to 1/16 (40 x 30 pixels, box filter), the true pose
    given without tags, so that no paper is seen: the ceiling becomes unobserved and its guessed
    rd (the observed mean, against its true 0.8) takes the others over the goal (rd RMS 0.034,
    silently wrong before the check). The unobserved-light check flags every observed object over
    the goal (measured 0.028-0.043, predicted 0.039-0.060; docs/stability.md). With the
    paper in view (the full-size photo and its tags) and the exposure known, the paper fits the
    unobserved rd and the check is not run; with the exposure unknown, the paper sets the scale and
    the check runs with the scale's own change: the ceiling alone is flagged."""
    truth = json.load(open(os.path.join(source, "fixtures/room_diffuse/truth.json")))
    with tempfile.TemporaryDirectory() as tmp:
        bundle = png_bundle(source, tmp, "small")
        camera_path = os.path.join(bundle, "camera.json")
        camera = json.load(open(camera_path))
        s = 16
        small = dict(camera, width=camera["width"] // s, height=camera["height"] // s, fx=camera["fx"] / s,
                     fy=camera["fy"] / s, cx=(camera["cx"] + 0.5) / s - 0.5, cy=(camera["cy"] + 0.5) / s - 0.5)
        json.dump(small, open(camera_path, "w"))
        frames = os.path.join(bundle, "frames")
        p = subprocess.run(["oiiotool", os.path.join(frames, "frame0.exr"), "--resize",
                            f"{small['width']}x{small['height']}", "--colorconvert", "linear", "sRGB", "-d", "uint8",
                            "-o", os.path.join(frames, "frame0.png")], capture_output=True, text=True)
        expect(p.returncode == 0, p.stderr)
        registration = os.path.join(tmp, "registration.json")
        json.dump({"cam_from_world": truth["cam_from_world"], "camera": small, "frame": "frames/frame0.png",
                   "reliable": True, "notes": []}, open(registration, "w"))
        p = run(lumiere, "recover", bundle, "--out", os.path.join(tmp, "out"), "--json", "--quiet",
                "--registration", registration)
        expect(p.returncode == 0, p.stderr)
        m = json.loads(p.stdout)
        errors = {}
        for name, o in m["objects"].items():
            if o["model"] == "diffuse":
                errors[name] = math.sqrt(sum((o["rd"][c] - truth["materials"][name]["rd"][c]) ** 2 for c in range(3)) / 3)
                print(f"  {name}: rd error {errors[name]:.4f}, predicted {o.get('unobserved_rd_error')}, "
                      f"reliable {o['reliable']}")
        expect(m["objects"]["ceiling"]["model"] == "unobserved", m["objects"]["ceiling"])
        over = [n for n, e in errors.items() if e > GOAL_RD]
        expect(len(over) >= 3, errors)  # beyond the break, or it tests nothing
        flagged = [n for n in over if not m["objects"][n]["reliable"] and
                   "no tags' paper is seen to check the light of the unobserved objects" in m["objects"][n]["why"]]
        expect(flagged == over, (flagged, errors))  # never silently wrong
        # With the paper seen and the exposure known, the paper fits the unobserved rd: not run.
        _, objects = recover_objects(lumiere, png_bundle(source, tmp, "full"), os.path.join(tmp, "full_out"))
        expect(all("unobserved_rd_error" not in o for _, o, _ in objects), objects)
        # With the paper setting the scale (the exposure unknown), the guess is checked, the paper's own
        # change taken out: the ceiling, lit most by the unseen walls, is flagged (the guess could move
        # it over the goal; measured 0.010 off, 0.026 while the guess was the first pass's mean); the
        # objects lit by them as the paper is are not.
        _, objects = recover_objects(lumiere, png_bundle(source, tmp, "unknown", exposure_scale=None),
                                     os.path.join(tmp, "unknown_out"))
        expect(all("unobserved_rd_error" in o for _, o, _ in objects), objects)
        flagged = {n for n, o, _ in objects if not o["reliable"]}
        errors = {n: e for n, _, e in objects}
        ceiling = next(o for n, o, _ in objects if n == "ceiling")
        expect(flagged == {"ceiling"} and ceiling["unobserved_rd_error"] > GOAL_RD, (flagged, errors, ceiling))
        expect("the tags' paper sets the exposure scale but cannot also check" in ceiling["why"], ceiling)
        # Which unseen surface to photograph: one of the two walls behind the camera.
        expect(ceiling.get("unobserved_light_from") in ("wall_front", "wall_right") and
               f"most through {ceiling['unobserved_light_from']}: a photo that shows it" in ceiling["why"], ceiling)


if __name__ == "__main__":
    sys.exit(main(globals()))
