"""The seven scenarios of ``scenarios/hosys/expected_failures`` fail the way their spec says.

Spec ``high_order_deadzone.md``: the paper's printed gain sets (§7.1, "optional known-fail
tests"), the Jacobi master on these loops (§6: "offer Jacobi only as a known-fail scenario") and
actuator saturation, which the theory does not cover (§4). Each test runs the scenario file
through the orchestrator (some with a shorter stop time, past the documented failure) and checks
the documented failure: where the controller leaves its funnel (``funnel_violation``, a running
count of the points outside any funnel) and how the run ends.

``ex1_jacobi`` differs from the spec's number: the spec's 2-step-delay emulation leaves the
funnel at 3.9 s; the orchestrator's Jacobi master has the loop escape at 1.69 s (the plant's state
leaves the floating-point range) with both funnels still held at every recorded point. Both are
failures well inside the 6 s horizon; the difference is reported in the scenario file's header.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Tuple

import numpy as np
import pytest

from orchestrator import Result, SimulationError, load_scenario, run_scenario

HOSYS = Path(__file__).resolve().parents[1] / "scenarios" / "hosys"
FAILURES = HOSYS / "expected_failures"
EXPECTED = ("ex1_paper_set", "ex2_paper_set", "ex2_paper_literal", "ex1_jacobi", "ex2_jacobi", "ex1_saturation",
            "ex2_saturation")


def _run(name: str, stop: Optional[float] = None) -> Tuple[Result, Optional[SimulationError]]:
    """Run the scenario (no files written); return the (partial) result and the error, if any."""
    try:
        return run_scenario(FAILURES / f"{name}.toml", stop=stop, write=False, plots=False), None
    except SimulationError as error:
        assert error.result is not None
        return error.result, error


def _first_violation(result: Result, controller: str) -> Optional[float]:
    count = result[f"{controller}.funnel_violation"]
    return float(result.time[np.argmax(count > 0)]) if (count > 0).any() else None


@pytest.fixture(autouse=True)
def _fmus(fmu):
    for name in ("hosys_two_tone_reference", "hosys_coupled_pendulum_plant", "hosys_plant3",
                 "hosys_ppf_nn_controller4", "hosys_ppf_nn_controller3", "actuator_fault_1", "actuator_fault_2"):
        fmu(name)


def test_the_expected_failures_have_their_own_folder():
    """Exactly the seven KNOWN-FAIL files are in expected_failures/, and none is left beside the working ones."""
    assert sorted(p.stem for p in FAILURES.glob("*.toml")) == sorted(EXPECTED)
    for path in FAILURES.glob("*.toml"):
        assert path.read_text(encoding="utf-8").startswith("# KNOWN-FAIL"), path.name
        assert load_scenario(path).output_folder == Path("results/hosys/expected_failures") / path.stem
    for path in HOSYS.glob("*.toml"):
        assert "KNOWN-FAIL" not in path.read_text(encoding="utf-8"), path.name


def test_example1_paper_set_leaves_the_funnel_before_10_ms():
    """§7.1: with the printed gains xi_3 and xi_4 pass 1 at 1.69e-4 s: funnel_violation > 0 before 0.01 s."""
    result, _ = _run("ex1_paper_set")
    first = _first_violation(result, "ctrl1")
    assert first is not None and first < 0.01


def test_example2_paper_set_leaves_the_funnel_before_half_a_second():
    """§7.1: paper set with rho_3,0 = 6, eps = 0: funnel_violation > 0 before 0.5 s."""
    result, _ = _run("ex2_paper_set")
    first = _first_violation(result, "ctrl")
    assert first is not None and first < 0.5


def test_example2_as_printed_violates_its_funnel_at_t0():
    """§7.1: e_3(0) = -4.458 lies outside rho_3(0) = 2: funnel_violation is 1 at t = 0."""
    result, _ = _run("ex2_paper_literal")
    assert result.time[0] == 0.0 and result["ctrl.funnel_violation"][0] == 1.0
    assert result["ctrl.e_3"][0] == pytest.approx(-4.458, abs=1e-3)
    assert result["ctrl.rho_3"][0] == 2.0


def test_jacobi_master_breaks_the_example2_funnel():
    """§6: Jacobi adds a step of delay on ctrl -> dead zone and on dead zone -> plant; the
    reference implementation's 2-step-delay emulation leaves the Example 2 funnel at t = 0.31 s.
    Through the orchestrator's Jacobi master the first violation must agree within 0.02 s: the
    printed value has two digits (+-0.005 s), and the values that fill the delay chain before the
    first exchange (here the FMUs' start values) are an implementation detail of the emulation.
    The Gauss-Seidel run of the same loop stays inside (ex2_dead_zone, test_hosys_closed_loop)."""
    result, _ = _run("ex2_jacobi", stop=1.0)
    assert result["ctrl.funnel_violation"][-1] > 0
    assert _first_violation(result, "ctrl") == pytest.approx(0.31, abs=0.02)


def test_jacobi_master_makes_the_example1_loop_escape():
    """§6: Example 1 under Jacobi fails inside the horizon (spec emulation: funnel left at 3.9 s).
    Here the plant's state escapes at t = 1.6866 s, before any recorded funnel exit, and the run
    stops with the plant's error."""
    result, error = _run("ex1_jacobi", stop=2.0)
    assert error is not None and error.component == "plant"
    assert result.info["status"] == "fmu_error" and "left the floating-point range" in str(error)
    assert error.time == pytest.approx(1.6866, abs=1e-3) and error.time < 3.9
    assert _first_violation(result, "ctrl1") is None and _first_violation(result, "ctrl2") is None


def test_saturation_breaks_the_example1_funnel_of_subsystem_1():
    """§4 stress test: |f_i| <= 1000 N; subsystem 1 leaves its funnel at t = 0.676 s, then the loop escapes."""
    result, error = _run("ex1_saturation", stop=0.7)
    assert _first_violation(result, "ctrl1") == pytest.approx(0.676, abs=1e-3)
    assert _first_violation(result, "ctrl2") is None
    assert error is not None and error.time < 0.7  # the escape stops the run a few steps later


def test_saturation_breaks_the_example2_funnel_and_the_estimates_escape():
    """§4 stress test: |f| <= 5; the funnel is left at t = 0.629 s, then the estimates escape."""
    result, error = _run("ex2_saturation")
    assert error is None and result.time[-1] == pytest.approx(2.0)
    assert _first_violation(result, "ctrl") == pytest.approx(0.629, abs=1e-3)
    after = result.time > 0.629
    assert np.max(np.abs(result["ctrl.theta_hat_3"][after])) > 1e6
    assert np.max(np.abs(result["ctrl.theta_hat_3"][~after])) < 1e4  # growing, not yet escaped
