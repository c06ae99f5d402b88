"""The ``ftc-fmu`` command line.

Subcommands: ``list``, ``info``, ``build``, ``validate`` (this module), and the orchestrator's
``run`` / ``demo`` commands when the orchestrator package is installed.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import List, Optional

from .core.errors import FtcFmuError


def _cmd_list(args: argparse.Namespace) -> int:
    from .fmi.build import available_scripts, describe

    names = available_scripts()
    width = max(len(n) for n in names)
    for name in names:
        print(f"{name:<{width}}  {describe(name)}")
    return 0


def _cmd_info(args: argparse.Namespace) -> int:
    from .fmi.build import load_slave_class

    block_class = load_slave_class(args.name).block_class
    print(f"{args.name}: {block_class.description}")
    experiment = block_class.default_experiment
    print(f"default experiment: {experiment.start_time:g} .. {experiment.stop_time:g} s, "
          f"step {experiment.step_size:g} s")
    def shorten(text: str, width: int = 48) -> str:
        return text if len(text) <= width else text[:width - 3] + "..."

    rows = [("parameter", p.name, p.type_name, p.unit, f"{p.default!r}", shorten(p.range_text()), p.description)
            for p in block_class.parameters]
    rows += [("input", i.name, i.type_name, i.unit, f"{i.start!r}", "", i.description) for i in block_class.inputs]
    rows += [("output", o.name, o.type_name, o.unit, "",
              ("reads " + ", ".join(o.depends_on)) if o.depends_on else "state output", o.description)
             for o in block_class.outputs]
    header = ("causality", "name", "type", "unit", "start", "allowed / dependencies", "meaning")
    widths = [max(len(str(r[i])) for r in rows + [header]) for i in range(6)]
    print("  ".join(h.ljust(w) for h, w in zip(header, widths)) + "  " + header[6])
    for row in rows:
        print("  ".join(str(c).ljust(w) for c, w in zip(row, widths)) + "  " + row[6])
    return 0


def _cmd_build(args: argparse.Namespace) -> int:
    from .fmi.build import ensure_built

    for path in ensure_built(args.names or None, args.out, force=args.force):
        print(path)
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from .fmi.build import ensure_built
    from .fmi.validation import validate

    if args.fmus:
        paths = [Path(p) if p.endswith(".fmu") else ensure_built([p])[0] for p in args.fmus]
    else:
        paths = ensure_built()
    failures = 0
    for path in paths:
        verdict = validate(path, simulate=not args.no_simulate)
        print(verdict.line())
        failures += not verdict.ok
    return 1 if failures else 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``ftc-fmu`` with every subcommand."""
    parser = argparse.ArgumentParser(prog="ftc-fmu", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("list", help="list the FMUs that can be built")
    p.set_defaults(handler=_cmd_list)

    p = sub.add_parser("info", help="print an FMU's variables with units")
    p.add_argument("name", help="FMU name (see 'ftc-fmu list')")
    p.set_defaults(handler=_cmd_info)

    p = sub.add_parser("build", help="build FMUs into the build folder")
    p.add_argument("names", nargs="*", help="FMU names (default: all)")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: build/fmus)")
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    p.set_defaults(handler=_cmd_build)

    p = sub.add_parser("validate", help="validate FMUs with FMPy and simulate their default experiment")
    p.add_argument("fmus", nargs="*", help=".fmu files or FMU names (default: build and validate all)")
    p.add_argument("--no-simulate", action="store_true", help="only run FMPy's validator")
    p.set_defaults(handler=_cmd_validate)

    try:
        from orchestrator.cli import add_subcommands
    except ImportError:
        pass
    else:
        add_subcommands(sub)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point of the ``ftc-fmu`` console script; returns the exit code."""
    args = build_parser().parse_args(argv)

    def show_warning(message, category, filename, lineno, file=None, line=None) -> None:  # one line each
        print(f"ftc-fmu {args.command}: warning: {message}", file=sys.stderr if file is None else file)

    with warnings.catch_warnings():
        warnings.showwarning = show_warning
        try:
            return int(args.handler(args) or 0)
        except FtcFmuError as exc:
            print(f"ftc-fmu {args.command}: error: {exc}", file=sys.stderr)
            return 2


if __name__ == "__main__":
    sys.exit(main())
