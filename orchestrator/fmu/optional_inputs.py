"""Inputs an FMU declares optional: meant to run unconnected, at their start value.

FMI has no attribute for it, so an FMU says it with a tool annotation on the variable::

    FMI 2.0  <ScalarVariable ...><Real start="0"/>
               <Annotations><Tool name="ftc-fmu"><Input optional="true"/></Tool></Annotations>
    FMI 3.0  <Float64 ...>
               <Annotations><Annotation type="ftc-fmu"><Input optional="true"/></Annotation></Annotations>

Our fault blocks mark their trigger inputs so (``trigger_<i>``, ``trigger_label_<i>``: read only
by a ``condition`` activation). An unconnected optional input left at its FMU start value is not
a forgotten connection: :meth:`orchestrator.sim.system.System.run` does not warn about it and
``strict = true`` does not refuse it; ``summary.json`` lists it with ``"from": "optional"``.
Other tools ignore the annotation (FMI: "ignored by other tools").
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import FrozenSet
from xml.etree import ElementTree

#: The tool name of the annotation.
TOOL = "ftc-fmu"


def optional_inputs(path: Path) -> FrozenSet[str]:
    """The names of the inputs the FMU at ``path`` marks optional (empty if none or unreadable)."""
    try:
        with zipfile.ZipFile(path) as archive:
            root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    except (OSError, KeyError, zipfile.BadZipFile, ElementTree.ParseError):
        return frozenset()
    variables = root.find("ModelVariables")
    found = set()
    for variable in variables if variables is not None else ():
        if variable.get("causality") != "input":
            continue
        tools = [t for t in variable.findall("Annotations/Tool") if t.get("name") == TOOL] + \
            [a for a in variable.findall("Annotations/Annotation") if a.get("type") == TOOL]
        if any(e.get("optional") == "true" for tool in tools for e in tool.findall("Input")):
            found.add(variable.get("name"))
    return frozenset(found)
