"""``ftc-fmu scenarios list`` and ``ftc-fmu scenarios copy DIR``: the scenario and campaign files
shipped with ftc-fmu (the checkout's ``scenarios/`` and ``campaigns/``, or the installed wheel's).

``ftc-fmu run arm/case1`` and ``ftc-fmu campaign pid_gains_lhs`` run them by name from any folder;
``copy`` puts editable copies in a folder of the user's.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Dict

from . import locations
from .terminal import line_width


def _summary(path: Path) -> str:
    """The first comment line of a TOML file (its description), or ''."""
    for line in path.read_text(encoding="utf-8").splitlines():
        text = line.strip()
        if text.startswith("#"):
            return text.lstrip("#").strip()
        if text:
            return ""
    return ""


def _print_names(title: str, files: Dict[str, Path], width: int) -> None:
    print(title)
    column = max((len(n) for n in files), default=0)
    for name, path in files.items():
        summary = _summary(path)
        room = max(10, width - column - 4)
        if len(summary) > room:
            summary = summary[: room - 3].rstrip() + "..."
        print(f"  {name:<{column}}  {summary}".rstrip())


def _cmd_list(args: argparse.Namespace) -> int:
    scenarios = locations.packaged_scenarios()
    if args.system:
        scenarios = {n: p for n, p in scenarios.items() if n.split("/")[0] == args.system}
        if not scenarios:
            from .core.errors import UnknownNameError

            systems = sorted({n.split("/")[0] for n in locations.packaged_scenarios() if "/" in n})
            raise UnknownNameError(f"no scenario folder {args.system!r} (a research system, or detection/faults "
                                   f"for the detector and fault-trigger examples): expected one of "
                                   f"{', '.join(systems)}")
    width = line_width()
    _print_names(f"scenarios ({locations.scenarios_dir()}; run one with 'ftc-fmu run NAME'):", scenarios, width)
    if not args.system:
        _print_names(f"campaigns ({locations.campaigns_dir()}; run one with 'ftc-fmu campaign NAME'):",
                     locations.packaged_campaigns(), width)
    return 0


def _cmd_copy(args: argparse.Namespace) -> int:
    folder = Path(args.folder)
    written = locations.copy_examples(folder)
    scenarios = [p for p in written if p.suffix == ".toml" and p.relative_to(folder).parts[0] == "scenarios"]
    print(f"copied {len(written)} files to {folder}: {len(scenarios)} scenarios in {folder / 'scenarios'}, the "
          f"campaigns in {folder / 'campaigns'}")
    print(f"run one with: ftc-fmu run {folder / 'scenarios' / 'demo.toml'}")
    return 0


def add_subcommands(sub) -> None:
    """Add ``scenarios list`` and ``scenarios copy`` to the ``ftc-fmu`` parser."""
    p = sub.add_parser("scenarios", help="list the scenario and campaign files shipped with ftc-fmu, or copy "
                                         "them into a folder to edit")
    group = p.add_subparsers(dest="scenarios_command", required=True)
    q = group.add_parser("list", help="the shipped scenarios (by folder: research system, detection, faults) and campaigns, by name")
    q.add_argument("system", nargs="?", default=None, help="only this folder's scenarios (a research system such as arm, or detection, faults)")
    q.set_defaults(handler=_cmd_list)
    q = group.add_parser("copy", help="copy every shipped scenario and campaign into FOLDER/scenarios and "
                                      "FOLDER/campaigns (nothing is overwritten)")
    q.add_argument("folder", type=Path, help="the folder to copy into (made if missing)")
    q.set_defaults(handler=_cmd_copy)

