#!/usr/bin/python3
"""Runs a decoder over the conformance vectors (Python standard library only).

    harness.py --vectors DIR (--adapter CMD | --decoder TEMPLATE
               [--profiles LIST | --profiles-command CMD] | --manifest FILE)
               [--only SUBSTRING] [--timeout S] [--jobs N] [--json OUT]
               [--rule-mismatch fail|warn] [--skip-unavailable] [--verbose]

The decoder protocol is conformance/PROTOCOL.md. The decoder runs on every
vector whose profiles it claims and is asked only the queries whose tags
it claims; its answers are judged line by line, against the reader states
they imply, and for a broken file against every correct rejection.
Per vector the verdict is PASS, FAIL, QUALITY_WARNING, NOT_SUPPORTED,
CRASH or TIMEOUT; then, per claimed profile, how many vectors and queries
exercised it, with a warning for a barely exercised one. The text report
goes to stdout, --json writes the same as JSON.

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
TAGS_HEADER = "svdag-conformance-tags 1"
VERDICTS = ("PASS", "QUALITY_WARNING", "FAIL", "NOT_SUPPORTED", "CRASH", "TIMEOUT")
FILE_PROFILES = ("geometry", "counters-per-node", "counters-per-pointer", "lod", "parts", "zstd",
                 "streaming", "validation", "limits", "coded-geometry")
QUERY_PROFILES = ("nodes", "metadata", "raw", "legacy-ib", "fixed-ia", "native")
KNOWN_PROFILES = FILE_PROFILES + QUERY_PROFILES
# Profiles of a kind of test rather than of a part of the format.
ORTHOGONAL = {"validation", "streaming", "limits"}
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
    """For vector sets without tags.txt (made before it existed): the
    query profile a query was filed under, or None."""
    words = query.split(" ")
    command = words[0]
    if command in ("node", "part"):
        return "nodes"
    if command in ("meta", "meta_count"):
        return "metadata"
    if command in ATTRIBUTE_QUERIES and len(words) > 1:
        return words[1].split(":", 1)[0]
    return None


def load_tags(vector_dir, queries):
    """The profiles each query needs beyond the vector's (tags.txt,
    PROTOCOL.md 5), one list per query."""
    path = os.path.join(vector_dir, "tags.txt")
    if not os.path.exists(path):
        return [[query_profile(q)] if query_profile(q) else [] for q in queries]
    lines = read_lines(path)
    if not lines or lines[0] != TAGS_HEADER or len(lines) - 1 != len(queries):
        raise ValueError("%s: not a tag file of %d lines" % (path, len(queries)))
    return [[] if line.strip() in ("", "-") else line.split() for line in lines[1:]]


def check_states(queries, actual):
    """The answers must agree with the reader they come from (PROTOCOL.md
    4.2): `no_reader` exactly while the last open/prefix failed (or before
    the first), except that a `finish` after a failed prefix repeats its
    error."""
    problems = []
    failed, error = True, None
    for number, (query, got) in enumerate(zip(queries, actual), 1):
        command = query.split(" ", 1)[0]
        if command == "limit":
            continue
        if command in ("open", "prefix"):
            failed = got.startswith("error ")
            # A failed streaming reader still answers finish, with its error.
            error = got if failed and command == "prefix" else None
            continue
        if command == "finish" and error is not None:
            if got != error:
                problems.append("query %d `finish`: the prefix failed with `%s`, finish must repeat it, got `%s`" % (
                    number, error, got))
            continue
        if failed and got != "no_reader":
            problems.append("query %d `%s`: there is no reader (the last open/prefix failed), so the answer is "
                            "`no_reader`, got `%s`" % (number, query, got))
        elif not failed and got == "no_reader":
            problems.append("query %d `%s`: `no_reader` although the reader opened" % (number, query))
    return problems


def rejection_required(vector, profiles):
    """For a vector of a broken file: the violations this decoder is held to
    detect (those whose profiles it claims, PROTOCOL.md 7), and every answer
    that is a correct rejection."""
    broken = vector.get("broken") or []
    held = [b for b in broken if b.get("profiles") is not None and set(b["profiles"]) <= profiles]
    answers = {"error %s %s" % (b["class"], b["rule"]) for b in broken}
    if any(b["rule"] == "CONT-007" for b in broken):
        answers.add("error truncated STRM-003")
    return held, answers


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
              "rules": vector["rules"], "verdict": None, "details": [], "seconds": 0.0,
              "queries": 0, "exercised": []}
    missing = [p for p in vector["profiles"] if p not in decoder.profiles]
    if missing:
        result["verdict"] = "NOT_SUPPORTED"
        result["details"] = ["decoder lacks profile(s): " + ", ".join(missing)]
        result["missing"] = missing
        return result
    out_dir = os.path.join(work, name)
    os.makedirs(out_dir, exist_ok=True)
    # Only the queries whose profiles the decoder claims are asked.
    all_queries = query_lines(os.path.join(vector_dir, "queries.txt"))
    all_expected = read_lines(os.path.join(vector_dir, "expected.txt"))[1:]
    try:
        tags = load_tags(vector_dir, all_queries)
    except ValueError as e:
        result["verdict"] = "FAIL"
        result["details"] = ["broken vector: %s" % e]
        return result
    keep = [i for i, t in enumerate(tags) if set(t) <= decoder.profiles]
    queries = [all_queries[i] for i in keep]
    expected = [all_expected[i] for i in keep]
    skipped = len(all_queries) - len(queries)
    result["queries"] = len(queries)
    result["exercised"] = sorted(set(vector["profiles"]) | {p for i in keep for p in tags[i]})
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
    status = proc.returncode
    if status == EXIT_UNSUPPORTED:
        result["verdict"] = "FAIL"
        result["details"] = ["exit status 5 (unsupported) on a vector whose profiles it claims"] + stderr_tail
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
    j.failures += check_states(queries, actual)
    if vector["kind"] == "negative":
        held, rejections = rejection_required(vector, decoder.profiles)
        rejected = any(a in rejections for a in actual) or (
            args.rule_mismatch == "warn" and any(a.startswith("error ") for a in actual))
        if held and not rejected:
            j.failures.append("the file breaks %s, which this decoder is held to detect (its profiles "
                              "claim them), but no answer rejects it" % ", ".join(
                                  sorted({"[%s]" % b["rule"] for b in held})))
    explain_classes(j, actual, args.rule_classes)
    result["verdict"], result["details"] = verdict_of(vector, j, True)
    if skipped:
        lacking = sorted({p for t in tags for p in t} - decoder.profiles)
        result["queries_skipped"] = skipped
        result["details"].append("%d of %d queries left out (profiles not claimed: %s)" % (
            skipped, len(all_queries), ", ".join(lacking)))
    return result


def explain_classes(j, actual, rule_classes):
    """Adds, to a failure that names a rule with another class than the
    spec's (section 12.2), the class the spec gives it."""
    if not rule_classes or not j.failures:
        return
    for a in actual:
        words = a.split(" ")
        if len(words) == 3 and words[0] == "error" and words[2] in rule_classes:
            want = rule_classes[words[2]]["class"]
            if want not in ("-", words[1]):
                j.failures.append("note: `%s` names [%s], whose class is `%s` (spec 12.2)" % (
                    a, words[2], want))
            elif want == "-":
                j.failures.append("note: `%s` names [%s], which no file can break (spec 12.2)" % (a, words[2]))


# ---- the report ---------------------------------------------------------------------

def exercise_counts(decoder, results, vectors):
    """Per claimed profile: the vectors and queries that ran and exercised
    it, and how many vectors of this set exercise it at all (PROTOCOL.md 7)."""
    counts = {}
    for p in sorted(decoder.profiles):
        counts[p] = {"vectors": 0, "queries": 0, "in_set": 0, "verdicts": dict.fromkeys(VERDICTS, 0),
                     "missing": {}}
    for (_, v), r in zip(vectors, results):
        available = set(v["profiles"]) | set(v.get("query_profiles", []))
        # A decoder that does not claim validation, streaming or limits
        # chose not to run those vectors; they do not count against the
        # profiles it claims.
        chosen = r["verdict"] == "NOT_SUPPORTED" and set(r.get("missing", [])) <= ORTHOGONAL
        for p in available & decoder.profiles:
            c = counts[p]
            if chosen:
                continue
            c["in_set"] += 1
            c["verdicts"][r["verdict"]] += 1
            if r["verdict"] == "NOT_SUPPORTED":
                for m in r.get("missing", []):
                    c["missing"][m] = c["missing"].get(m, 0) + 1
                continue
            if p in r.get("exercised", []):
                c["vectors"] += 1
                c["queries"] += r.get("queries", 0)
    return counts


def profile_warnings(counts):
    """A claimed profile that only a few of its vectors exercised: the
    decoder was barely tested on it."""
    warnings = []
    for p, c in sorted(counts.items()):
        if c["in_set"] == 0:
            warnings.append("profile %s is claimed but no vector of this set exercises it" % p)
        elif c["vectors"] < 3 or 4 * c["vectors"] < c["in_set"]:
            lacking = sorted(c["missing"].items(), key=lambda kv: -kv[1])[:3]
            why = (" (the others need %s)" % ", ".join("%s: %d" % kv for kv in lacking)) if lacking else ""
            warnings.append("profile %s was exercised by only %d of the %d vectors that test it, %d queries%s" % (
                p, c["vectors"], c["in_set"], c["queries"], why))
    return warnings


def report_text(decoder, results, elapsed, verbose, counts, warnings):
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
    totals = {v: sum(1 for r in results if r["verdict"] == v) for v in VERDICTS}
    lines.append("")
    lines.append("per claimed profile: vectors and queries that ran and exercised it, of the vectors "
                 "of this set that exercise it")
    for p, c in sorted(counts.items()):
        lines.append("  %-22s %4d of %4d vectors, %6d queries   " % (p, c["vectors"], c["in_set"], c["queries"]) +
                     "  ".join("%s %d" % (v, n) for v, n in c["verdicts"].items() if n))
    for w in warnings:
        lines.append("warning: " + w)
    lines.append("")
    lines.append("%d vectors in %.1f s: " % (len(results), elapsed) +
                 ", ".join("%s %d" % (v, totals[v]) for v in VERDICTS))
    return "\n".join(lines), totals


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
    args.rule_classes = {}
    rules_path = os.path.join(args.vectors, "rules.json")
    if os.path.exists(rules_path):
        with open(rules_path) as f:
            args.rule_classes = json.load(f).get("rules", {})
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
    by_profile = exercise_counts(decoder, results, vectors)
    warnings = profile_warnings(by_profile)
    text, counts = report_text(decoder, results, elapsed, args.verbose, by_profile, warnings)
    print(text)
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w") as f:
            json.dump({"format": "svdag-conformance-report 1", "decoder": decoder.name,
                       "command": decoder.template, "profiles": sorted(decoder.profiles),
                       "counts": counts, "by_profile": by_profile, "warnings": warnings,
                       "seconds": round(elapsed, 2), "results": results}, f, indent=1)
            f.write("\n")
    failed = counts["FAIL"] + counts["CRASH"] + counts["TIMEOUT"]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
