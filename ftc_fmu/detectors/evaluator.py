"""N-channel residual evaluator: alarms from residuals by threshold, CUSUM or EWMA, and isolation.

Made by :func:`residual_evaluator_block` (``ResidualEvaluator1`` ... ``ResidualEvaluator4`` are
predefined; FMUs ``residual_evaluator_1`` ... ``residual_evaluator_4``). Each channel ``i`` reads a
residual ``r_i`` (from an :class:`~ftc_fmu.detectors.observer.ObserverResidual` or any other
residual generator) and evaluates it, at every communication point ``t_k``, with its own method.

Normalisation. Every method works on the normalised residual ``z_k = r_k / scale_i`` (dimensionless;
``scale_i`` in the unit of ``r_i``, e.g. the residual's standard deviation without fault), so all
levels, drifts and limits below are in units of ``scale_i``.

Methods (``method_<i>``); the statistic ``s_k`` is output as ``statistic_i``, the level it is
compared with as ``limit_i``:

* ``threshold``: ``s_k = |z_k|``; a sample is *over* when ``s_k > on_level_i`` and *under* when
  ``s_k < off_level_i`` (hysteresis: ``off_level_i <= on_level_i``; between the two levels a sample
  is neither, and the alarm keeps its state).
* ``cusum`` (two-sided Page CUSUM): ``g+_k = max(0, g+_{k-1} + z_k - drift_i)``,
  ``g-_k = max(0, g-_{k-1} - z_k - drift_i)`` from ``g+ = g- = 0``; ``s_k = max(g+_k, g-_k)``, over
  when ``s_k > cusum_threshold_i``, under otherwise. ``cusum_reset_i = false`` (default): the sums
  keep accumulating, the alarm lasts while ``s_k`` stays over the threshold (after a long fault it
  takes about ``s / drift`` samples to clear). ``cusum_reset_i = true`` (alarm and restart): at every
  sample where the alarm is on (raised now or held) and ``s_k`` is over the threshold, both sums
  restart from 0 (the outputs show the value that crossed; the next sample starts from 0). A
  persisting change then crosses again every ``threshold / (|z| - drift)`` samples or so: with
  ``persistence_off_i`` longer than that the alarm stays on while the change lasts and clears
  ``persistence_off_i`` samples after it ends; with ``persistence_off_i = 1`` it is a train of
  one-sample alarms.
* ``ewma``: ``w_k = lambda_i z_k + (1 - lambda_i) w_{k-1}`` from ``w = 0``; ``s_k = |w_k|``, over
  when ``s_k > L_i sigma_i sqrt(lambda_i / (2 - lambda_i))`` (the asymptotic L-sigma limit of the
  EWMA of a white sequence of standard deviation ``ewma_sigma_i``, in units of ``scale_i``), under
  otherwise.

Persistence (every method): the alarm is raised at the ``N``-th consecutive *over* sample
(``N = persistence_on_i``) and cleared at the ``M``-th consecutive *under* sample
(``M = persistence_off_i``); ``N = M = 1`` gives the raw comparison. The counters restart when the
alarm changes.

Outputs at ``t_k`` read the residuals at ``t_k`` (direct feedthrough): ``alarm_i`` (Boolean),
``statistic_i``, ``limit_i``, ``g_pos_i`` and ``g_neg_i`` (the CUSUM sums; 0 for the other methods),
``any_alarm`` (Boolean) and ``isolated`` (Integer): the channel with the largest ``|z_k|`` among the
alarming channels (the lowest such index on a tie), 0 when no channel alarms.
"""

from __future__ import annotations

import functools
from typing import Any, Dict, List, Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.kernels import KernelBlock

#: The evaluation methods of a channel.
METHODS = ("threshold", "cusum", "ewma")
#: Largest channel count :func:`residual_evaluator_block` accepts (FMUs are shipped for 1 to 4).
MAX_CHANNELS = 16
#: Largest persistence count (samples).
MAX_PERSISTENCE = 1_000_000


def channel_parameters(i: int) -> Tuple[Parameter, ...]:
    """The parameters of channel ``i``."""
    return (
        Parameter(f"method_{i}", "threshold", "", f"channel {i}: evaluation method: 'threshold' (|z| with hysteresis), "
                  f"'cusum' (two-sided CUSUM of z) or 'ewma' (EWMA of z with L-sigma limits)", choices=METHODS),
        Parameter(f"scale_{i}", 1.0, "", f"channel {i}: normalisation, z = r_{i} / scale_{i} (unit of r_{i}; e.g. the "
                  f"residual's standard deviation without fault)", min=1e-300, max=1e300),
        Parameter(f"on_level_{i}", 1.0, "", f"channel {i}: threshold: a sample is over when |z| > on_level_{i}",
                  min=0.0, max=1e300),
        Parameter(f"off_level_{i}", 1.0, "", f"channel {i}: threshold: a sample is under when |z| < off_level_{i} "
                  f"(<= on_level_{i}: hysteresis)", min=0.0, max=1e300),
        Parameter(f"persistence_on_{i}", 1, "", f"channel {i}: the alarm is raised at the N-th consecutive over "
                  f"sample (N, every method)", min=1, max=MAX_PERSISTENCE, kind=int),
        Parameter(f"persistence_off_{i}", 1, "", f"channel {i}: the alarm is cleared at the M-th consecutive under "
                  f"sample (M, every method)", min=1, max=MAX_PERSISTENCE, kind=int),
        Parameter(f"cusum_drift_{i}", 0.5, "", f"channel {i}: CUSUM drift nu subtracted per sample (units of "
                  f"scale_{i}; about half the change to detect)", min=0.0, max=1e300),
        Parameter(f"cusum_threshold_{i}", 5.0, "", f"channel {i}: CUSUM alarm threshold h on max(g+, g-) (units of "
                  f"scale_{i})", min=0.0, max=1e300),
        Parameter(f"cusum_reset_{i}", False, "", f"channel {i}: CUSUM: restart g+ and g- from 0 at every sample over "
                  f"the threshold with the alarm on (true) or keep accumulating (false)"),
        Parameter(f"ewma_lambda_{i}", 0.2, "", f"channel {i}: EWMA smoothing factor lambda in (0, 1]",
                  min=1e-12, max=1.0),
        Parameter(f"ewma_limit_{i}", 3.0, "", f"channel {i}: EWMA limit L: alarm when |w| > L sigma sqrt(lambda / "
                  f"(2 - lambda))", min=0.0, max=1e300),
        Parameter(f"ewma_sigma_{i}", 1.0, "", f"channel {i}: EWMA: standard deviation sigma of z without fault "
                  f"(units of scale_{i})", min=1e-300, max=1e300),
    )


def channel_ports(i: int) -> Tuple[Tuple[Input, ...], Tuple[Output, ...]]:
    """The input and outputs of channel ``i``."""
    reads = (f"r_{i}",)
    inputs = (Input(f"r_{i}", 0.0, "", f"channel {i}: residual"),)
    outputs = (
        Output(f"alarm_{i}", "", f"channel {i}: alarm (after persistence)", depends_on=reads, kind=bool),
        Output(f"statistic_{i}", "", f"channel {i}: test statistic: |z| (threshold), max(g+, g-) (cusum), |w| (ewma)",
               depends_on=reads),
        Output(f"limit_{i}", "", f"channel {i}: the level the statistic is compared with: on_level (threshold), "
                                 f"cusum_threshold (cusum), L sigma sqrt(lambda / (2 - lambda)) (ewma)"),
        Output(f"g_pos_{i}", "", f"channel {i}: CUSUM sum g+ of positive changes (0 unless cusum)", depends_on=reads),
        Output(f"g_neg_{i}", "", f"channel {i}: CUSUM sum g- of negative changes (0 unless cusum)", depends_on=reads),
    )
    return inputs, outputs


def channel_states(i: int) -> Tuple[str, ...]:
    """The kernel states of channel ``i``: the alarm, both counters, the CUSUM sums and the EWMA."""
    return (f"alarm_state_{i}", f"count_over_{i}", f"count_under_{i}", f"g_pos_state_{i}", f"g_neg_state_{i}",
            f"ewma_state_{i}")


class ResidualEvaluator(KernelBlock):
    """N-channel residual evaluator (see :mod:`ftc_fmu.detectors.evaluator` for every formula).

    Subclasses with ``n_channels`` channels are made by :func:`residual_evaluator_block`.
    """

    n_channels = 0
    states = (State("channels", "", "per channel: the alarm, the over/under counters (samples), the CUSUM sums "
                                    "g+ and g- and the EWMA w (kernel states alarm_state_i, count_over_i, "
                                    "count_under_i, g_pos_state_i, g_neg_state_i, ewma_state_i)"),)
    default_experiment = Experiment(0.0, 10.0, 1e-3)

    def parameter(self, base: str, i: int) -> Any:
        """The value of parameter ``<base>_<i>``."""
        return getattr(self, f"{base}_{i}")

    def kernel_check(self, ops) -> None:
        for i in range(1, self.n_channels + 1):
            on, off = self.parameter("on_level", i), self.parameter("off_level", i)
            ops.require(off <= on, f"channel {i}: off_level_{i} = {{:g}} must not exceed on_level_{i} = {{:g}} "
                                   f"(hysteresis: clear below off_level, raise above on_level)", off, on)

    def kernel_init(self, ops) -> None:
        for i in range(1, self.n_channels + 1):
            setattr(self, f"alarm_state_{i}", False)
            setattr(self, f"count_over_{i}", 0)
            setattr(self, f"count_under_{i}", 0)
            setattr(self, f"g_pos_state_{i}", 0.0)
            setattr(self, f"g_neg_state_{i}", 0.0)
            setattr(self, f"ewma_state_{i}", 0.0)

    def ewma_limit(self, ops, i: int):
        """``L sigma sqrt(lambda / (2 - lambda))`` of channel ``i``."""
        lam = self.parameter("ewma_lambda", i)
        return self.parameter("ewma_limit", i) * self.parameter("ewma_sigma", i) * ops.sqrt(lam / (2.0 - lam))

    def evaluate(self, ops, i: int) -> Dict[str, Any]:
        """Channel ``i`` at the present sample, from its states at the previous one.

        Returns the normalised magnitude ``abs_z``, the statistic, its limit, the alarm and the
        channel's next states (``alarm``, ``count_over``, ``count_under``, ``g_pos``, ``g_neg``,
        ``ewma``: the values :meth:`kernel_advance` keeps).
        """
        method = self.parameter("method", i)
        z = getattr(self, f"r_{i}") / self.parameter("scale", i)
        abs_z = ops.abs(z)
        drift = self.parameter("cusum_drift", i)
        cusum, ewma = method == "cusum", method == "ewma"
        g_pos = ops.where(cusum, ops.max(0.0, getattr(self, f"g_pos_state_{i}") + z - drift), 0.0)
        g_neg = ops.where(cusum, ops.max(0.0, getattr(self, f"g_neg_state_{i}") - z - drift), 0.0)
        lam = self.parameter("ewma_lambda", i)
        w = ops.where(ewma, lam * z + (1.0 - lam) * getattr(self, f"ewma_state_{i}"), 0.0)
        statistic = ops.where(cusum, ops.max(g_pos, g_neg), ops.where(ewma, ops.abs(w), abs_z))
        limit = ops.where(cusum, self.parameter("cusum_threshold", i),
                          ops.where(ewma, self.ewma_limit(ops, i), self.parameter("on_level", i)))
        over = statistic > limit
        under = ops.where(ops.logical_or(cusum, ewma), ops.logical_not(over), abs_z < self.parameter("off_level", i))
        # persistence: N consecutive over samples raise the alarm, M consecutive under samples clear it
        was_alarm = getattr(self, f"alarm_state_{i}")
        count_over = ops.where(was_alarm, 0, ops.where(over, getattr(self, f"count_over_{i}") + 1, 0))
        count_under = ops.where(was_alarm, ops.where(under, getattr(self, f"count_under_{i}") + 1, 0), 0)
        alarm = ops.where(was_alarm, count_under < self.parameter("persistence_off", i),
                          count_over >= self.parameter("persistence_on", i))
        # reset: every detection (a sample over the threshold with the alarm on) restarts both sums
        restart = ops.logical_and(self.parameter("cusum_reset", i), ops.logical_and(alarm, over))
        return {"abs_z": abs_z, "statistic": statistic, "limit": limit, "alarm": alarm, "g_pos_out": g_pos,
                "g_neg_out": g_neg, "count_over": count_over, "count_under": count_under,
                "g_pos": ops.where(restart, 0.0, g_pos), "g_neg": ops.where(restart, 0.0, g_neg), "ewma": w}

    def kernel_outputs(self, ops) -> None:
        any_alarm = False
        isolated, largest = 0, -1.0
        for i in range(1, self.n_channels + 1):
            channel = self.evaluate(ops, i)
            setattr(self, f"alarm_{i}", channel["alarm"])
            setattr(self, f"statistic_{i}", channel["statistic"])
            setattr(self, f"limit_{i}", channel["limit"])
            setattr(self, f"g_pos_{i}", channel["g_pos_out"])
            setattr(self, f"g_neg_{i}", channel["g_neg_out"])
            larger = ops.logical_and(channel["alarm"], channel["abs_z"] > largest)
            isolated = ops.where(larger, i, isolated)
            largest = ops.where(larger, channel["abs_z"], largest)
            any_alarm = ops.logical_or(any_alarm, channel["alarm"])
        self.any_alarm = any_alarm
        self.isolated = isolated

    def kernel_advance(self, ops, t: float, h: float) -> None:
        for i in range(1, self.n_channels + 1):
            channel = self.evaluate(ops, i)
            setattr(self, f"alarm_state_{i}", channel["alarm"])
            setattr(self, f"count_over_{i}", channel["count_over"])
            setattr(self, f"count_under_{i}", channel["count_under"])
            setattr(self, f"g_pos_state_{i}", channel["g_pos"])
            setattr(self, f"g_neg_state_{i}", channel["g_neg"])
            setattr(self, f"ewma_state_{i}", channel["ewma"])


@functools.lru_cache(maxsize=None)
def residual_evaluator_block(n: int) -> type:
    """The residual evaluator class with ``n`` channels (1 <= n <= :data:`MAX_CHANNELS`); one class per n."""
    if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= MAX_CHANNELS:
        raise ValueError(f"channel count {n!r} is not an integer in [1, {MAX_CHANNELS}]")
    parameters: List[Parameter] = []
    inputs: List[Input] = []
    outputs: List[Output] = []
    states: List[str] = []
    for i in range(1, n + 1):
        parameters.extend(channel_parameters(i))
        channel_inputs, channel_outputs = channel_ports(i)
        inputs.extend(channel_inputs)
        outputs.extend(channel_outputs)
        states.extend(channel_states(i))
    every_residual = tuple(f"r_{i}" for i in range(1, n + 1))
    outputs.append(Output("any_alarm", "", "true while any channel alarms", depends_on=every_residual, kind=bool))
    outputs.append(Output("isolated", "", "isolation: the alarming channel with the largest normalised residual "
                                          "|r_i| / scale_i (lowest index on a tie), 0 when none alarms",
                          depends_on=every_residual, kind=int))
    plural = "s" if n > 1 else ""
    description = (f"Residual evaluator on {n} channel{plural}: per channel a threshold with hysteresis, a two-sided "
                   f"CUSUM or an EWMA of the normalised residual r_i / scale_i, with persistence (N samples to raise, "
                   f"M to clear); alarms, test statistics and isolation (the alarming channel with the largest "
                   f"normalised residual). The outputs read the residuals directly.")
    name = f"ResidualEvaluator{n}"
    namespace: Dict[str, Any] = {
        "__module__": __name__, "__qualname__": name, "__doc__": ResidualEvaluator.__doc__, "n_channels": n,
        "description": description, "parameters": tuple(parameters), "inputs": tuple(inputs),
        "outputs": tuple(outputs), "kernel_states": tuple(states)}
    return type(name, (ResidualEvaluator,), namespace)


ResidualEvaluator1 = residual_evaluator_block(1)
ResidualEvaluator2 = residual_evaluator_block(2)
ResidualEvaluator3 = residual_evaluator_block(3)
ResidualEvaluator4 = residual_evaluator_block(4)
