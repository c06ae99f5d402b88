"""The mimo scenario files and their monolithic twins (spec ``sensor_fault_mimo.md`` §4.1, §6.1, §7).

:func:`monolithic_run` builds a :class:`~ftc_fmu.core.BlockDiagram` from a scenario file itself:
every component becomes the block of its FMU (the slave script's ``block_class``), with the file's
parameters and connections (``through`` expanded exactly as the orchestrator does). The acceptance
tests of ``test_mimo_pendulum.py`` and ``test_mimo_quadrotor.py`` therefore check the very loops the
scenario files describe, and the tests here check that the orchestrator's co-simulation of a file
and the monolithic diagram of the same file agree to 1e-9.
"""

from __future__ import annotations

import functools
import math
import re
import sys
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

import numpy as np
import pytest

from ftc_fmu.core import BlockDiagram
from ftc_fmu.fmu.registry import load_slave_class

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios" / "mimo"
PENDULUM_SCENARIOS = ("pend_nominal", "pend_bias", "pend_drift", "pend_loa", "pend_loe", "pend_loe_k075")
QUADROTOR_SCENARIOS = ("quad_nominal", "quad_mixed")
#: Fault onset t_F of each scenario (s): the start of the "post" window of spec §7.2.
FAULT_ONSET = {"pend_bias": 8.0, "pend_drift": 8.0, "pend_loa": 8.0, "pend_loe": 8.0, "pend_loe_k075": 8.0,
               "quad_mixed": 10.0}
AXES = ("phi", "theta", "psi")
_THROUGH = re.compile(r"^(\w+)(?:\[(\d+)\])?$")


def scenario_data(name: str) -> Dict[str, Any]:
    """The parsed TOML of ``scenarios/mimo/<name>.toml``."""
    return tomllib.loads((SCENARIO_DIR / f"{name}.toml").read_text(encoding="utf-8"))


def loop_names(name: str) -> List[str]:
    """The controllers of a scenario, in file order (each closes its own loop)."""
    return [c for c, table in scenario_data(name)["components"].items()
            if table["fmu"].endswith(("_ab_aftc", "_bsmc"))]


def noise_free_overrides(name: str) -> Dict[str, float]:
    """Parameter overrides that switch the gyro noise off on every sensor-fault component."""
    overrides = {}
    for component, table in scenario_data(name)["components"].items():
        for key in table.get("parameters", {}):
            if key.startswith(("meas_noise_mean_", "meas_noise_std_")):
                overrides[f"{component}.{key}"] = 0.0
    return overrides


def build_diagram(name: str, overrides: Optional[Dict[str, Any]] = None) -> BlockDiagram:
    """The scenario's components as blocks, parameters (plus ``overrides``) and connections."""
    data = scenario_data(name)
    overrides = dict(overrides or {})
    diagram = BlockDiagram()
    for component, table in data["components"].items():
        parameters = dict(table.get("parameters", {}))
        for key in [k for k in overrides if k.startswith(component + ".")]:
            parameters[key.split(".", 1)[1]] = overrides.pop(key)
        block = load_slave_class(table["fmu"]).block_class(**parameters)
        for key, value in table.get("start", {}).items():
            block.set_input(key, value)
        diagram.add(component, block)
    assert not overrides, f"overrides for unknown components: {overrides}"
    for connection in data.get("connections", []):
        through = connection.get("through")
        if through is None:
            diagram.connect(connection["from"], connection["to"])
            continue
        fault, channel = _THROUGH.match(through).groups()
        channel = channel or "1"
        diagram.connect(connection["from"], f"{fault}.u_{channel}")
        diagram.connect(f"{fault}.y_{channel}", connection["to"])
    return diagram


def monolithic_run(name: str, overrides: Optional[Dict[str, Any]] = None, noise: bool = True,
                   stop: Optional[float] = None, step: Optional[float] = None,
                   record: Optional[Sequence[str]] = None) -> Dict[str, np.ndarray]:
    """Run a scenario as a BlockDiagram (Gauss-Seidel, as the orchestrator) and return its signals."""
    data = scenario_data(name)
    all_overrides = {} if noise else noise_free_overrides(name)
    all_overrides.update(overrides or {})
    diagram = build_diagram(name, all_overrides)
    experiment = data["experiment"]
    assert experiment.get("algorithm", "gauss-seidel") == "gauss-seidel"
    return diagram.run(experiment.get("start", 0.0), stop if stop is not None else experiment["stop"],
                       step if step is not None else experiment["step"],
                       record=record or data["output"]["record"])


# ---------------------------------------------------------------------- spec §7.2 metrics
def pendulum_metrics(result: Dict[str, np.ndarray], loop: str, t_fault: Optional[float]) -> Dict[str, float]:
    """Spec §7.2 columns for one pendulum loop (rad, N, rad/s) over every communication point.

    RMS e1 and the means are over all points of the window (both ends included); "L5" is the
    last 5 s (t >= T - 5); "post" is t >= t_F.
    """
    t = result["time"]
    e1, u = result[f"{loop}.e1"], result[f"{loop}.u"]
    last5 = t >= t[-1] - 5.0 - 1e-9
    after2 = t >= 2.0 - 1e-9
    metrics = {"max_e1_t2": np.max(np.abs(e1[after2])), "rms_e1": math.sqrt(np.mean(e1 ** 2)),
               "max_u": np.max(np.abs(u)), "max_u_t2": np.max(np.abs(u[after2])),
               "mean_e1_l5": np.mean(np.abs(e1[last5])), "mean_signed_e1_l5": np.mean(e1[last5])}
    fs_error = result[f"gyro_{loop}.f_1"] - result[f"{loop}.fs_hat"]
    metrics["mean_fs_error_l5"] = np.mean(np.abs(fs_error[last5]))
    if t_fault is not None:
        metrics["max_e1_post"] = np.max(np.abs(e1[t >= t_fault - 1e-9]))
    return {k: float(v) for k, v in metrics.items()}


def quadrotor_metrics(result: Dict[str, np.ndarray], loop: str, t_fault: Optional[float]) -> Dict[str, np.ndarray]:
    """Spec §7.2 quadrotor columns per axis (roll, pitch, yaw): e1 in deg, u in N / N m, f_s in deg/s."""
    t = result["time"]
    last5 = t >= t[-1] - 5.0 - 1e-9
    after2 = t >= 2.0 - 1e-9
    rows: Dict[str, List[float]] = {}
    for i, axis in enumerate(AXES, 1):
        e1 = np.degrees(result[f"{loop}.e1_{axis}"])
        u = result[f"{loop}.u_{axis}"]
        fs_error = np.degrees(result[f"gyro_{loop}.f_{i}"] - result[f"{loop}.fs_hat_{axis}"])
        values = {"max_e1_t2": np.max(np.abs(e1[after2])), "rms_e1": math.sqrt(np.mean(e1 ** 2)),
                  "max_u": np.max(np.abs(u)), "mean_e1_l5": np.mean(np.abs(e1[last5])),
                  "mean_fs_error_l5": np.mean(np.abs(fs_error[last5]))}
        if t_fault is not None:
            values["max_e1_post"] = np.max(np.abs(e1[t >= t_fault - 1e-9]))
        for key, value in values.items():
            rows.setdefault(key, []).append(float(value))
    return {key: np.array(value) for key, value in rows.items()}


# ---------------------------------------------------------------------- tests of the files
ALL_SCENARIOS = PENDULUM_SCENARIOS + QUADROTOR_SCENARIOS


@pytest.mark.parametrize("name", ALL_SCENARIOS)
def test_scenario_file_is_valid_for_the_orchestrator(name):
    """Parses, and every FMU, parameter, connection, recorded and plotted signal exists (System.validate)."""
    import orchestrator
    system = orchestrator.load_scenario(SCENARIO_DIR / f"{name}.toml")
    system.validate()
    assert system.step == 1e-3 and system.algorithm == "gauss-seidel"
    assert system.stop == (20.0 if name.startswith("pend") else 50.0)
    names = [f.name for f in system.figures]
    assert {"tracking", "control", "errors", "sensor_fault", "uncertainty"} <= set(names)
    loops = loop_names(name)
    assert {loop.startswith("aftc") for loop in loops} == {True, False}  # BSMC and AFTC side by side
    tracking = next(f for f in system.figures if f.name == "tracking")
    plotted = {s for panel in tracking.panels for s in panel["signals"]}
    assert all(any(s.startswith(f"plant_{loop}.") for s in plotted) for loop in loops)


@pytest.mark.parametrize("name", ALL_SCENARIOS)
def test_each_loop_is_evaluated_plant_then_sensor_then_controller(name):
    """Spec §6.1: in one communication point the gyro's outputs are read after the plant's and
    before the controller's, and the plant's inputs are set after the controller's outputs."""
    actions = build_diagram(name).schedule()
    order = [(a.kind, a.component) for a in actions]
    for loop in loop_names(name):
        first_get = {c: order.index(("get", c)) for c in (f"plant_{loop}", f"gyro_{loop}", loop)}
        assert first_get[f"plant_{loop}"] < first_get[f"gyro_{loop}"] < first_get[loop]
        set_plant = max(i for i, (kind, c) in enumerate(order) if kind == "set" and c == f"plant_{loop}")
        assert set_plant > first_get[loop]


def test_scenarios_cover_every_case_of_the_spec():
    files = sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
    assert files == sorted(ALL_SCENARIOS)
    assert loop_names("pend_nominal") == ["aftc_a01", "aftc_a05", "aftc", "bsmc"]
    assert loop_names("quad_nominal") == ["aftc_a01", "aftc_a05", "aftc", "bsmc"]
    gains = {c: (t["parameters"]["alpha1"], t["parameters"]["beta1"])
             for c, t in scenario_data("pend_nominal")["components"].items() if c.startswith("aftc")}
    assert gains == {"aftc_a01": (0.1, 80.0), "aftc_a05": (0.5, 16.0), "aftc": (1.0, 8.0)}


def _cosim_against_monolithic(name: str, stop: float, record: Sequence[str], overrides=None) -> float:
    import orchestrator
    result = orchestrator.run_scenario(SCENARIO_DIR / f"{name}.toml", stop=stop, write=False,
                                       overrides=overrides or {})
    mono = monolithic_run(name, overrides=overrides, stop=stop, record=record)
    assert np.array_equal(result.time, mono["time"]) or np.allclose(result.time, mono["time"], atol=1e-12)
    worst = 0.0
    for signal in record:
        assert np.all(np.isfinite(mono[signal])), signal
        worst = max(worst, float(np.max(np.abs(np.asarray(result[signal]) - mono[signal]))))
    return worst


def test_pendulum_cosimulation_equals_the_monolithic_diagram():
    """Orchestrator (FMUs through FMPy) and BlockDiagram of pend_loa, 10 s across the fault onset."""
    record = [f"{loop}.{v}" for loop in ("aftc", "bsmc") for v in ("u", "e1", "e2", "fs_hat", "delta_hat")]
    record += ["plant_aftc.theta", "plant_bsmc.theta_dot", "gyro_aftc.y_1", "gyro_aftc.f_1"]
    assert _cosim_against_monolithic("pend_loa", 10.0, record) <= 1e-9


def test_quadrotor_cosimulation_equals_the_monolithic_diagram():
    """quad_mixed over 16 s (bias, drift and loss of accuracy active), with Omega_r in the loop."""
    record = [f"{loop}.{v}_{a}" for loop in ("aftc", "bsmc") for v in ("u", "e1", "fs_hat", "delta_hat") for a in AXES]
    record += ["plant_aftc.omega_r", "gyro_aftc.y_3", "gyro_bsmc.f_2"]
    assert _cosim_against_monolithic("quad_mixed", 16.0, record) <= 1e-9


# ---------------------------------------------------------------------- the files' [metrics]
#: Spec §7.2 means of the last 5 s (noise on, seed 2015, as printed): mean|e1| L5 and mean|f_s - fs_hat| L5
#: (None: not tabulated, i.e. the BSMC); pendulum in rad and rad/s, quadrotor in deg and deg/s per axis.
SECTION_7_2_MEANS = {
    ("pend_nominal", "aftc_a01"): ("0.00060", "0.0087"), ("pend_nominal", "aftc_a05"): ("0.00048", "0.0087"),
    ("pend_nominal", "aftc"): ("0.00042", "0.0087"), ("pend_nominal", "bsmc"): ("0.00280", None),
    ("pend_bias", "aftc"): ("0.00043", "0.0086"), ("pend_bias", "bsmc"): ("0.355", None),
    ("pend_drift", "aftc"): ("0.00163", "0.0060"), ("pend_drift", "bsmc"): ("0.304", None),
    ("pend_loa", "aftc"): ("0.0194", "0.0856"), ("pend_loa", "bsmc"): ("0.138", None),
    ("pend_loe", "aftc"): ("0.0460", "0.592"), ("pend_loe", "bsmc"): ("0.191", None),
    ("pend_loe_k075", "aftc"): ("0.00437", "0.0134"), ("pend_loe_k075", "bsmc"): ("0.0586", None),
    ("quad_nominal", "aftc_a01"): ("0.65/0.99/0.81", "0.38/1.00/1.51"),
    ("quad_nominal", "aftc_a05"): ("0.38/0.58/0.47", "0.61/1.34/1.78"),
    ("quad_nominal", "aftc"): ("0.20/0.31/0.26", "0.76/1.57/1.98"), ("quad_nominal", "bsmc"): ("0.21/0.59/0.99", None),
    ("quad_mixed", "aftc"): ("0.20/0.32/0.48", "0.71/1.51/3.69"), ("quad_mixed", "bsmc"): ("1.70/7.32/2.22", None),
}
#: Appendix A (noise-free), the same two columns.
APPENDIX_A_MEANS = {
    ("pend_nominal", "aftc_a01"): (0.0004119, 0.0002302), ("pend_nominal", "aftc_a05"): (0.0002343, 0.0004867),
    ("pend_nominal", "aftc"): (0.0001293, 0.0006616), ("pend_nominal", "bsmc"): (0.000955, None),
    ("pend_bias", "aftc"): (0.0001681, 0.0008866), ("pend_bias", "bsmc"): (0.3518, None),
    ("pend_drift", "aftc"): (0.001621, 0.003031), ("pend_drift", "bsmc"): (0.3011, None),
    ("pend_loa", "aftc"): (0.01933, 0.08112), ("pend_loa", "bsmc"): (0.1367, None),
    ("pend_loe", "aftc"): (0.04010, 0.5112), ("pend_loe", "bsmc"): (0.1905, None),
    ("pend_loe_k075", "aftc"): (0.00431, 0.008424), ("pend_loe_k075", "bsmc"): (0.05801, None),
    ("quad_nominal", "aftc_a01"): ((0.6544, 0.9816, 0.8008), (0.08616, 0.1293, 0.1055)),
    ("quad_nominal", "aftc_a05"): ((0.3769, 0.5653, 0.4612), (0.3141, 0.4711, 0.3844)),
    ("quad_nominal", "aftc"): ((0.1984, 0.2976, 0.2428), (0.4694, 0.7042, 0.5745)),
    ("quad_nominal", "bsmc"): ((0.04148, 0.04252, 0.04572), None),
    ("quad_mixed", "aftc"): ((0.2049, 0.3185, 0.5033), (0.472, 0.6924, 3.086)),
    ("quad_mixed", "bsmc"): ((1.535, 6.771, 1.672), None),
}
#: A file metric's name (after ``<loop>_``) -> the column of pendulum_metrics / quadrotor_metrics.
PENDULUM_COLUMNS = {"max_e1_after_2s": "max_e1_t2", "rms_e1": "rms_e1", "max_u": "max_u", "max_u_after_2s": "max_u_t2",
                    "max_e1_post_fault": "max_e1_post", "mean_abs_e1_last_5s": "mean_e1_l5",
                    "mean_e1_last_5s": "mean_signed_e1_l5", "mean_abs_fs_error_last_5s": "mean_fs_error_l5"}
QUADROTOR_COLUMNS = {("max_e1", "_after_2s"): "max_e1_t2", ("rms_e1", ""): "rms_e1", ("max_u", ""): "max_u",
                     ("max_e1", "_post_fault"): "max_e1_post", ("mean_abs_e1", "_last_5s"): "mean_e1_l5",
                     ("mean_abs_fs_error", "_last_5s"): "mean_fs_error_l5"}
_QUAD_METRIC = re.compile(r"^(\w+?)_(phi|theta|psi)(_after_2s|_post_fault|_last_5s)?$")


@functools.lru_cache(maxsize=None)
def file_metrics(name: str, noise: bool):
    """(the scenario file's [metrics] evaluated by the orchestrator on the monolithic run, the same run's
    spec columns from :func:`pendulum_metrics` / :func:`quadrotor_metrics` per loop)."""
    from orchestrator.results.metrics import evaluate
    from orchestrator.results.result import Result

    data = scenario_data(name)
    run = monolithic_run(name, noise=noise)
    result = Result(run["time"], {k: v for k, v in run.items() if k != "time"})
    values = {metric: evaluate(definition, result, metric, name) for metric, definition in data["metrics"].items()}
    columns = pendulum_metrics if name.startswith("pend") else quadrotor_metrics
    spec = {loop: columns(run, loop, FAULT_ONSET.get(name)) for loop in loop_names(name)}
    return values, spec


def _column_of(name: str, metric: str):
    """(loop, column, axis index or None) of a file metric; fails on a metric the spec does not define."""
    loop = max((l for l in loop_names(name) if metric.startswith(l + "_")), key=len)
    rest = metric[len(loop) + 1:]
    if name.startswith("pend"):
        assert rest in PENDULUM_COLUMNS, metric
        return loop, PENDULUM_COLUMNS[rest], None
    match = _QUAD_METRIC.match(rest)
    assert match and (match.group(1), match.group(3) or "") in QUADROTOR_COLUMNS, metric
    return loop, QUADROTOR_COLUMNS[(match.group(1), match.group(3) or "")], AXES.index(match.group(2))


def _printed(got: float, text: str) -> bool:
    """Within 2 % of a value printed in the spec, plus half a unit of its last printed digit (the §7.2
    table prints 2-3 significant digits; the tolerance of test_mimo_pendulum/test_mimo_quadrotor)."""
    want = float(text)
    decimals = len(text.split(".")[1]) if "." in text else 0
    return abs(got - want) <= 0.02 * abs(want) + 0.5 * 10.0 ** -decimals


@pytest.mark.parametrize("noise", (False, True), ids=("noise_free", "noise_2015"))
@pytest.mark.parametrize("name", ALL_SCENARIOS)
def test_file_metrics_are_the_spec_columns_and_give_its_means(name, noise):
    """Every [metrics] entry of a file is one of the spec's §7.2 columns (same window, same signals):
    the orchestrator's value equals the test's own column (pendulum_metrics / quadrotor_metrics, which
    test_mimo_pendulum/quadrotor check against the spec) to 1e-12; each loop has mean|e1| L5 and each
    AB-AFTC loop mean|f_s - fs_hat| L5, and these reproduce Appendix A (noise-free: 2 % or 1e-4, spec
    §7.3) and §7.2 (seed 2015: 2 % plus half a printed digit). Quadrotor files are in rad, the spec in deg."""
    values, spec = file_metrics(name, noise)
    quad = name.startswith("quad")
    for metric, value in values.items():
        loop, column, axis = _column_of(name, metric)
        want = spec[loop][column] if axis is None else spec[loop][column][axis]
        got = math.degrees(value) if quad and column != "max_u" else value
        assert got == pytest.approx(want, rel=1e-12, abs=1e-15), (metric, got, want)
    for loop in loop_names(name):
        e1_text, fs_text = SECTION_7_2_MEANS[(name, loop)]
        e1_free, fs_free = APPENDIX_A_MEANS[(name, loop)]
        for axis_index, axis in enumerate(AXES if quad else (None,)):
            suffix = f"_{axis}_last_5s" if quad else "_last_5s"
            pick = (lambda v: v[axis_index]) if quad else (lambda v: v)
            scale = math.degrees(1.0) if quad else 1.0
            e1 = values[f"{loop}_mean_abs_e1{suffix}"] * scale
            fs = values.get(f"{loop}_mean_abs_fs_error{suffix}")
            assert (fs is None) == (fs_text is None), (loop, axis)  # the BSMC has no estimate (fs_hat = 0)
            if noise:
                assert _printed(e1, pick(e1_text.split("/") if quad else e1_text)), (loop, axis, e1, e1_text)
                if fs is not None:
                    assert _printed(fs * scale, pick(fs_text.split("/") if quad else fs_text)), (loop, axis, fs * scale)
            else:
                assert abs(e1 - pick(e1_free)) <= max(0.02 * pick(e1_free), 1e-4), (loop, axis, e1, e1_free)
                if fs is not None:
                    assert abs(fs * scale - pick(fs_free)) <= max(0.02 * pick(fs_free), 1e-4), (loop, axis, fs * scale)


@pytest.mark.parametrize("noise", (False, True), ids=("noise_free", "noise_2015"))
def test_pend_bias_bsmc_signed_mean_error(noise):
    """Spec §7.3 P4: the BSMC's mean e1 over the last 5 s lies in [-0.370, -0.340] rad (analytic steady
    error -0.355 ... -0.348 rad; §7.4: the bound holds noise-free too); the file's `mean` metric gives it,
    and the error keeps one sign there (mean e1 = -mean|e1|, spec 0.355 with noise, 0.3518 without)."""
    values, _ = file_metrics("pend_bias", noise)
    mean_e1 = values["bsmc_mean_e1_last_5s"]
    assert -0.370 <= mean_e1 <= -0.340, mean_e1
    assert mean_e1 == pytest.approx(-values["bsmc_mean_abs_e1_last_5s"], rel=1e-12)
    if noise:
        assert _printed(-mean_e1, "0.355"), mean_e1
    else:
        assert -mean_e1 == pytest.approx(0.3518, rel=0.02)
