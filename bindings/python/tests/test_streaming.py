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


@pytest.mark.parametrize("layout", [dict(), dict(codec="zstd"),
                                    dict(color_codec="native", chunk_elements=1 << 14)])
def test_lod_colors_from_a_prefix_once_the_attribute_bytes_arrive(rng, layout):
    # Coarse colours of an LOD file come from the attribute section: a
    # prefix without its last byte raises "not arrived yet", the byte that
    # completes it (no finish() needed) makes every level's colours those
    # of the whole file.
    coords = rng.integers(0, 128, size=(40000, 3), dtype=np.uint32)
    colors = rng.integers(0, 256, size=(40000, 3), dtype=np.uint8)
    coords, colors = unique_last(coords, colors)
    codec = layout.pop("codec", "none")
    data = svdag.build(coords, colors, depth=7, lod=True, **layout).to_bytes(codec=codec)
    whole = svdag.open(data)
    levels = [s for s in whole.sections if s.type_name == "geometry-level"]
    after_levels = levels[-1].offset + levels[-1].stored_length
    assert all(s.offset >= after_levels for s in whole.sections
               if s.type_name not in ("metadata", "geometry-info", "part-table", "geometry-level"))
    r = svdag.open_prefix()
    r.append(data[:after_levels])
    assert r.available_levels == whole.info.level_count  # all the geometry, no colour
    assert r.node_at(coords[:20], level=2).found.all()
    received = after_levels
    for cut in (after_levels + 40, len(data) - 1):
        r.append(data[received:cut])
        received = cut
        with pytest.raises(svdag.NotAvailableError,
                           match=r"colors_at\(level=2, part=0, stream=0\): the attribute "
                                 r"section \(stream 0\) has not arrived yet"):
            r.colors_at(coords[:8], level=2)
    r.append(data[-1:])
    assert r.complete
    for level in range(0, 8):
        np.testing.assert_array_equal(r.colors_at(coords[:500], level=level),
                                      whole.colors_at(coords[:500], level=level))


def test_colors_of_an_arrived_stream_while_a_later_one_is_on_its_way():
    # Only the stream asked for has to have arrived: a file of two streams
    # (written from the spec by hostile_files) answers stream 0 from a
    # prefix that ends inside stream 1.
    import hostile_files
    data = hostile_files.cube_with_streams(4, 2)  # a solid 16^3 cube, streams of zeros
    whole = svdag.open(data)
    second = [s for s in whole.sections if s.type_name.startswith("attr")][1]
    r = svdag.open_prefix()
    r.append(data[:second.offset + second.stored_length - 1])
    assert not r.complete
    points = np.array([[0, 0, 0], [15, 15, 15], [3, 9, 12]], dtype=np.uint32)
    colors, found = r.colors_at(points, level=2, return_found=True)
    assert found.all() and colors.shape == (3, 1) and (colors == 0).all()
    np.testing.assert_array_equal(r.colors_at(points), whole.colors_at(points))
    with pytest.raises(svdag.NotAvailableError,
                       match=r"stream=1\): the attribute section \(stream 1\) has not arrived"):
        r.colors_at(points, stream=1)
    r.append(data[-1:])
    assert r.complete
    np.testing.assert_array_equal(r.colors_at(points, stream=1), whole.colors_at(points, stream=1))
