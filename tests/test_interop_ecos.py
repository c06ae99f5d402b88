"""Our SSP export run by ecos (github.com/Ecos-platform/ecos, via ecospy), an importer we did not write.

ecos applies ONE named parameter set at initialization (``sim.init(parameter_set=NAME)``), made
of every component's ``ssv:ParameterSet`` of that name. Our export names every component's set
``initialValues`` (the convention of ecos' and OSP's examples), so ecos applies all of them:
the demo runs with its scenario gains, not the FMUs' defaults.

ecos' fixed-step master is a Jacobi scheme that makes the inputs consistent at ``t0`` (like
libcosim): every state output (``dependencies=""``) equals our Jacobi master's, started from
consistent inputs, bit for bit. ecos reads a direct-feedthrough output after its inputs were
transferred, our master before, so those are not compared sample by sample.

ecos runs our pythonfmu FMUs in its own process (a child), like the libcosim tests.
"""

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from orchestrator import load_scenario
from orchestrator.interop.libcosim import with_consistent_inputs
from orchestrator.interop.ssp import PARAMETER_SET, export_ssp

DEMO = Path(__file__).resolve().parents[1] / "scenarios" / "demo.toml"


def ecos_missing():
    probe = subprocess.run([sys.executable, "-c", "import ecospy"], capture_output=True, text=True)
    if probe.returncode == 0:
        return None
    last = (probe.stderr.strip().splitlines() or ["?"])[-1]
    return (f"ecospy is not usable here ({last}); install it with `pip install ecospy` (on Debian/Ubuntu it "
            f"also needs the system library: `apt-get install libtbb12`)")


pytestmark = pytest.mark.skipif(ecos_missing() is not None, reason=ecos_missing() or "")

CHILD = textwrap.dedent("""
    import json, os, sys
    import numpy as np
    from ecospy import EcosSimulation
    ssp, step, steps, names, parameter_set, out = json.loads(sys.argv[1])
    values = np.empty((steps + 1, len(names)))
    with EcosSimulation(ssp_path=ssp, step_size=step) as sim:
        sim.init(parameter_set=parameter_set)
        for k in range(steps + 1):
            values[k] = [sim.get_real(name.replace(".", "::", 1)) for name in names]
            if k < steps:
                sim.step()
        sim.terminate()
    np.save(out, values)
    sys.stdout.flush()
    os._exit(0)  # skip the teardown of Python FMUs at interpreter exit (see README)
""")


def run_ecos(ssp: Path, step: float, steps: int, names, parameter_set, out: Path) -> np.ndarray:
    completed = subprocess.run([sys.executable, "-c", CHILD,
                                json.dumps([str(ssp), step, steps, names, parameter_set, str(out)])],
                               capture_output=True, text=True, timeout=600)
    assert completed.returncode == 0, completed.stderr
    return np.load(out)


def test_ecos_applies_every_parameter_and_reproduces_our_jacobi_run(tmp_path):
    system = load_scenario(DEMO)
    system.algorithm, system.stop = "jacobi", 6.0  # past the step (1 s) and the fault (5 s)
    ssp = export_ssp(system, tmp_path / "demo.ssp")
    steps = int(round(system.stop / system.step))
    ours = with_consistent_inputs(system).run()
    states = [s for s in ours.signals
              if system.description(s.split(".")[0]).variables[s.split(".", 1)[1]].type == "Real"
              and not system.description(s.split(".")[0]).variables[s.split(".", 1)[1]].dependencies]
    # the fault's rho_1 is no longer among them: it depends on the channel's trigger inputs (issue 29's
    # condition activation); the fault shows in plant.x after 5 s
    assert {"plant.x", "plant.v", "reference.y"} <= set(states)
    assert system.description("actuator").variables["rho_1"].dependencies == ("trigger_1", "trigger_label_1")
    ecos = run_ecos(ssp, system.step, steps, states, PARAMETER_SET, tmp_path / "ecos.npy")
    for i, name in enumerate(states):
        assert np.array_equal(ecos[:, i], ours[name]), (name, float(np.max(np.abs(ecos[:, i] - ours[name]))))
    # the gains matter: with the FMUs' default parameters the loop is a different one
    defaults = run_ecos(ssp, system.step, steps, states, "no such set", tmp_path / "defaults.npy")
    x = states.index("plant.x")
    assert np.max(np.abs(defaults[:, x] - ours["plant.x"])) > 0.05
