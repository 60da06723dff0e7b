"""Conversion of user point arrays to the N x 3 uint32 C-order arrays the
extension takes (without a copy when they already are)."""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np

from .errors import ArgumentTypeError, InvalidArgumentError

# A coordinate no part can hold (parts are at most 2^21 voxels per axis):
# query points outside the uint32 range map to it, so they read as empty
# instead of wrapping around into the grid.
_OUTSIDE = np.uint32(0xFFFFFFFF)


def _as_integer_array(values: object, what: str) -> np.ndarray:
    a = np.asarray(values)
    if a.dtype == object or a.dtype.kind not in "uib":
        if a.size == 0:
            return a.astype(np.int64).reshape(a.shape)
        raise ArgumentTypeError(f"{what} must be integers (a numpy integer array or a "
                                f"sequence of ints), not {a.dtype}")
    return a


def query_points(points: object) -> Tuple[np.ndarray, bool]:
    """(N x 3 uint32 array, whether a single point (x, y, z) was given).

    Points outside [0, 2^32) are replaced by a coordinate outside every part,
    so queries report them as empty."""
    a = _as_integer_array(points, "points")
    single = a.ndim == 1
    if single:
        a = a.reshape(1, -1)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InvalidArgumentError(f"points must be an N x 3 array or one (x, y, z), got shape {np.shape(points)}")
    if a.dtype != np.uint32:
        if a.dtype.kind == "i" or (a.dtype.kind == "u" and a.dtype.itemsize > 4):
            inside = np.all((a >= 0) & (a <= 0xFFFFFFFF), axis=1)
            a = a.astype(np.uint32, copy=True) if a.size else a.astype(np.uint32)
            a[~inside] = _OUTSIDE
        else:
            a = a.astype(np.uint32)
    return np.ascontiguousarray(a), single


def voxel_coords(coords: object) -> np.ndarray:
    """coords for the builder: N x 3, non-negative, within uint32."""
    a = _as_integer_array(coords, "coords")
    if a.ndim == 1 and a.size == 3:
        a = a.reshape(1, 3)
    if a.ndim == 1 and a.size == 0:
        a = a.reshape(0, 3)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InvalidArgumentError(f"coords must be an N x 3 array, got shape {a.shape}")
    if a.dtype != np.uint32 and a.size:
        if a.dtype.kind == "i" and a.min() < 0:
            raise InvalidArgumentError(
                f"coords must be non-negative: {first_outside(a, 0, None)} (set an origin "
                "for negative positions)")
        if a.max() > 0xFFFFFFFF:
            raise InvalidArgumentError(
                f"coords must be below 2^32: {first_outside(a, 0, 0xFFFFFFFF)}")
    return np.ascontiguousarray(a, dtype=np.uint32)


_AXES = "xyz"


def first_outside(a: np.ndarray, low: int, high: Optional[int]) -> str:
    """Names the first row of an N x 3 array with a coordinate outside
    [low, high] (high None: no upper bound): its index, the point, the axis
    and the bound, e.g. "row 17 (300, 2, 5): x = 300 is above 255"."""
    bad = a < low if high is None else (a < low) | (a > high)
    rows = np.flatnonzero(bad.any(axis=1))
    if not len(rows):
        return "every row is inside"
    row = int(rows[0])
    axis = int(np.flatnonzero(bad[row])[0])
    x, y, z = (int(v) for v in a[row])
    value = int(a[row, axis])
    side = f"below {low}" if value < low else f"above {high}"
    return f"row {row} ({x}, {y}, {z}): {_AXES[axis]} = {value} is {side}"
