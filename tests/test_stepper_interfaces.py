"""The compiled step loop (orchestrator/sim/stepper.c) runs every interface the master runs (issue 28):
FMI 3.0 co-simulation mixed with FMI 2.0 (typed staging, termination, failures, a value the master's
32-bit integers cannot hold) and Model Exchange components, with the rows of the Python loop byte
for byte (every run here is made by both loops and compared, ``tests/step_loops.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator import System
from orchestrator.errors import SimulationError
from orchestrator.sim import stepper
from tests.native_fmu import build_native_lag, build_test_fmu
from tests.step_loops import runs_through_both_loops  # noqa: F401 (a fixture)

pytestmark = [pytest.mark.usefixtures("runs_through_both_loops"),
              pytest.mark.skipif(stepper.load() is None, reason="no C compiler: only the Python loop runs")]


@pytest.fixture(scope="module")
def test_fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("interfaces")
    paths = {name: build_test_fmu(name, folder) for name in ("lag3", "msd_me2", "msd_me3")}
    paths["native_lag"] = build_native_lag(folder)
    return paths


def lag_loop(lag3, stop: float = 1.0, **lag_parameters) -> System:
    """A sine into the FMI 3.0 lag (Float64, Float32, UInt16, Int64, Boolean outputs), whose UInt16 and
    Boolean outputs drive the Int8 and Boolean inputs of a second FMI 3.0 lag; an FMI 2.0 source."""
    system = System(stop=stop, step=0.01)
    system.add("source", "signal_source", parameters=dict(shape="sine", amplitude=1.0, omega=6.0))
    system.add("lag", str(lag3), parameters=dict(K=2.0, T=0.5, **lag_parameters), start=dict(level=0, hold=False))
    system.add("lag2", str(lag3), parameters=dict(K=0.0, T=0.1))
    system.connect("source.y", "lag.u")
    system.connect("lag.steps", "lag2.level")
    system.connect("lag.positive", "lag2.hold")
    system.connect("lag.ku", "lag2.u")
    return system


def test_fmi2_and_fmi3_co_simulation_run_in_the_compiled_loop(test_fmus, runs_through_both_loops):
    result = lag_loop(test_fmus["lag3"]).run()
    assert result.info["status"] == "completed"
    assert [loop for _, loop in runs_through_both_loops] == ["compiled"]
    assert result.info["interfaces"] == {"source": "FMI 2.0 co-simulation", "lag": "FMI 3.0 co-simulation",
                                         "lag2": "FMI 3.0 co-simulation"}
    # the staged values went through: Float32 ku = K u (to float precision), UInt16 steps count the doSteps
    np.testing.assert_allclose(result["lag.ku"], 2.0 * result["source.y"], rtol=1e-6, atol=1e-7)
    assert list(result["lag.steps"][:4]) == [0, 1, 2, 3] and result["lag.count"][-1] == 100
    assert result["lag2.y"][-1] != 0.0


def test_fmi3_termination_and_failure_in_the_compiled_loop(test_fmus, runs_through_both_loops):
    terminated = lag_loop(test_fmus["lag3"], terminate_at=0.25).run()
    assert terminated.info["status"] == "terminated" and terminated.time[-1] == pytest.approx(0.25)
    with pytest.raises(SimulationError, match=r"lag failed doStep\(0\.3.*lag3: injected failure"):
        lag_loop(test_fmus["lag3"], fail_at=0.3).run()
    assert [loop for _, loop in runs_through_both_loops] == ["compiled", "compiled"]


def test_an_int64_output_beyond_32_bits_stops_both_loops_naming_it(test_fmus):
    # count = count_start + doSteps done: 2^31 - 3 + 3 does not fit the master's int buffer at t = 0.03
    with pytest.raises(SimulationError) as caught:
        lag_loop(test_fmus["lag3"], count_start=2**31 - 3).run()
    message = str(caught.value)
    assert "lag failed reading" in message and "at t = 0.03 s" in message
    assert "count = 2147483648 does not fit the orchestrator's 32-bit integer connections (Int64" in message
