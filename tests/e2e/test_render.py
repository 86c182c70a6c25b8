#!/usr/bin/env python3
"""End-to-end tests of `lumiere render` through the command line.

usage: test_render.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import json
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import expect, main, oiio_pixels, run  # noqa: E402


def true_materials(source, name):
    truth = json.load(open(os.path.join(source, "fixtures", name, "truth.json")))
    objects = {}
    for n, m in truth["materials"].items():
        objects[n] = {"model": "emitter", "Ke": m["Ke"]} if m["type"] == "emitter" else {"model": "diffuse", "rd": m["rd"]}
        if m["type"] == "emitter" and "rd" in m:
            objects[n]["rd"] = m["rd"]
    return {"objects": objects}


def case_cornell_with_true_materials(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        materials = os.path.join(tmp, "materials.json")
        json.dump(true_materials(source, "cornell"), open(materials, "w"))
        out = os.path.join(tmp, "cornell.exr")
        p = run(lumiere, "render", os.path.join(source, "fixtures/cornell/bundle"), "--materials", materials, "--out", out)
        expect(p.returncode == 0, p.stderr)
        table = json.load(open(os.path.join(tmp, "cornell.json")))
        expect(os.path.getsize(out) > 1000 and table["elements"] > 100, table)
        objects = table["objects"]
        # The light is seen and has its radiance; the red wall is red, the green one green.
        expect(abs(objects["light"]["mean_radiance_seen"][0] - 17) < 0.5, objects["light"])
        red, green = objects["red"]["mean_radiance_seen"], objects["green"]["mean_radiance_seen"]
        expect(red[0] > 3 * red[1] and green[1] > 3 * green[0], (red, green))


def case_form_factor_methods_agree(lumiere, source):
    """Each form-factor method renders the Cornell box (elements of 0.1 m, to
    keep it short); the hemicubes' per-object mean radiance agrees with ray
    casting's within 20% (measured: within 13% for the Z-buffer, 14% for the
    A-buffer; docs/form_factors.md)."""
    bundle = os.path.join(source, "fixtures/cornell/bundle")
    with tempfile.TemporaryDirectory() as tmp:
        materials = os.path.join(tmp, "materials.json")
        json.dump(true_materials(source, "cornell"), open(materials, "w"))
        tables = {}
        for method in ("raycast", "hemicube", "abuffer"):
            out = os.path.join(tmp, method + ".exr")
            p = run(lumiere, "render", bundle, "--materials", materials, "--out", out, "--element-size", "0.1",
                    "--method", method)
            expect(p.returncode == 0, p.stderr)
            tables[method] = json.load(open(os.path.join(tmp, method + ".json")))
            expect(tables[method]["method"] == method and tables[method]["hemicube_cells"] == 64, tables[method])
        for method in ("hemicube", "abuffer"):
            for name, row in tables["raycast"]["objects"].items():
                if row["pixels"] < 100:
                    continue
                ref, got = row["mean_radiance_seen"], tables[method]["objects"][name]["mean_radiance_seen"]
                for c in range(3):
                    expect(abs(got[c] - ref[c]) <= 0.20 * ref[c] + 1e-4, (method, name, got, ref))
        p = run(lumiere, "render", bundle, "--materials", materials, "--out", os.path.join(tmp, "x.exr"),
                "--method", "zbuffer")
        expect(p.returncode != 0 and "raycast" in p.stderr and "abuffer" in p.stderr, p.stderr)
        p = run(lumiere, "render", bundle, "--materials", materials, "--out", os.path.join(tmp, "x.exr"),
                "--method", "hemicube", "--hemicube-cells", "33")
        expect(p.returncode != 0 and "even" in p.stderr, p.stderr)


def relative_error(image, reference, scale):
    """Relative mean absolute radiance error over the pixels that do not see
    the light (reference radiance under 2), contours included."""
    d = s = 0.0
    for a, b in zip(image, reference):
        b = [x / scale for x in b]
        if max(b) >= 2:
            continue
        d += sum(abs(x - y) for x, y in zip(a, b))
        s += sum(b)
    return d / s


def case_hierarchical_against_cycles(lumiere, source):
    """`--method hierarchical` renders the Cornell box with the true
    materials; its radiance error against Cycles (all pixels but the
    light's, contours included) stays within 2 points of ray casting's on the
    same element mesh (measured: 4.2% against 2.8% at 0.05 m elements,
    epsilon 0.5), and the table says what the hierarchy held."""
    bundle = os.path.join(source, "fixtures/cornell/bundle")
    truth = json.load(open(os.path.join(source, "fixtures/cornell/truth.json")))
    reference = oiio_pixels(os.path.join(bundle, "frames/frame0.exr"))
    if reference is None:
        print("oiiotool not installed: not compared with Cycles")
        return
    with tempfile.TemporaryDirectory() as tmp:
        materials = os.path.join(tmp, "materials.json")
        json.dump(true_materials(source, "cornell"), open(materials, "w"))
        errors = {}
        for method in ("raycast", "hierarchical"):
            out = os.path.join(tmp, method + ".exr")
            p = run(lumiere, "render", bundle, "--materials", materials, "--out", out, "--element-size", "0.05",
                    "--method", method)
            expect(p.returncode == 0, p.stderr)
            table = json.load(open(os.path.join(tmp, method + ".json")))
            expect(table["method"] == method, table)
            errors[method] = relative_error(oiio_pixels(out), reference, truth["render"]["exposure_scale"])
        h = table["hierarchical"]
        expect(h["epsilon"] == 0.5 and h["links"] > h["leaves"] > 17 and h["residual"] < 1e-3, h)
        print("relative error against Cycles: raycast %.4f, hierarchical %.4f" % (errors["raycast"], errors["hierarchical"]))
        expect(errors["hierarchical"] <= errors["raycast"] + 0.02, errors)
        p = run(lumiere, "render", bundle, "--materials", materials, "--out", os.path.join(tmp, "x.exr"),
                "--method", "hierarchical", "--epsilon", "0")
        expect(p.returncode != 0 and "epsilon" in p.stderr, p.stderr)


def downsampled(pixels, width, factor):
    """Row-major RGB pixels of an image `width` wide, box-averaged over factor x factor blocks."""
    height = len(pixels) // width
    out = []
    for y in range(0, height - factor + 1, factor):
        for x in range(0, width - factor + 1, factor):
            block = [pixels[(y + dy) * width + x + dx] for dy in range(factor) for dx in range(factor)]
            out.append(tuple(sum(p[c] for p in block) / len(block) for c in range(3)))
    return out


def case_half_resolution(lumiere, source):
    """`--scale 0.5` renders the Cornell view at 256 x 256, the intrinsics
    halved (the field of view kept): the light covers a quarter of the
    pixels it covers at full size, each object's mean radiance is the same
    within 2%, and the error against Cycles' frame box-downsampled 2 x 2 (the
    metric above: every pixel but the light's, contours included, which
    weigh twice as much at half the resolution) stays within 1.5 points of
    the full-size image's against the frame itself (measured at 0.07 m
    elements: 4.07% against 3.82%; docs/forward.md)."""
    bundle = os.path.join(source, "fixtures/cornell/bundle")
    truth = json.load(open(os.path.join(source, "fixtures/cornell/truth.json")))
    reference = oiio_pixels(os.path.join(bundle, "frames/frame0.exr"))
    with tempfile.TemporaryDirectory() as tmp:
        materials = os.path.join(tmp, "materials.json")
        json.dump(true_materials(source, "cornell"), open(materials, "w"))
        tables, errors = {}, {}
        for scale in ("1", "0.5"):
            out = os.path.join(tmp, "s%s.exr" % scale)
            p = run(lumiere, "render", bundle, "--materials", materials, "--out", out, "--element-size", "0.07",
                    "--scale", scale)
            expect(p.returncode == 0, p.stderr)
            tables[scale] = json.load(open(os.path.join(tmp, "s%s.json" % scale)))
            if reference is not None:
                image = oiio_pixels(out)
                expect(len(image) == tables[scale]["width"] * tables[scale]["height"], len(image))
                ref = reference if scale == "1" else downsampled(reference, 512, 2)
                errors[scale] = relative_error(image, ref, truth["render"]["exposure_scale"])
        full, half = tables["1"], tables["0.5"]
        expect((full["width"], full["height"], half["width"], half["height"]) == (512, 512, 256, 256), (full, half))
        expect(set(half["stage_seconds"]) >= {"bundle", "form_factors", "pixels", "render", "image"}, half)
        light = full["objects"]["light"]["pixels"], half["objects"]["light"]["pixels"]
        expect(abs(light[1] - light[0] / 4) <= 0.1 * light[0] / 4, light)
        for name, row in full["objects"].items():
            if row["pixels"] < 100:
                continue
            got, ref = half["objects"][name]["mean_radiance_seen"], row["mean_radiance_seen"]
            expect(all(abs(g - r) <= 0.02 * r + 1e-4 for g, r in zip(got, ref)), (name, got, ref))
        # Fewer visibility rays (far pairs of small form factor, the emitters' pairs): fewer
        # form-factor rays, the image within half a point (measured 4.07% and 4.03%).
        out = os.path.join(tmp, "fewer.exr")
        p = run(lumiere, "render", bundle, "--materials", materials, "--out", out, "--element-size", "0.07",
                "--scale", "0.5", "--single-ray-below", "0.003", "--emitter-pair-samples", "2")
        expect(p.returncode == 0, p.stderr)
        fewer = json.load(open(os.path.join(tmp, "fewer.json")))
        expect(fewer["stage_rays"]["form_factors"] < 0.7 * half["stage_rays"]["form_factors"], (fewer, half))
        if reference is not None:
            errors["fewer"] = relative_error(oiio_pixels(out), downsampled(reference, 512, 2),
                                             truth["render"]["exposure_scale"])
            print("relative error against Cycles: 512 x 512 %.4f, 256 x 256 %.4f, fewer rays %.4f"
                  % (errors["1"], errors["0.5"], errors["fewer"]))
            expect(errors["0.5"] <= errors["1"] + 0.015, errors)
            expect(abs(errors["fewer"] - errors["0.5"]) <= 0.005, errors)
        for flag, value in (("--single-ray-below", "1.5"), ("--emitter-pair-samples", "-1")):
            p = run(lumiere, "render", bundle, "--materials", materials, "--out", os.path.join(tmp, "x.exr"), flag, value)
            expect(p.returncode != 0 and flag in p.stderr, (flag, p.stderr))
        p = run(lumiere, "render", bundle, "--materials", materials, "--out", os.path.join(tmp, "x.exr"),
                "--scale", "0")
        expect(p.returncode != 0 and "scale" in p.stderr, p.stderr)


def case_bad_materials(lumiere, source):
    bundle = os.path.join(source, "fixtures/cornell/bundle")
    with tempfile.TemporaryDirectory() as tmp:
        materials = true_materials(source, "cornell")
        del materials["objects"]["floor"]
        path = os.path.join(tmp, "m.json")
        json.dump(materials, open(path, "w"))
        p = run(lumiere, "render", bundle, "--materials", path, "--out", os.path.join(tmp, "x.exr"))
        expect(p.returncode == 2 and "m.json" in p.stderr and "'floor'" in p.stderr, p.stderr)
        materials = true_materials(source, "cornell")
        materials["objects"]["floor"] = {"model": "diffuse", "rd": [0.5, 1.5, 0.5]}
        json.dump(materials, open(path, "w"))
        p = run(lumiere, "render", bundle, "--materials", path, "--out", os.path.join(tmp, "x.exr"))
        expect(p.returncode == 2 and "field 'objects.floor.rd[1]'" in p.stderr, p.stderr)
        expect(not os.path.exists(os.path.join(tmp, "x.exr")), "image written after an error")


if __name__ == "__main__":
    sys.exit(main(globals()))
