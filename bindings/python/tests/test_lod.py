"""colors_at at coarser levels (LOD): the stored node colours of an LOD file,
the ones computed from leaves, and a numpy reference agree."""

from __future__ import annotations

import numpy as np
import pytest

import svdag
from conftest import unique_last


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    x = c.astype(np.float64) / 255.0
    lin = np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)
    return lin.astype(np.float32).astype(np.float64)  # libsvdag's table is float


def linear_to_srgb8(v: np.ndarray) -> np.ndarray:
    v = np.clip(v, 0.0, 1.0)
    s = np.where(v <= 0.0031308, v * 12.92, 1.055 * v ** (1 / 2.4) - 0.055)
    return np.floor(s * 255.0 + 0.5).astype(np.uint8)


def reference_at_level(coords, colors, depth, level):
    """Per voxel: the mean (linear light) colour of the voxels sharing its
    node at `level`."""
    shift = depth - level
    keys = (coords.astype(np.int64) >> shift)
    _, node, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    node = node.reshape(-1)
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, node, srgb_to_linear(colors))
    return linear_to_srgb8(sums[node] / counts[node, None])


@pytest.fixture
def scene(rng):
    coords = rng.integers(0, 32, size=(3000, 3), dtype=np.uint32)
    colors = rng.integers(0, 256, size=(3000, 3), dtype=np.uint8)
    return unique_last(coords, colors)


def test_lod_levels_match_leaf_averages_and_numpy(scene):
    coords, colors = scene
    lod = svdag.build(coords, colors, depth=5, lod=True).open()
    leaf = svdag.build(coords, colors, depth=5).open()
    assert lod.info["attribute_mode"] == "lod" and leaf.info["attribute_mode"] == "leaf"
    for level in range(0, 6):
        stored = lod.colors_at(coords, level=level)
        computed = leaf.colors_at(coords, level=level)
        # The binding averages leaves exactly as the LOD builder does.
        np.testing.assert_array_equal(stored, computed, err_msg=f"level {level}")
        ref = reference_at_level(coords, colors, 5, level)
        assert np.abs(stored.astype(int) - ref.astype(int)).max() <= 1, f"level {level}"
    # The voxel level is the input, and the root is one colour for all.
    np.testing.assert_array_equal(lod.colors_at(coords, level=5), colors)
    root = lod.colors_at(coords, level=0)
    assert (root == root[0]).all()


def test_lod_colors_at_empty_nodes(scene):
    coords, colors = scene
    with svdag.build(coords, colors, depth=6, lod=True).open() as r:
        # Grid 64^3 with voxels only in 0..31: the octant at 32.. is empty.
        c, found = r.colors_at([[40, 40, 40], [0, 0, 0]], level=1, return_found=True)
        assert list(found) == [False, True]
        assert not c[0].any()


def test_float_lod_is_the_plain_mean(rng):
    coords = rng.integers(0, 8, size=(200, 3), dtype=np.uint32)
    values = rng.random((200, 3)).astype(np.float32)
    coords, values = unique_last(coords, values)
    with svdag.build(coords, values, depth=3, lod=True).open() as r:
        root = r.colors_at(coords[:1], level=0)[0]
        np.testing.assert_allclose(root, values.astype(np.float64).mean(axis=0), rtol=1e-6)
