"""The detection scenarios (scenarios/detection/) through the orchestrator and the FMUs.

* The observer of the plant's exact discrete model, started at the plant's state, has a residual of
  zero to round-off without a fault, in closed loop (demo loop and half-car).
* With the fault, every alarm is the one this test predicts independently: the plant's discrete
  map is measured by stepping the plant block itself from unit states and unit forces, the observer
  error follows ``e+ = (A - L C) e + B_plant w`` with ``w`` the recorded fault force (delivered minus
  commanded) and ``L``, ``C`` the scenario's, ``r = C e``; the detector's rule is applied by hand.
* Under measurement noise (demo_noise_ewma), the residual is predicted from the recorded noise as
  well (``e+ = (A - L C) e + B w - L d``, ``r = C e + d``) and the EWMA alarms by hand from it.
* The scenarios' observer texts are what ``scenarios/detection/derive_models.py`` derives.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from typing import Dict, List, Sequence, Tuple

import numpy as np
import pytest

import orchestrator
from ftc_fmu.core.numbers import parse_numbers
from ftc_fmu.plants.halfcar import HalfCarPlant
from ftc_fmu.plants.mass_spring_damper import MassSpringDamper

ROOT = Path(__file__).resolve().parents[1]
DETECTION = ROOT / "scenarios" / "detection"
EPS = np.finfo(float).eps
HALFCAR_STATES = ("z_c", "dz_c", "phi", "dphi", "z_f", "dz_f", "z_r", "dz_r")
HALFCAR_LINEAR = {"k_fn": 0.0, "k_rn": 0.0, "b_fe": 1000.0, "b_fc": 1000.0, "b_re": 1000.0, "b_rc": 1000.0,
                  "n_substeps": 10}


def _derive_models():
    spec = importlib.util.spec_from_file_location("derive_models", DETECTION / "derive_models.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("derive_models", module)
    spec.loader.exec_module(module)
    return module


def _matrix(text: str) -> np.ndarray:
    return np.array(parse_numbers(text).values)


def _scenario_parameters(stem: str, component: str) -> Dict[str, object]:
    return dict(orchestrator.load_scenario(DETECTION / f"{stem}.toml").components[component].parameters)


def _run(stem: str, tmp_path: Path, overrides=None):
    return orchestrator.run_scenario(DETECTION / f"{stem}.toml", out=tmp_path / stem, overrides=overrides,
                                     plots=False)


# ---------------------------------------------------------------------------- the plants' own maps
def _msd_map(h: float) -> Tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd) of the demo plant's step: the block stepped from (1, 0), (0, 1) and under f = 1."""
    columns = []
    for x0, v0, f in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)):
        plant = MassSpringDamper(m=1.0, c=0.4, k=4.0, x0=x0, v0=v0, substeps=10)
        plant.set_inputs(f=f)
        plant.step(0.0, h)
        columns.append(plant.state)
    return np.column_stack(columns[:2]), np.column_stack(columns[2:])


def _halfcar_map(h: float) -> Tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd) of the linear half-car's step: the block stepped from each unit state and unit force."""
    columns = []
    for k in range(10):
        initial = {f"{name}0": (1.0 if k == j else 0.0) for j, name in enumerate(HALFCAR_STATES)}
        plant = HalfCarPlant(**HALFCAR_LINEAR, **initial)
        plant.set_inputs(u_f=1.0 if k == 8 else 0.0, u_r=1.0 if k == 9 else 0.0)
        plant.step(0.0, h)
        columns.append(np.array(plant.state))
    return np.column_stack(columns[:8]), np.column_stack(columns[8:])


def test_the_plant_maps_are_linear_so_that_unit_responses_are_the_discrete_model():
    """The maps above are the plants' steps: a random state and force step equals Ad x + Bd u."""
    rng = np.random.default_rng(30)
    ad, bd = _halfcar_map(1e-3)
    x, u = rng.normal(size=8) * 0.01, rng.normal(size=2) * 100.0
    plant = HalfCarPlant(**HALFCAR_LINEAR, **{f"{n}0": v for n, v in zip(HALFCAR_STATES, x)})
    plant.set_inputs(u_f=u[0], u_r=u[1])
    plant.step(0.0, 1e-3)
    np.testing.assert_allclose(plant.state, ad @ x + bd @ u, rtol=0, atol=1e-15)


def _predicted_residuals(ad: np.ndarray, bd: np.ndarray, observer: Dict[str, object],
                         fault_force: np.ndarray, sensor_error=None) -> np.ndarray:
    """``r_k = C e_k + d_k``, ``e_{k+1} = (Ad - L C) e_k + Bd w_k - L d_k``, ``e_0 = 0`` (observer
    started at the plant's state), ``w`` the force error, ``d`` the measurement error (0 if None)."""
    c, gain = _matrix(observer["C"]), _matrix(observer["L"])
    error_dynamics = ad - gain @ c
    if sensor_error is None:
        sensor_error = np.zeros((len(fault_force), c.shape[0]))
    e = np.zeros(ad.shape[0])
    residuals = []
    for w, d in zip(fault_force, sensor_error):
        residuals.append(c @ e + d)
        e = error_dynamics @ e + bd @ w - gain @ d
    return np.array(residuals)


def _spectral_radius(observer: Dict[str, object]) -> float:
    a, c, gain = (_matrix(observer[k]) for k in ("A", "C", "L"))
    return float(np.max(np.abs(np.linalg.eigvals(a - gain @ c))))


def _round_off_bound(observer: Dict[str, object], states: np.ndarray) -> float:
    """64 ulp of the largest state per step, accumulated through ``A - L C``: what round-off can give."""
    return 64.0 * EPS * float(np.max(np.abs(states))) / (1.0 - _spectral_radius(observer))


# ---------------------------------------------------------------------------- the detectors by hand
def _threshold_alarms(z: Sequence[float], on: float, off: float, n: int, m: int) -> List[bool]:
    alarms, alarm, over_count, under_count = [], False, 0, 0
    for value in np.abs(z):
        if alarm:
            under_count = under_count + 1 if value < off else 0
            if under_count >= m:
                alarm, under_count = False, 0
        else:
            over_count = over_count + 1 if value > on else 0
            if over_count >= n:
                alarm, over_count = True, 0
        alarms.append(alarm)
    return alarms


def _cusum_reset_alarms(z: Sequence[float], drift: float, threshold: float, m: int) -> List[bool]:
    """Two-sided CUSUM restarted at every detection, raised at once, cleared after m samples under."""
    alarms, alarm, under_count, g_pos, g_neg = [], False, 0, 0.0, 0.0
    for value in z:
        g_pos, g_neg = max(0.0, g_pos + value - drift), max(0.0, g_neg - value - drift)
        over = max(g_pos, g_neg) > threshold
        if alarm:
            under_count = 0 if over else under_count + 1
            if under_count >= m:
                alarm, under_count = False, 0
        elif over:
            alarm = True
        if alarm and over:
            g_pos = g_neg = 0.0
        alarms.append(alarm)
    return alarms


def _ewma_alarms(z: Sequence[float], lam: float, limit: float, sigma: float, n: int, m: int) -> List[bool]:
    """EWMA ``w = lam z + (1 - lam) w`` from 0, over while ``|w| > limit sigma sqrt(lam / (2 - lam))``;
    raised at the n-th consecutive over sample, cleared at the m-th consecutive one not over."""
    level = limit * sigma * np.sqrt(lam / (2.0 - lam))
    alarms, alarm, count, w = [], False, 0, 0.0
    for value in z:
        w = lam * value + (1.0 - lam) * w
        over = abs(w) > level
        count = count + 1 if over != alarm else 0
        if count >= (m if alarm else n):
            alarm, count = not alarm, 0
        alarms.append(alarm)
    return alarms


def _onsets(time: np.ndarray, flags: np.ndarray) -> np.ndarray:
    flags = np.asarray(flags, dtype=bool)
    return time[np.flatnonzero(flags & ~np.concatenate(([False], flags[:-1])))]


def _episodes(time: np.ndarray, active: np.ndarray) -> List[Tuple[float, float]]:
    """(onset, end) of each interval where ``active`` holds (end: the first sample without it, or inf)."""
    active = np.asarray(active, dtype=bool)
    starts = np.flatnonzero(active & ~np.concatenate(([False], active[:-1])))
    ends = np.flatnonzero(~active & np.concatenate(([False], active[:-1])))
    return [(float(time[s]), float(time[ends[ends > s][0]]) if np.any(ends > s) else np.inf) for s in starts]


def _delays(time: np.ndarray, active: np.ndarray, alarm: np.ndarray) -> List[float]:
    """Per fault episode: the first alarm onset in [onset, end) minus the onset (s), NaN if none."""
    onsets = _onsets(time, alarm)
    delays = []
    for start, end in _episodes(time, active):
        inside = onsets[(onsets >= start) & (onsets < end)]
        delays.append(float(inside[0] - start) if inside.size else float("nan"))
    return delays


# ---------------------------------------------------------------------------- the demo loop
def test_demo_observer_residual_is_zero_to_round_off_without_the_fault(tmp_path):
    result = _run("demo_observer", tmp_path, {"actuator.effect_1": "none"})
    observer = _scenario_parameters("demo_observer", "observer")
    states = np.column_stack([result["plant.x"], result["plant.v"]])
    bound = _round_off_bound(observer, states)
    residual = np.max(np.abs(result["observer.r_1"]))
    assert residual <= bound, (residual, bound)
    assert bound < 1e-12  # round-off: 8 orders of magnitude below the 0.1 mm the detector scales by
    assert not np.any(result["detector.alarm_1"])


def test_demo_observer_detects_the_loss_of_effectiveness_with_the_predicted_delay(tmp_path):
    result = _run("demo_observer", tmp_path)
    time = result.time
    observer = _scenario_parameters("demo_observer", "observer")
    detector = _scenario_parameters("demo_observer", "detector")
    h = time[1] - time[0]
    ad, bd = _msd_map(h)
    fault_force = (result["actuator.y_1"] - result["controller.u"])[:, None]
    predicted = _predicted_residuals(ad, bd, observer, fault_force)[:, 0]
    measured = result["observer.r_1"]
    # the prediction and the run differ by the run's round-off only (the states are of order 1 m)
    bound = _round_off_bound(observer, np.column_stack([result["plant.x"], result["plant.v"]]))
    assert np.max(np.abs(predicted - measured)) <= bound
    alarms = _threshold_alarms(predicted / detector["scale_1"], detector["on_level_1"], detector["off_level_1"],
                               detector["persistence_on_1"], detector["persistence_off_1"])
    assert np.array_equal(np.asarray(alarms), result["detector.alarm_1"].astype(bool))
    measured_delays = _delays(time, result["actuator.active_1"], result["detector.alarm_1"])
    predicted_delays = _delays(time, result["actuator.active_1"], np.asarray(alarms))
    assert measured_delays == predicted_delays
    # one episode from 5 s: |r| first exceeds 0.1 mm 14 ms after the onset (about t^2 m/s^2 * 1 s^2
    # for the force error -0.5 u = -2 N on 1 kg, slowed by the observer's correction), plus the
    # 4 more samples persistence asks for; no alarm before, none cleared after
    assert predicted_delays == [pytest.approx(0.018, abs=1e-9)]
    first_over = time[np.argmax(np.abs(predicted) > detector["scale_1"])]
    assert first_over - 5.0 == pytest.approx(0.014, abs=1e-9)
    assert not np.any(result["detector.alarm_1"][time < 5.0]) and np.all(result["detector.alarm_1"][time >= 5.018])


# ---------------------------------------------------------------------------- the demo loop under noise
def test_demo_noise_ewma_detects_the_actuator_bias_under_noise_with_the_predicted_alarms(tmp_path):
    """The residual is the recorded sensor noise d and force error w through the error dynamics;
    the EWMA rule applied by hand to it gives the FMU's alarm at every sample."""
    result = _run("demo_noise_ewma", tmp_path)
    time = result.time
    observer = _scenario_parameters("demo_noise_ewma", "observer")
    detector = _scenario_parameters("demo_noise_ewma", "detector")
    ad, bd = _msd_map(time[1] - time[0])
    fault_force = (result["actuator.y_1"] - result["controller.u"])[:, None]
    sensor_error = (result["sensor.y_1"] - result["plant.x"])[:, None]
    np.testing.assert_allclose(sensor_error[:, 0], result["sensor.noise_1"], rtol=0, atol=4 * EPS)  # |x| <= 1.1 m
    assert np.array_equal(fault_force[:, 0] != 0.0, result["actuator.active_1"].astype(bool))
    assert np.all(fault_force[time >= 5.0] == -0.5)
    predicted = _predicted_residuals(ad, bd, observer, fault_force, sensor_error)[:, 0]
    measured = result["observer.r_1"]
    bound = _round_off_bound(observer, np.column_stack([result["plant.x"], result["plant.v"]]))
    assert np.max(np.abs(predicted - measured)) <= bound
    alarms = _ewma_alarms(predicted / detector["scale_1"], detector["ewma_lambda_1"], detector["ewma_limit_1"],
                          detector["ewma_sigma_1"], detector["persistence_on_1"], detector["persistence_off_1"])
    assert np.array_equal(np.asarray(alarms), result["detector.alarm_1"].astype(bool))
    measured_delays = _delays(time, result["actuator.active_1"], result["detector.alarm_1"])
    assert measured_delays == _delays(time, result["actuator.active_1"], np.asarray(alarms))
    # no alarm in the 5 s of noise before the fault; the bias (about 0.5 residual standard deviations)
    # is found 51 ms after its onset (the EWMA averages over about 2 / lambda = 40 samples)
    assert not np.any(result["detector.alarm_1"][time < 5.0])
    assert measured_delays == [pytest.approx(0.051, abs=1e-9)]


def test_demo_noise_ewma_residual_has_the_derived_standard_deviation_before_the_fault(tmp_path):
    """Sample standard deviation of r over [1, 5) s (4,000 samples) against derive_models'
    sigma sqrt(C S C' + 1) = 1.0539e-4 m: within 5 % (about 4 standard errors of the estimate, the
    residual being correlated over a few samples), and the derivation's closed form against a
    direct sum of the error dynamics' impulse response."""
    module = _derive_models()
    observer = _scenario_parameters("demo_noise_ewma", "observer")
    sigma = module.residual_standard_deviation(observer, 1e-4)
    a, c, gain = (_matrix(observer[k]) for k in ("A", "C", "L"))
    impulse, e = [1.0], -gain[:, 0]  # r_k response to d_0 = 1: 1 at k = 0, then C F^(k-1) (-L)
    for _ in range(5000):
        impulse.append(float(c[0] @ e))
        e = (a - gain @ c) @ e
    assert sigma == pytest.approx(1e-4 * np.sqrt(np.sum(np.square(impulse))), rel=1e-12)
    result = _run("demo_noise_ewma", tmp_path, {"actuator.effect_1": "none"})
    window = (result.time >= 1.0) & (result.time < 5.0)
    sample = float(np.std(result["observer.r_1"][window]))
    assert sample == pytest.approx(sigma, rel=0.05), (sample, sigma)
    assert not np.any(result["detector.alarm_1"])  # and without the fault: no alarm in 10 s


def test_demo_noise_ewma_uses_the_demo_observer_and_the_derived_ewma_parameters():
    module = _derive_models()
    assert _scenario_parameters("demo_noise_ewma", "observer") == _scenario_parameters("demo_observer", "observer")
    detector = _scenario_parameters("demo_noise_ewma", "detector")
    for key, value in module.demo_noise_ewma().items():
        assert detector[key] == pytest.approx(value, rel=1e-12), key
    assert _scenario_parameters("demo_noise_ewma", "sensor")["meas_noise_std_1"] == module.DEMO_RESOLUTION[0]


# ---------------------------------------------------------------------------- the half-car
def test_halfcar_observer_residual_is_zero_to_round_off_without_faults(tmp_path):
    result = _run("halfcar_markov_observer", tmp_path, {"fault.effect_1": "none", "fault.effect_2": "none"})
    observer = _scenario_parameters("halfcar_markov_observer", "observer")
    states = np.column_stack([result[f"plant.{name}"] for name in HALFCAR_STATES])
    bound = _round_off_bound(observer, states)
    for j in range(1, 5):
        residual = np.max(np.abs(result[f"observer.r_{j}"]))
        assert residual <= bound, (j, residual, bound)
    assert bound < 1e-11  # the detector scales by 0.1 mm, 1 mm/s, 0.1 mrad, 1 mrad/s
    assert not np.any(result["detector.any_alarm"])


def test_halfcar_observer_detects_the_markov_failures_with_the_predicted_delays(tmp_path):
    result = _run("halfcar_markov_observer", tmp_path)
    time = result.time
    observer = _scenario_parameters("halfcar_markov_observer", "observer")
    detector = _scenario_parameters("halfcar_markov_observer", "detector")
    ad, bd = _halfcar_map(time[1] - time[0])
    fault_force = np.column_stack([result["fault.y_1"] - result["ctrl.v_f"], result["fault.y_2"] - result["ctrl.v_r"]])
    predicted = _predicted_residuals(ad, bd, observer, fault_force)
    bound = _round_off_bound(observer, np.column_stack([result[f"plant.{name}"] for name in HALFCAR_STATES]))
    channel_alarms = []
    for j in range(1, 5):
        measured = result[f"observer.r_{j}"]
        assert np.max(np.abs(predicted[:, j - 1] - measured)) <= bound, j
        alarms = _cusum_reset_alarms(predicted[:, j - 1] / detector[f"scale_{j}"], detector[f"cusum_drift_{j}"],
                                     detector[f"cusum_threshold_{j}"], detector[f"persistence_off_{j}"])
        assert np.array_equal(np.asarray(alarms), result[f"detector.alarm_{j}"].astype(bool)), j
        channel_alarms.append(alarms)
    any_alarm = np.any(np.array(channel_alarms), axis=0)
    assert np.array_equal(any_alarm, result["detector.any_alarm"].astype(bool))
    active = result["fault.active_1"].astype(bool) | result["fault.active_2"].astype(bool)
    measured_delays = _delays(time, active, result["detector.any_alarm"])
    predicted_delays = _delays(time, active, any_alarm)
    assert np.array_equal(measured_delays, predicted_delays, equal_nan=True)
    # the first episode (front actuator at 0.266 s, while the controller pushes 100-200 N) is found
    # 17 ms after its onset, on the heave rate; the later ones act on commands below 1 N: not found
    episodes = _episodes(time, active)
    assert episodes[0][0] == pytest.approx(0.266, abs=1e-9)
    assert measured_delays[0] == pytest.approx(0.017, abs=1e-9)
    assert all(np.isnan(d) for d in measured_delays[1:])
    first = np.argmax(result["detector.any_alarm"])
    assert result["detector.isolated"][first] == 2
    assert not np.any(result["detector.any_alarm"][time < 0.266])


# ---------------------------------------------------------------------------- the derivation
@pytest.mark.parametrize("stem, derive", [("demo_observer", "demo_observer"),
                                          ("halfcar_markov_observer", "halfcar_observer"),
                                          ("halfcar_s1_markov_observer", "halfcar_road_observer")])
def test_scenario_observers_are_the_derived_models(stem, derive):
    derived = getattr(_derive_models(), derive)()
    shipped = _scenario_parameters(stem, "observer")
    assert set(shipped) == set(derived)
    for key in ("C", "D", "x_hat0"):
        assert shipped[key] == derived[key]
    for key in ("A", "B", "L"):  # the same to round-off (BLAS may sum in another order elsewhere)
        np.testing.assert_allclose(_matrix(shipped[key]), _matrix(derived[key]), rtol=1e-12,
                                   atol=1e-15 * np.max(np.abs(_matrix(derived[key]))))


def test_derived_halfcar_model_is_the_plant_right_hand_side():
    """halfcar_continuous (from the spec's equations) equals the plant block's derivatives."""
    module = _derive_models()
    a_c, b_c, _ = module.halfcar_continuous(**module.HALFCAR)
    plant = HalfCarPlant(**HALFCAR_LINEAR)
    columns = [plant.derivatives_at(0.0, np.eye(8)[i]) for i in range(8)]
    np.testing.assert_allclose(np.array(columns).T, a_c, rtol=1e-15, atol=0)
    for k, name in enumerate(("u_f", "u_r")):
        plant.set_inputs(**{"u_f": 0.0, "u_r": 0.0, name: 1.0})
        np.testing.assert_allclose(plant.derivatives_at(0.0, np.zeros(8)), b_c[:, k], rtol=1e-15, atol=0)
    road = module.halfcar_road_inputs(**module.HALFCAR)  # the road heights' columns (s1 observer's u_3, u_4)
    for k, name in enumerate(("z0_f", "z0_r")):
        plant.set_inputs(**{"u_f": 0.0, "u_r": 0.0, "z0_f": 0.0, "z0_r": 0.0, name: 1.0})
        np.testing.assert_allclose(plant.derivatives_at(0.0, np.zeros(8)), road[:, k], rtol=1e-15, atol=0)
    plant.set_inputs(z0_f=0.0, z0_r=0.0)
    ad, bd = module.rk4_discrete_model(a_c, b_c, 1e-3, 10)
    plant_ad, plant_bd = _halfcar_map(1e-3)
    np.testing.assert_allclose(ad, plant_ad, rtol=0, atol=64 * EPS)
    np.testing.assert_allclose(bd, plant_bd, rtol=0, atol=64 * EPS * np.max(np.abs(bd)))


# ---------------------------------------------------------------- the showcase loop's observer
def _halfcar_road_map(h: float) -> Tuple[np.ndarray, np.ndarray]:
    """(B_z0, B_dz0) of the linear half-car's step: the block stepped from rest under a unit road
    height (held) and a unit road rate (the plant extrapolates z0 + dz0 s over the step)."""
    columns = []
    for name in ("z0_f", "z0_r", "dz0_f", "dz0_r"):
        plant = HalfCarPlant(**HALFCAR_LINEAR, **{f"{n}0": 0.0 for n in HALFCAR_STATES})
        plant.set_inputs(**{name: 1.0})
        plant.step(0.0, h)
        columns.append(np.array(plant.state))
    return np.column_stack(columns[:2]), np.column_stack(columns[2:])


def test_halfcar_s1_observer_error_is_the_road_rate_it_does_not_know(tmp_path):
    """On the linear plant without faults, the S1 loop's observer (road heights as inputs 3, 4, held
    over a step) errs only by what the road's rate adds within each step:
    ``e+ = (A - L C) e + B_dz0 dz0``, with B_dz0 measured on the plant block; its CUSUM alarms are
    those of this predicted residual. The road height columns are the plant's to round-off."""
    linear = {f"plant.{k}": v for k, v in HALFCAR_LINEAR.items()}
    result = _run("halfcar_s1_markov_observer", tmp_path, {**linear, "fault.effect_1": "none",
                                                           "fault.effect_2": "none"})
    time = result.time
    observer = _scenario_parameters("halfcar_s1_markov_observer", "observer")
    detector = _scenario_parameters("halfcar_s1_markov_observer", "detector")
    assert detector == _scenario_parameters("halfcar_markov_observer", "detector")
    ad, bd = _halfcar_map(time[1] - time[0])
    b_z0, b_dz0 = _halfcar_road_map(time[1] - time[0])
    np.testing.assert_allclose(_matrix(observer["B"]), np.hstack([bd, b_z0]), rtol=0,
                               atol=64 * EPS * np.max(np.abs(b_z0)))
    assert np.max(np.abs(result["road.dz0_f"])) > 0.1  # the bump: a road rate the observer does not see
    predicted = _predicted_residuals(ad, b_dz0, observer, np.column_stack([result["road.dz0_f"],
                                                                           result["road.dz0_r"]]))
    states = np.column_stack([result[f"plant.{name}"] for name in HALFCAR_STATES])
    bound = _round_off_bound(observer, states)
    channel_alarms = []
    for j in range(1, 5):
        measured = result[f"observer.r_{j}"]
        assert np.max(np.abs(predicted[:, j - 1] - measured)) <= bound, j
        alarms = _cusum_reset_alarms(predicted[:, j - 1] / detector[f"scale_{j}"], detector[f"cusum_drift_{j}"],
                                     detector[f"cusum_threshold_{j}"], detector[f"persistence_off_{j}"])
        assert np.array_equal(np.asarray(alarms), result[f"detector.alarm_{j}"].astype(bool)), j
        channel_alarms.append(alarms)
    # this error alone (at most 1.5 resolutions) raises the h = 5 CUSUM (drift 0.5): the exact-model
    # scenario's settings are tight for any model error
    assert np.any(channel_alarms) and max(np.max(np.abs(predicted[:, j] / detector[f"scale_{j + 1}"]))
                                          for j in range(4)) < 1.5
