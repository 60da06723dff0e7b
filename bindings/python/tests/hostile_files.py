"""Small hostile .svdag files, written from spec/svdag-format.md alone (no
libsvdag): a solid cube whose attribute streams decode to far more than the
file, and a metadata section that decodes to gigabytes of nothing valid.

zstd frames of zeros are made of RLE blocks (RFC 8878 section 3.1.1.2): 4
bytes describe 128 KiB, so 1 GiB takes 32 KiB. Checksums are xxh64 (seed
0), implemented here for the few hundred KiB these files hash."""

import struct

_P1, _P2, _P3, _P4, _P5 = (0x9E3779B185EBCA87, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9,
                           0x85EBCA77C2B2AE63, 0x27D4EB2F165667C5)
_M = (1 << 64) - 1


def _rotl(x, r):
    return ((x << r) | (x >> (64 - r))) & _M


def _round(acc, lane):
    acc = (acc + lane * _P2) & _M
    return (_rotl(acc, 31) * _P1) & _M


def xxh64(data, seed=0):
    n, i = len(data), 0
    if n >= 32:
        v = [(seed + _P1 + _P2) & _M, (seed + _P2) & _M, seed, (seed - _P1) & _M]
        lanes = struct.unpack_from("<%dQ" % (4 * (n // 32)), data)
        for k in range(0, len(lanes), 4):
            v = [_round(v[j], lanes[k + j]) for j in range(4)]
        i = 32 * (n // 32)
        h = (_rotl(v[0], 1) + _rotl(v[1], 7) + _rotl(v[2], 12) + _rotl(v[3], 18)) & _M
        for j in range(4):
            h = ((h ^ _round(0, v[j])) * _P1 + _P4) & _M
    else:
        h = (seed + _P5) & _M
    h = (h + n) & _M
    while i + 8 <= n:
        (k1,) = struct.unpack_from("<Q", data, i)
        h = (_rotl(h ^ _round(0, k1), 27) * _P1 + _P4) & _M
        i += 8
    if i + 4 <= n:
        (k,) = struct.unpack_from("<I", data, i)
        h = (_rotl(h ^ ((k * _P1) & _M), 23) * _P2 + _P3) & _M
        i += 4
    while i < n:
        h = (_rotl(h ^ ((data[i] * _P5) & _M), 11) * _P1) & _M
        i += 1
    h ^= h >> 33
    h = (h * _P2) & _M
    h ^= h >> 29
    h = (h * _P3) & _M
    return h ^ (h >> 32)


def zstd_frame(head, zeros):
    """One zstd frame: the bytes of head as a raw block, then `zeros` zero
    bytes as RLE blocks; single segment, with its content size."""
    out = bytearray(struct.pack("<IB", 0xFD2FB528, 0xE0))  # FCS 8 bytes, single segment
    out += struct.pack("<Q", len(head) + zeros)
    blocks = []
    if head:
        blocks.append((0, len(head), bytes(head)))
    left = zeros
    while left:
        n = min(left, 128 * 1024)
        blocks.append((1, n, b"\0"))
        left -= n
    for k, (kind, size, payload) in enumerate(blocks):
        last = 1 if k == len(blocks) - 1 else 0
        header = last | kind << 1 | size << 3
        out += struct.pack("<I", header)[:3] + payload
    return bytes(out)


def _container(sections, features=1):
    """sections: (type, flags, param, codec, stored, decoded_length)."""
    count = len(sections)
    # Sections at multiples of 64 after the directory, zero gaps, the file
    # ending after the last one (spec 2, [CONT-004] .. [CONT-008]).
    out = bytearray(64 + 48 * count)
    pos = (64 + 48 * count + 63) & ~63
    directory = bytearray()
    for t, flags, param, codec, stored, decoded in sections:
        out += b"\0" * (pos - len(out))
        directory += struct.pack("<IIQQQIIQ", t, flags, pos, len(stored), decoded, codec, param,
                                 xxh64(stored))
        out += stored
        pos = (len(out) + 63) & ~63
    out[64:64 + len(directory)] = directory
    header = bytearray(b"\x89SVDAG\r\n\x1a\n")
    header += struct.pack("<HHH", 1, 0, 64)
    header += struct.pack("<QQIIQQ", len(out), 64, count, 48, features, xxh64(bytes(directory)))
    header += struct.pack("<Q", xxh64(bytes(header)))
    out[0:64] = header
    return bytes(out)


def _solid_cube_sections(depth):
    """geometry-info, part table and levels of a solid cube of 2^depth per
    axis (per-node counters, leaf attributes), one node per level."""
    voxels = 1 << (3 * depth)
    gi = bytearray(64)
    struct.pack_into("<IIIIQQ", gi, 0, depth, depth - 1, 0, 0, voxels, voxels)
    struct.pack_into("<I", gi, 44, 1)
    pt = bytearray(48)
    struct.pack_into("<II", pt, 0, 1, 0)
    struct.pack_into("<IIQQQ", pt, 8, 0, 0, voxels, 0, voxels)
    out = [(0x10, 1, 0, 0, bytes(gi), 64), (0x12, 1, 0, 0, bytes(pt), 48)]
    for level in range(depth - 2):
        count = voxels >> (3 * level)
        escape = count >= 0xFFFFFF
        words = [0xFF | (0xFFFFFF if escape else count) << 8] + [0] * 8
        payload = struct.pack("<9I", *words) + b"\0" * 4
        overflow = struct.pack("<QQ", 0, count) if escape else b""
        body = struct.pack("<QQ", 9, 1 if escape else 0) + payload + overflow
        out.append((0x11, 1, level, 0, body, len(body)))
    leaf = struct.pack("<QQQ", 1, 0, 0xFFFFFFFFFFFFFFFF)
    out.append((0x11, 1, depth - 2, 0, leaf, len(leaf)))
    return out


def cube_with_streams(depth, streams):
    """A valid file: the cube and `streams` one-channel u8 streams of zeros,
    zstd-compressed, each 32 + 2^(3 depth) bytes decoded."""
    elements = 1 << (3 * depth)
    head = struct.pack("<IIIIQQ", 1, 0, 0, 0, elements, 0)
    frame = zstd_frame(head, elements)
    sections = _solid_cube_sections(depth)
    for s in range(streams):
        sections.append((0x20, 0, s, 1, frame, 32 + elements))
    return _container(sections)


def metadata_bomb(decoded):
    """A 16^3 cube with a zstd metadata section of `decoded` zero bytes:
    entry count 0, then garbage ([META-001])."""
    sections = _solid_cube_sections(4)
    sections.insert(0, (0x01, 0, 0, 1, zstd_frame(b"", decoded), decoded))
    return _container(sections)
