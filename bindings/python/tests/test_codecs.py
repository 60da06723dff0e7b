"""Saving with colour-codec options, decoding, and re-encoding."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import svdag
from conftest import unique_last

CODECS = ["legacy-ib", "fixed-ia", "native"]


def rgb_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The codecs' metric: Euclidean distance of colours normalised to [0, 1]."""
    return np.sqrt((((a.astype(np.float64) - b.astype(np.float64)) / 255.0) ** 2).sum(axis=1))


@pytest.fixture
def smooth_scene(rng):
    """Colours that vary smoothly along the Morton curve, as surfaces do."""
    coords = rng.integers(0, 64, size=(20000, 3), dtype=np.uint32)
    colors = np.clip(coords.astype(np.float64) * 4 + rng.normal(0, 3, (20000, 3)), 0, 255)
    return unique_last(coords, colors.astype(np.uint8))


@pytest.mark.parametrize("codec", CODECS)
def test_codec_stays_within_its_bound(smooth_scene, codec):
    coords, colors = smooth_scene
    raw = svdag.build(coords, colors, depth=6).to_bytes()
    with svdag.build(coords, colors, depth=6, color_codec=codec, max_error=0.05).open() as r:
        s = r.attribute_streams[0]
        assert s["color_codec"] == codec and s["decodable"] and not s["zero_copy"]
        decoded = r.attributes()
        assert decoded.shape == colors.shape and decoded.dtype == np.uint8
        assert rgb_distance(decoded, colors).max() <= 0.05 + 1e-9
        # Point queries decode the same bytes as the whole-stream decode.
        np.testing.assert_array_equal(r.colors_at(coords), decoded)
        np.testing.assert_array_equal(r.voxel_attributes(), decoded)
        if codec != "fixed-ia":  # fixed bits per weight need not beat raw colours
            assert r.info["file_size"] < len(raw)


def test_reencode_keeps_geometry_and_bounds_colors(tmp_path, smooth_scene):
    coords, colors = smooth_scene
    src, dst = tmp_path / "raw.svdag", tmp_path / "native.svdag"
    svdag.build(coords, colors, depth=6).save(src)
    assert svdag.reencode(src, dst, color_codec="native", max_error=0.03) is None
    data = svdag.reencode(src, color_codec="legacy-ib", max_error=0.03, zstd=True)
    assert isinstance(data, bytes)
    with svdag.open(src) as a, svdag.open(dst) as b, svdag.open(data) as c:
        np.testing.assert_array_equal(a.voxels(), b.voxels())
        assert b.attribute_streams[0]["color_codec"] == "native"
        assert c.attribute_streams[0]["color_codec"] == "legacy-ib"
        for r in (b, c):
            assert rgb_distance(r.attributes(), colors).max() <= 0.03 + 1e-9
        back = b.reencode(color_codec="raw")
    with svdag.open(back) as r:
        assert r.attribute_streams[0]["zero_copy"]


def test_lod_with_a_coded_stream(smooth_scene):
    coords, colors = smooth_scene
    with svdag.build(coords, colors, depth=6, lod=True, color_codec="native",
                     max_error=0.02).open() as r, \
            svdag.build(coords, colors, depth=6, lod=True).open() as exact:
        for level in (0, 3, 6):
            err = rgb_distance(r.colors_at(coords, level=level),
                               exact.colors_at(coords, level=level))
            assert err.max() <= 0.02 + 1e-9


def test_codec_options_are_checked():
    coords = np.array([[0, 0, 0]], dtype=np.uint32)
    with pytest.raises(svdag.InvalidArgumentError):
        svdag.build(coords, colors=[[1, 2, 3]], color_codec="jpeg")
    with pytest.raises(svdag.InvalidArgumentError):  # libsvdag: legacy-ib needs 3 x uint8
        svdag.build(coords, scalars=[0.5], color_codec="legacy-ib")


def test_a_missed_bound_warns_and_is_reported(smooth_scene):
    """fixed-ia's RGB565 endpoints cannot reach 0.001: the stream stays
    within the raw size, a BoundMissedWarning says so, and the report counts
    exactly the decoded colours above the bound; native meets it silently."""
    coords, colors = smooth_scene
    raw = svdag.build(coords, colors, depth=6).to_bytes()
    report = []
    with pytest.warns(svdag.BoundMissedWarning, match="above the bound 0.0010"):
        coded = svdag.reencode(raw, color_codec="fixed-ia", max_error=0.001, report=report)
    [r] = report
    assert r["codec"] == "fixed-ia" and r["element_count"] == len(colors)
    assert r["stored_bytes"] <= r["raw_bytes"] + 64 + 16 * ((len(colors) + 8191) // 8192)
    with svdag.open(coded) as c:
        distance = rgb_distance(c.attributes(), colors)
    assert r["over_bound"] == int((distance * 255 > 0.001 * 255 + 1e-9).sum()) > 0
    assert abs(r["max_error"] - distance.max()) < 1e-9
    report = []
    with warnings.catch_warnings():
        warnings.simplefilter("error", svdag.BoundMissedWarning)
        svdag.reencode(raw, color_codec="native", max_error=0.001, report=report)
    assert report[0]["over_bound"] == 0 and report[0]["max_error"] <= 0.001
