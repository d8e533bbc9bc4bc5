#!/usr/bin/env python3
"""Checks that every library layer includes only itself and the layers its CMake target depends on.

    python3 scripts/check_layers.py [ROOT]     exit 1 and one line per violation, else a summary
    python3 scripts/check_layers.py --self-test

A layer is a folder symfm6d/<layer>/ whose CMakeLists.txt declares
`symfm6d_add_library(symfm6d_<layer> ... DEPS ...)`. A file of that layer may include
"symfm6d/<other>/..." only when symfm6d_<other> is the layer itself or among the transitive
DEPS of symfm6d_<layer>. Run by ctest (layer_check) with the system Python; no packages needed.
"""
import pathlib
import re
import sys
import tempfile

LIBRARY = re.compile(r"symfm6d_add_library\(\s*(symfm6d_\w+)(.*?)\)", re.S)
INCLUDE = re.compile(r'^\s*#\s*include\s*"symfm6d/(\w+)/', re.M)


def declared_deps(root):
    """{layer: set of layers it depends on directly} from symfm6d/*/CMakeLists.txt."""
    deps = {}
    for cmake in sorted((root / "symfm6d").glob("*/CMakeLists.txt")):
        for name, body in LIBRARY.findall(cmake.read_text()):
            after = body.split("DEPS", 1)[1] if "DEPS" in body else ""
            layers = {d[len("symfm6d_"):] for d in after.split() if re.fullmatch(r"symfm6d_\w+", d)}
            deps[name[len("symfm6d_"):]] = layers
    return deps


def closure(deps):
    full = {}
    for layer in deps:
        seen, stack = set(), list(deps[layer])
        while stack:
            d = stack.pop()
            if d not in seen:
                seen.add(d)
                stack.extend(deps.get(d, ()))
        full[layer] = seen
    return full


def violations(root):
    deps = declared_deps(root)
    allowed = closure(deps)
    found = []
    for layer in sorted(deps):
        for path in sorted((root / "symfm6d" / layer).rglob("*")):
            if path.suffix not in (".h", ".cc"):
                continue
            text = path.read_text(errors="replace")
            for match in INCLUDE.finditer(text):
                other = match.group(1)
                if other != layer and other not in allowed[layer]:
                    line = text.count("\n", 0, match.start()) + 1
                    found.append(f"{path.relative_to(root)}:{line}: layer '{layer}' includes "
                                 f"'{other}', which symfm6d_{layer} does not depend on "
                                 f"(DEPS: {', '.join(sorted(deps[layer])) or 'none'})")
    return deps, found


def self_test():
    with tempfile.TemporaryDirectory() as tmp:
        root = pathlib.Path(tmp)
        for layer, dep in (("core", ""), ("geometry", "symfm6d_core"), ("io", "symfm6d_geometry")):
            (root / "symfm6d" / layer).mkdir(parents=True)
            (root / "symfm6d" / layer / "CMakeLists.txt").write_text(
                f"symfm6d_add_library(symfm6d_{layer}\n  SOURCES a.cc\n  DEPS {dep} Eigen3::Eigen)\n")
        (root / "symfm6d/io/a.cc").write_text('#include "symfm6d/core/check.h"\n')  # transitive
        (root / "symfm6d/geometry/a.cc").write_text('#include "symfm6d/geometry/a.h"\n')
        _, found = violations(root)
        assert not found, found
        (root / "symfm6d/core/a.h").write_text('// up\n#include "symfm6d/io/a.h"\n')  # upward
        _, found = violations(root)
        assert len(found) == 1 and "symfm6d/core/a.h:2: layer 'core' includes 'io'" in found[0], found
    print("check_layers self-test: a transitive include passes, an upward include is found")


def main(argv):
    if argv[1:] == ["--self-test"]:
        self_test()
        return 0
    root = pathlib.Path(argv[1] if len(argv) > 1 else pathlib.Path(__file__).parent.parent)
    deps, found = violations(root.resolve())
    for line in found:
        print(line)
    if found:
        print(f"check_layers: {len(found)} include(s) outside the declared layer dependencies")
        return 1
    print(f"check_layers: {len(deps)} layers, every include within the declared dependencies")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
