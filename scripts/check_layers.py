#!/usr/bin/env python3
"""Check that the project's folders depend only downward.

The layers, lowest first (README "Layout"):

  0  libsvdag, shaders          the format library and the GLSL decoder headers
  1  converters/*, gpu          use libsvdag's public header only
  2  tools, bindings, conformance
  3  bench, tests, fuzz         sit on top of everything

A folder may use its own layer's code only inside itself (converters/mesh may
use converters/vox: both are converters) and any lower layer's public parts.
What is checked, from the CMake file API of a configured build folder (the
build registers the query; see the top-level CMakeLists.txt) and from the
sources themselves:

  sources    every source file a target compiles lies in the target's own
             folder or in the build folder (generated): no folder compiles
             another folder's sources;
  links      every target a target depends on belongs to its own folder or a
             lower layer;
  includes   every include directory of the tree lies in the target's own
             folder or in a lower layer, and a lower layer's private folders
             (libsvdag/src) are used by nothing outside it but tests;
  quotes     no `#include "..."` in C, C++ or GLSL sources climbs out of its
             folder with "../" into a folder of a layer above or beside it.

usage: check_layers.py --build DIR [--root DIR] [--json]
Exit status 0 when every dependency points down, 1 with one line a violation.
"""
import argparse
import json
import os
import re
import sys

LAYERS = {
    "libsvdag": 0, "shaders": 0,
    "converters": 1, "gpu": 1,
    "tools": 2, "bindings": 2, "conformance": 2,
    "bench": 3, "tests": 3, "fuzz": 3,
}
# Private folders: only their own unit and the test layer may include them.
PRIVATE = {"libsvdag/src": {"libsvdag", "tests"}}
SOURCE_SUFFIXES = (".c", ".h", ".cpp", ".hpp", ".cc", ".glsl", ".comp",
                   ".vert", ".frag", ".inl")


def unit_of(rel):
    """The unit a path relative to the root belongs to: a top folder, or
    converters/<name> (the converters are separate units of one layer)."""
    parts = rel.split("/")
    if not parts or parts[0] not in LAYERS:
        return None
    if parts[0] == "converters" and len(parts) > 1:
        return "converters/" + parts[1]
    return parts[0]


def layer_of(unit):
    return LAYERS[unit.split("/")[0]]


def may_use(user, used):
    """Whether `user` may depend on `used`: itself, or a lower layer."""
    return user == used or layer_of(used) < layer_of(user) or (
        # One converter may build on another (the mesh importer reads the
        # vox palette loader): same folder, same concern.
        user.startswith("converters/") and used.startswith("converters/"))


def relative(path, root):
    path = os.path.realpath(path)
    if path == root or path.startswith(root + os.sep):
        return os.path.relpath(path, root).replace(os.sep, "/")
    return None


def load_codemodel(build):
    reply = os.path.join(build, ".cmake", "api", "v1", "reply")
    if not os.path.isdir(reply):
        sys.exit(f"check_layers: no CMake file API reply in {reply}: "
                 "configure the build folder again (the top-level "
                 "CMakeLists.txt registers the codemodel query)")
    index = sorted(f for f in os.listdir(reply) if f.startswith("index-"))[-1]
    with open(os.path.join(reply, index)) as f:
        objects = json.load(f)["objects"]
    model_file = next(o["jsonFile"] for o in objects if o["kind"] == "codemodel")
    with open(os.path.join(reply, model_file)) as f:
        model = json.load(f)
    source_root = os.path.realpath(model["paths"]["source"])
    targets = {}
    for t in model["configurations"][0]["targets"]:
        with open(os.path.join(reply, t["jsonFile"])) as f:
            targets[t["id"]] = json.load(f)
    return source_root, targets


def check_targets(root, build, targets):
    problems = []
    build_real = os.path.realpath(build)
    unit_by_id = {}
    for tid, t in targets.items():
        unit_by_id[tid] = unit_of(t["paths"]["source"].replace(os.sep, "/"))
    for tid, t in targets.items():
        unit = unit_by_id[tid]
        if unit is None:
            continue  # the top-level folder's own targets (none today)
        name = t["name"]
        for s in t.get("sources", []):
            path = s["path"]
            full = path if os.path.isabs(path) else os.path.join(root, path)
            full = os.path.realpath(full)
            if full.startswith(build_real + os.sep):
                continue  # generated into the build folder
            rel = relative(full, root)
            if rel is None:
                continue  # a dependency's file outside the tree
            owner = unit_of(rel)
            if owner is not None and owner != unit:
                problems.append(f"sources: {name} ({unit}) compiles {rel} "
                                f"of {owner}")
        for dep in t.get("dependencies", []):
            used = unit_by_id.get(dep["id"])
            if used is not None and not may_use(unit, used):
                problems.append(f"links: {name} ({unit}) depends on "
                                f"{targets[dep['id']]['name']} ({used})")
        for group in t.get("compileGroups", []):
            for inc in group.get("includes", []):
                rel = relative(inc["path"], root)
                if rel is None or os.path.realpath(inc["path"]).startswith(
                        build_real + os.sep):
                    continue
                owner = unit_of(rel)
                if owner is None:
                    continue
                for private, allowed in PRIVATE.items():
                    if (rel == private or rel.startswith(private + "/")) and \
                            unit.split("/")[0] not in allowed:
                        problems.append(f"includes: {name} ({unit}) includes "
                                        f"the private folder {rel}")
                if not may_use(unit, owner):
                    problems.append(f"includes: {name} ({unit}) includes "
                                    f"{rel} of {owner}")
    return problems


QUOTED = re.compile(r'^\s*#\s*include\s*"([^"]+)"', re.M)


def check_quoted_includes(root):
    problems = []
    for top in LAYERS:
        for dirpath, dirnames, filenames in os.walk(os.path.join(root, top)):
            dirnames[:] = [d for d in dirnames
                           if d not in ("node_modules", "corpus", "dist")]
            for fn in filenames:
                if not fn.endswith(SOURCE_SUFFIXES):
                    continue
                path = os.path.join(dirpath, fn)
                rel_file = relative(path, root)
                unit = unit_of(rel_file)
                try:
                    with open(path, encoding="utf-8", errors="replace") as f:
                        text = f.read()
                except OSError:
                    continue
                for m in QUOTED.finditer(text):
                    target = os.path.normpath(os.path.join(dirpath, m.group(1)))
                    rel = relative(target, root)
                    if rel is None or not m.group(1).startswith(".."):
                        continue
                    owner = unit_of(rel)
                    if owner is not None and not may_use(unit, owner):
                        line = text.count("\n", 0, m.start()) + 1
                        problems.append(f"quotes: {rel_file}:{line} includes "
                                        f"{rel} of {owner}")
    return problems


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", required=True, help="a configured build folder")
    ap.add_argument("--root", help="the source tree (default: the build's)")
    ap.add_argument("--json", action="store_true", help="print a JSON list")
    args = ap.parse_args()
    source_root, targets = load_codemodel(args.build)
    root = os.path.realpath(args.root or source_root)
    problems = check_targets(root, args.build, targets) + \
        check_quoted_includes(root)
    if args.json:
        print(json.dumps({"targets": len(targets), "violations": problems},
                         indent=2))
    else:
        for p in problems:
            print(p)
        print(f"check_layers: {len(targets)} targets, "
              f"{len(problems)} dependencies pointing up or sideways")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
