"""pyopenvdb grids to and from svdag, through numpy (no converter library)."""

from __future__ import annotations

import numpy as np
import pytest

import svdag
from conftest import unique_last

pyopenvdb = pytest.importorskip(
    "pyopenvdb", reason="pyopenvdb comes with Debian's python3-openvdb (Debian's python3, numpy < 2)")


def sorted_rows(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=np.int64)
    return a[np.lexsort(a.T[::-1])]


def grid_voxels(grid) -> np.ndarray:
    from svdag._openvdb import _active_voxels
    return sorted_rows(_active_voxels(grid, None)[0])


def test_svdag_to_pyopenvdb_and_back(rng):
    coords = rng.integers(0, 40, size=(3000, 3))
    colors = rng.integers(0, 256, size=(3000, 3), dtype=np.uint8)
    coords, colors = unique_last(coords, colors)
    matrix = np.diag([0.1, 0.1, 0.1, 1.0])
    matrix[3, :3] = [5.0, 0.0, -1.0]
    reader = svdag.build(coords, colors, origin=(-20, 3, 0), transform=matrix,
                         metadata={"svdag.grid_name": "shape"}).open()
    topology, cd = svdag.to_pyopenvdb(reader)
    assert isinstance(topology, pyopenvdb.BoolGrid) and isinstance(cd, pyopenvdb.Vec3SGrid)
    assert topology.name == "shape" and cd.name == "Cd"
    index = coords.astype(np.int64) + (-20, 3, 0)
    assert topology.activeVoxelCount() == len(coords)
    np.testing.assert_array_equal(grid_voxels(topology), sorted_rows(index))
    world = topology.transform.indexToWorld((1, 2, 3))
    np.testing.assert_allclose(world, np.array([1, 2, 3]) @ matrix[:3, :3] + matrix[3, :3])

    back = svdag.from_pyopenvdb(topology, cd).open()
    assert back.origin == tuple(int(v) for v in index.min(axis=0))
    assert back.metadata["svdag.grid_name"] == "shape"
    np.testing.assert_allclose(back.transform, matrix)
    got = back.voxels().astype(np.int64) + back.origin
    order = np.lexsort(got.T[::-1])
    want_order = np.lexsort(index.T[::-1])
    np.testing.assert_array_equal(got[order], index[want_order])
    # sRGB8 -> linear float32 in the Vec3SGrid -> sRGB8: exact.
    np.testing.assert_array_equal(back.voxel_attributes()[order], colors[want_order])


def test_level_set_from_pyopenvdb_with_tiles_and_threshold():
    sphere = pyopenvdb.createLevelSetSphere(radius=12.0, center=(1.0, 2.0, 3.0), voxelSize=0.5)
    b = svdag.from_pyopenvdb(sphere, voxels="active")
    with b.open() as r:
        assert r.voxel_count == sphere.activeVoxelCount()
        np.testing.assert_array_equal(sorted_rows(r.voxels().astype(np.int64) + r.origin),
                                      grid_voxels(sphere))
        assert r.metadata["svdag.voxel_size"] == "0.5 0.5 0.5"
    inside = svdag.from_pyopenvdb(sphere, voxels="threshold", threshold=0.0, scalar=True).open()
    assert 0 < inside.voxel_count < sphere.activeVoxelCount()
    assert (inside.attributes()[:, 0] > 0).all()
    # An active tile counts as all of its voxels.
    fog = pyopenvdb.FloatGrid()
    fog.fill((0, 0, 0), (15, 15, 15), 1.0, True)
    fog.getAccessor().setValueOn((40, 0, 0), 0.5)
    with svdag.from_pyopenvdb(fog, scalar=True).open() as r:
        assert r.voxel_count == 16 ** 3 + 1 == fog.activeVoxelCount()
        assert r.colors_at([40, 0, 0])[0] == 0.5


def test_pyopenvdb_bad_inputs():
    with pytest.raises(svdag.InvalidArgumentError):
        svdag.from_pyopenvdb(pyopenvdb.BoolGrid())  # no voxels
    grid = pyopenvdb.BoolGrid()
    grid.getAccessor().setValueOn((1, 1, 1), True)
    with pytest.raises(svdag.InvalidArgumentError):  # a float grid cannot give colours
        svdag.from_pyopenvdb(grid, pyopenvdb.FloatGrid())
    grid.transform = pyopenvdb.createFrustumTransform((0, 0, 0), (10, 10, 10), 0.5, 10.0)
    with pytest.raises(svdag.UnsupportedFeatureError, match="not linear"):
        svdag.from_pyopenvdb(grid)


def test_surface_agrees_with_the_file_converter(tmp_path):
    if not svdag.openvdb_available():
        pytest.skip("built without the OpenVDB converter")
    sphere = pyopenvdb.createLevelSetSphere(radius=9.0, center=(0.5, -3.0, 2.0), voxelSize=0.25)
    sphere.name = "ball"
    vdb = tmp_path / "ball.vdb"
    pyopenvdb.write(str(vdb), grids=[sphere])
    svdag.from_openvdb(vdb, tmp_path / "ball.svdag", voxels="surface")
    with svdag.open(tmp_path / "ball.svdag") as by_file, \
            svdag.from_pyopenvdb(sphere).open() as by_grid:  # auto: a level set's surface
        assert 0 < by_grid.voxel_count < sphere.activeVoxelCount()
        # Index space: the converter's origin is the band's corner, ours the shell's.
        np.testing.assert_array_equal(sorted_rows(by_file.voxels().astype(np.int64) + by_file.origin),
                                      sorted_rows(by_grid.voxels().astype(np.int64) + by_grid.origin))
        np.testing.assert_allclose(by_file.transform, by_grid.transform)


@pytest.mark.parametrize("kind", ["srgb", "scalar", "none"])
def test_bulk_to_pyopenvdb_equals_the_per_voxel_loop(rng, monkeypatch, kind):
    # With the converter built, to_pyopenvdb writes the grids in C++ and
    # pyopenvdb reads them back; the grids must be those of the Python loop.
    if not svdag.openvdb_available():
        pytest.skip("the package was built without the OpenVDB converter")
    from svdag import _openvdb
    coords = rng.integers(0, 300, size=(20000, 3))
    values = {"srgb": rng.integers(0, 256, size=(20000, 3), dtype=np.uint8),
              "scalar": rng.random(20000).astype(np.float32), "none": None}[kind]
    if values is None:
        reader = svdag.build(np.unique(coords, axis=0), origin=(-7, 0, 5)).open()
    else:
        coords, values = unique_last(coords, values)
        kw = {"colors": values} if kind == "srgb" else {"scalars": values}
        reader = svdag.build(coords, origin=(-7, 0, 5), **kw).open()
    assert _openvdb._converter_writes_the_same(reader, True, 0)
    bulk = svdag.to_pyopenvdb(reader)
    monkeypatch.setattr(_openvdb, "_converter_writes_the_same", lambda *a: False)
    loop = svdag.to_pyopenvdb(reader)
    assert [type(g) for g in bulk] == [type(g) for g in loop]
    assert [g.name for g in bulk] == [g.name for g in loop]
    for b, lp in zip(bulk, loop):
        assert b.activeVoxelCount() == lp.activeVoxelCount()
        vb, vl = _active_voxels_sorted(b), _active_voxels_sorted(lp)
        np.testing.assert_array_equal(vb[0], vl[0])
        np.testing.assert_allclose(vb[1], vl[1], rtol=0, atol=1e-6)
        assert b.transform.indexToWorld((1, 2, 3)) == pytest.approx(
            lp.transform.indexToWorld((1, 2, 3)))


def _active_voxels_sorted(grid):
    from svdag._openvdb import _active_voxels
    c, v = _active_voxels(grid, None)
    order = np.lexsort(c.T[::-1])
    return c[order], np.asarray(v, dtype=np.float64)[order]


# ---- from_pyopenvdb in bulk (through the converter) against the loop ----

def _shell_grids(rng):
    coords = rng.integers(0, 60, size=(6000, 3))
    colors = rng.integers(0, 256, size=(6000, 3), dtype=np.uint8)
    coords, colors = unique_last(coords, colors)
    matrix = np.diag([0.25, 0.25, 0.25, 1.0])
    matrix[3, :3] = [1.0, -2.0, 0.5]
    reader = svdag.build(coords, colors, origin=(-30, 4, 0), transform=matrix,
                         metadata={"svdag.grid_name": "shell"}).open()
    return svdag.to_pyopenvdb(reader)  # with the converter: svdag_* metadata on the grids


def _cases(rng):
    topology, cd = _shell_grids(rng)
    sphere = pyopenvdb.createLevelSetSphere(radius=10.0, center=(0.5, -3.0, 2.0),
                                            voxelSize=0.25)
    sphere.name = "ball"
    fog = pyopenvdb.FloatGrid()
    fog.fill((0, 0, 0), (15, 15, 15), 1.0, True)  # an active tile of 16^3 voxels
    values = fog.getAccessor()
    for k in range(200):
        values.setValueOn((20 + k % 13, -(k % 7), k // 13), float(k) / 100.0)
    fog.gridClass = pyopenvdb.GridClass.FOG_VOLUME
    half = sphere.deepCopy()
    half.saveFloatAsHalf = True  # the temporary file must keep full floats
    moved = cd.deepCopy()
    moved.transform = pyopenvdb.createLinearTransform(0.5)  # read at index coordinates
    return {
        "colors_srgb8": (topology, cd, {}),
        "colors_linear": (topology, cd, {"color_format": "linear", "lod": True}),
        "colors_other_transform": (topology, moved, {}),
        "surface": (sphere, None, {}),
        "surface_scalar": (sphere, None, {"scalar": True, "threads": 2}),
        "threshold_scalar_with_tile": (fog, None, {"threshold": 0.5, "scalar": True}),
        "active_with_tile": (fog, None, {"voxels": "active", "depth": 6}),
        "half_floats": (half, None, {"voxels": "threshold", "threshold": -0.1,
                                     "scalar": True}),
    }


@pytest.mark.parametrize("case", ["colors_srgb8", "colors_linear", "colors_other_transform",
                                  "surface", "surface_scalar", "threshold_scalar_with_tile",
                                  "active_with_tile", "half_floats"])
def test_bulk_from_pyopenvdb_equals_the_per_voxel_loop(rng, monkeypatch, case):
    if not svdag.openvdb_available():
        pytest.skip("the package was built without the OpenVDB converter")
    from svdag import _openvdb
    grid, color_grid, options = _cases(rng)[case]
    with monkeypatch.context() as m:  # the bulk path must not fall back to the loop
        m.setattr(_openvdb, "_grid_voxels_one_by_one",
                  lambda *a: pytest.fail("the loop ran instead of the converter"))
        bulk = svdag.from_pyopenvdb(grid, color_grid, **options)
    monkeypatch.setattr(_openvdb, "_bulk_read_possible", lambda *a: False)
    loop = svdag.from_pyopenvdb(grid, color_grid, **options)
    assert bulk.stats.voxel_count == loop.stats.voxel_count > 0
    # The same file, byte for byte: voxels, origin, depth, attributes, metadata.
    assert bulk.to_bytes() == loop.to_bytes()


def test_bulk_from_pyopenvdb_leaves_no_temporary_files(tmp_path, monkeypatch):
    if not svdag.openvdb_available():
        pytest.skip("the package was built without the OpenVDB converter")
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    sphere = pyopenvdb.createLevelSetSphere(radius=6.0)
    assert svdag.from_pyopenvdb(sphere).stats.voxel_count > 0
    with pytest.raises(svdag.InvalidArgumentError, match="no voxels"):  # nothing above it
        svdag.from_pyopenvdb(sphere, voxels="threshold", threshold=100.0)
    huge = pyopenvdb.BoolGrid()
    huge.fill((0, 0, 0), (2 ** 14 - 1,) * 3, True, True)  # 2^42 voxels in 64 tiles
    with pytest.raises(svdag.LimitExceededError):  # refused before any voxel is made
        svdag.from_pyopenvdb(huge)
    assert list(tmp_path.iterdir()) == []
