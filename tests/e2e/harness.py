"""What every end-to-end test script shares: assertions, running lumiere,
and the case dispatch that CTest uses (`SCRIPT LUMIERE SOURCE_DIR CASE`, or
`... list` for the case names)."""
import subprocess
import sys


def expect(condition, message):
    if not condition:
        raise AssertionError(message)


def run(lumiere, *args, timeout=600):
    """Runs lumiere; returns the CompletedProcess (text output captured)."""
    return subprocess.run([lumiere, *args], capture_output=True, text=True, timeout=timeout)


def main(namespace):
    """Runs the case named on the command line among the `case_*` functions
    of `namespace` (a module's globals()), or lists them."""
    cases = {name[5:]: fn for name, fn in namespace.items() if name.startswith("case_")}
    if sys.argv[3] == "list":
        print(";".join(cases))
        return 0
    cases[sys.argv[3]](sys.argv[1], sys.argv[2])
    print(sys.argv[3] + ": passed")
    return 0


def oiio_pixels(path):
    """The pixels of an image file as float tuples, row by row, through oiiotool; None without it."""
    import shutil
    tool = shutil.which("oiiotool")
    if not tool:
        return None
    p = subprocess.run([tool, "--dumpdata", path], capture_output=True, text=True)
    expect(p.returncode == 0, p.stderr)
    pixels = []
    for line in p.stdout.splitlines():
        if line.strip().startswith("Pixel ("):
            values = line.split(":", 1)[1]
            if "(" in values:  # integer codes, then "(normalised values)"
                values = values.split("(", 1)[1].rstrip(")")
            pixels.append(tuple(float(v) for v in values.split()))
    return pixels


def copy_bundle(fixture, tmp):
    """A scratch copy of FIXTURE/bundle inside tmp, for a test to edit; its path."""
    import os
    import shutil
    bundle = os.path.join(tmp, "bundle")
    shutil.copytree(os.path.join(fixture, "bundle"), bundle)
    return bundle


def edit_json(path, change):
    """Reads the JSON file, lets change(document) edit it in place, writes it back."""
    import json
    with open(path) as f:
        document = json.load(f)
    change(document)
    with open(path, "w") as f:
        json.dump(document, f)
    return document


def validate_gltf(*paths):
    """The Khronos glTF validator (tests/js, npm gltf-validator) on each file: 0 errors and 0 warnings."""
    import json
    import os
    import shutil
    import subprocess
    node = shutil.which("node")
    expect(node, "node is not installed (scripts/setup installs nodejs)")
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "js", "validate.mjs")
    p = subprocess.run([node, script, *paths], capture_output=True, text=True, timeout=300)
    expect(p.returncode == 0, p.stderr[-2000:])
    for line in p.stdout.splitlines():
        report = json.loads(line)
        expect(report["errors"] == 0 and report["warnings"] == 0, report)
    expect(len(p.stdout.splitlines()) == len(paths), p.stdout)
