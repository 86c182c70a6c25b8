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
