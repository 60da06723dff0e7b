#!/usr/bin/python3
"""Generates the conformance vectors (Python standard library only).

    generate.py --out DIR --gen GEN_VECTORS --reference REF_DECODER
                [--svdag SVDAG] [--data SHARED_DATA] [--only SUBSTRING]
                [--codecs legacy-ib,fixed-ia,native]

Each vector is a directory DIR/NAME with file.svdag, queries.txt,
expected.txt and vector.json (PROTOCOL.md section 5); DIR/index.json lists
them with their profiles and rules, and says what could not be generated
and why (a codec or an importer this build lacks, data that is absent).

Where the answers come from. The files are made by the reference writer
(through gen_vectors, a small C program on the public API) or by hand
(the malicious files of conformance/catalogue/malformed_catalogue.c, fields of valid
files broken by gen_vectors set, the spec's worked examples). Each expected
answer is predicted here, independently of the reference reader, from the
voxels the file was made of and the spec's rules (a "model", model.py):
existence, attribute indices, node masks and counts, raw attribute values,
info and part fields, metadata, which streaming prefix makes which level
available, the colours of legacy-ib, fixed-ia and native streams
(codec_models.py, decoders written from spec 9.4 to 9.6). For a malformed
file the rule checker (rulecheck.py) lists every violation a reader may
report (spec 12.3); each is an accepted answer, at open or, for a stream's
rules, at the first decode of the stream (12.4). The checker must find
nothing in a positive vector, and in a negative one the rule the file was
made to break. The reference decoder is then run on every vector; where
the model predicts a field, the two must agree or generation fails. Fields
the spec leaves to the writer (word offsets of nodes, LOD values of
internal nodes) and streams the model does not decode (zstd-compressed
chunks) are taken from the reference.

Each vector's profiles come from its file and its queries, and each query
is tagged with the profiles it needs (tags.txt, PROTOCOL.md 5 and 6).

Exit status: 0 done (possibly with parts not generated, as index.json
says), 1 the reference disagrees with the model (a bug in one of them),
2 usage or I/O error.
"""

import argparse
import bisect
import json
import os
import random
import re
import shutil
import struct
import subprocess
import sys
import tempfile

import rulecheck
from codec_models import CODEC_MODELS, CODEC_TYPES, decode_coded_stream
from model import (SECTION_ATTRIBUTE_RAW, SECTION_CHUNK_INDEX, SECTION_GEOMETRY_INFO,
                   SECTION_GEOMETRY_CODED, SECTION_GEOMETRY_LEVEL, SECTION_PART_TABLE, FileModel,
                   PartModel, directory,
                   morton)

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)

QUERIES_HEADER = "svdag-conformance-queries 1"
RESULTS_HEADER = "svdag-conformance-results 1"
TAGS_HEADER = "svdag-conformance-tags 1"

CHANNEL_FORMATS = {"u8": ("B", 1), "u16": ("H", 2), "f32": ("f", 4)}
CODEC_PROFILES = ("legacy-ib", "fixed-ia", "native")
QUERY_PROFILES = ("nodes", "metadata", "raw") + CODEC_PROFILES
STREAM_TYPES = (0x0020, 0x0030, 0x0031, 0x0032)


def spec_rules_under(heading_part):
    """The reader MUST rules defined under the spec heading containing
    heading_part (e.g. "`legacy-ib`"), read with the spec's own parser:
    a positive vector of a codec exercises the rules of its section, and
    the list follows the spec as it grows."""
    sys.path.insert(0, os.path.join(REPO, "tests", "spec"))
    import check_rules
    text = open(os.path.join(REPO, "spec", "svdag-format.md"), encoding="utf-8").read()
    rules, _ = check_rules.parse_rules(text)
    heading, under = "", {}
    for number, line in enumerate(text.splitlines(), 1):
        if line.startswith("#"):
            heading = line
        under[number] = heading
    return sorted(r.id for r in rules.values()
                  if r.must and not r.writer and heading_part in under.get(r.line, ""))


CODED_STREAM_RULES = spec_rules_under("Coded attribute streams")
CODEC_RULES = {codec: CODED_STREAM_RULES + spec_rules_under("`%s`" % codec)
               for codec in ("legacy-ib", "fixed-ia", "native")}
CHUNK_RULES = spec_rules_under("Chunk index")


# Required-feature bits and the file profiles they need (spec 3.2,
# PROTOCOL.md 6).
FEATURE_PROFILES = {1: "counters-per-pointer", 2: "lod", 3: "zstd", 4: "parts",
                    5: "coded-geometry"}
COUNTER_TAGS = {0: ["counters-per-node"], 1: ["counters-per-pointer"]}
BASE_QUERIES = ("open", "prefix", "finish", "limit", "info", "contains")


def query_tags(query, facts):
    """The profiles a query needs beyond the vector's (PROTOCOL.md 6), from
    what reading the file needs (rulecheck.reading_profiles)."""
    words = query.split(" ")
    command = words[0]
    counters = COUNTER_TAGS.get(facts["counters"], [])
    if command in BASE_QUERIES:
        return []
    if command == "index":
        return counters
    if command == "node":
        return sorted(set(["nodes"] + counters))
    if command == "part":
        return ["nodes"]
    if command in ("meta", "meta_count"):
        return sorted(facts["metadata"] or ["metadata"])
    if command in ("attr", "voxel_attr", "node_attr") and len(words) > 1:
        stream = facts["streams"].get(words[1]) or [words[1].split(":", 1)[0]]
        return sorted(set(stream + (counters if command != "attr" else [])))
    return []


def vector_profiles(kind, queries, facts):
    """The profiles a decoder needs to run the vector at all: geometry, the
    feature bits the file sets, streaming and limits when the queries use
    them, validation for a file that breaks a rule."""
    profiles = {"geometry"}
    features = facts["features"] or 0
    for bit, name in FEATURE_PROFILES.items():
        if features >> bit & 1:
            profiles.add(name)
    commands = {q.split(" ", 1)[0] for q in queries}
    if commands & {"prefix", "finish"}:
        profiles.add("streaming")
    if "limit" in commands:
        profiles.add("limits")
    if kind == "negative":
        profiles.add("validation")
    return sorted(profiles)


# Malicious files whose reader must accept them: the rule each exercises.
ACCEPTED_MALFORMED_RULES = {
    "higher_minor_version_opens": ["CONT-021"],
    "unknown_codec_in_an_optional_section_is_skipped": ["DIR-004"],
    "unknown_optional_section_is_skipped": ["DIR-006"],
    "chunk_index_of_an_unknown_optional_section_is_skipped": ["DIR-006", "CHK-001"],
    "chunk_index_with_an_unknown_codec_is_skipped_with_its_stream": ["DIR-004", "CHK-001"],
    "chunked_stream_with_an_unknown_codec_is_skipped_with_its_index": ["DIR-004", "CHK-001"],
}


# The end of a streaming reader's input before the last byte: spec 12 names
# both rules for the class.
TRUNCATED = ["error truncated CONT-007", "error truncated STRM-003"]


class GenerationError(Exception):
    """The reference and the model disagree, or a tool failed."""


# ---- queries, expected answers and running the reference -------------------

class Vector:
    def __init__(self, name, kind, profiles, rules, description, source="synthetic"):
        self.name = name
        self.kind = kind
        self.profiles = sorted(set(profiles))
        self.rules = sorted(set(rules))
        self.description = description
        self.source = source
        self.queries = []
        self.model = []          # per query: a line with '*' wildcards, a list of
                                 # alternatives, or None (taken from the reference)
        self.tolerance = {"max_abs": 0, "rms": 0}
        self.warn = None
        self.file_bytes = None
        self.limits = {}
        self.broken = []         # negative vectors: rulecheck.Violation of the file
        # Coded geometry (spec 7.5): node locations of the DAG a decoder
        # rebuilds are its own, so '*' in them stays in expected.txt.
        self.keep_wildcards = False

    def ask(self, query, expect):
        self.queries.append(query)
        self.model.append(expect)


def tokens_match(model, actual):
    m, a = model.split(" "), actual.split(" ")
    return len(m) == len(a) and all(x == "*" or x == y for x, y in zip(m, a))


class Generator:
    def __init__(self, args):
        self.args = args
        self.out = args.out
        self.vectors = []
        self.codec_sources = []
        self.not_generated = []
        self.disagreements = []
        self.work = tempfile.mkdtemp(prefix="svdag-conformance-")

    def close(self):
        shutil.rmtree(self.work, ignore_errors=True)

    def tmp(self, name):
        return os.path.join(self.work, name)

    def run_tool(self, argv, what):
        proc = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=300)
        if proc.returncode != 0:
            raise GenerationError("%s failed (%d): %s %s" % (
                what, proc.returncode, " ".join(argv), proc.stderr.decode(errors="replace").strip()))
        return proc

    def skip(self, what, reason):
        self.not_generated.append({"what": what, "reason": reason})
        print("not generated: %s: %s" % (what, reason), file=sys.stderr)

    # -- making files --

    def write_points(self, path, voxels, fmt=None):
        code, size = CHANNEL_FORMATS[fmt] if fmt else ("", 0)
        with open(path, "wb") as f:
            for (x, y, z), element in voxels.items():
                f.write(struct.pack("<III", x, y, z))
                if fmt:
                    f.write(struct.pack("<%d%s" % (len(element), code), *element))

    def build(self, name, model, parts_voxels, zstd=False, semantic=1, meta=(), codec_args=(),
              transport=False):
        """Builds a file through gen_vectors; returns its bytes, or None when
        the library lacks the colour codec asked for."""
        path = self.tmp(name + ".svdag")
        argv = [self.args.gen, "build", path, "--depth", str(model.depth),
                "--counters", model.counters] + list(codec_args)
        if model.lod:
            argv.append("--lod")
        if zstd:
            argv.append("--zstd")
        if transport:
            argv.append("--transport")
        if model.channels:
            argv += ["--channels", str(model.channels), "--type", model.channel_type,
                     "--semantic", str(semantic)]
        for key, value in meta:
            argv += ["--meta", "%s=%s" % (key, value)]
        if any(model.origin):
            argv += ["--origin", "%d,%d,%d" % tuple(model.origin)]
        for i, (part, voxels) in enumerate(zip(model.parts, parts_voxels)):
            if voxels:
                points = self.tmp("%s.part%d.points" % (name, i))
                self.write_points(points, voxels, model.channel_type if model.channels else None)
                argv += ["--part", "%d:%s" % (part.depth, points)]
            else:
                argv += ["--part", "%d:-" % part.depth]
        proc = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=300)
        if proc.returncode == 5 and codec_args:
            return None
        if proc.returncode != 0:
            raise GenerationError("gen_vectors build failed (%d): %s %s" % (
                proc.returncode, " ".join(argv), proc.stderr.decode(errors="replace").strip()))
        with open(path, "rb") as f:
            return f.read()

    # -- running the reference and writing a vector --

    def reference_answers(self, vector):
        d = self.tmp("ref")
        os.makedirs(d, exist_ok=True)
        file_path, q_path, o_path = (os.path.join(d, n) for n in ("f.svdag", "q.txt", "o.txt"))
        with open(file_path, "wb") as f:
            f.write(vector.file_bytes)
        with open(q_path, "w") as f:
            f.write(QUERIES_HEADER + "\n" + "".join(q + "\n" for q in vector.queries))
        if os.path.exists(o_path):
            os.remove(o_path)
        proc = subprocess.run([self.args.reference, file_path, q_path, o_path],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=120)
        if proc.returncode != 0:
            raise GenerationError("reference decoder failed on %s (%d): %s" % (
                vector.name, proc.returncode, proc.stderr.decode(errors="replace").strip()))
        with open(o_path) as f:
            lines = f.read().split("\n")
        if lines and lines[-1] == "":
            lines.pop()
        if not lines or lines[0] != RESULTS_HEADER or len(lines) != len(vector.queries) + 1:
            raise GenerationError("reference decoder wrote a malformed result file for %s" % vector.name)
        return lines[1:]

    def add(self, vector):
        if self.args.only and self.args.only not in vector.name:
            return
        commands = {q.split(" ", 1)[0] for q in vector.queries}
        if vector.kind == "positive" and "open" in commands and not commands & {"meta", "meta_count", "prefix"}:
            self.metadata_queries(vector)
        answers = self.reference_answers(vector)
        expected = []
        for query, model, actual in zip(vector.queries, vector.model, answers):
            if model is None:
                expected.append(actual)
                continue
            alternatives = model if isinstance(model, list) else [model]
            if not any(tokens_match(m, actual) for m in alternatives):
                self.disagreements.append("%s: `%s`: the model says `%s`, the reference `%s`" % (
                    vector.name, query, " | ".join(alternatives), actual))
                expected.append(" | ".join(alternatives))
                continue
            if vector.kind == "negative":
                # Every correct answer stays, as the checker found them.
                expected.append(" | ".join(alternatives))
            elif isinstance(model, list) and len(model) > 1:
                # The spec allows each; any '*' in them is filled from the reference.
                expected.append(" | ".join(actual if tokens_match(m, actual) else m
                                           for m in alternatives))
            elif vector.keep_wildcards and "*" in alternatives[0]:
                # Node locations of a DAG the decoder rebuilt (coded geometry,
                # spec 7.5) are the decoder's own: any value is right.
                expected.append(alternatives[0])
            else:
                expected.append(actual)
        self.write_vector(vector, expected)

    def write_vector(self, vector, expected):
        facts = rulecheck.reading_profiles(vector.file_bytes)
        if vector.kind == "positive":
            found = rulecheck.check(vector.file_bytes, vector.limits)
            if found:
                raise GenerationError("%s: a positive vector, but the rule checker finds: %s" % (
                    vector.name, "; ".join(repr(v) for v in found[:5])))
        tags = [query_tags(q, facts) for q in vector.queries]
        d = os.path.join(self.out, vector.name)
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, "file.svdag"), "wb") as f:
            f.write(vector.file_bytes)
        with open(os.path.join(d, "queries.txt"), "w") as f:
            f.write(QUERIES_HEADER + "\n" + "".join(q + "\n" for q in vector.queries))
        with open(os.path.join(d, "expected.txt"), "w") as f:
            f.write(RESULTS_HEADER + "\n" + "".join(e + "\n" for e in expected))
        with open(os.path.join(d, "tags.txt"), "w") as f:
            f.write(TAGS_HEADER + "\n" + "".join((" ".join(t) or "-") + "\n" for t in tags))
        # Profiles come from the file and the queries (PROTOCOL.md 5, 6): the
        # vector's gate it, the tags pick the queries a decoder is asked.
        meta = {"name": vector.name, "kind": vector.kind,
                "profiles": vector_profiles(vector.kind, vector.queries, facts),
                "query_profiles": sorted({p for t in tags for p in t}),
                "rules": sorted(set(vector.rules) | {v.rule for v in vector.broken}),
                "description": vector.description,
                "source": vector.source, "tolerance": vector.tolerance, "warn": vector.warn,
                "file_size": len(vector.file_bytes), "query_count": len(vector.queries)}
        if vector.kind == "negative":
            meta["target"] = vector.rules[0] if vector.rules else None
            meta["broken"] = [v.as_json() for v in vector.broken]
        with open(os.path.join(d, "vector.json"), "w") as f:
            json.dump(meta, f, indent=1)
            f.write("\n")
        self.vectors.append(meta)

    # -- query sets --

    def geometry_queries(self, vector, model, rng, samples=120, with_attr=True):
        """Point, node and attribute queries on every part, half on voxels."""
        vector.ask("open", "ok")
        vector.ask("info", model.info_line())
        for p, part in enumerate(model.parts):
            vector.ask("part %d" % p, model.part_line(p))
            coords = list(part.voxels)
            n = 1 << part.depth
            points = []
            if coords:
                points += [rng.choice(coords) for _ in range(samples // 2)]
                for _ in range(samples // 4):
                    x, y, z = rng.choice(coords)
                    points.append((min(n - 1, max(0, x + rng.randint(-1, 1))),
                                   min(n - 1, max(0, y + rng.randint(-1, 1))),
                                   min(n - 1, max(0, z + rng.randint(-1, 1)))))
            points += [(rng.randrange(n), rng.randrange(n), rng.randrange(n))
                       for _ in range(samples // 4)]
            points += [(n, 0, 0), (0, n, 0), (n - 1, n - 1, n - 1)]
            for x, y, z in points:
                vector.ask("contains %d %d %d %d" % (p, x, y, z), model.contains_line(p, x, y, z))
                if model.counters != "none":
                    vector.ask("index %d %d %d %d" % (p, x, y, z), model.index_line(p, x, y, z))
            for x, y, z in points[:: max(1, len(points) // 40)]:
                for level in sorted({0, part.depth - 2, part.depth - 1, part.depth,
                                     rng.randrange(part.depth + 1)}):
                    if level < 0:
                        continue
                    vector.ask("node %d %d %d %d %d" % (p, x, y, z, level),
                               model.node_line(p, x, y, z, level))
            if with_attr and model.channels:
                for x, y, z in points[: samples // 2]:
                    vector.ask("voxel_attr %s %d %d %d %d" % (model.stream_token, p, x, y, z),
                               model.voxel_attr_line(p, x, y, z))
                if model.lod:
                    for x, y, z in points[: 20]:
                        level = rng.randrange(part.depth + 1)
                        vector.ask("node_attr %s %d %d %d %d %d" % (model.stream_token, p, x, y, z, level),
                                   model.node_attr_line(p, x, y, z, level))
        if with_attr and model.channels:
            total = sum(p.attribute_count for p in model.parts)
            indices = sorted({0, max(0, total - 1), total, total + 1000} |
                             {rng.randrange(max(1, total)) for _ in range(30)})
            for i in indices:
                vector.ask("attr %s %d" % (model.stream_token, i), model.attr_line(i))
            vector.ask("attr %s:1 0" % model.stream_token.split(":")[0], "no_stream")
            if model.coded:
                # Every element, in order: the whole decode must be exact.
                for i in range(0, total, max(1, total // 400)):
                    vector.ask("attr %s %d" % (model.stream_token, i), model.attr_line(i))
        self.edge_queries(vector, model)

    def edge_queries(self, vector, model):
        """The answers PROTOCOL.md 4.2 defines for what is not there: a part
        past the part count, a level past the voxels, a stream the file does
        not have, attributes of a file without counters."""
        missing = len(model.parts)
        no_counters = model.counters == "none"
        vector.ask("part %d" % missing, "none")
        vector.ask("contains %d 0 0 0" % missing, "none")
        vector.ask("index %d 0 0 0" % missing, "none")
        vector.ask("node %d 0 0 0 0" % missing, "none")
        part = next((p for p in model.parts if p.voxels), None)
        if part is None:
            return
        p = model.parts.index(part)
        x, y, z = min(part.voxels, key=lambda v: morton(*v))
        vector.ask("node %d %d %d %d %d" % (p, x, y, z, part.depth + 1), "none")
        if no_counters:
            vector.ask("attr raw:0 0", "no_stream")
            vector.ask("voxel_attr raw:0 %d %d %d %d" % (p, x, y, z), "no_attributes")
            vector.ask("node_attr raw:0 %d %d %d %d 0" % (p, x, y, z), "no_attributes")
        elif model.channels:
            kind = model.stream_token.split(":")[0]
            vector.ask("voxel_attr %s:7 %d %d %d %d" % (kind, p, x, y, z), "no_stream")
            vector.ask("voxel_attr %s %d %d %d %d" % (model.stream_token, missing, x, y, z), "none")

    def metadata_queries(self, vector):
        """Every metadata entry of the file, read here from its metadata
        section (spec 5), and the count and an absent key."""
        entries = metadata_of(vector.file_bytes)
        if entries is None:
            return
        for key, value in entries:
            if b" " in key or not key:
                continue
            vector.ask("meta %s" % key.decode("utf-8"), "value %d %s" % (len(value), value.hex() or "-"))
        vector.ask("meta_count", str(len(entries)))
        vector.ask("meta conformance.absent-key", "none")

    def streaming_queries(self, vector, model, data):
        """Prefixes at and around every section end; what each makes
        available follows from the directory (spec 11, section 13)."""
        entries = directory(data)
        size = len(data)
        ends = {0, 10, 63, 64, 64 + 48 * len(entries), size - 1, size}
        for e in entries:
            ends |= {e["end"] - 1, e["end"]}
        geometry_end = next(e["end"] for e in entries if e["type"] == SECTION_GEOMETRY_INFO)
        parts_end = next(e["end"] for e in entries if e["type"] == SECTION_PART_TABLE)
        level_ends = sorted(e["end"] for e in entries if e["type"] == SECTION_GEOMETRY_LEVEL)
        coded_ends = sorted(e["end"] for e in entries if e["type"] == SECTION_GEOMETRY_CODED)
        part = model.parts[0]
        probe = min(part.voxels, key=lambda v: morton(*v)) if part.voxels else (0, 0, 0)
        for n in sorted(x for x in ends if 0 <= x <= size):
            levels = sum(1 for end in level_ends if end <= n)
            complete = 1 if n == size else 0
            if coded_ends:
                # Coded geometry (spec 7.5): the DAG exists once the last
                # coded level has arrived; a decoder MAY show coarser levels
                # as their sections arrive, so any count up to what arrived.
                arrived = sum(1 for end in coded_ends if end <= n)
                levels = model.level_count if arrived == len(coded_ends) else 0
                answers = ["prefix levels %d complete %d" % (k, complete)
                           for k in ([levels] if levels else range(0, min(arrived, model.level_count) + 1))]
                vector.ask("prefix %d" % n, answers if len(answers) > 1 else answers[0])
                if not levels and arrived:
                    vector.ask("finish", TRUNCATED)
                    continue
            else:
                vector.ask("prefix %d" % n, "prefix levels %d complete %d" % (levels, complete))
            if n < geometry_end:
                vector.ask("info", "not_available")
            elif n < parts_end:
                vector.ask("info", model.info_line(streaming_alternatives=True))
            else:
                vector.ask("info", model.info_line())
            if n >= geometry_end and levels:
                for level in (0, max(0, levels - 1 - model.root_level(0)), part.depth):
                    if model.file_level(0, level) < levels:
                        expect = model.node_line(0, probe[0], probe[1], probe[2], level)
                    else:
                        expect = "not_available"
                    vector.ask("node 0 %d %d %d %d" % (probe + (level,)), expect)
                vector.ask("contains 0 %d %d %d" % probe,
                           model.contains_line(0, *probe) if levels == model.level_count
                           else "not_available")
            if model.channels and n >= geometry_end and levels:
                stream_end = max(e["end"] for e in entries if e["type"] in STREAM_TYPES)
                chunked = any(e["type"] == SECTION_CHUNK_INDEX for e in entries)
                if n >= stream_end:
                    expect = model.attr_line(0)
                elif chunked and model.attr_line(0) is not None:
                    # A reader may decode a chunk as soon as it has arrived
                    # (spec 9.3), or wait for the whole stream.
                    expect = ["not_available", model.attr_line(0)]
                else:
                    expect = "not_available"
                vector.ask("attr %s 0" % model.stream_token, expect)
            vector.ask("finish", "ok" if complete else TRUNCATED)

    # -- the vectors --

    def synthetic_positive(self, name, parts_voxels, part_depths, counters="per-node", lod=False,
                           channel_type="u8", channels=3, zstd=False, origin=(0, 0, 0),
                           rules=(), extra_profiles=(), description="", meta=(), semantic=1,
                           streaming=False, seed=1, samples=120, file_depth=None, codec=None,
                           codec_args=(), source="synthetic", transport=False):
        parts = [PartModel(d, v, lod, counters) for d, v in zip(part_depths, parts_voxels)]
        if counters == "none":
            channels = 0
        model = FileModel(parts, counters, lod, channel_type if channels else None, channels, origin,
                          file_depth)
        if codec:
            codec_args = ["--color-codec", codec] + list(codec_args)
        data = self.build(name, model, parts_voxels, zstd=zstd, semantic=semantic, meta=meta,
                          codec_args=codec_args, transport=transport)
        if data is None:
            self.skip(name, "this libsvdag does not encode %s" % codec)
            return model, None
        if codec:
            model.stream_token = codec + ":0"
            model.coded = True
            model.decoded = decode_coded_stream(data, codec)
        profiles = ["geometry"] + list(extra_profiles)
        rules = list(rules) + ["CONT-001", "CONT-002", "CONT-011", "CONT-013", "DIR-005",
                               "GEOM-001", "GEOM-010", "GEOM-021", "GEOM-022"]
        if counters == "per-node":
            profiles.append("counters-per-node")
            rules += ["ATTR-002" if not lod else "ATTR-003", "CNT-003"]
        elif counters == "per-pointer":
            profiles.append("counters-per-pointer")
            rules += ["ATTR-002" if not lod else "ATTR-003", "CNT-003", "CNT-004"]
        if lod:
            profiles.append("lod")
        if len(parts) > 1 or part_depths[0] != model.depth:
            # Feature bit 4 ([CONT-030]).
            profiles.append("parts")
            rules += ["PART-002", "PART-003", "PART-004"]
        if zstd:
            profiles.append("zstd")
            rules += ["DIR-003"]
        if transport:
            # Coded geometry (spec 7.5, feature bit 5): the same answers as
            # the DAG form, the DAG rebuilt by the decoder.
            profiles.append("coded-geometry")
            rules = [r for r in rules if r != "GEOM-010"]  # no level sections
            rules += ["OCC-001", "OCC-002", "OCC-003", "OCC-004", "OCC-005", "OCC-006", "OCC-012",
                      "CONT-030"]
        if channels and not codec:
            profiles.append("raw")
            rules += ["RAW-001", "RAW-002", "ATTR-001"]
        if codec:
            rules += CODEC_RULES[codec] + ["ATTR-001", "RAW-004"]
            if lod:
                rules.append("LOD-001")
            if any(a.startswith("--chunk") for a in codec_args):
                rules += CHUNK_RULES
        if meta:
            profiles.append("metadata")
        if codec and model.decoded is None:
            description += " (decoded colours from the reference: no independent model of this stream)"
        vector = Vector(name, "positive", profiles, rules, description, source=source)
        vector.file_bytes = data
        vector.keep_wildcards = transport
        self.geometry_queries(vector, model, random.Random(seed), samples=samples)
        for key, value in meta:
            raw = value.encode("utf-8")
            vector.ask("meta %s" % key, "value %d %s" % (len(raw), raw.hex() or "-"))
        if meta:
            vector.ask("meta_count", str(len(meta)))
            vector.ask("meta svdag.absent_key", "none")
        self.add(vector)
        if streaming:
            stream = Vector(name + "-streaming", "positive", profiles + ["streaming"],
                            rules + ["STRM-001", "STRM-002", "STRM-003", "DIR-010", "CONT-007"],
                            "prefixes of " + name + " at every section boundary", source=source)
            stream.file_bytes = data
            stream.keep_wildcards = transport
            self.streaming_queries(stream, model, data)
            self.add(stream)
        return model, data

    def all_synthetic(self):
        rng = random.Random(7)

        def color(rng_):
            return (rng_.randrange(256), rng_.randrange(256), rng_.randrange(256))

        def blobs(depth, count, seed, spread=8):
            r = random.Random(seed)
            n = 1 << depth
            voxels = {}
            while len(voxels) < count:
                cx, cy, cz = r.randrange(n), r.randrange(n), r.randrange(n)
                for _ in range(64):
                    v = ((cx + r.randrange(spread)) % n, (cy + r.randrange(spread)) % n,
                         (cz + r.randrange(spread)) % n)
                    voxels[v] = color(r)
                    if len(voxels) >= count:
                        break
            return voxels

        # Odd sizes.
        self.codec_source("single-voxel-depth2", [{(1, 2, 3): (10, 20, 30)}], [2])
        self.synthetic_positive("single-voxel-depth2", [{(1, 2, 3): (10, 20, 30)}], [2],
                                description="one voxel in the smallest grid (4^3, only the leaf level)",
                                streaming=True, rules=["GEOM-024"])
        far = (1 << 21) - 1
        self.synthetic_positive("single-voxel-depth21", [{(far, 0, far): (1, 2, 3)}], [21],
                                description="one voxel at a far corner of the deepest grid (2^21 per axis)")
        full = {(x, y, z): ((x * 60) % 256, (y * 60) % 256, (z * 60) % 256)
                for x in range(4) for y in range(4) for z in range(4)}
        self.synthetic_positive("full-leaf-depth2", [full], [2],
                                description="a full 4x4x4 brick (leaf mask all ones) as the whole grid")
        self.synthetic_positive("full-leaf-depth5", [{(x + 12, y + 4, z + 20): c for (x, y, z), c in full.items()}],
                                [5], description="a full 4x4x4 brick inside a 32^3 grid",
                                counters="per-pointer", extra_profiles=[])
        self.codec_source("full-leaf-lod", [full], [3], lod=True)
        self.synthetic_positive("full-leaf-lod", [full], [3], lod=True,
                                description="a full brick in LOD mode: 1 + 8 + 64 attributes under the brick")
        # Deep trees.
        deep = blobs(21, 600, 11, spread=4)
        deep[(0, 0, 0)] = (0, 0, 0)
        deep[(far, far, far)] = (255, 255, 255)
        for mode, lod in (("per-node", False), ("per-pointer", False), ("per-node", True),
                          ("per-pointer", True)):
            self.synthetic_positive("deep21-%s-%s" % (mode, "lod" if lod else "leaf"), [deep], [21],
                                    counters=mode, lod=lod,
                                    description="depth 21 (2^21 per axis), sparse clusters, %s counters" % mode)
        self.synthetic_positive("deep21-geometry", [deep], [21], counters="none",
                                description="depth 21 without counters", rules=["GEOM-002"])
        # Every counter and attribute mode on a medium random scene.
        scene = blobs(8, 3000, 5)
        for mode in ("per-node", "per-pointer"):
            for lod in (False, True):
                if mode == "per-node" or lod:
                    self.codec_source("blobs-%s-%s" % (mode, "lod" if lod else "leaf"), [scene], [8],
                                      counters=mode, lod=lod)
                self.synthetic_positive("blobs-%s-%s" % (mode, "lod" if lod else "leaf"), [scene], [8],
                                        counters=mode, lod=lod, streaming=True,
                                        description="3000 voxels in clusters, %s counters, %s attributes" % (
                                            mode, "LOD" if lod else "leaf"))
        self.synthetic_positive("blobs-geometry", [scene], [8], counters="none", streaming=True,
                                description="geometry only (counter_mode 2)", rules=["GEOM-023"])
        self.synthetic_positive("blobs-zstd", [scene], [8], zstd=True, streaming=True,
                                description="zstd-coded level and attribute sections", rules=["CONT-030"])
        self.synthetic_positive("blobs-lod-zstd", [scene], [8], zstd=True, lod=True,
                                counters="per-pointer", rules=["CONT-030"],
                                description="zstd, per-pointer counters and LOD together")
        # Macro-block multiples: 2^14 and 2^15 elements, and 2^14 + 1.
        for count in (16384, 16385, 32768):
            side = 32
            voxels = {}
            for i in range(count):
                x, y, z = i % side, (i // side) % side, i // (side * side)
                voxels[(x, y, z)] = ((x * 8) % 256, (y * 8) % 256, (z * 5) % 256)
            self.codec_source("colors-%d" % count, [voxels], [6], samples=80)
            self.synthetic_positive("colors-%d" % count, [voxels], [6],
                                    description="%d colours (2^14 = one macro block of the colour codecs)" % count,
                                    samples=80)
        # Parts: three resolutions sharing the leaf level, and an empty part.
        big = blobs(9, 1500, 21)
        mid = blobs(7, 700, 22)
        small = blobs(4, 60, 23, spread=3)
        self.synthetic_positive("parts-three-and-empty", [big, mid, {}, small], [9, 7, 6, 4],
                                description="four parts of depths 9, 7, 6 (empty) and 4",
                                rules=["PART-001", "PART-005", "CONT-030", "GEOM-004"], streaming=True)
        self.synthetic_positive("parts-lod-per-pointer", [mid, small], [7, 4], lod=True,
                                counters="per-pointer", rules=["PART-001", "CONT-030"],
                                description="two parts in LOD mode with per-pointer counters")
        self.synthetic_positive("part-below-root", [small], [4], rules=["CONT-030"], file_depth=7,
                                description="one part of depth 4 rooted on level 3 of a depth-7 file")
        # Channel formats.
        r = random.Random(3)
        coords = list(blobs(6, 400, 31).keys())
        self.synthetic_positive("raw-u16-scalar", [{c: (r.randrange(65536),) for c in coords}], [6],
                                channel_type="u16", channels=1, semantic=4,
                                description="one u16 channel (scalar)")
        self.synthetic_positive("raw-f32-normal", [{c: tuple(struct.unpack("<3f", struct.pack(
            "<3f", r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1e-3, 1e6)))) for c in coords}], [6],
            channel_type="f32", channels=3, semantic=3, description="three f32 channels (normal)")
        self.synthetic_positive("raw-u8-16-channels", [{c: tuple(r.randrange(256) for _ in range(16))
                                                        for c in coords}], [6],
                                channel_type="u8", channels=16, semantic=0,
                                description="sixteen u8 channels, the maximum ([RAW-001])")
        self.synthetic_positive("raw-rgba", [{c: tuple(r.randrange(256) for _ in range(4))
                                              for c in coords}], [6], channels=4,
                                description="RGBA8 colour")
        self.synthetic_positive("origin-negative", [blobs(5, 100, 41, spread=4)], [5],
                                origin=(-2147483648, 100, -16),
                                description="an origin at the i32 minimum", rules=["GEOM-005"])
        self.synthetic_positive("metadata", [blobs(5, 100, 42, spread=4)], [5],
                                meta=[("svdag.generator", "conformance"), ("svdag.source", "blobs"),
                                      ("svdag.units", "m"), ("svdag.voxel_size", "0.5 0.5 0.5"),
                                      ("x.\u00fcnicode", "\u00e9t\u00e9 \u20ac \U0001f600")],
                                description="metadata entries, UTF-8 included",
                                rules=["META-001", "META-002", "META-003", "META-006"])
        # Coded geometry (spec 7.5): the voxel sets above in the transport form.
        self.synthetic_positive("coded-geometry-rgb", [blobs(8, 3000, 61)], [8], transport=True,
                                streaming=True,
                                description="RGB8 voxels with occupancy-coded geometry levels")
        self.synthetic_positive("coded-geometry-parts-lod-per-pointer", [mid, small], [7, 4], lod=True,
                                counters="per-pointer", transport=True, zstd=True,
                                rules=["PART-001"],
                                description="two parts, LOD, per-pointer counters, coded geometry, "
                                            "zstd attribute sections")
        self.synthetic_positive("coded-geometry-no-counters", [blobs(10, 4000, 62)], [10],
                                counters="none", transport=True,
                                description="geometry only, coded")
        # The overflow tables: a solid 4096^3 cube.
        for mode in ("per-node", "per-pointer"):
            self.solid_cube(mode)
        # Files a reader must accept though they are unusual.
        base_voxels = blobs(6, 500, 51)
        for kind, rules, why in (
                ("unknown-metadata", ["META-007"], "unknown svdag. key and a value in the wrong syntax"),
                ("unknown-semantic", ["RAW-005"], "a raw stream with semantic 77 (read as generic)"),
                ("unreachable-leaf", ["GEOM-026"], "a leaf no pointer reaches"),
                ("unshared-leaf", ["GEOM-025"], "a leaf stored twice, levels not in first-use order"),
                ("wide-gap", ["CONT-004", "CONT-005", "CONT-006"], "a 128-byte zero gap before the last section")):
            self.tweaked(kind, base_voxels, rules, why)
        self.spec_examples()

    def solid_cube(self, mode):
        name = "solid-cube-4096-%s" % mode
        path = self.tmp(name + ".svdag")
        self.run_tool([self.args.gen, "cube", path, "12", mode], "gen_vectors cube")
        with open(path, "rb") as f:
            data = f.read()
        profile = "counters-" + mode
        vector = Vector(name, "positive", ["geometry", profile],
                        ["CNT-001", "CNT-002", "CNT-003", "ATTR-002"] +
                        (["CNT-004"] if mode == "per-pointer" else []),
                        "solid 4096^3 cube: counts above both escape values, overflow tables")
        vector.file_bytes = data
        vector.ask("open", "ok")
        vector.ask("info", "info depth 12 level_count 11 counters %s attribute_mode leaf voxels %d "
                           "attributes %d parts 1 origin 0 0 0" % (mode, 1 << 36, 1 << 36))
        rng = random.Random(99)
        for _ in range(60):
            x, y, z = rng.randrange(4096), rng.randrange(4096), rng.randrange(4096)
            vector.ask("contains 0 %d %d %d" % (x, y, z), "1")
            vector.ask("index 0 %d %d %d" % (x, y, z), str(morton(x, y, z)))
            level = rng.randrange(13)
            shift = 3 * (12 - level)
            start = (morton(x, y, z) >> shift) << shift
            vector.ask("node 0 %d %d %d %d" % (x, y, z, level),
                       "node file_level %d offset * mask %d index %d count %d" % (
                           min(level, 10), 1 if level == 12 else 255, start, 1 << shift))
        self.add(vector)

    def tweaked(self, kind, voxels, rules, why):
        name = "accept-" + kind
        parts = [PartModel(6, voxels, False, "per-node")]
        model = FileModel(parts, "per-node", False, "u8", 3)
        base = self.tmp(name + ".base.svdag")
        with open(base, "wb") as f:
            f.write(self.build(name + "-base", model, [voxels]))
        path = self.tmp(name + ".svdag")
        self.run_tool([self.args.gen, "tweak", kind, base, path], "gen_vectors tweak")
        with open(path, "rb") as f:
            data = f.read()
        profiles = ["geometry", "counters-per-node", "raw"]
        if kind == "unknown-metadata":
            profiles.append("metadata")
        vector = Vector(name, "positive", profiles, rules, "a reader must accept " + why)
        vector.file_bytes = data
        if kind == "unknown-semantic":
            # The values stay the same; only their meaning is generic.
            pass
        self.geometry_queries(vector, model, random.Random(5), samples=60)
        if kind == "unknown-metadata":
            vector.ask("meta svdag.units", "value 1 6d")
            vector.ask("meta svdag.future.key", None)
            vector.ask("meta_count", "5")
        self.add(vector)

    def spec_examples(self):
        """Section 13's file byte for byte, and section 7.4's example in all
        four modes, with the answers the spec states."""
        spec = open(os.path.join(REPO, "spec", "svdag-format.md"), encoding="utf-8").read()
        block = re.search(r"```svdag-hex\n(.*?)```", spec, re.S)
        if not block:
            self.skip("spec-worked-example", "no svdag-hex block in the spec")
        else:
            data = bytearray()
            for line in block.group(1).splitlines():
                line = line.split(";", 1)[0].strip()
                if not line:
                    continue
                offset, hexbytes = line.split(":", 1)
                assert int(offset, 16) == len(data), "hex dump offsets out of step"
                data += bytes(int(b, 16) for b in hexbytes.split())
            voxels = {(0, 0, 0): (255, 0, 0), (4, 0, 0): (0, 255, 0), (5, 6, 7): (0, 0, 255)}
            part = PartModel(3, voxels, False, "per-node")
            model = FileModel([part], "per-node", False, "u8", 3)
            vector = Vector("spec-worked-example", "positive",
                            ["geometry", "counters-per-node", "raw", "metadata"],
                            ["CONT-001", "CONT-002", "CONT-003", "CONT-006", "CONT-008", "ATTR-002",
                             "META-001"], "the 745-byte file of spec section 13, byte for byte",
                            source="spec/svdag-format.md section 13")
            vector.file_bytes = bytes(data)
            vector.ask("open", "ok")
            vector.ask("info", model.info_line())
            vector.ask("part 0", "part root_level 0 depth 3 root 0 voxels 3 attribute_base 0 attribute_count 3")
            for v, index in (((0, 0, 0), 0), ((4, 0, 0), 1), ((5, 6, 7), 2)):
                vector.ask("contains 0 %d %d %d" % v, "1")
                vector.ask("index 0 %d %d %d" % v, str(index))
                vector.ask("voxel_attr raw:0 0 %d %d %d" % v, model.voxel_attr_line(0, *v))
            vector.ask("contains 0 1 0 0", "0")
            vector.ask("node 0 5 6 7 0", "node file_level 0 offset 0 mask 131 index 0 count 3")
            vector.ask("node 0 5 6 7 1", "node file_level 1 offset 1 mask 64 index 2 count 1")
            vector.ask("node 0 4 0 0 1", "node file_level 1 offset 0 mask 1 index 1 count 1")
            vector.ask("meta svdag.generator", "value 12 " + b"spec example".hex())
            self.add(vector)
            stream = Vector("spec-worked-example-streaming", "positive",
                            ["geometry", "counters-per-node", "raw", "streaming"],
                            ["STRM-001", "STRM-002", "STRM-003", "DIR-010"],
                            "the section 13 file fed byte ranges at the offsets the spec names",
                            source="spec/svdag-format.md section 13")
            stream.file_bytes = bytes(data)
            # Section 13: info after 0x1FF, level 0 after 0x25F, level 1 after
            # 0x29F, completeness after 0x2E8.
            for n, levels, info in ((0x1FF, 0, False), (0x200, 0, True), (0x25F, 0, True),
                                    (0x260, 1, True), (0x29F, 1, True), (0x2A0, 2, True),
                                    (0x2E8, 2, True), (0x2E9, 2, True)):
                complete = 1 if n == len(data) else 0
                stream.ask("prefix %d" % n, "prefix levels %d complete %d" % (levels, complete))
                stream.ask("info", "not_available" if not info else
                           model.info_line(streaming_alternatives=n < 0x230))
                if levels:
                    stream.ask("node 0 5 6 7 0", "node file_level 0 offset 0 mask 131 index 0 count 3")
                    stream.ask("contains 0 5 6 7", "1" if levels == 2 else "not_available")
                stream.ask("finish", "ok" if complete else TRUNCATED)
            self.add(stream)
        # Section 7.4: seven voxels in three bricks.
        voxels = {v: (i * 30, 255 - i * 30, i) for i, v in enumerate(
            [(0, 0, 0), (1, 0, 0), (7, 7, 3), (4, 4, 4), (5, 4, 4), (6, 5, 4), (5, 6, 7)])}
        for mode in ("per-node", "per-pointer"):
            for lod in (False, True):
                name = "spec-7.4-example-%s-%s" % (mode, "lod" if lod else "leaf")
                self.synthetic_positive(name, [voxels], [3], counters=mode, lod=lod, samples=40,
                                        description="the attribute-index example of spec section 7.4",
                                        rules=["ATTR-002" if not lod else "ATTR-003"])

    # -- real data --

    def real_data(self):
        data_dir = self.args.data
        vox_dir = os.path.join(data_dir, "vox") if data_dir else None
        if not vox_dir or not os.path.isdir(vox_dir):
            self.skip("vox vectors", "no shared data at %s" % (vox_dir or "(none given)"))
            return
        # name, counters, lod, zstd, streaming: sizes chosen to keep the
        # model (and the test) fast.
        plan = [("chr_mayor", "per-node", False, False, True),
                ("chr_mayor", "per-pointer", True, False, False),
                ("veh_fire", "per-node", False, False, False),
                ("veh_fire", "per-pointer", True, True, False),
                ("test_multiple_model_scene", "per-node", False, True, True),
                ("Drowned_Large_W", "per-pointer", False, False, False),
                ("Dragon_K", "per-node", False, False, False)]
        for stem, counters, lod, zstd, streaming in plan:
            path = os.path.join(vox_dir, stem + ".vox")
            if not os.path.exists(path):
                self.skip("vox-" + stem, "%s is absent" % path)
                continue
            points = self.tmp(stem + ".points")
            proc = subprocess.run([self.args.gen, "vox", path, points], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE)
            if proc.returncode == 5:
                self.skip("vox vectors", "gen_vectors was built without the .vox importer")
                return
            if proc.returncode != 0:
                raise GenerationError("gen_vectors vox %s: %s" % (path, proc.stderr.decode().strip()))
            voxels = read_points(points, "u8", 3)
            if len(voxels) > 400000:
                self.skip("vox-" + stem, "%d voxels: too many for the test's time budget" % len(voxels))
                continue
            extent = max(max(v) for v in voxels) + 1
            depth = max(2, (extent - 1).bit_length())
            name = "vox-%s-%s-%s%s" % (stem, counters, "lod" if lod else "leaf", "-zstd" if zstd else "")
            if stem == "veh_fire" and not lod:
                self.codec_source("vox-" + stem, [voxels], [depth], counters=counters, samples=200,
                                  source="vox/%s.vox" % stem)
            self.synthetic_positive(name, [voxels], [depth], counters=counters, lod=lod, zstd=zstd,
                                    streaming=streaming, rules=["CONT-030"] if zstd else [],
                                    description="%s.vox (%d voxels) from ../shared/data/vox" % (stem, len(voxels)),
                                    samples=200, source="vox/%s.vox" % stem)

    # -- voxelized meshes --

    def meshes(self):
        """Files made by `svdag voxelize` from the shared textured meshes. The
        model's voxels come from `svdag extract` (the reader's enumeration,
        a code path apart from the point queries the vectors ask)."""
        svdag = self.args.svdag
        mesh_dir = os.path.join(self.args.data, "mesh_textured") if self.args.data else None
        if not svdag or not os.path.exists(svdag):
            self.skip("mesh vectors", "no svdag tool given")
            return
        if not mesh_dir or not os.path.isdir(mesh_dir):
            self.skip("mesh vectors", "no shared data at %s" % (mesh_dir or "(none given)"))
            return
        plan = [("spot", "spot/spot_triangulated.obj", ["--resolution", "64"]),
                ("fox-lod", "Fox/Fox.glb", ["--resolution", "64", "--lod", "--counters", "per-pointer"]),
                ("tea-set-parts", "tea_set_01/tea_set_01_1k.gltf", ["--resolution", "64", "--parts", "per-mesh"])]
        for name, relative, options in plan:
            path = os.path.join(mesh_dir, relative)
            if not os.path.exists(path):
                candidates = [f for f in os.listdir(os.path.dirname(path))
                              if f.endswith((".gltf", ".glb", ".obj"))] if os.path.isdir(os.path.dirname(path)) else []
                if not candidates:
                    self.skip("mesh-" + name, "%s is absent" % path)
                    continue
                path = os.path.join(os.path.dirname(path), sorted(candidates)[0])
            out = self.tmp("mesh-%s.svdag" % name)
            proc = subprocess.run([svdag, "voxelize", path, out, "--quiet"] + options,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=300)
            if proc.returncode != 0:
                self.skip("mesh-" + name, "`svdag voxelize` failed (%d): %s" % (
                    proc.returncode, proc.stderr.decode(errors="replace").strip()[:200]))
                if proc.returncode in (1, 5):
                    return  # no voxelize command, or no importer in this build
                continue
            with open(out, "rb") as f:
                data = f.read()
            self.positive_from_file("mesh-" + name, data, "mesh_textured/" + relative)

    def positive_from_file(self, name, data, source):
        entries = directory(data)
        geometry = next(e for e in entries if e["type"] == SECTION_GEOMETRY_INFO)
        depth, level_count, counter_mode, attribute_mode = struct.unpack_from("<IIII", data, geometry["offset"])
        origin = struct.unpack_from("<3i", data, geometry["offset"] + 32)
        table = next(e for e in entries if e["type"] == SECTION_PART_TABLE)
        part_count = struct.unpack_from("<I", data, table["offset"])[0]
        counters = ("per-node", "per-pointer", "none")[counter_mode]
        lod = attribute_mode == 1
        raw = next((e for e in entries if e["type"] == SECTION_ATTRIBUTE_RAW), None)
        channels = 3 if raw else 0
        src = self.tmp(name + ".extract.svdag")
        with open(src, "wb") as f:
            f.write(data)
        parts = []
        for p in range(part_count):
            root_level = struct.unpack_from("<I", data, table["offset"] + 8 + 40 * p)[0]
            points = self.tmp("%s.part%d.xyz" % (name, p))
            self.run_tool([self.args.svdag, "extract", src, points, "--part", str(p), "--grid",
                           "--format", "xyzrgb" if channels else "xyz"], "svdag extract")
            voxels = {}
            with open(points) as f:
                for line in f:
                    v = [int(t) for t in line.split()]
                    if v:
                        voxels[tuple(v[:3])] = tuple(v[3:6])
            parts.append(PartModel(depth - root_level, voxels, lod, counters))
        model = FileModel(parts, counters, lod, "u8" if channels else None, channels, origin, depth)
        profiles = ["geometry", "counters-" + counters] if counters != "none" else ["geometry"]
        if lod:
            profiles.append("lod")
        if part_count > 1 or parts[0].depth != depth:
            profiles.append("parts")
        rules = ["ATTR-003" if lod else "ATTR-002", "CNT-003", "GEOM-022", "RAW-002"]
        vector = Vector(name, "positive", profiles, rules,
                        "%s voxelized by `svdag voxelize` (%d voxels, %d parts)" % (
                            source, sum(p.voxel_count for p in parts), part_count), source=source)
        vector.file_bytes = data
        self.geometry_queries(vector, model, random.Random(3), samples=150)
        self.add(vector)

    # -- colour codecs --

    def codec_source(self, name, parts_voxels, part_depths, **kwargs):
        """Remembers a raw vector's voxels to make its colour-coded twins."""
        self.codec_sources.append((name, parts_voxels, part_depths, kwargs))

    def codecs(self):
        """Every codec on the odd sizes (1 element, macro-block multiples),
        LOD, real colours, chunked streams, fixed-ia's weight widths. Codecs
        the library does not encode are reported as not generated."""
        # The first variant is every source's: a lossy bound, so that the
        # streams have blocks of every kind for the negative vectors (at
        # bound 0 legacy-ib keeps the raw size with single-colour blocks
        # and native stores varied colours as literal blocks, [CSTR-006]).
        lossy = ["--max-error", "0.05"]
        variants = {
            "legacy-ib": [("", lossy), ("-exact", ["--max-error", "0"])],
            "fixed-ia": [("", lossy), ("-bpw1", lossy + ["--bpw", "1"]),
                         ("-bpw3", lossy + ["--bpw", "3"]), ("-bpw8", lossy + ["--bpw", "8"])],
            "native": [("", lossy), ("-exact", ["--max-error", "0"])],
        }
        for codec in CODEC_PROFILES:
            if codec not in self.args.codecs.split(","):
                self.skip("codec " + codec, "left out by --codecs")
                continue
            made = 0
            for name, parts_voxels, part_depths, kwargs in self.codec_sources:
                kw = dict(kwargs)
                kw.pop("streaming", None)
                for suffix, args in variants[codec] if name == "colors-16385" else variants[codec][:1]:
                    _, data = self.synthetic_positive(
                        "%s-%s%s" % (codec, name, suffix), parts_voxels, part_depths, codec=codec,
                        codec_args=args, streaming=(name == "blobs-per-node-leaf"), **kw)
                    made += data is not None
                    if data is None:
                        break
                    if name == "colors-16385" and not suffix:
                        self.codec_malformed(codec, data)
                        if codec == "legacy-ib":
                            self.legacy_sentinel_bits(data)
                if not made:
                    break
            if not made:
                continue
            # Chunked streams: 2^14-element chunks stored as they are, and
            # chunks of 5000 elements stored as zstd frames.
            name, parts_voxels, part_depths, kwargs = next(
                src for src in self.codec_sources if src[0] == "colors-32768")
            for suffix, args in (("-chunked", lossy + ["--chunk-elements", "16384"]),
                                 ("-chunked-zstd", lossy + ["--chunk-elements", "5000", "--chunk-zstd", "3"])):
                _, data = self.synthetic_positive("%s-%s%s" % (codec, name, suffix), parts_voxels, part_depths,
                                        codec=codec, codec_args=args, streaming=suffix == "-chunked",
                                        **{k: v for k, v in kwargs.items() if k != "streaming"})
                if data is not None and suffix == "-chunked":
                    self.chunk_malformed(codec, data)
                if data is not None and suffix == "-chunked-zstd":
                    self.zstd_chunk_malformed(codec, data)
        self.spec_codec_examples()

    def spec_codec_examples(self):
        """The worked examples of spec 9.4 (legacy-ib) and 9.6 (native, and
        native with a literal block): their stream bytes in a file of as
        many voxels, decoded to the colours their tables list."""
        spec = open(os.path.join(REPO, "spec", "svdag-format.md"), encoding="utf-8").read()
        for name, codec, fence, section_type in (
                ("spec-legacy-ib-example", "legacy-ib", "svdag-payload", 0x30),
                ("spec-native-example", "native", "svdag-native-payload", 0x32),
                ("spec-native-literal-example", "native", "svdag-native-literal-payload", 0x32)):
            block = re.search(r"```%s\n(.*?)```" % fence, spec, re.S)
            if not block:
                self.skip(name, "no %s block in the spec" % fence)
                continue
            payload = bytearray()
            for line in block.group(1).splitlines():
                line = line.split(";", 1)[0].strip()
                if line:
                    payload += bytes(int(b, 16) for b in line.split(":", 1)[1].split())
            rest = spec[block.end():]
            table = rest[rest.index("| colours |"):].split("\n\n", 1)[0]
            colors = []
            for row in table.splitlines()[2:]:
                decoded = row.split(" | ")[-1].split(":", 1)[0]
                colors += [tuple(int(v) for v in t)
                           for t in re.findall(r"\((\d+), (\d+), (\d+)\)", decoded)]
            n = struct.unpack_from("<Q", payload, 16)[0]
            if len(colors) != n:
                raise GenerationError("%s: %d colours in the table for %d elements" % (name, len(colors), n))
            if CODEC_MODELS[codec](bytes(payload[32:]), n) != colors:
                raise GenerationError("the %s model does not reproduce the table of the spec" % codec)
            self.spec_stream_vector(name, codec, section_type, bytes(payload), colors)

    def spec_stream_vector(self, name, codec, section_type, stream_bytes, colors):
        n = len(colors)
        # Voxels at Morton codes 0..n-1, so that attribute i is element i.
        voxels = {}
        for i in range(n):
            x = y = z = 0
            for k in range(7):
                x |= ((i >> (3 * k)) & 1) << k
                y |= ((i >> (3 * k + 1)) & 1) << k
                z |= ((i >> (3 * k + 2)) & 1) << k
            voxels[(x, y, z)] = (0, 0, 0)
        part = PartModel(3, voxels, False, "per-node")
        model = FileModel([part], "per-node", False, "u8", 3)
        base = self.tmp(name + ".base.svdag")
        with open(base, "wb") as f:
            f.write(self.build(name + "-base", model, [voxels]))
        payload_path = self.tmp(name + ".payload")
        with open(payload_path, "wb") as f:
            f.write(stream_bytes)
        out = self.tmp(name + ".svdag")
        self.run_tool([self.args.gen, "replace-stream", base, hex(section_type), payload_path, out],
                      "gen_vectors replace-stream")
        with open(out, "rb") as f:
            data = f.read()
        model.stream_token, model.coded, model.decoded = codec + ":0", True, colors
        vector = Vector(name, "positive", ["geometry", "counters-per-node"], CODEC_RULES[codec],
                        "the worked example of the %s section of the spec, colours from its table" % codec,
                        source="spec/svdag-format.md")
        vector.file_bytes = data
        vector.ask("open", "ok")
        for i in range(n + 1):
            vector.ask("attr %s:0 %d" % (codec, i), model.attr_line(i))
        for (x, y, z) in sorted(voxels, key=lambda v: morton(*v)):
            vector.ask("voxel_attr %s:0 0 %d %d %d" % (codec, x, y, z), model.voxel_attr_line(0, x, y, z))
        self.add(vector)

    # -- negative vectors of the colour streams --

    def broken_field(self, name, data, section_type, offset, width, value, rule, codec):
        """A negative vector: one field of a section of a valid file set to
        value (gen_vectors set repairs the checksums)."""
        vector_name = "malformed-%s-%s" % (rule, name)
        if self.args.only and self.args.only not in vector_name:
            return
        src, dst = self.tmp(name + ".in.svdag"), self.tmp(name + ".svdag")
        with open(src, "wb") as f:
            f.write(data)
        self.run_tool([self.args.gen, "set", src, dst, hex(section_type), "0", str(offset), str(width),
                       str(value)], "gen_vectors set")
        with open(dst, "rb") as f:
            broken = f.read()
        self.negative(vector_name, broken, rule, "a %s stream with one field broken" % codec)

    def zstd_chunk_malformed(self, codec, data):
        """[CHK-008]: a zstd chunk that decodes to another size than its
        entry says; [CHK-005]: a chunked stream whose section is itself
        zstd-coded."""
        index = next(e for e in directory(data) if e["type"] == SECTION_CHUNK_INDEX)
        table = data[index["offset"]:index["end"]]
        decoded0 = struct.unpack_from("<Q", table, 16 + 32)[0]
        self.broken_field("%s-zstd-chunk-0-decoded-length" % codec, data, SECTION_CHUNK_INDEX, 16 + 32, 8,
                          decoded0 + 1, "CHK-008", codec)
        name = "malformed-CHK-005-%s-chunked-stream-in-a-zstd-section" % codec
        if self.args.only and self.args.only not in name:
            return
        src, dst = self.tmp(name + ".in.svdag"), self.tmp(name + ".svdag")
        with open(src, "wb") as f:
            f.write(data)
        self.run_tool([self.args.gen, "compress", src, dst, hex(CODEC_TYPES[codec]), "0", "3"],
                      "gen_vectors compress")
        with open(dst, "rb") as f:
            self.negative(name, f.read(), "CHK-005", "a chunked %s stream stored in a zstd section" % codec)

    # -- negative vectors --

    def negative(self, name, data, target, description, source="synthetic", limits=None,
                 streaming=False):
        """A vector of a file that breaks a rule: the answers accept every
        violation the rule checker finds (spec 12.3), at open or, for a
        stream's rules, at the first decode from that stream (spec 12.4),
        and a valid open from a decoder that is not held to any of them."""
        limits = dict(limits or {})
        found = rulecheck.check(data, limits)
        if not found:
            raise GenerationError("%s: the rule checker finds no violation" % name)
        if target and target not in {v.rule for v in found}:
            raise GenerationError("%s: made to break [%s], but the checker finds %s" % (
                name, target, "; ".join(repr(v) for v in found)))
        vector = Vector(name, "negative", [], [target] if target else [],
                        description + "; a reader must reject it with one of: " + ", ".join(
                            sorted({"%s [%s]" % (v.klass, v.rule) for v in found})), source=source)
        vector.file_bytes = data
        vector.limits = limits
        vector.broken = found
        facts = rulecheck.reading_profiles(data)
        base = set(vector_profiles("negative", ["prefix" if streaming else "open"] +
                                   ["limit"] * bool(limits), facts))

        def held(v):
            # Every decoder that runs the vector must find it at open.
            return v.stream is None and v.profiles is not None and set(v.profiles) <= base

        if streaming and any(v.rule == "CONT-007" for v in found):
            # The input ends before file_size: at finish, [STRM-003] too.
            found.append(rulecheck.Violation("STRM-003", profiles=[], detail="the input ends before file_size"))
        errors = sorted({v.answer() for v in found})
        ok_allowed = not any(held(v) for v in found)
        for key, value in sorted(limits.items()):
            vector.ask("limit %s %d" % (key, value), "ok")
        if streaming:
            at_end = ("CONT-007", "STRM-003")
            truncated = any(v.rule == "CONT-007" for v in found)
            early = sorted({v.answer() for v in found if v.rule not in at_end})
            prefix = list(early)
            if truncated and not any(held(v) for v in found if v.rule not in at_end):
                prefix.append("prefix levels * complete 0")
            if ok_allowed:
                prefix.append("prefix levels * complete 1")
            vector.ask("prefix %d" % len(data), prefix)
            finish = errors + (["ok"] if ok_allowed else [])
            vector.ask("finish", finish)
        else:
            vector.ask("open", errors + (["ok"] if ok_allowed else []))
        info = info_line_of(data)
        answers = ["no_reader"] + ([info] if ok_allowed and info else [])
        if streaming and "prefix levels * complete 0" in prefix:
            # A reader still waiting for the rest: what the prefix holds.
            answers += ["not_available"] + ([info] if info and info not in answers else [])
        vector.ask("info", answers)
        # A reader that checks a stream when it first decodes from it reports
        # the violation there (an element of the chunk concerned).
        probes = {}
        for v in found:
            if v.stream:
                probes.setdefault(v.stream, set()).add(v.element)
        for stream in sorted(probes):
            stream_errors = sorted({v.answer() for v in found if v.stream == stream})
            vector.ask("attr %s %d" % (stream, min(probes[stream])), stream_errors + ["no_reader"])
        self.add(vector)

    def legacy_sentinel_bits(self, data):
        """[LEG-012]: bits 14-15 of a bpw-0 header are ignored by readers;
        set them in every such header of a valid stream."""
        entry = next(e for e in directory(data) if e["type"] == 0x30)
        section = bytearray(data[entry["offset"]:entry["end"]])
        macro_count, block_count, _ = struct.unpack_from("<QQQ", section, 32)
        headers = 32 + 24 + 16 * macro_count
        current = data
        changed = []
        for k in range(block_count):
            h = struct.unpack_from("<I", section, headers + 4 * k)[0]
            if h >> 16 == 0xFFFF and len(changed) < 8:
                src, dst = self.tmp("sentinel.in.svdag"), self.tmp("sentinel.svdag")
                with open(src, "wb") as f:
                    f.write(current)
                self.run_tool([self.args.gen, "set", src, dst, "0x30", "0", str(headers + 4 * k), "4",
                               str(h | 0xC000)], "gen_vectors set")
                with open(dst, "rb") as f:
                    current = f.read()
                changed.append(h & 0x3FFF)
        if not changed:
            self.skip("accept-legacy-ib-sentinel-bits", "the stream has no bpw-0 block")
            return
        n = struct.unpack_from("<Q", section, 16)[0]
        voxels = {}
        for i in range(n):  # colors-16385: voxel i at (i % 32, i / 32 % 32, i / 1024)
            voxels[(i % 32, (i // 32) % 32, i // 1024)] = (0, 0, 0)
        model = FileModel([PartModel(6, voxels, False, "per-node")], "per-node", False, "u8", 3)
        model.stream_token, model.coded = "legacy-ib:0", True
        model.decoded = decode_coded_stream(current, "legacy-ib")
        vector = Vector("accept-legacy-ib-sentinel-bits", "positive", ["geometry", "counters-per-node"],
                        ["LEG-012"], "bpw-0 legacy-ib headers with bits 14-15 set, which readers ignore")
        vector.file_bytes = current
        vector.ask("open", "ok")
        for start in changed:
            for i in (start, start + 1):
                vector.ask("attr legacy-ib:0 %d" % i, model.attr_line(i))
        self.add(vector)

    def codec_malformed(self, codec, data):
        section_type = CODEC_TYPES[codec]
        entry = next(e for e in directory(data) if e["type"] == section_type)
        section = data[entry["offset"]:entry["end"]]
        n = struct.unpack_from("<Q", section, 16)[0]
        broken = [  # name, offset, width, value, rule, alternatives
            ("channel-type-u16", 4, 4, 1, "CSTR-001", ()),
            ("stream-reserved", 24, 8, 1, "CSTR-001", ()),
            ("element-count-short", 16, 8, n - 1, "CSTR-002", ()),
            ("four-channels", 0, 4, 4, "CSTR-003", ("NAT-001",)),
            ("chunked-without-index", 12, 4, 1, "CHK-001", ()),
        ]
        p = 32
        if codec == "legacy-ib":
            macro_count, block_count, weight_words = struct.unpack_from("<QQQ", section, p)
            macros = p + 24
            headers = macros + 16 * macro_count
            h0 = struct.unpack_from("<I", section, headers)[0]
            broken += [
                ("macro-count", p, 8, macro_count - 1, "LEG-001", ()),
                ("block-count-huge", p + 8, 8, 1 << 60, "LEG-002", ()),
                ("macro-0-first-header", macros, 8, 1, "LEG-003", ()),
                ("macro-1-header-past-the-end", macros + 16, 8, block_count + 5, "LEG-003", (), 16384),
                ("macro-1-weights-past-the-end", macros + 24, 8, 32 * weight_words + 1000, "LEG-004", (),
                 16384),
                ("first-start-not-0", headers, 4, (h0 & ~0x3FFF) | 1, "LEG-010", ()),
                # Header 1 of macro block 0 starting at 0, like header 0.
                ("starts-not-increasing", headers + 4, 4,
                 struct.unpack_from("<I", section, headers + 4)[0] & ~0x3FFF, "LEG-010", (),
                 struct.unpack_from("<I", section, headers + 4)[0] & 0x3FFF),
            ]
            firsts = [struct.unpack_from("<Q", section, macros + 16 * m)[0] for m in range(macro_count)]
            # A block with weights whose offset points past the weight stream.
            for k in range(block_count - 1, -1, -1):
                h = struct.unpack_from("<I", section, headers + 4 * k)[0]
                if h >> 16 != 0xFFFF:
                    m = bisect.bisect_right(firsts, k) - 1
                    broken.append(("weights-past-the-stream", headers + 4 * k, 4,
                                   (h & 0xFFFF) | (0xFFFE << 16), "LEG-011", (), 16384 * m + (h & 0x3FFF)))
                    break
        elif codec == "fixed-ia":
            bpw, _, block_count = struct.unpack_from("<IIQ", section, p)
            broken += [
                ("bpw-9", p, 4, 9, "FIA-001", ()),
                ("payload-reserved", p + 4, 4, 1, "FIA-001", ()),
                ("block-count-huge", p + 8, 8, 1 << 62, "FIA-002", ()),
                ("first-start-not-0", p + 16, 4, 1, "FIA-003", ()),
            ]
            if block_count > 1:
                broken.append(("starts-not-increasing", p + 20, 4, 0, "FIA-003", (),
                               struct.unpack_from("<I", section, p + 20)[0]))
        elif codec == "native":
            block_count, descriptor_bytes, bit_count = struct.unpack_from("<QQQ", section, p + 8)
            page_shift = section[p + 3]
            page_count = (n + (1 << page_shift) - 1) >> page_shift
            desc = p + 32 + 16 * page_count
            broken += [
                ("endpoint-bits-3", p, 1, 3, "NAT-002", ()),
                ("page-shift-5", p + 3, 1, 5, "NAT-003", ("NAT-005",)),
                ("payload-reserved", p + 4, 4, 1, "NAT-004", ()),
                ("descriptor-bytes-huge", p + 16, 8, 1 << 60, "NAT-005", ("NAT-008",)),
                ("descriptor-bytes-2-32", p + 16, 8, 1 << 32, "NAT-008", ("NAT-005",)),
                ("bpw-6", desc, 1, (section[desc] & ~7) | 6, "NAT-007", ()),
                ("block-count-plus-one", p + 8, 8, block_count + 1, "NAT-009", ()),
                ("slack-not-zero", len(section) - 1, 1, 1, "NAT-011", ()),
            ]
            if page_count > 1:
                broken.append(("page-1-block-offset", p + 32 + 16 + 12, 4,
                               struct.unpack_from("<I", section, p + 32 + 16 + 12)[0] + 1, "NAT-010", (),
                               1 << page_shift))
        for item in broken:
            name, offset, width, value, rule = item[:5]
            self.broken_field("%s-%s" % (codec, name), data, section_type, offset, width, value & (
                (1 << (8 * width)) - 1), rule, codec)

    def chunk_malformed(self, codec, data):
        index = next(e for e in directory(data) if e["type"] == SECTION_CHUNK_INDEX)
        table = data[index["offset"]:index["end"]]
        first1 = struct.unpack_from("<Q", table, 16 + 56)[0]
        checksum0 = struct.unpack_from("<Q", table, 16 + 48)[0]
        for name, offset, width, value, rule in (
                ("index-reserved", 4, 4, 1, "CHK-002"),
                ("chunk-1-first-element", 16 + 56, 8, first1 + 1, "CHK-003"),
                ("chunk-0-codec-2", 16 + 40, 4, 2, "CHK-004"),
                ("chunk-0-checksum", 16 + 48, 8, checksum0 ^ 1, "CHK-006")):
            self.broken_field("%s-%s" % (codec, name), data, SECTION_CHUNK_INDEX, offset, width, value,
                              rule, codec)

    # -- negative vectors --

    def malformed(self):
        """The malicious files of the catalogue (conformance/catalogue/malformed_catalogue.c),
        for a complete and for a streaming reader."""
        d = self.tmp("malformed")
        self.run_tool([self.args.gen, "malformed", d], "gen_vectors malformed")
        with open(os.path.join(d, "malformed.tsv")) as f:
            rows = [line.rstrip("\n").split("\t") for line in f if line.strip()]
        for name, result, rule, _, _, limits in rows:
            with open(os.path.join(d, name + ".svdag"), "rb") as f:
                data = f.read()
            limit_values = {} if limits == "-" else {
                k: int(v) for k, v in (kv.split("=", 1) for kv in limits.split(","))}
            source = "conformance/catalogue/malformed_catalogue.c"
            if result == "ok":
                rules = ACCEPTED_MALFORMED_RULES.get(name, [])
                vector = Vector(name.replace("_", "-"), "positive", [], rules,
                                "%s: %s (a reader must accept it)" % (source, name), source=source)
                vector.file_bytes = data
                vector.limits = limit_values
                for key, value in sorted(limit_values.items()):
                    vector.ask("limit %s %d" % (key, value), "ok")
                vector.ask("open", "ok")
                vector.ask("info", None)
                self.add(vector)
                continue
            label = name.replace("_", "-")
            self.negative("malformed-%s-%s" % (rule, label), data, rule, "%s: %s" % (source, name),
                          source=source, limits=limit_values)
            self.negative("malformed-stream-%s-%s" % (rule, label), data, rule,
                          "%s: %s, fed to a streaming reader" % (source, name), source=source,
                          limits=limit_values, streaming=True)

    # -- the report --

    def write_index(self):
        profiles = {}
        for v in self.vectors:
            for p in v["profiles"] + v["query_profiles"]:
                profiles[p] = profiles.get(p, 0) + 1
        index = {
            "format": "svdag-conformance-vectors 1",
            "vector_count": len(self.vectors),
            "vectors": [{k: v[k] for k in ("name", "kind", "profiles", "query_profiles", "rules", "source")}
                        for v in self.vectors],
            "profiles": profiles,
            "not_generated": self.not_generated,
            "total_bytes": sum(v["file_size"] for v in self.vectors),
        }
        with open(os.path.join(self.out, "index.json"), "w") as f:
            json.dump(index, f, indent=1)
            f.write("\n")
        self.write_rules()
        return index

    def write_rules(self):
        """rules.json: the spec's rules with their classes (section 12.2), so
        that a vector set copied elsewhere carries the table it is judged by."""
        sys.path.insert(0, os.path.join(REPO, "tests", "spec"))
        import check_rules
        text = open(os.path.join(REPO, "spec", "svdag-format.md"), encoding="utf-8").read()
        rules, _ = check_rules.parse_rules(text)
        table = check_rules.rule_classes(text)
        out = {"format": "svdag-conformance-rules 1", "spec": "spec/svdag-format.md",
               "classes": check_rules.error_classes(text),
               "rules": {r.id: {"class": table[r.id][0], "checked": table[r.id][1], "must": r.must,
                                "writer": r.writer, "summary": r.summary(200)}
                         for r in sorted(rules.values(), key=lambda r: r.line)}}
        with open(os.path.join(self.out, "rules.json"), "w") as f:
            json.dump(out, f, indent=1)
            f.write("\n")


def metadata_of(data):
    """The (key, value) entries of a valid file's metadata section, or None
    when it has none."""
    entry = next((e for e in directory(data) if e["type"] == 0x0001), None)
    if entry is None:
        return None
    stored = data[entry["offset"]:entry["end"]]
    if entry["codec"] > 1:
        return []  # a codec readers do not know: the section is skipped
    if entry["codec"] == 1:
        size = struct.unpack_from("<Q", data, 64 + 48 * directory(data).index(entry) + 24)[0]
        stored = rulecheck.zstd_frame(stored, size)
    count = struct.unpack_from("<I", stored, 0)[0]
    entries, p = [], 8
    for _ in range(count):
        kl, vl = struct.unpack_from("<II", stored, p)
        entries.append((stored[p + 8:p + 8 + kl], stored[p + 8 + kl:p + 8 + kl + vl]))
        p += 8 + kl + vl
    return entries


def info_line_of(data):
    """The `info` answer of a file whose geometry-info is intact (PROTOCOL.md
    4.1), or None."""
    try:
        entries = directory(data)
        e = next(x for x in entries if x["type"] == SECTION_GEOMETRY_INFO)
        stored = data[e["offset"]:e["end"]]
        b = stored if e["codec"] == 0 else rulecheck.zstd_frame(stored, 64)
        depth, levels, counters, attributes, voxels, attribute_count = struct.unpack_from("<IIIIQQ", b, 0)
        origin = struct.unpack_from("<3i", b, 32)
        parts = struct.unpack_from("<I", b, 44)[0]
    except (StopIteration, struct.error, TypeError):
        return None
    if counters > 2 or attributes > 1:
        return None
    return ("info depth %d level_count %d counters %s attribute_mode %s voxels %d attributes %d "
            "parts %d origin %d %d %d" % (depth, levels, ("per-node", "per-pointer", "none")[counters],
                                         "lod" if attributes else "leaf", voxels, attribute_count, parts,
                                         origin[0], origin[1], origin[2]))


def read_points(path, fmt, channels):
    code, size = CHANNEL_FORMATS[fmt]
    record = 12 + size * channels
    voxels = {}
    with open(path, "rb") as f:
        data = f.read()
    for at in range(0, len(data), record):
        x, y, z = struct.unpack_from("<III", data, at)
        voxels[(x, y, z)] = struct.unpack_from("<%d%s" % (channels, code), data, at + 12)
    return voxels


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="directory to write the vectors to (emptied first)")
    parser.add_argument("--gen", required=True, help="the gen_vectors program")
    parser.add_argument("--reference", required=True, help="the ref_decoder program")
    parser.add_argument("--svdag", help="the svdag tool (colour codecs: svdag encode)")
    parser.add_argument("--data", help="the shared data directory (../shared/data)")
    parser.add_argument("--only", help="generate only vectors whose name contains this")
    parser.add_argument("--codecs", default=",".join(CODEC_PROFILES),
                        help="colour codecs to make vectors of (default: %(default)s)")
    args = parser.parse_args()
    for tool in (args.gen, args.reference):
        if not os.access(tool, os.X_OK):
            print("generate.py: %s is not an executable" % tool, file=sys.stderr)
            return 2
    if os.path.isdir(args.out):
        shutil.rmtree(args.out)
    os.makedirs(args.out)
    gen = Generator(args)
    try:
        gen.all_synthetic()
        gen.real_data()
        gen.meshes()
        gen.malformed()
        gen.codecs()
        index = gen.write_index()
    except GenerationError as e:
        print("generate.py: %s" % e, file=sys.stderr)
        return 1
    finally:
        gen.close()
    for line in gen.disagreements[:2000]:
        print("DISAGREEMENT " + line, file=sys.stderr)
    print("%d vectors (%d bytes of files) in %s; profiles: %s" % (
        index["vector_count"], index["total_bytes"], args.out,
        ", ".join("%s %d" % kv for kv in sorted(index["profiles"].items()))))
    for item in index["not_generated"]:
        print("not generated: %s: %s" % (item["what"], item["reason"]))
    if gen.disagreements:
        print("generate.py: %d answers of the reference disagree with the model" % len(gen.disagreements),
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
