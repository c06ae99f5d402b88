"""One-link arm closed loops (spec ``pure_feedback_arm.md`` §4.2, §7): the scenario files run as
monolithic block diagrams (``ftc_fmu.core.BlockDiagram``, the Gauss-Seidel semantics of the
orchestrator), checked against the acceptance criteria A1–A9, the reference traces and the
reference implementation's numbers of §4.2 and §7.2.

The diagrams are built from ``scenarios/arm/*.toml`` with each FMU's block class, so the files the
orchestrator runs are the ones verified here. ``tests/test_arm_fmu.py`` shows that the FMUs driven
through FMPy reproduce these diagrams bit for bit.

Tolerances. The reference trace (co-sim, H = 1 ms) is reproduced to its printed precision (10
significant digits), so the §7.2 co-sim numbers are compared to half a unit of their last printed
digit; A1–A9 use the spec's own bounds.
"""

from __future__ import annotations

import functools
import re
import sys
from pathlib import Path
from typing import Dict, Optional, Tuple

import numpy as np
import pytest

from ftc_fmu.controllers.arm_ft_fuzzy_dsc import EstimatorEscapeError
from ftc_fmu.core import Block, BlockDiagram
from ftc_fmu.fmu.registry import load_slave_class
from ftc_fmu.plants.arm_one_link import ArmDivergedError

from .conftest import REFERENCE_DIR

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios" / "arm"
REFERENCE = REFERENCE_DIR / "pure_feedback_arm"
T_CONV = {1: 10.0, 2: 11.0}
SAFEGUARDS = dict(theta_hat_max=100.0, phi_hat_max=20.0, u_limit=200.0)


# ------------------------------------------------------------------------------------- helpers
def read_scenario(name: str) -> dict:
    return tomllib.loads((SCENARIOS / f"{name}.toml").read_text(encoding="utf-8"))


def diagram_from_scenario(data: dict, overrides: Optional[Dict[str, dict]] = None,
                          extra: Optional[Dict[str, Block]] = None,
                          rewire: Optional[Dict[str, str]] = None) -> BlockDiagram:
    """The scenario's components as blocks (the block class of each FMU) and its connections.

    ``overrides`` adds parameters per component; ``extra`` adds blocks; ``rewire`` replaces the
    source of an input (``{"act.u_1": "delay.y"}``), for the test-only stand-ins below.
    """
    diagram = BlockDiagram()
    for name, component in data["components"].items():
        assert component.get("rate", 1) == 1
        block_class = load_slave_class(component["fmu"]).block_class
        parameters = dict(component.get("parameters", {}))
        parameters.update((overrides or {}).get(name, {}))
        block = block_class(**parameters)
        for input_name, value in component.get("start", {}).items():
            block.set_input(input_name, value)
        diagram.add(name, block)
    for name, block in (extra or {}).items():
        diagram.add(name, block)
    for source, target in scenario_links(data, rewire):
        diagram.connect(source, target)
    return diagram


def scenario_links(data: dict, rewire: Optional[Dict[str, str]] = None):
    """The scenario's connections as (source output, target input) pairs, a ``through`` fault
    component expanded into ``from -> fault.u_i`` and ``fault.y_i -> to`` (channel i, default 1)."""
    links = []
    for connection in data.get("connections", []):
        if "through" in connection:
            fault, _, channel = connection["through"].partition("[")
            channel = channel.rstrip("]") or "1"
            links += [(connection["from"], f"{fault}.u_{channel}"), (f"{fault}.y_{channel}", connection["to"])]
        else:
            links.append((connection["from"], connection["to"]))
    rewire = dict(rewire or {})
    links = [(rewire.pop(target, source), target) for source, target in links]
    return links + [(source, target) for target, source in rewire.items()]


@functools.lru_cache(maxsize=None)
def run(name: str, stop: Optional[float] = None, step: Optional[float] = None,
        overrides: Tuple = ()) -> Dict[str, np.ndarray]:
    """Run scenario ``name`` monolithically (cached); ``overrides``: ((component, param, value), ...)."""
    data = read_scenario(name)
    experiment = data["experiment"]
    extra: Dict[str, dict] = {}
    for component, parameter, value in overrides:
        extra.setdefault(component, {})[parameter] = value
    diagram = diagram_from_scenario(data, extra)
    return diagram.run(experiment.get("start", 0.0), stop or experiment["stop"], step or experiment["step"])


def error(result) -> np.ndarray:
    """True tracking error e = q - y_d (rad)."""
    return result["plant.q"] - result["ref.y_d"]


def band_entry(time: np.ndarray, e: np.ndarray, band: float) -> float:
    """Spec §7.2: the time after which |e| < band holds to the end (the first point after the last exit)."""
    outside = np.flatnonzero(np.abs(e) >= band)
    return float(time[0]) if outside.size == 0 else float(time[outside[-1] + 1])


def summary(result, t_conv: float) -> Dict[str, float]:
    """The §7.2 metrics. The whole-run RMS is over the points t_0 .. t_{N-1} (the last point left
    out): that is how the reference trace gives §7.2's printed values (case 2: 0.0504253 -> 0.05043;
    with the last point 0.0504245 -> 0.05042). The other metrics include every point."""
    t, e = result["time"], error(result)
    late, window = t >= t_conv - 1e-9, (t >= 5.0 - 1e-9) & (t <= 7.0 + 1e-9)
    u = result["ctrl.u"]
    return dict(
        max_e_late=np.max(np.abs(e[late])), rms_e_late=np.sqrt(np.mean(e[late] ** 2)),
        rms_e=np.sqrt(np.mean(e[:-1] ** 2)), max_e_window=np.max(np.abs(e[window])),
        entry_005=band_entry(t, e, 0.05), entry_002=band_entry(t, e, 0.02),
        max_u=np.max(np.abs(u)), max_u_late=np.max(np.abs(u[t >= 1.0 - 1e-9])),
        theta_final=result["ctrl.theta_hat"][-1], theta_max=np.max(result["ctrl.theta_hat"]),
        phi_final=result["ctrl.phi_hat"][-1], phi_max=np.max(result["ctrl.phi_hat"]),
        r_max=np.max(result["ctrl.r_dyn"]), z_max=np.max(np.abs(result["plant.z_unmod"])),
        q_dot_max=np.max(np.abs(result["plant.q_dot"])))


def close_to_printed(value: float, printed: str) -> bool:
    """|value - printed| <= half a unit of the printed number's last digit (plus float slack)."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return abs(value - float(printed)) <= 0.5 * 10.0 ** -decimals + 1e-12


def reference_trace(case: int) -> np.ndarray:
    return np.genfromtxt(REFERENCE / f"case{case}.csv", delimiter=",", names=True)


# ------------------------------------------------------------------------------- scenario files
ALL_SCENARIOS = sorted(p.stem for p in SCENARIOS.glob("*.toml"))


def test_every_issue_case_has_a_scenario():
    expected = {"case1", "case2", "fault_free", "case1_long", "case2_long", "loe_0_3", "saturation_15",
                "saturation_8", "stuck", "float"}
    assert expected <= set(ALL_SCENARIOS)


@pytest.mark.parametrize("name", ALL_SCENARIOS)
def test_scenario_file_is_consistent_with_the_fmus(name):
    """Every component, parameter, start value, connection, figure signal and metric of the file
    exists on the blocks of the named FMUs (the orchestrator reads the same names from the FMUs)."""
    data = read_scenario(name)
    diagram = diagram_from_scenario(data)  # unknown FMUs, parameters, values or ports raise here
    outputs = {f"{c}.{o.name}" for c, b in diagram.blocks.items() for o in b.outputs}
    for figure in data.get("figures", []):
        for panel in figure["panels"]:
            assert set(panel["signals"]) <= outputs, (figure["name"], set(panel["signals"]) - outputs)
    kinds = {"rms", "max_abs", "rms_error", "max_error", "settling_time", "violations"}
    for metric, definition in data.get("metrics", {}).items():
        assert definition["kind"] in kinds, metric
        for key in ("signal", "reference", "lower", "upper"):
            if isinstance(definition.get(key), str):
                assert definition[key] in outputs, (metric, definition[key])
    names = {f["name"] for f in data.get("figures", [])}
    assert {"states", "tracking_error", "control", "estimates"} <= names  # the paper's figure set
    experiment = data["experiment"]
    assert experiment["step"] == 1e-3 and experiment.get("algorithm", "gauss-seidel") == "gauss-seidel"
    import orchestrator
    orchestrator.load_scenario(SCENARIOS / f"{name}.toml")


# ----------------------------------------------------------------------------- A1-A7 per case
#: Spec §7.2, co-sim H = 1 ms column, as printed.
SPEC_72 = {1: dict(max_e_late="0.03474", rms_e_late="0.01911", rms_e="0.03467", max_e_window="0.04138",
                   entry_005="3.732", entry_002="29.14", max_u="84.03", max_u_late="11.20", theta_final="3.552",
                   theta_max="3.822", phi_final="1.727", phi_max="1.727", r_max="2.05", z_max="1.22"),
           2: dict(max_e_late="0.03288", rms_e_late="0.02028", rms_e="0.05043", max_e_window="0.04627",
                   entry_005="4.135", entry_002="29.31", max_u="36.00", max_u_late="17.81", theta_final="4.347",
                   theta_max="4.726", phi_final="1.610", phi_max="1.661", r_max="2.97", z_max="1.22",
                   q_dot_max="1.88")}


@pytest.mark.parametrize("case", [1, 2])
def test_a1_to_a6_acceptance_criteria(case):
    result = run(f"case{case}")
    t = result["time"]
    m = summary(result, T_CONV[case])
    assert m["max_e_late"] <= 0.05                                            # A1
    assert m["rms_e_late"] <= 0.03                                            # A2
    assert m["entry_005"] <= T_CONV[case]                                     # A3
    assert m["max_u_late"] <= 30.0 and m["max_u"] <= 150.0                    # A4
    theta, phi = result["ctrl.theta_hat"], result["ctrl.phi_hat"]
    assert 0.0 <= theta.min() and theta.max() <= 10.0                         # A5
    assert 0.0 <= phi.min() and phi.max() <= 5.0
    assert result["ctrl.r_dyn"].max() <= 5.0 and m["z_max"] <= 2.0            # A6
    assert all(np.all(np.isfinite(v)) for v in result.values())
    assert len(t) == 30001 and t[-1] == 30.0


@pytest.mark.parametrize("case", [1, 2])
def test_metrics_agree_with_the_spec_72_co_simulation_column(case):
    """Every §7.2 co-sim number (H = 1 ms), to half a unit of its last printed digit."""
    m = summary(run(f"case{case}"), T_CONV[case])
    wrong = {k: (float(m[k]), printed) for k, printed in SPEC_72[case].items() if not close_to_printed(m[k], printed)}
    assert not wrong, wrong
    if case == 1:
        # §7.2 prints max|q'| = 2.57 for case 1 with "same" in the co-sim column, but the co-sim
        # reference trace peaks at 2.5889 rad/s (at t = 0.17 s); 2.57 is presumably the monolithic
        # value. We match the trace (and stay within 1 % of the printed number).
        assert m["q_dot_max"] == pytest.approx(np.max(np.abs(reference_trace(1)["x2"])), abs=1e-8)
        assert abs(m["q_dot_max"] - 2.57) <= 0.01 * 2.57


@pytest.mark.parametrize("case", [1, 2])
def test_a7_agreement_with_the_reference_trace(case):
    """A7 (max|dq| <= 2e-3 rad after 1 s, final estimates and max|u| after 1 s within 10 %), and
    the stricter fact behind it: every column of the trace, states of the controller's filter,
    estimates and dynamic signal included, is matched to its 10 printed significant digits
    (|d| <= 1e-9 |value| + 1e-12; the run differs from the reference only by rounding)."""
    result = run(f"case{case}")
    ref = reference_trace(case)
    assert np.max(np.abs(ref["t"] - result["time"])) <= 1e-12
    late = ref["t"] >= 1.0
    assert np.max(np.abs(ref["x1"] - result["plant.q"])[late]) <= 2e-3
    for ours, theirs in (("ctrl.theta_hat", "th"), ("ctrl.phi_hat", "ph")):
        assert abs(result[ours][-1] - ref[theirs][-1]) <= 0.1 * abs(ref[theirs][-1])
    max_u = np.max(np.abs(result["ctrl.u"][late]))
    assert abs(max_u - np.max(np.abs(ref["u"][late]))) <= 0.1 * np.max(np.abs(ref["u"][late]))
    columns = {"x1": "plant.q", "x2": "plant.q_dot", "zu": "plant.z_unmod", "a1f": "ctrl.alpha1_f",
               "th": "ctrl.theta_hat", "ph": "ctrl.phi_hat", "r": "ctrl.r_dyn", "yd": "ref.y_d", "u": "ctrl.u",
               "uf": "act.y_1"}
    for column, signal in columns.items():
        excess = np.abs(ref[column] - result[signal]) - (1e-9 * np.abs(ref[column]) + 1e-12)
        assert excess.max() <= 0.0, (column, float(np.max(np.abs(ref[column] - result[signal]))))


# ------------------------------------------------------------------------------------------ A8
def test_a8_fault_effect_case1_and_the_fault_free_run():
    """A8: equal to the fault-free run up to t_fault_start = 5 s (exactly), different after, and
    max|e| in [5, 7] s <= 0.06. Fault-free numbers of §7.2: max|e| after 10 s = 0.0354, max|u|
    after 1 s = 7.3 N m, theta_hat max = 3.36."""
    faulty, free = run("case1"), run("fault_free")
    t = faulty["time"]
    before, at_onset = t < 5.0, t <= 5.0
    for signal in ("plant.q", "plant.q_dot", "plant.z_unmod", "ctrl.u", "ctrl.theta_hat", "ctrl.phi_hat",
                   "ctrl.alpha1_f", "ctrl.r_dyn"):
        assert np.array_equal(faulty[signal][at_onset], free[signal][at_onset]), signal  # onset acts on [5, 5.001)
    assert np.array_equal(faulty["act.y_1"][before], free["act.y_1"][before])
    assert faulty["act.y_1"][t == 5.0][0] != free["act.y_1"][t == 5.0][0]
    assert np.all(faulty["plant.q"][t > 5.0] != free["plant.q"][t > 5.0])
    window = (t >= 5.0) & (t <= 7.0)
    assert np.max(np.abs(error(faulty)[window])) <= 0.06
    m = summary(free, 10.0)
    assert close_to_printed(m["max_e_late"], "0.0354") and close_to_printed(m["max_u_late"], "7.3")
    assert close_to_printed(m["theta_max"], "3.36")


def test_a8_fault_effect_case2():
    faulty = run("case2", stop=7.0)
    free = run("case2", stop=7.0, overrides=(("act", "effect_1", "none"),))
    t = faulty["time"]
    assert np.array_equal(faulty["plant.q"][t <= 5.0], free["plant.q"][t <= 5.0])
    assert np.array_equal(faulty["ctrl.u"][t <= 5.0], free["ctrl.u"][t <= 5.0])
    assert np.all(faulty["plant.q"][t > 5.0] != free["plant.q"][t > 5.0])
    assert np.max(np.abs(error(faulty)[t >= 5.0])) <= 0.06


# ------------------------------------------------------------------------------------------ A9
#: Spec §7.2 long run: per case, the ranges over t >= 30 s.
LONG_RUN = {1: dict(window_max_e=("0.025", "0.024"), theta=("2.8", "3.6"), phi=("1.66", "1.90"), u="11.1",
                    r="2.05", z="1.22"),
            2: dict(window_max_e=("0.029",), theta=("3.9", "4.7"), phi=("1.53", "1.72"), u="14.9", r="2.97",
                    z="1.22")}


@pytest.mark.parametrize("case", [1, 2])
def test_a9_long_run(case):
    """A9: A1, A5 and A6 over [30, 150] s, and the §7.2 long-run description (bounded, periodic):
    the windows' max|e|, the ranges of theta_hat and phi_hat, max|u|, max r, max|z| (to the
    printed digits: a range's ends by half a unit of their last digit)."""
    result = run(f"case{case}_long")
    t, e = result["time"], error(result)
    late = t >= 30.0
    assert np.max(np.abs(e[late])) <= 0.05                                         # A1
    theta, phi = result["ctrl.theta_hat"], result["ctrl.phi_hat"]
    assert 0.0 <= theta.min() and theta.max() <= 10.0 and 0.0 <= phi.min() and phi.max() <= 5.0  # A5
    assert result["ctrl.r_dyn"].max() <= 5.0 and np.max(np.abs(result["plant.z_unmod"])) <= 2.0  # A6
    assert all(np.all(np.isfinite(v)) for v in result.values())
    spec = LONG_RUN[case]
    windows = [np.max(np.abs(e[(t >= a) & (t < a + 30.0)])) for a in (30.0, 60.0, 90.0, 120.0)]
    for measured, printed in zip(windows, spec["window_max_e"]):
        assert close_to_printed(measured, printed), (windows, spec["window_max_e"])
    assert max(windows) <= max(float(p) for p in spec["window_max_e"]) + 0.0005
    for signal, (low, high) in (("ctrl.theta_hat", spec["theta"]), ("ctrl.phi_hat", spec["phi"])):
        half = 0.5 * 10.0 ** -len(low.split(".")[1])
        values = result[signal][late]
        assert float(low) - half <= values.min() and values.max() <= float(high) + half, signal
    assert np.max(np.abs(result["ctrl.u"][late])) <= float(spec["u"]) + 0.05
    assert np.max(result["ctrl.r_dyn"]) <= float(spec["r"]) + 0.005
    assert np.max(np.abs(result["plant.z_unmod"])) <= float(spec["z"]) + 0.005
    # periodic: the last two 30 s windows of the error agree (the reference is 2 pi periodic)
    assert abs(windows[-1] - windows[-2]) <= 2e-3


# ---------------------------------------------------------------------------- step-size sensitivity
@pytest.mark.parametrize("case", [1, 2])
def test_communication_step_up_to_5ms_keeps_the_criteria(case):
    """Spec §6/§7.2: H = 5 ms changes the metrics by at most about 4 % and still passes A1–A6
    (the controller then takes 3 RK4 sub-steps of at most tau/5; accepted change: 5 %)."""
    fine, coarse = summary(run(f"case{case}"), T_CONV[case]), summary(run(f"case{case}", step=5e-3), T_CONV[case])
    assert coarse["max_e_late"] <= 0.05 and coarse["rms_e_late"] <= 0.03 and coarse["entry_005"] <= T_CONV[case]
    assert coarse["max_u_late"] <= 30.0 and coarse["theta_max"] <= 10.0 and coarse["phi_max"] <= 5.0
    for key in ("max_e_late", "rms_e_late", "max_u_late", "theta_final", "phi_final"):
        assert abs(coarse[key] - fine[key]) <= 0.05 * abs(fine[key]), key


# ------------------------------------------------------------------------- §4.2 robustness (U6)
def late_error(result, after: float = 10.0) -> float:
    return float(np.max(np.abs(error(result)[result["time"] >= after])))


def test_u6_loe_below_the_design_bound_stays_ok():
    """§4.2: rho = 0.3 (0.026, 34 N m) and rho = 0.1 (0.021, 146 N m), b = 0.5 N m, safeguards on."""
    for name, e_printed, u_printed in (("loe_0_3", "0.026", "34"), ("loe_0_1", "0.021", "146")):
        result = run(name)
        assert late_error(result) <= 0.05
        assert close_to_printed(late_error(result), e_printed)
        assert close_to_printed(np.max(np.abs(result["ctrl.u"][result["time"] >= 1.0])), u_printed)


def test_u6_saturation_cases():
    """§4.2: |u_f| <= 15 N m: ok (0.031), theta_hat winds up to about 42 during the initial
    transient; |u_f| <= 8 N m: tracking lost (0.23) and without safeguards theta_hat escapes at
    t = 0.46 s (reported by the controller as an error, not as NaN)."""
    result = run("saturation_15")
    assert close_to_printed(late_error(result), "0.031")
    theta = result["ctrl.theta_hat"]
    assert 41.5 <= theta.max() <= 42.5 and np.argmax(theta) < 2000  # peak in the first 2 s
    result = run("saturation_8")
    assert close_to_printed(late_error(result), "0.23")
    assert result["ctrl.theta_hat"].max() <= SAFEGUARDS["theta_hat_max"] + 1.0
    assert all(np.all(np.isfinite(v)) for v in result.values())
    check_escape_time("saturation_8", 0.46)


def check_escape_time(name: str, expected: float) -> None:
    """Run the scenario without the safeguards: the controller must stop with EstimatorEscapeError
    (its command or states non-finite) within 10 ms of the §4.2 escape time ``expected`` (s)."""
    data = read_scenario(name)
    diagram = diagram_from_scenario(data, {"ctrl": dict(theta_hat_max=0.0, phi_hat_max=0.0, u_limit=0.0)})
    with pytest.raises(EstimatorEscapeError, match="non-finite|not finite") as info:
        diagram.run(0.0, expected + 0.5, 1e-3, record=["plant.q"])
    escaped = float(re.search(r"(?:at t = |during the step \[)(\d+(?:\.\d+)?)", str(info.value)).group(1))
    assert abs(escaped - expected) <= 0.01, escaped


@pytest.mark.parametrize("name, lost, escape", [("stuck", "1.2", 5.35), ("float", "1.0", 5.39)])
def test_u6_stuck_and_float_stay_bounded_with_the_safeguards(name, lost, escape):
    """§4.2 / U6: tracking is lost (max|e| after 10 s = 1.2 and 1.0) but every output stays finite
    and theta_hat <= theta_hat_max + 1; without the safeguards the estimates escape at 5.35 s
    and 5.39 s."""
    result = run(name)
    assert all(np.all(np.isfinite(v)) for v in result.values())
    assert result["ctrl.theta_hat"].max() <= SAFEGUARDS["theta_hat_max"] + 1.0
    assert result["ctrl.phi_hat"].max() <= SAFEGUARDS["phi_hat_max"] + 1.0
    assert np.max(np.abs(result["ctrl.u"])) <= SAFEGUARDS["u_limit"]
    assert close_to_printed(late_error(result), lost)
    check_escape_time(name, escape)


def run_with_delay(delay: float, stop: float = 30.0) -> Dict[str, np.ndarray]:
    """The §4.2 delay scenario: case 1 (paper fault) with the safeguards and the fault library's
    transport delay (from 5 s) on ctrl.u -> delay -> act."""
    data = read_scenario(f"delay_{round(delay * 1000)}ms")
    assert data["components"]["delay"]["parameters"]["delay_1"] == delay
    diagram = diagram_from_scenario(data)
    return diagram.run(0.0, stop, 1e-3, record=["plant.q", "ref.y_d", "ctrl.u", "ctrl.theta_hat"])


@pytest.mark.parametrize("delay", [0.005, 0.010])
def test_u6_input_delay_up_to_10ms_stays_ok(delay):
    """§4.2 / U6: 5 ms and 10 ms input delays stay ok (max|e| after 10 s = 0.035)."""
    result = run_with_delay(delay)
    assert late_error(result) <= 0.05 and close_to_printed(late_error(result), "0.035")


def test_input_delay_of_20ms_diverges_near_20s_and_the_plant_reports_it():
    """§4.2: with 20 ms the closed loop is unstable and diverges at about 20 s; the plant stops
    with an error naming the runaway instead of producing NaN."""
    with pytest.raises(ArmDivergedError, match=r"non-finite during the step \[(\d+\.\d+)") as info:
        run_with_delay(0.020, stop=23.0)
    diverged = float(re.search(r"step \[(\d+\.\d+)", str(info.value)).group(1))
    assert 18.0 <= diverged <= 22.0


def test_sensor_faults():
    """§4.2: sensor bias +0.05 rad on q: degraded, true error 0.079 (the loop tracks the biased
    reading); sensor noise sd 0.002 rad / 0.02 rad/s every 1 ms: ok (0.035), |u| up to 16 N m.
    The noise stream is the fault library's (seed 0), not the reference's, so for noise the
    error is checked against the 'ok' bound and |u| within 20 % of 16 N m."""
    result = run("sensor_bias")
    assert close_to_printed(late_error(result), "0.079")
    measured = result["sens.y_1"] - result["plant.q"]
    assert np.all(measured[result["time"] >= 5.0] == pytest.approx(0.05, abs=1e-12))
    assert np.max(np.abs(result["ctrl.s1"][result["time"] >= 10.0])) <= 0.05  # it tracks the reading
    result = run("sensor_noise")
    assert late_error(result) <= 0.05
    assert 0.8 * 16.0 <= np.max(np.abs(result["ctrl.u"][result["time"] >= 1.0])) <= 1.2 * 16.0
    assert np.std(result["sens.y_1"][result["time"] >= 5.0] - result["plant.q"][result["time"] >= 5.0]) == \
        pytest.approx(0.002, rel=0.05)
