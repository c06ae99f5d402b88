"""The Block: a model with declared parameters, inputs, outputs and internal state.

A block is plain Python and knows nothing of FMI. The same block runs in a unit test, in a
monolithic reference simulation and inside its FMU, and all three agree.

Step semantics (``shared/specs/CONVENTIONS.md``):

* :meth:`Block.update_outputs` computes every output from the current inputs, state and time.
  A *state output* ignores the inputs; a *direct-feedthrough output* reads the inputs listed in
  its :attr:`Output.depends_on`.
* :meth:`Block.step` advances the internal state from ``t`` to ``t + h`` using the inputs valid at
  ``t``; afterwards the outputs refer to ``t + h``.
"""

from __future__ import annotations

import copy
from typing import Any, ClassVar, Dict, Iterable, Tuple

from .errors import BlockDefinitionError, ParameterError, UnknownNameError
from .ports import Experiment, Input, Output, Parameter, State

#: Attribute names a block uses for itself; ports may not take them.
RESERVED_NAMES = frozenset({"time", "name", "description", "parameters", "inputs", "outputs", "states",
                            "default_experiment", "requires_fixed_step", "step", "reset"})


def _did_you_mean(name: str, candidates: Iterable[str]) -> str:
    import difflib

    close = difflib.get_close_matches(name, list(candidates), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


class Block:
    """Base class of every model block.

    Subclasses declare the class attributes below and implement :meth:`initialize`,
    :meth:`update_outputs` and :meth:`advance`. Parameters, inputs and outputs are plain
    attributes of the instance, read and written by name (``block.k``, ``block.u``, ``block.y``).

    Attributes
    ----------
    name : str
        Model name (defaults to the class name).
    description : str
        One paragraph on what the block models.
    parameters, inputs, outputs, states : tuple
        Declarations (:class:`Parameter`, :class:`Input`, :class:`Output`, :class:`State`).
    default_experiment : Experiment
        Start, stop and communication step (s) of the block's default run.
    time : float
        The block's current time (s): outputs refer to it.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    parameters: ClassVar[Tuple[Parameter, ...]] = ()
    inputs: ClassVar[Tuple[Input, ...]] = ()
    outputs: ClassVar[Tuple[Output, ...]] = ()
    states: ClassVar[Tuple[State, ...]] = ()
    default_experiment: ClassVar[Experiment] = Experiment()
    #: True for discrete-time blocks that must be stepped at their design rate only.
    requires_fixed_step: ClassVar[bool] = False

    _parameter_by_name: ClassVar[Dict[str, Parameter]] = {}
    _input_by_name: ClassVar[Dict[str, Input]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if not cls.__dict__.get("name"):
            cls.name = cls.__name__
        seen: Dict[str, str] = {}
        for kind, ports in (("parameter", cls.parameters), ("input", cls.inputs), ("output", cls.outputs)):
            for port in ports:
                if port.name in RESERVED_NAMES or not port.name.isidentifier():
                    raise BlockDefinitionError(f"{cls.__name__}: {kind} name {port.name!r} is reserved or not an identifier")
                if port.name in seen:
                    raise BlockDefinitionError(
                        f"{cls.__name__}: {kind} {port.name!r} has the same name as a {seen[port.name]}")
                seen[port.name] = kind
        input_names = {i.name for i in cls.inputs}
        for output in cls.outputs:
            unknown = [d for d in output.depends_on if d not in input_names]
            if unknown:
                raise BlockDefinitionError(
                    f"{cls.__name__}: output {output.name!r} depends on {unknown}, which are not inputs")
        cls._parameter_by_name = {p.name: p for p in cls.parameters}
        cls._input_by_name = {i.name: i for i in cls.inputs}

    def __init__(self, **parameter_values: Any) -> None:
        self.time = 0.0
        for parameter in self.parameters:
            setattr(self, parameter.name, parameter.default)
        for name, value in parameter_values.items():
            self.set_parameter(name, value)
        for port in self.inputs:
            setattr(self, port.name, port.start)
        for port in self.outputs:
            setattr(self, port.name, port.kind())
        self.reset()

    # ------------------------------------------------------------------ parameters and inputs
    def set_parameter(self, name: str, value: Any) -> None:
        """Set a parameter after checking it against its declared range.

        Raises
        ------
        UnknownNameError
            If the block has no parameter ``name``.
        ParameterError
            If the value is outside the declared range or of the wrong type.
        """
        try:
            parameter = self._parameter_by_name[name]
        except KeyError:
            raise UnknownNameError(
                f"{self.name} has no parameter {name!r}{_did_you_mean(name, self._parameter_by_name)}; "
                f"parameters are: {', '.join(self._parameter_by_name) or 'none'}") from None
        setattr(self, name, parameter.check(value, self.name))

    def set_parameters(self, **values: Any) -> None:
        """Set several parameters by keyword (see :meth:`set_parameter`)."""
        for name, value in values.items():
            self.set_parameter(name, value)

    def set_input(self, name: str, value: Any) -> None:
        """Set an input; a non-finite Real raises :class:`InputValueError` naming the input."""
        try:
            port = self._input_by_name[name]
        except KeyError:
            raise UnknownNameError(
                f"{self.name} has no input {name!r}{_did_you_mean(name, self._input_by_name)}; "
                f"inputs are: {', '.join(self._input_by_name) or 'none'}") from None
        setattr(self, name, port.check(value, self.name))

    def set_inputs(self, **values: Any) -> None:
        """Set several inputs by keyword (see :meth:`set_input`)."""
        for name, value in values.items():
            self.set_input(name, value)

    def parameter_values(self) -> Dict[str, Any]:
        """The current value of every parameter, by name."""
        return {p.name: getattr(self, p.name) for p in self.parameters}

    # ------------------------------------------------------------------ simulation
    def reset(self, start_time: float = 0.0) -> None:
        """Check the parameters together and put the block in its initial state at ``start_time`` (s)."""
        self.check_parameters()
        self.time = float(start_time)
        self.initialize()

    def check_parameters(self) -> None:
        """Check relations between parameters (e.g. ``b_l < b_r``); raise :class:`ParameterError`.

        Single-parameter ranges are checked at set time; override this for relations.
        """

    def parameter_error(self, message: str) -> ParameterError:
        """A :class:`ParameterError` whose message starts with the block's name."""
        return ParameterError(f"{self.name}: {message}")

    def initialize(self) -> None:
        """Set the internal state from the parameters (called by :meth:`reset`)."""

    def update_outputs(self) -> None:
        """Compute every output attribute from the inputs, the internal state and :attr:`time`."""

    def advance(self, t: float, h: float) -> None:
        """Advance the internal state from ``t`` to ``t + h`` (s) with the inputs valid at ``t``."""

    def step(self, t: float, h: float) -> None:
        """Advance exactly ``h`` seconds from ``t``; afterwards the outputs refer to ``t + h``."""
        self.advance(t, h)
        self.time = t + h

    def output_values(self) -> Dict[str, Any]:
        """Evaluate and return every output, by name."""
        self.update_outputs()
        return {o.name: getattr(self, o.name) for o in self.outputs}

    # ------------------------------------------------------------------ state save/restore
    def get_state(self) -> Dict[str, Any]:
        """A deep copy of everything the block holds: parameters, inputs, states, RNG, time.

        Keep block attributes plain data (numbers, arrays, generators, lists, dicts, dataclasses):
        no bound methods or lambdas, so that the state can also be pickled by
        ``serializeFMUstate``. Integrators take the right-hand side at each call for this reason.
        """
        # The memo keeps references to the block itself (bound methods held by integrators) pointing
        # at this block instead of a detached copy.
        return copy.deepcopy(self.__dict__, {id(self): self})

    def set_state(self, state: Dict[str, Any]) -> None:
        """Restore what :meth:`get_state` returned; the same state may be restored many times."""
        restored = copy.deepcopy(state, {id(self): self})
        self.__dict__.clear()
        self.__dict__.update(restored)

    def __repr__(self) -> str:
        return f"<{type(self).__name__} t={self.time:g}>"
