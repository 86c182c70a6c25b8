#!/usr/bin/env python3
"""The report in headless Chromium (issue 8): recover a fixture, open its
report.html, check the page loads with no console error and that its
screenshot is not blank. Skipped (exit 77) when chromium is not installed.

usage: test_report.py LUMIERE SOURCE_DIR"""
import os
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


def main():
    lumiere, source = sys.argv[1], sys.argv[2]
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium:
        print("skipped: chromium is not installed (apt-get install chromium)")
        return 77
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        p = subprocess.run([lumiere, "recover", os.path.join(source, "fixtures/room_diffuse/bundle"), "--out", out,
                            "--quiet"], capture_output=True, text=True, timeout=600)
        assert p.returncode == 0, p.stderr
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
        html = open(os.path.join(out, "report.html")).read()
        for needle in ("Photo", "Synthetic", "Difference", "Registration", "Index map", "Usable pixels", "Materials",
                       "radiance per object", "Convergence", "Time per stage", "colour bar"):
            assert needle in html, needle
    print("report: passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
