"""What an FMU is, whichever backend builds it: its block, its variables and their value references.

An FMU of ftc-fmu is declared by a class a slave script makes
(``slave_class(MassSpringDamper, "mass_spring_damper")``, :mod:`ftc_fmu.fmi`): the block class, the
model identifier and the metadata (:class:`FmuDeclaration`). From the block's ports follow the
model variables in value-reference order (:func:`fmi_variables`: parameters, inputs, outputs),
which every model description and both backends use, so a Python FMU and a native FMU of the
same block have the same variables; after them come FMI 3.0's ``time``
(:func:`time_value_reference`) and a Model Exchange FMU's states, derivatives and event
indicators (:func:`me_value_references`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, List, Tuple

from ..core import Block

#: The FMI 2.0 type of each port kind.
TYPE_NAMES = {float: "Real", int: "Integer", bool: "Boolean", str: "String"}


class FmuDeclaration:
    """The declaration of one FMU: which block it wraps, its model identifier and metadata.

    The Python backend's slave class (:class:`ftc_fmu.backends.python.slave.BlockSlave`) derives
    from it; the model descriptions and the native backend read only these attributes.

    Attributes
    ----------
    block_class : type
        The :class:`~ftc_fmu.core.Block` subclass the FMU wraps.
    fmu_name : str
        The model identifier and FMU file name, unique among all FMUs ("" for a base class).
    author, license, version : str
        Written into the model description.
    """

    block_class: ClassVar[type[Block]] = Block
    fmu_name: ClassVar[str] = ""
    author: ClassVar[str] = "ftc-fmu"
    license: ClassVar[str] = "MIT"
    version: ClassVar[str] = "0.1.0"


@dataclass(frozen=True)
class FmiVariable:
    """One model variable of a block's FMU, in value-reference order.

    Attributes
    ----------
    name : str
        The block's parameter, input or output name.
    value_reference : int
        Its FMI value reference (its index in :func:`fmi_variables`).
    type_name : str
        ``Real``, ``Integer``, ``Boolean`` or ``String``.
    causality : str
        ``parameter``, ``input`` or ``output``.
    variability : str
        ``fixed``, ``tunable``, ``continuous`` or ``discrete``.
    description : str
        The block's description with unit and allowed range.
    port : object
        The block's declaration (:class:`~ftc_fmu.core.Parameter`, ``Input`` or ``Output``).
    """

    name: str
    value_reference: int
    type_name: str
    causality: str
    variability: str
    description: str
    port: Any


def _describe(text: str, unit: str, allowed: str = "") -> str:
    parts = [text]
    if unit and unit != "1":
        parts.append(f"[{unit}]")
    if allowed:
        parts.append(f"({allowed})")
    return " ".join(p for p in parts if p)


def fmi_variables(block_class: type[Block]) -> List[FmiVariable]:
    """The model variables of ``block_class``'s FMU: parameters, inputs, outputs, in this order."""
    variables: List[FmiVariable] = []
    for parameter in block_class.parameters:
        variables.append(FmiVariable(
            parameter.name, len(variables), TYPE_NAMES[parameter.kind], "parameter",
            "tunable" if parameter.tunable else "fixed",
            _describe(parameter.description, parameter.unit, parameter.range_text()), parameter))
    for port in block_class.inputs:
        variables.append(FmiVariable(
            port.name, len(variables), TYPE_NAMES[port.kind], "input",
            "continuous" if port.kind is float else "discrete", _describe(port.description, port.unit), port))
    for port in block_class.outputs:
        variables.append(FmiVariable(
            port.name, len(variables), TYPE_NAMES[port.kind], "output",
            "continuous" if port.kind is float else "discrete", _describe(port.description, port.unit), port))
    return variables




def time_value_reference(block_class: type[Block]) -> int:
    """The value reference of FMI 3.0's independent variable ``time``: one past the block's variables."""
    return len(fmi_variables(block_class))


def me_value_references(block_class: type, fmi_version: int) -> Tuple[int, int, int]:
    """``(first state, first derivative, first event indicator)`` value references (FMI 2.0: no indicator
    variables, the last is -1)."""
    n_values = len(fmi_variables(block_class))
    n = len(block_class.continuous_states)
    base = n_values if fmi_version == 2 else n_values + 1
    return base, base + n, (base + 2 * n if fmi_version == 3 else -1)
