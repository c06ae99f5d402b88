"""A signal source: constant, step, sine, ramp or a piecewise-linear table, chosen by parameters."""

from __future__ import annotations

import math
from typing import Any, List, Tuple

import numpy as np

from ..core import Block, Experiment, Output, Parameter, State, make_rng
from ..core.errors import ParameterError

SHAPES = ("constant", "step", "sine", "ramp", "table", "noise")


def parse_table(text: str, owner: str = "SignalSource") -> Tuple[np.ndarray, np.ndarray]:
    """Parse ``"t0 v0; t1 v1; ..."`` (commas or spaces inside a point) into time and value arrays.

    Times must be finite and strictly increasing; at least one point is needed.
    """
    times: List[float] = []
    values: List[float] = []
    for index, chunk in enumerate(c for c in text.split(";") if c.strip()):
        fields = chunk.replace(",", " ").split()
        try:
            if len(fields) != 2:
                raise ValueError
            t, v = float(fields[0]), float(fields[1])
            if not (math.isfinite(t) and math.isfinite(v)):
                raise ValueError
        except ValueError:
            raise ParameterError(
                f"parameter {owner}.table point {index + 1} {chunk.strip()!r} is not allowed: expected "
                f"two finite numbers 'time value', points separated by ';'") from None
        if times and t <= times[-1]:
            raise ParameterError(
                f"parameter {owner}.table point {index + 1}: time {t:g} s is not after {times[-1]:g} s; "
                f"times must increase strictly")
        times.append(t)
        values.append(v)
    if not times:
        raise ParameterError(f"parameter {owner}.table is empty: expected points 'time value; time value; ...'")
    return np.array(times), np.array(values)


class SignalSource(Block):
    """A time signal ``y(t) = offset + shape(t)``.

    Shapes (parameter ``shape``):

    * ``constant``: ``y = offset``
    * ``step``: ``offset`` before ``t_start``, ``offset + amplitude`` from ``t_start`` on
    * ``sine``: ``offset + amplitude sin(omega (t - t_start) + phase)`` (from ``t_start``; before
      it, the value at ``t_start``)
    * ``ramp``: ``offset + slope max(0, t - t_start)``
    * ``table``: ``offset +`` linear interpolation of ``table`` (held constant outside it)
    * ``noise``: ``offset + amplitude n_k`` with ``n_k ~ N(0, 1)`` from ``default_rng(seed)``,
      one draw per communication step, held over the step (band-limited white noise)
    """

    description = ("Signal source: constant, step, sine, ramp or piecewise-linear table selected by "
                   "the 'shape' parameter. Its output is a state output (a function of time only).")
    parameters = (
        Parameter("shape", "constant", "", "signal shape", choices=SHAPES),
        Parameter("offset", 0.0, "", "value added to every shape", min=-1e12, max=1e12, tunable=True),
        Parameter("amplitude", 1.0, "", "step height or sine amplitude", min=-1e12, max=1e12, tunable=True),
        Parameter("omega", 1.0, "rad/s", "sine angular frequency", min=0.0, max=1e9, tunable=True),
        Parameter("phase", 0.0, "rad", "sine phase", min=-1e3, max=1e3, tunable=True),
        Parameter("slope", 1.0, "1/s", "ramp slope (output units per second)", min=-1e12, max=1e12, tunable=True),
        Parameter("t_start", 0.0, "s", "time the step, sine or ramp starts", min=-1e12, max=1e12, tunable=True),
        Parameter("table", "0 0; 1 1", "", "piecewise-linear points 'time value; time value; ...' (s, output units)"),
        Parameter("seed", 0, "", "seed of the noise generator", min=0, max=2**31 - 1, kind=int),
    )
    states = (State("rng", "", "numpy PCG64 generator of the noise shape"),
              State("noise_sample", "", "the current standard-normal noise draw"))
    outputs = (Output("y", "", "the signal value"),)
    default_experiment = Experiment(0.0, 10.0, 1e-2)

    def set_parameter(self, name: str, value: Any) -> None:
        super().set_parameter(name, value)
        if name == "table":
            self._table = parse_table(self.table, self.name)

    def initialize(self) -> None:
        self._table = parse_table(self.table, self.name)
        self.rng = make_rng(self.seed, self.name)
        self.noise_sample = float(self.rng.standard_normal())

    def advance(self, t: float, h: float) -> None:
        if self.shape == "noise":
            self.noise_sample = float(self.rng.standard_normal())

    def value_at(self, t: float) -> float:
        """The signal value at time ``t`` (s)."""
        shape = self.shape
        if shape == "constant":
            return self.offset
        if shape == "step":
            return self.offset + (self.amplitude if t >= self.t_start else 0.0)
        if shape == "sine":
            return self.offset + self.amplitude * math.sin(self.omega * max(t - self.t_start, 0.0) + self.phase)
        if shape == "ramp":
            return self.offset + self.slope * max(t - self.t_start, 0.0)
        if shape == "noise":
            return self.offset + self.amplitude * self.noise_sample
        times, values = self._table
        return self.offset + float(np.interp(t, times, values))

    def update_outputs(self) -> None:
        self.y = self.value_at(self.time)
