"""libcosim (the Open Simulation Platform's C++ master, via libcosimpy) runs our systems.

Each shipped system (``SYSTEM_RUNS``: the demo and a fault-free short run of one scenario of
every family in ``scenarios/``) is exported as SSP and run by libcosim's own SSP loader, in a
subprocess (``python -m orchestrator.libcosim``, see its docstring for why), and compared with
our Jacobi master on the same system with the same step.

Tolerance. libcosim and our Jacobi master apply the same coupling (every input held over
``[t_k, t_k+1)`` at the source output of ``t_k`` computed from the inputs of ``t_k-1``) once
both start from consistent ``t0`` inputs (``with_consistent_inputs``; libcosim's initialization
makes them consistent itself). The only remaining difference is time arithmetic: libcosim
counts integer nanoseconds and passes ``h_k = fl(t_k+1) - fl(t_k)`` to ``fmi2DoStep``, which
differs from ``h`` by up to one ulp of ``t`` (relative 2^-52 t / h ~ 1e-13 for t <= 2 s,
h = 1 ms). Over N <= 2000 steps these perturbations add up to O(N eps) ~ 1e-13 relative, which
is what we measure (demo 5e-15 m, arm 9e-14, halfcar 2e-11 N on tyre forces of ~1e3 N).
We allow ``1e-9 (1 + max|y|)`` per signal: 1e4 above the measured worst case, and at least 1e3
below the smallest *algorithmic* difference, one step of coupling delay, which the test checks
by requiring Gauss-Seidel and libcosim to differ by more than ``1e3`` times the tolerance.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path
from typing import List, Tuple

import numpy as np
import pytest

from orchestrator import Result, ScenarioError, load_scenario
from orchestrator.interop.libcosim import clone_system, libcosim_missing, run_libcosim, with_consistent_inputs
from orchestrator.interop.ssp import export_ssp

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"

#: (scenario, stop time in s): the demo and one short run per system family. A family that
#: exists in ``scenarios/`` but is not listed is covered by its first scenario file (1 s).
LISTED_RUNS: List[Tuple[str, float]] = [
    ("demo.toml", 2.0),
    ("arm/case1.toml", 1.0),
    ("halfcar/s1_active_faultfree.toml", 1.0),
    ("agv/dlc_pos_ppc.toml", 1.0),
    ("mimo/pend_nominal.toml", 1.0),
    ("mimo/quad_nominal.toml", 0.5),
]


def _system_runs() -> List[Tuple[str, float]]:
    runs = list(LISTED_RUNS)
    listed_families = {Path(name).parts[0] for name, _ in runs if "/" in name}
    for family in sorted(p for p in SCENARIOS.iterdir() if p.is_dir()):
        files = sorted(family.glob("*.toml"))
        if family.name not in listed_families and files:
            runs.append((str(files[0].relative_to(SCENARIOS)), 1.0))
    return runs


SYSTEM_RUNS = _system_runs()
TOLERANCE = 1e-9
_FAULT_EFFECT = re.compile(r"^effect_\d+$")


def short_fault_free(name: str, stop: float):
    """The scenario cut to ``stop`` seconds with every fault effect set to ``none``.

    Skips (with the reason) if the scenario file does not exist or does not load: the paper
    systems are written in parallel and may not be ready.
    """
    path = SCENARIOS / name
    if not path.is_file():
        pytest.skip(f"{name} does not exist (yet)")
    try:
        system = load_scenario(path)
        system.stop = min(system.stop, system.start + stop)
        system.decimation = 1
        for component, spec in system.components.items():
            for parameter in system.description(component).names("parameter"):
                if _FAULT_EFFECT.match(parameter):
                    spec.parameters[parameter] = "none"
        system.validate()
    except ScenarioError as exc:
        pytest.skip(f"{name} does not load: {exc}")
    return system


def assert_agree(ours: Result, theirs: Result, what: str, signals=None) -> float:
    """Every common signal agrees within TOLERANCE (1 + max|y|); returns the worst scaled error."""
    names = signals or [n for n in theirs.signals if n in ours.signals]
    assert names, "no common signals"
    assert np.array_equal(ours.time, theirs.time)
    worst = 0.0
    for name in names:
        a, b = np.asarray(ours[name], float), np.asarray(theirs[name], float)
        assert np.all(np.isfinite(b)), f"{what}: {name} is not finite"
        scale = 1.0 + np.max(np.abs(a))
        error = np.max(np.abs(a - b)) / scale
        assert error <= TOLERANCE, f"{what}: {name} differs by {error * scale:.3g} (scale {scale:.3g})"
        worst = max(worst, error)
    return worst


def largest_difference(ours: Result, theirs: Result) -> float:
    names = [n for n in theirs.signals if n in ours.signals]
    return max(np.max(np.abs(ours[n] - theirs[n])) / (1.0 + np.max(np.abs(ours[n]))) for n in names)


needs_libcosim = pytest.mark.skipif(libcosim_missing() is not None, reason=str(libcosim_missing()))


def run_isolated(target: Path, out: Path, *extra: str) -> Result:
    completed = subprocess.run([sys.executable, "-m", "orchestrator.libcosim", str(target), str(out), *extra],
                               capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert completed.returncode == 0, completed.stderr[-3000:]
    return Result.from_csv(out)


@needs_libcosim
@pytest.mark.parametrize("name,stop", SYSTEM_RUNS, ids=[n for n, _ in SYSTEM_RUNS])
def test_libcosim_runs_the_exported_ssp_like_our_jacobi_master(name, stop, tmp_path):
    """libcosim loads our SSP export (its own parser) and reproduces our Jacobi run (see module doc)."""
    system = short_fault_free(name, stop)
    consistent = with_consistent_inputs(system)
    consistent.algorithm = "jacobi"
    ssp = export_ssp(consistent, tmp_path / "system.ssp")
    theirs = run_isolated(ssp, tmp_path / "libcosim.csv")
    ours = consistent.run()
    assert len(theirs.time) == int(round((system.stop - system.start) / system.step)) + 1
    assert_agree(ours, theirs, f"{name}: libcosim vs our Jacobi master")
    gauss_seidel = clone_system(consistent)
    gauss_seidel.algorithm = "gauss-seidel"
    assert largest_difference(gauss_seidel.run(), theirs) > 1e3 * TOLERANCE, \
        "the tolerance does not tell Jacobi from Gauss-Seidel"


@needs_libcosim
def test_libcosim_through_the_c_api_and_with_a_multi_rate_controller(tmp_path):
    """The demo built call by call through libcosimc (the SSP only carries the system to the child
    process), and with the controller at 4 base steps
    (``osp:StepSizeHint``, libcosim's decimation) against our multi-rate Jacobi master."""
    system = with_consistent_inputs(short_fault_free("demo.toml", 1.0))
    system.algorithm = "jacobi"
    api = run_isolated(export_ssp(system, tmp_path / "demo.ssp"), tmp_path / "api.csv", "--via", "api")
    assert_agree(system.run(), api, "demo via the C API")

    multi = clone_system(system)
    multi.components["controller"].rate = 4
    multi.components["reference"].parameters["t_start"] = 0.0105  # the step lands between controller steps
    ssp = export_ssp(multi, tmp_path / "multi.ssp")
    theirs = run_isolated(ssp, tmp_path / "multi.csv")
    ours = multi.run()
    u = ours["controller.u"]
    assert all(np.all(u[k:k + 4] == u[k]) for k in range(0, 1000, 4)) and np.ptp(u) > 1.0  # held between steps
    assert_agree(ours, theirs, "demo with a controller at rate 4")


@needs_libcosim
def test_step_that_is_not_whole_nanoseconds_is_refused():
    system = short_fault_free("demo.toml", 1.0)
    system.step = 1e-3 / 3
    system.stop = 1e-3
    with pytest.raises(ScenarioError, match="not a whole number of nanoseconds"):
        run_libcosim(system, via="api")
