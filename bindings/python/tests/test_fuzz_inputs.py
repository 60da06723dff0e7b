"""The property of the Python fuzz target (fuzz/fuzz_python_open.py) on the
fuzz seeds and on every regression input kept in fuzz/regressions/, so CI
replays them without atheris (the campaign itself runs outside CI:
fuzz/README.md)."""

import importlib.util
import os

import pytest

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..")
FUZZ = os.path.join(ROOT, "fuzz")


def load_target():
    spec = importlib.util.spec_from_file_location("fuzz_python_open",
                                                  os.path.join(FUZZ, "fuzz_python_open.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def inputs():
    found = []
    for top in ("corpus", "regressions"):
        for target in ("fuzz_reader", "fuzz_stream", "fuzz_python_open"):
            folder = os.path.join(FUZZ, top, target)
            if os.path.isdir(folder):
                found += [os.path.join(folder, f) for f in sorted(os.listdir(folder))]
    return found


TARGET = load_target()


@pytest.mark.parametrize("path", inputs(), ids=os.path.basename)
def test_fuzz_input_keeps_the_property(path):
    with open(path, "rb") as f:
        data = f.read()
    TARGET.check(data)
    # and two mutations of it: a cut and a flipped byte in the middle
    TARGET.check(data[: len(data) * 2 // 3])
    if data:
        flipped = bytearray(data)
        flipped[len(data) // 2] ^= 0x5A
        TARGET.check(bytes(flipped))
