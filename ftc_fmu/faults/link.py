"""N-channel communication-link fault block: ``y_i`` is what a receiver gets of ``u_i`` over a faulty link.

Made by :func:`link_fault_block` (``LinkFault1`` ... ``LinkFault4`` are predefined). It sits on a
connection like the other fault blocks (``through = "link"`` in a scenario) and models the network
between a sender (``u_i``, one packet per communication point) and a receiver (``y_i``) in whole
communication steps: the packet sent at point ``k`` carries ``u_k``; while the channel is active
(``activation_<i>``, the same kinds as the actuator and sensor faults) its effect acts, otherwise
the link is healthy: ``y_k = u_k``.

Effects (``effect_<i>``; stages joined by ``+``, applied in this order)
-------------------------------------------------------------------------
* ``quantization``: the sender quantizes, ``q(u) = Q sgn(u/Q) floor(|u/Q| + 1/2)`` (round half away
  from zero, ``Q = quant_step_<i>``).
* ``delay``: packet ``k`` is due at point ``k + d + J_k``, ``d = delay_steps_<i>``, ``J_k`` uniform in
  ``0 .. jitter_steps_<i>`` (``J_k = floor(U (J + 1))``, one uniform per point; no draw for ``J = 0``).
  Order preserving: the receiver's newest packet index ``s_k = max(s_{k-1}, k - d - J_k)`` never
  goes back (a packet overtaken by a newer one is never delivered); the packets that become due at
  one point arrive as one frame and the receiver takes the newest. With ``J = 0``: ``y_k = u_{k-d}``.
* ``loss``: every frame is lost with probability ``p_k``: ``loss_model_<i> = "bernoulli"``:
  ``p_k = loss_probability_<i>``; ``"gilbert_elliott"``: a two-state chain (good, bad) advanced at
  every point, good -> bad with probability ``ge_p_<i>``, bad -> good with ``ge_r_<i>``, ``p_k =
  ge_loss_good_<i>`` in the good and ``ge_loss_bad_<i>`` in the bad state (Gilbert's model: 0 and 1,
  loss rate ``p / (p + r)``, mean burst ``1 / r`` frames). A lost frame gives ``y = 0``
  (``on_loss_<i> = "zero"``) or leaves the last received value (``"hold"``, default).
* ``stuck_value`` (alone): ``y = stuck_value_<i>``; ``stuck_hold`` (alone): ``y`` = the last value
  received before the onset.
* ``none`` (default): ``y = u``, never active.

Without ``delay`` every point brings one frame (packet ``k``). Between frames (a delay at the
onset, jitter) the receiver holds its last value; before it received anything (an effect from the
first point) that is ``initial_value_<i>``. When the channel becomes healthy again, packets still
under way are dropped and ``y = u``.

Ground truth per channel: ``active_i`` (the activation is on), ``mode_i`` (the Gilbert-Elliott state,
1 good / 2 bad, of a channel that runs it; else as the other blocks: the Markov mode of a 'markov'
activation, or 1 while active and 0 otherwise), ``lost_i`` (a frame was lost at this point) and
``age_i`` (how many steps ago the value the receiver holds was sent: 0 for a fresh ``u_k``, ``d``
under a fixed delay, growing while it holds).

Randomness: channel ``i`` draws from ``numpy.random.default_rng([seed, i])`` alone. At
initialization: the activation's draw ('probability' onset or exponential 'intermittent' first
interval), then ``U_0`` of ``loss``, then the jitter uniform of point 0 (``delay`` with ``J > 0``).
At the end of every step: the activation's draws (Markov uniform, an intermittent interval's
uniform), the Gilbert-Elliott transition uniform (``U < ge_p`` from good, ``U < ge_r`` back from bad),
the loss uniform of the next point (``lost = U < p``) and its jitter uniform.
"""

from __future__ import annotations

import functools
from typing import Tuple

from ..core import Experiment, Input, Output, Parameter, State
from ..core.formats import StageSet
from ..core.ops import DelayLine
from .channels import FaultBlock, activation_parameters, channel_block_class, trigger_names
from .effects import effect_combinations

LINK_STAGES: Tuple[Tuple[str, ...], ...] = (("quantization",), ("delay",), ("loss",))
LINK_SOLO = ("stuck_value", "stuck_hold")
LINK_EFFECTS: Tuple[str, ...] = ("none", *effect_combinations(LINK_STAGES), *LINK_SOLO)
LINK_FORMAT = StageSet(LINK_STAGES, LINK_SOLO)
LOSS_MODELS = ("bernoulli", "gilbert_elliott")
ON_LOSS = ("hold", "zero")
#: Largest ``delay_steps + jitter_steps`` (the packets under way live in a :class:`DelayLine`).
MAX_LAG_STEPS = DelayLine.CAPACITY - 1


def link_channel_parameters(i: int) -> Tuple[Parameter, ...]:
    """Every parameter of link channel ``i``."""
    probability = dict(min=0.0, max=1.0)
    return (
        Parameter(f"effect_{i}", "none", "",
                  f"channel {i}: link fault, stages joined by '+' in the order quantization, delay, loss; or "
                  f"stuck_value, stuck_hold, none", choices=LINK_EFFECTS, format=LINK_FORMAT),
        *activation_parameters(i),
        Parameter(f"quant_step_{i}", 0.01, "", f"channel {i}: quantization step Q (signal units), "
                  f"y = Q round(u / Q), halves away from zero", min=1e-12, max=1e12),
        Parameter(f"delay_steps_{i}", 0, "", f"channel {i}: fixed delay d of delay, in communication steps",
                  min=0, max=MAX_LAG_STEPS, kind=int),
        Parameter(f"jitter_steps_{i}", 0, "", f"channel {i}: random extra delay of delay, uniform in 0..J "
                  f"communication steps, order preserving", min=0, max=MAX_LAG_STEPS, kind=int),
        Parameter(f"loss_model_{i}", "bernoulli", "", f"channel {i}: loss: 'bernoulli' (each frame lost with "
                  f"loss_probability) or 'gilbert_elliott' (bursts: a good/bad chain)", choices=LOSS_MODELS),
        Parameter(f"loss_probability_{i}", 0.0, "", f"channel {i}: probability a frame is lost (bernoulli)",
                  **probability),
        Parameter(f"ge_p_{i}", 0.01, "", f"channel {i}: Gilbert-Elliott probability per step of going from the "
                  f"good to the bad state", **probability),
        Parameter(f"ge_r_{i}", 0.5, "", f"channel {i}: Gilbert-Elliott probability per step of going from the "
                  f"bad back to the good state (mean burst 1/r steps)", **probability),
        Parameter(f"ge_loss_good_{i}", 0.0, "", f"channel {i}: loss probability in the good state", **probability),
        Parameter(f"ge_loss_bad_{i}", 1.0, "", f"channel {i}: loss probability in the bad state", **probability),
        Parameter(f"on_loss_{i}", "hold", "", f"channel {i}: receiver output when a frame is lost: 'hold' the "
                  f"last received value, 'zero'", choices=ON_LOSS),
        Parameter(f"stuck_value_{i}", 0.0, "", f"channel {i}: output of stuck_value", min=-1e12, max=1e12),
        Parameter(f"initial_value_{i}", 0.0, "", f"channel {i}: the receiver's value before it received any "
                  f"packet", min=-1e12, max=1e12),
    )


def link_channel_states(i: int) -> Tuple[str, ...]:
    """The kernel states of link channel ``i`` besides the activation's."""
    return (f"seen_{i}", f"valid_{i}", f"held_{i}", f"ge_bad_{i}", f"loss_uniform_{i}", f"jitter_{i}")


class LinkFault(FaultBlock):
    """N-channel communication-link fault: ``y_i`` is what the receiver gets of ``u_i``.

    See the module docstring for the effects and the receiver model. Outputs per channel: ``y_i``
    (direct feedthrough of ``u_i``), ``active_i``, ``mode_i``, ``lost_i`` and ``age_i``.
    """

    effect_format = LINK_FORMAT
    effect_names = LINK_EFFECTS
    kernel_states = ("step_index",)
    states = (State("rngs", "", "channel i: default_rng([seed, i])"),
              State("channels", "", "per channel: receiver's newest and newest valid packet, held value, "
                                    "Gilbert-Elliott state, this point's loss and jitter draws, packets under way"))
    default_experiment = Experiment(0.0, 10.0, 1e-3)

    def uses_gilbert_elliott(self, ops, i: int):
        """Whether channel ``i`` runs the Gilbert-Elliott chain."""
        return ops.logical_and(self.has_stage(ops, i, "loss"),
                               self.channel_parameter("loss_model", i) == "gilbert_elliott")

    def has_jitter(self, ops, i: int):
        """Whether channel ``i`` draws a jitter per point."""
        return ops.logical_and(self.has_stage(ops, i, "delay"), self.channel_parameter("jitter_steps", i) > 0)

    def draw_point(self, ops, i: int, rng) -> None:
        """The loss and jitter uniforms of the next point (in this order, each only if used)."""
        setattr(self, f"loss_uniform_{i}", ops.cond(self.has_stage(ops, i, "loss"), lambda: ops.random(rng),
                                                    lambda: getattr(self, f"loss_uniform_{i}")))
        jitter = self.channel_parameter("jitter_steps", i)
        setattr(self, f"jitter_{i}", ops.cond(self.has_jitter(ops, i), lambda: ops.floor(ops.random(rng) * (jitter + 1)),
                                              lambda: getattr(self, f"jitter_{i}")))

    def kernel_check(self, ops) -> None:
        for i in range(1, self.n_channels + 1):
            self.check_activation(ops, i)
            lag = self.channel_parameter("delay_steps", i) + self.channel_parameter("jitter_steps", i)
            ops.require(ops.logical_not(ops.logical_and(self.has_stage(ops, i, "delay"), lag > MAX_LAG_STEPS)),
                        f"channel {i}: delay_steps_{i} + jitter_steps_{i} = {{:g}} steps; a link keeps at most "
                        f"{MAX_LAG_STEPS} steps of packets under way", lag)

    def kernel_init(self, ops) -> None:
        self.step_index = 0
        for i in range(1, self.n_channels + 1):
            setattr(self, f"rng_{i}", ops.default_rng(self.seed, i))
            setattr(self, f"line_{i}", ops.delay_line())
            self.init_activation(ops, i)
            setattr(self, f"seen_{i}", -1)
            setattr(self, f"valid_{i}", -1)
            setattr(self, f"held_{i}", self.channel_parameter("initial_value", i))
            setattr(self, f"ge_bad_{i}", False)
            setattr(self, f"loss_uniform_{i}", 1.0)
            setattr(self, f"jitter_{i}", 0)
        for i in range(1, self.n_channels + 1):
            rng = getattr(self, f"rng_{i}")
            self.draw_onset(ops, i, rng)
            self.draw_point(ops, i, rng)

    def sent(self, ops, i: int, u):
        """The packet the sender puts on the link for ``u`` while channel ``i`` is active."""
        step = self.channel_parameter("quant_step", i)
        x = u / step
        quantized = step * (ops.sign(x) * ops.floor(ops.abs(x) + 0.5))
        return ops.cond(self.has_stage(ops, i, "quantization"), lambda: quantized, lambda: u)

    def receive(self, ops, i: int, u, active):
        """``(y, lost, age, seen, valid, held)`` of channel ``i`` at this point for the input ``u``."""
        k = self.step_index
        seen, valid, held = getattr(self, f"seen_{i}"), getattr(self, f"valid_{i}"), getattr(self, f"held_{i}")

        def stuck():
            y = ops.where(self.has_stage(ops, i, "stuck_value"), self.channel_parameter("stuck_value", i), held)
            return y, False, k - valid, seen, valid, held

        def link():
            line = getattr(self, f"line_{i}")
            due = ops.where(self.has_stage(ops, i, "delay"),
                            k - self.channel_parameter("delay_steps", i) - getattr(self, f"jitter_{i}"), k)
            newest = ops.max(seen, due)
            arrived = newest > seen
            probability = ops.where(self.channel_parameter("loss_model", i) == "gilbert_elliott",
                                    ops.where(getattr(self, f"ge_bad_{i}"), self.channel_parameter("ge_loss_bad", i),
                                              self.channel_parameter("ge_loss_good", i)),
                                    self.channel_parameter("loss_probability", i))
            lost = ops.logical_and(ops.logical_and(self.has_stage(ops, i, "loss"), arrived),
                                   getattr(self, f"loss_uniform_{i}") < probability)
            fresh = ops.logical_and(arrived, ops.logical_not(lost))
            value = ops.cond(fresh, lambda: ops.cond(newest == k, lambda: self.sent(ops, i, u),
                                                     lambda: ops.delay_read(line, k - newest)), lambda: held)
            received = ops.where(fresh, newest, valid)
            y = ops.where(ops.logical_and(lost, self.channel_parameter("on_loss", i) == "zero"), 0.0, value)
            return y, lost, k - received, newest, received, value

        faulty = lambda: ops.cond(ops.logical_or(self.has_stage(ops, i, "stuck_value"),  # noqa: E731
                                                 self.has_stage(ops, i, "stuck_hold")), stuck, link)
        return ops.cond(active, faulty, lambda: (u, False, 0, k, k, u))

    def kernel_outputs(self, ops) -> None:
        t = self.time
        for i in range(1, self.n_channels + 1):
            active = self.activation_active(ops, i, t)
            y, lost, age, _, _, _ = self.receive(ops, i, getattr(self, f"u_{i}"), active)
            setattr(self, f"y_{i}", y)
            setattr(self, f"active_{i}", active)
            setattr(self, f"mode_{i}", ops.where(ops.logical_and(ops.logical_not(self.uses_chain(ops, i)),
                                                                 self.uses_gilbert_elliott(ops, i)),
                                                 ops.where(getattr(self, f"ge_bad_{i}"), 2, 1),
                                                 self.mode_output(ops, i, active)))
            setattr(self, f"lost_{i}", lost)
            setattr(self, f"age_{i}", age)

    def kernel_advance(self, ops, t, h) -> None:
        for i in range(1, self.n_channels + 1):
            rng = getattr(self, f"rng_{i}")
            u = getattr(self, f"u_{i}")
            active = self.activation_active(ops, i, t)
            _, _, _, seen, valid, held = self.receive(ops, i, u, active)
            ops.cond(self.has_stage(ops, i, "delay"),
                     lambda: (ops.delay_push(getattr(self, f"line_{i}"), ops.where(active, self.sent(ops, i, u), u)),
                              0.0)[1], lambda: 0.0)
            setattr(self, f"seen_{i}", seen)
            setattr(self, f"valid_{i}", valid)
            setattr(self, f"held_{i}", held)
            self.advance_activation(ops, i, rng, t, h)
            bad = getattr(self, f"ge_bad_{i}")

            def transition():
                uniform = ops.random(rng)
                return ops.where(bad, ops.logical_not(uniform < self.channel_parameter("ge_r", i)),
                                 uniform < self.channel_parameter("ge_p", i))

            setattr(self, f"ge_bad_{i}", ops.cond(self.uses_gilbert_elliott(ops, i), transition, lambda: bad))
            self.draw_point(ops, i, rng)
        self.step_index = self.step_index + 1


def _link_channel_ports(i: int):
    """Inputs and outputs of link channel ``i``."""
    inputs = (Input(f"u_{i}", 0.0, "", f"channel {i}: value sent (one packet per communication point)"),)
    triggers = trigger_names(i)
    outputs = (
        Output(f"y_{i}", "", f"channel {i}: value received", depends_on=(f"u_{i}", *triggers)),
        Output(f"active_{i}", "", f"channel {i}: ground truth, true while the link fault acts", depends_on=triggers,
               kind=bool),
        Output(f"mode_{i}", "", f"channel {i}: Gilbert-Elliott state (1 good, 2 bad) if the channel runs it; else "
                                f"the Markov mode, or 1 while active and 0 otherwise", depends_on=triggers, kind=int),
        Output(f"lost_{i}", "", f"channel {i}: ground truth, true when a frame was lost at this point",
               depends_on=triggers, kind=bool),
        Output(f"age_{i}", "", f"channel {i}: steps since the value the receiver holds was sent (0 = fresh)",
               depends_on=triggers, kind=int),
    )
    return inputs, outputs


@functools.lru_cache(maxsize=None)
def link_fault_block(n: int) -> type:
    """The link fault block class with ``n`` channels (1 <= n <= MAX_CHANNELS); one class per n."""
    seed = Parameter("seed", 0, "", "seed: channel i draws from default_rng([seed, i])", min=0, max=2**31 - 1,
                     kind=int)
    description = (f"Communication-link fault injection on {n} channel{'s' if n > 1 else ''}: packet loss "
                   f"(Bernoulli or Gilbert-Elliott bursts; hold or zero on loss), fixed and jittered "
                   f"order-preserving delay in steps, quantization and stuck-at, each with its own activation "
                   f"(always, time window, Markov chain, probability per hour, trigger condition or "
                   f"intermittent) and ground-truth labels (active, lost, age). y_i reads u_i directly.")
    cls = channel_block_class(LinkFault, n, __name__, link_channel_parameters, _link_channel_ports,
                              link_channel_states, seed, description, rngs=("rng_{i}",), delay_lines=("line_{i}",))
    cls.kernel_states = ("step_index", *cls.kernel_states)
    return cls


LinkFault1 = link_fault_block(1)
LinkFault2 = link_fault_block(2)
LinkFault3 = link_fault_block(3)
LinkFault4 = link_fault_block(4)
