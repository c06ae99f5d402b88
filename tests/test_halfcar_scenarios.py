"""The half-car scenarios through the orchestrator (FMPy, the FMUs): figures, metrics, spec 7.3 A on seeds 0-4.

Every scenario of ``scenarios/halfcar`` is run with ``orchestrator.run_scenario``; its traces must equal
the monolithic ``BlockDiagram`` run of the same blocks in the same step order to 1e-9 (issue 5), and
its metrics must meet the criteria of spec 7.3 A for its case.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import orchestrator

from .test_halfcar_closed_loop import SEEDS, figures, run_case

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "scenarios" / "halfcar"
#: scenario stem -> (road case, diagram case)
SCENARIOS = {"s1_active_faulty": (1, "markov"), "s1_active_faultfree": (1, "faultfree"), "s1_passive": (1, "passive"),
             "s2_active_faulty": (2, "markov"), "s2_active_faultfree": (2, "faultfree"), "s2_passive": (2, "passive"),
             "s1_loe_0_5": (1, "loe"), "s2_loe_0_5": (2, "loe"), "s1_dead_rear": (1, "dead_rear")}
FIGURES = {"heave_pitch", "accelerations", "actuator_forces", "suspension_deflection", "tyre_load", "actuator_modes",
           "estimates"}
COMPARED = ("plant.z_c", "plant.phi", "plant.ddz_c", "plant.ddphi", "plant.defl_f", "plant.defl_r",
            "plant.tire_load_ratio_f", "plant.tire_load_ratio_r", "ctrl.v_f", "ctrl.v_r", "ctrl.m_hat", "ctrl.i_hat",
            "ctrl.nn_norm_heave", "ctrl.nn_norm_pitch")


def run(stem: str, tmp_path: Path, seed=None):
    overrides = {"fault.seed": seed} if seed is not None else None
    return orchestrator.run_scenario(SCENARIO_DIR / f"{stem}.toml", out=tmp_path / stem, overrides=overrides)


def assert_equals_diagram(result, road: int, case: str, seed: int = 0) -> dict:
    """The co-simulation equals the monolithic diagram to 1e-9 (absolute, every compared signal)."""
    mono = run_case(road, case, seed)
    assert len(result.time) == len(mono["time"]) == 5001
    for name in COMPARED:
        error = np.max(np.abs(result[name] - mono[name]))
        assert error <= 1e-9, f"{name}: orchestrator and BlockDiagram differ by {error:.3g}"
    if "fault.mode_1" in result:
        assert np.array_equal(result["fault.mode_1"], mono["mode_f"])
        assert np.array_equal(result["fault.mode_2"], mono["mode_r"])
    return mono


def assert_paper_criteria(metrics: dict, road: int, passive: dict) -> None:
    """Spec 7.3 A1, A2, A3 (S1), A4 (S2), A5, A6, A8 on a scenario's metrics (``passive``: passive figures)."""
    for bound in ("z_c_bound", "phi_bound", "defl_f_limit", "defl_r_limit", "tyre_load_f", "tyre_load_r",
                  "m_hat_bounds", "i_hat_bounds", "nn_heave_bounds", "nn_pitch_bounds"):
        assert metrics[bound]["count"] == 0, (bound, metrics[bound])
    assert metrics["blf_violations"] == 0 and metrics["saturated_steps"] == 0
    if road == 1:
        assert metrics["max_ddz_c"] <= 4.0 and metrics["max_ddphi"] <= 5.0
        assert metrics["max_ddz_c"] <= 0.70 * passive["acc_max"]
        assert metrics["max_ddphi"] <= 0.85 * passive["pacc_max"]
    else:
        assert metrics["rms_ddz_c_after_2s"] <= 0.5 * passive["acc_rms_late"]
    for side in ("f", "r"):
        assert 100.0 <= metrics[f"rms_u_{side}"] <= 400.0 and metrics[f"max_u_{side}"] < 2000.0
        assert metrics[f"max_defl_{side}"] < 0.1 and metrics[f"max_tyre_load_ratio_{side}"] < 1.0


#: Spec settling figures (s) of the S1 cases, as printed: (accelerations, z_c/phi); 7.2 and, for LOE 0.5, 7.3 C
#: (which gives no z_c/phi figure); the dead rear actuator has none.
SPEC_SETTLING = {"s1_active_faulty": ("0.932", "1.001"), "s1_active_faultfree": ("0.945", "0.946"),
                 "s1_passive": ("2.653", "2.863"), "s1_loe_0_5": ("1.29", None)}


def assert_spec_settling(stem: str, metrics: dict, mono_figures: dict) -> None:
    """Spec 7.2 / 8.8 settling: the files' settling metrics use band_fraction = 0.05 of the run's own peak
    with the spec's floors (0.05 for the accelerations, 1e-3 for z_c/phi), so the later of each pair is
    the spec's figure from the same samples as the monolithic diagram's (exactly), and matches the
    spec's printed value to half a unit of its last digit (one 1 ms sample is 0.001 s)."""
    pairs = (("settle_acc", "settling_ddz_c", "settling_ddphi"), ("settle_pos", "settling_z_c", "settling_phi"))
    for index, (figure, first, second) in enumerate(pairs):
        settle = max(metrics[first], metrics[second])
        assert settle == pytest.approx(mono_figures[figure], abs=1e-12), (stem, figure, settle)
        printed = SPEC_SETTLING.get(stem, (None, None))[index]
        if printed is not None:
            decimals = len(printed.split(".")[1])
            assert abs(settle - float(printed)) <= 0.5 * 10.0 ** -decimals + 1e-12, (stem, figure, settle, printed)


@pytest.mark.parametrize("stem", sorted(SCENARIOS))
def test_scenario_runs_writes_its_figure_set_and_equals_the_diagram(stem, tmp_path):
    """``run_scenario`` of each case: PNG figure set and summary.json written, traces equal to the
    monolithic diagram, and the case's spec criteria met by the metrics."""
    road, case = SCENARIOS[stem]
    result = run(stem, tmp_path)
    folder = tmp_path / stem
    expected = set(FIGURES)
    if case == "passive":
        expected -= {"actuator_forces", "actuator_modes", "estimates"}
    elif case == "faultfree":
        expected -= {"actuator_modes"}
    assert {p.stem for p in folder.glob("*.png")} == expected
    metrics = json.loads((folder / "summary.json").read_text())["metrics"]
    mono = assert_equals_diagram(result, road, case)
    passive = figures(run_case(road, "passive"))
    if case in ("markov", "faultfree"):
        assert_paper_criteria(metrics, road, passive)
    elif case == "passive":  # A7: passive violates at least one output bound on each road
        assert metrics["z_c_bound"]["count"] + metrics["phi_bound"]["count"] > 0
        if road == 1:  # A3: passive settles slowly
            assert max(metrics["settling_ddz_c"], metrics["settling_ddphi"]) >= 2.0
    elif case == "loe":  # 7.3 C: bounds held under LOE 0.5
        assert metrics["z_c_bound"]["count"] == 0 and metrics["phi_bound"]["count"] == 0
    else:  # 7.3 C negative case: heave bound and road holding lost, front saturated
        assert metrics["z_c_bound"]["count"] > 0 and metrics["tyre_load_f"]["count"] > 0
        assert metrics["max_u_f"] == 5000.0 and metrics["saturated_steps"] > 0
    if road == 1:
        assert_spec_settling(stem, metrics, figures(mono))


@pytest.mark.parametrize("seed", [s for s in SEEDS if s != 0])
@pytest.mark.parametrize("stem", ["s1_active_faulty", "s2_active_faulty"])
def test_faulty_scenarios_meet_the_paper_criteria_on_seeds_1_to_4(stem, seed, tmp_path):
    """Spec 7.3 A on the fault seeds 1 to 4 (seed 0 above), through the orchestrator (``fault.seed``)."""
    road, case = SCENARIOS[stem]
    result = run(stem, tmp_path, seed=seed)
    metrics = json.loads((tmp_path / stem / "summary.json").read_text())["metrics"]
    assert_equals_diagram(result, road, case, seed)
    assert_paper_criteria(metrics, road, figures(run_case(road, "passive")))
    if road == 1:  # A3 with the spec's band (5 % of this run's own peaks): the file's band_fraction metrics
        settle = max(metrics["settling_ddz_c"], metrics["settling_ddphi"])
        assert settle == figures(as_figure_input(result))["settle_acc"] and settle <= 1.3


def as_figure_input(result) -> dict:
    """The signals :func:`figures` reads, from an orchestrator result (forces delivered by the fault)."""
    names = ("plant.z_c", "plant.phi", "plant.ddz_c", "plant.ddphi", "plant.defl_f", "plant.defl_r",
             "plant.tire_load_ratio_f", "plant.tire_load_ratio_r", "ctrl.m_hat", "ctrl.i_hat",
             "ctrl.nn_norm_heave", "ctrl.nn_norm_pitch")
    data = {name: result[name] for name in names}
    data["time"] = result.time
    faulty = "fault.y_1" in result
    data["applied_f"] = result["fault.y_1"] if faulty else result["ctrl.v_f"]
    data["applied_r"] = result["fault.y_2"] if faulty else result["ctrl.v_r"]
    return data
