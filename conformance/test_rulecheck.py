#!/usr/bin/python3
"""Tests of the rule checker (rulecheck.py) on what the spec states itself:
its xxh64 test vectors (section 1.1), the worked example of section 13
(valid), every single-byte corruption of that example (each must break a
rule: section 2 says every one is detected), the short inputs of section
12.3, and the worked bytes of coded geometry (section 7.5) decoded to the
masks the spec gives. The generator checks it further on every vector, against the
reference (generate.py).

    test_rulecheck.py
"""

import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import rulecheck  # noqa: E402


def spec_text():
    with open(os.path.join(os.path.dirname(HERE), "spec", "svdag-format.md"), encoding="utf-8") as f:
        return f.read()


def worked_example(text):
    block = re.search(r"```svdag-hex\n(.*?)```", text, re.S).group(1)
    data = bytearray()
    for line in block.splitlines():
        line = line.split(";", 1)[0].strip()
        if line:
            data += bytes(int(b, 16) for b in line.split(":", 1)[1].split())
    return bytes(data)


def coded_worked_bytes(text, failures):
    """Section 7.5's table: each level's section decodes to its masks."""
    block = text[text.index("**Worked bytes.**"):]
    table = re.search(r"\n(\|.*?)\n\n", block, re.S).group(1)
    rows = [line for line in table.splitlines() if re.match(r"\| \d+ \|", line)]
    if len(rows) != 3:
        failures.append("section 7.5: %d rows of worked bytes, expected 3" % len(rows))
        return
    tree = rulecheck.CodedTree(3, [(0, True)])
    for row in rows:
        level, masks, section = [c.strip() for c in row.strip("|").split("|")]
        want = [int(m, 16) for m in re.findall(r"`([0-9a-f ]+)`", masks) for m in m.split()]
        b = bytes.fromhex(section.strip("`").replace("`", ""))
        level = int(level)
        count = tree.layout(level)
        if rulecheck.u64(b, 0) != count or rulecheck.u64(b, 8) != len(b) - 16:
            failures.append("section 7.5 level %d: node_count or coded_length" % level)
            return
        if not tree.decode(level, b[16:]):
            failures.append("section 7.5 level %d: the stream does not decode" % level)
            return
        got = [m for part in tree.masks[level] for m in part]
        if got != want:
            failures.append("section 7.5 level %d: masks %s, the spec says %s" % (
                level, [hex(m) for m in got], [hex(m) for m in want]))
    if tree.part_totals(0) != (7, 1 + 3 + 5):
        failures.append("section 7.5: the tree holds %s (voxels, nodes), expected (7, 9)" % (
            tree.part_totals(0),))


def main():
    text = spec_text()
    failures = []
    coded_worked_bytes(text, failures)
    rows = re.search(r"<!-- table: xxh64-vectors -->\n(.*?)\n\n", text, re.S).group(1).splitlines()[2:]
    inputs = [b"", b"svdag", bytes.fromhex("89535644414 70d0a1a0a".replace(" ", ""))]
    for row, data in zip(rows, inputs):
        want = int(row.split("|")[3].strip().strip("`"), 16)
        if rulecheck.xxh64(data) != want:
            failures.append("xxh64(%r) = %x, the spec says %x" % (data, rulecheck.xxh64(data), want))
    example = worked_example(text)
    found = rulecheck.check(example)
    if found:
        failures.append("the worked example of section 13 is valid, the checker finds %s" % found)
    undetected = []
    for i in range(len(example)):
        for mask in (0x01, 0x80):
            damaged = bytearray(example)
            damaged[i] ^= mask
            if not rulecheck.check(bytes(damaged)):
                undetected.append("byte 0x%x ^ 0x%02x" % (i, mask))
    if undetected:
        failures.append("%d single-byte corruptions of the example break no rule: %s" % (
            len(undetected), ", ".join(undetected[:5])))
    for data, want in ((b"", {"CONT-007"}), (example[:10], {"CONT-007"}), (example[:63], {"CONT-007"}),
                       (b"GIF89a", {"CONT-010"}), (b"\x00SV", {"CONT-007", "CONT-010", "CONT-014"}),
                       (b"\x09SVDAG\n\x1a\n" + example[10:], {"CONT-010", "CONT-014"}),
                       (example[:-1], {"CONT-007"}), (example + b"\0", {"CONT-015"})):
        got = {v.rule for v in rulecheck.check(data)}
        if got != want:
            failures.append("%d bytes starting %s: %s, expected %s" % (len(data), data[:6].hex(), sorted(got),
                                                                        sorted(want)))
    for line in failures:
        print("FAIL: " + line)
    print("%s: rule checker, %d problem(s)" % ("FAIL" if failures else "ok", len(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
