"""Exceptions of the svdag package, one class per libsvdag result code.

Every failure of a libsvdag call raises the subclass of :class:`Error` that
belongs to its ``svdag_result`` (see ``svdag.h``): a checksum mismatch raises
:class:`ChecksumError`, a truncated file :class:`TruncatedError`, and so on.
Each exception carries

* ``result``: the C result code (an :class:`Result`),
* ``rule``: the id of the spec rule the file breaks (``"CONT-011"``), or
  ``""`` when the failure is not a format violation,
* ``offset``: the byte offset in the file of the offending item, or ``None``,
* ``message``: libsvdag's explanation.

Some classes also derive from the matching built-in exception
(``ValueError``, ``MemoryError``, ``OSError``, ``LookupError``), so generic
handlers keep working.

The converters (``svdag_openvdb.h`` and the others) return the same
``svdag_result`` codes, so their failures raise the same classes: a file
that is not a VDB raises :class:`MalformedError`, a missing grid
:class:`NotFoundError`, a grid of the wrong type for its role
:class:`InvalidArgumentError`, a conversion above its memory limit
:class:`LimitExceededError`.
"""

from __future__ import annotations

import enum
from typing import Dict, Optional, Tuple, Type


class Result(enum.IntEnum):
    """The ``svdag_result`` codes of ``svdag.h``; values are stable."""

    OK = 0
    INVALID_ARGUMENT = 1
    OUT_OF_MEMORY = 2
    IO = 3
    NOT_SVDAG = 4
    TRANSFER_DAMAGE = 5
    UNSUPPORTED_VERSION = 6
    UNSUPPORTED_FEATURE = 7
    UNKNOWN_REQUIRED_SECTION = 8
    TRUNCATED = 9
    CHECKSUM = 10
    OUT_OF_BOUNDS = 11
    LIMIT_EXCEEDED = 12
    MALFORMED = 13
    BAD_POINTER = 14
    EMPTY_NODE = 15
    COUNTER_MISMATCH = 16
    CODEC = 17
    UNSUPPORTED_CODEC = 18
    NOT_AVAILABLE = 19
    NOT_FOUND = 20
    METADATA = 21
    NO_ATTRIBUTES = 22


class Error(Exception):
    """Base of every svdag exception.

    Attributes: ``result`` (:class:`Result`), ``rule`` (spec rule id or
    ``""``), ``offset`` (byte offset in the file or ``None``), ``message``;
    for a failed query or builder call also ``call``, ``point`` and ``row``
    (``None`` where they do not apply).
    """

    result: Result = Result.OK
    rule: str = ""
    offset: Optional[int] = None
    message: str = ""
    #: The call that failed, e.g. ``"colors_at(level=2, part=0, stream=0)"``
    #: (None when the error did not come from a query or a builder call).
    call: Optional[str] = None
    #: The point (x, y, z) of a one-point query that failed, as given.
    point: Optional[Tuple[int, int, int]] = None
    #: The row of a batch (N x 3 points or coordinates) that caused it.
    row: Optional[int] = None

    def __str__(self) -> str:
        text = self.message or super().__str__()
        where = []
        if self.rule:
            where.append(self.rule)
        if self.offset is not None:
            where.append(f"offset {self.offset}")
        return f"{text} [{', '.join(where)}]" if where else text


class InvalidArgumentError(Error, ValueError):
    """The caller passed something unusable (SVDAG_ERR_INVALID_ARGUMENT)."""


class ArgumentTypeError(InvalidArgumentError, TypeError):
    """An argument of the wrong type; the message names the type expected."""


class OutOfMemoryError(Error, MemoryError):
    """An allocation failed (SVDAG_ERR_OUT_OF_MEMORY)."""


class InputOutputError(Error, OSError):
    """Opening, reading, writing or renaming a file failed (SVDAG_ERR_IO)."""


class NotSvdagError(Error):
    """The identifier does not match: not an svdag file (SVDAG_ERR_NOT_SVDAG)."""


class TransferDamageError(Error):
    """The identifier was mangled by a text-mode transfer (SVDAG_ERR_TRANSFER_DAMAGE)."""


class UnsupportedVersionError(Error):
    """Unknown major version (SVDAG_ERR_UNSUPPORTED_VERSION)."""


class UnsupportedFeatureError(Error):
    """A required feature bit is not understood (SVDAG_ERR_UNSUPPORTED_FEATURE)."""


class UnknownRequiredSectionError(Error):
    """A section flagged required has an unknown type (SVDAG_ERR_UNKNOWN_REQUIRED_SECTION)."""


class TruncatedError(Error):
    """The data ends before the file does (SVDAG_ERR_TRUNCATED)."""


class ChecksumError(Error):
    """A header, directory or section checksum does not match (SVDAG_ERR_CHECKSUM)."""


class OutOfBoundsError(Error):
    """An offset or length lies outside its container (SVDAG_ERR_OUT_OF_BOUNDS)."""


class LimitExceededError(Error):
    """A size is above a caller or spec limit (SVDAG_ERR_LIMIT_EXCEEDED)."""


class MalformedError(Error):
    """The structure violates the spec (SVDAG_ERR_MALFORMED)."""


class BadPointerError(Error):
    """A child pointer does not land on a node start (SVDAG_ERR_BAD_POINTER)."""


class EmptyNodeError(Error):
    """A node has a zero child mask or leaf mask (SVDAG_ERR_EMPTY_NODE)."""


class CounterMismatchError(Error):
    """Counters disagree with the subtrees (SVDAG_ERR_COUNTER_MISMATCH)."""


class CodecError(Error):
    """A compressed section failed to decode (SVDAG_ERR_CODEC)."""


class UnsupportedCodecError(Error):
    """A section uses a codec this build cannot decode (SVDAG_ERR_UNSUPPORTED_CODEC)."""


class NotAvailableError(Error):
    """Streaming: that depth has not arrived yet (SVDAG_ERR_NOT_AVAILABLE)."""


class NotFoundError(Error, LookupError):
    """No such voxel, part, section or key (SVDAG_ERR_NOT_FOUND)."""


class MetadataError(Error):
    """The metadata section or an entry is malformed (SVDAG_ERR_METADATA)."""


class NoAttributesError(Error):
    """The file has no counters or no attribute data (SVDAG_ERR_NO_ATTRIBUTES)."""


#: The class raised for each result code.
ERROR_CLASSES: Dict[Result, Type[Error]] = {
    Result.INVALID_ARGUMENT: InvalidArgumentError,
    Result.OUT_OF_MEMORY: OutOfMemoryError,
    Result.IO: InputOutputError,
    Result.NOT_SVDAG: NotSvdagError,
    Result.TRANSFER_DAMAGE: TransferDamageError,
    Result.UNSUPPORTED_VERSION: UnsupportedVersionError,
    Result.UNSUPPORTED_FEATURE: UnsupportedFeatureError,
    Result.UNKNOWN_REQUIRED_SECTION: UnknownRequiredSectionError,
    Result.TRUNCATED: TruncatedError,
    Result.CHECKSUM: ChecksumError,
    Result.OUT_OF_BOUNDS: OutOfBoundsError,
    Result.LIMIT_EXCEEDED: LimitExceededError,
    Result.MALFORMED: MalformedError,
    Result.BAD_POINTER: BadPointerError,
    Result.EMPTY_NODE: EmptyNodeError,
    Result.COUNTER_MISMATCH: CounterMismatchError,
    Result.CODEC: CodecError,
    Result.UNSUPPORTED_CODEC: UnsupportedCodecError,
    Result.NOT_AVAILABLE: NotAvailableError,
    Result.NOT_FOUND: NotFoundError,
    Result.METADATA: MetadataError,
    Result.NO_ATTRIBUTES: NoAttributesError,
}
for _result, _cls in ERROR_CLASSES.items():
    _cls.result = _result


def _make(cls: Type[Error], message: str, rule: str, offset: Optional[int]) -> Error:
    # One positional argument only: OSError subclasses would read more as
    # (errno, strerror, filename).
    exc = cls(message)
    exc.message = message
    exc.rule = rule
    exc.offset = offset
    return exc


def _from_result(code: int, rule: str, offset: Optional[int], message: str) -> Error:
    """The exception for a libsvdag result (called by the extension)."""
    try:
        result = Result(code)
    except ValueError:
        exc = _make(Error, message, rule, offset)
        exc.result = code  # type: ignore[assignment]  # a code newer than this file
        return exc
    exc = _make(ERROR_CLASSES.get(result, Error), message, rule, offset)
    exc.result = result
    return exc


class BoundMissedWarning(UserWarning):
    """A colour encoder left colours above the requested bound to stay within
    the raw colours' size (legacy-ib and fixed-ia; spec [CSTR-006])."""


__all__ = ["Result", "Error", "ERROR_CLASSES", "BoundMissedWarning", "ArgumentTypeError"] + [
    cls.__name__ for cls in ERROR_CLASSES.values()
]
