"""Campaign summaries per design factor: a grid over the fault magnitude and a Latin hypercube over
the damping give metric statistics per level, per scenario, with units from the modelDescription
(summary.txt, by_factor.csv, factors.png)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orchestrator.campaign import parse_campaign, run_campaign
from orchestrator.campaign.results import factor_figure, read_csv

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGN = f"""
base = "{ROOT / 'campaigns' / 'demo_actuator_fault_loop.toml'}"
name = "magnitude"

[experiment]
stop = 1.0
step = 0.01

[design.fixed]
actuator.effect_1 = "loe"
actuator.activation_1 = "window"
actuator.t_on_1 = 0.5

[design.scenarios.pd]
controller.ki = 0.0
[design.scenarios.pid]
controller.ki = 10.0

[design.grid]
actuator.rho_offset_1 = [0.2, 0.5, 1.0]

[design.lhs]
samples = 4
seed = 3
ranges = {{ "plant.c" = [0.2, 0.8] }}

[metrics]
rms_error = {{ kind = "rms", signal = "controller.e", after = 0.2 }}
overshoot = {{ kind = "violations", signal = "plant.x", upper = 1.05 }}
peak_position = {{ kind = "max_abs", signal = "plant.x" }}
"""


@pytest.fixture(scope="module")
def campaign_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign")
    campaign = parse_campaign(CAMPAIGN, str(out / "magnitude.toml"))
    return campaign, run_campaign(campaign, out=out, workers=0, progress=False)


def test_units_come_from_the_model_description(campaign_run):
    campaign, _ = campaign_run
    units = campaign.units()
    assert units["plant.c"] == "N.s/m" and units["actuator.rho_offset_1"] == ""
    assert units["peak_position"] == "m" and units["overshoot.first_time"] == "s" and units["overshoot.count"] == ""
    assert campaign.factor_columns() == ["actuator.rho_offset_1", "plant.c"]


def test_by_factor_table_has_one_row_per_scenario_factor_level_and_metric(campaign_run):
    campaign, report = campaign_run
    assert report.completed == 24 and report.by_factor_csv.name == "by_factor.csv"
    table = read_csv(report.by_factor_csv)
    runs = [r for r in report.rows if r["status"] == "completed"]
    grid = [r for r in table if r["factor"] == "actuator.rho_offset_1" and r["metric"] == "peak_position"]
    assert [(r["scenario"], r["level"]) for r in grid] == [(s, v) for s in ("pd", "pid") for v in (0.2, 0.5, 1.0)]
    for row in grid:
        members = [r["peak_position"] for r in runs
                   if r["scenario"] == row["scenario"] and r["actuator.rho_offset_1"] == row["level"]]
        assert row["n"] == len(members) == 4 and row["unit"] == "m"
        assert row["mean"] == pytest.approx(np.mean(members)) and row["max"] == pytest.approx(max(members))
    lhs = [r for r in table if r["factor"] == "plant.c" and r["metric"] == "rms_error" and r["scenario"] == "pd"]
    assert len(lhs) == 4 and sum(r["n"] for r in lhs) == 12  # 4 equal-count bins of the 12 pd runs
    assert all(r["low"] < r["high"] for r in lhs) and lhs[0]["level"].startswith("[")
    # the fault magnitude matters: less effectiveness, larger error (one box per scenario would hide it)
    means = [r["mean"] for r in table if r["factor"] == "actuator.rho_offset_1" and r["metric"] == "rms_error"
             and r["scenario"] == "pd"]
    assert means[0] > means[1] > means[2]


def test_summary_text_per_factor_with_units(campaign_run):
    _, report = campaign_run
    text = report.summary_txt.read_text()
    assert "actuator.rho_offset_1 (grid), scenario pd:" in text
    assert "plant.c [N.s/m] (Latin hypercube, binned), scenario pid:" in text
    assert "peak_position [m]" in text and "overshoot.first_time [s]" in text
    section = text.split("actuator.rho_offset_1 (grid), scenario pd:")[1].splitlines()
    assert [line.split()[0] for line in section[1:5]] == ["level", "0.2", "0.5", "1.0"]


def test_factor_figure_plots_every_metric_against_every_factor(campaign_run):
    campaign, report = campaign_run
    assert report.factors_png.is_file()
    figure = factor_figure("magnitude", report.rows, [("actuator.rho_offset_1", "grid"), ("plant.c", "lhs")],
                           campaign.metric_columns(), campaign.units())
    axes = np.array(figure.axes).reshape(-1, 2)  # rows: metrics (first_time left out), columns: factors
    assert axes.shape == (4, 2)
    assert axes[0, 0].get_xlabel() == "actuator.rho_offset_1" and axes[0, 1].get_xlabel() == "plant.c [N.s/m]"
    assert axes[-1, 0].get_ylabel() == "peak_position [m]"
    means = {line.get_gid(): line for line in axes[-1, 0].get_lines() if str(line.get_gid()).startswith("mean:")}
    assert set(means) == {"mean:pd", "mean:pid"}
    np.testing.assert_allclose(means["mean:pd"].get_xdata(), [0.2, 0.5, 1.0])
    table = read_csv(report.by_factor_csv)
    expected = [r["mean"] for r in table if r["factor"] == "actuator.rho_offset_1" and r["scenario"] == "pd"
                and r["metric"] == "peak_position"]
    np.testing.assert_allclose(means["mean:pd"].get_ydata(), expected)
