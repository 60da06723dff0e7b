"""An independent checker of .svdag files against every reader rule of
spec/svdag-format.md, written from the spec alone (Python standard library,
and the `zstd` program for zstd frames).

It does not stop at the first violation: it lists every violation a reader
may report (spec 12.3), that is every rule the file breaks whose inputs are
not guarded by another broken check. The conformance generator uses it to
list, for every negative vector, all the answers a correct decoder may
give; it also runs on every positive vector, where it must find nothing.

    check(data, limits=None) -> list of Violation

Each Violation has the rule, its class and `checked` value (spec 12.2),
the attribute stream it concerns ("legacy-ib:0", for the rules a reader may
defer to the stream's first decode, spec 12.4), and `profiles`: what a
decoder must implement to be held to detect it (PROTOCOL.md 6), or None
when no decoder is (a section every reader may skip)."""

import os
import re
import struct
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)

IDENTIFIER = b"\x89SVDAG\r\n\x1a\n"
FEATURES_KNOWN = 0x3F
FEATURE_CODED_GEOMETRY = 1 << 5

METADATA, GEOMETRY_INFO, GEOMETRY_LEVEL, PART_TABLE = 0x0001, 0x0010, 0x0011, 0x0012
ATTRIBUTE_RAW, CHUNK_INDEX = 0x0020, 0x0038
GEOMETRY_CODED = 0x0050
CODED = {0x0030: "legacy-ib", 0x0031: "fixed-ia", 0x0032: "native"}
STREAM_TYPES = (ATTRIBUTE_RAW,) + tuple(CODED)
KNOWN_TYPES = (METADATA, GEOMETRY_INFO, GEOMETRY_LEVEL, PART_TABLE, CHUNK_INDEX,
               GEOMETRY_CODED) + STREAM_TYPES
REQUIRED_TYPES = (GEOMETRY_INFO, GEOMETRY_LEVEL, PART_TABLE, GEOMETRY_CODED)
# [DIR-010]: the coded levels take the place of the geometry levels.
RANK = {METADATA: 0, GEOMETRY_INFO: 1, PART_TABLE: 2, GEOMETRY_LEVEL: 3, GEOMETRY_CODED: 3}
CODED_GEOMETRY = ["coded-geometry"]   # the profile the rules of spec 7.5 need

NODE_ESCAPE, POINTER_ESCAPE = 0xFFFFFF, 0xFFFFFFFF
EMPTY_ROOT = 0xFFFFFFFF
MACRO = 16384

# Spec 10, LIM-003: the defaults vectors are judged with.
DEFAULT_LIMITS = {"max_file_size": 1 << 40, "max_decoded_section": 16 << 30,
                  "max_total_memory": 64 << 30, "max_depth": 21, "max_sections": 4096,
                  "max_parts": 65536, "max_metadata_entries": 65536}


# ---- the spec's tables ---------------------------------------------------------

def _spec_tables():
    sys.path.insert(0, os.path.join(REPO, "tests", "spec"))
    import check_rules
    text = open(os.path.join(REPO, "spec", "svdag-format.md"), encoding="utf-8").read()
    return check_rules.rule_classes(text), check_rules.error_classes(text)


RULE_CLASSES, ERROR_CLASSES = _spec_tables()


class Violation:
    def __init__(self, rule, stream=None, profiles=(), detail="", section_is_stream=False, element=0):
        self.rule = rule
        self.element = element    # an element whose decode meets it (a lazy reader's probe)
        self.klass, checked = RULE_CLASSES[rule]
        if self.klass == "-":
            raise ValueError("[%s] has no error class: it cannot be broken by a file" % rule)
        self.checked = "stream" if checked == "stream" or (checked == "section" and section_is_stream) \
            else "open"
        self.stream = stream if self.checked == "stream" else None
        self.profiles = None if profiles is None else sorted(set(profiles))
        self.detail = detail

    def answer(self):
        return "error %s %s" % (self.klass, self.rule)

    def as_json(self):
        return {"rule": self.rule, "class": self.klass, "checked": self.checked,
                "stream": self.stream, "element": self.element if self.stream else None,
                "profiles": self.profiles, "detail": self.detail}

    def __repr__(self):
        return "%s %s%s (%s)" % (self.klass, self.rule, " [%s]" % self.stream if self.stream else "",
                                 self.detail)


# ---- xxh64 and zstd ------------------------------------------------------------

_P1, _P2, _P3, _P4, _P5 = (0x9E3779B185EBCA87, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9,
                           0x85EBCA77C2B2AE63, 0x27D4EB2F165667C5)
_M = (1 << 64) - 1


def _rotl(x, r):
    return ((x << r) | (x >> (64 - r))) & _M


def _round(acc, lane):
    return (_rotl((acc + lane * _P2) & _M, 31) * _P1) & _M


def xxh64(data, seed=0):
    """XXH64 (the xxHash specification), seed 0 in this format (spec 1.1)."""
    n = len(data)
    p = 0
    if n >= 32:
        v1, v2, v3, v4 = (seed + _P1 + _P2) & _M, (seed + _P2) & _M, seed, (seed - _P1) & _M
        limit = n - 32
        unpack = struct.Struct("<4Q").unpack_from
        while p <= limit:
            a, b, c, d = unpack(data, p)
            v1, v2, v3, v4 = _round(v1, a), _round(v2, b), _round(v3, c), _round(v4, d)
            p += 32
        h = (_rotl(v1, 1) + _rotl(v2, 7) + _rotl(v3, 12) + _rotl(v4, 18)) & _M
        for v in (v1, v2, v3, v4):
            h = ((h ^ _round(0, v)) * _P1 + _P4) & _M
    else:
        h = (seed + _P5) & _M
    h = (h + n) & _M
    while p + 8 <= n:
        h = ((_rotl(h ^ _round(0, struct.unpack_from("<Q", data, p)[0]), 27) * _P1) + _P4) & _M
        p += 8
    if p + 4 <= n:
        h = ((_rotl(h ^ (struct.unpack_from("<I", data, p)[0] * _P1 & _M), 23) * _P2) + _P3) & _M
        p += 4
    while p < n:
        h = (_rotl(h ^ (data[p] * _P5 & _M), 11) * _P1) & _M
        p += 1
    h ^= h >> 33
    h = (h * _P2) & _M
    h ^= h >> 29
    h = (h * _P3) & _M
    return h ^ (h >> 32)


def zstd_frame(stored, decoded_length):
    """The decoded bytes when `stored` is exactly one zstd frame (RFC 8878)
    of decoded_length bytes, else None ([DIR-003], [CHK-008])."""
    if decoded_length > 32768 * len(stored) or len(stored) < 5:
        return None
    if struct.unpack_from("<I", stored, 0)[0] != 0xFD2FB528:
        return None
    fhd = stored[4]
    fcs_flag, single, reserved, checksum, dict_flag = fhd >> 6, (fhd >> 5) & 1, (fhd >> 3) & 1, \
        (fhd >> 2) & 1, fhd & 3
    if reserved:
        return None
    p = 5 + (0 if single else 1) + (0, 1, 2, 4)[dict_flag]
    fcs_size = (1 if single else 0, 2, 4, 8)[fcs_flag]
    if p + fcs_size > len(stored):
        return None
    if fcs_size:
        content = int.from_bytes(stored[p:p + fcs_size], "little") + (256 if fcs_size == 2 else 0)
        if content != decoded_length:
            return None
    p += fcs_size
    while True:
        if p + 3 > len(stored):
            return None
        h = int.from_bytes(stored[p:p + 3], "little")
        last, kind, size = h & 1, (h >> 1) & 3, h >> 3
        p += 3 + (1 if kind == 1 else size)
        if kind == 3 or p > len(stored):
            return None
        if last:
            break
    if checksum:
        p += 4
    if p != len(stored):
        return None
    proc = subprocess.run(["zstd", "-d", "-c", "-q"], input=bytes(stored), stdout=subprocess.PIPE,
                          stderr=subprocess.DEVNULL)
    if proc.returncode != 0 or len(proc.stdout) != decoded_length:
        return None
    return proc.stdout


# ---- helpers -----------------------------------------------------------------------

def u16(b, o):
    return struct.unpack_from("<H", b, o)[0]


def u32(b, o):
    return struct.unpack_from("<I", b, o)[0]


def u64(b, o):
    return struct.unpack_from("<Q", b, o)[0]


def align8(n):
    return (n + 7) & ~7


def popcount(v):
    return bin(v).count("1")


class Entry:
    def __init__(self, index, raw):
        (self.type, self.flags, self.offset, self.stored, self.decoded, self.codec, self.param,
         self.checksum) = struct.unpack_from("<IIQQQIIQ", raw, 64 + 48 * index)
        self.index = index
        self.required = bool(self.flags & 1)
        self.known = self.type in KNOWN_TYPES
        self.usable = True        # the contents may be read (spec 12.3 guards)
        self.data = None          # decoded bytes once verified
        self.profiles = []        # what a decoder must implement to read it; None: nobody must
        self.is_stream = self.type in STREAM_TYPES or self.type == CHUNK_INDEX

    @property
    def end(self):
        return self.offset + self.stored


class Checker:
    def __init__(self, data, limits):
        self.data = bytes(data)
        self.limits = dict(DEFAULT_LIMITS)
        self.limits.update(limits or {})
        self.found = []
        self.element = 0          # first element of the chunk being checked

    def broke(self, rule, detail="", entry=None, profiles=None, stream=None):
        """Records a violation. profiles: what a decoder needs to be held to
        it (default: what reading `entry` needs)."""
        if profiles is None:
            profiles = entry.profiles if entry is not None else []
        stream_token = stream
        if stream_token is None and entry is not None and entry.is_stream:
            stream_token = self.stream_token(entry)
        self.found.append(Violation(rule, stream_token, profiles, detail,
                                    section_is_stream=entry is not None and entry.is_stream,
                                    element=self.element))

    def stream_token(self, e):
        if e.type == ATTRIBUTE_RAW:
            return "raw:%d" % e.param
        if e.type in CODED:
            return "%s:%d" % (CODED[e.type], e.param)
        follower = self.by_index.get(e.index + 1)
        if follower is not None and follower.type in CODED:
            return "%s:%d" % (CODED[follower.type], follower.param)
        return None

    # -- header ------------------------------------------------------------------

    def run(self):
        d = self.data
        n = len(d)
        if n < 64:
            self.short_input()
            return self.found
        if d[:10] != IDENTIFIER:
            self.broke("CONT-010", "identifier %s" % d[:10].hex())
            if d[1:6] == b"SVDAG":
                self.broke("CONT-014", "bytes 1..5 read SVDAG")
            return self.found
        if u16(d, 10) != 1:
            self.broke("CONT-020", "major version %d" % u16(d, 10))
            return self.found
        if u64(d, 56) != xxh64(d[:56]):
            self.broke("CONT-011")
            return self.found
        header_size, file_size, dir_offset = u16(d, 14), u64(d, 16), u64(d, 24)
        section_count, entry_size, features = u32(d, 32), u32(d, 36), u64(d, 40)
        self.file_size, self.features = file_size, features
        directory_ok = True
        if header_size != 64 or entry_size != 48:
            self.broke("CONT-012", "header size %d, entry size %d" % (header_size, entry_size))
            directory_ok = False
        if dir_offset != 64:
            self.broke("CONT-003", "directory offset %d" % dir_offset)
            directory_ok = False
        if not features & 1:
            self.broke("CONT-030", "bit 0 clear")
        unknown_feature = bool(features & ~FEATURES_KNOWN)
        if unknown_feature:
            self.broke("CONT-031", "bits 0x%x" % (features & ~FEATURES_KNOWN))
        if file_size > self.limits["max_file_size"]:
            self.broke("LIM-001", "file_size %d above max_file_size" % file_size, profiles=["limits"])
            directory_ok = False
        if section_count > self.limits["max_sections"]:
            self.broke("LIM-001", "%d sections above max_sections" % section_count, profiles=["limits"])
            directory_ok = False
        dir_end = 64 + 48 * section_count
        if dir_end > file_size:
            self.broke("CONT-016", "directory ends at %d, file_size %d" % (dir_end, file_size))
            directory_ok = False
        if n < file_size:
            self.broke("CONT-007", "%d bytes of %d" % (n, file_size))
        if n > file_size:
            self.broke("CONT-015", "%d bytes for file_size %d" % (n, file_size))
        if dir_end > n:
            directory_ok = False
        if unknown_feature or not directory_ok:
            return self.found
        if u64(d, 48) != xxh64(d[64:dir_end]):
            self.broke("CONT-013")
            return self.found
        self.entries = [Entry(i, d) for i in range(section_count)]
        self.by_index = {e.index: e for e in self.entries}
        self.dir_end = dir_end
        self.stream_profiles()
        if self.check_directory():
            self.check_sections()
        return self.found

    def short_input(self):
        d, n = self.data, len(self.data)
        m = min(n, 10)
        if d[:m] == IDENTIFIER[:m]:
            self.broke("CONT-007", "%d bytes: the start of a file" % n)
            return
        if n < 6 and d[1:n] == b"SVDAG"[:n - 1]:
            # Could still become a transfer-damaged identifier.
            self.broke("CONT-007", "%d bytes" % n)
            self.broke("CONT-010", "identifier %s" % d.hex())
            self.broke("CONT-014", "bytes 1.. begin SVDAG")
            return
        self.broke("CONT-010", "identifier %s" % d[:10].hex())
        if n >= 6 and d[1:6] == b"SVDAG":
            self.broke("CONT-014", "bytes 1..5 read SVDAG")

    # -- what reading a section needs ---------------------------------------------------

    def stream_profiles(self):
        """Profiles a decoder needs to read each section (PROTOCOL.md 6):
        none beyond the file's for the required ones; metadata; a stream's
        codec, and zstd for a zstd section or chunks; None for sections
        every reader skips."""
        d = self.data
        for e in self.entries:
            extra = ["zstd"] if e.codec == 1 else []
            if not e.known or e.codec > 1:
                e.profiles = None
            elif e.type == METADATA:
                e.profiles = ["metadata"] + extra
            elif e.type == ATTRIBUTE_RAW:
                e.profiles = ["raw"] + extra
            elif e.type in CODED:
                e.profiles = [CODED[e.type]] + extra
            else:
                e.profiles = []
        for e in self.entries:
            if e.type != CHUNK_INDEX:
                continue
            stream = self.by_index.get(e.index + 1)
            if stream is None or stream.type not in CODED or stream.param != e.param:
                e.profiles = None
                continue
            e.profiles = None if stream.profiles is None else stream.profiles + (
                ["zstd"] if e.codec == 1 else [])
            # zstd chunks: the stream needs zstd too.
            if e.profiles is not None and e.end <= len(d) and e.codec == 0 and e.stored >= 16:
                table = d[e.offset:e.end]
                count = u32(table, 0)
                if 16 + 56 * count <= len(table) and any(
                        u32(table, 16 + 56 * k + 40) == 1 for k in range(count)):
                    stream.profiles = stream.profiles + ["zstd"]
                    e.profiles = e.profiles + ["zstd"]

    # -- directory (spec 2, 4) ---------------------------------------------------------

    def check_directory(self):
        """Returns whether section contents may be read at all (no unknown
        required section or codec). The directory's rules bind every reader:
        it knows every section type of this version, whether or not it
        decodes it."""
        base = []
        contents_ok = True
        previous_end = self.dir_end
        seen = set()
        next_stream = 0
        any_required_zstd = False
        ranked = []
        for e in self.entries:
            where = "section %d (type 0x%04x param %d)" % (e.index, e.type, e.param)
            if e.flags & ~1:
                self.broke("DIR-001", where, profiles=base)
            if not e.known and e.required:
                self.broke("DIR-006", where, profiles=base)
                contents_ok = False
            if e.known and e.type in REQUIRED_TYPES and not e.required:
                self.broke("DIR-007", where, profiles=base)
            if e.offset % 64:
                self.broke("CONT-004", where, profiles=base)
            if e.offset < previous_end:
                self.broke("CONT-005", where, profiles=base)
            if e.stored > self.file_size or e.offset > self.file_size - e.stored:
                self.broke("CONT-016", where, profiles=base)
                e.usable = False
            if e.end > len(self.data):
                e.usable = False
            previous_end = e.end
            if e.codec == 0 and e.decoded != e.stored:
                self.broke("DIR-002", where, profiles=base)
                e.usable = False
            if e.codec > 1:
                e.usable = False
                if e.required:
                    self.broke("DIR-004", where, profiles=base)
                    contents_ok = False
            if e.codec == 1 and e.required:
                any_required_zstd = True
            if e.type == GEOMETRY_CODED and e.codec != 0:
                self.broke("OCC-002", where + ": section codec %d" % e.codec, profiles=CODED_GEOMETRY)
            if e.known and e.decoded > self.limits["max_decoded_section"]:
                self.broke("LIM-001", where + ": decoded_length above max_decoded_section", e,
                           profiles=None if e.profiles is None else e.profiles + ["limits"])
                e.usable = False
            if e.known and e.codec == 1 and e.decoded > 32768 * e.stored:
                self.broke("DIR-003", where + ": more than 32768 x stored_length", e)
                e.usable = False
            if not e.known:
                continue
            # [DIR-010] order (levels by param), [DIR-008] repeats and params.
            rank = (RANK.get(e.type, 4), e.param if e.type in (GEOMETRY_LEVEL, GEOMETRY_CODED) else 0)
            if any(r > rank for r in ranked):
                self.broke("DIR-010", where + " out of order", profiles=base)
            ranked.append(rank)
            key = (e.type, e.param)
            if key in seen:
                self.broke("DIR-008", where + " repeated", profiles=base)
            seen.add(key)
            if e.type in (METADATA, GEOMETRY_INFO, PART_TABLE) and e.param != 0:
                self.broke("DIR-008", where + ": param must be 0", profiles=base)
            if e.type in STREAM_TYPES:
                if e.param != next_stream:
                    self.broke("RAW-004", where + ": stream %d expected" % next_stream, profiles=base)
                next_stream = max(next_stream, e.param) + 1
            elif e.type == CHUNK_INDEX:
                follower = self.by_index.get(e.index + 1)
                if follower is not None and (not follower.known or follower.codec > 1):
                    # [CHK-001] the index of a section readers skip (an
                    # unknown type or codec) is skipped with it.
                    e.usable = False
                elif follower is None or follower.type not in CODED or follower.param != e.param:
                    self.broke("CHK-001", where + ": not followed by its coded stream", profiles=base)
        if not any(e.type == GEOMETRY_INFO for e in self.entries) or \
                not any(e.type == PART_TABLE for e in self.entries):
            self.broke("DIR-010", "no geometry-info or no part-table", profiles=base)
        last_end = self.entries[-1].end if self.entries else self.dir_end
        if last_end != self.file_size:
            self.broke("CONT-008", "the last section ends at %d, file_size %d" % (last_end, self.file_size),
                       profiles=base)
        if bool(self.features & 8) != any_required_zstd:
            self.broke("CONT-030", "bit 3 and the codecs of the required sections disagree", profiles=base)
        self.coded_present = any(e.type == GEOMETRY_CODED for e in self.entries)
        if bool(self.features & FEATURE_CODED_GEOMETRY) != self.coded_present:
            self.broke("CONT-030", "bit 5 and the geometry-coded sections disagree", profiles=base)
        return contents_ok

    # -- sections ----------------------------------------------------------------------

    def check_sections(self):
        d = self.data
        # Zero padding before each section ([CONT-006]), where both ends are known.
        gap = self.dir_end
        for e in self.entries:
            if e.offset >= gap and e.offset <= len(d):
                if any(d[gap:e.offset]):
                    self.broke("CONT-006", "non-zero byte before section %d" % e.index)
            gap = max(gap, e.end)
        for e in self.entries:
            if not e.usable or not e.known:
                continue
            stored = d[e.offset:e.end]
            if xxh64(stored) != e.checksum:
                self.broke("DIR-005", "section %d" % e.index, e)
                e.usable = False
                continue
            if e.codec == 1:
                decoded = zstd_frame(stored, e.decoded)
                if decoded is None:
                    self.broke("DIR-003", "section %d: not one zstd frame of %d bytes" % (e.index, e.decoded), e)
                    e.usable = False
                    continue
                e.data = decoded
            else:
                e.data = stored
        self.geometry = None
        info = self.first(GEOMETRY_INFO)
        if info is not None and info.usable:
            self.check_geometry_info(info)
        metadata = self.first(METADATA)
        if metadata is not None and metadata.usable:
            self.check_metadata(metadata)
        g = self.geometry
        if g is None:
            return
        self.check_level_sections(g)
        parts = self.first(PART_TABLE)
        self.parts = None
        if parts is not None and parts.usable:
            self.check_part_table(parts, g)
        self.levels = {}
        if self.coded_present:
            # Spec 7.5: the DAG comes from the coded tree; its level,
            # pointer, root and counter rules hold by construction.
            if g["modes_ok"] and self.coded_layout_ok:
                self.check_coded_geometry(g)
        elif g["modes_ok"]:
            for e in self.entries:
                if e.type == GEOMETRY_LEVEL and e.usable and e.param < g["level_count"] and \
                        e.param not in self.levels:
                    self.levels[e.param] = self.check_level(e, g)
            self.check_pointers(g)
            self.check_roots(g)
            self.check_counts(g)
        if self.parts is not None:
            self.check_totals(g)
        self.check_streams(g)

    def first(self, t):
        return next((e for e in self.entries if e.type == t), None)

    # -- metadata (spec 5) -----------------------------------------------------

    def check_metadata(self, e):
        b = e.data
        if len(b) < 8:
            self.broke("META-001", "shorter than its header", e)
            return
        count = u32(b, 0)
        if u32(b, 4):
            self.broke("META-006", "", e)
        if count > self.limits["max_metadata_entries"]:
            self.broke("LIM-001", "%d entries above max_metadata_entries" % count, e,
                       profiles=e.profiles + ["limits"])
            # The entries are not read; their least size is compared with
            # the section's all the same.
            if 8 + 8 * count > len(b):
                self.broke("META-001", "%d entries cannot fit %d bytes" % (count, len(b)), e)
            return
        p, keys = 8, []
        for i in range(count):
            if p + 8 > len(b):
                self.broke("META-001", "entry %d past the section" % i, e)
                return
            kl, vl = u32(b, p), u32(b, p + 4)
            if kl > len(b) - p - 8 or vl > len(b) - p - 8 - kl:
                self.broke("META-001", "entry %d past the section" % i, e)
                return
            key, value = b[p + 8:p + 8 + kl], b[p + 8 + kl:p + 8 + kl + vl]
            p += 8 + kl + vl
            if kl == 0 or kl > 1024 or b"\0" in key or vl > (1 << 24) or not utf8(key) or not utf8(value):
                self.broke("META-002", "entry %d" % i, e)
            keys.append(key)
        if p != len(b):
            self.broke("META-001", "%d bytes after the entries" % (len(b) - p), e)
        if any(a >= b_ for a, b_ in zip(keys, keys[1:])):
            self.broke("META-003", "", e)

    # -- geometry-info (spec 6) ------------------------------------------------------

    def check_geometry_info(self, e):
        b = e.data
        if len(b) != 64:
            self.broke("GEOM-001", "geometry-info of %d bytes" % len(b))
            return
        depth, level_count, counters, attributes = struct.unpack_from("<IIII", b, 0)
        voxels, attribute_count = u64(b, 16), u64(b, 24)
        origin = struct.unpack_from("<3i", b, 32)
        part_count = u32(b, 44)
        usable = True
        if not 2 <= depth <= 21 or level_count != depth - 1:
            self.broke("GEOM-001", "depth %d, level_count %d" % (depth, level_count))
            usable = False
        if depth > self.limits["max_depth"]:
            self.broke("LIM-001", "depth %d above max_depth" % depth, profiles=["limits"])
            usable = False
        modes_ok = counters <= 2 and attributes <= 1 and not (counters == 2 and attributes != 0)
        if not modes_ok:
            self.broke("GEOM-002", "counter_mode %d, attribute_mode %d" % (counters, attributes))
        if any(b[48:64]):
            self.broke("GEOM-003")
        if 2 <= depth <= 21 and any(o + (1 << depth) - 1 > 0x7FFFFFFF for o in origin):
            self.broke("GEOM-005")
        if counters <= 2 and (counters == 1) != bool(self.features & 2):
            self.broke("CONT-030", "bit 1 and counter_mode disagree")
        if attributes <= 1 and (attributes == 1) != bool(self.features & 4):
            self.broke("CONT-030", "bit 2 and attribute_mode disagree")
        parts_ok = True
        if part_count == 0:
            self.broke("PART-001", "part_count 0")
            parts_ok = False
        elif part_count > self.limits["max_parts"]:
            self.broke("LIM-001", "%d parts above max_parts" % part_count, profiles=["limits"])
            parts_ok = "size only"
        streams = [x for x in self.entries if x.type in STREAM_TYPES]
        if counters == 2:
            for x in streams:
                self.broke("RAW-003", "stream section %d without counters" % x.index, profiles=[])
        if not usable:
            return
        part_table = self.first(PART_TABLE)
        if parts_ok == "size only" and part_table is not None and part_table.data is not None:
            # Past the limit the entries are not read, but the table's size
            # is compared with the count all the same.
            b = part_table.data
            if len(b) != 8 + 40 * part_count or (len(b) >= 8 and (u32(b, 0) != part_count or u32(b, 4))):
                self.broke("PART-001", "part table of %d bytes for %d parts" % (len(b), part_count))
            parts_ok = False
        self.geometry = {"depth": depth, "level_count": level_count, "counters": counters,
                         "lod": attributes == 1, "voxels": voxels, "attributes": attribute_count,
                         "part_count": part_count, "parts_ok": parts_ok, "modes_ok": modes_ok}

    def check_level_sections(self, g):
        """[GEOM-001]: one level section per level index, no other; with
        feature bit 5 [OCC-001]: one geometry-coded section per tree level,
        in order, and no geometry-level section."""
        params = [x.param for x in self.entries if x.type == GEOMETRY_LEVEL]
        coded = [x.param for x in self.entries if x.type == GEOMETRY_CODED]
        self.coded_layout_ok = True
        if self.coded_present or self.features & FEATURE_CODED_GEOMETRY:
            if coded != list(range(g["depth"])):
                self.broke("OCC-001", "geometry-coded sections %s for depth %d" % (coded, g["depth"]),
                           profiles=CODED_GEOMETRY)
                self.coded_layout_ok = False
            if params:
                self.broke("OCC-001", "geometry-level sections %s with coded geometry" % params,
                           profiles=CODED_GEOMETRY)
                self.coded_layout_ok = False
        if self.features & FEATURE_CODED_GEOMETRY:
            return
        for level in range(g["level_count"]):
            if params.count(level) != 1:
                self.broke("GEOM-001", "%d sections for level %d" % (params.count(level), level))
        for p in sorted(set(params)):
            if p >= g["level_count"]:
                self.broke("GEOM-001", "a level section with param %d" % p)

    # -- part table (spec 8) -------------------------------------------------------

    def check_part_table(self, e, g):
        b = e.data
        if not g["parts_ok"]:
            return
        count = g["part_count"]
        if len(b) != 8 + 40 * count or u32(b, 0) != count or u32(b, 4):
            self.broke("PART-001", "part table of %d bytes for %d parts" % (len(b), count))
            if len(b) != 8 + 40 * count:
                return
        parts, base, multi = [], 0, count > 1
        for p in range(count):
            root_level, root, voxels, attr_base, attr_count, flags, reserved = struct.unpack_from(
                "<IIQQQII", b, 8 + 40 * p)
            ok = True
            if flags or reserved:
                self.broke("PART-005", "part %d" % p)
            if root_level > g["level_count"] - 1:
                self.broke("PART-006", "part %d: root_level %d" % (p, root_level))
                ok = False
            if root == EMPTY_ROOT and (voxels or attr_count):
                self.broke("PART-006", "part %d: empty with counts" % p)
            if attr_base != base:
                self.broke("PART-003", "part %d starts at %d, expected %d" % (p, attr_base, base))
            base = attr_base + attr_count
            multi = multi or root_level != 0
            parts.append({"root_level": root_level, "root": root, "voxels": voxels,
                          "attr_count": attr_count, "ok": ok})
        if multi != bool(self.features & 16):
            self.broke("CONT-030", "bit 4 and the part table disagree")
        self.parts = parts

    # -- geometry levels (spec 7) ----------------------------------------------------

    def counter_profiles(self, g):
        """Counters are read by a decoder of the file's counter mode; in a
        file without counters their rules are the geometry's."""
        return {0: ["counters-per-node"], 1: ["counters-per-pointer"]}.get(g["counters"], [])

    def check_level(self, e, g):
        """Parses one level; returns its model, or None when unusable."""
        b = e.data
        cp = self.counter_profiles(g)
        level = e.param
        leaf = level == g["level_count"] - 1
        counters = g["counters"]
        where = "level %d" % level
        if len(b) < 16:
            self.broke("GEOM-010", where + " shorter than 16 bytes")
            return None
        items, overflow = u64(b, 0), u64(b, 8)
        room = len(b) - 16
        payload = 8 * items if leaf else align8(4 * items)
        if (8 if leaf else 4) * items > room or payload + 16 * overflow != room:
            self.broke("GEOM-010", where + ": %d items and %d overflow entries in %d bytes" % (
                items, overflow, len(b)))
            return None
        if not leaf and any(b[16 + 4 * items:16 + payload]):
            self.broke("GEOM-010", where + ": padding not zero")
        table_at = 16 + payload
        entries = [struct.unpack_from("<QQ", b, table_at + 16 * i) for i in range(overflow)]
        model = {"leaf": leaf, "items": items, "starts": [], "complete": True}
        if leaf:
            if overflow:
                self.broke("GEOM-011", where)
                self.broke("CNT-001", where + ": overflow entries on the leaf level", profiles=cp)
            masks = struct.unpack_from("<%dQ" % items, b, 16)
            for i, m in enumerate(masks):
                if m == 0:
                    self.broke("GEOM-024", where + " leaf %d" % i)
            model["masks"] = masks
            return model
        words = struct.unpack_from("<%dI" % items, b, 16)
        model["words"] = words
        escapes = []       # word offsets holding the escape value
        nodes = []         # (start, header)
        w = 0
        while w < items:
            h = words[w]
            n = popcount(h & 0xFF)
            if h & 0xFF == 0:
                self.broke("GEOM-020", where + " word %d" % w)
            if counters != 0 and h >> 8:
                self.broke("GEOM-023", where + " word %d" % w)
            size = 1 + (2 * n if counters == 1 else n)
            if size > items - w:
                self.broke("GEOM-021", where + " word %d runs past the end" % w)
                model["complete"] = False
                break
            nodes.append((w, h))
            if counters == 0 and h >> 8 == NODE_ESCAPE:
                escapes.append(w)
            if counters == 1:
                escapes += [w + 1 + n + k for k in range(n) if words[w + 1 + n + k] == POINTER_ESCAPE]
            w += size
        model["nodes"] = nodes
        model["starts"] = set(s for s, _ in nodes)
        escape = POINTER_ESCAPE if counters == 1 else NODE_ESCAPE
        keys = [k for k, _ in entries]
        if any(a >= b_ for a, b_ in zip(keys, keys[1:])):
            self.broke("CNT-001", where + ": overflow table not sorted", profiles=cp)
        if counters == 2 and entries:
            self.broke("CNT-001", where + ": overflow entries without counters", profiles=cp)
        elif set(keys) != set(escapes) and model["complete"]:
            self.broke("CNT-001", where + ": overflow entries and escape values do not match", profiles=cp)
        elif any(k >= items for k in keys):
            self.broke("CNT-001", where + ": overflow entry past the level", profiles=cp)
        for k, value in entries:
            if counters != 2 and value < escape:
                self.broke("CNT-002", where + ": overflow value %d" % value, profiles=cp)
        values = dict(entries)
        model["overflow"] = values

        def resolved(word_offset):
            v = words[word_offset] >> 8 if counters == 0 else words[word_offset]
            if v == escape:
                return values.get(word_offset)
            return v
        model["resolved"] = resolved
        if counters == 1:
            for start, h in nodes:
                n = popcount(h & 0xFF)
                prefixes = [resolved(start + 1 + n + k) for k in range(n)]
                if None in prefixes:
                    continue
                if prefixes and prefixes[0] != 0 or any(a > b_ for a, b_ in zip(prefixes, prefixes[1:])):
                    self.broke("CNT-004", where + " node %d" % start, profiles=cp)
        return model

    def check_pointers(self, g):
        """[GEOM-022]: pointers of level L into level L+1."""
        counters = g["counters"]
        for level in range(g["level_count"] - 1):
            parent, child = self.levels.get(level), self.levels.get(level + 1)
            if parent is None or child is None:
                continue
            for start, h in parent["nodes"]:
                n = popcount(h & 0xFF)
                for k in range(n):
                    ptr = parent["words"][start + 1 + k]
                    if ptr >= child["items"]:
                        self.broke("GEOM-022", "level %d word %d: %d past level %d" % (
                            level, start + 1 + k, ptr, level + 1))
                    elif not child["leaf"] and child["complete"] and ptr not in child["starts"]:
                        self.broke("GEOM-022", "level %d word %d: %d is not a node start" % (
                            level, start + 1 + k, ptr))

    def check_roots(self, g):
        """[PART-002]: roots are node starts or leaf indices of their level."""
        if self.parts is None:
            return
        for p, part in enumerate(self.parts):
            if not part["ok"] or part["root"] == EMPTY_ROOT:
                continue
            lv = self.levels.get(part["root_level"])
            if lv is None:
                continue
            if part["root"] >= lv["items"] or (not lv["leaf"] and lv["complete"] and
                                                part["root"] not in lv["starts"]):
                self.broke("PART-002", "part %d root %d" % (p, part["root"]))
                part["ok"] = False

    def check_counts(self, g):
        """[CNT-003] every counter, [PART-004] the parts' counts: needs
        every level parsed and every pointer valid."""
        level_count, counters, lod = g["level_count"], g["counters"], g["lod"]
        cp = self.counter_profiles(g)
        if len(self.levels) != level_count or any(v is None or not v["complete"] for v in self.levels.values()):
            return
        if any(v.rule in ("GEOM-022", "PART-002", "GEOM-020", "GEOM-024", "CNT-001") for v in self.found):
            return
        # Bottom-up: per level, node start -> (voxels, count).
        leaf = self.levels[level_count - 1]
        below = {}
        for i, m in enumerate(leaf["masks"]):
            voxels = popcount(m)
            cells = sum(1 for c in range(8) if (m >> (8 * c)) & 0xFF)
            below[i] = (voxels, 1 + cells + voxels if lod else voxels)
        counted = {level_count - 1: below}
        for level in range(level_count - 2, -1, -1):
            lv = self.levels[level]
            here = {}
            for start, h in lv["nodes"]:
                n = popcount(h & 0xFF)
                children = [below[lv["words"][start + 1 + k]] for k in range(n)]
                voxels = sum(c[0] for c in children)
                count = (1 if lod else 0) + sum(c[1] for c in children)
                here[start] = (voxels, count)
                if counters == 0:
                    stored = lv["resolved"](start)
                    if stored is not None and stored != count:
                        self.broke("CNT-003", "level %d node %d: counter %d, count %d" % (
                            level, start, stored, count), profiles=cp)
                elif counters == 1:
                    total = 0
                    for k in range(n):
                        stored = lv["resolved"](start + 1 + n + k)
                        if stored is not None and stored != total:
                            self.broke("CNT-003", "level %d node %d: prefix %d is %d, expected %d" % (
                                level, start, k, stored, total), profiles=cp)
                        total += children[k][1]
            counted[level] = here
            below = here
        if self.parts is None:
            return
        for p, part in enumerate(self.parts):
            if not part["ok"] or part["root"] == EMPTY_ROOT:
                continue
            voxels, count = counted[part["root_level"]][part["root"]]
            if part["voxels"] != voxels:
                self.broke("PART-004", "part %d: voxel_count %d, %d under its root" % (p, part["voxels"], voxels))
            want = 0 if counters == 2 else count
            if part["attr_count"] != want:
                self.broke("PART-004", "part %d: attribute_count %d, root count %d" % (
                    p, part["attr_count"], want), profiles=cp)

    # -- coded geometry (spec 7.5) --------------------------------------------------

    def check_coded_geometry(self, g):
        """Decodes the tree level by level ([OCC-003] to [OCC-014]), then
        compares the parts with it ([OCC-006], [PART-004]). A broken level
        guards the levels after it (spec 12.3)."""
        if self.parts is None or not all(p["ok"] for p in self.parts):
            return
        depth = g["depth"]
        bad_roots = [i for i, p in enumerate(self.parts) if p["root"] not in (0, EMPTY_ROOT)]
        for i in bad_roots:
            self.broke("OCC-004", "part %d: root %d" % (i, self.parts[i]["root"]), profiles=CODED_GEOMETRY)
        if bad_roots:
            return
        sections = {e.param: e for e in self.entries if e.type == GEOMETRY_CODED}
        tree = CodedTree(depth, [(p["root_level"], p["root"] != EMPTY_ROOT) for p in self.parts])
        for level in range(depth):
            e = sections[level]
            if not e.usable or e.data is None:
                return
            b = e.data
            where = "coded level %d" % level
            if len(b) < 16 or u64(b, 8) != len(b) - 16:
                self.broke("OCC-003", where + ": %d bytes" % len(b), profiles=CODED_GEOMETRY)
                return
            node_count, coded_length = u64(b, 0), len(b) - 16
            expected = tree.layout(level)
            level_ok = True
            if node_count != expected:
                self.broke("OCC-005", where + ": node_count %d, the tree has %d" % (node_count, expected),
                           profiles=CODED_GEOMETRY)
                level_ok = False
            if node_count > 256 * (coded_length + 8):
                self.broke("OCC-013", where + ": %d nodes in %d bytes" % (node_count, coded_length),
                           profiles=CODED_GEOMETRY)
            if 64 * node_count > self.limits["max_decoded_section"]:
                self.broke("OCC-014", where + ": %d nodes count as %d bytes" % (node_count, 64 * node_count),
                           profiles=CODED_GEOMETRY + ["limits"])
                level_ok = False
            if not level_ok:
                return
            if not tree.decode(level, b[16:]):
                self.broke("OCC-012", where + ": the stream is invalid or ends early",
                           profiles=CODED_GEOMETRY)
                return
        cp = self.counter_profiles(g)
        for i, part in enumerate(self.parts):
            voxels, nodes = tree.part_totals(i)
            if part["voxels"] != voxels:
                self.broke("OCC-006", "part %d: voxel_count %d, the tree has %d" % (i, part["voxels"], voxels),
                           profiles=CODED_GEOMETRY)
                self.broke("PART-004", "part %d: voxel_count %d, %d under its root" % (i, part["voxels"], voxels),
                           profiles=CODED_GEOMETRY)
            count = nodes + voxels if g["lod"] else voxels
            want = 0 if g["counters"] == 2 else count
            if part["attr_count"] != want:
                self.broke("PART-004", "part %d: attribute_count %d, root count %d" % (
                    i, part["attr_count"], want), profiles=CODED_GEOMETRY + cp)

    def check_totals(self, g):
        voxels = sum(p["voxels"] for p in self.parts)
        attributes = sum(p["attr_count"] for p in self.parts)
        if voxels != g["voxels"] or attributes != g["attributes"]:
            self.broke("GEOM-004", "geometry-info %d/%d, parts %d/%d" % (
                g["voxels"], g["attributes"], voxels, attributes))

    # -- attribute streams (spec 9) ---------------------------------------------

    def check_streams(self, g):
        for e in self.entries:
            if not e.usable or e.data is None:
                continue
            if e.type == ATTRIBUTE_RAW:
                self.check_raw(e, g)
            elif e.type in CODED:
                self.check_coded(e, g)
            elif e.type == CHUNK_INDEX:
                b = e.data
                if len(b) < 16 or u32(b, 4) or (len(b) - 16) % 56 or (len(b) - 16) // 56 != u32(b, 0):
                    self.broke("CHK-002", "chunk index of %d bytes" % len(b), e)
                    e.usable = False

    def check_raw(self, e, g):
        b = e.data
        if len(b) < 32:
            self.broke("RAW-001", "raw stream shorter than 32 bytes", e)
            return
        channels, channel_type, _, reserved, count, reserved2 = struct.unpack_from("<IIIIQQ", b, 0)
        size = {0: 1, 1: 2, 2: 4}.get(channel_type)
        if not 1 <= channels <= 16 or size is None or reserved or reserved2 or \
                len(b) != 32 + count * channels * size:
            self.broke("RAW-001", "raw stream header or length", e)
        if count != g["attributes"]:
            self.broke("RAW-002", "%d elements for %d attributes" % (count, g["attributes"]), e)

    def check_coded(self, e, g):
        b = e.data
        codec = CODED[e.type]
        if len(b) < 32:
            self.broke("CSTR-001", "coded stream shorter than 32 bytes", e)
            return
        channels, channel_type, _, chunk_count, count, reserved = struct.unpack_from("<IIIIQQ", b, 0)
        header_ok = True
        if not 1 <= channels <= 16 or channel_type != 0 or reserved:
            self.broke("CSTR-001", "coded stream header", e)
            header_ok = False
        if count != g["attributes"]:
            self.broke("CSTR-002", "%d elements for %d attributes" % (count, g["attributes"]), e)
        if channels != 3:
            self.broke("CSTR-003", "%d channels" % channels, e)
            if codec == "native":
                self.broke("NAT-001", "%d channels" % channels, e)
            header_ok = False
        index = self.by_index.get(e.index - 1)
        has_index = index is not None and index.type == CHUNK_INDEX and index.param == e.param
        if chunk_count == 0:
            if has_index:
                self.broke("CHK-001", "a chunk index before an unchunked stream", e)
            if header_ok:
                self.check_payload(e, codec, b[32:], count)
            return
        if not has_index:
            self.broke("CHK-001", "chunked stream without its chunk index", e)
            return
        if e.codec != 0:
            self.broke("CHK-005", "chunked stream with section codec %d" % e.codec, e)
            return
        if not index.usable or index.data is None:
            return
        t = index.data
        if u32(t, 0) != chunk_count or u64(t, 8) != count:
            self.broke("CHK-002", "chunk index counts disagree with the stream header", e)
            return
        end, first, ok = 32, 0, True
        for k in range(chunk_count):
            self.element = first
            c_first, c_count, c_offset, c_stored, c_decoded, c_codec, c_reserved, c_checksum = \
                struct.unpack_from("<QQQQQIIQ", t, 16 + 56 * k)
            where = "chunk %d" % k
            if c_first != first or c_count == 0 or c_count > count - c_first:
                self.broke("CHK-003", where + ": elements", e)
                ok = False
                break
            if c_offset != align8(end) or c_stored > len(b) - c_offset:
                self.broke("CHK-003", where + ": placement", e)
                ok = False
                break
            if any(b[end:c_offset]):
                self.broke("CHK-003", where + ": padding before it", e)
            entry_ok = True
            if c_codec > 1 or c_reserved or (c_codec == 0 and c_decoded != c_stored):
                self.broke("CHK-004", where, e)
                entry_ok = False
            stored = b[c_offset:c_offset + c_stored]
            if xxh64(stored) != c_checksum:
                self.broke("CHK-006", where, e)
                entry_ok = False
            if entry_ok and c_codec == 1:
                if c_decoded > self.limits["max_decoded_section"]:
                    self.broke("LIM-001", where + ": decoded_length above max_decoded_section", e,
                               profiles=e.profiles + ["limits"])
                    entry_ok = False
                else:
                    decoded = zstd_frame(stored, c_decoded)
                    if decoded is None:
                        self.broke("CHK-008", where, e)
                        entry_ok = False
                    stored = decoded
            if entry_ok and header_ok:
                self.check_payload(e, codec, stored, c_count)
            first, end = c_first + c_count, c_offset + c_stored
        self.element = 0
        if ok and (first != count or end != len(b)):
            self.broke("CHK-003", "the chunks cover %d of %d elements, end at %d of %d" % (
                first, count, end, len(b)), e)

    def check_payload(self, e, codec, p, n):
        {"legacy-ib": self.check_legacy, "fixed-ia": self.check_fixed, "native": self.check_native}[codec](
            e, p, n)

    def check_legacy(self, e, p, n):
        if len(p) < 24:
            self.broke("LEG-001", "payload shorter than 24 bytes", e)
            return
        macro_count, block_count, weight_words = struct.unpack_from("<QQQ", p, 0)
        want = (n + MACRO - 1) // MACRO
        if macro_count != want:
            self.broke("LEG-001", "%d macro blocks for %d colours" % (macro_count, n), e)
        used = 24 + 16 * macro_count + 8 * block_count + 4 * weight_words
        if used > len(p):
            self.broke("LEG-002", "arrays past the payload", e)
            return
        if len(p) != align8(used) or any(p[used:]):
            self.broke("LEG-002", "payload of %d bytes, arrays %d" % (len(p), used), e)
        if macro_count != want:
            return
        macros = [struct.unpack_from("<QQ", p, 24 + 16 * m) for m in range(macro_count)]
        at = 24 + 16 * macro_count
        headers = struct.unpack_from("<%dI" % block_count, p, at)
        total_bits = 32 * weight_words
        if macro_count == 0:
            if block_count:
                self.broke("LEG-003", "block headers without macro blocks", e)
            return
        firsts = [m[0] for m in macros]
        structure_ok = True
        if firsts[0] != 0 or any(b_ <= a for a, b_ in zip(firsts, firsts[1:])) or \
                any(f >= block_count for f in firsts):
            self.broke("LEG-003", "first_header values", e)
            structure_ok = False
        for m, (_, fwb) in enumerate(macros):
            if fwb > total_bits:
                self.broke("LEG-004", "macro block %d" % m, e)
        if not structure_ok:
            return
        for m in range(macro_count):
            lo = firsts[m]
            hi = firsts[m + 1] if m + 1 < macro_count else block_count
            colours = min(MACRO, n - m * MACRO)
            starts = [headers[k] & 0x3FFF for k in range(lo, hi)]
            if starts[0] != 0 or any(b_ <= a for a, b_ in zip(starts, starts[1:])) or \
                    any(s >= colours for s in starts):
                self.broke("LEG-010", "macro block %d" % m, e)
                continue
            fwb = macros[m][1]
            for j, k in enumerate(range(lo, hi)):
                h = headers[k]
                if h >> 16 == 0xFFFF:
                    continue
                bpw = ((h >> 14) & 3) + 1
                length = (starts[j + 1] if j + 1 < len(starts) else colours) - starts[j]
                if fwb + (h >> 16) + length * bpw > total_bits:
                    self.broke("LEG-011", "macro block %d block %d" % (m, k), e)

    def check_fixed(self, e, p, n):
        if len(p) < 16:
            self.broke("FIA-002", "payload shorter than 16 bytes", e)
            return
        bpw, reserved, block_count = struct.unpack_from("<IIQ", p, 0)
        if not 1 <= bpw <= 8 or reserved or n > (1 << 32):
            self.broke("FIA-001", "bits_per_weight %d, reserved %d" % (bpw, reserved), e)
        if not 1 <= bpw <= 8:
            return
        weight_words = (n * bpw + 31) // 32
        used = 16 + 8 * block_count + 4 * weight_words
        if used > len(p):
            self.broke("FIA-002", "arrays past the payload", e)
            return
        if len(p) != align8(used) or any(p[used:]):
            self.broke("FIA-002", "payload of %d bytes, arrays %d" % (len(p), used), e)
        starts = struct.unpack_from("<%dI" % block_count, p, 16)
        if (block_count == 0) != (n == 0) or (starts and (
                starts[0] != 0 or any(b_ <= a for a, b_ in zip(starts, starts[1:])) or
                any(s >= n for s in starts))):
            self.broke("FIA-003", "block starts", e)

    def check_native(self, e, p, n):
        if len(p) < 32:
            self.broke("NAT-005", "payload shorter than its header", e)
            return
        bits = p[0:3]
        page_shift = p[3]
        fields_ok = True
        if any(not 4 <= k <= 8 for k in bits):
            self.broke("NAT-002", "endpoint bits %s" % list(bits), e)
            fields_ok = False
        if not 6 <= page_shift <= 24:
            self.broke("NAT-003", "page_shift %d" % page_shift, e)
            fields_ok = False
        if any(p[4:8]):
            self.broke("NAT-004", "", e)
        block_count, descriptor_bytes, bit_count = struct.unpack_from("<QQQ", p, 8)
        if descriptor_bytes >= (1 << 32):
            self.broke("NAT-008", "descriptor_bytes %d" % descriptor_bytes, e)
            fields_ok = False
        page_count = (n + (1 << page_shift) - 1) >> page_shift if page_shift < 64 else 0
        stream_bytes = (bit_count + 7) // 8
        size = 32 + 16 * page_count + align8(descriptor_bytes) + align8(stream_bytes) + 8
        if size != len(p):
            self.broke("NAT-005", "payload of %d bytes, expected %d" % (len(p), size), e)
            return
        if not fields_ok:
            return
        desc_at = 32 + 16 * page_count
        stream_at = desc_at + align8(descriptor_bytes)
        s_bits = sum(bits)
        # Walk block_count descriptors ([NAT-006], [NAT-007], [NAT-009]).
        blocks = []   # (descriptor offset, first colour, record bit offset, length, bpw)
        d, first, bit = 0, 0, 0
        walk_ok = True
        for k in range(block_count):
            if d >= descriptor_bytes:
                self.broke("NAT-006", "descriptor %d past descriptor_bytes" % k, e)
                walk_ok = False
                break
            d0 = p[desc_at + d]
            bpw, code = d0 & 7, d0 >> 3
            extra = 1 if code == 30 else 2 if code == 31 else 0
            if d + 1 + extra > descriptor_bytes:
                self.broke("NAT-006", "descriptor %d's extra bytes past descriptor_bytes" % k, e)
                walk_ok = False
                break
            if code <= 29:
                length = code + 1
            elif code == 30:
                length = 30 + p[desc_at + d + 1]
            else:
                length = 286 + p[desc_at + d + 1] + 256 * p[desc_at + d + 2]
            if bpw == 6:  # 0..5, or 7 for a literal block [NAT-012]
                self.broke("NAT-007", "descriptor %d: bpw %d" % (k, bpw), e)
                walk_ok = False
                break
            record = (24 * length if bpw == 7 else s_bits if bpw == 0
                      else 2 * s_bits + length * bpw)
            blocks.append((d, first, bit, length, bpw))
            d += 1 + extra
            first += length
            bit += record
        if walk_ok and (d != descriptor_bytes or first != n or bit != bit_count):
            self.broke("NAT-009", "%d blocks: %d descriptor bytes of %d, %d colours of %d, %d bits of %d" % (
                block_count, d, descriptor_bytes, first, n, bit, bit_count), e)
        elif not walk_ok:
            # The chunk does not consist of block_count valid blocks.
            self.broke("NAT-009", "block_count %d does not describe the descriptors" % block_count, e)
        if walk_ok:
            starts = [b_[1] for b_ in blocks]
            import bisect
            for pg in range(page_count):
                colour = pg << page_shift
                k = bisect.bisect_right(starts, colour) - 1
                if k < 0 or colour >= first:
                    break
                bit_offset, desc_offset, block_offset = struct.unpack_from("<QII", p, 32 + 16 * pg)
                dk, fk, bk = blocks[k][0], blocks[k][1], blocks[k][2]
                if bit_offset != bk or desc_offset != dk or block_offset != colour - fk:
                    self.broke("NAT-010", "page %d" % pg, e)
        pad_ok = not any(p[desc_at + descriptor_bytes:stream_at])
        last_byte_ok = True
        if bit_count % 8 and stream_bytes:
            last_byte_ok = not (p[stream_at + stream_bytes - 1] >> (bit_count % 8))
        tail_ok = not any(p[stream_at + stream_bytes:])
        if not (pad_ok and last_byte_ok and tail_ok):
            self.broke("NAT-011", "non-zero padding or slack", e)


class CodedStreamError(Exception):
    """[OCC-012]: the stream does not start with 0 or ends early."""


class RangeDecoder:
    """Spec 7.5: LZMA's binary range decoder with 12-bit probabilities."""

    def __init__(self, stream):
        if len(stream) < 5 or stream[0] != 0:
            raise CodedStreamError()
        self.stream, self.at = stream, 5
        self.code, self.range = int.from_bytes(stream[1:5], "big"), 0xFFFFFFFF

    def decode(self, probs, k):
        prob = probs[k]
        bound = (self.range >> 12) * prob
        if self.code < bound:
            self.range = bound
            probs[k] = prob + ((4096 - prob) >> 4)
            bit = 0
        else:
            self.code -= bound
            self.range -= bound
            probs[k] = prob - (prob >> 4)
            bit = 1
        while self.range < 1 << 24:
            if self.at >= len(self.stream):
                raise CodedStreamError()
            self.range = (self.range << 8) & 0xFFFFFFFF
            self.code = ((self.code << 8) | self.stream[self.at]) & 0xFFFFFFFF
            self.at += 1
        return bit


_AXES = ((1, 0, 0), (0, 1, 0), (0, 0, 1))


class CodedTree:
    """The octree of coded geometry (spec 7.5), level by level: per part,
    the positions of its nodes on a tree level (in its own grid, in Morton
    order) and their child masks."""

    def __init__(self, depth, parts):
        self.depth = depth
        self.parts = parts                 # (root_level, not empty) per part
        self.nodes = []                    # per level: per part a list of positions
        self.masks = []                    # per level: per part a list of masks
        self.where = []                    # per level: per part {position: index}

    def layout(self, level):
        """The nodes of `level` from the masks of the level above; returns
        their number ([OCC-005])."""
        nodes = []
        for p, (root_level, nonempty) in enumerate(self.parts):
            here = []
            if nonempty and root_level == level:
                here = [(0, 0, 0)]
            elif nonempty and root_level < level:
                for (x, y, z), m in zip(self.nodes[level - 1][p], self.masks[level - 1][p]):
                    for c in range(8):
                        if m >> c & 1:
                            here.append((2 * x + (c & 1), 2 * y + (c >> 1 & 1), 2 * z + (c >> 2 & 1)))
            nodes.append(here)
        self.nodes.append(nodes)
        self.where.append([{pos: i for i, pos in enumerate(here)} for here in nodes])
        self.masks.append([[] for _ in nodes])
        return sum(len(here) for here in nodes)

    def decode(self, level, stream):
        """Decodes the masks of `level` (laid out); False on [OCC-012]."""
        try:
            rc = RangeDecoder(stream)
        except CodedStreamError:
            return False
        probs = [2048] * 8192
        lc = min(3, self.depth - 1 - level)
        try:
            for p, here in enumerate(self.nodes[level]):
                where, masks = self.where[level][p], self.masks[level][p]
                for x, y, z in here:
                    minus, plus = [], []
                    for ax, ay, az in _AXES:
                        k = where.get((x - ax, y - ay, z - az))
                        minus.append(masks[k] if k is not None else 0)
                        plus.append(1 if (x + ax, y + ay, z + az) in where else 0)
                    m = 0
                    for c in range(8):
                        if c == 7 and m == 0:
                            m = 0x80   # a mask is never 0: bit 7 is not coded
                            break
                        a_bits = b_bits = 0
                        for a in range(3):
                            bit = 1 << a
                            if c & bit:
                                a_bits |= (m >> (c ^ bit) & 1) << a
                                b_bits |= plus[a] << a
                            else:
                                a_bits |= (minus[a] >> (c | bit) & 1) << a
                                b_bits |= bit
                        n = min(3, popcount(m))
                        if rc.decode(probs, lc << 11 | c << 8 | a_bits << 5 | b_bits << 2 | n):
                            m |= 1 << c
                    masks.append(m)
        except CodedStreamError:
            return False
        return True

    def part_totals(self, p):
        """(voxels, tree nodes) of part p: the set bits on the last level,
        and the nodes on every level (each an attribute in LOD mode)."""
        voxels = sum(popcount(m) for m in self.masks[self.depth - 1][p])
        nodes = sum(len(self.nodes[level][p]) for level in range(self.depth))
        return voxels, nodes


def reading_profiles(data):
    """What a decoder needs to read the parts of a file (PROTOCOL.md 6):
    {"features": the declared bits (None when the header is unusable),
     "counters": counter_mode (None when unknown),
     "streams": {"raw:0": [profiles], ...}, "metadata": [profiles] or None}."""
    out = {"features": None, "counters": None, "streams": {}, "metadata": None}
    d = bytes(data)
    if len(d) < 64 or d[:10] != IDENTIFIER or u16(d, 10) != 1 or u64(d, 56) != xxh64(d[:56]):
        return out
    out["features"] = u64(d, 40)
    count = u32(d, 32)
    if count > DEFAULT_LIMITS["max_sections"] or 64 + 48 * count > len(d):
        return out
    c = Checker(d, None)
    c.entries = [Entry(i, d) for i in range(count)]
    c.by_index = {e.index: e for e in c.entries}
    c.stream_profiles()
    for e in c.entries:
        if e.type in STREAM_TYPES and e.profiles is not None:
            out["streams"][c.stream_token(e)] = e.profiles
        if e.type == METADATA:
            out["metadata"] = e.profiles
        if e.type == GEOMETRY_INFO and e.end <= len(d):
            b = d[e.offset:e.end] if e.codec == 0 else zstd_frame(d[e.offset:e.end], e.decoded)
            if b is not None and len(b) >= 12:
                out["counters"] = u32(b, 8)
    return out


def utf8(b):
    try:
        b.decode("utf-8")
    except UnicodeDecodeError:
        return False
    return True


def check(data, limits=None):
    """Every violation of `data` a reader may report (spec 12.3)."""
    return Checker(data, limits).run()


def main():
    import argparse
    import json
    parser = argparse.ArgumentParser(description="lists every reportable violation of .svdag files")
    parser.add_argument("files", nargs="+")
    parser.add_argument("--limit", action="append", default=[], help="NAME=VALUE (spec 10)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    limits = {k: int(v) for k, v in (x.split("=", 1) for x in args.limit)}
    status = 0
    for path in args.files:
        with open(path, "rb") as f:
            found = check(f.read(), limits)
        if args.json:
            print(json.dumps({"file": path, "violations": [v.as_json() for v in found]}))
        else:
            print("%s: %s" % (path, "valid" if not found else "%d violation(s)" % len(found)))
            for v in found:
                print("  " + repr(v))
        status |= 1 if found else 0
    return status


if __name__ == "__main__":
    sys.exit(main())
