#!/usr/bin/env python3
"""Every CTest test is named <area>.<what it checks> (tests/README.md): an
area of the table in tests/README.md, then one or more dot-separated words
of lowercase letters, digits and underscores.

  check_test_names.py --readme tests/README.md --ctest ctest --build DIR
      the tests registered in the build folder DIR (ctest -N)
  check_test_names.py --readme tests/README.md --names FILE
      the names in FILE, one a line ('-': standard input)
  check_test_names.py --readme tests/README.md --self-test
      the check itself: it accepts good names and refuses each kind of bad one

Exits 1 and lists the names that break the scheme."""
import argparse
import re
import subprocess
import sys

WORDS = r"[a-z0-9_]+(\.[a-z0-9_]+)*"


def areas_of(readme):
    """The areas: the first cell, in backquotes, of each row of the table
    under the heading "## Areas"."""
    found, inside = [], False
    with open(readme, encoding="utf-8") as f:
        for line in f:
            if line.startswith("## "):
                inside = line.strip() == "## Areas"
                continue
            match = re.match(r"\|\s*`([a-z0-9_]+)`\s*\|", line) if inside else None
            if match:
                found.append(match.group(1))
    return found


def broken(names, areas):
    """(name, why) for every name that breaks the scheme."""
    out = []
    for name in names:
        area, _, rest = name.partition(".")
        if area not in areas:
            out.append((name, f"'{area}' is not an area of tests/README.md"))
        elif not re.fullmatch(WORDS, rest):
            out.append((name, "after the area: words of a-z, 0-9 and _, separated by dots"))
    return out


def ctest_names(ctest, build):
    listing = subprocess.run([ctest, "-N"], cwd=build, check=True, capture_output=True,
                             text=True).stdout
    return [m.group(1) for m in re.finditer(r"^\s*Test\s+#\d+:\s+(\S+)", listing, re.M)]


def self_test(areas):
    good = ["unit.malformed.truncated_header", "gpu.c.header_matches_libsvdag_on_random_scenes",
            "fuzz.reader.regressions", "cli.scripting", "sg.vulkan.glsl_environment_term_matches_c"]
    bad = ["test_transport.damaged_transport_bytes_fail_cleanly",  # no area
           "cli_scripting",                                       # no dot
           "unit",                                                # nothing checked
           "unit.Builder",                                        # capital
           "unit..builder",                                       # empty word
           "unit.builder.",                                       # trailing dot
           "nosuch.area",                                         # unknown area
           "mesh.cli-voxelize"]                                   # dash
    failures = [n for n, _ in broken(good, areas)]
    failures += [n for n in bad if not broken([n], areas)]
    for name in failures:
        print(f"self-test: the check is wrong about {name}", file=sys.stderr)
    if len(areas) < 5:
        print(f"self-test: only {len(areas)} areas read from the README", file=sys.stderr)
        return 1
    return 1 if failures else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--readme", required=True)
    ap.add_argument("--ctest", default="ctest")
    ap.add_argument("--build")
    ap.add_argument("--names")
    ap.add_argument("--self-test", action="store_true")
    args = ap.parse_args()
    areas = areas_of(args.readme)
    if args.self_test:
        return self_test(areas)
    if args.names:
        stream = sys.stdin if args.names == "-" else open(args.names, encoding="utf-8")
        names = [line.strip() for line in stream if line.strip()]
    elif args.build:
        names = ctest_names(args.ctest, args.build)
    else:
        ap.error("--build, --names or --self-test")
    bad = broken(names, areas)
    for name, why in bad:
        print(f"{name}: {why}")
    if bad:
        print(f"{len(bad)} of {len(names)} test names break the scheme of {args.readme}")
        return 1
    print(f"{len(names)} test names follow the scheme ({len(areas)} areas)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
