"""Monolithic block diagrams and the Gauss-Seidel schedule."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ftc_fmu.controllers.pid import PID
from ftc_fmu.core import AlgebraicLoopError, BlockDiagram
from ftc_fmu.core.errors import FtcFmuError, UnknownNameError
from ftc_fmu.plants.mass_spring_damper import MassSpringDamper
from ftc_fmu.sources.signal import SignalSource


def closed_loop(step_time=1.0):
    diagram = BlockDiagram()
    diagram.add("ref", SignalSource(shape="step", amplitude=1.0, t_start=step_time))
    diagram.add("ctrl", PID(kp=20.0, ki=10.0, kd=2.0, tf=0.01))
    diagram.add("plant", MassSpringDamper(x0=0.0))
    diagram.connect("ref.y", "ctrl.r")
    diagram.connect("plant.x", "ctrl.y")
    diagram.connect("ctrl.u", "plant.f")
    return diagram


def test_schedule_reads_each_output_once_and_only_after_the_inputs_it_reads():
    actions = [(a.kind, a.component, tuple(a.variables)) for a in closed_loop().schedule()]
    assert actions == [("get", "ref", ("y",)), ("get", "plant", ("x",)), ("set", "ctrl", ("r", "y")),
                       ("get", "ctrl", ("u", "e")), ("set", "plant", ("f",)), ("get", "plant", ("a", "v"))]


def test_unneeded_state_outputs_are_read_with_their_component_after_its_inputs():
    """A controller's state outputs join its feedthrough read, so it is evaluated once per step."""
    diagram = closed_loop()
    diagram.add("observer", PID())
    diagram.connect("plant.v", "observer.y")
    actions = [(a.kind, a.component, tuple(a.variables)) for a in diagram.schedule()]
    gets = [a for a in actions if a[0] == "get"]
    assert sum(1 for a in gets if a[1] == "ctrl") == 1 and sum(1 for a in gets if a[1] == "observer") == 1
    assert actions.index(("set", "observer", ("y",))) < actions.index(("get", "observer", ("u", "e")))


def test_diagram_equals_a_hand_written_loop():
    result = closed_loop().run(0.0, 3.0, 1e-3)
    ref, ctrl, plant = SignalSource(shape="step", amplitude=1.0, t_start=1.0), PID(kp=20.0, ki=10.0, kd=2.0, tf=0.01), MassSpringDamper(x0=0.0)
    xs = []
    for k in range(3001):
        t = k * 1e-3
        ctrl.set_inputs(r=ref.output_values()["y"], y=plant.output_values()["x"])
        plant.set_input("f", ctrl.output_values()["u"])
        xs.append(plant.output_values()["x"])
        if k < 3000:
            for block in (ref, ctrl, plant):
                block.step(t, 1e-3)
    assert np.array_equal(result["plant.x"], np.array(xs))
    assert len(result["time"]) == 3001


def test_closed_loop_converges_to_the_continuous_system_as_the_step_shrinks():
    """PID + plant in continuous time: x'' = u - 0.4 x' - 4 x, u = kp e + ki I + kd (e - xd)/tf."""
    def rhs(t, s):
        x, v, integral, xd = s
        e = (1.0 if t >= 0.0 else 0.0) - x
        u = 20.0 * e + 10.0 * integral + 2.0 * (e - xd) / 0.01
        return [v, u - 0.4 * v - 4.0 * x, e, (e - xd) / 0.01]

    exact = solve_ivp(rhs, (0.0, 2.0), [0.0, 0.0, 0.0, 0.0], method="Radau", rtol=1e-10, atol=1e-12,
                      dense_output=True)
    errors = []
    for h in (4e-3, 2e-3, 1e-3):
        result = closed_loop(step_time=0.0).run(0.0, 2.0, h)
        errors.append(np.max(np.abs(result["plant.x"] - exact.sol(result["time"])[0])))
    assert errors[0] > errors[1] > errors[2]
    assert 1.6 < errors[0] / errors[1] < 2.5 and 1.6 < errors[1] / errors[2] < 2.5  # first order


def test_algebraic_loop_is_reported_by_name():
    diagram = BlockDiagram()
    diagram.add("a", PID())
    diagram.add("b", PID())
    diagram.connect("a.u", "b.y")
    diagram.connect("b.u", "a.y")
    with pytest.raises(AlgebraicLoopError, match=r"a\.u -> b\.u -> a\.u|b\.u -> a\.u -> b\.u"):
        diagram.run(0.0, 1.0, 0.1)


def test_bad_connections_are_refused():
    diagram = closed_loop()
    with pytest.raises(FtcFmuError, match="connected twice"):
        diagram.connect("ref.y", "plant.f")
    with pytest.raises(UnknownNameError, match="no output 'z'"):
        diagram.connect("plant.z", "ctrl.r")
    with pytest.raises(FtcFmuError, match="does not divide"):
        diagram.run(0.0, 1.0, 0.3)
