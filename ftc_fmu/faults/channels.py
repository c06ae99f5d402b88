"""What the N-channel actuator and sensor fault blocks share: per-channel activation parameters,
the activation and Markov-chain kernels, and the block factory.

Every per-channel parameter carries the suffix ``_<i>`` (``i = 1..N``). The activation of channel
``i`` (see :mod:`ftc_fmu.faults.activation`) is independent of its effect: the effect says what
the fault does, the activation says when. The blocks are :class:`~ftc_fmu.core.kernels.KernelBlock` s:
their math is written once, as kernels over ``ops``, for the Python block and the native FMU.

Kernel states of channel ``i`` (besides the subclass's own): ``chain_mode_i`` (the Markov mode,
1-based), ``t_fault_i`` (onset ``t_F`` of the current activation, s), ``onset_i`` (random onset of
a 'probability' activation, s), ``cum_<a><b>_i`` / ``cum_h_i`` (row-wise cumulative sums of
``expm(Q h)`` for the last step size ``h``), ``was_active_i`` (the activation at the previous
point: episodes of 'condition' and 'intermittent'), the trigger's ``trig_x_i`` / ``trig_has_x_i``
(previous trigger value), ``trig_held_i`` (``C`` at the previous point), ``trig_run_i`` (whole
steps ``C`` has held, -1 if it did not), ``trig_latched_i``, ``trig_steps_i`` (the confirmation
delay in steps) and the intermittent ``int_faulty_i`` (current interval faulty) and ``int_end_i``
(its end, s).

Every channel has two trigger inputs, optional (declared so: the FMU marks them and the
orchestrator runs them unconnected without a warning, :mod:`orchestrator.fmu.optional_inputs`):
``trigger_<i>`` (Real, start 0) and ``trigger_label_<i>`` (Boolean, start false). They matter only
to a 'condition' activation; unconnected, they keep their start values.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, Dict, List, Optional, Sequence, Tuple

from ..core import Input, Parameter
from ..core.formats import StageSet
from ..core.kernels import KernelBlock
from .activation import (ACTIVATIONS, EPISODIC_ACTIVATIONS, INTERVAL_DISTRIBUTIONS, LABEL_LEVEL, TRIGGER_DIRECTIONS,
                         TRIGGER_SOURCES, exponential_duration, in_window, onset_time, trigger_condition)
from .markov import GENERATOR_FORMAT, MAX_MODES, cumulative_rows_kernel, next_mode_kernel

#: Largest channel count the block factories accept (FMUs are shipped for 1 to 4).
MAX_CHANNELS = 16
#: "Never" for window ends (s).
NEVER = 1e30
#: ``trig_steps_i`` before the first step told the step size (a confirmation delay > 0 confirms nothing).
UNKNOWN_STEPS = 2**30


def activation_parameters(i: int) -> Tuple[Parameter, ...]:
    """The activation parameters of channel ``i``."""
    return (
        Parameter(f"activation_{i}", "window", "",
                  f"channel {i}: when the fault is active: 'always'; 'window' t_on <= t < t_off; "
                  f"'markov' while the Markov chain is not in mode 1; 'probability' from a random onset "
                  f"(probability_per_hour after t_on) until t_off; 'condition' while (or latched from when) "
                  f"the trigger input meets trigger_direction against trigger_level; 'intermittent' "
                  f"alternating healthy (mean mttf) and faulty (mean mttr) intervals from t_on",
                  choices=ACTIVATIONS),
        Parameter(f"t_on_{i}", 0.0, "s", f"channel {i}: fault onset (window) or start of exposure (probability, "
                  f"condition, intermittent)", min=-NEVER, max=NEVER),
        Parameter(f"t_off_{i}", NEVER, "s", f"channel {i}: end of the fault, exclusive (window, probability, "
                  f"condition, intermittent)", min=-NEVER, max=NEVER),
        Parameter(f"markov_q_{i}", "-1 1; 2 -2", "",
                  f"channel {i}: generator matrix Q of the Markov chain in 1/s, rows separated by ';' "
                  f"(Q[i,j] >= 0 rate from mode i to j, rows sum to 0, at most {MAX_MODES} modes)",
                  format=GENERATOR_FORMAT),
        Parameter(f"markov_mode0_{i}", 1, "", f"channel {i}: initial Markov mode (1 = healthy)",
                  min=1, max=MAX_MODES),
        Parameter(f"probability_per_hour_{i}", 0.0, "",
                  f"channel {i}: probability that the fault starts within one hour of exposure (activation "
                  f"'probability'; constant hazard rate -ln(1 - p)/3600 1/s)", min=0.0, max=1.0),
        Parameter(f"trigger_source_{i}", "signal", "",
                  f"channel {i}: trigger of 'condition': 'signal' the Real input trigger_{i} against trigger_level_{i}; "
                  f"'label' the Boolean input trigger_label_{i} (e.g. another fault's active_<j>: a cascade), "
                  f"as 1/0 against 0.5", choices=TRIGGER_SOURCES),
        Parameter(f"trigger_level_{i}", 0.0, "", f"channel {i}: level the trigger signal is compared with "
                  f"(signal units; 'condition', trigger_source 'signal')", min=-1e12, max=1e12),
        Parameter(f"trigger_direction_{i}", "above", "",
                  f"channel {i}: condition on the trigger x: 'above' x > level, 'below' x < level, 'rising' "
                  f"x >= level after an upward crossing, 'falling' x <= level after a downward crossing",
                  choices=TRIGGER_DIRECTIONS),
        Parameter(f"trigger_latch_{i}", False, "",
                  f"channel {i}: true: the fault stays active from the first confirmed condition until t_off; "
                  f"false: it is active while the condition holds"),
        Parameter(f"trigger_delay_{i}", 0.0, "s",
                  f"channel {i}: confirmation delay: the condition must hold for this long (rounded to whole "
                  f"communication steps) before the fault acts", min=0.0, max=1e9),
        Parameter(f"intermittent_durations_{i}", "exponential", "",
                  f"channel {i}: interval lengths of 'intermittent': 'exponential' (seeded draws of mean mttf "
                  f"and mttr) or 'fixed' (exactly mttf and mttr)", choices=INTERVAL_DISTRIBUTIONS),
        Parameter(f"mttf_{i}", 1.0, "s", f"channel {i}: mean time to failure, the mean healthy interval of "
                  f"'intermittent' (its length if fixed)", min=1e-9, max=1e12),
        Parameter(f"mttr_{i}", 0.1, "s", f"channel {i}: mean time to repair, the mean faulty interval of "
                  f"'intermittent' (its length if fixed)", min=1e-9, max=1e12),
    )


def trigger_inputs(i: int) -> Tuple[Input, ...]:
    """The two optional trigger inputs of channel ``i`` (read only by a 'condition' activation)."""
    return (
        Input(f"trigger_{i}", 0.0, "", f"channel {i}: trigger signal of a 'condition' activation, compared with "
              f"trigger_level_{i} (optional: unconnected it stays 0)", optional=True),
        Input(f"trigger_label_{i}", False, "", f"channel {i}: Boolean trigger of a 'condition' activation with "
              f"trigger_source_{i} = 'label', e.g. another fault's active_<j> (optional: unconnected it stays "
              f"false)", kind=bool, optional=True),
    )


def trigger_names(i: int) -> Tuple[str, ...]:
    """The names of channel ``i``'s trigger inputs (every output of the channel depends on them)."""
    return (f"trigger_{i}", f"trigger_label_{i}")


def channel_states(i: int) -> Tuple[str, ...]:
    """The kernel states every fault channel ``i`` keeps (activation and Markov chain)."""
    cumulative = tuple(f"cum_{a}{b}_{i}" for a in range(MAX_MODES) for b in range(MAX_MODES))
    return (f"chain_mode_{i}", f"t_fault_{i}", f"onset_{i}", f"cum_h_{i}", *cumulative, f"was_active_{i}",
            f"trig_x_{i}", f"trig_has_x_{i}", f"trig_held_{i}", f"trig_run_{i}", f"trig_latched_{i}",
            f"trig_steps_{i}", f"int_faulty_{i}", f"int_end_{i}")


class FaultBlock(KernelBlock):
    """Base of the N-channel fault blocks (subclasses are made by the block factories).

    Subclasses set :attr:`n_channels` and :attr:`effect_format` (the :class:`StageSet` of the effect
    names) and write the effect's kernels; this class gives them the per-channel helpers.
    """

    n_channels: ClassVar[int] = 0
    effect_format: ClassVar[StageSet] = StageSet(())
    #: Effect stages that need the Markov chain (besides activation 'markov').
    chain_stages: ClassVar[Tuple[str, ...]] = ()
    #: Every effect name (the effect parameters' choices).
    effect_names: ClassVar[Tuple[str, ...]] = ()
    #: The four kernels, each written per channel: ``{kernel: (shared method or None, loops)}``.
    #: The shared method ``m(ops, *arguments)`` runs first; then each loop, a tuple of methods
    #: ``m(ops, i, *arguments)``, runs them for channel 1, then for channel 2, ... (the kernels
    #: below do exactly this). The native backend writes each method once, as a C function of one
    #: channel's slots, so an N-channel block is not N copies of the 1-channel code.
    channel_kernels: ClassVar[Dict[str, Tuple[Optional[str], Tuple[Tuple[str, ...], ...]]]] = {}

    def run_channels(self, ops, kernel: str, *arguments) -> None:
        """Run ``kernel`` as :attr:`channel_kernels` spells it: the shared part, then the channel loops."""
        shared, loops = self.channel_kernels[kernel]
        if shared is not None:
            getattr(self, shared)(ops, *arguments)
        for loop in loops:
            for i in range(1, self.n_channels + 1):
                for method in loop:
                    getattr(self, method)(ops, i, *arguments)

    def kernel_check(self, ops) -> None:
        self.run_channels(ops, "kernel_check")

    def kernel_init(self, ops) -> None:
        self.run_channels(ops, "kernel_init")

    def kernel_outputs(self, ops) -> None:
        self.run_channels(ops, "kernel_outputs")

    def kernel_advance(self, ops, t, h) -> None:
        self.run_channels(ops, "kernel_advance", t, h)

    # ------------------------------------------------------------------ per-channel helpers
    def channel_parameter(self, base: str, i: int) -> Any:
        """The value of parameter ``<base>_<i>``."""
        return getattr(self, f"{base}_{i}")

    def has_stage(self, ops, i: int, stage: str):
        """Whether channel ``i``'s effect includes ``stage``."""
        fmt = self.effect_format
        return ops.is_one_of(self.channel_parameter("effect", i),
                             tuple(e for e in self.effect_names if stage in fmt.stages(e)))

    def has_effect(self, ops, i: int):
        """Whether channel ``i`` has an effect at all (``effect_i != 'none'``)."""
        return self.channel_parameter("effect", i) != "none"

    def uses_chain(self, ops, i: int):
        """Whether channel ``i`` runs a Markov chain (activation 'markov' or a Markov effect)."""
        chained = self.channel_parameter("activation", i) == "markov"
        for stage in self.chain_stages:
            chained = ops.logical_or(chained, self.has_stage(ops, i, stage))
        return ops.logical_and(self.has_effect(ops, i), chained)

    def n_modes(self, ops, i: int):
        """The number of modes of channel ``i``'s chain."""
        return ops.numbers(self.channel_parameter("markov_q", i)).rows

    # ------------------------------------------------------------------ checks
    def check_activation(self, ops, i: int) -> None:
        """The relations of channel ``i``'s activation (only for a channel with an effect)."""
        active = self.has_effect(ops, i)
        activation = self.channel_parameter("activation", i)
        t_on, t_off = self.channel_parameter("t_on", i), self.channel_parameter("t_off", i)
        windowed = ops.is_one_of(activation, ("window", "probability", "condition", "intermittent"))
        ops.require(ops.logical_not(ops.logical_and(ops.logical_and(active, windowed), ops.logical_not(t_on < t_off))),
                    f"channel {i}: t_on_{i} = {{:g}} s must be before t_off_{i} = {{:g}} s (activation {{!r}})",
                    t_on, t_off, activation)
        mode0 = self.channel_parameter("markov_mode0", i)
        n_modes = self.n_modes(ops, i)
        ops.require(ops.logical_not(ops.logical_and(self.uses_chain(ops, i), mode0 > n_modes)),
                    f"channel {i}: markov_mode0_{i} = {{}} is not a mode of markov_q_{i} (modes 1..{{:g}})",
                    mode0, n_modes)

    def profile_check(self, ops, i: int, magnitude: str, meaning: str, present, low: float, high: float) -> None:
        """Refuse a profile of ``magnitude`` on channel ``i`` that leaves ``[low, high]`` (if ``present``)."""
        from .profiles import PROFILE_FORMULAS, PROFILE_KINDS, profile_bounds, profile_fields

        kind, offset, amplitude, omega, phase, t0 = profile_fields(self, magnitude, i)
        lo, hi = profile_bounds(ops, kind, offset, amplitude)
        outside = ops.logical_and(present, ops.logical_or(lo < low, hi > high))
        for name in PROFILE_KINDS:
            formula = _renumber(PROFILE_FORMULAS[name])
            ops.require(ops.logical_not(ops.logical_and(outside, kind == name)),
                        f"channel {i}: the {meaning} {magnitude}(t) = {formula} takes values in [{{0:g}}, {{1:g}}], "
                        f"outside the allowed [{low:g}, {high:g}] (parameters {magnitude}_profile_{i}, "
                        f"{magnitude}_offset_{i}, {magnitude}_amplitude_{i})",
                        lo, hi, offset, amplitude, omega, phase, t0)

    # ------------------------------------------------------------------ activation and chain
    def init_activation(self, ops, i: int) -> None:
        """Channel ``i``'s chain mode and onset at ``self.time`` (no random draws)."""
        activation = self.channel_parameter("activation", i)
        mode0 = self.channel_parameter("markov_mode0", i)
        setattr(self, f"chain_mode_{i}", mode0)
        setattr(self, f"onset_{i}", math.inf)
        setattr(self, f"cum_h_{i}", math.nan)
        for a in range(MAX_MODES):
            for b in range(MAX_MODES):
                setattr(self, f"cum_{a}{b}_{i}", 0.0)
        now = self.time
        setattr(self, f"t_fault_{i}",
                ops.where(activation == "always", now,
                          ops.where(activation == "window", self.channel_parameter("t_on", i),
                                    ops.where(ops.logical_and(activation == "markov", mode0 != 1), now, math.inf))))
        setattr(self, f"was_active_{i}", False)
        setattr(self, f"trig_x_{i}", 0.0)
        setattr(self, f"trig_has_x_{i}", False)
        setattr(self, f"trig_held_{i}", False)
        setattr(self, f"trig_run_{i}", -1)
        setattr(self, f"trig_latched_{i}", False)
        setattr(self, f"trig_steps_{i}", ops.where(self.channel_parameter("trigger_delay", i) == 0.0, 0, UNKNOWN_STEPS))
        setattr(self, f"int_faulty_{i}", False)
        setattr(self, f"int_end_{i}", math.inf)

    def draw_onset(self, ops, i: int, rng) -> None:
        """The activation's draw at initialization: the onset of a 'probability' activation, or the
        first (healthy) interval of an exponential 'intermittent' one (one uniform from ``rng``)."""
        probable = ops.logical_and(self.has_effect(ops, i), self.channel_parameter("activation", i) == "probability")
        onset = ops.cond(probable,
                         lambda: onset_time(ops, ops.random(rng), self.channel_parameter("t_on", i),
                                            self.channel_parameter("probability_per_hour", i)),
                         lambda: getattr(self, f"onset_{i}"))
        setattr(self, f"onset_{i}", onset)
        setattr(self, f"t_fault_{i}", ops.where(probable, onset, getattr(self, f"t_fault_{i}")))
        intermittent = self.is_intermittent(ops, i)
        mttf = self.channel_parameter("mttf", i)
        setattr(self, f"int_end_{i}", ops.cond(
            intermittent, lambda: self.channel_parameter("t_on", i) + self.interval_length(ops, i, rng, mttf),
            lambda: getattr(self, f"int_end_{i}")))

    # ------------------------------------------------------------------ condition and intermittent
    def is_intermittent(self, ops, i: int):
        """Whether channel ``i`` runs an 'intermittent' activation."""
        return ops.logical_and(self.has_effect(ops, i), self.channel_parameter("activation", i) == "intermittent")

    def interval_length(self, ops, i: int, rng, mean):
        """The length (s) of the next intermittent interval of mean ``mean`` (exponential: one uniform)."""
        return ops.cond(self.channel_parameter("intermittent_durations", i) == "exponential",
                        lambda: exponential_duration(ops, ops.random(rng), mean), lambda: mean)

    def trigger_now(self, ops, i: int, t):
        """``(x, C, run, confirmed)`` of channel ``i``'s trigger at the point ``t`` (pure)."""
        label = self.channel_parameter("trigger_source", i) == "label"
        x = ops.where(label, ops.where(getattr(self, f"trigger_label_{i}"), 1.0, 0.0), getattr(self, f"trigger_{i}"))
        level = ops.where(label, LABEL_LEVEL, self.channel_parameter("trigger_level", i))
        held_before = getattr(self, f"trig_held_{i}")
        holds = trigger_condition(ops, self.channel_parameter("trigger_direction", i), x, level,
                                  getattr(self, f"trig_x_{i}"), getattr(self, f"trig_has_x_{i}"), held_before)
        holds = ops.logical_and(holds, in_window(ops, t, self.channel_parameter("t_on", i),
                                                 self.channel_parameter("t_off", i)))
        run = ops.where(holds, ops.where(held_before, getattr(self, f"trig_run_{i}") + 1, 0), -1)
        confirmed = ops.logical_and(holds, run >= getattr(self, f"trig_steps_{i}"))
        return x, holds, run, confirmed

    def condition_active(self, ops, i: int, t):
        """Whether channel ``i``'s 'condition' activation is on at ``t``."""
        confirmed = self.trigger_now(ops, i, t)[3]
        on = ops.where(self.channel_parameter("trigger_latch", i),
                       ops.logical_or(getattr(self, f"trig_latched_{i}"), confirmed), confirmed)
        return ops.logical_and(on, t < self.channel_parameter("t_off", i))

    def episode_onset(self, ops, i: int, t, active):
        """The onset ``t_F`` at ``t`` given the channel is ``active`` there: for an episodic activation
        ('condition', 'intermittent') ``t`` at an episode's first point, else ``t_fault_i``."""
        episodic = ops.is_one_of(self.channel_parameter("activation", i), EPISODIC_ACTIVATIONS)
        starts = ops.logical_and(episodic, ops.logical_and(active, ops.logical_not(getattr(self, f"was_active_{i}"))))
        return ops.where(starts, t, getattr(self, f"t_fault_{i}"))

    def activation_active(self, ops, i: int, t):
        """Whether channel ``i``'s activation is on at time ``t`` (s); never for effect 'none'."""
        activation = self.channel_parameter("activation", i)
        t_off = self.channel_parameter("t_off", i)
        window = in_window(ops, t, self.channel_parameter("t_on", i), t_off)
        probable = ops.logical_and(getattr(self, f"onset_{i}") <= t, t < t_off)
        intermittent = ops.logical_and(getattr(self, f"int_faulty_{i}"), window)
        episodic = ops.cond(activation == "condition", lambda: self.condition_active(ops, i, t), lambda: intermittent)
        on = ops.where(activation == "window", window,
                       ops.where(activation == "always", True,
                                 ops.where(activation == "markov", getattr(self, f"chain_mode_{i}") != 1,
                                           ops.where(activation == "probability", probable, episodic))))
        return ops.logical_and(self.has_effect(ops, i), on)

    def advance_activation(self, ops, i: int, rng, t, h) -> None:
        """Channel ``i``'s activation from ``t`` to ``t + h``: the Markov chain (its uniform from
        ``rng``), the intermittent switch (an exponential interval's uniform), the trigger's states
        and the episode onset. Call it after everything of the step that reads the activation at ``t``."""
        active = self.activation_active(ops, i, t)
        onset = self.episode_onset(ops, i, t, active)
        self.advance_chain(ops, i, rng, t, h)
        # intermittent: the interval ending nearest t + h switches there
        faulty, end = getattr(self, f"int_faulty_{i}"), getattr(self, f"int_end_{i}")
        t_next = t + h
        due = ops.logical_and(self.is_intermittent(ops, i),
                              ops.logical_and(t_next + 0.5 * h > end, t_next < self.channel_parameter("t_off", i)))
        mean = ops.where(faulty, self.channel_parameter("mttf", i), self.channel_parameter("mttr", i))
        faulty, end = ops.cond(due, lambda: (ops.logical_not(faulty), t_next + self.interval_length(ops, i, rng, mean)),
                               lambda: (faulty, end))
        setattr(self, f"int_faulty_{i}", faulty)
        setattr(self, f"int_end_{i}", end)
        # condition: the trigger's value, condition, run and latch at t; the delay in steps from the first h
        names = [f"trig_{name}_{i}" for name in ("x", "has_x", "held", "run", "latched", "steps")]

        def trigger_states():
            x, holds, run, confirmed = self.trigger_now(ops, i, t)
            steps = getattr(self, f"trig_steps_{i}")
            steps = ops.where(steps == UNKNOWN_STEPS, ops.round(self.channel_parameter("trigger_delay", i) / h), steps)
            return x, True, holds, run, ops.logical_or(getattr(self, f"trig_latched_{i}"), confirmed), steps

        values = ops.cond(self.channel_parameter("activation", i) == "condition", trigger_states,
                          lambda: tuple(getattr(self, name) for name in names))
        for name, value in zip(names, values):
            setattr(self, name, value)
        setattr(self, f"t_fault_{i}", ops.where(ops.is_one_of(self.channel_parameter("activation", i),
                                                              EPISODIC_ACTIVATIONS), onset, getattr(self, f"t_fault_{i}")))
        setattr(self, f"was_active_{i}", active)

    def advance_chain(self, ops, i: int, rng, t, h) -> None:
        """If channel ``i`` runs a chain: draw its uniform and move it to its mode at ``t + h``;
        a departure from mode 1 sets the onset ``t_F = t + h``."""
        q = ops.numbers(self.channel_parameter("markov_q", i))
        n_modes = q.rows
        names = [f"cum_{a}{b}_{i}" for a in range(MAX_MODES) for b in range(MAX_MODES)]

        def recompute():
            return tuple(v for row in cumulative_rows_kernel(ops, q, h) for v in row)

        def cached():
            return tuple(getattr(self, name) for name in names)

        def step():
            flat = ops.cond(getattr(self, f"cum_h_{i}") == h, cached, recompute)
            rows = [list(flat[a * MAX_MODES:(a + 1) * MAX_MODES]) for a in range(MAX_MODES)]
            mode = getattr(self, f"chain_mode_{i}")
            new_mode = next_mode_kernel(ops, rows, mode, n_modes, ops.random(rng))
            onset = ops.where(ops.logical_and(mode == 1, new_mode != 1), t + h, getattr(self, f"t_fault_{i}"))
            return (new_mode, onset, h, *flat)

        def keep():
            return (getattr(self, f"chain_mode_{i}"), getattr(self, f"t_fault_{i}"), getattr(self, f"cum_h_{i}"),
                    *cached())

        values = ops.cond(self.uses_chain(ops, i), step, keep)
        setattr(self, f"chain_mode_{i}", values[0])
        setattr(self, f"t_fault_{i}", values[1])
        setattr(self, f"cum_h_{i}", values[2])
        for name, value in zip(names, values[3:]):
            setattr(self, name, value)

    def mode_output(self, ops, i: int, active):
        """``mode_i``: the Markov mode if the channel runs a chain, else 1 while active and 0 otherwise."""
        return ops.where(self.uses_chain(ops, i), getattr(self, f"chain_mode_{i}"), ops.where(active, 1, 0))


def _renumber(formula: str) -> str:
    """A profile formula template with its fields moved after (low, high): ``{0:g}`` -> ``{2:g}``."""
    for k in range(4, -1, -1):
        formula = formula.replace(f"{{{k}:g}}", f"{{{k + 2}:g}}")
    return formula


def channel_block_class(base: type, n: int, module: str, channel_parameters, channel_ports, channel_kernel_states,
                        seed: Parameter, description: str, rngs: Sequence[str] = (),
                        delay_lines: Sequence[str] = ()) -> type:
    """The ``n``-channel subclass ``<base name><n>`` of a fault block class.

    Parameters
    ----------
    base : type
        :class:`ActuatorFault`-like base class (its ``__doc__`` is reused).
    n : int
        Channel count, 1 to :data:`MAX_CHANNELS`.
    module : str
        Module the class belongs to (the caller's ``__name__``).
    channel_parameters : callable
        ``i -> tuple of Parameter`` of channel ``i``.
    channel_ports : callable
        ``i -> (inputs, outputs)`` of channel ``i``.
    channel_kernel_states : callable
        ``i -> tuple of str``: the kernel states of channel ``i`` besides :func:`channel_states`.
    seed : Parameter
        The block's seed parameter (documents the draw order).
    description : str
        The block's one-paragraph description.
    rngs, delay_lines : sequence of str
        The block's generators and delay lines (names; ``{i}`` is replaced per channel).
    """
    if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= MAX_CHANNELS:
        raise ValueError(f"channel count {n!r} is not an integer in [1, {MAX_CHANNELS}]")
    parameters, inputs, outputs, states = [], [], [], []
    for i in range(1, n + 1):
        parameters.extend(channel_parameters(i))
        channel_inputs, channel_outputs = channel_ports(i)
        inputs.extend(channel_inputs)
        outputs.extend(channel_outputs)
        states.extend(channel_states(i))
        states.extend(channel_kernel_states(i))
    for i in range(1, n + 1):  # after the signal inputs u_1..u_n
        inputs.extend(trigger_inputs(i))
    parameters.append(seed)

    def expand(names: Sequence[str]) -> Tuple[str, ...]:
        out: List[str] = []
        for name in names:
            out.extend(name.format(i=i) for i in range(1, n + 1)) if "{i}" in name else out.append(name)
        return tuple(out)

    name = f"{base.__name__}{n}"
    namespace: Dict[str, Any] = {
        "__module__": module, "__qualname__": name, "__doc__": base.__doc__, "n_channels": n,
        "description": description, "parameters": tuple(parameters), "inputs": tuple(inputs),
        "outputs": tuple(outputs), "kernel_states": tuple(states), "kernel_rngs": expand(rngs),
        "kernel_delay_lines": expand(delay_lines)}
    return type(name, (base,), namespace)
