"""Every run of a test module made by both step loops of the master, results.csv compared byte for byte.

A test module opts in with ``pytestmark = pytest.mark.usefixtures("runs_through_both_loops")``
(the fixture is imported into the module). Each ``Master.run`` of its tests is then made twice:
first by a fresh master of the same system with the generated Python loop (``FTC_FMU_STEPPER =
python``), then by the test's own master with the compiled loop (orchestrator/sim/stepper.c)
where a C compiler is (there it must be the compiled loop that ran: every interface runs in it, only
an algebraic loop's fixed-point iteration does not); the two results.csv must be equal byte for
byte, and so must the way the run ended (status, message, steps). The test goes on with the
compiled loop's result.
"""

from __future__ import annotations

import itertools

import pytest

from orchestrator.errors import SimulationError
from orchestrator.sim import stepper
from orchestrator.sim.master import Master


def _run(run, master, stream_csv, **keys):
    try:
        return run(master, stream_csv=stream_csv, **keys), None
    except SimulationError as error:
        return error.result, error


@pytest.fixture
def runs_through_both_loops(monkeypatch, tmp_path_factory):
    """Make every ``Master.run`` run through the Python and the compiled loop and compare them;
    yields the list of ``(system source, step loop of the compiled run)`` of the runs."""
    original = Master.run
    folder = tmp_path_factory.mktemp("both_loops")
    counter = itertools.count()
    runs = []

    def run_twice(self, progress=None, timeout=None, stream_csv=None, on_start=None):
        number = next(counter)
        python_csv = folder / f"{number}-python.csv"
        compiled_csv = stream_csv if stream_csv is not None else folder / f"{number}-compiled.csv"
        twin = Master(self.system)
        try:
            with monkeypatch.context() as patch:
                patch.setenv("FTC_FMU_STEPPER", "python")
                python_result, python_error = _run(original, twin, python_csv, timeout=timeout)
        finally:
            twin.close()
        with monkeypatch.context() as patch:
            patch.delenv("FTC_FMU_STEPPER", raising=False)
            compiled_available = stepper.load() is not None
            result, error = _run(original, self, compiled_csv, progress=progress, timeout=timeout, on_start=on_start)
        assert python_result.info["step_loop"] == "python"
        if compiled_available and not self.loop_mode:  # every interface runs in the compiled loop
            assert result.info["step_loop"] == "compiled", "the compiled loop did not run"
        assert compiled_csv.read_bytes() == python_csv.read_bytes(), (
            f"results.csv of the compiled loop ({result.info['step_loop']}) differs from the Python loop's")
        assert str(error) == str(python_error)
        for key in ("status", "message", "steps", "failed_component"):
            assert result.info[key] == python_result.info[key], key
        runs.append((self.system.source, result.info["step_loop"]))
        if error is not None:
            raise error
        if stream_csv is None:  # the caller asked for no CSV: give it the in-memory result as usual
            result.csv_path = None
        return result

    monkeypatch.setattr(Master, "run", run_twice)
    yield runs
