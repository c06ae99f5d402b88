"""A signal source: constant, step, sine, ramp or a piecewise-linear table, chosen by parameters."""

from __future__ import annotations

from ..core import Experiment, Output, Parameter, State
from ..core.formats import NumberRows
from ..core.kernels import KernelBlock

SHAPES = ("constant", "step", "sine", "ramp", "table", "noise")


def _check_table(ops, points) -> None:
    """Points ``'time value'``: two numbers each, times strictly increasing (a kernel)."""
    ops.require(points.columns == 2, "(two numbers 'time value' per point; points have {:g})", points.columns)

    def first_decrease(j, bad):
        late = ops.logical_and(bad < 0.0, points.cell(j + 1, 0) <= points.cell(j, 0))
        return (ops.where(late, j + 1, bad),)

    (bad,) = ops.fold(points.rows - 1, first_decrease, (-1,))
    ops.require(bad < 0.0, "(times increasing strictly): point {:g} at {:g} s is not after {:g} s",
                bad + 1, points.cell(bad, 0), points.cell(bad - 1, 0))


#: The table format: up to 1000 points 'time value; time value; ...'.
TABLE_FORMAT = NumberRows("points 'time value; time value; ...'", max_rows=1000, max_columns=2,
                          max_length=40000, check=_check_table)


def interpolate(ops, points, t):
    """Linear interpolation of the points at ``t`` (s), held constant before the first and after the last."""
    n = points.rows

    def last_before(j, last):
        return (ops.where(points.cell(j, 0) <= t, j, last),)

    (last,) = ops.fold(n, last_before, (-1,))

    def segment():
        t0, v0 = points.cell(last, 0), points.cell(last, 1)
        t1, v1 = points.cell(last + 1, 0), points.cell(last + 1, 1)
        return v0 + (v1 - v0) * (t - t0) / (t1 - t0)

    return ops.cond(last < 0.0, lambda: points.cell(0, 1),
                    lambda: ops.cond(last >= n - 1, lambda: points.cell(n - 1, 1), segment))


class SignalSource(KernelBlock):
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
        Parameter("table", "0 0; 1 1", "", "piecewise-linear points 'time value; time value; ...' (s, output units)",
                  format=TABLE_FORMAT),
        Parameter("seed", 0, "", "seed of the noise generator", min=0, max=2**31 - 1, kind=int),
    )
    states = (State("rng", "", "numpy PCG64 generator of the noise shape"),
              State("noise_sample", "", "the current standard-normal noise draw"))
    outputs = (Output("y", "", "the signal value"),)
    default_experiment = Experiment(0.0, 10.0, 1e-2)
    kernel_states = ("noise_sample",)
    kernel_rngs = ("rng",)

    def kernel_init(self, ops) -> None:
        self.rng = ops.default_rng(self.seed)
        self.noise_sample = ops.standard_normal(self.rng)

    def kernel_advance(self, ops, t: float, h: float) -> None:
        self.noise_sample = ops.cond(self.shape == "noise", lambda: ops.standard_normal(self.rng),
                                     lambda: self.noise_sample)

    def value_at(self, ops, t: float) -> float:
        """The signal value at time ``t`` (s)."""
        shape, offset = self.shape, self.offset

        def tau():
            return ops.max(t - self.t_start, 0.0)

        def table():
            return offset + interpolate(ops, ops.numbers(self.table), t)

        def noise():
            return ops.cond(shape == "noise", lambda: offset + self.amplitude * self.noise_sample, table)

        def ramp():
            return ops.cond(shape == "ramp", lambda: offset + self.slope * tau(), noise)

        def sine():
            return ops.cond(shape == "sine",
                            lambda: offset + self.amplitude * ops.sin(self.omega * tau() + self.phase), ramp)

        def step():
            return ops.cond(shape == "step", lambda: offset + ops.where(t >= self.t_start, self.amplitude, 0.0),
                            sine)

        return ops.cond(shape == "constant", lambda: offset, step)

    def kernel_outputs(self, ops) -> None:
        self.y = self.value_at(ops, self.time)
