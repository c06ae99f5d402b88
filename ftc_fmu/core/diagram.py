"""Monolithic simulation of connected blocks, without FMI.

``BlockDiagram`` steps blocks exactly as the orchestrator's Gauss-Seidel master steps their FMUs
(``shared/specs/CONVENTIONS.md``): at each communication point the blocks' outputs are evaluated in
topological order of the direct-feedthrough graph, each block's inputs being set just before its
outputs are read; then every block advances by ``h``. It is the reference a co-simulation must
reproduce, and the quickest way to run a closed loop in a unit test.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .block import Block
from .errors import FtcFmuError, UnknownNameError
from .schedule import AlgebraicLoopError, Ports, gauss_seidel_schedule


@dataclass(frozen=True)
class _Link:
    source: Tuple[str, str]
    target: Tuple[str, str]


def _split(signal: str) -> Tuple[str, str]:
    component, _, variable = signal.partition(".")
    if not component or not variable:
        raise UnknownNameError(f"signal {signal!r} is not of the form 'component.variable'")
    return component, variable


class BlockDiagram:
    """Blocks and connections ``"a.y" -> "b.u"``, run with fixed-step Gauss-Seidel semantics."""

    def __init__(self) -> None:
        self.blocks: Dict[str, Block] = {}
        self._links: List[_Link] = []

    def add(self, name: str, block: Block) -> Block:
        """Add ``block`` under ``name`` and return it."""
        if name in self.blocks:
            raise FtcFmuError(f"a block named {name!r} is already in the diagram")
        self.blocks[name] = block
        return block

    def connect(self, source: str, target: str) -> None:
        """Connect output ``source`` ("block.output") to input ``target`` ("block.input")."""
        src, dst = _split(source), _split(target)
        for (component, variable), kind in ((src, "outputs"), (dst, "inputs")):
            if component not in self.blocks:
                raise UnknownNameError(f"no block named {component!r} (blocks: {', '.join(self.blocks)})")
            names = [p.name for p in getattr(self.blocks[component], kind)]
            if variable not in names:
                raise UnknownNameError(f"block {component!r} has no {kind[:-1]} {variable!r} ({', '.join(names)})")
        if any(link.target == dst for link in self._links):
            raise FtcFmuError(f"input {target} is connected twice")
        self._links.append(_Link(src, dst))

    def schedule(self):
        """The Gauss-Seidel actions of one communication point (see :mod:`ftc_fmu.core.schedule`)."""
        ports = {name: Ports(tuple(i.name for i in block.inputs),
                             {o.name: tuple(o.depends_on) for o in block.outputs})
                 for name, block in self.blocks.items()}
        links = {link.target: link.source for link in self._links}
        return gauss_seidel_schedule(ports, links)

    def run(self, start: float, stop: float, step: float, record: Optional[Sequence[str]] = None,
            reset: bool = True) -> Dict[str, np.ndarray]:
        """Simulate from ``start`` to ``stop`` (s) with communication step ``step`` (s).

        Returns arrays by signal name ("block.output", and "time"), one row per communication
        point including both ends (``n + 1`` rows for ``n`` steps).
        """
        n_steps = int(round((stop - start) / step))
        if n_steps < 1 or abs(start + n_steps * step - stop) > 1e-9 * max(1.0, abs(stop)):
            raise FtcFmuError(f"the step {step} s does not divide the horizon [{start}, {stop}] s")
        if reset:
            for block in self.blocks.values():
                block.reset(start)
        actions = self.schedule()
        signals = list(record) if record else [f"{n}.{o.name}" for n, b in self.blocks.items() for o in b.outputs]
        recorded = [(self.blocks[c], v) for c, v in map(_split, signals)]
        source_of = {link.target: link.source for link in self._links}
        plan = []
        for action in actions:
            block = self.blocks[action.component]
            if action.kind == "set":
                sources = [(name, self.blocks[source_of[(action.component, name)][0]],
                            source_of[(action.component, name)][1]) for name in action.variables]
                plan.append((block, sources))
            else:
                plan.append((block, None))
        blocks = list(self.blocks.values())
        data = np.empty((n_steps + 1, len(recorded)))
        time = start + step * np.arange(n_steps + 1)

        def evaluate(t: float) -> None:
            stale = set(blocks)
            for block, sources in plan:
                if sources is None:
                    if block in stale:
                        block.update_outputs()
                        stale.discard(block)
                else:
                    for input_name, source, output_name in sources:
                        block.set_input(input_name, getattr(source, output_name))
                    stale.add(block)

        for k in range(n_steps + 1):
            t = float(time[k])
            evaluate(t)
            data[k] = [getattr(block, name) for block, name in recorded]
            if k == n_steps:
                break
            for block in blocks:
                block.step(t, step)
        result = {"time": time}
        result.update({signal: data[:, i] for i, signal in enumerate(signals)})
        return result
