"""Streaming (prefix) readers, node lookups and the remaining read limits."""

from __future__ import annotations

import numpy as np
import pytest

import svdag
from conftest import unique_last


@pytest.fixture
def scene(rng):
    coords = rng.integers(0, 128, size=(20000, 3), dtype=np.uint32)
    colors = rng.integers(0, 256, size=(20000, 3), dtype=np.uint8)
    coords, colors = unique_last(coords, colors)
    return coords, colors, svdag.build(coords, colors, depth=7, lod=True).to_bytes(codec="zstd")


def test_levels_arrive_coarse_first_and_the_end_equals_open(scene):
    coords, colors, data = scene
    r = svdag.open_prefix()
    assert r.streaming and not r.complete
    seen = []
    for start in range(0, len(data), 997):
        r.append(data[start:start + 997])
        levels = r.available_levels
        seen.append(levels)
        if 0 < levels < 6:
            # A coarse node query already works on the levels received.
            node = r.node_at(coords[:50], level=levels - 1)
            assert node["found"].all()
    assert seen == sorted(seen) and seen[-1] == 6 and seen[0] < 6
    r.finish()
    assert r.complete
    whole = svdag.open(data)
    np.testing.assert_array_equal(r.voxels(), whole.voxels())
    np.testing.assert_array_equal(r.colors_at(coords, level=3), whole.colors_at(coords, level=3))
    # Complete: attributes are a view of the reader's own buffer now.
    assert np.shares_memory(r.attributes(), r.attributes())


def test_stream_stopping_short_is_truncated(scene):
    _, _, data = scene
    r = svdag.open_prefix()
    r.append(data[: len(data) // 2])
    with pytest.raises(svdag.TruncatedError):
        r.finish()
    # Bytes past the declared file size fail the reader.
    over = svdag.open_prefix()
    over.append(data)
    with pytest.raises(svdag.Error):
        over.append(b"\0" * 64)


def test_damaged_stream_fails_at_once(scene):
    _, _, data = scene
    r = svdag.open_prefix()
    with pytest.raises(svdag.NotSvdagError):
        r.append(b"GIF89a" + data[6:100])
    with pytest.raises(svdag.NotSvdagError):  # failed readers stay failed
        r.append(data[100:200])


def test_node_at_fields(scene):
    coords, colors, data = scene
    r = svdag.open(data)
    root = r.node_at(coords[:3], level=0)
    assert root["found"].all()
    assert (root["attribute_index"] == 0).all()  # LOD: the root is pre-order 0
    assert (root["attribute_count"] == r.info["attribute_count"]).all()
    voxel = r.node_at(tuple(int(v) for v in coords[0]), level=7)
    assert voxel["found"] and voxel["child_mask"] == 1 and voxel["attribute_count"] == 1
    assert voxel["attribute_index"] == r.attribute_index(coords[0])
    empty = r.node_at([[200, 0, 0]], level=7)
    assert not empty["found"][0] and empty["attribute_index"][0] == svdag.NO_INDEX


def test_all_read_limits(scene):
    _, _, data = scene
    with pytest.raises(svdag.LimitExceededError):
        svdag.open(data, max_sections=2)
    with pytest.raises(svdag.LimitExceededError):
        svdag.open(data, max_depth=5)
    svdag.open(data, max_parts=1, max_metadata_entries=10).close()
    with pytest.raises(TypeError):
        svdag.open(data, max_everything=1)
