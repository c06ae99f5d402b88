"""The component class that runs an FMU, by FMI version and interface.

==============  ========================  ================================================
FMI version     interface                 component
==============  ========================  ================================================
2.0             co-simulation             :class:`orchestrator.fmu.component.Component`
3.0             co-simulation             :class:`orchestrator.fmu.component_fmi3.Fmi3Component`
2.0, 3.0        Model Exchange            :mod:`orchestrator.fmu.model_exchange` (integrated
                                          by the solver the scenario chooses)
==============  ========================  ================================================

An FMU with both interfaces runs as co-simulation unless the scenario asks for
``interface = "model-exchange"`` (:func:`orchestrator.fmu.description.select_interface`). FMI 3.0
Scheduled Execution is not run.
"""

from __future__ import annotations

from typing import Any

from .component import Component
from .component_fmi3 import Fmi3Component
from .description import FmuDescription
from .model_exchange import model_exchange_component


def make_component(name: str, description: FmuDescription, spec: Any = None) -> Component:
    """The component that runs ``description``'s FMU as ``name`` (``spec``: its
    :class:`~orchestrator.sim.system.ComponentSpec`, which carries a Model Exchange component's solver)."""
    if description.interface == "co-simulation":
        if description.fmi_major == 2:
            return Component(name, description)
        return Fmi3Component(name, description)
    return model_exchange_component(name, description, spec)
