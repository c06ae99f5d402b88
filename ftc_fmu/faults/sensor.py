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
uniform (activation 'probability'), the first uniform of a random loss of accuracy; at the end of
every step ``w_{k+1}``, the Markov uniform (activation 'markov'), the next loss-of-accuracy
uniform. A channel's numbers therefore do not depend on the other channels' settings, and its
measurement noise not on its own fault.
"""

from __future__ import annotations

import functools
from typing import FrozenSet, List, Tuple

import numpy as np

from ..core import Experiment, Input, Output, Parameter, State, make_rng
from .activation import onset_time
from .channels import FaultBlock, FaultChannel, activation_parameters, channel_block_class
from .effects import SENSOR_EFFECTS, SENSOR_SOLO, SENSOR_STAGES, loss_of_accuracy_square
from .profiles import profile_from, profile_parameters


def sensor_channel_parameters(i: int) -> Tuple[Parameter, ...]:
    """Every parameter of sensor channel ``i``."""
    return (
        Parameter(f"effect_{i}", "none", "",
                  f"channel {i}: fault kinds joined by '+' in the order bias, drift, loss_of_accuracy, "
                  f"loss_of_effectiveness, noise; or freeze, none", choices=SENSOR_EFFECTS),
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

    effect_groups = SENSOR_STAGES
    effect_solo = SENSOR_SOLO
    states = (State("noise_rngs", "", "measurement-noise generators, channel i: default_rng(seed + i - 1)"),
              State("fault_rngs", "", "fault generators, channel i: default_rng([seed, i])"),
              State("channels", "", "per channel: noise samples, Markov mode, freeze latch, onset, last healthy value"))
    default_experiment = Experiment(0.0, 10.0, 1e-3)

    def check_channel(self, i: int, stages: FrozenSet[str]) -> None:
        super().check_channel(i, stages)
        if "loss_of_effectiveness" in stages:
            kappa = profile_from(self, "kappa", i)
            lo, hi = kappa.bounds()
            if lo < 0.0 or hi > 1.0:
                raise self.profile_error(i, "kappa", "effectiveness", kappa, 0.0, 1.0)

    def initialize(self) -> None:
        self.noise_rngs = [make_rng(self.seed + i - 1, self.name) for i in range(1, self.n_channels + 1)]
        self.fault_rngs = [np.random.default_rng([self.seed, i]) for i in range(1, self.n_channels + 1)]
        channels: List[FaultChannel] = []
        for i in range(1, self.n_channels + 1):
            ch = self.build_channel(i)
            stages = ch.stages
            ch.f_name, ch.kappa_name, ch.bias_name, ch.noise_name = f"f_{i}", f"kappa_{i}", f"bias_{i}", f"noise_{i}"
            ch.freeze = "freeze" in stages
            ch.kappa = profile_from(self, "kappa", i) if "loss_of_effectiveness" in stages else None
            ch.bias = profile_from(self, "bias", i) if "bias" in stages else None
            ch.drift = "drift" in stages
            ch.drift_rate = self.channel_parameter("drift_rate", i)
            ch.drift_from_onset = self.channel_parameter("drift_origin", i) == "onset"
            ch.drift_t_ref = self.channel_parameter("drift_t_ref", i)
            ch.loa = self.channel_parameter("loa_shape", i) if "loss_of_accuracy" in stages else None
            ch.loa_amplitude = self.channel_parameter("loa_amplitude", i)
            ch.loa_frequency = self.channel_parameter("loa_frequency", i)
            ch.loa_sign = self.channel_parameter("loa_initial_sign", i)
            ch.meas_mean = self.channel_parameter("meas_noise_mean", i)
            ch.meas_std = self.channel_parameter("meas_noise_std", i)
            ch.noise = "noise" in stages
            ch.noise_mean = self.channel_parameter("noise_mean", i)
            ch.noise_std = self.channel_parameter("noise_std", i)
            ch.last_healthy = None
            ch.z = float(self.noise_rngs[i - 1].standard_normal())
            rng = self.fault_rngs[i - 1]
            ch.w = float(rng.standard_normal()) if ch.noise else 0.0
            if stages and ch.activation == "probability":
                ch.onset = onset_time(rng.random(), ch.t_on, self.channel_parameter("probability_per_hour", i))
                ch.t_fault = ch.onset
            ch.loa_uniform = float(rng.random()) if ch.loa == "random" else 0.5
            channels.append(ch)
        self.channels = channels

    def faulty_terms(self, ch: FaultChannel, t: float) -> Tuple[float, float]:
        """``(kappa, b)`` of an active, non-frozen channel at time ``t``."""
        kappa = ch.kappa.value(t) if ch.kappa is not None else 1.0
        b = 0.0
        if ch.bias is not None:
            b += ch.bias.value(t)
        if ch.drift:
            b += ch.drift_rate * (t - (ch.t_fault if ch.drift_from_onset else ch.drift_t_ref))
        if ch.loa is not None:
            if ch.loa == "square":
                b += loss_of_accuracy_square(t, ch.t_fault, ch.loa_amplitude, ch.loa_frequency, ch.loa_sign)
            else:
                b += ch.loa_amplitude * (2.0 * ch.loa_uniform - 1.0)
        return kappa, b

    def channel_output(self, ch: FaultChannel, u: float, t: float, active: bool) -> Tuple[float, float, float, float, float]:
        """``(y, f, kappa, b, noise)`` of channel ``ch`` for the true value ``u`` at time ``t``."""
        meas_noise = ch.meas_mean + ch.meas_std * ch.z
        if not active:
            return u + meas_noise, 0.0, 1.0, 0.0, meas_noise
        if ch.freeze:
            if ch.latched:
                y = ch.latch
            elif ch.last_healthy is not None:
                y = ch.last_healthy
            else:
                y = u + meas_noise
            return y, y - u, 1.0, 0.0, 0.0
        kappa, b = self.faulty_terms(ch, t)
        noise = meas_noise + (ch.noise_mean + ch.noise_std * ch.w) if ch.noise else meas_noise
        return kappa * u + b + noise, (kappa - 1.0) * u + b, kappa, b, noise

    def update_outputs(self) -> None:
        t = self.time
        for ch in self.channels:
            active = self.activation_active(ch, t)
            y, f, kappa, b, noise = self.channel_output(ch, getattr(self, ch.u_name), t, active)
            setattr(self, ch.y_name, y)
            setattr(self, ch.f_name, f)
            setattr(self, ch.active_name, active)
            setattr(self, ch.mode_name, ch.chain.mode if ch.chain is not None else int(active))
            setattr(self, ch.kappa_name, kappa)
            setattr(self, ch.bias_name, b)
            setattr(self, ch.noise_name, noise)

    def advance(self, t: float, h: float) -> None:
        for ch, noise_rng, rng in zip(self.channels, self.noise_rngs, self.fault_rngs):
            if ch.freeze:
                u = getattr(self, ch.u_name)
                if self.activation_active(ch, t):
                    if not ch.latched:
                        ch.latch = self.channel_output(ch, u, t, True)[0]
                        ch.latched = True
                else:
                    ch.latched = False
                    ch.last_healthy = u + ch.meas_mean + ch.meas_std * ch.z
            ch.z = float(noise_rng.standard_normal())
            if ch.noise:
                ch.w = float(rng.standard_normal())
            if ch.chain is not None:
                self.advance_chain(ch, rng.random(), t, h)
            if ch.loa == "random":
                ch.loa_uniform = float(rng.random())


def _sensor_channel_ports(i: int):
    """Inputs and outputs of sensor channel ``i``."""
    inputs = (Input(f"u_{i}", 0.0, "", f"channel {i}: true value (from the plant)"),)
    outputs = (
        Output(f"y_{i}", "", f"channel {i}: measured value (to the controller)", depends_on=(f"u_{i}",)),
        Output(f"f_{i}", "", f"channel {i}: equivalent sensor fault (kappa - 1) u + b, noise excluded "
                             f"(y = u + f + noise)", depends_on=(f"u_{i}",)),
        Output(f"active_{i}", "", f"channel {i}: ground truth, true while the fault acts", kind=bool),
        Output(f"mode_{i}", "", f"channel {i}: Markov mode (1 = healthy) if the channel runs a chain, "
                                f"else 1 while active and 0 otherwise", kind=int),
        Output(f"kappa_{i}", "", f"channel {i}: effectiveness applied"),
        Output(f"bias_{i}", "", f"channel {i}: total additive fault b applied (bias + drift + loss of accuracy)"),
        Output(f"noise_{i}", "", f"channel {i}: noise added (measurement noise + noise fault)"),
    )
    return inputs, outputs


@functools.lru_cache(maxsize=None)
def sensor_fault_block(n: int) -> type:
    """The sensor fault block class with ``n`` channels (1 <= n <= MAX_CHANNELS); one class per n."""
    seed = Parameter("seed", 0, "", "seed: channel i's measurement noise from default_rng(seed + i - 1), "
                     "its fault's draws from default_rng([seed, i])", min=0, max=2**31 - 1, kind=int)
    description = (f"Sensor fault injection on {n} channel{'s' if n > 1 else ''}: bias, drift, loss of accuracy, "
                   f"loss of effectiveness, noise (stackable) and freeze, each with its own activation (always, "
                   f"time window, Markov chain or probability per hour), seeded measurement noise and "
                   f"ground-truth labels. y_i reads u_i directly.")
    return channel_block_class(SensorFault, n, __name__, sensor_channel_parameters, _sensor_channel_ports,
                               seed, description)


SensorFault1 = sensor_fault_block(1)
SensorFault2 = sensor_fault_block(2)
SensorFault3 = sensor_fault_block(3)
SensorFault4 = sensor_fault_block(4)
