#!/usr/bin/python3
"""Runs a decoder over the conformance vectors (Python standard library only).

    harness.py --vectors DIR (--adapter CMD | --decoder TEMPLATE
               [--profiles LIST | --profiles-command CMD] | --manifest FILE)
               [--only SUBSTRING] [--timeout S] [--jobs N] [--json OUT]
               [--rule-mismatch fail|warn] [--skip-unavailable] [--verbose]

The decoder protocol is conformance/PROTOCOL.md. Per vector the verdict is
PASS, FAIL, QUALITY_WARNING, NOT_SUPPORTED, CRASH or TIMEOUT; the text
report goes to stdout, --json writes the same as JSON.

Exit status: 0 when no vector is FAIL, CRASH or TIMEOUT; 1 otherwise; 2 on
a usage error, or no vectors; 77 with --skip-unavailable when the decoder
cannot run at all (adapter missing, its --profiles fails or names none),
for CTest's SKIP_RETURN_CODE.
"""

import argparse
import concurrent.futures
import glob
import json
import math
import os
import shlex
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time

RESULTS_HEADER = "svdag-conformance-results 1"
VERDICTS = ("PASS", "QUALITY_WARNING", "FAIL", "NOT_SUPPORTED", "CRASH", "TIMEOUT")
FILE_PROFILES = ("geometry", "counters-per-node", "counters-per-pointer", "lod", "parts", "zstd",
                 "streaming", "validation", "limits", "coded-geometry")
QUERY_PROFILES = ("nodes", "metadata", "raw", "legacy-ib", "fixed-ia", "native")
KNOWN_PROFILES = FILE_PROFILES + QUERY_PROFILES
ATTRIBUTE_QUERIES = ("attr", "voxel_attr", "node_attr")
EXIT_UNSUPPORTED = 5
SKIP = 77


class Decoder:
    def __init__(self, name, template, profiles, env):
        self.name = name
        self.template = template
        self.profiles = set(profiles)
        self.env = env


def run_capture(argv, timeout, env):
    proc = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=timeout,
                          env=env)
    return proc.returncode, proc.stdout.decode(errors="replace"), proc.stderr.decode(errors="replace")


def load_decoder(args):
    """Returns (Decoder, None) or (None, reason it cannot run)."""
    env = dict(os.environ)
    for item in args.env or []:
        key, _, value = item.partition("=")
        env[key] = value
    adapter = args.adapter
    if args.adapter_glob:
        matches = sorted(m for m in glob.glob(args.adapter_glob)
                         if not m.endswith((".md", ".txt", ".json", ".c", ".h")))
        if not matches:
            return None, "no adapter matches %s" % args.adapter_glob
        adapter = shlex.quote(matches[0])
        # Scripts run through their interpreter when not executable.
        if not os.access(matches[0], os.X_OK):
            if matches[0].endswith(".sh"):
                adapter = "sh " + adapter
            elif matches[0].endswith(".py"):
                adapter = shlex.quote(sys.executable) + " " + adapter
    if args.manifest:
        with open(args.manifest) as f:
            manifest = json.load(f)
        return Decoder(manifest.get("name", args.manifest), manifest["command"],
                       manifest.get("profiles", []), env), None
    if adapter:
        argv = shlex.split(adapter)
        if not argv or not (os.path.exists(argv[0]) or shutil.which(argv[0])):
            return None, "adapter %s not found" % (argv[0] if argv else "(empty)")
        template = adapter + " {file} {queries} {out}"
        profiles_command = adapter + " --profiles"
        # The program, or the script an interpreter runs, names the decoder.
        interpreter = os.path.basename(argv[0]).startswith(("python", "sh", "bash"))
        name = os.path.basename(argv[1] if interpreter and len(argv) > 1 else argv[0])
    else:
        template = args.decoder
        profiles_command = args.profiles_command
        name = shlex.split(template)[0] if template else "decoder"
    if args.profiles is not None:
        profiles = [p for p in args.profiles.replace(",", " ").split() if p]
    elif profiles_command:
        try:
            status, out, err = run_capture(shlex.split(profiles_command), args.timeout, env)
        except (OSError, subprocess.TimeoutExpired) as e:
            return None, "%s: %s" % (profiles_command, e)
        if status == SKIP:
            return None, "the decoder is unavailable here: " + (err.strip().splitlines() or [""])[-1]
        if status != 0:
            return None, "%s exited %d: %s" % (profiles_command, status, err.strip()[-300:])
        profiles = out.split()
    else:
        return None, "no profiles given (--profiles, --profiles-command or --adapter)"
    if not profiles:
        return None, "the decoder claims no profile"
    unknown = [p for p in profiles if p not in KNOWN_PROFILES]
    if unknown:
        print("harness: ignoring unknown profiles: %s" % " ".join(unknown), file=sys.stderr)
    return Decoder(name, template, profiles, env), None


# ---- comparing ----------------------------------------------------------------

def query_profile(query):
    """The query profile a query is filed under (PROTOCOL.md 3), or None
    for the queries every decoder of the vector's file answers."""
    words = query.split(" ")
    command = words[0]
    if command in ("node", "part"):
        return "nodes"
    if command in ("meta", "meta_count"):
        return "metadata"
    if command in ATTRIBUTE_QUERIES and len(words) > 1:
        return words[1].split(":", 1)[0]
    return None


def tokens_match(expected, actual):
    e, a = expected.split(" "), actual.split(" ")
    return len(e) == len(a) and all(x == "*" or x == y for x, y in zip(e, a))


def parse_values(line):
    """The channel values of an attribute answer, or None."""
    try:
        return [float(t) for t in line.split(" ")]
    except ValueError:
        return None


def as_float32(v):
    try:
        return struct.unpack("<f", struct.pack("<f", v))[0]
    except (OverflowError, struct.error):
        return v


class Judgement:
    def __init__(self):
        self.failures = []
        self.warnings = []
        self.unsupported = []
        self.differences = []    # absolute differences of attribute channels


def judge(vector, queries, expected, actual, rule_mismatch):
    j = Judgement()
    tolerance = vector.get("tolerance") or {}
    max_abs = float(tolerance.get("max_abs", 0) or 0)
    for number, (query, want, got) in enumerate(zip(queries, expected, actual), 1):
        alternatives = want.split(" | ")
        if any(tokens_match(w, got) for w in alternatives):
            continue
        if got == "unsupported":
            j.unsupported.append("query %d `%s`: unsupported" % (number, query))
            continue
        command = query.split(" ", 1)[0]
        if command in ATTRIBUTE_QUERIES:
            got_values = parse_values(got)
            close = None
            for w in alternatives:
                want_values = parse_values(w)
                if want_values is None or got_values is None or len(want_values) != len(got_values):
                    continue
                diffs = [abs(as_float32(a) - as_float32(b)) if not (math.isnan(a) and math.isnan(b))
                         else 0.0 for a, b in zip(want_values, got_values)]
                if close is None or max(diffs) < max(close):
                    close = diffs
            if close is not None:
                j.differences.extend(close)
                if max(close) <= max_abs:
                    continue
                j.warnings.append("query %d `%s`: expected `%s`, got `%s`" % (number, query, want, got))
                continue
        if rule_mismatch == "warn" and got.startswith("error "):
            got_class = got.split(" ")[1:2]
            if any(w.startswith("error ") and w.split(" ")[1:2] == got_class for w in alternatives):
                j.warnings.append("query %d `%s`: right class, other rule: expected `%s`, got `%s`" % (
                    number, query, want, got))
                continue
        j.failures.append("query %d `%s`: expected `%s`, got `%s`" % (number, query, want, got))
    return j


def verdict_of(vector, j, claimed_all):
    """Folds a judgement into a verdict and its details."""
    if j.failures:
        return "FAIL", j.failures
    if j.unsupported:
        if claimed_all:
            return "FAIL", ["claims profiles %s but answered unsupported:" % ", ".join(vector["profiles"])] + \
                j.unsupported
        return "NOT_SUPPORTED", j.unsupported
    details = []
    tolerance = vector.get("tolerance") or {}
    warn = vector.get("warn")
    if j.differences:
        rms = math.sqrt(sum(d * d for d in j.differences) / len(j.differences))
        worst = max(j.differences)
        over_tolerance = [w for w in j.warnings if "right class" not in w]
        if rms > float(tolerance.get("rms", 0) or 0) or over_tolerance:
            if warn and worst <= float(warn.get("max_abs", 0)) and rms <= float(warn.get("rms", 0)):
                return "QUALITY_WARNING", ["attribute values: max |error| %.6g, RMS %.6g (tolerance %s, warn %s)" % (
                    worst, rms, json.dumps(tolerance), json.dumps(warn))] + over_tolerance[:10]
            return "FAIL", ["attribute values outside the tolerance: max |error| %.6g, RMS %.6g (tolerance %s)" % (
                worst, rms, json.dumps(tolerance))] + over_tolerance[:20]
        details.append("attribute values within tolerance: max |error| %.6g, RMS %.6g" % (worst, rms))
    if j.warnings:
        return "QUALITY_WARNING", details + j.warnings
    return "PASS", details


# ---- running one vector ----------------------------------------------------------

def read_lines(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        lines = f.read().split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return lines


def query_lines(path):
    lines = read_lines(path)[1:]
    return [q.rstrip("\r") for q in lines if q.strip() and not q.startswith("#")]


def kill_group(proc):
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def run_vector(decoder, vector_dir, vector, args, work):
    name = vector["name"]
    result = {"name": name, "kind": vector["kind"], "profiles": vector["profiles"],
              "query_profiles": vector.get("query_profiles", []),
              "rules": vector["rules"], "verdict": None, "details": [], "seconds": 0.0}
    missing = [p for p in vector["profiles"] if p not in decoder.profiles]
    if missing:
        result["verdict"] = "NOT_SUPPORTED"
        result["details"] = ["decoder lacks profile(s): " + ", ".join(missing)]
        return result
    out_dir = os.path.join(work, name)
    os.makedirs(out_dir, exist_ok=True)
    # Queries of query profiles the decoder lacks are left out.
    all_queries = query_lines(os.path.join(vector_dir, "queries.txt"))
    all_expected = read_lines(os.path.join(vector_dir, "expected.txt"))[1:]
    keep = [i for i, q in enumerate(all_queries)
            if query_profile(q) is None or query_profile(q) in decoder.profiles]
    queries = [all_queries[i] for i in keep]
    expected = [all_expected[i] for i in keep]
    skipped = len(all_queries) - len(queries)
    queries_path = os.path.join(out_dir, "queries.txt")
    with open(queries_path, "w") as f:
        f.write("svdag-conformance-queries 1\n" + "".join(q + "\n" for q in queries))
    out_path = os.path.join(out_dir, "results.txt")
    if os.path.exists(out_path):
        os.remove(out_path)
    values = {"file": os.path.join(vector_dir, "file.svdag"), "queries": queries_path,
              "out": out_path, "vector": vector_dir, "name": name}
    argv = [part.format(**values) for part in shlex.split(decoder.template)]
    start = time.monotonic()
    try:
        proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                start_new_session=True, env=decoder.env)
    except OSError as e:
        result["verdict"] = "CRASH"
        result["details"] = ["cannot start %s: %s" % (argv[0], e)]
        return result
    try:
        _, err = proc.communicate(timeout=args.timeout)
    except subprocess.TimeoutExpired:
        kill_group(proc)
        proc.communicate()
        result["seconds"] = round(time.monotonic() - start, 3)
        result["verdict"] = "TIMEOUT"
        result["details"] = ["no answer within %g s" % args.timeout]
        return result
    result["seconds"] = round(time.monotonic() - start, 3)
    stderr_tail = err.decode(errors="replace").strip().splitlines()[-5:]
    claimed_all = not missing
    status = proc.returncode
    if status == EXIT_UNSUPPORTED:
        if claimed_all:
            result["verdict"] = "FAIL"
            result["details"] = ["exit status 5 (unsupported) on a vector whose profiles it claims"] + stderr_tail
        else:
            result["verdict"] = "NOT_SUPPORTED"
            result["details"] = stderr_tail
        return result
    if status != 0:
        result["verdict"] = "CRASH"
        what = ("killed by signal %d" % -status) if status < 0 else ("exit status %d" % status)
        result["details"] = [what] + stderr_tail
        return result
    if not os.path.exists(out_path):
        result["verdict"] = "FAIL"
        result["details"] = ["exit status 0 but no result file"] + stderr_tail
        return result
    actual = read_lines(out_path)
    if not actual or actual[0] != RESULTS_HEADER:
        result["verdict"] = "FAIL"
        result["details"] = ["the result file does not start with `%s`" % RESULTS_HEADER]
        return result
    actual = [a.rstrip("\r") for a in actual[1:]]
    if len(actual) != len(queries):
        result["verdict"] = "FAIL"
        result["details"] = ["%d answers for %d queries" % (len(actual), len(queries))]
        if len(actual) < len(queries):
            result["details"].append("first unanswered query: `%s`" % queries[len(actual)])
        result["details"] += stderr_tail
        return result
    j = judge(vector, queries, expected, actual, args.rule_mismatch)
    result["verdict"], result["details"] = verdict_of(vector, j, claimed_all)
    result["queries"] = len(queries)
    if skipped:
        lacking = sorted({query_profile(q) for q in all_queries} - decoder.profiles - {None})
        result["queries_skipped"] = skipped
        result["details"].append("%d of %d queries left out (query profiles not claimed: %s)" % (
            skipped, len(all_queries), ", ".join(lacking)))
    return result


# ---- the report ---------------------------------------------------------------------

def report_text(decoder, results, elapsed, verbose):
    lines = ["svdag conformance: decoder %s" % decoder.name,
             "profiles claimed: %s" % " ".join(sorted(decoder.profiles)), ""]
    width = max([len(r["name"]) for r in results] + [10])
    for r in results:
        if r["verdict"] == "NOT_SUPPORTED" and not verbose:
            continue
        lines.append("%-15s %-*s %6.2fs" % (r["verdict"], width, r["name"], r["seconds"]))
        if r["verdict"] != "PASS" or verbose:
            for d in r["details"][:8]:
                lines.append("    " + d)
    counts = {v: sum(1 for r in results if r["verdict"] == v) for v in VERDICTS}
    by_profile = {}
    for r in results:
        for p in r["profiles"] + [q for q in r["query_profiles"] if q in decoder.profiles]:
            entry = by_profile.setdefault(p, dict.fromkeys(VERDICTS, 0))
            entry[r["verdict"]] += 1
    lines.append("")
    lines.append("per profile:")
    for p in sorted(by_profile):
        e = by_profile[p]
        lines.append("  %-22s " % p + "  ".join("%s %d" % (v, e[v]) for v in VERDICTS if e[v]))
    lines.append("")
    lines.append("%d vectors in %.1f s: " % (len(results), elapsed) +
                 ", ".join("%s %d" % (v, counts[v]) for v in VERDICTS))
    return "\n".join(lines), counts, by_profile


def load_vectors(root, only):
    index_path = os.path.join(root, "index.json")
    names = []
    if os.path.exists(index_path):
        with open(index_path) as f:
            names = [v["name"] for v in json.load(f)["vectors"]]
    else:
        names = sorted(d for d in os.listdir(root) if os.path.exists(os.path.join(root, d, "vector.json")))
    vectors = []
    for name in names:
        if only and not any(o in name for o in only):
            continue
        d = os.path.join(root, name)
        with open(os.path.join(d, "vector.json")) as f:
            vectors.append((d, json.load(f)))
    return vectors


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vectors", required=True, help="the vector directory (generate.py --out)")
    parser.add_argument("--adapter", help="a decoder of the default shape: CMD FILE QUERIES OUT, CMD --profiles")
    parser.add_argument("--adapter-glob", help="like --adapter, with the first executable matching this pattern")
    parser.add_argument("--decoder", help="command template with {file} {queries} {out} {vector} {name}")
    parser.add_argument("--profiles", help="profiles the decoder implements, comma-separated")
    parser.add_argument("--profiles-command", help="command printing the decoder's profiles")
    parser.add_argument("--manifest", help="JSON file: {name, command, profiles}")
    parser.add_argument("--only", action="append", help="run only vectors whose name contains this (repeatable)")
    parser.add_argument("--per-signature", type=int, default=0, metavar="N",
                        help="a quick run: only the first N vectors of each combination of kind, file "
                             "profiles and claimed query profiles (0: all)")
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds per vector (default 60)")
    parser.add_argument("--jobs", type=int, default=2, help="vectors run at once (default 2)")
    parser.add_argument("--json", help="write the results as JSON to this file")
    parser.add_argument("--rule-mismatch", choices=("fail", "warn"), default="fail",
                        help="a rejection with the right class but another rule id: FAIL (default) or "
                             "QUALITY_WARNING")
    parser.add_argument("--skip-unavailable", action="store_true",
                        help="exit 77 when the decoder cannot run at all (for CTest)")
    parser.add_argument("--env", action="append", help="NAME=VALUE for the decoder's environment")
    parser.add_argument("--work", help="directory for the decoder's outputs (default: a temporary one)")
    parser.add_argument("--verbose", action="store_true", help="list NOT_SUPPORTED vectors and all details")
    args = parser.parse_args()
    if sum(1 for x in (args.adapter, args.adapter_glob, args.decoder, args.manifest) if x) != 1:
        parser.error("give exactly one of --adapter, --adapter-glob, --decoder, --manifest")
    if not os.path.isdir(args.vectors):
        print("harness: no vector directory %s (run generate.py first)" % args.vectors, file=sys.stderr)
        return 2
    decoder, reason = load_decoder(args)
    if not decoder:
        print("harness: %s" % reason, file=sys.stderr)
        return SKIP if args.skip_unavailable else 2
    vectors = load_vectors(args.vectors, args.only)
    if args.per_signature > 0:
        seen, subset = {}, []
        for d, v in vectors:
            key = (v["kind"], tuple(v["profiles"]),
                   tuple(q for q in v.get("query_profiles", []) if q in decoder.profiles))
            seen[key] = seen.get(key, 0) + 1
            if seen[key] <= args.per_signature:
                subset.append((d, v))
        print("harness: quick run, %d of %d vectors (%d per combination of profiles)" % (
            len(subset), len(vectors), args.per_signature))
        vectors = subset
    if not vectors:
        print("harness: no vectors in %s" % args.vectors, file=sys.stderr)
        return 2
    work = args.work or tempfile.mkdtemp(prefix="svdag-harness-")
    os.makedirs(work, exist_ok=True)
    start = time.monotonic()
    try:
        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            results = list(pool.map(lambda dv: run_vector(decoder, dv[0], dv[1], args, work), vectors))
    finally:
        if not args.work:
            shutil.rmtree(work, ignore_errors=True)
    elapsed = time.monotonic() - start
    text, counts, by_profile = report_text(decoder, results, elapsed, args.verbose)
    print(text)
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w") as f:
            json.dump({"format": "svdag-conformance-report 1", "decoder": decoder.name,
                       "command": decoder.template, "profiles": sorted(decoder.profiles),
                       "counts": counts, "by_profile": by_profile, "seconds": round(elapsed, 2),
                       "results": results}, f, indent=1)
            f.write("\n")
    failed = counts["FAIL"] + counts["CRASH"] + counts["TIMEOUT"]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
