#!/usr/bin/env python3
"""An independent model of the sg lobe encodings and their evaluation, written
from spec/sg-draft.md (sections "Lobe encodings" and "Evaluation") and not
from the C code, checked against the C results that sg_vectors wrote.

    check_sg_model.py VECTORS.json

Every element is decoded here from its bytes (octahedral axis, log2
sharpness, RGB9E5 or half amplitudes) and evaluated in double precision;
each C result must be within the spec's tolerance (SG-031): 1e-4 times the
sum of the element's |amplitudes| (evaluation), or of the environment value
(environment term)."""
import json
import math
import struct
import sys

import numpy as np

RGB8, RGB12, MONO8 = 1, 2, 3


def half(bits):
    return float(np.array([bits], dtype=np.uint16).view(np.float16)[0])


def oct_coordinate(q, bits):
    c = (1 << (bits - 1)) - 1
    return min((q - c) / c, 1.0)


def oct_direction(px, py):
    z = 1.0 - abs(px) - abs(py)
    x, y = px, py
    if z < 0:
        x = (1.0 - abs(py)) * (1.0 if px >= 0 else -1.0)
        y = (1.0 - abs(px)) * (1.0 if py >= 0 else -1.0)
    n = math.sqrt(x * x + y * y + z * z)
    return np.array([x / n, y / n, z / n])


def rgb9e5(w):
    e = (w >> 27) - 24
    return np.array([(w & 511) * 2.0 ** e, ((w >> 9) & 511) * 2.0 ** e, ((w >> 18) & 511) * 2.0 ** e])


def decode(encoding, data):
    """The lobes of an element: (axis, sharpness, rgb amplitude) each."""
    lobes = []
    size = 12 if encoding == RGB12 else 8
    for at in range(0, len(data), size):
        words = struct.unpack_from("<%dI" % (size // 4), data, at)
        if encoding in (RGB8, MONO8):
            axis = oct_direction(oct_coordinate(words[0] & 2047, 11), oct_coordinate((words[0] >> 11) & 2047, 11))
            sharpness = 2.0 ** ((words[0] >> 22) * 14.0 / 1023.0 - 2.0)
            if encoding == RGB8:
                amplitude = rgb9e5(words[1])
            else:
                assert words[1] >> 16 == 0, "MONO8: bits 16-31 of word 1 must be zero"
                amplitude = np.full(3, half(words[1] & 0xFFFF))
        else:
            axis = oct_direction(oct_coordinate(words[0] & 0xFFFF, 16), oct_coordinate(words[0] >> 16, 16))
            sharpness = half(words[1] & 0xFFFF)
            amplitude = np.array([half(words[1] >> 16), half(words[2] & 0xFFFF), half(words[2] >> 16)])
        lobes.append((axis, sharpness, amplitude))
    return lobes


def evaluate(lobes, v):
    total = np.zeros(3)
    for axis, sharpness, amplitude in lobes:
        total += amplitude * math.exp(sharpness * (min(float(np.dot(axis, v)), 1.0) - 1.0))
    return total


def main():
    vectors = json.load(open(sys.argv[1]))
    tolerance = vectors["tolerance"]
    failures = checked = 0
    worst = 0.0
    for case in vectors["cases"]:
        lobes = decode(case["encoding"], bytes.fromhex(case["element"]))
        assert len(lobes) == case["lobes"]
        scale = sum(np.abs(a) for _, _, a in lobes)
        for q in case["queries"]:
            v = np.array(q[0:3], dtype=np.float64)
            env = np.array(q[3:6])
            expect = evaluate(lobes, v)
            vis = min(max(expect[0], 0.0), 1.0)
            for c in range(3):
                allowed = tolerance * scale[c] + 1e-30
                err = abs(q[6 + c] - expect[c])
                worst = max(worst, err / allowed)
                checked += 1
                if err > allowed:
                    failures += 1
                    if failures <= 5:
                        print("encoding %d, %d lobes: C %.9g, model %.9g" % (case["encoding"], len(lobes), q[6 + c], expect[c]))
                if case["encoding"] == MONO8:
                    allowed = tolerance * env[c] + 1e-30
                    err = abs(q[9 + c] - vis * env[c])
                    checked += 1
                    if err > allowed:
                        failures += 1
    print("%d values checked, worst error %.4f of the tolerance, %d outside" % (checked, worst, failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
