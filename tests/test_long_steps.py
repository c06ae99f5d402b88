"""A communication step far too long for a block's RK4 sub-step is refused, not computed for days.

The blocks that choose their sub-step count from ``h`` (``ceil(h / max_substep)``: the one-link
arm, the MIMO pendulum and quadrotor, ``ceil(5 h / tau)``: the arm's fuzzy DSC controller) take at
most :data:`~ftc_fmu.core.integrators.MAX_SUBSTEPS` sub-steps in one step. Before, ``h = 1e20 s``
made the Python FMU compute for days and the native one cast 5e22 to ``long`` (undefined
behaviour: it returned OK having integrated nothing), and ``h = 1e308 s`` gave an OverflowError
in Python and OK natively. Now both backends return Error with the same message, stay usable
after a reset, and a step just inside the bound is still taken.
"""

from __future__ import annotations

import pytest
from fmpy.fmi1 import FMICallException

from ftc_fmu.core.integrators import MAX_SUBSTEPS

from .fmi_helpers import open_fmu

#: FMU -> (the parameter that bounds its sub-step, factor): it needs factor * h / parameter sub-steps
BLOCKS = {"arm_one_link": ("h_internal", 1.0), "mimo_pendulum_plant": ("max_substep", 1.0),
          "mimo_quadrotor_attitude_plant": ("max_substep", 1.0), "arm_ft_fuzzy_controller": ("tau", 5.0)}


def _first_message(log, text):
    found = [line for line in log if text in line]
    return found[0] if found else None


@pytest.mark.parametrize("name", sorted(BLOCKS))
def test_a_step_needing_too_many_substeps_is_refused_alike_by_both_backends(fmu, native_fmu, name):
    parameter, factor = BLOCKS[name]
    messages = {}
    for backend, path in (("python", fmu(name)), ("native", native_fmu(name))):
        with open_fmu(path) as handle:
            handle.initialize()
            (substep,) = handle.get(parameter)
            for h in (1e20, 1e308):
                with pytest.raises(FMICallException):
                    handle.fmu.doStep(0.0, h)
                message = _first_message(handle.log, f"a communication step of h = {h:.9g} s needs")
                assert message is not None, handle.log[-3:]
                assert f"at most {MAX_SUBSTEPS} are taken in one step" in message
                messages.setdefault(backend, []).append(message[message.index("a communication step"):])
                handle.fmu.reset()
                handle.initialize()
            handle.fmu.doStep(0.0, substep / factor * 10)  # ten sub-steps: taken
    assert messages["python"] == messages["native"]
    assert f"needs {factor * 1e20 / substep:.9g} RK4 sub-steps" in messages["native"][0], messages["native"][0]
