"""Checks of single values, shared by the loader and the schema's copy-with methods.

Each names the key and the value it refuses and says what would be valid.

Examples
--------
>>> number("plant", "J", 3)
3.0
>>> number("plant", "J", 10**400)
Traceback (most recent call last):
...
symdesign.errors.ParameterError: plant.J = 1000000000...0000 (an integer of 401 digits) is too large ...
"""

from __future__ import annotations

import math
from typing import Any

from symdesign.errors import ConfigError, ParameterError

__all__ = ["number", "choice", "positive", "shown"]


def shown(value: Any) -> str:
    """``repr(value)``, shortened for a one-line message (huge integers, long strings)."""
    text = repr(value)
    if isinstance(value, int) and not isinstance(value, bool) and len(text) > 24:
        return f"{text[:10]}...{text[-4:]} (an integer of {len(text.lstrip('-'))} digits)"
    return text if len(text) <= 80 else text[:60] + "..." + text[-8:]


def number(table: str, key: str, value: Any) -> float:
    """``value`` as a finite float, or :class:`ConfigError` / :class:`ParameterError`."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{table}.{key} = {shown(value)} is not a number")
    try:
        v = float(value)
    except OverflowError:
        raise ParameterError(f"{table}.{key} = {shown(value)} is too large for a float; give a "
                             "number below 1.8e308") from None
    if not math.isfinite(v):
        raise ParameterError(f"{table}.{key} = {shown(value)} is not finite; give a finite number")
    return v


def choice(table: str, key: str, value: Any, valid: tuple[str, ...]) -> str:
    """``value`` if it is one of ``valid``, else :class:`ConfigError` listing them."""
    if not isinstance(value, str) or value not in valid:
        raise ConfigError(f"{table}.{key} = {shown(value)} is not valid; choose one of "
                          + ", ".join(repr(v) for v in valid))
    return value


def positive(table: str, key: str, value: Any, what: str = "") -> float:
    """``value`` as a float > 0, or the error naming it (``what`` is appended to the message)."""
    v = number(table, key, value)
    if v <= 0:
        raise ParameterError(f"{table}.{key} = {shown(value)} must be > 0{what}")
    return v
