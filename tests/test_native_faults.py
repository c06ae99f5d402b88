"""Native fault FMUs against the Python fault FMUs: every effect, activation (trigger conditions and
intermittent episodes too), profile, Markov chain, noise and delay, and every link fault, bit for bit
through FMPy, also after get/set/serialize FMU state (saved mid-episode) and fmi2Reset."""

from __future__ import annotations

import math
from typing import Dict, List

import numpy as np
import pytest

from .fmi_helpers import open_fmu
from .test_faults_fmu import MIXED_ACTUATOR, MIXED_SENSOR
from .test_faults_markov import HALFCAR

STEP = 1e-3
STEPS = 600

ACTUATOR_CASES: Dict[str, Dict] = {
    "mixed": MIXED_ACTUATOR,
    "halfcar_markov": {**HALFCAR, "effect_3": "none", "effect_4": "none"},
    "three_and_four_modes": dict(effect_1="markov_loe", markov_q_1="-3 2 1; 0.5 -1 0.5; 1 1 -2",
                                 markov_scaling_1="1 0.5 0.2", effect_2="stuck_value", activation_2="markov",
                                 markov_q_2="-9 3 3 3; 1 -3 1 1; 2 2 -6 2; 1 1 1 -3", markov_mode0_2=2,
                                 stuck_value_2=-0.25, effect_3="delay", delay_3=0.007, t_on_3=0.05,
                                 effect_4="loe+bias+noise", rho_profile_4="step", rho_offset_4=1.0,
                                 rho_amplitude_4=-0.5, rho_t0_4=0.1, t_off_4=0.4, bias_profile_4="step",
                                 bias_offset_4=0.2, bias_amplitude_4=-0.1, bias_t0_4=0.2, noise_mean_4=0.01,
                                 noise_std_4=0.3, seed=5),
    "profiles_and_dead_zone": dict(effect_1="dead_zone+gain+saturation", h_l0_1=0.8, h_l_sin_1=0.2, h_r0_1=0.75,
                                   h_r_cos_1=0.2, b_l_1=-0.7, b_r_1=0.5, gain_profile_1="sine", gain_amplitude_1=0.8,
                                   activation_1="always", sat_min_1=-0.9, sat_max_1=0.8,
                                   effect_2="loe_bias", rho_profile_2="sine", rho_offset_2=0.8, rho_amplitude_2=0.1,
                                   bias_profile_2="sine", bias_offset_2=0.5, bias_amplitude_2=0.2,
                                   bias_phase_2=math.pi / 2, t_on_2=0.2, effect_3="stuck_hold", t_on_3=0.1,
                                   t_off_3=0.3, effect_4="bias+loe", rho_profile_4="square", rho_offset_4=0.5,
                                   rho_amplitude_4=0.5, rho_omega_4=30.0, activation_4="probability",
                                   probability_per_hour_4=0.5, t_on_4=0.0, seed=123),
    "episodes": dict(effect_1="stuck_value", stuck_value_1=-0.5, activation_1="condition", trigger_direction_1="rising",
                     trigger_level_1=0.3, trigger_delay_1=0.004,
                     effect_2="loe+noise", rho_offset_2=0.4, noise_std_2=0.1, activation_2="intermittent", mttf_2=0.05,
                     mttr_2=0.02, t_on_2=0.01,
                     effect_3="bias", bias_offset_3=0.7, activation_3="condition", trigger_source_3="label",
                     trigger_latch_3=True, t_on_3=0.1, t_off_3=0.5,
                     effect_4="markov_loe", markov_q_4="-40 40; 30 -30", markov_scaling_4="1 0.2",
                     activation_4="intermittent", intermittent_durations_4="fixed", mttf_4=0.03, mttr_4=0.015,
                     seed=77),
}
SENSOR_CASES: Dict[str, Dict] = {
    "mixed": MIXED_SENSOR,
    "every_kind": dict(effect_1="bias+drift+loss_of_accuracy+loss_of_effectiveness+noise", bias_profile_1="ramp",
                       bias_amplitude_1=0.5, drift_rate_1=0.2, drift_origin_1="absolute", drift_t_ref_1=0.1,
                       loa_amplitude_1=0.3, loa_frequency_1=7.0, loa_initial_sign_1=-1, kappa_profile_1="step",
                       kappa_offset_1=1.0, kappa_amplitude_1=-0.7, kappa_t0_1=0.3, noise_std_1=0.1,
                       meas_noise_std_1=0.01, t_on_1=0.15, effect_2="loss_of_accuracy", loa_shape_2="random",
                       loa_amplitude_2=0.4, activation_2="probability", probability_per_hour_2=0.99,
                       effect_3="freeze", t_on_3=0.2, t_off_3=0.45, meas_noise_std_3=0.05,
                       effect_4="drift+noise", drift_rate_4=-1.0, activation_4="markov",
                       markov_q_4="-20 20; 10 -10", noise_std_4=0.2, meas_noise_mean_4=0.01, seed=2015),
    "episodes": dict(
        effect_1="drift+loss_of_accuracy", drift_rate_1=1.0, loa_amplitude_1=0.2, loa_frequency_1=50.0,
        activation_1="condition", trigger_direction_1="falling", trigger_level_1=0.0, trigger_delay_1=0.002,
        effect_2="freeze", activation_2="intermittent", mttf_2=0.04, mttr_2=0.01, meas_noise_std_2=0.02,
        effect_3="loss_of_accuracy", loa_shape_3="random", loa_amplitude_3=0.3, activation_3="intermittent",
        mttf_3=0.02, mttr_3=0.03, meas_noise_std_3=0.01,
        effect_4="bias", bias_offset_4=0.4, activation_4="condition", trigger_direction_4="below", trigger_level_4=-0.2,
        trigger_latch_4=True, seed=2015),
}
LINK_CASES: Dict[str, Dict] = {
    "loss_delay_jitter": dict(effect_1="loss", loss_probability_1=0.3, on_loss_1="zero",
                              effect_2="quantization+delay+loss", loss_model_2="gilbert_elliott", ge_p_2=0.1, ge_r_2=0.3,
                              delay_steps_2=2, jitter_steps_2=3, quant_step_2=0.05,
                              effect_3="delay", jitter_steps_3=5, activation_3="intermittent", mttf_3=0.03, mttr_3=0.05,
                              effect_4="stuck_hold", activation_4="condition", trigger_direction_4="rising",
                              trigger_level_4=0.5, seed=4),
    "markov_probability_condition": dict(effect_1="stuck_value", stuck_value_1=2.0, t_on_1=0.1, t_off_1=0.3,
                                         effect_2="loss", loss_model_2="gilbert_elliott", ge_loss_good_2=0.05,
                                         ge_loss_bad_2=0.8, activation_2="markov", markov_q_2="-40 40; 30 -30",
                                         effect_3="delay", delay_steps_3=7, initial_value_3=-3.0,
                                         activation_3="always",
                                         effect_4="quantization", quant_step_4=0.25, activation_4="condition",
                                         trigger_source_4="label", seed=9),
}
#: Cases whose state is saved at STEPS // 3 in the middle of an episode of some channel.
MID_EPISODE = {"episodes", "loss_delay_jitter", "markov_probability_condition"}


def _outputs(handle) -> List[str]:
    return [v.name for v in handle.description.modelVariables if v.causality == "output"]


def _read(handle, names) -> List[float]:
    values = []
    for name in names:
        vr = [handle.vr[name]]
        kind = handle.types[name]
        if kind == "Real":
            values.append(handle.fmu.getReal(vr)[0])
        elif kind == "Integer":
            values.append(float(handle.fmu.getInteger(vr)[0]))
        else:
            values.append(float(bool(handle.fmu.getBoolean(vr)[0])))
    return values


def _inputs(k: int, n: int) -> Dict[str, float]:
    """The signal inputs and both trigger inputs of every channel at step ``k``."""
    values: Dict[str, float] = {}
    for i in range(1, n + 1):
        values[f"u_{i}"] = math.sin(0.013 * k * (i + 1)) + 0.3 * math.cos(0.071 * k)
        values[f"trigger_{i}"] = math.sin(0.021 * k * i + i)
        values[f"trigger_label_{i}"] = (k // (23 + 10 * i)) % 3 == 1
    return values


def _drive(handle, parameters: Dict, first: int, last: int, names) -> np.ndarray:
    n = sum(1 for v in handle.description.modelVariables if v.name.startswith("u_"))
    rows = []
    for k in range(first, last):
        handle.set(**_inputs(k, n))
        rows.append(_read(handle, names))
        handle.fmu.doStep(k * STEP, STEP)
    return np.array(rows)


def _run(path, parameters: Dict) -> Dict[str, np.ndarray]:
    """A run with a state saved at 1/3, serialized and restored at 2/3 (the rest run again), and
    the same run after fmi2Reset."""
    with open_fmu(path) as handle:
        names = _outputs(handle)
        handle.initialize(0.0, **parameters)
        head = _drive(handle, parameters, 0, STEPS // 3, names)
        state = handle.fmu.getFMUstate()
        serialized = handle.fmu.serializeFMUstate(state)
        tail = _drive(handle, parameters, STEPS // 3, STEPS, names)
        handle.fmu.setFMUstate(handle.fmu.deSerializeFMUstate(serialized))
        again = _drive(handle, parameters, STEPS // 3, STEPS, names)
        handle.fmu.freeFMUstate(state)
        handle.fmu.reset()
        handle.initialize(0.0, **parameters)
        reset = _drive(handle, parameters, 0, STEPS, names)
    return {"run": np.vstack([head, tail]), "restored": again, "reset": reset, "names": names}


@pytest.mark.parametrize("fmu_name, case, parameters",
                         [("actuator_fault_4", c, p) for c, p in ACTUATOR_CASES.items()]
                         + [("sensor_fault_4", c, p) for c, p in SENSOR_CASES.items()]
                         + [("link_fault_4", c, p) for c, p in LINK_CASES.items()])
def test_native_fault_fmu_equals_the_python_one_bit_for_bit(fmu, native_fmu, fmu_name, case, parameters):
    python = _run(fmu(fmu_name), parameters)
    native = _run(native_fmu(fmu_name), parameters)
    for part in ("run", "restored", "reset"):
        assert python[part].tobytes() == native[part].tobytes(), f"{fmu_name} {case}: {part} differs"
    assert native["restored"].tobytes() == native["run"][STEPS // 3:].tobytes()
    assert native["reset"].tobytes() == native["run"].tobytes()
    active = [k for k, name in enumerate(native["names"]) if name.startswith("active_")]
    assert any(np.any(native["run"][:, k]) for k in active)  # the faults acted
    if case in MID_EPISODE:  # the state was saved inside an episode that ends later
        run, saved = native["run"], STEPS // 3
        assert any(run[saved - 1, k] and run[saved, k] and not np.all(run[saved:, k]) for k in active), case
    if fmu_name == "link_fault_4":  # losses, delays and held values happened
        lost = [k for k, name in enumerate(native["names"]) if name.startswith("lost_")]
        age = [k for k, name in enumerate(native["names"]) if name.startswith("age_")]
        assert any(np.any(native["run"][:, k]) for k in lost) and any(np.any(native["run"][:, k] > 1) for k in age)
