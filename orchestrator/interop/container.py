"""One co-simulation FMU for a whole scenario, packed with FMPy's container FMU.

:func:`export_container` puts every component of a scenario (plant, controller, fault blocks,
sources) into ONE FMI 2.0 co-simulation FMU made with ``fmpy.container_fmu`` (FMPy >= 0.3.30,
a Rust runtime shipped in FMPy's wheel), so a tool that cannot couple FMUs can still run the
closed loop. The container exposes, under ``component.variable`` names:

* every parameter of every component (start value = the scenario's value, else the FMU's);
* every input that the scenario leaves unconnected (start value = the scenario's start value),
  as a container input; a connected input as a ``local`` with its start value (it holds until
  the first transfer, which matters for a Jacobi coupling at ``t0``);
* every output, with the FMU's unit and dependencies (a container output depends directly on a
  container input only through its own component's direct feedthrough).

What FMPy's container does (``native/container-fmu`` in FMPy), which fixes what it reproduces:

* ``fmi2ExitInitializationMode``: one pass over the connections *in configuration order*
  (get the source output, set the target input), then every component leaves initialization.
* ``fmi2DoStep(t, H)``: internal fixed steps of ``fixedStepSize`` (= the scenario step) until
  ``t + H``; each does ``doStep`` on every component in turn, then one pass over the connections
  in configuration order, then ``time += step`` (the internal time is a running sum).

So the connection order is the coupling algorithm. :func:`export_container` orders them:

* ``algorithm = "gauss-seidel"``: in the order of our Gauss-Seidel schedule (a connection out
  of a direct-feedthrough output comes after the connections into the inputs it reads). Every
  input then gets the value our Gauss-Seidel master gives it: the container reproduces our
  Gauss-Seidel master, outputs included.
* ``algorithm = "jacobi"``: in the reverse order (an output is read before the inputs it reads
  are updated). Every input then gets exactly the value our Jacobi master gives it, so every
  state trajectory is our Jacobi master's; a direct-feedthrough output read from outside after
  a step is evaluated with the inputs just transferred (our Jacobi master records it before).
  A Jacobi container is impossible with an algebraic loop (there is no such order): refused.

The internal time ``t + h + h + ...`` is a running sum, while our master uses ``t0 + k h``; they
differ by rounding (~``k`` ulp), which only time-dependent blocks see. Multi-rate scenarios are
refused (the container has one step). FMPy 0.3.32 writes FMI 2 connection types as ``Real`` /
``Integer`` into ``container.json``, which its runtime rejects; the connections are given the
FMI 3 names (``Float64``/``Int32``) the runtime expects.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import uuid
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple, Union

from ftc_fmu.core.schedule import AlgebraicLoopError, Ports, gauss_seidel_schedule

from ftc_fmu.core.errors import FtcFmuError

from ..errors import ScenarioError
from ..sim.output_folder import OutputLock, check_file_target
from ..sim.system import System

_RUNTIME_TYPES = {"Real": "Float64", "Integer": "Int32", "Enumeration": "Int32"}
#: FMI 3.0 component variable type -> the FMI 2.0 type the container declares it as
_OUTER_TYPES3 = {"Float64": "Real", "Int32": "Integer", "Boolean": "Boolean", "String": "String"}


def connection_order(system: System, algorithm: str) -> List[int]:
    """Indices of ``system.connections`` in the order the container must transfer them."""
    ports = {}
    links = {c.target: c.source for c in system.connections}
    for name in system.components:
        variables = system.description(name).variables
        outputs = {v.name: tuple(v.dependencies or ()) for v in variables.values()
                   if v.causality == "output" and v.type != "String"}
        ports[name] = Ports(tuple(v.name for v in variables.values() if v.causality == "input"), outputs)
    try:
        actions = gauss_seidel_schedule(ports, links)
    except AlgebraicLoopError as exc:
        raise ScenarioError(f"{exc}: a container FMU transfers each connection once per step, so it can "
                            f"reproduce neither Gauss-Seidel nor Jacobi with an algebraic loop", system.source,
                            "connections") from None
    position: Dict[Tuple[str, str], int] = {}
    for index, action in enumerate(actions):
        if action.kind == "set":
            for variable in action.variables:
                position[(action.component, variable)] = index
    order = sorted(range(len(system.connections)), key=lambda i: (position[system.connections[i].target], i))
    if algorithm == "jacobi":
        order.reverse()
    elif algorithm != "gauss-seidel":
        raise ScenarioError(f"algorithm = {algorithm!r}: expected 'gauss-seidel' or 'jacobi'", system.source)
    return order


def _literal(value: Any, fmi_type: str) -> Optional[str]:
    if value is None:
        return None
    if fmi_type == "Boolean":
        return "true" if (value is True or str(value).lower() in ("true", "1")) else "false"
    if fmi_type == "Real":
        return repr(float(value))
    if fmi_type in ("Integer", "Enumeration"):
        return str(int(value))
    return str(value)


def export_container(scenario: Union[str, Path, System], out: Union[str, Path],
                     algorithm: Optional[str] = None, name: Optional[str] = None, validate: bool = False) -> Path:
    """Pack a scenario (TOML path or System) into one co-simulation FMU ``out``; returns its path.

    The FMU is made (and validated) in a temporary folder and moved to ``out`` in one rename:
    on any failure nothing is left at ``out``. ``out`` is locked while it is written.

    Parameters
    ----------
    algorithm : str, optional
        ``"gauss-seidel"`` or ``"jacobi"`` (default: the scenario's); see the module docstring.
    name : str, optional
        The container's model name (default: the scenario file's stem).
    validate : bool
        Check the container with FMPy's validator and a simulation of its default experiment
        (:func:`ftc_fmu.fmu.validation.validate`) before it is moved to ``out``.

    Raises
    ------
    ScenarioError
        The scenario cannot be packed (multi-rate, algebraic loop, an Enumeration without type).
    ContainerValidationError
        ``validate`` and the container does not validate (nothing written).
    OutputError
        ``out`` cannot be written or is being written by another process.
    """
    from fmpy import read_model_description
    from fmpy.container_fmu.config import Component, Configuration
    from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription, Unknown

    from ..sim.scenario import load_scenario

    system = scenario if isinstance(scenario, System) else load_scenario(Path(scenario))
    system.validate()
    algorithm = algorithm or system.algorithm
    if any(spec.rate != 1 for spec in system.components.values()):
        raise ScenarioError("a container FMU steps every component with one fixed step: multi-rate components "
                            "(rate != 1) are not supported", system.source, "components")
    order = connection_order(system, algorithm)
    model_name = name or (Path(system.source).stem if system.source != "<python>" else "container")
    _check_components(system)

    descriptions, components = {}, {}
    for comp_name, spec in system.components.items():
        path = system.fmu_path(spec)
        descriptions[comp_name] = read_model_description(str(path))
        components[comp_name] = Component(name=comp_name, filename=Path(path),
                                          modelDescription=descriptions[comp_name])
    variables = {n: {v.name: v for v in md.modelVariables} for n, md in descriptions.items()}
    is_fmi3 = {n: str(md.fmiVersion).startswith("3") for n, md in descriptions.items()}

    connections = _connections(system, order, components, variables)
    model_variables, mappings, declared_types, exposed = _outer_variables(system, descriptions, components, is_fmi3)
    units = {}
    for md in descriptions.values():
        for unit in md.unitDefinitions:
            units.setdefault(unit.name, unit)
    outputs = _outputs(system, descriptions, exposed)
    token = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "ftc-fmu container " + model_name + " " + algorithm + " " +
                                 " ".join(f"{v.name}={v.start}" for v in model_variables[1:]))) + "}"
    model_description = ModelDescription(
        fmiVersion="2.0", modelName=model_name, instantiationToken=token,
        description=f"ftc-fmu scenario {model_name}: {len(components)} FMUs coupled by FMPy's container FMU "
                    f"({algorithm} connection order, step {system.step:g} s)",
        generationTool="ftc-fmu export-container (fmpy.container_fmu)",
        coSimulation=CoSimulation(modelIdentifier="container_fmu", fixedInternalStepSize=system.step),
        defaultExperiment=DefaultExperiment(startTime=repr(float(system.start)), stopTime=repr(float(system.stop)),
                                            stepSize=repr(float(system.step))),
        modelVariables=model_variables)
    model_description.unitDefinitions = list(units.values())
    model_description.typeDefinitions = list(declared_types.values())
    model_description.outputs = outputs
    model_description.initialUnknowns = [Unknown(variable=u.variable) for u in outputs]
    configuration = Configuration(parallelDoStep=False, modelDescription=model_description,
                                  components=list(components.values()), connections=connections,
                                  variableMappings=mappings)
    return _write_container(configuration, out, validate, system.source)


def _check_components(system: System) -> None:
    """Refuse the components a container FMU cannot hold: Model Exchange components, FMI 3.0 components
    with variables the FMI 2.0 container cannot expose."""
    for comp_name, spec in system.components.items():
        description = system.description(comp_name)
        if description.interface == "model-exchange":
            raise ScenarioError(f"{comp_name} is a Model Exchange component (solver = "
                                f"{spec.solver or 'cvode'!r}), which a container FMU cannot hold: FMPy's container "
                                f"only steps co-simulation FMUs with doStep and has no solver; use an FMU with a "
                                f"co-simulation interface (ours: the CS plant), or export-ssp, which keeps the "
                                f"interface and the solver", system.source, f"{spec.entry}.fmu")
        if description.fmi_major == 3:
            for variable in description.model_description.modelVariables:
                if variable.causality not in ("parameter", "input", "output"):
                    continue
                if variable.type not in _OUTER_TYPES3 or variable.dimensions:
                    kind = f"an FMI 3.0 {variable.type}{' array' if variable.dimensions else ''}"
                    raise ScenarioError(f"{comp_name}.{variable.name} is {kind}, which the FMI 2.0 container FMU "
                                        f"cannot expose (FMI 3.0 components with Float64, Int32, Boolean and String "
                                        f"variables only)", system.source, f"{spec.entry}.fmu")



def _connections(system: System, order: List[int], components: Dict[str, Any], variables: Dict[str, Dict[str, Any]]):
    """The system's connections as FMPy container connections, in ``order`` (see :func:`connection_order`)."""
    import attrs
    from fmpy.container_fmu.config import Connection

    connections = []
    for index in order:
        connection = system.connections[index]
        (src_comp, src_var), (dst_comp, dst_var) = connection.source, connection.target
        source = variables[src_comp][src_var]
        target = variables[dst_comp][dst_var]
        connections.append(Connection(
            components[src_comp], [attrs.evolve(source, type=_RUNTIME_TYPES.get(source.type, source.type))],
            components[dst_comp], [attrs.evolve(target, type=_RUNTIME_TYPES.get(target.type, target.type))]))
    return connections


def _outer_variables(system: System, descriptions: Dict[str, Any], components: Dict[str, Any],
                     is_fmi3: Dict[str, bool]):
    """The container's own variables (``comp.var`` for every parameter, input and output of its FMUs;
    a connected input as a local with its start value), their mappings onto the components' variables,
    the declared types they need and ``{(comp, var): outer variable}``."""
    import attrs
    from fmpy.model_description import ModelVariable

    connected = {c.target for c in system.connections}
    time_variable = ModelVariable(type="Real", variability="continuous", causality="independent", name="time",
                                  description="container time (value reference 0 is the container's time)")
    model_variables = [time_variable]
    mappings: Dict[Any, List[Tuple[Any, Any]]] = {}
    declared_types: Dict[Tuple[str, str], Any] = {}
    exposed: Dict[Tuple[str, str], Any] = {}
    for comp_name, spec in system.components.items():
        for variable in descriptions[comp_name].modelVariables:
            if variable.causality not in ("parameter", "input", "output"):
                continue
            causality, initial, text = variable.causality, None, variable.description
            start = None
            if variable.causality == "parameter":
                start, initial = spec.parameters.get(variable.name, variable.start), "exact"
            elif variable.causality == "input":
                start = spec.start.get(variable.name, variable.start)
                if (comp_name, variable.name) in connected:
                    # driven inside the container; its start value holds until the first transfer
                    # (a Jacobi coupling reads it at t0), so it travels as a local with a start
                    if start is None:
                        continue
                    causality, initial = "local", "exact"
                    text = f"{text or variable.name} (connected inside the container: start value only)"
            elif variable.causality == "output":
                initial = "calculated"
            outer_type = _OUTER_TYPES3[variable.type] if is_fmi3[comp_name] else variable.type
            outer = ModelVariable(type=outer_type, name=f"{comp_name}.{variable.name}",
                                  causality=causality, variability=variable.variability, initial=initial,
                                  start=_literal(start, outer_type), description=text)
            outer.unit, outer.min, outer.max = variable.unit, variable.min, variable.max
            if variable.declaredType is not None:  # an Enumeration needs its type (FMI 2.0 schema)
                outer.declaredType = declared_types.setdefault(
                    (comp_name, variable.declaredType.name), _declared_type(comp_name, variable.declaredType))
            elif variable.type == "Enumeration":
                raise ScenarioError(f"{comp_name}.{variable.name} is an Enumeration without declaredType, which FMI "
                                    f"2.0 requires: the container FMU cannot declare it; fix the FMU "
                                    f"{system.fmu_path(spec)}", system.source, f"components.{comp_name}")
            model_variables.append(outer)
            # the runtime's configuration knows FMI 3 type names only (Float64, Int32): an Enumeration
            # is mapped as Int32 (same fmi2GetInteger/fmi2SetInteger calls), declared as itself above
            key = attrs.evolve(outer, type="Int32") if variable.type == "Enumeration" else outer
            mappings[key] = [(components[comp_name], variable)]
            exposed[(comp_name, variable.name)] = outer
    return model_variables, mappings, declared_types, exposed


def _outputs(system: System, descriptions: Dict[str, Any], exposed: Dict[Tuple[str, str], Any]):
    """The container's ``<Outputs>``: each component output with its direct dependencies on exposed inputs."""
    from fmpy.model_description import Unknown

    outputs = []
    for comp_name in system.components:
        md = descriptions[comp_name]
        for unknown in md.outputs:
            outer = exposed[(comp_name, unknown.variable.name)]
            if unknown.dependencies is None:
                inputs = [v.name for v in md.modelVariables if v.causality == "input"]
            else:
                inputs = [d.name for d in unknown.dependencies if d.causality == "input"]
            dependencies = [exposed[(comp_name, i)] for i in inputs if (comp_name, i) in exposed]
            outputs.append(Unknown(variable=outer, dependencies=dependencies))
    return outputs


def _write_container(configuration, out: Union[str, Path], validate: bool, source: str) -> Path:
    """Make the container FMU of ``configuration`` in a temporary folder, validate it (``validate``),
    and move it to ``out`` (locked while it is written) in one rename."""
    from fmpy.container_fmu.cli import create_container_fmu

    out = check_file_target(Path(out)).resolve()
    with OutputLock(out, file=True, option="OUT"):
        work = Path(tempfile.mkdtemp(prefix="ftc_fmu_container_"))
        partial = out.parent / f".{out.name}.part"
        try:
            (work / "unzipped").mkdir()
            create_container_fmu(configuration, work / "unzipped", work / "container.fmu")
            if validate:
                from ftc_fmu.fmu.validation import validate as validate_fmu

                verdict = validate_fmu(work / "container.fmu")
                if not verdict.ok:
                    raise ContainerValidationError(
                        f"the container FMU of {source} does not validate, so nothing was written to {out}: "
                        + "; ".join(verdict.problems), verdict.problems)
            shutil.copyfile(work / "container.fmu", partial)  # beside out, then one rename: out is whole or absent
            os.replace(partial, out)
        finally:
            shutil.rmtree(work, ignore_errors=True)
            if partial.exists():
                partial.unlink()
    return out


class ContainerValidationError(FtcFmuError):
    """The container FMU made for a scenario fails FMPy's validator or its default experiment;
    nothing was written to the output path. ``problems``: the validator's findings."""

    def __init__(self, message: str, problems: List[str]) -> None:
        super().__init__(message)
        self.problems = list(problems)


def _declared_type(component: str, declared):
    """A copy of a component's SimpleType (e.g. an Enumeration's items) under a container-wide name."""
    import attrs

    return attrs.evolve(declared, name=f"{component}.{declared.name}")
