"""Formats of string parameters that hold more than a choice: stage sets and rows of numbers.

A :class:`~ftc_fmu.core.ports.Parameter` with ``format=`` checks (and canonicalises) its text
through the format at set time, in the Python block and, identically, in the native FMU's runtime
(``ftc_fmu/backends/native/runtime/ftc_strings.c``), so both accept the same texts and refuse the others
with the same message.

* :class:`StageSet`: names joined by ``+``, at most one per group, in any order, stored in
  canonical order (``"bias+loe"`` -> ``"loe+bias"``); some names stand alone.
* :class:`NumberRows`: rows of decimal numbers, ``"-1 1; 2 -2"`` (numbers separated by spaces or
  commas, rows by ``;``), with a size limit and an optional check written as a kernel over the
  parsed numbers (``ops.require``), e.g. "rows sum to zero". Kernels read the numbers with
  ``ops.numbers(self.parameter)``: ``.rows``, ``.columns``, ``.cell(i, j)`` (0 outside).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, FrozenSet, Optional, Tuple

from .errors import ParameterError, shown
from .numbers import Numbers, split_rows
from .ops import FLOAT_OPS, KernelRequirementError


@dataclass(frozen=True)
class StageSet:
    """Names joined by ``+``: at most one of each group, stand-alone names alone, aliases.

    Parameters
    ----------
    groups : tuple of tuple of str
        Exclusive groups in canonical order; a text names at most one member of each.
    solo : tuple of str
        Names that stand alone (besides ``"none"``).
    aliases : tuple of (str, str)
        Spellings replaced before parsing, e.g. ``("loe_bias", "loe+bias")``.
    """

    groups: Tuple[Tuple[str, ...], ...]
    solo: Tuple[str, ...] = ()
    aliases: Tuple[Tuple[str, str], ...] = ()

    @property
    def allowed(self) -> str:
        """What the refusal messages say is allowed."""
        known = [n for g in self.groups for n in g]
        return (f"'none', {', '.join(repr(s) for s in self.solo)}, or one or more of "
                f"{', '.join(repr(n) for n in known)} joined by '+'")

    def canonical(self, text: str, where: str) -> str:
        """``text`` in canonical order; raises :class:`ParameterError` naming ``where``."""
        stripped = text.strip()
        text = dict(self.aliases).get(stripped, stripped)
        names = [n.strip() for n in text.split("+")]
        problem = f"parameter {where} = {shown(text)} is not allowed: "
        if names == ["none"] or (len(names) == 1 and names[0] in self.solo):
            return names[0]
        known = [n for g in self.groups for n in g]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ParameterError(problem + f"{repeated[0]!r} appears twice; expected {self.allowed}")
        unknown = [n for n in names if n not in known]
        if unknown:
            extra = (" (stand-alone effects cannot be combined)"
                     if any(n in self.solo or n == "none" for n in unknown) else "")
            raise ParameterError(problem + f"unknown or misplaced effect {unknown[0]!r}{extra}; "
                                 f"expected {self.allowed}")
        for group in self.groups:
            chosen = [n for n in names if n in group]
            if len(chosen) > 1:
                raise ParameterError(problem + f"{' and '.join(repr(c) for c in chosen)} exclude each other; "
                                     f"expected {self.allowed}")
        order = {name: k for k, group in enumerate(self.groups) for name in group}
        return "+".join(sorted(names, key=order.__getitem__))

    def stages(self, canonical: str) -> FrozenSet[str]:
        """The names of a canonical text (empty for ``none``)."""
        canonical = dict(self.aliases).get(canonical, canonical)
        return frozenset() if canonical == "none" else frozenset(canonical.split("+"))


@dataclass(frozen=True)
class NumberRows:
    """Rows of numbers in a string parameter.

    Parameters
    ----------
    what : str
        What the text is, for messages: "a generator matrix 'q11 q12; q21 q22'".
    max_rows, max_columns : int
        Size limits (the native FMU stores at most this many numbers).
    max_length : int
        Longest accepted text (characters).
    check : callable, optional
        A kernel ``check(ops, numbers)`` calling ``ops.require(condition, template, *values)``
        for what the numbers must satisfy; its message follows "expected <what> ".
    """

    what: str
    max_rows: int
    max_columns: int
    max_length: int = 255
    check: Optional[Callable[[Any, Numbers], None]] = field(default=None, compare=False)

    def problem(self, text: str, where: str) -> str:
        """The start of every refusal: ``parameter <where> = '<text>' is not allowed: expected <what> ``."""
        return f"parameter {where} = {shown(text)} is not allowed: expected {self.what} "

    def canonical(self, text: str, where: str) -> str:
        """``text`` itself once accepted; raises :class:`ParameterError` naming ``where``."""
        problem = self.problem(text, where)
        if len(text) > self.max_length:
            raise ParameterError(problem + f"of at most {self.max_length} characters")
        rows = split_rows(text)
        if rows is None:
            raise ParameterError(problem + "of numbers (rows separated by ';')")
        if not 1 <= len(rows) <= self.max_rows:
            raise ParameterError(problem + f"with 1 to {self.max_rows} rows; it has {len(rows)}")
        if not all(math.isfinite(v) for row in rows for v in row):
            raise ParameterError(problem + "of finite numbers")
        lengths = {len(r) for r in rows}
        if len(lengths) > 1:
            raise ParameterError(problem + f"with rows of equal length; row lengths are {[len(r) for r in rows]}")
        if max(lengths) > self.max_columns:
            raise ParameterError(problem + f"with at most {self.max_columns} numbers per row")
        if self.check is not None:
            try:
                self.check(FLOAT_OPS, Numbers(rows))
            except KernelRequirementError as exc:
                raise ParameterError(problem + str(exc)) from None
        return text
