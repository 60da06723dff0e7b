"""OpenVDB: files through the converter library (svdag_openvdb, C++ over
OpenVDB 10), and pyopenvdb grids.

File conversion needs the package built with the converter
(:func:`openvdb_available`). The pyopenvdb functions need Debian's
``pyopenvdb`` (``python3-openvdb``), which imports only in Debian's own
Python with numpy < 2. With the converter they move the grids in bulk,
through a temporary .vdb file that OpenVDB writes or reads on one side and
the converter on the other (pyopenvdb 10 has no bulk access to active
voxels); without it they fall back to a loop over the voxels in Python.
"""

from __future__ import annotations

import os
import tempfile
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from . import _args, _svdag
from ._builder import Builder, smallest_depth
from ._reader import Reader
from ._reader import open as _open
from .errors import (ArgumentTypeError, InvalidArgumentError, NoAttributesError, NotFoundError,
                     UnsupportedFeatureError)
from .records import ConvertStats, GridInfo

PathLike = Union[str, "os.PathLike[str]"]

_VOXELS = {"auto": 0, "surface": 1, "active": 2, "threshold": 3}
_ATTRIBUTE = {"auto": 0, "none": 1, "color": 2, "scalar": 3}
_COLOR_FORMAT = {"srgb8": 0, "linear": 1}
_COUNTERS = {"per_node": 0, "per_pointer": 1, "none": 2}
_CODECS = {"none": 0, "zstd": 1}
_TOPOLOGY = {"bool": 0, "mask": 1}
_COMPRESSION = {"default": 0, "none": 1, "zip": 2, "blosc": 3}


def _choice(table: Dict[str, int], value: str, what: str) -> int:
    try:
        return table[value]
    except KeyError:
        raise InvalidArgumentError(
            f"{what} must be one of {', '.join(repr(k) for k in table)}, not {value!r}") from None


def openvdb_available() -> bool:
    """Whether this build links the OpenVDB converter (file conversion)."""
    return bool(_svdag.openvdb_available())


def _need_converter() -> None:
    if not openvdb_available():
        raise UnsupportedFeatureError("this svdag package was built without the OpenVDB converter")


def list_grids(path: PathLike) -> List[GridInfo]:
    """The grids of a .vdb or .nvdb file (:class:`svdag.records.GridInfo`,
    descriptors, not voxels): index,
    index_in_name, name, type, value_type, grid_class, can_be_color,
    can_be_scalar, active_voxel_count (None when unknown), bbox_min,
    bbox_max, transform_is_linear, voxel_size, transform (4 x 4 rows), codec."""
    _need_converter()
    return [GridInfo._from(d) for d in _svdag.list_grids(os.fspath(path))]


def from_openvdb(vdb_path: PathLike, svdag_path: PathLike, *, grid: Optional[str] = None,
                 grid_index: int = 0, voxels: str = "auto", threshold: float = 0.0,
                 attribute: str = "auto", color_grid: Optional[str] = None,
                 color_grid_index: int = 0, color_format: str = "srgb8",
                 scalar_grid: Optional[str] = None, scalar_grid_index: int = 0,
                 depth: int = 0, counters: str = "per_node", lod: bool = False,
                 codec: str = "none", zstd_level: int = 0, threads: int = 1) -> ConvertStats:
    """Converts one grid of a .vdb or .nvdb file to a .svdag file.

    Grid selection: ``grid`` (a name; None: any) and ``grid_index`` (among the
    grids of that name, or among all grids). ``voxels``: "auto" (level sets:
    the surface; fog volumes: values above ``threshold``; others: active
    voxels), "surface", "active" or "threshold". ``attribute``: "auto",
    "none", "color" (from ``color_grid``, a Vec3 grid, stored as sRGB8 or
    linear float per ``color_format``) or "scalar" (``scalar_grid``, or the
    grid's own values). ``depth`` 0 fits the grid. The grid's transform and
    voxel size go into the metadata. Returns the converter's statistics
    (:class:`svdag.records.ConvertStats`).
    Runs without the GIL; failures raise :class:`svdag.Error` subclasses
    (e.g. :class:`svdag.NotFoundError` for a missing grid)."""
    _need_converter()
    return ConvertStats._from(_svdag.vdb_to_svdag(
        os.fspath(vdb_path), os.fspath(svdag_path), grid, int(grid_index),
        _choice(_VOXELS, voxels, "voxels"), float(threshold),
        _choice(_ATTRIBUTE, attribute, "attribute"), color_grid, int(color_grid_index),
        _choice(_COLOR_FORMAT, color_format, "color_format"), scalar_grid,
        int(scalar_grid_index), int(depth), _choice(_COUNTERS, counters, "counters"), bool(lod),
        _choice(_CODECS, codec, "codec"), int(zstd_level), int(threads)))


def to_openvdb(source: Union[PathLike, Reader], vdb_path: PathLike, *,
               grid_name: Optional[str] = None, topology: str = "bool",
               attributes: bool = True, lod_levels: int = 0,
               compression: str = "default") -> ConvertStats:
    """Converts a .svdag file (a path or a :class:`Reader`) to a
    .vdb file: the voxels as a BoolGrid ("bool", readable by pyopenvdb) or a
    MaskGrid ("mask") with the file's transform; colours as a Vec3SGrid
    (linear floats) and one-channel attributes as a FloatGrid unless
    ``attributes`` is False; ``lod_levels`` coarser topology grids
    (``-1``: all). ``compression``: "default" (OpenVDB's), "none", "zip",
    "blosc". Returns the converter's statistics
    (:class:`svdag.records.ConvertStats`)."""
    _need_converter()
    levels = 0xFFFFFFFF if lod_levels < 0 else int(lod_levels)

    def run(path: str) -> ConvertStats:
        return ConvertStats._from(_svdag.svdag_to_vdb(
            path, os.fspath(vdb_path), grid_name, _choice(_TOPOLOGY, topology, "topology"),
            not attributes, levels, _choice(_COMPRESSION, compression, "compression")))

    if not isinstance(source, (str, os.PathLike, Reader)):
        raise ArgumentTypeError("source must be a path (str or os.PathLike) or an svdag.Reader, "
                                f"not {type(source).__name__}")
    if isinstance(source, Reader):
        if source.path is not None:
            return run(source.path)
        if source._source is None:
            raise InvalidArgumentError("the reader is closed")
        # Opened from bytes: the converter reads files, so hand it one.
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "source.svdag")
            with open(path, "wb") as f:
                f.write(memoryview(source._source).cast("B"))
            return run(path)
    return run(os.fspath(source))


def convert(source: PathLike, destination: PathLike, **options: Any) -> ConvertStats:
    """Converts between OpenVDB and svdag, choosing the direction by the
    extensions: .vdb/.nvdb to .svdag (options of :func:`from_openvdb`) or
    .svdag to .vdb (options of :func:`to_openvdb`)."""
    src, dst = os.fspath(source), os.fspath(destination)
    s_ext, d_ext = os.path.splitext(src)[1].lower(), os.path.splitext(dst)[1].lower()
    if s_ext in (".vdb", ".nvdb") and d_ext == ".svdag":
        return from_openvdb(src, dst, **options)
    if s_ext == ".svdag" and d_ext == ".vdb":
        return to_openvdb(src, dst, **options)
    raise InvalidArgumentError(
        f"cannot tell the direction from {s_ext or 'no extension'} -> {d_ext or 'no extension'}: "
        "use .vdb/.nvdb -> .svdag or .svdag -> .vdb")


# ---- pyopenvdb grids ------------------------------------------------------

def _pyopenvdb() -> Any:
    try:
        import pyopenvdb  # type: ignore[import-not-found]
    except ImportError as e:  # pragma: no cover - depends on the interpreter
        raise ImportError(
            "pyopenvdb is not importable: it comes with Debian's python3-openvdb and imports "
            "only in /usr/bin/python3 (or a venv made from it with --system-site-packages) "
            "with numpy < 2") from e
    return pyopenvdb


def _check_grid(vdb: Any, grid: Any, what: str) -> None:
    if not isinstance(grid, tuple(vdb.GridTypes)):
        raise ArgumentTypeError(f"{what} must be a pyopenvdb grid (e.g. pyopenvdb.FloatGrid), "
                                f"not {type(grid).__name__}")


def _grid_matrix(grid: Any) -> np.ndarray:
    """The 4 x 4 index-to-world matrix of a grid's linear transform."""
    t = grid.transform
    linear = t.isLinear() if callable(t.isLinear) else t.isLinear
    if not linear:
        raise UnsupportedFeatureError("the grid's transform is not linear (frustum)")
    origin = np.array(t.indexToWorld((0, 0, 0)), dtype=np.float64)
    m = np.eye(4)
    for axis in range(3):
        unit = [0, 0, 0]
        unit[axis] = 1
        m[axis, :3] = np.array(t.indexToWorld(tuple(unit)), dtype=np.float64) - origin
    m[3, :3] = origin
    return m


def _active_voxels(grid: Any, threshold: Optional[float]) -> Tuple[np.ndarray, List[Any]]:
    """Index coordinates (N x 3 int64) of the active voxels, active tiles
    expanded, and their values; with a threshold only values above it."""
    blocks: List[np.ndarray] = []
    values: List[Any] = []
    singles: List[Tuple[int, int, int]] = []
    single_values: List[Any] = []
    for item in grid.iterOnValues():
        lo, hi, value = item["min"], item["max"], item["value"]
        if threshold is not None and not value > threshold:
            continue
        if lo == hi:
            singles.append(lo)
            single_values.append(value)
            continue
        axes = [np.arange(lo[a], hi[a] + 1, dtype=np.int64) for a in range(3)]
        box = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        blocks.append(box)
        values.extend([value] * len(box))
    if singles:
        blocks.insert(0, np.array(singles, dtype=np.int64).reshape(-1, 3))
        values = single_values + values
    coords = np.concatenate(blocks) if blocks else np.zeros((0, 3), dtype=np.int64)
    return coords, values


def _surface_mask(grid: Any, coords: np.ndarray, values: List[Any]) -> np.ndarray:
    """The converter's level-set surface: active voxels with value <= 0 that
    have a face neighbour with value > 0 (an inactive neighbour by the value
    OpenVDB gives it: +background outside, -background inside)."""
    v = np.asarray(values, dtype=np.float64)
    lo = coords.min(axis=0) - 1
    span = coords.max(axis=0) - lo + 2

    def key(c: np.ndarray) -> np.ndarray:
        c = c - lo
        return (c[:, 0] * span[1] + c[:, 1]) * span[2] + c[:, 2]

    keys = key(coords)
    order = np.argsort(keys)
    sorted_keys, sorted_values = keys[order], v[order]
    inside = v <= 0
    accessor = grid.getConstAccessor()
    surface = np.zeros(len(coords), dtype=bool)
    for axis in range(3):
        for step in (-1, 1):
            n = coords.copy()
            n[:, axis] += step
            nk = key(n)
            at = np.minimum(np.searchsorted(sorted_keys, nk), len(sorted_keys) - 1)
            present = sorted_keys[at] == nk
            neighbour = np.where(present, sorted_values[at], 0.0)
            # Inactive neighbours of inside voxels: few, asked one by one.
            for i in np.nonzero(inside & ~present & ~surface)[0]:
                neighbour[i] = accessor.getValue(tuple(int(x) for x in n[i]))
            surface |= inside & (neighbour > 0)
    return surface


def _linear_to_srgb8(v: np.ndarray) -> np.ndarray:
    v = np.clip(v, 0.0, 1.0)
    s = np.where(v <= 0.0031308, v * 12.92, 1.055 * np.power(v, 1 / 2.4) - 0.055)
    return np.rint(s * 255.0).astype(np.uint8)


def _srgb8_to_linear(v: np.ndarray) -> np.ndarray:
    c = v.astype(np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, np.power((c + 0.055) / 1.055, 2.4))


def from_pyopenvdb(grid: Any, color_grid: Any = None, *, voxels: str = "auto",
                   threshold: float = 0.0, scalar: bool = False, color_format: str = "srgb8",
                   depth: Optional[int] = None, lod: bool = False,
                   counters: str = "per_node", threads: int = 1) -> Builder:
    """A finished :class:`Builder` holding a pyopenvdb grid's voxels.

    ``voxels`` as in :func:`from_openvdb`: "active" (all active voxels,
    tiles expanded), "threshold" (active voxels whose value is above
    ``threshold``), "surface" (level sets: the active voxels with value <= 0
    with a face neighbour > 0, as the file converter does) or "auto"
    (level sets: surface;
    fog volumes: threshold; others: active). ``color_grid``, a
    pyopenvdb Vec3SGrid read at the same index coordinates, gives colours
    (linear floats stored as sRGB8, or as linear float32 with
    ``color_format="linear"``); ``scalar=True`` stores the grid's own values
    as a float32 scalar attribute instead. The origin is the minimum of the
    voxels' bounding box; the transform, voxel size and grid name go into the
    metadata, as the file converter does.

    The grids are read in bulk when the package has the OpenVDB converter
    (:func:`openvdb_available`): OpenVDB writes them to a temporary .vdb
    file (removed before this returns, whatever happens) and the converter
    reads it in C++: 8-37 times faster at 200k-2M voxels than the Python
    loop over ``iterOnValues`` that a package without the converter uses
    (pyopenvdb has no bulk read of active voxels; figures in
    bench/results/python.md). Both give the same builder. A grid whose active tiles expand to more voxels than half of
    the machine's memory holds is refused with
    :class:`svdag.LimitExceededError` before any voxel is made."""
    vdb = _pyopenvdb()
    _check_grid(vdb, grid, "grid")
    if color_grid is not None:
        _check_grid(vdb, color_grid, "color_grid")
    threads = _args.integer(threads, "threads")
    if voxels not in ("auto", "active", "threshold", "surface"):
        raise InvalidArgumentError(
            "voxels must be 'auto', 'active', 'threshold' or 'surface', not " + repr(voxels))
    if color_grid is not None and scalar:
        raise InvalidArgumentError("give a color_grid or scalar=True, not both")
    if color_grid is not None:
        _choice(_COLOR_FORMAT, color_format, "color_format")
    grid_class = str(getattr(grid, "gridClass", "unknown"))
    if voxels == "auto":
        voxels = {"level set": "surface", "fog volume": "threshold"}.get(grid_class, "active")
    if voxels == "surface" and grid_class != "level set":
        raise InvalidArgumentError(f"voxels='surface' needs a level set, not a {grid_class} grid")
    if color_grid is not None and "vec3" not in color_grid.valueTypeName.lower():
        raise InvalidArgumentError(
            f"the colour grid holds {color_grid.valueTypeName}, not a 3-component vector")
    matrix = _grid_matrix(grid)  # refuses a frustum transform before any reading
    if _bulk_read_possible(grid, voxels, scalar):
        coords, attrs = _grid_voxels_in_bulk(vdb, grid, color_grid, voxels, float(threshold),
                                             scalar, color_format, threads)
    else:
        coords, attrs = _grid_voxels_one_by_one(grid, color_grid, voxels, float(threshold),
                                                scalar, color_format)
    if len(coords) == 0:
        raise InvalidArgumentError("the grid has no voxels to convert")
    kwargs: Dict[str, Any] = {}
    if color_grid is not None:
        kwargs = (dict(channels=3, dtype=np.uint8, semantic="color_srgb")
                  if color_format == "srgb8" else
                  dict(channels=3, dtype=np.float32, semantic="color_linear"))
    elif scalar:
        kwargs = dict(channels=1, dtype=np.float32, semantic="scalar")
    origin = coords.min(axis=0)
    local = (coords - origin).astype(np.uint32)
    b = Builder(smallest_depth(local) if depth is None else depth, lod=lod, counters=counters,
                threads=threads, **kwargs)
    b.set_origin(*(int(v) for v in origin))
    b.set_transform(matrix)
    if grid.name:
        b.set_metadata("svdag.grid_name", grid.name)
    b.add_voxels(local, attrs)
    return b.finish()


def _bulk_read_possible(grid: Any, voxels: str, scalar: bool) -> bool:
    """Whether the converter reads this grid as the Python loop does: it
    needs the converter, and values compared or stored (threshold, surface,
    scalar) only from float grids (the loop also takes a BoolGrid's
    True/False as 1/0 there, which the converter refuses)."""
    if not openvdb_available():
        return False
    if voxels == "active" and not scalar:
        return True
    return grid.valueTypeName in ("float", "double")


def _plain_copy(grid: Any, name: str, transform: Any = None) -> Any:
    """A shallow copy of a grid (the tree is shared, nothing is copied) for
    the temporary file: renamed, stored at full precision, without the
    svdag_* metadata with which the converter would place the voxels as
    the svdag file that wrote them (the builder places them itself), and
    with the given transform."""
    copy = grid.copy()
    copy.name = name
    copy.saveFloatAsHalf = False
    for key in list(copy.metadata):
        if key.startswith("svdag_"):
            del copy[key]
    if transform is not None:
        copy.transform = transform
    return copy


def _grid_voxels_in_bulk(vdb: Any, grid: Any, color_grid: Any, voxels: str, threshold: float,
                         scalar: bool, color_format: str,
                         threads: int) -> Tuple[np.ndarray, Optional[np.ndarray]]:
    """Index coordinates (N x 3 int64) of the voxels the mode selects and
    their attribute (or None), through OpenVDB's own serialization and the
    converter library: pyopenvdb writes the grids to a temporary .vdb, the
    converter turns that into a temporary .svdag (in C++, without the GIL),
    and its voxels and attributes come back as arrays."""
    grids = [_plain_copy(grid, "geometry")]
    attribute = "none"
    if color_grid is not None:
        # At the geometry grid's index coordinates, as the loop reads it
        # (the converter samples by world position when the transforms differ).
        grids.append(_plain_copy(color_grid, "color", grid.transform))
        attribute = "color"
    elif scalar:
        attribute = "scalar"
    with tempfile.TemporaryDirectory(prefix="svdag-pyopenvdb-") as folder:
        vdb_path = os.path.join(folder, "grids.vdb")
        svdag_path = os.path.join(folder, "voxels.svdag")
        vdb.write(vdb_path, grids=grids)
        try:
            _svdag.vdb_to_svdag(
                vdb_path, svdag_path, "geometry", 0, _VOXELS[voxels], threshold,
                _ATTRIBUTE[attribute], "color" if color_grid is not None else None, 0,
                _COLOR_FORMAT[color_format] if color_grid is not None else 0, None, 0, 0,
                _COUNTERS["per_node"], False, _CODECS["none"], 0, max(1, threads))
        except NotFoundError:
            # The only grid is there by name: what is missing is voxels.
            return np.zeros((0, 3), dtype=np.int64), None
        with _open(svdag_path) as r:  # read into memory: the folder can go
            coords = r.voxels().astype(np.int64) + np.asarray(r.origin, dtype=np.int64)
            attrs = np.array(r.voxel_attributes()) if attribute != "none" else None
    return coords, attrs


def _grid_voxels_one_by_one(grid: Any, color_grid: Any, voxels: str, threshold: float,
                            scalar: bool,
                            color_format: str) -> Tuple[np.ndarray, Optional[np.ndarray]]:
    """What :func:`_grid_voxels_in_bulk` returns, read voxel by voxel in
    Python (packages built without the converter, and non-float grids whose
    values the loop compares or stores)."""
    coords, values = _active_voxels(grid, threshold if voxels == "threshold" else None)
    if voxels == "surface" and len(coords):
        keep = _surface_mask(grid, coords, values)
        coords = coords[keep]
        values = [v for v, k in zip(values, keep) if k]
    if len(coords) == 0:
        return coords, None
    if color_grid is not None:
        acc = color_grid.getConstAccessor()
        rgb = np.array([acc.getValue(tuple(int(v) for v in c)) for c in coords], dtype=np.float64)
        if color_format == "srgb8":
            return coords, _linear_to_srgb8(rgb)
        return coords, rgb.astype(np.float32)
    if scalar:
        return coords, np.asarray(values, dtype=np.float32).reshape(-1, 1)
    return coords, None


def to_pyopenvdb(reader: Reader, *, part: Optional[int] = None, name: Optional[str] = None,
                 attributes: bool = True, stream: int = 0) -> List[Any]:
    """pyopenvdb grids of a reader's voxels: a BoolGrid (value True at each
    voxel, active) with the file's transform and origin, followed, unless
    ``attributes`` is False or the file has none, by a Vec3SGrid of its
    colours (sRGB8 decoded to linear floats) or a FloatGrid of a
    one-channel attribute. ``part`` None takes every part into the one
    grid. Grid names: ``name``, else ``svdag.grid_name``, else "voxels";
    the attribute grid is "Cd" for colours, "<name>_value" otherwise."""
    _args.instance(reader, Reader, "reader", "an svdag.Reader")
    vdb = _pyopenvdb()
    meta = reader.metadata
    grid_name = name or meta.get("svdag.grid_name") or "voxels"
    if part is None and _converter_writes_the_same(reader, attributes, stream):
        return _to_pyopenvdb_in_bulk(vdb, reader, grid_name, attributes)
    parts = range(reader.part_count) if part is None else [int(part)]
    matrix = reader.transform
    origin = np.asarray(reader.origin, dtype=np.int64)
    streams = reader.attribute_streams
    want_attributes = attributes and stream < len(streams)
    topology = vdb.BoolGrid()
    topology.name = grid_name
    topology.transform = vdb.createLinearTransform(matrix.tolist())
    acc = topology.getAccessor()
    attr_grid = None
    attr_acc = None
    if want_attributes:
        s = streams[stream]
        if s["channel_count"] >= 3 and s["semantic"] in ("color_srgb", "color_linear", "generic"):
            attr_grid = vdb.Vec3SGrid()
            attr_grid.name = meta.get("openvdb.attribute_grid", "Cd")
        elif s["channel_count"] == 1:
            attr_grid = vdb.FloatGrid()
            attr_grid.name = meta.get("openvdb.attribute_grid", f"{grid_name}_value")
        else:
            raise NoAttributesError(
                f"attribute stream {stream} ({s['channel_count']} channels) has no OpenVDB grid type")
        attr_grid.transform = vdb.createLinearTransform(matrix.tolist())
        attr_acc = attr_grid.getAccessor()
    for p in parts:
        coords = reader.voxels(p).astype(np.int64) + origin
        for c in coords.tolist():
            acc.setValueOn(tuple(c), True)
        if attr_acc is not None:
            values = np.asarray(reader.voxel_attributes(p, stream))
            s = streams[stream]
            if s["channel_count"] >= 3:
                rgb = values[:, :3]
                if s["dtype"] == "uint8" and s["semantic"] == "color_srgb":
                    rgb = _srgb8_to_linear(rgb)
                elif s["dtype"] != "float32":
                    rgb = rgb.astype(np.float64) / np.iinfo(values.dtype).max
                for c, v in zip(coords.tolist(), rgb.tolist()):
                    attr_acc.setValueOn(tuple(c), tuple(v))
            else:
                for c, v in zip(coords.tolist(), values[:, 0].astype(np.float64).tolist()):
                    attr_acc.setValueOn(tuple(c), v)
    return [topology] if attr_grid is None else [topology, attr_grid]


def _converter_writes_the_same(reader: Reader, attributes: bool, stream: int) -> bool:
    """Whether the converter's .vdb holds exactly the grids to_pyopenvdb
    returns: every part into one grid, and at most one attribute stream,
    stream 0, of colours or one channel (other streams and generic vectors
    get other names there)."""
    if not openvdb_available():
        return False
    streams = reader.attribute_streams
    if not attributes or not streams:
        return True
    if stream != 0 or len(streams) != 1:
        return False
    s = streams[0]
    return s.channel_count == 1 or (s.channel_count == 3 and
                                    s.semantic in ("color_srgb", "color_linear"))


def _to_pyopenvdb_in_bulk(vdb: Any, reader: Reader, grid_name: str,
                          attributes: bool) -> List[Any]:
    """to_pyopenvdb through the converter library: the grids are written to
    a temporary .vdb file in C++ and read back by pyopenvdb, instead of one
    Python call per voxel."""
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "grids.vdb")
        to_openvdb(reader, path, grid_name=grid_name, attributes=attributes,
                   compression="none")
        grids, _ = vdb.readAll(path)
    # The topology grid first, as the per-voxel path returns them.
    return sorted(grids, key=lambda g: not isinstance(g, vdb.BoolGrid))


__all__ = ["openvdb_available", "list_grids", "from_openvdb", "to_openvdb", "convert",
           "from_pyopenvdb", "to_pyopenvdb"]
