"""What the orchestrator knows of an FMU before instantiating it: its checked model description.

:class:`FmuDescription` reads an FMI 2.0 or 3.0 FMU (co-simulation or Model Exchange) with FMPy,
checks that it can run on this machine, chooses the interface to run (:func:`select_interface`)
and lists its variables (:class:`Variable`; for FMI 3.0 the types of :data:`FMI3_TYPES`, see
``component_fmi3.py``). The components that run an FMU (``component.py``, ``component_fmi3.py``,
``model_exchange.py``) are built from it by ``interfaces.make_component``.
"""

from __future__ import annotations

import ctypes
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

from ..errors import FmuLoadError, ScenarioError

#: The values of a component's ``interface`` key.
INTERFACES = ("co-simulation", "model-exchange")


def interface_entry(entry: Optional[str]) -> Optional[str]:
    """The scenario entry of the ``interface`` key of the component whose ``fmu`` entry is ``entry``."""
    if entry and entry.endswith(".fmu"):
        return entry[: -len(".fmu")] + ".interface"
    return entry


def select_interface(md, requested: Optional[str], path: Path, source: Optional[str] = None,
                     entry: Optional[str] = None) -> str:
    """The interface to run of the FMU described by ``md``: ``requested``, or by default
    co-simulation if the FMU offers it, else Model Exchange.

    Raises
    ------
    ScenarioError
        ``requested`` is not one of :data:`INTERFACES`.
    FmuLoadError
        The FMU does not offer the requested interface, or offers neither (e.g. FMI 3.0 Scheduled
        Execution only); the message names the file and the interfaces it has.
    """
    offered = [name for name, element in (("co-simulation", md.coSimulation), ("model-exchange", md.modelExchange))
               if element is not None]
    if requested is not None and requested not in INTERFACES:
        raise ScenarioError(f"interface = {requested!r} is not allowed: expected one of {', '.join(INTERFACES)}",
                            source, interface_entry(entry))
    if not offered:
        raise FmuLoadError(f"{path} offers neither co-simulation nor Model Exchange (an FMI {md.fmiVersion} "
                           f"Scheduled Execution FMU?); the orchestrator runs those two interfaces", source, entry)
    if requested is None:
        return offered[0]
    if requested not in offered:
        hint = ("a co-simulation FMU integrates itself: remove interface (and solver)" if requested == "model-exchange"
                else "a Model Exchange FMU is integrated by the orchestrator: remove interface and give solver = "
                     "'rk4' or 'cvode'")
        raise FmuLoadError(f"interface = {requested!r}: {Path(path).name} has no {requested} interface (it offers "
                           f"{', '.join(offered)}); {hint}", source, interface_entry(entry))
    return requested


#: FMI 3.0 type -> (orchestrator type, ctypes type of one value, FMI function suffix)
FMI3_TYPES: Dict[str, Tuple[str, Any, str]] = {
    "Float64": ("Real", ctypes.c_double, "Float64"),
    "Float32": ("Real", ctypes.c_float, "Float32"),
    "Int8": ("Integer", ctypes.c_int8, "Int8"),
    "UInt8": ("Integer", ctypes.c_uint8, "UInt8"),
    "Int16": ("Integer", ctypes.c_int16, "Int16"),
    "UInt16": ("Integer", ctypes.c_uint16, "UInt16"),
    "Int32": ("Integer", ctypes.c_int32, "Int32"),
    "UInt32": ("Integer", ctypes.c_uint32, "UInt32"),
    "Int64": ("Integer", ctypes.c_int64, "Int64"),
    "UInt64": ("Integer", ctypes.c_uint64, "UInt64"),
    "Enumeration": ("Enumeration", ctypes.c_int64, "Int64"),
    "Boolean": ("Boolean", ctypes.c_bool, "Boolean"),
    "String": ("String", ctypes.c_char_p, "String"),
}
#: Implicit ranges of the integer types (used when the variable declares no min/max).
_INTEGER_RANGES = {"Int8": (-2**7, 2**7 - 1), "UInt8": (0, 2**8 - 1), "Int16": (-2**15, 2**15 - 1),
                   "UInt16": (0, 2**16 - 1), "Int32": (-2**31, 2**31 - 1), "UInt32": (0, 2**32 - 1),
                   "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1)}


@dataclass(frozen=True)
class Variable:
    """What the orchestrator needs to know of one model variable."""

    name: str
    value_reference: int
    type: str  # Real, Integer, Boolean, String, Enumeration
    causality: str
    variability: str
    unit: str
    start: Any
    min: Optional[float]
    max: Optional[float]
    description: str
    #: for outputs: names of the inputs it depends on directly (None: depends on every input)
    dependencies: Optional[Tuple[str, ...]] = None
    #: the type as the FMU declares it (FMI 2.0: as ``type``; FMI 3.0: Float64, Int8, ...)
    fmi_type: str = ""


class FmuDescription:
    """The model description of an FMU file, checked for FMI 2.0 or 3.0 on this platform.

    ``interface``: ``"co-simulation"`` or ``"model-exchange"`` (None: co-simulation if the FMU has
    it, else Model Exchange); see :func:`select_interface`.
    """

    def __init__(self, path: Path, source: Optional[str] = None, entry: Optional[str] = None,
                 interface: Optional[str] = None) -> None:
        import fmpy
        from fmpy import platform as this_platform

        self.path = Path(path)
        where = dict(source=source, entry=entry)
        if not self.path.is_file():
            raise FmuLoadError(f"FMU file {self.path} does not exist", **where)
        if not zipfile.is_zipfile(self.path):
            raise FmuLoadError(f"{self.path} is not an FMU: it is not a zip archive", **where)
        from .archives import check_members

        try:
            with zipfile.ZipFile(self.path) as archive:
                names = check_members(archive, self.path, "FMU", **where)
        except zipfile.BadZipFile as exc:
            raise FmuLoadError(f"{self.path} is a corrupt zip archive: {exc}", **where) from None
        if "modelDescription.xml" not in names:
            raise FmuLoadError(f"{self.path} is not an FMU: it has no modelDescription.xml", **where)
        try:
            md = fmpy.read_model_description(str(self.path))
        except Exception as exc:
            reason = " ".join(str(exc).split())  # FMPy's schema findings come on several lines
            raise FmuLoadError(f"{self.path}: modelDescription.xml cannot be read: {reason}", **where) from None
        if not str(md.fmiVersion).startswith(("2.", "3.")):
            raise FmuLoadError(f"{self.path} is an FMI {md.fmiVersion} FMU; FMI 2.0 and 3.0 FMUs (co-simulation or "
                               f"Model Exchange) can be orchestrated", **where)
        #: 2 or 3
        self.fmi_major = int(str(md.fmiVersion)[0])
        #: "co-simulation" or "model-exchange": the interface the orchestrator runs
        self.interface = select_interface(md, interface, self.path, source, entry)
        kind = md.coSimulation if self.interface == "co-simulation" else md.modelExchange
        self.model_description = md
        self.model_identifier = kind.modelIdentifier
        # FMI 2.0 names the platform folder "linux64", FMI 3.0 "x86_64-linux" (FMPy's platform_tuple)
        folder = fmpy.platform_tuple if self.fmi_major == 3 else this_platform
        binary = f"binaries/{folder}/{self.model_identifier}{fmpy.sharedLibraryExtension}"
        if binary not in names:
            present = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2})
            has_sources = any(n.startswith("sources/") for n in names)
            raise FmuLoadError(f"{self.path} has no binary for this machine: FMI {md.fmiVersion} needs {binary}; "
                               f"its binaries are for {', '.join(present) or 'no platform'}"
                               + (" (it has sources: `fmpy compile` builds the binary)" if has_sources else ""),
                               **where)
        self.can_get_set_state = bool(kind.canGetAndSetFMUstate)
        self.variables: Dict[str, Variable] = {}
        #: variables the orchestrator cannot exchange (FMI 3.0 Binary, Clock, arrays), with the reason
        self.unsupported: Dict[str, str] = {}
        if self.fmi_major == 3:
            self.variables, self.unsupported = fmi3_variables(md)
        inputs = [v.name for v in md.modelVariables if v.causality == "input"]
        deps: Dict[str, Optional[Tuple[str, ...]]] = {}
        for unknown in md.outputs:
            if unknown.dependencies is None:
                deps[unknown.variable.name] = None
            else:
                deps[unknown.variable.name] = tuple(d.name for d in unknown.dependencies if d.causality == "input")
        for v in md.modelVariables if self.fmi_major == 2 else ():
            dependencies = None
            if v.causality == "output":
                dependencies = deps.get(v.name)
                if dependencies is None:  # no dependencies attribute: depends on every input
                    dependencies = tuple(inputs)
            self.variables[v.name] = Variable(
                name=v.name, value_reference=v.valueReference, type=v.type, causality=v.causality,
                variability=v.variability, unit=(v.unit or (v.declaredType.unit if v.declaredType else None) or ""),
                start=v.start, min=optional_float(v.min), max=optional_float(v.max), description=v.description or "",
                dependencies=dependencies, fmi_type=v.type)
        experiment = md.defaultExperiment
        self.default_step = optional_float(experiment.stepSize) if experiment else None
        self.default_stop = optional_float(experiment.stopTime) if experiment else None

    def names(self, causality: str) -> List[str]:
        """Variable names with ``causality`` (input, output, parameter, ...), in file order."""
        return [v.name for v in self.variables.values() if v.causality == causality]


def optional_float(value: Any) -> Optional[float]:
    """``value`` (a number or the text of one, as FMPy gives attributes) as a float; None if absent or not a number."""
    if value is None:
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def fmi3_variables(md) -> Tuple[Dict[str, Variable], Dict[str, str]]:
    """The variables of an FMI 3.0 model description, and those left out with the reason.

    Returns
    -------
    (variables, unsupported)
        ``variables``: name -> :class:`Variable` (``type`` the orchestrator type, ``fmi_type`` the
        FMI 3.0 type); ``unsupported``: name -> why it is not offered (Binary, Clock, arrays).
    """
    variables: Dict[str, Variable] = {}
    unsupported: Dict[str, str] = {}
    inputs = [v.name for v in md.modelVariables if v.causality == "input" and _supported(v) is None]
    deps: Dict[str, Optional[Tuple[str, ...]]] = {}
    for unknown in md.outputs:
        if unknown.dependencies is None:
            deps[unknown.variable.name] = None
        else:
            deps[unknown.variable.name] = tuple(d.name for d in unknown.dependencies if d.causality == "input")
    for v in md.modelVariables:
        reason = _supported(v)
        if reason is not None:
            unsupported[v.name] = reason
            continue
        kind = FMI3_TYPES[v.type][0]
        dependencies = None
        if v.causality == "output":
            dependencies = deps.get(v.name)
            if dependencies is None:  # no dependencies attribute: depends on every input
                dependencies = tuple(inputs)
        low, high = optional_float(v.min), optional_float(v.max)
        if v.type in _INTEGER_RANGES:
            implicit = _INTEGER_RANGES[v.type]
            low = implicit[0] if low is None else low
            high = implicit[1] if high is None else high
        unit = v.unit or (v.declaredType.unit if v.declaredType is not None and hasattr(v.declaredType, "unit") else None)
        variables[v.name] = Variable(
            name=v.name, value_reference=v.valueReference, type=kind, causality=v.causality,
            variability=v.variability, unit=unit or "", start=v.start, min=low, max=high,
            description=v.description or "", dependencies=dependencies, fmi_type=v.type)
    return variables, unsupported


def _supported(v) -> Optional[str]:
    """None if variable ``v`` can be exchanged, else why not."""
    if v.type not in FMI3_TYPES:
        return f"FMI 3.0 {v.type} variables are not supported by the orchestrator"
    if v.dimensions:
        return "FMI 3.0 array variables (<Dimension>) are not supported by the orchestrator"
    if v.causality == "independent":
        return "the independent variable (time)"
    return None
