"""Writing .svdag files from numpy arrays: svdag.build and svdag.Builder."""

from __future__ import annotations

import os
from typing import Any, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _svdag
from . import _args
from ._points import first_outside, voxel_coords
from ._reader import Reader, open as _open
from .errors import InvalidArgumentError, _make
from .records import BuildStats

PathLike = Union[str, "os.PathLike[str]"]

_COUNTERS = {"per_node": 0, "per_pointer": 1, "none": 2}
_CHANNEL_TYPES = {np.dtype(np.uint8): 0, np.dtype(np.uint16): 1, np.dtype(np.float32): 2}
_SEMANTICS = {"generic": 0, "color_srgb": 1, "color_linear": 2, "normal": 3, "scalar": 4}
_CODECS = {"none": 0, "zstd": 1}
_COLOR_CODECS = {"raw": 0, "legacy-ib": 1, "fixed-ia": 2, "native": 3}
_COLOR_METRICS = {"max": 0, "rms": 1}


def _choice(table: Mapping[str, int], value: str, what: str) -> int:
    try:
        return table[value]
    except KeyError:
        raise InvalidArgumentError(
            f"{what} must be one of {', '.join(repr(k) for k in table)}, not {value!r}") from None


class Builder:
    """Collects voxels (and one attribute per voxel) and writes a .svdag file.

    ``depth``: the grid is 2**depth voxels per axis (2..21). ``channels``,
    ``dtype`` and ``semantic`` describe the per-voxel attribute (0 channels:
    geometry only); ``dtype`` is uint8, uint16 or float32, ``semantic`` one
    of "generic", "color_srgb", "color_linear", "normal", "scalar".
    ``lod=True`` also stores an attribute per octree node (the mean of the
    voxels below it), which :meth:`Reader.colors_at` returns at coarse
    levels. ``counters``: "per_node" (default), "per_pointer" or "none"
    (geometry only, no attribute indexing). ``threads``: builder threads
    (the output is the same for any count).

    Colour coding of the attribute stream (``color_codec``: "raw" default,
    "legacy-ib", "fixed-ia", "native"; lossy block codecs for 3 x uint8
    colours) with ``max_error`` (normalised RGB distance, e.g. 0.05),
    ``color_metric`` ("max" per element or "rms" per block),
    ``target_bits_per_element``, ``bits_per_weight`` (fixed-ia),
    ``chunk_elements`` and ``chunk_zstd_level`` (chunked streams) is passed
    to libsvdag as its svdag_color_encode_options.

    A builder is used from one thread at a time; a second thread calling it
    waits for the first. After :meth:`finish` (which :meth:`save` calls) no
    voxels can be added.
    """

    def __init__(self, depth: int = 10, *, channels: int = 0, dtype: Any = np.uint8,
                 semantic: str = "color_srgb", lod: bool = False, counters: str = "per_node",
                 threads: int = 1, color_codec: str = "raw", color_metric: str = "max",
                 max_error: float = 0.0, target_bits_per_element: float = 0.0,
                 bits_per_weight: int = 0, chunk_elements: int = 0,
                 chunk_zstd_level: int = 0) -> None:
        depth, channels = _args.integer(depth, "depth"), _args.integer(channels, "channels")
        threads = _args.integer(threads, "threads")
        dt = np.dtype(dtype)
        if channels and dt not in _CHANNEL_TYPES:
            raise InvalidArgumentError(f"attribute dtype must be uint8, uint16 or float32, not {dt}")
        if not 0 <= channels <= 16:
            raise InvalidArgumentError("channels must be 0..16")
        self._dtype = dt
        self._channels = int(channels)
        self._core = _svdag.Builder(
            int(depth), _choice(_COUNTERS, counters, "counters"), bool(lod), self._channels,
            _CHANNEL_TYPES.get(dt, 0) if channels else 0,
            _choice(_SEMANTICS, semantic, "semantic") if channels else 0, int(threads),
            _choice(_COLOR_CODECS, color_codec, "color_codec"),
            _choice(_COLOR_METRICS, color_metric, "color_metric"), float(max_error),
            float(target_bits_per_element), int(bits_per_weight), int(chunk_elements),
            int(chunk_zstd_level))
        self._depth = int(depth)
        # Depths of the parts added, for the errors of add_voxels (part 0
        # is implicit, of the full depth, when voxels come first).
        self._part_depths: List[int] = []

    @property
    def depth(self) -> int:
        return self._depth

    def add_part(self, depth: int) -> int:
        """Adds a part of grid 2**depth (<= the builder's) and returns its
        index. Part 0 exists implicitly if voxels are added first."""
        depth = _args.integer(depth, "depth")
        part = self._core.add_part(depth)
        # An implicit part 0 made by an earlier add_voxels comes first.
        while len(self._part_depths) < part:
            self._part_depths.append(self._depth)
        self._part_depths.append(depth)
        return part

    def add_voxels(self, coords: object, attributes: object = None, part: int = 0) -> None:
        """Adds voxels: ``coords`` N x 3 non-negative integers (uint32 C-order
        arrays are used without a copy), ``attributes`` N x channels (or N
        for one channel) of the builder's dtype. Any order; a voxel added
        twice keeps the last attribute. Runs without the GIL."""
        part = _args.integer(part, "part")
        c = voxel_coords(coords)
        a = None
        if self._channels:
            if attributes is None:
                raise InvalidArgumentError("this builder stores an attribute per voxel: pass attributes")
            a = np.asarray(attributes)
            if a.dtype != self._dtype:
                if self._dtype.kind == "u" and a.dtype.kind == "f":
                    raise InvalidArgumentError(f"attributes are {a.dtype}; this builder stores {self._dtype}")
                a = a.astype(self._dtype)
            if a.ndim == 1 and self._channels == 1:
                a = a.reshape(-1, 1)
            if a.shape != (len(c), self._channels):
                raise InvalidArgumentError(
                    f"attributes must be {len(c)} x {self._channels}, got shape {a.shape}")
            a = np.ascontiguousarray(a).reshape(-1).view(np.uint8)
        elif attributes is not None:
            raise InvalidArgumentError("this builder stores no attributes (channels=0)")
        try:
            self._core.add_voxels(int(part), c, a)
        except InvalidArgumentError as e:
            raise self._add_voxels_error(e, part, c) from None

    def _add_voxels_error(self, e: InvalidArgumentError, part: int,
                          coords: np.ndarray) -> InvalidArgumentError:
        """libsvdag's refusal of a batch, with the row that caused it when
        a coordinate lies outside the part's grid."""
        call = f"add_voxels(part={part})"
        # Part 0 is implicit, of the builder's depth, until add_part says.
        depths = self._part_depths or [self._depth]
        message = f"{call}: {e.message or e}"
        row = None
        if 0 <= part < len(depths) and len(coords):
            side = 1 << depths[part]
            outside = np.flatnonzero((coords >= side).any(axis=1))
            if len(outside):
                row = int(outside[0])
                message = (f"{call}: {first_outside(coords.astype(np.int64), 0, side - 1)}: "
                           f"outside the part's grid of 2**{depths[part]} = {side} voxels per "
                           "axis (a larger depth, or set_origin, places it)")
        out = _make(type(e), message, e.rule, e.offset)
        out.result = e.result
        out.call, out.row = call, row
        return out

    def reserve(self, count: int, part: int = 0) -> None:
        """Reserves room for ``count`` more voxels (optional)."""
        self._core.reserve(int(part), int(count))

    def set_metadata(self, key: str, value: str) -> None:
        """Sets a metadata entry (UTF-8). Reserved ``svdag.`` keys are checked
        by libsvdag (spec section 5)."""
        self._core.set_metadata(_args.text(key, "key"), _args.text(value, "value"))

    def set_origin(self, x: int, y: int, z: int) -> None:
        """Index-space coordinate of grid voxel (0, 0, 0), e.g. negative for
        sources with negative coordinates."""
        self._core.set_origin(_args.integer(x, "x"), _args.integer(y, "y"), _args.integer(z, "z"))

    def set_transform(self, matrix: object) -> None:
        """Stores a 4 x 4 index-to-world matrix (row-vector convention,
        translation in row 3) as ``svdag.transform``, and its row lengths as
        ``svdag.voxel_size``."""
        m = np.asarray(matrix, dtype=np.float64)
        if m.shape != (4, 4):
            raise InvalidArgumentError("the transform must be a 4 x 4 matrix")
        size = np.sqrt((m[:3, :3] ** 2).sum(axis=1))
        self.set_metadata("svdag.transform", " ".join(_number(v) for v in m.reshape(-1)))
        self.set_metadata("svdag.voxel_size", " ".join(_number(v) for v in size))

    def finish(self) -> "Builder":
        """Sorts, deduplicates and builds the DAG (without the GIL)."""
        self._core.finish()
        return self

    @property
    def stats(self) -> BuildStats:
        """Build statistics (:class:`svdag.records.BuildStats`): voxel_count, input_count, attribute_count, depth,
        level_count, nodes_per_level, dag_bytes, counter_overflow_count,
        tree_nodes."""
        return BuildStats._from(self._core.stats())

    def save(self, path: PathLike, *, codec: str = "none", zstd_level: int = 0,
             transport: bool = False) -> None:
        """Writes the file atomically (a temporary file, then rename).
        ``codec``: "none" or "zstd" for the level and attribute sections;
        ``zstd_level`` 0 means 19. ``transport``: store the geometry in its
        transport form (spec 7.5, occupancy-coded levels, the smallest
        file; readers rebuild the DAG on open)."""
        self._core.write_file(os.fspath(path), _choice(_CODECS, codec, "codec"), int(zstd_level),
                              bool(transport))

    def to_bytes(self, *, codec: str = "none", zstd_level: int = 0,
                 transport: bool = False) -> bytes:
        """The file as bytes (see :meth:`save`)."""
        return self._core.write_bytes(_choice(_CODECS, codec, "codec"), int(zstd_level),
                                      bool(transport))

    def open(self, *, codec: str = "none", zstd_level: int = 0, transport: bool = False) -> Reader:
        """A reader over the file written to memory."""
        return _open(self.to_bytes(codec=codec, zstd_level=zstd_level, transport=transport))


def _number(v: float) -> str:
    """A JSON number for metadata (spec 5: finite, no exponent surprises)."""
    f = float(v)
    if not np.isfinite(f):
        raise InvalidArgumentError("transform entries must be finite")
    if f == int(f) and abs(f) < 2 ** 53:
        return str(int(f))
    return repr(f)


def _unsigned(a: np.ndarray, what: str) -> np.ndarray:
    """uint8/uint16 as they are; other integers as the narrower of the two
    that holds their values."""
    if a.dtype in (np.uint8, np.uint16):
        return a
    if a.dtype.kind not in "iub":
        raise InvalidArgumentError(f"{what} must be uint8, uint16 or float, not {a.dtype}")
    lo, hi = (int(a.min()), int(a.max())) if a.size else (0, 0)
    if lo < 0 or hi > 65535:
        raise InvalidArgumentError(f"integer {what} must lie in 0..65535 (0..255 for uint8)")
    return a.astype(np.uint8 if hi <= 255 else np.uint16)


def _attribute_layout(colors: object, scalars: object, attributes: object,
                      semantic: Optional[str], color_space: Optional[str]
                      ) -> Tuple[Optional[np.ndarray], int, Any, str]:
    given = [x is not None for x in (colors, scalars, attributes)]
    if sum(given) > 1:
        raise InvalidArgumentError(
            "give at most one of colors, scalars and attributes (a file built here holds one "
            "attribute stream)")
    if colors is not None:
        a = np.asarray(colors)
        if a.ndim != 2 or a.shape[1] not in (3, 4):
            raise InvalidArgumentError(f"colors must be N x 3 or N x 4, got shape {a.shape}")
        if a.dtype.kind == "f":
            a = a.astype(np.float32)
            space = color_space or "linear"
        else:
            a = _unsigned(a, "colors")
            space = color_space or ("srgb" if a.dtype == np.uint8 else "linear")
        if space not in ("srgb", "linear"):
            raise InvalidArgumentError("color_space must be 'srgb' or 'linear'")
        return a, a.shape[1], a.dtype, semantic or f"color_{space}"
    if scalars is not None:
        a = np.asarray(scalars)
        if a.ndim == 2 and a.shape[1] == 1:
            a = a[:, 0]
        if a.ndim != 1:
            raise InvalidArgumentError(f"scalars must be a 1-D array, got shape {a.shape}")
        a = a.astype(np.float32) if a.dtype.kind == "f" else _unsigned(a, "scalars")
        return a.reshape(-1, 1), 1, a.dtype, semantic or "scalar"
    if attributes is not None:
        a = np.asarray(attributes)
        if a.ndim == 1:
            a = a.reshape(-1, 1)
        if a.ndim != 2:
            raise InvalidArgumentError(f"attributes must be N x channels, got shape {a.shape}")
        a = a.astype(np.float32) if a.dtype.kind == "f" else _unsigned(a, "attributes")
        return a, a.shape[1], a.dtype, semantic or "generic"
    return None, 0, np.uint8, "generic"


def smallest_depth(coords: np.ndarray) -> int:
    """The smallest depth (>= 2) whose grid holds every coordinate."""
    if coords.size == 0:
        return 2
    top = int(coords.max())
    return max(2, top.bit_length())


def build(coords: object, colors: object = None, *, scalars: object = None,
          attributes: object = None, semantic: Optional[str] = None,
          color_space: Optional[str] = None, depth: Optional[int] = None,
          origin: Optional[Sequence[int]] = None, transform: object = None,
          metadata: Optional[Mapping[str, str]] = None, lod: bool = False,
          counters: str = "per_node", threads: int = 1, **color_options: Any) -> Builder:
    """Builds a DAG from numpy arrays and returns the finished :class:`Builder`
    (call :meth:`Builder.save`, :meth:`Builder.to_bytes` or
    :meth:`Builder.open`).

    ``coords``: N x 3 non-negative integer voxel coordinates. At most one
    attribute per voxel:

    * ``colors``: N x 3 (or 4) colours; uint8 are stored as sRGB, float as
      linear float32, uint16 as linear (``color_space`` overrides);
    * ``scalars``: N values (float32, or uint8/uint16 as given), semantic
      "scalar";
    * ``attributes``: N x C values with ``semantic`` (default "generic").

    ``depth`` defaults to the smallest grid holding the coordinates.
    ``origin`` (index coordinate of grid voxel 0,0,0), ``transform`` (4 x 4
    index-to-world) and ``metadata`` are stored in the file. ``lod``,
    ``counters``, ``threads`` and the colour-codec options (``color_codec``,
    ``max_error``, ...) are those of :class:`Builder`."""
    c = voxel_coords(coords)
    values, channels, dtype, sem = _attribute_layout(colors, scalars, attributes, semantic,
                                                      color_space)
    if values is not None and len(values) != len(c):
        raise InvalidArgumentError(f"{len(values)} attribute values for {len(c)} voxels")
    b = Builder(smallest_depth(c) if depth is None else int(depth), channels=channels,
                dtype=dtype, semantic=sem, lod=lod, counters=counters, threads=threads,
                **color_options)
    if origin is not None:
        b.set_origin(*(int(v) for v in origin))
    if transform is not None:
        b.set_transform(transform)
    for key, value in (metadata or {}).items():
        b.set_metadata(key, value)
    b.add_voxels(c, values)
    return b.finish()
