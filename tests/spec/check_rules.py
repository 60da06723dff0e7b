#!/usr/bin/python3
"""Rule coverage of spec/svdag-format.md (Python standard library only).

A rule is defined by a bullet that starts with its id: `- [GEOM-020] ...`;
`(writer)` right after the id marks a rule that binds writers only. This
check fails when

  * a rule id is defined twice, or the spec refers to an id it never defines;
  * a rule whose text says MUST (or MUST NOT) is not cited in the reference
    implementation: libsvdag/src for reader rules, the writer side
    (writer.c, builder.c, dag_build.c, builder_internal.h) for writer rules;
  * code, tools, tests, vectors or documents outside spec/ cite an id (in
    their text or in a file name) that the spec does not define.

It prints every uncovered and every undefined id. Exit status: 0 pass,
1 fail, 2 usage or I/O error.

    check_rules.py --root REPO [--list]
"""

import argparse
import os
import re
import sys

SPEC = os.path.join("spec", "svdag-format.md")
IMPLEMENTATION = os.path.join("libsvdag", "src")
WRITER_FILES = ("writer.c", "builder.c", "dag_build.c", "builder_internal.h")
# Where ids may be cited; each must exist in the spec.
CITING_TREES = ("libsvdag", "tools", "converters", "bindings", "conformance", "fuzz",
                "shaders", "tests", "bench", "scripts")
# errata.md is left out: it names retired ids on purpose.
CITING_FILES = ("README.md", os.path.join("spec", "rationale.md"), os.path.join("spec", "README.md"))
TEXT_SUFFIXES = (".c", ".h", ".cc", ".cpp", ".hpp", ".py", ".pyi", ".sh", ".glsl", ".comp",
                 ".frag", ".vert", ".txt", ".cmake", ".md", ".json", ".toml")
SKIP_DIRS = {".git", ".venv", "__pycache__", "node_modules"}

DEFINITION = re.compile(r"^\s*[-*]\s+\[([A-Z]+-\d{3})\](\s*\(writer\))?")
REFERENCE = re.compile(r"\[([A-Z]+-\d{3})\]")
MUST = re.compile(r"\bMUST\b")


class Rule:
    def __init__(self, rule_id, writer, line):
        self.id = rule_id
        self.writer = writer
        self.line = line
        self.text = []

    @property
    def must(self):
        return bool(MUST.search(" ".join(self.text)))

    def summary(self, width=70):
        text = " ".join(" ".join(self.text).split())
        text = DEFINITION.sub("", text).strip()
        return text if len(text) <= width else text[: width - 3] + "..."


def parse_rules(spec_text):
    """Returns (rules by id, duplicate definitions as (id, line))."""
    rules, duplicates = {}, []
    current = None
    in_code = False
    for number, line in enumerate(spec_text.splitlines(), 1):
        if line.startswith("```"):
            in_code = not in_code
            current = None
            continue
        if in_code:
            continue
        match = DEFINITION.match(line)
        if match:
            rule_id = match.group(1)
            current = Rule(rule_id, bool(match.group(2)), number)
            current.text.append(line)
            if rule_id in rules:
                duplicates.append((rule_id, number))
            else:
                rules[rule_id] = current
            continue
        # A rule's text runs on over indented lines until a blank line,
        # the next bullet or anything unindented.
        if current and line.startswith("  ") and line.strip():
            current.text.append(line)
        else:
            current = None
    return rules, duplicates


def read(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        return f.read()


def citations(text, pattern):
    return {m.group(0) for m in pattern.finditer(text)}


def walk_text_files(root, relative):
    top = os.path.join(root, relative)
    if os.path.isfile(top):
        yield relative
        return
    for directory, dirs, files in os.walk(top):
        dirs[:] = sorted(d for d in dirs
                         if d not in SKIP_DIRS and not d.startswith("build"))
        for name in sorted(files):
            yield os.path.relpath(os.path.join(directory, name), root)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", required=True, help="repository root")
    parser.add_argument("--list", action="store_true", help="print every rule and where it is cited")
    args = parser.parse_args()
    root = os.path.abspath(args.root)
    try:
        spec_text = read(os.path.join(root, SPEC))
    except OSError as e:
        print(f"check_rules: cannot read the spec: {e}", file=sys.stderr)
        return 2

    rules, duplicates = parse_rules(spec_text)
    failed = False
    if not rules:
        print(f"check_rules: no rule definitions found in {SPEC}")
        return 1
    for rule_id, line in duplicates:
        print(f"{SPEC}:{line}: [{rule_id}] is defined again (first at line {rules[rule_id].line})")
        failed = True
    for number, line in enumerate(spec_text.splitlines(), 1):
        for rule_id in citations(line, REFERENCE):
            rule_id = rule_id.strip("[]")
            if rule_id not in rules:
                print(f"{SPEC}:{number}: refers to [{rule_id}], which the spec does not define")
                failed = True

    prefixes = sorted({r.split("-")[0] for r in rules})
    cited_id = re.compile(r"\b(?:%s)-\d{3}\b" % "|".join(prefixes))

    implementation = os.path.join(root, IMPLEMENTATION)
    cited_anywhere, cited_by_writer = {}, set()
    try:
        names = sorted(os.listdir(implementation))
    except OSError as e:
        print(f"check_rules: cannot list {IMPLEMENTATION}: {e}", file=sys.stderr)
        return 2
    for name in names:
        if not name.endswith((".c", ".h")):
            continue
        found = citations(read(os.path.join(implementation, name)), cited_id)
        for rule_id in found:
            cited_anywhere.setdefault(rule_id, []).append(name)
        if name in WRITER_FILES:
            cited_by_writer |= found

    uncovered = []
    for rule in sorted(rules.values(), key=lambda r: r.line):
        if not rule.must:
            continue
        covered = rule.id in cited_by_writer if rule.writer else rule.id in cited_anywhere
        if not covered:
            uncovered.append(rule)
    if uncovered:
        failed = True
        print(f"{len(uncovered)} MUST rule(s) not cited in {IMPLEMENTATION}"
              " (writer rules: in " + ", ".join(WRITER_FILES) + "):")
        for rule in uncovered:
            side = "writer" if rule.writer else "reader"
            print(f"  [{rule.id}] ({side}, spec line {rule.line}) {rule.summary()}")

    undefined = []
    for tree in CITING_TREES + CITING_FILES:
        if not os.path.exists(os.path.join(root, tree)):
            continue
        for relative in walk_text_files(root, tree):
            for rule_id in citations(relative, cited_id):
                if rule_id not in rules:
                    undefined.append((relative, 0, rule_id))
            if not relative.endswith(TEXT_SUFFIXES):
                continue
            try:
                text = read(os.path.join(root, relative))
            except OSError:
                continue
            for number, line in enumerate(text.splitlines(), 1):
                for rule_id in citations(line, cited_id):
                    if rule_id not in rules:
                        undefined.append((relative, number, rule_id))
    if undefined:
        failed = True
        print(f"{len(undefined)} citation(s) of ids the spec does not define:")
        for relative, number, rule_id in undefined:
            where = f"{relative}:{number}" if number else f"{relative} (file name)"
            print(f"  {where}: {rule_id}")

    if args.list:
        for rule in sorted(rules.values(), key=lambda r: r.line):
            kind = ("MUST" if rule.must else "-").ljust(4)
            side = "writer" if rule.writer else "reader"
            where = ", ".join(sorted(set(cited_anywhere.get(rule.id, [])))) or "-"
            print(f"[{rule.id}] {kind} {side:6} {where}")

    must_count = sum(1 for r in rules.values() if r.must)
    print(f"{len(rules)} rules ({must_count} with MUST), {len(uncovered)} uncovered, "
          f"{len(undefined)} undefined citation(s): {'FAIL' if failed else 'ok'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
