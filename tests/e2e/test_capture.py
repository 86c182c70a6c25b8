#!/usr/bin/env python3
"""End-to-end tests of `lumiere capture` from a replayed bundle (the V4L2
source is tested through its driver model in capture/v4l2_source_test.cpp),
the on-device flow (`--then recover`), and what the libcamera source does on
a machine without a camera.

usage: test_capture.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time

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


def case_then_recover_writes_materials_into_the_bundle(lumiere, source):
    fixture = os.path.join(source, "fixtures/room_diffuse")
    truth = json.load(open(os.path.join(fixture, "truth.json")))["materials"]
    with tempfile.TemporaryDirectory() as tmp:
        bundle = os.path.join(tmp, "captured")
        p = run(lumiere, "capture", "--source", "replay:" + os.path.join(fixture, "bundle"), "--scene",
                os.path.join(fixture, "bundle"), "--out", bundle, "--then", "recover")
        expect(p.returncode == 0 and "captured 2 frame(s)" in p.stdout and "recovered in" in p.stdout,
               p.stdout + p.stderr)
        m = json.load(open(os.path.join(bundle, "out", "materials.json")))
        squares = [(o["rd"][c] - truth[name]["rd"][c]) ** 2
                   for name, o in m["objects"].items() if o["model"] == "diffuse" for c in range(3)]
        rms = math.sqrt(sum(squares) / len(squares))
        print(f"--then recover: rd RMS {rms:.4f} over {len(squares) // 3} objects")
        # The same goal as `recover` on the fixture itself (the rd goal): the
        # capture must hand recovery an equivalent bundle.
        expect(len(squares) >= 15 and rms <= 0.02, rms)
        p = run(lumiere, "info", bundle)
        expect(p.returncode == 0, p.stderr)


def case_killed_capture_leaves_no_partial_output(lumiere, source):
    """Failing clearly: `capture --then recover` killed (SIGKILL) early (while it
    captures) and late (while it recovers): no half-written bundle or
    materials folder under its own name (a killed process cannot clean up:
    only hidden `.NAME.partial-PID` staging folders may remain); whatever
    bundle exists is whole; a rerun succeeds."""
    fixture = os.path.join(source, "fixtures/room_diffuse")
    with tempfile.TemporaryDirectory() as tmp:
        bundle = os.path.join(tmp, "captured")
        command = [lumiere, "capture", "--source", "replay:" + os.path.join(fixture, "bundle"), "--scene",
                   os.path.join(fixture, "bundle"), "--out", bundle, "--then", "recover", "--quiet"]
        for delay in (0.05, 1.0):
            p = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            time.sleep(delay)
            p.send_signal(signal.SIGKILL)
            p.wait(timeout=120)
            expect(p.returncode == -signal.SIGKILL, f"finished before the signal at {delay} s")
            visible = [n for n in os.listdir(tmp) if not n.startswith(".")]
            expect(all(n == "captured" for n in visible), visible)
            expect(all(n.startswith(".captured.partial-") for n in os.listdir(tmp) if n.startswith(".")),
                   os.listdir(tmp))
            if os.path.exists(bundle):
                info = run(lumiere, "info", bundle)
                expect(info.returncode == 0, f"a partial bundle after SIGKILL at {delay} s: {info.stderr}")
                inside = os.listdir(bundle)
                expect("out" not in inside and all(n.startswith(".out.partial-") or n == ".lumiere-output"
                                                   for n in inside if n.startswith(".")), inside)
            print(f"SIGKILL at {delay} s: {sorted(os.listdir(tmp))}, "
                  f"bundle {'whole' if os.path.exists(bundle) else 'absent'}")
        p = run(lumiere, *command[1:])
        expect(p.returncode == 0 and os.path.exists(os.path.join(bundle, "out", "materials.json")),
               p.stdout + p.stderr)


def case_then_recover_needs_a_scene(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "b")
        p = run(lumiere, "capture", "--source", "replay:" + os.path.join(source, "fixtures/room_diffuse/bundle"),
                "--out", out, "--then", "recover")
        expect(p.returncode == 2 and "--scene DIR" in p.stderr, p.stderr)
        p = run(lumiere, "capture", "--source", "replay:" + os.path.join(source, "fixtures/room_diffuse/bundle"),
                "--out", out, "--then", "render")
        expect(p.returncode == 2 and "--then" in p.stderr, p.stderr)
        expect(os.listdir(tmp) == [], os.listdir(tmp))


def case_libcamera_without_a_camera(lumiere, source):
    version = run(lumiere, "--version").stdout
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "b")
        p = run(lumiere, "capture", "--source", "libcamera:99", "--out", out)
        if "libcamera absent" in version:
            expect(p.returncode == 2 and "built without libcamera" in p.stderr, p.stderr)
        else:
            expect(p.returncode == 1 and "libcamera:99: no such camera" in p.stderr and "sees" in p.stderr, p.stderr)
            expect("WARN" not in p.stderr and "INFO" not in p.stderr, "libcamera's own log leaked: " + p.stderr)
        expect(os.listdir(tmp) == [], os.listdir(tmp))
        p = run(lumiere, "devices")
        expect(p.returncode == 0, p.stderr)
        if "libcamera absent" not in version:
            expect("libcamera" in p.stdout, p.stdout)


if __name__ == "__main__":
    sys.exit(main(globals()))
