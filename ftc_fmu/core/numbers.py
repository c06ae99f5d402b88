"""Rows of decimal numbers in a text, ``"-1 1; 2 -2"``: what both backends parse.

Numbers are separated by spaces or commas, rows by ``;``. :func:`parse_numbers` gives the
:class:`Numbers` of a text a parameter's format (:class:`~ftc_fmu.core.formats.NumberRows`) has
accepted; kernels read them with ``ops.numbers(self.parameter)`` (``.rows``, ``.columns``,
``.cell(i, j)``, 0 outside), as the native runtime does (``runtime/ftc_format.c``).
"""

from __future__ import annotations

import functools
import re
from typing import Optional, Tuple

#: One number as both backends read it: a decimal with optional exponent (no inf/nan, no '_').
NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
_SEPARATORS = re.compile(r"[ \t\n\r\f\v,]+")


class Numbers:
    """Parsed rows of numbers: ``rows``, ``columns`` (every row has as many) and ``cell(i, j)``."""

    __slots__ = ("values", "rows", "columns")

    def __init__(self, values: Tuple[Tuple[float, ...], ...]) -> None:
        self.values = values
        self.rows = len(values)
        self.columns = len(values[0]) if values else 0

    def cell(self, i: int, j: int) -> float:
        """Row ``i``, column ``j`` (0-based); 0.0 outside the parsed rows and columns."""
        i, j = int(i), int(j)
        if 0 <= i < self.rows and 0 <= j < self.columns:
            return self.values[i][j]
        return 0.0

    def __repr__(self) -> str:
        return f"Numbers({self.values!r})"


def split_rows(text: str) -> Optional[Tuple[Tuple[float, ...], ...]]:
    """The rows of numbers of ``text``; None if a field is not a number (empty rows are skipped)."""
    rows = []
    for chunk in text.split(";"):
        fields = [f for f in _SEPARATORS.split(chunk) if f]
        if not fields:
            continue
        if not all(NUMBER.match(f) for f in fields):
            return None
        rows.append(tuple(float(f) for f in fields))
    return tuple(rows)


@functools.lru_cache(maxsize=256)
def parse_numbers(text: str) -> Numbers:
    """The numbers of an already accepted text (cached: kernels call this every step)."""
    rows = split_rows(text)
    return Numbers(rows or ())
