"""Reading .svdag files: svdag.open, svdag.validate, svdag.info, svdag.Reader."""

from __future__ import annotations

import mmap as mmap_module
import os
import warnings
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _svdag
from . import _args
from ._points import query_points
from .errors import (BoundMissedWarning, Error, InvalidArgumentError, NoAttributesError,
                     NotAvailableError, NotFoundError, _make)
from .records import AttributeStream, FileInfo, FileSummary, Level, NodeQuery, Part, Section

#: attribute_index of an empty voxel.
NO_INDEX = np.uint64(0xFFFFFFFFFFFFFFFF)

PathLike = Union[str, "os.PathLike[str]"]
BytesLike = Union[bytes, bytearray, memoryview]

_DTYPES = {"uint8": np.uint8, "uint16": np.uint16, "float32": np.float32}


def _in_context(exc: Error, call: str, reader: "Reader", *, part: Optional[int] = None,
                level: Optional[int] = None,
                point: Optional[Tuple[int, int, int]] = None) -> Error:
    """exc again, its message prefixed with the call that failed (and the
    point of a one-point query) and followed by what the reader knows about
    the cause: the parts there are, the levels a part has, how much of a
    streaming file has arrived. The new exception keeps the C layer's rule
    and offset, and carries ``call`` and ``point``. (The queries' failures
    concern the whole call, never one row of a batch: points outside the
    grid are answers, not errors.)"""
    where = call
    if point is not None:
        where += f" for point ({point[0]}, {point[1]}, {point[2]})"
    message = f"{where}: {exc.message or exc}"
    cause = _cause(exc, reader, part, level)
    if cause:
        message += f" ({cause})"
    out = _make(type(exc), message, exc.rule, exc.offset)
    out.result = exc.result
    out.call, out.point = call, point
    return out


def _cause(exc: Error, reader: "Reader", part: Optional[int], level: Optional[int]) -> str:
    """Why a query failed, from the reader's own state ("" when it has
    nothing to add). Only cheap accessors: no query runs again."""
    core = reader._core
    try:
        info = core.info()
    except Error:
        return "the header and geometry info have not arrived yet" if reader.streaming else ""
    arrived = core.available_levels
    try:
        parts = core.parts()
    except Error:
        parts = None
    if isinstance(exc, NotFoundError) and part is not None and parts is not None and \
            part >= len(parts):
        return _part_range(len(parts))
    if isinstance(exc, NotAvailableError) and reader.streaming and not core.complete:
        if parts is None:
            return "the part table has not arrived yet"
        if level is not None and part is not None and part < len(parts):
            file_level = min(int(parts[part]["root_level"]) + level, info["level_count"] - 1)
            return (f"level {level} of part {part} lies in geometry level {file_level}; "
                    f"{arrived} of {info['level_count']} geometry levels have arrived so far")
        return (f"voxel queries need all {info['level_count']} geometry levels; "
                f"{arrived} have arrived so far")
    if isinstance(exc, InvalidArgumentError) and level is not None and parts is not None and \
            part is not None and part < len(parts) and level > int(parts[part]["depth"]):
        depth = int(parts[part]["depth"])
        return f"part {part} has depth {depth}: levels 0 (its root) to {depth} (the voxels)"
    if isinstance(exc, NoAttributesError) and info["counters"] == "none":
        return "the file was built with counters='none': its voxels have no attribute index"
    return ""


def _part_range(count: int) -> str:
    return f"it has parts 0..{count - 1}" if count else "it has no parts"


def _single_point(points: object, single: bool) -> Optional[Tuple[int, int, int]]:
    """The point of a one-point query as the caller gave it (a negative or
    huge coordinate, not the stand-in query_points puts in its place)."""
    if not single:
        return None
    x, y, z = (int(v) for v in np.asarray(points).reshape(-1)[:3])
    return (x, y, z)


class Reader:
    """An open, fully validated .svdag file.

    Make one with :func:`svdag.open` (or :func:`svdag.open_prefix` to feed a
    file as it arrives). A complete reader is immutable, and every query may
    run from many threads at once: the batched queries release the GIL.
    Use it as a context manager, or call :meth:`close`.

    Lifetimes: arrays returned by :meth:`attributes` and :meth:`voxel_attributes`
    may be zero-copy, read-only views of the reader's memory (the mapped file,
    the bytes it was opened from, or its decoded sections). Each such view
    keeps that memory alive by itself: it stays valid after :meth:`close` and
    after the reader is garbage-collected, and the file is unmapped when the
    reader and its last view are gone. Everything else returned is a fresh
    array owned by the caller.
    """

    def __init__(self, core: "_svdag.Reader", path: Optional[str] = None,
                 source: Optional[BytesLike] = None) -> None:
        self._core = core
        self._path = path
        self._source = source

    # ---- lifetime ----------------------------------------------------
    def close(self) -> None:
        """Releases this reader's hold on the file (views keep theirs)."""
        self._core.close()
        self._source = None

    @property
    def closed(self) -> bool:
        return self._core.closed

    def __enter__(self) -> "Reader":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        if self.closed:
            return "<svdag.Reader closed>"
        try:
            i = self.info
        except Exception:  # a streaming reader before its geometry info arrived
            return f"<svdag.Reader streaming, {self.available_levels} levels available>"
        where = f" {self._path!r}" if self._path else ""
        return (f"<svdag.Reader{where} depth={i['depth']} voxels={i['voxel_count']} "
                f"parts={i['part_count']} attributes={i['attribute_count']}>")

    # ---- description -------------------------------------------------
    @property
    def path(self) -> Optional[str]:
        """The file's path, or None when opened from bytes."""
        return self._path

    @property
    def info(self) -> FileInfo:
        """Header and geometry summary (:class:`svdag.records.FileInfo`):
        version, file_size, depth, level_count, counters ("per_node",
        "per_pointer", "none"), attribute_mode ("leaf", "lod"), voxel_count,
        attribute_count, origin, part_count, section_count,
        attribute_stream_count, required_features, complete."""
        return FileInfo._from(self._core.info())

    @property
    def depth(self) -> int:
        """The grid is 2**depth voxels per axis."""
        return int(self.info["depth"])

    @property
    def voxel_count(self) -> int:
        return int(self.info["voxel_count"])

    @property
    def part_count(self) -> int:
        return int(self.info["part_count"])

    @property
    def origin(self) -> Tuple[int, int, int]:
        """Index-space coordinate of grid voxel (0, 0, 0)."""
        return tuple(self.info["origin"])  # type: ignore[return-value]

    @property
    def metadata(self) -> Dict[str, str]:
        """Metadata entries, key to value."""
        return self._core.metadata()

    @property
    def sections(self) -> List[Section]:
        """The section directory (:class:`svdag.records.Section`): type,
        type_name, required, offset, stored_length, decoded_length, codec,
        param, checksum."""
        return [Section._from(d) for d in self._core.sections()]

    @property
    def levels(self) -> List[Level]:
        """Per geometry level (:class:`svdag.records.Level`): node_count,
        word_count, overflow_count, bytes."""
        return [Level._from(d) for d in self._core.levels()]

    @property
    def parts(self) -> List[Part]:
        """Per part (:class:`svdag.records.Part`): root_level, root (node
        word offset, leaf index, or 0xFFFFFFFF when empty), depth,
        voxel_count, attribute_base, attribute_count."""
        return [Part._from(d) for d in self._core.parts()]

    @property
    def attribute_streams(self) -> List[AttributeStream]:
        """Per attribute stream (:class:`svdag.records.AttributeStream`): stream, channel_count, dtype, semantic,
        element_count, element_size, zero_copy (stored raw, so
        :meth:`attributes` is a view), color_codec ("raw", "legacy-ib",
        "fixed-ia", "native"), stored_bytes, chunk_count, decodable."""
        return [AttributeStream._from(d) for d in self._core.attribute_streams()]

    @property
    def transform(self) -> np.ndarray:
        """The 4 x 4 index-to-world matrix (row-vector convention, translation
        in row 3) from ``svdag.transform``, else ``svdag.voxel_size``, else
        the identity (spec section 5.1)."""
        meta = self.metadata
        if "svdag.transform" in meta:
            return np.array([float(v) for v in meta["svdag.transform"].split()]).reshape(4, 4)
        m = np.eye(4)
        if "svdag.voxel_size" in meta:
            m[0, 0], m[1, 1], m[2, 2] = (float(v) for v in meta["svdag.voxel_size"].split())
        return m

    def index_to_world(self, coords: object) -> np.ndarray:
        """World positions (N x 3 float64) of the centres of grid voxels."""
        c = np.asarray(coords, dtype=np.float64).reshape(-1, 3) + np.asarray(self.origin, np.float64)
        m = self.transform
        return c @ m[:3, :3] + m[3, :3]

    def validate(self) -> None:
        """Re-runs every check (checksums included); raises the svdag.Error
        subclass of the first failure."""
        self._core.validate()

    # ---- streaming -----------------------------------------------------
    @property
    def streaming(self) -> bool:
        """Whether this reader came from :func:`open_prefix`."""
        return self._core.streaming

    @property
    def complete(self) -> bool:
        """Whether the whole file has arrived and validated."""
        return self._core.complete

    @property
    def available_levels(self) -> int:
        """Geometry levels (from the root) fully arrived: :meth:`node_at` at a
        level L needs L < available_levels; voxel queries need them all."""
        return self._core.available_levels

    def append(self, data: BytesLike) -> None:
        """Feeds the next bytes of the file to a streaming reader (they are
        copied); each section is validated as soon as it is complete, and a
        broken rule raises its :class:`svdag.Error` subclass. A failed reader
        stays failed. Waits for queries running in other threads."""
        self._core.append(bytes(memoryview(data).cast("B")))

    def finish(self) -> None:
        """Call when the input has ended: raises :class:`svdag.TruncatedError`
        unless the whole file arrived (or the error that failed the reader)."""
        self._core.finish()

    # ---- queries -----------------------------------------------------
    def node_at(self, points: object, level: int, part: int = 0) -> NodeQuery:
        """The octree nodes at ``level`` (0 = the part's root, part depth =
        the voxel) containing each point, as a :class:`svdag.records.NodeQuery`
        of arrays of N (scalars for one point):
        ``found`` (bool), ``file_level`` (the level section holding the node),
        ``offset`` (word offset, or leaf index on the leaf level),
        ``child_mask`` (8 bits; 1 for a voxel), ``attribute_index`` (LOD: the
        node's own; leaf files: its first voxel's; NO_INDEX when not found)
        and ``attribute_count`` (attributes in the subtree). Works on a
        streaming reader for levels that have arrived. Runs without the GIL."""
        level, part = _args.integer(level, "level"), _args.integer(part, "part")
        p, single = query_points(points)
        n = len(p)
        found = np.empty(n, dtype=np.uint8)
        where = np.empty((n, 3), dtype=np.uint32)
        index = np.empty(n, dtype=np.uint64)
        count = np.empty(n, dtype=np.uint64)
        offset = np.empty(n, dtype=np.uint64)
        try:
            self._core.node_at_into(part, level, p, found, where, index, count, offset)
        except Error as e:
            raise _in_context(e, f"node_at(level={level}, part={part})", self, part=part,
                              level=level, point=_single_point(points, single)) from None
        out = {"found": found.view(np.bool_), "file_level": where[:, 1],
               "offset": offset, "child_mask": where[:, 2].astype(np.uint8),
               "attribute_index": index, "attribute_count": count}
        if single:
            return NodeQuery(**{k: v[0].item() for k, v in out.items()})
        return NodeQuery(**out)


    def contains(self, points: object, part: int = 0) -> Union[bool, np.ndarray]:
        """Whether each voxel is set: a bool array of N for an N x 3 array of
        points, a bool for a single (x, y, z). Points outside the part's grid
        are False. Runs without the GIL; Morton-sorted points are faster."""
        part = _args.integer(part, "part")
        p, single = query_points(points)
        out = np.empty(len(p), dtype=np.uint8)
        try:
            self._core.contains_into(part, p, out)
        except Error as e:
            raise _in_context(e, f"contains(part={part})", self, part=part,
                              point=_single_point(points, single)) from None
        found = out.view(np.bool_)
        return bool(found[0]) if single else found

    def attribute_index(self, points: object, part: int = 0) -> Union[int, np.ndarray]:
        """Attribute index of each voxel (uint64), :data:`svdag.NO_INDEX`
        (2**64 - 1) where the voxel is empty. Leaf files: rank in Morton
        order; LOD files: pre-order index. Raises NoAttributesError for a
        file without counters. Runs without the GIL."""
        part = _args.integer(part, "part")
        p, single = query_points(points)
        out = np.empty(len(p), dtype=np.uint64)
        try:
            self._core.attribute_index_into(part, p, out)
        except Error as e:
            raise _in_context(e, f"attribute_index(part={part})", self, part=part,
                              point=_single_point(points, single)) from None
        return int(out[0]) if single else out

    def colors_at(self, points: object, level: Optional[int] = None, part: int = 0,
                  stream: int = 0, return_found: bool = False) -> Any:
        """The attribute (colour) of the node at ``level`` that contains each
        voxel: an N x channels array of the stream's dtype.

        ``level`` counts from the part's root (0, the whole grid) to the part
        depth (the voxel itself, the default). In LOD files each node's stored
        colour is returned; in leaf files the mean of the voxels below the node
        is computed, in the same way the LOD builder averages (sRGB 8-bit
        colours in linear light), which costs time proportional to the voxels
        below. Points in empty space get zeros; with ``return_found`` the
        result is ``(colors, found)`` with a bool array telling them apart.
        Runs without the GIL."""
        part, stream = _args.integer(part, "part"), _args.integer(stream, "stream")
        if level is not None:
            level = _args.integer(level, "level")
        call = f"colors_at(level={level}, part={part}, stream={stream})"
        if self.streaming and not self.complete:
            self._need_arrived(call, stream)
        stream_count = int(self.info["attribute_stream_count"])
        if stream >= stream_count:
            raise NoAttributesError(f"{call}: the file has no attribute stream {stream} "
                                    f"(it has {stream_count})")
        try:
            s = self._core.attribute_stream(stream)
        except Error as e:
            raise _in_context(e, call, self, part=part, level=level) from None
        parts = self.parts
        if part >= len(parts):
            raise _make(NotFoundError, f"{call}: the file has no part {part} "
                        f"({_part_range(len(parts))})", "", None)
        if level is None:
            level = int(parts[part]["depth"])
        if level < 0:
            raise InvalidArgumentError(f"{call}: level must be >= 0")
        p, single = query_points(points)
        dtype = np.dtype(_DTYPES[s["dtype"]])
        out = np.empty((len(p), int(s["channel_count"])), dtype=dtype)
        found = np.empty(len(p), dtype=np.uint8)
        try:
            self._core.attributes_at_into(part, stream, level, p, out.view(np.uint8).reshape(-1),
                                          found)
        except Error as e:
            raise _in_context(e, call, self, part=part, level=level,
                              point=_single_point(points, single)) from None
        f = found.view(np.bool_)
        if single:
            return (out[0], bool(f[0])) if return_found else out[0]
        return (out, f) if return_found else out

    def _need_arrived(self, call: str, stream: int) -> None:
        """On a prefix: raises NotAvailableError naming what has not arrived
        (the geometry info, the parts, or the attribute section). Only the
        stream asked for counts: a file's other streams may still be on
        their way."""
        arrived = self.available_levels
        try:
            info = self.info
        except Error:
            raise _make(NotAvailableError, f"{call}: the header and geometry info have not "
                        "arrived yet", "", None) from None
        if info.attribute_stream_count and stream < info.attribute_stream_count:
            try:
                self._core.stream_status(stream)
            except NotAvailableError:
                raise _make(NotAvailableError,
                            f"{call}: the attribute section (stream {stream}) has not arrived "
                            f"yet ({arrived} of {info.level_count} geometry levels have)",
                            "", None) from None
            except Error as e:  # a stream that arrived broken: its own rule and offset
                raise _in_context(e, call, self) from None

    # ---- enumeration ---------------------------------------------------
    def voxels(self, part: int = 0) -> np.ndarray:
        """All voxels of a part, N x 3 uint32 grid coordinates in Morton order
        (a new array). Runs without the GIL."""
        part = _args.integer(part, "part")
        n = int(self._part(part, f"voxels(part={part})")["voxel_count"])
        coords = np.empty((n, 3), dtype=np.uint32)
        try:
            self._core.voxels_into(part, coords, np.empty(0, dtype=np.uint64))
        except Error as e:
            raise _in_context(e, f"voxels(part={part})", self, part=part) from None
        return coords

    def voxels_with_index(self, part: int = 0) -> Tuple[np.ndarray, np.ndarray]:
        """(coords, attribute indices): the voxels of a part in Morton order
        and the uint64 attribute index of each (new arrays)."""
        part = _args.integer(part, "part")
        n = int(self._part(part, f"voxels_with_index(part={part})")["voxel_count"])
        coords = np.empty((n, 3), dtype=np.uint32)
        index = np.empty(n, dtype=np.uint64)
        try:
            self._core.voxels_into(part, coords, index)
        except Error as e:
            raise _in_context(e, f"voxels_with_index(part={part})", self, part=part) from None
        return coords, index

    def _part(self, part: int, call: str) -> "Part":
        """The part record, or NotFoundError naming the call and the parts
        there are."""
        try:
            parts = self.parts
        except Error as e:
            raise _in_context(e, call, self, part=part) from None
        if not 0 <= part < len(parts):
            raise _make(NotFoundError, f"{call}: the file has no part {part} "
                        f"({_part_range(len(parts))})", "", None)
        return parts[part]

    def reencode(self, destination: Optional[PathLike] = None, *, color_codec: str = "native",
                 max_error: float = 0.0, color_metric: str = "max",
                 target_bits_per_element: float = 0.0, bits_per_weight: int = 0,
                 chunk_elements: int = 0, chunk_zstd_level: int = 0, threads: int = 1,
                 streams: Optional[Sequence[int]] = None, zstd: bool = False,
                 zstd_level: int = 0, report: Optional[list] = None) -> Optional[bytes]:
        """Writes this file with its colour streams re-encoded: to
        ``destination`` (atomically; returns None) or, without one, as bytes.

        ``color_codec``: "raw", "legacy-ib", "fixed-ia" or "native";
        ``max_error``: the bound in normalised RGB distance (0: as exact as
        the codec can be) under ``color_metric`` ("max" per element, "rms"
        per block); ``target_bits_per_element`` > 0 searches the largest
        bound that stays at that size; ``bits_per_weight`` for fixed-ia;
        ``chunk_elements``/``chunk_zstd_level`` store independent chunks.
        ``streams`` picks streams (default: every one the codec accepts);
        ``zstd`` compresses the re-encoded sections when that is smaller.
        Geometry, metadata and other sections are copied unchanged. Runs
        without the GIL.

        No stream is stored much larger than its raw colours: legacy-ib and
        fixed-ia, which cannot hold every colour within every bound at that
        size, leave colours above the bound instead, and say so with a
        :class:`svdag.BoundMissedWarning`. ``report``, a list, receives one
        dict per re-encoded stream: ``stream``, ``codec``,
        ``element_count``, ``stored_bytes``, ``raw_bytes``, ``bound``,
        ``max_error``, ``rms_error`` and ``over_bound`` (the colours above
        the bound), measured on the decoded colours."""
        return _reencode(self, destination, color_codec, max_error, color_metric,
                         target_bits_per_element, bits_per_weight, chunk_elements,
                         chunk_zstd_level, threads, streams, zstd, zstd_level, report)

    def attributes(self, stream: int = 0) -> np.ndarray:
        """The whole attribute stream, element_count x channel_count, in
        attribute-index order, read-only.

        Zero copy when the stream is stored raw (``attribute_streams[s]
        ["zero_copy"]``): the array is a view of the reader's memory and
        keeps it alive (see the class docs). Coded (compressed) streams are
        decoded into a new array."""
        stream = _args.integer(stream, "stream")
        try:
            return self._core.attributes(stream)
        except Error as e:
            raise _in_context(e, f"attributes(stream={stream})", self) from None

    def voxel_attributes(self, part: int = 0, stream: int = 0) -> np.ndarray:
        """The attribute of each voxel of :meth:`voxels` (same order).

        In leaf files the voxels' attributes are the part's contiguous range
        of the stream, so this is a zero-copy slice of :meth:`attributes`
        when that is a view; in LOD files they are gathered (a copy)."""
        part, stream = _args.integer(part, "part"), _args.integer(stream, "stream")
        p = self._part(part, f"voxel_attributes(part={part}, stream={stream})")
        data = self.attributes(stream)
        if self.info["attribute_mode"] == "leaf":
            base = int(p["attribute_base"])
            return data[base:base + int(p["voxel_count"])]
        _, index = self.voxels_with_index(part)
        return data[index.astype(np.intp)]


_COLOR_CODECS = {"raw": 0, "legacy-ib": 1, "fixed-ia": 2, "native": 3}
_COLOR_METRICS = {"max": 0, "rms": 1}


def _color_choice(table: Dict[str, int], value: str, what: str) -> int:
    try:
        return table[value]
    except KeyError:
        raise InvalidArgumentError(
            f"{what} must be one of {', '.join(repr(k) for k in table)}, not {value!r}") from None


def _reencode(reader: "Reader", destination: Optional[PathLike], color_codec: str,
              max_error: float, color_metric: str, target_bits_per_element: float,
              bits_per_weight: int, chunk_elements: int, chunk_zstd_level: int, threads: int,
              streams: Optional[Sequence[int]], zstd: bool, zstd_level: int,
              report: Optional[list] = None) -> Optional[bytes]:
    mask = 0
    for s in streams or ():
        if not 0 <= s < 64:
            raise InvalidArgumentError("stream indices are 0..63")
        mask |= 1 << s
    data, achieved = reader._core.reencode(
        None if destination is None else os.fspath(destination),
        _color_choice(_COLOR_CODECS, color_codec, "color_codec"),
        _color_choice(_COLOR_METRICS, color_metric, "color_metric"), float(max_error),
        float(target_bits_per_element), int(bits_per_weight), int(chunk_elements),
        int(chunk_zstd_level), int(threads), mask, bool(zstd), int(zstd_level))
    for r in achieved:
        if r["over_bound"]:
            warnings.warn(BoundMissedWarning(
                "stream %d: %d of %d colours are above the bound %.4f (largest error %.4f): %s "
                "cannot store them closer within the raw colours' size; color_codec='native' "
                "or 'raw' meets any bound" % (r["stream"], r["over_bound"], r["element_count"],
                                              r["bound"], r["max_error"], r["codec"])),
                stacklevel=3)
    if report is not None:
        report.extend(achieved)
    return data


_LIMITS = ("max_file_size", "max_decoded_section", "max_total_memory", "max_depth",
           "max_sections", "max_parts", "max_metadata_entries", "max_expansion")
_U32_LIMITS = ("max_depth", "max_sections", "max_parts", "max_metadata_entries",
               "max_expansion")


def _limits(kwargs: Dict[str, Any]) -> Dict[str, int]:
    unknown = set(kwargs) - set(_LIMITS)
    if unknown:
        raise TypeError(f"unknown option(s): {', '.join(sorted(unknown))}; the limits are "
                        f"{', '.join(_LIMITS)}")
    out = {}
    for k in _LIMITS:
        v = kwargs.get(k, 0)
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise TypeError(f"{k} must be an int (bytes or a count), not {type(v).__name__}")
        v = int(v)
        top = 0xFFFFFFFF if k in _U32_LIMITS else 0xFFFFFFFFFFFFFFFF
        if v < 0 or v > top:
            raise ValueError(f"{k} must be in 0..{top}, got {v}")
        out[k] = v
    return out


def _never_changes(source: Any) -> bool:
    """Whether the memory of a bytes-like source cannot change while the
    reader lives, so that it may be read in place: ``bytes`` (immutable), a
    memoryview of bytes, or a read-only ``mmap`` (its owner vouches for the
    file, as with ``mmap=True``). A read-only view of something writable (a
    memoryview made ``toreadonly()``, a numpy view with ``writeable`` off) is
    not: its base can still change."""
    if isinstance(source, bytes):
        return True
    if isinstance(source, memoryview):
        return isinstance(source.obj, bytes)
    return isinstance(source, mmap_module.mmap)


def open(source: Union[PathLike, BytesLike], *, mmap: bool = False, skip_checksums: bool = False,
         decode_optional_at_open: bool = False, **limits: int) -> Reader:
    """Opens and validates a .svdag file.

    ``source`` is a path or a bytes-like object. A path is read into memory
    the reader owns, so that nothing done to the file afterwards
    (truncation, rewriting, deletion) affects the reader; ``mmap=True`` maps
    it instead (zero-copy, for files nobody truncates or rewrites in place
    while they are open: a change in place can crash the process, replacing
    the file by rename is safe). A ``bytes`` object (or a memoryview of one,
    or a read-only ``mmap.mmap``) is read in place while the reader or a view
    of it lives; every other buffer (``bytearray``, numpy arrays, read-only
    views of writable memory) is copied first, since the reader must not see
    its validated bytes change. ``skip_checksums`` skips section checksums
    (the structure is still checked; :meth:`Reader.validate` checks them
    later).

    The attribute streams are decoded on first use (their checksums are
    verified at open): a problem in one is raised by the first call that
    needs it (:meth:`Reader.colors_at`, :meth:`Reader.attributes`, ...) and
    every later one, or by :meth:`Reader.validate`;
    ``decode_optional_at_open=True`` decodes and checks them here instead.

    Limits bound what a hostile file can make the reader allocate, 0 or
    absent taking libsvdag's defaults: ``max_file_size``,
    ``max_decoded_section``, ``max_total_memory`` (bytes; default 64 GiB),
    ``max_expansion`` (decoded bytes per byte of file; default 1024, with a
    floor of 64 MiB; 0xFFFFFFFF leaves ``max_total_memory`` alone as the
    bound), ``max_depth``, ``max_sections``, ``max_parts``,
    ``max_metadata_entries`` (the limit fields of ``svdag_read_options``).

    Raises the :class:`svdag.Error` subclass of the C result on failure
    (e.g. :class:`svdag.ChecksumError` with ``rule`` and ``offset``,
    :class:`svdag.LimitExceededError` for a file that would decode to more
    than the limits allow)."""
    lim = _limits(limits)
    if isinstance(source, (bytes, bytearray, memoryview, np.ndarray, mmap_module.mmap)):
        core = _svdag.Reader.open_buffer(source, _never_changes(source), bool(skip_checksums),
                                         bool(decode_optional_at_open), **lim)
        return Reader(core, None, source)
    if not isinstance(source, (str, os.PathLike)):
        raise TypeError("svdag.open takes a path (str or os.PathLike) or a bytes-like "
                        f"object, not {type(source).__name__}")
    path = os.fspath(source)
    core = _svdag.Reader.open_file(path, bool(mmap), bool(skip_checksums),
                                   bool(decode_optional_at_open), **lim)
    return Reader(core, path)


def open_prefix(*, skip_checksums: bool = False, decode_optional_at_open: bool = False,
                **limits: int) -> Reader:
    """A streaming reader that starts with no bytes: feed it the file from
    its start with :meth:`Reader.append` as the bytes arrive, query it down
    to :attr:`Reader.available_levels` meanwhile, and call
    :meth:`Reader.finish` at the end of the input. Once every byte has
    arrived it equals a reader from :func:`open`. Options as in :func:`open`."""
    return Reader(_svdag.Reader.open_prefix(bool(skip_checksums), bool(decode_optional_at_open),
                                            **_limits(limits)))


def validate(source: Union[PathLike, BytesLike], **limits: int) -> None:
    """Fully validates a file, every section decoded; returns None or
    raises the svdag.Error subclass of the first broken rule (its ``rule``
    and ``offset`` say which and where)."""
    with open(source, decode_optional_at_open=True, **limits):
        pass


def info(source: Union[PathLike, BytesLike]) -> FileSummary:
    """The summary of :attr:`Reader.info` plus metadata, parts and
    attribute streams (:class:`svdag.records.FileSummary`)."""
    with open(source) as r:
        return FileSummary(**r.info, metadata=r.metadata, parts=r.parts,
                           attribute_streams=r.attribute_streams)


def reencode(source: Union[PathLike, BytesLike], destination: Optional[PathLike] = None,
             **options: Any) -> Optional[bytes]:
    """Re-encodes the colour streams of a file (see :meth:`Reader.reencode`
    for the options): written to ``destination``, or returned as bytes."""
    with open(source) as r:
        return r.reencode(destination, **options)
