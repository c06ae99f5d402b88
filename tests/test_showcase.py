"""The showcase campaigns (campaigns/showcase/, issue 30): every one the README runs is a campaign
of >= 50 seeds (or fault samples) per controller; a cut-down form of each (the README's command on
a copy with a few seeds, then its report command) completes, and its runs show the specs'
acceptance claims for the paper's fault-tolerant controller against its baseline:

- half-car (halfcar_suspension.md §7.3 A, seeds 0 to 4 as the spec's criteria): the active
  suspension keeps both output bounds under the Markov failures (A1), the passive one does not
  (A7); peak accelerations inside the paper's envelope and >= 30 % / 15 % below passive (A2); RMS
  forces in [100, 400] N (A5); deflection within 0.1 m (A6);
- pendulum (sensor_fault_mimo.md §7.3 P4-P7, P9, "independent of noise streams");
- AGV (agv_path_following.md §7.2, §7.3.1): PPC-FTC inside both funnels in every run, CBC leaves
  the preview funnel under some of the faults, PPC-FTC's RMS lateral error below CBC's on the same
  fault.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path
from typing import Any, Dict, List, Optional

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHOWCASE = ROOT / "campaigns" / "showcase"
README = (ROOT / "README.md").read_text(encoding="utf-8")
COMMANDS = re.findall(r"^ftc-fmu campaign (showcase/\S+)", README, flags=re.M)
REPORTS = re.findall(r"^ftc-fmu report (results/showcase/\S+)", README, flags=re.M)
NAMES = sorted(p.stem for p in SHOWCASE.glob("*.toml"))

#: The line of each campaign's >= 50 seeds or samples, and the cut-down line the tests run.
CUT_DOWN = {
    "halfcar_active_vs_passive": ("count = 50", "count = 5"),  # seeds 0 to 4: the spec's §7.3 A
    "pendulum_bsmc_vs_abaftc": ("count = 50", "count = 2"),
    "agv_ppc_ftc_vs_cbc": ("samples = 50", "samples = 3"),
}


#: The showcases with a detector: their threshold grid factor and the parameters linked to it.
DETECTORS = {"halfcar_active_vs_passive": ("detector.cusum_threshold_1",
                                           [f"detector.cusum_threshold_{j}" for j in (2, 3, 4)])}


def test_the_readme_runs_every_showcase():
    from ftc_fmu.locations import resolve_campaign

    assert sorted(COMMANDS) == [f"showcase/{n}" for n in NAMES] and len(NAMES) >= 3
    assert sorted(REPORTS) == [f"results/showcase/{n}" for n in NAMES]
    for command in COMMANDS:  # the name the README gives is the shipped campaign file
        assert resolve_campaign(command) == SHOWCASE / f"{command.split('/')[1]}.toml"
    assert sorted(CUT_DOWN) == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_showcase_design(name):
    from orchestrator.campaign.design import load_campaign

    campaign = load_campaign(SHOWCASE / f"{name}.toml")
    assert campaign.output_folder == Path("results/showcase") / name
    per_scenario = len(campaign.runs()) // len(campaign.scenarios)
    assert len(campaign.scenarios) >= 2 and per_scenario >= 50
    kinds = {d["kind"] for d in campaign.metrics.values()}
    assert {"recovery_time", "fault_transient_peak", "ftti_violations"} <= kinds
    text = (SHOWCASE / f"{name}.toml").read_text()
    assert "TO BE ADDED" not in text
    if name in DETECTORS:  # detection against the fault labels, over a grid of the detector's threshold
        assert {"detection_delay", "false_alarm_rate", "missed_detection_rate", "isolation_accuracy"} <= kinds
        (factor,) = campaign.grid
        assert factor == DETECTORS[name][0] and len(campaign.grid[factor]) >= 3
        assert campaign.linked == {factor: DETECTORS[name][1]}
    else:  # one line saying why there is none
        assert {"detection_delay", "false_alarm_rate"}.isdisjoint(kinds)
        assert len(re.findall(r"^# Detection: no detector here: .*no LTI observer is its model\.$", text, re.M)) == 1


def _value(text: str) -> Any:
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text


def _run_cut_down(name: str, folder: Path) -> Dict[str, List[Dict[str, Any]]]:
    """Run the README's two commands on a copy of the campaign with fewer seeds; the runs by scenario."""
    from ftc_fmu.cli import main

    text = (SHOWCASE / f"{name}.toml").read_text(encoding="utf-8")
    full, cut = CUT_DOWN[name]
    assert text.count(full) == 1 and text.count('base = "../../scenarios/') == 1
    text = text.replace(full, cut).replace('base = "../../scenarios/', f'base = "{(ROOT / "scenarios").as_posix()}/')
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.toml").write_text(text, encoding="utf-8")
    out = folder / "out"
    assert main(["campaign", str(folder / f"{name}.toml"), "--out", str(out), "--workers", "0", "--no-progress",
                 "--no-plots"]) == 0
    assert (out / "report.html").stat().st_size > 10_000  # written by the campaign command
    assert main(["report", str(out), "--out", str(folder / "again.html")]) == 0
    assert (folder / "again.html").stat().st_size > 10_000
    with open(out / "runs.csv", newline="") as stream:
        rows = [{k: _value(v) for k, v in row.items()} for row in csv.DictReader(stream)]
    assert rows and all(r["status"] == "completed" for r in rows), [r["error"] for r in rows]
    by_scenario: Dict[str, List[Dict[str, Any]]] = {}
    for row in rows:
        by_scenario.setdefault(row["scenario"], []).append(row)
    return by_scenario


@pytest.fixture(scope="module")
def cut_down(tmp_path_factory):
    cache: Dict[str, Dict[str, List[Dict[str, Any]]]] = {}

    def get(name: str):
        if name not in cache:
            cache[name] = _run_cut_down(name, tmp_path_factory.mktemp(name))
        return cache[name]

    return get


def _matched(a: List[Dict[str, Any]], b: List[Dict[str, Any]], key: List[str]):
    """Pairs of runs of two scenarios with the same ``key`` values (the same fault)."""
    by_key = {tuple(r[k] for k in key): r for r in a}
    pairs = [(by_key[tuple(r[k] for k in key)], r) for r in b]
    assert len(pairs) == len(a) == len(b)
    return pairs


def _episodes_defined(rows: List[Dict[str, Any]], metric: str, expected: Optional[int] = None) -> None:
    for row in rows:
        episodes = row[f"{metric}.episodes"]
        assert episodes >= 1 if expected is None else episodes == expected, (row["run_id"], episodes)


def test_halfcar_active_keeps_the_bounds_passive_does_not(cut_down):
    runs = cut_down("halfcar_active_vs_passive")
    threshold = DETECTORS["halfcar_active_vs_passive"][0]
    levels = sorted({r[threshold] for r in runs["active"]})
    assert len(levels) == 4 and len(runs["active"]) == len(runs["passive"]) == 5 * len(levels)
    # the detector only reads the loop: every control metric is the same, bit for bit, at each threshold
    control = [c for c in runs["active"][0] if not c.split(".")[0] in ("delay", "false_alarms", "missed", "isolation")
               and c not in ("run_id", threshold, "wall_time")]
    for rows in runs.values():
        for seed in range(5):
            same = [tuple(r[c] for c in control) for r in rows if r["seed"] == seed]
            assert len(same) == len(levels) and len(set(same)) == 1, seed
    active = [r for r in runs["active"] if r[threshold] == levels[0]]
    passive = [r for r in runs["passive"] if r[threshold] == levels[0]]
    # the detector's threshold trades false alarms away: the mean false-alarm time (over the fault-free
    # time) of the active runs falls with h, and every run has its episodes judged
    false_alarms = [sum(r["false_alarms"] for r in runs["active"] if r[threshold] == h) / 5 for h in levels]
    assert all(a >= b for a, b in zip(false_alarms, false_alarms[1:])) and false_alarms[0] > 10 * false_alarms[-1]
    _episodes_defined(runs["active"] + runs["passive"], "delay")
    for row in active:  # A1, A6
        assert row["z_c_bound.count"] == 0 and row["phi_bound.count"] == 0, row["seed"]
        assert row["defl_f_limit.count"] == 0
        assert 100.0 <= row["rms_u_f"] <= 400.0 and 100.0 <= row["rms_u_r"] <= 400.0  # A5
    for row in passive:  # A7: the bounds mean something
        assert row["z_c_bound.count"] + row["phi_bound.count"] > 0
    for p, a in _matched(passive, active, ["seed"]):  # A2, on the same fault chain
        assert a["max_ddz_c"] <= 4.0 and a["max_ddphi"] <= 5.0
        assert a["max_ddz_c"] <= 0.70 * p["max_ddz_c"] and a["max_ddphi"] <= 0.85 * p["max_ddphi"]
        # the fault block draws its chain whatever the commands: both see the same failure episodes
        assert a["recovery_z_c.episodes"] == p["recovery_z_c.episodes"] == a["peak_ddz_c.episodes"]
    _episodes_defined(active + passive, "recovery_z_c")


def test_pendulum_abaftc_against_bsmc_spec_bounds(cut_down):
    runs = cut_down("pendulum_bsmc_vs_abaftc")
    assert sorted(runs) == ["bias", "drift", "loss_of_accuracy", "loss_of_effectiveness"]
    for scenario, rows in runs.items():
        assert len(rows) == 2
        for row in rows:
            assert row["aftc_max_u"] <= 100.0 and row["bsmc_max_u"] <= 100.0  # P9
    for row in runs["bias"]:  # P4 (BSMC: e1 keeps its sign over the last 5 s, so mean |e1| = |mean e1|)
        assert 0.340 <= row["bsmc_mean_abs_e1_l5"] <= 0.370
        assert 0.08 <= row["aftc_max_e1"] <= 0.12 and row["aftc_mean_abs_e1_l5"] <= 0.005
    for row in runs["drift"]:  # P5 (t_ref = 0: drift_origin = "absolute")
        assert 0.32 <= row["bsmc_max_e1"] <= 0.38
        assert row["aftc_max_e1"] <= 0.06 and row["aftc_mean_abs_e1_l5"] <= 0.005
    for row in runs["loss_of_accuracy"]:  # P6
        assert 0.16 <= row["bsmc_max_e1"] <= 0.20
        assert row["aftc_max_e1"] <= 0.12 and row["aftc_mean_abs_e1_l5"] <= 0.03
    for row in runs["loss_of_effectiveness"]:  # P7
        assert 0.25 <= row["bsmc_max_e1"] <= 0.30
        assert row["aftc_max_e1"] <= 0.20 and row["aftc_max_e1"] < row["bsmc_max_e1"]
    for rows in runs.values():  # one fault episode per loop, from t_F = 8 s to the end
        _episodes_defined(rows, "aftc_peak", 1)
        _episodes_defined(rows, "bsmc_peak", 1)
        for row in rows:  # the peak from the onset is the max |e1| after 8 s
            assert row["aftc_peak.max"] == row["aftc_max_e1"] and row["bsmc_peak.max"] == row["bsmc_max_e1"]


def test_agv_ppc_ftc_stays_in_its_funnels_cbc_does_not(cut_down):
    runs = cut_down("agv_ppc_ftc_vs_cbc")
    key = ["steer_fault.t_on_1", "steer_fault.gain_amplitude_1", "steer_fault.gain_phase_1"]
    for cbc, ppc in _matched(runs["cbc"], runs["ppc_ftc"], key):
        assert ppc["ep_funnel.count"] == 0 and ppc["ev_funnel.count"] == 0  # §7.3.1, §7.2 robustness
        assert ppc["rms_ed"] < cbc["rms_ed"]  # §7.2 (paper's fault): 0.192 against 0.650 m
    # §7.2: CBC, which knows no funnel, leaves it on the DLC under the paper's fault; under the
    # sampled faults not always (here the sample t_on = 2.86 s, amplitude 0.78, phase 1.24 rad keeps
    # it inside), but under some
    assert any(cbc["ep_funnel.count"] > 0 for cbc in runs["cbc"])
    _episodes_defined(runs["cbc"] + runs["ppc_ftc"], "peak_ed", 1)  # the window fault: one episode
