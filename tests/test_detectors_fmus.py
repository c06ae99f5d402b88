"""The detector FMUs driven with residual and measurement sequences: the native FMU gives the Python
FMU's outputs bit for bit (every method, with and without CUSUM reset, a MIMO observer), also after
restoring an FMU state; the command line lists, describes and validates them.

(``tests/test_native_fmus.py`` and ``tests/test_native_relations.py`` also run their checks on every
detector FMU: modelDescription equal, FMPy's validator, refusals with the same messages.)
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Dict, List, Sequence

import numpy as np
import pytest

from ftc_fmu.detectors import number_rows
from tests.fmi_helpers import open_fmu

DETECTOR_FMUS = ["observer_residual", *(f"residual_evaluator_{n}" for n in range(1, 5))]
STEP = 1e-3


def _drive(path: Path, parameters: Dict[str, object], inputs: np.ndarray, input_names: Sequence[str],
           restore_at: int = -1) -> Dict[str, List]:
    """Every output at each of ``len(inputs)`` points; with ``restore_at``, the FMU state saved at that
    point is restored after the run and the rest run again (its outputs replace the first ones)."""
    with open_fmu(path) as handle:
        handle.initialize(**parameters)
        outputs = [v for v in handle.description.modelVariables if v.causality == "output"]
        getters = {"Real": handle.fmu.getReal, "Integer": handle.fmu.getInteger, "Boolean": handle.fmu.getBoolean}
        rows: Dict[str, List] = {v.name: [] for v in outputs}
        saved = None

        def run(start: int) -> None:
            for k in range(start, len(inputs)):
                handle.set(**dict(zip(input_names, inputs[k])))
                for v in outputs:
                    rows[v.name][k:k + 1] = getters[v.type]([v.valueReference])
                if k == restore_at and start == 0:
                    nonlocal saved
                    saved = handle.fmu.getFMUstate()
                handle.fmu.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)

        run(0)
        if saved is not None:
            first = {name: list(values) for name, values in rows.items()}
            handle.fmu.setFMUstate(saved)
            run(restore_at)
            handle.fmu.freeFMUstate(saved)
            assert rows == first, "the rest of the run after restoring the FMU state differs"
        return rows


def _residuals(n: int, steps: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    shift = np.where((np.arange(steps) // 50) % 2 == 1, 3.0, 0.0)
    return rng.normal(size=(steps, n)) + shift[:, None] * rng.choice([-1.0, 1.0], size=n)


@pytest.mark.parametrize("methods, reset", [(("threshold", "cusum", "ewma", "cusum"), False),
                                            (("cusum", "ewma", "threshold", "cusum"), True)])
def test_evaluator_native_equals_python_bit_for_bit_on_residual_sequences(fmu, native_fmu, methods, reset):
    parameters = {}
    for i, method in enumerate(methods, 1):
        parameters.update({f"method_{i}": method, f"scale_{i}": 0.5 + 0.25 * i, f"on_level_{i}": 2.0,
                           f"off_level_{i}": 1.0, f"persistence_on_{i}": i, f"persistence_off_{i}": 5 - i,
                           f"cusum_drift_{i}": 0.3 * i, f"cusum_threshold_{i}": 4.0, f"cusum_reset_{i}": reset,
                           f"ewma_lambda_{i}": 0.1 * i, f"ewma_limit_{i}": 2.5, f"ewma_sigma_{i}": 1.5})
    inputs = _residuals(4, 600, 30)
    names = [f"r_{i}" for i in range(1, 5)]
    python = _drive(fmu("residual_evaluator_4"), parameters, inputs, names, restore_at=250)
    native = _drive(native_fmu("residual_evaluator_4"), parameters, inputs, names, restore_at=250)
    for name, values in python.items():
        assert np.asarray(values).tobytes() == np.asarray(native[name]).tobytes(), name
    alarms = np.array([python[f"alarm_{i}"] for i in range(1, 5)], dtype=bool)
    assert alarms.any(axis=1).all() and not alarms.all(axis=1).any()  # every channel raises and clears
    assert 0 in python["isolated"] and len(set(python["isolated"]) - {0}) >= 3  # isolation exercised


def test_observer_native_equals_python_bit_for_bit_on_a_mimo_model(fmu, native_fmu):
    rng = np.random.default_rng(31)
    n, m, p = 8, 4, 4
    parameters = {"A": number_rows(rng.normal(size=(n, n)) * 0.3), "B": number_rows(rng.normal(size=(n, m))),
                  "C": number_rows(rng.normal(size=(p, n))), "D": number_rows(rng.normal(size=(p, m))),
                  "L": number_rows(rng.normal(size=(n, p)) * 0.05), "x_hat0": number_rows([rng.normal(size=n)])}
    inputs = rng.normal(size=(300, m + p))
    names = [*(f"u_{q}" for q in range(1, m + 1)), *(f"y_{j}" for j in range(1, p + 1))]
    python = _drive(fmu("observer_residual"), parameters, inputs, names, restore_at=120)
    native = _drive(native_fmu("observer_residual"), parameters, inputs, names, restore_at=120)
    for name, values in python.items():
        assert np.asarray(values).tobytes() == np.asarray(native[name]).tobytes(), name
    assert np.std(python["r_4"]) > 0.1 and np.std(python["x_hat_8"]) > 0.01


def test_observer_shape_refusals_are_the_same_in_both_fmus(fmu, native_fmu):
    values = {"C": "1 0; 0 1", "L": "0.1; 2"}
    logs = []
    for path in (fmu("observer_residual"), native_fmu("observer_residual")):
        with open_fmu(path) as handle:
            with pytest.raises(Exception):
                handle.initialize(**values)
            logs.append([line for line in handle.log if "parameter L" in line])
    assert logs[0] == logs[1] and len(logs[0]) == 1
    assert "parameter L is 2 x 1; expected n x p = 2 x 2 (the states of A by the rows of C)" in logs[0][0]


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ftc_fmu.cli", *args], capture_output=True, text=True, timeout=1200)


def test_the_command_line_lists_describes_and_validates_the_detector_fmus(native_fmu, fmu):
    for name in DETECTOR_FMUS:
        native_fmu(name)
        fmu(name)
    listing = _cli("list")
    assert listing.returncode == 0
    for name in DETECTOR_FMUS:
        assert any(line.startswith(name + " ") for line in listing.stdout.splitlines()), name
    info = _cli("info", "residual_evaluator_1")
    assert info.returncode == 0, info.stderr
    for expected in ("method_1", "cusum_reset_1", "persistence_on_1", "alarm_1", "statistic_1", "isolated",
                     "reads r_1"):
        assert expected in info.stdout
    for backend in ("native", "python"):
        validated = _cli("validate", "--backend", backend, *DETECTOR_FMUS)
        assert validated.returncode == 0, validated.stdout + validated.stderr
        lines = [line for line in validated.stdout.splitlines() if line.startswith(("OK", "FAIL"))]
        assert len(lines) == len(DETECTOR_FMUS) and all(": 0 problems" in line for line in lines), validated.stdout
