"""N-channel sensor fault block: ``y_i = kappa_i(t) u_i + b_i(t) + n_i`` on the plant -> controller line.

Made by :func:`sensor_fault_block` (``SensorFault1`` ... ``SensorFault4`` are predefined). See
:mod:`ftc_fmu.faults` for the kinds, their formulas and parameter names. The four velocity-sensor
fault kinds of ``sensor_fault_mimo.md`` §4 (bias, drift, loss of accuracy, loss of effectiveness),
their stacking and its noise streams are reproduced exactly as that spec defines them.

Randomness: channel ``i`` owns two generators. Its measurement noise (present at all times, not a
fault) comes from ``numpy.random.default_rng(seed + i - 1)``, one standard normal ``z_k`` per
communication point (``z_0`` at initialization, ``z_{k+1}`` at the end of each step): the sensor
spec's ``noise_seed = 2015 + channel index``, so ``seed = 2015`` reproduces its streams whatever
faults are configured. Everything random in the fault itself comes from
``numpy.random.default_rng([seed, i])``: at initialization ``w_0`` (a ``noise`` kind), the onset
uniform (activation 'probability') or the first interval's uniform (exponential 'intermittent'),
the first uniform of a random loss of accuracy; at the end of every step ``w_{k+1}``, the Markov
uniform (activation 'markov') or, when an exponential 'intermittent' interval ends, the next
interval's uniform, the next loss-of-accuracy uniform. A channel's numbers therefore do not depend on the other channels' settings, and its
measurement noise not on its own fault.
"""

from __future__ import annotations

import functools
from typing import Tuple

from ..core import Experiment, Input, Output, Parameter, State
from .channels import FaultBlock, activation_parameters, channel_block_class, trigger_names
from .effects import SENSOR_EFFECTS, SENSOR_FORMAT, loss_of_accuracy_square
from .profiles import profile_fields, profile_parameters, profile_value


def sensor_channel_parameters(i: int) -> Tuple[Parameter, ...]:
    """Every parameter of sensor channel ``i``."""
    return (
        Parameter(f"effect_{i}", "none", "",
                  f"channel {i}: fault kinds joined by '+' in the order bias, drift, loss_of_accuracy, "
                  f"loss_of_effectiveness, noise; or freeze, none", choices=SENSOR_EFFECTS, format=SENSOR_FORMAT),
        *activation_parameters(i),
        *profile_parameters("bias", i, "bias b(t) of bias", "", offset=0.0),
        Parameter(f"drift_rate_{i}", 0.0, "1/s", f"channel {i}: drift slope lambda, b = lambda (t - t_ref) "
                  f"(signal units per second)", min=-1e12, max=1e12),
        Parameter(f"drift_origin_{i}", "onset", "",
                  f"channel {i}: drift time origin t_ref: 'onset' t_ref = fault onset t_F (a ramp from 0); "
                  f"'absolute' t_ref = drift_t_ref (sensor_fault_mimo literal b = lambda t: drift_t_ref = 0)",
                  choices=("onset", "absolute")),
        Parameter(f"drift_t_ref_{i}", 0.0, "s", f"channel {i}: drift time origin when drift_origin is 'absolute'",
                  min=-1e12, max=1e12),
        Parameter(f"loa_shape_{i}", "square", "",
                  f"channel {i}: loss of accuracy: 'square' b = s A sq(t - t_F; f), +A first; 'random' b ~ U(-A, A) "
                  f"drawn every step", choices=("square", "random")),
        Parameter(f"loa_amplitude_{i}", 0.0, "", f"channel {i}: loss of accuracy bound A = b0 (>= 0)", min=0.0, max=1e12),
        Parameter(f"loa_frequency_{i}", 0.0, "Hz", f"channel {i}: loss of accuracy square-wave frequency f",
                  min=0.0, max=1e9),
        Parameter(f"loa_initial_sign_{i}", 1, "", f"channel {i}: loss of accuracy sign s of the first half period",
                  choices=(1, -1)),
        *profile_parameters("kappa", i, "effectiveness kappa(t) of loss_of_effectiveness (in [0, 1])", "",
                            offset=1.0, offset_range=(0.0, 1.0), amplitude_range=(-1.0, 1.0)),
        Parameter(f"meas_noise_mean_{i}", 0.0, "", f"channel {i}: mean of the measurement noise (always present, "
                  f"not a fault)", min=-1e12, max=1e12),
        Parameter(f"meas_noise_std_{i}", 0.0, "", f"channel {i}: standard deviation of the measurement noise (>= 0)",
                  min=0.0, max=1e12),
        Parameter(f"noise_mean_{i}", 0.0, "", f"channel {i}: mean of the extra noise of the noise fault", min=-1e12, max=1e12),
        Parameter(f"noise_std_{i}", 0.0, "", f"channel {i}: standard deviation of the noise fault (>= 0)",
                  min=0.0, max=1e12),
    )


def sensor_channel_states(i: int) -> Tuple[str, ...]:
    """The kernel states of sensor channel ``i`` besides the activation's."""
    return (f"z_{i}", f"w_{i}", f"loa_uniform_{i}", f"latched_{i}", f"latch_{i}", f"has_last_healthy_{i}",
            f"last_healthy_{i}")


class SensorFault(FaultBlock):
    """N-channel sensor fault: ``y_i`` is the measurement of ``u_i`` with channel ``i``'s fault.

    While channel ``i`` is active (``freeze`` aside)::

        kappa = kappa(t)                      (loss_of_effectiveness; else 1)
        b     = b_bias(t) + b_drift + b_loa    (the additive kinds present)
        y     = kappa u + b + n,   f = (kappa - 1) u + b

    with ``n`` the measurement noise plus the noise fault. Inactive: ``y = u + n_meas``, ``f = 0``.
    ``freeze`` outputs the last healthy measurement (the one of the last communication point before
    the onset; the current healthy one if the fault is active from the first point).

    Outputs per channel: ``y_i`` and ``f_i`` (direct feedthrough of ``u_i``; ``y = u + f + noise``),
    ``active_i``, ``mode_i``, ``kappa_i``, ``bias_i`` (the total additive b) and ``noise_i``.
    """

    effect_format = SENSOR_FORMAT
    effect_names = SENSOR_EFFECTS
    states = (State("noise_rngs", "", "measurement-noise generators, channel i: default_rng(seed + i - 1)"),
              State("fault_rngs", "", "fault generators, channel i: default_rng([seed, i])"),
              State("channels", "", "per channel: noise samples, Markov mode, freeze latch, onset, last healthy value"))
    default_experiment = Experiment(0.0, 10.0, 1e-3)
    channel_kernels = {"kernel_check": (None, (("check_channel",),)),
                       "kernel_init": (None, (("seed_channel",), ("init_channel",))),
                       "kernel_outputs": (None, (("outputs_channel",),)),
                       "kernel_advance": (None, (("advance_channel",),))}

    def check_channel(self, ops, i: int) -> None:
        """The relations between the parameters of channel ``i``."""
        self.check_activation(ops, i)
        self.profile_check(ops, i, "kappa", "effectiveness", self.has_stage(ops, i, "loss_of_effectiveness"),
                           0.0, 1.0)

    def seed_channel(self, ops, i: int) -> None:
        """Channel ``i``'s two generators from ``seed``."""
        setattr(self, f"noise_rng_{i}", ops.default_rng(self.seed + i - 1))
        setattr(self, f"fault_rng_{i}", ops.default_rng(self.seed, i))

    def init_channel(self, ops, i: int) -> None:
        """Channel ``i``'s initial state and initialization draws (after every channel's seeding)."""
        rng = getattr(self, f"fault_rng_{i}")
        self.init_activation(ops, i)
        setattr(self, f"latched_{i}", False)
        setattr(self, f"latch_{i}", 0.0)
        setattr(self, f"has_last_healthy_{i}", False)
        setattr(self, f"last_healthy_{i}", 0.0)
        setattr(self, f"z_{i}", ops.standard_normal(getattr(self, f"noise_rng_{i}")))
        setattr(self, f"w_{i}", ops.cond(self.has_stage(ops, i, "noise"), lambda: ops.standard_normal(rng),
                                         lambda: 0.0))
        self.draw_onset(ops, i, rng)
        random_loa = ops.logical_and(self.has_stage(ops, i, "loss_of_accuracy"),
                                     self.channel_parameter("loa_shape", i) == "random")
        setattr(self, f"loa_uniform_{i}", ops.cond(random_loa, lambda: ops.random(rng), lambda: 0.5))

    def faulty_terms(self, ops, i: int, t):
        """``(kappa, b)`` of an active, non-frozen channel ``i`` at time ``t``."""
        p = lambda name: self.channel_parameter(name, i)  # noqa: E731
        kappa = ops.cond(self.has_stage(ops, i, "loss_of_effectiveness"),
                         lambda: profile_value(ops, *profile_fields(self, "kappa", i), t), lambda: 1.0)
        b = 0.0
        biased = self.has_stage(ops, i, "bias")
        b = ops.where(biased, b + ops.cond(biased, lambda: profile_value(ops, *profile_fields(self, "bias", i), t),
                                           lambda: 0.0), b)
        t_fault = self.episode_onset(ops, i, t, True)
        origin = ops.where(p("drift_origin") == "onset", t_fault, p("drift_t_ref"))
        b = ops.where(self.has_stage(ops, i, "drift"), b + p("drift_rate") * (t - origin), b)
        loa = self.has_stage(ops, i, "loss_of_accuracy")
        square = p("loa_shape") == "square"
        term = ops.cond(loa, lambda: ops.cond(
            square, lambda: loss_of_accuracy_square(ops, t, t_fault, p("loa_amplitude"), p("loa_frequency"),
                                                    p("loa_initial_sign")),
            lambda: p("loa_amplitude") * (2.0 * getattr(self, f"loa_uniform_{i}") - 1.0)), lambda: 0.0)
        b = ops.where(loa, b + term, b)
        return kappa, b

    def channel_output(self, ops, i: int, u, t, active):
        """``(y, f, kappa, b, noise)`` of channel ``i`` for the true value ``u`` at time ``t``."""
        p = lambda name: self.channel_parameter(name, i)  # noqa: E731
        meas_noise = p("meas_noise_mean") + p("meas_noise_std") * getattr(self, f"z_{i}")

        def frozen():
            y = ops.where(getattr(self, f"latched_{i}"), getattr(self, f"latch_{i}"),
                          ops.where(getattr(self, f"has_last_healthy_{i}"), getattr(self, f"last_healthy_{i}"),
                                    u + meas_noise))
            return y, y - u, 1.0, 0.0, 0.0

        def faulty():
            kappa, b = self.faulty_terms(ops, i, t)
            noise = ops.where(self.has_stage(ops, i, "noise"),
                              meas_noise + (p("noise_mean") + p("noise_std") * getattr(self, f"w_{i}")), meas_noise)
            return kappa * u + b + noise, (kappa - 1.0) * u + b, kappa, b, noise

        return ops.cond(active, lambda: ops.cond(self.has_stage(ops, i, "freeze"), frozen, faulty),
                        lambda: (u + meas_noise, 0.0, 1.0, 0.0, meas_noise))

    def outputs_channel(self, ops, i: int) -> None:
        """Channel ``i``'s outputs at ``self.time``."""
        t = self.time
        active = self.activation_active(ops, i, t)
        y, f, kappa, b, noise = self.channel_output(ops, i, getattr(self, f"u_{i}"), t, active)
        setattr(self, f"y_{i}", y)
        setattr(self, f"f_{i}", f)
        setattr(self, f"active_{i}", active)
        setattr(self, f"mode_{i}", self.mode_output(ops, i, active))
        setattr(self, f"kappa_{i}", kappa)
        setattr(self, f"bias_{i}", b)
        setattr(self, f"noise_{i}", noise)

    def advance_channel(self, ops, i: int, t, h) -> None:
        """Channel ``i``'s state from ``t`` to ``t + h`` (s)."""
        rng = getattr(self, f"fault_rng_{i}")
        u = getattr(self, f"u_{i}")
        freeze = self.has_stage(ops, i, "freeze")
        active = self.activation_active(ops, i, t)
        latched = getattr(self, f"latched_{i}")
        latch = ops.cond(ops.logical_and(ops.logical_and(freeze, active), ops.logical_not(latched)),
                         lambda: self.channel_output(ops, i, u, t, True)[0], lambda: getattr(self, f"latch_{i}"))
        healthy = ops.logical_and(freeze, ops.logical_not(active))
        measured = u + self.channel_parameter("meas_noise_mean", i) + self.channel_parameter("meas_noise_std", i) * \
            getattr(self, f"z_{i}")
        setattr(self, f"latch_{i}", latch)
        setattr(self, f"latched_{i}", ops.where(freeze, active, latched))
        setattr(self, f"last_healthy_{i}", ops.where(healthy, measured, getattr(self, f"last_healthy_{i}")))
        setattr(self, f"has_last_healthy_{i}", ops.logical_or(healthy, getattr(self, f"has_last_healthy_{i}")))
        setattr(self, f"z_{i}", ops.standard_normal(getattr(self, f"noise_rng_{i}")))
        setattr(self, f"w_{i}", ops.cond(self.has_stage(ops, i, "noise"), lambda: ops.standard_normal(rng),
                                         lambda: getattr(self, f"w_{i}")))
        self.advance_activation(ops, i, rng, t, h)
        random_loa = ops.logical_and(self.has_stage(ops, i, "loss_of_accuracy"),
                                     self.channel_parameter("loa_shape", i) == "random")
        setattr(self, f"loa_uniform_{i}", ops.cond(random_loa, lambda: ops.random(rng),
                                                   lambda: getattr(self, f"loa_uniform_{i}")))


def _sensor_channel_ports(i: int):
    """Inputs and outputs of sensor channel ``i``."""
    inputs = (Input(f"u_{i}", 0.0, "", f"channel {i}: true value (from the plant)"),)
    triggers = trigger_names(i)
    outputs = (
        Output(f"y_{i}", "", f"channel {i}: measured value (to the controller)", depends_on=(f"u_{i}", *triggers)),
        Output(f"f_{i}", "", f"channel {i}: equivalent sensor fault (kappa - 1) u + b, noise excluded "
                             f"(y = u + f + noise)", depends_on=(f"u_{i}", *triggers)),
        Output(f"active_{i}", "", f"channel {i}: ground truth, true while the fault acts", depends_on=triggers,
               kind=bool),
        Output(f"mode_{i}", "", f"channel {i}: Markov mode (1 = healthy) if the channel runs a chain, "
                                f"else 1 while active and 0 otherwise", depends_on=triggers, kind=int),
        Output(f"kappa_{i}", "", f"channel {i}: effectiveness applied", depends_on=triggers),
        Output(f"bias_{i}", "", f"channel {i}: total additive fault b applied (bias + drift + loss of accuracy)",
               depends_on=triggers),
        Output(f"noise_{i}", "", f"channel {i}: noise added (measurement noise + noise fault)", depends_on=triggers),
    )
    return inputs, outputs


@functools.lru_cache(maxsize=None)
def sensor_fault_block(n: int) -> type:
    """The sensor fault block class with ``n`` channels (1 <= n <= MAX_CHANNELS); one class per n."""
    seed = Parameter("seed", 0, "", "seed: channel i's measurement noise from default_rng(seed + i - 1), "
                     "its fault's draws from default_rng([seed, i])", min=0, max=2**31 - 1, kind=int)
    description = (f"Sensor fault injection on {n} channel{'s' if n > 1 else ''}: bias, drift, loss of accuracy, "
                   f"loss of effectiveness, noise (stackable) and freeze, each with its own activation (always, "
                   f"time window, Markov chain, probability per hour, trigger condition or intermittent), seeded "
                   f"measurement noise and ground-truth labels. y_i reads u_i directly.")
    return channel_block_class(SensorFault, n, __name__, sensor_channel_parameters, _sensor_channel_ports,
                               sensor_channel_states, seed, description, rngs=("noise_rng_{i}", "fault_rng_{i}"))


SensorFault1 = sensor_fault_block(1)
SensorFault2 = sensor_fault_block(2)
SensorFault3 = sensor_fault_block(3)
SensorFault4 = sensor_fault_block(4)
