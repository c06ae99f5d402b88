"""The FMI 3.0 modelDescription.xml (and sources/buildDescription.xml) of a block's native FMU.

Written from the same declarations as the FMI 2.0 description (:mod:`.model_description`), so
the two agree on every variable: name, value reference, type (``Real`` -> ``Float64``,
``Integer`` -> ``Int32``, ``Boolean``, ``String``), unit (with the same ``UnitDefinitions``),
range, description, causality, variability, ``initial`` and start value. What FMI 3.0 asks for
besides:

* an ``instantiationToken`` (the FMI 2.0 ``guid``), a UUID from the SHA-256 of the description
  written with an empty token: the same block gives the same bytes;
* exactly one ``independent`` variable: ``time`` (``Float64``), with the value reference after
  the block's variables (N, where they are 0..N-1), so theirs stay those of FMI 2.0;
* ``ModelStructure`` as flat ``Output`` and ``InitialUnknown`` elements naming variables by
  value reference (FMI 2.0: by 1-based index in ``ModelVariables``). FMI 3.0 counts parameters
  and the independent variable among the knowns an unknown depends on, so ``dependencies`` lists
  the inputs an output reads (its ``depends_on``, as in FMI 2.0) and the parameters and ``time``
  its value is computed from; an ``InitialUnknown`` computed from a kernel state also lists what
  the initialization kernel reads. The kernels are traced to find this
  (:func:`ftc_fmu.core.analysis.output_sources`, :func:`~ftc_fmu.core.analysis.kernel_reads`): a
  superset of the true dependencies, never less;
* the C sources are not listed in ``CoSimulation`` but in ``sources/buildDescription.xml``
  (:func:`build_description_bytes`).

FMI 3.0 FMUs are native only (the block's kernels compiled to C): ``needsExecutionTool="false"``.
"""

from __future__ import annotations

from typing import Dict, Iterable, List, Sequence, Set
from xml.etree.ElementTree import Element, SubElement

from ..core import Block
from ..core.analysis import Variable, kernel_reads, output_sources
from .declaration import FmiVariable, FmuDeclaration, fmi_variables, time_value_reference
from .description_xml import (add_units_categories_and_experiment, range_attributes, serialize,
                              signed_model_description, start_text)
from .model_description import LOG_CATEGORIES

#: The generation tool written into every FMI 3.0 FMU.
GENERATION_TOOL = "ftc-fmu (native FMI 3.0 runtime)"
#: FMI 3.0's element of each FMI 2.0 type.
FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
#: The name of the independent variable.
TIME = "time"
#: The log categories (FMI 3.0 names statuses fmi3Warning, ...).
FMI3_LOG_CATEGORIES = {name: text.replace("fmi2", "fmi3") for name, text in LOG_CATEGORIES.items()}


class ModelDescription3Error(ValueError):
    """A block's declarations cannot be written as an FMI 3.0 model description."""


def _dependencies(block_class: type[Block], variables: Sequence[FmiVariable]) -> Dict[str, Dict[str, List[int]]]:
    """``{"Output" | "InitialUnknown": {output name: sorted value references of its knowns}}``.

    An output depends on the inputs it declares (``depends_on``) and on the parameters, inputs
    and time its value is computed from in ``kernel_outputs`` (traced backwards from its store).
    At initialization, an output computed from a kernel state also depends on what
    ``kernel_init`` reads (parameters, inputs, time).
    """
    by_name = {v.name: v for v in variables}
    time_vr = len(variables)
    traced = [Variable(v.value_reference, v.name, v.type_name, v.causality, v.port) for v in variables]
    sources = output_sources(block_class, traced)
    read_by_init = kernel_reads(block_class, traced)["ftc_model_init"]

    def knowns(names: Iterable[str], causalities: Set[str] = frozenset({"parameter", "input"})) -> Set[int]:
        found = set()
        for name in names:
            if name == TIME:
                found.add(time_vr)
            elif name in by_name and by_name[name].causality in causalities:
                found.add(by_name[name].value_reference)
        return found

    initializing = knowns(read_by_init)
    result: Dict[str, Dict[str, List[int]]] = {"Output": {}, "InitialUnknown": {}}
    for output in block_class.outputs:
        names, from_state = sources[output.name]
        direct = knowns(output.depends_on, {"input"}) | knowns(names)
        result["Output"][output.name] = sorted(direct)
        result["InitialUnknown"][output.name] = sorted(direct | initializing if from_state else direct)
    return result


def model_description3(slave_class: type[FmuDeclaration], token: str = "") -> Element:
    """The FMI 3.0 ``fmiModelDescription`` element of ``slave_class``'s native FMU.

    Raises
    ------
    ModelDescription3Error
        If the block has a variable named ``time`` (the independent variable's name).
    """
    block_class: type[Block] = slave_class.block_class
    name = slave_class.fmu_name
    block = block_class()
    variables = fmi_variables(block_class)
    if any(v.name == TIME for v in variables):
        raise ModelDescription3Error(f"{block_class.__name__} (FMU {name}) has a variable named {TIME!r}: in FMI 3.0 "
                                     f"that is the independent variable's name; rename the block's variable")
    root = Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": name, "instantiationToken": token,
        "description": " ".join(block_class.description.split()), "author": slave_class.author,
        "license": slave_class.license, "version": slave_class.version, "generationTool": GENERATION_TOOL,
        "variableNamingConvention": "structured"})
    SubElement(root, "CoSimulation", {
        "modelIdentifier": name, "needsExecutionTool": "false", "canBeInstantiatedOnlyOncePerProcess": "false",
        "canGetAndSetFMUState": "true", "canSerializeFMUState": "true",
        "providesDirectionalDerivatives": "false", "providesAdjointDerivatives": "false",
        "providesPerElementDependencies": "false",
        "canHandleVariableCommunicationStepSize": "false" if block_class.requires_fixed_step else "true",
        "maxOutputDerivativeOrder": "0", "providesIntermediateUpdate": "false",
        "mightReturnEarlyFromDoStep": "false", "canReturnEarlyAfterIntermediateUpdate": "false",
        "hasEventMode": "false", "providesEvaluateDiscreteStates": "false"})
    add_units_categories_and_experiment(root, variables, FMI3_LOG_CATEGORIES, block_class)

    model_variables = SubElement(root, "ModelVariables")
    SubElement(model_variables, "Float64", {"name": TIME, "valueReference": str(time_value_reference(block_class)),
                                            "description": "Simulation time", "causality": "independent",
                                            "variability": "continuous"})
    for variable in variables:
        attributes: Dict[str, str] = {"name": variable.name, "valueReference": str(variable.value_reference),
                                      "description": variable.description, "causality": variable.causality,
                                      "variability": variable.variability}
        if variable.causality == "output":
            attributes["initial"] = "calculated"
        port = variable.port
        unit = getattr(port, "unit", "")
        if variable.type_name == "Real" and unit:
            attributes["unit"] = unit
        attributes.update(range_attributes(variable))
        start = (start_text(variable.type_name, getattr(block, variable.name)) if variable.causality != "output"
                 else None)
        if start is not None and variable.type_name != "String":
            attributes["start"] = start
        node = SubElement(model_variables, FMI3_TYPES[variable.type_name], attributes)
        if start is not None and variable.type_name == "String":
            SubElement(node, "Start", value=start)

    structure = SubElement(root, "ModelStructure")
    if block_class.outputs:
        dependencies = _dependencies(block_class, variables)
        vr = {v.name: v.value_reference for v in variables}
        for element in ("Output", "InitialUnknown"):
            for output in block_class.outputs:
                SubElement(structure, element, valueReference=str(vr[output.name]),
                           dependencies=" ".join(str(k) for k in dependencies[element][output.name]))
    return root


def model_description3_bytes(slave_class: type[FmuDeclaration]) -> tuple[bytes, str]:
    """The FMI 3.0 modelDescription.xml bytes of ``slave_class``'s native FMU and its instantiation token."""
    return signed_model_description(lambda token: model_description3(slave_class, token))


def build_description_bytes(model_identifier: str, sources: Sequence[str], compiler_options: str = "") -> bytes:
    """``sources/buildDescription.xml``: the C files (in ``sources/``) one binary is compiled from.

    ``compiler_options`` are the flags without which the binary would not repeat Python's
    arithmetic bit for bit (no fused multiply-add, no inline libm replacements).
    """
    root = Element("fmiBuildDescription", fmiVersion="3.0")
    configuration = SubElement(root, "BuildConfiguration", modelIdentifier=model_identifier)
    attributes = {"language": "C99"}
    if compiler_options:
        attributes["compilerOptions"] = compiler_options
    file_set = SubElement(configuration, "SourceFileSet", attributes)
    for name in sources:
        SubElement(file_set, "SourceFile", name=name)
    return serialize(root)
