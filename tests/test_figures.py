"""Scenario figures: labels, styles, bounds, colours per component, fault-onset markers, formats,
dpi, overlays of several runs and ``ftc-fmu plot``; checked on the matplotlib objects, not pixels."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator import Result, ScenarioError, run_scenario
from orchestrator.figures.plotting import BOUND_STYLE, check_figure, draw_figure, fault_onsets, plot_figure
from orchestrator.cli.plot import plot_runs
from orchestrator.figures.schema import FigureSpec

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "scenarios" / "demo.toml"


def synthetic(gain: float = 1.0) -> Result:
    """A result with a plant, a controller with funnel bounds and a fault label that turns on at
    0.5 s, off at 0.7 s and on again at 0.8 s."""
    t = np.linspace(0.0, 1.0, 101)
    active = ((t >= 0.5 - 1e-9) & (t < 0.7 - 1e-9)) | (t >= 0.8 - 1e-9)
    signals = {"plant.x": gain * np.sin(t), "ref.y": np.ones_like(t), "ctrl.u": gain * np.cos(t),
               "ctrl.e": 1.0 - gain * np.sin(t), "ctrl.rho": 2.0 - t, "ctrl.neg_rho": t - 2.0,
               "act.active_1": active.astype(float), "plant.v": gain * np.cos(t)}
    units = {"plant.x": "m", "ref.y": "m", "ctrl.u": "N", "ctrl.e": "m", "plant.v": "m/s"}
    return Result(t, signals, units)


def figure(**keys) -> FigureSpec:
    panels = keys.pop("panels", None) or [
        {"signals": ["ref.y", "plant.x"], "labels": ["reference $y_d$", "position"]},
        {"signals": ["ctrl.e", "ctrl.u"], "bounds": ["ctrl.rho", "ctrl.neg_rho"]},
        {"signals": ["plant.x"], "bounds": [0.5], "style": {"plant.x": "k:"}},
        {"signals": ["plant.v"], "x": "plant.x"},
    ]
    return FigureSpec("test", "A test figure", panels, **keys)


def lines(axis, prefix: str):
    return [line for line in axis.get_lines() if str(line.get_gid()).startswith(prefix)]


def legend_texts(axis):
    return [text.get_text() for text in axis.get_legend().get_texts()]


def test_labels_name_the_legend_entries_and_default_to_the_signal_names():
    fig = draw_figure(synthetic(), figure())
    axes = fig.axes
    assert legend_texts(axes[0])[:2] == ["reference $y_d$", "position"]
    assert legend_texts(axes[1])[:2] == ["ctrl.e", "ctrl.u"]
    assert axes[0].get_ylabel() == "[m]" and axes[1].get_ylabel() == "[N, m]"  # units by default


def test_bounds_are_dashed_grey_with_one_legend_entry():
    fig = draw_figure(synthetic(), figure())
    bounds = lines(fig.axes[1], "bound:")
    assert [line.get_gid() for line in bounds] == ["bound:ctrl.rho", "bound:ctrl.neg_rho"]
    assert all(line.get_linestyle() == BOUND_STYLE["linestyle"] and line.get_color() == BOUND_STYLE["color"]
               for line in bounds)
    assert legend_texts(fig.axes[1]).count("bounds") == 1
    np.testing.assert_array_equal(bounds[0].get_ydata(), synthetic()["ctrl.rho"])
    constant = lines(fig.axes[2], "bound:")  # a number is a horizontal line
    assert len(constant) == 1 and set(np.asarray(constant[0].get_ydata(), dtype=float)) == {0.5}


def test_each_component_keeps_its_colour_across_panels_and_style_overrides():
    fig = draw_figure(synthetic(), figure())
    color = {line.get_gid(): line.get_color() for axis in fig.axes[:2] for line in lines(axis, "signal:")}
    assert color["signal:ref.y"] != color["signal:plant.x"] != color["signal:ctrl.e"]
    assert color["signal:ctrl.e"] == color["signal:ctrl.u"]  # one component, one colour
    by_gid = {line.get_gid(): line for line in lines(fig.axes[1], "signal:")}
    assert by_gid["signal:ctrl.e"].get_linestyle() == "-" and by_gid["signal:ctrl.u"].get_linestyle() == "--"
    phase = lines(fig.axes[3], "signal:")[0]  # plant.v against plant.x: plant's colour again
    assert phase.get_color() == color["signal:plant.x"]
    styled = lines(fig.axes[2], "signal:")[0]  # style = "k:"
    assert styled.get_color() == "k" and styled.get_linestyle() == ":"


def test_fault_onsets_are_marked_on_the_time_panels_only():
    result = synthetic()
    assert fault_onsets(result) == {"act.active_1": [pytest.approx(0.5), pytest.approx(0.8)]}
    fig = draw_figure(result, figure())
    for axis in fig.axes[:3]:
        markers = lines(axis, "fault_onset:")
        assert [float(np.asarray(m.get_xdata())[0]) for m in markers] == [pytest.approx(0.5), pytest.approx(0.8)]
        assert legend_texts(axis).count("fault onset (act)") == 1
    assert not lines(fig.axes[3], "fault_onset:")  # the phase panel has no time axis
    fig = draw_figure(result, figure(fault_markers=False))
    assert not any(lines(axis, "fault_onset:") for axis in fig.axes)


def _png_size(path: Path):
    header = path.read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", header[16:24])


def test_formats_and_dpi(tmp_path):
    spec = figure(format=["png", "pdf", "svg"], dpi=50, size=[6.0, 8.0])
    paths = plot_figure(synthetic(), spec, tmp_path)
    assert [p.name for p in paths] == ["test.png", "test.pdf", "test.svg"]
    assert _png_size(tmp_path / "test.png") == (300, 400)  # 6 x 8 inches at 50 dpi
    assert (tmp_path / "test.pdf").read_bytes()[:5] == b"%PDF-"
    assert b"<svg" in (tmp_path / "test.svg").read_bytes()[:2000]


def test_several_runs_one_colour_and_one_legend_entry_each():
    runs = [("active", synthetic(1.0)), ("passive", synthetic(2.0))]
    fig = draw_figure(runs, figure())
    one_signal = fig.axes[2]
    texts = legend_texts(one_signal)
    assert texts.count("active") == 1 and texts.count("passive") == 1
    colours = {line.get_label().split(":")[0]: line.get_color() for line in lines(one_signal, "signal:")}
    assert colours["active"] != colours["passive"]
    two_signals = fig.axes[1]  # signals told apart by line style, each run by colour
    styles = {line.get_label(): (line.get_color(), line.get_linestyle()) for line in lines(two_signals, "signal:")}
    assert styles["active: ctrl.e"][1] == styles["passive: ctrl.e"][1] == "-"
    assert styles["active: ctrl.u"][1] == "--"
    assert styles["active: ctrl.e"][0] == styles["active: ctrl.u"][0] == colours["active"]
    assert legend_texts(two_signals)[:4] == ["active", "passive", "ctrl.e", "ctrl.u"]
    # identical bounds of the two runs are drawn once
    assert [line.get_gid() for line in lines(two_signals, "bound:")] == ["bound:ctrl.rho", "bound:ctrl.neg_rho"]


@pytest.mark.parametrize("panel, entry, message", [
    ({"signals": ["plant.x"], "colour": "red"}, "panels[0].colour", "unknown panel key 'colour'"),
    ({"signals": ["plant.x"], "labels": ["a", "b"]}, "panels[0].labels", "2 entries for 1 signals"),
    ({"signals": ["plant.x"], "style": {"plant.x": {"color": "reddish"}}}, "style.plant.x.color",
     "not a matplotlib colour"),
    ({"signals": ["plant.x"], "style": {"plant.x": "q?"}}, "style.plant.x", "not a matplotlib format string"),
    ({"signals": ["plant.x"], "labels": {"plant.y": "y"}}, "panels[0].labels", "does not draw"),
    ({"signals": ["plant.x"], "bounds": [True]}, "panels[0].bounds", "signals ('component.variable') or numbers"),
    ({"signals": ["plant.x"], "ylim": [1.0, 0.0]}, "panels[0].ylim", "low < high"),
])
def test_bad_panels_are_refused_naming_the_entry(panel, entry, message):
    with pytest.raises(ScenarioError) as error:
        check_figure(FigureSpec("f", "", [panel]), lambda signal, where: None, "s.toml")
    assert entry in str(error.value) and message in str(error.value) and "s.toml" in str(error.value)


def test_bad_figure_keys_are_refused(tmp_path):
    def check(**keys):
        check_figure(FigureSpec("f", "", [{"signals": ["plant.x"]}], **keys), lambda s, w: None, "s.toml")

    with pytest.raises(ScenarioError, match=r"figures\.f\.format: format 'gif' is not allowed"):
        check(format=["png", "gif"])
    with pytest.raises(ScenarioError, match=r"figures\.f\.dpi"):
        check(dpi=0)
    with pytest.raises(ScenarioError, match=r"figures\.f\.fault_markers"):
        check(fault_markers="no")


def test_a_bound_signal_is_checked_against_the_fmus(tmp_path):
    text = DEMO.read_text().replace('signals = ["controller.e"]', 'signals = ["controller.e"]\nbounds = ["plant.xx"]')
    path = tmp_path / "demo.toml"
    path.write_text(text)
    from orchestrator import load_scenario

    with pytest.raises(ScenarioError, match=r"figures\.tracking\.panels\[1\]: component 'plant' has no variable "
                                            r"'xx' \(did you mean 'x'\?\)"):
        load_scenario(path).validate()


@pytest.fixture(scope="module")
def demo_runs(tmp_path_factory):
    """Two finished demo runs (kp = 40 and 10; 6 s at 10 ms, the actuator fault from 5 s)."""
    folders = []
    for kp in (40.0, 10.0):
        folder = tmp_path_factory.mktemp(f"kp{kp:g}")
        run_scenario(DEMO, out=folder, stop=6.0, step=0.01, overrides={"controller.kp": kp}, plots=False)
        folders.append(folder)
    return folders


def test_plot_command_overlays_runs_with_one_legend_entry_per_run(demo_runs, tmp_path, monkeypatch):
    a, b = demo_runs
    captured = {}
    import orchestrator.figures.plotting as plotting

    original = plotting.draw_figure

    def spy(runs, spec, source=""):
        captured["figure"] = fig = original(runs, spec, source)
        return fig

    monkeypatch.setattr(plotting, "draw_figure", spy)
    paths = plot_runs([a, b], ["tracking"], tmp_path / "cmp.pdf", ["kp = 40", "kp = 10"])
    assert paths == [tmp_path / "cmp.pdf"] and paths[0].read_bytes()[:5] == b"%PDF-"
    axes = captured["figure"].axes
    error_panel = axes[1]  # signals = ["controller.e"]
    assert legend_texts(error_panel)[:2] == ["kp = 40", "kp = 10"]
    curves = lines(error_panel, "signal:")
    assert len(curves) == 2 and curves[0].get_color() != curves[1].get_color()
    # the demo's actuator fault starts at 5 s: one onset marker, shared by both runs
    markers = lines(error_panel, "fault_onset:")
    assert [float(np.asarray(m.get_xdata())[0]) for m in markers] == [pytest.approx(5.0)]
    with pytest.raises(ScenarioError, match=r"--figure 'trackin'.*did you mean 'tracking'"):
        plot_runs([a], ["trackin"])


def test_plot_command_line(demo_runs, tmp_path):
    a, b = demo_runs
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "plot", str(a), str(b), "--figure", "tracking",
                                "--out", str(tmp_path / "both.svg")], capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.strip() == str(tmp_path / "both.svg") and (tmp_path / "both.svg").is_file()
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "plot", str(a), "--format", "png,pdf"],
                               capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    assert (a / "tracking.png").is_file() and (a / "tracking.pdf").is_file()
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "plot", str(tmp_path)], capture_output=True,
                               text=True)
    assert completed.returncode == 2 and "holds no results.csv" in completed.stderr


def test_every_shipped_scenario_declares_its_bounds_and_labels():
    """The figure sets of the research systems use bounds (not bound signals among the signals) and
    labels on every panel with more than one signal."""
    import re

    from orchestrator import load_scenario

    # funnels of the controllers (rho_i, the fault blocks' rho_i are effectiveness), bands, limits
    bound_like = re.compile(r"^(ctrl\w*\.(neg_)?rho_\d|\w+\.(bound_(lo|up)_\w+|band_(upper|lower)|\w+_(upper|lower)|"
                            r"\w+_limit))$")
    for path in sorted((ROOT / "scenarios").rglob("*.toml")):
        system = load_scenario(path)
        for spec in system.figures:
            for index, panel in enumerate(spec.panels):
                where = f"{path.relative_to(ROOT)} {spec.name}[{index}]"
                assert not [s for s in panel["signals"] if bound_like.match(s)], where
                if len(panel["signals"]) > 1:
                    assert "labels" in panel, where


def test_plot_falls_back_to_the_scenario_file_of_an_older_run(demo_runs, tmp_path):
    """A run folder whose summary.json holds no figure definitions: the figures come from the
    scenario file named in it."""
    import json
    import shutil

    old = tmp_path / "old"
    shutil.copytree(demo_runs[0], old)
    summary = json.loads((old / "summary.json").read_text())
    del summary["figures"]
    (old / "summary.json").write_text(json.dumps(summary))
    assert Result.load(old).figures == []
    assert plot_runs([old], ["tracking"], tmp_path / "t.png") == [tmp_path / "t.png"]
