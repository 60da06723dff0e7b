"""Building from numpy, reading back, queries and enumeration."""

from __future__ import annotations

import gc

import numpy as np
import pytest

import svdag
from conftest import morton, unique_last


def test_build_and_query_back_exactly(colored_file, colored):
    coords, colors = colored
    ucoords, ucolors = unique_last(coords, colors)
    with svdag.open(colored_file) as r:
        assert r.depth == 6
        assert r.voxel_count == len(ucoords)
        assert r.contains(coords).all()
        # Colours at the voxel level are exact, and duplicates kept the last one.
        np.testing.assert_array_equal(r.colors_at(ucoords), ucolors)
        # The attribute index of a leaf file is the Morton rank.
        np.testing.assert_array_equal(r.attribute_index(ucoords), np.arange(len(ucoords)))


def test_empty_and_outside_points(colored_file, colored):
    coords, _ = colored
    taken = set(map(tuple, coords.tolist()))
    empty = [p for p in ((x, y, z) for x in range(64) for y in range(3) for z in range(3))
             if p not in taken][:50]
    with svdag.open(colored_file) as r:
        assert not r.contains(np.array(empty)).any()
        assert (r.attribute_index(np.array(empty)) == svdag.NO_INDEX).all()
        colors, found = r.colors_at(np.array(empty), return_found=True)
        assert not found.any() and not colors.any()
        # Outside the grid, negative, or beyond uint32: empty, not wrapped.
        outside = np.array([[64, 0, 0], [-1, 0, 0], [2**32 + int(coords[0, 0]), *coords[0, 1:]]])
        assert not r.contains(outside).any()


def test_single_point_queries(colored_file, colored):
    coords, colors = colored
    ucoords, ucolors = unique_last(coords, colors)
    with svdag.open(colored_file) as r:
        p = tuple(int(v) for v in ucoords[7])
        assert r.contains(p) is True
        assert r.attribute_index(p) == 7
        np.testing.assert_array_equal(r.colors_at(p), ucolors[7])


def test_enumerate_voxels_in_morton_order(colored_file, colored):
    coords, colors = colored
    ucoords, ucolors = unique_last(coords, colors)
    with svdag.open(colored_file) as r:
        v = r.voxels()
        assert v.dtype == np.uint32 and v.shape == ucoords.shape
        np.testing.assert_array_equal(v, ucoords)
        assert (np.diff(morton(v).astype(np.int64)) > 0).all()
        v2, index = r.voxels_with_index()
        np.testing.assert_array_equal(v2, v)
        np.testing.assert_array_equal(index, np.arange(len(v)))
        np.testing.assert_array_equal(r.voxel_attributes(), ucolors)


def test_zero_copy_attributes_and_their_lifetime(tmp_path, colored):
    coords, colors = colored
    path = tmp_path / "raw.svdag"
    svdag.build(coords, colors).save(path)  # uncompressed: the stream is in the mapping
    r = svdag.open(path)
    assert r.attribute_streams[0]["zero_copy"]
    a = r.attributes()
    b = r.attributes()
    assert np.shares_memory(a, b)  # both views of the one mapping
    assert not a.flags.writeable
    with pytest.raises(ValueError):
        a[0, 0] = 1
    per_voxel = r.voxel_attributes()
    assert np.shares_memory(per_voxel, a)
    expected = unique_last(coords, colors)[1]
    r.close()
    del r
    gc.collect()
    # The views keep the mapping alive after close() and after the reader is gone.
    np.testing.assert_array_equal(a, expected)
    np.testing.assert_array_equal(per_voxel, expected)


def test_compressed_sections_decode_to_the_same(tmp_path, colored):
    coords, colors = colored
    raw, packed = tmp_path / "raw.svdag", tmp_path / "zstd.svdag"
    built = svdag.build(coords, colors)
    built.save(raw)
    built.save(packed, codec="zstd", zstd_level=3)
    with svdag.open(raw) as a, svdag.open(packed) as b:
        assert b.info["file_size"] < a.info["file_size"]
        np.testing.assert_array_equal(a.voxels(), b.voxels())
        np.testing.assert_array_equal(a.attributes(), b.attributes())


def test_open_from_bytes_references_them_and_copies_writable_buffers(colored):
    coords, colors = colored
    data = svdag.build(coords, colors).to_bytes()
    r = svdag.open(data)
    view = r.attributes()
    # bytes are immutable: the view is of the caller's bytes object itself.
    assert np.shares_memory(view, np.frombuffer(data, dtype=np.uint8))
    r.close()
    np.testing.assert_array_equal(view, unique_last(coords, colors)[1])
    # A writable buffer is copied: changing it afterwards changes nothing.
    mutable = bytearray(data)
    r = svdag.open(mutable)
    view = r.attributes()
    assert not np.shares_memory(view, np.frombuffer(mutable, dtype=np.uint8))
    mutable[:] = bytes(len(mutable))
    mutable.extend(b"x")
    np.testing.assert_array_equal(view, unique_last(coords, colors)[1])
    assert r.contains(coords).all()


def test_info_validate_metadata_and_transform(tmp_path, rng):
    coords = rng.integers(0, 1000, size=(2000, 3))  # int64 input is converted
    matrix = np.diag([0.5, 0.5, 0.5, 1.0])
    matrix[3, :3] = [10.0, -2.0, 0.25]
    path = tmp_path / "meta.svdag"
    svdag.build(coords, origin=(-500, 0, 3), transform=matrix,
                metadata={"source": "pytest"}).save(path)
    svdag.validate(path)
    d = svdag.info(path)
    assert d["depth"] == 10  # the smallest grid holding 0..999
    assert d["origin"] == (-500, 0, 3)
    assert d["attribute_streams"] == []  # indices exist (counters), no stream
    assert d["metadata"]["source"] == "pytest"
    assert d["metadata"]["svdag.voxel_size"] == "0.5 0.5 0.5"
    with svdag.open(path, mmap=False) as r:
        np.testing.assert_array_equal(r.transform, matrix)
        world = r.index_to_world([[500, 0, 0]])  # grid 500 is index 0
        np.testing.assert_allclose(world, [[10.0, -2.0, 0.25 + 1.5]])
        with pytest.raises(svdag.NoAttributesError):
            r.colors_at([[0, 0, 0]])
        assert "depth=10" in repr(r)
    assert "closed" in repr(r)


def test_float_colors_scalars_and_generic_attributes(rng):
    coords = rng.integers(0, 16, size=(300, 3), dtype=np.uint32)
    ucoords = unique_last(coords, np.arange(len(coords)))[0]
    n = len(ucoords)
    floats = rng.random((n, 3), dtype=np.float32)
    with svdag.build(ucoords, floats).open() as r:
        s = r.attribute_streams[0]
        assert (s["dtype"], s["semantic"], s["channel_count"]) == ("float32", "color_linear", 3)
        np.testing.assert_array_equal(r.colors_at(ucoords), floats)
    density = rng.random(n).astype(np.float64)
    with svdag.build(ucoords, scalars=density).open() as r:
        assert r.attribute_streams[0]["semantic"] == "scalar"
        np.testing.assert_array_equal(r.colors_at(ucoords)[:, 0], density.astype(np.float32))
    ids = rng.integers(0, 60000, size=(n, 2))
    with svdag.build(ucoords, attributes=ids, semantic="generic").open() as r:
        assert r.attribute_streams[0]["dtype"] == "uint16"
        np.testing.assert_array_equal(r.colors_at(ucoords), ids)


def test_incremental_builder_with_parts(rng):
    b = svdag.Builder(5, channels=3)
    big = b.add_part(5)
    small = b.add_part(3)
    c_big = rng.integers(0, 32, size=(100, 3))
    c_small = rng.integers(0, 8, size=(20, 3))
    b.add_voxels(c_big, np.full((100, 3), 200, np.uint8), part=big)
    b.add_voxels(c_small, np.full((20, 3), 7, np.uint8), part=small)
    with b.open(codec="zstd") as r:
        assert r.part_count == 2
        assert r.parts[small]["depth"] == 3
        assert r.contains(c_small, part=small).all()
        assert (r.colors_at(c_small, part=small) == 7).all()
        assert (r.colors_at(c_big, part=big) == 200).all()
        assert len(r.voxels(part=small)) == len(np.unique(c_small, axis=0))
    assert b.stats["voxel_count"] == len(np.unique(c_big, axis=0)) + len(np.unique(c_small, axis=0))


def test_bad_arguments_raise_invalid_argument():
    with pytest.raises(svdag.InvalidArgumentError):
        svdag.build([[1, 2]])  # not N x 3
    with pytest.raises(svdag.InvalidArgumentError):
        svdag.build([[-1, 0, 0]])
    with pytest.raises(svdag.InvalidArgumentError):
        svdag.build([[0, 0, 0]], colors=[[1, 2, 3]], scalars=[1.0])
    with pytest.raises(svdag.InvalidArgumentError):
        svdag.build([[0, 0, 0]], [[1, 2, 3], [4, 5, 6]])
    with pytest.raises(svdag.InvalidArgumentError):  # libsvdag: outside the grid
        svdag.build([[16, 0, 0]], depth=4)
    with pytest.raises(ValueError):  # InvalidArgumentError is a ValueError
        svdag.Builder(4, counters="sometimes")


def test_transport_form_reads_back_the_same(tmp_path, colored):
    """The transport form (spec 7.5): smaller than the DAG form, the same
    voxels, indices and colours once open."""
    coords, colors = colored
    builder = svdag.build(coords, colors, depth=6)
    dag = builder.to_bytes()
    coded = builder.to_bytes(transport=True)
    assert len(coded) < len(dag)
    path = tmp_path / "coded.svdag"
    builder.save(path, transport=True)
    assert path.read_bytes() == coded
    with svdag.open(dag) as a, svdag.open(path) as b:
        assert b.voxel_count == a.voxel_count
        va, ia = a.voxels_with_index()
        vb, ib = b.voxels_with_index()
        np.testing.assert_array_equal(va, vb)
        np.testing.assert_array_equal(ia, ib)
        np.testing.assert_array_equal(b.colors_at(vb), a.colors_at(va))
