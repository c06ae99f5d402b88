"""Declarations of a block's parameters, inputs, outputs and internal states.

A declaration carries everything an FMU needs to describe a variable (name, type, unit, meaning,
valid range) and nothing about FMI itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional, Tuple

from .errors import InputValueError, ParameterError, shown

#: The value types a port may carry; they map one-to-one onto FMI Real/Integer/Boolean/String.
PORT_TYPES = (float, int, bool, str)


def _type_name(kind: type) -> str:
    return {float: "Real", int: "Integer", bool: "Boolean", str: "String"}[kind]


@dataclass(frozen=True)
class Parameter:
    """A block parameter.

    Parameters
    ----------
    name : str
        snake_case name, unique within the block.
    default : float | int | bool | str
        Value used when none is given.
    unit : str
        SI unit ("" for dimensionless, "1" also accepted).
    description : str
        What the parameter means.
    min, max : float, optional
        Inclusive valid range (numeric parameters only). ``None`` means unbounded.
    kind : type
        ``float``, ``int``, ``bool`` or ``str``; inferred from ``default`` when omitted.
    tunable : bool
        ``True`` if it may be changed during a run (FMI variability ``tunable``), else ``fixed``.
    choices : tuple, optional
        The allowed values, for enumerated integer or string parameters.
    format : StageSet or NumberRows, optional
        For a string parameter: how its text is checked and canonicalised at set time
        (:mod:`ftc_fmu.core.formats`).
    """

    name: str
    default: Any
    unit: str = ""
    description: str = ""
    min: Optional[float] = None
    max: Optional[float] = None
    kind: Optional[type] = None
    tunable: bool = False
    choices: Optional[Tuple[Any, ...]] = None
    format: Any = None

    def __post_init__(self) -> None:
        if self.kind is None:
            object.__setattr__(self, "kind", type(self.default))
        if self.kind not in PORT_TYPES:
            raise TypeError(f"parameter {self.name!r}: type {self.kind!r} is not one of float, int, bool, str")

    @property
    def type_name(self) -> str:
        """FMI type name: Real, Integer, Boolean or String."""
        return _type_name(self.kind)

    def range_text(self) -> str:
        """Human-readable description of the allowed values."""
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind in (float, int):
            lo = "-inf" if self.min is None else f"{self.min:g}"
            hi = "inf" if self.max is None else f"{self.max:g}"
            finite = "finite " if self.kind is float else ""
            return f"a {finite}{self.kind.__name__} in [{lo}, {hi}]"
        return f"a {self.kind.__name__}"

    def check(self, value: Any, owner: str = "") -> Any:
        """Return ``value`` converted to the parameter's type, or raise :class:`ParameterError`.

        Parameters
        ----------
        value
            The candidate value.
        owner : str
            Name of the block, used in the error message.
        """
        where = f"{owner}.{self.name}" if owner else self.name
        unit = f" {self.unit}" if self.unit not in ("", "1") else ""
        text = shown(value) if isinstance(value, str) else repr(value)
        problem = f"parameter {where} = {text}{unit} is not allowed: expected {self.range_text()}{unit}"
        try:
            if self.kind is bool:
                if isinstance(value, str) or not isinstance(value, (bool, int, float)) or value not in (0, 1):
                    raise ParameterError(problem)
                converted: Any = bool(value)
            elif self.kind is int:
                if isinstance(value, bool) or float(value) != int(value):
                    raise ParameterError(problem)
                converted = int(value)
            elif self.kind is float:
                if isinstance(value, (bool, str)):
                    raise ParameterError(problem)
                converted = float(value)
                if not math.isfinite(converted):
                    raise ParameterError(problem)
            else:
                if not isinstance(value, str):
                    raise ParameterError(problem)
                converted = value if self.format is None else self.format.canonical(value, where)
        except (TypeError, ValueError, OverflowError) as exc:
            if isinstance(exc, ParameterError):
                raise
            raise ParameterError(problem) from None
        if self.choices is not None and converted not in self.choices:
            raise ParameterError(problem)
        if self.kind in (int, float):
            if (self.min is not None and converted < self.min) or (self.max is not None and converted > self.max):
                raise ParameterError(problem)
        return converted


@dataclass(frozen=True)
class Input:
    """A block input.

    Parameters
    ----------
    name : str
        snake_case name, unique within the block.
    start : float | int | bool | str
        Value held until the input is first set.
    unit : str
        SI unit.
    description : str
        What the input means.
    kind : type
        ``float``, ``int``, ``bool`` or ``str``; inferred from ``start`` when omitted.
    allow_nonfinite : bool
        Accept NaN/Inf (off by default: a non-finite input raises :class:`InputValueError`).
    """

    name: str
    start: Any = 0.0
    unit: str = ""
    description: str = ""
    kind: Optional[type] = None
    allow_nonfinite: bool = False

    def __post_init__(self) -> None:
        if self.kind is None:
            object.__setattr__(self, "kind", type(self.start))
        if self.kind not in PORT_TYPES:
            raise TypeError(f"input {self.name!r}: type {self.kind!r} is not one of float, int, bool, str")

    @property
    def type_name(self) -> str:
        """FMI type name: Real, Integer, Boolean or String."""
        return _type_name(self.kind)

    def check(self, value: Any, owner: str = "") -> Any:
        """Return ``value`` converted to the input's type, or raise :class:`InputValueError`."""
        where = f"{owner}.{self.name}" if owner else self.name
        if self.kind is float:
            try:
                converted = float(value)
            except (TypeError, ValueError):
                raise InputValueError(f"input {where} = {value!r} is not a number") from None
            if not self.allow_nonfinite and not math.isfinite(converted):
                raise InputValueError(f"input {where} = {converted!r} is not allowed: expected a finite number")
            return converted
        return self.kind(value)


@dataclass(frozen=True)
class Output:
    """A block output.

    Parameters
    ----------
    name : str
        snake_case name, unique within the block.
    unit : str
        SI unit.
    description : str
        What the output means.
    depends_on : tuple of str
        The inputs this output reads directly (direct feedthrough). Empty for a state output, whose
        value depends only on the block's state and time.
    kind : type
        ``float``, ``int``, ``bool`` or ``str``.
    """

    name: str
    unit: str = ""
    description: str = ""
    depends_on: Tuple[str, ...] = ()
    kind: type = float

    def __post_init__(self) -> None:
        if isinstance(self.depends_on, str):
            object.__setattr__(self, "depends_on", (self.depends_on,))
        else:
            object.__setattr__(self, "depends_on", tuple(self.depends_on))
        if self.kind not in PORT_TYPES:
            raise TypeError(f"output {self.name!r}: type {self.kind!r} is not one of float, int, bool, str")

    @property
    def type_name(self) -> str:
        """FMI type name: Real, Integer, Boolean or String."""
        return _type_name(self.kind)

    @property
    def is_feedthrough(self) -> bool:
        """True if the output reads some input directly."""
        return bool(self.depends_on)


@dataclass(frozen=True)
class State:
    """Documentation of an internal state (integrator state, estimate, mode, filter).

    States are not FMI variables; they are listed in the FMU documentation and saved and restored
    with the rest of the block by ``getFMUstate``/``setFMUstate``.
    """

    name: str
    unit: str = ""
    description: str = ""


@dataclass(frozen=True)
class Experiment:
    """Default experiment of a block: start and stop time and communication step, all in s."""

    start_time: float = 0.0
    stop_time: float = 10.0
    step_size: float = 1e-3
