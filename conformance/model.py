"""The model of a file's geometry and attributes that the conformance
vectors' expected answers are predicted from (spec sections 1, 7.3, 7.4),
independently of the reference reader. Python standard library only."""

import bisect
import struct

SECTION_GEOMETRY_INFO = 0x0010
SECTION_GEOMETRY_LEVEL = 0x0011
SECTION_GEOMETRY_CODED = 0x0050
SECTION_PART_TABLE = 0x0012
SECTION_ATTRIBUTE_RAW = 0x0020
SECTION_CHUNK_INDEX = 0x0038


_SPREAD = [sum(((i >> k) & 1) << (3 * k) for k in range(8)) for i in range(256)]


def _spread(v):
    return _SPREAD[v & 255] | _SPREAD[(v >> 8) & 255] << 24 | _SPREAD[(v >> 16) & 255] << 48


def morton(x, y, z):
    """Bit k of x to bit 3k, of y to 3k+1, of z to 3k+2 (spec 1)."""
    return _spread(x) | _spread(y) << 1 | _spread(z) << 2


class PartModel:
    """One part: its voxels (grid coordinates -> element tuple) and what
    the spec says every query about it must answer."""

    def __init__(self, depth, voxels, lod, counters):
        self.depth = depth
        self.voxels = voxels
        self.lod = lod
        self.counters = counters
        self.by_code = {morton(*v): v for v in voxels}
        self.codes = sorted(self.by_code)
        d = depth
        # Octree nodes as (start code, level): sorted, that is depth-first
        # pre-order with children in increasing child index ([ATTR-003]).
        nodes = set()
        for code in self.codes:
            for level in range(d + 1):
                shift = 3 * (d - level)
                nodes.add(((code >> shift) << shift, level))
        self.nodes = sorted(nodes)
        self.node_set = nodes
        self.base = 0

    @property
    def voxel_count(self):
        return len(self.codes)

    @property
    def attribute_count(self):
        if self.counters == "none":
            return 0
        return len(self.nodes) if self.lod else len(self.codes)

    def inside(self, x, y, z):
        n = 1 << self.depth
        return 0 <= x < n and 0 <= y < n and 0 <= z < n

    def node_start(self, x, y, z, level):
        shift = 3 * (self.depth - level)
        return (morton(x, y, z) >> shift) << shift

    def has_node(self, x, y, z, level):
        return self.inside(x, y, z) and (self.node_start(x, y, z, level), level) in self.node_set

    def index_of_node(self, start, level):
        if self.lod:
            return self.base + bisect.bisect_left(self.nodes, (start, level))
        return self.base + bisect.bisect_left(self.codes, start)

    def count_of_node(self, start, level):
        span = 1 << (3 * (self.depth - level))
        if self.lod:
            first = bisect.bisect_left(self.nodes, (start, level))
            end = bisect.bisect_left(self.nodes, (start + span, -1))
            return end - first
        return bisect.bisect_left(self.codes, start + span) - bisect.bisect_left(self.codes, start)

    def mask_of_node(self, start, level):
        if level == self.depth:
            return 1
        child_span = 1 << (3 * (self.depth - level - 1))
        mask = 0
        for c in range(8):
            if (start + c * child_span, level + 1) in self.node_set:
                mask |= 1 << c
        return mask

    def voxel_index(self, x, y, z):
        return self.index_of_node(morton(x, y, z), self.depth)


class FileModel:
    """The whole file: parts, modes and attribute stream."""

    def __init__(self, parts, counters="per-node", lod=False, channel_type=None,
                 channels=0, origin=(0, 0, 0), depth=None):
        self.counters = counters
        self.lod = lod
        self.channel_type = channel_type
        self.channels = channels
        self.origin = origin
        self.depth = depth or max(p.depth for p in parts)
        self.parts = parts
        # The attribute stream the queries address, and for a coded stream
        # its elements as the codec model decodes them (None: unknown, the
        # reference's answers are taken).
        self.stream_token = "raw:0"
        self.coded = False
        self.decoded = None
        base = 0
        for p in parts:
            p.base = base
            base += p.attribute_count

    @property
    def level_count(self):
        return self.depth - 1

    def root_level(self, p):
        return self.depth - self.parts[p].depth

    def info_line(self, streaming_alternatives=False):
        """streaming_alternatives: before the part table has arrived a
        streaming reader may give the part count of geometry-info or 0
        (PROTOCOL.md 4.1)."""
        line = self.info_line_with_parts(len(self.parts))
        if streaming_alternatives:
            return [line, self.info_line_with_parts(0)]
        return line

    def info_line_with_parts(self, part_count):
        return ("info depth %d level_count %d counters %s attribute_mode %s voxels %d "
                "attributes %d parts %d origin %d %d %d" % (
                    self.depth, self.level_count, self.counters,
                    "lod" if self.lod else "leaf",
                    sum(p.voxel_count for p in self.parts),
                    sum(p.attribute_count for p in self.parts), part_count,
                    self.origin[0], self.origin[1], self.origin[2]))

    def part_line(self, p):
        part = self.parts[p]
        return "part root_level %d depth %d root * voxels %d attribute_base %d attribute_count %d" % (
            self.root_level(p), part.depth, part.voxel_count, part.base, part.attribute_count)

    def file_level(self, p, level):
        return min(self.root_level(p) + level, self.level_count - 1)

    def node_line(self, p, x, y, z, level):
        part = self.parts[p]
        if not part.has_node(x, y, z, level):
            return "none"
        start = part.node_start(x, y, z, level)
        line = "node file_level %d offset * mask %d" % (self.file_level(p, level),
                                                         part.mask_of_node(start, level))
        if self.counters == "none":
            return line + " index - count -"
        return line + " index %d count %d" % (part.index_of_node(start, level),
                                              part.count_of_node(start, level))

    def contains_line(self, p, x, y, z):
        part = self.parts[p]
        return "1" if part.inside(x, y, z) and (x, y, z) in part.voxels else "0"

    def index_line(self, p, x, y, z):
        part = self.parts[p]
        if self.counters == "none":
            return "no_attributes"
        if not (part.inside(x, y, z) and (x, y, z) in part.voxels):
            return "none"
        return str(part.voxel_index(x, y, z))

    def element_text(self, element):
        if self.channel_type == "f32":
            return " ".join(float_text(v) for v in element)
        return " ".join(str(v) for v in element)

    def voxel_attr_line(self, p, x, y, z):
        part = self.parts[p]
        if self.counters == "none":
            return "no_attributes"
        if not (part.inside(x, y, z) and (x, y, z) in part.voxels):
            return "none"
        if self.coded:
            return self.coded_line(part.voxel_index(x, y, z))
        return self.element_text(part.voxels[(x, y, z)])

    def coded_line(self, index):
        if self.decoded is None:
            return None
        return "none" if index >= len(self.decoded) else self.element_text(self.decoded[index])

    def node_attr_line(self, p, x, y, z, level):
        part = self.parts[p]
        if not part.has_node(x, y, z, level):
            return "none"
        if self.coded:
            return self.coded_line(part.index_of_node(part.node_start(x, y, z, level), level))
        if level == part.depth:
            return self.element_text(part.voxels[(x, y, z)])
        return None  # an internal node's value is the writer's choice

    def attr_line(self, index):
        """Element `index` of the raw stream when the model knows it: every
        voxel in leaf mode, only the voxels' own nodes in LOD mode."""
        total = sum(p.attribute_count for p in self.parts)
        if index >= total:
            return "none"
        if self.coded:
            return self.coded_line(index)
        for part in self.parts:
            if part.base <= index < part.base + part.attribute_count:
                local = index - part.base
                if not self.lod:
                    return self.element_text(part.voxels[part.by_code[part.codes[local]]])
                start, level = part.nodes[local]
                if level == part.depth:
                    return self.element_text(part.voxels[part.by_code[start]])
                return None  # an internal node's value is the writer's choice
        return None


def float_text(v):
    return "%.9g" % v


# ---- reading a file's layout (spec 2-4) ------------------------------------

def directory(data):
    count = struct.unpack_from("<I", data, 32)[0]
    entries = []
    for i in range(count):
        t, flags, offset, stored, decoded, codec, param, _ = struct.unpack_from(
            "<IIQQQIIQ", data, 64 + 48 * i)
        entries.append({"type": t, "offset": offset, "end": offset + stored, "param": param,
                        "codec": codec})
    return entries
