"""Count processes that abort at exit after using our FMUs.

Runs ``ftc-fmu run scenarios/demo.toml`` and ``ftc-fmu run demo.ssp`` (the same scenario exported
with ``ftc-fmu export-ssp``) N times each, in fresh processes, and counts exit codes: an abort at
exit (SIGABRT, "corrupted double-linked list", "free(): corrupted unsorted chunks") shows as a
negative exit code. With ``--c-host`` it also runs the C host of ``tests/native/c_host.c`` on
every FMU N times (plain environment: no ``LD_PRELOAD``, which the Python FMUs' binary does not
need either). ``--backend`` chooses the build: Python FMUs (default), native FMUs, or both.

    python benchmarks/exit_aborts.py [--runs 200] [--workers 2] [--c-host | --c-host-only] [--fmus NAME ...]
                                     [--backend python|native|both]

pythonfmu 0.7's binary aborted in 13 of the 34 FMUs in the C host every time, and occasionally in
Python hosts; the counts printed here are the regression measure (all must be 0).
"""

from __future__ import annotations

import argparse
import collections
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Dict, List, Optional

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "scenarios" / "demo.toml"


def _run(command: List[str], cwd: Path, stdin: str = "") -> int:
    completed = subprocess.run(command, cwd=cwd, input=stdin, capture_output=True, text=True, timeout=600)
    return completed.returncode


def count_exit_codes(command: List[str], runs: int, workers: int, cwd: Path) -> Dict[int, int]:
    """Exit code -> number of runs, over ``runs`` fresh processes of ``command``; ``{run}`` in an
    argument is replaced by the run's number (each run writes into its own output folder: a
    folder is locked by the run that writes it)."""
    def one(index: int) -> int:
        return _run([part.replace("{run}", str(index)) for part in command], cwd)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        codes = list(pool.map(one, range(runs)))
    return dict(collections.Counter(codes))


def c_host_counts(runs: int, workers: int, folder: Path, names: Optional[List[str]] = None,
                  backend: str = "python") -> Dict[str, Dict[int, int]]:
    """Exit codes of the C host over ``runs`` runs of each FMU (``names``, default every one;
    ``backend`` "python" or "native"; plain environment), by FMU."""
    import fmpy

    from ftc_fmu.backends.build import ensure_built

    headers = Path(fmpy.__file__).resolve().parent / "c-code"
    host = folder / "c_host"
    subprocess.run(["gcc", "-O2", f"-I{headers}", str(ROOT / "tests" / "native" / "c_host.c"), "-o", str(host),
                    "-ldl"], check=True)
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "VIRTUAL_ENV")}
    jobs = []
    for path in ensure_built(names or None, backend=backend):
        description = fmpy.read_model_description(str(path))
        unzip = fmpy.extract(str(path), unzipdir=str(folder / backend / path.stem))
        inputs = [v for v in description.modelVariables if v.causality == "input" and v.type == "Real"]
        outputs = [v for v in description.modelVariables if v.causality == "output" and v.type == "Real"][:3]
        command = [str(host), unzip, description.coSimulation.modelIdentifier, description.guid, "0.001", "20",
                   str(inputs[0].valueReference) if inputs else "-",
                   ",".join(str(v.valueReference) for v in outputs) or "-"]
        jobs += [(path.stem, command)] * runs

    def one(job) -> tuple:
        name, command = job
        return name, subprocess.run(command, input="0.5\n" * 21, capture_output=True, text=True, env=env,
                                    timeout=600).returncode
    counts: Dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        for name, code in pool.map(one, jobs):
            counts[name][code] += 1
    return {name: dict(counter) for name, counter in counts.items()}


def main(argv: List[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200, help="runs of each command (default 200)")
    parser.add_argument("--workers", type=int, default=2, help="processes at a time (default 2)")
    parser.add_argument("--c-host", action="store_true", help="also run the C host on every FMU --runs times")
    parser.add_argument("--c-host-only", action="store_true", help="only the C host runs (not the two commands)")
    parser.add_argument("--fmus", nargs="+", help="the FMUs the C host runs (default: every one)")
    parser.add_argument("--backend", choices=("python", "native", "both"), default="python",
                        help="which build of our FMUs the processes load (default: python)")
    args = parser.parse_args(argv)
    from ftc_fmu.backends.build import ensure_built

    backends = ("python", "native") if args.backend == "both" else (args.backend,)
    aborts = 0
    with tempfile.TemporaryDirectory(prefix="ftc_fmu_exit_aborts_") as temp:
        folder = Path(temp)
        cli = [sys.executable, "-m", "ftc_fmu.cli"]
        for backend in backends:
            ensure_built(backend=backend)
            ssp = folder / f"demo_{backend}.ssp"
            subprocess.run([*cli, "export-ssp", str(DEMO), str(ssp), "--backend", backend], check=True,
                           capture_output=True)
            commands = {
                f"ftc-fmu run scenarios/demo.toml --backend {backend}":
                    [*cli, "run", str(DEMO), "--backend", backend, "--out", str(folder / f"toml_{backend}_{{run}}"),
                     "--no-plots"],
                f"ftc-fmu run demo.ssp ({backend} FMUs)":
                    [*cli, "run", str(ssp), "--out", str(folder / f"ssp_{backend}_{{run}}"), "--no-plots"],
            }
            for label, command in commands.items():
                if args.c_host_only:
                    break
                counts = count_exit_codes(command, args.runs, args.workers, ROOT)
                bad = sum(n for code, n in counts.items() if code != 0)
                aborts += bad
                print(f"{label}: {args.runs} runs, exit codes {counts}, aborts/failures {bad}", flush=True)
            if args.c_host or args.c_host_only:
                by_fmu = c_host_counts(args.runs, args.workers, folder, args.fmus, backend)
                total: collections.Counter = collections.Counter()
                for name, counts in sorted(by_fmu.items()):
                    total.update(counts)
                    bad = sum(n for code, n in counts.items() if code != 0)
                    aborts += bad
                    print(f"C host, {backend} {name} x {args.runs}: exit codes {counts}, aborts/failures {bad}",
                          flush=True)
                print(f"C host, {len(by_fmu)} {backend} FMUs x {args.runs}: exit codes {dict(total)}, "
                      f"aborts/failures {sum(n for code, n in total.items() if code != 0)}", flush=True)
    print(f"total aborts/failures: {aborts}")
    return 1 if aborts else 0


if __name__ == "__main__":
    sys.exit(main())
