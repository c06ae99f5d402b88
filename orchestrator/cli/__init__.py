"""The orchestrator's part of the ``ftc-fmu`` command line: one module per command group.

``run`` (``ftc-fmu run``, ``demo``), ``interop`` (``export-ssp``, ``export-container``,
``run-ssp``), ``campaign`` (``campaign``), ``compare_backends`` (``compare-backends``), ``plot``
(``plot``); ``options`` holds the options several of them share. ``ftc_fmu.cli`` builds the parser
and calls :func:`add_subcommands`.
"""

from __future__ import annotations

from . import campaign, compare_backends, interop, plot, run
from .options import add_run_options
from .run import run_command

#: The command groups, in the order ``ftc-fmu --help`` lists their commands.
COMMAND_GROUPS = (run, interop, campaign, compare_backends, plot)


def add_subcommands(sub) -> None:
    """Add every orchestrator command to the ``ftc-fmu`` parser's subparsers ``sub``."""
    for group in COMMAND_GROUPS:
        group.add_subcommands(sub)


__all__ = ["add_subcommands", "add_run_options", "run_command", "COMMAND_GROUPS"]
