"""Input that changes or lies (issue 11 items 2-4): files rewritten while
open, buffers changed after open, and small files that would decode to
gigabytes."""

import os
import resource
import subprocess
import sys
import time

import numpy as np
import pytest

import svdag

sys.path.insert(0, os.path.dirname(__file__))
import hostile_files  # noqa: E402


def colored_scene(rng, n=4000, depth=7):
    coords = np.unique(rng.integers(0, 1 << depth, size=(n, 3), dtype=np.uint32), axis=0)
    colors = rng.integers(0, 256, size=(len(coords), 3), dtype=np.uint8)
    return coords, colors, svdag.build(coords, colors=colors, depth=depth)


def answers(reader, coords):
    return (reader.contains(coords).copy(), reader.colors_at(coords).copy(),
            dict(reader.metadata))


def test_a_file_rewritten_while_open_changes_nothing(tmp_path, rng):
    coords, colors, builder = colored_scene(rng)
    builder.set_metadata("note", "kept")
    path = tmp_path / "scene.svdag"
    builder.save(path, codec="zstd")
    probe = np.concatenate([coords[:500], coords[:500] ^ 1])
    with svdag.open(path) as r:  # read, not mapped: the default
        before = answers(svdag.open(path), probe)
        # Another process truncates the file, then rewrites it in place
        # with garbage of the same size (what crashed a mapped reader).
        size = os.path.getsize(path)
        code = ("import os, sys; p = sys.argv[1]; n = int(sys.argv[2])\n"
                "open(p, 'r+b').truncate(0)\n"
                "with open(p, 'r+b') as f: f.write(os.urandom(n))\n")
        subprocess.run([sys.executable, "-c", code, str(path), str(size)], check=True)
        after = answers(r, probe)
        assert np.array_equal(before[0], after[0])
        assert np.array_equal(before[1], after[1])
        assert before[2] == after[2] == {"note": "kept"}
        assert np.array_equal(r.colors_at(coords), colors)
        r.validate()
    with pytest.raises(svdag.Error):
        svdag.open(path)


def test_a_mapped_reader_survives_a_replacement_by_rename(tmp_path, rng):
    coords, colors, builder = colored_scene(rng)
    path = tmp_path / "scene.svdag"
    builder.save(path)
    with svdag.open(path, mmap=True) as r:
        # The mmap contract: a file replaced by rename leaves the mapping
        # alone (svdag writes files that way).
        _, _, other = colored_scene(np.random.default_rng(99))
        other.save(path)
        assert np.array_equal(r.colors_at(coords), colors)


@pytest.mark.parametrize("kind", ["memoryview.toreadonly", "numpy read-only view",
                                  "bytearray", "numpy array"])
def test_buffers_that_can_change_are_copied(rng, kind):
    coords, colors, builder = colored_scene(rng)
    data = bytearray(builder.to_bytes())
    base = np.frombuffer(data, dtype=np.uint8)
    if kind == "memoryview.toreadonly":
        source = memoryview(data).toreadonly()
    elif kind == "numpy read-only view":
        source = base.view()
        source.flags.writeable = False
    elif kind == "bytearray":
        source = data
    else:
        source = np.array(base)
        base = source
    with svdag.open(source) as r:
        colors_view = r.attributes(0)
        # Change every byte of the buffer behind the reader's back.
        base[:] = 0xA5 if kind != "bytearray" else 0
        if kind == "bytearray":
            data[:] = b"\xa5" * len(data)
        assert r.contains(coords).all()
        assert np.array_equal(r.colors_at(coords), colors)
        assert np.array_equal(np.asarray(colors_view)[r.attribute_index(coords)], colors)
        r.validate()


def test_bytes_are_read_in_place(rng):
    coords, colors, builder = colored_scene(rng)
    data = builder.to_bytes()
    with svdag.open(data) as r:
        assert np.array_equal(r.colors_at(coords), colors)


def peak_rss_growth(fn):
    """What fn adds to the peak resident set of a fresh interpreter."""
    code = ("import resource, sys; sys.path.insert(0, sys.argv[1]); import svdag, hostile_files\n"
            "base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
            + fn + "\nprint(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base)\n")
    out = subprocess.run([sys.executable, "-c", code, os.path.dirname(__file__)],
                         capture_output=True, text=True, check=True)
    return int(out.stdout.split()[-1]) * 1024


def test_four_gib_of_streams_in_133_kb_are_refused_on_first_use():
    data = hostile_files.cube_with_streams(10, 4)
    assert len(data) < 140 * 1024
    with svdag.open(data) as r:
        assert r.info["voxel_count"] == 1 << 30
        start = time.monotonic()
        with pytest.raises(svdag.LimitExceededError) as e:
            r.attribute_streams
        assert e.value.rule == "LIM-001"
        assert "max_expansion" in str(e.value)
        assert time.monotonic() - start < 1.0
    with pytest.raises(svdag.LimitExceededError):
        svdag.open(data, decode_optional_at_open=True)
    # The whole exercise in a fresh process adds a few MB, not gigabytes.
    grown = peak_rss_growth(
        "d = hostile_files.cube_with_streams(10, 4)\n"
        "r = svdag.open(d)\n"
        "try:\n    r.attribute_streams\nexcept svdag.LimitExceededError:\n    pass\n"
        "print(r.info['attribute_stream_count'])")
    assert grown < 64 << 20


def test_a_metadata_bomb_is_refused_without_decoding():
    data = hostile_files.metadata_bomb(4 << 30)
    assert len(data) < 160 * 1024
    start = time.monotonic()
    # The metadata is checked at open: refused there, before decoding.
    with pytest.raises(svdag.LimitExceededError) as e:
        svdag.open(data)
    assert e.value.rule == "LIM-001"
    with pytest.raises(svdag.LimitExceededError):
        svdag.info(data)
    # Trusting it (no ratio bound) still cannot reach 4 GiB under a 1 GiB
    # total: refused before allocating.
    with pytest.raises(svdag.LimitExceededError):
        svdag.open(data, max_expansion=0xFFFFFFFF, max_total_memory=1 << 30)
    assert time.monotonic() - start < 2.0
    grown = peak_rss_growth(
        "d = hostile_files.metadata_bomb(4 << 30)\n"
        "try:\n    svdag.open(d)\nexcept svdag.LimitExceededError:\n    pass")
    assert grown < 64 << 20


def test_the_bound_is_a_keyword_away():
    data = hostile_files.cube_with_streams(9, 1)  # a 128 MiB stream in ~20 KB
    with svdag.open(data) as r:
        with pytest.raises(svdag.LimitExceededError):
            r.attribute_streams
    with svdag.open(data, max_expansion=0xFFFFFFFF, max_total_memory=512 << 20) as r:
        streams = r.attribute_streams
        assert streams[0]["element_count"] == 1 << 27


def test_limit_arguments_are_checked():
    data = hostile_files.cube_with_streams(4, 1)
    with pytest.raises(TypeError, match="max_expansion"):
        svdag.open(data, max_expanson=4)
    with pytest.raises(TypeError):
        svdag.open(data, max_expansion="big")
    with pytest.raises(ValueError):
        svdag.open(data, max_depth=1 << 40)
    with pytest.raises(TypeError, match="path"):
        svdag.open(12345)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.svdag"
    os.mkfifo(fifo)
    start = time.monotonic()
    with pytest.raises(svdag.InputOutputError):
        svdag.open(fifo)
    with pytest.raises(svdag.InputOutputError):
        svdag.open(fifo, mmap=True)
    assert time.monotonic() - start < 5


def test_a_stream_refused_on_first_use_names_the_call_and_carries_libsvdag_detail():
    data = hostile_files.cube_with_streams(10, 1)  # a 1 GiB stream in ~33 KB
    with svdag.open(data) as r:
        stream_offset = [s.offset for s in r.sections if s.type_name.startswith("attr")][0]
        for call, run in (("colors_at(level=3, part=0, stream=0)",
                           lambda: r.colors_at((1, 2, 3), level=3)),
                          ("attributes(stream=0)", lambda: r.attributes(0))):
            with pytest.raises(svdag.LimitExceededError) as e:
                run()
            assert str(e.value).startswith(call) and e.value.call == call
            # svdag_reader_check_stream's detail: the rule and the section.
            assert e.value.rule == "LIM-001" and e.value.offset == stream_offset
