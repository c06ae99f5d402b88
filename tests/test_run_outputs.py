"""What a run gives back and writes: System.run() and run_scenario() agree on metrics and figures;
results.csv with its units sidecar; --format parquet / mat; Result.load and Result.to_dataframe."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator import Result, SimulationError, System, load_scenario, run_scenario
from orchestrator.results.formats import MATLAB_NAME_LENGTH, check_formats, mat_layout, matlab_name

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "scenarios" / "demo.toml"


def short_demo() -> System:
    """The demo loop over 6 s at 10 ms (its actuator fault starts at 5 s)."""
    system = load_scenario(DEMO)
    system.stop, system.step = 6.0, 0.01
    return system


# ---------------------------------------------------------------------------------------- item 5
def test_system_run_evaluates_the_metrics_like_run_scenario():
    result = short_demo().run()
    assert set(result.metrics) == {"rms_error_after_step", "settling_time_2cm", "peak_force", "rms_error_after_fault"}
    reference = run_scenario(short_demo(), write=False)
    assert result.metrics == reference.metrics
    assert result.metrics["peak_force"] == pytest.approx(np.max(np.abs(result["actuator.y_1"])))
    assert [f.name for f in result.figures] == ["tracking"]


def test_system_run_draws_the_figures_and_writes_outputs_on_request(tmp_path):
    result = short_demo().run()
    assert result.plot_figures(tmp_path / "figures") == [tmp_path / "figures" / "tracking.png"]
    out = tmp_path / "out"
    written = short_demo().run(out=out)
    assert sorted(p.name for p in out.iterdir()) == ["results.csv", "results.units.json", "summary.json",
                                                     "tracking.png"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["metrics"] == pytest.approx(written.metrics)
    assert [f["name"] for f in summary["figures"]] == ["tracking"]


def test_a_failed_run_carries_the_metrics_it_could_compute(tmp_path):
    system = short_demo()
    system.metrics["late"] = {"kind": "rms", "signal": "controller.e", "after": 5.5}
    with pytest.raises(SimulationError) as error:
        system.run(timeout=0.0)  # stops at the first check, after a few steps
    metrics, reasons = error.value.result.metrics, error.value.result.metric_reasons
    assert metrics["late"] is None
    assert reasons["late"].startswith("no recorded point in [5.5, stop] s (the run ended early")
    assert isinstance(metrics["peak_force"], float)


# ---------------------------------------------------------------------------------------- item 9
@pytest.fixture(scope="module")
def demo_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("demo")
    run_scenario(short_demo(), out=folder, plots=False, formats=["csv", "parquet", "mat"])
    return folder


def test_units_sidecar_and_csv_read_back_with_units(demo_folder):
    units = json.loads((demo_folder / "results.units.json").read_text())
    assert units["time"] == "s" and units["plant.x"] == "m" and units["plant.v"] == "m/s"
    header = (demo_folder / "results.csv").read_text().splitlines()[0]
    assert [h.strip('"') for h in header.split(",")] == list(units)  # same columns, same order
    result = Result.from_csv(demo_folder / "results.csv")
    assert result.units["plant.a"] == "m/s2"
    loaded = Result.load(demo_folder)
    assert loaded.info["status"] == "completed" and loaded.metrics["peak_force"] == pytest.approx(50.0)
    assert [f.name for f in loaded.figures] == ["tracking"]


def test_mat_file_layout(demo_folder):
    from scipy.io import loadmat

    csv = Result.from_csv(demo_folder / "results.csv")
    mat = loadmat(str(demo_folder / "results.mat"), squeeze_me=True, struct_as_record=False)
    np.testing.assert_array_equal(mat["time"], csv.time)
    np.testing.assert_array_equal(mat["plant"].x, csv["plant.x"])
    np.testing.assert_array_equal(mat["actuator"].active_1, csv["actuator.active_1"])
    assert mat["units"].plant.v == "m/s" and mat["units"].time == "s"
    assert mat["names"].plant.x == "plant.x"
    assert mat["info"].algorithm == "gauss-seidel" and mat["info"].status == "completed"
    assert mat["info"].step == pytest.approx(0.01) and str(mat["info"].source).endswith("demo.toml")
    assert mat["metrics"].peak_force == pytest.approx(50.0)


def test_parquet_file_has_units_and_the_summary(demo_folder):
    pq = pytest.importorskip("pyarrow.parquet")
    table = pq.read_table(demo_folder / "results.parquet")
    csv = Result.from_csv(demo_folder / "results.csv")
    assert table.column_names == ["time"] + csv.signals
    assert table.schema.field("plant.x").metadata[b"unit"] == b"m"
    np.testing.assert_array_equal(table.column("plant.v").to_numpy(), csv["plant.v"])
    summary = json.loads(table.schema.metadata[b"ftc_fmu"])
    assert summary["status"] == "completed" and "peak_force" in summary["metrics"]


def test_to_dataframe(demo_folder):
    import pandas as pd
    frame = Result.load(demo_folder).to_dataframe()
    assert isinstance(frame, pd.DataFrame) and frame.index.name == "time"
    assert list(frame.columns) == Result.from_csv(demo_folder / "results.csv").signals
    assert frame.attrs["units"]["plant.x"] == "m"
    assert frame["plant.x"].iloc[-1] == pytest.approx(Result.from_csv(demo_folder / "results.csv")["plant.x"][-1])


def test_to_dataframe_without_pandas_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r"Result\.to_dataframe\(\) needs pandas: pip install pandas"):
        Result([0.0], {"a.x": [1.0]}).to_dataframe()


def test_matlab_names():
    assert matlab_name("plant") == "plant"
    assert matlab_name("der(x)") == "der_x_"
    assert matlab_name("_hidden") == "x_hidden" and matlab_name("2nd") == "x2nd"
    assert matlab_name("end") == "end_" and matlab_name("function") == "function_"
    assert len(matlab_name("a" * 80)) == MATLAB_NAME_LENGTH
    assert matlab_name("x", taken=["x", "x_2"]) == "x_3"
    result = Result([0.0, 1.0], {"time.x": [1.0, 2.0], "end.a.b": [3.0, 4.0], "_c.y": [5.0, 6.0]},
                    units={"time.x": "m"})
    layout = mat_layout(result, {"status": "completed", "message": None})
    assert set(layout) == {"time", "time_2", "end_", "x_c", "units", "names", "info", "metrics"}
    assert layout["names"]["end_"]["a_b"] == "end.a.b" and layout["units"]["time_2"]["x"] == "m"


def test_format_names_are_checked():
    assert check_formats("mat") == ["csv", "mat"] and check_formats(["parquet", "csv"]) == ["csv", "parquet"]
    with pytest.raises(ValueError, match="result format 'hdf5' is not allowed: expected csv, parquet, mat"):
        check_formats("csv,hdf5")


def test_parquet_without_pyarrow_is_refused_before_the_run(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    with pytest.raises(ValueError, match=r"--format parquet needs pyarrow: pip install pyarrow"):
        run_scenario(short_demo(), write=False, formats=["parquet"])


def test_run_command_format_option(tmp_path):
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "run", str(DEMO), "--stop", "0.5", "--step",
                                "0.01", "--out", str(tmp_path), "--no-plots", "--format", "mat"],
                               capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.csv", "results.mat", "results.units.json",
                                                          "summary.json"]
    completed = subprocess.run([sys.executable, "-m", "ftc_fmu.cli", "run", str(DEMO), "--stop", "0.5", "--out",
                                str(tmp_path), "--format", "xlsx"], capture_output=True, text=True)
    assert completed.returncode == 2 and "result format 'xlsx' is not allowed" in completed.stderr


def test_output_format_in_a_scenario(tmp_path):
    text = DEMO.read_text().replace('[output]\n', '[output]\nformat = ["mat"]\n', 1)
    path = tmp_path / "demo.toml"
    path.write_text(text)
    system = load_scenario(path)
    assert system.result_formats == ["csv", "mat"]
    run_scenario(path, out=tmp_path / "out", stop=0.2, plots=False)
    assert (tmp_path / "out" / "results.mat").is_file()
