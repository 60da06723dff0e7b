#!/usr/bin/python3
"""Checks that every MUST rule of the spec has a conformance vector
(Python standard library only).

    check_coverage.py --root REPO --vectors DIR [--strict] [--list]

A rule is covered when a vector in DIR/index.json names it in its `rules`
(negative vectors name the rule they break, positive ones the rules their
answers depend on). Rules that no decoder vector can exercise (writer-only
rules, bounds on a reader's memory) are listed with the reason in
conformance/rules_without_vectors.md; every other MUST rule needs a vector.
A rule of a spec section whose vectors this build could not generate (a
colour codec not implemented yet: index.json `not_generated`) is reported
as not generated; that fails only with --strict.

Exit status: 0 pass, 1 a MUST rule without a vector (or a stale entry in
the exemption list), 2 usage or I/O error.
"""

import argparse
import json
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
EXEMPTIONS = os.path.join(HERE, "rules_without_vectors.md")
EXEMPTION_ROW = re.compile(r"^\|\s*\[?([A-Z]+-\d{3})\]?\s*\|\s*(.+?)\s*\|\s*$")
HEADING = re.compile(r"^(#{2,4})\s+(.*)$")


def load_spec_rules(root):
    sys.path.insert(0, os.path.join(root, "tests", "spec"))
    import check_rules  # the spec's own rule parser, so both agree on what a rule is
    path = os.path.join(root, "spec", "svdag-format.md")
    with open(path, encoding="utf-8") as f:
        text = f.read()
    rules, _ = check_rules.parse_rules(text)
    # The heading each rule is defined under, for the not-generated report.
    headings, current = {}, ""
    for number, line in enumerate(text.splitlines(), 1):
        m = HEADING.match(line)
        if m:
            current = m.group(2)
        headings[number] = current
    return rules, {r.id: headings.get(r.line, "") for r in rules.values()}


def load_exemptions():
    exemptions = {}
    with open(EXEMPTIONS, encoding="utf-8") as f:
        for line in f:
            m = EXEMPTION_ROW.match(line.strip())
            if m and m.group(1) != "rule":
                exemptions[m.group(1)] = m.group(2)
    return exemptions


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", required=True, help="repository root")
    parser.add_argument("--vectors", required=True, help="the generated vector directory")
    parser.add_argument("--strict", action="store_true", help="fail on rules whose vectors were not generated")
    parser.add_argument("--list", action="store_true", help="print every MUST rule and its vectors")
    args = parser.parse_args()
    try:
        rules, headings = load_spec_rules(os.path.abspath(args.root))
        exemptions = load_exemptions()
        with open(os.path.join(args.vectors, "index.json")) as f:
            index = json.load(f)
    except (OSError, ValueError, ImportError) as e:
        print("check_coverage: %s" % e, file=sys.stderr)
        return 2

    vectors_of = {}
    for v in index["vectors"]:
        for rule in v["rules"]:
            vectors_of.setdefault(rule, []).append(v["name"])
    not_generated = index.get("not_generated", [])

    must = [r for r in sorted(rules.values(), key=lambda r: r.line) if r.must]
    failed = False
    uncovered, skipped_generation = [], []
    for rule in must:
        if rule.id in vectors_of or rule.id in exemptions:
            continue
        # A section about something not generated (e.g. "9.3 fixed-ia colour stream").
        heading = headings.get(rule.id, "").lower()
        excuse = next((n for n in not_generated
                       if n["what"].split(" ")[-1].lower() in heading and n["what"].startswith("codec")), None)
        if excuse:
            skipped_generation.append((rule, excuse))
        else:
            uncovered.append(rule)

    stale = []
    for rule_id, reason in sorted(exemptions.items()):
        if rule_id not in rules:
            stale.append("%s is listed in rules_without_vectors.md but the spec does not define it" % rule_id)
        elif not rules[rule_id].must:
            stale.append("%s is listed in rules_without_vectors.md but has no MUST" % rule_id)
        elif rule_id in vectors_of:
            print("note: [%s] is exempted but has vectors too: %s" % (rule_id, ", ".join(vectors_of[rule_id][:3])))

    if args.list:
        for rule in must:
            if rule.id in vectors_of:
                where = "%d vector(s), e.g. %s" % (len(vectors_of[rule.id]), vectors_of[rule.id][0])
            elif rule.id in exemptions:
                where = "no vector: " + exemptions[rule.id]
            else:
                where = "-"
            print("[%s] %s %s" % (rule.id, "writer" if rule.writer else "reader", where))

    if uncovered:
        failed = True
        print("%d MUST rule(s) without a conformance vector (add one to generate.py, or list the rule "
              "with a reason in conformance/rules_without_vectors.md):" % len(uncovered))
        for rule in uncovered:
            print("  [%s] (spec line %d) %s" % (rule.id, rule.line, rule.summary()))
    if skipped_generation:
        print("%d MUST rule(s) whose vectors were not generated in this build:" % len(skipped_generation))
        for rule, excuse in skipped_generation:
            print("  [%s] %s: %s" % (rule.id, excuse["what"], excuse["reason"]))
        if args.strict:
            failed = True
    if stale:
        failed = True
        for line in stale:
            print("stale exemption: " + line)
    covered = sum(1 for r in must if r.id in vectors_of)
    print("%d MUST rules: %d with vectors, %d exempted with a reason, %d not generated, %d uncovered: %s" % (
        len(must), covered, sum(1 for r in must if r.id in exemptions and r.id not in vectors_of),
        len(skipped_generation), len(uncovered), "FAIL" if failed else "ok"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
