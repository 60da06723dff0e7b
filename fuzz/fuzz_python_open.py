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

``check(data)`` is the property; bindings/python/tests/test_fuzz_inputs.py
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


def check(data):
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
