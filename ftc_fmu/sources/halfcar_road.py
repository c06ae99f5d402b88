"""Road profile under the front and rear tyres of a half car (spec ``halfcar_suspension.md`` 3 and 6.2).

The rear tyre sees the front profile delayed by ``tau = wheelbase / speed``:
``z0_r(t) = z0_f(t - tau)`` for ``t >= tau`` and 0 before.

Road cases (parameter ``road_case``):

* 0, flat: ``z0 = 0``.
* 1, single bump (S1): ``z0_f = (h/2) (1 - cos(2 pi V (t - t0) / L))`` for ``t0 <= t <= t0 + L/V``,
  else 0, with its exact rate.
* 2, three-tone road (S2): ``z0_f = sum_i amp_i sin(omega_i t)`` for ``t >= 0``, with its exact rate.
* 3, random road (optional, not used for acceptance): the ISO-8608-style filtered white noise
  ``dz0 = -alpha z0 + sigma w(t)`` with ``alpha = 2 pi n_c V`` and ``sigma = 2 pi n0 sqrt(G0 V)``,
  sampled exactly on the communication grid (AR(1): ``z_{k+1} = e^{-alpha h} z_k + sigma
  sqrt((1 - e^{-2 alpha h}) / (2 alpha)) n_k``, ``n_k ~ N(0, 1)`` from ``default_rng(seed)``, one draw
  per step). Its rate output is the drift ``-alpha z0`` (the white-noise part has no finite value).
  The rear tyre reads the front samples through a delay buffer, interpolated linearly.

Road cases 0 to 2 are kernels (``ftc_fmu.core.kernels``); the random road runs in Python only (the
native FMU refuses it): its delay buffer holds ``wheelbase / (speed h)`` samples, a number known only
at run time, and kernel states are scalars.
"""

from __future__ import annotations

import bisect
import math
from typing import Any, List, Tuple

from ..core import Experiment, Output, Parameter, State, make_rng
from ..core.kernels import KernelBlock
from ..core.ops import FLOAT_OPS

ROAD_CASES = (0, 1, 2, 3)


class HalfCarRoad(KernelBlock):
    """Road heights and rates under the front and rear tyres as functions of time (state outputs)."""

    description = ("Half-car road source: road height and rate under the front tyre and, delayed by "
                   "wheelbase/speed, under the rear tyre. road_case 0 flat, 1 single bump (S1), 2 three-tone "
                   "road (S2), 3 seeded ISO-8608-style random road.")
    parameters = (
        Parameter("road_case", 1, "", "0 flat, 1 single bump S1, 2 three-tone road S2, 3 random road",
                  kind=int, choices=ROAD_CASES),
        Parameter("bump_height", 0.1, "m", "bump height h (S1)", min=-1.0, max=1.0),
        Parameter("bump_length", 5.0, "m", "bump length L (S1)", min=1e-3, max=1e3),
        Parameter("speed", 12.5, "m/s", "vehicle speed V", min=1e-3, max=200.0),
        Parameter("bump_start", 0.0, "s", "time t0 the front tyre reaches the bump (S1)", min=0.0, max=1e6),
        Parameter("wheelbase", 2.8, "m", "distance a + b between the axles (rear delay wheelbase/speed)",
                  min=0.0, max=50.0),
        Parameter("amp1", 0.0254, "m", "amplitude of the first sine (S2)", min=-1.0, max=1.0),
        Parameter("amp2", 0.005, "m", "amplitude of the second sine (S2)", min=-1.0, max=1.0),
        Parameter("amp3", 0.001, "m", "amplitude of the third sine (S2)", min=-1.0, max=1.0),
        Parameter("omega1", 2.0 * math.pi, "rad/s", "angular frequency of the first sine (S2)", min=0.0, max=1e4),
        Parameter("omega2", 10.5 * math.pi, "rad/s", "angular frequency of the second sine (S2)", min=0.0, max=1e4),
        Parameter("omega3", 21.5 * math.pi, "rad/s", "angular frequency of the third sine (S2)", min=0.0, max=1e4),
        Parameter("rough_g0", 256e-6, "m3", "road roughness G0 (random road)", min=0.0, max=1.0),
        Parameter("rough_n0", 0.1, "1/m", "reference spatial frequency n0 (random road)", min=1e-6, max=100.0),
        Parameter("rough_nc", 0.011, "1/m", "cut-off spatial frequency n_c (random road)", min=1e-6, max=100.0),
        Parameter("seed", 0, "", "seed of the random-road generator", min=0, max=2**31 - 1, kind=int),
    )
    outputs = (
        Output("z0_f", "m", "road height under the front tyre"),
        Output("z0_r", "m", "road height under the rear tyre (front delayed by wheelbase/speed)"),
        Output("dz0_f", "m/s", "rate of the road height under the front tyre"),
        Output("dz0_r", "m/s", "rate of the road height under the rear tyre"),
    )
    states = (
        State("rng", "", "numpy PCG64 generator of the random road (one standard-normal draw per step)"),
        State("random_height", "m", "current front height of the random road"),
        State("history_times", "s", "times of the buffered random-road samples (rear delay)"),
        State("history_heights", "m", "buffered front heights of the random road (rear delay)"),
    )
    kernel_states = ("delay",)
    native_options = {"road_case": ((0, 1, 2), "the random road's rear delay buffer runs in the Python FMU only")}
    default_experiment = Experiment(0.0, 5.0, 1e-3)

    def initialize(self) -> None:
        super().initialize()
        self.rng = make_rng(self.seed, self.name)
        self.random_height = 0.0
        self.history_times: List[float] = [self.time]
        self.history_heights: List[float] = [0.0]
        self.start_time = self.time

    # ------------------------------------------------------------------ analytic profiles (kernels)
    def kernel_init(self, ops) -> None:
        self.delay = self.wheelbase / self.speed

    def front_profile(self, ops: Any, t: float) -> Tuple[float, float]:
        """Front road height (m) and rate (m/s) at time ``t`` (s) for the analytic road cases 0 to 2."""
        case = self.road_case

        def bump() -> Tuple[float, float]:
            start = self.bump_start
            duration = self.bump_length / self.speed

            def on_bump() -> Tuple[float, float]:
                omega = 2.0 * math.pi * self.speed / self.bump_length
                phase = omega * (t - start)
                half = 0.5 * self.bump_height
                return half * (1.0 - ops.cos(phase)), half * omega * ops.sin(phase)

            return ops.cond(ops.logical_and(start <= t, t <= start + duration), on_bump, lambda: (0.0, 0.0))

        def three_tone() -> Tuple[float, float]:
            w1, w2, w3 = self.omega1, self.omega2, self.omega3
            height = (self.amp1 * ops.sin(w1 * t) + self.amp2 * ops.sin(w2 * t)
                      + self.amp3 * ops.sin(w3 * t))
            rate = (self.amp1 * w1 * ops.cos(w1 * t) + self.amp2 * w2 * ops.cos(w2 * t)
                    + self.amp3 * w3 * ops.cos(w3 * t))
            return height, rate

        def after_start() -> Tuple[float, float]:
            return ops.cond(t < 0.0, lambda: (0.0, 0.0), three_tone)

        return ops.cond(case == 1, bump, lambda: ops.cond(case == 2, after_start, lambda: (0.0, 0.0)))

    def kernel_outputs(self, ops) -> None:
        t = self.time
        self.z0_f, self.dz0_f = self.front_profile(ops, t)
        self.z0_r, self.dz0_r = ops.cond(t >= self.delay, lambda: self.front_profile(ops, t - self.delay),
                                         lambda: (0.0, 0.0))

    # ------------------------------------------------------------------ random road
    def _random_coefficients(self) -> Tuple[float, float]:
        alpha = 2.0 * math.pi * self.rough_nc * self.speed
        sigma = 2.0 * math.pi * self.rough_n0 * math.sqrt(self.rough_g0 * self.speed)
        return alpha, sigma

    def _random_height_at(self, t: float) -> float:
        """Front random-road height at ``t`` (s) from the buffer, linear between samples; 0 before the start."""
        times, heights = self.history_times, self.history_heights
        if t < times[0]:
            return 0.0
        i = bisect.bisect_right(times, t)
        if i >= len(times):
            return heights[-1]
        t0, t1 = times[i - 1], times[i]
        return heights[i - 1] + (heights[i] - heights[i - 1]) * (t - t0) / (t1 - t0)

    # ------------------------------------------------------------------ block interface
    def update_outputs(self) -> None:
        if self.road_case != 3:
            self.compiled_outputs()
            return
        t = self.time
        alpha, _ = self._random_coefficients()
        self.z0_f = self.random_height
        self.dz0_f = -alpha * self.z0_f
        rear_time = t - self.delay
        self.z0_r = self._random_height_at(rear_time) if rear_time >= self.start_time else 0.0
        self.dz0_r = -alpha * self.z0_r

    def advance(self, t: float, h: float) -> None:
        if self.road_case != 3:
            return
        alpha, sigma = self._random_coefficients()
        decay = FLOAT_OPS.exp(-alpha * h)  # the portable exp, as the kernels' (ftc_fmu.core.libm)
        spread = sigma * math.sqrt((1.0 - decay * decay) / (2.0 * alpha))
        self.random_height = decay * self.random_height + spread * FLOAT_OPS.standard_normal(self.rng)
        self.history_times.append(t + h)
        self.history_heights.append(self.random_height)
        # Keep only what the rear delay can still read (two samples of margin).
        oldest_needed = t + h - self.delay - 2.0 * h
        drop = bisect.bisect_right(self.history_times, oldest_needed) - 1
        if drop > 0:
            del self.history_times[:drop]
            del self.history_heights[:drop]
