"""N-channel actuator fault block: ``y_i = F_i(u_i, t)`` on the controller -> plant line.

Made by :func:`actuator_fault_block` (``ActuatorFault1`` ... ``ActuatorFault4`` are predefined).
See :mod:`ftc_fmu.faults` for the effects, their formulas and parameter names.

Randomness: one generator ``numpy.random.default_rng(seed)`` per block. At initialization each
channel, in channel order, draws the onset uniform of a 'probability' activation, then the first
noise sample ``z_0`` of a ``noise`` stage. At the end of each step each channel, in channel order,
draws its Markov uniform (if it runs a chain: activation 'markov' or effect ``markov_loe``) or,
when an exponential 'intermittent' interval ends, the next interval's uniform, then its next noise
sample. (An 'intermittent' channel draws its first interval where a 'probability' one draws its
onset.) With two ``markov_loe`` channels this is the normative order of
``halfcar_suspension.md`` §4.1 (``U_f`` then ``U_r``).
"""

from __future__ import annotations

import functools
from typing import Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.ops import DelayLine
from .channels import FaultBlock, activation_parameters, channel_block_class, trigger_names
from .effects import ACTUATOR_EFFECTS, ACTUATOR_FORMAT, dead_zone, saturate
from .markov import MAX_MODES, SCALING_FORMAT
from .profiles import profile_parameters, profile_value, profile_fields


def actuator_channel_parameters(i: int) -> Tuple[Parameter, ...]:
    """Every parameter of actuator channel ``i``."""
    return (
        Parameter(f"effect_{i}", "none", "",
                  f"channel {i}: fault effect, stages joined by '+' in the order dead_zone, loe|gain|markov_loe, "
                  f"bias, noise, saturation; or stuck_hold, stuck_value, delay, none", choices=ACTUATOR_EFFECTS,
                  format=ACTUATOR_FORMAT),
        *activation_parameters(i),
        Parameter(f"markov_scaling_{i}", "1 0.6", "",
                  f"channel {i}: effectiveness per Markov mode for markov_loe, e.g. '1 0.6' (each in [0, 1])",
                  format=SCALING_FORMAT),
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


def actuator_channel_states(i: int) -> Tuple[str, ...]:
    """The kernel states of actuator channel ``i`` besides the activation's."""
    return (f"latched_{i}", f"latch_{i}", f"z_{i}", f"n_delay_{i}")


class ActuatorFault(FaultBlock):
    """N-channel actuator fault: ``y_i`` is ``u_i`` with the effect of channel ``i`` while it is active.

    Outputs per channel: ``y_i`` (direct feedthrough of ``u_i``), ``active_i`` (ground truth),
    ``mode_i`` (Markov mode if the channel runs a chain, else 0/1 = active), ``rho_i`` (the
    multiplicative factor applied: rho, 1 + c or the mode scaling; 1 otherwise) and ``bias_i``
    (the additive bias applied; 0 otherwise).
    """

    effect_format = ACTUATOR_FORMAT
    effect_names = ACTUATOR_EFFECTS
    chain_stages = ("markov_loe",)
    states = (State("rng", "", "numpy PCG64 generator shared by the channels, drawn in channel order"),
              State("channels", "", "per channel: Markov mode, stuck latch, random onset, noise sample, "
                                    "transport-delay line"))
    default_experiment = Experiment(0.0, 10.0, 1e-3)
    channel_kernels = {"kernel_check": (None, (("check_channel",),)),
                       "kernel_init": ("seed_rng", (("init_channel",), ("draw_channel",))),
                       "kernel_outputs": (None, (("outputs_channel",),)),
                       "kernel_advance": (None, (("advance_channel",),))}

    def check_channel(self, ops, i: int) -> None:
        """The relations between the parameters of channel ``i``."""
        self.check_activation(ops, i)
        self.profile_check(ops, i, "rho", "effectiveness", self.has_stage(ops, i, "loe"), 0.0, 1.0)
        markov = self.has_stage(ops, i, "markov_loe")
        n_factors = ops.numbers(self.channel_parameter("markov_scaling", i)).columns
        n_modes = self.n_modes(ops, i)
        ops.require(ops.logical_not(ops.logical_and(markov, n_factors != n_modes)),
                    f"channel {i}: markov_scaling_{i} = {{!r}} has {{:g}} factors but markov_q_{i} has {{:g}} modes",
                    self.channel_parameter("markov_scaling", i), n_factors, n_modes)
        lo, hi = self.channel_parameter("sat_min", i), self.channel_parameter("sat_max", i)
        ops.require(ops.logical_not(ops.logical_and(self.has_stage(ops, i, "saturation"), ops.logical_not(lo < hi))),
                    f"channel {i}: sat_min_{i} = {{:g}} must be below sat_max_{i} = {{:g}}", lo, hi)
        zone = self.has_stage(ops, i, "dead_zone")
        b_l, b_r = self.channel_parameter("b_l", i), self.channel_parameter("b_r", i)
        ops.require(ops.logical_not(ops.logical_and(zone, ops.logical_not(b_l < b_r))),
                    f"channel {i}: dead zone b_l_{i} = {{:g}} must be below b_r_{i} = {{:g}}", b_l, b_r)
        for side, trig in (("l", "sin"), ("r", "cos")):
            h0 = self.channel_parameter(f"h_{side}0", i)
            h1 = self.channel_parameter(f"h_{side}_{trig}", i)
            ops.require(ops.logical_not(ops.logical_and(zone, ops.abs(h1) > h0)),
                        f"channel {i}: dead zone slope h_{side}(u) = {{:g}} + {{:g}} {trig}(u) becomes negative: "
                        f"|h_{side}_{trig}_{i}| must not exceed h_{side}0_{i}", h0, h1)

    def seed_rng(self, ops) -> None:
        """The block's generator from ``seed``."""
        self.rng = ops.default_rng(self.seed)

    def init_channel(self, ops, i: int) -> None:
        """Channel ``i``'s initial state (no draws)."""
        self.init_activation(ops, i)
        setattr(self, f"latched_{i}", False)
        setattr(self, f"latch_{i}", 0.0)
        setattr(self, f"z_{i}", 0.0)
        setattr(self, f"n_delay_{i}", 0)
        setattr(self, f"line_{i}", ops.delay_line())

    def draw_channel(self, ops, i: int) -> None:
        """Channel ``i``'s initialization draws (after every channel's :meth:`init_channel`)."""
        self.draw_onset(ops, i, self.rng)
        setattr(self, f"z_{i}", ops.cond(self.has_stage(ops, i, "noise"), lambda: ops.standard_normal(self.rng),
                                         lambda: getattr(self, f"z_{i}")))

    def is_active(self, ops, i: int, t):
        """Ground truth of channel ``i`` at ``t``: activation on and (Markov LOE) a faulty mode."""
        scaling = ops.numbers(self.channel_parameter("markov_scaling", i))
        faulty_mode = scaling.cell(0, getattr(self, f"chain_mode_{i}") - 1) != 1.0
        return ops.logical_and(self.activation_active(ops, i, t),
                               ops.logical_or(ops.logical_not(self.has_stage(ops, i, "markov_loe")), faulty_mode))

    def faulty_output(self, ops, i: int, u, t):
        """``(y, rho, b)`` of active channel ``i`` for input ``u`` at time ``t``."""
        def delayed():
            n = getattr(self, f"n_delay_{i}")
            line = getattr(self, f"line_{i}")
            full = ops.logical_and(n > 0, ops.delay_count(line) >= n)
            return ops.cond(full, lambda: ops.delay_read(line, n), lambda: u), 1.0, 0.0

        def stuck():
            held = ops.where(getattr(self, f"latched_{i}"), getattr(self, f"latch_{i}"), u)
            return ops.where(self.has_stage(ops, i, "stuck_value"), self.channel_parameter("stuck_value", i), held), 1.0, 0.0

        def stages():
            p = lambda name: self.channel_parameter(name, i)  # noqa: E731
            v = ops.cond(self.has_stage(ops, i, "dead_zone"),
                         lambda: dead_zone(ops, u, p("h_l0"), p("h_l_sin"), p("h_r0"), p("h_r_cos"), p("b_l"), p("b_r")),
                         lambda: u)
            scaling = ops.numbers(p("markov_scaling"))
            loe, gain, markov = (self.has_stage(ops, i, s) for s in ("loe", "gain", "markov_loe"))
            rho = ops.cond(loe, lambda: profile_value(ops, *profile_fields(self, "rho", i), t),
                           lambda: ops.cond(gain, lambda: 1.0 + profile_value(ops, *profile_fields(self, "gain", i), t),
                                            lambda: ops.where(markov, scaling.cell(0, getattr(self, f"chain_mode_{i}") - 1),
                                                              1.0)))
            v = ops.where(ops.logical_or(ops.logical_or(loe, gain), markov), rho * v, v)
            biased = self.has_stage(ops, i, "bias")
            b = ops.cond(biased, lambda: profile_value(ops, *profile_fields(self, "bias", i), t), lambda: 0.0)
            v = ops.where(biased, v + b, v)
            v = ops.where(self.has_stage(ops, i, "noise"), v + (p("noise_mean") + p("noise_std") * getattr(self, f"z_{i}")), v)
            v = ops.where(self.has_stage(ops, i, "saturation"), saturate(ops, v, p("sat_min"), p("sat_max")), v)
            return v, rho, b

        return ops.cond(self.has_stage(ops, i, "delay"), delayed,
                        lambda: ops.cond(ops.logical_or(self.has_stage(ops, i, "stuck_hold"),
                                                        self.has_stage(ops, i, "stuck_value")), stuck, stages))

    def outputs_channel(self, ops, i: int) -> None:
        """Channel ``i``'s outputs at ``self.time``."""
        t = self.time
        active = self.is_active(ops, i, t)
        u = getattr(self, f"u_{i}")
        y, rho, b = ops.cond(active, lambda: self.faulty_output(ops, i, u, t), lambda: (u, 1.0, 0.0))
        setattr(self, f"y_{i}", y)
        setattr(self, f"active_{i}", active)
        setattr(self, f"mode_{i}", self.mode_output(ops, i, active))
        setattr(self, f"rho_{i}", rho)
        setattr(self, f"bias_{i}", b)

    def advance_channel(self, ops, i: int, t, h) -> None:
        """Channel ``i``'s state from ``t`` to ``t + h`` (s)."""
        u = getattr(self, f"u_{i}")
        line = getattr(self, f"line_{i}")
        delay = self.has_stage(ops, i, "delay")
        first = ops.logical_and(delay, ops.delay_count(line) == 0)
        n = ops.where(first, ops.round(self.channel_parameter("delay", i) / h), getattr(self, f"n_delay_{i}"))
        ops.require(n <= DelayLine.CAPACITY,
                    f"channel {i}: delay_{i} = {{:g}} s is {{:g}} steps of {{:g}} s; a transport delay keeps at most "
                    f"{DelayLine.CAPACITY} steps", self.channel_parameter("delay", i), n, h)
        setattr(self, f"n_delay_{i}", n)
        ops.cond(delay, lambda: (ops.delay_push(line, u), 0.0)[1], lambda: 0.0)
        hold = self.has_stage(ops, i, "stuck_hold")
        active = self.is_active(ops, i, t)
        latched = getattr(self, f"latched_{i}")
        setattr(self, f"latch_{i}", ops.where(ops.logical_and(ops.logical_and(hold, active), ops.logical_not(latched)),
                                              u, getattr(self, f"latch_{i}")))
        setattr(self, f"latched_{i}", ops.where(hold, active, latched))
        self.advance_activation(ops, i, self.rng, t, h)
        setattr(self, f"z_{i}", ops.cond(self.has_stage(ops, i, "noise"), lambda: ops.standard_normal(self.rng),
                                         lambda: getattr(self, f"z_{i}")))


def _actuator_channel_ports(i: int):
    """Inputs and outputs of actuator channel ``i``."""
    inputs = (Input(f"u_{i}", 0.0, "", f"channel {i}: healthy command (from the controller)"),)
    triggers = trigger_names(i)
    outputs = (
        Output(f"y_{i}", "", f"channel {i}: faulty command (to the plant)", depends_on=(f"u_{i}", *triggers)),
        Output(f"active_{i}", "", f"channel {i}: ground truth, true while the fault acts", depends_on=triggers,
               kind=bool),
        Output(f"mode_{i}", "", f"channel {i}: Markov mode (1 = healthy) if the channel runs a chain, "
                                f"else 1 while active and 0 otherwise", depends_on=triggers, kind=int),
        Output(f"rho_{i}", "", f"channel {i}: multiplicative factor applied (rho, 1 + c or mode scaling)",
               depends_on=triggers),
        Output(f"bias_{i}", "", f"channel {i}: additive bias applied", depends_on=triggers),
    )
    return inputs, outputs


@functools.lru_cache(maxsize=None)
def actuator_fault_block(n: int) -> type:
    """The actuator fault block class with ``n`` channels (1 <= n <= MAX_CHANNELS); one class per n."""
    seed = Parameter("seed", 0, "", "seed of the block's random generator (channels drawn in channel order)",
                     min=0, max=2**31 - 1, kind=int)
    description = (f"Actuator fault injection on {n} channel{'s' if n > 1 else ''}: loss of effectiveness, gain, "
                   f"bias, stuck, saturation, dead zone, noise, transport delay and Markov-switching LOE, each with "
                   f"its own activation (always, time window, Markov chain, probability per hour, trigger "
                   f"condition or intermittent) and ground-truth labels. y_i reads u_i directly.")
    return channel_block_class(ActuatorFault, n, __name__, actuator_channel_parameters, _actuator_channel_ports,
                               actuator_channel_states, seed, description, rngs=("rng",), delay_lines=("line_{i}",))


ActuatorFault1 = actuator_fault_block(1)
ActuatorFault2 = actuator_fault_block(2)
ActuatorFault3 = actuator_fault_block(3)
ActuatorFault4 = actuator_fault_block(4)
