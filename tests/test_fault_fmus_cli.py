"""The fault FMUs of issue 29 through the command line: ``ftc-fmu info`` lists the trigger,
intermittent and link-fault parameters with their units and ranges, and ``ftc-fmu validate``
passes every FMU with a trigger input (actuator, sensor, link) with both backends and in FMI 3.0."""

from __future__ import annotations

import re
import subprocess
import sys
from typing import Dict

import pytest

LINK_FMUS = [f"link_fault_{n}" for n in (1, 2, 3, 4)]


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ftc_fmu.cli", *args], capture_output=True, text=True)


def info_rows(name: str) -> Dict[str, Dict[str, str]]:
    """``ftc-fmu info name``'s variable table by variable name, cut at the header's column starts."""
    completed = run_cli("info", name)
    assert completed.returncode == 0, completed.stderr
    lines = completed.stdout.splitlines()
    header = next(line for line in lines if line.startswith("causality"))
    columns = ["causality", "name", "type", "unit", "start", "allowed", "meaning"]
    starts = [header.index(c if c != "allowed" else "allowed / dependencies") for c in columns]
    rows = {}
    for line in lines[lines.index(header) + 1:]:
        cells = [line[a:b].strip() for a, b in zip(starts, starts[1:] + [len(line)])]
        rows[cells[1]] = dict(zip(columns, cells))
    return rows


@pytest.mark.parametrize("name", ["actuator_fault_1", "sensor_fault_1", "link_fault_1"])
def test_info_lists_the_trigger_and_intermittent_parameters_with_units_and_ranges(name):
    rows = info_rows(name)
    expected = {  # name: (type, unit, allowed) as the issue defines them
        "trigger_source_1": ("String", "", "one of 'signal', 'label'"),
        "trigger_level_1": ("Real", "", None),
        "trigger_direction_1": ("String", "", "one of 'above', 'below', 'rising', 'falling'"),
        "trigger_latch_1": ("Boolean", "", "true or false"),
        "trigger_delay_1": ("Real", "s", "[0, "),
        "intermittent_durations_1": ("String", "", "one of 'exponential', 'fixed'"),
        "mttf_1": ("Real", "s", None),
        "mttr_1": ("Real", "s", None),
    }
    for variable, (kind, unit, allowed) in expected.items():
        row = rows[variable]
        assert (row["causality"], row["type"], row["unit"]) == ("parameter", kind, unit), row
        if allowed is not None:
            assert row["allowed"].startswith(allowed), row
    for variable in ("mttf_1", "mttr_1"):  # means of intervals: strictly positive
        low = float(re.match(r"\[([^,]+),", rows[variable]["allowed"]).group(1))
        assert 0.0 < low <= 1e-6
    assert "condition" in rows["activation_1"]["meaning"] and "intermittent" in rows["activation_1"]["meaning"]
    for variable, kind in (("trigger_1", "Real"), ("trigger_label_1", "Boolean")):
        assert (rows[variable]["causality"], rows[variable]["type"]) == ("input", kind)
        assert "optional" in rows[variable]["meaning"]


def test_info_lists_the_link_fault_parameters_with_units_and_ranges():
    rows = info_rows("link_fault_1")
    for variable in ("loss_probability_1", "ge_p_1", "ge_r_1", "ge_loss_good_1", "ge_loss_bad_1"):
        assert (rows[variable]["type"], rows[variable]["allowed"]) == ("Real", "[0, 1]"), rows[variable]
    for variable in ("delay_steps_1", "jitter_steps_1"):
        assert rows[variable]["type"] == "Integer" and rows[variable]["allowed"].startswith("[0, ")
    assert rows["loss_model_1"]["allowed"] == "one of 'bernoulli', 'gilbert_elliott'"
    assert rows["on_loss_1"]["allowed"] == "one of 'hold', 'zero'"
    assert rows["effect_1"]["allowed"].startswith("one of 'none', 'quantization', 'delay', 'loss")
    assert float(rows["quant_step_1"]["allowed"].split(",")[0].lstrip("[")) > 0.0
    outputs = {n for n, row in rows.items() if row["causality"] == "output"}
    assert outputs == {"y_1", "active_1", "mode_1", "lost_1", "age_1"}


def test_every_fmu_with_trigger_inputs_validates_with_both_backends():
    names = LINK_FMUS + ["actuator_fault_1", "actuator_fault_4", "sensor_fault_1", "sensor_fault_4"]
    completed = run_cli("validate", "--backend", "both", *names)
    assert completed.returncode == 0, completed.stdout + completed.stderr
    lines = completed.stdout.strip().splitlines()
    assert len(lines) == 2 * len(names)  # a Python and a native FMU of each
    assert all(re.match(r"OK +(native/)?\w+\.fmu: 0 problems, simulated 10000 steps", line) for line in lines), lines
    # each line says which of the two it is (the native one by its folder)
    assert sorted(line.split()[1] for line in lines) == sorted([f"{n}.fmu:" for n in names] +
                                                               [f"native/{n}.fmu:" for n in names])


def test_link_fmus_validate_in_fmi_3():
    completed = run_cli("validate", "--fmi", "3", *LINK_FMUS)
    assert completed.returncode == 0, completed.stdout + completed.stderr
    lines = completed.stdout.strip().splitlines()
    assert len(lines) == 4 and all("0 problems" in line and "FMI 3.0" in line for line in lines), lines
