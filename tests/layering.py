#!/usr/bin/env python3
"""Checks every #include "..." of lumiere's sources against the allowed
matrix of layers (docs/architecture.md): each folder may include its own
headers and those of the folders below it, and no other folder of ours
(core's unit tests, one binary linking all of core, may include all of core).

    tests/layering.py SOURCE_DIR     # exit 1 and one line per forbidden include
    tests/layering.py --self-test    # the check on a tree with forbidden includes

The build enforces the same matrix (cmake/LumiereHelpers.cmake's include
roots); this test names every offending line at once, and covers the folders
the build's roots do not (tests/, fixtures/tools/).
"""
import pathlib
import re
import sys
import tempfile

CORE = ["core/base", "core/geometry", "core/io", "core/render", "core/inverse", "core/checks"]


def core_up_to(folder):
    return CORE[: CORE.index(folder) + 1]


ALL_CORE = list(CORE)
BELOW_PIPELINE = ALL_CORE + ["calib", "capture", "report", "export"]
# folder -> the folders of ours it may include (its own among them).
ALLOWED = {f: core_up_to(f) for f in CORE}
ALLOWED.update({
    "calib": ALL_CORE + ["calib"],
    "capture": ALL_CORE + ["capture"],
    "report": ALL_CORE + ["report"],
    "export": ALL_CORE + ["export"],
    "pipeline": BELOW_PIPELINE + ["pipeline"],
    "cli": BELOW_PIPELINE + ["pipeline", "cli"],
    "service": BELOW_PIPELINE + ["pipeline", "cli", "service"],
    "app": BELOW_PIPELINE + ["pipeline", "cli", "app"],
    "bench": BELOW_PIPELINE + ["pipeline", "cli", "bench"],
    "tests": BELOW_PIPELINE + ["pipeline", "cli", "bench", "tests"],
    "fixtures/tools": ALL_CORE + ["calib"],
})
OURS = set(ALLOWED)  # every folder of ours that headers live in
INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')
SUFFIXES = {".h", ".cpp", ".in"}


def folder_of(path):
    """The matrix's folder of a path relative to the source root ('core/io/x.h' -> 'core/io')."""
    parts = pathlib.PurePosixPath(path).parts
    for n in (2, 1):
        if len(parts) > n and "/".join(parts[:n]) in OURS:
            return "/".join(parts[:n])
    return None


def violations(root):
    root = pathlib.Path(root)
    found = []
    for path in sorted(root.rglob("*")):
        if path.suffix not in SUFFIXES or not path.is_file():
            continue
        rel = path.relative_to(root).as_posix()
        if rel.startswith(("build", "fixtures/peer", ".")):
            continue
        source = folder_of(rel)
        if source is None:
            continue
        # core's unit tests are one binary that links all of core.
        allowed = ALL_CORE if source in CORE and rel.endswith("_test.cpp") else ALLOWED[source]
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            target = folder_of(m.group(1))
            if target is not None and target not in allowed:
                found.append(f"{rel}:{number}: {source}/ may not include {m.group(1)} ({target}/)")
    return found


def self_test():
    """A tree with one allowed and three forbidden includes: the check must
    name exactly the three."""
    with tempfile.TemporaryDirectory() as tmp:
        files = {
            "core/io/bundle.cpp": '#include "core/base/error.h"\n#include "core/render/forward.h"\n',
            "calib/x.cpp": '#include "core/io/bundle.h"\n#include "capture/frame_source.h"\n',
            "app/main.cpp": '#include "cli/output.h"\n#include <vector>\n',
            "bench/suite.cpp": '#include "app/commands.h"\n',
        }
        for name, text in files.items():
            p = pathlib.Path(tmp) / name
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(text)
        found = violations(tmp)
        expected = ["bench/suite.cpp:1:", "calib/x.cpp:2:", "core/io/bundle.cpp:2:"]
        if [f.split(" ")[0] for f in found] != expected:
            print("self-test failed: expected", expected, "got", found)
            return 1
    print("self-test: the check names the 3 forbidden includes of 4")
    return 0


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    found = violations(sys.argv[1])
    for line in found:
        print(line)
    print(f"layering: {len(found)} forbidden include(s)")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
