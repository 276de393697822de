#!/usr/bin/env python3
"""Checks that lidarloc's modules depend only downward (docs/design.md, "Layers").

usage: /usr/bin/python3 scripts/check_layers.py [SOURCE_DIR]

Every `#include "lidarloc/<module>/..."` in include/, src/ and the modules' own detail headers is
checked against LAYERS below: a module may include its own headers and those of modules in lower
layers, never a module of its own layer or a higher one. Exits 1 listing every upward or sideways
include (file, line, the include, both layers), 0 when there is none. Standard library only.
"""
import os
import re
import sys

# The layer order, bottom first. This table is the one declaration of it; docs/design.md shows it.
LAYERS = [
    ("data", ["core"]),
    ("building blocks", ["estimation", "search"]),
    ("geometry and 2D grids", ["geometry", "grid2d"]),
    ("point processing", ["filters", "segmentation"]),
    ("sensors, files and cameras", ["io", "sensor", "camera", "eval"]),
    ("systems", ["beacon", "scan2d", "reloc", "odometry", "flange", "bricks", "diagnostics"]),
    ("simulation (opt-in)", ["sim"]),
]

INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]lidarloc/([A-Za-z0-9_]+)/([^">]*)')


def layer_of():
    m = {}
    for i, (_, modules) in enumerate(LAYERS):
        for mod in modules:
            m[mod] = i
    return m


def module_of(path, root):
    rel = os.path.relpath(path, root).split(os.sep)
    return rel[0] if len(rel) > 1 else None


def main():
    src = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), ".."))
    layers = layer_of()
    problems = []
    unknown = set()
    for top in ("include/lidarloc", "src"):
        root = os.path.join(src, top)
        for dirpath, _, files in os.walk(root):
            for f in sorted(files):
                if not f.endswith((".hpp", ".cpp", ".h")):
                    continue
                path = os.path.join(dirpath, f)
                mod = module_of(path, root)
                if mod is None:
                    continue  # umbrella headers (lidarloc/<module>.hpp) and version.hpp
                if mod not in layers:
                    unknown.add(mod)
                    continue
                with open(path, encoding="utf-8") as fh:
                    for n, line in enumerate(fh, 1):
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        dep = m.group(1)
                        if dep == mod:
                            continue
                        if m.group(2).startswith("detail/") and dep != "core":
                            problems.append("%s:%d: %s includes %s, a detail header of module %s" % (
                                os.path.relpath(path, src), n, mod, line.strip().split()[-1], dep))
                            continue
                        if dep not in layers:
                            unknown.add(dep)
                            continue
                        if layers[dep] >= layers[mod]:
                            problems.append("%s:%d: %s includes %s (layer '%s' -> '%s')" % (
                                os.path.relpath(path, src), n, mod, line.strip().split()[-1],
                                LAYERS[layers[mod]][0], LAYERS[layers[dep]][0]))
    for u in sorted(unknown):
        problems.append("module '%s' is in no layer of scripts/check_layers.py" % u)
    for p in problems:
        print(p)
    if problems:
        print("check_layers: %d include(s) against the layer order" % len(problems))
        return 1
    print("check_layers: every include goes downward (%d layers)" % len(LAYERS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
