"""ftc-fmu orchestrator: fixed-step co-simulation of FMI 2.0 co-simulation FMUs with FMPy.

Modules, one concept each: ``component`` (one FMU instance, batched ctypes calls), ``system``
(components, connections, validation), ``scenario`` (TOML files), ``master`` (Gauss-Seidel and
Jacobi fixed-step algorithms), ``recorder`` (arrays, streamed CSV), ``result``, ``export``
(units sidecar, Parquet, MATLAB), ``metrics``, ``plotting`` (figure sets, overlays of runs),
``logs``, ``run`` (scenario end to end), ``cli`` and ``plot_cli``.
"""

from .errors import FmuLoadError, ScenarioError, SimulationError
from .results.result import Result
from .sim.run import run_scenario
from .sim.scenario import load_scenario, parse_scenario
from .sim.system import System, UnconnectedInputWarning

__all__ = ["System", "Result", "load_scenario", "parse_scenario", "run_scenario", "ScenarioError",
           "SimulationError", "FmuLoadError", "UnconnectedInputWarning"]
