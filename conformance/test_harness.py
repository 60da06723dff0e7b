#!/usr/bin/python3
"""Tests the harness itself: each way of being wrong must be caught.

    test_harness.py --vectors DIR --reference REF_DECODER [--work DIR]

Runs harness.py with conformance/adapters/broken_decoder.py in every mode
on a small set of vectors (and the reference on the same set, which must
pass), and checks the exit status and the verdicts of the JSON report.
Exit status 0 when the harness judged every broken decoder as it must.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
PYTHON = sys.executable or "/usr/bin/python3"

# Vectors each mode's damage shows up in: one with indices, one malformed
# file, one with attribute values, one with a valid open.
SUBSET = ["blobs-per-node-leaf", "spec-worked-example", "malformed-GEOM-022-pointer-past",
          "malformed-CNT-003-wrong-node-counter", "raw-u16-scalar", "deep21-geometry"]

# mode: (harness exit status, a verdict that must appear, harness options)
EXPECTATIONS = {
    "index": (1, "FAIL", []),
    "accept": (1, "FAIL", []),
    "color": (1, "FAIL", []),
    "reject": (1, "FAIL", []),
    "rule": (1, "FAIL", []),
    "short": (1, "FAIL", []),
    "crash": (1, "CRASH", []),
    # (one vector: each waits for the whole timeout)
    "hang": (1, "TIMEOUT", ["--timeout", "2", "--only", "spec-worked-example-streaming"]),
    "unsupported": (1, "FAIL", []),
}


def run_harness(vectors, adapter, json_path, extra, subset=SUBSET):
    argv = [PYTHON, os.path.join(HERE, "harness.py"), "--vectors", vectors, "--adapter", adapter,
            "--json", json_path] + extra
    for s in subset:
        argv += ["--only", s]
    proc = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=300)
    report = None
    if os.path.exists(json_path):
        with open(json_path) as f:
            report = json.load(f)
    return proc.returncode, report, proc.stdout.decode(errors="replace")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vectors", required=True)
    parser.add_argument("--reference", required=True)
    parser.add_argument("--work")
    args = parser.parse_args()
    work = args.work or tempfile.mkdtemp(prefix="svdag-test-harness-")
    os.makedirs(work, exist_ok=True)
    failures = 0

    status, report, text = run_harness(args.vectors, args.reference, os.path.join(work, "reference.json"), [])
    ran = report["counts"]["PASS"] if report else 0
    if status != 0 or ran < len(SUBSET):
        print("the reference must pass the subset: exit %d, %d PASS\n%s" % (status, ran, text))
        failures += 1
    else:
        print("ok: reference passes %d vectors" % ran)

    broken = os.path.join(HERE, "adapters", "broken_decoder.py")
    for mode, (want_status, want_verdict, extra) in EXPECTATIONS.items():
        adapter = "%s %s %s %s" % (PYTHON, broken, mode, args.reference)
        subset = [] if "--only" in extra else SUBSET
        status, report, text = run_harness(args.vectors, adapter, os.path.join(work, mode + ".json"), extra,
                                           subset)
        verdicts = [r["verdict"] for r in report["results"]] if report else []
        if status != want_status or want_verdict not in verdicts:
            print("WRONG: broken decoder '%s': harness exit %d (want %d), verdicts %s (want %s among them)\n%s" % (
                mode, status, want_status, sorted(set(verdicts)), want_verdict, text))
            failures += 1
        else:
            print("ok: broken decoder '%s' -> exit %d, %d x %s" % (
                mode, status, verdicts.count(want_verdict), want_verdict))

    # A rule mismatch is only a warning when asked for.
    adapter = "%s %s rule %s" % (PYTHON, broken, args.reference)
    status, report, text = run_harness(args.vectors, adapter, os.path.join(work, "rule-warn.json"),
                                       ["--rule-mismatch", "warn"])
    verdicts = [r["verdict"] for r in report["results"]] if report else []
    if status != 0 or "QUALITY_WARNING" not in verdicts:
        print("WRONG: --rule-mismatch warn: exit %d, verdicts %s\n%s" % (status, sorted(set(verdicts)), text))
        failures += 1
    else:
        print("ok: --rule-mismatch warn turns a wrong rule id into QUALITY_WARNING")

    # Attribute values off by one: within a vector's warning bounds they
    # are QUALITY_WARNING, beyond them FAIL (on a copy of one vector).
    for warn, want_status, want_verdict in (({"max_abs": 1, "rms": 1}, 0, "QUALITY_WARNING"),
                                            ({"max_abs": 0.5, "rms": 1}, 1, "FAIL")):
        copy = os.path.join(work, "tolerance-vectors")
        shutil.rmtree(copy, ignore_errors=True)
        shutil.copytree(os.path.join(args.vectors, "raw-u16-scalar"), os.path.join(copy, "raw-u16-scalar"))
        meta_path = os.path.join(copy, "raw-u16-scalar", "vector.json")
        with open(meta_path) as f:
            meta = json.load(f)
        meta["warn"] = warn
        with open(meta_path, "w") as f:
            json.dump(meta, f)
        adapter = "%s %s color %s" % (PYTHON, broken, args.reference)
        status, report, text = run_harness(copy, adapter, os.path.join(work, "tolerance.json"), [], [])
        verdicts = [r["verdict"] for r in report["results"]] if report else []
        if status != want_status or verdicts != [want_verdict]:
            print("WRONG: values off by one with warn %s: exit %d, verdicts %s (want %s)\n%s" % (
                warn, status, verdicts, want_verdict, text))
            failures += 1
        else:
            print("ok: values off by one with warn %s -> %s" % (json.dumps(warn), want_verdict))

    # A decoder claiming fewer profiles gets NOT_SUPPORTED, not FAIL.
    argv = [PYTHON, os.path.join(HERE, "harness.py"), "--vectors", args.vectors, "--decoder",
            args.reference + " {file} {queries} {out}", "--profiles", "geometry",
            "--json", os.path.join(work, "partial.json")]
    for s in SUBSET:
        argv += ["--only", s]
    proc = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=300)
    with open(os.path.join(work, "partial.json")) as f:
        counts = json.load(f)["counts"]
    if proc.returncode != 0 or counts["NOT_SUPPORTED"] == 0 or counts["FAIL"] or not counts["PASS"]:
        print("WRONG: a geometry-only claim: exit %d, counts %s" % (proc.returncode, counts))
        failures += 1
    else:
        print("ok: geometry-only claim -> %d NOT_SUPPORTED, %d PASS" % (counts["NOT_SUPPORTED"], counts["PASS"]))

    print("%s: %d problem(s)" % ("FAIL" if failures else "PASS", failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
