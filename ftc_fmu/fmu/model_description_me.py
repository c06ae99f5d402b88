"""The modelDescription.xml of a plant's Model Exchange FMU (FMI 2.0 and 3.0, native only).

Made from the co-simulation description of the same block (:mod:`.model_description`,
:mod:`.model_description3`), so the parameters, inputs and outputs are the same variables with
the same value references, units, ranges and start values. What Model Exchange adds or changes:

* a ``ModelExchange`` element instead of ``CoSimulation`` (same model identifier and FMU-state
  capabilities; ``needsExecutionTool="false"``);
* after the block's variables (value references 0..N-1; FMI 3.0: ``time`` is N), the continuous
  states (the block's :attr:`~ftc_fmu.core.kernels.KernelBlock.continuous_states`, causality
  ``local``, variability ``continuous``, ``initial="calculated"`` from the parameters), then
  their derivatives ``der(<state>)`` (FMI 2.0: ``derivative=`` the 1-based index of the state;
  FMI 3.0: ``derivative=`` its value reference), and in FMI 3.0 the event indicators (Float64
  locals listed as ``ModelStructure/EventIndicator``); FMI 2.0 gives their number in
  ``numberOfEventIndicators``;
* ``ModelStructure``: the outputs, with ``dependencies`` = the inputs they read in co-simulation
  plus every continuous state (so a state output reads no input, as in co-simulation), the
  derivatives and the initial unknowns (outputs, states, derivatives) without ``dependencies``
  (each may depend on every known: inputs and states);
* FMI 2.0 lists the C sources in ``ModelExchange/SourceFiles``; FMI 3.0 in
  ``sources/buildDescription.xml``.
"""

from __future__ import annotations

from typing import List, Sequence, Tuple
from xml.etree.ElementTree import Element, SubElement

from ..core.errors import FtcFmuError
from ..core.kernels import KernelBlock
from .declaration import FmuDeclaration, me_value_references
from .description_xml import signed_model_description, unit_definitions
from .model_description import model_description
from .model_description3 import model_description3

#: FMI 2.0 ModelExchange attributes (the co-simulation ones that exist in Model Exchange too).
_SHARED_FMI2 = ("canBeInstantiatedOnlyOncePerProcess", "canNotUseMemoryManagementFunctions", "canGetAndSetFMUstate",
                "canSerializeFMUstate")
_SHARED_FMI3 = ("canBeInstantiatedOnlyOncePerProcess", "canGetAndSetFMUState", "canSerializeFMUState",
                "providesDirectionalDerivatives", "providesAdjointDerivatives", "providesPerElementDependencies")


class ModelExchangeError(FtcFmuError, ValueError):
    """A block that cannot be a Model Exchange FMU (it declares no continuous states)."""


def check_model_exchange(block_class: type, fmu_name: str) -> None:
    """Refuse a block without continuous states (only plants are Model Exchange FMUs), in one line."""
    if not (isinstance(block_class, type) and issubclass(block_class, KernelBlock)) or not block_class.continuous_states:
        raise ModelExchangeError(
            f"{fmu_name} cannot be a Model Exchange FMU: its block {block_class.__name__} declares no continuous "
            f"states (continuous_states with kernel_derivatives; only the plants do); build it with --interface cs")


def _units(root: Element, block_class: type) -> None:
    """Add the units of the states and derivatives to ``UnitDefinitions`` (made if missing)."""
    definitions = root.find("UnitDefinitions")
    known: List[str] = [u.get("name") for u in definitions] if definitions is not None else []
    units = list(known)
    for state in block_class.continuous_states:
        for unit in (state.unit, state.derivative_unit):
            if unit and unit not in units:
                units.append(unit)
    if units == known:
        return
    fresh = unit_definitions(units)
    if definitions is not None:
        position = list(root).index(definitions)
        root.remove(definitions)
    else:
        position = list(root).index(root.find("LogCategories"))
    root.insert(position, fresh)


def _model_exchange_element(root: Element, shared: Sequence[str], extra: dict) -> Element:
    cosimulation = root.find("CoSimulation")
    position = list(root).index(cosimulation)
    attributes = {"modelIdentifier": cosimulation.get("modelIdentifier"), "needsExecutionTool": "false", **extra}
    for name in shared:
        if cosimulation.get(name) is not None:
            attributes[name] = cosimulation.get(name)
    root.remove(cosimulation)
    element = Element("ModelExchange", attributes)
    root.insert(position, element)
    return element


def model_description_me2(slave_class: type[FmuDeclaration], guid: str = "",
                          sources: Sequence[str] = ()) -> Element:
    """The FMI 2.0 Model Exchange ``fmiModelDescription`` of ``slave_class``'s plant."""
    block_class = slave_class.block_class
    check_model_exchange(block_class, slave_class.fmu_name)
    root = model_description(slave_class, guid)
    root.set("generationTool", "ftc-fmu (native FMI 2.0 runtime)")
    root.set("numberOfEventIndicators", str(len(block_class.event_indicators)))
    exchange = _model_exchange_element(root, _SHARED_FMI2, {"completedIntegratorStepNotNeeded": "true"})
    if sources:
        files = SubElement(exchange, "SourceFiles")
        for name in sources:
            SubElement(files, "File", name=name)
    _units(root, block_class)
    variables = root.find("ModelVariables")
    state_vr, derivative_vr, _ = me_value_references(block_class, 2)
    first_index = len(variables) + 1
    states = block_class.continuous_states
    for k, state in enumerate(states):
        node = SubElement(variables, "ScalarVariable", {
            "name": state.name, "valueReference": str(state_vr + k), "description": state.description,
            "causality": "local", "variability": "continuous", "initial": "calculated"})
        SubElement(node, "Real", {"unit": state.unit} if state.unit else {})
    for k, state in enumerate(states):
        node = SubElement(variables, "ScalarVariable", {
            "name": f"der({state.name})", "valueReference": str(derivative_vr + k),
            "description": f"time derivative of {state.name}", "causality": "local", "variability": "continuous",
            "initial": "calculated"})
        attributes = {"derivative": str(first_index + k)}
        if state.derivative_unit:
            attributes["unit"] = state.derivative_unit
        SubElement(node, "Real", attributes)
    old = root.find("ModelStructure")
    root.remove(old)
    structure = SubElement(root, "ModelStructure")
    outputs = old.find("Outputs")
    output_indices = [u.get("index") for u in outputs] if outputs is not None else []
    n = len(states)
    if output_indices:
        element = SubElement(structure, "Outputs")
        for unknown in outputs:
            SubElement(element, "Unknown", index=unknown.get("index"),
                       **_me_dependencies(unknown, [str(first_index + k) for k in range(n)]))
    derivatives = SubElement(structure, "Derivatives")
    for k in range(n):
        SubElement(derivatives, "Unknown", index=str(first_index + n + k))
    initial = SubElement(structure, "InitialUnknowns")
    for index in [*output_indices, *(str(first_index + k) for k in range(2 * n))]:
        SubElement(initial, "Unknown", index=index)
    return root


def _me_dependencies(unknown: Element, states: List[str]) -> dict:
    """The ``dependencies`` of an output in Model Exchange: the inputs it reads in co-simulation
    (the CS ``dependencies``) and every continuous state (conservatively: the knowns of ME are the
    inputs and the states). Without a CS ``dependencies`` attribute: none (depends on every known).
    An importer that couples ME FMUs (the orchestrator) then sees a state output as one that reads
    no input, as in co-simulation."""
    cs = unknown.get("dependencies")
    if cs is None:
        return {}
    return {"dependencies": " ".join([*cs.split(), *states])}


def model_description_me3(slave_class: type[FmuDeclaration], token: str = "") -> Element:
    """The FMI 3.0 Model Exchange ``fmiModelDescription`` of ``slave_class``'s plant."""
    block_class = slave_class.block_class
    check_model_exchange(block_class, slave_class.fmu_name)
    root = model_description3(slave_class, token)
    _model_exchange_element(root, _SHARED_FMI3, {"needsCompletedIntegratorStep": "false",
                                                 "providesEvaluateDiscreteStates": "false"})
    _units(root, block_class)
    variables = root.find("ModelVariables")
    state_vr, derivative_vr, indicator_vr = me_value_references(block_class, 3)
    states = block_class.continuous_states
    for k, state in enumerate(states):
        attributes = {"name": state.name, "valueReference": str(state_vr + k), "description": state.description,
                      "causality": "local", "variability": "continuous", "initial": "calculated"}
        if state.unit:
            attributes["unit"] = state.unit
        SubElement(variables, "Float64", attributes)
    for k, state in enumerate(states):
        attributes = {"name": f"der({state.name})", "valueReference": str(derivative_vr + k),
                      "description": f"time derivative of {state.name}", "causality": "local",
                      "variability": "continuous", "initial": "calculated"}
        if state.derivative_unit:
            attributes["unit"] = state.derivative_unit
        attributes["derivative"] = str(state_vr + k)
        SubElement(variables, "Float64", attributes)
    for k, text in enumerate(block_class.event_indicators):
        SubElement(variables, "Float64", {"name": f"event_indicator_{k}", "valueReference": str(indicator_vr + k),
                                          "description": text, "causality": "local", "variability": "continuous",
                                          "initial": "calculated"})
    old = root.find("ModelStructure")
    root.remove(old)
    structure = SubElement(root, "ModelStructure")
    outputs = [u.get("valueReference") for u in old.findall("Output")]
    n = len(states)
    for unknown in old.findall("Output"):
        SubElement(structure, "Output", valueReference=unknown.get("valueReference"),
                   **_me_dependencies(unknown, [str(state_vr + k) for k in range(n)]))
    for k in range(n):
        SubElement(structure, "ContinuousStateDerivative", valueReference=str(derivative_vr + k))
    for vr in [*outputs, *(str(state_vr + k) for k in range(2 * n))]:
        SubElement(structure, "InitialUnknown", valueReference=vr)
    for k in range(len(block_class.event_indicators)):
        SubElement(structure, "EventIndicator", valueReference=str(indicator_vr + k))
    return root


def model_description_me_bytes(slave_class: type[FmuDeclaration], fmi_version: int,
                               sources: Sequence[str] = ()) -> Tuple[bytes, str]:
    """``(modelDescription.xml, GUID or instantiation token)`` of the plant's Model Exchange FMU."""
    if fmi_version == 2:
        return signed_model_description(lambda guid: model_description_me2(slave_class, guid, sources))
    return signed_model_description(lambda token: model_description_me3(slave_class, token))
