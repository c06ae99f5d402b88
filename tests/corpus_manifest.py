"""Checksums of the whole scenario corpus and of every FMU's modelDescription.xml.

A restructuring, a new runtime check or a new build flag must not move a single good value. This
script takes the evidence before a change and checks it after::

    python -m tests.corpus_manifest write tests/data/corpus_manifest.json   # before
    python -m tests.corpus_manifest check tests/data/corpus_manifest.json   # after

It runs every scenario under ``scenarios/`` (``expected_failures/`` included: they must fail the same
way) to a fixed horizon (``--stop``, default 3 s; a scenario that ends earlier runs to its own stop)
with the native FMUs and with the Python FMUs, and records the SHA-256 of each ``results.csv``;
then it builds every FMU (FMI 2.0 CS native and Python, FMI 3.0 CS, FMI 2.0 and 3.0 ME) and records
the SHA-256 of each ``modelDescription.xml`` with its ``generationDateAndTime`` attribute removed.
``check`` lists every entry that differs, is missing or is new, and exits 1 if any does.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import sys
import tempfile
import zipfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Dict, List, Tuple

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "scenarios"
BACKENDS = ("native", "python")
_STAMP = re.compile(rb'\s+generationDateAndTime="[^"]*"')


def scenario_files() -> List[Path]:
    """Every scenario file of the corpus, sorted."""
    return sorted(SCENARIOS.rglob("*.toml"))


def _run_one(job: Tuple[str, str, float]) -> Tuple[str, str]:
    """Run one scenario with one backend; the SHA-256 of its results.csv (or how it failed)."""
    path, backend, stop = job
    from orchestrator import run_scenario
    from orchestrator.errors import SimulationError

    key = f"{Path(path).relative_to(SCENARIOS)}:{backend}"
    with tempfile.TemporaryDirectory(prefix="ftc_manifest_") as out:
        try:
            run_scenario(Path(path), out=Path(out), stop=stop, plots=False, backend=backend)
            status = "completed"
        except SimulationError:
            status = "stopped early"
        csv = Path(out) / "results.csv"
        digest = hashlib.sha256(csv.read_bytes()).hexdigest() if csv.exists() else "no results.csv"
    return key, f"{status} {digest}"


def _horizon(path: Path, stop: float) -> float:
    import tomllib

    own = tomllib.loads(path.read_text()).get("experiment", {}).get("stop")
    return min(stop, float(own)) if own is not None else stop


def results_checksums(stop: float, workers: int) -> Dict[str, str]:
    """``{"<system>/<scenario>.toml:<backend>": "<status> <sha256>"}`` over the whole corpus."""
    jobs = [(str(p), backend, _horizon(p, stop)) for p in scenario_files() for backend in BACKENDS]
    with ProcessPoolExecutor(workers) as pool:
        return dict(sorted(pool.map(_run_one, jobs)))


def model_description_checksums(out: Path) -> Dict[str, str]:
    """``{"<build folder>/<name>.fmu": sha256}`` of every FMU ``ftc-fmu build`` makes."""
    from ftc_fmu.cli import main as ftc_main

    builds = [["--backend", "both"], ["--fmi", "3"], ["--interface", "me"], ["--interface", "me", "--fmi", "3"]]
    for extra in builds:
        code = ftc_main(["build", "--out", str(out), *extra])
        if code not in (0, None):
            raise SystemExit(f"ftc-fmu build {' '.join(extra)} failed with exit code {code}")
    sums = {}
    for fmu in sorted(out.rglob("*.fmu")):
        with zipfile.ZipFile(fmu) as archive:
            xml = _STAMP.sub(b"", archive.read("modelDescription.xml"))
        sums[str(fmu.relative_to(out))] = hashlib.sha256(xml).hexdigest()
    return sums


def take(stop: float, workers: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="ftc_manifest_fmus_") as out:
        descriptions = model_description_checksums(Path(out))
    return {"stop": stop, "results": results_checksums(stop, workers), "model_descriptions": descriptions}


def compare(expected: dict, actual: dict) -> List[str]:
    """Lines naming every entry that differs between two manifests."""
    lines = []
    for section in ("results", "model_descriptions"):
        want, got = expected[section], actual[section]
        for key in sorted(set(want) | set(got)):
            if key not in got:
                lines.append(f"{section}: {key}: missing")
            elif key not in want:
                lines.append(f"{section}: {key}: new ({got[key]})")
            elif want[key] != got[key]:
                lines.append(f"{section}: {key}: {want[key]} -> {got[key]}")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.corpus_manifest", description=__doc__.splitlines()[0])
    parser.add_argument("action", choices=("write", "check"))
    parser.add_argument("manifest", type=Path)
    parser.add_argument("--stop", type=float, default=3.0, help="horizon of every run (s; default 3)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    if args.action == "write":
        manifest = take(args.stop, args.workers)
        args.manifest.parent.mkdir(parents=True, exist_ok=True)
        args.manifest.write_text(json.dumps(manifest, indent=1) + "\n")
        print(f"{len(manifest['results'])} runs and {len(manifest['model_descriptions'])} FMUs -> {args.manifest}")
        return 0
    expected = json.loads(args.manifest.read_text())
    lines = compare(expected, take(expected["stop"], args.workers))
    for line in lines:
        print(line)
    print(f"{len(lines)} entries differ" if lines else "every results.csv and modelDescription.xml is the same")
    return 1 if lines else 0


if __name__ == "__main__":
    sys.exit(main())
