#!/usr/bin/python3
"""The per-rule coverage report of the conformance vectors, and the check
that every MUST rule of the spec is exercised (Python standard library
only).

    check_coverage.py --root REPO --vectors DIR [--json OUT] [--html OUT]
                      [--strict] [--list]

For every rule of spec/svdag-format.md the report lists its class (spec
12.2), the positive vectors whose answers depend on it (their `rules`), the
negative vectors whose file breaks it (their `broken` list), how many of
those break it alone, and how many queries all of them ask. It fails when

  * a MUST rule has no vector at all, unless conformance/rules_without_vectors.md
    says why none can exercise it;
  * a MUST rule that a file can break (a class other than `-` in 12.2) has
    no negative vector, unless the same file says why none is possible;
  * an entry of that file is stale (the rule is gone, has no MUST, or has
    the vectors it says cannot exist).

A rule of a spec section whose vectors this build could not generate (a
colour codec left out: index.json `not_generated`) is reported as not
generated; that fails only with --strict.

Exit status: 0 pass, 1 a rule without its vectors (or a stale entry), 2
usage or I/O error.
"""

import argparse
import html
import json
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
EXEMPTIONS = os.path.join(HERE, "rules_without_vectors.md")
EXEMPTION_ROW = re.compile(r"^\|\s*\[?([A-Z]+-\d{3})\]?\s*\|\s*(.+?)\s*\|\s*$")
HEADING = re.compile(r"^(#{2,4})\s+(.*)$")


def load_spec(root):
    sys.path.insert(0, os.path.join(root, "tests", "spec"))
    import check_rules  # the spec's own parser, so both agree on what a rule is
    with open(os.path.join(root, "spec", "svdag-format.md"), encoding="utf-8") as f:
        text = f.read()
    rules, _ = check_rules.parse_rules(text)
    headings, current = {}, ""
    for number, line in enumerate(text.splitlines(), 1):
        m = HEADING.match(line)
        if m:
            current = m.group(2)
        headings[number] = current
    return rules, check_rules.rule_classes(text), {r.id: headings.get(r.line, "") for r in rules.values()}


def load_exemptions():
    """The two tables of rules_without_vectors.md: rules no vector can
    exercise, and rules no negative vector can exercise."""
    tables, current = {"vector": {}, "negative": {}}, None
    with open(EXEMPTIONS, encoding="utf-8") as f:
        for line in f:
            if line.startswith("## "):
                current = "negative" if "negative" in line.lower() else "vector"
                continue
            m = EXEMPTION_ROW.match(line.strip())
            if m and current and m.group(1) != "rule":
                tables[current][m.group(1)] = m.group(2)
    return tables


def coverage(root, vectors_dir):
    rules, classes, headings = load_spec(root)
    with open(os.path.join(vectors_dir, "index.json")) as f:
        index = json.load(f)
    rows = {r.id: {"rule": r.id, "class": classes.get(r.id, ("?", "?"))[0],
                   "checked": classes.get(r.id, ("?", "?"))[1], "must": r.must, "writer": r.writer,
                   "section": headings[r.id], "summary": r.summary(160), "line": r.line,
                   "positive": [], "negative": [], "negative_alone": [], "queries": 0}
            for r in sorted(rules.values(), key=lambda r: r.line)}
    for entry in index["vectors"]:
        with open(os.path.join(vectors_dir, entry["name"], "vector.json")) as f:
            v = json.load(f)
        queries = v.get("query_count", 0)
        if v["kind"] == "negative":
            broken = sorted({b["rule"] for b in v.get("broken", [])} or set(v["rules"]))
            for rule in broken:
                if rule in rows:
                    rows[rule]["negative"].append(v["name"])
                    rows[rule]["queries"] += queries
                    if len(broken) == 1:
                        rows[rule]["negative_alone"].append(v["name"])
        else:
            for rule in v["rules"]:
                if rule in rows:
                    rows[rule]["positive"].append(v["name"])
                    rows[rule]["queries"] += queries
    return rows, index.get("not_generated", [])


def judge(rows, exemptions, not_generated, strict):
    problems = []
    for rid, row in rows.items():
        exempt_vector = exemptions["vector"].get(rid)
        exempt_negative = exemptions["negative"].get(rid)
        heading = row["section"].lower()
        excuse = next((n for n in not_generated
                       if n["what"].startswith("codec") and n["what"].split(" ")[-1].lower() in heading), None)
        row["exemption"] = exempt_vector or exempt_negative
        status = "ok"
        if not row["must"]:
            status = "no MUST"
        elif not row["positive"] and not row["negative"] and not exempt_vector:
            status = "not generated" if excuse else "no vector"
        elif row["class"] != "-" and not row["negative"] and not exempt_negative and not exempt_vector:
            status = "not generated" if excuse else "no negative vector"
        row["status"] = status
        if status in ("no vector", "no negative vector") or (status == "not generated" and strict):
            problems.append("[%s] (spec line %d): %s. %s" % (rid, row["line"], status, row["summary"]))
    for table, entries in exemptions.items():
        for rid in sorted(entries):
            row = rows.get(rid)
            if row is None:
                problems.append("stale exemption: [%s] is not a rule of the spec" % rid)
            elif not row["must"]:
                problems.append("stale exemption: [%s] has no MUST" % rid)
            elif table == "vector" and (row["positive"] or row["negative"]):
                problems.append("stale exemption: [%s] is listed as without vectors but has %d" % (
                    rid, len(row["positive"]) + len(row["negative"])))
            elif table == "negative" and row["negative"]:
                problems.append("stale exemption: [%s] is listed as without negative vectors but has %d" % (
                    rid, len(row["negative"])))
            elif table == "negative" and row["class"] == "-":
                problems.append("stale exemption: [%s] has class '-', it needs no negative vector" % rid)
    return problems


def text_report(rows):
    lines = ["%-9s %-24s %-7s %8s %8s %6s %8s  %s" % ("rule", "class", "checked", "positive", "negative",
                                                      "alone", "queries", "status")]
    for row in rows.values():
        lines.append("%-9s %-24s %-7s %8d %8d %6d %8d  %s%s" % (
            row["rule"], row["class"], row["checked"], len(row["positive"]), len(row["negative"]),
            len(row["negative_alone"]), row["queries"], row["status"],
            (": " + row["exemption"][:70] + ("..." if len(row["exemption"]) > 70 else "")) if row["exemption"] else ""))
    return "\n".join(lines)


def html_report(rows, summary):
    colour = {"ok": "#e7f6e7", "no MUST": "#f4f4f4", "not generated": "#fff4d6"}
    out = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>svdag conformance coverage</title>",
           "<style>body{font:14px sans-serif;margin:2em}table{border-collapse:collapse}"
           "td,th{border:1px solid #ccc;padding:3px 6px;vertical-align:top}"
           "details{max-width:40em}</style></head><body>",
           "<h1>svdag conformance: coverage of spec/svdag-format.md</h1>",
           "<p>%s</p>" % html.escape(summary),
           "<table><tr><th>rule</th><th>class</th><th>checked</th><th>summary</th><th>positive vectors</th>"
           "<th>negative vectors (alone)</th><th>queries</th><th>status</th></tr>"]
    for row in rows.values():
        def names(items):
            if not items:
                return "0"
            return "<details><summary>%d</summary>%s</details>" % (
                len(items), "<br>".join(html.escape(n) for n in items))
        out.append("<tr style='background:%s'><td>%s</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td>"
                   "<td>%s (%d)</td><td>%d</td><td>%s</td></tr>" % (
                       colour.get(row["status"], "#fde2e2"), row["rule"], row["class"], row["checked"],
                       html.escape(row["summary"]), names(row["positive"]), names(row["negative"]),
                       len(row["negative_alone"]), row["queries"],
                       html.escape(row["status"] + (": " + row["exemption"] if row["exemption"] else ""))))
    out.append("</table></body></html>")
    return "\n".join(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", required=True, help="repository root")
    parser.add_argument("--vectors", required=True, help="the generated vector directory")
    parser.add_argument("--json", help="write the report as JSON")
    parser.add_argument("--html", help="write the report as an HTML page")
    parser.add_argument("--strict", action="store_true", help="fail on rules whose vectors were not generated")
    parser.add_argument("--list", action="store_true", help="print the table of every rule")
    args = parser.parse_args()
    try:
        rows, not_generated = coverage(os.path.abspath(args.root), args.vectors)
        exemptions = load_exemptions()
    except (OSError, ValueError, ImportError, KeyError) as e:
        print("check_coverage: %s" % e, file=sys.stderr)
        return 2
    problems = judge(rows, exemptions, not_generated, args.strict)
    must = [r for r in rows.values() if r["must"]]
    summary = ("%d rules, %d with MUST: %d with vectors (%d with negative vectors, %d of them with one that "
               "breaks the rule alone), %d exempted with a reason, %d not generated, %d problem(s)" % (
                   len(rows), len(must), sum(1 for r in must if r["positive"] or r["negative"]),
                   sum(1 for r in must if r["negative"]), sum(1 for r in must if r["negative_alone"]),
                   sum(1 for r in must if r["exemption"]),
                   sum(1 for r in must if r["status"] == "not generated"), len(problems)))
    if args.list:
        print(text_report(rows))
    for line in problems:
        print(line)
    print(summary + (": FAIL" if problems else ": ok"))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"format": "svdag-conformance-coverage 1", "summary": summary, "problems": problems,
                       "rules": list(rows.values())}, f, indent=1)
            f.write("\n")
    if args.html:
        with open(args.html, "w", encoding="utf-8") as f:
            f.write(html_report(rows, summary))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
