"""The package as users meet it: where it is installed from, help(svdag),
typed records, argument type errors and error messages with context."""

from __future__ import annotations

import json
import os
import pathlib
import pydoc

import numpy as np
import pytest

import svdag
from svdag import records
from conftest import unique_last


def test_runs_against_the_installed_wheel():
    # scripts/check_python_package.sh installs the wheel into a fresh venv
    # and names it here: the tests must not pick up bindings/python/svdag.
    venv = os.environ.get("SVDAG_TEST_INSTALLED")
    if not venv:
        pytest.skip("not run by scripts/check_python_package.sh")
    where = pathlib.Path(svdag.__file__).resolve()
    assert pathlib.Path(venv).resolve() in where.parents, where
    assert (where.parent / "_svdag.pyi").exists()  # the stubs are in the wheel


def test_help_is_an_overview_not_the_exception_classes():
    text = pydoc.render_doc(svdag, renderer=pydoc.plaintext)
    lines = text.splitlines()
    # The classes and functions of __all__ with their docs; no copies of
    # BaseException's methods for each of the ~35 exception classes.
    assert len(lines) < 800, len(lines)  # 692 today, 4,668 before
    assert text.count("Methods inherited from BaseException") <= 2
    assert "svdag.records" in text and "svdag.errors" in text
    # Every exception class is still reachable from the package.
    for cls in svdag.errors.ERROR_CLASSES.values():
        assert getattr(svdag, cls.__name__) is cls
        assert cls.__doc__ and len(cls.__doc__.splitlines()) == 1


def test_records_are_typed_and_read_as_mappings(colored_file):
    with svdag.open(colored_file) as r:
        info = r.info
        assert isinstance(info, records.FileInfo)
        assert info.depth == info["depth"] == 6 and r.depth == 6
        assert dict(info)["voxel_count"] == info.voxel_count
        assert "origin" in info and "nope" not in info and info.get("nope") is None
        with pytest.raises(KeyError):
            info["nope"]
        with pytest.raises(AttributeError):  # frozen
            info.depth = 3  # type: ignore[misc]
        stream = r.attribute_streams[0]
        assert isinstance(stream, records.AttributeStream) and stream.channel_count == 3
        assert isinstance(r.parts[0], records.Part) and r.parts[0].depth == 6
        assert isinstance(r.sections[0], records.Section)
        assert [lv.node_count for lv in r.levels] == [lv["node_count"] for lv in r.levels]
        node = r.node_at([[0, 0, 0], [63, 63, 63]], level=0)
        assert isinstance(node, records.NodeQuery) and node.found.all()
    summary = svdag.info(colored_file)
    assert isinstance(summary, records.FileSummary) and summary.depth == 6
    assert isinstance(summary.parts[0], records.Part)
    # A plain, JSON-ready dict on request.
    plain = json.loads(json.dumps(summary.to_dict()))
    assert plain["attribute_streams"][0]["dtype"] == "uint8"


def test_build_stats_record(colored):
    coords, colors = colored
    stats = svdag.build(coords, colors, depth=6).stats
    assert isinstance(stats, records.BuildStats)
    assert stats.voxel_count == stats["voxel_count"] == len(np.unique(coords, axis=0))
    assert len(stats.nodes_per_level) == stats.level_count


def test_wrong_argument_types_raise_type_error(colored_file):
    with svdag.open(colored_file) as r:
        with pytest.raises(TypeError, match="level must be an int, not str"):
            r.colors_at([[0, 0, 0]], level="2")
        with pytest.raises(TypeError, match="part must be an int, not float"):
            r.contains([[0, 0, 0]], part=0.5)
        with pytest.raises(TypeError, match="points must be integers"):
            r.contains("0 0 0")
        with pytest.raises(TypeError, match="must be a path .* or an svdag.Reader"):
            svdag.to_openvdb(42, "x.vdb")
        with pytest.raises(TypeError, match="reader must be an svdag.Reader, not str"):
            svdag.to_pyopenvdb("x.svdag")
    b = svdag.Builder(4)
    with pytest.raises(TypeError, match="key must be a str, not int"):
        b.set_metadata(1, "x")
    with pytest.raises(TypeError, match="depth must be an int"):
        svdag.Builder("4")
    # Still an svdag.InvalidArgumentError, as before.
    with pytest.raises(svdag.InvalidArgumentError):
        b.add_voxels(np.zeros((2, 3), dtype=np.float32))


def test_from_pyopenvdb_names_the_type_it_wants():
    pytest.importorskip("pyopenvdb")
    with pytest.raises(TypeError, match="grid must be a pyopenvdb grid .*, not str"):
        svdag.from_pyopenvdb("notagrid")


def test_prefix_errors_say_what_has_not_arrived(rng):
    coords = rng.integers(0, 64, size=(4000, 3), dtype=np.uint32)
    colors = rng.integers(0, 256, size=(4000, 3), dtype=np.uint8)
    coords, colors = unique_last(coords, colors)
    data = svdag.build(coords, colors, depth=6).to_bytes()
    r = svdag.open_prefix()
    with pytest.raises(svdag.NotAvailableError, match="header and geometry info"):
        r.colors_at(coords[:4], level=2)
    # All the geometry, none of the attribute section.
    whole = svdag.open(data)
    attr = next(s for s in whole.sections if s.type_name.startswith("attr"))
    r.append(data[:attr.offset])
    assert r.available_levels == whole.info.level_count
    with pytest.raises(svdag.NotAvailableError) as e:
        r.colors_at(coords[:4], level=2)
    assert "colors_at(level=2, part=0, stream=0)" in str(e.value)
    assert "attribute section (stream 0) has not arrived" in str(e.value)
    r.append(data[attr.offset:])
    r.finish()
    np.testing.assert_array_equal(r.colors_at(coords[:4], level=2),
                                  whole.colors_at(coords[:4], level=2))


def test_query_errors_name_the_call_the_point_and_the_bound(rng):
    coords = rng.integers(0, 64, size=(3000, 3), dtype=np.uint32)
    colors = rng.integers(0, 256, size=(3000, 3), dtype=np.uint8)
    coords, colors = unique_last(coords, colors)
    data = svdag.build(coords, colors, depth=6).to_bytes()
    r = svdag.open(data)
    with pytest.raises(svdag.NotFoundError) as e:
        r.contains((1, 2, 3), part=3)
    assert str(e.value).startswith("contains(part=3) for point (1, 2, 3): ")
    assert "it has parts 0..0" in str(e.value)
    assert e.value.call == "contains(part=3)" and e.value.point == (1, 2, 3)
    with pytest.raises(svdag.InvalidArgumentError) as e:
        r.node_at(coords[:5], level=9)
    assert "node_at(level=9, part=0)" in str(e.value)
    assert "part 0 has depth 6: levels 0 (its root) to 6 (the voxels)" in str(e.value)
    assert e.value.point is None and e.value.row is None  # a batch, no one row to blame
    with pytest.raises(svdag.InvalidArgumentError, match=r"colors_at\(level=7.* depth 6"):
        r.colors_at((0, 0, 0), level=7)
    with pytest.raises(svdag.NotFoundError, match=r"voxels\(part=2\): the file has no part 2"):
        r.voxels(part=2)
    with pytest.raises(svdag.NotFoundError, match=r"colors_at.*no part 1 \(it has parts 0..0"):
        r.colors_at(coords[:2], part=1)
    geometry_only = svdag.build(coords, counters="none").open()
    with pytest.raises(svdag.NoAttributesError, match="counters='none'"):
        geometry_only.attribute_index(coords[0])
    # A prefix: what is missing, and how much has arrived.
    prefix = svdag.open_prefix()
    level_sections = [s for s in r.sections if s.type_name == "geometry-level"]
    prefix.append(data[:level_sections[2].offset])  # levels 0 and 1
    assert prefix.available_levels == 2
    with pytest.raises(svdag.NotAvailableError) as e:
        prefix.contains(coords[:3])
    assert "voxel queries need all 5 geometry levels; 2 have arrived so far" in str(e.value)
    with pytest.raises(svdag.NotAvailableError,
                       match=r"for point .*level 3 of part 0 lies in geometry level 3; 2 of 5"):
        prefix.node_at(tuple(int(v) for v in coords[0]), level=3)


def test_builder_errors_name_the_row_the_axis_and_the_bound():
    with pytest.raises(svdag.InvalidArgumentError,
                       match=r"row 1 \(2, -4, 0\): y = -4 is below 0 \(set an origin"):
        svdag.build([[0, 0, 0], [2, -4, 0]])
    b = svdag.Builder(4)
    with pytest.raises(svdag.InvalidArgumentError) as e:
        b.add_voxels(np.array([[1, 1, 1], [3, 2, 1], [3, 16, 2]], dtype=np.uint32))
    assert ("add_voxels(part=0): row 2 (3, 16, 2): y = 16 is above 15: outside the part's "
            "grid of 2**4 = 16 voxels per axis") in str(e.value)
    assert e.value.row == 2 and e.value.call == "add_voxels(part=0)"
    small = b.add_part(2)  # a part of 4^3 voxels beside the implicit part 0
    with pytest.raises(svdag.InvalidArgumentError, match=r"row 0 \(4, 0, 0\): x = 4 is above 3"):
        b.add_voxels([[4, 0, 0]], part=small)
