"""Long runs of the call-sequence fuzzer (``tests/native/fmi_fuzz.c``) on every native FMU of every
interface, each built from its own sources with ``-fsanitize=address,undefined
-fno-sanitize-recover=all`` (LeakSanitizer included).

Prints one line per FMU and interface (calls, instances, FMU states, refused calls, steps, result)
and a total; exit code 1 if any run had a sanitizer report, a crash, a hang or a FINDING (an
illegal call accepted). ``tests/test_fmi_fuzz.py`` is the bounded version (20,000 calls) in CI.

Usage: python benchmarks/fmi_fuzz.py [--calls N] [--seed S] [--fmi 2|3] [--interface cs|me]
                                     [--timeout SECONDS] [NAME ...]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from ftc_fmu.fmu.registry import available_scripts, has_kernels, is_plant  # noqa: E402
from tests.fmi_fuzz_run import build_fuzzer, build_sanitized, run_fuzzer  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=1_000_000, help="calls per FMU and interface")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--fmi", type=int, choices=(2, 3), action="append", help="FMI version (default: both)")
    parser.add_argument("--interface", choices=("cs", "me"), action="append", help="default: both")
    parser.add_argument("--timeout", type=float, default=3600.0, help="seconds before a run counts as a hang")
    parser.add_argument("names", nargs="*", help="FMU names (default: every native FMU)")
    args = parser.parse_args(argv)
    versions = args.fmi or [2, 3]
    interfaces = args.interface or ["cs", "me"]
    names = args.names or [name for name in available_scripts() if has_kernels(name)]
    cases = [(name, version, interface) for name in names for version in versions for interface in interfaces
             if interface == "cs" or is_plant(name)]
    failures = 0
    total_calls = 0
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="fmi_fuzz_") as temp:
        folder = Path(temp)
        fuzzers = {version: build_fuzzer(version, folder / f"fmi_fuzz{version}") for version in versions}
        for name, version, interface in cases:
            case = folder / f"{name}-{version}-{interface}"
            library, description = build_sanitized(name, version, interface, case)
            result = run_fuzzer(fuzzers[version], library, description, interface, args.seed, args.calls,
                                args.timeout)
            ok = result.clean and "FINDING" not in result.stdout
            failures += not ok
            total_calls += result.calls
            summary = result.stdout.strip().splitlines()[-1] if result.stdout.strip() else ""
            print(f"{name:32s} FMI {version} {interface}: {summary}  {'ok' if ok else 'FAILED'}", flush=True)
            if not ok:
                print(result.stdout[-2000:], result.stderr[-6000:], sep="\n", flush=True)
    print(f"{len(cases)} runs, {total_calls} calls, {failures} with a sanitizer report, crash, hang or finding "
          f"({time.perf_counter() - started:.0f} s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
