"""Modelica's Reference FMUs, the standard foreign FMUs, through our orchestrator and CLI.

The sources are vendored in ``tests/reference_fmus`` (BSD, see its README) and compiled here for
FMI 2.0 and 3.0 (``tests/native_fmu.py::build_reference_fmu``). What a user of FMPy expects of a
master, shown on them:

* ``ftc-fmu validate`` passes each (every interface simulated);
* co-simulation: our fixed-step master gives each FMU's own reference results
  (``<model>_out.csv``, written by the Reference FMUs' project) and FMPy's ``simulate_fmu`` at the
  same communication step, bit for bit, in FMI 2.0 and 3.0;
* Model Exchange: our master integrates Dahlquist, VanDerPol and BouncingBall (state events) with
  CVode to their exact or high-accuracy solutions, and BouncingBall with RK4 (events handled at
  the end of the sub-step they fall in);
* Stair's request to terminate, in a step it completes, ends the run as terminated with that
  step's row (as FMPy), also when other components share the step;
* coupling: our native signal source drives Feedthrough (Float64, Int32 and Boolean variables);
  Gauss-Seidel passes each value through within the step, Jacobi one step later;
* an FMU whose binary is for another platform folder is refused in one line naming the file it needs.
"""

from __future__ import annotations

import math
import shutil
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ftc_fmu.cli import main
from orchestrator import System
from orchestrator.errors import FmuLoadError
from tests.native_fmu import REFERENCE, build_reference_fmu

MODELS = ("BouncingBall", "Dahlquist", "Stair", "VanDerPol", "Feedthrough", "Resource")
#: the outputs each model's reference results hold (Feedthrough's are its inputs' start values)
OUTPUTS = {"BouncingBall": ("h", "v"), "Dahlquist": ("x",), "Stair": ("counter",), "VanDerPol": ("x0", "x1"),
           "Resource": ("y",)}

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="the Reference FMUs are compiled with gcc")


@pytest.fixture(scope="module")
def reference_fmus(tmp_path_factory):
    """``{(model, fmi): path}`` of the six Reference FMUs compiled for FMI 2.0 and 3.0."""
    root = tmp_path_factory.mktemp("reference_fmus")
    return {(model, fmi): build_reference_fmu(model, fmi, root / f"fmi{fmi}")
            for model in MODELS for fmi in (2, 3)}


def experiment(path: Path):
    """(stop, step) of an FMU's default experiment (0.1 s where it names no step)."""
    default = fmpy.read_model_description(str(path)).defaultExperiment
    return float(default.stopTime), float(default.stepSize) if default.stepSize else 0.1


def single(path: Path, outputs, **keys) -> System:
    stop, step = experiment(path)
    system = System(stop=stop, step=step)
    system.add("model", str(path), **keys)
    system.record = [f"model.{name}" for name in outputs]
    return system


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", [m for m in MODELS if m != "Stair"])
def test_ftc_fmu_validate_passes_each_reference_fmu(reference_fmus, model, fmi, capsys):
    assert main(["validate", str(reference_fmus[model, fmi])]) == 0, capsys.readouterr().out


@pytest.mark.parametrize("fmi", [2, 3])
def test_ftc_fmu_validate_reports_that_stair_ends_its_default_experiment_early(reference_fmus, fmi, capsys):
    """Stair asks to terminate at t = 9 s; its default experiment runs to 10 s. ``fmpy validate``
    (model description only) passes it; ours also runs the default experiment and says where it
    ended, in each interface (the same rule as for our own FMUs)."""
    assert main(["validate", str(reference_fmus["Stair", fmi])]) == 1
    out = capsys.readouterr().out
    assert "FAIL  Stair.fmu: co-simulation: the default experiment (0 .. 10 s, step 0.2 s" in out
    assert "stopped at t = 9 s" in out


@pytest.mark.parametrize("fmi", [2, 3])
@pytest.mark.parametrize("model", sorted(OUTPUTS))
def test_co_simulation_gives_the_reference_results_and_fmpy_bit_for_bit(reference_fmus, model, fmi):
    path = reference_fmus[model, fmi]
    stop, step = experiment(path)
    result = single(path, OUTPUTS[model]).run()
    reference = np.genfromtxt(REFERENCE / model / f"{model}_out.csv", delimiter=",", names=True)
    fmpy_result = fmpy.simulate_fmu(str(path), stop_time=stop, step_size=step, output_interval=step)
    # rows at the reference's times (Resource's reference holds t = 0 and 1 only)
    rows = np.searchsorted(result.time, reference["time"])
    assert np.allclose(result.time[rows], reference["time"], rtol=0.0, atol=1e-12)
    for name in OUTPUTS[model]:
        # the reference CSV prints 8 significant digits
        np.testing.assert_allclose(result[f"model.{name}"][rows], reference[name], rtol=1e-7, atol=1e-8,
                                   err_msg=f"{model} FMI {fmi}: {name}")
        n = min(len(result.time), len(fmpy_result))
        assert np.array_equal(result[f"model.{name}"][:n], fmpy_result[name][:n]), f"{model} FMI {fmi}: {name}"
    assert len(result.time) >= len(reference)


@pytest.mark.parametrize("interface", ["co-simulation", "model-exchange"])
@pytest.mark.parametrize("fmi", [2, 3])
def test_stair_ends_the_run_after_completing_its_last_step(reference_fmus, fmi, interface):
    """Stair counts 1, 2, ... at each whole second and asks to terminate when it reaches 10, in
    its step from 8.8 to 9 s, which it completes (fmi2Discard + fmi2Terminated with
    fmi2LastSuccessfulTime = 9 s; FMI 3.0: lastSuccessfulTime; ME: the event at 9 s). The run
    ends as terminated with the row of 9 s (counter 10), as FMPy and the reference results."""
    keys = {"interface": interface} if interface == "model-exchange" else {}
    result = single(reference_fmus["Stair", fmi], ["counter"], **keys).run()
    assert result.info["status"] == "terminated"
    assert result.info["terminated_at"] == 9.0 and result.info["last_successful_time"] == 9.0
    assert "after completing the step (last successful time 9 s, the run's last row)" in result.info["message"]
    assert result.time[-1] == 9.0 and result["model.counter"][-1] == 10
    assert list(np.unique(result["model.counter"])) == list(range(1, 11))


@pytest.mark.parametrize("stair_first", [True, False])
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_a_completed_terminating_step_is_finished_by_the_other_components(reference_fmus, algorithm, stair_first):
    """Stair's counter feeds Feedthrough's Int32 input. When Stair ends the run in its completed
    step, the components after it in the step order still do theirs, and the last row (9 s) is a
    full communication point: Gauss-Seidel passes counter 10 through in that row, Jacobi one
    step later (so 9 there)."""
    system = System(stop=10.0, step=0.2, algorithm=algorithm)
    order = [("stair", "Stair"), ("through", "Feedthrough")]
    for name, model in (order if stair_first else order[::-1]):
        system.add(name, str(reference_fmus[model, 2]))
    system.connect("stair.counter", "through.Int32_input")
    system.record = ["stair.counter", "through.Int32_output"]
    with pytest.warns(UserWarning, match="not connected"):
        result = system.run()
    assert result.info["status"] == "terminated" and result.time[-1] == 9.0
    assert result["stair.counter"][-1] == 10
    assert result["through.Int32_output"][-1] == (10 if algorithm == "gauss-seidel" else 9)


def test_a_step_refused_with_a_request_to_terminate_ends_before_it(tmp_path):
    """Our test FMU refuses the step that starts at terminate_at (last successful time = its
    start): the run's last row stays the communication point before it."""
    from tests.native_fmu import build_native_lag

    system = System(stop=1.0, step=0.01)
    system.add("lag", str(build_native_lag(tmp_path)), parameters={"terminate_at": 0.5}, start={"u": 1.0})
    system.record = ["lag.y"]
    result = system.run()
    assert result.info["status"] == "terminated" and result.time[-1] == 0.5
    assert result.info["last_successful_time"] == 0.5 and "after completing" not in result.info["message"]


@pytest.mark.parametrize("fmi", [2, 3])
def test_model_exchange_dahlquist_is_the_exponential(reference_fmus, fmi):
    result = single(reference_fmus["Dahlquist", fmi], ["x"], interface="model-exchange", solver="cvode",
                    tolerance=1e-10).run()
    np.testing.assert_allclose(result["model.x"], np.exp(-result.time), rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("fmi", [2, 3])
def test_model_exchange_van_der_pol_matches_a_high_accuracy_solution(reference_fmus, fmi):
    result = single(reference_fmus["VanDerPol", fmi], ["x0", "x1"], interface="model-exchange", solver="cvode",
                    tolerance=1e-10).run()
    mu = 1.0
    exact = solve_ivp(lambda t, x: [x[1], mu * (1.0 - x[0] ** 2) * x[1] - x[0]], (0.0, result.time[-1]),
                      [2.0, 0.0], t_eval=result.time, rtol=1e-12, atol=1e-12, method="DOP853")
    np.testing.assert_allclose(result["model.x0"], exact.y[0], atol=1e-6)
    np.testing.assert_allclose(result["model.x1"], exact.y[1], atol=1e-5)


@pytest.mark.parametrize("solver", ["cvode", "rk4"])
@pytest.mark.parametrize("fmi", [2, 3])
def test_model_exchange_bouncing_ball_bounces_at_the_state_events(reference_fmus, fmi, solver):
    """h = 1 - g t^2 / 2 until the first impact at t1 = sqrt(2 / g); there the FMU sets
    v = -e v (e = 0.7) and h = 0. CVode locates the event at t1; RK4 handles it at the end of the
    sub-step in which h changed sign (README: "located to one sub-step"), here 1 ms, and is exact
    in between (the motion is a parabola). Either way the rows follow the bounced parabola."""
    keys = dict(tolerance=1e-10) if solver == "cvode" else dict(substeps=10)
    result = single(reference_fmus["BouncingBall", fmi], ["h", "v"], interface="model-exchange", solver=solver,
                    **keys).run()
    g, e = 9.81, 0.7
    t1 = math.sqrt(2.0 / g)
    bounce = t1 if solver == "cvode" else math.ceil(t1 / 1e-3) * 1e-3
    v_up = e * g * bounce
    t, h, v = result.time, result["model.h"], result["model.v"]
    before = t < t1
    np.testing.assert_allclose(h[before], 1.0 - g * t[before] ** 2 / 2.0, atol=1e-9)
    np.testing.assert_allclose(v[before], -g * t[before], atol=1e-9)
    after = (t > bounce) & (t < bounce + 2.0 * v_up / g - 0.01)  # up to the second impact
    tau = t[after] - bounce
    assert after.sum() > 50
    np.testing.assert_allclose(v[after], v_up - g * tau, atol=1e-6)
    np.testing.assert_allclose(h[after], v_up * tau - g * tau ** 2 / 2.0, atol=1e-6)


@pytest.mark.filterwarnings("ignore::orchestrator.sim.system.UnconnectedInputWarning")  # its other inputs
@pytest.mark.parametrize("algorithm, delay", [("gauss-seidel", 0), ("jacobi", 1)])
@pytest.mark.parametrize("fmi", [2, 3])
def test_feedthrough_passes_our_signal_through(reference_fmus, fmi, algorithm, delay):
    """Our native signal source drives Feedthrough's Float64, Int32 and Boolean inputs (its Int32
    and Boolean inputs from the source's output through a second Feedthrough's typed outputs)."""
    path = reference_fmus["Feedthrough", fmi]
    system = System(stop=1.0, step=0.01, algorithm=algorithm)
    system.add("source", "signal_source", parameters=dict(shape="sine", amplitude=2.0, omega=2.0 * math.pi))
    system.add("through", str(path))
    system.connect("source.y", "through.Float64_continuous_input")
    system.connect("source.y", "through.Float64_discrete_input")
    system.record = ["source.y", "through.Float64_continuous_output", "through.Float64_discrete_output",
                     "through.Int32_output", "through.Boolean_output"]
    system.components["through"].start.update(Int32_input=7, Boolean_input=True)
    result = system.run()
    y = result["source.y"]
    passed = result["through.Float64_continuous_output"]
    assert np.array_equal(passed[delay:], y[:len(y) - delay])
    assert np.array_equal(result["through.Float64_discrete_output"][delay:], y[:len(y) - delay])
    assert set(result["through.Int32_output"]) == {7} and set(result["through.Boolean_output"]) == {1}
    assert np.ptp(y) > 3.0  # the sine moved


def test_an_fmi3_fmu_whose_binary_sits_in_the_fmi2_platform_folder_is_refused_naming_it(reference_fmus, tmp_path):
    """FMI 3.0 names the platform folder x86_64-linux; a binary under FMI 2.0's linux64 is not
    loadable and the message says which file is needed (not FMPy's "Cannot find shared library")."""
    source = reference_fmus["Dahlquist", 3]
    wrong = tmp_path / "Dahlquist_linux64.fmu"
    with zipfile.ZipFile(source) as original, zipfile.ZipFile(wrong, "w") as archive:
        for info in original.infolist():
            archive.writestr(info.filename.replace("x86_64-linux", "linux64"), original.read(info))
    with pytest.raises(FmuLoadError) as caught:
        single(wrong, ["x"]).run()
    message = str(caught.value)
    assert "needs binaries/x86_64-linux/Dahlquist.so" in message and "linux64" in message
    assert "fmpy compile" in message  # it carries its sources
