"""One FMU per scenario: FMPy's container FMU packs plant, controller, faults and sources.

What is claimed (``orchestrator/container.py`` explains FMPy's container runtime): with the
connections in our Gauss-Seidel order the container gives every input the value our
Gauss-Seidel master gives it, so every output agrees; in the reverse order every input gets
our Jacobi master's value, so every state output (no direct dependency on an input) agrees
with our Jacobi run. "Agrees" is the tolerance of ``test_interop_libcosim`` for the same reason
(time arithmetic only): the container's internal time is the running sum ``t + h + h ...``
while our master uses ``t0 + k h`` (they differ by ~k ulp, ~1e-13 s, seen only by time-dependent
blocks; measured: 0 for demo, arm, pendulum; 2e-13 for the AGV path and the quadrotor).
Both runs start from consistent t0 inputs (``with_consistent_inputs``): the container sets its
internal inputs in initialization mode, our master after it, and an FMU that computes an
output from its inputs at initialization (``halfcar_plant.ddz_c`` at t0) shows the difference.
"""

from __future__ import annotations

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from ftc_fmu.fmu.validation import validate
from orchestrator import Result, ScenarioError, System
from orchestrator.interop.container import connection_order, export_container
from orchestrator.interop.libcosim import clone_system, with_consistent_inputs

from .test_interop_libcosim import SYSTEM_RUNS, TOLERANCE, assert_agree, short_fault_free


def simulate_container(path, system: System, start_values=None) -> Result:
    """Drive the container with FMPy at the scenario's step (every communication point)."""
    raw = fmpy.simulate_fmu(str(path), output_interval=system.step, step_size=system.step,
                            stop_time=system.stop, start_values=start_values or {})
    return Result(raw["time"], {name: raw[name] for name in raw.dtype.names[1:]})


def state_outputs(system: System):
    return [f"{c}.{v.name}" for c in system.components for v in system.description(c).variables.values()
            if v.causality == "output" and v.type == "Real" and not v.dependencies]


@pytest.mark.parametrize("name,stop", SYSTEM_RUNS, ids=[n for n, _ in SYSTEM_RUNS])
def test_gauss_seidel_container_validates_and_reproduces_our_gauss_seidel_master(name, stop, tmp_path):
    system = with_consistent_inputs(short_fault_free(name, stop))
    system.algorithm = "gauss-seidel"
    path = export_container(system, tmp_path / "container.fmu")
    assert validate_fmu(str(path)) == []
    container = simulate_container(path, system)
    ours = system.run()
    assert len(container.time) == len(ours.time)
    assert_agree(ours, container, f"{name}: Gauss-Seidel container vs our master", signals=ours.signals)


@pytest.mark.parametrize("name,stop", SYSTEM_RUNS[:3], ids=[n for n, _ in SYSTEM_RUNS[:3]])
def test_jacobi_container_reproduces_every_state_of_our_jacobi_master(name, stop, tmp_path):
    system = with_consistent_inputs(short_fault_free(name, stop))
    system.algorithm = "jacobi"
    container = simulate_container(export_container(system, tmp_path / "jacobi.fmu"), system)
    ours = system.run()
    states = state_outputs(system)
    assert len(states) >= 2
    assert_agree(ours, container, f"{name}: Jacobi container vs our Jacobi master", signals=states)
    gauss_seidel = clone_system(system)
    gauss_seidel.algorithm = "gauss-seidel"
    other = gauss_seidel.run()
    assert max(np.max(np.abs(other[s] - container[s])) / (1 + np.max(np.abs(other[s]))) for s in states) \
        > 1e3 * TOLERANCE, "the comparison does not tell Jacobi from Gauss-Seidel"


def test_container_passes_the_project_validation_and_exposes_live_parameters(tmp_path):
    """`ftc-fmu validate` (FMPy's validator + default experiment); parameters set from outside act."""
    system = short_fault_free("demo.toml", 2.0)
    path = export_container(system, tmp_path / "demo.fmu")
    verdict = validate(path)
    assert verdict.ok, verdict.line()
    assert verdict.simulated_steps == 2000
    description = fmpy.read_model_description(str(path))
    names = {v.name: v for v in description.modelVariables}
    assert names["plant.x"].unit == "m" and names["controller.kp"].causality == "parameter"
    assert names["plant.f"].causality == "local"  # connected inside the container: start value only
    assert float(names["controller.kp"].start) == system.components["controller"].parameters["kp"]
    container = simulate_container(path, system, start_values={"controller.kp": 7.0})
    changed = clone_system(system)
    changed.components["controller"].parameters["kp"] = 7.0
    ours = with_consistent_inputs(changed).run()
    assert np.array_equal(container["plant.x"], ours["plant.x"])
    assert not np.array_equal(container["plant.x"], system.run()["plant.x"])


def test_connection_order_follows_the_feedthrough_graph():
    system = short_fault_free("demo.toml", 1.0)
    pairs = [(".".join(c.source), ".".join(c.target)) for c in system.connections]
    gs = [pairs[i] for i in connection_order(system, "gauss-seidel")]
    # a connection out of a feedthrough output comes after those into the inputs it reads
    assert gs.index(("reference.y", "controller.r")) < gs.index(("controller.u", "actuator.u_1"))
    assert gs.index(("plant.x", "controller.y")) < gs.index(("controller.u", "actuator.u_1"))
    assert gs.index(("controller.u", "actuator.u_1")) < gs.index(("actuator.y_1", "plant.f"))
    assert [pairs[i] for i in connection_order(system, "jacobi")] == gs[::-1]


def test_algebraic_loops_and_multi_rate_are_refused(tmp_path):
    loop = System(stop=0.1, step=0.01)
    loop.add("a", "pid_controller", parameters={"kp": 0.5}, start={"r": 1.0})
    loop.add("b", "pid_controller", parameters={"kp": 0.5})
    loop.connect("a.u", "b.y")
    loop.connect("b.u", "a.y")
    with pytest.raises(ScenarioError, match="algebraic loop"):
        export_container(loop, tmp_path / "loop.fmu")
    multi = short_fault_free("demo.toml", 1.0)
    multi.components["controller"].rate = 2
    with pytest.raises(ScenarioError, match="multi-rate"):
        export_container(multi, tmp_path / "multi.fmu")
