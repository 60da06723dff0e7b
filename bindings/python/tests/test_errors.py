"""C result codes map one to one onto exception classes; malformed files raise
the specific class with the spec rule and byte offset."""

from __future__ import annotations

import struct

import numpy as np
import pytest

import svdag
from svdag import _svdag
from svdag.errors import ERROR_CLASSES, Result


def test_every_result_code_has_its_own_class():
    codes = range(1, _svdag.result_count())
    # The Python enum names every code libsvdag has (a new code needs a class).
    assert [int(r) for r in Result][1:] == list(codes)
    classes = [ERROR_CLASSES[Result(c)] for c in codes]
    assert len(set(classes)) == len(classes)
    for code, cls in zip(codes, classes):
        assert issubclass(cls, svdag.Error)
        assert getattr(svdag, cls.__name__) is cls
        with pytest.raises(cls) as info:
            _svdag.raise_result(code, f"code {code}")
        assert type(info.value) is cls
        assert info.value.result == code
        assert info.value.message == f"code {code}"
        assert info.value.rule == "" and info.value.offset is None


def test_builtin_bases_for_generic_handlers():
    assert issubclass(svdag.InvalidArgumentError, ValueError)
    assert issubclass(svdag.OutOfMemoryError, MemoryError)
    assert issubclass(svdag.InputOutputError, OSError)
    assert issubclass(svdag.NotFoundError, LookupError)


@pytest.fixture
def good_bytes():
    coords = np.array([[1, 2, 3], [15, 15, 15], [4, 4, 4]], dtype=np.uint32)
    colors = np.array([[255, 0, 0], [0, 0, 255], [9, 9, 9]], dtype=np.uint8)
    return svdag.build(coords, colors, depth=4).to_bytes()


def test_not_an_svdag_file():
    with pytest.raises(svdag.NotSvdagError) as info:
        svdag.open(b"PK\x03\x04" + bytes(200))
    assert info.value.rule == "CONT-010"
    assert info.value.offset == 0


def test_text_mode_transfer_damage(good_bytes):
    damaged = good_bytes[:1] + good_bytes[1:].replace(b"\r\n", b"\n", 1)
    with pytest.raises(svdag.TransferDamageError) as info:
        svdag.open(damaged)
    assert info.value.rule == "CONT-014"


def test_header_checksum(good_bytes):
    data = bytearray(good_bytes)
    data[16] ^= 0x01  # inside the declared file size, covered by the header checksum
    with pytest.raises(svdag.ChecksumError) as info:
        svdag.open(bytes(data))
    assert info.value.rule == "CONT-011"
    assert info.value.offset == 56  # the header checksum field
    assert "CONT-011" in str(info.value)


def test_section_checksum_found_by_validate(tmp_path, good_bytes):
    first_section = struct.unpack_from("<Q", good_bytes, 64 + 8)[0]  # directory entry 0 offset
    data = bytearray(good_bytes)
    data[first_section] ^= 0x40
    path = tmp_path / "damaged.svdag"
    path.write_bytes(bytes(data))
    with pytest.raises(svdag.ChecksumError) as info:
        svdag.validate(path)
    assert info.value.rule == "DIR-005"
    assert info.value.offset == first_section
    # Opened without section checksums the damage may go unnoticed at open
    # (or be caught by the structure checks); validate() always finds it.
    try:
        r = svdag.open(path, skip_checksums=True)
    except svdag.Error:
        return
    with pytest.raises(svdag.ChecksumError):
        r.validate()


def test_truncated_file(tmp_path, good_bytes):
    path = tmp_path / "short.svdag"
    path.write_bytes(good_bytes[: len(good_bytes) - 10])
    with pytest.raises(svdag.TruncatedError) as info:
        svdag.open(path)
    assert info.value.rule  # names the rule
    with pytest.raises(svdag.TruncatedError):
        svdag.open(good_bytes[:5])


def test_missing_file_is_an_io_error(tmp_path):
    with pytest.raises(svdag.InputOutputError) as info:
        svdag.open(tmp_path / "absent.svdag")
    assert isinstance(info.value, OSError)


def test_limits_bound_hostile_files(good_bytes):
    with pytest.raises(svdag.LimitExceededError) as info:
        svdag.open(good_bytes, max_file_size=100)
    assert info.value.rule == "LIM-001"


def test_query_errors(good_bytes):
    with svdag.open(good_bytes) as r:
        with pytest.raises(svdag.NotFoundError):
            r.contains([[0, 0, 0]], part=3)
        with pytest.raises(svdag.InvalidArgumentError):
            r.colors_at([[1, 2, 3]], level=5)  # below the voxels of a depth-4 grid
    with pytest.raises(svdag.InvalidArgumentError):
        r.contains([[0, 0, 0]])  # closed
    geometry_only = svdag.build([[1, 1, 1]], counters="none").open()
    with pytest.raises(svdag.NoAttributesError):
        geometry_only.attribute_index([[1, 1, 1]])
