"""The ``ftc-fmu`` command line.

Subcommands: ``list``, ``info``, ``build``, ``validate`` (this module), and the orchestrator's
``run`` / ``demo`` commands when the orchestrator package is installed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import List, Optional

from .core.errors import FtcFmuError


def _cmd_list(args: argparse.Namespace) -> int:
    from .fmi.build import available_scripts, describe
    from .fmi.bundle import FmuScriptError

    names = available_scripts()
    width = max(len(n) for n in names)
    broken = 0
    for name in names:
        try:
            text = describe(name)
        except FmuScriptError as exc:  # one broken script does not hide the others
            print(f"ftc-fmu list: error: {exc}", file=sys.stderr)
            broken += 1
            continue
        print(f"{name:<{width}}  {text}")
    return 1 if broken else 0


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


def _is_script(text: str) -> bool:
    return text.endswith(".py") or "/" in text or "\\" in text


def _backend(args: argparse.Namespace) -> str:
    """The backend asked for, else auto (native for FMI 3.0, which is native-only)."""
    return args.backend or ("native" if args.fmi == 3 else "auto")


def _check_fmi(args: argparse.Namespace, scripts: List[str]) -> None:
    """Refuse what FMI 3.0 cannot build: a Python backend, a slave script (it builds a Python FMU)."""
    from .fmi.build import FmiVersionError, check_fmi_version

    check_fmi_version(args.fmi, _backend(args))
    if args.fmi == 3 and scripts:
        raise FmiVersionError(f"FMI 3.0 FMUs are native-only: a slave script ({scripts[0]}) builds a Python FMU; "
                              f"give the name of an FMU whose block has kernels instead")


def _cmd_build(args: argparse.Namespace) -> int:
    from .fmi.build import build_script, ensure_built

    if args.out is not None:
        try:
            from orchestrator.outputs import check_folder
        except ImportError:  # the orchestrator is not installed: OSErrors are still reported by main
            pass
        else:
            check_folder(args.out)
    scripts = [n for n in args.names if _is_script(n)]
    names = [n for n in args.names if not _is_script(n)]
    _check_fmi(args, scripts)
    if names or not scripts:
        for path in ensure_built(names or None, args.out, force=args.force, backend=_backend(args),
                                 fmi_version=args.fmi):
            print(path)
    for script in scripts:
        print(build_script(Path(script), args.out, "python" if args.backend == "both" else _backend(args)))
        if args.backend == "both":
            print(build_script(Path(script), args.out, "native"))
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from .fmi.build import ensure_built
    from .fmi.validation import validate

    _check_fmi(args, [item for item in args.fmus if _is_script(item) and not item.endswith(".fmu")])
    if args.fmus:
        from .fmi.build import build_script

        paths = []
        for item in args.fmus:
            if item.endswith(".fmu"):
                paths.append(Path(item))
            elif _is_script(item):
                paths.append(build_script(Path(item), args.out))
            else:
                paths += ensure_built([item], backend=_backend(args), fmi_version=args.fmi)
    else:
        paths = ensure_built(backend=_backend(args), fmi_version=args.fmi)
    failures = 0
    for path in paths:
        verdict = validate(path, simulate=not args.no_simulate)
        print(verdict.line())
        failures += not verdict.ok
    return 1 if failures else 0


def _add_backend_option(parser: argparse.ArgumentParser) -> None:
    from .fmi.build import BACKEND_CHOICES

    parser.add_argument("--backend", choices=BACKEND_CHOICES, default=None,
                        help="python: Python FMUs (need Python in the importing tool); native: the blocks' "
                             "kernels compiled to C (need nothing; building needs a C compiler); both; auto: "
                             "native where the block has kernels, else python (default: auto; native with --fmi 3)")
    parser.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                        help="FMI version: 2 (default) or 3 (FMI 3.0 co-simulation, native only, into "
                             "<out>/fmi3/; without names: every FMU whose block has kernels)")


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
    p.add_argument("names", nargs="*", help="FMU names (default: all) or paths of your own slave scripts (.py)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default: build/fmus; for a script path: the script's folder)")
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    _add_backend_option(p)
    p.set_defaults(handler=_cmd_build)

    p = sub.add_parser("validate", help="validate FMUs with FMPy and simulate their default experiment")
    p.add_argument("fmus", nargs="*", help=".fmu files, FMU names or slave scripts (default: build and validate all)")
    p.add_argument("--out", type=Path, default=None, help="where a slave script's FMU is built (default: its folder)")
    p.add_argument("--no-simulate", action="store_true", help="only run FMPy's validator")
    _add_backend_option(p)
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
    try:
        return int(args.handler(args) or 0)
    except FtcFmuError as exc:
        print(f"ftc-fmu {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file the command reads or writes: one line naming it, never a traceback
        where = " -> ".join(str(f) for f in (exc.filename, exc.filename2) if f)
        print(f"ftc-fmu {args.command}: error: {where + ': ' if where else ''}{exc.strerror or exc}; check the "
              f"path and its permissions", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
