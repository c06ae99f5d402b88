"""Exceptions raised by blocks and the tools around them, and how their messages quote a text.

Every message names the place (block, parameter, input, file) and says what is allowed.
"""

from __future__ import annotations


class FtcFmuError(Exception):
    """Base class of every error raised on purpose by ftc-fmu."""


class ParameterError(FtcFmuError, ValueError):
    """A parameter was given a value outside its valid range or of the wrong type."""


class InputValueError(FtcFmuError, ValueError):
    """An input was given a value that is not allowed (for example NaN or Inf)."""


class UnknownNameError(FtcFmuError, KeyError):
    """A parameter, input, output or FMU name does not exist."""

    def __str__(self) -> str:  # KeyError quotes its message; keep it readable
        return str(self.args[0]) if self.args else ""


class BlockDefinitionError(FtcFmuError, TypeError):
    """A block class declares its ports inconsistently (duplicate names, bad dependencies)."""


#: Longest text quoted whole in a message; longer ones are cut (the native runtime does the same).
SHOWN_LENGTH = 80


def shown(text: str) -> str:
    """``repr(text)`` for messages, cut to :data:`SHOWN_LENGTH` characters (``'...'`` marks the cut)."""
    return repr(text if len(text) <= SHOWN_LENGTH else text[:SHOWN_LENGTH - 3] + "...")
