#!/usr/bin/env python3
"""The report: recover room_diffuse and room_ladder; check the run
figures (rays per stage) and the convergence history (all rounds, per
object) in report.html and materials.json; then open room_diffuse's report
in headless Chromium and check the page loads with no console error and that
its screenshot is not blank. The Chromium part is skipped (exit 77, after
the other checks) when chromium is not installed.

usage: test_report.py LUMIERE SOURCE_DIR"""
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib


def png_rows(path):
    """Decodes an 8-bit RGB/RGBA PNG into rows of bytes (no other library)."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, bits, colour = header[0], header[1], header[2], header[3]
    assert bits == 8 and colour in (2, 6), header
    bpp = 3 if colour == 2 else 4
    raw = zlib.decompress(idat)
    stride = width * bpp
    rows, previous = [], bytearray(stride)
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = previous[i]
            c = previous[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        previous = line
    return width, height, bpp, rows


def recover(lumiere, bundle, out):
    p = subprocess.run([lumiere, "recover", bundle, "--out", out, "--quiet"], capture_output=True, text=True,
                       timeout=900)
    assert p.returncode == 0, p.stderr
    return json.load(open(os.path.join(out, "materials.json"))), open(os.path.join(out, "report.html")).read()


def thousands(n):
    return f"{n:,}"


def check_run_figures(materials, html):
    """Rays per stage in materials.json (lumiere.rays) and in the report's table."""
    rays = materials["lumiere"]["rays"]
    stages = rays["per_stage"]
    for key in ("load_bundle", "register", "radiance_image", "form_factors_and_pixel_geometry", "recovery"):
        assert key in stages and isinstance(stages[key], int) and stages[key] >= 0, (key, stages)
    assert rays["total"] == sum(stages.values()), rays
    # The index map casts one ray per pixel at least; form factors and the
    # pixel geometry cast many more.
    assert stages["register"] > 0 and stages["form_factors_and_pixel_geometry"] > stages["register"], stages
    assert "Run figures" in html and "Time per stage" in html, "no run figures"
    cells = re.findall(r"<td class=rays>([0-9,]+)</td>", html)
    assert len(cells) == len(stages) + 1, cells  # the stages, and writing the outputs
    for key in ("register", "form_factors_and_pixel_geometry", "recovery"):
        assert thousands(stages[key]) in cells, (key, stages[key], cells)
    total = re.findall(r"<th class=rays>([0-9,]+)</th>", html)
    assert total == [thousands(rays["total"])], (total, rays["total"])  # writing the outputs traces none
    assert thousands(rays["total"]) + " rays traced" in html


def check_convergence(materials, html):
    """The whole history, its rounds, and each fitted object's own history."""
    history = materials["lumiere"]["convergence"]
    errors, starts = history["error_per_iteration"], history["round_start"]
    rounds = materials["lumiere"]["ladder"]["rounds"]
    assert len(starts) == rounds and starts[0] == 0 and starts == sorted(starts) and starts[-1] < len(errors), history
    assert all(e >= 0 for e in errors), errors
    chart = re.search(r'<svg [^>]*aria-label="error \(all observed pixels\) per pass">.*?</svg>', html)
    assert chart, "no convergence chart"
    assert chart.group(0).count("<line class=round ") == rounds - 1, (chart.group(0).count("<line class=round "), rounds)
    fitted = 0
    for name, m in materials["objects"].items():
        if m["model"] in ("emitter", "unobserved"):
            assert "error_per_iteration" not in m, name
            continue
        if "error_per_iteration" not in m:
            continue
        fitted += 1
        e = m["error_per_iteration"]
        assert len(e) == len(errors), (name, len(e), len(errors))
        assert any(v is not None for v in e) and all(v is None or v >= 0 for v in e), (name, e)
        chart = re.search(f'<div class=object id="convergence-{re.escape(name)}">(.*?)</div>', html)
        assert chart and chart.group(1).count("<line class=round ") == rounds - 1, name
        assert chart.group(1).count("<circle ") == sum(v is not None for v in e), name  # a dot per fitted pass
    assert fitted >= 3, fitted
    assert html.count("<div class=object id=") == fitted, (html.count("<div class=object id="), fitted)
    return errors, starts


def fixed(v, digits):
    return f"{v:.{digits}f}"


def row_of(html, name):
    """The materials table's row of object `name`."""
    m = re.search(r"<tr><td class=l>" + re.escape(name) + r"</td>(.*?)</tr>", html)
    assert m, f"no row for {name}"
    return m.group(1)


def check_ladder_report(materials, html):
    """The report's fixes, each checked on room_ladder's report: every glossy rung's own threshold drawn on its
    ladder chart; one final error (the convergence chart's square is the run figures' number); each object's
    history ending on its final error; an emitter's Ke source instead of a verdict; parameters at a bound of
    their fit marked; what could not be tested beside the verdict."""
    objects = materials["objects"]
    charts = dict(re.findall(r'<svg [^>]*aria-label="ladder of ([^"]+)">(.*?)</svg>', html))
    own = 0
    for name, m in objects.items():
        if name not in charts:
            continue
        for rung in m.get("rungs", []):
            if "threshold" in rung:
                own += 1
                assert f"own {fixed(rung['threshold'], 3)}" in charts[name], (name, rung)
        assert charts[name].count("class=rung-threshold") == sum("threshold" in r for r in m["rungs"]), name
    assert own >= 3, own  # brushed (isotropic, anisotropic), panel, poster
    # One final error: the run figures' number is the convergence chart's square.
    final = re.search(r"final error ([0-9.]+) \(all usable pixels", html).group(1)
    chart = re.search(r'<svg [^>]*aria-label="error \(all observed pixels\) per pass">(.*?)</svg>', html).group(1)
    assert f"<rect class=final" in chart and f">final {final}<" in chart, (final, "not on the convergence chart")
    # Each object's history ends on its final error (the model kept), not the diffuse pass's.
    for name, m in objects.items():
        block = re.search(f'<div class=object id="convergence-{re.escape(name)}">(.*?)</div>', html)
        if block and "error" in m:
            assert f">final {fixed(m['error'], 4)}<" in block.group(1) and f"as {m['model']}<" in block.group(1), name
    # An emitter: its Ke's source, no "reliable yes", no usable pixels.
    for name, m in objects.items():
        if m["model"] == "emitter":
            row = row_of(html, name)
            assert m["Ke_source"].startswith("the scene file") and "Ke from the scene file" in row, (name, row)
            assert ">yes" not in row and "&ndash;" in row, (name, row)
    # At a bound: materials.json lists them, the table marks them.
    bounded = {name: m["at_bound"] for name, m in objects.items() if "at_bound" in m}
    assert "rs red = 1 (its upper bound)" in bounded.get("mirror", []), bounded  # the perfect mirror, rs 1
    for name, bounds in bounded.items():
        row = row_of(html, name)
        assert "class=at-bound" in row and all(b in row for b in bounds), (name, row)
    for name, m in objects.items():
        if "at_bound" not in m:
            assert "class=at-bound" not in row_of(html, name), name
    # What could not be tested, beside the verdict: panel_hidden stays diffuse, as no highlight could show, so
    # the glossy rungs were never tried; and it is unreliable, as a mirror explains its pixels almost as well
    # (its rd holds the room its lobe reflects: 0.18, 0.30, 0.53 for the truth's 0.1, 0.2, 0.4).
    hidden = objects["panel_hidden"]
    assert hidden["model"] == "diffuse" and "could not be tested" in hidden["higher_rungs"], hidden
    assert not hidden["reliable"] and "a mirror explains its pixels almost as well" in hidden["why"], hidden
    row = row_of(html, "panel_hidden")
    assert "class=untested" in row and "could not be tested" in row.split("class=untested", 1)[1], row
    return len(bounded)


def main():
    lumiere, source = sys.argv[1], sys.argv[2]
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    with tempfile.TemporaryDirectory() as tmp:
        # room_ladder: several rounds; the confirmed mirrors are held (not
        # refitted) in the last.
        materials, html = recover(lumiere, os.path.join(source, "fixtures/room_ladder/bundle"),
                                  os.path.join(tmp, "ladder"))
        check_run_figures(materials, html)
        errors, starts = check_convergence(materials, html)
        assert len(starts) >= 2, starts
        held = [name for name, m in materials["objects"].items()
                if m["model"] == "specular" and "error_per_iteration" in m]
        assert held, "no mirror with a history"
        for name in held:
            e = materials["objects"][name]["error_per_iteration"]
            assert e[0] is not None and all(v is None for v in e[starts[-1]:]), (name, e)
        # The textured poster's rd map is among the pictures.
        textured = [name for name, m in materials["objects"].items() if m["model"] == "textured"]
        assert textured, "no textured object"
        for name in textured:
            assert f'class=map alt="{name} rd map"' in html, name
        bounded = check_ladder_report(materials, html)
        print(f"room_ladder's report: own thresholds, one final error, per-object finals, the lamp's Ke source, "
              f"{bounded} objects at a bound and the untested rungs shown")
        ladder_report = os.path.join(tmp, "ladder", "report.html")

        out = os.path.join(tmp, "out")
        materials, html = recover(lumiere, os.path.join(source, "fixtures/room_diffuse/bundle"), out)
        check_run_figures(materials, html)
        check_convergence(materials, html)
        for needle in ("Photo", "Synthetic", "Difference", "Registration", "Index map", "Usable pixels", "Materials",
                       "radiance per object", "Convergence", "Error per pass, per object", "Time per stage",
                       "colour bar"):
            assert needle in html, needle
        if not chromium:
            print("skipped: chromium is not installed (apt-get install chromium); the report's content passed")
            return 77
        shot = os.path.join(tmp, "report.png")
        p = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                            "--disable-component-update", "--disable-sync", "--no-first-run",
                            "--user-data-dir=" + os.path.join(tmp, "profile"), "--enable-logging=stderr", "--v=0",
                            "--window-size=1400,2000", "--screenshot=" + shot,
                            "file://" + os.path.join(out, "report.html")],
                           capture_output=True, text=True, timeout=120)
        assert os.path.exists(shot), p.stderr[-2000:]
        console = [line for line in p.stderr.splitlines() if "CONSOLE" in line]
        assert not console, console
        # room_ladder's report as Chromium lays it out: the marks above are on the page people read.
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from cdp import Browser
        browser = Browser(os.path.join(tmp, "profile-ladder"))
        try:
            browser.navigate("file://" + ladder_report)
            seen = browser.evaluate("""({
                finals: document.querySelectorAll('svg rect.final').length,
                own: document.querySelectorAll('svg line.rung-threshold').length,
                bounds: [...document.querySelectorAll('div.at-bound')].filter(e => e.offsetHeight > 0).length,
                untested: [...document.querySelectorAll('div.untested')].map(e => e.innerText),
                ke: [...document.querySelectorAll('span.ke-source')].map(e => e.innerText)})""")
        finally:
            browser.close()
        objects = json.load(open(os.path.join(tmp, "ladder", "materials.json")))["objects"]
        assert seen["finals"] == 1 + sum("error" in m and "error_per_iteration" in m for m in objects.values()), seen
        assert seen["own"] == sum("threshold" in r for m in objects.values() for r in m.get("rungs", [])), seen
        assert seen["bounds"] == sum("at_bound" in m for m in objects.values()), seen
        assert any("could not be tested" in t for t in seen["untested"]) and seen["ke"] and \
            all(t.startswith("Ke from") for t in seen["ke"]), seen
        print(f"in Chromium: {seen['finals']} final errors, {seen['own']} own thresholds, {seen['bounds']} at a bound")
        width, height, bpp, rows = png_rows(shot)
        # Not blank: many distinct colours, and pictures (not just text on white).
        colours = set()
        dark = 0
        for row in rows[::8]:
            for x in range(0, width * bpp, bpp * 8):
                colours.add(row[x:x + 3])
                dark += sum(row[x:x + 3]) < 300
        print(f"screenshot {width}x{height}: {len(colours)} distinct colours sampled, {dark} dark samples")
        assert len(colours) > 200 and dark > 100, (len(colours), dark)
    print("report: passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
