"""FMI status codes, and the C functions of an FMU as the master calls them (they return a status).

FMI 2.0 and 3.0 number the statuses alike: ``fmi2OK`` / ``fmi3OK`` = 0, ..., ``Fatal`` = 4.
"""

from __future__ import annotations

import ctypes

#: FMI 2.0 / 3.0 status codes
OK, WARNING, DISCARD, ERROR, FATAL = range(5)
STATUS_NAMES = ("ok", "warning", "discard", "error", "fatal")

_STATUS_PROTOTYPE = ctypes.CFUNCTYPE(ctypes.c_int)


def status_function(function):
    """The C function ``function`` without ``argtypes``, returning the FMI status (an ``int``):
    called with ctypes objects, so ctypes converts nothing per call (argument conversion would cost
    as much as the call)."""
    return ctypes.cast(function, _STATUS_PROTOTYPE)
