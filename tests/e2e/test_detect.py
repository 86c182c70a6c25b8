#!/usr/bin/env python3
"""End-to-end tests of `lumiere detect` through the command line, on the
AprilTag project's reference photographs (fixtures/peer/apriltag).

usage: test_detect.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import expect, main  # noqa: E402


def run(lumiere, *args):
    p = subprocess.run([lumiere, *args], capture_output=True, text=True, timeout=120)
    return p.returncode, p.stdout, p.stderr


def expected_count(source, name, folder):
    with open(os.path.join(source, "fixtures/peer/apriltag", folder, name + ".txt")) as f:
        return sum(1 for line in f if line.strip())


def case_json_matches_the_peer_counts(lumiere, source):
    names = ["33369213973_9d9bb4cc96_c", "34085369442_304b6bafd9_c", "34139872896_defdb2f8d9_c"]
    images = [os.path.join(source, "fixtures/peer/apriltag", n + ".jpg") for n in names]
    code, out, err = run(lumiere, "detect", "--json", *images)
    expect(code == 0, err)
    result = json.loads(out)
    expect(result["family"] == "tag36h11", result["family"])
    for name, image, summary in zip(names, images, result["images"]):
        found = [d for d in result["detections"] if d["image"] == image]
        expect(summary["tags"] == len(found) == expected_count(source, name, "expected-default"), (name, summary))
    d = result["detections"][0]
    expect(set(d) >= {"id", "corners", "hamming", "margin"} and len(d["corners"]) == 4, d)
    # Full resolution without edge refinement: the other expected set.
    code, out, err = run(lumiere, "detect", "--json", "--decimate", "1", "--no-refine-edges", images[1])
    expect(code == 0, err)
    expect(len(json.loads(out)["detections"]) == expected_count(source, names[1], "expected-nodecimate"), out[:200])


def case_text_output(lumiere, source):
    image = os.path.join(source, "fixtures/peer/apriltag/34139872896_defdb2f8d9_c.jpg")
    code, out, err = run(lumiere, "detect", image)
    expect(code == 0 and "7 tag(s) of tag36h11" in out and "margin" in out, out)


def case_bad_input(lumiere, source):
    code, out, err = run(lumiere, "detect", "missing.png")
    expect(code == 2 and "missing.png" in err and "not found" in err, err)
    readme = os.path.join(source, "fixtures/peer/apriltag/README.md")
    code, out, err = run(lumiere, "detect", readme)
    expect(code == 2 and "README.md" in err, err)
    code, out, err = run(lumiere, "detect", "--family", "tag99h1", readme)
    expect(code == 2, err)
    code, out, err = run(lumiere, "detect", "--decimate", "0", readme)
    expect(code == 2, err)


if __name__ == "__main__":
    sys.exit(main(globals()))
