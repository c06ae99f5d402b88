"""SI base-unit exponents of the unit strings blocks declare (for ``UnitDefinitions/BaseUnit``).

Unit strings follow the Modelica/FMI convention: factors joined by ``.``, integer exponents
written after the symbol (``m2``, ``s-1``) or as ``^n`` / ``^(p/q)``, one or more ``/`` with an
optional parenthesised denominator: ``N.m.s/rad``, ``1/(m2.s)``, ``m/s2``.
"""

from __future__ import annotations

import math
import re
from fractions import Fraction
from typing import Dict, Optional, Tuple

#: FMI 2.0 BaseUnit exponent attributes.
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

_D = Dict[str, Fraction]
#: symbol -> (exponents, factor to SI)
_SYMBOLS: Dict[str, Tuple[Dict[str, int], float]] = {
    "kg": ({"kg": 1}, 1.0), "m": ({"m": 1}, 1.0), "s": ({"s": 1}, 1.0), "A": ({"A": 1}, 1.0),
    "K": ({"K": 1}, 1.0), "mol": ({"mol": 1}, 1.0), "cd": ({"cd": 1}, 1.0), "rad": ({"rad": 1}, 1.0),
    "N": ({"kg": 1, "m": 1, "s": -2}, 1.0), "Hz": ({"s": -1}, 1.0), "J": ({"kg": 1, "m": 2, "s": -2}, 1.0),
    "W": ({"kg": 1, "m": 2, "s": -3}, 1.0), "Pa": ({"kg": 1, "m": -1, "s": -2}, 1.0),
    "V": ({"kg": 1, "m": 2, "s": -3, "A": -1}, 1.0), "g": ({"kg": 1}, 1e-3), "km": ({"m": 1}, 1e3),
    "mm": ({"m": 1}, 1e-3), "cm": ({"m": 1}, 1e-2), "min": ({"s": 1}, 60.0), "h": ({"s": 1}, 3600.0),
    "deg": ({"rad": 1}, math.pi / 180.0),
}
_FACTOR = re.compile(r"([A-Za-z]+)(?:\^\((-?\d+)/(\d+)\)|\^(-?\d+)|(-?\d+))?")


class _Parser:
    def __init__(self, text: str) -> None:
        self.text = text.replace(" ", ".")
        self.i = 0

    def parse(self) -> Tuple[_D, float]:
        result = self.expression()
        if self.i != len(self.text):
            raise ValueError(self.text)
        return result

    def expression(self) -> Tuple[_D, float]:
        exponents, factor = self.product()
        while self.i < len(self.text) and self.text[self.i] == "/":
            self.i += 1
            other, other_factor = self.product()
            for key, value in other.items():
                exponents[key] = exponents.get(key, Fraction(0)) - value
            factor /= other_factor
        return exponents, factor

    def product(self) -> Tuple[_D, float]:
        exponents: _D = {}
        factor = 1.0
        while True:
            part, part_factor = self.atom()
            for key, value in part.items():
                exponents[key] = exponents.get(key, Fraction(0)) + value
            factor *= part_factor
            if self.i < len(self.text) and self.text[self.i] == ".":
                self.i += 1
                continue
            return exponents, factor

    def atom(self) -> Tuple[_D, float]:
        text = self.text
        if text.startswith("(", self.i):
            self.i += 1
            result = self.expression()
            if not text.startswith(")", self.i):
                raise ValueError(text)
            self.i += 1
            return result
        if text.startswith("1", self.i) and not text[self.i + 1:self.i + 2].isdigit():
            self.i += 1
            return {}, 1.0
        match = _FACTOR.match(text, self.i)
        if not match or match.group(1) not in _SYMBOLS:
            raise ValueError(text)
        self.i = match.end()
        if match.group(2) is not None:
            power = Fraction(int(match.group(2)), int(match.group(3)))
        else:
            power = Fraction(int(match.group(4) or match.group(5) or 1))
        base, factor = _SYMBOLS[match.group(1)]
        return {k: v * power for k, v in base.items()}, factor ** float(power)


def base_unit(unit: str) -> Optional[Tuple[Dict[str, int], float]]:
    """The integer SI exponents and the factor of ``unit``, or None (unknown symbol, fractional power).

    >>> base_unit("N.m.s/rad")
    ({'kg': 1, 'm': 2, 's': -1, 'rad': -1}, 1.0)
    """
    if not unit or unit == "1":
        return {}, 1.0
    try:
        exponents, factor = _Parser(unit).parse()
    except ValueError:
        return None
    if any(value.denominator != 1 for value in exponents.values()):
        return None
    return {k: int(exponents[k]) for k in BASE_UNITS if exponents.get(k, 0) != 0}, factor
