"""N-channel actuator fault block: ``y_i = F_i(u_i, t)`` on the controller -> plant line.

Made by :func:`actuator_fault_block` (``ActuatorFault1`` ... ``ActuatorFault4`` are predefined).
See :mod:`ftc_fmu.faults` for the effects, their formulas and parameter names.

Randomness: one generator ``numpy.random.default_rng(seed)`` per block. At initialization each
channel, in channel order, draws the onset uniform of a 'probability' activation, then the first
noise sample ``z_0`` of a ``noise`` stage. At the end of each step each channel, in channel order,
draws its Markov uniform (if it runs a chain: activation 'markov' or effect ``markov_loe``), then
its next noise sample. With two ``markov_loe`` channels this is the normative order of
``halfcar_suspension.md`` §4.1 (``U_f`` then ``U_r``).
"""

from __future__ import annotations

import functools
from typing import FrozenSet, List, Tuple

from ..core import Experiment, Input, Output, Parameter, State, make_rng
from .activation import onset_time
from .channels import FaultBlock, FaultChannel, activation_parameters, channel_block_class
from .effects import ACTUATOR_ALIASES, ACTUATOR_EFFECTS, ACTUATOR_SOLO, ACTUATOR_STAGES, dead_zone, saturate
from .markov import parse_generator, parse_scaling
from .profiles import profile_from, profile_parameters

_MULTIPLICATIVE = ("loe", "gain", "markov_loe")


def actuator_channel_parameters(i: int) -> Tuple[Parameter, ...]:
    """Every parameter of actuator channel ``i``."""
    return (
        Parameter(f"effect_{i}", "none", "",
                  f"channel {i}: fault effect, stages joined by '+' in the order dead_zone, loe|gain|markov_loe, "
                  f"bias, noise, saturation; or stuck_hold, stuck_value, delay, none", choices=ACTUATOR_EFFECTS),
        *activation_parameters(i),
        Parameter(f"markov_scaling_{i}", "1 0.6", "",
                  f"channel {i}: effectiveness per Markov mode for markov_loe, e.g. '1 0.6' (each in [0, 1])"),
        *profile_parameters("rho", i, "effectiveness rho(t) of loe (in [0, 1])", "", offset=1.0,
                            offset_range=(0.0, 1.0), amplitude_range=(-1.0, 1.0)),
        *profile_parameters("gain", i, "gain error c(t) of gain, y = (1 + c) u", "", offset=0.0,
                            offset_range=(-1e6, 1e6), amplitude_range=(-1e6, 1e6)),
        *profile_parameters("bias", i, "additive bias b(t) of bias", "", offset=0.0),
        Parameter(f"stuck_value_{i}", 0.0, "", f"channel {i}: output of stuck_value", min=-1e12, max=1e12),
        Parameter(f"delay_{i}", 0.005, "s", f"channel {i}: transport delay of delay, rounded to whole communication "
                  f"steps", min=0.0, max=60.0),
        Parameter(f"sat_min_{i}", -1.0, "", f"channel {i}: lower limit of saturation", min=-1e12, max=1e12),
        Parameter(f"sat_max_{i}", 1.0, "", f"channel {i}: upper limit of saturation", min=-1e12, max=1e12),
        Parameter(f"b_l_{i}", -0.1, "", f"channel {i}: dead zone left breakpoint b_l (<= 0, < b_r)", min=-1e12, max=0.0),
        Parameter(f"b_r_{i}", 0.1, "", f"channel {i}: dead zone right breakpoint b_r (>= 0)", min=0.0, max=1e12),
        Parameter(f"h_l0_{i}", 1.0, "", f"channel {i}: dead zone left slope h_l(u) = h_l0 + h_l_sin sin(u), constant part",
                  min=0.0, max=1e6),
        Parameter(f"h_l_sin_{i}", 0.0, "", f"channel {i}: dead zone left slope, coefficient of sin(u)", min=-1e6, max=1e6),
        Parameter(f"h_r0_{i}", 1.0, "", f"channel {i}: dead zone right slope h_r(u) = h_r0 + h_r_cos cos(u), constant part",
                  min=0.0, max=1e6),
        Parameter(f"h_r_cos_{i}", 0.0, "", f"channel {i}: dead zone right slope, coefficient of cos(u)", min=-1e6, max=1e6),
        Parameter(f"noise_mean_{i}", 0.0, "", f"channel {i}: mean of the additive noise of noise", min=-1e12, max=1e12),
        Parameter(f"noise_std_{i}", 0.0, "", f"channel {i}: standard deviation of the additive noise of noise (>= 0)",
                  min=0.0, max=1e12),
    )


class ActuatorFault(FaultBlock):
    """N-channel actuator fault: ``y_i`` is ``u_i`` with the effect of channel ``i`` while it is active.

    Outputs per channel: ``y_i`` (direct feedthrough of ``u_i``), ``active_i`` (ground truth),
    ``mode_i`` (Markov mode if the channel runs a chain, else 0/1 = active), ``rho_i`` (the
    multiplicative factor applied: rho, 1 + c or the mode scaling; 1 otherwise) and ``bias_i``
    (the additive bias applied; 0 otherwise).
    """

    effect_groups = ACTUATOR_STAGES
    effect_solo = ACTUATOR_SOLO
    effect_aliases = ACTUATOR_ALIASES
    chain_stages = frozenset({"markov_loe"})
    states = (State("rng", "", "numpy PCG64 generator shared by the channels, drawn in channel order"),
              State("channels", "", "per channel: Markov mode, stuck latch, random onset, noise sample"))
    default_experiment = Experiment(0.0, 10.0, 1e-3)

    def check_channel(self, i: int, stages: FrozenSet[str]) -> None:
        super().check_channel(i, stages)
        if "loe" in stages:
            rho = profile_from(self, "rho", i)
            lo, hi = rho.bounds()
            if lo < 0.0 or hi > 1.0:
                raise self.profile_error(i, "rho", "effectiveness", rho, 0.0, 1.0)
        if "markov_loe" in stages:
            n_modes = parse_generator(self.channel_parameter("markov_q", i)).shape[0]
            scaling = parse_scaling(self.channel_parameter("markov_scaling", i))
            if len(scaling) != n_modes:
                raise self.parameter_error(
                    f"channel {i}: markov_scaling_{i} = {self.channel_parameter('markov_scaling', i)!r} has "
                    f"{len(scaling)} factors but markov_q_{i} has {n_modes} modes")
        if "saturation" in stages:
            lo, hi = self.channel_parameter("sat_min", i), self.channel_parameter("sat_max", i)
            if not lo < hi:
                raise self.parameter_error(f"channel {i}: sat_min_{i} = {lo:g} must be below sat_max_{i} = {hi:g}")
        if "dead_zone" in stages:
            b_l, b_r = self.channel_parameter("b_l", i), self.channel_parameter("b_r", i)
            if not b_l < b_r:
                raise self.parameter_error(f"channel {i}: dead zone b_l_{i} = {b_l:g} must be below b_r_{i} = {b_r:g}")
            for side, trig in (("l", "sin"), ("r", "cos")):
                h0 = self.channel_parameter(f"h_{side}0", i)
                h1 = self.channel_parameter(f"h_{side}_{trig}", i)
                if abs(h1) > h0:
                    raise self.parameter_error(
                        f"channel {i}: dead zone slope h_{side}(u) = {h0:g} + {h1:g} {trig}(u) becomes negative: "
                        f"|h_{side}_{trig}_{i}| must not exceed h_{side}0_{i}")

    def initialize(self) -> None:
        self.rng = make_rng(self.seed, self.name)
        channels: List[FaultChannel] = []
        for i in range(1, self.n_channels + 1):
            ch = self.build_channel(i)
            stages = ch.stages
            ch.rho_name, ch.bias_name = f"rho_{i}", f"bias_{i}"
            ch.stuck = ("hold" if "stuck_hold" in stages else "value" if "stuck_value" in stages else None)
            ch.stuck_value = self.channel_parameter("stuck_value", i)
            ch.delay = self.channel_parameter("delay", i) if "delay" in stages else None
            ch.n_delay = 0  # set from the first step size
            ch.history = []  # inputs at the last n_delay communication points, oldest first
            ch.dead_zone = (tuple(self.channel_parameter(p, i) for p in ("h_l0", "h_l_sin", "h_r0", "h_r_cos", "b_l", "b_r"))
                            if "dead_zone" in stages else None)
            ch.multiplier = next((s for s in _MULTIPLICATIVE if s in stages), None)
            ch.rho = profile_from(self, "rho", i)
            ch.gain = profile_from(self, "gain", i)
            ch.scaling = parse_scaling(self.channel_parameter("markov_scaling", i))
            ch.bias = profile_from(self, "bias", i) if "bias" in stages else None
            ch.noise = "noise" in stages
            ch.noise_mean = self.channel_parameter("noise_mean", i)
            ch.noise_std = self.channel_parameter("noise_std", i)
            ch.z = 0.0
            ch.saturation = ((self.channel_parameter("sat_min", i), self.channel_parameter("sat_max", i))
                             if "saturation" in stages else None)
            channels.append(ch)
        for ch in channels:  # initialization draws, in channel order
            if ch.stages and ch.activation == "probability":
                ch.onset = onset_time(self.rng.random(), ch.t_on, self.channel_parameter("probability_per_hour", ch.index))
                ch.t_fault = ch.onset
            if ch.noise:
                ch.z = float(self.rng.standard_normal())
        self.channels = channels

    def is_active(self, ch: FaultChannel, t: float) -> bool:
        """Ground truth of channel ``ch`` at ``t``: activation on and (Markov LOE) a faulty mode."""
        if not self.activation_active(ch, t):
            return False
        if ch.multiplier == "markov_loe":
            return ch.scaling[ch.chain.mode - 1] != 1.0
        return True

    def channel_output(self, ch: FaultChannel, u: float, t: float, active: bool) -> Tuple[float, float, float]:
        """``(y, rho, b)`` of channel ``ch`` for input ``u`` at time ``t``."""
        if not active:
            return u, 1.0, 0.0
        if ch.delay is not None:
            full = ch.n_delay > 0 and len(ch.history) == ch.n_delay
            return (ch.history[0] if full else u), 1.0, 0.0
        if ch.stuck is not None:
            if ch.stuck == "value":
                return ch.stuck_value, 1.0, 0.0
            return (ch.latch if ch.latched else u), 1.0, 0.0
        v = u
        if ch.dead_zone is not None:
            v = dead_zone(v, *ch.dead_zone)
        rho = 1.0
        multiplier = ch.multiplier
        if multiplier is not None:
            if multiplier == "loe":
                rho = ch.rho.value(t)
            elif multiplier == "gain":
                rho = 1.0 + ch.gain.value(t)
            else:
                rho = ch.scaling[ch.chain.mode - 1]
            v = rho * v
        b = 0.0
        if ch.bias is not None:
            b = ch.bias.value(t)
            v = v + b
        if ch.noise:
            v = v + (ch.noise_mean + ch.noise_std * ch.z)
        if ch.saturation is not None:
            v = saturate(v, *ch.saturation)
        return v, rho, b

    def update_outputs(self) -> None:
        t = self.time
        for ch in self.channels:
            active = self.is_active(ch, t)
            y, rho, b = self.channel_output(ch, getattr(self, ch.u_name), t, active)
            setattr(self, ch.y_name, y)
            setattr(self, ch.active_name, active)
            setattr(self, ch.mode_name, ch.chain.mode if ch.chain is not None else int(active))
            setattr(self, ch.rho_name, rho)
            setattr(self, ch.bias_name, b)

    def advance(self, t: float, h: float) -> None:
        rng = self.rng
        for ch in self.channels:
            if ch.delay is not None:
                if not ch.history:
                    ch.n_delay = int(round(ch.delay / h))
                ch.history.append(getattr(self, ch.u_name))
                if len(ch.history) > ch.n_delay:
                    del ch.history[0]
            if ch.stuck == "hold":
                if self.is_active(ch, t):
                    if not ch.latched:
                        ch.latch = getattr(self, ch.u_name)
                        ch.latched = True
                else:
                    ch.latched = False
            if ch.chain is not None:
                self.advance_chain(ch, rng.random(), t, h)
            if ch.noise:
                ch.z = float(rng.standard_normal())


def _actuator_channel_ports(i: int):
    """Inputs and outputs of actuator channel ``i``."""
    inputs = (Input(f"u_{i}", 0.0, "", f"channel {i}: healthy command (from the controller)"),)
    outputs = (
        Output(f"y_{i}", "", f"channel {i}: faulty command (to the plant)", depends_on=(f"u_{i}",)),
        Output(f"active_{i}", "", f"channel {i}: ground truth, true while the fault acts", kind=bool),
        Output(f"mode_{i}", "", f"channel {i}: Markov mode (1 = healthy) if the channel runs a chain, "
                                f"else 1 while active and 0 otherwise", kind=int),
        Output(f"rho_{i}", "", f"channel {i}: multiplicative factor applied (rho, 1 + c or mode scaling)"),
        Output(f"bias_{i}", "", f"channel {i}: additive bias applied"),
    )
    return inputs, outputs


@functools.lru_cache(maxsize=None)
def actuator_fault_block(n: int) -> type:
    """The actuator fault block class with ``n`` channels (1 <= n <= MAX_CHANNELS); one class per n."""
    seed = Parameter("seed", 0, "", "seed of the block's random generator (channels drawn in channel order)",
                     min=0, max=2**31 - 1, kind=int)
    description = (f"Actuator fault injection on {n} channel{'s' if n > 1 else ''}: loss of effectiveness, gain, "
                   f"bias, stuck, saturation, dead zone, noise, transport delay and Markov-switching LOE, each with "
                   f"its own activation (always, time window, Markov chain or probability per hour) and "
                   f"ground-truth labels. y_i reads u_i directly.")
    return channel_block_class(ActuatorFault, n, __name__, actuator_channel_parameters, _actuator_channel_ports,
                               seed, description)


ActuatorFault1 = actuator_fault_block(1)
ActuatorFault2 = actuator_fault_block(2)
ActuatorFault3 = actuator_fault_block(3)
ActuatorFault4 = actuator_fault_block(4)
