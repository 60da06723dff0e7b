#!/usr/bin/env python3
"""Fuzz target for the Python package: svdag.open(bytes) on any input.

    .venv/bin/python fuzz/fuzz_python_open.py [atheris/libFuzzer options] [CORPUS...]

(atheris from PyPI in the project venv: ``.venv/bin/pip install atheris``;
fuzz/README.md has the campaign.) Any bytes must either raise an
``svdag.Error`` subclass, with its rule and offset, or open into a reader
whose every query returns or raises an ``svdag.Error``: never another
exception, never a crash. The same bytes through ``bytes``, a read-only
``memoryview`` and a ``bytearray`` (copied) give the same verdict, and fed
to ``svdag.open_prefix`` in pieces the same verdict and the same answers.

Each input runs as given and with its checksums recomputed (random
mutations almost never keep an xxh64 intact). ``check(data)`` is the
property; bindings/python/tests/test_fuzz_inputs.py
runs it on the seeds and regression inputs in CI without atheris.
"""

import sys

import numpy as np

try:
    import atheris
except ImportError:  # the CI replay does not need it
    atheris = None

if atheris is not None and __name__ == "__main__":
    with atheris.instrument_imports():
        import svdag
else:
    import svdag

MIB = 1 << 20


def limits(size):
    # As fuzz_reader: well above what a legal file of this size decodes to,
    # far below what would let a 4 KB input use gigabytes.
    bound = 16 * size + MIB // 4
    return {"max_decoded_section": bound, "max_total_memory": bound}


def points_of(data, depth):
    raw = np.frombuffer(data[: len(data) // 4 * 4], dtype="<u4")[:36]
    pts = np.zeros((12, 3), dtype=np.uint32)
    if raw.size:
        flat = np.resize(raw, 36).reshape(12, 3)
        pts[:] = flat & np.uint32((1 << depth) - 1)
        pts[11] = flat[11]  # one point outside the grid
    return pts


def answers(reader, data):
    """Everything the reader says about itself and about points taken from
    the input; each query returns or raises an svdag.Error."""
    out = {"info": reader.info, "metadata": reader.metadata, "sections": reader.sections,
           "levels": reader.levels, "parts": reader.parts,
           "streams": reader.attribute_streams}
    for s, stream in enumerate(reader.attribute_streams):
        try:
            out["stream%d" % s] = reader.attributes(s)[:4096].tobytes() \
                if stream["element_count"] <= 1 << 16 else None
        except svdag.Error as e:
            out["stream%d" % s] = type(e).__name__
    for p, part in enumerate(reader.parts[:2]):
        pts = points_of(data, part["depth"])
        inside = pts[:11]
        out["contains%d" % p] = reader.contains(inside).tobytes()
        try:
            out["index%d" % p] = reader.attribute_index(inside).tobytes()
        except svdag.Error as e:
            out["index%d" % p] = type(e).__name__
        for level in range(0, part["depth"] + 1, max(1, part["depth"] // 4)):
            try:
                node = reader.node_at(inside, level, part=p)
                out["node%d_%d" % (p, level)] = {k: np.asarray(v).tobytes() for k, v in node.items()}
            except svdag.Error as e:
                out["node%d_%d" % (p, level)] = type(e).__name__
        try:
            reader.contains(pts[11:], part=p)
        except svdag.Error:
            pass
    return out


P1, P2, P3, P4, P5 = (0x9E3779B185EBCA87, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9,
                      0x85EBCA77C2B2AE63, 0x27D4EB2F165667C5)
M64 = (1 << 64) - 1


def _rotl(x, r):
    return ((x << r) | (x >> (64 - r))) & M64


def _round(acc, lane):
    return (_rotl((acc + lane * P2) & M64, 31) * P1) & M64


def xxh64(data, seed=0):
    """XXH64, as the format's checksums use it (spec 1.1)."""
    n, i = len(data), 0
    if n >= 32:
        v = [(seed + P1 + P2) & M64, (seed + P2) & M64, seed, (seed - P1) & M64]
        while i + 32 <= n:
            for k in range(4):
                v[k] = _round(v[k], int.from_bytes(data[i + 8 * k:i + 8 * k + 8], "little"))
            i += 32
        h = (_rotl(v[0], 1) + _rotl(v[1], 7) + _rotl(v[2], 12) + _rotl(v[3], 18)) & M64
        for k in range(4):
            h = ((h ^ _round(0, v[k])) * P1 + P4) & M64
    else:
        h = (seed + P5) & M64
    h = (h + n) & M64
    while i + 8 <= n:
        h ^= _round(0, int.from_bytes(data[i:i + 8], "little"))
        h = (_rotl(h, 27) * P1 + P4) & M64
        i += 8
    if i + 4 <= n:
        h ^= (int.from_bytes(data[i:i + 4], "little") * P1) & M64
        h = (_rotl(h, 23) * P2 + P3) & M64
        i += 4
    while i < n:
        h ^= (data[i] * P5) & M64
        h = (_rotl(h, 11) * P1) & M64
        i += 1
    h ^= h >> 33
    h = (h * P2) & M64
    h ^= h >> 29
    h = (h * P3) & M64
    return h ^ (h >> 32)


def fix_checksums(data):
    """The header, directory and section checksums a mutation broke,
    recomputed as far as the bytes allow (as fuzz_reader.c does), so that
    inputs get past them to the structure behind."""
    d = bytearray(data)
    if len(d) < 64:
        return bytes(d)
    count = int.from_bytes(d[32:36], "little")
    entries = min(count, (len(d) - 64) // 48)
    for e in range(entries):
        at = 64 + 48 * e
        offset = int.from_bytes(d[at + 8:at + 16], "little")
        length = int.from_bytes(d[at + 16:at + 24], "little")
        if offset <= len(d) and length <= len(d) - offset:
            d[at + 40:at + 48] = xxh64(bytes(d[offset:offset + length])).to_bytes(8, "little")
    d[48:56] = xxh64(bytes(d[64:64 + 48 * entries])).to_bytes(8, "little")
    d[56:64] = xxh64(bytes(d[:56])).to_bytes(8, "little")
    return bytes(d)


def check(data):
    check_one(data)
    fixed = fix_checksums(data)
    if fixed != bytes(data):
        check_one(fixed)


def check_one(data):
    data = bytes(data)
    size = len(data)
    got = []
    for source in (data, memoryview(data), bytearray(data)):
        try:
            r = svdag.open(source, **limits(size))
        except svdag.Error as e:
            assert isinstance(e.rule, str) and (e.offset is None or isinstance(e.offset, int)), e
            got.append((type(e).__name__, None))
            continue
        with r:
            got.append(("ok", answers(r, data)))
    first = got[0]
    for other in got[1:]:
        assert other[0] == first[0], (first[0], other[0])
        if first[0] == "ok":
            assert other[1] == first[1]
    # The streaming reader, fed in pieces cut where the bytes say.
    r = svdag.open_prefix(**limits(size))
    at, cut, failed = 0, 0, None
    with r:
        try:
            while at < size:
                n = 1 + (data[cut % size] * 7 + cut) % 509
                r.append(data[at:at + n])
                at += n
                cut += 1
            r.finish()
        except svdag.Error as e:
            failed = type(e).__name__
        complete = failed is None and r.complete
        assert complete == (first[0] == "ok"), (first[0], failed)
        if complete:
            assert answers(r, data) == first[1]


def main():
    atheris.Setup(sys.argv, lambda data: check(data))
    atheris.Fuzz()


if __name__ == "__main__":
    if atheris is None:
        sys.exit("fuzz_python_open.py: atheris is not installed (.venv/bin/pip install atheris)")
    main()
