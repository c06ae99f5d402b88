"""Run the demo closed loop under libcosim (Open Simulation Platform) and compare it with ours.

    pip install libcosimpy
    python examples/libcosim_demo.py [SCENARIO.toml] [--stop 3]

The scenario is exported as an SSP 1.0 archive (``ftc-fmu export-ssp``) and loaded by libcosim's
own SSP parser; libcosim runs the FMUs in this Python process (no LD_PRELOAD needed). libcosim's
fixed-step master is a Jacobi scheme, so the comparison is with our ``algorithm = "jacobi"``
on the same scenario, both started from consistent t0 inputs (see ``orchestrator/libcosim.py``).
The run happens in a child process (``python -m orchestrator.libcosim``), which ends without
libcosim's teardown of Python FMUs at interpreter exit.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from orchestrator import Result, load_scenario  # noqa: E402
from orchestrator.interop.libcosim import libcosim_missing, with_consistent_inputs  # noqa: E402
from orchestrator.interop.ssp import export_ssp  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", type=Path, default=ROOT / "scenarios" / "demo.toml")
    parser.add_argument("--stop", type=float, default=3.0, help="stop time (s)")
    args = parser.parse_args()
    if libcosim_missing():
        print(libcosim_missing(), file=sys.stderr)
        return 1
    system = load_scenario(args.scenario)
    system.stop = min(system.stop, system.start + args.stop)
    system = with_consistent_inputs(system)
    system.algorithm = "jacobi"
    with tempfile.TemporaryDirectory() as folder:
        ssp = export_ssp(system, Path(folder) / "system.ssp")
        csv = Path(folder) / "libcosim.csv"
        subprocess.run([sys.executable, "-m", "orchestrator.libcosim", str(ssp), str(csv)], check=True, cwd=ROOT)
        theirs = Result.from_csv(csv)
    ours = system.run()
    print(f"{args.scenario.name}: {len(ours.time) - 1} steps of {system.step:g} s, libcosim vs our Jacobi master")
    for name in (n for n in theirs.signals if n in ours.signals):
        error = np.max(np.abs(ours[name] - theirs[name]))
        print(f"  {name:40s} max |difference| = {error:.3g} {ours.units.get(name, '')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
