"""The width of a line of the command line's listings (``ftc-fmu list``, ``ftc-fmu scenarios list``)."""

from __future__ import annotations

import shutil
import sys

#: Width of a listing's line when stdout is not a terminal (else the terminal's width), in characters.
LINE_WIDTH = 100


def line_width() -> int:
    """The width of a listing's line: the terminal's (at least 40 characters), else :data:`LINE_WIDTH`."""
    if sys.stdout.isatty():
        return max(40, shutil.get_terminal_size((LINE_WIDTH, 24)).columns)
    return LINE_WIDTH
