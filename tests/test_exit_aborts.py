"""No abort at exit (issue 17 item 16): 20 fresh processes that ran our Python FMUs all exit 0.

pythonfmu 0.7's binary wrote into freed memory at process exit (its library destructor reset a
``std::shared_ptr`` that the C++ static destructors had already destroyed), which aborted
processes with "corrupted double-linked list" / "free(): corrupted unsorted chunks". Our binary
has no destructors and never finalizes Python. ``benchmarks/exit_aborts.py --runs 200`` is the
long version of this test.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from exit_aborts import DEMO, count_exit_codes  # noqa: E402


def test_twenty_runs_of_the_demo_and_its_ssp_export_exit_cleanly(built_fmus, tmp_path):
    cli = [sys.executable, "-m", "ftc_fmu.cli"]
    ssp = tmp_path / "demo.ssp"
    subprocess.run([*cli, "export-ssp", str(DEMO), str(ssp), "--backend", "python"], check=True, capture_output=True)
    toml_runs = count_exit_codes([*cli, "run", str(DEMO), "--backend", "python", "--out", str(tmp_path / "toml_{run}"),
                                  "--no-plots", "--stop", "2"], 10, 2, ROOT)
    ssp_runs = count_exit_codes([*cli, "run", str(ssp), "--out", str(tmp_path / "ssp_{run}"), "--no-plots",
                                 "--stop", "2"], 10, 2, ROOT)
    assert toml_runs == {0: 10} and ssp_runs == {0: 10}, (toml_runs, ssp_runs)
