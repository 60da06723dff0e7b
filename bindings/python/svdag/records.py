"""Typed records returned by the svdag package.

Each is a frozen dataclass whose fields are attributes (``r.info.depth``)
and which also reads as a read-only mapping (``r.info["depth"]``,
``dict(r.info)``, ``"depth" in r.info``), so code written against the dicts
of earlier releases keeps working. :meth:`Record.to_dict` gives a plain dict
(e.g. for ``json.dumps``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, Dict, Iterator, List, Optional, Tuple, Type, TypeVar

R = TypeVar("R", bound="Record")


class Record(Mapping):  # type: ignore[type-arg]
    """Base of the records: a dataclass that reads as a mapping of its fields."""

    __slots__ = ()

    def __getitem__(self, key: str) -> Any:
        if key in self.__dataclass_fields__:  # type: ignore[attr-defined]
            return getattr(self, key)
        raise KeyError(key)

    def __iter__(self) -> Iterator[str]:
        return iter(self.__dataclass_fields__)  # type: ignore[attr-defined]

    def __len__(self) -> int:
        return len(self.__dataclass_fields__)  # type: ignore[attr-defined]

    def to_dict(self) -> Dict[str, Any]:
        """The fields as a plain dict (nested records converted too)."""
        return {k: _plain(getattr(self, k)) for k in self}

    @classmethod
    def _from(cls: Type[R], values: Mapping) -> R:  # type: ignore[type-arg]
        return cls(**values)


def _plain(value: Any) -> Any:
    if isinstance(value, Record):
        return value.to_dict()
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


_record = dataclasses.dataclass(frozen=True)


@_record
class FileInfo(Record):
    """:attr:`svdag.Reader.info`: the header and geometry summary."""

    version: str
    file_size: int
    depth: int
    level_count: int
    #: "per_node", "per_pointer" or "none".
    counters: str
    #: "leaf" (attributes per voxel) or "lod" (per node).
    attribute_mode: str
    voxel_count: int
    attribute_count: int
    origin: Tuple[int, int, int]
    part_count: int
    section_count: int
    attribute_stream_count: int
    required_features: int
    complete: bool


@_record
class Section(Record):
    """One entry of :attr:`svdag.Reader.sections` (the section directory)."""

    type: int
    type_name: str
    required: bool
    offset: int
    stored_length: int
    decoded_length: int
    codec: str
    param: int
    checksum: int


@_record
class Level(Record):
    """One geometry level of :attr:`svdag.Reader.levels`."""

    node_count: int
    word_count: int
    overflow_count: int
    bytes: int


@_record
class Part(Record):
    """One part of :attr:`svdag.Reader.parts`. ``root`` is the root's word
    offset (its leaf index for a one-level part, 0xFFFFFFFF when empty)."""

    root_level: int
    root: int
    depth: int
    voxel_count: int
    attribute_base: int
    attribute_count: int


@_record
class AttributeStream(Record):
    """One stream of :attr:`svdag.Reader.attribute_streams`. ``zero_copy``:
    stored raw, so :meth:`svdag.Reader.attributes` is a view; ``color_codec``:
    "raw", "legacy-ib", "fixed-ia" or "native"."""

    stream: int
    channel_count: int
    dtype: str
    semantic: str
    element_count: int
    element_size: int
    zero_copy: bool
    color_codec: str
    stored_bytes: int
    chunk_count: int
    decodable: bool


@_record
class FileSummary(FileInfo):
    """:func:`svdag.info`: :class:`FileInfo` plus metadata, parts and streams."""

    metadata: Dict[str, str]
    parts: List[Part]
    attribute_streams: List[AttributeStream]


@dataclasses.dataclass(frozen=True, eq=False)
class NodeQuery(Record):
    """:meth:`svdag.Reader.node_at`: one array of N per field (or scalars
    for a single point). ``offset`` is the node's word offset (its leaf
    index on the leaf level); ``attribute_index`` is :data:`svdag.NO_INDEX`
    where nothing was found."""

    found: Any
    file_level: Any
    offset: Any
    child_mask: Any
    attribute_index: Any
    attribute_count: Any


@_record
class BuildStats(Record):
    """:attr:`svdag.Builder.stats`: what the finished builder holds."""

    voxel_count: int
    input_count: int
    attribute_count: int
    depth: int
    level_count: int
    nodes_per_level: List[int]
    dag_bytes: int
    counter_overflow_count: int
    tree_nodes: int


@_record
class ConvertStats(Record):
    """What :func:`svdag.from_openvdb` and :func:`svdag.to_openvdb` converted.
    ``attribute``: "color", "scalar", "vectors" or "none";
    ``dropped_count``: grids, value kinds and point attributes not converted
    (each also reported as a warning); ``tile_count``: OpenVDB tiles
    written for full subtrees."""

    voxel_count: int
    active_voxel_count: int
    depth: int
    origin: Tuple[int, int, int]
    attribute: str
    grid_count: int
    dropped_count: int
    tile_count: int
    read_seconds: float
    total_seconds: float


@_record
class GridInfo(Record):
    """One grid of :func:`svdag.list_grids` (a descriptor, not voxels).
    ``active_voxel_count`` is None when the file does not say;
    ``transform`` is 4 x 4 rows."""

    index: int
    index_in_name: int
    name: str
    type: str
    value_type: str
    grid_class: str
    can_be_color: bool
    can_be_scalar: bool
    active_voxel_count: Optional[int]
    bbox_min: Tuple[int, int, int]
    bbox_max: Tuple[int, int, int]
    transform_is_linear: bool
    voxel_size: Tuple[float, float, float]
    transform: Any
    codec: str
    point_count: Optional[int]


__all__ = ["Record", "FileInfo", "FileSummary", "Section", "Level", "Part", "AttributeStream",
           "NodeQuery", "BuildStats", "ConvertStats", "GridInfo"]
