#!/usr/bin/python3
"""Tests the harness itself: every way of being wrong must be caught, and
every way of being right that the spec allows must pass.

    test_harness.py --vectors DIR --reference REF_DECODER [--work DIR]

Must FAIL: conformance/adapters/broken_decoder.py in each of its modes, on a
small set of vectors. Must PASS (PROTOCOL.md 7): a decoder that rejects
files with another of the rules they break (checker_decoder.py --order
last), one that checks in another order and checks attribute streams only
when it first decodes them (--order random --lazy), the reference claiming
only `geometry` (it must run every vector a geometry decoder can read), and
a decoder claiming geometry and validation without the colour codecs. The
per-profile warning must appear for a barely exercised profile and not for
a well exercised one. Exit status 0 when the harness judged every decoder
as it must.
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
BROKEN = os.path.join(HERE, "adapters", "broken_decoder.py")
CHECKER = os.path.join(HERE, "adapters", "checker_decoder.py")

# Vectors each broken mode's damage shows up in: one with indices, one
# malformed file, one with attribute values, one with a valid open.
SUBSET = ["blobs-per-node-leaf", "spec-worked-example", "malformed-GEOM-022-pointer-past",
          "malformed-CNT-003-wrong-node-counter", "raw-u16-scalar", "deep21-geometry",
          "malformed-LEG-003-legacy-ib-macro-0-first-header"]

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
    "never-rejects": (1, "FAIL", []),
    "state": (1, "FAIL", []),
}


def run_harness(vectors, extra, json_path, only=()):
    argv = [PYTHON, os.path.join(HERE, "harness.py"), "--vectors", vectors, "--json", json_path] + extra
    for s in only:
        argv += ["--only", s]
    proc = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=900)
    report = None
    if os.path.exists(json_path):
        with open(json_path) as f:
            report = json.load(f)
    return proc.returncode, report, proc.stdout.decode(errors="replace")


def vector_meta(vectors):
    with open(os.path.join(vectors, "index.json")) as f:
        names = [v["name"] for v in json.load(f)["vectors"]]
    out = {}
    for name in names:
        with open(os.path.join(vectors, name, "vector.json")) as f:
            out[name] = json.load(f)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vectors", required=True)
    parser.add_argument("--reference", required=True)
    parser.add_argument("--work")
    args = parser.parse_args()
    work = args.work or tempfile.mkdtemp(prefix="svdag-test-harness-")
    os.makedirs(work, exist_ok=True)
    meta = vector_meta(args.vectors)
    problems = []

    def expect(what, ok, text=""):
        print("%s: %s" % ("ok" if ok else "WRONG", what))
        if not ok:
            problems.append(what)
            print(text[-4000:])

    status, report, text = run_harness(args.vectors, ["--adapter", args.reference],
                                       os.path.join(work, "reference.json"), SUBSET)
    ran = report["counts"]["PASS"] if report else 0
    expect("the reference passes the subset (%d PASS)" % ran, status == 0 and ran >= len(SUBSET), text)

    # ---- decoders that must fail ----
    for mode, (want_status, want_verdict, extra) in EXPECTATIONS.items():
        adapter = "%s %s %s %s" % (PYTHON, BROKEN, mode, args.reference)
        only = [] if "--only" in extra else SUBSET
        status, report, text = run_harness(args.vectors, ["--adapter", adapter] + extra,
                                           os.path.join(work, mode + ".json"), only)
        verdicts = [r["verdict"] for r in report["results"]] if report else []
        expect("broken decoder '%s': exit %d, %d x %s" % (mode, status, verdicts.count(want_verdict), want_verdict),
               status == want_status and want_verdict in verdicts, text)

    # A rule mismatch is only a warning when asked for.
    adapter = "%s %s rule %s" % (PYTHON, BROKEN, args.reference)
    status, report, text = run_harness(args.vectors, ["--adapter", adapter, "--rule-mismatch", "warn"],
                                       os.path.join(work, "rule-warn.json"), SUBSET)
    verdicts = [r["verdict"] for r in report["results"]] if report else []
    expect("--rule-mismatch warn turns a wrong rule id into QUALITY_WARNING",
           status == 0 and "QUALITY_WARNING" in verdicts, text)

    # Attribute values off by one: within a vector's warning bounds they
    # are QUALITY_WARNING, beyond them FAIL (on a copy of one vector).
    for warn, want_status, want_verdict in (({"max_abs": 1, "rms": 1}, 0, "QUALITY_WARNING"),
                                            ({"max_abs": 0.5, "rms": 1}, 1, "FAIL")):
        copy = os.path.join(work, "tolerance-vectors")
        shutil.rmtree(copy, ignore_errors=True)
        shutil.copytree(os.path.join(args.vectors, "raw-u16-scalar"), os.path.join(copy, "raw-u16-scalar"))
        meta_path = os.path.join(copy, "raw-u16-scalar", "vector.json")
        with open(meta_path) as f:
            m = json.load(f)
        m["warn"] = warn
        with open(meta_path, "w") as f:
            json.dump(m, f)
        adapter = "%s %s color %s" % (PYTHON, BROKEN, args.reference)
        status, report, text = run_harness(copy, ["--adapter", adapter], os.path.join(work, "tolerance.json"))
        verdicts = [r["verdict"] for r in report["results"]] if report else []
        expect("values off by one with warn %s -> %s" % (json.dumps(warn), want_verdict),
               status == want_status and verdicts == [want_verdict], text)

    # ---- decoders that must pass ----
    # Vectors where a decoder can legitimately differ from the reference:
    # several rules broken, or a stream's rules that may be checked late.
    negatives = [n for n, m in meta.items() if m["kind"] == "negative"]
    several = [n for n in negatives if len({(b["class"], b["rule"]) for b in m_broken(meta[n])}) > 1]
    deferrable = [n for n in negatives if any(b["stream"] for b in m_broken(meta[n]))]
    expect("the vectors include files that break several rules (%d) and damaged streams (%d)" % (
        len(several), len(deferrable)), len(several) >= 10 and len(deferrable) >= 10)
    claim = "geometry,counters-per-node,counters-per-pointer,lod,parts,zstd,streaming,validation,limits," \
            "nodes,metadata,raw,legacy-ib,fixed-ia,native,coded-geometry"
    for what, options, names in (
            ("reports the last of the rules a file breaks", "--order last", several),
            ("checks in another order and checks streams when it first decodes them", "--order random --lazy",
             deferrable)):
        adapter = "%s %s %s --claim %s %s" % (PYTHON, CHECKER, options, claim, args.reference)
        status, report, text = run_harness(args.vectors, ["--adapter", adapter] + sum(
            (["--only", n] for n in names), []), os.path.join(work, options.split()[1] + ".json"))
        passed = report["counts"]["PASS"] if report else 0
        expect("a decoder that %s passes: %d of %d PASS" % (what, passed, len(names)),
               status == 0 and passed == len(names), text)

    # They really differ from the reference: another rule on a file that
    # breaks two, and `ok` at open for a damaged stream.
    def answer_of(options, name):
        out = os.path.join(work, "direct.txt")
        queries = os.path.join(args.vectors, name, "queries.txt")
        subprocess.run([PYTHON, CHECKER] + options.split() + ["--claim", claim, args.reference,
                        os.path.join(args.vectors, name, "file.svdag"), queries, out], check=True)
        with open(out) as f:
            lines = f.read().split("\n")
        with open(queries) as f:
            commands = [q.split(" ")[0] for q in f.read().split("\n")[1:] if q.strip()]
        return lines[1 + commands.index("open")]

    reference_answer = lambda name: open(os.path.join(args.vectors, name, "expected.txt")).read()  # noqa: E731
    sample = next(n for n in several if "CONT-007-file-size-of-a-terabyte" in n and "stream" not in n)
    got = answer_of("--order last", sample)
    ref_out = os.path.join(work, "ref.txt")
    subprocess.run([args.reference, os.path.join(args.vectors, sample, "file.svdag"),
                    os.path.join(args.vectors, sample, "queries.txt"), ref_out], check=True)
    with open(ref_out) as f:
        ref = f.read().split("\n")[1]
    expect("--order last names another rule than the reference on %s (%s, the reference %s)" % (
        sample, got, ref), got != ref and got in reference_answer(sample))
    lazy_sample = next(n for n in deferrable if "legacy-ib" in n)
    expect("--lazy opens %s and reports the damage at the stream's decode" % lazy_sample,
           answer_of("--lazy", lazy_sample) == "ok")

    # A decoder of fewer profiles runs every vector it can read.
    geometry_only = [n for n, m in meta.items() if set(m["profiles"]) <= {"geometry"}]
    status, report, text = run_harness(args.vectors, ["--decoder", args.reference + " {file} {queries} {out}",
                                                      "--profiles", "geometry"],
                                       os.path.join(work, "geometry.json"))
    counts = report["counts"] if report else {}
    run = [r["name"] for r in report["results"] if r["verdict"] != "NOT_SUPPORTED"] if report else []
    expect("a geometry-only decoder runs all %d geometry vectors and passes (%d PASS, %d FAIL), no warning" % (
        len(geometry_only), counts.get("PASS", 0), counts.get("FAIL", 0)),
        status == 0 and sorted(run) == sorted(geometry_only) and len(geometry_only) >= 40 and
        counts.get("PASS") == len(geometry_only) and not report["warnings"], text)
    status, report, text = run_harness(args.vectors, ["--adapter", "%s %s --claim geometry,validation %s" % (
        PYTHON, CHECKER, args.reference)] + sum((["--only", n] for n in deferrable), []),
        os.path.join(work, "subset.json"))
    passed = report["counts"]["PASS"] if report else 0
    readable = [n for n in deferrable if set(meta[n]["profiles"]) <= {"geometry", "validation"}]
    expect("a geometry and validation decoder passes the damaged-stream vectors it can read (%d of %d)" % (
        passed, len(readable)), status == 0 and passed == len(readable) and len(readable) >= 10, text)

    # The warning for a barely exercised profile.
    status, report, text = run_harness(args.vectors, ["--adapter", args.reference, "--only", "spec-worked-example"],
                                       os.path.join(work, "few.json"))
    warned = report and any("legacy-ib" in w for w in report["warnings"])
    expect("a claimed profile no vector of the run exercises is warned about", bool(warned), text)

    print("%s: %d problem(s)" % ("FAIL" if problems else "PASS", len(problems)))
    return 1 if problems else 0


def m_broken(m):
    return m.get("broken") or []


if __name__ == "__main__":
    sys.exit(main())
