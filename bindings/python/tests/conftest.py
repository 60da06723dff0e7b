"""Shared fixtures of the svdag Python tests."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import svdag

REPO = pathlib.Path(__file__).resolve().parents[3]
# In CI the repository is a fresh clone with ../shared beside it.
SHARED_DATA = REPO.parent / "shared" / "data"


def morton(coords: np.ndarray) -> np.ndarray:
    """Morton codes (x in bit 3k, y in 3k+1, z in 3k+2), as svdag.h defines."""
    c = coords.astype(np.uint64)
    code = np.zeros(len(c), dtype=np.uint64)
    for bit in range(21):
        for axis in range(3):
            code |= ((c[:, axis] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(3 * bit + axis)
    return code


def unique_last(coords: np.ndarray, values: np.ndarray):
    """Unique voxels in Morton order, each with the value of its last
    occurrence (the builder's rule for duplicates)."""
    codes = morton(coords)
    order = np.argsort(codes, kind="stable")
    sorted_codes = codes[order]
    last = np.ones(len(order), dtype=bool)
    last[:-1] = sorted_codes[1:] != sorted_codes[:-1]
    keep = order[last]
    return coords[keep], values[keep]


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


@pytest.fixture
def colored(rng):
    """(coords, colors): 5000 random voxels (with duplicates) in a 64^3
    grid, RGB8 colours."""
    coords = rng.integers(0, 64, size=(5000, 3), dtype=np.uint32)
    colors = rng.integers(0, 256, size=(5000, 3), dtype=np.uint8)
    return coords, colors


@pytest.fixture
def colored_file(tmp_path, colored):
    coords, colors = colored
    path = tmp_path / "colored.svdag"
    svdag.build(coords, colors, depth=6).save(path, codec="zstd")
    return path
