"""ftc-fmu orchestrator: fixed-step co-simulation of FMI 2.0 and 3.0 FMUs, co-simulation and Model
Exchange, loaded with FMPy and called through ctypes.

Sub-packages, bottom up (each imports only those before it, and ``errors``/``logs``):

``fmu``        the FMUs: description, status codes, one adapter per FMI version and interface, archives
``figures``    the figure schema (FigureSpec, no matplotlib) and plotting
``results``    the result, its units sidecar, its formats (Parquet, MAT), metrics
``sim``        the system description, scenario files, the masters and their C step loop, the
               recorder, running a system, output folders
``campaign``   campaigns of many runs: design, worker, results, runner
``interop``    SSP, FMPy container FMUs, libcosim, native-against-Python comparison
``cli``        the ``ftc-fmu`` commands (one module per command group)

The public names below are re-exported from where they live.
"""

from .errors import FmuLoadError, ScenarioError, SimulationError
from .results.result import Result
from .sim.scenario import load_scenario, parse_scenario, run_scenario
from .sim.system import System, UnconnectedInputWarning

__all__ = ["System", "Result", "load_scenario", "parse_scenario", "run_scenario", "ScenarioError",
           "SimulationError", "FmuLoadError", "UnconnectedInputWarning"]
