"""What the N-channel actuator and sensor fault blocks share: per-channel activation parameters,
parsed-string validation, activation state and the per-channel record.

Every per-channel parameter carries the suffix ``_<i>`` (``i = 1..N``). The activation of channel
``i`` (see :mod:`ftc_fmu.faults.activation`) is independent of its effect: the effect says what
the fault does, the activation says when.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, Dict, FrozenSet, Optional, Sequence, Tuple

from ..core import Block, Parameter
from .activation import ACTIVATIONS
from .effects import canonical_effect, effect_stages
from .markov import MAX_MODES, MarkovChain, parse_generator, parse_scaling

#: Largest channel count the block factories accept (FMUs are shipped for 1 to 4).
MAX_CHANNELS = 16
#: "Never" for window ends (s).
NEVER = 1e30


def activation_parameters(i: int) -> Tuple[Parameter, ...]:
    """The activation parameters of channel ``i``."""
    return (
        Parameter(f"activation_{i}", "window", "",
                  f"channel {i}: when the fault is active: 'always'; 'window' t_on <= t < t_off; "
                  f"'markov' while the Markov chain is not in mode 1; 'probability' from a random onset "
                  f"(probability_per_hour after t_on) until t_off", choices=ACTIVATIONS),
        Parameter(f"t_on_{i}", 0.0, "s", f"channel {i}: fault onset (window) or start of exposure (probability)",
                  min=-NEVER, max=NEVER),
        Parameter(f"t_off_{i}", NEVER, "s", f"channel {i}: end of the fault, exclusive (window, probability)",
                  min=-NEVER, max=NEVER),
        Parameter(f"markov_q_{i}", "-1 1; 2 -2", "",
                  f"channel {i}: generator matrix Q of the Markov chain in 1/s, rows separated by ';' "
                  f"(Q[i,j] >= 0 rate from mode i to j, rows sum to 0, at most {MAX_MODES} modes)"),
        Parameter(f"markov_mode0_{i}", 1, "", f"channel {i}: initial Markov mode (1 = healthy)",
                  min=1, max=MAX_MODES),
        Parameter(f"probability_per_hour_{i}", 0.0, "",
                  f"channel {i}: probability that the fault starts within one hour of exposure (activation "
                  f"'probability'; constant hazard rate -ln(1 - p)/3600 1/s)", min=0.0, max=1.0),
    )


class FaultChannel:
    """Configuration and state of one channel, rebuilt from the parameters at each reset.

    Plain data: it is deep-copied with the block for getFMUstate and pickled for serialization.
    """

    def __init__(self, index: int) -> None:
        self.index = index
        self.u_name = f"u_{index}"
        self.y_name = f"y_{index}"
        self.active_name = f"active_{index}"
        self.mode_name = f"mode_{index}"
        self.stages: FrozenSet[str] = frozenset()
        self.activation = "window"
        self.t_on = 0.0
        self.t_off = NEVER
        self.chain: Optional[MarkovChain] = None
        #: Random onset of the 'probability' activation (s).
        self.onset = math.inf
        #: Onset t_F of the current activation (s): origin of onset-relative fault terms.
        self.t_fault = math.inf
        #: stuck_hold / freeze latch.
        self.latched = False
        self.latch = 0.0

    def __repr__(self) -> str:
        return f"<channel {self.index}: {'+'.join(sorted(self.stages)) or 'none'}, {self.activation}>"


class FaultBlock(Block):
    """Base of the N-channel fault blocks (subclasses are made by the block factories).

    Subclasses set :attr:`n_channels`, the effect names (:attr:`effect_groups`,
    :attr:`effect_solo`, :attr:`effect_aliases`) and implement the effect.
    """

    n_channels: ClassVar[int] = 0
    effect_groups: ClassVar[Sequence[Tuple[str, ...]]] = ()
    effect_solo: ClassVar[Sequence[str]] = ()
    effect_aliases: ClassVar[Dict[str, str]] = {}
    #: Effect stages that need the Markov chain (besides activation 'markov').
    chain_stages: ClassVar[FrozenSet[str]] = frozenset()

    # ------------------------------------------------------------------ parameters
    def set_parameter(self, name: str, value: Any) -> None:
        """Set a parameter; effect strings are put in canonical order, Markov strings validated.

        Raises
        ------
        ParameterError
            For an unknown effect stage, a generator matrix that is not square, has negative
            off-diagonal rates or rows not summing to zero, or mode scalings outside [0, 1].
        """
        base, _, channel = name.rpartition("_")
        if isinstance(value, str) and channel.isdigit():
            where = f"{self.name}.{name}"
            if base == "effect":
                value = canonical_effect(value, self.effect_groups, self.effect_solo, where, self.effect_aliases)
            elif base == "markov_q":
                parse_generator(value, where)
            elif base == "markov_scaling":
                parse_scaling(value, where)
        super().set_parameter(name, value)

    def channel_parameter(self, base: str, i: int) -> Any:
        """The value of parameter ``<base>_<i>``."""
        return getattr(self, f"{base}_{i}")

    def uses_chain(self, i: int) -> bool:
        """True if channel ``i`` runs a Markov chain (activation 'markov' or a Markov effect)."""
        stages = effect_stages(self.channel_parameter("effect", i), self.effect_aliases)
        if not stages:
            return False  # effect 'none': the channel is inert (no chain, no draws, never active)
        return self.channel_parameter("activation", i) == "markov" or bool(stages & self.chain_stages)

    def check_parameters(self) -> None:
        for i in range(1, self.n_channels + 1):
            self.check_channel(i, effect_stages(self.channel_parameter("effect", i), self.effect_aliases))

    def check_channel(self, i: int, stages: FrozenSet[str]) -> None:
        """Check the relations between channel ``i``'s parameters; raise :meth:`parameter_error`."""
        if not stages:
            return
        activation = self.channel_parameter("activation", i)
        t_on, t_off = self.channel_parameter("t_on", i), self.channel_parameter("t_off", i)
        if activation in ("window", "probability") and not t_on < t_off:
            raise self.parameter_error(
                f"channel {i}: t_on_{i} = {t_on:g} s must be before t_off_{i} = {t_off:g} s (activation {activation!r})")
        if self.uses_chain(i):
            n_modes = parse_generator(self.channel_parameter("markov_q", i), f"{self.name}.markov_q_{i}").shape[0]
            mode0 = self.channel_parameter("markov_mode0", i)
            if mode0 > n_modes:
                raise self.parameter_error(
                    f"channel {i}: markov_mode0_{i} = {mode0} is not a mode of markov_q_{i} (modes 1..{n_modes})")

    def profile_error(self, i: int, magnitude: str, meaning: str, profile, low: float, high: float):
        """The error for a profile that leaves ``[low, high]``."""
        lo, hi = profile.bounds()
        return self.parameter_error(
            f"channel {i}: the {meaning} {magnitude}(t) = {profile.describe()} takes values in [{lo:g}, {hi:g}], "
            f"outside the allowed [{low:g}, {high:g}] (parameters {magnitude}_profile_{i}, {magnitude}_offset_{i}, "
            f"{magnitude}_amplitude_{i})")

    # ------------------------------------------------------------------ channels
    def build_channel(self, i: int) -> FaultChannel:
        """The channel record with its effect stages, activation and Markov chain (no random draws)."""
        ch = FaultChannel(i)
        ch.stages = effect_stages(self.channel_parameter("effect", i), self.effect_aliases)
        ch.activation = self.channel_parameter("activation", i)
        ch.t_on = self.channel_parameter("t_on", i)
        ch.t_off = self.channel_parameter("t_off", i)
        if self.uses_chain(i):
            q = parse_generator(self.channel_parameter("markov_q", i), f"{self.name}.markov_q_{i}")
            ch.chain = MarkovChain(q, self.channel_parameter("markov_mode0", i))
        if ch.activation == "always":
            ch.t_fault = self.time
        elif ch.activation == "window":
            ch.t_fault = ch.t_on
        elif ch.activation == "markov" and ch.chain.mode != 1:
            ch.t_fault = self.time
        return ch

    @staticmethod
    def activation_active(ch: FaultChannel, t: float) -> bool:
        """Whether channel ``ch``'s activation is on at time ``t`` (s); never for effect 'none'."""
        if not ch.stages:
            return False
        activation = ch.activation
        if activation == "window":
            return ch.t_on <= t < ch.t_off
        if activation == "always":
            return True
        if activation == "markov":
            return ch.chain.mode != 1
        return ch.onset <= t < ch.t_off

    @staticmethod
    def advance_chain(ch: FaultChannel, uniform: float, t: float, h: float) -> None:
        """Move the chain to its mode at ``t + h``; a departure from mode 1 sets the onset ``t_F``."""
        was_healthy = ch.chain.mode == 1
        ch.chain.advance(uniform, h)
        if was_healthy and ch.chain.mode != 1:
            ch.t_fault = t + h


def channel_block_class(base: type, n: int, module: str, channel_parameters, channel_ports, seed: Parameter,
                        description: str) -> type:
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
    seed : Parameter
        The block's seed parameter (documents the draw order).
    description : str
        The block's one-paragraph description.
    """
    if not isinstance(n, int) or not 1 <= n <= MAX_CHANNELS:
        raise ValueError(f"channel count {n!r} is not an integer in [1, {MAX_CHANNELS}]")
    parameters, inputs, outputs = [], [], []
    for i in range(1, n + 1):
        parameters.extend(channel_parameters(i))
        channel_inputs, channel_outputs = channel_ports(i)
        inputs.extend(channel_inputs)
        outputs.extend(channel_outputs)
    parameters.append(seed)
    name = f"{base.__name__}{n}"
    namespace = {"__module__": module, "__qualname__": name, "__doc__": base.__doc__, "n_channels": n,
                 "description": description, "parameters": tuple(parameters), "inputs": tuple(inputs),
                 "outputs": tuple(outputs)}
    return type(name, (base,), namespace)
