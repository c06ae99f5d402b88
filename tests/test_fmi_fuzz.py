"""Every native FMU, of every interface (FMI 2.0 and 3.0, co-simulation and Model Exchange), built
from its own ``sources/`` with ``-fsanitize=address,undefined -fno-sanitize-recover=all`` and
driven by ``tests/native/fmi_fuzz.c`` through 20,000 seeded random calls (well-formed ones mixed
with illegal ones: out of order, NULL instance and arrays, unknown value references, NaN/Inf and
huge values, bad steps and communication points, FMU states with flipped bits). Passing means: no
AddressSanitizer, UndefinedBehaviorSanitizer or LeakSanitizer report, no crash, no hang, and no
"FINDING" (an illegal call accepted: a doStep that FMI forbids, a NULL instance, a flipped bit
loaded). The long run is ``python benchmarks/fmi_fuzz.py --calls 1000000``.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

from ftc_fmu.fmu.registry import available_scripts, has_kernels, is_plant

from .fmi_fuzz_run import build_fuzzer, build_sanitized, run_fuzzer

CALLS = 20_000
SEED = 25
CASES = [(name, version, "cs") for name in available_scripts() if has_kernels(name) for version in (2, 3)]
CASES += [(name, version, "me") for name in available_scripts() if is_plant(name) for version in (2, 3)]

pytestmark = [
    pytest.mark.skipif(sys.platform != "linux", reason="the fuzzer uses dlopen and the gcc sanitizers"),
    pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed"),
]


@pytest.fixture(scope="module")
def fuzzers(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzzers")
    return {version: build_fuzzer(version, folder / f"fmi_fuzz{version}") for version in (2, 3)}


@pytest.mark.parametrize("name,version,interface", CASES,
                         ids=[f"{n}-fmi{v}-{i}" for n, v, i in CASES])
def test_fuzzing_finds_no_sanitizer_report_crash_hang_or_accepted_illegal_call(fuzzers, tmp_path: Path, name,
                                                                                version, interface):
    library, description = build_sanitized(name, version, interface, tmp_path / name)
    result = run_fuzzer(fuzzers[version], library, description, interface, SEED, CALLS, timeout=600)
    assert result.clean, f"{name} FMI {version} {interface}: exit {result.returncode}\n{result.stdout[-2000:]}\n" \
                         f"{result.stderr[-6000:]}"
    assert "FINDING" not in result.stdout
    assert result.calls >= CALLS
    steps = int(result.stdout.split("steps ")[1].split()[0])
    assert steps > 100, result.stdout  # the random sequences reach the model's stepping code
