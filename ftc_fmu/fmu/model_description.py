"""The modelDescription.xml of a block's FMU, written from the block's declarations.

Written here (not by pythonfmu) so that it is complete and reproducible:

* ``UnitDefinitions`` with a ``BaseUnit`` (SI exponents and factor) for every unit made of known
  symbols with integer powers, and the ``unit`` of every Real variable;
* ``min``/``max`` of numeric parameters, start values from a freshly made block;
* ``ModelStructure/Outputs`` with truthful ``dependencies`` (empty for state outputs, the inputs
  read for direct-feedthrough outputs) and ``ModelStructure/InitialUnknowns`` listing every output
  (``initial="calculated"``), without a ``dependencies`` attribute;
* no ``generationDateAndTime``, and a ``guid`` derived from a hash of the rest of the description:
  the same block gives the same bytes.
"""

from __future__ import annotations

from typing import Dict
from xml.etree.ElementTree import Element, SubElement

from ..core import Block
from .declaration import FmuDeclaration, fmi_variables
from .description_xml import add_units_categories_and_experiment, range_attributes, signed_model_description, start_text

#: The generation tool written into every FMU.
GENERATION_TOOL = "ftc-fmu (fmi2_python wrapper)"
LOG_CATEGORIES = {
    "logStatusWarning": "Log messages with fmi2Warning status.",
    "logStatusDiscard": "Log messages with fmi2Discard status.",
    "logStatusError": "Log messages with fmi2Error status.",
    "logStatusFatal": "Log messages with fmi2Fatal status.",
    "logAll": "Log all messages.",
}


def model_description(slave_class: type[FmuDeclaration], guid: str = "") -> Element:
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
    add_units_categories_and_experiment(root, variables, LOG_CATEGORIES, block_class)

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
            type_attributes["start"] = start_text(variable.type_name, getattr(block, variable.name))
        unit = getattr(port, "unit", "")
        if variable.type_name == "Real" and unit:
            type_attributes["unit"] = unit
        type_attributes.update(range_attributes(variable))
        SubElement(node, variable.type_name, type_attributes)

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


def model_description_bytes(slave_class: type[FmuDeclaration]) -> tuple[bytes, str]:
    """The modelDescription.xml bytes of ``slave_class``'s (Python) FMU and its GUID."""
    return signed_model_description(lambda guid: model_description(slave_class, guid))
