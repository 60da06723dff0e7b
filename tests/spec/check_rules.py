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
    their text or in a file name) that the spec does not define;
  * the rule-classes table of section 12.2 does not list every rule exactly
    once with a class of section 12.1, or a check in libsvdag/src reports a
    rule with another class than the table's (every `svdag_fail` call, and
    wrappers of it, that names the class and the rule literally).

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


TABLE_ANCHOR = re.compile(r"<!-- table: ([\w-]+) -->")


def parse_table(spec_text, name):
    """The rows (lists of cells, header and separator left out) of the
    table anchored `<!-- table: NAME -->`, or None."""
    lines = spec_text.splitlines()
    for i, line in enumerate(lines):
        m = TABLE_ANCHOR.match(line.strip())
        if not m or m.group(1) != name:
            continue
        rows = []
        for row in lines[i + 1:]:
            if not row.startswith("|"):
                if rows:
                    break
                continue
            rows.append([c.strip() for c in row.strip().strip("|").split("|")])
        return rows[2:]
    return None


def error_classes(spec_text):
    """Section 12.1: class id -> class name."""
    rows = parse_table(spec_text, "errors") or []
    return {row[1].strip("`"): row[0] for row in rows if len(row) >= 2}


CHECKED = ("open", "stream", "section", "-")


def rule_classes(spec_text):
    """Section 12.2: rule id -> (class id or '-', when it is checked)."""
    rows = parse_table(spec_text, "rule-classes") or []
    return {row[0]: (row[1], row[2]) for row in rows if len(row) >= 3}


# svdag_result codes that are not a verdict on the file: never in the table.
NOT_VERDICTS = {"ok", "invalid_argument", "out_of_memory", "io", "not_available", "not_found",
                "no_attributes"}
STRING = re.compile(r'"([A-Z]+-\d{3})"')


def call_arguments(text, start):
    """The top-level comma-separated arguments of the call whose '(' is at
    text[start], and the index after its ')'."""
    depth, args, current, i, quote = 0, [], "", start, None
    while i < len(text):
        c = text[i]
        if quote:
            current += c
            if c == "\\":
                current += text[i + 1]
                i += 1
            elif c == quote:
                quote = None
        elif c in "\"'":
            quote = c
            current += c
        elif c == "(":
            depth += 1
            if depth > 1:
                current += c
        elif c == ")":
            depth -= 1
            if depth == 0:
                args.append(current.strip())
                return args, i + 1
            current += c
        elif c == "," and depth == 1:
            args.append(current.strip())
            current = ""
        else:
            current += c
        i += 1
    return args, i


def failure_sites(sources):
    """(file, line, class id, rule id) of every svdag_fail in `sources`
    (name -> text) that names a class and a rule literally, following
    wrappers that pass a fixed class and a rule parameter through."""
    sites, wrappers = [], {}
    function = re.compile(r"static\s+svdag_result\s+(\w+)\s*\(([^)]*)\)\s*\{")
    for name, text in sources.items():
        for m in function.finditer(text):
            params = [p.strip().split()[-1].lstrip("*") for p in m.group(2).split(",") if p.strip()]
            body_end = text.find("\n}", m.end())
            body = text[m.end():body_end]
            call = body.find("svdag_fail(")
            if call < 0:
                continue
            args, _ = call_arguments(body, call + len("svdag_fail"))
            if len(args) > 2 and args[1].startswith("SVDAG_ERR_") and args[2] in params:
                wrappers[m.group(1)] = args[1]
    callees = ["svdag_fail"] + sorted(wrappers)
    pattern = re.compile(r"\b(%s)\(" % "|".join(callees))
    for name, text in sources.items():
        for m in pattern.finditer(text):
            args, _ = call_arguments(text, m.end() - 1)
            line = text.count("\n", 0, m.start()) + 1
            if m.group(1) == "svdag_fail":
                if len(args) < 3 or not args[1].startswith("SVDAG_ERR_"):
                    continue
                code, rule_args = args[1], [args[2]]
            else:
                code, rule_args = wrappers[m.group(1)], args
            klass = code[len("SVDAG_ERR_"):].lower()
            for rule_id in STRING.findall(" ".join(rule_args)):
                sites.append((name, line, klass, rule_id))
    return sites


def check_classes(spec_text, rules, sources):
    """Problems with table 12.2 and with the classes the reference reports."""
    problems = []
    classes = error_classes(spec_text)
    table = rule_classes(spec_text)
    if not classes:
        problems.append("the spec has no 'errors' table (section 12.1)")
    if not table:
        problems.append("the spec has no 'rule-classes' table (section 12.2)")
        return problems
    for rule_id in sorted(rules):
        if rule_id not in table:
            problems.append(f"[{rule_id}] has no row in the rule-classes table")
    for rule_id, (klass, checked) in sorted(table.items()):
        if rule_id not in rules:
            problems.append(f"the rule-classes table lists [{rule_id}], which the spec does not define")
            continue
        if klass != "-" and klass not in classes:
            problems.append(f"[{rule_id}]: class '{klass}' is not a class id of section 12.1")
        if checked not in CHECKED or (klass == "-") != (checked == "-"):
            problems.append(f"[{rule_id}]: 'checked' is '{checked}' for class '{klass}'")
        if rules[rule_id].writer and klass != "-":
            problems.append(f"[{rule_id}] is a writer rule but has the class '{klass}'")
    for name, line, klass, rule_id in failure_sites(sources):
        if klass in NOT_VERDICTS or rule_id not in table:
            continue
        if table[rule_id][0] != klass:
            problems.append(f"{IMPLEMENTATION}/{name}:{line}: reports [{rule_id}] as '{klass}', "
                            f"the spec's class is '{table[rule_id][0]}'")
    return problems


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

    sources = {name: read(os.path.join(implementation, name)) for name in names
               if name.endswith((".c", ".h"))}
    class_problems = check_classes(spec_text, rules, sources)
    if class_problems:
        failed = True
        print(f"{len(class_problems)} problem(s) with the error classes (spec section 12.2):")
        for line in class_problems:
            print("  " + line)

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
