"""Type checks of public arguments: a wrong type raises
:class:`svdag.errors.ArgumentTypeError` (a ``TypeError``) naming the type
expected, before anything reaches the extension."""

from __future__ import annotations

import operator
from typing import Any

from .errors import ArgumentTypeError


def integer(value: Any, what: str) -> int:
    """An int (or numpy integer); bools and floats are refused."""
    if isinstance(value, bool):
        raise ArgumentTypeError(f"{what} must be an int, not bool")
    try:
        return operator.index(value)
    except TypeError:
        raise ArgumentTypeError(f"{what} must be an int, not {type(value).__name__}") from None


def text(value: Any, what: str) -> str:
    if not isinstance(value, str):
        raise ArgumentTypeError(f"{what} must be a str, not {type(value).__name__}")
    return value


def instance(value: Any, cls: type, what: str, expected: str) -> Any:
    if not isinstance(value, cls):
        raise ArgumentTypeError(f"{what} must be {expected}, not {type(value).__name__}")
    return value
