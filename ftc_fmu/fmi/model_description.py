"""The modelDescription.xml of a block's FMU, written from the block's declarations.

Written here (not by pythonfmu) so that it is complete and reproducible:

* ``UnitDefinitions`` with a ``BaseUnit`` (SI exponents and factor) for every unit made of known
  symbols with integer powers, and the ``unit`` of every Real variable;
* ``min``/``max`` of numeric parameters, start values from a freshly made block;
* ``ModelStructure/Outputs`` with truthful ``dependencies`` (empty for state outputs, the inputs
  read for direct-feedthrough outputs) and ``ModelStructure/InitialUnknowns`` listing every output
  (``initial="calculated"``), without a ``dependencies`` attribute;
* an input the block declares ``optional`` (it runs unconnected, at its start value) carries the
  tool annotation ``<Annotations><Tool name="ftc-fmu"><Input optional="true"/></Tool></Annotations>``
  (FMI 3.0: ``<Annotation type="ftc-fmu">``; :func:`annotate_optional_input`);
* no ``generationDateAndTime``, and a ``guid`` derived from a hash of the rest of the description:
  the same block gives the same bytes.
"""

from __future__ import annotations

import hashlib
import uuid
from typing import Callable, Any, Dict, List
from xml.etree.ElementTree import Element, SubElement, indent, tostring

from ..core import Block
from .slave import BlockSlave, fmi_variables
from .units import BASE_UNITS, base_unit

#: The generation tool written into every FMU.
GENERATION_TOOL = "ftc-fmu (fmi2_python wrapper)"
LOG_CATEGORIES = {
    "logStatusWarning": "Log messages with fmi2Warning status.",
    "logStatusDiscard": "Log messages with fmi2Discard status.",
    "logStatusError": "Log messages with fmi2Error status.",
    "logStatusFatal": "Log messages with fmi2Fatal status.",
    "logAll": "Log all messages.",
}


def _number(value: float) -> str:
    return f"{value:.16g}"


def _start(type_name: str, value: Any) -> str:
    if type_name == "Real":
        return _number(float(value))
    if type_name == "Integer":
        return str(int(value))
    if type_name == "Boolean":
        return "true" if value else "false"
    return str(value)


#: The tool name of the variable annotations our FMUs carry.
ANNOTATION_TOOL = "ftc-fmu"


def annotate_optional_input(node: Element, port: Any, fmi_version: int = 2) -> None:
    """Mark the variable ``node`` as an optional input if its declaration ``port`` says so: FMI 2.0
    ``<Annotations><Tool name="ftc-fmu"><Input optional="true"/>``, FMI 3.0 ``<Annotations>
    <Annotation type="ftc-fmu"><Input optional="true"/>``."""
    if getattr(port, "optional", False):
        annotations = SubElement(node, "Annotations")
        tool = (SubElement(annotations, "Tool", name=ANNOTATION_TOOL) if fmi_version == 2
                else SubElement(annotations, "Annotation", type=ANNOTATION_TOOL))
        SubElement(tool, "Input", optional="true")


def _unit_definitions(units: List[str]) -> Element:
    definitions = Element("UnitDefinitions")
    for unit in units:
        node = SubElement(definitions, "Unit", name=unit)
        base = base_unit(unit)
        if base is not None:
            exponents, factor = base
            attributes = {k: str(exponents[k]) for k in BASE_UNITS if k in exponents}
            if factor != 1.0:
                attributes["factor"] = _number(factor)
            SubElement(node, "BaseUnit", attributes)
    return definitions


def model_description(slave_class: type[BlockSlave], guid: str = "") -> Element:
    """The ``fmiModelDescription`` element of ``slave_class``'s FMU (with the given ``guid``)."""
    block_class: type[Block] = slave_class.block_class
    name = slave_class.fmu_name
    block = block_class()
    root = Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": name, "guid": guid, "description": " ".join(block_class.description.split()),
        "author": slave_class.author, "license": slave_class.license, "version": slave_class.version,
        "generationTool": GENERATION_TOOL, "variableNamingConvention": "structured"})
    SubElement(root, "CoSimulation", {
        "modelIdentifier": name, "needsExecutionTool": "true",
        "canHandleVariableCommunicationStepSize": "false" if block_class.requires_fixed_step else "true",
        "canInterpolateInputs": "false", "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "true", "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true"})
    variables = fmi_variables(block_class)
    units: List[str] = []
    for variable in variables:
        unit = getattr(variable.port, "unit", "")
        if variable.type_name == "Real" and unit and unit not in units:
            units.append(unit)
    if units:
        root.append(_unit_definitions(units))
    categories = SubElement(root, "LogCategories")
    for category, description in LOG_CATEGORIES.items():
        SubElement(categories, "Category", name=category, description=description)
    experiment = block_class.default_experiment
    SubElement(root, "DefaultExperiment", startTime=str(float(experiment.start_time)),
               stopTime=str(float(experiment.stop_time)), stepSize=str(float(experiment.step_size)))

    model_variables = SubElement(root, "ModelVariables")
    for variable in variables:
        attributes: Dict[str, str] = {"name": variable.name, "valueReference": str(variable.value_reference),
                                      "description": variable.description, "causality": variable.causality,
                                      "variability": variable.variability}
        if variable.causality == "output":
            attributes["initial"] = "calculated"
        node = SubElement(model_variables, "ScalarVariable", attributes)
        type_attributes: Dict[str, str] = {}
        port = variable.port
        if variable.causality != "output":
            type_attributes["start"] = _start(variable.type_name, getattr(block, variable.name))
        unit = getattr(port, "unit", "")
        if variable.type_name == "Real" and unit:
            type_attributes["unit"] = unit
        if variable.type_name in ("Real", "Integer") and getattr(port, "choices", None) is None:
            for bound in ("min", "max"):
                value = getattr(port, bound, None)
                if value is not None:
                    type_attributes[bound] = _number(value) if variable.type_name == "Real" else str(int(value))
        SubElement(node, variable.type_name, type_attributes)
        if variable.causality == "input":
            annotate_optional_input(node, port)

    structure = SubElement(root, "ModelStructure")
    index = {v.name: v.value_reference + 1 for v in variables}
    if block_class.outputs:
        outputs = SubElement(structure, "Outputs")
        for output in block_class.outputs:
            SubElement(outputs, "Unknown", index=str(index[output.name]),
                       dependencies=" ".join(str(index[n]) for n in output.depends_on))
        initial_unknowns = SubElement(structure, "InitialUnknowns")
        for output in block_class.outputs:
            SubElement(initial_unknowns, "Unknown", index=str(index[output.name]))
    return root


def _serialize(root: Element) -> bytes:
    indent(root, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8") + b"\n"


def signed_model_description(build: Callable[[str], Element]) -> tuple[bytes, str]:
    """``(modelDescription.xml bytes, GUID)`` of the description ``build(guid)`` makes.

    The GUID is a UUID made from the SHA-256 of the description written with an empty GUID, so
    the same description always gets the same GUID (reproducible builds).
    """
    unsigned = _serialize(build(""))
    guid = "{" + str(uuid.UUID(bytes=hashlib.sha256(unsigned).digest()[:16], version=5)) + "}"
    return _serialize(build(guid)), guid


def model_description_bytes(slave_class: type[BlockSlave]) -> tuple[bytes, str]:
    """The modelDescription.xml bytes of ``slave_class``'s (Python) FMU and its GUID."""
    return signed_model_description(lambda guid: model_description(slave_class, guid))
