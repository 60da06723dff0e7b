"""OpenVDB files through the converter: numpy -> svdag -> OpenVDB -> svdag,
the shared sample grids, and the converter's errors."""

from __future__ import annotations

import numpy as np
import pytest

import svdag
from conftest import SHARED_DATA, unique_last

pytestmark = pytest.mark.skipif(
    not svdag.openvdb_available(),
    reason="this svdag package was built without the OpenVDB converter (converters/openvdb)")

try:
    import pyopenvdb
except ImportError:  # only Debian's Python has it
    pyopenvdb = None


def index_voxels(reader: svdag.Reader) -> np.ndarray:
    """The voxels in index space (grid coordinate + origin), sorted."""
    v = np.concatenate([reader.voxels(p).astype(np.int64) for p in range(reader.part_count)])
    v += np.asarray(reader.origin, dtype=np.int64)
    return v[np.lexsort(v.T[::-1])]


def pyopenvdb_active(grid) -> np.ndarray:
    """Active voxels of a pyopenvdb grid (tiles expanded), sorted: OpenVDB's
    own view of a file."""
    from svdag._openvdb import _active_voxels
    v, _ = _active_voxels(grid, None)
    return v[np.lexsort(v.T[::-1])]


def test_numpy_svdag_openvdb_svdag_round_trip(tmp_path, rng):
    coords = rng.integers(0, 100, size=(6000, 3))
    colors = rng.integers(0, 256, size=(6000, 3), dtype=np.uint8)
    coords, colors = unique_last(coords, colors)
    matrix = np.diag([0.25, 0.25, 0.25, 1.0])
    matrix[3, :3] = [1.0, 2.0, -3.5]
    first, vdb, second = tmp_path / "a.svdag", tmp_path / "a.vdb", tmp_path / "b.svdag"
    svdag.build(coords, colors, origin=(-50, -7, 3), transform=matrix).save(first, codec="zstd")

    stats = svdag.convert(first, vdb)
    assert stats["voxel_count"] == len(coords) and stats["grid_count"] == 2
    grids = {g["name"]: g for g in svdag.list_grids(vdb)}
    assert grids["voxels"]["value_type"] == "bool" and grids["Cd"]["can_be_color"]
    np.testing.assert_allclose(np.array(grids["voxels"]["transform"]), matrix)

    stats = svdag.convert(vdb, second, grid="voxels", color_grid="Cd")
    assert stats["attribute"] == "color"
    with svdag.open(first) as a, svdag.open(second) as b:
        np.testing.assert_array_equal(index_voxels(a), index_voxels(b))
        assert a.origin == b.origin == (-50, -7, 3)
        np.testing.assert_allclose(b.transform, matrix)
        # sRGB8 -> linear float (OpenVDB's Cd) -> sRGB8 comes back exactly.
        np.testing.assert_array_equal(a.colors_at(a.voxels()), b.colors_at(b.voxels()))

    if pyopenvdb is not None:  # the file reads in OpenVDB's own Python module
        by_name = {g.name: g for g in pyopenvdb.readAll(str(vdb))[0]}
        np.testing.assert_array_equal(pyopenvdb_active(by_name["voxels"]),
                                      index_voxels(svdag.open(first)))


def test_reader_from_bytes_converts_too(tmp_path, rng):
    coords = rng.integers(0, 16, size=(50, 3), dtype=np.uint32)
    reader = svdag.build(coords, depth=4).open()  # in memory, no path
    stats = svdag.to_openvdb(reader, tmp_path / "m.vdb")
    assert stats["voxel_count"] == reader.voxel_count


def test_lod_levels_become_grids(tmp_path, rng):
    coords = rng.integers(0, 32, size=(500, 3), dtype=np.uint32)
    src, vdb = tmp_path / "l.svdag", tmp_path / "l.vdb"
    svdag.build(coords, depth=5).save(src)
    svdag.to_openvdb(src, vdb, lod_levels=2, grid_name="geo")
    names = {g["name"] for g in svdag.list_grids(vdb)}
    assert {"geo", "geo_lod1", "geo_lod2"} <= names


SAMPLES = ["grids.vdb", "sphere.vdb", "rocks.nvdb", "test_vec_grid.nvdb"]


@pytest.mark.parametrize("name", SAMPLES)
def test_shared_samples_convert_validate_and_come_back(tmp_path, name):
    path = SHARED_DATA / "vdb" / name
    if not path.exists():
        pytest.skip(f"sample data absent: {path}")
    out, back = tmp_path / "s.svdag", tmp_path / "s.vdb"
    stats = svdag.from_openvdb(path, out)
    svdag.validate(out)
    with svdag.open(out) as r:
        assert r.voxel_count == stats["voxel_count"] > 0
        assert r.metadata["svdag.voxel_size"]
        expected = index_voxels(r)
    svdag.to_openvdb(out, back)
    again = tmp_path / "again.svdag"
    svdag.from_openvdb(back, again, grid=svdag.list_grids(back)[-1]["name"], attribute="none")
    with svdag.open(again) as r:
        np.testing.assert_array_equal(index_voxels(r), expected)
    if pyopenvdb is not None and len(expected) < 100_000:
        grid = [g for g in pyopenvdb.readAll(str(back))[0] if g.valueTypeName == "bool"][0]
        np.testing.assert_array_equal(pyopenvdb_active(grid), expected)


def test_level_set_surface_and_active_modes(tmp_path):
    path = SHARED_DATA / "vdb" / "sphere.vdb"
    if not path.exists():
        pytest.skip(f"sample data absent: {path}")
    surface = svdag.from_openvdb(path, tmp_path / "surface.svdag", voxels="surface")
    active = svdag.from_openvdb(path, tmp_path / "active.svdag", voxels="active")
    assert surface["voxel_count"] < active["voxel_count"] == active["active_voxel_count"]


def test_converter_errors(tmp_path):
    not_vdb = tmp_path / "x.vdb"
    not_vdb.write_bytes(b"hello, not a grid" * 10)
    with pytest.raises(svdag.MalformedError):
        svdag.from_openvdb(not_vdb, tmp_path / "x.svdag")
    with pytest.raises(svdag.InputOutputError):
        svdag.from_openvdb(tmp_path / "absent.vdb", tmp_path / "x.svdag")
    sample = SHARED_DATA / "vdb" / "grids.vdb"
    if not sample.exists():
        pytest.skip(f"sample data absent: {sample}")
    truncated = tmp_path / "t.vdb"
    truncated.write_bytes(sample.read_bytes()[:5000])
    with pytest.raises(svdag.Error) as info:
        svdag.from_openvdb(truncated, tmp_path / "t.svdag")
    assert type(info.value) in (svdag.TruncatedError, svdag.MalformedError, svdag.InputOutputError)
    with pytest.raises(svdag.NotFoundError) as info:
        svdag.from_openvdb(sample, tmp_path / "g.svdag", grid="no such grid")
    assert "no such grid" in str(info.value)
    with pytest.raises(svdag.NotFoundError):
        svdag.from_openvdb(sample, tmp_path / "g.svdag", grid="density", grid_index=99)
    with pytest.raises(svdag.InvalidArgumentError):  # a float grid cannot carry colours
        svdag.from_openvdb(sample, tmp_path / "g.svdag", color_grid="density")
    with pytest.raises(svdag.InvalidArgumentError):
        svdag.convert(sample, tmp_path / "wrong.txt")
