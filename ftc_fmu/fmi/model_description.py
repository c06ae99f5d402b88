"""Completes the modelDescription.xml that pythonfmu writes.

pythonfmu writes no units, no ranges, no output dependencies and no InitialUnknowns. This module
adds, from a block's declarations:

* ``UnitDefinitions`` and the ``unit`` of every Real variable;
* ``min``/``max`` of numeric parameters;
* ``ModelStructure/Outputs`` with truthful ``dependencies`` (empty for state outputs, the inputs
  read for direct-feedthrough outputs);
* ``ModelStructure/InitialUnknowns`` listing every output (``initial="calculated"``), without a
  ``dependencies`` attribute: the initial value of an output may depend on every parameter.
"""

from __future__ import annotations

from typing import Dict, Iterable, List
from xml.etree.ElementTree import Element, SubElement

from ..core import Block

#: Order of the children of fmiModelDescription in the FMI 2.0 schema.
_CHILD_ORDER = ("ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions", "LogCategories",
                "DefaultExperiment", "VendorAnnotations", "ModelVariables", "ModelStructure")


def _number(value: float) -> str:
    return f"{value:.16g}"


def complete_model_description(root: Element, block_class: type[Block]) -> Element:
    """Add units, ranges and the model structure of ``block_class`` to ``root`` (in place)."""
    declarations: Dict[str, object] = {}
    for port in (*block_class.parameters, *block_class.inputs, *block_class.outputs):
        declarations[port.name] = port

    model_variables = root.find("ModelVariables")
    index_by_name: Dict[str, int] = {}
    units: List[str] = []
    for index, variable in enumerate(model_variables, start=1):
        name = variable.get("name")
        index_by_name[name] = index
        port = declarations.get(name)
        if port is None:
            continue
        type_node = variable[0]
        unit = getattr(port, "unit", "")
        if type_node.tag == "Real" and unit:
            type_node.set("unit", unit)
            if unit not in units:
                units.append(unit)
        minimum, maximum = getattr(port, "min", None), getattr(port, "max", None)
        if type_node.tag in ("Real", "Integer") and getattr(port, "choices", None) is None:
            if minimum is not None:
                type_node.set("min", _number(minimum) if type_node.tag == "Real" else str(int(minimum)))
            if maximum is not None:
                type_node.set("max", _number(maximum) if type_node.tag == "Real" else str(int(maximum)))

    if units:
        unit_definitions = Element("UnitDefinitions")
        for unit in units:
            SubElement(unit_definitions, "Unit", name=unit)
        root.append(unit_definitions)

    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    if block_class.outputs:
        outputs = SubElement(structure, "Outputs")
        for output in block_class.outputs:
            dependencies = " ".join(str(index_by_name[name]) for name in output.depends_on)
            SubElement(outputs, "Unknown", index=str(index_by_name[output.name]), dependencies=dependencies)
        initial_unknowns = SubElement(structure, "InitialUnknowns")
        for output in block_class.outputs:
            SubElement(initial_unknowns, "Unknown", index=str(index_by_name[output.name]))

    _sort_children(root)
    return root


def _sort_children(root: Element) -> None:
    children: Iterable[Element] = list(root)
    for child in children:
        root.remove(child)
    for child in sorted(children, key=lambda c: _CHILD_ORDER.index(c.tag) if c.tag in _CHILD_ORDER else 99):
        root.append(child)
