"""Every scenario of ``scenarios/`` gives the same results.csv, byte for byte, with the native FMUs
as with the Python FMUs (horizons shortened here; ``ftc-fmu compare-backends scenarios/`` runs
them in full)."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestrator.interop.compare_backends import compare_backends, scenario_files
from orchestrator.sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = scenario_files([ROOT / "scenarios"])
#: Communication steps each scenario runs for here.
STEPS = 300


@pytest.mark.parametrize("scenario", SCENARIOS, ids=[str(p.relative_to(ROOT / "scenarios")) for p in SCENARIOS])
def test_native_and_python_fmus_give_the_same_results(scenario):
    system = load_scenario(scenario)
    stop = min(system.stop, system.start + STEPS * system.step)
    comparison = compare_backends(scenario, stop)
    assert comparison.identical, comparison.line()
    assert comparison.rows > 0


#: At full horizon: the most sensitive scenario of each system (the AGV's saturating DLC runs,
#: whose bang-bang steering turns one ulp anywhere into percent of their figures).
FULL_HORIZON = ["agv/dlc_neg_cbc.toml", "agv/dlc_pos_cbc.toml", "agv/dlc_neg_ppc.toml", "arm/sensor_noise.toml",
                "halfcar/s1_active_faulty.toml", "hosys/ex2_stuck.toml", "mimo/quad_mixed.toml"]


@pytest.mark.parametrize("name", FULL_HORIZON)
def test_native_and_python_fmus_give_the_same_results_at_full_horizon(name):
    scenario = ROOT / "scenarios" / name
    comparison = compare_backends(scenario, load_scenario(scenario).stop)
    assert comparison.identical, comparison.line()
    assert comparison.rows > 0
