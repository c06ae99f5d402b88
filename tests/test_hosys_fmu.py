"""The hosys FMUs through FMPy and the orchestrator (spec ``high_order_deadzone.md`` §6, §7).

* a closed loop driven through FMPy, in the Gauss-Seidel order of ``BlockDiagram.schedule()``,
  equals the monolithic diagram of the same blocks bit for bit (Examples 1 and 2);
* the scenario files in ``scenarios/hosys`` (and ``scenarios/hosys/expected_failures``) load and
  validate against the FMUs; run through the orchestrator they equal the monolithic diagram (short
  horizons); how each expected failure fails is checked by ``tests/test_hosys_expected_failures.py``;
* FMU state save/restore, refused parameters and the declared dependencies of the controller.

``fmpy validate`` with zero problems is checked for every FMU by ``tests/test_fmu_layer.py``.
"""

from __future__ import annotations

from contextlib import ExitStack
from pathlib import Path
from typing import Dict, List, Tuple

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from .fmi_helpers import open_fmu
from .test_hosys_closed_loop import LoopSpec, example1_loop, example2_loop

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios" / "hosys"
HOSYS_FMUS = ("hosys_two_tone_reference", "hosys_coupled_pendulum_plant", "hosys_plant3",
              "hosys_ppf_nn_controller4", "hosys_ppf_nn_controller3")


def _real_outputs(block_class) -> List[str]:
    return [o.name for o in block_class.outputs if o.kind is float]


def run_loop_through_fmus(loop: LoopSpec, fmu, step: float, n_steps: int) -> Dict[str, np.ndarray]:
    """Drive the loop's FMUs through FMPy with the schedule of its BlockDiagram (same order of
    sets and gets at each communication point, then doStep on every FMU); record every Real
    output and the controllers' funnel_violation at every point."""
    diagram = loop.diagram()
    actions = diagram.schedule()
    source_of = {target: source for source, target in loop.connections}
    recorded = [(name, output) for name, (block_class, _, _) in loop.components.items()
                for output in _real_outputs(block_class)]
    data = {f"{c}.{v}": np.empty(n_steps + 1) for c, v in recorded}
    with ExitStack() as stack:
        handles = {}
        for name, (block_class, parameters, fmu_name) in loop.components.items():
            handle = stack.enter_context(open_fmu(fmu(fmu_name), name))
            handle.initialize(**parameters)
            handles[name] = handle
        values: Dict[str, float] = {}
        for k in range(n_steps + 1):
            t = k * step
            for action in actions:
                handle = handles[action.component]
                if action.kind == "set":
                    handle.set(**{v: values[source_of[f"{action.component}.{v}"]] for v in action.variables})
                else:
                    reals = [v for v in action.variables if handle.types[v] == "Real"]
                    for v, value in zip(reals, handle.get(*reals)):
                        values[f"{action.component}.{v}"] = value
            for c, v in recorded:
                data[f"{c}.{v}"][k] = values[f"{c}.{v}"] if f"{c}.{v}" in values else handle_get(handles[c], v)
            for name, handle in handles.items():
                if name.startswith("ctrl"):
                    data.setdefault(f"{name}.funnel_violation", np.empty(n_steps + 1))[k] = \
                        handle.fmu.getInteger([handle.vr["funnel_violation"]])[0]
            if k == n_steps:
                break
            for handle in handles.values():
                handle.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
    data["time"] = step * np.arange(n_steps + 1)
    return data


def handle_get(handle, name: str) -> float:
    return handle.get(name)[0]


def _assert_identical(via_fmus: Dict[str, np.ndarray], monolithic: Dict[str, np.ndarray]) -> None:
    for signal, values in via_fmus.items():
        assert np.array_equal(values, monolithic[signal]), signal


def test_example2_loop_through_fmpy_equals_the_monolithic_diagram_bit_for_bit(fmu):
    """1 s of the validated Example 2 loop (1000 steps of 1e-3 s): four FMUs (reference,
    controller, the fault library's dead zone, plant) against the same blocks in a BlockDiagram."""
    loop = example2_loop()
    via_fmus = run_loop_through_fmus(loop, fmu, 1e-3, 1000)
    monolithic = loop.diagram().run(0.0, 1.0, 1e-3)
    _assert_identical(via_fmus, monolithic)
    assert np.ptp(via_fmus["ctrl.u"]) > 1.0 and np.ptp(via_fmus["ctrl.theta_hat_3"]) > 0.1  # the loop moves


def test_example1_loop_through_fmpy_equals_the_monolithic_diagram_bit_for_bit(fmu):
    """0.05 s of the validated Example 1 loop (500 steps of 1e-4 s), seven FMUs."""
    loop = example1_loop()
    via_fmus = run_loop_through_fmus(loop, fmu, 1e-4, 500)
    monolithic = loop.diagram().run(0.0, 0.05, 1e-4)
    _assert_identical(via_fmus, monolithic)
    assert np.ptp(via_fmus["ctrl1.u"]) > 10.0 and np.ptp(via_fmus["dz.y_2"]) > 10.0


def test_controller_fmu_state_restore_reproduces_the_run(fmu):
    with open_fmu(fmu("hosys_ppf_nn_controller3")) as handle:
        handle.initialize()

        def run(k0: int, n: int) -> list:
            trace = []
            for k in range(k0, k0 + n):
                y_d = np.cos(0.5e-3 * k)  # small errors: the open-loop controller stays in its funnels
                handle.set(x_1=y_d + 0.1 * np.sin(0.01 * k), x_2=0.05, x_3=-0.05, y_d=y_d)
                trace.append(handle.get("u", "theta_hat_1", "theta_hat_3", "psi"))
                handle.fmu.doStep(k * 1e-3, 1e-3)
            return trace

        run(0, 200)
        state = handle.fmu.getFMUstate()
        first = run(200, 200)
        handle.fmu.setFMUstate(state)
        second = run(200, 200)
        handle.fmu.setFMUstate(handle.fmu.deSerializeFMUstate(handle.fmu.serializeFMUstate(state)))
        third = run(200, 200)
        handle.fmu.freeFMUstate(state)
    assert first == second == third
    assert np.all(np.isfinite(first)) and len({tuple(row) for row in first}) > 1


def test_inconsistent_funnel_parameters_are_refused_with_a_clear_message(fmu):
    with open_fmu(fmu("hosys_ppf_nn_controller3")) as handle:
        handle.fmu.setupExperiment(startTime=0.0)
        handle.fmu.enterInitializationMode()
        handle.set(rho0_2=0.2)
        with pytest.raises(FMICallException, match="fmi2ExitInitializationMode.*error"):  # a relation
            handle.fmu.exitInitializationMode()
        assert any("rho0_2 = 0.2 must exceed rhoinf_2 = 0.3" in line for line in handle.log), handle.log
        with pytest.raises(FMICallException, match="error"):
            handle.fmu.doStep(0.0, 1e-3)
    with open_fmu(fmu("hosys_ppf_nn_controller4")) as handle:
        handle.fmu.setupExperiment(startTime=0.0)
        handle.fmu.enterInitializationMode()
        with pytest.raises(FMICallException, match="fmi2SetInteger.*error"):  # a value: refused at set time
            handle.set(p_2=2)
        assert any("PpfNnController4.p_2 = 2 is not allowed: expected one of 1, 3, 5, 7, 9" in line
                   for line in handle.log), handle.log


def test_controller_declares_truthful_dependencies(fmu):
    """e_i and xi_i read x_1..x_i and y_d; u, v_n and funnel_violation read every input; the
    funnels, estimates and psi are state outputs."""
    description = fmpy.read_model_description(str(fmu("hosys_ppf_nn_controller4")))
    deps = {u.variable.name: sorted(v.name for v in u.dependencies) for u in description.outputs}
    assert deps["e_1"] == ["x_1", "y_d"] and deps["xi_3"] == ["x_1", "x_2", "x_3", "y_d"]
    assert deps["u"] == deps["e_4"] == deps["funnel_violation"] == ["x_1", "x_2", "x_3", "x_4", "y_d"]
    assert deps["v_2"] == ["x_1", "y_d"]
    assert all(deps[name] == [] for name in ("rho_1", "neg_rho_4", "theta_hat_2", "psi", "settling_time_1",
                                             "ppf_settled_1"))
    plant = fmpy.read_model_description(str(fmu("hosys_coupled_pendulum_plant")))
    assert all(not u.dependencies for u in plant.outputs)
    units = {v.name: v.unit for v in plant.modelVariables}
    assert (units["theta_1"], units["zdot_2"], units["f_1"], units["k_s"]) == ("rad", "m/s", "N", "N/m3")


# ---------------------------------------------------------------------------- scenarios
def _scenarios() -> List[Path]:
    return sorted(SCENARIOS.glob("*.toml")) + sorted((SCENARIOS / "expected_failures").glob("*.toml"))


@pytest.mark.parametrize("path", _scenarios(), ids=lambda p: p.stem)
def test_scenario_files_load_and_validate_against_the_fmus(path, fmu):
    from orchestrator import load_scenario

    system = load_scenario(path)
    for component in system.components.values():
        fmu(component.fmu)  # build what the scenario uses
    system.validate()
    assert system.figures and system.metrics
    recorded = {f"{name}.{o.name}" for name, component in system.components.items()
                for o in _block_outputs(component.fmu)}
    for figure in system.figures:
        for panel in figure.panels:
            assert set(panel["signals"]) <= recorded, (figure.name, set(panel["signals"]) - recorded)
    for name, metric in system.metrics.items():
        for key in ("signal", "reference", "lower", "upper"):
            if isinstance(metric.get(key), str):
                assert metric[key] in recorded, (name, metric[key])


def _block_outputs(fmu_name: str):
    from ftc_fmu.fmu.registry import load_slave_class

    return load_slave_class(fmu_name).block_class.outputs


def test_example2_scenario_through_the_orchestrator_equals_the_monolithic_diagram(fmu, tmp_path):
    """ex2_dead_zone.toml for 0.5 s and ex2_loe.toml (fault from 10 s: shifted to 0.2 s by an
    override) through the orchestrator's Gauss-Seidel master against the diagram of
    tests.test_hosys_closed_loop: identical."""
    from orchestrator import run_scenario

    for name in HOSYS_FMUS + ("actuator_fault_1",):
        fmu(name)
    result = run_scenario(SCENARIOS / "ex2_dead_zone.toml", out=tmp_path / "a", stop=0.5, write=False, plots=False)
    monolithic = example2_loop().diagram().run(0.0, 0.5, 1e-3)
    assert np.array_equal(result.time, monolithic["time"])
    for signal in ("ctrl.u", "ctrl.e_3", "ctrl.rho_1", "ctrl.theta_hat_3", "ctrl.psi", "dz.y_1", "plant.x_2",
                   "plant.varsigma", "ref.y_d"):
        assert np.array_equal(result[signal], monolithic[signal]), signal

    from .test_hosys_closed_loop import channel
    result = run_scenario(SCENARIOS / "ex2_loe.toml", out=tmp_path / "b", stop=0.5, write=False, plots=False,
                          overrides={"fault.t_on_1": 0.2})
    monolithic = example2_loop(fault=channel(1, effect="loe", activation="window", t_on=0.2,
                                             rho_offset=0.6)).diagram().run(0.0, 0.5, 1e-3)
    for signal in ("ctrl.u", "fault.y_1", "plant.x_3"):
        assert np.array_equal(result[signal], monolithic[signal]), signal
    assert result["fault.y_1"][-1] == pytest.approx(0.6 * result["dz.y_1"][-1])


def test_example1_scenario_through_the_orchestrator_equals_the_monolithic_diagram(fmu, tmp_path):
    """ex1_dead_zone.toml for 0.02 s (200 steps; recorded every 10th point) against the diagram."""
    from orchestrator import run_scenario

    for name in HOSYS_FMUS + ("actuator_fault_2",):
        fmu(name)
    result = run_scenario(SCENARIOS / "ex1_dead_zone.toml", out=tmp_path, stop=0.02, write=False, plots=False)
    monolithic = example1_loop().diagram().run(0.0, 0.02, 1e-4)
    assert np.allclose(result.time, monolithic["time"][::10], rtol=0, atol=1e-12)
    for signal in ("ctrl1.u", "ctrl2.u", "ctrl1.e_4", "ctrl2.theta_hat_4", "dz.y_1", "plant.theta_2", "plant.zdot_1"):
        assert np.array_equal(result[signal], monolithic[signal][::10]), signal


@pytest.mark.parametrize("scenario, stop", [("ex2_dead_zone", 0.5), ("ex1_dead_zone", 0.02)])
def test_scenario_with_the_native_fmus_equals_the_python_fmus_bit_for_bit(scenario, stop, tmp_path):
    """ex2_dead_zone (0.5 s, 500 steps) and ex1_dead_zone (0.02 s, 200 steps) through the
    orchestrator, once with the native FMU of every component whose block has kernels and once
    with the Python FMUs: results.csv identical byte for byte. Components without kernels stay on
    their Python FMU in both runs (covered automatically once they are ported)."""
    from ftc_fmu.backends.build import ensure_built
    from ftc_fmu.fmu.registry import has_kernels
    from orchestrator import load_scenario, run_scenario

    def run(backend: str) -> Tuple[bytes, Dict[str, np.ndarray], List[str]]:
        system = load_scenario(SCENARIOS / f"{scenario}.toml")
        switched = []
        for name, component in system.components.items():
            native = backend == "native" and has_kernels(component.fmu)
            if native:
                switched.append(name)
            component.fmu = str(ensure_built([component.fmu], backend="native" if native else "python")[0])
        folder = tmp_path / backend
        result = run_scenario(system, out=folder, stop=stop, plots=False)
        return (folder / "results.csv").read_bytes(), {s: result[s] for s in result.signals}, switched

    python_csv, python_signals, _ = run("python")
    native_csv, native_signals, switched = run("native")
    hosys = {name for name, component in load_scenario(SCENARIOS / f"{scenario}.toml").components.items()
             if component.fmu in HOSYS_FMUS}
    assert hosys and hosys <= set(switched)
    assert native_signals.keys() == python_signals.keys()
    for signal, values in python_signals.items():
        assert values.tobytes() == native_signals[signal].tobytes(), signal
    assert native_csv == python_csv
    assert np.ptp(python_signals["ctrl.u" if "ctrl" in hosys else "ctrl1.u"]) > 1.0  # the loop moves
