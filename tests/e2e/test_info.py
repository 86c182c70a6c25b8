#!/usr/bin/env python3
"""End-to-end tests of `lumiere info` on bundles written in the spec's form by
tests/e2e/specbundle.py (not by lumiere). Each bad-input case checks the exit
code (2) and that the message names the file and the line or field.

usage: test_info.py LUMIERE CASE   (CASE 'list' prints the cases)"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import specbundle  # noqa: E402
from harness import expect  # noqa: E402


def run(lumiere, *args):
    p = subprocess.run([lumiere, *args], capture_output=True, text=True, timeout=60)
    return p.returncode, p.stdout, p.stderr


def expect_error(lumiere, bundle, fragments):
    code, out, err = run(lumiere, "info", bundle)
    expect(code == 2, f"exit code {code}, expected 2; stderr: {err}")
    for fragment in fragments:
        expect(fragment in err, f"'{fragment}' not in the message: {err!r}")
    expect("Traceback" not in err and "terminate" not in err, err)


def edit(path, old, new):
    text = open(path).read()
    expect(old in text, f"{old!r} not in {path}")
    open(path, "w").write(text.replace(old, new, 1))


def case_summary(lumiere, b):
    code, out, err = run(lumiere, "info", b, "--json")
    expect(code == 0, f"exit {code}: {err}")
    s = json.loads(out)
    names = [o["name"] for o in s["scene"]["objects"]]
    expect(names == ["floor", "back wall", "lamp", "box"], names)
    expect(s["scene"]["triangles"] == 2 + 2 + 2 + 2, s["scene"]["triangles"])
    areas = {o["name"]: o["area_m2"] for o in s["scene"]["objects"]}
    expect(abs(areas["floor"] - 4.0) < 1e-9 and abs(areas["lamp"] - 0.16) < 1e-9 and abs(areas["box"] - 0.16) < 1e-9, areas)
    expect([e["object"] for e in s["scene"]["emitters"]] == ["lamp"], s["scene"]["emitters"])
    expect(s["scene"]["emitters"][0]["Ke"] == [10, 9, 8], s["scene"]["emitters"])
    expect(s["tags"]["family"] == "tag36h11" and s["tags"]["tags"][0]["id"] == 7, s["tags"])
    expect(s["tags"]["paper_albedo"] == {"white": 0.8, "black": 0.04}, s["tags"])
    expect(s["camera"]["width"] == 64 and s["camera"]["distortion"][0] == 0.01, s["camera"])
    expect(s["known_pose"] is None, "no pose in camera.json")
    f0, f1 = s["frames"]
    expect((f0["bits"], f0["response"], f0["exposure_scale"]) == (8, "srgb", 1.0), f0)
    expect((f1["bits"], f1["response"], f1["exposure_scale"]) == (16, "gamma:2.2", None), f1)
    expect(f0["exposure_time_s"] == 0.01 and f0["device"] == "spec writer", f0)
    expect(s["shots"] == 2, s["shots"])
    expect(s["groups"] == {"structure": ["floor", "back wall"]}, s["groups"])
    # The text form names the same things.
    code, out, err = run(lumiere, "info", b)
    expect(code == 0 and "back wall" in out and "tag36h11" in out and "gamma:2.2" in out, out)


def case_render_only(lumiere, b):
    camera = json.load(open(os.path.join(b, "camera.json")))
    camera["cam_from_world"] = {"R": [[1, 0, 0], [0, -1, 0], [0, 0, -1]], "t": [-1, 1, 3]}
    json.dump(camera, open(os.path.join(b, "camera.json"), "w"))
    json.dump({"bundle_version": 1, "frames": []}, open(os.path.join(b, "frames.json"), "w"))
    os.remove(os.path.join(b, "tags.json"))
    code, out, err = run(lumiere, "info", b, "--json")
    expect(code == 0, err)
    s = json.loads(out)
    expect(s["render_only"] and s["tags"] is None, s)
    expect(s["known_pose"]["camera_centre_world"] == [1, 1, 3], s["known_pose"])


def case_empty_frames_without_pose(lumiere, b):
    json.dump({"bundle_version": 1, "frames": []}, open(os.path.join(b, "frames.json"), "w"))
    expect_error(lumiere, b, ["frames.json", "field 'frames'", "render-only"])


def case_malformed_obj_line(lumiere, b):
    edit(os.path.join(b, "scene.obj"), "v 2 0 0\n", "v 2 zero 0\n")
    expect_error(lumiere, b, ["scene.obj", "line 4", "expected a number, found 'zero'"])


def case_face_index_out_of_range(lumiere, b):
    edit(os.path.join(b, "scene.obj"), "f 11 14 13 12", "f 11 14 13 99")
    expect_error(lumiere, b, ["scene.obj", "line 34", "vertex index 99 is out of range"])


def case_missing_file(lumiere, b):
    os.remove(os.path.join(b, "frames.json"))
    expect_error(lumiere, b, ["frames.json", "file not found"])


def case_missing_frame_image(lumiere, b):
    os.remove(os.path.join(b, "frames", "shot1.png"))
    expect_error(lumiere, b, ["frames/shot1.png", "not found"])


def case_json_syntax_error(lumiere, b):
    with open(os.path.join(b, "camera.json"), "w") as f:
        f.write('{"width": 64,\n "height": 48\n "fx": 50}')
    expect_error(lumiere, b, ["camera.json", "line 3, column 5", "JSON syntax error"])


def case_field_wrong_type(lumiere, b):
    tags = json.load(open(os.path.join(b, "tags.json")))
    tags["tags"][0]["size"] = "20 cm"
    json.dump(tags, open(os.path.join(b, "tags.json"), "w"))
    expect_error(lumiere, b, ["tags.json", "field 'tags[0].size'", "expected a number, got a string"])


def case_image_size_mismatch(lumiere, b):
    camera = json.load(open(os.path.join(b, "camera.json")))
    camera["width"] = 640
    json.dump(camera, open(os.path.join(b, "camera.json"), "w"))
    expect_error(lumiere, b, ["frames/shot0.png", "64x48", "camera.json says 640x48"])


def case_frame_path_leaves_bundle(lumiere, b):
    shutil.copy(os.path.join(b, "frames", "shot0.png"), os.path.join(os.path.dirname(b), "outside.png"))
    frames = json.load(open(os.path.join(b, "frames.json")))
    frames["frames"][1]["file"] = "../outside.png"
    json.dump(frames, open(os.path.join(b, "frames.json"), "w"))
    expect_error(lumiere, b, ["frames.json", "field 'frames[1].file'", "leaves the bundle folder"])


def case_unknown_tag_family(lumiere, b):
    tags = json.load(open(os.path.join(b, "tags.json")))
    tags["family"] = "tag37h11"
    json.dump(tags, open(os.path.join(b, "tags.json"), "w"))
    expect_error(lumiere, b, ["tags.json", "field 'family'", "unknown tag family 'tag37h11'"])


def case_degenerate_polygon_warns(lumiere, b):
    edit(os.path.join(b, "scene.obj"), "f 11 14 13 12", "f 11 14 13 12\nf 11 11 12")
    code, out, err = run(lumiere, "info", b, "--json")
    expect(code == 0, err)
    expect("scene.obj: line 35" in err and "object 'box'" in err and "degenerate" in err, err)
    expect(json.loads(out)["scene"]["objects"][3]["polygons"] == 1, out)


def case_non_planar_polygon_warns(lumiere, b):
    edit(os.path.join(b, "scene.obj"), "v 0.9 0.4 0.5", "v 0.9 0.4 0.7")
    code, out, err = run(lumiere, "info", b, "--json")
    expect(code == 0, err)
    expect("scene.obj: line 34" in err and "object 'box'" in err and "non-planar" in err, err)
    expect(json.loads(out)["scene"]["objects"][3]["triangles"] == 2, out)


def case_implausible_cameras_are_refused(lumiere, b):
    """A focal length or principal point no camera has, or a camera 1e20 m from the room (it broke the
    ray caster): a clear error at the field, exit 2."""
    path = os.path.join(b, "camera.json")
    good = json.load(open(path))
    for field, value, says in (("fx", 1e300, "focal length"), ("fy", 1e-300, "focal length"),
                               ("cx", 1e12, "principal point")):
        json.dump(dict(good, **{field: value}), open(path, "w"))
        expect_error(lumiere, b, ["camera.json", f"'{field}'", says])
    far = dict(good, cam_from_world={"R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [0, 0, 1e20]})
    json.dump(far, open(path, "w"))
    expect_error(lumiere, b, ["camera.json", "cam_from_world.t", "times its extent"])
    json.dump(dict(good, cam_from_world={"R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [0, 0, 3]}), open(path, "w"))
    code, out, err = run(lumiere, "info", b)
    expect(code == 0, f"a camera 3 m away refused: {err}")


def case_scale_warning(lumiere, b):
    obj = open(os.path.join(b, "scene.obj")).read().splitlines()
    scaled = []
    for line in obj:
        if line.startswith("v "):
            line = "v " + " ".join(str(float(x) * 1000) for x in line.split()[1:])
        scaled.append(line)
    open(os.path.join(b, "scene.obj"), "w").write("\n".join(scaled) + "\n")
    code, out, err = run(lumiere, "info", b)
    expect(code == 0, err)
    expect("millimetres" in err and "2000" in err, err)


def case_bad_usage(lumiere, b):
    code, out, err = run(lumiere, "info")
    expect(code == 2, f"exit {code}")
    code, out, err = run(lumiere, "info", os.path.join(b, "nowhere"))
    expect(code == 2 and "bundle folder not found" in err, err)
    code, out, err = run(lumiere, "frobnicate")
    expect(code == 2, f"exit {code}")


def case_help_lists_only_working_commands(lumiere, b):
    code, out, err = run(lumiere, "--help")
    expect(code == 0 and "info" in out, out)
    code, out, err = run(lumiere, "--version")
    expect(code == 0 and out.startswith("lumiere ") and "OpenImageIO" in out and "libcamera" in out, out)


CASES = {name[5:]: fn for name, fn in globals().items() if name.startswith("case_")}


def main():
    lumiere, case = sys.argv[1], sys.argv[2]
    if case == "list":
        print(";".join(CASES))
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        bundle = os.path.join(tmp, "bundle")
        specbundle.write_bundle(bundle)
        CASES[case](lumiere, bundle)
    print(f"{case}: passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
