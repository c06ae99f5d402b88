"""Model Exchange FMUs (FMI 2.0 and 3.0) of every plant: one right-hand-side kernel for CS and ME.

Every plant (a block declaring ``continuous_states``) is built as a native Model Exchange FMU
(``ftc-fmu build --interface me --fmi 2|3``) and must:

* validate with 0 problems in FMPy;
* give, through ``fmi2GetDerivatives``/``fmi3GetContinuousStateDerivatives``, the Python block's
  ``kernel_derivatives`` bit for bit (the same traced kernel), and so reproduce the plant's
  co-simulation step bit for bit when integrated with the plant's own RK4
  (:func:`ftc_fmu.core.integrators.rk4_ops`, the orchestrator's way of running an ME FMU);
* integrated by FMPy's CVode (``fmpy.simulate_fmu(..., solver="CVode")``, inputs held constant,
  as over a co-simulation step), follow ``scipy.integrate.solve_ivp`` of the Python block's
  right-hand side (rtol 1e-9, atol 1e-12);
* locate its state events: the half-car's damper-slope switches are event indicators, and each
  event FMPy reports lies where a damper velocity crosses zero.
"""

from __future__ import annotations

import ctypes
import math
from pathlib import Path
from typing import Callable, Dict, List, Sequence, Tuple

import fmpy
import numpy as np
import pytest

from tests.fmi_helpers import extracted
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

from ftc_fmu.cli import main as cli_main
from ftc_fmu.core.integrators import rk4_ops
from ftc_fmu.backends.build import ensure_built
from ftc_fmu.fmu.registry import available_scripts, is_plant, load_slave_class

#: The plants (blocks with continuous states), each with its inputs held constant and nonzero.
PLANT_INPUTS: Dict[str, Dict[str, float]] = {
    "mass_spring_damper": {"f": 0.7},
    "halfcar_plant": {"u_f": 120.0, "u_r": -80.0, "z0_f": 0.01, "dz0_f": 0.05, "z0_r": -0.005, "dz0_r": 0.02},
    "arm_one_link": {"u_f": 1.3},
    "mimo_pendulum_plant": {"u": 0.4, "d": 0.1},
    "mimo_quadrotor_attitude_plant": {"u_phi": 0.01, "u_theta": -0.02, "u_psi": 0.003, "wind_rate_phi": 0.1,
                                      "wind_rate_theta": 0.05, "wind_rate_psi": -0.02},
    "agv_vehicle": {"steer_column_angle": 0.3, "wheel_torque_total": 400.0},
    "hosys_plant3": {"f": 0.2},
    "hosys_coupled_pendulum_plant": {"f_1": 0.5, "f_2": -0.3},
}
PLANTS = list(PLANT_INPUTS)
STOP_TIME = 1.0
OUTPUT_INTERVAL = 0.01
#: The solvers' tolerances: CVode's (FMPy sets atol = rtol x nominal, nominals 1) and solve_ivp's.
CVODE_RTOL = 1e-10
IVP_RTOL, IVP_ATOL = 1e-9, 1e-12
#: Agreement asked of the two adaptive solutions over the STOP_TIME = 1 s runs, per state component:
#: |x_me - x_ivp| <= AGREE * (max |x| over the run + 1e-3 unit). Each solver keeps its local error
#: near 1e-10..1e-9 of the state's size; over some hundred accepted steps of a stable or mildly
#: unstable plant (the inverted pendulums grow errors like e^(lambda t), lambda ~ 4 1/s) the global
#: errors stay near 1e-8 of it (observed: 2e-9 .. 5e-8, the largest for the half-car, whose RHS has
#: kinks solve_ivp steps across without events). 1e-6 leaves a factor 20 above that and is still
#: 4 orders below a modelling difference (a wrong sign or coefficient moves a state by more than
#: 1e-2 of its size in 1 s).
AGREE = 1e-6


def test_every_plant_is_covered() -> None:
    assert sorted(n for n in available_scripts() if is_plant(n)) == sorted(PLANTS)


@pytest.fixture(scope="module")
def me_fmu() -> Callable[[str, int], Path]:
    cache: Dict[Tuple[str, int], Path] = {}

    def get(name: str, fmi_version: int) -> Path:
        key = (name, fmi_version)
        if key not in cache:
            cache[key] = ensure_built([name], backend="native", fmi_version=fmi_version, interface="me")[0]
        return cache[key]
    return get


def _block(name: str, inputs: Dict[str, float]):
    block = load_slave_class(name).block_class()
    block.set_inputs(**inputs)
    block.reset(0.0)
    return block


class _Derivatives:
    """An ME FMU instantiated with FMPy's low-level classes: ``f(t, x)`` sets time and states and
    returns the FMU's derivatives."""

    def __init__(self, path: Path, fmi_version: int, inputs: Dict[str, float]) -> None:
        description = fmpy.read_model_description(str(path))
        self.unzipped = extracted(path)
        self.vr = {v.name: v.valueReference for v in description.modelVariables}
        self.n = description.numberOfContinuousStates
        self.ni = description.numberOfEventIndicators
        if fmi_version == 2:
            from fmpy.fmi2 import FMU2Model

            fmu = FMU2Model(guid=description.guid, unzipDirectory=self.unzipped,
                            modelIdentifier=description.modelExchange.modelIdentifier, instanceName="me")
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.setReal([self.vr[k] for k in inputs], list(inputs.values()))
            fmu.exitInitializationMode()
            fmu.newDiscreteStates()
            fmu.enterContinuousTimeMode()
        else:
            from fmpy.fmi3 import FMU3Model

            fmu = FMU3Model(guid=description.guid, unzipDirectory=self.unzipped,
                            modelIdentifier=description.modelExchange.modelIdentifier, instanceName="me")
            fmu.instantiate()
            fmu.enterInitializationMode(startTime=0.0)
            fmu.setFloat64([self.vr[k] for k in inputs], list(inputs.values()))
            fmu.exitInitializationMode()
            fmu.updateDiscreteStates()
            fmu.enterContinuousTimeMode()
        self.fmu = fmu
        self.fmi_version = fmi_version

    @staticmethod
    def _buffer(values) -> Tuple[np.ndarray, object]:
        array = np.ascontiguousarray(values, dtype=np.float64)
        return array, array.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    def states(self) -> List[float]:
        array, pointer = self._buffer(np.zeros(self.n))
        self.fmu.getContinuousStates(pointer, self.n)
        return [float(v) for v in array]

    def __call__(self, t: float, x: Sequence[float]) -> List[float]:
        self.fmu.setTime(t)
        states, pointer = self._buffer(list(x))
        self.fmu.setContinuousStates(pointer, self.n)
        array, pointer = self._buffer(np.zeros(self.n))
        if self.fmi_version == 2:
            self.fmu.getDerivatives(pointer, self.n)
        else:
            self.fmu.getContinuousStateDerivatives(pointer, self.n)
        return [float(v) for v in array]

    def indicators(self, t: float, x: Sequence[float]) -> List[float]:
        self(t, x)
        if not self.ni:
            return []
        array, pointer = self._buffer(np.zeros(self.ni))
        self.fmu.getEventIndicators(pointer, self.ni)
        return [float(v) for v in array]

    def read(self, names: Sequence[str]) -> List[float]:
        vrs = [self.vr[n] for n in names]
        return list(self.fmu.getReal(vrs) if self.fmi_version == 2 else self.fmu.getFloat64(vrs))

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        import shutil

        shutil.rmtree(self.unzipped, ignore_errors=True)


@pytest.mark.parametrize("fmi_version", [2, 3])
@pytest.mark.parametrize("name", PLANTS)
def test_validates(me_fmu, name: str, fmi_version: int) -> None:
    path = me_fmu(name, fmi_version)
    assert path.parent.name == ("me" if fmi_version == 2 else "fmi3-me")
    assert validate_fmu(str(path)) == []
    description = fmpy.read_model_description(str(path))
    block_class = load_slave_class(name).block_class
    assert description.modelExchange is not None and description.coSimulation is None
    assert description.numberOfContinuousStates == len(block_class.continuous_states)
    assert description.numberOfEventIndicators == len(block_class.event_indicators)
    assert [d.variable.name for d in description.derivatives] == [f"der({s.name})"
                                                                 for s in block_class.continuous_states]


@pytest.mark.parametrize("fmi_version", [2, 3])
@pytest.mark.parametrize("name", PLANTS)
def test_same_right_hand_side_and_cs_step_bit_for_bit(me_fmu, name: str, fmi_version: int) -> None:
    """The FMU's derivatives are the block's, and RK4 over them is the plant's co-simulation step."""
    inputs = dict(PLANT_INPUTS[name])
    if name == "halfcar_plant":  # the CS step extrapolates the road over the step: hold it still here
        inputs.update(dz0_f=0.0, dz0_r=0.0)
    block = _block(name, inputs)
    f = _Derivatives(me_fmu(name, fmi_version), fmi_version, inputs)
    try:
        x = f.states()
        assert x == list(block.continuous_state_values())
        rng = np.random.default_rng(7)
        for _ in range(5):  # arbitrary states and times: the same kernel, so the same bits
            probe = [v + 0.1 * rng.standard_normal() for v in x]
            t = float(rng.uniform(0.0, 2.0))
            assert f(t, probe) == block.derivatives_at(t, probe)
            names = [s.name for s in block.continuous_states]
            assert f.read(names) == probe and f.read([f"der({n})" for n in names]) == f(t, probe)
            assert f.indicators(t, probe) == block.event_indicators_at(t, probe)
        h = block.default_experiment.step_size
        t = 0.0
        for _ in range(20):
            n = block.rk4_substeps(h)
            x = rk4_ops(f, t, x, h, n)
            block.step(t, h)
            t += h
            assert x == list(block.continuous_state_values())
    finally:
        f.close()


def _ivp_reference(name: str, times: np.ndarray) -> Tuple[np.ndarray, object]:
    block = _block(name, PLANT_INPUTS[name])
    x0 = block.continuous_state_values()
    solution = solve_ivp(lambda t, x: block.derivatives_at(t, x), (0.0, STOP_TIME), x0, method="DOP853",
                         rtol=IVP_RTOL, atol=IVP_ATOL, dense_output=True)
    assert solution.success, solution.message
    return solution.sol(times).T, block


def _simulate(path: Path, name: str, states: Sequence[str], **options):
    return fmpy.simulate_fmu(str(path), solver="CVode", relative_tolerance=CVODE_RTOL, stop_time=STOP_TIME,
                             output_interval=OUTPUT_INTERVAL, start_values=PLANT_INPUTS[name], output=list(states),
                             **options)


@pytest.mark.parametrize("fmi_version", [2, 3])
@pytest.mark.parametrize("name", PLANTS)
def test_cvode_follows_solve_ivp(me_fmu, name: str, fmi_version: int) -> None:
    block_class = load_slave_class(name).block_class
    states = [s.name for s in block_class.continuous_states]
    result = _simulate(me_fmu(name, fmi_version), name, states)
    assert result["time"][-1] == pytest.approx(STOP_TIME)
    me = np.column_stack([result[s] for s in states])
    reference, _ = _ivp_reference(name, result["time"])
    scale = np.max(np.abs(reference), axis=0) + 1e-3
    error = np.max(np.abs(me - reference), axis=0) / scale
    assert np.all(error <= AGREE), dict(zip(states, error))


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_halfcar_damper_switches_are_located(me_fmu, fmi_version: int) -> None:
    """CVode stops at each sign change of a damper velocity (an event indicator): FMPy records the
    events as extra rows off the output grid, where one of the two velocities is zero."""
    name = "halfcar_plant"
    block_class = load_slave_class(name).block_class
    states = [s.name for s in block_class.continuous_states]
    result = _simulate(me_fmu(name, fmi_version), name, states)
    block = _block(name, PLANT_INPUTS[name])
    grid = np.round(result["time"] / OUTPUT_INTERVAL) * OUTPUT_INTERVAL
    events = [k for k in range(len(result)) if abs(result["time"][k] - grid[k]) > 1e-9]
    assert len(events) >= 4  # both dampers switch several times while the body settles
    x_all = np.column_stack([result[s] for s in states])
    velocities = np.array([block.event_indicators_at(result["time"][k], x_all[k]) for k in range(len(result))])
    speed = np.max(np.abs(velocities))
    for k in events:
        assert np.min(np.abs(velocities[k])) <= 1e-6 * speed, (result["time"][k], velocities[k])
    # and every sign change between two rows has an event at its end
    signs = np.sign(velocities)
    for k in range(1, len(result)):
        if np.any(signs[k] * signs[k - 1] < 0):
            assert k in events or k - 1 in events, result["time"][k]


def test_cli_builds_me_and_refuses_a_controller(tmp_path: Path, capsys) -> None:
    assert cli_main(["build", "--interface", "me", "--fmi", "3", "--out", str(tmp_path), "mass_spring_damper"]) == 0
    assert (tmp_path / "fmi3-me" / "mass_spring_damper.fmu").is_file()
    capsys.readouterr()
    assert cli_main(["build", "--interface", "me", "--out", str(tmp_path), "pid_controller"]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and "no continuous states" in error and "--interface cs" in error
    assert cli_main(["build", "--interface", "me", "--backend", "python", "mass_spring_damper"]) == 2
    assert "native-only" in capsys.readouterr().err


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_coupled_pendulum_latches_out_of_domain_at_the_event(me_fmu, fmi_version: int) -> None:
    """|theta_1| reaching pi/2 is a state event: out_of_domain latches there (kernel_event_update)."""
    result = fmpy.simulate_fmu(str(me_fmu("hosys_coupled_pendulum_plant", fmi_version)), solver="CVode",
                               relative_tolerance=1e-8, stop_time=5.0, output_interval=0.01,
                               start_values={"f_1": 0.5, "f_2": -0.3, "theta_1_0": 1.2, "theta_2_0": 1.2},
                               output=["theta_1", "theta_2", "out_of_domain"])
    latched = np.flatnonzero(result["out_of_domain"])
    assert latched.size and np.all(result["out_of_domain"][latched[0]:])
    k = latched[0]
    assert result["time"][k] == result["time"][k - 1]  # the event: the rows before and after it
    assert abs(abs(result["theta_1"][k]) - math.pi / 2) < 1e-9 or abs(abs(result["theta_2"][k]) - math.pi / 2) < 1e-9
    assert np.all(np.maximum(np.abs(result["theta_1"][:k]), np.abs(result["theta_2"][:k])) <= math.pi / 2 + 1e-9)
