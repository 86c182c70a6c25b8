#!/usr/bin/env python3
"""Stability maps: accuracy of `lumiere recover` against degradation.

For each sweep, every level is one `lumiere recover --json` run on a bundle:
the degraded variants of fixtures/room_degraded as they are, or copies of
fixtures/room_diffuse edited in a temporary folder (one factor changed, the
rest clean). Per level: the RMS of rd over the observed diffuse objects
against truth.json, how many of them are flagged reliable, and the exit code.
The break point of a sweep is its first level where the RMS misses the goal
(0.02) or an object loses its reliable flag, or recover stops with an error.

Writes OUT/SWEEP.csv and OUT/SWEEP.svg per sweep, and OUT/summary.json.
Pure python3 (no numpy); needs oiiotool for the sweeps that make images.

usage: bench/stability_maps.py LUMIERE SOURCE_DIR OUT [SWEEP ...]
  (SWEEP among: noise jpeg blur exposure clipping gamma misregistration size)
"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "e2e"))
from harness import copy_bundle, edit_json  # noqa: E402

GOAL_RD_RMS = 0.02  # the rd goal (docs/method.md, section 10)


def recover(lumiere, bundle, tmp, *extra):
    """One recover run; (exit code, materials or None, stderr, seconds)."""
    out = os.path.join(tmp, "out")
    shutil.rmtree(out, ignore_errors=True)
    start = time.time()
    p = subprocess.run([lumiere, "recover", bundle, "--out", out, "--json", "--quiet", *extra],
                       capture_output=True, text=True, timeout=900)
    seconds = time.time() - start
    materials = json.loads(p.stdout) if p.returncode == 0 else None
    return p.returncode, materials, p.stderr.strip(), seconds


def score(materials, truth):
    """rd RMS over the observed diffuse objects, their count, how many are reliable,
    each object's rd error, and the reasons given for the unreliable ones."""
    squares, reliable, per_object, why = [], 0, {}, []
    for name, t in truth["materials"].items():
        o = materials["objects"].get(name)
        if t["type"] != "diffuse" or o is None or o["model"] == "unobserved" or "rd" not in o:
            continue
        errors = [o["rd"][c] - t["rd"][c] for c in range(3)]
        squares += [e * e for e in errors]
        per_object[name] = math.sqrt(sum(e * e for e in errors) / 3)
        if o["reliable"]:
            reliable += 1
        elif o.get("why"):
            why.append(f"{name}: {o['why']}")
    rms = math.sqrt(sum(squares) / len(squares)) if squares else float("nan")
    return rms, len(squares) // 3, reliable, per_object, why


def oiiotool(*args):
    p = subprocess.run(["oiiotool", *args], capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"oiiotool {' '.join(args)}: {p.stderr}")
    return p.stdout


def png_only(bundle, **changes):
    """Keeps only the 8-bit PNG frame of a room_diffuse copy, with `changes` applied to it."""
    edit_json(os.path.join(bundle, "frames.json"), lambda d: d.update(
        frames=[dict(f, **changes) for f in d["frames"] if f["file"].endswith(".png")]))


def clipped_fraction(png):
    """The fraction of the photo's pixels with a channel at code 255."""
    p = subprocess.run(["oiiotool", "--dumpdata:empty=0", png], capture_output=True, text=True)
    total = clipped = 0
    for line in p.stdout.splitlines():
        line = line.strip()
        if not line.startswith("Pixel ("):
            continue
        values = line.split(":", 1)[1]
        codes = [float(v) for v in values.split("(", 1)[0].split()]
        total += 1
        clipped += max(codes) >= 255
    return clipped / total if total else 0.0


# --- The sweeps: each yields (level, label, bundle path, extra recover arguments, measured note) ---

def degraded(source, names):
    for level, name in names:
        root = os.path.join(source, "fixtures/room_degraded", name) if name else os.path.join(source, "fixtures/room_diffuse")
        yield level, name or "clean PNG", root, [], ""


def clean_png_bundle(source, tmp, name, **changes):
    bundle = copy_bundle(os.path.join(source, "fixtures/room_diffuse"), os.path.join(tmp, name))
    png_only(bundle, **changes)
    return bundle


def sweep_noise(source, tmp, lumiere):
    """Level 0: the clean room_diffuse bundle with its PNG frame only (the variants carry only
    a PNG); 2-20 codes: fixtures/room_degraded; beyond: made here as degrade.cpp makes them
    (Gaussian noise on the sRGB-encoded value, then 8-bit), to find where it breaks."""
    yield 0, "clean PNG", clean_png_bundle(source, tmp, "clean"), [], ""
    for level, name, root, extra, note in degraded(source, [(2, "noise_2"), (5, "noise_5"), (10, "noise_10"),
                                                            (20, "noise_20")]):
        yield level, name, os.path.join(root, "bundle"), extra, note
    for codes in (30, 45, 65):
        bundle = clean_png_bundle(source, tmp, f"noise_{codes}")
        frames = os.path.join(bundle, "frames")
        oiiotool(os.path.join(frames, "frame0.exr"), "--colorconvert", "linear", "sRGB",
                 f"--noise:type=gaussian:mean=0:stddev={codes / 255:.5f}:seed=7", "-d", "uint8",
                 "-o", os.path.join(frames, "frame0.png"))
        yield codes, f"noise {codes} (made)", bundle, [], ""


def sweep_jpeg(source, tmp, lumiere):
    yield 100, "clean PNG", clean_png_bundle(source, tmp, "clean"), [], ""
    for level, name, root, extra, note in degraded(source, [(90, "jpeg_90"), (50, "jpeg_50"), (20, "jpeg_20"),
                                                            (5, "jpeg_5")]):
        yield level, name, os.path.join(root, "bundle"), extra, note


def sweep_blur(source, tmp, lumiere):
    yield 0, "clean PNG", clean_png_bundle(source, tmp, "clean"), [], ""
    for level, name, root, extra, note in degraded(source, [(0.7, "blur_0.7"), (1.5, "blur_1.5"), (3, "blur_3"),
                                                            (6, "blur_6")]):
        yield level, name, os.path.join(root, "bundle"), extra, note


def sweep_exposure(source, tmp, lumiere):
    for level, name in [(-5, "under_5"), (-3, "under_3"), (0, None), (1, "over_1"), (2, "over_2")]:
        if name is None:
            yield 0, "clean PNG", clean_png_bundle(source, tmp, "clean"), [], ""
        else:
            yield level, name, os.path.join(source, "fixtures/room_degraded", name, "bundle"), [], ""


def sweep_blur_true_pose(source, tmp, lumiere):
    """The blurred variants with the true pose given: what blur does to recovery itself."""
    registration = clean_registration(source, tmp, lumiere)
    for level, label, bundle, extra, note in sweep_blur(source, tmp, lumiere):
        yield level, label, bundle, ["--registration", registration], "true pose given"


def clean_registration(source, tmp, lumiere):
    """registration.json of the clean PNG with the true pose put in (so that the synthetic
    sweeps change one factor only), its path."""
    path = os.path.join(tmp, "registration_true.json")
    if os.path.exists(path):
        return path
    bundle = clean_png_bundle(source, tmp, "for_registration")
    p = subprocess.run([lumiere, "register", bundle, "--out", os.path.join(tmp, "reg"), "--json", "--quiet"],
                       capture_output=True, text=True, timeout=600)
    if p.returncode != 0:
        raise RuntimeError("register on the clean bundle failed: " + p.stderr)
    registration = json.load(open(os.path.join(tmp, "reg", "registration.json")))
    truth = json.load(open(os.path.join(source, "fixtures/room_diffuse/truth.json")))
    registration["cam_from_world"] = truth["cam_from_world"]
    with open(path, "w") as f:
        json.dump(registration, f)
    return path


def sweep_clipping(source, tmp, lumiere):
    """The linear EXR times K, to 8-bit sRGB (codes over 255 clip), exposure_scale 2 K declared:
    the same scene with more and more clipped pixels. The true pose is given (tags saturate too)."""
    registration = clean_registration(source, tmp, lumiere)
    for k in (1, 1.5, 2, 3, 4, 6, 8):
        bundle = clean_png_bundle(source, tmp, f"clip_{k}", exposure_scale=2.0 * k)
        frames = os.path.join(bundle, "frames")
        oiiotool(os.path.join(frames, "frame0.exr"), "--mulc", str(k), "--colorconvert", "linear", "sRGB",
                 "-d", "uint8", "-o", os.path.join(frames, "frame0.png"))
        fraction = clipped_fraction(os.path.join(frames, "frame0.png"))
        yield round(100 * fraction, 1), f"exposure x{k}", bundle, ["--registration", registration], \
            f"{100 * fraction:.1f}% of pixels clipped"


def sweep_gamma(source, tmp, lumiere):
    """The clean sRGB PNG declared as a pure power law gamma:G (true: srgb)."""
    registration = clean_registration(source, tmp, lumiere)
    for g in (1.6, 1.8, 2.0, 2.2, 2.4, 2.6, 3.0):
        bundle = clean_png_bundle(source, tmp, f"gamma_{g}", response=f"gamma:{g}")
        yield g, f"gamma:{g}", bundle, ["--registration", registration], ""


def rotated(cam_from_world, radians):
    """cam_from_world turned by `radians` about the camera's own y axis (its centre kept):
    the image moves sideways by about fx tan(radians) pixels."""
    c, s = math.cos(radians), math.sin(radians)
    ry = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    R, t = cam_from_world["R"], cam_from_world["t"]
    return {"R": [[sum(ry[i][k] * R[k][j] for k in range(3)) for j in range(3)] for i in range(3)],
            "t": [sum(ry[i][k] * t[k] for k in range(3)) for i in range(3)]}


def sweep_misregistration(source, tmp, lumiere):
    """The true pose turned so that the model lands d pixels off on the photo; the
    registration file still says reliable (what a wrong pose that looks fine gives)."""
    base = json.load(open(clean_registration(source, tmp, lumiere)))
    bundle = clean_png_bundle(source, tmp, "misregistration")
    for d in (0, 0.5, 1, 2, 3, 5, 8):
        registration = dict(base, cam_from_world=rotated(base["cam_from_world"], math.atan(d / base["camera"]["fx"])))
        path = os.path.join(tmp, f"registration_{d}px.json")
        with open(path, "w") as f:
            json.dump(registration, f)
        yield d, f"{d} px", bundle, ["--registration", path], ""


def sweep_size(source, tmp, lumiere):
    """The clean photo and its camera scaled down by 1/s (box filter): every object covers s^2
    times fewer pixels. The true pose is given (the tags shrink too). Level: the smallest
    observed diffuse object's usable pixels at full size divided by s^2."""
    truth = json.load(open(os.path.join(source, "fixtures/room_diffuse/truth.json")))
    for s in (1, 2, 4, 8, 16):
        bundle = clean_png_bundle(source, tmp, f"size_{s}")
        camera_path = os.path.join(bundle, "camera.json")
        camera = json.load(open(camera_path))
        width, height = camera["width"] // s, camera["height"] // s
        # Pixel centres: x' = (x + 0.5) / s - 0.5.
        changed = dict(camera, width=width, height=height, fx=camera["fx"] / s, fy=camera["fy"] / s,
                       cx=(camera["cx"] + 0.5) / s - 0.5, cy=(camera["cy"] + 0.5) / s - 0.5)
        with open(camera_path, "w") as f:
            json.dump(changed, f)
        frames = os.path.join(bundle, "frames")
        if s > 1:
            oiiotool(os.path.join(frames, "frame0.exr"), "--resize", f"{width}x{height}", "--colorconvert", "linear",
                     "sRGB", "-d", "uint8", "-o", os.path.join(frames, "frame0.png"))
        registration = {"cam_from_world": truth["cam_from_world"], "camera": changed, "frame": "frames/frame0.png",
                        "reliable": True, "notes": []}
        path = os.path.join(tmp, f"registration_size_{s}.json")
        with open(path, "w") as f:
            json.dump(registration, f)
        yield s, f"1/{s} scale", bundle, ["--registration", path], ""


# The level each sweep starts from, where it is not its first: the clean photo, and the
# power law closest to sRGB.
REFERENCE = {"exposure": 0, "gamma": 2.2}

SWEEPS = {
    "noise": (sweep_noise, "noise sigma (8-bit codes)"),
    "jpeg": (sweep_jpeg, "JPEG quality (100: the clean PNG)"),
    "blur": (sweep_blur, "blur sigma (pixels)"),
    "blur_true_pose": (sweep_blur_true_pose, "blur sigma (pixels), the true pose given"),
    "exposure": (sweep_exposure, "exposure (stops from the clean photo)"),
    "clipping": (sweep_clipping, "clipped pixels (% of the photo)"),
    "gamma": (sweep_gamma, "declared gamma (true: sRGB)"),
    "misregistration": (sweep_misregistration, "pose error (pixels on the photo)"),
    "size": (sweep_size, "downscale factor (objects cover 1/s^2 the pixels)"),
}


def broken(row, first):
    return (row["exit"] != 0 or not (row["rd_rms"] <= GOAL_RD_RMS) or row["reliable"] < row["observed"]
            or row["observed"] < first["observed"])


def break_points(rows, reference):
    """Walking away from the reference level on each side, the first level where the
    goal is missed, an object is no longer reliable or no longer observed, or
    recover fails: at most one per side."""
    i = next(k for k, r in enumerate(rows) if r["level"] == reference)
    out = []
    for side in (range(i - 1, -1, -1), range(i + 1, len(rows))):
        hit = next((rows[k] for k in side if broken(rows[k], rows[i])), None)
        if hit is not None:
            out.append(hit)
    return out


def silently_wrong(row):
    """Over the goal with every observed object still flagged reliable."""
    return row["exit"] == 0 and row["rd_rms"] > GOAL_RD_RMS and row["reliable"] == row["observed"] > 0


def write_csv(path, rows):
    fields = ["level", "label", "exit", "rd_rms", "observed", "reliable", "paper_ratio", "paper_error", "seconds", "note",
              "why"]
    temporary = path + ".tmp"
    with open(temporary, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(dict(r, rd_rms="" if math.isnan(r["rd_rms"]) else f"{r['rd_rms']:.4f}",
                            seconds=f"{r['seconds']:.1f}", why=" | ".join(r["why"])[:300]))
    os.replace(temporary, path)


def write_svg(path, title, xlabel, rows, breaks):
    """A line chart: rd RMS (left axis) and reliable objects (right axis, bars) per level; the goal dashed;
    the break point a red vertical line. Levels are placed evenly, in sweep order."""
    W, H, left, right, top, bottom = 640, 380, 60, 60, 40, 80
    pw, ph = W - left - right, H - top - bottom
    n = len(rows)
    finite = [r["rd_rms"] for r in rows if not math.isnan(r["rd_rms"])]
    ymax = max([GOAL_RD_RMS * 2] + finite) * 1.1
    most = max([r["observed"] for r in rows] + [1])

    def x(i):
        return left + (i + 0.5) * pw / n

    def y(v):
        return top + ph - v / ymax * ph

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="11">',
           f'<rect width="{W}" height="{H}" fill="white"/>',
           f'<text x="{W / 2}" y="18" text-anchor="middle" font-size="13">{title}</text>',
           f'<rect x="{left}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="#444"/>']
    for k in range(5):  # left axis ticks
        v = ymax * k / 4
        out.append(f'<text x="{left - 6}" y="{y(v) + 4:.1f}" text-anchor="end">{v:.3f}</text>')
        out.append(f'<line x1="{left}" x2="{left + pw}" y1="{y(v):.1f}" y2="{y(v):.1f}" stroke="#eee"/>')
    for k in range(most + 1):  # right axis: reliable objects
        yy = top + ph - k / most * ph
        out.append(f'<text x="{left + pw + 6}" y="{yy + 4:.1f}">{k}</text>')
    bar = pw / n * 0.35
    for i, r in enumerate(rows):
        hh = r["reliable"] / most * ph
        out.append(f'<rect x="{x(i) - bar / 2:.1f}" y="{top + ph - hh:.1f}" width="{bar:.1f}" height="{hh:.1f}" '
                   f'fill="#9ecae1" opacity="0.7"/>')
        out.append(f'<text x="{x(i):.1f}" y="{top + ph + 16}" text-anchor="middle">{r["level"]}</text>')
        if r["exit"] != 0:
            out.append(f'<text x="{x(i):.1f}" y="{top + ph - 8}" text-anchor="middle" fill="#c00">exit {r["exit"]}</text>')
    out.append(f'<line x1="{left}" x2="{left + pw}" y1="{y(GOAL_RD_RMS):.1f}" y2="{y(GOAL_RD_RMS):.1f}" '
               f'stroke="#2a2" stroke-dasharray="6 4"/>')
    out.append(f'<text x="{left + 4}" y="{y(GOAL_RD_RMS) - 4:.1f}" fill="#2a2">goal {GOAL_RD_RMS}</text>')
    points = [(x(i), y(r["rd_rms"])) for i, r in enumerate(rows) if not math.isnan(r["rd_rms"])]
    if points:
        out.append('<polyline fill="none" stroke="#08519c" stroke-width="2" points="' +
                   " ".join(f"{a:.1f},{b:.1f}" for a, b in points) + '"/>')
        for (a, b), r in zip(points, [r for r in rows if not math.isnan(r["rd_rms"])]):
            colour = "#d00" if silently_wrong(r) else "#08519c"
            out.append(f'<circle cx="{a:.1f}" cy="{b:.1f}" r="{5 if silently_wrong(r) else 3.5}" fill="{colour}"/>')
    for b in breaks:
        i = rows.index(b)
        out.append(f'<line x1="{x(i):.1f}" x2="{x(i):.1f}" y1="{top}" y2="{top + ph}" stroke="#d00" stroke-width="2"/>')
        out.append(f'<text x="{x(i) + 4:.1f}" y="{top + 12}" fill="#d00">breaks here</text>')
    out.append(f'<text x="{left + pw / 2}" y="{top + ph + 34}" text-anchor="middle">{xlabel}</text>')
    out.append(f'<text x="{left}" y="{H - 22}" fill="#08519c">line: rd RMS vs truth (left axis); '
               f'<tspan fill="#d00">red dot: over the goal, yet flagged reliable</tspan></text>')
    out.append(f'<text x="{left}" y="{H - 6}" fill="#3182bd">bars: objects flagged reliable (right axis); '
               f'"exit N": recover stopped with an error</text>')
    out.append("</svg>")
    temporary = path + ".tmp"
    with open(temporary, "w") as f:
        f.write("\n".join(out) + "\n")
    os.replace(temporary, path)


def main(argv):
    if len(argv) == 3 and argv[1] == "--replot":
        return replot(argv[2])
    if len(argv) < 4:
        print(__doc__, file=sys.stderr)
        return 2
    lumiere, source, out = os.path.abspath(argv[1]), os.path.abspath(argv[2]), argv[3]
    chosen = argv[4:] or list(SWEEPS)
    unknown = [s for s in chosen if s not in SWEEPS]
    if unknown:
        print(f"unknown sweep(s) {unknown}; known: {list(SWEEPS)}", file=sys.stderr)
        return 2
    os.makedirs(out, exist_ok=True)
    truth = json.load(open(os.path.join(source, "fixtures/room_diffuse/truth.json")))
    summary_path = os.path.join(out, "summary.json")
    summary = json.load(open(summary_path)) if os.path.exists(summary_path) else {}
    for name in chosen:
        make = SWEEPS[name][0]
        rows = []
        with tempfile.TemporaryDirectory() as tmp:
            for level, label, bundle, extra, note in make(source, tmp, lumiere):
                code, materials, err, seconds = recover(lumiere, bundle, tmp, *extra)
                row = {"level": level, "label": label, "exit": code, "seconds": seconds, "note": note,
                       "rd_rms": float("nan"), "observed": 0, "reliable": 0, "why": [], "per_object": {},
                       "paper_ratio": "", "paper_error": ""}
                if materials is not None:
                    rms, observed, reliable, per_object, why = score(materials, truth)
                    row.update(rd_rms=rms, observed=observed, reliable=reliable, per_object=per_object, why=why)
                    check = materials["lumiere"].get("paper_check", {})
                    if check.get("measured"):
                        row.update(paper_ratio=check["ratio"], paper_error=check["rd_error"])
                else:
                    row["why"] = [err.splitlines()[-1] if err else f"exit {code}"]
                rows.append(row)
                print(f"{name} {label}: exit {code}, rd RMS {row['rd_rms']:.4f}, reliable {row['reliable']} of "
                      f"{row['observed']}, paper ratio {row['paper_ratio']}, paper rd error {row['paper_error']} "
                      f"({seconds:.1f} s) {note} {'; '.join(row['why'])[:200]}", flush=True)
        summary[name] = {"rows": [{k: r[k] for k in ("level", "label", "exit", "rd_rms", "observed", "reliable",
                                                     "paper_ratio", "paper_error", "seconds", "per_object", "why",
                                                     "note")} for r in rows]}
        write_outputs(out, name, rows, summary)
        write_json(summary_path, summary)
    return 0


def write_json(path, document):
    """Writes through a temporary file, then renames it into place."""
    temporary = path + ".tmp"
    with open(temporary, "w") as f:
        json.dump(document, f, indent=1, allow_nan=True)
    os.replace(temporary, path)


def write_outputs(out, name, rows, summary):
    """SWEEP.csv and SWEEP.svg from the rows; the break points and silent failures into summary[name]."""
    breaks = break_points(rows, REFERENCE.get(name, rows[0]["level"]))
    where = " and ".join(str(b["level"]) for b in breaks)
    title = f"recover on room_diffuse: {name}" + (f" (breaks at {where})" if breaks else " (no break)")
    write_csv(os.path.join(out, name + ".csv"), rows)
    write_svg(os.path.join(out, name + ".svg"), title, SWEEPS[name][1], rows, breaks)
    summary[name]["breaks"] = [{k: b[k] for k in ("level", "label", "exit", "rd_rms", "reliable", "observed")}
                               for b in breaks]
    summary[name]["silently_wrong"] = [r["level"] for r in rows if silently_wrong(r)]


def replot(out):
    """Rewrites every sweep's CSV and SVG from OUT/summary.json, running nothing."""
    summary_path = os.path.join(out, "summary.json")
    summary = json.load(open(summary_path))
    for name, sweep in summary.items():
        rows = [dict({"seconds": float("nan"), "paper_ratio": "", "paper_error": ""}, **r) for r in sweep["rows"]]
        write_outputs(out, name, rows, summary)
    write_json(summary_path, summary)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
