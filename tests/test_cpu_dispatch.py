"""Results do not depend on the CPU numpy dispatches its SIMD code for.

numpy picks the SIMD code of its array functions (``np.tanh``, ``np.arctan``, ``np.sin``,
``x ** 1.5`` ...) by the CPU it runs on, and their last bits differ between, e.g., the AVX-512 and
the AVX2 code. ``NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL AVX512_SPR"`` makes numpy on an
AVX-512 machine take the code an AVX2 machine takes. No value of a model comes from those
functions (tables are built with :mod:`ftc_fmu.core.libm`'s scalar functions, kernels call them
too), so with and without the variable:

* every DLC run of the AGV corpus (the runs whose saturating steering turns one ulp of the path
  table into percent of their figures) and one scenario per other research system give the same
  ``results.csv`` byte for byte, at full horizon, with the Python FMUs and with the native FMUs
  (the same native FMUs in both runs: those of the build folder);
* that a native FMU built under either is the same bytes (the DLC table of ``agv_path_reference``
  is data inside its C code) is shown, for every native FMU, by
  ``tests/test_reproducible_builds.py``: its second build runs with the variable set.

The tests run wherever the variable changes numpy's dispatch (this CPU has one of the features
it names) and skip, saying so, elsewhere.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Dict, Optional

import pytest

REPO = Path(__file__).resolve().parents[1]
DISABLED = "X86_V4 AVX512_ICL AVX512_SPR"
#: The DLC runs of the AGV corpus, and one scenario per other system (its stop time its own).
SCENARIOS = [*(f"agv/dlc_{ic}_{c}" for ic in ("pos", "neg") for c in ("ppc_ftc", "ppc", "cbc_ftc", "cbc")),
             "arm/sensor_noise", "halfcar/s1_active_faulty", "hosys/ex2_stuck", "mimo/quad_mixed"]


def _environment(disabled: Optional[str]) -> Dict[str, str]:
    environment = {key: value for key, value in os.environ.items() if key != "NPY_DISABLE_CPU_FEATURES"}
    if disabled is not None:
        environment["NPY_DISABLE_CPU_FEATURES"] = disabled
    return environment


def _python(code: str, disabled: Optional[str], timeout: float = 900) -> str:
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO,
                               env=_environment(disabled), timeout=timeout)
    assert completed.returncode == 0, completed.stderr[-3000:]
    return completed.stdout


_DISPATCH = ("import json, numpy as np\n"
             "from numpy._core._multiarray_umath import __cpu_features__ as f\n"
             "print(json.dumps(sorted(k for k, v in f.items() if v)))\n")


def _dispatch_changes() -> bool:
    try:
        default, disabled = (json.loads(_python(_DISPATCH, d, 120)) for d in (None, DISABLED))
    except (AssertionError, ValueError, subprocess.SubprocessError):
        return False
    return default != disabled


pytestmark = pytest.mark.skipif(not _dispatch_changes(), reason=f"NPY_DISABLE_CPU_FEATURES={DISABLED!r} changes "
                                                                 "nothing on this CPU (it has none of those features)")


def test_the_variable_changes_numpys_array_functions():
    """The variable really selects other code: numpy's own tanh/arctan/sin/power give other bits."""
    code = ("import hashlib, numpy as np\n"
            "x = np.linspace(-3.0, 3.0, 100001)\n"
            "print(hashlib.sha256(np.tanh(x).tobytes() + np.arctan(x).tobytes() + np.sin(x).tobytes()"
            " + ((1.0 + x * x) ** 1.5).tobytes()).hexdigest())\n")
    assert _python(code, None) != _python(code, DISABLED)


def test_the_path_tables_are_the_same():
    code = ("import hashlib, struct\n"
            "from ftc_fmu.sources.agv_paths import dlc_path, scurve_path\n"
            "digest = hashlib.sha256()\n"
            "for table in (dlc_path(), scurve_path()):\n"
            "    for name in ('x', 'y', 'psi', 'kappa', 'dkappa', 'cos_psi', 'sin_psi'):\n"
            "        column = getattr(table, name)\n"
            "        digest.update(struct.pack('<%dd' % len(column), *column))\n"
            "print(digest.hexdigest())\n")
    assert _python(code, None) == _python(code, DISABLED)


def _results(scenario: str, out: Path, disabled: Optional[str], backend: str) -> str:
    code = ("from pathlib import Path\n"
            "from orchestrator import run_scenario\n"
            "from orchestrator.errors import SimulationError\n"
            f"try:\n    run_scenario(Path({str(REPO / 'scenarios' / (scenario + '.toml'))!r}), out=Path({str(out)!r}),"
            f" plots=False, backend={backend!r})\n"
            "except SimulationError:\n    pass\n")
    _python(code, disabled)
    return hashlib.sha256((out / "results.csv").read_bytes()).hexdigest()


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_python_fmus_give_the_same_results_csv(tmp_path, scenario):
    default = _results(scenario, tmp_path / "default", None, "python")
    disabled = _results(scenario, tmp_path / "disabled", DISABLED, "python")
    assert default == disabled, f"{scenario}: results.csv differs with NPY_DISABLE_CPU_FEATURES={DISABLED!r}"


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_native_fmus_give_the_same_results_csv(tmp_path, scenario):
    default = _results(scenario, tmp_path / "default", None, "native")
    disabled = _results(scenario, tmp_path / "disabled", DISABLED, "native")
    assert default == disabled, (f"{scenario}: results.csv of the native FMUs differs with "
                                 f"NPY_DISABLE_CPU_FEATURES={DISABLED!r}")
