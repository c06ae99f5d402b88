"""The Gauss-Seidel evaluation schedule of connected components, at variable granularity.

Given each component's outputs with the inputs they read directly (``depends_on``; empty for a
state output) and the connections output -> input, the schedule lists, for one communication
point, which inputs to set and which outputs to read, in an order where every direct-feedthrough
output is read only after the inputs it depends on were set from already-read outputs. A cycle of
direct-feedthrough dependencies is an algebraic loop and is reported by variable names.

The same schedule drives the monolithic :class:`~ftc_fmu.core.diagram.BlockDiagram` and the
orchestrator's Gauss-Seidel master, so both step connected blocks identically.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Sequence, Tuple

from .errors import FtcFmuError

Signal = Tuple[str, str]  # (component, variable)


class AlgebraicLoopError(FtcFmuError):
    """The direct-feedthrough graph has a cycle; ``cycle`` lists its signals in order."""

    def __init__(self, cycle: Sequence[Signal]) -> None:
        self.cycle = list(cycle)
        path = " -> ".join(f"{c}.{v}" for c, v in self.cycle)
        super().__init__(f"algebraic loop (a cycle of direct-feedthrough dependencies): {path}")


@dataclass(frozen=True)
class Ports:
    """What the schedule needs to know of one component."""

    inputs: Tuple[str, ...]
    #: output name -> inputs it reads directly (empty: state output)
    outputs: Mapping[str, Tuple[str, ...]]


@dataclass
class Action:
    """Set ``inputs`` of ``component`` (from their sources) or read its ``outputs``."""

    kind: str  # "set" or "get"
    component: str
    variables: List[str] = field(default_factory=list)


def gauss_seidel_schedule(components: Mapping[str, Ports],
                          links: Mapping[Signal, Signal]) -> List[Action]:
    """The actions of one communication point, ending with setting every remaining input.

    Parameters
    ----------
    components
        Ports by component name, in the order the user declared them (kept among equals).
    links
        Source output by target input: ``{("plant", "f"): ("ctrl", "u"), ...}``.

    Raises
    ------
    AlgebraicLoopError
        If direct-feedthrough outputs depend on each other in a cycle.
    """
    # output node -> output nodes it needs (through the connected inputs it reads)
    needs: Dict[Signal, List[Signal]] = {}
    for name, ports in components.items():
        for output, reads in ports.outputs.items():
            needs[(name, output)] = [links[(name, i)] for i in reads if (name, i) in links]

    ordered: List[Signal] = []
    state: Dict[Signal, int] = {}  # 1 visiting, 2 done

    def visit(node: Signal, path: List[Signal]) -> None:
        if state.get(node) == 2:
            return
        if state.get(node) == 1:
            start = path.index(node)
            raise AlgebraicLoopError(path[start:] + [node])
        state[node] = 1
        path.append(node)
        for source in needs[node]:
            visit(source, path)
        path.pop()
        state[node] = 2
        ordered.append(node)

    # Feedthrough outputs in dependency order; a state output is read just before its first
    # consumer needs it. State outputs nobody needs are read last, with their component's other
    # outputs: a block evaluates all its outputs at once, so reading them before its inputs are
    # set would evaluate it twice (the values are the same, state outputs ignore the inputs).
    feedthrough = [node for node in needs if components[node[0]].outputs[node[1]]]
    for node in feedthrough:
        visit(node, [])

    actions: List[Action] = []
    set_inputs: Dict[str, set] = {name: set() for name in components}

    def get(component: str, output: str) -> None:
        if actions and actions[-1].kind == "get" and actions[-1].component == component:
            actions[-1].variables.append(output)
        else:
            actions.append(Action("get", component, [output]))

    for component, output in ordered:
        reads = [i for i in components[component].outputs[output]
                 if (component, i) in links and i not in set_inputs[component]]
        if reads:
            actions.append(Action("set", component, reads))
            set_inputs[component].update(reads)
        get(component, output)
    read = set(ordered)
    for name, ports in components.items():
        rest = [i for i in ports.inputs if (name, i) in links and i not in set_inputs[name]]
        for source in (links[(name, i)] for i in rest):  # inputs read by no output: their sources first
            if source not in read:
                get(*source)
                read.add(source)
        if rest:
            actions.append(Action("set", name, rest))
    for component, output in (node for node in needs if node not in read):
        last_get = next((a for a in reversed(actions) if a.kind == "get" and a.component == component), None)
        if last_get is not None:
            last_get.variables.append(output)
        else:
            actions.append(Action("get", component, [output]))
    return actions
