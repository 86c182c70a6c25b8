#!/usr/bin/env python3
"""The code's form, enforced (docs/architecture.md, "Style"):

    tests/style.py format SOURCE_DIR
        every C++ source and header as the repository's .clang-format writes it
    tests/style.py function-size SOURCE_DIR BUILD_DIR
        no function over 120 lines (clang-tidy's readability-function-size,
        LineThreshold 120), but those listed in tests/function_size_allowlist.txt,
        each no longer than it is listed; an entry that is no longer over the
        threshold must be removed
    tests/style.py --self-test
        the brace scan and the allowlist rule on small examples

clang-tidy parses every file it checks (about 9 s each here), so only the
candidates are given to it: the .cpp files where a brace scan finds a block
(other than a namespace) of more than 120 lines, or cannot match the braces.
A function over 120 lines is such a block, so the scan never drops one.
"""
import json
import pathlib
import re
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

FOLDERS = ["core", "calib", "capture", "report", "export", "pipeline", "cli", "service", "app", "bench", "tests",
           "fixtures/tools"]
THRESHOLD = 120
ALLOWLIST = pathlib.Path(__file__).with_name("function_size_allowlist.txt")


def sources(root, suffixes=(".cpp", ".h")):
    root = pathlib.Path(root)
    for folder in FOLDERS:
        for path in sorted((root / folder).rglob("*")):
            if path.suffix in suffixes and path.is_file():
                yield path


def check_format(root):
    files = [str(p) for p in sources(root)]
    run = subprocess.run(["clang-format", "--dry-run", "--Werror", *files], capture_output=True, text=True)
    bad = sorted({line.split(":")[0] for line in run.stderr.splitlines() if ": error:" in line})
    for f in bad:
        print(f"{pathlib.Path(f).relative_to(root)}: not as .clang-format writes it (clang-format -i it)")
    print(f"format: {len(files)} files, {len(bad)} not formatted")
    return 1 if bad or run.returncode not in (0, 1) else 0


def strip_literals(text):
    """The text without comments, string and character literals (braces in
    them are not code)."""
    text = re.sub(r'R"([^(]*)\((.|\n)*?\)\1"', '""', text)
    pattern = re.compile(r'//[^\n]*|/\*(.|\n)*?\*/|"(\\.|[^"\\\n])*"|\'(\\.|[^\'\\\n])*\'')
    return pattern.sub(lambda m: "\n" * m.group(0).count("\n") if m.group(0).startswith("/") else '""', text)


def long_blocks(text, threshold=THRESHOLD):
    """Whether a block other than a namespace spans more than `threshold`
    lines, or the braces do not match."""
    stack = []
    line = 1
    code = strip_literals(text)
    for i, c in enumerate(code):
        if c == "\n":
            line += 1
        elif c == "{":
            start_of_line = code.rfind("\n", 0, i) + 1
            head = code[start_of_line:i].strip()
            if not head:  # the brace on a line of its own: the head is the line before
                prev = code.rfind("\n", 0, start_of_line - 1) + 1
                head = code[prev:start_of_line].strip()
            stack.append((line, head.startswith("namespace") or head.startswith('extern "C"')))
        elif c == "}":
            if not stack:
                return True
            opened, namespace = stack.pop()
            if not namespace and line - opened > threshold:
                return True
    return bool(stack)


def offenders(root, build, files):
    """(file, function) -> lines, from clang-tidy on `files`."""
    config = json.dumps({"Checks": "-*,readability-function-size",
                         "CheckOptions": [{"key": "readability-function-size.LineThreshold",
                                           "value": str(THRESHOLD)}]})
    found = {}
    warning = re.compile(r"^(.*):\d+:\d+: warning: function '([^']+)' exceeds recommended size")
    lines = re.compile(r"note: (\d+) lines including whitespace and comments")

    def tidy(path):
        return subprocess.run(["clang-tidy", "-p", str(build), f"--config={config}", "--quiet", str(path)],
                              capture_output=True, text=True).stdout

    with ThreadPoolExecutor(max_workers=2) as pool:
        for out in pool.map(tidy, files):
            current = None
            for line in out.splitlines():
                m = warning.match(line)
                if m:
                    current = (str(pathlib.Path(m.group(1)).resolve().relative_to(root)), m.group(2))
                    continue
                n = lines.search(line)
                if n and current:
                    found[current] = int(n.group(1))
                    current = None
    return found


def read_allowlist(path=ALLOWLIST):
    allowed = {}
    for raw in path.read_text().splitlines():
        line = raw.split("#")[0].strip()
        if line:
            file, function, count = line.split()
            allowed[(file, function)] = int(count)
    return allowed


def judge(found, allowed):
    """The complaints: a function over the threshold that is not listed or
    grew past its listed size, and a listed one no longer over it."""
    complaints = []
    for key, n in sorted(found.items()):
        if key not in allowed:
            complaints.append(f"{key[0]}: {key[1]} is {n} lines, over {THRESHOLD}: split it")
        elif n > allowed[key]:
            complaints.append(f"{key[0]}: {key[1]} grew to {n} lines (listed at {allowed[key]}): split it")
    for key in sorted(set(allowed) - set(found)):
        complaints.append(f"{key[0]}: {key[1]} is no longer over {THRESHOLD} lines: remove it from "
                          f"{ALLOWLIST.name}")
    return complaints


def check_function_size(root, build):
    root = pathlib.Path(root).resolve()
    candidates = [p for p in sources(root, (".cpp",)) if long_blocks(p.read_text(errors="replace"))]
    found = offenders(root, build, candidates)
    complaints = judge(found, read_allowlist())
    for c in complaints:
        print(c)
    print(f"function-size: {len(candidates)} candidate files, {len(found)} functions over {THRESHOLD} lines, "
          f"{len(complaints)} complaints")
    return 1 if complaints else 0


def self_test():
    body = "\n".join(["  x += 1;"] * (THRESHOLD + 5))
    long_function = f"namespace a {{\nint F() {{\n{body}\n}}\n}}  // namespace a\n"
    short_in_long_namespace = "namespace a {\n" + "int G() { return 1; }\n" * 200 + "}\n"
    braces_in_literals = 'int H() {\n  const char* s = "}}}";\n  char c = \'{\';\n  // }\n  return 0;\n}\n'
    checks = [
        long_blocks(long_function),
        not long_blocks(short_in_long_namespace),
        not long_blocks(braces_in_literals),
        long_blocks("int F() {\n"),  # unmatched: a candidate
    ]
    allowed = {("a.cpp", "F"): 130, ("b.cpp", "G"): 150}
    complaints = judge({("a.cpp", "F"): 140, ("c.cpp", "H"): 121}, allowed)
    checks.append(len(complaints) == 3 and "grew" in complaints[0] and "c.cpp" in complaints[1]
                  and "no longer" in complaints[2])
    if not all(checks):
        print("self-test failed:", checks, complaints)
        return 1
    print("self-test: the scan finds the long function, skips namespaces and literals; "
          "the allowlist rule makes its 3 complaints")
    return 0


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    if len(sys.argv) == 3 and sys.argv[1] == "format":
        return check_format(pathlib.Path(sys.argv[2]).resolve())
    if len(sys.argv) == 4 and sys.argv[1] == "function-size":
        return check_function_size(sys.argv[2], sys.argv[3])
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main())
