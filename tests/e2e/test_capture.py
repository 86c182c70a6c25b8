#!/usr/bin/env python3
"""End-to-end tests of `lumiere capture` from a replayed bundle (the V4L2
source is tested through its driver model in capture/v4l2_source_test.cpp).

usage: test_capture.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import json
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import expect, main, run  # noqa: E402


def case_replay_writes_a_bundle_that_info_and_recover_accept(lumiere, source):
    fixture = os.path.join(source, "fixtures/room_diffuse/bundle")
    with tempfile.TemporaryDirectory() as tmp:
        bundle = os.path.join(tmp, "captured")
        p = run(lumiere, "capture", "--source", "replay:" + fixture, "--scene", fixture, "--out", bundle)
        expect(p.returncode == 0 and "captured 2 frame(s)" in p.stdout, p.stdout + p.stderr)
        frames = json.load(open(os.path.join(bundle, "frames.json")))["frames"]
        original = json.load(open(os.path.join(fixture, "frames.json")))["frames"]
        expect([f["response"] for f in frames] == [f["response"] for f in original], frames)
        expect(all(f["exposure_scale"] == 2.0 and f["device"].startswith("replay:") for f in frames), frames)
        # The files are copied as they were, byte for byte.
        for new, old in zip(frames, original):
            expect(open(os.path.join(bundle, new["file"]), "rb").read() == open(os.path.join(fixture, old["file"]), "rb").read(), new)
        p = run(lumiere, "info", bundle)
        expect(p.returncode == 0, p.stderr)
        p = run(lumiere, "recover", bundle, "--out", os.path.join(tmp, "out"), "--quiet")
        expect(p.returncode == 0 and os.path.exists(os.path.join(tmp, "out", "materials.json")), p.stderr)


def case_errors_write_nothing(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "b")
        p = run(lumiere, "capture", "--source", "v4l2:/dev/video-none", "--out", out)
        expect(p.returncode == 1 and "/dev/video-none" in p.stderr and "no such device" in p.stderr, p.stderr)
        p = run(lumiere, "capture", "--source", "webcam", "--out", out)
        expect(p.returncode == 2 and "expected v4l2:" in p.stderr, p.stderr)
        p = run(lumiere, "capture", "--source", "replay:" + os.path.join(source, "fixtures/room_diffuse/bundle"),
                "--bracket", "-1,x", "--exposure-us", "1000", "--out", out)
        expect(p.returncode == 2 and "'x'" in p.stderr, p.stderr)
        expect(os.listdir(tmp) == [], os.listdir(tmp))


if __name__ == "__main__":
    sys.exit(main(globals()))
