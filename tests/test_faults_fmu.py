"""The fault FMUs through FMPy: validation, block = FMU, state save/restore, refused parameters,
and the spec reproductions (halfcar Markov path, quadrotor gyro faults) through the FMU layer."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from ftc_fmu.faults import ActuatorFault4, SensorFault2

from .conftest import REFERENCE_DIR
from .fmi_helpers import open_fmu
from .test_faults_markov import HALFCAR
from .test_faults_sensor import QUAD_FIG8

FAULT_FMUS = [f"{kind}_fault_{n}" for kind in ("actuator", "sensor") for n in (1, 2, 3, 4)]

MIXED_ACTUATOR = dict(
    effect_1="markov_loe+noise", markov_q_1="-4 4; 3 -3", markov_scaling_1="1 0.3", noise_std_1=0.2,
    effect_2="dead_zone+loe+bias+saturation", rho_profile_2="sine", rho_offset_2=0.7, rho_amplitude_2=0.2,
    bias_offset_2=0.1, b_l_2=-0.3, b_r_2=0.2, h_l_sin_2=0.2, sat_min_2=-1.5, sat_max_2=1.2, t_on_2=0.3,
    effect_3="stuck_hold", activation_3="markov", markov_q_3="-6 6; 4 -4",
    effect_4="gain", gain_profile_4="square", gain_amplitude_4=0.5, gain_omega_4=7.0, activation_4="probability",
    probability_per_hour_4=0.9999, seed=21)
MIXED_SENSOR = dict(
    effect_1="bias+drift+noise", bias_offset_1=0.3, drift_rate_1=0.5, t_on_1=0.4, noise_std_1=0.05,
    meas_noise_std_1=0.01, effect_2="freeze", activation_2="markov", markov_q_2="-5 5; 5 -5",
    meas_noise_std_2=0.02, seed=77)


def _read_all(handle, names):
    values = []
    for name in names:
        kind = handle.types[name]
        vr = [handle.vr[name]]
        if kind == "Real":
            values.append(handle.fmu.getReal(vr)[0])
        elif kind == "Integer":
            values.append(handle.fmu.getInteger(vr)[0])
        else:
            values.append(bool(handle.fmu.getBoolean(vr)[0]))
    return values


@pytest.mark.parametrize("name", FAULT_FMUS)
def test_fault_fmus_validate_with_zero_problems(fmu, name):
    assert validate_fmu(str(fmu(name))) == []


@pytest.mark.parametrize("name, block_class, parameters", [
    ("actuator_fault_4", ActuatorFault4, MIXED_ACTUATOR), ("sensor_fault_2", SensorFault2, MIXED_SENSOR)])
def test_block_and_fmu_give_identical_outputs_and_state_restore_reproduces_the_rest(fmu, name, block_class, parameters):
    """Bit-identical block and FMU; getFMUstate in the middle of Markov/noise faults, then the rest of
    the run three times (after setFMUstate, and after serialize/deserialize)."""
    h, n_channels = 1e-3, int(name[-1])
    block = block_class(**parameters)
    outputs = [o.name for o in block_class.outputs]
    inputs = lambda k: {f"u_{i}": math.sin(0.003 * k * i) * 2.0 for i in range(1, n_channels + 1)}
    with open_fmu(fmu(name)) as handle:
        handle.initialize(**parameters)
        assert handle.log == []

        def run(k0, steps, with_block=False):
            rows = []
            for k in range(k0, k0 + steps):
                handle.set(**inputs(k))
                row = _read_all(handle, outputs)
                if with_block:
                    block.set_inputs(**inputs(k))
                    assert row == list(block.output_values().values()), k
                    block.step(k * h, h)
                rows.append(row)
                handle.fmu.doStep(k * h, h)
            return rows

        run(0, 1200, with_block=True)
        state = handle.fmu.getFMUstate()
        first = run(1200, 1500, with_block=True)
        handle.fmu.setFMUstate(state)
        second = run(1200, 1500)
        serialized = handle.fmu.serializeFMUstate(state)
        handle.fmu.setFMUstate(handle.fmu.deSerializeFMUstate(serialized))
        third = run(1200, 1500)
        handle.fmu.freeFMUstate(state)
    assert first == second == third
    columns = dict(zip(outputs, zip(*first)))
    varying = [o for o in outputs if len(set(columns[o])) > 1]
    assert all(o in varying for o in outputs if o.startswith("y_")), varying
    assert any(o.startswith("mode_") for o in varying), varying  # a Markov chain switches in the restored part


def test_halfcar_markov_path_through_the_fmu(fmu):
    """actuator_fault_2 with the halfcar §4.1 parameters reproduces the reference mode sequences."""
    reference = np.genfromtxt(REFERENCE_DIR / "halfcar" / "S1_active_faulty.csv", delimiter=",", names=True)
    h = 1e-3
    with open_fmu(fmu("actuator_fault_2")) as handle:
        handle.initialize(**HALFCAR)
        vr_in = [handle.vr["u_1"], handle.vr["u_2"]]
        vr_modes = [handle.vr["mode_1"], handle.vr["mode_2"]]
        vr_out = [handle.vr["y_1"], handle.vr["y_2"]]
        modes, forces = [], []
        for k in range(5000):
            handle.fmu.setReal(vr_in, [reference["vf"][k + 1], reference["vr"][k + 1]])
            forces.append(handle.fmu.getReal(vr_out))
            modes.append(handle.fmu.getInteger(vr_modes))
            handle.fmu.doStep(k * h, h)
    modes, forces = np.array(modes), np.array(forces)
    assert np.array_equal(modes[:, 0], reference["mf"][1:]) and np.array_equal(modes[:, 1], reference["mr"][1:])
    assert np.max(np.abs(forces[:, 0] - reference["uf"][1:])) < 1e-5
    assert np.max(np.abs(forces[:, 1] - reference["ur"][1:])) < 1e-5


def test_quadrotor_gyro_faults_through_the_fmu(fmu):
    """sensor_fault_3 with the Fig. 8 faults and the spec's noise streams, 50 s at h = 1 ms, against
    the reference (10 significant digits)."""
    trace = np.genfromtxt(REFERENCE_DIR / "sensor_fault_mimo" / "quad_fig8_BSMC.csv", delimiter=",", names=True)
    h, stride = 1e-3, 10
    with open_fmu(fmu("sensor_fault_3")) as handle:
        handle.initialize(**QUAD_FIG8)
        vr_in = [handle.vr[f"u_{i}"] for i in (1, 2, 3)]
        vr_out = [handle.vr[f"{p}_{i}"] for p in ("y", "f") for i in (1, 2, 3)]
        rows = []
        for k in range(stride * (len(trace) - 1) + 1):
            if k % stride == 0:
                row = k // stride
                handle.fmu.setReal(vr_in, [trace[f"x2_{i}"][row] for i in (1, 2, 3)])
                rows.append(handle.fmu.getReal(vr_out))
            handle.fmu.doStep(k * h, h)
    rows = np.array(rows)
    for i in range(3):
        assert np.allclose(rows[:, i], trace[f"y2_{i + 1}"], rtol=1e-9, atol=1e-9), i
        assert np.allclose(rows[:, 3 + i], trace[f"fs_{i + 1}"], rtol=1e-9, atol=1e-9), i


@pytest.mark.parametrize("name, values, logged", [
    ("actuator_fault_1", {"rho_offset_1": 1.3},
     "parameter ActuatorFault1.rho_offset_1 = 1.3 is not allowed: expected a finite float in [0, 1]"),
    ("actuator_fault_2", {"markov_q_2": "-1 1; 2 -1.5"},
     "parameter ActuatorFault2.markov_q_2 = '-1 1; 2 -1.5' is not allowed: expected a generator matrix "
     "'q11 q12; q21 q22' whose rows sum to zero (within 1e-09); row 2 sums to 0.5"),
    ("actuator_fault_1", {"noise_std_1": -2.0},
     "parameter ActuatorFault1.noise_std_1 = -2.0 is not allowed: expected a finite float in [0, 1e+12]"),
    ("actuator_fault_1", {"b_l_1": 0.5}, "parameter ActuatorFault1.b_l_1 = 0.5 is not allowed"),
    ("sensor_fault_3", {"meas_noise_std_3": -0.1}, "parameter SensorFault3.meas_noise_std_3 = -0.1 is not allowed"),
    ("sensor_fault_1", {"kappa_offset_1": -0.5}, "parameter SensorFault1.kappa_offset_1 = -0.5 is not allowed"),
    ("sensor_fault_1", {"effect_1": "bias+freeze"}, "parameter SensorFault1.effect_1 = 'bias+freeze' is not allowed"),
])
def test_invalid_parameters_are_refused_at_set_time_with_a_logged_error(fmu, name, values, logged):
    with open_fmu(fmu(name)) as handle:
        handle.fmu.setupExperiment(startTime=0.0)
        handle.fmu.enterInitializationMode()
        variable = next(iter(values))
        before = handle.fmu.getString([handle.vr[variable]]) if handle.types[variable] == "String" else \
            handle.fmu.getReal([handle.vr[variable]])
        with pytest.raises(FMICallException, match="status 3"):  # fmi2Error from the setter
            handle.set(**values)
        assert any(logged in line for line in handle.log), handle.log
        after = handle.fmu.getString([handle.vr[variable]]) if handle.types[variable] == "String" else \
            handle.fmu.getReal([handle.vr[variable]])
        assert after == before  # the old value stays
        # FMI 2.0 (2.1.3): after fmi2Error the instance goes on only after fmi2Reset (or fmi2SetFMUstate)
        with pytest.raises(FMICallException, match="fmi2ExitInitializationMode failed with status 3"):
            handle.fmu.exitInitializationMode()
        assert any("not allowed in state 'error'" in line for line in handle.log), handle.log
        handle.fmu.reset()
        handle.fmu.setupExperiment(startTime=0.0)
        handle.fmu.enterInitializationMode()
        handle.fmu.exitInitializationMode()
        handle.fmu.doStep(0.0, 1e-3)


def _initialize_refused(handle, **values) -> None:
    """Set ``values`` in initialization mode; fmi2ExitInitializationMode must return fmi2Error."""
    handle.fmu.setupExperiment(startTime=0.0)
    handle.fmu.enterInitializationMode()
    handle.set(**values)
    with pytest.raises(FMICallException, match="fmi2ExitInitializationMode failed with status 3"):
        handle.fmu.exitInitializationMode()


def test_invalid_relation_is_an_error_at_initialization_and_the_fmu_refuses_to_step(fmu):
    with open_fmu(fmu("actuator_fault_1")) as handle:
        _initialize_refused(handle, effect_1="dead_zone", b_l_1=0.0, b_r_1=0.0)
        assert any("ActuatorFault1: channel 1: dead zone b_l_1 = 0 must be below b_r_1 = 0" in line
                   for line in handle.log), handle.log
        with pytest.raises(FMICallException, match="status 3"):
            handle.fmu.doStep(0.0, 1e-3)
    with open_fmu(fmu("actuator_fault_1")) as handle:
        _initialize_refused(handle, effect_1="loe", rho_profile_1="sine", rho_offset_1=0.5, rho_amplitude_1=0.6)
        assert any("takes values in [-0.1, 1.1], outside the allowed [0, 1]" in line for line in handle.log)
        with pytest.raises(FMICallException, match="status 3"):
            handle.fmu.doStep(0.0, 1e-3)
    with open_fmu(fmu("actuator_fault_1")) as handle:  # canonical effect names are stored
        handle.initialize(effect_1="bias+loe")
        assert handle.fmu.getString([handle.vr["effect_1"]]) == [b"loe+bias"] and handle.log == []


def test_same_seed_gives_the_same_fmu_run_in_another_process(fmu):
    path = fmu("actuator_fault_2")
    script = textwrap.dedent(f"""
        import fmpy, numpy as np
        result = fmpy.simulate_fmu({str(path)!r}, stop_time=2.0, step_size=1e-3, output_interval=1e-3,
                                   start_values={{"effect_1": "markov_loe+noise", "markov_q_1": "-4 4; 3 -3",
                                                  "markov_scaling_1": "1 0.3", "noise_std_1": 0.5, "seed": 13,
                                                  "effect_2": "bias", "activation_2": "markov", "bias_offset_2": 1.0}},
                                   input=np.array([(0.0, 1.0, 1.0), (2.0, 1.0, 1.0)],
                                                  dtype=[("time", float), ("u_1", float), ("u_2", float)]),
                                   output=["y_1", "y_2", "mode_1"])
        print(np.column_stack([result["y_1"], result["y_2"], result["mode_1"]]).tobytes().hex())
    """)
    # the last line: FMPy prints 'Warning: missing input for variable ...' for the trigger inputs not given
    runs = [subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                           check=True).stdout.strip().splitlines()[-1] for _ in range(2)]
    assert runs[0] == runs[1]
    values = np.frombuffer(bytes.fromhex(runs[0])).reshape(-1, 3)
    assert values.shape[0] == 2001 and len(np.unique(values[:, 0])) > 1000 and set(values[:, 1]) == {1.0, 2.0}
