"""SSP 1.0 (System Structure and Parameterization) export and import of a co-simulation system.

Export (:func:`export_ssp`) writes a standard ``.ssp`` archive::

    SystemStructure.ssd        the system: components, connectors, connections, parameter bindings
    resources/<fmu>.fmu        every FMU the system uses (one file per distinct FMU)
    resources/<comp>.ssv       parameter sets, only with ``parameter_files=True`` (else inline)

Mapping of a scenario (:class:`~orchestrator.sim.system.System`) onto SSP 1.0:

* each component -> ``ssd:Component`` (``type="application/x-fmu-sharedlibrary"``,
  ``source="resources/<fmu>.fmu"``, ``implementation="CoSimulation"`` or ``"ModelExchange"``:
  the interface the scenario runs; FMI 2.0 and 3.0 FMUs; an ME component's solver settings
  travel in our annotation, ``ftc:Component solver= substeps= tolerance=``) with one ``ssd:Connector`` per input, output and parameter
  of the FMU, typed ``ssc:Real`` (with the FMU's ``unit``), ``ssc:Integer``, ``ssc:Boolean`` or
  ``ssc:String``. Units whose SI base-unit exponents can be derived from the unit string are
  also declared in ``ssd:Units``.
* parameter values and input start values -> one ``ssd:ParameterBinding`` per component with an
  ``ssv:ParameterSet`` (inline in ``ssd:ParameterValues``, or a ``.ssv`` file). SSP parameter
  bindings may set any initial value, so input start values travel the same way.
* connections -> ``ssd:Connection``; a ``through = "fault"`` placement is already two ordinary
  connections in a System (``ctrl.u -> fault.u_1``, ``fault.y_1 -> plant.f``).
* start and stop time -> ``ssd:DefaultExperiment``. SSP 1.0 has no element for the step or the
  master algorithm, so they are annotations: ``org.ftc-fmu.scenario`` (ours: step, algorithm,
  loop solver, rates, and the output/figures/metrics tables as JSON) and
  ``com.opensimulationplatform`` (``osp:FixedStepAlgorithm baseStepSize`` and per component
  ``osp:StepSizeHint``), which libcosim reads, so ``libcosim`` runs an exported SSP as it is.

Import (:func:`import_ssp`) reads any flat SSP 1.0 system of FMU components (ours or not): it
validates ``SystemStructure.ssd`` (and ``.ssv`` files) against the SSP 1.0 XML schemas bundled
with FMPy, checks every connector against its FMU (kind, type, unit), applies inline and
``.ssv`` parameter bindings (on components or on the system, with the ``component.variable``
names of SSP), and returns a :class:`System` that runs like a TOML scenario. What our master
cannot do is refused with a message naming the element: nested systems, connections to the
system's own connectors, linear transformations and unit conversions on connections, parameter
mappings.
"""

from __future__ import annotations

import atexit
import json
import math
import os
import shutil
import tempfile
import zipfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Dict, Iterable, Iterator, List, Optional, Tuple, Union

from ftc_fmu.fmu.units import base_unit

from ..errors import FmuLoadError, ScenarioError
from ..figures.schema import FigureSpec
from ..sim.output_folder import OutputLock, check_file_target
from ..sim.system import System

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
    "ssb": "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "ftc": "urn:ftc-fmu:ssp-annotation:1.0",
}
#: The annotation type of our own experiment settings.
FTC_ANNOTATION = "org.ftc-fmu.scenario"
#: The annotation type libcosim reads (fixed-step algorithm and step size hints).
OSP_ANNOTATION = "com.opensimulationplatform"
FMU_TYPE = "application/x-fmu-sharedlibrary"
#: The name of every component's parameter set: one named set for the whole system. SSP 1.0 lets
#: a tool pick parameter sets by name; ecos and the OSP tools apply *one* name across all the
#: components (their examples use "initialValues"), so sets named per component would leave all
#: but one component at its FMU defaults there. Our importer and libcosim apply every binding.
PARAMETER_SET = "initialValues"
_KINDS = {"input": "input", "output": "output", "parameter": "parameter", "calculatedParameter": "calculatedParameter"}
_SSC_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")


#: ssd:Component implementation of each interface the orchestrator runs
_IMPLEMENTATIONS = {"co-simulation": "CoSimulation", "model-exchange": "ModelExchange"}


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def schema_dir() -> Path:
    """The folder of the SSP 1.0 XML schemas bundled with FMPy."""
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "ssp" / "schema"


_SCHEMAS: Dict[str, Any] = {}


def _schema(name: str):
    from lxml import etree

    if name not in _SCHEMAS:
        _SCHEMAS[name] = etree.XMLSchema(file=str(schema_dir() / name))
    return _SCHEMAS[name]


def schema_problems(document, schema: str = "SystemStructureDescription.xsd") -> List[str]:
    """Problems of an XML document (lxml tree or element) against an SSP 1.0 schema; [] if valid."""
    validator = _schema(schema)
    if validator.validate(document):
        return []
    return [f"line {entry.line}: {entry.message}" for entry in validator.error_log]


# ---------------------------------------------------------------------------------------- export
def _literal(value: Any, fmi_type: str) -> str:
    if fmi_type == "Real":
        return repr(float(value))  # shortest repr: reads back to the same double
    if fmi_type in ("Integer", "Enumeration"):
        return str(int(value))
    if fmi_type == "Boolean":
        return "true" if value else "false"
    return str(value)


def _resolve_system(scenario: Union[str, Path, System]) -> System:
    from ..sim.scenario import load_scenario

    system = scenario if isinstance(scenario, System) else load_scenario(Path(scenario))
    system.validate()
    return system


def _parameter_set(name: str, values: Dict[str, Any], description) -> Any:
    from lxml import etree

    parameter_set = etree.Element(_q("ssv", "ParameterSet"), nsmap={"ssv": NS["ssv"]},
                                  attrib={"version": "1.0", "name": name})
    parameters = etree.SubElement(parameter_set, _q("ssv", "Parameters"))
    for key, value in values.items():
        variable = description.variables[key]
        parameter = etree.SubElement(parameters, _q("ssv", "Parameter"), name=key)
        kind = "Integer" if variable.type == "Enumeration" else variable.type
        typed = etree.SubElement(parameter, _q("ssv", kind), value=_literal(value, variable.type))
        if kind == "Real" and variable.unit:
            typed.set("unit", variable.unit)
    return parameter_set


def _annotation(parent, annotation_type: str):
    from lxml import etree

    annotations = parent.find(_q("ssd", "Annotations"))
    if annotations is None:
        annotations = etree.SubElement(parent, _q("ssd", "Annotations"))
    return etree.SubElement(annotations, _q("ssc", "Annotation"), type=annotation_type)


def build_ssd(system: System, fmu_sources: Dict[str, str], parameter_files: bool = False):
    """The ``SystemStructure.ssd`` tree of a validated system and its ``.ssv`` trees.

    Parameters
    ----------
    system : System
        A validated system.
    fmu_sources : dict
        Component name -> ``source`` URI of its FMU inside the archive.
    parameter_files : bool
        Write parameter sets as ``resources/<component>.ssv`` files instead of inline.

    Returns
    -------
    (tree, {archive path: ssv tree})
    """
    from lxml import etree

    name = Path(system.source).stem if system.source and system.source != "<python>" else "system"
    root = etree.Element(_q("ssd", "SystemStructureDescription"),
                         nsmap={k: NS[k] for k in ("ssd", "ssc", "ssv", "osp", "ftc")},
                         attrib={"version": "1.0", "name": name, "generationTool": "ftc-fmu"})
    ssd_system = etree.SubElement(root, _q("ssd", "System"), name=name)
    elements = etree.SubElement(ssd_system, _q("ssd", "Elements"))
    ssv_files: Dict[str, Any] = {}
    units: Dict[str, Tuple[Dict[str, int], float]] = {}
    for comp_name, spec in system.components.items():
        description = system.description(comp_name)
        component = etree.SubElement(elements, _q("ssd", "Component"),
                                     attrib={"name": comp_name, "type": FMU_TYPE, "source": fmu_sources[comp_name],
                                             "implementation": _IMPLEMENTATIONS[description.interface]})
        connectors = etree.SubElement(component, _q("ssd", "Connectors"))
        for variable in description.variables.values():
            if variable.causality not in _KINDS:
                continue
            connector = etree.SubElement(connectors, _q("ssd", "Connector"), name=variable.name,
                                         kind=_KINDS[variable.causality])
            if variable.description:
                connector.set("description", variable.description)
            if variable.type == "Enumeration":
                etree.SubElement(connector, _q("ssc", "Integer"))
                continue
            typed = etree.SubElement(connector, _q("ssc", variable.type))
            if variable.type == "Real" and variable.unit:
                typed.set("unit", variable.unit)
                base = base_unit(variable.unit)
                if base is not None:
                    units[variable.unit] = base
        values = dict(spec.parameters)
        values.update(spec.start)
        if values:
            bindings = etree.SubElement(component, _q("ssd", "ParameterBindings"))
            parameter_set = _parameter_set(PARAMETER_SET, values, description)
            if parameter_files:
                path = f"resources/{comp_name}.ssv"
                ssv_files[path] = etree.ElementTree(parameter_set)
                etree.SubElement(bindings, _q("ssd", "ParameterBinding"), source=path)
            else:
                binding = etree.SubElement(bindings, _q("ssd", "ParameterBinding"))
                etree.SubElement(binding, _q("ssd", "ParameterValues")).append(parameter_set)
        ours_attributes = {}
        if spec.rate != 1:
            osp = _annotation(component, OSP_ANNOTATION)
            etree.SubElement(osp, _q("osp", "StepSizeHint"), value=repr(float(system.step * spec.rate)))
            ours_attributes["rate"] = str(spec.rate)
        if description.interface == "model-exchange":  # the orchestrator's solver: ours only
            from ..fmu.model_exchange import DEFAULT_SOLVER

            ours_attributes["solver"] = spec.solver or DEFAULT_SOLVER
            if spec.substeps is not None:
                ours_attributes["substeps"] = str(spec.substeps)
            if spec.tolerance is not None:
                ours_attributes["tolerance"] = repr(float(spec.tolerance))
        if ours_attributes:
            ours = _annotation(component, FTC_ANNOTATION)
            etree.SubElement(ours, _q("ftc", "Component"), attrib=ours_attributes)
    if system.connections:
        connections = etree.SubElement(ssd_system, _q("ssd", "Connections"))
        for connection in system.connections:
            etree.SubElement(connections, _q("ssd", "Connection"), attrib={
                "startElement": connection.source[0], "startConnector": connection.source[1],
                "endElement": connection.target[0], "endConnector": connection.target[1]})
    if units:
        units_element = etree.SubElement(root, _q("ssd", "Units"))
        for unit_name in sorted(units):
            exponents, factor = units[unit_name]
            unit = etree.SubElement(units_element, _q("ssc", "Unit"), name=unit_name)
            base = etree.SubElement(unit, _q("ssc", "BaseUnit"), {k: str(v) for k, v in exponents.items()})
            if factor != 1.0:
                base.set("factor", repr(factor))
    experiment = etree.SubElement(root, _q("ssd", "DefaultExperiment"),
                                  startTime=repr(float(system.start)), stopTime=repr(float(system.stop)))
    osp = _annotation(experiment, OSP_ANNOTATION)
    algorithm = etree.SubElement(osp, _q("osp", "Algorithm"))
    etree.SubElement(algorithm, _q("osp", "FixedStepAlgorithm"), baseStepSize=repr(float(system.step)))
    ours = _annotation(root, FTC_ANNOTATION)
    scenario = etree.SubElement(ours, _q("ftc", "Scenario"), attrib={
        "step": repr(float(system.step)), "algorithm": system.algorithm, "loopSolver": system.loop_solver,
        "loopTolerance": repr(float(system.loop_tolerance)), "loopMaxIterations": str(system.loop_max_iterations),
        "allowNonfinite": "true" if system.allow_nonfinite else "false"})
    if system.metrics_stop is not None and system.metrics_stop != system.stop:
        # the stop time the metric windows were written for (the run is shorter): kept on the round trip
        scenario.set("metricsStop", repr(float(system.metrics_stop)))
    extras = {"output": {"record": system.record, "decimation": system.decimation,
                         "folder": str(system.output_folder) if system.output_folder else None},
              "figures": [f.to_dict() for f in system.figures],
              "metrics": system.metrics}
    scenario.text = json.dumps(extras, sort_keys=True)
    return etree.ElementTree(root), ssv_files


def export_ssp(scenario: Union[str, Path, System], out: Union[str, Path], parameter_files: bool = False) -> Path:
    """Write scenario (a TOML file or a System) as an SSP 1.0 archive ``out``; returns its path.

    The SSD (and every ``.ssv``) is checked against the SSP 1.0 schemas before it is written.
    """
    from lxml import etree

    system = _resolve_system(scenario)
    out = Path(out)
    fmu_sources: Dict[str, str] = {}
    archive_names: Dict[Path, str] = {}
    for comp_name, spec in system.components.items():
        path = system.fmu_path(spec).resolve()
        if path not in archive_names:
            stem, index = path.stem, 1
            candidate = f"resources/{stem}.fmu"
            while candidate in archive_names.values():
                index += 1
                candidate = f"resources/{stem}_{index}.fmu"
            archive_names[path] = candidate
        fmu_sources[comp_name] = archive_names[path]
    tree, ssv_files = build_ssd(system, fmu_sources, parameter_files)
    problems = schema_problems(tree)
    for name, ssv in ssv_files.items():
        problems += [f"{name} {p}" for p in schema_problems(ssv, "SystemStructureParameterValues.xsd")]
    if problems:  # a bug of ours, never the user's: say so
        raise RuntimeError("the SSD written for the SSP export does not validate against the SSP 1.0 schema: "
                           + "; ".join(problems))
    check_file_target(out)
    with OutputLock(out, file=True, option="OUT"):
        partial = out.parent / f".{out.name}.part"
        try:  # written beside the target and moved into place: never a half-written archive at out
            with zipfile.ZipFile(partial, "w", compression=zipfile.ZIP_DEFLATED) as archive:
                archive.writestr("SystemStructure.ssd", etree.tostring(tree, xml_declaration=True, encoding="UTF-8",
                                                                       pretty_print=True))
                for name, ssv in ssv_files.items():
                    archive.writestr(name, etree.tostring(ssv, xml_declaration=True, encoding="UTF-8",
                                                          pretty_print=True))
                for path, name in archive_names.items():
                    archive.write(path, name)
            os.replace(partial, out)
        finally:
            if partial.exists():
                partial.unlink()
    return out


# ---------------------------------------------------------------------------------------- import
_EXTRACTED_SSPS: List[str] = []
#: The .ssp archive each extraction folder of :data:`_EXTRACTED_SSPS` came from.
_SSP_OF_FOLDER: Dict[str, str] = {}


@contextmanager
def errors_name_the_ssp() -> Iterator[None]:
    """Re-raise an :class:`FmuLoadError` about an FMU inside an extracted SSP so that it names the
    ``.ssp`` and the member (``plant.ssp: resources/plant.fmu is a corrupt FMU: ...``), not the
    temporary folder the archive was unpacked into, which is gone when the process ends."""
    try:
        yield
    except FmuLoadError as exc:
        message = str(exc)
        for folder, ssp in _SSP_OF_FOLDER.items():
            prefix = folder.rstrip("/\\") + os.sep
            if prefix in message:
                raise FmuLoadError(f"{ssp}: {message.replace(prefix, '')}") from None
        raise


def remove_extracted_ssps() -> None:
    """Delete every folder this process extracted SSP archives into (also run at exit)."""
    while _EXTRACTED_SSPS:
        folder = _EXTRACTED_SSPS.pop()
        _SSP_OF_FOLDER.pop(folder, None)
        shutil.rmtree(folder, ignore_errors=True)


atexit.register(remove_extracted_ssps)


def _open_ssd(path: Path) -> Tuple[Path, Path]:
    """(folder the SSD's relative URIs resolve against, SSD file) of an .ssp, .ssd or folder."""
    if not path.exists():
        raise ScenarioError(f"SSP file {path} does not exist")
    if path.is_dir():
        ssd = path / "SystemStructure.ssd"
        if not ssd.is_file():
            raise ScenarioError(f"{path} has no SystemStructure.ssd", str(path))
        return path, ssd
    if path.suffix.lower() == ".ssd":
        return path.parent, path
    if not zipfile.is_zipfile(path):
        raise ScenarioError(f"{path} is not an SSP: it is not a zip archive", str(path))
    from ..fmu.archives import check_members, extract

    try:
        with zipfile.ZipFile(path) as archive:
            names = check_members(archive, path, "SSP", str(path))
    except zipfile.BadZipFile as exc:
        raise ScenarioError(f"{path} is a corrupt SSP archive: {exc}", str(path)) from None
    if "SystemStructure.ssd" not in names:
        raise ScenarioError(f"{path} is not an SSP: it has no SystemStructure.ssd at its root", str(path))
    folder = extract(path, "SSP", "ftc_fmu_ssp_", str(path))
    _EXTRACTED_SSPS.append(folder)
    _SSP_OF_FOLDER[folder] = str(path)
    return Path(folder), Path(folder) / "SystemStructure.ssd"


def _parse_xml(path: Path, source: str, schema: str):
    from lxml import etree

    try:
        tree = etree.parse(str(path))
    except etree.XMLSyntaxError as exc:
        raise ScenarioError(f"{path.name} is not well-formed XML: {exc}", source) from None
    problems = schema_problems(tree, schema)
    if problems:
        more = f" (and {len(problems) - 5} more)" if len(problems) > 5 else ""
        raise ScenarioError(f"{path.name} does not validate against the SSP 1.0 schema {schema}: "
                            + "; ".join(problems[:5]) + more, source)
    return tree


def _resolve_uri(base: Path, uri: str, source: str, entry: str) -> Path:
    from urllib.parse import unquote, urlparse

    parsed = urlparse(uri)
    if parsed.scheme in ("", "file"):
        text = unquote(parsed.path if parsed.scheme == "file" else uri)
        path = Path(text)
        return path if path.is_absolute() else (base / path)
    raise ScenarioError(f"source = {uri!r}: only relative paths and file: URIs are supported", source, entry)


def _typed_value(parameter, source: str, entry: str) -> Tuple[str, Any]:
    for kind in _SSC_TYPES:
        element = parameter.find(_q("ssv", kind))
        if element is None:
            continue
        text = element.get("value")
        if kind == "Real":
            return kind, float(text)
        if kind == "Integer":
            return kind, int(text)
        if kind == "Boolean":
            return kind, text.strip() in ("true", "1")
        if kind == "String":
            return kind, text
        raise ScenarioError(f"parameter {parameter.get('name')!r}: ssv:{kind} values are not supported",
                            source, entry)
    raise ScenarioError(f"parameter {parameter.get('name')!r} has no value", source, entry)


def _parameter_values(binding, base: Path, source: str, entry: str) -> List[Tuple[str, str, Any, Optional[str]]]:
    """(name, ssv type, value, unit) of a ``ssd:ParameterBinding``, inline or from its .ssv file."""
    if binding.find(_q("ssd", "ParameterMapping")) is not None:
        raise ScenarioError("ssd:ParameterMapping is not supported: give the values under their variable names",
                            source, entry)
    binding_type = binding.get("type", "application/x-ssp-parameter-set")
    if binding_type != "application/x-ssp-parameter-set":
        raise ScenarioError(f"parameter binding type {binding_type!r} is not supported", source, entry)
    if binding.get("sourceBase", "SSD") != "SSD":
        raise ScenarioError("sourceBase = 'component' is not supported: give .ssv paths relative to the SSD",
                            source, entry)
    sets = []
    if binding.get("source"):
        ssv_path = _resolve_uri(base, binding.get("source"), source, entry)
        if not ssv_path.is_file():
            raise ScenarioError(f"parameter file {binding.get('source')!r} is not in the SSP", source, entry)
        sets.append(_parse_xml(ssv_path, source, "SystemStructureParameterValues.xsd").getroot())
    values = binding.find(_q("ssd", "ParameterValues"))
    if values is not None:
        sets += values.findall(_q("ssv", "ParameterSet"))
    prefix = binding.get("prefix", "")
    result = []
    for parameter_set in sets:
        for parameter in parameter_set.iterfind(f"{_q('ssv', 'Parameters')}/{_q('ssv', 'Parameter')}"):
            kind, value = _typed_value(parameter, source, entry)
            unit = None
            real = parameter.find(_q("ssv", "Real"))
            if real is not None:
                unit = real.get("unit")
            result.append((prefix + parameter.get("name"), kind, value, unit))
    return result


def _connector_type(connector) -> Tuple[Optional[str], Optional[str]]:
    for kind in _SSC_TYPES:
        element = connector.find(_q("ssc", kind))
        if element is not None:
            return kind, element.get("unit")
    return None, None


def _annotations(element, annotation_type: str) -> Iterable[Any]:
    annotations = element.find(_q("ssd", "Annotations"))
    if annotations is None:
        return []
    return [a for a in annotations.findall(_q("ssc", "Annotation")) if a.get("type") == annotation_type]


def _child(annotation, prefix: str, tag: str):
    for child in annotation:
        if isinstance(child.tag, str) and (child.tag == _q(prefix, tag) or child.tag.endswith("}" + tag)):
            return child
    return None


def import_ssp(path: Union[str, Path], stop: Optional[float] = None, step: Optional[float] = None) -> System:
    """Read an SSP 1.0 archive (or an .ssd file, or a folder with SystemStructure.ssd) as a System.

    Parameters
    ----------
    path
        The ``.ssp`` archive; FMUs are extracted once per process.
    stop, step : float, optional
        Override the stop time and the base communication step (s). Needed when the SSP gives
        no ``DefaultExperiment stopTime`` / no step (our annotation, libcosim's
        ``osp:FixedStepAlgorithm``, or else the smallest default step of its FMUs).

    Raises
    ------
    ScenarioError
        The SSP is invalid or uses what the orchestrator cannot run; the message names the element.
    """
    path = Path(path)
    source = str(path)
    base, ssd_path = _open_ssd(path)
    root = _parse_xml(ssd_path, source, "SystemStructureDescription.xsd").getroot()
    ssd_system = root.find(_q("ssd", "System"))
    system_name = ssd_system.get("name")
    where = f"System {system_name!r}"

    start, stop_time, base_step, settings, extras = _read_experiment(root, source)
    components = _read_elements(ssd_system, base, source, where)
    declared_stop = stop_time
    if stop is not None:
        stop_time = stop
    if stop_time is None:
        raise ScenarioError("the SSP gives no ssd:DefaultExperiment stopTime: pass a stop time", source,
                            "ssd:DefaultExperiment")
    system = System(start=start, stop=stop_time, step=base_step or 1.0,
                    algorithm=settings.get("algorithm", "gauss-seidel"),
                    loop_solver=settings.get("loopSolver", "error"), source=source, base_dir=path.parent)
    if "loopTolerance" in settings:
        system.loop_tolerance = settings["loopTolerance"]
    if "loopMaxIterations" in settings:
        system.loop_max_iterations = settings["loopMaxIterations"]
    system.allow_nonfinite = settings.get("allowNonfinite", False)
    system.metrics_stop = settings.get("metricsStop", declared_stop)
    for name, info in components.items():
        system.add(name, str(info["fmu"].resolve()), entry=info["entry"], rate=info["rate"],
                   interface=info["interface"], **info["solver_keys"])
    if step is not None:
        system.step = step
    elif base_step is None:
        steps = [system.description(n).default_step for n in components]
        steps = [s for s in steps if s]
        if not steps:
            raise ScenarioError("the SSP gives no step (no org.ftc-fmu.scenario or com.opensimulationplatform "
                                "annotation) and its FMUs have no default step: pass a step", source,
                                "ssd:DefaultExperiment")
        system.step = min(steps)

    _check_against_fmus(system, components, source)
    _connect(system, ssd_system, components, source)
    _apply_extras(system, extras, source)
    return system


def _read_experiment(root, source: str) -> Tuple[float, Optional[float], Optional[float], Dict[str, Any],
                                                    Dict[str, Any]]:
    """``(start, stop, base step, settings, extras)`` of the SSD: ``ssd:DefaultExperiment`` (stop and
    step None where it gives none), our ``org.ftc-fmu.scenario`` annotation (settings: step,
    algorithm, loop solver, ...; extras: output, figures, metrics), libcosim's
    ``osp:FixedStepAlgorithm`` step."""
    experiment = root.find(_q("ssd", "DefaultExperiment"))
    start, stop_time = 0.0, None
    if experiment is not None:
        start = _number(experiment.get("startTime", "0"), source, "ssd:DefaultExperiment@startTime", "a time (s)")
        if experiment.get("stopTime"):
            stop_time = _number(experiment.get("stopTime"), source, "ssd:DefaultExperiment@stopTime", "a time (s)")
    settings: Dict[str, Any] = {}
    extras: Dict[str, Any] = {}
    for annotation in _annotations(root, FTC_ANNOTATION):
        scenario = _child(annotation, "ftc", "Scenario")
        if scenario is not None:
            settings, extras = _scenario_annotation(scenario, source)
    base_step = settings.get("step")
    if base_step is None and experiment is not None:
        for annotation in _annotations(experiment, OSP_ANNOTATION):
            algorithm = _child(annotation, "osp", "Algorithm")
            fixed = _child(algorithm, "osp", "FixedStepAlgorithm") if algorithm is not None else None
            if fixed is not None and fixed.get("baseStepSize"):
                base_step = _number(fixed.get("baseStepSize"), source,
                                    f"ssd:DefaultExperiment/{OSP_ANNOTATION}/osp:FixedStepAlgorithm@baseStepSize",
                                    "a step (s)", positive=True)
    return start, stop_time, base_step, settings, extras


def _read_elements(ssd_system, base: Path, source: str, where: str) -> Dict[str, Dict[str, Any]]:
    """The FMU components of ``ssd:System`` as read from the SSD (name -> FMU, rate, step hint,
    connectors, parameter values, interface and solver keys), with the system-level parameter values
    added to their components."""
    elements = ssd_system.find(_q("ssd", "Elements"))
    if elements is None or not len(elements):
        raise ScenarioError(f"{where} has no elements", source, "ssd:System/ssd:Elements")
    components: Dict[str, Dict[str, Any]] = {}
    for element in elements:
        if isinstance(element.tag, str):
            components[element.get("name")] = _read_component(element, base, source)
    for index, binding in enumerate(ssd_system.iterfind(f"{_q('ssd', 'ParameterBindings')}/"
                                                        f"{_q('ssd', 'ParameterBinding')}")):
        entry = f"{where}/ssd:ParameterBinding[{index}]"
        for name, kind, value, unit in _parameter_values(binding, base, source, entry):
            component, _, variable = name.partition(".")
            if component not in components or not variable:
                raise ScenarioError(f"system parameter {name!r}: expected 'component.variable' with one of the "
                                    f"components {', '.join(components)}", source, entry)
            components[component]["bindings"].append((variable, kind, value, unit))
    return components


def _read_component(element, base: Path, source: str) -> Dict[str, Any]:
    """One ``ssd:Component`` element: its FMU, rate, step hint, connectors, parameter values, interface
    and solver keys (checked against the FMU later, by :func:`_check_against_fmus`)."""
    tag = element.tag.split("}")[-1]
    entry = f"ssd:{tag} {element.get('name')!r}"
    if tag == "System":
        raise ScenarioError("nested systems are not supported: flatten the SSP into one system of FMU "
                            "components", source, entry)
    if tag != "Component":
        raise ScenarioError(f"ssd:{tag} elements are not supported (only FMU components)", source, entry)
    if element.get("type", FMU_TYPE) != FMU_TYPE:
        raise ScenarioError(f"component type {element.get('type')!r} is not supported: only {FMU_TYPE}",
                            source, entry)
    implementation = element.get("implementation", "any")
    if implementation == "ScheduledExecution":
        raise ScenarioError("implementation = 'ScheduledExecution' is not supported: the orchestrator runs "
                            "co-simulation and Model Exchange FMUs", source, entry)
    interface = {"CoSimulation": "co-simulation", "ModelExchange": "model-exchange"}.get(implementation)
    fmu = _resolve_uri(base, element.get("source"), source, entry)
    if not fmu.is_file():
        raise ScenarioError(f"source = {element.get('source')!r}: no such FMU in the SSP", source, entry)
    rate = 1
    solver_keys: Dict[str, Any] = {}
    for annotation in _annotations(element, FTC_ANNOTATION):
        ours = _child(annotation, "ftc", "Component")
        if ours is not None and ours.get("rate"):
            rate = _integer(ours.get("rate"), source, f"{entry}/{FTC_ANNOTATION}/ftc:Component@rate",
                            "an integer >= 1 (base steps per step of this component)", minimum=1)
        if ours is not None and ours.get("solver"):  # checked with the FMU (System.validate)
            solver_keys["solver"] = ours.get("solver")
            if ours.get("substeps"):
                solver_keys["substeps"] = _integer(ours.get("substeps"), source,
                                                   f"{entry}/{FTC_ANNOTATION}/ftc:Component@substeps",
                                                   "an integer >= 1 (RK4 sub-steps per step)", minimum=1)
            if ours.get("tolerance"):
                solver_keys["tolerance"] = _number(ours.get("tolerance"), source,
                                                   f"{entry}/{FTC_ANNOTATION}/ftc:Component@tolerance",
                                                   "CVode's relative tolerance", positive=True)
    hint = None
    for annotation in _annotations(element, OSP_ANNOTATION):
        hint_element = _child(annotation, "osp", "StepSizeHint")
        if hint_element is not None:
            hint = _number(hint_element.get("value"), source, f"{entry}/{OSP_ANNOTATION}/osp:StepSizeHint@value",
                           "a step (s)", positive=True)
    connectors = {}
    for connector in element.iterfind(f"{_q('ssd', 'Connectors')}/{_q('ssd', 'Connector')}"):
        connectors[connector.get("name")] = (connector.get("kind"),) + _connector_type(connector)
    bindings = []
    for index, binding in enumerate(element.iterfind(f"{_q('ssd', 'ParameterBindings')}/"
                                                     f"{_q('ssd', 'ParameterBinding')}")):
        bindings += _parameter_values(binding, base, source, f"{entry}/ssd:ParameterBinding[{index}]")
    return dict(fmu=fmu, rate=rate, hint=hint, connectors=connectors, bindings=bindings, entry=entry,
                interface=interface, solver_keys=solver_keys)


def _check_against_fmus(system: System, components: Dict[str, Dict[str, Any]], source: str) -> None:
    """Connectors, parameter values and step hints of ``components`` checked against their FMUs, the
    values and rates set on ``system``."""
    for name, info in components.items():
        description = system.description(name)
        spec = system.components[name]
        if info["hint"] is not None and info["rate"] == 1:
            ratio = info["hint"] / system.step
            if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
                raise ScenarioError(f"osp:StepSizeHint {info['hint']:g} s is not a multiple of the base step "
                                    f"{system.step:g} s", source, info["entry"])
            spec.rate = int(round(ratio))
        for connector, (kind, ssc_type, unit) in info["connectors"].items():
            entry = f"{info['entry']}/ssd:Connector {connector!r}"
            variable = description.variables.get(connector)
            if variable is None:
                raise ScenarioError(f"connector {connector!r} is not a variable of {description.path.name}",
                                    source, entry)
            allowed = {"input": ("input",), "output": ("output",), "parameter": ("parameter",),
                       "calculatedParameter": ("calculatedParameter",), "inout": ("input", "output")}[kind]
            if variable.causality not in allowed:
                raise ScenarioError(f"connector {connector!r} is declared {kind} but the FMU variable is "
                                    f"{variable.causality}", source, entry)
            fmi_type = "Integer" if variable.type == "Enumeration" else variable.type
            if ssc_type is not None and ssc_type != fmi_type:
                raise ScenarioError(f"connector {connector!r} is declared ssc:{ssc_type} but the FMU variable is "
                                    f"{variable.type}", source, entry)
            if unit and variable.unit and unit != variable.unit:
                raise ScenarioError(f"connector {connector!r} has unit {unit!r} but the FMU variable has unit "
                                    f"{variable.unit!r}; unit conversion is not supported", source, entry)
        for variable_name, kind, value, unit in info["bindings"]:
            entry = f"{info['entry']}/ssd:ParameterBinding {variable_name!r}"
            variable = description.variables.get(variable_name)
            if variable is None:
                raise ScenarioError(f"parameter {variable_name!r} is not a variable of {description.path.name}",
                                    source, entry)
            if unit and variable.unit and unit != variable.unit:
                raise ScenarioError(f"parameter {variable_name!r} is given in {unit!r} but the FMU variable is in "
                                    f"{variable.unit!r}; unit conversion is not supported", source, entry)
            if variable.type == "Real" and kind == "Integer":
                value = float(value)
            if variable.causality == "input":
                spec.start[variable_name] = value
            else:
                spec.parameters[variable_name] = value


def _connect(system: System, ssd_system, components: Dict[str, Dict[str, Any]], source: str) -> None:
    """The ``ssd:Connections`` of the SSD, checked (component to component, no transformation, same
    unit), as connections of ``system``."""
    connections = ssd_system.find(_q("ssd", "Connections"))
    for index, connection in enumerate(connections if connections is not None else []):
        if not isinstance(connection.tag, str):
            continue
        entry = f"ssd:Connection[{index}]"
        start_element, end_element = connection.get("startElement"), connection.get("endElement")
        if not start_element or not end_element:
            raise ScenarioError("connections to the system's own connectors are not supported: connect "
                                "component to component", source, entry)
        if connection.find(_q("ssc", "LinearTransformation")) is not None or \
                connection.find(_q("ssd", "LinearTransformation")) is not None or \
                any(connection.find(_q("ssc", t)) is not None for t in ("BooleanMappingTransformation",
                                                                        "IntegerMappingTransformation",
                                                                        "EnumerationMappingTransformation")):
            raise ScenarioError("transformations on connections are not supported", source, entry)
        start_connector, end_connector = connection.get("startConnector"), connection.get("endConnector")
        for element_name in (start_element, end_element):
            if element_name not in components:
                raise ScenarioError(f"unknown element {element_name!r}; components: {', '.join(components)}",
                                    source, entry)
        if connection.get("suppressUnitConversion", "false") not in ("true", "1"):
            start_unit = _unit_of(system, components, start_element, start_connector)
            end_unit = _unit_of(system, components, end_element, end_connector)
            if start_unit and end_unit and start_unit != end_unit:
                raise ScenarioError(f"{start_element}.{start_connector} is in {start_unit!r} but "
                                    f"{end_element}.{end_connector} is in {end_unit!r}; unit conversion is not "
                                    f"supported", source, entry)
        system.connect(f"{start_element}.{start_connector}", f"{end_element}.{end_connector}", entry=entry)


def _apply_extras(system: System, extras: Dict[str, Any], source: str) -> None:
    """What our annotation carries besides the experiment: recording, output folder, figures, metrics."""
    output = extras.get("output") or {}
    if output.get("record"):
        system.record = list(output["record"])
    system.decimation = output.get("decimation") or 1
    if output.get("folder"):
        try:
            system.output_folder = _output_folder(output["folder"], source)
        except ScenarioError as error:  # only an error if the run would write there (no --out)
            system.output_folder_error = error
    system.figures = [FigureSpec.from_dict(f) for f in extras.get("figures", [])]
    system.metrics = dict(extras.get("metrics") or {})


def _output_folder(text: str, source: str) -> Path:
    """The output folder an imported SSP asks for, resolved inside the working directory (a
    foreign file may not choose where this process writes)."""
    folder = Path(text)
    cwd = Path.cwd().resolve()
    resolved = (cwd / folder).resolve()
    if folder.is_absolute() or resolved != cwd and cwd not in resolved.parents:
        raise ScenarioError(f"output folder {text!r} is not allowed: the output folder of an imported SSP must be "
                            f"a relative path inside the working directory {cwd} (no absolute path, no '..' out "
                            f"of it); give an output folder with --out", source,
                            f"{FTC_ANNOTATION}/ftc:Scenario output.folder")
    return resolved.relative_to(cwd) if resolved != cwd else Path(".")


def _number(text: Any, source: str, entry: str, what: str, positive: bool = False) -> float:
    """A finite number read from an SSD attribute; :class:`ScenarioError` naming ``entry`` otherwise."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value) or (positive and value <= 0):
        raise ScenarioError(f"{text!r} is not allowed: expected {what}, a finite number{' > 0' if positive else ''}",
                            source, entry)
    return value


def _integer(text: Any, source: str, entry: str, what: str, minimum: int = 0) -> int:
    """An integer read from an SSD attribute; :class:`ScenarioError` naming ``entry`` otherwise."""
    try:
        value = int(str(text).strip())
    except (TypeError, ValueError):
        value = None
    if value is None or value < minimum:
        raise ScenarioError(f"{text!r} is not allowed: expected {what}", source, entry)
    return value


def _scenario_annotation(scenario, source: str) -> Tuple[Dict[str, Any], Dict[str, Any]]:
    """Checked settings (step, algorithm, loop solver ...) and extras (output, figures, metrics)
    of our ``org.ftc-fmu.scenario`` annotation; every bad value is a :class:`ScenarioError`
    naming the attribute or key and what is allowed."""
    from ..sim.system import ALGORITHMS, LOOP_SOLVERS

    where = f"{FTC_ANNOTATION}/ftc:Scenario"
    attributes = dict(scenario.attrib)
    settings: Dict[str, Any] = {}
    if "step" in attributes:
        settings["step"] = _number(attributes["step"], source, f"{where}@step", "the base step (s)", positive=True)
    for key, allowed in (("algorithm", ALGORITHMS), ("loopSolver", LOOP_SOLVERS)):
        if key in attributes:
            if attributes[key] not in allowed:
                raise ScenarioError(f"{attributes[key]!r} is not allowed: expected one of {', '.join(allowed)}",
                                    source, f"{where}@{key}")
            settings[key] = attributes[key]
    if "metricsStop" in attributes:
        settings["metricsStop"] = _number(attributes["metricsStop"], source, f"{where}@metricsStop", "a time (s)")
    if "loopTolerance" in attributes:
        settings["loopTolerance"] = _number(attributes["loopTolerance"], source, f"{where}@loopTolerance",
                                            "a tolerance", positive=True)
    if "loopMaxIterations" in attributes:
        settings["loopMaxIterations"] = _integer(attributes["loopMaxIterations"], source,
                                                 f"{where}@loopMaxIterations", "an integer >= 1", minimum=1)
    if "allowNonfinite" in attributes:
        if attributes["allowNonfinite"] not in ("true", "false", "1", "0"):
            raise ScenarioError(f"{attributes['allowNonfinite']!r} is not allowed: expected true or false", source,
                                f"{where}@allowNonfinite")
        settings["allowNonfinite"] = attributes["allowNonfinite"] in ("true", "1")
    text = scenario.text if scenario.text and scenario.text.strip() else "{}"
    try:
        extras = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ScenarioError(f"the annotation's text is not valid JSON ({exc}): expected an object with output, "
                            f"figures and metrics", source, where) from None
    if not isinstance(extras, dict):
        raise ScenarioError(f"the annotation's text is a JSON {type(extras).__name__}: expected an object with "
                            f"output, figures and metrics", source, where)
    output = extras.get("output") or {}
    if not isinstance(output, dict):
        raise ScenarioError("output must be an object { record, decimation, folder }", source, f"{where} output")
    record = output.get("record")
    if record is not None and (not isinstance(record, list) or not all(isinstance(r, str) for r in record)):
        raise ScenarioError("output.record must be a list of 'component.variable' strings", source,
                            f"{where} output.record")
    decimation = output.get("decimation")
    if decimation is not None and (isinstance(decimation, bool) or not isinstance(decimation, int) or decimation < 1):
        raise ScenarioError(f"output.decimation = {decimation!r} is not allowed: expected an integer >= 1", source,
                            f"{where} output.decimation")
    if output.get("folder") is not None and not isinstance(output["folder"], str):
        raise ScenarioError("output.folder must be a string (a relative folder)", source, f"{where} output.folder")
    figures = extras.get("figures") or []
    if not isinstance(figures, list):
        raise ScenarioError("figures must be a list of { name, title, panels }", source, f"{where} figures")
    for index, figure in enumerate(figures):
        entry = f"{where} figures[{index}]"
        if not isinstance(figure, dict) or not isinstance(figure.get("name"), str):
            raise ScenarioError("a figure must be an object with a name (string), title and panels", source, entry)
        if not isinstance(figure.get("title", ""), str):
            raise ScenarioError("title must be a string", source, f"{entry}.title")
        panels = figure.get("panels", [])
        if not isinstance(panels, list) or not all(isinstance(p, dict) for p in panels):
            raise ScenarioError("panels must be a list of objects { signals: [...] }", source, f"{entry}.panels")
        for p_index, panel in enumerate(panels):
            signals = panel.get("signals", [])
            if not isinstance(signals, list) or not all(isinstance(x, str) for x in signals):
                raise ScenarioError("signals must be a list of 'component.variable' strings", source,
                                    f"{entry}.panels[{p_index}].signals")
            xs = panel.get("x", [])
            if not isinstance(xs, (str, list)) or (isinstance(xs, list) and not all(isinstance(x, str) for x in xs)):
                raise ScenarioError("x must be a 'component.variable' string or a list of them", source,
                                    f"{entry}.panels[{p_index}].x")
            for key in ("xlim",):
                if key in panel and (not isinstance(panel[key], list) or len(panel[key]) != 2
                                     or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                for v in panel[key])):
                    raise ScenarioError(f"{key} must be [low, high] numbers", source, f"{entry}.panels[{p_index}].{key}")
            if "vlines" in panel and (not isinstance(panel["vlines"], list) or not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) for v in panel["vlines"])):
                raise ScenarioError("vlines must be a list of numbers (s)", source, f"{entry}.panels[{p_index}].vlines")
    metrics = extras.get("metrics") or {}
    if not isinstance(metrics, dict):
        raise ScenarioError("metrics must be an object of name: { kind, signal, ... }", source, f"{where} metrics")
    extras = {"output": output, "figures": figures, "metrics": metrics}
    return settings, extras


def _unit_of(system: System, components, element: str, connector: str) -> str:
    declared = components[element]["connectors"].get(connector)
    if declared and declared[2]:
        return declared[2]
    variable = system.description(element).variables.get(connector)
    return variable.unit if variable is not None else ""


def run_ssp(path: Union[str, Path], **kwargs: Any):
    """Import an SSP and run it with :func:`orchestrator.run_scenario` (same keyword arguments)."""
    from ..sim.scenario import run_scenario

    with errors_name_the_ssp():
        return run_scenario(import_ssp(path, stop=kwargs.pop("stop", None), step=kwargs.pop("step", None)),
                            **kwargs)
