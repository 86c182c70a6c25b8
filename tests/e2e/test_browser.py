"""The service's page in a real browser (headless Chromium over the DevTools
protocol, tests/e2e/cdp.py) on the replay source: the preview's frames
arrive with the tags drawn, a click on capture follows the progress to the
result, the materials table fills, the glTF downloads; and the page fits a
phone's screen. Screenshots are kept in $LUMIERE_ARTIFACTS (default: the
test's working folder, artifacts/)."""
import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import expect, main  # noqa: E402
from service import Service  # noqa: E402

FIXTURE = "fixtures/room_diffuse/bundle"


def artifacts():
    folder = os.environ.get("LUMIERE_ARTIFACTS") or os.path.join(os.getcwd(), "artifacts")
    os.makedirs(folder, exist_ok=True)
    return folder


def open_browser(tmp, **size):
    try:
        from cdp import Browser
        return Browser(os.path.join(tmp, "profile"), **size)
    except FileNotFoundError:
        print("skipped: chromium is not installed (apt-get install chromium)")
        sys.exit(77)


def case_capture_from_the_page(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        with Service(lumiere, os.path.join(source, FIXTURE), os.path.join(tmp, "data")) as s:
            browser = open_browser(tmp)
            try:
                url = f"http://{s.host}/"
                browser.navigate(url)
                # Preview frames arrive (the MJPEG <img> decodes them) and the tags are drawn.
                browser.wait_for("document.getElementById('preview').naturalWidth > 0", what="no preview frame")
                seen = browser.wait_for("document.getElementById('fps').textContent !== '–' && "
                                        "document.getElementById('fps').textContent", what="no frame rate")
                expect(float(seen) > 1, f"preview at {seen} frames/s")
                verdict = browser.wait_for("document.querySelector('#verdict.ok') && "
                                           "document.getElementById('verdict').textContent", what="no verdict")
                expect("4 tags" in verdict, verdict)
                drawn = browser.evaluate("""(() => { const c = document.getElementById('overlay');
                    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
                    let n = 0; for (let i = 3; i < d.length; i += 4) n += d[i] > 0; return n; })()""")
                expect(drawn > 200, f"{drawn} overlay pixels drawn")
                browser.screenshot(os.path.join(artifacts(), "serve_preview.png"))

                browser.evaluate("document.getElementById('capture-button').click()")
                stages = set()
                deadline = time.time() + 120
                while time.time() < deadline:
                    state = browser.evaluate("document.getElementById('job-state').textContent")
                    stages.add(browser.evaluate("document.getElementById('job-stage').textContent"))
                    if state in ("done", "failed", "cancelled"):
                        break
                    time.sleep(0.1)
                expect(state == "done", f"the capture ended {state}: "
                       + browser.evaluate("document.getElementById('job-error').textContent"))
                rows = browser.wait_for("document.querySelectorAll('#materials tbody tr').length", what="no table")
                expect(rows >= 5, f"{rows} materials rows")
                swatches = browser.evaluate("[...document.querySelectorAll('#materials .swatch')]"
                                            ".filter(s => s.style.background).length")
                expect(swatches >= 5, f"{swatches} swatches coloured")
                browser.wait_for("document.getElementById('result-image').naturalWidth > 0", what="no result image")
                listed = browser.wait_for("document.querySelectorAll('#captures tbody tr').length", what="no list")
                expect(listed == 1, listed)
                browser.screenshot(os.path.join(artifacts(), "serve_result.png"))

                downloads = os.path.join(tmp, "downloads")
                os.makedirs(downloads)
                browser.call("Browser.setDownloadBehavior", behavior="allow", downloadPath=downloads)
                browser.evaluate("document.getElementById('dl-gltf').click()")
                deadline = time.time() + 30
                got = []
                while time.time() < deadline and not [f for f in got if f.endswith(".gltf")]:
                    time.sleep(0.2)
                    got = os.listdir(downloads)
                gltf = [f for f in got if f.endswith(".gltf")]
                expect(gltf, f"no glTF downloaded: {got}")
                with open(os.path.join(downloads, gltf[0])) as f:
                    expect(json.load(f)["asset"]["version"] == "2.0", "not glTF 2.0")
                errors = browser.console_errors()
                expect(not errors, errors)
                print(f"stages seen: {sorted(x for x in stages if x)}")
            finally:
                browser.close()


def case_fits_a_phone(lumiere, source):
    with tempfile.TemporaryDirectory() as tmp:
        with Service(lumiere, os.path.join(source, FIXTURE), os.path.join(tmp, "data")) as s:
            browser = open_browser(tmp, width=390, height=844)
            try:
                browser.call("Emulation.setDeviceMetricsOverride", session=True, width=390, height=844,
                             deviceScaleFactor=2, mobile=True)
                browser.navigate(f"http://{s.host}/")
                browser.wait_for("document.getElementById('preview').naturalWidth > 0", what="no preview frame")
                width = browser.evaluate("document.documentElement.scrollWidth")
                expect(width <= 390, f"the page is {width} px wide on a 390 px screen")
                button = browser.evaluate("(() => { const r = document.getElementById('capture-button')"
                                          ".getBoundingClientRect(); return [r.left, r.right, r.height]; })()")
                expect(button[0] >= 0 and button[1] <= 390 and button[2] >= 24, f"capture button at {button}")
                browser.screenshot(os.path.join(artifacts(), "serve_phone.png"))
            finally:
                browser.close()


if __name__ == "__main__":
    sys.exit(main(globals()))
