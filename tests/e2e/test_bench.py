#!/usr/bin/env python3
"""End-to-end tests of `lumiere bench` through the command line: every table
and chart of `--quick` is written and well-formed, and the form-factor errors
are those docs/form_factors.md states; the forward render's comparison with
Cycles has sane errors and times, with Cycles' points when blender is on
PATH and the reason when it is not; recovery against `--budget` keeps the
rungs and the rd goal. No timing is asserted.

usage: test_bench.py LUMIERE SOURCE_DIR CASE   (CASE 'list' prints the cases)"""
import csv
import io
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ElementTree

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import expect, main, run  # noqa: E402

TABLES = ["form_factors.csv", "form_factors_summary.csv", "form_factor_rows.csv", "radiosity.csv", "hierarchical.csv",
          "scaling_elements.csv", "scaling_pixels.csv", "detection.csv", "forward_vs_cycles.csv",
          "recovery_budget.csv", "tessellation.csv", "family.csv", "family_rooms.csv", "family_confusion.csv",
          "serve.csv"]
CHARTS = ["form_factors.svg", "radiosity.svg", "scaling_elements.svg", "scaling_pixels.svg", "detection.svg",
          "forward_vs_cycles.svg", "recovery_budget.svg", "tessellation.svg",
          "tessellation_memory.svg", "family.svg"]
FORWARD_COLUMNS = ["renderer", "series", "setting", "value", "width", "height", "elements", "relative_error",
                   "seconds", "cpu_seconds", "timing", "default"]
LUMIERE_SERIES = {"raycast_elements", "zbuffer", "abuffer", "hierarchical", "emitter_samples", "render_process"}

# docs/form_factors.md, "Measured accuracy": the hemicubes at 64 cells over
# 16 x 16 receiver points (the discs are sampled differently by the bench).
DOCUMENTED_64 = {
    "zbuffer": {"point_under_unit_square": 0.239501, "parallel_unit_squares": 0.199972,
                "plates_1x1.5_0.5_apart": 0.476217, "perpendicular_unit_squares": 0.200234},
    "abuffer": {"point_under_unit_square": 0.239501, "parallel_unit_squares": 0.199972,
                "plates_1x1.5_0.5_apart": 0.476185, "perpendicular_unit_squares": 0.200040},
}


def read_table(path):
    """(comment lines, rows as dicts) of one of the bench's CSV files; checks
    that every row has the header's cells."""
    with open(path) as f:
        text = f.read()
    comments = [line for line in text.splitlines() if line.startswith("#")]
    body = "\n".join(line for line in text.splitlines() if not line.startswith("#"))
    reader = csv.reader(io.StringIO(body))
    header = next(reader)
    rows = []
    for cells in reader:
        expect(len(cells) == len(header), f"{path}: {cells} against {header}")
        rows.append(dict(zip(header, cells)))
    expect(rows, f"{path}: no rows")
    return comments, rows


def check_chart(path):
    root = ElementTree.parse(path).getroot()
    expect(root.tag.endswith("svg"), f"{path}: root {root.tag}")
    tags = [e.tag.split("}")[-1] for e in root.iter()]
    expect(tags.count("circle") >= 3 and "text" in tags, f"{path}: no points or no labels")
    return "".join(e.text or "" for e in root.iter())


def case_quick(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "bench")
        p = run(lumiere, "bench", "--quick", "--out", out, "--json", timeout=300)
        expect(p.returncode == 0, p.stderr)
        doc = json.loads(p.stdout)
        expect(sorted(os.listdir(out)) == sorted(TABLES + CHARTS), os.listdir(out))
        expect(sorted(doc["written"]) == sorted(os.path.join(out, f) for f in TABLES + CHARTS), doc["written"])
        expect(doc["quick"] is True and doc["machine"]["cores"] >= 1 and doc["machine"]["cpu"], doc["machine"])
        expect(doc["not_implemented"] == [], doc["not_implemented"])

        tables = {}
        for name in TABLES:
            comments, rows = read_table(os.path.join(out, name))
            expect(any("machine: " in c and "cores" in c and doc["machine"]["cpu"] in c for c in comments),
                   f"{name}: no machine line in {comments}")
            tables[name] = rows
        texts = {name: check_chart(os.path.join(out, name)) for name in CHARTS}

        # Form factors: every case, method and setting; errors as documented.
        rows = tables["form_factors.csv"]
        by = {(r["method"], int(r["samples_or_cells"]), r["case"]): r for r in rows}
        cases = {r["case"] for r in rows}
        expect(len(cases) == 5, cases)
        for key, r in by.items():
            value, exact, error = float(r["value"]), float(r["exact"]), float(r["relative_error"])
            expect(abs(abs(value - exact) / exact - error) < 1e-3 * error + 1e-6, r)
            expect(float(r["seconds"]) > 0, r)
        for case in cases:
            # Ray casting at the closed-form tests' 16 x 16 receiver points, and
            # both hemicubes at their default 64 cells: within 1%.
            for key in (("raycast", 16, case), ("zbuffer", 64, case), ("abuffer", 64, case)):
                expect(float(by[key]["relative_error"]) < 0.01, by[key])
        # The point-to-polygon closed form is exact.
        expect(float(by[("raycast", 1, "point_under_unit_square")]["relative_error"]) < 1e-5, by)
        for method, values in DOCUMENTED_64.items():
            for case, value in values.items():
                expect(abs(float(by[(method, 64, case)]["value"]) - value) < 2e-6, (by[(method, 64, case)], value))
        # The 32-cell Z-buffer's documented failure: parallel squares 0.220944 (+10.6%).
        z32 = by[("zbuffer", 32, "parallel_unit_squares")]
        expect(abs(float(z32["value"]) - 0.220944) < 2e-6 and float(z32["relative_error"]) > 0.05, z32)
        summary = {(r["method"], int(r["samples_or_cells"])): r for r in tables["form_factors_summary.csv"]}
        expect(float(summary[("raycast", 1)]["mean_relative_error"]) >
               5 * float(summary[("raycast", 16)]["mean_relative_error"]), summary)
        expect(float(summary[("raycast", 16)]["time_ratio_vs_raycast_16"]) == 1.0, summary[("raycast", 16)])
        expect(all(name in texts["form_factors.svg"] for name in ("ray cast", "Z-buffer", "A-buffer")),
               texts["form_factors.svg"])

        # Cornell rows: every method sees the same share of the hemisphere (row
        # sums within 1% of ray casting's); the A-buffer's rows are nearer ray
        # casting's than the Z-buffer's at equal cells (the Z-buffer aliases).
        rows = {(r["method"], int(r["samples_or_cells"])): r for r in tables["form_factor_rows.csv"]}
        expect(len(rows) == 9 and float(rows[("raycast", 2)]["l1_vs_raycast"]) == 0, rows)
        reference_sum = float(rows[("raycast", 2)]["row_sum"])
        expect(0.5 < reference_sum <= 1.0, rows)
        for r in rows.values():
            expect(abs(float(r["row_sum"]) - reference_sum) < 0.01 * reference_sum, r)
        for cells in (32, 64, 128):
            expect(float(rows[("abuffer", cells)]["l1_vs_raycast"]) < float(rows[("zbuffer", cells)]["l1_vs_raycast"]),
                   (rows[("abuffer", cells)], rows[("zbuffer", cells)]))

        # Tessellation: room_diffuse as written and cut (planar) into 10x and 40x its triangles (the
        # cuts merge back, so every object keeps its model and rd moves by under 0.005), and
        # room_curved as written and with its ball cut 2 x 2 onto the sphere (clustered: rd within
        # the goal's 0.005 too, every object reliable as written on the same model; its glossy ball
        # is not reliable, and its model may change: docs/benchmarks.md).
        rows = tables["tessellation.csv"]
        expect([(r["fixture"], r["cut"]) for r in rows] ==
               [("room_diffuse", "as written"), ("room_diffuse", "planar"), ("room_diffuse", "planar"),
                ("room_curved", "as written"), ("room_curved", "curved")], rows)
        counts = [int(r["triangles"]) for r in rows]
        expect(counts[1] >= 8 * counts[0] and counts[2] >= 3 * counts[1] and counts[4] >= 3 * counts[3], counts)
        for r in rows:
            expect(r["failure"] == "" and float(r["rd_shift"]) <= 0.005 and r["reliable_changed"] == "0", r)
            expect(r["models_changed"] == "0" or (r["fixture"] == "room_curved" and r["models_changed"] == "1"), r)
            expect(float(r["seconds"]) > 0 and float(r["peak_mib"]) > 10, r)
        expect(set(doc["tessellation"]["slopes"]) == {"planar", "curved"}, doc["tessellation"]["slopes"])

        # The randomised family (--quick: its first two tuning rooms): every room recovered and
        # scored, each observed object on a row with its truth's rungs (what the rules are judged
        # by is the full run's; docs/benchmarks.md).
        rooms = tables["family_rooms.csv"]
        expect([r["room"] for r in rooms] == ["random_001", "random_002"] and all(r["failure"] == "" for r in rooms),
               rooms)
        objects = tables["family.csv"]
        expect(len(objects) >= 10 and {r["room"] for r in objects} == {"random_001", "random_002"}, objects)
        for r in objects:
            expect(r["right"] == ("1" if r["chosen"] in r["right_rungs"].split("|") else "0"), r)
        summary = doc["family"]["tuning"]
        expect(summary["rooms"] == 2 and summary["observed_objects"] == len(objects), summary)
        expect(sum(int(r["objects"]) for r in tables["family_confusion.csv"]) == len(objects),
               tables["family_confusion.csv"])

        # The service: every measurement made, no request failed, both captures recovered (a failed
        # capture is in the summary's failures), frames reached the viewers.
        rows = {r["metric"]: r for r in tables["serve.csv"]}
        expect(all(r["room"] == "room_diffuse" for r in rows.values()), rows)
        expect(rows["failed requests under load"]["value"] == "0", rows["failed requests under load"])
        for metric in ("preview fps, 5 viewers, idle (lowest)", "preview fps, 20 viewers + 5 pollers (lowest)",
                       "POST to materials.json, first capture", "POST to materials.json, second capture, same pose",
                       "tag overlay per frame (median)", "service peak resident set"):
            expect(float(rows[metric]["value"]) > 0, rows[metric])
        expect(doc["serve"]["failures"] == [], doc["serve"]["failures"])

        # Radiosity: progressive refinement converges on the Gauss-Seidel reference.
        shots = [r for r in tables["radiosity.csv"] if r["method"] == "progressive_refinement"]
        errors = [float(r["relative_rms_error"]) for r in shots]
        expect(len(shots) >= 8 and errors[0] > 100 * errors[-1] and errors[-1] < 1e-3, errors)
        expect(all(b <= a * 1.0001 for a, b in zip(errors, errors[1:])), errors)
        expect("not implemented" not in open(os.path.join(out, "radiosity.csv")).read(), "")

        # Hierarchical radiosity: a row per epsilon, largest first, with
        # finite errors against the same reference, more links and smaller
        # errors (B without the light, and the final gather's indirect light)
        # as epsilon falls; its series is on radiosity.svg.
        rows = tables["hierarchical.csv"]
        eps = [float(r["epsilon"]) for r in rows]
        expect(len(rows) >= 4 and eps == sorted(eps, reverse=True), eps)
        for key in ("relative_rms_error", "surfaces_relative_rms_error", "indirect_relative_l1", "seconds"):
            expect(all(math.isfinite(float(r[key])) and float(r[key]) > 0 for r in rows), (key, rows))
        links = [int(r["links"]) for r in rows]
        expect(all(b >= a for a, b in zip(links, links[1:])) and links[-1] > 10 * links[0], links)
        for key in ("surfaces_relative_rms_error", "indirect_relative_l1"):
            errors = [float(r[key]) for r in rows]
            expect(all(b <= a * 1.0001 for a, b in zip(errors, errors[1:])) and errors[-1] < 0.5 * errors[0], (key, errors))
        expect(doc["radiosity"]["hierarchical"][0]["epsilon"] == eps[0], doc["radiosity"]["hierarchical"])
        expect("hierarchical radiosity (epsilon)" in texts["radiosity.svg"], texts["radiosity.svg"])

        # Scaling: each series has its fitted slope in the CSV and on the chart.
        for name, series in (("scaling_elements", {"form_factors", "solve"}),
                             ("scaling_pixels", {"pixel_geometry", "rerender"})):
            rows = tables[name + ".csv"]
            expect({r["series"] for r in rows} == series, rows)
            for r in rows:
                expect(math.isfinite(float(r["slope"])) and float(r["seconds"]) > 0, r)
            expect(texts[name + ".svg"].count("slope") == 2, texts[name + ".svg"])
        elements = [int(r["elements"]) for r in tables["scaling_elements.csv"] if r["series"] == "solve"]
        expect(elements == sorted(elements) and elements[-1] > 4 * elements[0], elements)

        # Detection: the four tags at the photo's own resolution, both decimations.
        rows = tables["detection.csv"]
        native = [r for r in rows if r["scale"] == "1"]
        expect(len(native) == 3 and all(int(r["tags_found"]) == 4 for r in native if r["decimation"] in ("1", "2")),
               native)
        expect({r["decimation"] for r in rows} == {"1", "2", "4"} and len({r["scale"] for r in rows}) >= 3, rows)

        check_forward_vs_cycles(out, tables["forward_vs_cycles.csv"], doc["forward_vs_cycles"],
                                texts["forward_vs_cycles.svg"])

        # Recovery vs --budget (room_diffuse in --quick): the defaults' row has
        # no plan; a budget no setting meets gets a coarser one that says so;
        # every run keeps every object diffuse and within the rd goal.
        rows = {r["budget_s"]: r for r in tables["recovery_budget.csv"]}
        expect(set(rows) == {"0.5", "3", "none"} and all(r["fixture"] == "room_diffuse" for r in rows.values()), rows)
        expect(rows["none"]["element_size_m"] == "" and rows["0.5"]["fits"] == "false", rows)
        expect(float(rows["0.5"]["element_size_m"]) > 0.25 and int(rows["0.5"]["emitter_samples"]) < 4, rows["0.5"])
        for r in rows.values():
            expect(float(r["seconds"]) > 0 and 0 < float(r["diffuse_rd_rms"]) <= 0.02, r)
            expect(int(r["right_rungs"]) == int(r["observed_objects"]) >= 5, r)
        expect("room_diffuse diffuse rd RMS" in texts["recovery_budget.svg"], texts["recovery_budget.svg"])


def check_forward_vs_cycles(out, rows, summary, chart):
    """forward_vs_cycles.csv: its columns; every error in (0, 1) and every time
    positive; each lumiere series; the default ray-cast render under 5%
    (tests/forward_vs_cycles_test.cpp asks 3% at the native size), the same
    image whether rendered in-process or by `lumiere render`; the ray-cast
    error falling as the elements shrink; Cycles' points, their error falling
    with the samples, when blender is on PATH, else the reason it was skipped."""
    with open(os.path.join(out, "forward_vs_cycles.csv")) as f:
        header = next(line for line in f if not line.startswith("#")).strip().split(",")
    expect(header == FORWARD_COLUMNS, header)
    for r in rows:
        expect(0 < float(r["relative_error"]) < 1 and float(r["seconds"]) > 0 and float(r["cpu_seconds"]) >= 0, r)
        expect(r["renderer"] in ("lumiere", "cycles") and r["timing"] in ("in_process", "whole_process", "cycles_render"),
               r)
        expect(int(r["width"]) == summary["width"] and int(r["height"]) == summary["height"], r)
    expect({r["series"] for r in rows if r["renderer"] == "lumiere"} == LUMIERE_SERIES, rows)
    default = [r for r in rows if r["default"] == "1"]
    expect(len(default) == 1 and default[0]["series"] == "raycast_elements" and default[0]["value"] == "16", default)
    expect(float(default[0]["relative_error"]) < 0.05, default)
    process = [r for r in rows if r["series"] == "render_process" and r["value"] == "16"]
    expect(len(process) == 1 and process[0]["timing"] == "whole_process", process)
    # The speed goal's setting as a whole process, under the 3% goal (2.12% measured at 256 x 256).
    speed = [r for r in rows if r["series"] == "render_process" and "speed setting" in r["setting"]]
    expect(len(speed) == 1 and float(speed[0]["relative_error"]) <= 0.03, speed)
    # The command's half-float EXR against the in-process floats.
    expect(abs(float(process[0]["relative_error"]) - float(default[0]["relative_error"])) < 1e-3, (process, default))
    raycast = sorted(((int(r["value"]), float(r["relative_error"])) for r in rows if r["series"] == "raycast_elements"))
    expect(len(raycast) >= 3 and all(b[1] < a[1] for a, b in zip(raycast, raycast[1:])), raycast)
    expect(summary["counted_pixels"] > 0.5 * summary["width"] * summary["height"], summary["counted_pixels"])
    cycles = sorted(((int(r["value"]), float(r["relative_error"])) for r in rows if r["renderer"] == "cycles"))
    if shutil.which("blender"):
        expect(summary["cycles"]["ran"] is True, summary["cycles"])
        expect(len(cycles) >= 2 and all(b[1] < a[1] for a, b in zip(cycles, cycles[1:])), cycles)
        expect("Blender Cycles" in chart, chart)
    else:
        expect(summary["cycles"]["ran"] is False and "blender" in summary["cycles"]["skipped"], summary["cycles"])
        expect(not cycles, cycles)
        expect("cycles: skipped" in open(os.path.join(out, "forward_vs_cycles.csv")).read(), "no skip note")


def case_help(lumiere, source):
    """--help lists the shared flags."""
    p = run(lumiere, "bench", "--help")
    expect(p.returncode == 0 and all(f in p.stdout for f in ("--quick", "--out", "--json", "--quiet")), p.stdout)


def case_only_some_sections(lumiere, source):
    """--only measures the sections named and writes their files alone; an unknown name is exit 2."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "bench")
        p = run(lumiere, "bench", "--quick", "--only", "detection", "--out", out, "--json", timeout=300)
        expect(p.returncode == 0, p.stderr)
        doc = json.loads(p.stdout)
        expect("detection" in doc and "serve" not in doc and "form_factors" not in doc, sorted(doc))
        expect(sorted(os.listdir(out)) == ["detection.csv", "detection.svg"], os.listdir(out))
        p = run(lumiere, "bench", "--only", "nothing", "--out", out)
        expect(p.returncode == 2 and "--only" in p.stderr and "'nothing'" in p.stderr, (p.returncode, p.stderr))


def case_interrupted_writes_nothing(lumiere, source):
    """Ctrl-C (SIGINT) during the measurements: exit 130, no file in DIR."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "bench")
        p = subprocess.Popen([lumiere, "bench", "--quick", "--out", out], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
        time.sleep(1.5)
        p.send_signal(signal.SIGINT)
        _, stderr = p.communicate(timeout=60)
        expect(p.returncode == 130, (p.returncode, stderr))
        expect("interrupted" in stderr, stderr)
        expect(not os.path.exists(out) and os.listdir(tmp) == [], os.listdir(tmp))


if __name__ == "__main__":
    sys.exit(main(globals()))
