"""The ``ftc-fmu`` command line.

Subcommands: ``list``, ``info``, ``build``, ``validate`` (this module), and the orchestrator's
``run`` / ``demo`` commands when the orchestrator package is installed.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from pathlib import Path
from typing import List, Optional

from .core.errors import FtcFmuError
from .terminal import line_width

#: Limits that mean "no limit" in a modelDescription (int32 range, and +-1e300 used for "any float").
_INT32 = (-2147483648, 2147483647)


def _shorten(text: str, width: int) -> str:
    return text if len(text) <= width else text[:max(0, width - 3)].rstrip() + "..."


def _cmd_list(args: argparse.Namespace) -> int:
    from .fmu.registry import available_scripts, describe
    from .fmu.script import FmuScriptError

    names = available_scripts()
    width = max(len(n) for n in names)
    broken = 0
    line = line_width()
    for name in names:
        try:
            text = describe(name)
        except FmuScriptError as exc:  # one broken script does not hide the others
            print(f"ftc-fmu list: error: {exc}", file=sys.stderr)
            broken += 1
            continue
        tag = f"[{builds(name, short=True)}]"
        print(f"{name:<{width}}  {_shorten(text, line - width - 4 - len(tag))}  {tag}")
    return 1 if broken else 0


def builds(name: str, short: bool = False) -> str:
    """What ``ftc-fmu build`` makes of our FMU ``name``: FMI versions, interfaces (and backends)."""
    from .fmu.registry import has_kernels, is_plant

    if is_plant(name):  # a block with continuous states: also Model Exchange (ftc-fmu build --interface me)
        return ("FMI 2.0/3.0 CS+ME" if short else
                "FMI 2.0 CS: python, native; FMI 3.0 CS: native; FMI 2.0 and 3.0 ME: native")
    if has_kernels(name):
        return "FMI 2.0/3.0 CS" if short else "FMI 2.0 CS: python, native; FMI 3.0 CS: native"
    return "FMI 2.0 CS" if short else "FMI 2.0 CS: python"


def _number(value) -> str:
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e6:
        return str(int(value))
    return f"{value:g}" if isinstance(value, float) else str(value)


def range_text(kind: str, low=None, high=None, choices=None) -> str:
    """Allowed values, readably: ``[0, 1]``, ``>= 1e-09``, ``<= 5``, ``one of 'a', 'b'``, ``any``.

    The int32 limits and magnitudes of 1e300 or more count as no limit; ``kind`` is the FMI type
    (``Real``, ``Integer``, ``Boolean``, ``String``, ``Enumeration``).
    """
    if choices:
        return "one of " + ", ".join(repr(c) for c in choices)
    if kind == "Boolean":
        return "true or false"
    if kind not in ("Real", "Integer", "Enumeration"):
        return ""

    def bound(value, limit):
        if value is None:
            return None
        value = float(value)
        if abs(value) >= 1e300 or (kind != "Real" and value == limit):
            return None
        return value

    lo, hi = bound(low, _INT32[0]), bound(high, _INT32[1])
    if lo is None and hi is None:
        return "any"
    if hi is None:
        return f">= {_number(lo)}"
    if lo is None:
        return f"<= {_number(hi)}"
    return f"[{_number(lo)}, {_number(hi)}]"


def _print_table(rows) -> None:
    header = ("causality", "name", "type", "unit", "start", "allowed / dependencies", "meaning")
    widths = [max(len(str(r[i])) for r in list(rows) + [header]) for i in range(6)]
    print("  ".join(h.ljust(w) for h, w in zip(header, widths)) + "  " + header[6])
    for row in rows:
        print("  ".join(str(c).ljust(w) for c, w in zip(row, widths)) + "  " + row[6])


def _block_rows(block_class):
    _kinds = {float: "Real", int: "Integer", bool: "Boolean", str: "String"}
    rows = [("parameter", p.name, p.type_name, p.unit, f"{p.default!r}",
             _shorten(range_text(_kinds.get(p.kind, p.type_name), p.min, p.max, p.choices), 48), p.description)
            for p in block_class.parameters]
    rows += [("input", i.name, i.type_name, i.unit, f"{i.start!r}", "", i.description) for i in block_class.inputs]
    rows += [("output", o.name, o.type_name, o.unit, "",
              ("reads " + ", ".join(o.depends_on)) if o.depends_on else "state output", o.description)
             for o in block_class.outputs]
    return rows


#: FMI 3.0 types -> the FMI 2.0 kind whose range text they get
_FMI3_KINDS = {"Float64": "Real", "Float32": "Real", "Int8": "Integer", "UInt8": "Integer", "Int16": "Integer",
               "UInt16": "Integer", "Int32": "Integer", "UInt32": "Integer", "Int64": "Integer", "UInt64": "Integer"}


def _info_fmu(path: Path) -> int:
    """``ftc-fmu info FILE.fmu``: any FMU's model description (like ``fmpy info``)."""
    import fmpy

    from .core.errors import FtcFmuError

    try:
        md = fmpy.read_model_description(str(path))
        platforms = fmpy.supported_platforms(str(path))
    except Exception as exc:
        raise FtcFmuError(f"{path}: not a readable FMU: {exc}") from None
    kinds = [k for k, v in (("co-simulation", md.coSimulation), ("model exchange", md.modelExchange)) if v]
    if getattr(md, "scheduledExecution", None) is not None:
        kinds.append("scheduled execution (not run by the orchestrator)")
    print(f"{path.name}: {md.modelName}" + (f": {' '.join(md.description.split())}" if md.description else ""))
    print(f"FMI {md.fmiVersion} {' and '.join(kinds) or 'without an interface'}; generated by "
          f"{md.generationTool or 'an unnamed tool'}; platforms: {', '.join(platforms) or 'none'}")
    if md.modelExchange is not None:
        how = ("runs it as co-simulation; interface = \"model-exchange\" integrates it instead"
               if md.coSimulation is not None else "integrates it over each communication step")
        print(f"model exchange: {md.numberOfContinuousStates} continuous states, {md.numberOfEventIndicators} event "
              f"indicators; the orchestrator {how} with solver = \"rk4\" (substeps) or \"cvode\" (tolerance)")
    experiment = md.defaultExperiment
    if experiment is not None and (experiment.stopTime or experiment.stepSize):
        parts = []
        if experiment.stopTime:
            parts.append(f"{float(experiment.startTime or 0):g} .. {float(experiment.stopTime):g} s")
        if experiment.stepSize:
            parts.append(f"step {float(experiment.stepSize):g} s")
        print("default experiment: " + ", ".join(parts))
    dependencies = {}
    for unknown in md.outputs:
        deps = unknown.dependencies
        dependencies[unknown.variable.name] = None if deps is None else [d.name for d in deps]
    rows = []
    order = ("parameter", "calculatedParameter", "input", "output")
    for variable in sorted((v for v in md.modelVariables if v.causality in order),
                           key=lambda v: order.index(v.causality)):
        declared = variable.declaredType
        unit = variable.unit or (declared.unit if declared is not None else None) or ""
        kind = _FMI3_KINDS.get(variable.type, variable.type)  # FMI 3.0 types: their ranges as Real/Integer
        choices = [item.name for item in declared.items] if kind == "Enumeration" and declared is not None else None
        if variable.causality == "output":
            deps = dependencies.get(variable.name)
            allowed = "reads every input" if deps is None else ("reads " + ", ".join(deps) if deps else "state output")
        else:
            allowed = _shorten(range_text(kind, variable.min, variable.max, choices), 48)
        start = "" if variable.start is None else str(variable.start)
        shape = "".join(f"[{d.start or '?'}]" for d in getattr(variable, "dimensions", None) or ())
        rows.append((variable.causality, variable.name, variable.type + shape, unit, start, allowed,
                     variable.description or ""))
    _print_table(rows)
    return 0


def _cmd_info(args: argparse.Namespace) -> int:
    from .fmu.registry import load_slave_class

    if args.name.endswith(".fmu") or "/" in args.name or "\\" in args.name:
        path = Path(args.name)
        if not path.is_file():
            from .core.errors import FtcFmuError

            raise FtcFmuError(f"{path} does not exist")
        return _info_fmu(path)
    block_class = load_slave_class(args.name).block_class
    print(f"{args.name}: {block_class.description}")
    print(f"builds: {builds(args.name)}")
    experiment = block_class.default_experiment
    print(f"default experiment: {experiment.start_time:g} .. {experiment.stop_time:g} s, "
          f"step {experiment.step_size:g} s")
    _print_table(_block_rows(block_class))
    return 0


def _is_script(text: str) -> bool:
    return text.endswith(".py") or "/" in text or "\\" in text


def _backend(args: argparse.Namespace) -> str:
    """The backend asked for, else auto (native for FMI 3.0, which is native-only)."""
    return args.backend or ("native" if args.fmi == 3 else "auto")


def _check_fmi(args: argparse.Namespace, scripts: List[str]) -> None:
    """Refuse what FMI 3.0 cannot build: a Python backend, a slave script (it builds a Python FMU)."""
    from .backends.build import FmiVersionError, check_fmi_version

    check_fmi_version(args.fmi, _backend(args))
    if args.interface == "me":
        from .backends.build import check_interface

        check_interface("me", _backend(args))
        if scripts:
            raise FmiVersionError(f"Model Exchange FMUs are built of our plants by name: a slave script "
                                  f"({scripts[0]}) builds a co-simulation FMU; drop --interface me")
    if args.fmi == 3 and scripts:
        raise FmiVersionError(f"FMI 3.0 FMUs are native-only: a slave script ({scripts[0]}) builds a Python FMU; "
                              f"give the name of an FMU whose block has kernels instead")


def _cmd_build(args: argparse.Namespace) -> int:
    from .backends.build import build_script, ensure_built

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
                                 fmi_version=args.fmi, interface=args.interface):
            print(path)
    for script in scripts:
        print(build_script(Path(script), args.out, "python" if args.backend == "both" else _backend(args)))
        if args.backend == "both":
            print(build_script(Path(script), args.out, "native"))
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from .backends.build import ensure_built
    from .fmu.validation import validate

    _check_fmi(args, [item for item in args.fmus if _is_script(item) and not item.endswith(".fmu")])
    if args.fmus:
        from .backends.build import build_script

        paths = []
        for item in args.fmus:
            if item.endswith(".fmu"):
                paths.append(Path(item))
            elif _is_script(item):
                paths.append(build_script(Path(item), args.out))
            else:
                paths += ensure_built([item], backend=_backend(args), fmi_version=args.fmi,
                                      interface=args.interface)
    else:
        paths = ensure_built(backend=_backend(args), fmi_version=args.fmi, interface=args.interface)
    failures = unreadable = 0
    for path, label in zip(paths, _distinct_labels(paths)):
        verdict = validate(path, simulate=not args.no_simulate)
        print(verdict.line(label))
        failures += not verdict.ok
        unreadable += verdict.unreadable
    # 2: a file that is not a readable FMU (bad input, as for run and info); 1: an FMU that breaks a rule
    return 2 if unreadable else 1 if failures else 0


def _distinct_labels(paths: List[Path]) -> List[str]:
    """Each FMU's file name, or, where two share it (``--backend both``: a Python and a native
    ``pid_controller.fmu``), its path below the folders they have in common
    (``native/pid_controller.fmu``)."""
    names = [path.name for path in paths]
    if len(set(names)) == len(names):
        return names
    common = Path(os.path.commonpath([str(path.resolve().parent) for path in paths]))
    return [path.resolve().relative_to(common).as_posix() if names.count(path.name) > 1 else path.name
            for path in paths]


def _add_backend_option(parser: argparse.ArgumentParser) -> None:
    from .backends.build import BACKEND_CHOICES

    parser.add_argument("--backend", choices=BACKEND_CHOICES, default=None,
                        help="python: Python FMUs (need Python in the importing tool); native: the blocks' "
                             "kernels compiled to C (need nothing; building needs a C compiler); both; auto: "
                             "native where the block has kernels, else python (default: auto; native with --fmi 3)")
    parser.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                        help="FMI version: 2 (default) or 3 (FMI 3.0 co-simulation, native only, into "
                             "<out>/fmi3/; without names: every FMU whose block has kernels)")
    parser.add_argument("--interface", choices=("cs", "me"), default="cs",
                        help="cs: co-simulation (default); me: Model Exchange, native, plants only (the importer "
                             "integrates the plant's right-hand side), into <out>/me/ (FMI 2.0) or <out>/fmi3-me/ "
                             "(FMI 3.0); without names: every plant")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``ftc-fmu`` with every subcommand."""
    parser = argparse.ArgumentParser(prog="ftc-fmu", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"ftc-fmu {version()}")
    parser.add_argument("--log-level", choices=("debug", "info", "warning", "error"), default="warning",
                        help="what the orchestrator and the build log on stderr (default: warning)")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("list", help="list the FMUs that can be built, with the FMI versions, interfaces and "
                                    "backends each builds as")
    p.set_defaults(handler=_cmd_list)

    p = sub.add_parser("info", help="print an FMU's variables with units (ours by name, or any .fmu file)")
    p.add_argument("name", help="FMU name (see 'ftc-fmu list'), or an .fmu file (FMI 2.0 or 3.0, co-simulation "
                                "or Model Exchange)")
    p.set_defaults(handler=_cmd_info)

    p = sub.add_parser("build", help="build FMUs into the build folder")
    p.add_argument("names", nargs="*", help="FMU names (default: all) or paths of your own slave scripts (.py)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default: $FTC_FMU_BUILD_DIR, else build/fmus in a checkout, else the "
                        "per-user cache; for a script path: the script's folder)")
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    _add_backend_option(p)
    p.set_defaults(handler=_cmd_build)

    p = sub.add_parser("validate", help="validate FMUs with FMPy and simulate their default experiment")
    p.add_argument("fmus", nargs="*", help=".fmu files, FMU names or slave scripts (default: build and validate all)")
    p.add_argument("--out", type=Path, default=None, help="where a slave script's FMU is built (default: its folder)")
    p.add_argument("--no-simulate", action="store_true", help="only run FMPy's validator")
    _add_backend_option(p)
    p.set_defaults(handler=_cmd_validate)

    from .scenarios_cli import add_subcommands as add_scenarios_commands

    add_scenarios_commands(sub)
    try:
        from orchestrator.cli import add_subcommands
    except ImportError:
        pass
    else:
        add_subcommands(sub)
    return parser


def version() -> str:
    """The installed distribution's version (the package's own when not installed)."""
    try:
        from importlib.metadata import PackageNotFoundError
        from importlib.metadata import version as distribution_version

        return distribution_version("ftc-fmu")
    except PackageNotFoundError:  # pragma: no cover - a source tree without installation
        from . import __version__

        return __version__


def _configure_logging(level: str, fmu_logging: bool) -> None:
    try:
        from orchestrator.logs import configure_console
    except ImportError:  # the orchestrator is not installed: only ftc_fmu logs
        import logging

        logging.basicConfig(level=getattr(logging, level.upper()), format="ftc-fmu: %(levelname)s: %(message)s")
        return
    configure_console(level, fmu_logging)


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point of the ``ftc-fmu`` console script; returns the exit code."""
    args = build_parser().parse_args(argv)
    _configure_logging(args.log_level, bool(getattr(args, "fmu_logging", False)))

    def show_warning(message, category, filename, lineno, file=None, line=None) -> None:  # one line each
        print(f"ftc-fmu {args.command}: warning: {message}", file=sys.stderr if file is None else file)

    with warnings.catch_warnings():
        warnings.showwarning = show_warning
        try:
            return int(args.handler(args) or 0)
        except FtcFmuError as exc:
            print(f"ftc-fmu {args.command}: error: {exc}", file=sys.stderr)
            return 2
        except BrokenPipeError:  # e.g. `ftc-fmu list | head`: the reader has gone, nothing to report
            import os

            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 0
        except OSError as exc:  # a file the command reads or writes: one line naming it, never a traceback
            where = " -> ".join(str(f) for f in (exc.filename, exc.filename2) if f)
            print(f"ftc-fmu {args.command}: error: {where + ': ' if where else ''}{exc.strerror or exc}; check the "
                  f"path and its permissions", file=sys.stderr)
            return 2


if __name__ == "__main__":
    sys.exit(main())
