"""The showcase campaigns (campaigns/showcase/): every one the README names is a valid campaign
of >= 50 seeds (or samples) per controller, and a cut-down run of each (one seed or sample per
scenario) completes with every FTC metric defined and writes its report."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
COMMANDS = re.findall(r"^ftc-fmu campaign (campaigns/showcase/\S+\.toml)", README, flags=re.M)
REPORTS = re.findall(r"^ftc-fmu report (results/showcase/\S+)", README, flags=re.M)
SHOWCASES = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "campaigns" / "showcase").glob("*.toml"))


def test_the_readme_runs_every_showcase():
    files = SHOWCASES
    assert sorted(COMMANDS) == files and len(files) >= 3
    assert sorted(REPORTS) == sorted(f"results/showcase/{Path(f).stem}" for f in files)


@pytest.mark.parametrize("path", SHOWCASES)
def test_showcase_design(path):
    from orchestrator.campaign.design import load_campaign

    campaign = load_campaign(ROOT / path)
    assert campaign.output_folder == Path("results/showcase") / Path(path).stem
    per_scenario = len(campaign.runs()) // len(campaign.scenarios)
    assert len(campaign.scenarios) >= 2 and per_scenario >= 50
    kinds = {d["kind"] for d in campaign.metrics.values()}
    assert {"recovery_time", "fault_transient_peak", "ftti_violations", "violations"} & kinds
    assert "TO BE ADDED when the detector FMUs" in (ROOT / path).read_text()  # the marked place for detection


@pytest.mark.parametrize("path", SHOWCASES)
def test_showcase_cut_down_run(path, tmp_path):
    from orchestrator.campaign import run_campaign
    from orchestrator.campaign.design import load_campaign

    campaign = load_campaign(ROOT / path)
    if campaign.has_seeds:
        campaign.seeds = campaign.seeds[:1]
    if campaign.lhs_ranges:
        campaign.lhs_samples = 1
    campaign._runs = None
    report = run_campaign(campaign, out=tmp_path / "out", workers=0, progress=False, plot=False)
    assert report.completed == len(campaign.scenarios) == len(report.rows), report.summary
    for row in report.rows:
        for column in campaign.metric_columns():
            if column.endswith((".first_time", ".worst_excess")):
                continue  # None where nothing is violated
            if column.endswith((".mean", ".max")) and row[column.rsplit(".", 1)[0] + ".episodes"] == 0:
                continue
            if column.split(".")[0].endswith("recovery") or column.startswith("recovery"):
                continue  # a loop that never recovers has none (e.g. the BSMC under a bias)
            assert row[column] is not None, (row["scenario"], column)
        assert all(row[c] >= 1 for c in campaign.metric_columns() if c.endswith(".episodes"))
    assert (tmp_path / "out" / "report.html").stat().st_size > 10_000
