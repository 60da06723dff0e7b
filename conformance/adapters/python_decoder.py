#!/usr/bin/env python3
"""The Python package (bindings/python, `import svdag`) speaking the
conformance protocol (conformance/PROTOCOL.md).

    python_decoder.py --profiles
    python_decoder.py FILE QUERIES OUT

Run it with the interpreter that has the package (the project's venv:
.venv/bin/python). When `import svdag` fails, --profiles exits 77 with the
reason on stderr, which the harness reports as "decoder unavailable" (and
CTest as skipped).

It uses the package's public API only, and claims every profile: the
queries map onto `svdag.open` (the seven read limits as keyword
arguments), `svdag.open_prefix` / `append` / `finish` /
`available_levels` (streaming), `Reader.node_at` (nodes), `Reader.parts`,
`Reader.metadata` and `Reader.attributes` (which decodes every colour
codec; `attribute_streams[i]["color_codec"]` names each stream's).
"""

import sys

SKIP = 77

try:
    import numpy as np
    import svdag
except Exception as e:  # ImportError, or a broken extension module
    svdag = None
    IMPORT_ERROR = "%s: %s" % (type(e).__name__, e)

PROFILES = ["geometry", "counters-per-node", "counters-per-pointer", "lod", "parts", "zstd",
            "streaming", "validation", "limits", "nodes", "metadata",
            "raw", "legacy-ib", "fixed-ia", "native", "coded-geometry"]
COUNTER_NAMES = {"per_node": "per-node", "per_pointer": "per-pointer", "none": "none"}
CODEC_NAMES = ("raw", "legacy-ib", "fixed-ia", "native")
# The limit fields of svdag_read_options; the last four are uint32_t, so larger
# values are clamped as the C reference does.
LIMITS_U64 = ("max_file_size", "max_decoded_section", "max_total_memory")
LIMITS_U32 = ("max_depth", "max_sections", "max_parts", "max_metadata_entries")
U32_MAX = 0xFFFFFFFF
EMPTY_ROOT = U32_MAX  # the root word of an empty part (spec part table)


class QueryError(Exception):
    """A query line this adapter cannot parse."""


def class_token(exc):
    """PROTOCOL.md 4.3: the svdag_result name without SVDAG_ERR_, lowercased."""
    result = getattr(exc, "result", None)
    try:
        return svdag.Result(int(result)).name.lower()
    except (TypeError, ValueError):
        return "unknown"


def error_line(exc):
    return "error %s %s" % (class_token(exc), getattr(exc, "rule", "") or "-")


def failure_line(exc):
    """The answer to a query that raised: the results that are not errors of
    the file (PROTOCOL.md 4.2) by name, anything else as an error line."""
    result = getattr(exc, "result", None)
    if result == svdag.Result.NOT_FOUND:
        return "none"
    if result == svdag.Result.NOT_AVAILABLE:
        return "not_available"
    if result == svdag.Result.NO_ATTRIBUTES:
        return "no_attributes"
    return error_line(exc)


def prefix_pieces(n):
    """Piece sizes 1, 4, 13, 40, ... up to n bytes in all, so that sections
    complete both inside a piece and at its end."""
    at, piece = 0, 1
    while at < n:
        take = min(piece, n - at)
        yield at, take
        at += take
        piece = piece * 3 + 1


class Session:
    def __init__(self, data):
        self.data = data
        self.limits = {}
        self.reader = None      # the current reader (a failed streaming one included)
        self.failed = False     # the last open/prefix failed
        self.decoded = {}       # stream index -> the decoded stream of the current reader

    def replace_reader(self, reader, failed):
        if self.reader is not None:
            self.reader.close()
        self.reader, self.failed, self.decoded = reader, failed, {}

    # ---- readers -----------------------------------------------------------
    def limit(self, name, value):
        if name in LIMITS_U64:
            self.limits[name] = value
        elif name in LIMITS_U32:
            self.limits[name] = min(value, U32_MAX)
        else:
            raise QueryError("unknown limit %s" % name)
        return "ok"

    def open(self):
        self.replace_reader(None, False)
        try:
            # The protocol's open reports every problem of the file, optional
            # sections included (they are otherwise decoded on first use).
            self.replace_reader(svdag.open(self.data, decode_optional_at_open=True,
                                           **self.limits), False)
            return "ok"
        except svdag.Error as e:
            self.failed = True
            return error_line(e)

    def prefix(self, n):
        self.replace_reader(None, False)
        try:
            reader = svdag.open_prefix(decode_optional_at_open=True, **self.limits)
        except svdag.Error as e:
            self.failed = True
            return error_line(e)
        # A reader that failed stays current: `finish` reports its error.
        self.replace_reader(reader, False)
        view = memoryview(self.data)[:min(n, len(self.data))]
        try:
            for at, take in prefix_pieces(len(view)):
                reader.append(view[at:at + take])
        except svdag.Error as e:
            self.failed = True
            return error_line(e)
        return "prefix levels %d complete %d" % (reader.available_levels, 1 if reader.complete else 0)

    def finish(self):
        if self.reader is None:
            return "no_reader"
        try:
            self.reader.finish()
            return "ok"
        except svdag.Error as e:
            return error_line(e)

    # ---- geometry ----------------------------------------------------------
    def info(self):
        i = self.reader.info
        o = i["origin"]
        return ("info depth %d level_count %d counters %s attribute_mode %s voxels %d attributes %d "
                "parts %d origin %d %d %d" % (
                    i["depth"], i["level_count"], COUNTER_NAMES.get(i["counters"], i["counters"]),
                    i["attribute_mode"], i["voxel_count"], i["attribute_count"], i["part_count"],
                    o[0], o[1], o[2]))

    def part(self, p):
        parts = self.reader.parts
        if p >= len(parts):
            # A streaming reader may have geometry-info but no part table yet.
            return "none" if self.reader.complete else "not_available"
        e = parts[p]
        root = e.get("root")
        if root is None:
            root = self.part_root(p, e)
        return "part root_level %d depth %d root %d voxels %d attribute_base %d attribute_count %d" % (
            e["root_level"], e["depth"], root, e["voxel_count"], e["attribute_base"],
            e["attribute_count"])

    def part_root(self, p, entry):
        """The root word of part p, for a package whose part entries do not
        carry it: the offset of the node at the part's level 0 (every point of
        the part's grid lies in it); an empty part has none."""
        if int(entry["voxel_count"]) == 0:
            return EMPTY_ROOT
        n = self.reader.node_at((0, 0, 0), level=0, part=p)
        return int(n["offset"]) if n["found"] else EMPTY_ROOT

    def contains(self, p, x, y, z):
        return "1" if self.reader.contains((x, y, z), part=p) else "0"

    def voxel_index(self, p, x, y, z):
        """The voxel's attribute index, or None when it is empty."""
        i = self.reader.attribute_index((x, y, z), part=p)
        return None if i == int(svdag.NO_INDEX) else i

    def index(self, p, x, y, z):
        i = self.voxel_index(p, x, y, z)
        return "none" if i is None else str(i)

    def node_ref(self, p, x, y, z, level):
        """The node dict of Reader.node_at, or None when no node at that level
        holds the voxel (a level below the voxel included)."""
        try:
            n = self.reader.node_at((x, y, z), level=level, part=p)
        except svdag.InvalidArgumentError:
            return None
        return n if n["found"] else None

    def node(self, p, x, y, z, level):
        n = self.node_ref(p, x, y, z, level)
        if n is None:
            return "none"
        line = "node file_level %d offset %d mask %d" % (n["file_level"], n["offset"], n["child_mask"])
        if self.has_counters():
            return line + " index %d count %d" % (n["attribute_index"], n["attribute_count"])
        return line + " index - count -"

    def has_counters(self):
        try:
            return self.reader.info["counters"] != "none"
        except svdag.Error:
            return False

    # ---- attributes --------------------------------------------------------
    def stream(self, token):
        """The reader's stream index of a STREAM token (PROTOCOL.md 3: the
        stream stored with that codec whose index is the param), or None."""
        name, _, param = token.partition(":")
        if name not in CODEC_NAMES or not param.isdigit():
            raise QueryError("bad stream %s" % token)
        for s in self.reader.attribute_streams:
            if int(s["stream"]) == int(param) and s["color_codec"] == name:
                return int(s["stream"])
        return None

    def element(self, token, index):
        s = self.stream(token)
        if s is None:
            return "no_stream"
        data = self.decoded.get(s)
        if data is None:
            data = self.reader.attributes(s)
            self.decoded[s] = data
        if index >= len(data):
            return "none"
        return self.values(data[index])

    def values(self, element):
        out = []
        for v in np.asarray(element).reshape(-1):
            if np.issubdtype(type(v), np.floating):
                out.append("%.9g" % float(v))
            else:
                out.append(str(int(v)))
        return " ".join(out)

    def voxel_attr(self, token, p, x, y, z):
        i = self.voxel_index(p, x, y, z)
        return "none" if i is None else self.element(token, i)

    def node_attr(self, token, p, x, y, z, level):
        # No counters, no attributes: that comes before the node's lookup
        # (PROTOCOL.md 4.2).
        if not self.has_counters():
            return "no_attributes"
        n = self.node_ref(p, x, y, z, level)
        return "none" if n is None else self.element(token, int(n["attribute_index"]))

    # ---- metadata ----------------------------------------------------------
    def meta(self, key):
        m = self.reader.metadata
        if key not in m:
            return "none"
        raw = m[key].encode("utf-8")
        return "value %d %s" % (len(raw), raw.hex() or "-")

    # ---- dispatch ----------------------------------------------------------
    def answer(self, words):
        command, args = words[0], words[1:]

        def nums(count):
            if len(args) != count or not all(a.isdigit() for a in args):
                raise QueryError("bad arguments to %s" % command)
            return [int(a) for a in args]

        def stream_nums(count):
            if len(args) != count + 1 or not all(a.isdigit() for a in args[1:]):
                raise QueryError("bad arguments to %s" % command)
            return [args[0]] + [int(a) for a in args[1:]]

        if command == "limit":
            if len(args) != 2 or not args[1].isdigit():
                raise QueryError("bad limit")
            return self.limit(args[0], int(args[1]))
        if command == "open":
            return self.open()
        if command == "prefix":
            return self.prefix(*nums(1))
        if command == "finish":
            return self.finish()
        if self.reader is None or self.failed:
            return "no_reader"
        try:
            if command == "info":
                return self.info()
            if command == "part":
                return self.part(*nums(1))
            if command == "contains":
                return self.contains(*nums(4))
            if command == "index":
                return self.index(*nums(4))
            if command == "node":
                return self.node(*nums(5))
            if command == "attr":
                return self.element(*stream_nums(1))
            if command == "voxel_attr":
                return self.voxel_attr(*stream_nums(4))
            if command == "node_attr":
                return self.node_attr(*stream_nums(5))
            if command == "meta":
                return self.meta(*args)
            if command == "meta_count":
                return str(len(self.reader.metadata))
        except svdag.Error as e:
            return failure_line(e)
        raise QueryError("unknown query %s" % command)


def main():
    if len(sys.argv) == 2 and sys.argv[1] == "--profiles":
        if svdag is None:
            print("python_decoder: cannot import svdag (%s)" % IMPORT_ERROR, file=sys.stderr)
            return SKIP
        print("\n".join(PROFILES))
        return 0
    if len(sys.argv) != 4:
        print("usage: python_decoder.py --profiles | FILE QUERIES OUT", file=sys.stderr)
        return 1
    if svdag is None:
        print("python_decoder: cannot import svdag (%s)" % IMPORT_ERROR, file=sys.stderr)
        return 5
    file_path, queries_path, out_path = sys.argv[1:]
    with open(file_path, "rb") as f:
        session = Session(f.read())
    with open(queries_path) as f:
        lines = f.read().split("\n")
    if not lines or lines[0] != "svdag-conformance-queries 1":
        print("python_decoder: not a version 1 query file", file=sys.stderr)
        return 1
    answers = ["svdag-conformance-results 1"]
    for line in lines[1:]:
        if not line.strip() or line.startswith("#"):
            continue
        try:
            answers.append(session.answer(line.split(" ")))
        except QueryError as e:
            print("python_decoder: %s: %s" % (line, e), file=sys.stderr)
            return 1
    with open(out_path, "w") as f:
        f.write("\n".join(answers) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
