"""Logging of the orchestrator and of the FMUs' own messages.

The orchestrator logs to the ``orchestrator`` logger (what it loads, validates, runs and writes,
at INFO and DEBUG); ``ftc-fmu --log-level LEVEL`` shows it on stderr. The FMUs' own log
messages (``fmi2CallbackLogger``) always go into each component's log, which error messages
quote; with ``ftc-fmu run --fmu-logging`` (``System.fmu_logging = True``) they are also passed,
as they come, to the ``orchestrator.fmu`` logger (level from the FMI status: ok INFO, warning and
discard WARNING, error ERROR, fatal CRITICAL), which does not propagate: it prints only when a
handler is attached (the command line attaches one with ``--fmu-logging``).
"""

from __future__ import annotations

import logging
import sys
from typing import Iterable, List, Tuple

LOGGER = logging.getLogger("orchestrator")
FMU_LOGGER = logging.getLogger("orchestrator.fmu")
FMU_LOGGER.propagate = False
FMU_LOGGER.addHandler(logging.NullHandler())
_LEVELS = (logging.INFO, logging.WARNING, logging.WARNING, logging.ERROR, logging.CRITICAL)


class EchoLog(list):
    """A component's log list that also passes each new message to :data:`FMU_LOGGER`."""

    def __init__(self, component: str, items: Iterable[Tuple[int, str]] = ()) -> None:
        super().__init__(items)
        self.component = component

    def append(self, item: Tuple[int, str]) -> None:
        super().append(item)
        status, text = item
        level = _LEVELS[status] if 0 <= status < len(_LEVELS) else logging.ERROR
        FMU_LOGGER.log(level, "%s", text, extra={"component": self.component})


def echo_fmu_logs(components: Iterable) -> None:
    """Pass the log messages of ``components`` (:class:`~orchestrator.fmu.component.Component`) to
    :data:`FMU_LOGGER` from now on (the messages logged so far first)."""
    for component in components:
        if not isinstance(component.log, EchoLog):
            earlier: List[Tuple[int, str]] = list(component.log)
            component.log = EchoLog(component.name)
            for item in earlier:
                component.log.append(item)


def configure_console(level: str = "warning", fmu_logging: bool = False) -> None:
    """Console handlers for the command line: the ``orchestrator`` and ``ftc_fmu`` loggers at
    ``level``; with ``fmu_logging`` the FMUs' messages too, as ``[fmu component] message``."""
    numeric = getattr(logging, level.upper())
    for name in ("orchestrator", "ftc_fmu"):
        logger = logging.getLogger(name)
        if not any(getattr(h, "_ftc_console", False) for h in logger.handlers):
            handler = logging.StreamHandler(sys.stderr)
            handler.setFormatter(logging.Formatter("ftc-fmu: %(levelname)s: %(name)s: %(message)s"))
            handler._ftc_console = True  # type: ignore[attr-defined]
            logger.addHandler(handler)
        logger.setLevel(numeric)
    if fmu_logging and not any(getattr(h, "_ftc_console", False) for h in FMU_LOGGER.handlers):
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("[fmu %(component)s] %(levelname)s: %(message)s"))
        handler._ftc_console = True  # type: ignore[attr-defined]
        FMU_LOGGER.addHandler(handler)
        FMU_LOGGER.setLevel(logging.DEBUG)
