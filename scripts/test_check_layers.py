#!/usr/bin/env python3
"""The layering check finds what points up: a small tree with a CMake code
model written by hand, once clean and then with one violation of each kind
(sources, links, includes, private includes, quoted includes)."""
import json
import os
import subprocess
import sys
import tempfile

CHECK = os.path.join(os.path.dirname(os.path.abspath(__file__)), "check_layers.py")


def write(path, text=""):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)


def target(name, folder, sources, deps=(), includes=()):
    return {"name": name, "paths": {"source": folder, "build": folder},
            "sources": [{"path": s} for s in sources],
            "dependencies": [{"id": d} for d in deps],
            "compileGroups": [{"includes": [{"path": i} for i in includes]}]}


def make_tree(root, targets):
    write(os.path.join(root, "libsvdag/src/a.c"), '#include "a.h"\n')
    write(os.path.join(root, "tools/main.c"), '#include "../libsvdag/include/svdag.h"\n')
    write(os.path.join(root, "tests/t.c"), '#include "../tools/cli.h"\n')
    build = os.path.join(root, "build")
    reply = os.path.join(build, ".cmake/api/v1/reply")
    entries = []
    for tid, t in targets.items():
        write(os.path.join(reply, f"target-{tid}.json"), json.dumps(t))
        entries.append({"id": tid, "name": t["name"], "jsonFile": f"target-{tid}.json"})
    write(os.path.join(reply, "codemodel-v2-x.json"), json.dumps(
        {"paths": {"source": root, "build": build},
         "configurations": [{"targets": entries}]}))
    write(os.path.join(reply, "index-1.json"), json.dumps(
        {"objects": [{"kind": "codemodel", "jsonFile": "codemodel-v2-x.json"}]}))
    return build


def clean_targets():
    return {
        "lib": target("svdag", "libsvdag", ["libsvdag/src/a.c"],
                      includes=["{root}/libsvdag/include"]),
        "tool": target("svdag_tool", "tools", ["tools/main.c"], deps=["lib"]),
        "test": target("test_x", "tests", ["tests/t.c"], deps=["lib", "tool"]),
    }


def resolve(targets, root):
    text = json.dumps(targets).replace("{root}", root)
    return json.loads(text)


def main():
    failures = []

    def expect(label, targets, kind, extra_file=None):
        code, problems = run_with_root(targets, extra_file)
        if kind is None:
            if code != 0 or problems:
                failures.append(f"{label}: expected clean, got {problems}")
        elif code != 1 or not any(p.startswith(kind + ":") for p in problems):
            failures.append(f"{label}: expected a '{kind}' violation, got {problems}")

    def run_with_root(targets, extra_file):
        with tempfile.TemporaryDirectory() as root:
            root = os.path.realpath(root)
            build = make_tree(root, resolve(targets, root))
            if extra_file:
                write(os.path.join(root, extra_file[0]), extra_file[1])
            out = subprocess.run([sys.executable, CHECK, "--build", build, "--json"],
                                 capture_output=True, text=True)
            return out.returncode, json.loads(out.stdout)["violations"]

    expect("clean tree", clean_targets(), None)

    t = clean_targets()
    t["tool"]["sources"].append({"path": "libsvdag/src/a.c"})
    expect("a tool compiling the library's source", t, "sources")

    t = clean_targets()
    t["lib"]["dependencies"].append({"id": "tool"})
    expect("the library linking the tool", t, "links")

    t = clean_targets()
    t["lib"]["compileGroups"][0]["includes"].append({"path": "{root}/tools"})
    expect("the library including the tool's folder", t, "includes")

    t = clean_targets()
    t["tool"]["compileGroups"][0]["includes"].append({"path": "{root}/libsvdag/src"})
    expect("the tool including the library's private folder", t, "includes")

    expect("a quoted include climbing to the tools", clean_targets(), "quotes",
           ("libsvdag/src/b.c", '#include "../../tools/cli.h"\n'))

    for f in failures:
        print("FAIL", f)
    print(f"test_check_layers: {6 - len(failures)} of 6 cases as expected")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
