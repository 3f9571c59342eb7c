#!/usr/bin/env python3
"""The layering law of docs/ARCHITECTURE.md, checked on the sources' #includes.

Each project folder may include only the folders its rule names; a quoted
include of a project header outside them is reported as FILE:LINE with the
rule it breaks, and the check fails. System and third-party headers (<...>)
and generated protobuf headers ("articula/*.pb.h", "foxglove/*.pb.h") are
not project folders and are allowed wherever protobuf is.

Usage: check_layering.py SOURCE_ROOT
       check_layering.py --self-test   (a tree with known breaks is caught)
"""
import pathlib
import re
import sys

# Folder (prefix of the including file's path) -> prefixes it may include.
# The first matching folder rule applies (most specific first).
GENERATED = ("articula/", "foxglove/")
RULES = [
    ("proto/", ()),
    ("pipeline/core/", ("pipeline/core/",)),
    ("pipeline/", ("pipeline/",) + GENERATED),
    ("drivers/sim/", ("drivers/", "pipeline/core/", "pipeline/io/", "pipeline/sim/")),
    ("drivers/", ("drivers/", "pipeline/core/", "pipeline/io/")),
    ("daemon/", ("daemon/", "drivers/", "pipeline/") + GENERATED),
    ("clients/", ("clients/", "pipeline/") + GENERATED),
    ("bench/", ("bench/", "pipeline/", "drivers/", "daemon/", "clients/stream/", "tests/support/") + GENERATED),
    ("tests/", None),  # everything
]
PROJECT = ("proto/", "pipeline/", "drivers/", "daemon/", "clients/", "tests/", "bench/") + GENERATED
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')
SOURCES = (".h", ".hpp", ".cc", ".cpp", ".h.in")


def rule_for(path):
    for folder, allowed in RULES:
        if path.startswith(folder):
            return folder, allowed
    return None, None


def main(root):
    root = pathlib.Path(root)
    errors = []
    checked = 0
    for top in ("proto", "pipeline", "drivers", "daemon", "clients", "tests", "bench"):
        for f in sorted((root / top).rglob("*")):
            if not f.is_file() or not f.name.endswith(SOURCES):
                continue
            rel = f.relative_to(root).as_posix()
            folder, allowed = rule_for(rel)
            if allowed is None:
                continue
            checked += 1
            for n, line in enumerate(f.read_text(errors="replace").splitlines(), 1):
                m = INCLUDE.match(line)
                if not m:
                    continue
                target = m.group(1)
                if not target.startswith(PROJECT):
                    continue  # a header beside the file, or a generated one of CMake's
                if not target.startswith(allowed):
                    may = ", ".join(allowed) if allowed else "nothing of the project"
                    errors.append(f"{rel}:{n}: {folder} may include {may}; not \"{target}\"")
    for e in errors:
        print(e)
    print(f"layering: {checked} files checked, {len(errors)} includes break the law", file=sys.stderr)
    return 1 if errors else 0


def self_test():
    import contextlib
    import io
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        tree = {
            "pipeline/sync/a.h": '#include "pipeline/core/status.h"\n#include "daemon/ring.h"\n',
            "pipeline/core/b.h": '#include "pipeline/io/x.h"\n',
            "drivers/replay/c.cc": '#include "pipeline/sync/group.h"\n#include "pipeline/io/session.h"\n',
            "clients/cli/d.cc": '#include <vector>\n#include "drivers/frame_source.h"\n',
            "bench/e.cc": '#include "clients/cli/job.h"\n',
            "daemon/f.cc": '#include "drivers/open_source.h"\n#include "articula/stream.pb.h"\n',
        }
        for rel, text in tree.items():
            path = pathlib.Path(d) / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            code = main(d)
        found = sorted(line.split(":")[0] + ":" + line.split(":")[1] for line in out.getvalue().splitlines())
        want = ["bench/e.cc:1", "clients/cli/d.cc:2", "drivers/replay/c.cc:1", "pipeline/core/b.h:1",
                "pipeline/sync/a.h:2"]
        if code != 1 or found != want:
            print(f"self-test failed: exit {code}, reported {found}, expected {want}")
            return 1
    print("self-test: every planted break reported, nothing else")
    return 0


if __name__ == "__main__":
    if sys.argv[1:] == ["--self-test"]:
        sys.exit(self_test())
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
