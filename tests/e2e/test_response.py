#!/usr/bin/env python3
"""End-to-end tests of `lumiere response` on the bracket fixture
(fixtures/room_bracket), against its true camera curve (truth.json, which
lumiere never reads), and its input errors. The merged radiance against the
Cycles EXR is checked in C++ (tests/response_fixture_test.cpp): plain python
reads no EXR.

usage: test_response.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import json
import math
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import copy_bundle, edit_json, expect, main, run  # noqa: E402


def fixture(source):
    return os.path.join(source, "fixtures/room_bracket")


def case_recovers_the_true_curve(lumiere, source):
    """The recovered table (normalised to 1 at code 255) within 3% of the true
    curve at every code in 16..240 from the 8th above the darkest measured one,
    RMS within 1.5% (docs/radiometry.md says why); below the darkest measured
    code the table is an extrapolation."""
    truth = json.load(open(os.path.join(fixture(source), "truth.json")))["response"]["linear_of_code"]
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        p = run(lumiere, "response", os.path.join(fixture(source), "bundle"), "--out", out, "--json")
        expect(p.returncode == 0, p.stderr)
        summary = json.loads(p.stdout)
        expect(sorted(os.listdir(out)) == [".lumiere-output", "radiance.exr", "response.json", "saturated.png",
                                           "summary.json"], os.listdir(out))
        response = json.load(open(os.path.join(out, "response.json")))
        expect(response["bits"] == 8 and len(response["channels"]) == 3, response.keys())
        expect(response["saturation_code"] == summary["saturation_code"] == 252, response["saturation_code"])
        for c, table in enumerate(response["channels"]):
            expect(len(table) == 256 and all(b >= a for a, b in zip(table, table[1:])), f"channel {c} not monotonic")
            lo, hi = summary["fit"][c]["measured_codes"]
            codes = range(max(16, lo + 8), min(240, hi) + 1)
            expect(len(codes) > 150, (lo, hi))
            errors = [abs(table[z] / truth[z] - 1) for z in codes]
            rms = math.sqrt(sum(e * e for e in errors) / len(errors))
            worst = codes[errors.index(max(errors))]
            print(f"channel {'RGB'[c]}: codes {codes[0]}..{codes[-1]}: max relative error {max(errors):.4f} "
                  f"(code {worst}), RMS {rms:.4f}, "
                  f"fit {summary['fit'][c]['rms_stops']:.4f} stops")
            expect(max(errors) <= 0.03 and rms <= 0.015, (c, max(errors), rms))
        # The light is out of view: at 2^-2 nothing clips, so no pixel is saturated in every frame.
        print(f"saturated in all frames: {summary['saturated_in_all_frames']} of {summary['pixels']}, "
              f"black in all: {summary['black_in_all_frames']}")
        expect(summary["saturated_in_all_frames"] == 0 and summary["black_in_all_frames"] == 0, summary)
        expect(summary["radiance_unit"].startswith("Ke"), summary["radiance_unit"])


def case_response_file_is_readable_by_lumiere(lumiere, source):
    """A bundle whose frames.json points at the recovered response.json loads (lumiere info)."""
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture(source), tmp)
        out = os.path.join(tmp, "out")
        p = run(lumiere, "response", bundle, "--out", out, "--quiet")
        expect(p.returncode == 0, p.stderr)
        shutil.copy(os.path.join(out, "response.json"), os.path.join(bundle, "response.json"))

        def point(doc):
            for f in doc["frames"]:
                f["response"] = "response.json"
        edit_json(os.path.join(bundle, "frames.json"), point)
        p = run(lumiere, "info", bundle, "--json")
        expect(p.returncode == 0, p.stderr)
        expect("response.json" in p.stdout, p.stdout[:400])


def expect_input_error(lumiere, bundle, tmp, needle, *extra):
    out = os.path.join(tmp, "out")
    p = run(lumiere, "response", bundle, "--out", out, *extra)
    print(p.stderr.strip())
    expect(p.returncode == 2, f"exit {p.returncode}: {p.stderr}")
    expect(needle in p.stderr and "frames.json" in p.stderr, p.stderr)
    expect(not os.path.exists(out) and not any(n.startswith(".out") for n in os.listdir(tmp)), os.listdir(tmp))


def case_one_frame_is_not_a_bracket(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture(source), tmp)
        edit_json(os.path.join(bundle, "frames.json"), lambda d: d.update(frames=d["frames"][:1]))
        expect_input_error(lumiere, bundle, tmp, "field 'frames'")


def case_frame_without_exposure_time(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture(source), tmp)
        edit_json(os.path.join(bundle, "frames.json"), lambda d: d["frames"][1].pop("exposure_time_s"))
        expect_input_error(lumiere, bundle, tmp, "frames[1].exposure_time_s")


def case_same_exposure_everywhere(lumiere, source):
    def same(d):
        for f in d["frames"]:
            f["exposure_time_s"] = 0.02
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture(source), tmp)
        edit_json(os.path.join(bundle, "frames.json"), same)
        expect_input_error(lumiere, bundle, tmp, "exposure_time_s")


def case_one_shot_of_several_encodings(lumiere, source):
    """Frames with one shot id are one exposure (spec): never a bracket."""
    def one_shot(d):
        for f in d["frames"]:
            f["shot"] = 0
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture(source), tmp)
        edit_json(os.path.join(bundle, "frames.json"), one_shot)
        expect_input_error(lumiere, bundle, tmp, "at least 2 shots")


def case_unknown_shot(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture(source), tmp)
        expect_input_error(lumiere, bundle, tmp, "shot 9", "--shots", "0,9")


def case_subset_of_shots(lumiere, source):
    """Three of the five shots (one stop apart) still give the curve, less well; two shots are accepted."""
    truth = json.load(open(os.path.join(fixture(source), "truth.json")))["response"]["linear_of_code"]
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        p = run(lumiere, "response", os.path.join(fixture(source), "bundle"), "--out", out, "--shots", "1,2,3", "--json")
        expect(p.returncode == 0, p.stderr)
        expect([f["shot"] for f in json.loads(p.stdout)["frames"]] == [1, 2, 3], p.stdout)
        response = json.load(open(os.path.join(out, "response.json")))
        table = response["channels"][1]
        lo, hi = response["lumiere"]["fit"][1]["measured_codes"]
        worst = max(abs(table[z] / truth[z] - 1) for z in range(max(32, lo + 8), min(224, hi) + 1))
        print(f"3 shots: max relative error over codes {max(32, lo + 8)}..{min(224, hi)}: {worst:.4f}")
        expect(worst <= 0.05, worst)
        p = run(lumiere, "response", os.path.join(fixture(source), "bundle"), "--out", out, "--shots", "1,3", "--quiet")
        expect(p.returncode == 0, p.stderr)


def rd_rms(materials, truth):
    squares = [(o["rd"][c] - truth[n]["rd"][c]) ** 2
               for n, o in materials.items() if o["model"] == "diffuse" for c in range(3)]
    return math.sqrt(sum(squares) / len(squares)), len(squares) // 3


def case_recover_merges_the_bracket(lumiere, source):
    """The on-device radiometry flow: `response` recovers the curve from the
    bracket, frames.json points at it, and `recover` merges the five shots
    through it (rd within the 0.02 goal); --single-frame reads one frame."""
    truth = json.load(open(os.path.join(fixture(source), "truth.json")))["materials"]
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture(source), tmp)
        p = run(lumiere, "response", bundle, "--out", os.path.join(tmp, "response"))
        expect(p.returncode == 0, p.stderr)
        shutil.copy(os.path.join(tmp, "response", "response.json"), os.path.join(bundle, "response.json"))
        edit_json(os.path.join(bundle, "frames.json"),
                  lambda d: [f.update(response="response.json") for f in d["frames"]])
        p = run(lumiere, "recover", bundle, "--out", os.path.join(tmp, "merged"), "--json")
        expect(p.returncode == 0, p.stderr)
        m = json.loads(p.stdout)
        bracket = m["lumiere"]["radiometry"]["bracket"]
        merged, count = rd_rms(m["objects"], truth)
        print(f"merged bracket of {bracket['shots']} shots: rd RMS {merged:.4f} over {count} objects")
        expect(bracket["shots"] == 5 and bracket["response"] == "response.json", bracket)
        expect(count >= 5 and merged <= 0.02, merged)
        p = run(lumiere, "recover", bundle, "--out", os.path.join(tmp, "single"), "--json", "--single-frame")
        expect(p.returncode == 0 and json.loads(p.stdout)["lumiere"]["radiometry"]["bracket"] is None, p.stderr)


def case_flat_field_and_black_level(lumiere, source):
    """The vignetted room (corners at 0.6, black level 0.01, made by
    fixtures/tools/degrade.cpp): `flatfield` recovers both from its uniform
    and dark frames, and with them in frames.json `recover` meets the 0.02
    goal that it misses without them."""
    fixture = os.path.join(source, "fixtures/room_degraded/vignette")
    truth = json.load(open(os.path.join(fixture, "truth.json")))
    with tempfile.TemporaryDirectory() as tmp:
        bundle = copy_bundle(fixture, tmp)
        p = run(lumiere, "recover", bundle, "--out", os.path.join(tmp, "raw"), "--json")
        expect(p.returncode == 0, p.stderr)
        raw, count = rd_rms(json.loads(p.stdout)["objects"], truth["materials"])
        p = run(lumiere, "flatfield", os.path.join(bundle, "calib/flat0.png"), os.path.join(bundle, "calib/flat1.png"),
                "--dark", os.path.join(bundle, "calib/dark0.png"), "--out", os.path.join(bundle, "flat.exr"), "--json")
        expect(p.returncode == 0, p.stderr)
        fit = json.loads(p.stdout)
        print("flat field fit:", fit)
        vignetting = truth["degradation"]["vignetting"]
        # 1 code of noise on 8-bit codes near 0.1 linear is about 0.0003 linear.
        expect(abs(fit["black_level"] - vignetting["black_level_linear"]) <= 0.001, fit)
        expect(all(abs(c - vignetting["corner"]) <= 0.01 for c in fit["corner_falloff"]), fit)
        edit_json(os.path.join(bundle, "frames.json"),
                  lambda d: d["frames"][0].update(flat_field="flat.exr", black_level=fit["black_level"]))
        p = run(lumiere, "recover", bundle, "--out", os.path.join(tmp, "corrected"), "--json")
        expect(p.returncode == 0, p.stderr)
        corrected, _ = rd_rms(json.loads(p.stdout)["objects"], truth["materials"])
        print(f"rd RMS over {count} objects: {raw:.4f} uncorrected, {corrected:.4f} corrected")
        expect(raw > 0.02 and corrected <= 0.02, (raw, corrected))
        edit_json(os.path.join(bundle, "frames.json"), lambda d: d["frames"][0].update(flat_field="none.exr"))
        p = run(lumiere, "recover", bundle, "--out", os.path.join(tmp, "bad"))
        expect(p.returncode == 2 and "flat_field" in p.stderr and "none.exr" in p.stderr, p.stderr)


if __name__ == "__main__":
    sys.exit(main(globals()))
