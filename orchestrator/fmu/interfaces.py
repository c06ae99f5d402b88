"""Which interface of an FMU the orchestrator runs, and the component class that runs it.

==============  ========================  ================================================
FMI version     interface                 component
==============  ========================  ================================================
2.0             co-simulation             :class:`orchestrator.component.Component`
3.0             co-simulation             :class:`orchestrator.component_fmi3.Fmi3Component`
2.0, 3.0        Model Exchange            :mod:`orchestrator.model_exchange` (integrated by
                                          the solver the scenario chooses)
==============  ========================  ================================================

An FMU with both interfaces runs as co-simulation unless the scenario asks for
``interface = "model-exchange"``. FMI 3.0 Scheduled Execution is not run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional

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


def make_component(name: str, description, spec: Any = None):
    """The component that runs ``description``'s FMU as ``name`` (``spec``: its
    :class:`~orchestrator.system.ComponentSpec`, which carries a Model Exchange component's solver)."""
    if description.interface == "co-simulation":
        if description.fmi_major == 2:
            from .component import Component

            return Component(name, description)
        from .component_fmi3 import Fmi3Component

        return Fmi3Component(name, description)
    from .model_exchange import model_exchange_component

    return model_exchange_component(name, description, spec)
